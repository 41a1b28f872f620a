// Driveline: motor envelope, the differentials (open torque split and
// kinematics plus a coupling element per place: locked, viscous,
// torque-sensing, clutch LSD, active clutch), and the implicit update of the
// wheel spins. Mirrors reference/src/driveline.rs (kernel name `driveline`).
//
// Per-wheel vectors are vec4<f32> in wheel order FL, FR, RL, RR; per-place
// vectors vec3<f32> in place order front, center, rear. The 4×4 and 3×3
// solves and every loop over places are written out (no loops): Mesa's
// lavapipe stops a shader after 65 535 loop iterations per invocation
// (docs/gpu.md, "Loop budget"). The one loop here is the active-set
// iteration of `finish_driveline` (≤ ACTIVE_SET_ITERATIONS + 1 iterations per
// call, two attempts). Everything is passed by value: naga 30's SPIR-V writer fails on
// pointers to struct members or array elements passed to functions.

// A 4×4 system, one row per vec4.
struct Rows4 {
    r0: vec4<f32>,
    r1: vec4<f32>,
    r2: vec4<f32>,
    r3: vec4<f32>,
}

fn coefficients(d: DrivelineModel) -> vec4<f32> {
    return vec4<f32>(d.c[0], d.c[1], d.c[2], d.c[3]);
}

// Motor speed from the wheel speeds (carrier kinematics, UAB (35)–(36), (45)).
fn motor_speed(d: DrivelineModel, omega: array<f32, 4>) -> f32 {
    return d.c[0] * omega[0] + d.c[1] * omega[1] + d.c[2] * omega[2] + d.c[3] * omega[3];
}

// Whether the driveline has a torsional compliance: then the motor shaft's
// speed and the twist are states of their own.
fn compliant(d: DrivelineModel) -> bool {
    return d.shaft_stiffness > 0.0 || d.shaft_damping > 0.0;
}

// The motor shaft's speed (rad/s): the state where the driveline is
// compliant, else the wheels' kinematic combination Σ c_i ω_i.
fn shaft_speed(d: DrivelineModel, motor_speed_state: f32, omega: array<f32, 4>) -> f32 {
    return select(motor_speed(d, omega), motor_speed_state, compliant(d));
}

// Motor torque envelope: T_peak up to the base speed P/T_peak, P/|ω| above
// it, tapering linearly to zero over the last 5 % below the maximum speed
// (N·m).
fn motor_envelope(d: DrivelineModel, omega_m: f32) -> f32 {
    let w = abs(omega_m);
    let by_power = d.peak_power / max(w, MOTOR_SPEED_FLOOR_RADPS);
    let taper = clamp((d.max_speed - w) / (MOTOR_TAPER * d.max_speed), 0.0, 1.0);
    return min(d.peak_torque, by_power) * taper;
}


// A = diag(J_w + dt·k_i) + J_m c cᵀ (the reference's double loop, row by row).
fn spin_matrix(d: DrivelineModel, jw: f32, dt: f32, damping: vec4<f32>) -> Rows4 {
    let c = coefficients(d);
    var a = Rows4((d.jm * c[0]) * c, (d.jm * c[1]) * c, (d.jm * c[2]) * c, (d.jm * c[3]) * c);
    a.r0[0] += jw + dt * damping[0];
    a.r1[1] += jw + dt * damping[1];
    a.r2[2] += jw + dt * damping[2];
    a.r3[3] += jw + dt * damping[3];
    return a;
}

// One implicit solve of the coupled wheel spins (reference `DriveSolve`).
struct DriveSolve {
    // Δω of the four wheels.
    dw: vec4<f32>,
    // Coupling torque at each place (friction, lock or viscous), N·m.
    torque: vec3<f32>,
    // Slip speed of each coupling at the end of the step, rad/s.
    slip_end: vec3<f32>,
    // Which friction couplings ended stuck.
    stick: vec3<bool>,
}

// Slip speeds gᵀω of the three places.
fn slip_speeds(d: DrivelineModel, omega: vec4<f32>) -> vec3<f32> {
    return vec3<f32>(slip_speed(d, 0u, omega), slip_speed(d, 1u, omega), slip_speed(d, 2u, omega));
}

// The inputs of one wheel-spin update that every solve shares (reference
// `SpinInputs`): J_w (kg·m²), dt (s), the shaft torque (N·m), the wheel
// speeds ω at the start of the step (rad/s), and the tire (plus brake)
// torques τ (N·m) and stiffnesses K (N·m·s/rad) evaluated at ω + Δω_eval,
// with Δω_eval (rad/s; 0 for the linearised update, the last iterate for Newton).
struct SpinInputs {
    jw: f32,
    dt: f32,
    shaft_torque: f32,
    omega: vec4<f32>,
    tau: vec4<f32>,
    damping: vec4<f32>,
    eval_dw: vec4<f32>,
}

// The implicit solve of the coupled wheel spins with open differentials (the
// reference's `solve_open`): (M + dt·K) Δω = dt (c T_shaft + τ + K Δω_eval),
// M = diag(J_w) + J_m c cᵀ.
fn solve_open(d: DrivelineModel, u: SpinInputs) -> DriveSolve {
    let c = coefficients(d);
    let b = u.dt * (c * u.shaft_torque + u.tau + u.damping * u.eval_dw);
    let dw = solve4(spin_matrix(d, u.jw, u.dt, u.damping), b);
    return DriveSolve(dw, vec3<f32>(0.0), slip_speeds(d, u.omega + dw), vec3<bool>(false));
}

// ∂Δω/∂T_shaft = A⁻¹(dt·c) for layouts without coupling elements (reference
// `open_sensitivity`), for the traction control.
fn open_sensitivity(d: DrivelineModel, jw: f32, dt: f32, damping: vec4<f32>) -> vec4<f32> {
    return solve4(spin_matrix(d, jw, dt, damping), dt * coefficients(d));
}

// Speed difference Δω = gᵀ ω of the outputs at place k (reference
// `CouplingModel::slip_speed`).
fn slip_speed(d: DrivelineModel, k: u32, omega: vec4<f32>) -> f32 {
    let g = d.coupling[k].g;
    return g[0] * omega[0] + g[1] * omega[1] + g[2] * omega[2] + g[3] * omega[3];
}

// g_k as a vector.
fn coupling_dir(d: DrivelineModel, k: u32) -> vec4<f32> {
    let g = d.coupling[k].g;
    return vec4<f32>(g[0], g[1], g[2], g[3]);
}

// gᵀx summed in the reference's order.
fn gdot(g: vec4<f32>, x: vec4<f32>) -> f32 {
    return g[0] * x[0] + g[1] * x[1] + g[2] * x[2] + g[3] * x[3];
}

// What the couplings allow this step (reference `CouplingBounds`): friction
// (or lock) elements have torque bounds [lo, hi], lo ≤ 0 ≤ hi; viscous ones a
// secant coefficient C_eff (N·m·s/rad).
struct CouplingBounds {
    friction: vec3<bool>,
    lo: vec3<f32>,
    hi: vec3<f32>,
    visc: vec3<f32>,
}

// One place of `CouplingBounds`.
struct PlaceBound {
    friction: bool,
    lo: f32,
    hi: f32,
    visc: f32,
}

// The bounds of place k (one arm of the reference's `coupling_bounds` loop).
fn place_bound(d: DrivelineModel, k: u32, omega: vec4<f32>, t_in: f32, active_cap: f32) -> PlaceBound {
    let tin = abs(t_in);
    var b = PlaceBound(false, 0.0, 0.0, 0.0);
    switch d.coupling[k].kind {
        case COUPLING_LOCKED: {
            b = PlaceBound(true, -LOCKED_CAPACITY_NM, LOCKED_CAPACITY_NM, 0.0);
        }
        case COUPLING_VISCOUS: {
            let w = max(abs(slip_speed(d, k, omega)), VISCOUS_SPEED_FLOOR_RADPS);
            b.visc = d.coupling[k].visc_c * pow(w, d.coupling[k].visc_n - 1.0);
        }
        case COUPLING_TORSEN: {
            // T ∈ [−k_a|T_in|, k_b|T_in|] (factors derived on the host from u and TBR).
            b = PlaceBound(true, -d.coupling[k].bias_ka * tin, d.coupling[k].bias_kb * tin, 0.0);
        }
        case COUPLING_CLUTCH_LSD: {
            let cap = d.coupling[k].preload + d.coupling[k].ramp * tin;
            b = PlaceBound(true, -cap, cap, 0.0);
        }
        case COUPLING_ACTIVE: {
            let cap = max(active_cap, 0.0);
            b = PlaceBound(true, -cap, cap, 0.0);
        }
        default: {}
    }
    return b;
}

// Bounds and viscous coefficients of the three couplings for this step, from
// the input torques of the previous step, the active-clutch capacities and
// the slip speeds at the start of the step (reference `coupling_bounds`).
fn coupling_bounds(d: DrivelineModel, omega: vec4<f32>, t_in: vec3<f32>, active_cap: vec3<f32>) -> CouplingBounds {
    let b0 = place_bound(d, 0u, omega, t_in[0], active_cap[0]);
    let b1 = place_bound(d, 1u, omega, t_in[1], active_cap[1]);
    let b2 = place_bound(d, 2u, omega, t_in[2], active_cap[2]);
    return CouplingBounds(
        vec3<bool>(b0.friction, b1.friction, b2.friction),
        vec3<f32>(b0.lo, b1.lo, b2.lo),
        vec3<f32>(b0.hi, b1.hi, b2.hi),
        vec3<f32>(b0.visc, b1.visc, b2.visc),
    );
}

// Whether the capacity at place k depends on the input torque
// (torque-sensing, clutch ramp; reference `CouplingModel::torque_dependent`).
fn torque_dependent(d: DrivelineModel, k: u32) -> bool {
    let kind = d.coupling[k].kind;
    return kind == COUPLING_TORSEN || (kind == COUPLING_CLUTCH_LSD && d.coupling[k].ramp > 0.0);
}

// Active clutch at place k: the capacity follows K·|Δω| through the
// hydraulic lag (the reference's loop in `step`); other kinds keep `cap`.
fn active_capacity(d: DrivelineModel, k: u32, omega: vec4<f32>, cap: f32, dt: f32) -> f32 {
    if d.coupling[k].kind != COUPLING_ACTIVE {
        return cap;
    }
    let cmd = min(d.coupling[k].active_gain * abs(slip_speed(d, k, omega)), d.coupling[k].active_max);
    return cap + dt / (d.coupling[k].active_lag + dt) * (cmd - cap);
}

// The part of a wheel-spin update that does not depend on the friction
// bounds (reference `DrivePrep`): x0 the free update, x1 = A⁻¹(dt·c),
// xg_k = A⁻¹g_k, the rows of W_jk = dt g_jᵀA⁻¹g_k, and the free end-of-step
// slip speeds v = gᵀ(ω + x0).
struct DrivePrep {
    x0: vec4<f32>,
    x1: vec4<f32>,
    xg0: vec4<f32>,
    xg1: vec4<f32>,
    xg2: vec4<f32>,
    w0: vec3<f32>,
    w1: vec3<f32>,
    w2: vec3<f32>,
    v: vec3<f32>,
}

// Build and factorise the implicit system of one wheel-spin update
// (reference `prepare_driveline`). With M = diag(J_w) + J_m c cᵀ +
// dt Σ C_eff g gᵀ (viscous couplings):
// (M + dt K) Δω = dt (c T_shaft + τ_eval + K Δω_eval − Σ_visc C_eff g gᵀω) − dt Σ_fric g T_k.
fn prepare_driveline(d: DrivelineModel, u: SpinInputs, bounds: CouplingBounds) -> DrivePrep {
    let dt = u.dt;
    let c = coefficients(d);
    let g0 = coupling_dir(d, 0u);
    let g1 = coupling_dir(d, 1u);
    let g2 = coupling_dir(d, 2u);
    let g_omega = vec3<f32>(gdot(g0, u.omega), gdot(g1, u.omega), gdot(g2, u.omega));
    let visc = bounds.visc;
    var a = Rows4((d.jm * c[0]) * c, (d.jm * c[1]) * c, (d.jm * c[2]) * c, (d.jm * c[3]) * c);
    var b = c * u.shaft_torque + u.tau + u.damping * u.eval_dw;
    if any(visc != vec3<f32>(0.0)) {
        // Σ_k dt C_k g_k g_kᵀ, added place by place as in the reference.
        let dv = dt * visc;
        a.r0 = add_viscous_row(a.r0, 0u, dv, g0, g1, g2);
        a.r1 = add_viscous_row(a.r1, 1u, dv, g0, g1, g2);
        a.r2 = add_viscous_row(a.r2, 2u, dv, g0, g1, g2);
        a.r3 = add_viscous_row(a.r3, 3u, dv, g0, g1, g2);
        b -= (visc[0] * g0) * g_omega[0];
        b -= (visc[1] * g1) * g_omega[1];
        b -= (visc[2] * g2) * g_omega[2];
    }
    a.r0[0] += u.jw + dt * u.damping[0];
    a.r1[1] += u.jw + dt * u.damping[1];
    a.r2[2] += u.jw + dt * u.damping[2];
    a.r3[3] += u.jw + dt * u.damping[3];
    let lu = factor4(a);
    let x0 = lu_solve4(lu, dt * b);
    let x1 = lu_solve4(lu, dt * c);
    let xg0 = lu_solve4(lu, g0);
    let xg1 = lu_solve4(lu, g1);
    let xg2 = lu_solve4(lu, g2);
    let w0 = dt * vec3<f32>(gdot(g0, xg0), gdot(g0, xg1), gdot(g0, xg2));
    let w1 = dt * vec3<f32>(gdot(g1, xg0), gdot(g1, xg1), gdot(g1, xg2));
    let w2 = dt * vec3<f32>(gdot(g2, xg0), gdot(g2, xg1), gdot(g2, xg2));
    let v = g_omega + vec3<f32>(gdot(g0, x0), gdot(g1, x0), gdot(g2, x0));
    return DrivePrep(x0, x1, xg0, xg1, xg2, w0, w1, w2, v);
}

// Row i of the viscous couplings' Σ_k dt C_k g_k g_kᵀ added to `row`, place
// k = 0, 1, 2 in turn as in the reference (`dv` = dt C).
fn add_viscous_row(row: vec4<f32>, i: u32, dv: vec3<f32>, g0: vec4<f32>, g1: vec4<f32>, g2: vec4<f32>) -> vec4<f32> {
    var r = row;
    r += (dv[0] * g0[i]) * g0;
    r += (dv[1] * g1[i]) * g1;
    r += (dv[2] * g2[i]) * g2;
    return r;
}

// Change the shaft torque of a prepared update by `delta` (the system is
// linear in it; reference `shift_shaft`).
fn shift_shaft(d: DrivelineModel, prep: DrivePrep, delta: f32) -> DrivePrep {
    var p = prep;
    p.x0 += delta * p.x1;
    p.v += delta * vec3<f32>(gdot(coupling_dir(d, 0u), p.x1), gdot(coupling_dir(d, 1u), p.x1), gdot(coupling_dir(d, 2u), p.x1));
    return p;
}

// Right-hand side of a stuck row j of the active-set system: v_j − Σ over
// slipping k of W_jk T_k (in the reference's order).
fn stuck_rhs(vj: f32, wj: vec3<f32>, t: vec3<f32>, stick: vec3<bool>) -> f32 {
    var r = vj;
    if !stick[0] {
        r -= wj[0] * t[0];
    }
    if !stick[1] {
        r -= wj[1] * t[1];
    }
    if !stick[2] {
        r -= wj[2] * t[2];
    }
    return r;
}

// The active-set state of the friction solve.
struct ActiveSet {
    stick: vec3<bool>,
    t: vec3<f32>,
    settled: bool,
}

// Up to ACTIVE_SET_ITERATIONS active-set iterations from (stick, t): one
// attempt of the reference's `finish_driveline`.
fn active_set(p: DrivePrep, bounds: CouplingBounds, stick_in: vec3<bool>, t_in: vec3<f32>) -> ActiveSet {
    var stick = stick_in;
    var t = t_in;
    var settled = false;
    for (var it = 0u; it < ACTIVE_SET_ITERATIONS; it++) {
        // Solve W_SS T_S = v_S − W_SB T_B (identity rows for the others).
        let ws0 = select(vec3<f32>(1.0, 0.0, 0.0), select(vec3<f32>(0.0), p.w0, stick), stick[0]);
        let ws1 = select(vec3<f32>(0.0, 1.0, 0.0), select(vec3<f32>(0.0), p.w1, stick), stick[1]);
        let ws2 = select(vec3<f32>(0.0, 0.0, 1.0), select(vec3<f32>(0.0), p.w2, stick), stick[2]);
        let rs = vec3<f32>(
            select(t[0], stuck_rhs(p.v[0], p.w0, t, stick), stick[0]),
            select(t[1], stuck_rhs(p.v[1], p.w1, t, stick), stick[1]),
            select(t[2], stuck_rhs(p.v[2], p.w2, t, stick), stick[2]),
        );
        let ts = solve3(ws0, ws1, ws2, rs);
        t = select(t, ts, stick);
        let out_of_bounds = stick & ((t > bounds.hi) | (t < bounds.lo));
        t = select(t, clamp(t, bounds.lo, bounds.hi), out_of_bounds);
        stick = stick & !out_of_bounds;
        var changed = any(out_of_bounds);
        if !changed {
            // A slipping element whose end speed reversed must stick instead.
            let vk = vec3<f32>(
                p.v[0] - p.w0[0] * t[0] - p.w0[1] * t[1] - p.w0[2] * t[2],
                p.v[1] - p.w1[0] * t[0] - p.w1[1] * t[1] - p.w1[2] * t[2],
                p.v[2] - p.w2[0] * t[0] - p.w2[1] * t[1] - p.w2[2] * t[2],
            );
            let zero3 = vec3<f32>(0.0);
            let wrong = bounds.friction & !stick
                & (((t >= bounds.hi) & (vk < zero3)) | ((t <= bounds.lo) & (vk > zero3)));
            stick = stick | wrong;
            changed = any(wrong);
        }
        if !changed {
            settled = true;
            break;
        }
    }
    return ActiveSet(stick, t, settled);
}

// The friction torques of a prepared update (reference `finish_driveline`):
// a box-constrained problem on the end-of-step slip speeds (stick:
// gᵀ(ω + Δω) = 0 with T within [lo, hi]; slip: T at the bound in the
// direction of slip), solved by an active-set iteration warm-started from
// `guess` (slipping elements start at the bound in the direction of their
// free slip speed); should that not settle, a second attempt starts with
// every element stuck (two calls of active_set, as in the reference).
// Then Δω and the end slip speeds.
fn finish_driveline(d: DrivelineModel, dt: f32, omega: vec4<f32>, p: DrivePrep, bounds: CouplingBounds, guess: vec3<bool>) -> DriveSolve {
    let stick0 = guess & bounds.friction;
    let start = select(bounds.lo, bounds.hi, p.v > vec3<f32>(0.0));
    let t0 = select(vec3<f32>(0.0), start, bounds.friction & !stick0);
    var st = ActiveSet(stick0, t0, !any(bounds.friction));
    if !st.settled {
        st = active_set(p, bounds, st.stick, st.t);
    }
    if !st.settled {
        st = active_set(p, bounds, bounds.friction, vec3<f32>(0.0));
    }
    let t = st.t;
    var dw = p.x0;
    dw -= dt * p.xg0 * t[0];
    dw -= dt * p.xg1 * t[1];
    dw -= dt * p.xg2 * t[2];
    let slip_end = slip_speeds(d, omega + dw);
    let kinds = vec3<u32>(d.coupling[0].kind, d.coupling[1].kind, d.coupling[2].kind);
    let torque = select(t, bounds.visc * slip_end, kinds == vec3<u32>(COUPLING_VISCOUS));
    return DriveSolve(dw, torque, slip_end, st.stick);
}

// ∂Δω/∂T_shaft of a prepared update with its final stick set (reference
// `shaft_sensitivity`): stuck couplings keep their slip speed at zero,
// slipping ones hold their torque.
fn shaft_sensitivity(d: DrivelineModel, dt: f32, p: DrivePrep, stick: vec3<bool>) -> vec4<f32> {
    var sens = p.x1;
    if any(stick) {
        let ws0 = select(vec3<f32>(1.0, 0.0, 0.0), select(vec3<f32>(0.0), p.w0, stick), stick[0]);
        let ws1 = select(vec3<f32>(0.0, 1.0, 0.0), select(vec3<f32>(0.0), p.w1, stick), stick[1]);
        let ws2 = select(vec3<f32>(0.0, 0.0, 1.0), select(vec3<f32>(0.0), p.w2, stick), stick[2]);
        let rs = select(
            vec3<f32>(0.0),
            vec3<f32>(gdot(coupling_dir(d, 0u), p.x1), gdot(coupling_dir(d, 1u), p.x1), gdot(coupling_dir(d, 2u), p.x1)),
            stick,
        );
        let dt_s = solve3(ws0, ws1, ws2, rs);
        if stick[0] {
            sens -= dt * p.xg0 * dt_s[0];
        }
        if stick[1] {
            sens -= dt * p.xg1 * dt_s[1];
        }
        if stick[2] {
            sens -= dt * p.xg2 * dt_s[2];
        }
    }
    return sens;
}

// A 4×4 system after Gaussian elimination without pivoting: the upper
// triangle (rows updated whole; the entries left of the pivot that the
// reference skips are never read again) and the elimination factors.
struct Lu4 {
    r0: vec4<f32>,
    r1: vec4<f32>,
    r2: vec4<f32>,
    r3: vec4<f32>,
    f10: f32,
    f20: f32,
    f30: f32,
    f21: f32,
    f31: f32,
    f32_: f32,
}

// The elimination of the reference's `solve4_multi` with its loops written out.
fn factor4(a: Rows4) -> Lu4 {
    var r0 = a.r0;
    var r1 = a.r1;
    var r2 = a.r2;
    var r3 = a.r3;
    // k = 0
    let inv0 = 1.0 / r0[0];
    let f10 = r1[0] * inv0;
    r1 -= f10 * r0;
    let f20 = r2[0] * inv0;
    r2 -= f20 * r0;
    let f30 = r3[0] * inv0;
    r3 -= f30 * r0;
    // k = 1
    let inv1 = 1.0 / r1[1];
    let f21 = r2[1] * inv1;
    r2 -= f21 * r1;
    let f31 = r3[1] * inv1;
    r3 -= f31 * r1;
    // k = 2
    let inv2 = 1.0 / r2[2];
    let f32_ = r3[2] * inv2;
    r3 -= f32_ * r2;
    return Lu4(r0, r1, r2, r3, f10, f20, f30, f21, f31, f32_);
}

// Forward elimination of one right-hand side and back substitution.
fn lu_solve4(lu: Lu4, b: vec4<f32>) -> vec4<f32> {
    var y = b;
    y[1] -= lu.f10 * y[0];
    y[2] -= lu.f20 * y[0];
    y[3] -= lu.f30 * y[0];
    y[2] -= lu.f21 * y[1];
    y[3] -= lu.f31 * y[1];
    y[3] -= lu.f32_ * y[2];
    var x = vec4<f32>(0.0);
    x[3] = y[3] / lu.r3[3];
    x[2] = (y[2] - lu.r2[3] * x[3]) / lu.r2[2];
    x[1] = (y[1] - lu.r1[2] * x[2] - lu.r1[3] * x[3]) / lu.r1[1];
    x[0] = (y[0] - lu.r0[1] * x[1] - lu.r0[2] * x[2] - lu.r0[3] * x[3]) / lu.r0[0];
    return x;
}

// Solve a symmetric positive-definite 4×4 system (the reference's `solve4`).
fn solve4(a: Rows4, b: vec4<f32>) -> vec4<f32> {
    return lu_solve4(factor4(a), b);
}

// Solve a 3×3 system given by its rows by Gaussian elimination without
// pivoting (the reference's `solve3` with its loops written out).
fn solve3(a0: vec3<f32>, a1: vec3<f32>, a2: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    var r1 = a1;
    var r2 = a2;
    var y = b;
    let inv0 = 1.0 / a0[0];
    let f10 = r1[0] * inv0;
    r1 -= f10 * a0;
    y[1] -= f10 * y[0];
    let f20 = r2[0] * inv0;
    r2 -= f20 * a0;
    y[2] -= f20 * y[0];
    let inv1 = 1.0 / r1[1];
    let f21 = r2[1] * inv1;
    r2 -= f21 * r1;
    y[2] -= f21 * y[1];
    var x = vec3<f32>(0.0);
    x[2] = y[2] / r2[2];
    x[1] = (y[1] - r1[2] * x[2]) / r1[1];
    x[0] = (y[0] - a0[1] * x[1] - a0[2] * x[2]) / a0[0];
    return x;
}
