//! The per-variant metrics, defined once.
//!
//! Kernel name: `metrics` (the CPU accumulator is `crate::accumulate`,
//! shaders/metrics.wgsl its WGSL twin). The table [`METRICS`] holds one row
//! per metric, and everything else about a metric derives from its row:
//!
//! | column | what it says | used by |
//! |---|---|---|
//! | `name` | column name, unit in it | Parquet, `compare`, the M_* indices of the shaders |
//! | `unit` | SI unit (kWh for energies) | Parquet metadata, docs |
//! | `reduction` | [`Reduction`]: how the per-step signal is reduced over the run | the accumulators (CPU and WGSL loop over it) |
//! | `finish` | [`Finish`] (and `of`, its source metric): what is applied to the reduced value at the end | the accumulators' finish |
//! | `defined` | [`NanRule`]: when the metric is defined; NaN otherwise | the accumulators' finish |
//! | `goal` | [`Goal`]: higher or lower is better, or neither | `compare` (best group, P(best), the pairwise verdict) |
//! | `tolerance` | [`Tolerance`]: the GPU agreement tolerance (absolute part in the metric's unit, relative part, rule) | `tests/gpu_agreement.rs` |
//!
//! The per-step signal of each metric is the one thing a row cannot say: it
//! is listed once in `accumulate::sample` (Rust) and once in `metrics_sample`
//! (shaders/metrics.wgsl). A new metric is a row here plus those two lines.
//! An `Integral` in kWh integrates a power in W, converted per step
//! ([`MetricDef::step_scale`], [`KWH_PER_J`]).

/// J → kWh.
pub const KWH_PER_J: f64 = 1.0 / 3.6e6;

/// Time constant of the first-order filter of a `SmoothedPeak` (s): a
/// traction peak must last tens of milliseconds to count, as a tire force
/// must to move the vehicle; a 50 ms filter passes the launch's rise (a few
/// hundred ms) and rejects one-step spikes and the traction control's
/// ≈ 25 Hz ripple (docs/model.md §"Metrics").
pub const SMOOTHING_TIME_S: f64 = 0.05;

crate::vocabulary! {
    /// How a metric's per-step signal is reduced over the run.
    Reduction as "reduction" {
        /// Maximum over time (of the absolute value where the doc says |·|); starts at 0.
        Peak = "peak",
        /// Value at the last step.
        Final = "final",
        /// Integral over time: Σ signal · dt ([`MetricDef::step_scale`] for kWh).
        Integral = "integral",
        /// Time during which the condition (signal > 0) holds: Σ dt.
        TimeAbove = "time_above",
        /// End of the first step at which the condition holds (NaN if never).
        FirstTime = "first_time",
        /// Whether the condition ever held (0 or 1).
        Flag = "flag",
        /// Minimum over time.
        Min = "min",
        /// Number of steps at which the condition (an event) holds.
        Count = "count",
        /// Maximum over time of the signal low-passed by a first-order filter with the
        /// time constant [`SMOOTHING_TIME_S`] (exact for a signal held over each step):
        /// a peak that lasts, which a one-step spike cannot set; starts at 0.
        SmoothedPeak = "smoothed_peak",
    }
}

crate::vocabulary! {
    /// What is applied to a metric's reduced value at the end of the run.
    Finish as "finish" {
        /// Nothing: the reduced value is the metric.
        Keep = "keep",
        /// Square root: a squared distance (reduced without a root per step) becomes a distance.
        Sqrt = "sqrt",
        /// The peak sideslip: the reduced peak of |v_y|/v_x (forward) becomes atan(·), the
        /// larger of it and the peak |β| while pointing backwards, in degrees.
        SideslipDeg = "sideslip_deg",
        /// 100 · (the metric `of`) / (distance in km); NaN without distance.
        Per100Km = "per_100km",
        /// As `Per100Km` of a fuel mass turned into litres by the fuel density.
        LitresPer100Km = "litres_per_100km",
        /// √(∫ e² dt / duration) · 3.6: an RMS speed in km/h from the integral of a squared speed (m²/s).
        RmsKmh = "rms_kmh",
    }
}

crate::vocabulary! {
    /// When a metric is defined; where the rule fails, the metric is NaN.
    NanRule as "NaN rule" {
        /// Always defined (a `FirstTime` metric is still NaN when its condition never held).
        Always = "always",
        /// Needs a battery (electric or series-hybrid powertrain).
        Battery = "battery",
        /// Series hybrid only.
        SeriesHybrid = "series_hybrid",
        /// Needs an engine (series hybrid or combustion).
        Engine = "engine",
        /// Needs the `drive_cycle` maneuver.
        DriveCycle = "drive_cycle",
    }
}

crate::vocabulary! {
    /// Which direction of a metric is better (`compare`).
    Goal as "goal" {
        /// Higher is better.
        Higher = "higher",
        /// Lower is better.
        Lower = "lower",
        /// Neither in general (depends on the maneuver): `compare` marks no best.
        Neither = "none",
    }
}

/// The relative part of most agreement tolerances.
pub const AGREEMENT_RTOL: f64 = 2e-3;
/// 10 J in kWh: the absolute agreement tolerance of the energy metrics (as `motor_work_j`).
pub const ENERGY_ATOL_KWH: f64 = 10.0 / 3.6e6;
/// 1 mg: the absolute agreement tolerance of the fuel mass.
pub const FUEL_ATOL_KG: f64 = 1e-6;

/// How a [`Tolerance`]'s absolute part is formed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ToleranceRule {
    /// `atol` in the metric's unit.
    Fixed,
    /// A time built on a threshold, which may shift by a few steps when the
    /// signal grazes it: `atol` is in steps (`atol · dt`).
    Steps,
    /// A flag or a count: equal (atol = rtol = 0).
    Exact,
    /// A position, an integrated sum of many f32 increments whose spacing
    /// grows with it: `atol + per_m · distance`.
    GrowsWithDistance { per_m: f64 },
    /// A per-100-km figure: `atol` plus the absolute tolerance of the
    /// integral it is made of, per distance: `atol + 100 · integral_atol / km`.
    Per100Km { integral_atol: f64 },
}

/// The GPU agreement tolerance of a metric: |gpu − ref| ≤ atol + rtol·|ref|,
/// the absolute part formed by its [`ToleranceRule`] (`tests/gpu_agreement.rs`
/// says why these values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    pub atol: f64,
    pub rtol: f64,
    pub rule: ToleranceRule,
}

impl Tolerance {
    /// `atol` in the metric's unit plus [`AGREEMENT_RTOL`].
    pub const fn abs(atol: f64) -> Self {
        Tolerance {
            atol,
            rtol: AGREEMENT_RTOL,
            rule: ToleranceRule::Fixed,
        }
    }
    /// Threshold times: 3 steps plus 2 %.
    pub const TIME: Self = Tolerance {
        atol: 3.0,
        rtol: 2e-2,
        rule: ToleranceRule::Steps,
    };
    /// Flags and counts: exact.
    pub const EXACT: Self = Tolerance {
        atol: 0.0,
        rtol: 0.0,
        rule: ToleranceRule::Exact,
    };
    /// Positions: 1 mm plus 1e-4 of the distance travelled, plus [`AGREEMENT_RTOL`].
    pub const POSITION: Self = Tolerance {
        atol: 1e-3,
        rtol: AGREEMENT_RTOL,
        rule: ToleranceRule::GrowsWithDistance { per_m: 1e-4 },
    };
    /// Per 100 km: 1e-3 plus `integral_atol` (in the integral's unit) per
    /// distance, plus [`AGREEMENT_RTOL`].
    pub const fn per_100km(integral_atol: f64) -> Self {
        Tolerance {
            atol: 1e-3,
            rtol: AGREEMENT_RTOL,
            rule: ToleranceRule::Per100Km { integral_atol },
        }
    }
    /// (atol, rtol) for a run of step `dt_s` that travelled `distance_m`
    /// (the reference's `distance_m`).
    pub fn bounds(&self, dt_s: f64, distance_m: f64) -> (f64, f64) {
        let atol = match self.rule {
            ToleranceRule::Fixed => self.atol,
            ToleranceRule::Steps => self.atol * dt_s,
            ToleranceRule::Exact => return (0.0, 0.0),
            ToleranceRule::GrowsWithDistance { per_m } => self.atol + per_m * distance_m,
            ToleranceRule::Per100Km { integral_atol } => {
                let km = (distance_m / 1000.0).max(1e-9);
                self.atol + 100.0 * integral_atol / km
            }
        };
        (atol, self.rtol)
    }
}

/// One row of the metric table (the columns are described in the module doc).
#[derive(Clone, Copy, Debug)]
pub struct MetricDef {
    pub name: &'static str,
    pub unit: &'static str,
    pub reduction: Reduction,
    pub finish: Finish,
    /// The metric a `Per100Km` or `LitresPer100Km` finish divides by the distance.
    pub of: Option<Metric>,
    pub defined: NanRule,
    pub goal: Goal,
    pub tolerance: Tolerance,
    pub doc: &'static str,
}

impl MetricDef {
    /// Factor on `signal · dt` per step: [`KWH_PER_J`] for an `Integral` in kWh
    /// (the signal is a power in W), 1 otherwise.
    pub fn step_scale(&self) -> f64 {
        if self.reduction == Reduction::Integral && self.unit == "kWh" {
            KWH_PER_J
        } else {
            1.0
        }
    }
}

impl Reduction {
    /// The reduced value before the first step. `Min` starts at f32::MAX (a
    /// value above any metric's that both f32 and WGSL hold exactly);
    /// `FirstTime` at -1 ("never": the times it records are positive).
    pub fn initial(self) -> f64 {
        match self {
            Reduction::Min => f32::MAX as f64,
            Reduction::FirstTime => -1.0,
            _ => 0.0,
        }
    }
}

macro_rules! metrics {
    ($( $(#[doc = $doc:expr])+ $variant:ident = $name:literal, $unit:literal, $red:ident,
        $fin:ident $(($of:ident))?, $nan:ident, $goal:ident, $tol:expr; )*) => {
        /// Index of each metric in [`crate::VariantResult::metrics`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(usize)]
        pub enum Metric { $( $(#[doc = $doc])+ $variant, )* }
        /// The metric table, in [`Metric`] order.
        pub static METRICS: &[MetricDef] = &[
            $( MetricDef {
                name: $name,
                unit: $unit,
                reduction: Reduction::$red,
                finish: Finish::$fin,
                of: [$(Some(Metric::$of),)? None][0],
                defined: NanRule::$nan,
                goal: Goal::$goal,
                tolerance: $tol,
                doc: concat!($($doc),+),
            }, )*
        ];
        /// Number of metrics.
        pub const N_METRICS: usize = Metric::ALL.len();
        impl Metric {
            /// Every metric, in table order.
            pub const ALL: [Metric; [$(Metric::$variant),*].len()] = [$(Metric::$variant),*];
        }
        /// Each metric's reduction, in [`Metric`] order (a constant, so the
        /// accumulator's reduction of a metric folds to its one case).
        pub const REDUCTIONS: [Reduction; N_METRICS] = [$(Reduction::$red),*];
    };
}

// Columns: name, unit, reduction, finish (of), defined, goal, agreement tolerance.
metrics! {
    /// Speed over ground at the end of the run.
    FinalSpeed = "final_speed_mps", "m/s", Final, Keep, Always, Higher, Tolerance::abs(1e-3);
    /// Distance travelled by the centre of gravity.
    Distance = "distance_m", "m", Integral, Keep, Always, Higher, Tolerance::abs(1e-3);
    /// First time the speed reaches `maneuver.target_speed_mps` (NaN if never).
    TimeToSpeed = "time_to_speed_s", "s", FirstTime, Keep, Always, Lower, Tolerance::TIME;
    /// (final speed − initial speed) / duration.
    AvgAccel = "avg_accel_mps2", "m/s²", Final, Keep, Always, Higher, Tolerance::abs(1e-3);
    /// Maximum longitudinal acceleration of the centre of gravity (body x).
    PeakLongAccel = "peak_long_accel_mps2", "m/s²", Peak, Keep, Always, Higher, Tolerance::abs(1e-2);
    /// Maximum total tractive force, the sum of the four tires' longitudinal forces, low-passed
    /// with a 50 ms time constant (first order) so that it is a force that lasts, not a one-step spike.
    PeakTraction = "peak_traction_n", "N", SmoothedPeak, Keep, Always, Higher, Tolerance::abs(5.0);
    /// Maximum |body sideslip angle| (while faster than 1 m/s).
    PeakSideslip = "peak_sideslip_deg", "deg", Peak, SideslipDeg, Always, Lower, Tolerance::abs(1e-2);
    /// Maximum |yaw rate|.
    PeakYawRate = "peak_yaw_rate_radps", "rad/s", Peak, Keep, Always, Neither, Tolerance::abs(1e-3);
    /// Maximum |yaw acceleration|.
    PeakYawAccel = "peak_yaw_accel_radps2", "rad/s²", Peak, Keep, Always, Lower, Tolerance::abs(1e-2);
    /// Maximum |lateral acceleration| of the centre of gravity (body y).
    PeakLatAccel = "peak_lat_accel_mps2", "m/s²", Peak, Keep, Always, Neither, Tolerance::abs(1e-2);
    /// Maximum over wheels and time of the gripping utilisation factor K (UAB (43)).
    PeakGripUtilization = "peak_grip_utilization", "-", Peak, Keep, Always, Lower, Tolerance::abs(1e-3);
    /// Time during which some wheel's K exceeds `metrics.grip_threshold` (UAB: stability loss above 0.5).
    TimeGripAboveThreshold = "time_grip_above_threshold_s", "s", TimeAbove, Keep, Always, Lower, Tolerance::TIME;
    /// Maximum |longitudinal slip ratio| over the wheels.
    PeakWheelSlip = "peak_wheel_slip", "-", Peak, Keep, Always, Lower, Tolerance::abs(1e-4);
    /// 1 if any wheel's normal load reached zero.
    LiftOff = "lift_off", "-", Flag, Keep, Always, Lower, Tolerance::EXACT;
    /// Time during which at least one wheel had zero normal load.
    LiftOffTime = "lift_off_time_s", "s", TimeAbove, Keep, Always, Lower, Tolerance::TIME;
    /// 1 if |body sideslip| exceeded `metrics.spin_out_sideslip_rad` while faster than 3 m/s.
    SpinOut = "spin_out", "-", Flag, Keep, Always, Lower, Tolerance::EXACT;
    /// Maximum distance between the actual path and the kinematic (no-slip) path of UAB (37)–(39).
    MaxPathDeviation = "max_path_deviation_m", "m", Peak, Sqrt, Always, Lower, Tolerance::POSITION;
    /// Distance between the actual and kinematic paths at the end.
    FinalPathDeviation = "final_path_deviation_m", "m", Final, Sqrt, Always, Lower, Tolerance::POSITION;
    /// Global X of the centre of gravity at the end.
    FinalX = "final_x_m", "m", Final, Keep, Always, Neither, Tolerance::POSITION;
    /// Global Y (lateral drift) of the centre of gravity at the end.
    FinalY = "final_y_m", "m", Final, Keep, Always, Neither, Tolerance::POSITION;
    /// Heading (yaw angle) at the end.
    FinalHeading = "final_heading_rad", "rad", Final, Keep, Always, Neither, Tolerance::abs(1e-4);
    /// Yaw rate at the end.
    FinalYawRate = "final_yaw_rate_radps", "rad/s", Final, Keep, Always, Neither, Tolerance::abs(1e-4);
    /// Driver steer angle δ at the end.
    FinalSteer = "final_steer_rad", "rad", Final, Keep, Always, Neither, Tolerance::abs(1e-5);
    /// Lateral acceleration at the end.
    FinalLatAccel = "final_lat_accel_mps2", "m/s²", Final, Keep, Always, Neither, Tolerance::abs(1e-2);
    /// Maximum |driver steer angle δ|.
    PeakSteer = "peak_steer_rad", "rad", Peak, Keep, Always, Neither, Tolerance::abs(1e-5);
    /// Net mechanical work of the motor shaft, ∫ T_m ω_m dt.
    MotorWork = "motor_work_j", "J", Integral, Keep, Always, Neither, Tolerance::abs(10.0);
    /// Maximum motor mechanical power T_m ω_m.
    PeakMotorPower = "peak_motor_power_w", "W", Peak, Keep, Always, Neither, Tolerance::abs(50.0);
    /// Energy dissipated in the differential couplings, ∫ Σ T_k Δω_k dt (never negative).
    CouplingDissipation = "coupling_dissipation_j", "J", Integral, Keep, Always, Neither, Tolerance::abs(1.0);
    /// Net energy delivered at the battery terminals, ∫ P_b dt (negative if it gained charge; NaN without a battery).
    BatteryEnergy = "battery_energy_kwh", "kWh", Integral, Keep, Battery, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Energy lost in the battery's internal resistance, ∫ I² R dt (NaN without a battery).
    BatteryLoss = "battery_loss_kwh", "kWh", Integral, Keep, Battery, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// State of charge at the end (NaN without a battery).
    FinalSoc = "final_soc", "-", Final, Keep, Battery, Higher, Tolerance::abs(1e-6);
    /// Lowest state of charge over the run (NaN without a battery).
    MinSoc = "min_soc", "-", Min, Keep, Battery, Higher, Tolerance::abs(1e-6);
    /// Electrical energy the motor returned while regenerating (NaN without a battery).
    RegenEnergy = "regen_energy_kwh", "kWh", Integral, Keep, Battery, Higher, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Energy lost in the motor and inverter, ∫ (P_elec − T_m ω_m) dt, from the map (NaN without a battery).
    MotorLoss = "motor_loss_kwh", "kWh", Integral, Keep, Battery, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Electrical energy the engine-generator delivered (NaN unless series hybrid).
    GeneratorEnergy = "generator_energy_kwh", "kWh", Integral, Keep, SeriesHybrid, Neither, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Battery terminal energy per 100 km driven (NaN without a battery).
    ElectricConsumption = "electric_kwh_per_100km", "kWh/100 km", Final, Per100Km(BatteryEnergy), Battery, Lower, Tolerance::per_100km(ENERGY_ATOL_KWH);
    /// Energy dissipated in the friction brakes.
    BrakeEnergy = "brake_energy_kwh", "kWh", Integral, Keep, Always, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Energy lost in the gearing between the prime mover and the driveline (efficiencies η).
    GearLoss = "gear_loss_kwh", "kWh", Integral, Keep, Always, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Energy dissipated by tire slip, longitudinal F_x(ωr − v) and lateral −F_y v_y.
    TireSlipEnergy = "tire_slip_energy_kwh", "kWh", Integral, Keep, Always, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Work against rolling resistance.
    RollingEnergy = "rolling_energy_kwh", "kWh", Integral, Keep, Always, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Work against aerodynamic drag.
    DragEnergy = "drag_energy_kwh", "kWh", Integral, Keep, Always, Lower, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Work against the grade (potential energy gained).
    GradeEnergy = "grade_energy_kwh", "kWh", Integral, Keep, Always, Neither, Tolerance::abs(ENERGY_ATOL_KWH);
    /// Fuel burnt (NaN without an engine).
    FuelUsed = "fuel_used_kg", "kg", Integral, Keep, Engine, Lower, Tolerance::abs(FUEL_ATOL_KG);
    /// Fuel per 100 km driven (NaN without an engine).
    // 0.745 kg/L: the default fuel density, which the agreement sets keep.
    FuelConsumption = "fuel_l_per_100km", "L/100 km", Final, LitresPer100Km(FuelUsed), Engine, Lower, Tolerance::per_100km(FUEL_ATOL_KG / 0.745);
    /// Time the engine was fuelled (NaN without an engine).
    EngineOnTime = "engine_on_time_s", "s", TimeAbove, Keep, Engine, Lower, Tolerance::TIME;
    /// Number of engine starts by the thermostat (NaN unless series hybrid).
    EngineStarts = "engine_starts", "-", Count, Keep, SeriesHybrid, Lower, Tolerance::EXACT;
    /// RMS of the drive-cycle speed-tracking error v_ref − v_x (NaN unless drive_cycle).
    RmsSpeedError = "rms_speed_error_kmh", "km/h", Integral, RmsKmh, DriveCycle, Lower, Tolerance::abs(1e-3);
}

impl Metric {
    /// Look a metric up by column name.
    pub fn by_name(name: &str) -> Option<usize> {
        METRICS.iter().position(|m| m.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_distance_finishes_name_a_source_and_only_they() {
        for (k, d) in METRICS.iter().enumerate() {
            let needs = matches!(d.finish, Finish::Per100Km | Finish::LitresPer100Km);
            assert_eq!(needs, d.of.is_some(), "{}", d.name);
            if let Some(src) = d.of {
                // The finish reads the source's reduced value, not its finished one.
                assert!(METRICS[src as usize].finish == Finish::Keep, "{}", d.name);
                assert!((src as usize) != k);
            }
        }
    }

    #[test]
    fn tolerances_are_as_documented() {
        let (dt, dist) = (1e-3, 2000.0);
        let t = |m: Metric| METRICS[m as usize].tolerance.bounds(dt, dist);
        assert_eq!(t(Metric::FinalSpeed), (1e-3, 2e-3));
        assert_eq!(t(Metric::TimeToSpeed), (3.0 * dt, 2e-2));
        assert_eq!(t(Metric::SpinOut), (0.0, 0.0));
        assert_eq!(t(Metric::FinalX), (1e-3 + 1e-4 * dist, 2e-3));
        assert_eq!(
            t(Metric::ElectricConsumption),
            (1e-3 + 100.0 * ENERGY_ATOL_KWH / 2.0, 2e-3)
        );
    }
}
