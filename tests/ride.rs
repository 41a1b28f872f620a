//! Ride (docs/model.md §2, "Road profile" and "Ride"): the rough road
//! profiles against ISO 8608 (each side's height variance, the slope spectrum
//! expected over seeds, the two sides independent, the slope the derivative
//! of the height), and the quarter cars coupled to the body: the heave's
//! response to a sine road against the two-mass quarter car's closed-form
//! transmissibility, the steady roll and load transfer on compliant tires
//! against their closed form, and the body rolling on a rough road but not on
//! one that is the same under both sides. The closed forms are written here
//! from the parameters. Each test prints its figures.

use diffsweep_reference::config::RoadSpec;
use diffsweep_reference::road::{
    roughness_bands, RoadModel, ROUGH_BANDS, ROUGH_LOWEST_CPM, ROUGH_REFERENCE_CPM,
};
use diffsweep_reference::*;
use std::f64::consts::PI;

#[path = "common/body_closed.rs"]
mod body_closed;
use body_closed::{steady_turn, Closed};

/// ISO 8608 class C's G_d(n₀) (m³).
const CLASS_C_M3: f64 = 256e-6;

/// The top of the roughness's band (cycles/m).
fn highest_cpm() -> f64 {
    ROUGH_LOWEST_CPM * (1u64 << ROUGH_BANDS) as f64
}

/// ISO 8608's height variance over the band, ∫ G_d(n) dn (m²).
fn iso_height_variance(g0: f64) -> f64 {
    g0 * ROUGH_REFERENCE_CPM.powi(2) * (1.0 / ROUGH_LOWEST_CPM - 1.0 / highest_cpm())
}

/// ISO 8608's slope variance over the band, ∫ (2πn)² G_d(n) dn (−).
fn iso_slope_variance(g0: f64) -> f64 {
    g0 * ROUGH_REFERENCE_CPM.powi(2) * 4.0 * PI * PI * (highest_cpm() - ROUGH_LOWEST_CPM)
}

fn rough_road(seed: f64, roughness: f64) -> RoadModel<f64> {
    let mut p = preset("suv").unwrap();
    p.road.roughness_m3 = roughness;
    p.road.profile_seed = seed;
    RoadModel::new(
        &RoadSpec::Uniform {
            surface: Surface::Dry,
        },
        &p,
    )
}

#[test]
fn rough_profiles_follow_iso_8608_and_the_sides_are_independent() {
    let want = iso_height_variance(CLASS_C_M3);
    let (dx, n) = (0.05, 400_000); // 20 km
    for seed in [1.0, 2.0, 3.0, 4.0] {
        let road = rough_road(seed, CLASS_C_M3);
        let at = &road;
        let sample = |side: usize| (0..n).map(move |k| at.height_at(k as f64 * dx, side).0);
        let (left, right): (Vec<f64>, Vec<f64>) = (sample(0).collect(), sample(1).collect());
        let var = |q: &[f64]| q.iter().map(|x| x * x).sum::<f64>() / q.len() as f64;
        let cov = left.iter().zip(&right).map(|(a, b)| a * b).sum::<f64>() / n as f64;
        let rho = cov / (var(&left) * var(&right)).sqrt();
        for (side, q) in [("left", &left), ("right", &right)] {
            let e = var(q) / want - 1.0;
            println!(
                "seed {seed}, {side}: height variance over 20 km {:.4e} m² vs ISO 8608 class C's {want:.4e} ({:+.2} %, limit 3 %)",
                var(q),
                e * 100.0
            );
            assert!(e.abs() < 0.03, "seed {seed} {side}: {} vs {want}", var(q));
        }
        println!("seed {seed}: left/right correlation over 20 km {rho:+.4} (limit ±0.05)");
        assert!(rho.abs() < 0.05, "seed {seed}: correlation {rho}");
        // The slope is the height's derivative (central difference, h = 1 mm).
        for x in [0.0, 13.7, 250.3, 4321.0] {
            for side in 0..2 {
                let h = 1e-3;
                let fd =
                    (road.height_at(x + h, side).0 - road.height_at(x - h, side).0) / (2.0 * h);
                let dq = road.height_at(x, side).1;
                assert!(
                    (fd - dq).abs() < 1e-5 * (1.0 + dq.abs()),
                    "slope at {x}: {dq} vs {fd}"
                );
            }
        }
        // The same seed gives the same road; another seed another.
        let again = rough_road(seed, CLASS_C_M3);
        let other = rough_road(seed + 0.5, CLASS_C_M3);
        let mut differs: f64 = 0.0;
        for k in (0..n).step_by(997) {
            let x = k as f64 * dx;
            assert_eq!(again.height_at(x, 0).0.to_bits(), left[k].to_bits());
            differs = differs.max((other.height_at(x, 0).0 - left[k]).abs());
        }
        assert!(differs > want.sqrt(), "seed {seed} + 0.5: the same road");
    }
    // Over seeds: the height variance is ISO's in every realisation; the slope
    // variance (each band's frequency drawn with density ∝ G_d) on average.
    let (mut slope, mut count) = (0.0, 0.0);
    for seed in 0..500 {
        for side in 0..2 {
            let bands = roughness_bands(CLASS_C_M3, seed as f64, side);
            let height: f64 = bands.iter().map(|b| 0.5 * b.amplitude_m.powi(2)).sum();
            assert!((height / want - 1.0).abs() < 1e-12, "{height} vs {want}");
            slope += bands
                .iter()
                .map(|b| 0.5 * (b.amplitude_m * b.wave_number_radpm).powi(2))
                .sum::<f64>();
            count += 1.0;
        }
    }
    let (got, want) = (slope / count, iso_slope_variance(CLASS_C_M3));
    let e = got / want - 1.0;
    println!(
        "slope variance over 1000 realisations {got:.4e} vs ISO 8608 class C's {want:.4e} ({:+.2} %, limit 5 %)",
        e * 100.0
    );
    assert!(e.abs() < 0.05, "slope variance {got} vs {want}");
}

/// The SUV on quarter cars at constant speed `v` straight ahead, for
/// `duration` s, with the road given by `road` (its parameters on `p.road`).
fn straight_run(v: f64, duration: f64, road: impl Fn(&mut Params)) -> (Params, Config) {
    let mut p = preset("suv").unwrap();
    p.maneuver.initial_speed_mps = v;
    p.maneuver.duration_s = duration;
    p.maneuver.steer_amplitude_rad = 0.0;
    road(&mut p);
    let mut cfg = Config::for_maneuver(ManeuverKind::StepSteer);
    cfg.vertical = Vertical::QuarterCar;
    (p, cfg)
}

/// A complex number (re, im) and the few operations the closed form needs.
#[derive(Clone, Copy)]
struct C(f64, f64);

impl C {
    fn times(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn over(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn minus(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
}

/// The two-mass quarter car's response to a road q = Q e^{iωt}: body and
/// wheel amplitudes per road amplitude, from
/// m_1 z̈ = k_s (z_u − z) + c_s (ż_u − ż),
/// m_u z̈_u = −k_s (z_u − z) − c_s (ż_u − ż) + k_t (q − z_u) + c_t (q̇ − ż_u).
fn quarter_car_transmissibility(m1: f64, p: &Params, omega: f64) -> (f64, f64) {
    let s = &p.suspension;
    let (ks, cs, kt, ct, mu) = (
        s.spring_npm,
        s.damper_nspm,
        s.tire_stiffness_npm,
        s.tire_damping_nspm,
        s.unsprung_mass_kg,
    );
    let w2 = omega * omega;
    let a11 = C(ks - w2 * m1, omega * cs);
    let a12 = C(-ks, -omega * cs);
    let a22 = C(ks + kt - w2 * mu, omega * (cs + ct));
    let road = C(kt, omega * ct);
    let det = a11.times(a22).minus(a12.times(a12));
    let body = C(0.0, 0.0).minus(a12.times(road)).over(det);
    let wheel = a11.times(road).over(det);
    (body.abs(), wheel.abs())
}

/// Amplitude of the component of `x` (sampled every `dt` s) at `omega`
/// rad/s, over the whole record (a whole number of periods).
fn amplitude_at(x: &[f64], dt: f64, omega: f64) -> f64 {
    let (mut c, mut s) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let ph = omega * k as f64 * dt;
        c += v * ph.cos();
        s += v * ph.sin();
    }
    2.0 * c.hypot(s) / x.len() as f64
}

#[test]
fn heave_on_a_sine_road_follows_the_quarter_car_closed_form() {
    // Front and rear axles equally loaded and a whole number of wavelengths
    // in the wheelbase: all four corners see the same road, so the body only
    // heaves and each corner is the two-mass quarter car with a quarter of
    // the sprung mass.
    let amp = 0.005;
    for (v, per_wheelbase) in [(4.0, 1.0), (8.0, 1.0), (16.0, 1.0), (8.7, 4.0)] {
        let (mut p, cfg) = straight_run(v, 8.0, |p| p.road.wave_amplitude_m = amp);
        let l = p.vehicle.cg_to_front_m + p.vehicle.cg_to_rear_m;
        p.vehicle.cg_to_front_m = 0.5 * l;
        p.vehicle.cg_to_rear_m = 0.5 * l;
        p.road.wave_length_m = l / per_wheelbase;
        let m = Model::<f64>::new(&p, &cfg).expect("valid vehicle");
        let omega = 2.0 * PI * v / p.road.wave_length_m;
        let dt = p.sim.dt_s;
        // The last whole periods after 4 s.
        let period_steps = (2.0 * PI / omega / dt).round() as usize;
        let keep = period_steps * ((4.0 / (period_steps as f64 * dt)) as usize);
        let mut s = State::initial(&m);
        let mut o = StepOut::default();
        let (mut heave, mut wheel) = (Vec::new(), Vec::new());
        for k in 0..m.n_steps as usize {
            step(&m, &mut s, &mut o);
            if k >= m.n_steps as usize - keep {
                heave.push(s.heave);
                wheel.push(s.zu[0]);
            }
        }
        // The sampled record's own frequency: v is held, not exact.
        let omega = 2.0 * PI * s.vx / p.road.wave_length_m;
        let c = Closed::of(&p);
        let (body_want, wheel_want) = quarter_car_transmissibility(0.25 * c.ms, &p, omega);
        let body_got = amplitude_at(&heave, dt, omega) / amp;
        let wheel_got = amplitude_at(&wheel, dt, omega) / amp;
        let eb = body_got / body_want - 1.0;
        let ew = wheel_got / wheel_want - 1.0;
        println!(
            "{v} m/s over λ = {:.3} m ({:.2} Hz): body |z/q| {body_got:.4} vs closed form {body_want:.4} ({:+.2} %), wheel |z_u/q| {wheel_got:.4} vs {wheel_want:.4} ({:+.2} %) (limit 3 %)",
            p.road.wave_length_m,
            omega / (2.0 * PI),
            eb * 100.0,
            ew * 100.0
        );
        assert!(eb.abs() < 0.03, "{v} m/s: body {body_got} vs {body_want}");
        assert!(
            ew.abs() < 0.03,
            "{v} m/s: wheel {wheel_got} vs {wheel_want}"
        );
    }
}

#[test]
fn steady_roll_on_compliant_tires_matches_its_closed_form() {
    let mut soft = preset("suv").unwrap();
    soft.suspension.tire_stiffness_npm = 120000.0;
    for (name, p) in [("suv", preset("suv").unwrap()), ("suv, k_t 120 kN/m", soft)] {
        let c = Closed::of(&p);
        let kt = p.suspension.tire_stiffness_npm;
        for ay in [2.0, 4.0, 6.0] {
            let (roll, lat, dz) = steady_turn(&p, ay, Vertical::QuarterCar);
            let (want, transfer) = c.on_tires(kt, lat);
            let rigid = c.roll_gradient() * lat;
            let e = roll / want - 1.0;
            println!(
                "{name}: a_y {lat:.3} m/s²: roll {:.4}° simulated, {:.4}° closed form on tires ({:+.3} %, limit 3 %; {:.4}° on rigid corners)",
                roll.to_degrees(),
                want.to_degrees(),
                e * 100.0,
                rigid.to_degrees()
            );
            assert!(e.abs() < 0.03, "{name}: roll {roll} vs {want}");
            for (j, (&got, &want)) in dz.iter().zip(&transfer).enumerate() {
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

/// The body roll (rad) every step of a run, and the mean of Σ R_z over
/// m g (−).
fn roll_history(p: &Params, cfg: &Config) -> (Vec<f64>, f64) {
    let m = Model::<f64>::new(p, cfg).expect("valid vehicle");
    let mut s = State::initial(&m);
    let mut o = StepOut::default();
    let (mut roll, mut load) = (Vec::new(), 0.0);
    for _ in 0..m.n_steps {
        step(&m, &mut s, &mut o);
        roll.push(s.roll);
        load += o.fz.iter().sum::<f64>();
    }
    let weight = Closed::of(p).mass * G_MPS2;
    (roll, load / m.n_steps as f64 / weight)
}

#[test]
fn a_rough_road_rolls_the_body_and_one_the_same_under_both_sides_does_not() {
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let (p, cfg) = straight_run(20.0, 10.0, |p| {
        p.road.wave_amplitude_m = 0.01;
        p.road.wave_length_m = 7.0;
    });
    let (same, load) = roll_history(&p, &cfg);
    let worst = same.iter().fold(0.0f64, |a, r| a.max(r.abs()));
    println!(
        "sine road under both sides: largest |roll| {worst:.2e} rad, mean Σ R_z / m g {load:.5}"
    );
    assert!(
        worst < 1e-9,
        "roll {worst} on a road the same under both sides"
    );
    assert!((load - 1.0).abs() < 0.005);
    let mut runs = Vec::new();
    for seed in [1.0, 2.0, 3.0] {
        let (p, cfg) = straight_run(20.0, 10.0, |p| {
            p.road.roughness_m3 = CLASS_C_M3;
            p.road.profile_seed = seed;
        });
        let (roll, load) = roll_history(&p, &cfg);
        let r = rms(&roll[1000..]);
        println!(
            "class C, seed {seed}: roll rms {:.3}°, mean Σ R_z / m g {load:.5}",
            r.to_degrees()
        );
        assert!(r > 0.05f64.to_radians(), "seed {seed}: roll rms {r}");
        assert!((load - 1.0).abs() < 0.005, "seed {seed}: mean load {load}");
        runs.push(roll);
    }
    assert!(
        runs[0] != runs[1] && runs[1] != runs[2],
        "the seeds gave the same road"
    );
}
