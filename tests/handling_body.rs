//! The sprung mass's roll and pitch and the loads they put down
//! (docs/model.md §2): the steady roll angle against the roll-gradient closed
//! form, each axle's steady lateral transfer against its closed form, the
//! loads adding up to m g cos α at every step of a fishhook that lifts
//! wheels (a lifted wheel carrying exactly 0, its share on the other axle),
//! the pitch and axle loads at rest on a grade, the roll's natural frequency
//! and damping, and the check that rejects a suspension too soft to hold
//! the body up. The closed forms are written here from the
//! parameters, not taken from the model. Each test prints its figures.

use diffsweep_reference::*;

#[path = "common/body_closed.rs"]
mod body_closed;
use body_closed::{steady_turn, Closed};

#[test]
fn steady_roll_and_axle_transfer_match_the_closed_forms() {
    let mut cases = vec![("suv", preset("suv").unwrap())];
    let mut stiff_front = preset("suv").unwrap();
    stiff_front.body.roll_stiffness_front_nmprad = 140000.0;
    stiff_front.body.roll_centre_height_rear_m = 0.25;
    cases.push((
        "suv, front 140 kN·m/rad, rear roll centre 0.25 m",
        stiff_front,
    ));
    cases.push(("seed002", preset("seed002").unwrap()));
    for (name, p) in cases {
        let c = Closed::of(&p);
        for ay in [2.0, 4.0, 6.0] {
            let (roll, lat, dz) = steady_turn(&p, ay, Vertical::Static);
            let want = c.roll_gradient() * lat;
            let e = roll / want - 1.0;
            println!(
                "{name}: a_y {lat:.3} m/s²: roll {:.4}° simulated, {:.4}° closed form ({:+.3} %, limit 3 %)",
                roll.to_degrees(),
                want.to_degrees(),
                e * 100.0
            );
            assert!(e.abs() < 0.03, "{name}: roll {roll} vs {want}");
            for (j, &got) in dz.iter().enumerate() {
                let want = c.axle_transfer(j, lat);
                let e = got / want - 1.0;
                println!(
                    "{name}: a_y {lat:.3} m/s²: axle {j} transfer {got:.1} N simulated, {want:.1} N closed form ({:+.3} %)",
                    e * 100.0
                );
                assert!(e.abs() < 0.03, "{name}: axle {j} transfer {got} vs {want}");
            }
        }
    }
}

/// Run `p` on `cfg` step by step and check, at every step, that the four
/// loads add up to m g cos α (relative 1e-9), that a lifted wheel carries
/// exactly 0, and that the roll moment the axles react equals the one the
/// body demands (from the state before the step) unless both axles are
/// saturated. Returns the steps with a wheel lifted, with the front inner,
/// with the rear inner lifted.
fn check_conservation(name: &str, p: &Params, cfg: &Config) -> [usize; 3] {
    let m = Model::<f64>::new(p, cfg).expect("valid vehicle");
    let c = Closed::of(p);
    let weight = c.mass * G_MPS2 * p.road.grade_rad.cos();
    let mut s = State::initial(&m);
    let mut o = StepOut::default();
    let mut counts = [0usize; 3];
    let mut worst: f64 = 0.0;
    for _ in 0..m.n_steps {
        let before = s;
        step(&m, &mut s, &mut o);
        let sum: f64 = o.fz.iter().sum();
        let e = (sum - weight).abs() / weight;
        worst = worst.max(e);
        assert!(
            e < 1e-9,
            "{name}: Σ F_z {sum} vs m g cos α {weight} at t = {}",
            o.t
        );
        assert!(o.fz.iter().all(|&f| f >= 0.0));
        let zero = o.fz.map(|f| f == 0.0);
        assert_eq!(o.lifted, zero.iter().any(|&z| z), "{name}: t = {}", o.t);
        counts[0] += o.lifted as usize;
        counts[1] += (zero[0] || zero[1]) as usize;
        counts[2] += (zero[2] || zero[3]) as usize;
        // The roll moment the body demands (the model's own law, written out).
        let b = &p.body;
        let demanded = (0..2)
            .map(|j| {
                (c.share[j] * c.centre[j] + 2.0 * c.mu * c.r0) * before.ay
                    + [b.roll_stiffness_front_nmprad, b.roll_stiffness_rear_nmprad][j] * before.roll
                    + [b.roll_damping_front_nmsprad, b.roll_damping_rear_nmsprad][j]
                        * before.roll_rate
            })
            .sum::<f64>();
        let reacted =
            0.5 * (o.fz[1] - o.fz[0]) * c.track[0] + 0.5 * (o.fz[3] - o.fz[2]) * c.track[1];
        let both = (zero[0] || zero[1]) && (zero[2] || zero[3]);
        if !both {
            assert!(
                (reacted - demanded).abs() < 1e-6 * weight,
                "{name}: roll moment reacted {reacted} vs demanded {demanded} at t = {}",
                o.t
            );
        }
    }
    println!(
        "{name}: worst |Σ F_z − m g cos α|/(m g cos α) = {worst:.2e} over {} steps; a wheel lifted in {} steps (front inner {}, rear inner {})",
        m.n_steps, counts[0], counts[1], counts[2]
    );
    counts
}

fn fishhook(cg_height: f64, grade: f64) -> (Params, Config) {
    let mut p = preset("suv").unwrap();
    p.vehicle.cg_height_m = cg_height;
    p.road.grade_rad = grade;
    p.maneuver.initial_speed_mps = 80.0 / 3.6;
    p.maneuver.duration_s = 6.0;
    // 0.15 rad road-wheel steer (the default 0.1 rad peaks at a_y 9.2 m/s²
    // on dry, short of lifting the SUV's inner wheels).
    p.maneuver.steer_amplitude_rad = 0.15;
    (p, Config::for_maneuver(ManeuverKind::Fishhook))
}

#[test]
fn loads_add_up_at_every_step_of_a_fishhook_that_lifts_wheels() {
    let (p, cfg) = fishhook(0.65, 0.0);
    let suv = check_conservation("suv fishhook 80 km/h", &p, &cfg);
    assert!(suv[0] > 50, "the SUV fishhook lifts a wheel: {suv:?}");
    let r = simulate::<f64>(&p, &cfg, &RunOptions::default());
    assert_eq!(r.get(Metric::LiftOff), 1.0);
    assert!((r.get(Metric::LiftOffTime) - suv[0] as f64 * p.sim.dt_s).abs() < 1e-9);
    // A taller body lifts longer and lifts both inner wheels at times; on a grade too.
    let (p, cfg) = fishhook(0.8, 0.0);
    let tall = check_conservation("suv, CG 0.8 m, fishhook 80 km/h", &p, &cfg);
    assert!(tall[0] > suv[0] && tall[1] > 0 && tall[2] > 0, "{tall:?}");
    let (p, cfg) = fishhook(0.8, 0.06);
    check_conservation("suv, CG 0.8 m, grade 0.06 rad, fishhook", &p, &cfg);
}

#[test]
fn pitch_at_rest_on_a_grade_balances_the_moments() {
    // At rest on a grade the body starts at the pitch where the pitch
    // stiffness balances m_s h_p' g sin α (nose up on the up-slope), and
    // the rear axle carries the static share plus the moment balance's
    // (m h_g g sin α − m_s g cos α h_p' θ)/L.
    let mut p = preset("suv").unwrap();
    p.road.grade_rad = 0.05;
    p.maneuver.initial_speed_mps = 0.0;
    p.maneuver.duration_s = 6.0;
    p.maneuver.throttle = 0.0;
    let cfg = Config::for_maneuver(ManeuverKind::Launch);
    let m = Model::<f64>::new(&p, &cfg).unwrap();
    let s = State::initial(&m);
    let c = Closed::of(&p);
    let v = &p.vehicle;
    let hs = (c.mass * v.cg_height_m - 4.0 * c.mu * c.r0) / c.ms;
    let arm = hs - p.body.pitch_centre_height_m;
    let net = p.body.pitch_stiffness_nmprad - c.ms * G_MPS2 * p.road.grade_rad.cos() * arm;
    let want = -c.ms * arm * G_MPS2 * p.road.grade_rad.sin() / net;
    println!(
        "at rest on 0.05 rad: pitch {:.5}° (closed form {:.5}°, nose up on the up-slope)",
        s.pitch.to_degrees(),
        want.to_degrees()
    );
    assert!((s.pitch / want - 1.0).abs() < 1e-12);
    let pitch = s.pitch;
    let mut s = s;
    let mut o = StepOut::default();
    step(&m, &mut s, &mut o);
    let rear = o.fz[2] + o.fz[3];
    let shift = (c.mass * G_MPS2 * p.road.grade_rad.sin() * v.cg_height_m
        - c.ms * G_MPS2 * p.road.grade_rad.cos() * arm * pitch)
        / c.wheelbase;
    let want_rear =
        c.mass * G_MPS2 * p.road.grade_rad.cos() * v.cg_to_front_m / c.wheelbase + shift;
    println!("rear axle load {rear:.2} N, moment balance {want_rear:.2} N");
    assert!(
        (rear / want_rear - 1.0).abs() < 1e-9,
        "{rear} vs {want_rear}"
    );
}

#[test]
fn roll_rings_at_its_natural_frequency_and_damping() {
    // A lateral pulse sets the body rolling; the free roll then rings at
    // ω_d = ω_n √(1 − ζ²), ω_n² = K'/I_φ, ζ = C_φ/(2 √(K' I_φ)) with
    // I_φ = I_xs + m_s h'², K' = K_φ − m_s g h'.
    let mut p = preset("suv").unwrap();
    p.body.roll_damping_front_nmsprad = 1500.0;
    p.body.roll_damping_rear_nmsprad = 1500.0;
    let c = Closed::of(&p);
    let inertia = p.body.roll_inertia_kgm2 + c.ms * c.arm * c.arm;
    let k_net = c.stiffness[0] + c.stiffness[1] - c.ms * G_MPS2 * c.arm;
    let wn = (k_net / inertia).sqrt();
    let zeta = 3000.0 / (2.0 * (k_net * inertia).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for dt in [0.001, 0.005] {
        p.sim.dt_s = dt;
        p.maneuver.initial_speed_mps = 0.0;
        p.maneuver.throttle = 0.0;
        p.maneuver.duration_s = 3.0;
        let cfg = Config::for_maneuver(ManeuverKind::Launch);
        let m = Model::<f64>::new(&p, &cfg).unwrap();
        let mut s = State::initial(&m);
        s.roll = 0.02;
        let mut o = StepOut::default();
        let mut crossings = Vec::new();
        let mut peaks = Vec::new();
        let (mut prev, mut prev_rate) = (s.roll, s.roll_rate);
        for k in 0..m.n_steps {
            step(&m, &mut s, &mut o);
            let t = (k + 1) as f64 * dt;
            if prev > 0.0 && s.roll <= 0.0 {
                crossings.push(t - dt * s.roll / (s.roll - prev));
            }
            if prev_rate > 0.0 && s.roll_rate <= 0.0 {
                peaks.push(s.roll);
            }
            (prev, prev_rate) = (s.roll, s.roll_rate);
        }
        let period = (crossings[2] - crossings[0]) / 2.0;
        let decrement = (peaks[0] / peaks[1]).ln();
        let want_decrement = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
        println!(
            "dt {} ms: roll period {:.4} s (closed form {:.4} s, ω_n dt = {:.4}); log decrement {:.4} (closed form {:.4})",
            dt * 1e3,
            period,
            2.0 * std::f64::consts::PI / wd,
            wn * dt,
            decrement,
            want_decrement
        );
        assert!((period * wd / (2.0 * std::f64::consts::PI) - 1.0).abs() < 0.01);
        // Backward Euler adds damping of about ω_n² dt/2 per second.
        let extra = wn * wn * dt / 2.0 * period;
        assert!(
            (decrement - want_decrement - extra).abs() < 0.2 * want_decrement,
            "{decrement} vs {want_decrement} + {extra}"
        );
    }
}

#[test]
fn a_suspension_too_soft_to_hold_the_body_is_rejected() {
    let mut p = preset("suv").unwrap();
    p.body.roll_stiffness_front_nmprad = 2000.0;
    p.body.roll_stiffness_rear_nmprad = 2000.0;
    let e = Model::<f64>::new(&p, &Config::default()).unwrap_err();
    println!("{e}");
    assert_eq!(e.path, "body.roll_stiffness_front_nmprad");
    assert!(e.expected.contains("m_s g h'"), "{e}");
    let r = simulate::<f64>(&p, &Config::default(), &RunOptions::default());
    assert_eq!(r.status, Status::Invalid);
}
