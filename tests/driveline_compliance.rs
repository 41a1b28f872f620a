//! The driveline's torsional compliance (`driveline.shaft_stiffness_nmprad`,
//! `driveline.shaft_damping_nmsprad`; docs/model.md §6): its mode against
//! the closed form of a damped oscillator, the rigid driveline as its stiff
//! limit, and launches without the traction control that converge as the
//! step halves. Each test prints its figures.

use diffsweep::reference::*;

mod common;
use common::simulate_ok;

/// `vehicle` with the layout preset `layout` applied: the parameters and the layout.
fn with_layout(vehicle: &str, layout: &str) -> (Params, Layout) {
    let mut p = preset(vehicle).unwrap();
    let lp = layout_preset(layout).unwrap();
    for (k, v) in lp.sets {
        p.set(k, *v).unwrap();
    }
    (p, lp.layout)
}

fn launch(p: &Params, layout: Layout, road: RoadSpec, trace: bool) -> VariantResult {
    let mut cfg = Config::for_maneuver(ManeuverKind::Launch);
    cfg.layout = layout;
    cfg.road = road;
    cfg.powertrain = Powertrain::Ideal;
    simulate_ok(p, &cfg, trace.then_some(1))
}

fn split() -> RoadSpec {
    RoadSpec::Split {
        left: Surface::Ice,
        right: Surface::Dry,
    }
}

/// The driveline's kinematic coefficients c_i (ω_m = Σ c_i ω_i); their sum
/// is the motor speed per wheel speed with all wheels turning together (the
/// referral of the wheel-side stiffness, docs/model.md §6).
fn kinematic_coefficients(p: &Params, layout: Layout) -> [f64; 4] {
    let mut cfg = Config::for_maneuver(ManeuverKind::Launch);
    cfg.layout = layout;
    Model::<f64>::new(p, &cfg).unwrap().driveline.c
}

/// Times (s) where `x` crosses zero downwards, by linear interpolation
/// between trace rows `dt` apart.
fn falling_zeros(x: &[f64], dt: f64) -> Vec<f64> {
    (1..x.len())
        .filter(|&i| x[i - 1] > 0.0 && x[i] <= 0.0)
        .map(|i| dt * ((i - 1) as f64 + x[i - 1] / (x[i - 1] - x[i])))
        .collect()
}

/// A torque step from rest: the motor shaft rings on the driveline's spring
/// and damper against wheels that the tires hold to the ground (at standstill
/// their slip damping, about 10³ N·m·s/rad at the motor shaft, is far above
/// the mode's √(K J) ≈ 1.3 N·m·s/rad, and the car's inertia at the motor shaft
/// is 260 times J). So the twist θ obeys J θ̈ + β θ̇ + K θ = T and its rate
/// ω_m − Σ c_i ω_i = T/(J ω_d) e^(−ζ ω_n t) sin(ω_d t). Period and first
/// swing within 1 % of the closed form at dt = 10 µs, decay per period within
/// 2 % (measured −1.0 %: backward Euler adds a damping ratio of about
/// ω_n dt/2 = 0.0007, −0.4 % per period, and the tires' slip damping in series
/// with the spring takes the rest).
#[test]
fn torsional_mode_matches_the_damped_oscillator() {
    let (mut p, layout) = with_layout("suv", "open");
    p.motor.rotor_inertia_kgm2 = 0.01;
    p.maneuver.throttle = 0.3;
    p.maneuver.pedal_rise_s = 0.0;
    p.maneuver.slip_limit = 0.0;
    p.maneuver.duration_s = 0.4;
    p.driveline.efficiency = 1.0;
    p.sim.dt_s = 1e-5;
    let c = kinematic_coefficients(&p, layout);
    let sc: f64 = c.iter().sum();
    let (k_w, beta_w) = (20_000.0, 20.0);
    p.driveline.shaft_stiffness_nmprad = k_w;
    p.driveline.shaft_damping_nmsprad = beta_w;
    let j = p.motor.rotor_inertia_kgm2;
    let torque = p.maneuver.throttle * p.motor.peak_torque_nm;
    let (k, beta) = (k_w / (sc * sc), beta_w / (sc * sc));
    let wn = (k / j).sqrt();
    let zeta = beta / (2.0 * (k * j).sqrt());
    let (sigma, wd) = (zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
    let period = 2.0 * std::f64::consts::PI / wd;
    let decay = (-sigma * period).exp();
    let t_peak = (wd / sigma).atan() / wd;
    let first_peak = torque / (j * wd) * (-sigma * t_peak).exp() * (wd * t_peak).sin();

    let r = launch(&p, layout, RoadSpec::default(), true);
    let tr = r.trace.as_ref().unwrap();
    let rate: Vec<f64> = (0..tr.rows())
        .map(|i| {
            let row = tr.row(i);
            let wheels: f64 = (0..4)
                .map(|k| c[k] * row[Channel::OmegaFl as usize + k])
                .sum();
            row[Channel::MotorSpeed as usize] - wheels
        })
        .collect();
    let zeros = falling_zeros(&rate, p.sim.dt_s);
    assert!(zeros.len() >= 4, "{} falling zero crossings", zeros.len());
    let measured_period = (zeros[3] - zeros[0]) / 3.0;
    // The largest value of the rate between two falling zeros.
    let peak_between = |a: f64, b: f64| {
        let (i0, i1) = ((a / p.sim.dt_s) as usize, (b / p.sim.dt_s) as usize);
        rate[i0..i1].iter().cloned().fold(f64::MIN, f64::max)
    };
    let first = peak_between(0.0, zeros[0]);
    let measured_decay = peak_between(zeros[0], zeros[1]) / first;
    println!(
        "K {k:.2} N·m/rad, β {beta:.4} N·m·s/rad, J {j} kg·m² at the motor shaft (ζ {zeta:.4}): \
         period {measured_period:.6} s (closed form {period:.6} s), decay per period \
         {measured_decay:.4} ({decay:.4}), first swing {first:.3} rad/s ({first_peak:.3} rad/s)"
    );
    assert!((measured_period / period - 1.0).abs() < 0.01);
    assert!((measured_decay / decay - 1.0).abs() < 0.02);
    assert!((first / first_peak - 1.0).abs() < 0.01);
}

/// A stiff driveline behaves as the rigid one: split-friction launches of
/// seed 002's car, open and Torsen axles, with and without the traction
/// control, metrics within 1 % (or the metric's tolerance) of rigid.
#[test]
fn stiff_compliance_is_the_rigid_driveline() {
    for layout_name in ["s002_open_open", "s002_torsen_torsen"] {
        for slip_limit in [0.0, 0.12] {
            let (mut p, layout) = with_layout("seed002", layout_name);
            p.maneuver.duration_s = 3.0;
            p.maneuver.slip_limit = slip_limit;
            let rigid = launch(&p, layout, split(), false);
            p.driveline.shaft_stiffness_nmprad = 5.0e7;
            p.driveline.shaft_damping_nmsprad = 2.0e4;
            let stiff = launch(&p, layout, split(), false);
            for m in [
                Metric::FinalSpeed,
                Metric::Distance,
                Metric::PeakTraction,
                Metric::PeakYawAccel,
                Metric::PeakWheelSlip,
                Metric::MotorWork,
            ] {
                let (a, b) = (rigid.get(m), stiff.get(m));
                println!(
                    "{layout_name}, slip limit {slip_limit}: {m:?} rigid {a:.4}, stiff {b:.4}"
                );
                let (abs, _) = METRICS[m as usize]
                    .tolerance
                    .bounds(p.sim.dt_s, rigid.get(Metric::Distance));
                assert!(
                    (a - b).abs() <= 0.01 * a.abs() + abs,
                    "{layout_name}, slip limit {slip_limit}: {m:?} rigid {a} vs stiff {b}"
                );
            }
        }
    }
}

/// The launches of the dt-convergence test: seed 002's car with open and
/// Torsen (TBR 3) axles on split friction, the SUV with open differentials
/// on split friction and on dry tarmac.
fn convergence_cases() -> Vec<(&'static str, &'static str, RoadSpec)> {
    vec![
        ("seed002", "s002_open_open", split()),
        ("seed002", "s002_torsen_torsen", split()),
        ("suv", "open", split()),
        ("suv", "open", RoadSpec::default()),
    ]
}

/// Without the traction control, on a compliant driveline (K_w 2·10⁴ N·m/rad,
/// β_w 500 N·m·s/rad at the wheels), 5 s launches converge as the step
/// halves: peak traction (its 50 ms smoothed peak), peak yaw acceleration and
/// final speed change by less than 2 % from dt = 1 ms to 0.5 ms.
#[test]
fn compliant_launches_converge_in_dt_without_traction_control() {
    for (vehicle, layout_name, road) in convergence_cases() {
        let at = |dt: f64| {
            let (mut p, layout) = with_layout(vehicle, layout_name);
            p.maneuver.duration_s = 5.0;
            p.maneuver.slip_limit = 0.0;
            p.driveline.shaft_stiffness_nmprad = 2.0e4;
            p.driveline.shaft_damping_nmsprad = 500.0;
            p.sim.dt_s = dt;
            launch(&p, layout, road.clone(), false)
        };
        let (coarse, fine) = (at(1e-3), at(5e-4));
        for m in [
            Metric::PeakTraction,
            Metric::PeakYawAccel,
            Metric::FinalSpeed,
        ] {
            let (a, b) = (coarse.get(m), fine.get(m));
            println!("{vehicle} {layout_name} {road:?}: {m:?} dt 1 ms {a:.4}, 0.5 ms {b:.4}");
            // Straight launches on one surface have no yaw: judge them by
            // the metric's own tolerance.
            let (abs, _) = METRICS[m as usize]
                .tolerance
                .bounds(5e-4, fine.get(Metric::Distance));
            assert!(
                (a - b).abs() <= 0.02 * b.abs() + abs,
                "{vehicle} {layout_name} {road:?}: {m:?} {a} at 1 ms vs {b} at 0.5 ms"
            );
        }
    }
}

/// Mean Σ F_x (N) over `from_s`–`to_s` of a traced launch (rows every `dt`).
fn mean_traction(r: &VariantResult, dt: f64, from_s: f64, to_s: f64) -> f64 {
    let tr = r.trace.as_ref().unwrap();
    let (i0, i1) = ((from_s / dt) as usize, (to_s / dt) as usize);
    let sum: f64 = (i0..i1)
        .map(|i| {
            (0..4)
                .map(|k| tr.row(i)[Channel::FxFl as usize + k])
                .sum::<f64>()
        })
        .sum();
    sum / (i1 - i0) as f64
}

/// Largest |Y| (m) of the centre of gravity over a traced run.
fn max_lateral_offset(r: &VariantResult) -> f64 {
    let tr = r.trace.as_ref().unwrap();
    (0..tr.rows())
        .map(|i| tr.row(i)[Channel::Y as usize].abs())
        .fold(0.0, f64::max)
}

/// Seed 002 case 2 as the paper ran it, without the traction control, with
/// a driver who holds the car on its start line (lane hold, 10 m preview;
/// the seed's car goes straight) and presses the pedal 40 %, rigid or
/// compliant. At full pedal a Torsen axle passes TBR/(1 + TBR) of its
/// 2.2 kN·m to the tarmac wheel, above its grip (≈ 3.8 kN at 0.28 m): the
/// front tarmac wheel spins, the front axle steers nothing and the car
/// yaws onto the ice. At 40 % the tarmac share stays within the grip for
/// TBR ≤ 5, and the ice wheels still spin up (the seed's case). Over 3–4 s
/// the open axles sustain 1410 N (the seed's figure) within 25 %, and the
/// Torsen axles at least 0.9 (1 + TBR)/2 times that for TBR 2, 3 and 5: each
/// tarmac wheel carries TBR times its ice partner's torque.
#[test]
fn seed002_case2_open_and_torsen_axles_sustain_the_seed_traction_without_traction_control() {
    for (k_w, beta_w) in [(0.0, 0.0), (2.0e4, 500.0)] {
        let mut open = 0.0;
        for (layout_name, tbr) in [
            ("s002_open_open", None),
            ("s002_torsen_torsen", Some(2.0)),
            ("s002_torsen_torsen", Some(3.0)),
            ("s002_torsen_torsen", Some(5.0)),
        ] {
            let (mut p, layout) = with_layout("seed002", layout_name);
            p.maneuver.duration_s = 4.0;
            p.maneuver.slip_limit = 0.0;
            p.maneuver.lane_preview_m = 10.0;
            p.maneuver.throttle = 0.4;
            p.driveline.shaft_stiffness_nmprad = k_w;
            p.driveline.shaft_damping_nmsprad = beta_w;
            if let Some(t) = tbr {
                p.diff.front_tbr = t;
                p.diff.rear_tbr = t;
            }
            let r = launch(&p, layout, split(), true);
            let sustained = mean_traction(&r, p.sim.dt_s, 3.0, 4.0);
            let offset = max_lateral_offset(&r);
            // On its split: the wheels 0.75 m either side of the line stay on their side.
            assert!(offset < 0.25, "{layout_name} {tbr:?}: |Y| up to {offset} m");
            match tbr {
                None => {
                    open = sustained;
                    println!(
                        "K_w {k_w}, β_w {beta_w}: open axles sustain {sustained:.0} N over 3–4 s (seed 002: 1410 N), \
                         peak {:.0} N, final speed {:.2} m/s, |Y| ≤ {offset:.3} m",
                        r.get(Metric::PeakTraction),
                        r.get(Metric::FinalSpeed)
                    );
                    assert!((sustained / 1410.0 - 1.0).abs() < 0.25);
                }
                Some(t) => {
                    let bound = 0.9 * (1.0 + t) / 2.0;
                    println!(
                        "K_w {k_w}, β_w {beta_w}: Torsen TBR {t} sustains {sustained:.0} N, {:.2}× open \
                         (at least 0.9 (1 + TBR)/2 = {bound:.2}), final speed {:.2} m/s, |Y| ≤ {offset:.3} m",
                        sustained / open,
                        r.get(Metric::FinalSpeed)
                    );
                    assert!(
                        sustained / open >= bound,
                        "TBR {t}: {} × open",
                        sustained / open
                    );
                }
            }
        }
    }
}
