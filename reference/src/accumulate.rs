//! Running reductions of the metrics (kernel `metrics`; shaders/metrics.wgsl
//! is its WGSL twin), written once over the table [`METRICS`].
//!
//! Each step, [`sample`] gives every metric's signal (the one place that
//! says what a metric measures) and [`Accumulator::update`] reduces each as
//! it comes by its row's [`Reduction`]: a table constant, so each signal
//! compiles to its one case, without a loop over the table (the WGSL twin
//! does the same, which keeps lavapipe's loop budget as it was; see
//! docs/gpu.md). [`Accumulator::finish`] applies each row's [`Finish`] and
//! [`NanRule`] in a loop over the table. Work per step is kept to
//! comparisons and sums: the peak sideslip is tracked as |v_y|/v_x
//! (monotonic in |β| while v_x > 0) and the path deviations as squared
//! distances, converted at the end.
//!
//! The accumulation runs in the model's number type `T`. Sums go through
//! [`Real::compensated_add`]: plain addition in f64 (the oracle, whose
//! figures are kept bit for bit) and a Kahan sum in f32, as the shader's
//! `kahan_add` does, so that the f32 reference accumulates as the device does.

use crate::config::Powertrain;
use crate::metrics::{
    Finish, Metric, NanRule, Reduction, METRICS, N_METRICS, REDUCTIONS, SMOOTHING_TIME_S,
};
use crate::real::{Flag, Mask, Num, Real};
use crate::sim::{Model, State, StepOut};

/// Every metric's signal at the end of one step (state `s` after it, `o`
/// what it computed), each handed to `put` with its metric: the value a
/// `Peak`, `Min` or `Final` keeps, the integrand of an `Integral` (a power in
/// W for kWh), or a condition (1 holds, 0 not) for `TimeAbove`, `FirstTime`,
/// `Flag` and `Count`. `tan_spin` is [`Accumulator::tan_spin`]. Returns |β|
/// while v_x ≤ 0 and faster than 1 m/s, else 0: the second part of the peak
/// sideslip (its `SideslipDeg` finish).
#[inline(always)]
pub fn sample<T: Num>(
    m: &Model<T>,
    s: &State<T>,
    o: &StepOut<T>,
    tan_spin: T,
    mut put: impl FnMut(Metric, T),
) -> T {
    use Metric::*;
    let (zero, one) = (T::zero(), T::one());
    let cond = |c: Flag<T>| T::select(c, one, zero);
    let (vx, vy) = (s.vx, s.vy);
    let speed = (vx * vx + vy * vy).sqrt();
    let mut traction = zero;
    let mut grip = zero;
    let mut slip = zero;
    for i in 0..4 {
        traction += o.fx[i];
        let (g, k) = (o.tire[i].grip, o.kappa[i].abs());
        grip = T::select(o.fz[i].gt(zero) & g.gt(grip), g, grip);
        slip = T::select(k.gt(slip), k, slip);
    }
    let (ratio, beta_backward, spun) = sideslip(m, vx, vy, speed, tan_spin);
    let (ex, ey) = (s.x - s.kx, s.y - s.ky);
    let dev2 = ex * ex + ey * ey;
    let p_motor = o.motor_torque * o.motor_speed;
    let mut diss = zero;
    for k in 0..3 {
        diss += o.coupling_torque[k] * o.coupling_slip[k];
    }
    let po = &o.pt;
    let ev = o.v_ref - vx;
    put(FinalSpeed, speed);
    put(Distance, speed);
    put(TimeToSpeed, cond(speed.ge(m.v_target)));
    put(AvgAccel, (speed - m.v0) / m.duration);
    put(PeakLongAccel, o.ax);
    put(PeakTraction, traction);
    put(PeakSideslip, ratio);
    put(PeakYawRate, s.yaw_rate.abs());
    put(PeakYawAccel, o.yaw_accel.abs());
    put(PeakLatAccel, o.ay.abs());
    put(PeakGripUtilization, grip);
    put(TimeGripAboveThreshold, cond(grip.gt(m.grip_threshold)));
    put(PeakWheelSlip, slip);
    put(LiftOff, cond(o.lifted));
    put(LiftOffTime, cond(o.lifted));
    put(SpinOut, cond(spun & speed.gt(T::from_f64(3.0))));
    put(MaxPathDeviation, dev2);
    put(FinalPathDeviation, dev2);
    put(FinalX, s.x);
    put(FinalY, s.y);
    put(FinalHeading, s.heading);
    put(FinalYawRate, s.yaw_rate);
    put(FinalSteer, o.steer);
    put(FinalLatAccel, o.ay);
    put(PeakSteer, o.steer.abs());
    put(MotorWork, p_motor);
    put(PeakMotorPower, p_motor);
    put(CouplingDissipation, diss);
    put(BatteryEnergy, po.p_battery);
    put(BatteryLoss, po.p_battery_loss);
    put(FinalSoc, s.pt.soc);
    // The minimum includes the initial SOC.
    put(MinSoc, s.pt.soc.min(m.pt.soc0));
    put(RegenEnergy, (-po.p_motor_elec).max(zero));
    put(MotorLoss, po.p_motor_elec - p_motor);
    put(GeneratorEnergy, po.p_gen);
    put(ElectricConsumption, zero); // from its finish
    put(BrakeEnergy, po.p_brake);
    put(GearLoss, o.p_gear_loss);
    put(TireSlipEnergy, o.p_tire_slip);
    put(RollingEnergy, o.p_rolling);
    put(DragEnergy, o.p_drag);
    put(GradeEnergy, o.p_grade);
    put(FuelUsed, po.fuel_rate);
    put(FuelConsumption, zero); // from its finish
    put(EngineOnTime, cond(po.engine_on));
    put(EngineStarts, cond(po.engine_start));
    put(RmsSpeedError, ev * ev);
    beta_backward
}

/// The sideslip signals above 1 m/s: moving forward |v_y|/v_x (else 0),
/// moving backward |atan2(v_y, v_x)| (else 0; evaluated only where some lane
/// moves backward), and whether the car spun out.
#[inline(always)]
fn sideslip<T: Num>(m: &Model<T>, vx: T, vy: T, speed: T, tan_spin: T) -> (T, T, Flag<T>) {
    let zero = T::zero();
    let moving = speed.gt(T::one());
    let forward = vx.gt(zero);
    let backward = moving & !forward;
    let ratio_fwd = vy.abs() / vx;
    let beta_back = if backward.any() {
        vy.atan2(vx).abs()
    } else {
        zero
    };
    let spun = moving
        & ((forward & ratio_fwd.gt(tan_spin)) | (!forward & beta_back.gt(m.spin_out_sideslip)));
    (
        T::select(moving & forward, ratio_fwd, zero),
        T::select(backward, beta_back, zero),
        spun,
    )
}

/// Whether a metric with this rule is defined for the model.
pub fn defined<T: Num>(rule: NanRule, m: &Model<T>) -> bool {
    match rule {
        NanRule::Always => true,
        NanRule::Battery => m.pt.has_battery,
        NanRule::SeriesHybrid => m.pt.kind == Powertrain::SeriesHybrid,
        NanRule::Engine => matches!(m.pt.kind, Powertrain::SeriesHybrid | Powertrain::Combustion),
        NanRule::DriveCycle => m.drive_cycle,
    }
}

/// The running reductions of one variant.
#[derive(Clone, Copy, Debug)]
pub struct Accumulator<T> {
    /// Each metric's reduced value, in [`Metric`] order.
    pub m: [T; N_METRICS],
    /// The compensation term of each sum (`Integral`, `TimeAbove`; 0 in
    /// f64), and the filter state of a `SmoothedPeak`.
    pub comp: [T; N_METRICS],
    /// Per-step factor of each `Integral`'s signal: dt · [`crate::MetricDef::step_scale`];
    /// the filter gain 1 − e^(−dt/τ) of a `SmoothedPeak` ([`SMOOTHING_TIME_S`]).
    pub weight: [T; N_METRICS],
    /// Largest |β| seen while v_x ≤ 0 ([`Sample::beta_backward`]).
    pub peak_beta_backward: T,
    /// tan of the spin-out threshold (∞ when the threshold is at or past 90°).
    pub tan_spin: T,
}

impl<T: Num> Accumulator<T> {
    /// Before the first step: each reduction's [`Reduction::initial`].
    pub fn new(model: &Model<T>) -> Self {
        let tan_spin = model.spin_out_sideslip.map_lanes(|thr| {
            let thr = thr.to_f64();
            T::Scalar::from_f64(if thr < std::f64::consts::FRAC_PI_2 {
                thr.tan()
            } else {
                f64::INFINITY
            })
        });
        let mut a = Accumulator {
            m: [T::zero(); N_METRICS],
            comp: [T::zero(); N_METRICS],
            weight: [T::zero(); N_METRICS],
            peak_beta_backward: T::zero(),
            tan_spin,
        };
        for (k, d) in METRICS.iter().enumerate() {
            a.m[k] = T::from_f64(d.reduction.initial());
            a.weight[k] = if d.reduction == Reduction::SmoothedPeak {
                T::one() - (-model.dt / T::from_f64(SMOOTHING_TIME_S)).exp()
            } else {
                model.dt * T::from_f64(d.step_scale())
            };
        }
        a
    }

    /// One step's contribution: each metric's sample reduced by its row.
    #[inline(always)]
    pub fn update(&mut self, model: &Model<T>, s: &State<T>, o: &StepOut<T>) {
        let dt = model.dt;
        let t_end = o.t + dt;
        let tan_spin = self.tan_spin;
        // Always inlined, so that each metric's reduction is one constant case
        // (left out of line, the closure matched on the metric at run time, and
        // in the lane kernels without their instruction set).
        let beta = sample(
            model,
            s,
            o,
            tan_spin,
            #[inline(always)]
            |k, v| self.reduce(k, v, dt, t_end),
        );
        let peak = self.peak_beta_backward;
        self.peak_beta_backward = T::select(beta.gt(peak), beta, peak);
    }

    /// Reduce one sample `v` of metric `k` by the table's reduction (a
    /// constant once inlined: each call compiles to its one case).
    #[inline(always)]
    fn reduce(&mut self, k: Metric, v: T, dt: T, t_end: T) {
        let k = k as usize;
        let zero = T::zero();
        let slot = &mut self.m[k];
        match REDUCTIONS[k] {
            Reduction::Peak => *slot = T::select(v.gt(*slot), v, *slot),
            Reduction::Min => *slot = T::select(v.lt(*slot), v, *slot),
            Reduction::Final => *slot = v,
            Reduction::Integral => T::compensated_add(slot, &mut self.comp[k], v * self.weight[k]),
            Reduction::TimeAbove => {
                let comp = &mut self.comp[k];
                let (mut sum, mut c) = (*slot, *comp);
                T::compensated_add(&mut sum, &mut c, dt);
                let on = v.gt(zero);
                *slot = T::select(on, sum, *slot);
                *comp = T::select(on, c, *comp);
            }
            Reduction::FirstTime => {
                *slot = T::select(v.gt(zero) & slot.lt(zero), t_end, *slot);
            }
            Reduction::Flag => *slot = T::select(v.gt(zero), T::one(), *slot),
            Reduction::Count => *slot = T::select(v.gt(zero), *slot + T::one(), *slot),
            Reduction::SmoothedPeak => {
                let f = &mut self.comp[k];
                *f += self.weight[k] * (v - *f);
                *slot = T::select(f.gt(*slot), *f, *slot);
            }
        }
    }
}

impl<T: Real> Accumulator<T> {
    /// The metrics at the end of the run: each row's finish, then its NaN rule.
    pub fn finish(&self, model: &Model<T>) -> [f64; N_METRICS] {
        let nan = T::from_f64(f64::NAN);
        let km = self.m[Metric::Distance as usize] / T::from_f64(1000.0);
        let per_100km = |x: T| {
            if km > T::zero() {
                T::from_f64(100.0) * x / km
            } else {
                nan
            }
        };
        let mut r = [0.0; N_METRICS];
        for (k, d) in METRICS.iter().enumerate() {
            let v = self.m[k];
            let of = d.of.map_or(nan, |src| self.m[src as usize]);
            let v = match d.finish {
                Finish::Keep => v,
                Finish::Sqrt => v.sqrt(),
                Finish::SideslipDeg => {
                    v.atan().max(self.peak_beta_backward)
                        * T::from_f64(180.0 / std::f64::consts::PI)
                }
                Finish::Per100Km => per_100km(of),
                Finish::LitresPer100Km => per_100km(of / model.pt.fuel_density),
                Finish::RmsKmh => (v / model.duration).sqrt() * T::from_f64(3.6),
            };
            let never = d.reduction == Reduction::FirstTime && v < T::zero();
            r[k] = if never || !defined(d.defined, model) {
                f64::NAN
            } else {
                v.to_f64()
            };
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Num;

    /// `sample` hands every metric's signal over exactly once (a metric left
    /// out would keep its initial value).
    #[test]
    fn sample_gives_every_metric_once() {
        let p = crate::preset("suv").unwrap();
        let cfg = crate::Config::for_maneuver(crate::ManeuverKind::Launch);
        let m = Model::<f64>::new(&p, &cfg).unwrap();
        let s = State::initial(&m);
        let mut seen = [0; N_METRICS];
        sample(&m, &s, &StepOut::default(), 0.3, |k, _| {
            seen[k as usize] += 1
        });
        for (k, n) in seen.iter().enumerate() {
            assert_eq!(*n, 1, "{}", METRICS[k].name);
        }
    }

    /// f32 sums are compensated, f64 sums plain.
    #[test]
    fn compensated_add_compensates_f32_only() {
        let (mut s, mut c) = (1.0f32, 0.0f32);
        for _ in 0..1000 {
            f32::compensated_add(&mut s, &mut c, 1e-8);
        }
        assert!((s as f64 - c as f64 - (1.0 + 1e-5)).abs() < 2e-7, "{s} {c}");
        let (mut s, mut c) = (1.0f64, 0.0f64);
        f64::compensated_add(&mut s, &mut c, 1e-17);
        assert_eq!((s, c), (1.0, 0.0));
    }
}
