// The model as one time step, and the entry point that advances every variant
// of a chunk by a bounded number of steps. Mirrors `step` and `run` of
// reference/src/sim.rs, in the same step order:
// 1. driver: steer δ and motor command at time t;
// 2. per-wheel steer angles (Ackermann, UAB (1)–(2));
// 3. normal loads: static split, longitudinal and lateral transfer from the
//    previous step's accelerations, quarter-car dynamic part (UAB (3)–(11));
// 4. rolling radii (UAB (13)); wheel-centre velocities (UAB (22)–(23));
// 5. slips κ and α; friction under each wheel (road);
// 6. tire forces (magic formula or exponential law, friction ellipse);
// 7. motor torque at the current motor speed; implicit wheel-spin update;
// 8. body accelerations (UAB (17)–(19)), explicit update of v_x, v_y, ω_z,
//    then positions with the new velocities (UAB (40)–(42)) and the kinematic
//    path (UAB (37)–(39)); quarter-car update;
// 9. metrics (metrics.wgsl).
//
// Loop budget (docs/gpu.md, host/src/gpu/context.rs
// `loop_iterations_per_step`): one step runs at most 1 + 7 loops of 4 wheels,
// 4 × (MAX_PATCHES + 1) patch tests, newton_iterations × (1 + 4) Newton
// iterations, TORQUE_PASSES + 1 torque passes and 2 + newton_iterations +
// TORQUE_PASSES friction solves of ≤ 2 × (ACTIVE_SET_ITERATIONS + 1)
// iterations (coupled layouts only; the host uses a lower cap then); the
// host bounds the steps per dispatch so that a dispatch stays far below
// lavapipe's 65 535 loop iterations per invocation. The drive cycle's
// segment search, the motor-map and OCV lookups and the brakes add no loop.

@group(0) @binding(0) var<storage, read> models: array<Model>;
@group(0) @binding(1) var<storage, read_write> states: array<State>;
@group(0) @binding(2) var<storage, read_write> accumulators: array<Accumulator>;
@group(0) @binding(3) var<storage, read_write> outcomes: array<Outcome>;
@group(0) @binding(4) var<uniform> dispatch: Dispatch;

// Input torques of the three differentials (front, center, rear) implied by a
// wheel update: each wheel's delivered torque J_w Δω/dt + r F_x(end of step)
// less its friction-brake torque (reference sim.rs `diff_inputs`).
fn diff_inputs(d: DrivelineModel, jw: f32, dt: f32, dw: vec4<f32>, eval_dw: vec4<f32>, tire_fx: vec4<f32>, damping: vec4<f32>, radius: vec4<f32>, tau_b: vec4<f32>, k_b: vec4<f32>) -> vec3<f32> {
    let fx = tire_fx + damping * (dw - eval_dw) / radius;
    let brake = tau_b - k_b * (dw - eval_dw);
    let td = jw * dw / dt + radius * fx - brake;
    let front = td[0] + td[1];
    let rear = td[2] + td[3];
    return vec3<f32>(front, front / d.final_front + rear / d.final_rear, rear);
}

// Friction-brake torques of the four wheels and their regularisation
// stiffness −∂τ_b/∂ω at wheel speeds w (the reference's `brake_at`).
struct Brakes {
    tau: vec4<f32>,
    k: vec4<f32>,
}

fn brake_at(m: ptr<function, Model>, brake_fric: f32, w: vec4<f32>) -> Brakes {
    let share = vec4<f32>((*m).pt.brake_share[0], (*m).pt.brake_share[1], (*m).pt.brake_share[2], (*m).pt.brake_share[3]);
    let b = brake_fric * share;
    let x = w / (*m).brake_floor;
    let k = select(vec4<f32>(0.0), b / (*m).brake_floor, abs(x) < vec4<f32>(1.0));
    return Brakes(-b * clamp(x, vec4<f32>(-1.0), vec4<f32>(1.0)), k);
}

// Advance one step of m.dt.
fn step(m: ptr<function, Model>, s: ptr<function, State>, o: ptr<function, StepOut>) {
    let half = 0.5;
    let g = G_MPS2;
    let dt = (*m).dt;
    let t = f32((*s).k) * dt;
    (*o).t = t;

    // 1. driver
    var cyc = CycleSample(0.0, 0.0);
    if (*m).drive_cycle != 0u {
        cyc = cycle_sample((*m).cycle_offset, (*m).cycle_len, t);
    }
    let d = driver((*m).driver, (*s).drv, t, (*s).vx, (*s).yaw_rate, dt, cyc);
    (*s).drv = d.state;
    (*o).steer = d.steer;

    // 2. Ackermann steer angles of the front wheels (UAB (1)–(2)): cot δ_l = cot δ − B/2L.
    // Only tan δ_ij is needed: cos δ = 1/√(1 + tan²δ), sin δ = tan δ · cos δ.
    let tan_d = tan(d.steer);
    let bf = (*m).half_track[0];
    let tan_l = (*m).wheelbase * tan_d / ((*m).wheelbase - bf * tan_d);
    let tan_r = (*m).wheelbase * tan_d / ((*m).wheelbase + bf * tan_d);
    let cos_l = 1.0 / sqrt(1.0 + tan_l * tan_l);
    let cos_r = 1.0 / sqrt(1.0 + tan_r * tan_r);
    let sin_d = vec4<f32>(tan_l * cos_l, tan_r * cos_r, 0.0, 0.0);
    let cos_d = vec4<f32>(cos_l, cos_r, 1.0, 1.0);

    // 3. normal loads (UAB (3)–(8), (11))
    let mg = (*m).mass * g;
    let drag = (*m).drag_k * (*s).vx * abs((*s).vx);
    let moment = (mg * (*m).sin_grade + (*m).mass * (*s).ax) * (*m).cg_height + drag * (*m).drag_height;
    let fz_front = mg * (*m).cos_grade * (*m).b / (*m).wheelbase - moment / (*m).wheelbase;
    let fz_rear = mg * (*m).cos_grade * (*m).a / (*m).wheelbase + moment / (*m).wheelbase;
    let py_front = (*m).mass * (*m).b / (*m).wheelbase * (*s).ay;
    let py_rear = (*m).mass * (*m).a / (*m).wheelbase * (*s).ay;
    let dz_front = py_front * (*m).cg_height / ((*m).half_track[0] + (*m).half_track[0]);
    let dz_rear = py_rear * (*m).cg_height / ((*m).half_track[1] + (*m).half_track[1]);
    let fz_qs = vec4<f32>(
        half * fz_front - dz_front,
        half * fz_front + dz_front,
        half * fz_rear - dz_rear,
        half * fz_rear + dz_rear,
    );
    let sin_h = (*s).sin_heading;
    let cos_h = (*s).cos_heading;
    var lifted = false;
    var q = vec4<f32>(0.0);
    var qdot = vec4<f32>(0.0);
    var gx = vec4<f32>(0.0);
    var gy = vec4<f32>(0.0);
    for (var i = 0u; i < 4u; i++) {
        gx[i] = (*s).x + (*m).wx[i] * cos_h - (*m).wy[i] * sin_h;
        gy[i] = (*s).y + (*m).wx[i] * sin_h + (*m).wy[i] * cos_h;
        var fz = fz_qs[i];
        if (*m).quarter_car != 0u {
            let h = height_at(m, gx[i]);
            // Global X velocity of the wheel centre.
            let vwx = ((*s).vx - (*s).yaw_rate * (*m).wy[i]) * cos_h - ((*s).vy + (*s).yaw_rate * (*m).wx[i]) * sin_h;
            q[i] = h.q;
            qdot[i] = h.dq * vwx;
            fz += (*m).k_t * (h.q - (*s).zu[i]) + (*m).c_t * (qdot[i] - (*s).vzu[i]);
        }
        lifted = lifted || fz <= 0.0;
        (*o).fz[i] = max(fz, 0.0);
    }
    (*o).lifted = lifted;

    // 4–6. radii, wheel-centre velocities, slips, friction, tire forces
    var tau = vec4<f32>(0.0);
    var damping = vec4<f32>(0.0);
    var radius = vec4<f32>(0.0);
    var rolling = vec4<f32>(0.0);
    var tins: array<TireIn, 4>;
    var v_long = vec4<f32>(0.0);
    var v_lat4 = vec4<f32>(0.0);
    var den = vec4<f32>(0.0);
    let exponential = (*m).tire_exponential != 0u;
    // Largest slip stiffness each wheel can meet (at zero slip): decides whether
    // the spin update is stiff enough to need Newton iterations.
    var stiff = false;
    for (var i = 0u; i < 4u; i++) {
        let fz = (*o).fz[i];
        let r = max((*m).r0 - fz / (*m).c_z, half * (*m).r0);
        let vxw = (*s).vx - (*s).yaw_rate * (*m).wy[i];
        let vyw = (*s).vy + (*s).yaw_rate * (*m).wx[i];
        let sd = sin_d[i];
        let cd = cos_d[i];
        // Wheel-plane speed predicted at the end of the step (the body is
        // integrated after the wheels): the slip is that of the end state.
        let dvxw = (*s).dvx - (*s).dyaw * (*m).wy[i];
        let dvyw = (*s).dvy + (*s).dyaw * (*m).wx[i];
        let vl = vxw * cd + vyw * sd + (dvxw * cd + dvyw * sd) * dt;
        let v_lat = -vxw * sd + vyw * cd;
        let dn = max(abs(vl), (*m).v_floor);
        let kappa = ((*s).omega[i] * r - vl) / dn;
        let alpha = -atan_f32(v_lat / dn);
        v_long[i] = vl;
        v_lat4[i] = v_lat;
        den[i] = dn;
        let sa = surface_at(m, gx[i], gy[i], i % 2u == 0u);
        let mu = sa.s.d * sa.scale;
        let tin = TireIn(kappa, alpha, fz, mu, sa.s.b, sa.s.c, sa.s.e, (*m).c_alpha, (*m).exp_shape);
        let tf = tire_forces(tin, exponential);
        // Rolling resistance R_f = f R_z (UAB (12)) opposing the wheel's travel.
        rolling[i] = (*m).f_roll * fz * (vl / max(abs(vl), (*m).v_roll_floor));
        tins[i] = tin;
        let k0 = select(sa.s.b * sa.s.c, (*m).exp_shape, exponential) * mu * fz;
        stiff = stiff || dt * r * r * k0 / dn > (*m).jw;
        radius[i] = r;
        tau[i] = -r * tf.fx;
        // −∂τ/∂ω = r (∂F_x/∂κ)(r/den); only the stabilising part is implicit.
        damping[i] = max(r * r * tf.dfx_dkappa / dn, 0.0);
        (*o).tire[i] = tf;
        (*o).kappa[i] = kappa;
        (*o).alpha[i] = alpha;
        (*o).mu[i] = mu;
    }

    // 7. motor and implicit wheel-spin update
    var dl = (*m).driveline;
    let omega_m = motor_speed(dl, (*s).omega);
    let omega0 = vec4<f32>((*s).omega[0], (*s).omega[1], (*s).omega[2], (*s).omega[3]);
    // Combustion path: engine → launch clutch → gear i_g → the driveline's
    // input shaft (ω_m). The clutch slips while i_g ω_m is below idle; the
    // engine's inertia joins the driveline (J_e i_g²) once it is locked.
    let combustion = (*m).pt.kind == POWERTRAIN_COMBUSTION;
    let ig = select(1.0, gear_ratio(m, (*s).pt.gear), combustion);
    let w_kin = ig * omega_m;
    let clutch_locked = w_kin >= (*m).pt.e_idle;
    let w_engine = max(w_kin, (*m).pt.e_idle);
    // Drive cycle: the driver's force demand becomes a motor command
    // (fraction of what the motor can give now) or a brake demand.
    var command = d.command;
    var brake_demand = 0.0;
    // The motor's torque envelope at this speed (electric and ideal paths):
    // the drive cycle's capacity, the command's torque, the regeneration cap.
    var envelope = 0.0;
    if !combustion {
        envelope = motor_envelope(dl, omega_m);
    }
    if (*m).drive_cycle != 0u && combustion {
        // Engine braking first: the throttle that gives the wanted wheel
        // torque, the friction brakes only for what engine braking lacks.
        let wheel_torque = d.force_demand * (*m).r0;
        let eff = (*m).pt.gb_eff * dl.eta;
        let per_te = ig * (*m).sum_c;
        let te_req = select(wheel_torque * eff / max(per_te, DEMAND_DIVISOR_FLOOR), wheel_torque / max(per_te * eff, DEMAND_DIVISOR_FLOOR), wheel_torque >= 0.0);
        let fric = select(0.0, (*m).pt.e_friction, clutch_locked);
        if te_req >= -fric {
            let raw = (te_req + fric) / max(engine_max_torque(m, w_engine) + fric, DEMAND_DIVISOR_FLOOR);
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
        let capacity = envelope * dl.eta * (*m).sum_c;
        if wheel_torque >= 0.0 {
            let raw = wheel_torque / max(capacity, DEMAND_DIVISOR_FLOOR);
            command = min(raw, 1.0);
            (*s).drv.saturated = select(0u, 1u, raw > 1.0 && d.force_demand > 0.0);
        } else {
            brake_demand = min(-wheel_torque, (*m).pt.brake_max);
            (*s).drv.saturated = select(0u, 1u, -wheel_torque > (*m).pt.brake_max);
        }
    }
    var tm: f32;
    var shaft: f32;
    if combustion {
        let throttle = clamp(command, 0.0, 1.0);
        // Full load to engine braking, continuously, through a locked clutch;
        // nothing is dragged through a slipping one.
        let te = engine_torque(m, throttle, w_engine, clutch_locked);
        let eff = (*m).pt.gb_eff * dl.eta;
        tm = te;
        shaft = select(te * ig / eff, te * ig * eff, te >= 0.0);
    } else {
        tm = command * envelope;
        // Regeneration first, up to the motor envelope and what the battery
        // accepts, its share fading out linearly below the fade speed; the
        // friction brakes take the rest.
        if brake_demand > 0.0 {
            let fade = select(1.0, min(abs((*s).vx) / (*m).pt.regen_fade, 1.0), (*m).pt.regen_fade > 0.0);
            let want = brake_demand * dl.eta / (*m).sum_c;
            tm = -min(want * fade, envelope) * sign(omega_m);
        }
        if (*m).pt.has_battery != 0u {
            tm = limit_by_battery(m, (*s).pt.soc, (*s).pt.p_gen, tm, omega_m);
        }
        // Gearing efficiency: η in traction, 1/η in regeneration (UAB (44)).
        let motoring = tm * omega_m >= 0.0;
        shaft = select(tm / dl.eta, tm * dl.eta, motoring);
    }
    // Friction brakes: what regeneration did not cover, shared by the wheels,
    // with a regularised sign of the wheel speed (implicit below the floor).
    let regen_wheel = select(0.0, -shaft * (*m).sum_c, shaft < 0.0);
    let brake_fric = max(brake_demand - regen_wheel, 0.0);
    var tau_b = vec4<f32>(0.0);
    var k_b = vec4<f32>(0.0);
    if brake_fric > 0.0 {
        let br = brake_at(m, brake_fric, omega0);
        tau_b = br.tau;
        k_b = br.k;
    }
    // The driveline with the engine's inertia where the clutch is locked.
    if combustion {
        dl.jm = dl.jm + select(0.0, (*m).pt.e_inertia * ig * ig, clutch_locked);
    }
    var tau_s = tau + tau_b;
    var damp_s = damping + k_b;
    // The traction control starts from the torque it allowed last step, raised
    // at most at its recovery rate, so that each step's cut is a small correction.
    let tc_active = (*m).slip_limit > 0.0 && shaft > 0.0;
    if tc_active {
        let allowed = max((*s).tc_torque, 0.0) + (*m).tc_rate * dt;
        if shaft > allowed {
            tm = tm * allowed / shaft;
            shaft = allowed;
        }
    }
    // Active clutches: capacity follows K·|Δω| through the hydraulic lag.
    (*s).clutch_cap[0] = active_capacity(dl, 0u, omega0, (*s).clutch_cap[0], dt);
    (*s).clutch_cap[1] = active_capacity(dl, 1u, omega0, (*s).clutch_cap[1], dt);
    (*s).clutch_cap[2] = active_capacity(dl, 2u, omega0, (*s).clutch_cap[2], dt);
    let clutch_cap = vec3<f32>((*s).clutch_cap[0], (*s).clutch_cap[1], (*s).clutch_cap[2]);
    // Input torques predicted by linear extrapolation of the last two steps:
    // the torque-dependent capacities then usually start converged.
    let last_input = vec3<f32>((*s).diff_input[0], (*s).diff_input[1], (*s).diff_input[2]);
    let predicted = last_input + (last_input - vec3<f32>((*s).diff_input_prev[0], (*s).diff_input_prev[1], (*s).diff_input_prev[2]));
    var bounds = coupling_bounds(dl, omega0, predicted, clutch_cap);
    let zero4 = vec4<f32>(0.0);
    let guess = vec3<bool>((*s).stick[0] != 0u, (*s).stick[1] != 0u, (*s).stick[2] != 0u);
    // Layouts with coupling elements keep the prepared (factorised) system, so
    // the traction control and the torque passes only redo the cheap part.
    let coupled = dl.has_couplings != 0u;
    var prep: DrivePrep;
    var sol: DriveSolve;
    if coupled {
        prep = prepare_driveline(dl, (*m).jw, dt, shaft, omega0, tau_s, damp_s, zero4, bounds);
        sol = finish_driveline(dl, dt, omega0, prep, bounds, guess);
    } else {
        sol = solve_open(dl, (*m).jw, dt, shaft, omega0, tau_s, damp_s, zero4);
    }
    // Traction control (ideal slip limiter): cut a positive shaft torque to what
    // keeps every wheel's end-of-step slip at or below the limit, using the
    // sensitivity ∂Δω/∂T_shaft of the same solve; then solve again.
    var over = false;
    for (var i = 0u; i < 4u; i++) {
        over = over || (((*s).omega[i] + sol.dw[i]) * radius[i] - v_long[i]) / den[i] > (*m).slip_limit;
    }
    if tc_active && over {
        var sens: vec4<f32>;
        if coupled {
            sens = shaft_sensitivity(dl, dt, prep, sol.stick);
        } else {
            sens = open_sensitivity(dl, (*m).jw, dt, damp_s);
        }
        var cut = 0.0;
        for (var i = 0u; i < 4u; i++) {
            let k_end = (((*s).omega[i] + sol.dw[i]) * radius[i] - v_long[i]) / den[i];
            let dk_dt = radius[i] / den[i] * sens[i];
            if dk_dt > TC_SLIP_RATE_FLOOR && k_end > (*m).slip_limit {
                cut = max(cut, (k_end - (*m).slip_limit) / dk_dt);
            }
        }
        cut = min(cut, shaft);
        if cut > 0.0 {
            let ratio = (shaft - cut) / shaft;
            shaft -= cut;
            tm *= ratio;
            if coupled {
                prep = shift_shaft(dl, prep, -cut);
                sol = finish_driveline(dl, dt, omega0, prep, bounds, guess);
            } else {
                sol = solve_open(dl, (*m).jw, dt, shaft, omega0, tau_s, damp_s, zero4);
            }
        }
    }
    if tc_active {
        (*s).tc_torque = shaft;
    }
    // Newton iterations: re-evaluate the longitudinal tire force at the new
    // wheel speeds and solve again, where the spin–slip coupling can be stiff
    // (dt·r²·∂F/∂κ|₀/v > J_w: low speed, launch). newton_iterations is a cap:
    // the iteration stops once no wheel's end-of-step slip moved by more than
    // NEWTON_TOLERANCE.
    let iterations = select(0u, (*m).newton_iterations, stiff);
    var last_eval_dw = zero4;
    // Slip of each wheel at its last evaluation (the start of the step first).
    var eval_slip = (*o).kappa;
    for (var it = 0u; it < iterations; it++) {
        for (var i = 0u; i < 4u; i++) {
            var tin = tins[i];
            let k = (((*s).omega[i] + sol.dw[i]) * radius[i] - v_long[i]) / den[i];
            // A slip that changed sign since the last evaluation is evaluated
            // at zero slip instead, the inflection point of both slip laws
            // (reference sim.rs: Newton steps across it can cycle).
            if k * eval_slip[i] < 0.0 {
                last_eval_dw[i] = v_long[i] / radius[i] - (*s).omega[i];
                tin.kappa = 0.0;
            } else {
                last_eval_dw[i] = sol.dw[i];
                tin.kappa = k;
            }
            eval_slip[i] = tin.kappa;
            let lf = long_force(tin, exponential);
            let tf = combine(lf.f, (*o).tire[i].fy0, lf.df, tin.mu * tin.fz, tin.kappa, tin.alpha);
            tau[i] = -radius[i] * tf.fx;
            damping[i] = max(radius[i] * radius[i] * tf.dfx_dkappa / den[i], 0.0);
            (*o).tire[i] = tf;
        }
        if brake_fric > 0.0 {
            // At the tires' evaluation points (reference sim.rs).
            let br = brake_at(m, brake_fric, omega0 + last_eval_dw);
            tau_b = br.tau;
            k_b = br.k;
        }
        tau_s = tau + tau_b;
        damp_s = damping + k_b;
        if coupled {
            prep = prepare_driveline(dl, (*m).jw, dt, shaft, omega0, tau_s, damp_s, last_eval_dw, bounds);
            sol = finish_driveline(dl, dt, omega0, prep, bounds, sol.stick);
        } else {
            sol = solve_open(dl, (*m).jw, dt, shaft, omega0, tau_s, damp_s, last_eval_dw);
        }
        let moved = radius * abs(sol.dw - last_eval_dw) / den;
        if max(max(moved[0], moved[1]), max(moved[2], moved[3])) <= NEWTON_TOLERANCE {
            break;
        }
    }
    // Torque-sensing and ramp capacities depend on the differentials' input
    // torques, which the solve itself decides: fixed-point passes with the
    // inputs of the current solution until they agree (to 1e-7 relative, at
    // most TORQUE_PASSES).
    if coupled && dl.torque_dependent != 0u {
        let tire_fx = vec4<f32>((*o).tire[0].fx, (*o).tire[1].fx, (*o).tire[2].fx, (*o).tire[3].fx);
        var inputs = predicted;
        let torque_dep = vec3<bool>(torque_dependent(dl, 0u), torque_dependent(dl, 1u), torque_dependent(dl, 2u));
        for (var np = 0u; np < TORQUE_PASSES; np++) {
            let next = diff_inputs(dl, (*m).jw, dt, sol.dw, last_eval_dw, tire_fx, damping, radius, tau_b, k_b);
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
            let tq = sol.torque;
            let moved = !sol.stick | (tq > next_bounds.hi) | (tq < next_bounds.lo);
            let needed = any(torque_dep & moved);
            bounds = next_bounds;
            if !needed {
                break;
            }
            sol = finish_driveline(dl, dt, omega0, prep, bounds, sol.stick);
        }
    }
    (*s).stick = array<u32, 3>(select(0u, 1u, sol.stick[0]), select(0u, 1u, sol.stick[1]), select(0u, 1u, sol.stick[2]));
    let dw = sol.dw;
    (*o).coupling_torque = array<f32, 3>(sol.torque[0], sol.torque[1], sol.torque[2]);
    (*o).coupling_slip = array<f32, 3>(sol.slip_end[0], sol.slip_end[1], sol.slip_end[2]);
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
        let fx = (*o).tire[i].fx + damping[i] * step_from_eval / radius[i];
        let brake_end = tau_b[i] - k_b[i] * step_from_eval;
        // Delivered driveline torque:
        // J_w Δω/dt = T_drive − r F_x(end of step) + T_brake.
        (*o).drive_torque[i] = (*m).jw * dw[i] / dt + radius[i] * fx - brake_end;
        (*o).kappa[i] = (((*s).omega[i] + dw[i]) * radius[i] - v_long[i]) / den[i];
        (*s).omega[i] += dw[i];
        (*o).fx[i] = fx;
        // Energy flows at the end-of-step wheel speed: slip power F_x(ωr − v)
        // plus lateral sliding −F_y v_lat, rolling resistance. (The body has
        // not moved yet: v_lat is the one of the slips above.)
        p_slip += fx * ((*s).omega[i] * radius[i] - v_long[i]) - (*o).tire[i].fy * v_lat4[i];
        p_roll += rolling[i] * v_long[i];
        p_brake -= brake_end * (*s).omega[i];
        let fxw = fx - rolling[i];
        let sd = sin_d[i];
        let cd = cos_d[i];
        let fxb = fxw * cd - (*o).tire[i].fy * sd;
        let fyb = fxw * sd + (*o).tire[i].fy * cd;
        fx_body += fxb;
        fy_body += fyb;
        mz += (*m).wx[i] * fyb - (*m).wy[i] * fxb;
    }
    (*o).motor_torque = tm;
    (*o).shaft_torque = shaft;
    (*o).motor_speed = select(omega_m, w_engine, combustion);
    (*o).p_gear_loss = (tm * ig - shaft) * omega_m;
    (*o).p_tire_slip = p_slip;
    (*o).p_rolling = p_roll;
    (*o).p_drag = drag * (*s).vx;
    (*o).p_grade = mg * (*m).sin_grade * (*s).vx;
    (*o).v_ref = d.v_ref;
    (*o).pt.p_brake = p_brake;
    // Powertrain energy (explicit, after the wheels fixed the torque).
    (*o).pt.p_motor_elec = 0.0;
    (*o).pt.p_battery = 0.0;
    (*o).pt.p_battery_loss = 0.0;
    (*o).pt.p_gen = 0.0;
    (*o).pt.fuel_rate = 0.0;
    (*o).pt.engine_on = false;
    (*o).pt.engine_start = false;
    let kind = (*m).pt.kind;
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
        let fuelled = tm > 0.0 || !clutch_locked;
        (*o).pt.engine_on = fuelled;
        (*o).pt.fuel_rate = select(0.0, fuel_rate(m, max(tm, 0.0), w_engine), fuelled);
        let w_next = ig * motor_speed(dl, (*s).omega);
        shift(m, s, w_next, command, dt);
    }
    // Input torques of the differentials, for next step's capacities.
    let td = (*o).drive_torque;
    let front_in = td[0] + td[1];
    let rear_in = td[2] + td[3];
    (*s).diff_input_prev = (*s).diff_input;
    (*s).diff_input[0] = front_in;
    (*s).diff_input[2] = rear_in;
    (*s).diff_input[1] = front_in / dl.final_front + rear_in / dl.final_rear;

    // 8. body (UAB (17)–(19)) and paths (UAB (37)–(42))
    let ax = (fx_body - drag - mg * (*m).sin_grade) / (*m).mass;
    let ay = fy_body / (*m).mass;
    let yaw_acc = mz / (*m).yaw_inertia;
    let dvx = ax + (*s).yaw_rate * (*s).vy;
    let dvy = ay - (*s).yaw_rate * (*s).vx;
    // Kahan sums (f32 adaptation, docs/gpu.md): near a steady state the same
    // increment rounds the same way every step.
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
    // Kinematic path (37)–(39): tan β = b tan δ / L and speed v_x / cos β.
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

    // Quarter cars (UAB (9)–(10)), semi-implicit Euler.
    if (*m).quarter_car != 0u {
        for (var i = 0u; i < 4u; i++) {
            let fs = (*m).k_s * ((*s).zu[i] - (*s).zs[i]) + (*m).c_s * ((*s).vzu[i] - (*s).vzs[i]);
            let ft = (*m).k_t * (q[i] - (*s).zu[i]) + (*m).c_t * (qdot[i] - (*s).vzu[i]);
            (*s).vzs[i] += fs / (*m).m_sprung[i] * dt;
            (*s).vzu[i] += (ft - fs) / (*m).m_unsprung * dt;
            (*s).zs[i] += (*s).vzs[i] * dt;
            (*s).zu[i] += (*s).vzu[i] * dt;
        }
    }
    (*s).k += 1u;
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
