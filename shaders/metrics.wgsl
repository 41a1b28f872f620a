// Running reductions of the metrics and their final values: the twin of
// reference/src/accumulate.rs (kernel name `metrics`), written once over the
// metric table of reference/src/metrics.rs. `metrics_sample` gives each
// metric's per-step signal (the reference's `sample`, line for line) to
// `metrics_reduce`, which reduces it by the metric's row: the constant
// ROW_<COLUMN> of the generated layout.wgsl (index, reduction, step scale).
// As a constant at the call, the row selects its one case when the shader is
// compiled, without relying on the compiler to fold a table lookup.
// `metrics_finish` applies each row's finish and NaN rule (METRIC_FINISH,
// METRIC_OF, METRIC_NAN_RULE) in a loop over the table, once per variant.
//
// The sums (Integral, TimeAbove) go through `kahan_add` (shared/real.wgsl),
// as the f32 reference's `Real::compensated_add` does.

// The table's per-metric constants `metrics_finish` reads in its loop. Indexed
// by a variable, a `const` array is copied whole at every access (naga spills
// arrays held by value to a local variable); a private copy, initialised once
// per invocation, is read in place.
var<private> metric_reduction: array<u32, N_METRICS> = METRIC_REDUCTION;
var<private> metric_finish: array<u32, N_METRICS> = METRIC_FINISH;
var<private> metric_of: array<u32, N_METRICS> = METRIC_OF;
var<private> metric_nan_rule: array<u32, N_METRICS> = METRIC_NAN_RULE;

// (*a).m[k] += x with its compensation term.
fn metrics_add(a: ptr<function, Accumulator>, k: u32, x: f32) {
    let c = kahan_add((*a).m[k], (*a).comp[k], x);
    (*a).m[k] = c.sum;
    (*a).comp[k] = c.comp;
}

// Reduce one sample `v` of the metric of `row` by its reduction (the
// reference's `Accumulator::reduce`); `t_end` is the time at the end of the step.
fn metrics_reduce(a: ptr<function, Accumulator>, row: MetricRow, v: f32, dt: f32, t_end: f32) {
    let k = row.index;
    switch row.reduction {
        case REDUCTION_PEAK: {
            if v > (*a).m[k] {
                (*a).m[k] = v;
            }
        }
        case REDUCTION_MIN: {
            if v < (*a).m[k] {
                (*a).m[k] = v;
            }
        }
        case REDUCTION_FINAL: {
            (*a).m[k] = v;
        }
        case REDUCTION_INTEGRAL: {
            metrics_add(a, k, v * (dt * row.step_scale));
        }
        case REDUCTION_TIME_ABOVE: {
            if v > 0.0 {
                metrics_add(a, k, dt);
            }
        }
        case REDUCTION_FIRST_TIME: {
            if v > 0.0 && (*a).m[k] < 0.0 {
                (*a).m[k] = t_end;
            }
        }
        case REDUCTION_FLAG: {
            if v > 0.0 {
                (*a).m[k] = 1.0;
            }
        }
        case REDUCTION_COUNT: {
            if v > 0.0 {
                (*a).m[k] += 1.0;
            }
        }
        case REDUCTION_SMOOTHED_PEAK: {
            let f = (*a).comp[k] + (1.0 - exp(-dt / SMOOTHING_TIME_S)) * (v - (*a).comp[k]);
            (*a).comp[k] = f;
            if f > (*a).m[k] {
                (*a).m[k] = f;
            }
        }
        default: {}
    }
}

// Every metric's signal at the end of one step, each reduced as it comes
// (the reference's `sample` with `Accumulator::reduce`). Returns |β| while
// v_x ≤ 0 and faster than 1 m/s, else 0 (the peak sideslip's second part).
fn metrics_sample(a: ptr<function, Accumulator>, m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>) -> f32 {
    let dt = (*m).dt;
    let t_end = (*o).t + dt;
    let vx = (*s).vx;
    let vy = (*s).vy;
    let speed = sqrt(vx * vx + vy * vy);
    var traction = 0.0;
    var grip = 0.0;
    var slip = 0.0;
    for (var i = 0u; i < 4u; i++) {
        traction += (*o).fx[i];
        if (*o).fz[i] > 0.0 && (*o).tire[i].grip > grip {
            grip = (*o).tire[i].grip;
        }
        if abs((*o).kappa[i]) > slip {
            slip = abs((*o).kappa[i]);
        }
    }
    var ratio = 0.0;
    var beta_backward = 0.0;
    var spun = false;
    if speed > 1.0 {
        if vx > 0.0 {
            ratio = abs(vy) / vx;
            spun = ratio > (*a).tan_spin;
        } else {
            beta_backward = abs(atan2(vy, vx));
            spun = beta_backward > (*m).spin_out_sideslip;
        }
    }
    // Both paths are Kahan sums (step.wgsl): the true sums are sum − comp.
    let ex = ((*s).x - (*s).kx) - ((*s).x_comp - (*s).kx_comp);
    let ey = ((*s).y - (*s).ky) - ((*s).y_comp - (*s).ky_comp);
    let dev2 = ex * ex + ey * ey;
    let p_motor = (*o).motor_torque * (*o).motor_speed;
    let diss = (*o).coupling_torque[0] * (*o).coupling_slip[0]
        + (*o).coupling_torque[1] * (*o).coupling_slip[1]
        + (*o).coupling_torque[2] * (*o).coupling_slip[2];
    let ev = (*o).v_ref - vx;
    metrics_reduce(a, ROW_FINAL_SPEED_MPS, speed, dt, t_end);
    metrics_reduce(a, ROW_DISTANCE_M, speed, dt, t_end);
    metrics_reduce(a, ROW_TIME_TO_SPEED_S, select(0.0, 1.0, speed >= (*m).v_target), dt, t_end);
    metrics_reduce(a, ROW_AVG_ACCEL_MPS2, (speed - (*m).v0) / (*m).duration, dt, t_end);
    metrics_reduce(a, ROW_PEAK_LONG_ACCEL_MPS2, (*o).ax, dt, t_end);
    metrics_reduce(a, ROW_PEAK_TRACTION_N, traction, dt, t_end);
    metrics_reduce(a, ROW_PEAK_SIDESLIP_DEG, ratio, dt, t_end);
    metrics_reduce(a, ROW_PEAK_YAW_RATE_RADPS, abs((*s).yaw_rate), dt, t_end);
    metrics_reduce(a, ROW_PEAK_YAW_ACCEL_RADPS2, abs((*o).yaw_accel), dt, t_end);
    metrics_reduce(a, ROW_PEAK_LAT_ACCEL_MPS2, abs((*o).ay), dt, t_end);
    metrics_reduce(a, ROW_PEAK_GRIP_UTILIZATION, grip, dt, t_end);
    metrics_reduce(a, ROW_TIME_GRIP_ABOVE_THRESHOLD_S, select(0.0, 1.0, grip > (*m).grip_threshold), dt, t_end);
    metrics_reduce(a, ROW_PEAK_WHEEL_SLIP, slip, dt, t_end);
    metrics_reduce(a, ROW_LIFT_OFF, select(0.0, 1.0, (*o).lifted), dt, t_end);
    metrics_reduce(a, ROW_LIFT_OFF_TIME_S, select(0.0, 1.0, (*o).lifted), dt, t_end);
    metrics_reduce(a, ROW_SPIN_OUT, select(0.0, 1.0, spun && speed > 3.0), dt, t_end);
    metrics_reduce(a, ROW_MAX_PATH_DEVIATION_M, dev2, dt, t_end);
    metrics_reduce(a, ROW_FINAL_PATH_DEVIATION_M, dev2, dt, t_end);
    metrics_reduce(a, ROW_FINAL_X_M, (*s).x, dt, t_end);
    metrics_reduce(a, ROW_FINAL_Y_M, (*s).y, dt, t_end);
    metrics_reduce(a, ROW_FINAL_HEADING_RAD, (*s).heading, dt, t_end);
    metrics_reduce(a, ROW_FINAL_YAW_RATE_RADPS, (*s).yaw_rate, dt, t_end);
    metrics_reduce(a, ROW_FINAL_STEER_RAD, (*o).steer, dt, t_end);
    metrics_reduce(a, ROW_FINAL_LAT_ACCEL_MPS2, (*o).ay, dt, t_end);
    metrics_reduce(a, ROW_PEAK_STEER_RAD, abs((*o).steer), dt, t_end);
    metrics_reduce(a, ROW_MOTOR_WORK_J, p_motor, dt, t_end);
    metrics_reduce(a, ROW_PEAK_MOTOR_POWER_W, p_motor, dt, t_end);
    metrics_reduce(a, ROW_COUPLING_DISSIPATION_J, diss, dt, t_end);
    metrics_reduce(a, ROW_BATTERY_ENERGY_KWH, (*o).pt.p_battery, dt, t_end);
    metrics_reduce(a, ROW_BATTERY_LOSS_KWH, (*o).pt.p_battery_loss, dt, t_end);
    metrics_reduce(a, ROW_FINAL_SOC, (*s).pt.soc, dt, t_end);
    // The minimum includes the initial SOC.
    metrics_reduce(a, ROW_MIN_SOC, min((*s).pt.soc, (*m).pt.soc0), dt, t_end);
    metrics_reduce(a, ROW_REGEN_ENERGY_KWH, max(-(*o).pt.p_motor_elec, 0.0), dt, t_end);
    metrics_reduce(a, ROW_MOTOR_LOSS_KWH, (*o).pt.p_motor_elec - p_motor, dt, t_end);
    metrics_reduce(a, ROW_GENERATOR_ENERGY_KWH, (*o).pt.p_gen, dt, t_end);
    metrics_reduce(a, ROW_ELECTRIC_KWH_PER_100KM, 0.0, dt, t_end); // from its finish
    metrics_reduce(a, ROW_BRAKE_ENERGY_KWH, (*o).pt.p_brake, dt, t_end);
    metrics_reduce(a, ROW_GEAR_LOSS_KWH, (*o).p_gear_loss, dt, t_end);
    metrics_reduce(a, ROW_TIRE_SLIP_ENERGY_KWH, (*o).p_tire_slip, dt, t_end);
    metrics_reduce(a, ROW_ROLLING_ENERGY_KWH, (*o).p_rolling, dt, t_end);
    metrics_reduce(a, ROW_DRAG_ENERGY_KWH, (*o).p_drag, dt, t_end);
    metrics_reduce(a, ROW_GRADE_ENERGY_KWH, (*o).p_grade, dt, t_end);
    metrics_reduce(a, ROW_FUEL_USED_KG, (*o).pt.fuel_rate, dt, t_end);
    metrics_reduce(a, ROW_FUEL_L_PER_100KM, 0.0, dt, t_end); // from its finish
    metrics_reduce(a, ROW_ENGINE_ON_TIME_S, select(0.0, 1.0, (*o).pt.engine_on), dt, t_end);
    metrics_reduce(a, ROW_ENGINE_STARTS, select(0.0, 1.0, (*o).pt.engine_start), dt, t_end);
    metrics_reduce(a, ROW_RMS_SPEED_ERROR_KMH, ev * ev, dt, t_end);
    return beta_backward;
}

// One step's contribution (the reference's `Accumulator::update`).
fn metrics_update(a: ptr<function, Accumulator>, m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>) {
    let beta_backward = metrics_sample(a, m, s, o);
    (*a).peak_beta_backward = max((*a).peak_beta_backward, beta_backward);
}

// Whether a metric with this NaN rule is defined (the reference's `defined`).
fn metric_defined(rule: u32, m: ptr<function, Model>) -> bool {
    let kind = (*m).pt.kind;
    switch rule {
        case NAN_RULE_BATTERY: {
            return (*m).pt.has_battery != 0u;
        }
        case NAN_RULE_SERIES_HYBRID: {
            return kind == POWERTRAIN_SERIES_HYBRID;
        }
        case NAN_RULE_ENGINE: {
            return kind == POWERTRAIN_SERIES_HYBRID || kind == POWERTRAIN_COMBUSTION;
        }
        case NAN_RULE_DRIVE_CYCLE: {
            return (*m).drive_cycle != 0u;
        }
        default: {
            return true;
        }
    }
}

// 100 · x / km, NaN without distance.
fn per_100km(x: f32, km: f32) -> f32 {
    return select(nan_f32(), 100.0 * x / km, km > 0.0);
}

// The metrics at the end of the run (the reference's `Accumulator::finish`):
// each row's finish, then its NaN rule.
fn metrics_finish(a: ptr<function, Accumulator>, m: ptr<function, Model>, s: ptr<function, State>) -> Outcome {
    var r: array<f32, N_METRICS>;
    let km = (*a).m[M_DISTANCE_M] / 1000.0;
    for (var k = 0u; k < N_METRICS; k++) {
        var v = (*a).m[k];
        let src = (*a).m[metric_of[k]];
        switch metric_finish[k] {
            case FINISH_SQRT: {
                v = sqrt(v);
            }
            case FINISH_SIDESLIP_DEG: {
                v = max(atan(v), (*a).peak_beta_backward) * DEG_PER_RAD;
            }
            case FINISH_PER_100KM: {
                v = per_100km(src, km);
            }
            case FINISH_LITRES_PER_100KM: {
                v = per_100km(src / (*m).pt.fuel_density, km);
            }
            case FINISH_RMS_KMH: {
                v = sqrt(v / (*m).duration) * 3.6;
            }
            default: {}
        }
        let never = metric_reduction[k] == REDUCTION_FIRST_TIME && v < 0.0;
        r[k] = select(v, nan_f32(), never || !metric_defined(metric_nan_rule[k], m));
    }
    return Outcome(STATUS_OK, (*s).k, r);
}
