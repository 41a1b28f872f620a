//! Is a finished run physically plausible? A variant that ran to the end is
//! `ok` only if every rule of [`RULES`] holds for its metrics; otherwise it is
//! `implausible`, its metrics kept as computed (so they can be inspected) and
//! the broken rules, with their figures, in its message. Both backends apply
//! [`classify`] to their results, so CPU and GPU classify alike.
//! docs/model.md §9 gives each bound and its source.

use crate::config::{ManeuverKind, Powertrain};
use crate::metrics::{Metric, N_METRICS};
use crate::params::Params;
use crate::sim::{Model, State, Status, VariantResult};
use crate::stability::max_friction;
use crate::{Config, G_MPS2};

/// Drive cycle: largest relative difference between the distance covered and
/// the cycle's (−).
pub const CYCLE_DISTANCE_TOLERANCE: f64 = 0.03;
/// Drive cycle: largest RMS speed error (km/h). The EPA speed-trace tolerance
/// is ±2 mph (±3.2 km/h) within 1 s (40 CFR 86.115-78); S003's human-like PID
/// driver tracks to ≈ 2 km/h RMS; 5 km/h RMS means the vehicle did not drive
/// the cycle.
pub const CYCLE_RMS_ERROR_KMH: f64 = 5.0;
/// Peak accelerations may reach this multiple of μ_max g (−).
pub const ACCEL_FRICTION_MULTIPLE: f64 = 2.0;
/// Absolute allowance on the acceleration bound (m/s²), for μ_max → 0.
pub const ACCEL_ALLOWANCE_MPS2: f64 = 0.1;
/// Energy balance: the residual may be this fraction of the energy turned over.
pub const ENERGY_TOLERANCE: f64 = 0.02;
/// Energy balance: absolute allowance (J).
pub const ENERGY_ALLOWANCE_J: f64 = 1000.0;

/// What a rule sees of a finished variant.
pub struct Subject<'a> {
    pub params: &'a Params,
    pub config: &'a Config,
    pub model: &'a Model<f64>,
    pub metrics: &'a [f64; N_METRICS],
}

impl Subject<'_> {
    fn get(&self, m: Metric) -> f64 {
        self.metrics[m as usize]
    }
}

/// One plausibility rule.
pub struct Rule {
    pub name: &'static str,
    /// The bound and why.
    pub doc: &'static str,
    /// `Some(reason with figures)` when the rule is broken.
    pub check: fn(&Subject) -> Option<String>,
}

/// The rules, in the order they are reported.
pub static RULES: &[Rule] = &[
    Rule {
        name: "tracked_cycle",
        doc: "Drive cycle: the distance covered is within 3 % of the cycle's (times its repeats) and the RMS speed error is below 5 km/h.",
        check: tracked_cycle,
    },
    Rule {
        name: "acceleration_within_friction",
        doc: "Peak longitudinal and lateral accelerations stay below 2 μ_max g (+ g|sin α| longitudinally for the grade, + 0.1 m/s²), μ_max the largest friction coefficient on the road.",
        check: acceleration_within_friction,
    },
    Rule {
        name: "energy_balance",
        doc: "Prime-mover work = gear, brake, tire-slip, rolling, drag, grade and coupling energies + the change of kinetic energy (body translation and yaw; wheels and motor: their final speeds are not metrics, so a range from the final speed and the peak wheel slip), within 2 % of the energy turned over + 1 kJ. Combustion: one-sided (the clutch slip loss is not a metric), less the engine's largest kinetic energy ½ J_e Ω_max².",
        check: energy_balance,
    },
];

/// `x ≤ bound`, false for NaN: a metric that is NaN in a finished run breaks the rule.
fn within(x: f64, bound: f64) -> bool {
    x <= bound
}

fn tracked_cycle(s: &Subject) -> Option<String> {
    let cycle = match (s.config.maneuver, s.config.cycle) {
        (ManeuverKind::DriveCycle, Some(c)) => c,
        _ => return None,
    };
    let want = cycle.distance_m() * s.params.maneuver.cycle_repeats.round();
    let got = s.get(Metric::Distance);
    let rms = s.get(Metric::RmsSpeedError);
    let mut why = Vec::new();
    if !within((got - want).abs(), CYCLE_DISTANCE_TOLERANCE * want) {
        why.push(format!(
            "covered {got:.1} m of the cycle's {want:.1} m (more than {:.0} % off)",
            100.0 * CYCLE_DISTANCE_TOLERANCE
        ));
    }
    if !within(rms, CYCLE_RMS_ERROR_KMH) {
        why.push(format!(
            "RMS speed error {rms:.2} km/h above {CYCLE_RMS_ERROR_KMH} km/h"
        ));
    }
    (!why.is_empty()).then(|| why.join(", "))
}

fn acceleration_within_friction(s: &Subject) -> Option<String> {
    let mu = max_friction(s.params, s.config);
    let friction = ACCEL_FRICTION_MULTIPLE * mu * G_MPS2 + ACCEL_ALLOWANCE_MPS2;
    let grade = G_MPS2 * s.params.road.grade_rad.sin().abs();
    let mut why = Vec::new();
    for (metric, bound, what) in [
        (Metric::PeakLongAccel, friction + grade, "longitudinal"),
        (Metric::PeakLatAccel, friction, "lateral"),
    ] {
        let a = s.get(metric);
        if !within(a.abs(), bound) {
            why.push(format!(
                "peak {what} acceleration {a:.2} m/s² above {bound:.2} m/s² ({ACCEL_FRICTION_MULTIPLE} μ_max g, μ_max = {mu:.3})"
            ));
        }
    }
    (!why.is_empty()).then(|| why.join(", "))
}

/// Translational and yaw kinetic energy of the body at speed v and yaw rate r (J).
fn body_energy_j(m: &Model<f64>, v: f64, yaw_rate: f64) -> f64 {
    0.5 * (m.mass * v * v + m.yaw_inertia * yaw_rate * yaw_rate)
}

/// Kinetic energy of the wheels and the motor at wheel speeds ω (J), the
/// motor at Σ c_i ω_i (a compliant driveline's twist rate and spring energy
/// at the end are left to the tolerance).
fn spin_energy_j(m: &Model<f64>, omega: &[f64; 4]) -> f64 {
    let motor = m.driveline.motor_speed(omega);
    0.5 * (m.jw * omega.iter().map(|w| w * w).sum::<f64>() + m.driveline.jm * motor * motor)
}

/// The range of the wheels' and motor's kinetic energy at the end of the run
/// (J): the final wheel speeds are not metrics, but every wheel's slip stayed
/// within the peak slip κ_p, so ω_i r lies within κ_p·max(v, v_ε) of its
/// wheel-plane speed (v ± |ω_z|·(half track + max(a, b)) for the yaw), with
/// the rolling radius between its value under the whole weight and r_0.
fn final_spin_energy_range_j(s: &Subject) -> (f64, f64) {
    let m = s.model;
    let v = s.get(Metric::FinalSpeed);
    let yaw = s.get(Metric::FinalYawRate).abs();
    let kappa = s.get(Metric::PeakWheelSlip).abs();
    let arm = m.half_track[0].max(m.half_track[1]) + m.a.max(m.b);
    let slip = kappa * v.max(m.v_floor);
    let (v_lo, v_hi) = (v - yaw * arm - slip, v + yaw * arm + slip);
    let r_hi = m.r0;
    let r_lo = (m.r0 - m.mass * G_MPS2 / m.c_z).max(0.5 * m.r0);
    let (w_lo, w_hi) = if v_lo >= 0.0 {
        (v_lo / r_hi, v_hi / r_lo)
    } else {
        (0.0, v_hi.max(-v_lo) / r_lo)
    };
    (spin_energy_j(m, &[w_lo; 4]), spin_energy_j(m, &[w_hi; 4]))
}

/// The energy balance: prime-mover work less the sinks and the body's gain
/// of kinetic energy, plus the spin energy at the start (J); what the wheels and
/// motor hold at the end must account for it. Returns it with the energy turned
/// over (J).
pub fn energy_residual(s: &Subject) -> (f64, f64) {
    const J: f64 = 3.6e6;
    let m = s.model;
    let work = s.get(Metric::MotorWork);
    let sinks = [
        s.get(Metric::GearLoss) * J,
        s.get(Metric::BrakeEnergy) * J,
        s.get(Metric::TireSlipEnergy) * J,
        s.get(Metric::RollingEnergy) * J,
        s.get(Metric::DragEnergy) * J,
        s.get(Metric::GradeEnergy) * J,
        s.get(Metric::CouplingDissipation),
    ];
    let body0 = body_energy_j(m, m.v0, 0.0);
    let body1 = body_energy_j(m, s.get(Metric::FinalSpeed), s.get(Metric::FinalYawRate));
    let spin0 = spin_energy_j(m, &State::initial(m).omega);
    let left = work - sinks.iter().sum::<f64>() - (body1 - body0) + spin0;
    let turnover = work.abs() + sinks.iter().map(|x| x.abs()).sum::<f64>() + body0 + body1 + spin0;
    (left, turnover)
}

fn energy_balance(s: &Subject) -> Option<String> {
    let (left, turnover) = energy_residual(s);
    let (lo, hi) = final_spin_energy_range_j(s);
    let tol = ENERGY_TOLERANCE * turnover + ENERGY_ALLOWANCE_J;
    let (lo, hi) = if s.config.powertrain == Powertrain::Combustion {
        // The clutch's slip loss is not a metric, and the engine's own
        // kinetic energy (at most ½ J_e Ω_max²) is not counted.
        let pt = &s.model.pt;
        (
            lo - 0.5 * pt.e_inertia * pt.e_wmax * pt.e_wmax,
            f64::INFINITY,
        )
    } else {
        (lo, hi)
    };
    let ok = left >= lo - tol && left <= hi + tol;
    (!ok).then(|| {
        let off = if left < lo { left - lo } else { left - hi };
        format!(
            "energy balance off by {:.1} kJ, {:.2} % of the {:.1} kJ turned over (tolerance {:.0} %)",
            off / 1000.0,
            100.0 * off / turnover.max(1e-9),
            turnover / 1000.0,
            100.0 * ENERGY_TOLERANCE
        )
    })
}

/// The broken rules of a finished run, as `name: reason` strings.
pub fn violations(p: &Params, cfg: &Config, metrics: &[f64; N_METRICS]) -> Vec<String> {
    let Ok(model) = Model::<f64>::new(p, cfg) else {
        return Vec::new();
    };
    let s = Subject {
        params: p,
        config: cfg,
        model: &model,
        metrics,
    };
    RULES
        .iter()
        .filter_map(|r| (r.check)(&s).map(|why| format!("{}: {why}", r.name)))
        .collect()
}

/// Mark an `ok` result `implausible` if it breaks a rule (metrics kept).
pub fn classify(p: &Params, cfg: &Config, r: &mut VariantResult) {
    if r.status != Status::Ok {
        return;
    }
    let why = violations(p, cfg, &r.metrics);
    if !why.is_empty() {
        r.status = Status::Implausible;
        r.message = Some(format!("implausible: {}", why.join("; ")));
    }
}
