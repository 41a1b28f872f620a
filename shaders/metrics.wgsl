// Running reductions of the metrics and their final values.
// Mirrors the `Accumulator` of reference/src/sim.rs (kernel name `metrics`;
// the table of metrics is reference/src/metrics.rs, whose column names give
// the M_* indices). Work per step is kept to comparisons: sideslip is tracked
// as |v_y|/v_x (monotonic in |β| while v_x > 0) and path deviation as a
// squared distance, converted at the end.
//
// Two changes for f32, both documented in docs/gpu.md: the integrals
// (distance, motor work, coupling dissipation and the energies) carry a Kahan
// compensation term, and the time metrics count steps (exact) and are
// multiplied by dt at the end.
//
// The battery metrics are NaN without a battery, the generator energy and
// engine starts NaN but for the series hybrid, the fuel metrics and engine-on
// time NaN without an engine and the RMS speed error NaN without a drive
// cycle: `metrics_finish` writes those NaNs, as the reference's `finish`
// does.

fn peak(a: ptr<function, Accumulator>, k: u32, v: f32) {
    if v > (*a).m[k] {
        (*a).m[k] = v;
    }
}

// One step's contribution (the reference's `Accumulator::update`).
fn metrics_update(a: ptr<function, Accumulator>, m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>) {
    let dt = (*m).dt;
    let vx = (*s).vx;
    let vy = (*s).vy;
    let speed = sqrt(vx * vx + vy * vy);
    let kd = kahan_add((*a).m[M_DISTANCE_M], (*a).distance_comp, speed * dt);
    (*a).m[M_DISTANCE_M] = kd.sum;
    (*a).distance_comp = kd.comp;
    if speed >= (*m).v_target && (*a).time_to_speed_step == NO_STEP {
        // The reference records o.t + dt, the end of this step.
        (*a).time_to_speed_step = (*s).k;
    }
    peak(a, M_PEAK_LONG_ACCEL_MPS2, (*o).ax);
    var traction = 0.0;
    var grip = 0.0;
    var slip = 0.0;
    for (var i = 0u; i < 4u; i++) {
        traction += (*o).fx[i];
        if (*o).fz[i] > 0.0 {
            grip = max(grip, (*o).tire[i].grip);
        }
        slip = max(slip, abs((*o).kappa[i]));
    }
    peak(a, M_PEAK_TRACTION_N, traction);
    if speed > 1.0 {
        var spun: bool;
        if vx > 0.0 {
            let ratio = abs(vy) / vx;
            (*a).peak_slip_ratio = max((*a).peak_slip_ratio, ratio);
            spun = ratio > (*a).tan_spin;
        } else {
            let beta = abs(atan2(vy, vx));
            (*a).peak_beta_backward = max((*a).peak_beta_backward, beta);
            spun = beta > (*m).spin_out_sideslip;
        }
        if spun && speed > 3.0 {
            (*a).m[M_SPIN_OUT] = 1.0;
        }
    }
    peak(a, M_PEAK_YAW_RATE_RADPS, abs((*s).yaw_rate));
    peak(a, M_PEAK_YAW_ACCEL_RADPS2, abs((*o).yaw_accel));
    peak(a, M_PEAK_LAT_ACCEL_MPS2, abs((*o).ay));
    peak(a, M_PEAK_GRIP_UTILIZATION, grip);
    if grip > (*m).grip_threshold {
        (*a).grip_steps += 1u;
    }
    peak(a, M_PEAK_WHEEL_SLIP, slip);
    if (*o).lifted {
        (*a).m[M_LIFT_OFF] = 1.0;
        (*a).lift_steps += 1u;
    }
    // Both paths are Kahan sums (step.wgsl): the true sums are sum − comp.
    let ex = ((*s).x - (*s).kx) - ((*s).x_comp - (*s).kx_comp);
    let ey = ((*s).y - (*s).ky) - ((*s).y_comp - (*s).ky_comp);
    (*a).peak_dev2 = max((*a).peak_dev2, ex * ex + ey * ey);
    peak(a, M_PEAK_STEER_RAD, abs((*o).steer));
    let p_motor = (*o).motor_torque * (*o).motor_speed;
    let kw = kahan_add((*a).m[M_MOTOR_WORK_J], (*a).work_comp, p_motor * dt);
    (*a).m[M_MOTOR_WORK_J] = kw.sum;
    (*a).work_comp = kw.comp;
    let diss = (*o).coupling_torque[0] * (*o).coupling_slip[0]
        + (*o).coupling_torque[1] * (*o).coupling_slip[1]
        + (*o).coupling_torque[2] * (*o).coupling_slip[2];
    let kc = kahan_add((*a).m[M_COUPLING_DISSIPATION_J], (*a).dissipation_comp, diss * dt);
    (*a).m[M_COUPLING_DISSIPATION_J] = kc.sum;
    (*a).dissipation_comp = kc.comp;
    peak(a, M_PEAK_MOTOR_POWER_W, p_motor);
    // Energy (kWh): the step's energy flows times dt, as the reference's `add`.
    let e = dt * KWH;
    let kg = kahan_add((*a).m[M_GEAR_LOSS_KWH], (*a).gear_loss_comp, (*o).p_gear_loss * e);
    (*a).m[M_GEAR_LOSS_KWH] = kg.sum;
    (*a).gear_loss_comp = kg.comp;
    let ks = kahan_add((*a).m[M_TIRE_SLIP_ENERGY_KWH], (*a).tire_slip_comp, (*o).p_tire_slip * e);
    (*a).m[M_TIRE_SLIP_ENERGY_KWH] = ks.sum;
    (*a).tire_slip_comp = ks.comp;
    let kr = kahan_add((*a).m[M_ROLLING_ENERGY_KWH], (*a).rolling_comp, (*o).p_rolling * e);
    (*a).m[M_ROLLING_ENERGY_KWH] = kr.sum;
    (*a).rolling_comp = kr.comp;
    let ka = kahan_add((*a).m[M_DRAG_ENERGY_KWH], (*a).drag_comp, (*o).p_drag * e);
    (*a).m[M_DRAG_ENERGY_KWH] = ka.sum;
    (*a).drag_comp = ka.comp;
    let kh = kahan_add((*a).m[M_GRADE_ENERGY_KWH], (*a).grade_comp, (*o).p_grade * e);
    (*a).m[M_GRADE_ENERGY_KWH] = kh.sum;
    (*a).grade_comp = kh.comp;
    let kb = kahan_add((*a).m[M_BRAKE_ENERGY_KWH], (*a).brake_comp, (*o).pt.p_brake * e);
    (*a).m[M_BRAKE_ENERGY_KWH] = kb.sum;
    (*a).brake_comp = kb.comp;
    let kbe = kahan_add((*a).m[M_BATTERY_ENERGY_KWH], (*a).battery_comp, (*o).pt.p_battery * e);
    (*a).m[M_BATTERY_ENERGY_KWH] = kbe.sum;
    (*a).battery_comp = kbe.comp;
    let kbl = kahan_add((*a).m[M_BATTERY_LOSS_KWH], (*a).battery_loss_comp, (*o).pt.p_battery_loss * e);
    (*a).m[M_BATTERY_LOSS_KWH] = kbl.sum;
    (*a).battery_loss_comp = kbl.comp;
    let kre = kahan_add((*a).m[M_REGEN_ENERGY_KWH], (*a).regen_comp, max(-(*o).pt.p_motor_elec, 0.0) * e);
    (*a).m[M_REGEN_ENERGY_KWH] = kre.sum;
    (*a).regen_comp = kre.comp;
    let kml = kahan_add((*a).m[M_MOTOR_LOSS_KWH], (*a).motor_loss_comp, ((*o).pt.p_motor_elec - p_motor) * e);
    (*a).m[M_MOTOR_LOSS_KWH] = kml.sum;
    (*a).motor_loss_comp = kml.comp;
    let kgen = kahan_add((*a).m[M_GENERATOR_ENERGY_KWH], (*a).generator_comp, (*o).pt.p_gen * e);
    (*a).m[M_GENERATOR_ENERGY_KWH] = kgen.sum;
    (*a).generator_comp = kgen.comp;
    let kf = kahan_add((*a).m[M_FUEL_USED_KG], (*a).fuel_comp, (*o).pt.fuel_rate * dt);
    (*a).m[M_FUEL_USED_KG] = kf.sum;
    (*a).fuel_comp = kf.comp;
    if (*o).pt.engine_on {
        (*a).engine_on_steps += 1u;
    }
    if (*o).pt.engine_start {
        (*a).m[M_ENGINE_STARTS] += 1.0;
    }
    if (*s).pt.soc < (*a).m[M_MIN_SOC] {
        (*a).m[M_MIN_SOC] = (*s).pt.soc;
    }
    let ev = (*o).v_ref - vx;
    let kev = kahan_add((*a).speed_err2, (*a).speed_err2_comp, ev * ev * dt);
    (*a).speed_err2 = kev.sum;
    (*a).speed_err2_comp = kev.comp;
    (*a).last_steer = (*o).steer;
    (*a).last_ay = (*o).ay;
}

// The metrics at the end of the run (the reference's `Accumulator::finish`).
fn metrics_finish(a: ptr<function, Accumulator>, m: ptr<function, Model>, s: ptr<function, State>) -> Outcome {
    var r = (*a).m;
    let dt = (*m).dt;
    let vx = (*s).vx;
    let vy = (*s).vy;
    let speed = sqrt(vx * vx + vy * vy);
    let beta = max(atan((*a).peak_slip_ratio), (*a).peak_beta_backward);
    // Both paths are Kahan sums (step.wgsl): the true sums are sum − comp.
    let ex = ((*s).x - (*s).kx) - ((*s).x_comp - (*s).kx_comp);
    let ey = ((*s).y - (*s).ky) - ((*s).y_comp - (*s).ky_comp);
    r[M_TIME_TO_SPEED_S] = select(nan_f32(), f32((*a).time_to_speed_step) * dt, (*a).time_to_speed_step != NO_STEP);
    r[M_TIME_GRIP_ABOVE_THRESHOLD_S] = f32((*a).grip_steps) * dt;
    r[M_LIFT_OFF_TIME_S] = f32((*a).lift_steps) * dt;
    r[M_PEAK_SIDESLIP_DEG] = beta * DEG_PER_RAD;
    r[M_MAX_PATH_DEVIATION_M] = sqrt((*a).peak_dev2);
    r[M_FINAL_SPEED_MPS] = speed;
    r[M_AVG_ACCEL_MPS2] = (speed - (*m).v0) / (*m).duration;
    r[M_FINAL_PATH_DEVIATION_M] = sqrt(ex * ex + ey * ey);
    r[M_FINAL_X_M] = (*s).x;
    r[M_FINAL_Y_M] = (*s).y;
    r[M_FINAL_HEADING_RAD] = (*s).heading;
    r[M_FINAL_YAW_RATE_RADPS] = (*s).yaw_rate;
    r[M_FINAL_STEER_RAD] = (*a).last_steer;
    r[M_FINAL_LAT_ACCEL_MPS2] = (*a).last_ay;
    let km = r[M_DISTANCE_M] / 1000.0;
    r[M_FINAL_SOC] = (*s).pt.soc;
    r[M_ELECTRIC_KWH_PER_100KM] = select(nan_f32(), 100.0 * r[M_BATTERY_ENERGY_KWH] / km, km > 0.0);
    r[M_FUEL_L_PER_100KM] = select(nan_f32(), 100.0 * (r[M_FUEL_USED_KG] / (*m).pt.fuel_density) / km, km > 0.0);
    r[M_ENGINE_ON_TIME_S] = f32((*a).engine_on_steps) * dt;
    r[M_RMS_SPEED_ERROR_KMH] = sqrt((*a).speed_err2 / (*m).duration) * 3.6;
    if (*m).pt.has_battery == 0u {
        r[M_BATTERY_ENERGY_KWH] = nan_f32();
        r[M_BATTERY_LOSS_KWH] = nan_f32();
        r[M_FINAL_SOC] = nan_f32();
        r[M_MIN_SOC] = nan_f32();
        r[M_REGEN_ENERGY_KWH] = nan_f32();
        r[M_MOTOR_LOSS_KWH] = nan_f32();
        r[M_ELECTRIC_KWH_PER_100KM] = nan_f32();
    }
    let kind = (*m).pt.kind;
    if kind != POWERTRAIN_SERIES_HYBRID {
        r[M_GENERATOR_ENERGY_KWH] = nan_f32();
        r[M_ENGINE_STARTS] = nan_f32();
    }
    if kind != POWERTRAIN_SERIES_HYBRID && kind != POWERTRAIN_COMBUSTION {
        r[M_FUEL_USED_KG] = nan_f32();
        r[M_FUEL_L_PER_100KM] = nan_f32();
        r[M_ENGINE_ON_TIME_S] = nan_f32();
    }
    if (*m).drive_cycle == 0u {
        r[M_RMS_SPEED_ERROR_KMH] = nan_f32();
    }
    return Outcome(STATUS_OK, (*s).k, r);
}
