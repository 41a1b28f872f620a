//! The reference model against physics: closed forms, the linear single-track
//! model, friction limits, step-size convergence and the open-differential laws.
//! Each test prints its figures so a reader can see the margins.

use diffsweep_reference::*;

mod common;
use common::{scale_of, simulate_ok, wheel_torques_and_speeds};

fn suv() -> Params {
    preset("suv").unwrap()
}

/// Static loaded (free-rolling) radius of each wheel, UAB (13).
fn static_radii(p: &Params) -> [f64; 4] {
    let v = &p.vehicle;
    let l = v.cg_to_front_m + v.cg_to_rear_m;
    let cz = p.tire.radius_stiffness_base_npm
        + p.tire.radius_stiffness_per_pa * p.tire.inflation_pressure_pa;
    let ff = v.mass_kg * G_MPS2 * v.cg_to_rear_m / l / 2.0;
    let fr = v.mass_kg * G_MPS2 * v.cg_to_front_m / l / 2.0;
    [ff, ff, fr, fr].map(|f| p.tire.unloaded_radius_m - f / cz)
}

#[test]
fn coast_down_matches_closed_form() {
    let mut p = suv();
    p.maneuver.initial_speed_mps = 30.0;
    p.maneuver.duration_s = 60.0;
    let cfg = Config::for_maneuver(ManeuverKind::CoastDown);
    let r = simulate_ok(&p, &cfg, Some(100));
    let tr = r.trace.as_ref().unwrap();

    // m_eff v̇ = −(f m g + ½ρc_xA v²), m_eff including wheel and motor spin inertia.
    let radii = static_radii(&p);
    let d = diffsweep_reference::driveline::DrivelineModel::<f64>::new(&p, &Layout::default());
    let sum_c_over_r: f64 = (0..4).map(|i| d.c[i] / radii[i]).sum();
    let m_eff = p.vehicle.mass_kg
        + radii
            .iter()
            .map(|r| p.tire.wheel_inertia_kgm2 / (r * r))
            .sum::<f64>()
        + p.motor.rotor_inertia_kgm2 * sum_c_over_r * sum_c_over_r;
    let fr = p.vehicle.rolling_resistance * p.vehicle.mass_kg * G_MPS2;
    let k =
        0.5 * p.vehicle.air_density_kgpm3 * p.vehicle.drag_coefficient * p.vehicle.frontal_area_m2;
    let v0 = 30.0;
    let closed = |t: f64| {
        let c = (k / fr).sqrt();
        ((v0 * c).atan() - t * (k * fr).sqrt() / m_eff).tan() / c
    };
    let mut worst = 0.0f64;
    for i in 0..tr.rows() {
        let row = tr.row(i);
        let t = row[Channel::Time as usize] + p.sim.dt_s; // state is at the end of the step
        let v = row[Channel::Vx as usize];
        let err = (v / closed(t) - 1.0).abs();
        worst = worst.max(err);
    }
    println!(
        "coast-down 30 m/s, 60 s: m_eff = {m_eff:.1} kg (m = {} kg); final {:.4} m/s vs closed form {:.4} m/s; worst relative error {:.4} % (limit 0.5 %)",
        p.vehicle.mass_kg,
        r.get(Metric::FinalSpeed),
        closed(60.0),
        worst * 100.0
    );
    assert!(worst < 0.005, "worst relative error {worst}");
    // The speed really fell (so the comparison is not trivially of a constant).
    assert!(r.get(Metric::FinalSpeed) < 20.0);
}

#[test]
fn steady_turn_matches_linear_single_track() {
    let base = suv();
    let v = &base.vehicle;
    let l = v.cg_to_front_m + v.cg_to_rear_m;
    // Axle cornering stiffness at the static loads (the tires' K_y depends on load).
    let ky = |axle: usize, fz: f64| {
        let law = tire::TireAxleModel::<f64>::new(&base.tire_axle(axle));
        tire::cornering_stiffness(&law, &road::SurfaceCoef::of(Surface::Dry), fz)
    };
    let corner = |lever: f64| 0.5 * v.mass_kg * G_MPS2 * lever / l;
    let cf = 2.0 * ky(0, corner(v.cg_to_rear_m));
    let cr = 2.0 * ky(1, corner(v.cg_to_front_m));
    // Understeer gradient K = m/L (b/C_f − a/C_r) (rad per m/s²).
    let k_us = v.mass_kg / l * (v.cg_to_rear_m / cf - v.cg_to_front_m / cr);
    println!(
        "linear single-track: L = {l} m, K_us = {:.3e} rad/(m/s²)",
        k_us
    );
    for &(speed, radius) in &[(10.0, 60.0), (14.0, 100.0), (20.0, 250.0), (25.0, 320.0)] {
        let mut p = base;
        p.maneuver.initial_speed_mps = speed;
        p.maneuver.radius_m = radius;
        p.maneuver.duration_s = 25.0;
        let cfg = Config::for_maneuver(ManeuverKind::SteadyTurn);
        let r = simulate_ok(&p, &cfg, None);
        let ay = speed * speed / radius;
        assert!(ay <= 2.0 + 1e-9);
        let delta_lin = l / radius + k_us * ay;
        let yaw_lin = speed / radius;
        let gain_lin = (speed / l) / (1.0 + k_us * speed * speed / l);
        let delta = r.get(Metric::FinalSteer);
        let yaw = r.get(Metric::FinalYawRate);
        let speed_end = r.get(Metric::FinalSpeed);
        let e_delta = delta / delta_lin - 1.0;
        let e_yaw = yaw / yaw_lin - 1.0;
        let e_gain = (yaw / delta) / gain_lin - 1.0;
        println!(
            "v = {speed} m/s, R = {radius} m (a_y = {ay:.2} m/s²): steer {delta:.5} vs {delta_lin:.5} rad ({:+.2} %), yaw rate {yaw:.5} vs {yaw_lin:.5} rad/s ({:+.2} %), yaw-rate gain {:+.2} %, speed held at {speed_end:.3} m/s",
            e_delta * 100.0,
            e_yaw * 100.0,
            e_gain * 100.0
        );
        assert!(e_delta.abs() < 0.03, "steer angle off by {e_delta}");
        assert!(e_yaw.abs() < 0.03, "yaw rate off by {e_yaw}");
        assert!(e_gain.abs() < 0.03, "yaw-rate gain off by {e_gain}");
    }
}

#[test]
fn launch_never_exceeds_friction() {
    let cases = [
        (Surface::Dry, 1.0),
        (Surface::Dry, 0.6),
        (Surface::Wet, 1.0),
        (Surface::Snow, 1.0),
        (Surface::Ice, 1.0),
    ];
    for (surface, scale) in cases {
        for drive in [Drive::Awd, Drive::Fwd, Drive::Rwd] {
            let mut p = suv();
            p.road.mu_scale_left = scale;
            p.road.mu_scale_right = scale;
            let mut cfg = Config::for_maneuver(ManeuverKind::Launch);
            cfg.road = RoadSpec::Uniform { surface };
            cfg.layout.drive = drive;
            let r = simulate_ok(&p, &cfg, Some(1));
            let mu = surface.magic_formula().d * scale;
            let tr = r.trace.as_ref().unwrap();
            let peak = tr.column(Channel::Ax).into_iter().fold(f64::MIN, f64::max);
            let ratio = peak / (mu * G_MPS2);
            println!(
                "{surface} ×{scale} {drive}: peak a_x {peak:.3} m/s² = {ratio:.4} μg (limit 1.02)"
            );
            assert!(ratio <= 1.02, "{surface} {drive}: {ratio}");
            assert!(peak > 0.0);
        }
    }
}

#[test]
fn launch_on_dry_is_traction_limited_then_power_limited() {
    let p = suv();
    let cfg = Config::for_maneuver(ManeuverKind::Launch);
    let r = simulate_ok(&p, &cfg, Some(1));
    let tr = r.trace.as_ref().unwrap();
    let base_speed = p.motor.peak_power_w / p.motor.peak_torque_nm;
    // Early: the motor is at its torque limit and some axle is at its grip limit.
    let early = tr.row(500); // t = 0.5 s
    let grip_early = (0..4)
        .map(|i| early[Channel::GripFl as usize + i])
        .fold(0.0, f64::max);
    let tq_early = early[Channel::MotorTorque as usize];
    println!(
        "t = 0.5 s: motor {tq_early:.1} N·m (peak {}), max grip utilisation {grip_early:.3}, a_x {:.2} m/s²",
        p.motor.peak_torque_nm,
        early[Channel::Ax as usize]
    );
    // The motor could give its peak torque (constant-torque region), yet the
    // tires are at their grip limit: traction, not the motor, limits the launch.
    assert!(early[Channel::MotorSpeed as usize] < base_speed);
    assert!(
        grip_early > 0.95,
        "not traction-limited early: K = {grip_early}"
    );
    assert!(tq_early <= p.motor.peak_torque_nm);
    // Late: the motor is on its power hyperbola, the tires well inside their grip.
    let late = tr.row(tr.rows() - 1);
    let wm = late[Channel::MotorSpeed as usize];
    let power = late[Channel::MotorTorque as usize] * wm;
    let grip_late = (0..4)
        .map(|i| late[Channel::GripFl as usize + i])
        .fold(0.0, f64::max);
    let slip_late = (0..4)
        .map(|i| late[Channel::SlipFl as usize + i].abs())
        .fold(0.0, f64::max);
    println!(
        "t = 10 s: motor {wm:.0} rad/s (base {base_speed:.0}), power {:.1} kW (peak {:.1}), max grip utilisation {grip_late:.3}, max slip {slip_late:.4}",
        power / 1e3,
        p.motor.peak_power_w / 1e3
    );
    assert!(wm > base_speed);
    assert!((power / p.motor.peak_power_w - 1.0).abs() < 1e-9);
    assert!(grip_late < 0.7 && slip_late < 0.1);
}

/// The metrics a launch reports, for the convergence comparison.
const LAUNCH_METRICS: &[Metric] = &[
    Metric::FinalSpeed,
    Metric::Distance,
    Metric::TimeToSpeed,
    Metric::AvgAccel,
    Metric::PeakLongAccel,
    Metric::PeakTraction,
    Metric::PeakGripUtilization,
    Metric::TimeGripAboveThreshold,
    Metric::PeakWheelSlip,
    Metric::MotorWork,
    Metric::PeakMotorPower,
];

#[test]
fn launch_is_well_behaved_and_converges_in_dt() {
    for (name, road) in [
        (
            "dry",
            RoadSpec::Uniform {
                surface: Surface::Dry,
            },
        ),
        (
            "snow",
            RoadSpec::Uniform {
                surface: Surface::Snow,
            },
        ),
        (
            "split ice/dry",
            RoadSpec::Split {
                left: Surface::Ice,
                right: Surface::Dry,
            },
        ),
    ] {
        let mut cfg = Config::for_maneuver(ManeuverKind::Launch);
        cfg.road = road;
        let mut results = vec![];
        for dt in [1e-3, 5e-4] {
            let mut p = suv();
            p.sim.dt_s = dt;
            let r = simulate_ok(&p, &cfg, Some(1));
            let tr = r.trace.as_ref().unwrap();
            for row in 0..tr.rows() {
                // The SOC channel is NaN by design without a battery.
                assert!(
                    tr.row(row)
                        .iter()
                        .enumerate()
                        .all(|(c, x)| x.is_finite() || c == Channel::Soc as usize),
                    "{name} dt={dt}: non-finite trace row {row}"
                );
            }
            assert!(
                r.get(Metric::PeakWheelSlip) < 50.0,
                "{name}: slip unbounded"
            );
            results.push(r);
        }
        for &m in LAUNCH_METRICS {
            let (a, b) = (results[0].get(m), results[1].get(m));
            let rel = if a == b || (a.is_nan() && b.is_nan()) {
                0.0
            } else {
                (a - b).abs() / a.abs().max(b.abs())
            };
            println!(
                "{name}: {:<28} dt 1 ms {a:>12.5}  0.5 ms {b:>12.5}  Δ {:.3} %",
                METRICS[m as usize].name,
                rel * 100.0
            );
            // The peak slip is the traction control's first overshoot past
            // its limit, set by where the slip's rise (≈ 0.005 per 1 ms step
            // on dry) crosses the limit within a step: 2 %.
            let limit = if m == Metric::PeakWheelSlip {
                0.02
            } else {
                0.01
            };
            assert!(
                rel < limit,
                "{name}: {} changes by {:.3} % when dt is halved",
                METRICS[m as usize].name,
                rel * 100.0
            );
        }
    }
}

/// Check T_right = u·T_left on each axle, T_rear = u_c (u_r/u_f) T_front across
/// the center, the carrier kinematics and the power balance, at every step.
fn check_open_diff_laws(p: &Params, cfg: &Config, label: &str) {
    let r = simulate_ok(p, cfg, Some(1));
    let tr = r.trace.as_ref().unwrap();
    let d = &p.driveline;
    let mut worst_ratio = 0.0f64;
    let mut worst_kin = 0.0f64;
    for i in 0..tr.rows() {
        let (td, w) = wheel_torques_and_speeds(tr.row(i));
        let scale = scale_of(&td);
        // Axle differentials: T_R = u T_L.
        let e_front = (td[1] - d.front_torque_ratio * td[0]).abs() / scale;
        let e_rear = (td[3] - d.rear_torque_ratio * td[2]).abs() / scale;
        // Center: the axle input torques (T_L + T_R) / u_final split T_rear/T_front = u_c.
        let t_front_in = (td[0] + td[1]) / d.final_drive_front;
        let t_rear_in = (td[2] + td[3]) / d.final_drive_rear;
        let e_center = match cfg.layout.drive {
            Drive::Awd => (t_rear_in - d.center_torque_ratio * t_front_in).abs() / scale,
            Drive::Fwd | Drive::FrontPrimary => t_rear_in.abs() / scale,
            Drive::Rwd | Drive::RearPrimary => t_front_in.abs() / scale,
        };
        worst_ratio = worst_ratio.max(e_front).max(e_rear).max(e_center);
        // Carrier kinematics (UAB (35)–(36), (45)).
        let wcf = (w[0] + d.front_torque_ratio * w[1]) / (1.0 + d.front_torque_ratio);
        let wcr = (w[2] + d.rear_torque_ratio * w[3]) / (1.0 + d.rear_torque_ratio);
        let wm_kin = match cfg.layout.drive {
            Drive::Awd => {
                d.reduction_ratio
                    * (d.final_drive_front * wcf + d.center_torque_ratio * d.final_drive_rear * wcr)
                    / (1.0 + d.center_torque_ratio)
            }
            Drive::Fwd | Drive::FrontPrimary => d.reduction_ratio * d.final_drive_front * wcf,
            Drive::Rwd | Drive::RearPrimary => d.reduction_ratio * d.final_drive_rear * wcr,
        };
        if i + 1 < tr.rows() {
            // The trace's motor speed is that at the start of the step, i.e. the
            // previous row's wheel speeds.
            let next = tr.row(i + 1);
            let wm = next[Channel::MotorSpeed as usize];
            worst_kin = worst_kin.max((wm - wm_kin).abs() / wm.abs().max(1.0));
        }
    }
    println!(
        "{label}: worst torque-ratio residual {worst_ratio:.2e} (of the largest wheel torque), carrier kinematics {worst_kin:.2e}"
    );
    assert!(
        worst_ratio < 1e-9,
        "{label}: torque ratio violated by {worst_ratio}"
    );
    assert!(
        worst_kin < 1e-12,
        "{label}: kinematics violated by {worst_kin}"
    );
}

#[test]
fn open_differential_laws_hold_at_every_step() {
    let mut asym = suv();
    asym.driveline.center_torque_ratio = 1.6;
    asym.driveline.front_torque_ratio = 1.25;
    asym.driveline.rear_torque_ratio = 0.8;
    asym.driveline.final_drive_rear = 3.7;
    for (label, p) in [("symmetric", suv()), ("asymmetric", asym)] {
        for drive in [Drive::Awd, Drive::Fwd, Drive::Rwd] {
            let mut launch = Config::for_maneuver(ManeuverKind::Launch);
            launch.layout.drive = drive;
            launch.road = RoadSpec::Split {
                left: Surface::Ice,
                right: Surface::Dry,
            };
            check_open_diff_laws(&p, &launch, &format!("{label} {drive} split-μ launch"));
            let turn = Config::for_maneuver(ManeuverKind::Fishhook);
            let mut q = p;
            q.maneuver.initial_speed_mps = 20.0;
            let mut turn = turn;
            turn.layout.drive = drive;
            check_open_diff_laws(&q, &turn, &format!("{label} {drive} fishhook"));
        }
    }
}

#[test]
fn fishhook_on_dry_exceeds_half_grip_and_is_deterministic() {
    let mut p = suv();
    p.maneuver.initial_speed_mps = 80.0 / 3.6;
    let cfg = Config::for_maneuver(ManeuverKind::Fishhook);
    let a = simulate_ok(&p, &cfg, Some(10));
    let b = simulate_ok(&p, &cfg, Some(10));
    let k = a.get(Metric::PeakGripUtilization);
    println!(
        "fishhook 80 km/h dry: peak K {k:.3} (> 0.5), {:.2} s above 0.5, peak sideslip {:.2}°, peak a_y {:.2} m/s²",
        a.get(Metric::TimeGripAboveThreshold),
        a.get(Metric::PeakSideslip),
        a.get(Metric::PeakLatAccel)
    );
    assert!(k > 0.5);
    // Bit-identical run to run, metrics and trace.
    assert_eq!(a.metrics.map(f64::to_bits), b.metrics.map(f64::to_bits));
    let bits = |r: &VariantResult| {
        r.trace
            .as_ref()
            .map(|t| t.data.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
    };
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn invalid_parameters_are_rejected_with_field_and_range() {
    let cases: Vec<(&str, f64, &str)> = vec![
        ("vehicle.mass_kg", -1500.0, "[50, 100000] kg"),
        ("sim.dt_s", 0.0, "[0.00001, 0.01] s"),
        ("sim.dt_s", -0.001, "[0.00001, 0.01] s"),
        ("road.mu_scale_left", -0.1, "[0, 5]"),
        ("tire.cornering_stiffness_n_per_rad", f64::NAN, "N/rad"),
        ("vehicle.cg_height_m", -0.2, "[0, 5] m"),
        ("motor.peak_power_w", -1.0, "W"),
    ];
    for (path, value, range) in cases {
        let mut p = suv();
        p.set(path, value).unwrap();
        let err = p.validate().unwrap_err();
        let msg = err.to_string();
        println!("{path} = {value}: {msg}");
        assert_eq!(err.path, path);
        assert!(msg.contains(path) && msg.contains(range), "{msg}");
        let r = simulate::<f64>(&p, &Config::default(), &RunOptions::default());
        assert_eq!(r.status, Status::Invalid);
        assert!(r.metrics.iter().all(|m| m.is_nan()));
        assert!(r.message.unwrap().contains(path));
    }
    // Unknown paths are rejected with a hint.
    let mut p = suv();
    let e = p.set("vehicle.mass", 1.0).unwrap_err();
    assert!(e.contains("did you mean `vehicle.mass_kg`"), "{e}");
}

#[test]
fn batch_results_do_not_depend_on_thread_count() {
    let mut variants = vec![];
    for i in 0..24 {
        let mut p = suv();
        p.vehicle.mass_kg = 1800.0 + 25.0 * i as f64;
        p.maneuver.initial_speed_mps = 15.0 + i as f64 * 0.5;
        p.maneuver.duration_s = 3.0;
        let kind = [
            ManeuverKind::Fishhook,
            ManeuverKind::StepSteer,
            ManeuverKind::SineDwell,
        ][i % 3];
        variants.push(Variant {
            params: p,
            config: Config::for_maneuver(kind),
            options: RunOptions::default(),
        });
    }
    let one = simulate_batch_with_threads(&variants, 1);
    let two = simulate_batch_with_threads(&variants, 2);
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(a.metrics.map(f64::to_bits), b.metrics.map(f64::to_bits));
        assert_eq!(a.status, b.status);
    }
    assert!(one.iter().all(|r| r.status == Status::Ok));
}
