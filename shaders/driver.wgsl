// Driver: the steer, throttle and speed-hold inputs of each maneuver.
// Mirrors reference/src/driver.rs (kernel name `driver`).

// What the driver commands this step (reference `DriverOut`).
struct DriverOut {
    // Average (bicycle) road-wheel steer angle δ (rad).
    steer: f32,
    // Motor command in [−1, 1] (negative = regenerative).
    command: f32,
    // Drive cycle: demanded tractive force at the wheels (N, negative =
    // braking), and the cycle's target speed (m/s). Zero for the other
    // maneuvers.
    force_demand: f32,
    v_ref: f32,
    // The controller states after this step (the reference updates them in
    // place; naga 30's SPIR-V writer fails on a pointer to a struct member
    // passed to a function, so they are returned).
    state: DriverState,
}

// The steer reversal of the fishhook at time `tau` (s) into the maneuver:
// 0 → +A in `ramp_time`, hold `dwell`, → −A (a ramp of 2A), hold to the end
// (rad).
fn steer_reversal(a: f32, tau: f32, ramp_time: f32, dwell: f32) -> f32 {
    let t1 = ramp_time;
    let t2 = t1 + dwell;
    let t3 = t2 + ramp_time + ramp_time;
    if tau < t1 {
        return a * tau / ramp_time;
    } else if tau < t2 {
        return a;
    } else if tau < t3 {
        return a - a * (tau - t2) / ramp_time;
    }
    return -a;
}

// Open-loop steer profile δ(t) of the steer maneuvers (rad).
fn steer_profile(d: DriverModel, t: f32) -> f32 {
    let a = d.amplitude;
    let tau = t - d.t0;
    if tau <= 0.0 {
        return 0.0;
    }
    let ramp_time = abs(a) / d.rate;
    switch d.kind {
        case MANEUVER_STEP_STEER: {
            return a * min(tau / ramp_time, 1.0);
        }
        case MANEUVER_RAMP_STEER: {
            return sign(a) * min(d.rate * tau, abs(a));
        }
        case MANEUVER_DOUBLE_STEP_STEER: {
            // The fishhook's reversal, held for a dwell, then back to 0 (ramp of A).
            let t4 = ramp_time + d.dwell + ramp_time + ramp_time + d.dwell;
            if tau < t4 {
                return steer_reversal(a, tau, ramp_time, d.dwell);
            } else if tau < t4 + ramp_time {
                return -a + a * (tau - t4) / ramp_time;
            }
            return 0.0;
        }
        case MANEUVER_FISHHOOK: {
            return steer_reversal(a, tau, ramp_time, d.dwell);
        }
        case MANEUVER_SINE_DWELL: {
            let period = 1.0 / d.freq;
            let t_peak2 = SINE_DWELL_SECOND_PEAK * period;
            if tau < t_peak2 {
                return a * sin(TWO_PI * d.freq * tau);
            } else if tau < t_peak2 + d.dwell {
                return -a;
            } else if tau < period + d.dwell {
                return a * sin(TWO_PI * d.freq * (tau - d.dwell));
            }
            return 0.0;
        }
        default: {
            return 0.0;
        }
    }
}

// What the driver sees of the vehicle this step (reference `Sensed`).
struct Sensed {
    vx: f32, // Longitudinal speed (m/s, body x).
    yaw_rate: f32, // Yaw rate (rad/s).
    y: f32, // Global Y of the centre of gravity (m).
    sin_heading: f32, // sin and cos of the heading ψ (−).
    cos_heading: f32,
}

// The lane hold's steer (rad) and yaw-rate integral (rad) (reference `lane_hold`).
struct LaneHold {
    steer: f32,
    yaw_int: f32,
}

// The lane hold of the straight maneuvers: pure pursuit of the point on the
// start line Y = 0 a preview distance L_p ahead in X; steer L κ plus the PI
// on the yaw-rate error v κ − r, limited; the integral holds while the steer
// is at its limit and the error drives it further. With L_p = 0: steer 0,
// integral unchanged.
fn lane_hold(d: DriverModel, yaw_int: f32, seen: Sensed, dt: f32) -> LaneHold {
    if !(d.lane_preview > 0.0) {
        return LaneHold(0.0, yaw_int);
    }
    let lp = max(d.lane_preview, LANE_PREVIEW_FLOOR_M);
    let x_t = lp * seen.cos_heading - seen.y * seen.sin_heading;
    let y_t = -(lp * seen.sin_heading + seen.y * seen.cos_heading);
    let curvature = (y_t + y_t) / (x_t * x_t + y_t * y_t);
    let err = seen.vx * curvature - seen.yaw_rate;
    let lim = LANE_HOLD_STEER_LIMIT_RAD;
    // Feed-forward L κ plus the proportional term, before the integral's.
    let ahead = d.wheelbase * curvature + d.yaw_kp * err;
    let raw = ahead + d.yaw_ki * yaw_int;
    let saturated = (raw > lim && err > 0.0) || (raw < -lim && err < 0.0);
    let integral = select(yaw_int + err * dt, yaw_int, saturated);
    let steer = clamp(ahead + d.yaw_ki * integral, -lim, lim);
    return LaneHold(steer, integral);
}

// The driver's inputs at time t, and the controller-state update. `cyc` is
// the drive cycle's sample at t (cycle.wgsl; unused by the other maneuvers).
fn driver(d: DriverModel, s_in: DriverState, t: f32, seen: Sensed, dt: f32, cyc: CycleSample) -> DriverOut {
    var s = s_in;
    var steer: f32;
    let vx = seen.vx;
    if d.kind == MANEUVER_STEADY_TURN {
        // Feed-forward L/R plus PI on the yaw-rate error; yaw-rate target v/R.
        let r_ref = d.v_hold / d.radius;
        let err = r_ref - seen.yaw_rate;
        s.yaw_int += err * dt;
        steer = d.wheelbase / d.radius + d.yaw_kp * err + d.yaw_ki * s.yaw_int;
    } else if d.kind == MANEUVER_LAUNCH || d.kind == MANEUVER_COAST_DOWN || d.kind == MANEUVER_DRIVE_CYCLE {
        let hold = lane_hold(d, s.yaw_int, seen, dt);
        steer = hold.steer;
        s.yaw_int = hold.yaw_int;
    } else {
        steer = steer_profile(d, t);
    }
    if d.kind == MANEUVER_DRIVE_CYCLE {
        let v_ref = cyc.v_ref;
        let err = v_ref - vx;
        let derr = select(0.0, (err - s.cycle_err_prev) / dt, t > 0.0);
        s.cycle_err_prev = err;
        if s.saturated == 0u {
            s.speed_int += err * dt;
        }
        let a_dem = d.cycle_ff * cyc.a_ref + d.cycle_kp * err + d.cycle_ki * s.speed_int + d.cycle_kd * derr;
        let load = d.drag_k * vx * abs(vx)
            + d.roll_force * (vx / max(abs(vx), d.v_roll_floor))
            + d.grade_force;
        var force = d.mass * a_dem + load;
        // At a stop of the schedule the driver holds the brake.
        let hold = 0.5;
        if v_ref <= 0.0 && vx < hold {
            force = min(force, -d.mass * hold - abs(d.grade_force));
        }
        return DriverOut(steer, 0.0, force, v_ref, s);
    }
    var command: f32;
    switch d.speed_control {
        case SPEED_CONTROL_THROTTLE: {
            command = d.throttle * min(t / max(d.pedal_rise, PEDAL_RISE_FLOOR_S), 1.0);
        }
        case SPEED_CONTROL_HOLD: {
            let err = d.v_hold - vx;
            let u = d.speed_kp * err + d.speed_ki * s.speed_int;
            // Anti-windup: integrate only while the command is not saturated
            // or the error drives it back.
            let saturated = (u > 1.0 && err > 0.0) || (u < -1.0 && err < 0.0);
            if !saturated {
                s.speed_int += err * dt;
            }
            command = clamp(u, -1.0, 1.0);
        }
        default: {
            // SPEED_CONTROL_RELEASE
            command = 0.0;
        }
    }
    return DriverOut(steer, command, 0.0, 0.0, s);
}
