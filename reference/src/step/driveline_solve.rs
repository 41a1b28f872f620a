//! Stage 6 of the step, the driveline solve (docs/model.md §"Step order"):
//! prime-mover torque at the current motor speed, brakes, traction control and
//! the implicit wheel-spin update, as its sub-stages in order. The same
//! functions and structs are in shaders/step.wgsl (its driveline-solve part).

use super::{Tires, WheelKinematics};
use crate::config::DiffKind;
use crate::config::Powertrain;
use crate::driveline::{
    coupling_bounds, finish_driveline, motor_envelope, open_sensitivity, prepare_driveline,
    shaft_sensitivity, shift_shaft, solve_open, CouplingBounds, DrivePrep, DriveSolve,
    DrivelineModel, SpinInputs,
};
use crate::driver::DriverOut;
use crate::powertrain::{engine_max_torque, engine_torque, gear_ratio, limit_by_battery};
use crate::real::{each, Flag, Mask, Num};
use crate::sim::{Model, State, StepOut};
use crate::tire::{combine, long_force, TireOut};

#[cfg(test)]
mod lanes_tests;

/// The combustion path: engine → launch clutch → gear i_g → the driveline's
/// input shaft (ω_m). i_g (1 on the other paths), the kinematic engine speed
/// i_g ω_m and the engine's (rad/s), and whether the clutch is locked.
#[derive(Clone, Copy, Debug)]
pub(super) struct Clutch<T: Num> {
    pub(super) ig: T,
    pub(super) w_kin: T,
    pub(super) locked: Flag<T>,
    pub(super) w_engine: T,
}

/// The prime mover's command (throttle or fraction of the motor envelope) and
/// the brake torque demanded of all wheels together (N·m).
#[derive(Clone, Copy, Debug)]
struct Demand<T> {
    command: T,
    brake_demand: T,
}

/// Prime-mover torque (motor or engine, N·m) and the torque it puts on the
/// driveline's input shaft (N·m).
#[derive(Clone, Copy, Debug)]
pub(super) struct Torques<T> {
    pub(super) tm: T,
    pub(super) shaft: T,
}

/// The friction brakes: the torque they take over from regeneration (N·m),
/// each wheel's brake torque (N·m) and regularisation stiffness −∂τ_b/∂ω
/// (N·m·s/rad) at the current evaluation point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Brakes<T> {
    pub(super) fric: T,
    pub(super) tau: [T; 4],
    pub(super) k: [T; 4],
}

/// The implicit wheel-spin update as the driveline solve refines it: tire plus
/// brake torques and stiffnesses at the evaluation point, the input torques
/// predicted for the capacities, the coupling bounds, the prepared system
/// (coupled layouts), the solution and the point it was linearised about.
#[derive(Clone, Copy, Debug)]
struct SpinSolve<T: Num> {
    tau_s: [T; 4],
    damp_s: [T; 4],
    predicted: [T; 3],
    bounds: CouplingBounds<T>,
    prep: Option<DrivePrep<T>>,
    sol: DriveSolve<T>,
    last_eval_dw: [T; 4],
}

impl<T: Num> SpinSolve<T> {
    /// The wheel-spin update's inputs with this solve's torques and
    /// stiffnesses, linearised about `eval_dw`.
    #[inline(always)]
    fn inputs<'a>(
        &'a self,
        m: &Model<T>,
        shaft: T,
        omega: &'a [T; 4],
        eval_dw: &'a [T; 4],
    ) -> SpinInputs<'a, T> {
        SpinInputs {
            jw: m.jw,
            dt: m.dt,
            shaft_torque: shaft,
            omega,
            tau: &self.tau_s,
            damping: &self.damp_s,
            eval_dw,
        }
    }
}

/// The driveline's torsional compliance in this step's implicit update
/// (docs/model.md §6). The motor shaft's speed ω_m and the twist φ are
/// states; backward Euler on J ω̇_m = T − T_DL with
/// T_DL = K φ + β (ω_m − Σ c_i ω_i) leaves the wheel update its rigid form,
/// with the inertia J_eff = J q/(J + q) in place of J and the shaft torque
/// T_eff = (J S + q T)/(J + q) in place of T, where q = (K dt + β) dt and
/// S = K φ + (K dt + β)(ω_m − Σ c_i ω_i): the spring and damper's torque
/// with this step's twist and the speeds at its start. (K, β, J at the motor
/// shaft; K → ∞ gives J_eff → J, T_eff → T.)
#[derive(Clone, Copy, Debug)]
pub(super) struct Compliance<T: Num> {
    /// Where the driveline is compliant (per lane).
    pub(super) on: Flag<T>,
    /// q/(J + q) (−): the share of a change of T that reaches the wheels this step.
    pub(super) share: T,
    /// J S/(J + q) (N·m): the spring and damper's part of T_eff.
    pub(super) held: T,
    /// J_eff (kg·m²).
    pub(super) inertia: T,
    /// dt/(J + q) (s/(kg·m²)) and J/(J + q) (−): the end-of-step twist rate's
    /// weights.
    gain: T,
    keep: T,
}

impl<T: Num> Compliance<T> {
    /// This step's compliance of the driveline `dl` (J = `dl.jm`, the engine's
    /// inertia included where its clutch is locked) from the state `s`.
    #[inline(always)]
    pub(super) fn new(dl: &DrivelineModel<T>, s: &State<T>, dt: T) -> Self {
        let on = dl.compliant();
        let k_step = dl.shaft_stiffness * dt + dl.shaft_damping;
        let q = k_step * dt;
        let rate = s.motor_speed - dl.motor_speed(&s.omega);
        let spring = dl.shaft_stiffness * s.shaft_twist + k_step * rate;
        let den = dl.jm + q;
        Compliance {
            on,
            share: q / den,
            held: dl.jm * spring / den,
            inertia: dl.jm * q / den,
            gain: dt / den,
            keep: dl.jm / den,
        }
    }

    /// The rigid driveline's (no lane compliant).
    #[inline(always)]
    pub(super) fn rigid() -> Self {
        let zero = T::zero();
        Compliance {
            on: Flag::<T>::splat(false),
            share: T::one(),
            held: zero,
            inertia: zero,
            gain: zero,
            keep: zero,
        }
    }

    /// The shaft torque the wheel update sees for a shaft torque `t` (N·m).
    #[inline(always)]
    pub(super) fn effective(&self, t: T) -> T {
        T::select(self.on, self.held + self.share * t, t)
    }

    /// The driveline `dl` with the compliant lanes' J_eff.
    #[inline(always)]
    fn driveline(&self, dl: &DrivelineModel<T>) -> DrivelineModel<T> {
        DrivelineModel {
            jm: T::select(self.on, self.inertia, dl.jm),
            ..*dl
        }
    }

    /// The change of T_eff (N·m) that a change `delta` of T (N·m) makes.
    #[inline(always)]
    fn effective_change(&self, delta: T) -> T {
        T::select(self.on, self.share * delta, delta)
    }

    /// The end-of-step motor shaft speed (rad/s) and twist (rad) after the
    /// wheel update `dw` (rad/s) from the state `s` with the shaft torque
    /// `shaft` (N·m), where compliant: the motor's backward-Euler equation
    /// with T_DL = K φ + (K dt + β) ṡ gives the twist rate
    /// ṡ = (dt (T − K φ) + J (ω_m − Σ c_i ω_i(end)))/(J + q) (a form without
    /// the cancellation of T_DL − K φ, which f32 would amplify by 1/(K dt + β));
    /// rigid, Σ c_i ω_i and 0.
    #[inline(always)]
    pub(super) fn end_of_step(
        &self,
        dl: &DrivelineModel<T>,
        s: &State<T>,
        dt: T,
        shaft: T,
        dw: &[T; 4],
    ) -> (T, T) {
        let omega_end: [T; 4] = each(|i| s.omega[i] + dw[i]);
        let rigid = dl.motor_speed(&omega_end);
        if !self.on.any() {
            return (rigid, T::zero());
        }
        let rate = self.gain * (shaft - dl.shaft_stiffness * s.shaft_twist)
            + self.keep * (s.motor_speed - rigid);
        (
            T::select(self.on, rigid + rate, rigid),
            T::select(self.on, s.shaft_twist + dt * rate, T::zero()),
        )
    }
}

/// What the driveline solve hands on: motor speed (rad/s), the clutch, the
/// command, the torques, the brakes and the wheel-spin update Δω with the
/// point the tires were last evaluated at (rad/s).
#[derive(Clone, Copy, Debug)]
pub(super) struct Solved<T: Num> {
    pub(super) omega_m: T,
    pub(super) compliance: Compliance<T>,
    pub(super) clutch: Clutch<T>,
    pub(super) command: T,
    pub(super) torque: Torques<T>,
    pub(super) brakes: Brakes<T>,
    pub(super) dw: [T; 4],
    pub(super) last_eval_dw: [T; 4],
}

/// Stage 6: the driveline: prime-mover torque at the current motor speed, brakes,
/// traction control and the implicit wheel-spin update (driveline.rs).
#[inline(always)]
pub(super) fn driveline_solve<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    d: &DriverOut<T>,
    w: &WheelKinematics<T>,
    tires: &mut Tires<T>,
) -> Solved<T> {
    let zero = T::zero();
    let omega_m = m.driveline.shaft_speed(s.motor_speed, &s.omega);
    let combustion = m.pt.kind == Powertrain::Combustion;
    let clutch = combustion_clutch(m, s, omega_m);
    // The motor's torque envelope at this speed (electric and ideal paths):
    // the drive cycle's capacity, the command's torque, the regeneration cap.
    let envelope = if combustion {
        zero
    } else {
        motor_envelope(&m.driveline, omega_m)
    };
    let demand = drive_cycle_demand(m, s, d, &clutch, envelope);
    let mut torque = prime_mover_torque(m, s, &clutch, &demand, envelope, omega_m);
    let mut brakes = friction_brakes(m, s, torque.shaft, demand.brake_demand);
    o.brake_torque = brakes.fric;
    // The driveline with the engine's inertia where the clutch is locked.
    let dl_engine;
    let dl: &DrivelineModel<T> = if combustion {
        dl_engine = DrivelineModel {
            jm: m.driveline.jm
                + T::select(clutch.locked, m.pt.e_inertia * clutch.ig * clutch.ig, zero),
            ..m.driveline
        };
        &dl_engine
    } else {
        &m.driveline
    };
    let tc_active = traction_limit(m, s, &mut torque);
    active_clutches(dl, s, m.dt);
    // Compliant lanes solve the wheels with J_eff and T_eff.
    let compliant = dl.compliant();
    let (compliance, dl_compliant);
    let dl: &DrivelineModel<T> = if compliant.any() {
        compliance = Compliance::new(dl, s, m.dt);
        dl_compliant = compliance.driveline(dl);
        &dl_compliant
    } else {
        compliance = Compliance::rigid();
        dl
    };
    let shaft = compliance.effective(torque.shaft);
    let mut spins = first_solve(m, dl, s, tires, &brakes, shaft);
    traction_control(m, dl, s, w, tc_active, &compliance, &mut torque, &mut spins);
    let shaft_eff = compliance.effective(torque.shaft);
    newton_iterations(m, dl, s, o, w, tires, &mut brakes, shaft_eff, &mut spins);
    torque_passes(m, dl, s, o, w, tires, &brakes, &mut spins);
    s.stick = spins.sol.stick;
    o.coupling_torque = spins.sol.torque;
    o.coupling_slip = spins.sol.slip_end;
    o.coupling_lo = spins.bounds.lo;
    o.coupling_hi = spins.bounds.hi;
    Solved {
        omega_m,
        compliance,
        clutch,
        command: demand.command,
        torque,
        brakes,
        dw: spins.sol.dw,
        last_eval_dw: spins.last_eval_dw,
    }
}

/// Stage 6a: the launch clutch slips while i_g ω_m is below idle; the engine's
/// inertia joins the driveline (J_e i_g²) once it is locked.
#[inline(always)]
fn combustion_clutch<T: Num>(m: &Model<T>, s: &State<T>, omega_m: T) -> Clutch<T> {
    let pt = &m.pt;
    let ig = if pt.kind == Powertrain::Combustion {
        gear_ratio(pt, s.pt.gear)
    } else {
        T::one()
    };
    let w_kin = ig * omega_m;
    Clutch {
        ig,
        w_kin,
        locked: w_kin.ge(pt.e_idle),
        w_engine: w_kin.max(pt.e_idle),
    }
}

/// Stage 6b: drive cycle: the driver's force demand becomes an accelerator command
/// (fraction of what the prime mover can give now) or a brake demand; the
/// other maneuvers keep the driver's command.
#[inline(always)]
fn drive_cycle_demand<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    d: &DriverOut<T>,
    clutch: &Clutch<T>,
    envelope: T,
) -> Demand<T> {
    let combustion = m.pt.kind == Powertrain::Combustion;
    if m.drive_cycle && combustion {
        let max_torque = engine_max_torque(&m.pt, clutch.w_engine);
        combustion_cycle_demand(m, s, d, clutch, max_torque)
    } else if m.drive_cycle {
        electric_cycle_demand(m, s, d, envelope)
    } else {
        Demand {
            command: d.command,
            brake_demand: T::zero(),
        }
    }
}

/// Stage 6b on the combustion path: engine braking first: the throttle that
/// gives the wanted wheel torque (T_e = θ (T_max + T_fric) − T_fric through a
/// locked clutch, `max_torque` = T_max at the engine speed, N·m), the friction
/// brakes only for what closed-throttle engine braking lacks.
#[inline(always)]
fn combustion_cycle_demand<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    d: &DriverOut<T>,
    clutch: &Clutch<T>,
    max_torque: T,
) -> Demand<T> {
    let zero = T::zero();
    let one = T::one();
    let pt = &m.pt;
    let floor = T::from_f64(DEMAND_DIVISOR_FLOOR);
    let wheel_torque = d.force_demand * m.r0;
    let eff = pt.gb_eff * m.driveline.eta;
    let per_te = clutch.ig * m.sum_c;
    let te_req = T::select(
        wheel_torque.ge(zero),
        wheel_torque / (per_te * eff).max(floor),
        wheel_torque * eff / per_te.max(floor),
    );
    let fric = T::select(clutch.locked, pt.e_friction, zero);
    let engine = te_req.ge(-fric);
    let raw = (te_req + fric) / (max_torque + fric).max(floor);
    let rest = -wheel_torque - fric * per_te / eff;
    let over_engine = raw.gt(one) & d.force_demand.gt(zero);
    let over_brakes = rest.gt(pt.brake_max);
    s.drv.saturated = (engine & over_engine) | (!engine & over_brakes);
    Demand {
        command: T::select(engine, raw.min(one), zero),
        brake_demand: T::select(engine, zero, rest.min(pt.brake_max)),
    }
}

/// Stage 6b on the electric and ideal paths: a wheel torque demand ≥ 0 is a
/// fraction of the motor's capacity through the gearing (`envelope`, N·m), a
/// negative one a brake demand; the command is otherwise the driver's.
#[inline(always)]
fn electric_cycle_demand<T: Num>(
    m: &Model<T>,
    s: &mut State<T>,
    d: &DriverOut<T>,
    envelope: T,
) -> Demand<T> {
    let zero = T::zero();
    let one = T::one();
    let wheel_torque = d.force_demand * m.r0;
    let capacity = envelope * m.driveline.eta * m.sum_c;
    let traction = wheel_torque.ge(zero);
    let raw = wheel_torque / capacity.max(T::from_f64(DEMAND_DIVISOR_FLOOR));
    let over_motor = raw.gt(one) & d.force_demand.gt(zero);
    let over_brakes = (-wheel_torque).gt(m.pt.brake_max);
    s.drv.saturated = (traction & over_motor) | (!traction & over_brakes);
    Demand {
        command: T::select(traction, raw.min(one), d.command),
        brake_demand: T::select(traction, zero, (-wheel_torque).min(m.pt.brake_max)),
    }
}

/// Stage 6c: the prime mover's torque and the shaft torque it gives through the
/// gearing: the engine through clutch and gear, or the motor within its
/// envelope and the battery's limits, regenerating first when braking.
#[inline(always)]
fn prime_mover_torque<T: Num>(
    m: &Model<T>,
    s: &State<T>,
    clutch: &Clutch<T>,
    demand: &Demand<T>,
    envelope: T,
    omega_m: T,
) -> Torques<T> {
    let pt = &m.pt;
    if pt.kind == Powertrain::Combustion {
        let throttle = demand.command.clamp(T::zero(), T::one());
        // Full load to engine braking, continuously, through a locked clutch;
        // nothing is dragged through a slipping one.
        let te = engine_torque(pt, throttle, clutch.w_engine, clutch.locked);
        engine_shaft_torque(m, clutch, te)
    } else {
        let mut tm = motor_demand_torque(m, s, demand, envelope, omega_m);
        if pt.has_battery {
            tm = limit_by_battery(pt, &s.pt, tm, omega_m);
        }
        motor_shaft_torque(m, tm, omega_m)
    }
}

/// The engine torque `te` (N·m) through the gear and the gearing: η in
/// traction, 1/η when the engine brakes.
#[inline(always)]
fn engine_shaft_torque<T: Num>(m: &Model<T>, clutch: &Clutch<T>, te: T) -> Torques<T> {
    let eff = m.pt.gb_eff * m.driveline.eta;
    let ig = clutch.ig;
    Torques {
        tm: te,
        shaft: T::select(te.ge(T::zero()), te * ig * eff, te * ig / eff),
    }
}

/// The motor torque the command asks of the envelope (N·m), or, when braking,
/// regeneration first, up to the motor envelope, its share fading out
/// linearly below the fade speed (the friction brakes take the rest); before
/// the battery's limits.
#[inline(always)]
fn motor_demand_torque<T: Num>(
    m: &Model<T>,
    s: &State<T>,
    demand: &Demand<T>,
    envelope: T,
    omega_m: T,
) -> T {
    let zero = T::zero();
    let one = T::one();
    let pt = &m.pt;
    let tm = demand.command * envelope;
    let braking = demand.brake_demand.gt(zero);
    if !braking.any() {
        return tm;
    }
    let fade = T::select(
        pt.regen_fade.gt(zero),
        (s.vx.abs() / pt.regen_fade).min(one),
        one,
    );
    let want = demand.brake_demand * m.driveline.eta / m.sum_c;
    T::select(braking, -(want * fade).min(envelope) * omega_m.sign(), tm)
}

/// The motor torque `tm` (N·m) on the shaft through the gearing: η in
/// traction, 1/η in regeneration (UAB (44)).
#[inline(always)]
fn motor_shaft_torque<T: Num>(m: &Model<T>, tm: T, omega_m: T) -> Torques<T> {
    let motoring = (tm * omega_m).ge(T::zero());
    Torques {
        tm,
        shaft: T::select(motoring, tm * m.driveline.eta, tm / m.driveline.eta),
    }
}

/// Stage 6d: friction brakes: what regeneration did not cover, shared by the wheels,
/// with a regularised sign of the wheel speed (implicit below the floor).
#[inline(always)]
fn friction_brakes<T: Num>(m: &Model<T>, s: &State<T>, shaft: T, brake_demand: T) -> Brakes<T> {
    let zero = T::zero();
    let regen_wheel = T::select(shaft.lt(zero), -shaft * m.sum_c, zero);
    let brake_fric = (brake_demand - regen_wheel).max(zero);
    let mut b = Brakes {
        fric: brake_fric,
        tau: [zero; 4],
        k: [zero; 4],
    };
    let braking = brake_fric.gt(zero);
    if braking.any() {
        for i in 0..4 {
            let (tau, k) = brake_at(m, brake_fric, i, s.omega[i]);
            b.tau[i] = T::select(braking, tau, zero);
            b.k[i] = T::select(braking, k, zero);
        }
    }
    b
}

/// Friction-brake torque of wheel i and its regularisation stiffness
/// −∂τ_b/∂ω at wheel speed w.
#[inline(always)]
fn brake_at<T: Num>(m: &Model<T>, brake_fric: T, i: usize, w: T) -> (T, T) {
    let one = T::one();
    let b = brake_fric * m.pt.brake_share[i];
    let x = w / m.brake_floor;
    let k = T::select(x.abs().lt(one), b / m.brake_floor, T::zero());
    (-b * x.clamp(-one, one), k)
}

/// Stage 6e: the traction control starts from the torque it allowed last step, raised
/// at most at its recovery rate, so that each step's cut is a small correction.
/// Whether it is active this step.
#[inline(always)]
fn traction_limit<T: Num>(m: &Model<T>, s: &State<T>, torque: &mut Torques<T>) -> Flag<T> {
    let zero = T::zero();
    let tc_active = m.slip_limit.gt(zero) & torque.shaft.gt(zero);
    if tc_active.any() {
        let allowed = s.tc_torque.max(zero) + m.tc_rate * m.dt;
        let cut = tc_active & torque.shaft.gt(allowed);
        torque.tm = T::select(cut, torque.tm * allowed / torque.shaft, torque.tm);
        torque.shaft = T::select(cut, allowed, torque.shaft);
    }
    tc_active
}

/// Stage 6f: active clutches: capacity follows K·|Δω| through the hydraulic lag.
#[inline(always)]
fn active_clutches<T: Num>(dl: &DrivelineModel<T>, s: &mut State<T>, dt: T) {
    for k in 0..3 {
        let c = &dl.coupling[k];
        if c.kind == DiffKind::Active {
            let cmd = (c.active_gain * c.slip_speed(&s.omega).abs()).min(c.active_max);
            s.clutch_cap[k] += dt / (c.active_lag + dt) * (cmd - s.clutch_cap[k]);
        }
    }
}

/// Tire plus brake torques and stiffnesses of the four wheels.
#[inline(always)]
fn with_brakes<T: Num>(tires: &Tires<T>, brakes: &Brakes<T>) -> ([T; 4], [T; 4]) {
    (
        each(|i| tires.tau[i] + brakes.tau[i]),
        each(|i| tires.damping[i] + brakes.k[i]),
    )
}

/// Stage 6g: the first implicit wheel-spin update, linearised about the start of the
/// step, with the capacities of the input torques predicted by linear
/// extrapolation of the last two steps while an input torque grows in magnitude,
/// else held (the torque-dependent capacities then usually start converged).
/// Extrapolating a fall too foresaw, after a traction-control cut, a further
/// fall: too little locking torque and too much slip at the low-friction wheel,
/// and the traction control cut again (a saw-tooth of the motor torque). Layouts with coupling elements keep the prepared
/// (factorised) system, so the traction control and the torque passes only
/// redo the cheap part.
#[inline(always)]
fn first_solve<T: Num>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &State<T>,
    tires: &Tires<T>,
    brakes: &Brakes<T>,
    shaft: T,
) -> SpinSolve<T> {
    let zero = T::zero();
    let (tau_s, damp_s) = with_brakes(tires, brakes);
    let mut predicted = s.diff_input;
    for k in 0..3 {
        let growth = s.diff_input[k] - s.diff_input_prev[k];
        let rising = s.diff_input[k].abs().gt(s.diff_input_prev[k].abs());
        predicted[k] += T::select(rising, growth, T::zero());
    }
    let bounds = coupling_bounds(dl, &s.omega, &predicted, &s.clutch_cap);
    let mut spins = SpinSolve {
        tau_s,
        damp_s,
        predicted,
        bounds,
        prep: None,
        sol: DriveSolve::default(),
        last_eval_dw: [zero; 4],
    };
    solve_spins(&mut spins, m, dl, &s.omega, shaft, &s.stick);
    spins
}

/// Solve the wheel spins linearised about `spins.last_eval_dw` with its
/// torques, stiffnesses and bounds, from the stick-set guess `stick`. Layouts
/// with coupling elements keep the prepared (factorised) system, so the
/// traction control and the torque passes only redo the cheap part.
#[inline(always)]
fn solve_spins<T: Num>(
    spins: &mut SpinSolve<T>,
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    omega: &[T; 4],
    shaft: T,
    stick: &[Flag<T>; 3],
) {
    let u = spins.inputs(m, shaft, omega, &spins.last_eval_dw);
    if m.driveline.has_couplings {
        let p = prepare_driveline(dl, &u, &spins.bounds);
        spins.sol = finish_driveline(dl, m.dt, omega, &p, &spins.bounds, stick);
        spins.prep = Some(p);
    } else {
        spins.sol = solve_open(dl, &u);
    }
}

/// Stage 6h: traction control (ideal slip limiter): cut a positive shaft torque to
/// what keeps every wheel's end-of-step slip at or below the limit, using the
/// sensitivity ∂Δω/∂T_shaft of the same solve; then solve again.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn traction_control<T: Num>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &mut State<T>,
    w: &WheelKinematics<T>,
    tc_active: Flag<T>,
    compliance: &Compliance<T>,
    torque: &mut Torques<T>,
    spins: &mut SpinSolve<T>,
) {
    let zero = T::zero();
    let k_end: [T; 4] = each(|i| w.end_slip(i, s.omega[i] + spins.sol.dw[i]));
    let mut over = Flag::<T>::splat(false);
    for k in k_end {
        over = over | k.gt(m.slip_limit);
    }
    let limiting = tc_active & over;
    if limiting.any() {
        // The cut the wheels need (in T_eff) is taken off the motor torque;
        // on a compliant driveline only its share reaches the wheels this
        // step (the spring holds the rest), and the limiter goes on cutting
        // in the next steps while the slip stays high. (Dividing the cut by
        // the share, the motor torque that would do it in one step, cuts the
        // whole torque at every excursion: a bang-bang limit cycle.)
        let cut = traction_cut(m, dl, w, &k_end, spins).min(torque.shaft);
        let cutting = limiting & cut.gt(zero);
        if cutting.any() {
            let ratio = (torque.shaft - cut) / torque.shaft;
            torque.shaft = T::select(cutting, torque.shaft - cut, torque.shaft);
            torque.tm = T::select(cutting, torque.tm * ratio, torque.tm);
            let shaft_eff = compliance.effective(torque.shaft);
            let sol = match &mut spins.prep {
                Some(p) => {
                    let mut shifted = *p;
                    shift_shaft(dl, &mut shifted, -compliance.effective_change(cut));
                    *p = p.or_where(cutting, &shifted);
                    finish_driveline(dl, m.dt, &s.omega, p, &spins.bounds, &s.stick)
                }
                None => solve_open(dl, &spins.inputs(m, shaft_eff, &s.omega, &[zero; 4])),
            };
            spins.sol = spins.sol.or_where(cutting, &sol);
        }
    }
    s.tc_torque = T::select(tc_active, torque.shaft, s.tc_torque);
}

/// The shaft-torque cut (N·m, ≥ 0) that brings every wheel's end-of-step slip
/// `k_end` (−) down to the limit, by the sensitivity ∂Δω/∂T_shaft of the solve
/// (wheels whose slip hardly responds are left out).
#[inline(always)]
fn traction_cut<T: Num>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    w: &WheelKinematics<T>,
    k_end: &[T; 4],
    spins: &SpinSolve<T>,
) -> T {
    let sens = match &spins.prep {
        Some(p) => shaft_sensitivity(dl, m.dt, p, &spins.sol.stick),
        None => open_sensitivity(dl, m.jw, m.dt, &spins.damp_s),
    };
    let mut cut = T::zero();
    for i in 0..4 {
        let dk_dt = w.radius[i] / w.den[i] * sens[i];
        let cutting = dk_dt.gt(T::from_f64(TC_SLIP_RATE_FLOOR)) & k_end[i].gt(m.slip_limit);
        cut = T::select(cutting, cut.max((k_end[i] - m.slip_limit) / dk_dt), cut);
    }
    cut
}

/// Stage 6i: Newton iterations: re-evaluate the longitudinal tire force at the new
/// wheel speeds and solve again, so the stiff, concave slip law is solved, not
/// just linearised. They matter where the spin–slip coupling can be stiff
/// (dt·r²·∂F/∂κ|₀/v > J_w: low speed, launch); elsewhere the linearised update
/// suffices. `newton_iterations` is a cap: the iteration stops once no
/// wheel's end-of-step slip moved by more than NEWTON_TOLERANCE, so a step
/// that converges does not depend on the cap. Each lane stops at its own
/// converged iteration (its values are then held) while the others go on.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn newton_iterations<T: Num>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &State<T>,
    o: &mut StepOut<T>,
    w: &WheelKinematics<T>,
    tires: &mut Tires<T>,
    brakes: &mut Brakes<T>,
    shaft: T,
    spins: &mut SpinSolve<T>,
) {
    let stiff = tires.stiff;
    let mut done = !stiff;
    // Slip of each wheel at its last evaluation (the start of the step first).
    let mut eval_slip = o.kappa;
    for _ in 0..m.newton_iterations {
        let run = !done;
        if !run.any() {
            break;
        }
        reevaluate_tires(m, s, o, w, tires, brakes, spins, &mut eval_slip, run);
        let (tau_s, damp_s) = with_brakes(tires, brakes);
        // The solution and prepared system before this iteration, kept for the
        // lanes that do not run it.
        let (sol0, prep0) = (spins.sol, spins.prep);
        for i in 0..4 {
            spins.tau_s[i] = T::select(run, tau_s[i], spins.tau_s[i]);
            spins.damp_s[i] = T::select(run, damp_s[i], spins.damp_s[i]);
        }
        let stick = spins.sol.stick;
        solve_spins(spins, m, dl, &s.omega, shaft, &stick);
        spins.sol = sol0.or_where(run, &spins.sol);
        if let (Some(p), Some(p0)) = (&mut spins.prep, &prep0) {
            *p = p0.or_where(run, p);
        }
        let mut change = T::zero();
        for i in 0..4 {
            change = change
                .max(w.radius[i] * (spins.sol.dw[i] - spins.last_eval_dw[i]).abs() / w.den[i]);
        }
        done = done | (run & change.le(T::from_f64(NEWTON_TOLERANCE)));
    }
}

/// One Newton iteration's evaluation of the tires (and brakes) at the wheel
/// speeds of the last solve, in the lanes of `run`: `o.tire`, the tires'
/// torques and stiffnesses, the evaluation point and slip.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn reevaluate_tires<T: Num>(
    m: &Model<T>,
    s: &State<T>,
    o: &mut StepOut<T>,
    w: &WheelKinematics<T>,
    tires: &mut Tires<T>,
    brakes: &mut Brakes<T>,
    spins: &mut SpinSolve<T>,
    eval_slip: &mut [T; 4],
    run: Flag<T>,
) {
    let zero = T::zero();
    let braking = run & brakes.fric.gt(zero);
    for i in 0..4 {
        let mut tin = tires.tins[i];
        let k = w.end_slip(i, s.omega[i] + spins.sol.dw[i]);
        // A slip that changed sign since the last evaluation is evaluated
        // at zero slip instead, the inflection point of both slip laws:
        // tangents taken on the flat parts on either side can send the
        // iteration back and forth across it without converging; from the
        // steepest point it lands short of the root and then converges.
        let flipped = (k * eval_slip[i]).lt(zero);
        let eval_dw = T::select(
            flipped,
            w.v_long[i] / w.radius[i] - s.omega[i],
            spins.sol.dw[i],
        );
        spins.last_eval_dw[i] = T::select(run, eval_dw, spins.last_eval_dw[i]);
        tin.kappa = T::select(flipped, zero, k);
        eval_slip[i] = T::select(run, tin.kappa, eval_slip[i]);
        let (fx0, dfx0) = long_force(&tin, m.tire_exponential);
        let tf = combine(
            fx0,
            o.tire[i].fy0,
            dfx0,
            tin.mu * tin.fz,
            tin.kappa,
            tin.alpha,
        );
        let damping = (w.radius[i] * w.radius[i] * tf.dfx_dkappa / w.den[i]).max(zero);
        tires.tau[i] = T::select(run, -w.radius[i] * tf.fx, tires.tau[i]);
        tires.damping[i] = T::select(run, damping, tires.damping[i]);
        o.tire[i] = tire_where(run, &tf, &o.tire[i]);
        if braking.any() {
            // At the same evaluation point as the tire.
            let (tau_b, k_b) = brake_at(m, brakes.fric, i, s.omega[i] + spins.last_eval_dw[i]);
            brakes.tau[i] = T::select(braking, tau_b, brakes.tau[i]);
            brakes.k[i] = T::select(braking, k_b, brakes.k[i]);
        }
    }
}

/// The tire output `t` in the lanes of `take`, `f` in the others.
#[inline(always)]
fn tire_where<T: Num>(take: Flag<T>, t: &TireOut<T>, f: &TireOut<T>) -> TireOut<T> {
    TireOut {
        fy0: T::select(take, t.fy0, f.fy0),
        fx: T::select(take, t.fx, f.fx),
        fy: T::select(take, t.fy, f.fy),
        dfx_dkappa: T::select(take, t.dfx_dkappa, f.dfx_dkappa),
        grip: T::select(take, t.grip, f.grip),
    }
}

/// Fixed-point passes of the torque-dependent coupling capacities per step.
pub const TORQUE_PASSES: usize = 6;

/// The torque passes have converged when no differential's input torque
/// moved by more than this, relative to the largest (−).
pub const TORQUE_PASS_TOLERANCE: f64 = 1e-7;

/// Traction control: a wheel whose end-of-step slip grows by less than this
/// per N·m of shaft torque is not cut for (1/(N·m)).
pub const TC_SLIP_RATE_FLOOR: f64 = 1e-12;

/// Drive cycle: the smallest divisor of the torque demand, a gearing ratio
/// (−) or a torque capacity (N·m).
pub const DEMAND_DIVISOR_FLOOR: f64 = 1e-6;

/// The Newton iteration of a wheel-spin update has converged when no wheel's
/// end-of-step slip moved by more than this in its last iteration (−).
pub const NEWTON_TOLERANCE: f64 = 1e-6;

/// Stage 6j: torque-sensing and ramp capacities depend on the differentials' input
/// torques, which the solve itself decides: fixed-point passes with the
/// inputs of the current solution until they agree (to 1e-7 relative, at most
/// `TORQUE_PASSES`) keep the bias law exact within the step.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn torque_passes<T: Num>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &State<T>,
    o: &StepOut<T>,
    w: &WheelKinematics<T>,
    tires: &Tires<T>,
    brakes: &Brakes<T>,
    spins: &mut SpinSolve<T>,
) {
    let dt = m.dt;
    if let (true, Some(p)) = (m.driveline.torque_dependent, &spins.prep) {
        let mut inputs = spins.predicted;
        // Lanes whose passes have ended (converged, or nothing left to re-solve).
        let mut done = Flag::<T>::splat(false);
        for _ in 0..TORQUE_PASSES {
            let next = diff_inputs(
                m,
                &spins.sol.dw,
                &spins.last_eval_dw,
                &o.tire,
                &tires.damping,
                &w.radius,
                &brakes.tau,
                &brakes.k,
                dt,
            );
            let active = !done & !inputs_agree(&next, &inputs);
            done = !active;
            if !active.any() {
                break;
            }
            inputs = each(|k| T::select(active, next[k], inputs[k]));
            let next_bounds = coupling_bounds(dl, &s.omega, &inputs, &s.clutch_cap);
            let needed = resolve_needed(m, &spins.sol, &next_bounds);
            spins.bounds = spins.bounds.or_where(active, &next_bounds);
            let resolve = active & needed;
            done = done | !needed;
            if !resolve.any() {
                break;
            }
            let sol = finish_driveline(dl, dt, &s.omega, p, &spins.bounds, &spins.sol.stick);
            spins.sol = spins.sol.or_where(resolve, &sol);
        }
    }
}

/// Whether the differentials' input torques `next` agree with `inputs` (N·m)
/// to [`TORQUE_PASS_TOLERANCE`] relative to the largest (at least 1 N·m).
#[inline(always)]
fn inputs_agree<T: Num>(next: &[T; 3], inputs: &[T; 3]) -> Flag<T> {
    let mut change = T::zero();
    let mut size = T::one();
    for k in 0..3 {
        change = change.max((next[k] - inputs[k]).abs());
        size = size.max(next[k].abs());
    }
    change.le(T::from_f64(TORQUE_PASS_TOLERANCE) * size)
}

/// Only a torque-dependent element at a bound, or one the new bounds no longer
/// contain, changes the solution `sol` (per lane).
#[inline(always)]
fn resolve_needed<T: Num>(m: &Model<T>, sol: &DriveSolve<T>, next: &CouplingBounds<T>) -> Flag<T> {
    let mut needed = Flag::<T>::splat(false);
    for k in 0..3 {
        let t = sol.torque[k];
        let outside = !sol.stick[k] | t.gt(next.hi[k]) | t.lt(next.lo[k]);
        needed = needed | (m.driveline.coupling[k].torque_dependent() & outside);
    }
    needed
}

/// Input torques of the three differentials (front, center, rear) implied by a
/// wheel update: each wheel's delivered torque J_w Δω/dt + r F_x(end of step).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn diff_inputs<T: Num>(
    m: &Model<T>,
    dw: &[T; 4],
    eval_dw: &[T; 4],
    tire: &[TireOut<T>; 4],
    damping: &[T; 4],
    radius: &[T; 4],
    tau_b: &[T; 4],
    k_b: &[T; 4],
    dt: T,
) -> [T; 3] {
    let mut td = [T::zero(); 4];
    for i in 0..4 {
        let fx = tire[i].fx + damping[i] * (dw[i] - eval_dw[i]) / radius[i];
        let brake = tau_b[i] - k_b[i] * (dw[i] - eval_dw[i]);
        td[i] = m.jw * dw[i] / dt + radius[i] * fx - brake;
    }
    let front = td[0] + td[1];
    let rear = td[2] + td[3];
    [
        front,
        front / m.driveline.final_front + rear / m.driveline.final_rear,
        rear,
    ]
}
