//! Driver: the steer, throttle and speed-hold inputs of each maneuver.
//!
//! Kernel name: `driver` (shaders/driver.wgsl mirrors this file).

use crate::config::{ManeuverKind, SpeedControl};
use crate::cycle::DriveCycle;
use crate::real::{Flag, Num, Real};

/// Sine with dwell: the second peak, where the dwell starts, lies at this
/// fraction of the sine's period (−).
pub const SINE_DWELL_SECOND_PEAK: f64 = 0.75;

/// Shortest pedal rise time a throttle ramp is divided by (s).
pub const PEDAL_RISE_FLOOR_S: f64 = 1e-9;

/// Shortest lane-hold preview distance the pure pursuit divides by (m).
pub const LANE_PREVIEW_FLOOR_M: f64 = 1e-3;

/// Largest road-wheel steer angle the lane-holding driver commands (rad).
pub const LANE_HOLD_STEER_LIMIT_RAD: f64 = 0.7;

crate::model_structs! {
    /// Maneuver inputs in the model's number type.
    pub struct DriverModel<T> => DriverModelGpu {
        /// The maneuver (MANEUVER_* on the device).
        kind: ManeuverKind,
        /// How the speed is held (SPEED_CONTROL_* on the device).
        speed_control: SpeedControl,
        /// Speed to hold (m/s).
        v_hold: T,
        /// Throttle of the throttle maneuvers (−, fraction of the envelope).
        throttle: T,
        /// Time the pedal takes to reach the throttle (s).
        pedal_rise: T,
        /// Steer amplitude (rad) and ramp rate (rad/s).
        amplitude: T,
        rate: T,
        /// Steer start (s) and dwell (s).
        t0: T,
        dwell: T,
        /// Sine-with-dwell frequency (Hz).
        freq: T,
        /// Steady-turn radius (m).
        radius: T,
        /// Speed-hold PI gains on the speed error, giving the command:
        /// proportional (s/m) and integral (1/m).
        speed_kp: T,
        speed_ki: T,
        /// Yaw-rate PI gains of the steady turn, giving the steer angle:
        /// proportional (s) and integral (−).
        yaw_kp: T,
        yaw_ki: T,
        /// Wheelbase (m; for the steady-turn feed-forward L/R and the lane hold's L κ).
        wheelbase: T,
        /// Lane hold of the straight maneuvers: preview distance of the pure
        /// pursuit (m; 0 = no steering).
        lane_preview: T,
        /// Drive cycle: the driver's PID gains on the speed error, giving the
        /// demanded acceleration: proportional (1/s), integral (1/s²) and
        /// derivative (−), and the feed-forward factor on the schedule's
        /// acceleration (−).
        cycle_kp: T,
        cycle_ki: T,
        cycle_kd: T,
        cycle_ff: T,
        /// What the driver knows of the vehicle for the feed-forward: total mass
        /// (kg), ½ρc_xA (kg/m), rolling force f·m·g·cos α (N), grade force m·g·sin α
        /// (N), and the rolling-sign speed floor (m/s).
        mass: T,
        drag_k: T,
        roll_force: T,
        grade_force: T,
        v_roll_floor: T,
    }
    cpu {
        /// Drive cycle of maneuver `drive_cycle` (on the device: the chunk's
        /// cycle buffer, Model::cycle_offset and cycle_len).
        cycle: Option<&'static DriveCycle>,
    }

    /// Controller states carried between steps.
    pub struct DriverState<T> => DriverStateGpu {
        /// Integral of the speed error (m).
        speed_int: T,
        /// Integral of the yaw-rate error (rad; steady turn and lane hold).
        yaw_int: T,
        /// Drive cycle: previous speed error (m/s).
        cycle_err_prev: T,
        /// Drive cycle: whether the last demand saturated (set by the step;
        /// the integral then holds: anti-windup).
        saturated: Flag<T>,
    }
    cpu {
        /// Drive cycle: segment index of the last sample (the device searches
        /// the segment instead, cycle.wgsl).
        cycle_cursor: usize,
    }
}

/// What the driver sees of the vehicle this step.
#[derive(Clone, Copy, Debug)]
pub struct Sensed<T> {
    /// Longitudinal speed (m/s, body x).
    pub vx: T,
    /// Yaw rate (rad/s).
    pub yaw_rate: T,
    /// Global Y of the centre of gravity (m).
    pub y: T,
    /// sin and cos of the heading ψ (−).
    pub sin_heading: T,
    pub cos_heading: T,
}

/// What the driver commands this step.
#[derive(Clone, Copy, Debug)]
pub struct DriverOut<T> {
    /// Average (bicycle) road-wheel steer angle δ (rad).
    pub steer: T,
    /// Motor command in [−1, 1]: fraction of the torque envelope (negative = regenerative).
    pub command: T,
    /// Drive cycle: demanded tractive force at the wheels (N, negative = braking),
    /// and the cycle's target speed (m/s). Zero for the other maneuvers.
    pub force_demand: T,
    pub v_ref: T,
}

/// The steer reversal of the fishhook at time `tau` (s) into the maneuver:
/// 0 → +A in `ramp_time`, hold `dwell`, → −A (a ramp of 2A), hold to the end
/// (rad).
#[inline(always)]
fn steer_reversal<T: Num>(a: T, tau: T, ramp_time: T, dwell: T) -> T {
    let t1 = ramp_time;
    let t2 = t1 + dwell;
    let t3 = t2 + ramp_time + ramp_time;
    let late = T::select(tau.lt(t3), a - a * (tau - t2) / ramp_time, -a);
    let held = T::select(tau.lt(t2), a, late);
    T::select(tau.lt(t1), a * tau / ramp_time, held)
}

/// Open-loop steer profile δ(t) of the steer maneuvers (rad).
#[inline(always)]
pub fn steer_profile<T: Num>(d: &DriverModel<T>, t: T) -> T {
    let zero = T::zero();
    let a = d.amplitude;
    let tau = t - d.t0;
    let ramp_time = a.abs() / d.rate;
    let steer = match d.kind {
        ManeuverKind::StepSteer => a * (tau / ramp_time).min(T::one()),
        ManeuverKind::RampSteer => a.sign() * (d.rate * tau).min(a.abs()),
        ManeuverKind::DoubleStepSteer => {
            // The fishhook's reversal, held for a dwell, then back to 0 (ramp of A).
            let t4 = ramp_time + d.dwell + ramp_time + ramp_time + d.dwell;
            let back = T::select(
                tau.lt(t4 + ramp_time),
                -a + a * (tau - t4) / ramp_time,
                zero,
            );
            T::select(tau.lt(t4), steer_reversal(a, tau, ramp_time, d.dwell), back)
        }
        ManeuverKind::Fishhook => steer_reversal(a, tau, ramp_time, d.dwell),
        ManeuverKind::SineDwell => {
            let two_pi = T::from_f64(2.0 * std::f64::consts::PI);
            let period = T::one() / d.freq;
            let t_peak2 = T::from_f64(SINE_DWELL_SECOND_PEAK) * period;
            // One sine for both arms: before the dwell at τ, after it at τ − dwell.
            let before = tau.lt(t_peak2);
            let arg = T::select(before, tau, tau - d.dwell);
            let wave = a * (two_pi * d.freq * arg).sin();
            let tail = T::select(tau.lt(period + d.dwell), wave, zero);
            let dwell = T::select(tau.lt(t_peak2 + d.dwell), -a, tail);
            T::select(before, wave, dwell)
        }
        _ => zero,
    };
    T::select(tau.le(zero), zero, steer)
}

/// The lane hold of the straight maneuvers: pure pursuit (Coulter 1992) of
/// the point on the start line Y = 0 a preview distance L_p ahead of the
/// centre of gravity in X. That point lies at (x_t, y_t) in the body frame;
/// the arc through it has curvature κ = 2 y_t/(x_t² + y_t²), and the driver
/// steers L κ plus the steady turn's PI on the yaw-rate error v κ − r, limited
/// to ±LANE_HOLD_STEER_LIMIT_RAD (rad); the integral holds while the steer is
/// at its limit and the error drives it further (anti-windup: front wheels
/// that spin steer nothing). With L_p = 0 the steer is 0 and the integral
/// stays as it is.
#[inline(always)]
fn lane_hold<T: Num>(d: &DriverModel<T>, s: &mut DriverState<T>, seen: &Sensed<T>, dt: T) -> T {
    let zero = T::zero();
    let on = d.lane_preview.gt(zero);
    let lp = d.lane_preview.max(T::from_f64(LANE_PREVIEW_FLOOR_M));
    // The goal (X + L_p, 0) relative to the CG is (L_p, −Y); rotated into the body frame.
    let x_t = lp * seen.cos_heading - seen.y * seen.sin_heading;
    let y_t = -(lp * seen.sin_heading + seen.y * seen.cos_heading);
    let curvature = (y_t + y_t) / (x_t * x_t + y_t * y_t);
    let err = seen.vx * curvature - seen.yaw_rate;
    let limit = T::from_f64(LANE_HOLD_STEER_LIMIT_RAD);
    // Feed-forward L κ plus the proportional term, before the integral's.
    let ahead = d.wheelbase * curvature + d.yaw_kp * err;
    let raw = ahead + d.yaw_ki * s.yaw_int;
    let saturated = (raw.gt(limit) & err.gt(zero)) | (raw.lt(-limit) & err.lt(zero));
    let integral = T::select(saturated, s.yaw_int, s.yaw_int + err * dt);
    s.yaw_int = T::select(on, integral, s.yaw_int);
    let steer = (ahead + d.yaw_ki * integral).clamp(-limit, limit);
    T::select(on, steer, zero)
}

/// The driver's inputs at time t, and the controller-state update.
#[inline(always)]
pub fn driver<T: Num>(
    d: &DriverModel<T>,
    s: &mut DriverState<T>,
    t: T,
    seen: &Sensed<T>,
    dt: T,
) -> DriverOut<T> {
    let one = T::one();
    let vx = seen.vx;
    let steer = match d.kind {
        ManeuverKind::SteadyTurn => {
            // Feed-forward L/R plus PI on the yaw-rate error; yaw-rate target v/R.
            let r_ref = d.v_hold / d.radius;
            let err = r_ref - seen.yaw_rate;
            s.yaw_int += err * dt;
            d.wheelbase / d.radius + d.yaw_kp * err + d.yaw_ki * s.yaw_int
        }
        ManeuverKind::Launch | ManeuverKind::CoastDown | ManeuverKind::DriveCycle => {
            lane_hold(d, s, seen, dt)
        }
        _ => steer_profile(d, t),
    };
    if d.kind == ManeuverKind::DriveCycle {
        return drive_cycle(d, s, t, vx, steer, dt);
    }
    let command = match d.speed_control {
        SpeedControl::Throttle => {
            d.throttle * (t / d.pedal_rise.max(T::from_f64(PEDAL_RISE_FLOOR_S))).min(one)
        }
        SpeedControl::Release => T::zero(),
        SpeedControl::Hold => {
            let err = d.v_hold - vx;
            let u = d.speed_kp * err + d.speed_ki * s.speed_int;
            // Anti-windup: integrate only while the command is not saturated
            // or the error drives it back.
            let saturated = (u.gt(one) & err.gt(T::zero())) | (u.lt(-one) & err.lt(T::zero()));
            s.speed_int = T::select(saturated, s.speed_int, s.speed_int + err * dt);
            u.clamp(-one, one)
        }
    };
    DriverOut {
        steer,
        command,
        force_demand: T::zero(),
        v_ref: T::zero(),
    }
}

/// The schedule's target speed (m/s) and its slope (m/s²) at time t, looked
/// up lane by lane (t is the same in every lane of a group, so the shared
/// cursor moves as for one variant); zero without a cycle.
#[inline(always)]
fn cycle_target<T: Num>(d: &DriverModel<T>, s: &mut DriverState<T>, t: T) -> (T, T) {
    match d.cycle {
        Some(c) => {
            let cursor = &mut s.cycle_cursor;
            t.map_lanes2(|tl| {
                let (v, a) = c.sample(tl.to_f64(), cursor);
                (T::Scalar::from_f64(v), T::Scalar::from_f64(a))
            })
        }
        None => (T::zero(), T::zero()),
    }
}

/// The drive cycle's driver: PID on the speed error plus the feed-forward of
/// the schedule's acceleration and the known road load, as a tractive-force
/// demand; the integral holds while the last demand saturated (anti-windup).
/// `steer` is the lane hold's.
#[inline(always)]
fn drive_cycle<T: Num>(
    d: &DriverModel<T>,
    s: &mut DriverState<T>,
    t: T,
    vx: T,
    steer: T,
    dt: T,
) -> DriverOut<T> {
    let zero = T::zero();
    let (v_ref, a_ref) = cycle_target(d, s, t);
    let err = v_ref - vx;
    let derr = T::select(t.gt(zero), (err - s.cycle_err_prev) / dt, zero);
    s.cycle_err_prev = err;
    s.speed_int = T::select(s.saturated, s.speed_int, s.speed_int + err * dt);
    let a_dem =
        d.cycle_ff * a_ref + d.cycle_kp * err + d.cycle_ki * s.speed_int + d.cycle_kd * derr;
    let load = d.drag_k * vx * vx.abs()
        + d.roll_force * (vx / vx.abs().max(d.v_roll_floor))
        + d.grade_force;
    let force = d.mass * a_dem + load;
    // At a stop of the schedule the driver holds the brake.
    let hold = T::from_f64(0.5);
    let stopped = v_ref.le(zero) & vx.lt(hold);
    let force = T::select(
        stopped,
        force.min(-d.mass * hold - d.grade_force.abs()),
        force,
    );
    DriverOut {
        steer,
        command: zero,
        force_demand: force,
        v_ref,
    }
}
