// The model as one time step, and the entry point that advances every variant
// of a chunk by a bounded number of steps. Mirrors reference/src/step.rs
// (`step`, the list of its stages, with the same names and the same structs
// between them), then reference/src/step/driveline_solve.rs (stage 6's
// sub-stages), and the run loop of reference/src/sim.rs:
// 1. driver_inputs: steer δ, command and drive-cycle demand at time t;
// 2. steer_angles: Ackermann angles of the front wheels (UAB (1)–(2));
// 3. normal_loads: static split, longitudinal and lateral transfer from the
//    previous step's accelerations, quarter-car dynamic part (UAB (3)–(11));
// 4. slips: rolling radii (UAB (13)), wheel-centre velocities (UAB
//    (22)–(23)), slips κ and α;
// 5. tires: friction under each wheel (road), tire forces (magic formula or
//    exponential law, friction ellipse) and their slip stiffness;
// 6. driveline_solve: prime-mover torque, brakes, traction control and the
//    implicit wheel-spin update (sub-stages combustion_clutch,
//    drive_cycle_demand, prime_mover_torque, friction_brakes, traction_limit,
//    active_clutches, first_solve, traction_control, newton_iterations,
//    torque_passes);
// 7. wheel_update: the new wheel spins, the forces they pass to the body and
//    the wheels' energy flows;
// 8. powertrain_energy: the prime mover's outputs and the powertrain's energy
//    states (battery, genset, fuel, gear), explicitly;
// 9. body (UAB (17)–(19), (40)–(42)), kinematic_path (UAB (37)–(39)),
//    quarter_cars (UAB (9)–(10));
// 10. accumulate: metrics_update (metrics.wgsl) in `main`, after the
//     divergence test.
// Model, State and StepOut pass as pointers (the reference's & and &mut);
// the stage structs as values where a stage reads them, as pointers where it
// updates them (the reference's &mut).
//
// Loop budget (docs/gpu.md, host/src/gpu/context.rs
// `loop_iterations_per_step`): one step runs at most 1 + 7 loops of 4 wheels
// (normal_loads, slips, tires, traction_control's cut, wheel_update,
// quarter_cars; metrics_update), 4 × (MAX_PATCHES + 1) patch tests,
// newton_iterations × (1 + 4) Newton iterations, TORQUE_PASSES + 1 torque
// passes and 2 + newton_iterations + TORQUE_PASSES friction solves of
// ≤ 2 × (ACTIVE_SET_ITERATIONS + 1) iterations (coupled layouts only; the
// host uses a lower cap then); the host bounds the steps per dispatch so that
// a dispatch stays far below lavapipe's 65 535 loop iterations per
// invocation. The drive cycle's segment search, the motor-map and OCV
// lookups, the brakes and traction_control's slip test add no loop.

@group(0) @binding(0) var<storage, read> models: array<Model>;
@group(0) @binding(1) var<storage, read_write> states: array<State>;
@group(0) @binding(2) var<storage, read_write> accumulators: array<Accumulator>;
@group(0) @binding(3) var<storage, read_write> outcomes: array<Outcome>;
@group(0) @binding(4) var<uniform> dispatch: Dispatch;

// Advance one step of m.dt: the stages in order.
fn step(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>) {
    let t = f32((*s).k) * (*m).dt;
    (*o).t = t;
    let d = driver_inputs(m, s, o, t);
    let steer = steer_angles(m, d.steer);
    let loads = normal_loads(m, s, o);
    let wheels = slips(m, s, o, steer);
    var tires = tires(m, o, loads, wheels);
    let solved = driveline_solve(m, s, o, d, wheels, &tires);
    let forces = wheel_update(m, s, o, steer, wheels, tires, solved);
    powertrain_energy(m, s, o, loads, solved, forces);
    body(m, s, o, loads, forces);
    kinematic_path(m, s, steer);
    quarter_cars(m, s, loads);
    (*s).k += 1u;
}

// 1. The driver (driver.wgsl): steer δ and command at time t; on a drive
// cycle the force demand and the schedule's speed.
fn driver_inputs(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, t: f32) -> DriverOut {
    var cyc = CycleSample(0.0, 0.0);
    if (*m).drive_cycle != 0u {
        cyc = cycle_sample((*m).cycle_offset, (*m).cycle_len, t);
    }
    let seen = Sensed((*s).vx, (*s).yaw_rate, (*s).y, (*s).sin_heading, (*s).cos_heading);
    let d = driver((*m).driver, (*s).drv, t, seen, (*m).dt, cyc);
    (*s).drv = d.state;
    (*o).steer = d.steer;
    (*o).v_ref = d.v_ref;
    return d;
}

// The steer angle of each wheel (the rear ones do not steer); tan δ of the
// bicycle steer angle for the kinematic path.
struct SteerAngles {
    tan_d: f32,
    sin_d: vec4<f32>,
    cos_d: vec4<f32>,
}

// 2. Ackermann steer angles of the front wheels (UAB (1)–(2)): cot δ_l = cot δ − B/2L.
// Only tan δ_ij is needed: cos δ = 1/√(1 + tan²δ), sin δ = tan δ · cos δ.
fn steer_angles(m: ptr<function, Model>, steer: f32) -> SteerAngles {
    let tan_d = tan(steer);
    let bf = (*m).half_track[0];
    let tan_l = (*m).wheelbase * tan_d / ((*m).wheelbase - bf * tan_d);
    let tan_r = (*m).wheelbase * tan_d / ((*m).wheelbase + bf * tan_d);
    let cos_l = 1.0 / sqrt(1.0 + tan_l * tan_l);
    let cos_r = 1.0 / sqrt(1.0 + tan_r * tan_r);
    return SteerAngles(
        tan_d,
        vec4<f32>(tan_l * cos_l, tan_r * cos_r, 0.0, 0.0),
        vec4<f32>(cos_l, cos_r, 1.0, 1.0),
    );
}

// What the normal-load stage hands on besides o.fz: weight and drag (N),
// each wheel centre's global position (m), the road under it (height m, its
// rate m/s), and for the quarter cars the unsprung masses' motion and the
// forces on the unsprung masses and the body.
struct NormalLoads {
    mg: f32,
    drag: f32,
    gx: vec4<f32>,
    gy: vec4<f32>,
    q: vec4<f32>,
    qdot: vec4<f32>,
    axles: AxleMotion,
    unsprung_net: vec4<f32>,
    heave: f32,
}

// The axles' own roll per axle and pitch from the unsprung masses' heights,
// with their rates (the reference's `AxleMotion`).
struct AxleMotion {
    roll: vec2<f32>,
    roll_rate: vec2<f32>,
    pitch: f32,
    pitch_rate: f32,
}

// The axles' motion from the unsprung states; level without the quarter cars.
fn axle_motion(m: ptr<function, Model>, s: ptr<function, State>) -> AxleMotion {
    if (*m).quarter_car == 0u {
        return AxleMotion(vec2<f32>(0.0), vec2<f32>(0.0), 0.0, 0.0);
    }
    let half = 0.5;
    let zu = (*s).zu;
    let vzu = (*s).vzu;
    let bf = (*m).half_track[0];
    let br = (*m).half_track[1];
    let l = (*m).wheelbase;
    return AxleMotion(
        vec2<f32>((zu[0] - zu[1]) * half / bf, (zu[2] - zu[3]) * half / br),
        vec2<f32>((vzu[0] - vzu[1]) * half / bf, (vzu[2] - vzu[3]) * half / br),
        (zu[2] + zu[3] - zu[0] - zu[1]) * half / l,
        (vzu[2] + vzu[3] - vzu[0] - vzu[1]) * half / l,
    );
}

// 3. Normal loads (UAB (3)–(8), (11); docs/model.md §2): o.fz, o.lifted. The
// axle loads and each axle's left/right transfer from the body's pitch and
// roll and the direct parts through the pitch and roll centres (body_loads):
// on rigid corners the wheels' loads, saturated so that they add up to
// m g cos α; with the quarter cars what the suspension and links put on each
// corner, the wheels' loads the tires' (ride_loads).
fn normal_loads(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>) -> NormalLoads {
    let g = G_MPS2;
    let mg = (*m).mass * g;
    let drag = (*m).drag_k * (*s).vx * abs((*s).vx);
    let axles = axle_motion(m, s);
    let fz_body = body_loads(m, s, axles, drag);
    let sin_h = (*s).sin_heading;
    let cos_h = (*s).cos_heading;
    var l = NormalLoads(mg, drag, vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), axles, vec4<f32>(0.0), 0.0);
    if (*m).quarter_car != 0u {
        ride_loads(m, s, o, fz_body, &l);
    } else {
        var lifted = false;
        for (var i = 0u; i < 4u; i++) {
            l.gx[i] = (*s).x + (*m).wx[i] * cos_h - (*m).wy[i] * sin_h;
            l.gy[i] = (*s).y + (*m).wx[i] * sin_h + (*m).wy[i] * cos_h;
            lifted = lifted || fz_body[i] <= 0.0;
            (*o).fz[i] = max(fz_body[i], 0.0);
        }
        (*o).lifted = lifted;
    }
    return l;
}

// The quarter cars' part of stage 3 (the reference's `ride_loads`): the road
// under each wheel (its side's profile), the tire's load (0 where it would
// pull), the heave spring's force on the body and the net force on each
// unsprung mass.
fn ride_loads(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, corner: vec4<f32>, l: ptr<function, NormalLoads>) {
    let sin_h = (*s).sin_heading;
    let cos_h = (*s).cos_heading;
    let w = (*m).heave_share;
    let zu = (*s).zu;
    let vzu = (*s).vzu;
    let zu_mean = w[0] * zu[0] + w[1] * zu[1] + w[2] * zu[2] + w[3] * zu[3];
    let vzu_mean = w[0] * vzu[0] + w[1] * vzu[1] + w[2] * vzu[2] + w[3] * vzu[3];
    (*l).heave = (*m).heave_stiffness * (zu_mean - (*s).heave) + (*m).heave_damping * (vzu_mean - (*s).heave_rate);
    var lifted = false;
    for (var i = 0u; i < 4u; i++) {
        (*l).gx[i] = (*s).x + (*m).wx[i] * cos_h - (*m).wy[i] * sin_h;
        (*l).gy[i] = (*s).y + (*m).wx[i] * sin_h + (*m).wy[i] * cos_h;
        let h = height_at(m, (*l).gx[i], i % 2u);
        // Global X velocity of the wheel centre.
        let vwx = ((*s).vx - (*s).yaw_rate * (*m).wy[i]) * cos_h - ((*s).vy + (*s).yaw_rate * (*m).wx[i]) * sin_h;
        (*l).q[i] = h.q;
        (*l).qdot[i] = h.dq * vwx;
        let tire = (*m).fz_static[i] + (*m).k_t * (h.q - (*s).zu[i]) + (*m).c_t * ((*l).qdot[i] - (*s).vzu[i]);
        lifted = lifted || tire <= 0.0;
        (*o).fz[i] = max(tire, 0.0);
        (*l).unsprung_net[i] = (*o).fz[i] - corner[i] - (*m).heave_share[i] * (*l).heave;
    }
    (*o).lifted = lifted;
}

// The four loads the body puts down (N; FL, FR, RL, RR), through rigid
// corners onto the road or through the suspension and links onto the
// unsprung masses (the reference's `body_loads`): the longitudinal transfer
// and per axle the transfer to the right wheel from the body's pitch and
// roll relative to the axles'. On rigid corners saturated so that no load
// falls below 0, the roll moment an axle cannot take handed to the other
// (front, rear, front again); with the quarter cars not saturated.
fn body_loads(m: ptr<function, Model>, s: ptr<function, State>, axles: AxleMotion, drag: f32) -> vec4<f32> {
    let half = 0.5;
    let specific_x = (*s).ax + G_MPS2 * (*m).sin_grade;
    let pitch_moment = (*m).pitch_stiffness * ((*s).pitch - axles.pitch) + (*m).pitch_damping * ((*s).pitch_rate - axles.pitch_rate);
    let moment_x = (*m).pitch_direct * specific_x + drag * (*m).pitch_centre - pitch_moment;
    let roll_front = (*m).roll_direct[0] * (*s).ay + (*m).roll_stiffness[0] * ((*s).roll - axles.roll[0]) + (*m).roll_damping[0] * ((*s).roll_rate - axles.roll_rate[0]);
    let roll_rear = (*m).roll_direct[1] * (*s).ay + (*m).roll_stiffness[1] * ((*s).roll - axles.roll[1]) + (*m).roll_damping[1] * ((*s).roll_rate - axles.roll_rate[1]);
    let bf = (*m).half_track[0];
    let br = (*m).half_track[1];
    let want_front = roll_front / (bf + bf);
    let want_rear = roll_rear / (br + br);
    if (*m).quarter_car != 0u {
        let shift_free = moment_x / (*m).wheelbase;
        let hf = half * ((*m).fz_axle[0] - shift_free);
        let hr = half * ((*m).fz_axle[1] + shift_free);
        return vec4<f32>(hf - want_front, hf + want_front, hr - want_rear, hr + want_rear);
    }
    let shift = min(max(moment_x / (*m).wheelbase, -(*m).fz_axle[1]), (*m).fz_axle[0]);
    let half_front = half * ((*m).fz_axle[0] - shift);
    let half_rear = half * ((*m).fz_axle[1] + shift);
    let front0 = min(max(want_front, -half_front), half_front);
    let rear_want = want_rear + (want_front - front0) * bf / br;
    let rear = min(max(rear_want, -half_rear), half_rear);
    let front = min(max(front0 + (rear_want - rear) * br / bf, -half_front), half_front);
    return vec4<f32>(half_front - front, half_front + front, half_rear - rear, half_rear + rear);
}

// Each wheel's rolling radius (m), wheel-plane speed predicted at the end of
// the step and lateral speed (m/s), and the slip denominator (m/s).
struct WheelKinematics {
    radius: vec4<f32>,
    v_long: vec4<f32>,
    v_lat: vec4<f32>,
    den: vec4<f32>,
}

// Slip of wheel i at the end of the step for a wheel speed ω_i + Δω_i
// (the reference's `WheelKinematics::end_slip`).
fn end_slip(w: WheelKinematics, i: u32, wi: f32) -> f32 {
    return (wi * w.radius[i] - w.v_long[i]) / w.den[i];
}

// 4. Rolling radii (UAB (13)), wheel-centre velocities (UAB (22)–(23)) and
// slips: o.kappa, o.alpha (the slip angle after the lateral relaxation, also
// kept in s.alpha_lag).
fn slips(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, steer: SteerAngles) -> WheelKinematics {
    let half = 0.5;
    let dt = (*m).dt;
    var w = WheelKinematics(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
    for (var i = 0u; i < 4u; i++) {
        let fz = (*o).fz[i];
        let r = max((*m).r0 - fz / (*m).c_z, half * (*m).r0);
        let vxw = (*s).vx - (*s).yaw_rate * (*m).wy[i];
        let vyw = (*s).vy + (*s).yaw_rate * (*m).wx[i];
        let sd = steer.sin_d[i];
        let cd = steer.cos_d[i];
        // Wheel-plane speed predicted at the end of the step (the body is
        // integrated after the wheels): the slip is that of the end state.
        let dvxw = (*s).dvx - (*s).dyaw * (*m).wy[i];
        let dvyw = (*s).dvy + (*s).dyaw * (*m).wx[i];
        let vl = vxw * cd + vyw * sd + (dvxw * cd + dvyw * sd) * dt;
        let v_lat = -vxw * sd + vyw * cd;
        let dn = max(abs(vl), (*m).v_floor);
        let kappa = ((*s).omega[i] * r - vl) / dn;
        // The tire feels the kinematic slip angle through its lateral
        // relaxation length (a new state per wheel).
        let alpha_kin = -atan_f32(v_lat / dn);
        let alpha = relaxed_slip_angle((*m).tire[i / 2u], alpha_kin, (*s).alpha_lag[i], dn, dt);
        (*s).alpha_lag[i] = alpha;
        w.radius[i] = r;
        w.v_long[i] = vl;
        w.v_lat[i] = v_lat;
        w.den[i] = dn;
        (*o).kappa[i] = kappa;
        (*o).alpha[i] = alpha;
    }
    return w;
}

// The tires as the wheel-spin update sees them: their inputs, the torque
// each puts on its wheel (N·m) and its stabilising part −∂τ/∂ω (N·m·s/rad),
// both updated by the Newton iterations; rolling resistance (N); whether any
// wheel's spin–slip coupling is stiff enough to need Newton iterations.
struct Tires {
    tins: array<TireIn, 4>,
    tau: vec4<f32>,
    damping: vec4<f32>,
    rolling: vec4<f32>,
    stiff: bool,
}

// 5. Friction under each wheel (road), the axle's tire law at the wheel's
// load and surface (tire_input), tire forces and rolling resistance: o.tire,
// o.mu (the peak friction at the load).
fn tires(m: ptr<function, Model>, o: ptr<function, StepOut>, loads: NormalLoads, w: WheelKinematics) -> Tires {
    let dt = (*m).dt;
    let exponential = (*m).tire_exponential != 0u;
    var tr: Tires;
    tr.stiff = false;
    for (var i = 0u; i < 4u; i++) {
        let fz = (*o).fz[i];
        let r = w.radius[i];
        let vl = w.v_long[i];
        let dn = w.den[i];
        let sa = surface_at(m, loads.gx[i], loads.gy[i], i % 2u == 0u);
        let axle = (*m).tire[i / 2u];
        let tin = tire_input(axle, sa.s, sa.scale, fz, (*o).kappa[i], (*o).alpha[i]);
        let mu = tin.mu;
        let tf = tire_forces(tin, exponential);
        // Rolling resistance R_f = f R_z (UAB (12)) opposing the wheel's travel.
        tr.rolling[i] = (*m).f_roll * fz * (vl / max(abs(vl), (*m).v_roll_floor));
        tr.tins[i] = tin;
        // Largest slip stiffness the wheel can meet (at zero slip): decides
        // whether the spin update is stiff enough to need Newton iterations.
        let k0 = select(sa.s.b * sa.s.c, axle.exp_shape, exponential) * mu * fz;
        tr.stiff = tr.stiff || dt * r * r * k0 / dn > (*m).jw;
        tr.tau[i] = -r * tf.fx;
        // −∂τ/∂ω = r (∂F_x/∂κ)(r/den); only the stabilising part is implicit.
        tr.damping[i] = max(r * r * tf.dfx_dkappa / dn, 0.0);
        (*o).tire[i] = tf;
        (*o).mu[i] = mu;
    }
    return tr;
}

// The force and yaw moment the tires put on the body (body axes, N and N·m)
// and the friction brakes' dissipation (W).
struct BodyForces {
    fx: f32,
    fy: f32,
    mz: f32,
    p_brake: f32,
}

// 7. The wheels take their new spins: o.fx, o.drive_torque, o.kappa and the
// tires' energy flows at the end of the step; the differentials' input
// torques for next step's capacities.
fn wheel_update(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, steer: SteerAngles, w: WheelKinematics, tires: Tires, solved: Solved) -> BodyForces {
    let dt = (*m).dt;
    let dw = solved.dw;
    let last_eval_dw = solved.last_eval_dw;
    let tau_b = solved.brakes.tau;
    let k_b = solved.brakes.k;
    let shaft_end = compliance_end_of_step(solved.compliance, (*m).driveline, s, dt, solved.torque.shaft, dw);
    (*s).motor_speed = shaft_end[0];
    (*s).shaft_twist = shaft_end[1];
    var fx_body = 0.0;
    var fy_body = 0.0;
    var mz = 0.0;
    var p_slip = 0.0;
    var p_roll = 0.0;
    var p_brake = 0.0;
    for (var i = 0u; i < 4u; i++) {
        // Tire force at the end of the step, linearised about the last
        // evaluation: the wheel and the body feel the same force.
        let step_from_eval = dw[i] - last_eval_dw[i];
        let fx = (*o).tire[i].fx + tires.damping[i] * step_from_eval / w.radius[i];
        let brake_end = tau_b[i] - k_b[i] * step_from_eval;
        // Delivered driveline torque:
        // J_w Δω/dt = T_drive − r F_x(end of step) + T_brake.
        (*o).drive_torque[i] = (*m).jw * dw[i] / dt + w.radius[i] * fx - brake_end;
        (*o).kappa[i] = end_slip(w, i, (*s).omega[i] + dw[i]);
        (*s).omega[i] += dw[i];
        (*o).fx[i] = fx;
        // Energy flows at the end-of-step wheel speed: slip power F_x(ωr − v)
        // plus lateral sliding −F_y v_lat, rolling resistance. (The body has
        // not moved yet: v_lat is the one of the slips above.)
        p_slip += fx * ((*s).omega[i] * w.radius[i] - w.v_long[i]) - (*o).tire[i].fy * w.v_lat[i];
        p_roll += tires.rolling[i] * w.v_long[i];
        p_brake -= brake_end * (*s).omega[i];
        let fxw = fx - tires.rolling[i];
        let sd = steer.sin_d[i];
        let cd = steer.cos_d[i];
        let fxb = fxw * cd - (*o).tire[i].fy * sd;
        let fyb = fxw * sd + (*o).tire[i].fy * cd;
        fx_body += fxb;
        fy_body += fyb;
        mz += (*m).wx[i] * fyb - (*m).wy[i] * fxb;
    }
    (*o).p_tire_slip = p_slip;
    (*o).p_rolling = p_roll;
    // Input torques of the differentials, for next step's capacities.
    let td = (*o).drive_torque;
    let front_in = td[0] + td[1];
    let rear_in = td[2] + td[3];
    (*s).diff_input_prev = (*s).diff_input;
    (*s).diff_input[0] = front_in;
    (*s).diff_input[2] = rear_in;
    (*s).diff_input[1] = front_in / (*m).driveline.final_front + rear_in / (*m).driveline.final_rear;
    return BodyForces(fx_body, fy_body, mz, p_brake);
}

// 8. The prime mover's outputs, the gear loss, drag and grade power, and the
// powertrain's energy states (explicit, after the wheels fixed the torque).
fn powertrain_energy(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, loads: NormalLoads, solved: Solved, forces: BodyForces) {
    let dt = (*m).dt;
    let tm = solved.torque.tm;
    let shaft = solved.torque.shaft;
    let omega_m = solved.omega_m;
    let c = solved.clutch;
    let kind = (*m).pt.kind;
    let combustion = kind == POWERTRAIN_COMBUSTION;
    (*o).motor_torque = tm;
    (*o).shaft_torque = shaft;
    (*o).motor_speed = select(omega_m, c.w_engine, combustion);
    (*o).p_gear_loss = (tm * c.ig - shaft) * omega_m;
    (*o).p_drag = loads.drag * (*s).vx;
    (*o).p_grade = loads.mg * (*m).sin_grade * (*s).vx;
    (*o).pt.p_brake = forces.p_brake;
    (*o).pt.p_motor_elec = 0.0;
    (*o).pt.p_battery = 0.0;
    (*o).pt.p_battery_loss = 0.0;
    (*o).pt.p_gen = 0.0;
    (*o).pt.fuel_rate = 0.0;
    (*o).pt.engine_on = false;
    (*o).pt.engine_start = false;
    if kind == POWERTRAIN_ELECTRIC || kind == POWERTRAIN_SERIES_HYBRID {
        var p_gen = 0.0;
        if kind == POWERTRAIN_SERIES_HYBRID {
            let gs = genset_step(m, s, dt);
            p_gen = gs.p_gen;
            (*o).pt.fuel_rate = gs.fuel_rate;
            (*o).pt.engine_on = gs.engine_on;
            (*o).pt.engine_start = gs.engine_start;
        }
        let p_motor = motor_electric_power(m, tm, omega_m);
        let p_term = p_motor + (*m).pt.aux - p_gen;
        let bs = battery_step(m, (*s).pt.soc, (*s).pt.soc_comp, p_term, dt);
        (*s).pt.soc = bs.soc;
        (*s).pt.soc_comp = bs.soc_comp;
        (*o).pt.p_motor_elec = p_motor;
        (*o).pt.p_gen = p_gen;
        (*o).pt.p_battery = p_term;
        (*o).pt.p_battery_loss = bs.loss;
    } else if combustion {
        // The engine runs all the time: fuelled while it delivers torque or
        // idles behind a slipping clutch; fuel cut while engine braking.
        let fuelled = tm > 0.0 || !c.locked;
        (*o).pt.engine_on = fuelled;
        (*o).pt.fuel_rate = select(0.0, fuel_rate(m, max(tm, 0.0), c.w_engine), fuelled);
        let w_next = c.ig * shaft_speed((*m).driveline, (*s).motor_speed, (*s).omega);
        shift(m, s, w_next, solved.command, dt);
    }
}

// 9. The body (UAB (17)–(19)): accelerations with the tire forces the
// wheels felt, explicit update of v_x, v_y, ω_z, then the pose with the new
// velocities (UAB (40)–(42)). Kahan sums (f32 adaptation, docs/gpu.md): near
// a steady state the same increment rounds the same way every step.
fn body(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, loads: NormalLoads, f: BodyForces) {
    let dt = (*m).dt;
    let ax = (f.fx - loads.drag - loads.mg * (*m).sin_grade) / (*m).mass;
    let ay = f.fy / (*m).mass;
    let yaw_acc = f.mz / (*m).yaw_inertia;
    let dvx = ax + (*s).yaw_rate * (*s).vy;
    let dvy = ay - (*s).yaw_rate * (*s).vx;
    let kvx = kahan_add((*s).vx, (*s).vx_comp, dvx * dt);
    (*s).vx = kvx.sum;
    (*s).vx_comp = kvx.comp;
    let kvy = kahan_add((*s).vy, (*s).vy_comp, dvy * dt);
    (*s).vy = kvy.sum;
    (*s).vy_comp = kvy.comp;
    let kyr = kahan_add((*s).yaw_rate, (*s).yaw_rate_comp, yaw_acc * dt);
    (*s).yaw_rate = kyr.sum;
    (*s).yaw_rate_comp = kyr.comp;
    (*s).dvx = dvx;
    (*s).dvy = dvy;
    (*s).dyaw = yaw_acc;
    (*s).ax += (*m).transfer_alpha * (ax - (*s).ax);
    (*s).ay += (*m).transfer_alpha * (ay - (*s).ay);
    (*o).ax = ax;
    (*o).ay = ay;
    (*o).yaw_accel = yaw_acc;
    roll_pitch(m, s, loads);
    let kh = kahan_add((*s).heading, (*s).heading_comp, (*s).yaw_rate * dt);
    (*s).heading = kh.sum;
    (*s).heading_comp = kh.comp;
    let sin_h1 = sin((*s).heading);
    let cos_h1 = cos((*s).heading);
    (*s).sin_heading = sin_h1;
    (*s).cos_heading = cos_h1;
    let kx = kahan_add((*s).x, (*s).x_comp, ((*s).vx * cos_h1 - (*s).vy * sin_h1) * dt);
    (*s).x = kx.sum;
    (*s).x_comp = kx.comp;
    let ky = kahan_add((*s).y, (*s).y_comp, ((*s).vx * sin_h1 + (*s).vy * cos_h1) * dt);
    (*s).y = ky.sum;
    (*s).y_comp = ky.comp;
}

// The sprung mass's roll and pitch (part of stage 9), driven by the
// accelerations the load transfer uses, each by backward Euler in its linear
// terms (the drive explicit), stable at any dt; with the quarter cars the
// axles' roll and pitch join the drives.
fn roll_pitch(m: ptr<function, Model>, s: ptr<function, State>, loads: NormalLoads) {
    let dt = (*m).dt;
    let ax = loads.axles;
    let k = (*m).roll_stiffness_net;
    let c = (*m).roll_damping[0] + (*m).roll_damping[1];
    let h = dt / (*m).roll_inertia;
    var drive = (*m).roll_arm_mass * (*s).ay - k * (*s).roll;
    if (*m).quarter_car != 0u {
        drive += (*m).roll_stiffness[0] * ax.roll[0] + (*m).roll_damping[0] * ax.roll_rate[0];
        drive += (*m).roll_stiffness[1] * ax.roll[1] + (*m).roll_damping[1] * ax.roll_rate[1];
    }
    (*s).roll_rate = ((*s).roll_rate + h * drive) / (1.0 + h * (c + dt * k));
    (*s).roll += (*s).roll_rate * dt;
    let kp = (*m).pitch_stiffness_net;
    let hp = dt / (*m).pitch_inertia;
    let specific_x = (*s).ax + G_MPS2 * (*m).sin_grade;
    var drive_p = -((*m).pitch_arm_mass * specific_x + loads.drag * (*m).pitch_drag_arm) - kp * (*s).pitch;
    if (*m).quarter_car != 0u {
        drive_p += (*m).pitch_stiffness * ax.pitch + (*m).pitch_damping * ax.pitch_rate;
    }
    (*s).pitch_rate = ((*s).pitch_rate + hp * drive_p) / (1.0 + hp * ((*m).pitch_damping + dt * kp));
    (*s).pitch += (*s).pitch_rate * dt;
}

// 9b. Kinematic path (UAB (37)–(39)): tan β = b tan δ / L and speed
// v_x / cos β (Kahan sums as in body).
fn kinematic_path(m: ptr<function, Model>, s: ptr<function, State>, steer: SteerAngles) {
    let dt = (*m).dt;
    let tan_d = steer.tan_d;
    let tan_beta = (*m).b * tan_d / (*m).wheelbase;
    let kkh = kahan_add((*s).kheading, (*s).kheading_comp, (*s).vx * tan_d / (*m).wheelbase * dt);
    (*s).kheading = kkh.sum;
    (*s).kheading_comp = kkh.comp;
    let sin_k = sin((*s).kheading);
    let cos_k = cos((*s).kheading);
    let kkx = kahan_add((*s).kx, (*s).kx_comp, (*s).vx * (cos_k - tan_beta * sin_k) * dt);
    (*s).kx = kkx.sum;
    (*s).kx_comp = kkx.comp;
    let kky = kahan_add((*s).ky, (*s).ky_comp, (*s).vx * (sin_k + tan_beta * cos_k) * dt);
    (*s).ky = kky.sum;
    (*s).ky_comp = kky.comp;
}

// 9c. Quarter cars (UAB (9)–(10), coupled to the body), semi-implicit
// Euler: each unsprung mass under its net force, and the body's heave.
fn quarter_cars(m: ptr<function, Model>, s: ptr<function, State>, loads: NormalLoads) {
    let dt = (*m).dt;
    if (*m).quarter_car != 0u {
        for (var i = 0u; i < 4u; i++) {
            (*s).vzu[i] += loads.unsprung_net[i] / (*m).m_unsprung * dt;
            (*s).zu[i] += (*s).vzu[i] * dt;
        }
        (*s).heave_rate += loads.heave / (*m).sprung_mass * dt;
        (*s).heave += (*s).heave_rate * dt;
    }
}

// ---- 6. The driveline solve and its sub-stages (reference
// reference/src/step/driveline_solve.rs, in the same order). ----

// The combustion path: engine → launch clutch → gear i_g → the driveline's
// input shaft (ω_m). i_g (1 on the other paths), the kinematic engine speed
// i_g ω_m and the engine's (rad/s), and whether the clutch is locked.
struct Clutch {
    ig: f32,
    w_kin: f32,
    locked: bool,
    w_engine: f32,
}

// The prime mover's command (throttle or fraction of the motor envelope) and
// the brake torque demanded of all wheels together (N·m).
struct Demand {
    command: f32,
    brake_demand: f32,
}

// Prime-mover torque (motor or engine, N·m) and the torque it puts on the
// driveline's input shaft (N·m).
struct Torques {
    tm: f32,
    shaft: f32,
}

// The friction brakes: the torque they take over from regeneration (N·m),
// each wheel's brake torque (N·m) and regularisation stiffness −∂τ_b/∂ω
// (N·m·s/rad) at the current evaluation point.
struct Brakes {
    fric: f32,
    tau: vec4<f32>,
    k: vec4<f32>,
}

// The implicit wheel-spin update as the driveline solve refines it: tire
// plus brake torques and stiffnesses at the evaluation point, the input
// torques predicted for the capacities, the coupling bounds, the prepared
// system (coupled layouts), the solution and the point it was linearised
// about.
struct SpinSolve {
    tau_s: vec4<f32>,
    damp_s: vec4<f32>,
    predicted: vec3<f32>,
    bounds: CouplingBounds,
    prep: DrivePrep,
    sol: DriveSolve,
    last_eval_dw: vec4<f32>,
}

// What the driveline solve hands on: motor speed (rad/s), the clutch, the
// command, the torques, the brakes and the wheel-spin update Δω with the
// point the tires were last evaluated at (rad/s).
// The driveline's torsional compliance in this step's implicit update (the
// reference's `Compliance`): backward Euler on J ω̇_m = T − T_DL with
// T_DL = K φ + β (ω_m − Σ c_i ω_i) gives the wheel update J_eff = J q/(J + q)
// and T_eff = (J S + q T)/(J + q), q = (K dt + β) dt, S = K φ + (K dt + β)(ω_m − Σ c_i ω_i).
struct Compliance {
    on: bool,
    share: f32,
    held: f32,
    inertia: f32,
    gain: f32,
    keep: f32,
}

fn compliance_of(dl: DrivelineModel, s: ptr<function, State>, dt: f32) -> Compliance {
    if !compliant(dl) {
        return Compliance(false, 1.0, 0.0, 0.0, 0.0, 0.0);
    }
    let k_step = dl.shaft_stiffness * dt + dl.shaft_damping;
    let q = k_step * dt;
    let rate = (*s).motor_speed - motor_speed(dl, (*s).omega);
    let spring = dl.shaft_stiffness * (*s).shaft_twist + k_step * rate;
    let den = dl.jm + q;
    return Compliance(true, q / den, dl.jm * spring / den, dl.jm * q / den, dt / den, dl.jm / den);
}

// The shaft torque the wheel update sees for a shaft torque t (N·m).
fn effective_shaft(c: Compliance, t: f32) -> f32 {
    return select(t, c.held + c.share * t, c.on);
}

// The end-of-step motor shaft speed (rad/s) and twist (rad) after the wheel
// update dw with the shaft torque `shaft` (the reference's
// `Compliance::end_of_step`: the twist rate without cancellation).
fn compliance_end_of_step(c: Compliance, dl: DrivelineModel, s: ptr<function, State>, dt: f32, shaft: f32, dw: vec4<f32>) -> vec2<f32> {
    let omega = (*s).omega;
    let rigid = motor_speed(dl, array<f32, 4>(omega[0] + dw[0], omega[1] + dw[1], omega[2] + dw[2], omega[3] + dw[3]));
    if !c.on {
        return vec2<f32>(rigid, 0.0);
    }
    let rate = c.gain * (shaft - dl.shaft_stiffness * (*s).shaft_twist) + c.keep * ((*s).motor_speed - rigid);
    return vec2<f32>(rigid + rate, (*s).shaft_twist + dt * rate);
}

struct Solved {
    omega_m: f32,
    compliance: Compliance,
    clutch: Clutch,
    command: f32,
    torque: Torques,
    brakes: Brakes,
    dw: vec4<f32>,
    last_eval_dw: vec4<f32>,
}

// The wheel speeds at the start of the step, and the stick set the last
// step ended with (the friction solve's warm start).
fn wheel_speeds(s: ptr<function, State>) -> vec4<f32> {
    return vec4<f32>((*s).omega[0], (*s).omega[1], (*s).omega[2], (*s).omega[3]);
}

fn last_stick(s: ptr<function, State>) -> vec3<bool> {
    return vec3<bool>((*s).stick[0] != 0u, (*s).stick[1] != 0u, (*s).stick[2] != 0u);
}

// 6. The driveline: prime-mover torque at the current motor speed, brakes,
// traction control and the implicit wheel-spin update (driveline.wgsl).
fn driveline_solve(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, d: DriverOut, w: WheelKinematics, tires: ptr<function, Tires>) -> Solved {
    var dl = (*m).driveline;
    let omega_m = shaft_speed(dl, (*s).motor_speed, (*s).omega);
    let combustion = (*m).pt.kind == POWERTRAIN_COMBUSTION;
    let clutch = combustion_clutch(m, s, omega_m);
    // The motor's torque envelope at this speed (electric and ideal paths):
    // the drive cycle's capacity, the command's torque, the regeneration cap.
    var envelope = 0.0;
    if !combustion {
        envelope = motor_envelope(dl, omega_m);
    }
    let demand = drive_cycle_demand(m, s, d, clutch, envelope);
    var torque = prime_mover_torque(m, s, clutch, demand, envelope, omega_m);
    var brakes = friction_brakes(m, s, torque.shaft, demand.brake_demand);
    // The driveline with the engine's inertia where the clutch is locked.
    if combustion {
        dl.jm = dl.jm + select(0.0, (*m).pt.e_inertia * clutch.ig * clutch.ig, clutch.locked);
    }
    let tc_active = traction_limit(m, s, &torque);
    active_clutches(dl, s, (*m).dt);
    // A compliant driveline solves the wheels with J_eff and T_eff.
    let compliance = compliance_of(dl, s, (*m).dt);
    if compliance.on {
        dl.jm = compliance.inertia;
    }
    var spins = first_solve(m, dl, s, *tires, brakes, effective_shaft(compliance, torque.shaft));
    traction_control(m, dl, s, w, tc_active, compliance, &torque, &spins);
    let shaft_eff = effective_shaft(compliance, torque.shaft);
    newton_iterations(m, dl, s, o, w, tires, &brakes, shaft_eff, &spins);
    torque_passes(m, dl, s, o, w, *tires, brakes, &spins);
    let sol = spins.sol;
    (*s).stick = array<u32, 3>(select(0u, 1u, sol.stick[0]), select(0u, 1u, sol.stick[1]), select(0u, 1u, sol.stick[2]));
    (*o).coupling_torque = array<f32, 3>(sol.torque[0], sol.torque[1], sol.torque[2]);
    (*o).coupling_slip = array<f32, 3>(sol.slip_end[0], sol.slip_end[1], sol.slip_end[2]);
    return Solved(omega_m, compliance, clutch, demand.command, torque, brakes, sol.dw, spins.last_eval_dw);
}

// 6a. The launch clutch slips while i_g ω_m is below idle; the engine's
// inertia joins the driveline (J_e i_g²) once it is locked.
fn combustion_clutch(m: ptr<function, Model>, s: ptr<function, State>, omega_m: f32) -> Clutch {
    let ig = select(1.0, gear_ratio(m, (*s).pt.gear), (*m).pt.kind == POWERTRAIN_COMBUSTION);
    let w_kin = ig * omega_m;
    return Clutch(ig, w_kin, w_kin >= (*m).pt.e_idle, max(w_kin, (*m).pt.e_idle));
}

// 6b. Drive cycle: the driver's force demand becomes an accelerator command
// (fraction of what the prime mover can give now) or a brake demand; the
// other maneuvers keep the driver's command.
fn drive_cycle_demand(m: ptr<function, Model>, s: ptr<function, State>, d: DriverOut, clutch: Clutch, envelope: f32) -> Demand {
    let combustion = (*m).pt.kind == POWERTRAIN_COMBUSTION;
    let ig = clutch.ig;
    var command = d.command;
    var brake_demand = 0.0;
    if (*m).drive_cycle != 0u && combustion {
        // Engine braking first: the throttle that gives the wanted wheel
        // torque, the friction brakes only for what engine braking lacks.
        let wheel_torque = d.force_demand * (*m).r0;
        let eff = (*m).pt.gb_eff * (*m).driveline.eta;
        let per_te = ig * (*m).sum_c;
        let te_req = select(wheel_torque * eff / max(per_te, DEMAND_DIVISOR_FLOOR), wheel_torque / max(per_te * eff, DEMAND_DIVISOR_FLOOR), wheel_torque >= 0.0);
        let fric = select(0.0, (*m).pt.e_friction, clutch.locked);
        if te_req >= -fric {
            let raw = (te_req + fric) / max(engine_max_torque(m, clutch.w_engine) + fric, DEMAND_DIVISOR_FLOOR);
            command = min(raw, 1.0);
            (*s).drv.saturated = select(0u, 1u, raw > 1.0 && d.force_demand > 0.0);
        } else {
            let rest = -wheel_torque - fric * per_te / eff;
            command = 0.0;
            brake_demand = min(rest, (*m).pt.brake_max);
            (*s).drv.saturated = select(0u, 1u, rest > (*m).pt.brake_max);
        }
    } else if (*m).drive_cycle != 0u {
        let wheel_torque = d.force_demand * (*m).r0;
        let capacity = envelope * (*m).driveline.eta * (*m).sum_c;
        if wheel_torque >= 0.0 {
            let raw = wheel_torque / max(capacity, DEMAND_DIVISOR_FLOOR);
            command = min(raw, 1.0);
            (*s).drv.saturated = select(0u, 1u, raw > 1.0 && d.force_demand > 0.0);
        } else {
            brake_demand = min(-wheel_torque, (*m).pt.brake_max);
            (*s).drv.saturated = select(0u, 1u, -wheel_torque > (*m).pt.brake_max);
        }
    }
    return Demand(command, brake_demand);
}

// 6c. The prime mover's torque and the shaft torque it gives through the
// gearing: the engine through clutch and gear, or the motor within its
// envelope and the battery's limits, regenerating first when braking.
fn prime_mover_torque(m: ptr<function, Model>, s: ptr<function, State>, clutch: Clutch, demand: Demand, envelope: f32, omega_m: f32) -> Torques {
    let eta = (*m).driveline.eta;
    var tm: f32;
    var shaft: f32;
    if (*m).pt.kind == POWERTRAIN_COMBUSTION {
        let throttle = clamp(demand.command, 0.0, 1.0);
        // Full load to engine braking, continuously, through a locked clutch;
        // nothing is dragged through a slipping one.
        let te = engine_torque(m, throttle, clutch.w_engine, clutch.locked);
        let eff = (*m).pt.gb_eff * eta;
        let ig = clutch.ig;
        tm = te;
        shaft = select(te * ig / eff, te * ig * eff, te >= 0.0);
    } else {
        tm = demand.command * envelope;
        // Regeneration first, up to the motor envelope and what the battery
        // accepts, its share fading out linearly below the fade speed; the
        // friction brakes take the rest.
        if demand.brake_demand > 0.0 {
            let fade = select(1.0, min(abs((*s).vx) / (*m).pt.regen_fade, 1.0), (*m).pt.regen_fade > 0.0);
            let want = demand.brake_demand * eta / (*m).sum_c;
            tm = -min(want * fade, envelope) * sign(omega_m);
        }
        if (*m).pt.has_battery != 0u {
            tm = limit_by_battery(m, (*s).pt.soc, (*s).pt.p_gen, tm, omega_m);
        }
        // Gearing efficiency: η in traction, 1/η in regeneration (UAB (44)).
        let motoring = tm * omega_m >= 0.0;
        shaft = select(tm / eta, tm * eta, motoring);
    }
    return Torques(tm, shaft);
}

// 6d. Friction brakes: what regeneration did not cover, shared by the
// wheels, with a regularised sign of the wheel speed (implicit below the
// floor).
fn friction_brakes(m: ptr<function, Model>, s: ptr<function, State>, shaft: f32, brake_demand: f32) -> Brakes {
    let regen_wheel = select(0.0, -shaft * (*m).sum_c, shaft < 0.0);
    let brake_fric = max(brake_demand - regen_wheel, 0.0);
    var b = Brakes(brake_fric, vec4<f32>(0.0), vec4<f32>(0.0));
    if brake_fric > 0.0 {
        b = brake_at(m, brake_fric, wheel_speeds(s));
    }
    return b;
}

// Friction-brake torques of the four wheels and their regularisation
// stiffness −∂τ_b/∂ω at wheel speeds w (the reference's `brake_at`, wheel
// by wheel there).
fn brake_at(m: ptr<function, Model>, brake_fric: f32, w: vec4<f32>) -> Brakes {
    let share = vec4<f32>((*m).pt.brake_share[0], (*m).pt.brake_share[1], (*m).pt.brake_share[2], (*m).pt.brake_share[3]);
    let b = brake_fric * share;
    let x = w / (*m).brake_floor;
    let k = select(vec4<f32>(0.0), b / (*m).brake_floor, abs(x) < vec4<f32>(1.0));
    return Brakes(brake_fric, -b * clamp(x, vec4<f32>(-1.0), vec4<f32>(1.0)), k);
}

// 6e. The traction control starts from the torque it allowed last step,
// raised at most at its recovery rate, so that each step's cut is a small
// correction. Whether it is active this step.
fn traction_limit(m: ptr<function, Model>, s: ptr<function, State>, torque: ptr<function, Torques>) -> bool {
    let tc_active = (*m).slip_limit > 0.0 && (*torque).shaft > 0.0;
    if tc_active {
        let allowed = max((*s).tc_torque, 0.0) + (*m).tc_rate * (*m).dt;
        if (*torque).shaft > allowed {
            (*torque).tm = (*torque).tm * allowed / (*torque).shaft;
            (*torque).shaft = allowed;
        }
    }
    return tc_active;
}

// 6f. Active clutches: capacity follows K·|Δω| through the hydraulic lag.
fn active_clutches(dl: DrivelineModel, s: ptr<function, State>, dt: f32) {
    let omega0 = wheel_speeds(s);
    (*s).clutch_cap[0] = active_capacity(dl, 0u, omega0, (*s).clutch_cap[0], dt);
    (*s).clutch_cap[1] = active_capacity(dl, 1u, omega0, (*s).clutch_cap[1], dt);
    (*s).clutch_cap[2] = active_capacity(dl, 2u, omega0, (*s).clutch_cap[2], dt);
}

// 6g. The first implicit wheel-spin update, linearised about the start of
// the step, with the capacities of the input torques predicted by linear
// extrapolation of the last two steps while an input torque grows in
// magnitude, else held (see the reference's `first_solve`). Layouts with coupling elements keep the
// prepared (factorised) system, so the traction control and the torque
// passes only redo the cheap part.
fn first_solve(m: ptr<function, Model>, dl: DrivelineModel, s: ptr<function, State>, tires: Tires, brakes: Brakes, shaft: f32) -> SpinSolve {
    let omega0 = wheel_speeds(s);
    var spins: SpinSolve;
    spins.tau_s = tires.tau + brakes.tau;
    spins.damp_s = tires.damping + brakes.k;
    let clutch_cap = vec3<f32>((*s).clutch_cap[0], (*s).clutch_cap[1], (*s).clutch_cap[2]);
    let last_input = vec3<f32>((*s).diff_input[0], (*s).diff_input[1], (*s).diff_input[2]);
    let prev_input = vec3<f32>((*s).diff_input_prev[0], (*s).diff_input_prev[1], (*s).diff_input_prev[2]);
    spins.predicted = last_input + select(vec3<f32>(0.0), last_input - prev_input, abs(last_input) > abs(prev_input));
    spins.bounds = coupling_bounds(dl, omega0, spins.predicted, clutch_cap);
    spins.last_eval_dw = vec4<f32>(0.0);
    solve_spins(&spins, m, dl, omega0, shaft, last_stick(s));
    return spins;
}

// The wheel-spin update's inputs with the solve's torques and stiffnesses,
// linearised about `eval_dw` (reference `SpinSolve::inputs`).
fn spin_inputs(spins: ptr<function, SpinSolve>, m: ptr<function, Model>, shaft: f32, omega0: vec4<f32>, eval_dw: vec4<f32>) -> SpinInputs {
    return SpinInputs((*m).jw, (*m).dt, shaft, omega0, (*spins).tau_s, (*spins).damp_s, eval_dw);
}

// Solve the wheel spins linearised about spins.last_eval_dw with its torques,
// stiffnesses and bounds, from the stick-set guess `stick`; layouts with
// coupling elements keep the prepared (factorised) system.
fn solve_spins(spins: ptr<function, SpinSolve>, m: ptr<function, Model>, dl: DrivelineModel, omega0: vec4<f32>, shaft: f32, stick: vec3<bool>) {
    let u = spin_inputs(spins, m, shaft, omega0, (*spins).last_eval_dw);
    if dl.has_couplings != 0u {
        (*spins).prep = prepare_driveline(dl, u, (*spins).bounds);
        (*spins).sol = finish_driveline(dl, (*m).dt, omega0, (*spins).prep, (*spins).bounds, stick);
    } else {
        (*spins).sol = solve_open(dl, u);
    }
}

// 6h. Traction control (ideal slip limiter): cut a positive shaft torque to
// what keeps every wheel's end-of-step slip at or below the limit, using the
// sensitivity ∂Δω/∂T_shaft of the same solve; then solve again.
fn traction_control(m: ptr<function, Model>, dl: DrivelineModel, s: ptr<function, State>, w: WheelKinematics, tc_active: bool, compliance: Compliance, torque: ptr<function, Torques>, spins: ptr<function, SpinSolve>) {
    let dt = (*m).dt;
    let omega0 = wheel_speeds(s);
    let coupled = dl.has_couplings != 0u;
    // Every wheel's end-of-step slip at once (end_slip of each wheel).
    let k_ends = ((omega0 + (*spins).sol.dw) * w.radius - w.v_long) / w.den;
    let over = any(k_ends > vec4<f32>((*m).slip_limit));
    if tc_active && over {
        var sens: vec4<f32>;
        if coupled {
            sens = shaft_sensitivity(dl, dt, (*spins).prep, (*spins).sol.stick);
        } else {
            sens = open_sensitivity(dl, (*m).jw, dt, (*spins).damp_s);
        }
        var cut = 0.0;
        for (var i = 0u; i < 4u; i++) {
            let k_end = end_slip(w, i, (*s).omega[i] + (*spins).sol.dw[i]);
            let dk_dt = w.radius[i] / w.den[i] * sens[i];
            if dk_dt > TC_SLIP_RATE_FLOOR && k_end > (*m).slip_limit {
                cut = max(cut, (k_end - (*m).slip_limit) / dk_dt);
            }
        }
        // The cut the wheels need comes off the motor torque; on a compliant
        // driveline only its share reaches the wheels this step.
        cut = min(cut, (*torque).shaft);
        if cut > 0.0 {
            let ratio = ((*torque).shaft - cut) / (*torque).shaft;
            (*torque).shaft -= cut;
            (*torque).tm *= ratio;
            if coupled {
                (*spins).prep = shift_shaft(dl, (*spins).prep, -select(cut, compliance.share * cut, compliance.on));
                (*spins).sol = finish_driveline(dl, dt, omega0, (*spins).prep, (*spins).bounds, last_stick(s));
            } else {
                (*spins).sol = solve_open(dl, spin_inputs(spins, m, effective_shaft(compliance, (*torque).shaft), omega0, vec4<f32>(0.0)));
            }
        }
    }
    if tc_active {
        (*s).tc_torque = (*torque).shaft;
    }
}

// 6i. Newton iterations: re-evaluate the longitudinal tire force at the new
// wheel speeds and solve again, where the spin–slip coupling can be stiff
// (dt·r²·∂F/∂κ|₀/v > J_w: low speed, launch). newton_iterations is a cap:
// the iteration stops once no wheel's end-of-step slip moved by more than
// NEWTON_TOLERANCE.
fn newton_iterations(m: ptr<function, Model>, dl: DrivelineModel, s: ptr<function, State>, o: ptr<function, StepOut>, w: WheelKinematics, tires: ptr<function, Tires>, brakes: ptr<function, Brakes>, shaft: f32, spins: ptr<function, SpinSolve>) {
    let omega0 = wheel_speeds(s);
    let iterations = select(0u, (*m).newton_iterations, (*tires).stiff);
    // Slip of each wheel at its last evaluation (the start of the step first).
    var eval_slip = (*o).kappa;
    for (var it = 0u; it < iterations; it++) {
        reevaluate_tires(m, s, o, w, tires, brakes, spins, &eval_slip);
        (*spins).tau_s = (*tires).tau + (*brakes).tau;
        (*spins).damp_s = (*tires).damping + (*brakes).k;
        solve_spins(spins, m, dl, omega0, shaft, (*spins).sol.stick);
        let moved = w.radius * abs((*spins).sol.dw - (*spins).last_eval_dw) / w.den;
        if max(max(moved[0], moved[1]), max(moved[2], moved[3])) <= NEWTON_TOLERANCE {
            break;
        }
    }
}

// One Newton iteration's evaluation of the tires (and brakes) at the wheel
// speeds of the last solve: o.tire, the tires' torques and stiffnesses.
fn reevaluate_tires(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>, w: WheelKinematics, tires: ptr<function, Tires>, brakes: ptr<function, Brakes>, spins: ptr<function, SpinSolve>, eval_slip: ptr<function, array<f32, 4>>) {
    let exponential = (*m).tire_exponential != 0u;
    for (var i = 0u; i < 4u; i++) {
        var tin = (*tires).tins[i];
        let k = end_slip(w, i, (*s).omega[i] + (*spins).sol.dw[i]);
        // A slip that changed sign since the last evaluation is evaluated
        // at zero slip instead, the inflection point of both slip laws
        // (reference driveline_solve.rs: Newton steps across it can cycle).
        if k * (*eval_slip)[i] < 0.0 {
            (*spins).last_eval_dw[i] = w.v_long[i] / w.radius[i] - (*s).omega[i];
            tin.kappa = 0.0;
        } else {
            (*spins).last_eval_dw[i] = (*spins).sol.dw[i];
            tin.kappa = k;
        }
        (*eval_slip)[i] = tin.kappa;
        let lf = long_force(tin, exponential);
        let tf = combine(lf.f, (*o).tire[i].fy0, lf.df, tin.mu * tin.fz, tin.kappa, tin.alpha);
        (*tires).tau[i] = -w.radius[i] * tf.fx;
        (*tires).damping[i] = max(w.radius[i] * w.radius[i] * tf.dfx_dkappa / w.den[i], 0.0);
        (*o).tire[i] = tf;
    }
    if (*brakes).fric > 0.0 {
        // At the tires' evaluation points (reference driveline_solve.rs).
        *brakes = brake_at(m, (*brakes).fric, wheel_speeds(s) + (*spins).last_eval_dw);
    }
}

// 6j. Torque-sensing and ramp capacities depend on the differentials' input
// torques, which the solve itself decides: fixed-point passes with the
// inputs of the current solution until they agree (to 1e-7 relative, at
// most TORQUE_PASSES).
fn torque_passes(m: ptr<function, Model>, dl: DrivelineModel, s: ptr<function, State>, o: ptr<function, StepOut>, w: WheelKinematics, tires: Tires, brakes: Brakes, spins: ptr<function, SpinSolve>) {
    let dt = (*m).dt;
    if dl.has_couplings != 0u && dl.torque_dependent != 0u {
        let omega0 = wheel_speeds(s);
        let clutch_cap = vec3<f32>((*s).clutch_cap[0], (*s).clutch_cap[1], (*s).clutch_cap[2]);
        let tire_fx = vec4<f32>((*o).tire[0].fx, (*o).tire[1].fx, (*o).tire[2].fx, (*o).tire[3].fx);
        var inputs = (*spins).predicted;
        let torque_dep = vec3<bool>(torque_dependent(dl, 0u), torque_dependent(dl, 1u), torque_dependent(dl, 2u));
        for (var np = 0u; np < TORQUE_PASSES; np++) {
            let next = diff_inputs(dl, (*m).jw, dt, (*spins).sol.dw, (*spins).last_eval_dw, tire_fx, tires.damping, w.radius, brakes.tau, brakes.k);
            let d3 = abs(next - inputs);
            let change = max(max(max(0.0, d3[0]), d3[1]), d3[2]);
            let n3 = abs(next);
            let size = max(max(max(1.0, n3[0]), n3[1]), n3[2]);
            if change <= TORQUE_PASS_TOLERANCE * size {
                break;
            }
            inputs = next;
            let next_bounds = coupling_bounds(dl, omega0, inputs, clutch_cap);
            // Only a torque-dependent element at a bound, or one the new bounds
            // no longer contain, changes the solution.
            let tq = (*spins).sol.torque;
            let moved = !(*spins).sol.stick | (tq > next_bounds.hi) | (tq < next_bounds.lo);
            let needed = any(torque_dep & moved);
            (*spins).bounds = next_bounds;
            if !needed {
                break;
            }
            (*spins).sol = finish_driveline(dl, dt, omega0, (*spins).prep, (*spins).bounds, (*spins).sol.stick);
        }
    }
}

// Input torques of the three differentials (front, center, rear) implied by a
// wheel update: each wheel's delivered torque J_w Δω/dt + r F_x(end of step)
// less its friction-brake torque (reference driveline_solve.rs `diff_inputs`).
fn diff_inputs(d: DrivelineModel, jw: f32, dt: f32, dw: vec4<f32>, eval_dw: vec4<f32>, tire_fx: vec4<f32>, damping: vec4<f32>, radius: vec4<f32>, tau_b: vec4<f32>, k_b: vec4<f32>) -> vec3<f32> {
    let fx = tire_fx + damping * (dw - eval_dw) / radius;
    let brake = tau_b - k_b * (dw - eval_dw);
    let td = jw * dw / dt + radius * fx - brake;
    let front = td[0] + td[1];
    let rear = td[2] + td[3];
    return vec3<f32>(front, front / d.final_front + rear / d.final_rear, rear);
}

// The reference's divergence test in `run`: a non-finite body velocity or one
// out of bounds, or a wheel speed non-finite or out of bounds.
fn left_bounds(s: ptr<function, State>) -> bool {
    let w = (*s).omega;
    let finite = is_finite((*s).vx) && is_finite((*s).vy) && is_finite((*s).yaw_rate);
    let wheels_ok = is_finite(w[0]) && abs(w[0]) <= MAX_WHEEL_SPEED_RADPS
        && is_finite(w[1]) && abs(w[1]) <= MAX_WHEEL_SPEED_RADPS
        && is_finite(w[2]) && abs(w[2]) <= MAX_WHEEL_SPEED_RADPS
        && is_finite(w[3]) && abs(w[3]) <= MAX_WHEEL_SPEED_RADPS;
    return !finite || abs((*s).vx) > MAX_SPEED_MPS || abs((*s).vy) > MAX_SPEED_MPS || !wheels_ok;
}

// Advance every unfinished variant of the chunk by up to `dispatch.steps`
// steps; write its outcome when it finishes or diverges.
@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let idx = gid.x;
    if idx >= dispatch.count {
        return;
    }
    opaque_zero = dispatch.zero;
    var s = states[idx];
    if s.status != STATUS_RUNNING {
        return;
    }
    var m = models[idx];
    var acc = accumulators[idx];
    var o: StepOut;
    let todo = min(dispatch.steps, m.n_steps - s.k);
    for (var j = 0u; j < todo; j++) {
        step(&m, &s, &o);
        if left_bounds(&s) {
            s.status = STATUS_DIVERGED;
            var nan_metrics: array<f32, N_METRICS>;
            for (var k = 0u; k < N_METRICS; k++) {
                nan_metrics[k] = nan_f32();
            }
            outcomes[idx] = Outcome(STATUS_DIVERGED, s.k, nan_metrics);
            break;
        }
        metrics_update(&acc, &m, &s, &o);
    }
    if s.status == STATUS_RUNNING && s.k == m.n_steps {
        s.status = STATUS_OK;
        outcomes[idx] = metrics_finish(&acc, &m, &s);
    }
    states[idx] = s;
    accumulators[idx] = acc;
}
