//! The model as one time step: `step(&model, &mut state, &mut out)` is the list
//! of its stages in order, each a function below with the structs it hands on
//! declared next to it. shaders/step.wgsl has the same stages under the same
//! names, with the same structs, so the two files read side by side
//! (docs/model.md §"Step order"):
//!
//! 1. `driver_inputs`: steer δ, command and drive-cycle demand at time t;
//! 2. `steer_angles`: Ackermann angles of the front wheels (UAB (1)–(2));
//! 3. `normal_loads`: static split, longitudinal and lateral transfer from the
//!    previous step's accelerations, quarter-car dynamic part (UAB (3)–(11));
//! 4. `slips`: rolling radii (UAB (13)), wheel-centre velocities (UAB
//!    (22)–(23)), slips κ and α;
//! 5. `tires`: friction under each wheel (road), tire forces (magic formula or
//!    exponential law, friction ellipse) and their slip stiffness;
//! 6. `driveline_solve`: prime-mover torque, brakes, traction control and the
//!    implicit wheel-spin update (sub-stages `combustion_clutch`,
//!    `drive_cycle_demand`, `prime_mover_torque`, `friction_brakes`,
//!    `traction_limit`, `active_clutches`, `first_solve`, `traction_control`,
//!    `newton_iterations`, `torque_passes`);
//! 7. `wheel_update`: the new wheel spins, the forces they pass to the body and
//!    the wheels' energy flows;
//! 8. `powertrain_energy`: the prime mover's outputs and the powertrain's
//!    energy states (battery, genset, fuel, gear), explicitly;
//! 9. `body` (UAB (17)–(19), (40)–(42)), `kinematic_path` (UAB (37)–(39)),
//!    `quarter_cars` (UAB (9)–(10));
//! 10. accumulate: `Accumulator::update` in `sim::run`, after the divergence
//!     check (`metrics_update` in the shader's entry point).

use crate::config::Powertrain;
use crate::driveline::{
    coupling_bounds, finish_driveline, motor_envelope, open_sensitivity, prepare_driveline,
    shaft_sensitivity, shift_shaft, solve_open, CouplingBounds, DrivePrep, DriveSolve,
    DrivelineModel, CENTER, COUPLING_ACTIVE, FRONT, REAR,
};
use crate::driver::{driver, DriverOut};
use crate::powertrain::{
    battery_step, engine_max_torque, engine_torque, fuel_rate, gear_ratio, genset_step,
    limit_by_battery, motor_electric_power, shift, PowertrainOut,
};
use crate::real::Real;
use crate::sim::{Model, State, StepOut};
use crate::tire::{combine, long_force, tire_forces, TireIn, TireOut};
use crate::G_MPS2;

/// Advance one step of `m.dt`: the stages in order.
#[inline(always)]
pub fn step<T: Real>(m: &Model<T>, s: &mut State<T>, o: &mut StepOut<T>) {
    let t = T::from_f64(s.k as f64) * m.dt;
    o.t = t;
    let d = driver_inputs(m, s, o, t);
    let steer = steer_angles(m, d.steer);
    let loads = normal_loads(m, s, o);
    let wheels = slips(m, s, o, &steer);
    let mut tires = tires(m, o, &loads, &wheels);
    let solved = driveline_solve(m, s, o, &d, &wheels, &mut tires);
    let forces = wheel_update(m, s, o, &steer, &wheels, &tires, &solved);
    powertrain_energy(m, s, o, &loads, &solved, &forces);
    body(m, s, o, &loads, &forces);
    kinematic_path(m, s, &steer);
    quarter_cars(m, s, &loads);
    s.k += 1;
}

/// 1. The driver (driver.rs): steer δ and command at time t; on a drive cycle
/// the force demand and the schedule's speed.
#[inline(always)]
fn driver_inputs<T: Real>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    t: T,
) -> DriverOut<T> {
    let d = driver(&m.driver, &mut s.drv, t, s.vx, s.yaw_rate, m.dt);
    o.steer = d.steer;
    o.v_ref = d.v_ref;
    d
}

/// The steer angle of each wheel (the rear ones do not steer).
#[derive(Clone, Copy, Debug)]
struct SteerAngles<T> {
    /// tan δ of the bicycle steer angle (for the kinematic path).
    tan_d: T,
    sin_d: [T; 4],
    cos_d: [T; 4],
}

/// 2. Ackermann steer angles of the front wheels (UAB (1)–(2)): cot δ_l = cot δ − B/2L.
/// Only tan δ_ij is needed: cos δ = 1/√(1 + tan²δ), sin δ = tan δ · cos δ.
#[inline(always)]
fn steer_angles<T: Real>(m: &Model<T>, steer: T) -> SteerAngles<T> {
    let zero = T::zero();
    let one = T::one();
    let tan_d = steer.tan();
    let bf = m.half_track[0];
    let tan_l = m.wheelbase * tan_d / (m.wheelbase - bf * tan_d);
    let tan_r = m.wheelbase * tan_d / (m.wheelbase + bf * tan_d);
    let cos_l = one / (one + tan_l * tan_l).sqrt();
    let cos_r = one / (one + tan_r * tan_r).sqrt();
    SteerAngles {
        tan_d,
        sin_d: [tan_l * cos_l, tan_r * cos_r, zero, zero],
        cos_d: [cos_l, cos_r, one, one],
    }
}

/// What the normal-load stage hands on besides `o.fz`: weight and drag (N),
/// each wheel centre's global position (m) and the road under it (height m,
/// its rate m/s) for the quarter cars.
#[derive(Clone, Copy, Debug)]
struct NormalLoads<T> {
    mg: T,
    drag: T,
    gx: [T; 4],
    gy: [T; 4],
    q: [T; 4],
    qdot: [T; 4],
}

/// 3. Normal loads (UAB (3)–(8), (11)): `o.fz`, `o.lifted`.
#[inline(always)]
fn normal_loads<T: Real>(m: &Model<T>, s: &State<T>, o: &mut StepOut<T>) -> NormalLoads<T> {
    let zero = T::zero();
    let half = T::from_f64(0.5);
    let g = T::from_f64(G_MPS2);
    let mg = m.mass * g;
    let drag = m.drag_k * s.vx * s.vx.abs();
    let moment = (mg * m.sin_grade + m.mass * s.ax) * m.cg_height + drag * m.drag_height;
    let fz_front = mg * m.cos_grade * m.b / m.wheelbase - moment / m.wheelbase;
    let fz_rear = mg * m.cos_grade * m.a / m.wheelbase + moment / m.wheelbase;
    let py_front = m.mass * m.b / m.wheelbase * s.ay;
    let py_rear = m.mass * m.a / m.wheelbase * s.ay;
    let dz_front = py_front * m.cg_height / (m.half_track[0] + m.half_track[0]);
    let dz_rear = py_rear * m.cg_height / (m.half_track[1] + m.half_track[1]);
    let fz_qs = [
        half * fz_front - dz_front,
        half * fz_front + dz_front,
        half * fz_rear - dz_rear,
        half * fz_rear + dz_rear,
    ];
    let (sin_h, cos_h) = (s.sin_heading, s.cos_heading);
    let mut lifted = false;
    let mut l = NormalLoads {
        mg,
        drag,
        gx: [zero; 4],
        gy: [zero; 4],
        q: [zero; 4],
        qdot: [zero; 4],
    };
    for i in 0..4 {
        l.gx[i] = s.x + m.wx[i] * cos_h - m.wy[i] * sin_h;
        l.gy[i] = s.y + m.wx[i] * sin_h + m.wy[i] * cos_h;
        let mut fz = fz_qs[i];
        if m.quarter_car {
            let (qi, dq) = m.road.height_at(l.gx[i]);
            // Global X velocity of the wheel centre.
            let vwx = (s.vx - s.yaw_rate * m.wy[i]) * cos_h - (s.vy + s.yaw_rate * m.wx[i]) * sin_h;
            l.q[i] = qi;
            l.qdot[i] = dq * vwx;
            fz += m.k_t * (qi - s.zu[i]) + m.c_t * (l.qdot[i] - s.vzu[i]);
        }
        lifted = lifted || fz <= zero;
        o.fz[i] = fz.max(zero);
    }
    o.lifted = lifted;
    l
}

/// Each wheel's rolling radius (m), wheel-plane speed predicted at the end of
/// the step and lateral speed (m/s), and the slip denominator (m/s).
#[derive(Clone, Copy, Debug)]
struct WheelKinematics<T> {
    radius: [T; 4],
    v_long: [T; 4],
    v_lat: [T; 4],
    den: [T; 4],
}

impl<T: Real> WheelKinematics<T> {
    /// Slip of wheel i at the end of the step for a wheel speed ω_i + Δω_i.
    #[inline(always)]
    fn end_slip(&self, i: usize, w: T) -> T {
        (w * self.radius[i] - self.v_long[i]) / self.den[i]
    }
}

/// 4. Rolling radii (UAB (13)), wheel-centre velocities (UAB (22)–(23)) and
/// slips: `o.kappa`, `o.alpha`.
#[inline(always)]
fn slips<T: Real>(
    m: &Model<T>,
    s: &State<T>,
    o: &mut StepOut<T>,
    steer: &SteerAngles<T>,
) -> WheelKinematics<T> {
    let zero = T::zero();
    let half = T::from_f64(0.5);
    let dt = m.dt;
    let mut w = WheelKinematics {
        radius: [zero; 4],
        v_long: [zero; 4],
        v_lat: [zero; 4],
        den: [zero; 4],
    };
    for i in 0..4 {
        let fz = o.fz[i];
        let r = (m.r0 - fz / m.c_z).max(half * m.r0);
        let vxw = s.vx - s.yaw_rate * m.wy[i];
        let vyw = s.vy + s.yaw_rate * m.wx[i];
        let (sd, cd) = (steer.sin_d[i], steer.cos_d[i]);
        // Wheel-plane speed predicted at the end of the step (the body is
        // integrated after the wheels): the slip is that of the end state,
        // which removes a splitting error of order a·dt/v that is large at launch.
        let dvxw = s.dvx - s.dyaw * m.wy[i];
        let dvyw = s.dvy + s.dyaw * m.wx[i];
        let vl = vxw * cd + vyw * sd + (dvxw * cd + dvyw * sd) * dt;
        let v_lat = -vxw * sd + vyw * cd;
        let dn = vl.abs().max(m.v_floor);
        let kappa = (s.omega[i] * r - vl) / dn;
        let alpha = -(v_lat / dn).atan();
        w.radius[i] = r;
        w.v_long[i] = vl;
        w.v_lat[i] = v_lat;
        w.den[i] = dn;
        o.kappa[i] = kappa;
        o.alpha[i] = alpha;
    }
    w
}

/// The tires as the wheel-spin update sees them: their inputs, the torque each
/// puts on its wheel (N·m) and its stabilising part −∂τ/∂ω (N·m·s/rad), both
/// updated by the Newton iterations; rolling resistance (N); whether any
/// wheel's spin–slip coupling is stiff enough to need Newton iterations.
#[derive(Clone, Copy, Debug)]
struct Tires<T> {
    tins: [TireIn<T>; 4],
    tau: [T; 4],
    damping: [T; 4],
    rolling: [T; 4],
    stiff: bool,
}

/// 5. Friction under each wheel (road), tire forces and rolling resistance:
/// `o.tire`, `o.mu`.
#[inline(always)]
fn tires<T: Real>(
    m: &Model<T>,
    o: &mut StepOut<T>,
    loads: &NormalLoads<T>,
    w: &WheelKinematics<T>,
) -> Tires<T> {
    let zero = T::zero();
    let dt = m.dt;
    let mut tr = Tires {
        tins: [TireIn::<T>::default(); 4],
        tau: [zero; 4],
        damping: [zero; 4],
        rolling: [zero; 4],
        stiff: false,
    };
    for i in 0..4 {
        let (fz, r, vl, dn) = (o.fz[i], w.radius[i], w.v_long[i], w.den[i]);
        let (sc, scale) = m.road.surface_at(loads.gx[i], loads.gy[i], i % 2 == 0);
        let mu = sc.d * scale;
        let tin = TireIn {
            kappa: o.kappa[i],
            alpha: o.alpha[i],
            fz,
            mu,
            b: sc.b,
            c: sc.c,
            e: sc.e,
            c_alpha: m.c_alpha,
            exp_shape: m.exp_shape,
        };
        let tf = tire_forces(&tin, m.tire_exponential);
        // Rolling resistance R_f = f R_z (UAB (12)) opposing the wheel's travel.
        tr.rolling[i] = m.f_roll * fz * (vl / vl.abs().max(m.v_roll_floor));
        tr.tins[i] = tin;
        // Largest slip stiffness the wheel can meet (at zero slip): decides
        // whether the spin update is stiff enough to need Newton iterations.
        let k0 = if m.tire_exponential {
            m.exp_shape
        } else {
            sc.b * sc.c
        } * mu
            * fz;
        tr.stiff = tr.stiff || dt * r * r * k0 / dn > m.jw;
        tr.tau[i] = -r * tf.fx;
        // −∂τ/∂ω = r (∂F_x/∂κ)(r/den); only the stabilising part is implicit.
        tr.damping[i] = (r * r * tf.dfx_dkappa / dn).max(zero);
        o.tire[i] = tf;
        o.mu[i] = mu;
    }
    tr
}

/// The combustion path: engine → launch clutch → gear i_g → the driveline's
/// input shaft (ω_m). i_g (1 on the other paths), the kinematic engine speed
/// i_g ω_m and the engine's (rad/s), and whether the clutch is locked.
#[derive(Clone, Copy, Debug)]
struct Clutch<T> {
    ig: T,
    w_kin: T,
    locked: bool,
    w_engine: T,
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
struct Torques<T> {
    tm: T,
    shaft: T,
}

/// The friction brakes: the torque they take over from regeneration (N·m),
/// each wheel's brake torque (N·m) and regularisation stiffness −∂τ_b/∂ω
/// (N·m·s/rad) at the current evaluation point.
#[derive(Clone, Copy, Debug)]
struct Brakes<T> {
    fric: T,
    tau: [T; 4],
    k: [T; 4],
}

/// The implicit wheel-spin update as the driveline solve refines it: tire plus
/// brake torques and stiffnesses at the evaluation point, the input torques
/// predicted for the capacities, the coupling bounds, the prepared system
/// (coupled layouts), the solution and the point it was linearised about.
#[derive(Clone, Copy, Debug)]
struct SpinSolve<T> {
    tau_s: [T; 4],
    damp_s: [T; 4],
    predicted: [T; 3],
    bounds: CouplingBounds<T>,
    prep: Option<DrivePrep<T>>,
    sol: DriveSolve<T>,
    last_eval_dw: [T; 4],
}

/// What the driveline solve hands on: motor speed (rad/s), the clutch, the
/// command, the torques, the brakes and the wheel-spin update Δω with the
/// point the tires were last evaluated at (rad/s).
#[derive(Clone, Copy, Debug)]
struct Solved<T> {
    omega_m: T,
    clutch: Clutch<T>,
    command: T,
    torque: Torques<T>,
    brakes: Brakes<T>,
    dw: [T; 4],
    last_eval_dw: [T; 4],
}

/// 6. The driveline: prime-mover torque at the current motor speed, brakes,
/// traction control and the implicit wheel-spin update (driveline.rs).
#[inline(always)]
fn driveline_solve<T: Real>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    d: &DriverOut<T>,
    w: &WheelKinematics<T>,
    tires: &mut Tires<T>,
) -> Solved<T> {
    let zero = T::zero();
    let omega_m = m.driveline.motor_speed(&s.omega);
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
    let mut spins = first_solve(m, dl, s, tires, &brakes, torque.shaft);
    traction_control(m, dl, s, w, tc_active, &mut torque, &mut spins);
    newton_iterations(m, dl, s, o, w, tires, &mut brakes, torque.shaft, &mut spins);
    torque_passes(m, dl, s, o, w, tires, &brakes, &mut spins);
    s.stick = spins.sol.stick;
    o.coupling_torque = spins.sol.torque;
    o.coupling_slip = spins.sol.slip_end;
    o.coupling_lo = spins.bounds.lo;
    o.coupling_hi = spins.bounds.hi;
    Solved {
        omega_m,
        clutch,
        command: demand.command,
        torque,
        brakes,
        dw: spins.sol.dw,
        last_eval_dw: spins.last_eval_dw,
    }
}

/// 6a. The launch clutch slips while i_g ω_m is below idle; the engine's
/// inertia joins the driveline (J_e i_g²) once it is locked.
#[inline(always)]
fn combustion_clutch<T: Real>(m: &Model<T>, s: &State<T>, omega_m: T) -> Clutch<T> {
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
        locked: w_kin >= pt.e_idle,
        w_engine: w_kin.max(pt.e_idle),
    }
}

/// 6b. Drive cycle: the driver's force demand becomes an accelerator command
/// (fraction of what the prime mover can give now) or a brake demand; the
/// other maneuvers keep the driver's command.
#[inline(always)]
fn drive_cycle_demand<T: Real>(
    m: &Model<T>,
    s: &mut State<T>,
    d: &DriverOut<T>,
    clutch: &Clutch<T>,
    envelope: T,
) -> Demand<T> {
    let zero = T::zero();
    let one = T::one();
    let pt = &m.pt;
    let combustion = pt.kind == Powertrain::Combustion;
    let ig = clutch.ig;
    let mut command = d.command;
    let mut brake_demand = zero;
    if m.drive_cycle && combustion {
        // Engine braking first: the throttle that gives the wanted wheel torque
        // (T_e = θ (T_max + T_fric) − T_fric through a locked clutch), the
        // friction brakes only for what closed-throttle engine braking lacks.
        let wheel_torque = d.force_demand * m.r0;
        let eff = pt.gb_eff * m.driveline.eta;
        let per_te = ig * m.sum_c;
        let te_req = T::select(
            wheel_torque >= zero,
            wheel_torque / (per_te * eff).max(T::from_f64(1e-6)),
            wheel_torque * eff / per_te.max(T::from_f64(1e-6)),
        );
        let fric = T::select(clutch.locked, pt.e_friction, zero);
        if te_req >= -fric {
            let raw = (te_req + fric)
                / (engine_max_torque(pt, clutch.w_engine) + fric).max(T::from_f64(1e-6));
            command = raw.min(one);
            s.drv.saturated = raw > one && d.force_demand > zero;
        } else {
            let rest = -wheel_torque - fric * per_te / eff;
            command = zero;
            brake_demand = rest.min(pt.brake_max);
            s.drv.saturated = rest > pt.brake_max;
        }
    } else if m.drive_cycle {
        let wheel_torque = d.force_demand * m.r0;
        let capacity = envelope * m.driveline.eta * m.sum_c;
        if wheel_torque >= zero {
            let raw = wheel_torque / capacity.max(T::from_f64(1e-6));
            command = raw.min(one);
            s.drv.saturated = raw > one && d.force_demand > zero;
        } else {
            brake_demand = (-wheel_torque).min(pt.brake_max);
            s.drv.saturated = -wheel_torque > pt.brake_max;
        }
    }
    Demand {
        command,
        brake_demand,
    }
}

/// 6c. The prime mover's torque and the shaft torque it gives through the
/// gearing: the engine through clutch and gear, or the motor within its
/// envelope and the battery's limits, regenerating first when braking.
#[inline(always)]
fn prime_mover_torque<T: Real>(
    m: &Model<T>,
    s: &State<T>,
    clutch: &Clutch<T>,
    demand: &Demand<T>,
    envelope: T,
    omega_m: T,
) -> Torques<T> {
    let zero = T::zero();
    let one = T::one();
    let pt = &m.pt;
    let (command, brake_demand) = (demand.command, demand.brake_demand);
    let (tm, shaft) = if pt.kind == Powertrain::Combustion {
        let throttle = command.clamp(zero, one);
        // Full load to engine braking, continuously, through a locked clutch;
        // nothing is dragged through a slipping one.
        let te = engine_torque(pt, throttle, clutch.w_engine, clutch.locked);
        let eff = pt.gb_eff * m.driveline.eta;
        let ig = clutch.ig;
        (te, T::select(te >= zero, te * ig * eff, te * ig / eff))
    } else {
        let mut tm = command * envelope;
        // Regeneration first, up to the motor envelope and what the battery
        // accepts, its share fading out linearly below the fade speed; the
        // friction brakes take the rest.
        if brake_demand > zero {
            let fade = T::select(
                pt.regen_fade > zero,
                (s.vx.abs() / pt.regen_fade).min(one),
                one,
            );
            let want = brake_demand * m.driveline.eta / m.sum_c;
            tm = -(want * fade).min(envelope) * omega_m.sign();
        }
        if pt.has_battery {
            tm = limit_by_battery(pt, &s.pt, tm, omega_m);
        }
        // Gearing efficiency: η in traction, 1/η in regeneration (UAB (44)).
        let motoring = tm * omega_m >= zero;
        (
            tm,
            T::select(motoring, tm * m.driveline.eta, tm / m.driveline.eta),
        )
    };
    Torques { tm, shaft }
}

/// 6d. Friction brakes: what regeneration did not cover, shared by the wheels,
/// with a regularised sign of the wheel speed (implicit below the floor).
#[inline(always)]
fn friction_brakes<T: Real>(m: &Model<T>, s: &State<T>, shaft: T, brake_demand: T) -> Brakes<T> {
    let zero = T::zero();
    let regen_wheel = T::select(shaft < zero, -shaft * m.sum_c, zero);
    let brake_fric = (brake_demand - regen_wheel).max(zero);
    let mut b = Brakes {
        fric: brake_fric,
        tau: [zero; 4],
        k: [zero; 4],
    };
    if brake_fric > zero {
        for i in 0..4 {
            (b.tau[i], b.k[i]) = brake_at(m, brake_fric, i, s.omega[i]);
        }
    }
    b
}

/// Friction-brake torque of wheel i and its regularisation stiffness
/// −∂τ_b/∂ω at wheel speed w.
#[inline(always)]
fn brake_at<T: Real>(m: &Model<T>, brake_fric: T, i: usize, w: T) -> (T, T) {
    let one = T::one();
    let b = brake_fric * m.pt.brake_share[i];
    let x = w / m.brake_floor;
    let k = T::select(x.abs() < one, b / m.brake_floor, T::zero());
    (-b * x.clamp(-one, one), k)
}

/// 6e. The traction control starts from the torque it allowed last step, raised
/// at most at its recovery rate, so that each step's cut is a small correction.
/// Whether it is active this step.
#[inline(always)]
fn traction_limit<T: Real>(m: &Model<T>, s: &State<T>, torque: &mut Torques<T>) -> bool {
    let zero = T::zero();
    let tc_active = m.slip_limit > zero && torque.shaft > zero;
    if tc_active {
        let allowed = s.tc_torque.max(zero) + m.tc_rate * m.dt;
        if torque.shaft > allowed {
            torque.tm = torque.tm * allowed / torque.shaft;
            torque.shaft = allowed;
        }
    }
    tc_active
}

/// 6f. Active clutches: capacity follows K·|Δω| through the hydraulic lag.
#[inline(always)]
fn active_clutches<T: Real>(dl: &DrivelineModel<T>, s: &mut State<T>, dt: T) {
    for k in 0..3 {
        let c = &dl.coupling[k];
        if c.kind == COUPLING_ACTIVE {
            let cmd = (c.active_gain * c.slip_speed(&s.omega).abs()).min(c.active_max);
            s.clutch_cap[k] += dt / (c.active_lag + dt) * (cmd - s.clutch_cap[k]);
        }
    }
}

/// Tire plus brake torques and stiffnesses of the four wheels.
#[inline(always)]
fn with_brakes<T: Real>(tires: &Tires<T>, brakes: &Brakes<T>) -> ([T; 4], [T; 4]) {
    (
        core::array::from_fn(|i| tires.tau[i] + brakes.tau[i]),
        core::array::from_fn(|i| tires.damping[i] + brakes.k[i]),
    )
}

/// 6g. The first implicit wheel-spin update, linearised about the start of the
/// step, with the capacities of the input torques predicted by linear
/// extrapolation of the last two steps (the torque-dependent capacities then
/// usually start converged). Layouts with coupling elements keep the prepared
/// (factorised) system, so the traction control and the torque passes only
/// redo the cheap part.
#[inline(always)]
fn first_solve<T: Real>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &State<T>,
    tires: &Tires<T>,
    brakes: &Brakes<T>,
    shaft: T,
) -> SpinSolve<T> {
    let zero = T::zero();
    let dt = m.dt;
    let (tau_s, damp_s) = with_brakes(tires, brakes);
    let mut predicted = s.diff_input;
    for k in 0..3 {
        predicted[k] += s.diff_input[k] - s.diff_input_prev[k];
    }
    let bounds = coupling_bounds(dl, &s.omega, &predicted, &s.clutch_cap);
    let zero4 = [zero; 4];
    let prep = if m.driveline.has_couplings {
        Some(prepare_driveline(
            dl, m.jw, dt, shaft, &s.omega, &tau_s, &damp_s, &zero4, &bounds,
        ))
    } else {
        None
    };
    let sol = match &prep {
        Some(p) => finish_driveline(dl, dt, &s.omega, p, &bounds, &s.stick),
        None => solve_open(dl, m.jw, dt, shaft, &s.omega, &tau_s, &damp_s, &zero4),
    };
    SpinSolve {
        tau_s,
        damp_s,
        predicted,
        bounds,
        prep,
        sol,
        last_eval_dw: zero4,
    }
}

/// 6h. Traction control (ideal slip limiter): cut a positive shaft torque to
/// what keeps every wheel's end-of-step slip at or below the limit, using the
/// sensitivity ∂Δω/∂T_shaft of the same solve; then solve again.
#[inline(always)]
fn traction_control<T: Real>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &mut State<T>,
    w: &WheelKinematics<T>,
    tc_active: bool,
    torque: &mut Torques<T>,
    spins: &mut SpinSolve<T>,
) {
    let zero = T::zero();
    let dt = m.dt;
    let over = (0..4).any(|i| w.end_slip(i, s.omega[i] + spins.sol.dw[i]) > m.slip_limit);
    if tc_active && over {
        let sens = match &spins.prep {
            Some(p) => shaft_sensitivity(dl, dt, p, &spins.sol.stick),
            None => open_sensitivity(dl, m.jw, dt, &spins.damp_s),
        };
        let mut cut = zero;
        for i in 0..4 {
            let k_end = w.end_slip(i, s.omega[i] + spins.sol.dw[i]);
            let dk_dt = w.radius[i] / w.den[i] * sens[i];
            if dk_dt > T::from_f64(1e-12) && k_end > m.slip_limit {
                cut = cut.max((k_end - m.slip_limit) / dk_dt);
            }
        }
        let cut = cut.min(torque.shaft);
        if cut > zero {
            let ratio = (torque.shaft - cut) / torque.shaft;
            torque.shaft -= cut;
            torque.tm *= ratio;
            spins.sol = match &mut spins.prep {
                Some(p) => {
                    shift_shaft(dl, p, -cut);
                    finish_driveline(dl, dt, &s.omega, p, &spins.bounds, &s.stick)
                }
                None => solve_open(
                    dl,
                    m.jw,
                    dt,
                    torque.shaft,
                    &s.omega,
                    &spins.tau_s,
                    &spins.damp_s,
                    &[zero; 4],
                ),
            };
        }
    }
    if tc_active {
        s.tc_torque = torque.shaft;
    }
}

/// 6i. Newton iterations: re-evaluate the longitudinal tire force at the new
/// wheel speeds and solve again, so the stiff, concave slip law is solved, not
/// just linearised. They matter where the spin–slip coupling can be stiff
/// (dt·r²·∂F/∂κ|₀/v > J_w: low speed, launch); elsewhere the linearised update
/// suffices. `newton_iterations` is a cap: the iteration stops once no
/// wheel's end-of-step slip moved by more than NEWTON_TOLERANCE, so a step
/// that converges does not depend on the cap.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn newton_iterations<T: Real>(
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
    let zero = T::zero();
    let dt = m.dt;
    let iterations = if tires.stiff { m.newton_iterations } else { 0 };
    // Slip of each wheel at its last evaluation (the start of the step first).
    let mut eval_slip = o.kappa;
    for _ in 0..iterations {
        reevaluate_tires(m, s, o, w, tires, brakes, spins, &mut eval_slip);
        (spins.tau_s, spins.damp_s) = with_brakes(tires, brakes);
        if m.driveline.has_couplings {
            let p = prepare_driveline(
                dl,
                m.jw,
                dt,
                shaft,
                &s.omega,
                &spins.tau_s,
                &spins.damp_s,
                &spins.last_eval_dw,
                &spins.bounds,
            );
            spins.sol = finish_driveline(dl, dt, &s.omega, &p, &spins.bounds, &spins.sol.stick);
            spins.prep = Some(p);
        } else {
            spins.sol = solve_open(
                dl,
                m.jw,
                dt,
                shaft,
                &s.omega,
                &spins.tau_s,
                &spins.damp_s,
                &spins.last_eval_dw,
            );
        }
        let mut change = zero;
        for i in 0..4 {
            change = change
                .max(w.radius[i] * (spins.sol.dw[i] - spins.last_eval_dw[i]).abs() / w.den[i]);
        }
        if change <= T::from_f64(NEWTON_TOLERANCE) {
            break;
        }
    }
}

/// One Newton iteration's evaluation of the tires (and brakes) at the wheel
/// speeds of the last solve: `o.tire`, the tires' torques and stiffnesses.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn reevaluate_tires<T: Real>(
    m: &Model<T>,
    s: &State<T>,
    o: &mut StepOut<T>,
    w: &WheelKinematics<T>,
    tires: &mut Tires<T>,
    brakes: &mut Brakes<T>,
    spins: &mut SpinSolve<T>,
    eval_slip: &mut [T; 4],
) {
    let zero = T::zero();
    for i in 0..4 {
        let mut tin = tires.tins[i];
        let k = w.end_slip(i, s.omega[i] + spins.sol.dw[i]);
        // A slip that changed sign since the last evaluation is evaluated
        // at zero slip instead, the inflection point of both slip laws:
        // tangents taken on the flat parts on either side can send the
        // iteration back and forth across it without converging; from the
        // steepest point it lands short of the root and then converges.
        if k * eval_slip[i] < zero {
            spins.last_eval_dw[i] = w.v_long[i] / w.radius[i] - s.omega[i];
            tin.kappa = zero;
        } else {
            spins.last_eval_dw[i] = spins.sol.dw[i];
            tin.kappa = k;
        }
        eval_slip[i] = tin.kappa;
        let (fx0, dfx0) = long_force(&tin, m.tire_exponential);
        let tf = combine(
            fx0,
            o.tire[i].fy0,
            dfx0,
            tin.mu * tin.fz,
            tin.kappa,
            tin.alpha,
        );
        tires.tau[i] = -w.radius[i] * tf.fx;
        tires.damping[i] = (w.radius[i] * w.radius[i] * tf.dfx_dkappa / w.den[i]).max(zero);
        o.tire[i] = tf;
        if brakes.fric > zero {
            // At the same evaluation point as the tire.
            (brakes.tau[i], brakes.k[i]) =
                brake_at(m, brakes.fric, i, s.omega[i] + spins.last_eval_dw[i]);
        }
    }
}

/// Fixed-point passes of the torque-dependent coupling capacities per step.
pub const TORQUE_PASSES: usize = 6;

/// The Newton iteration of a wheel-spin update has converged when no wheel's
/// end-of-step slip moved by more than this in its last iteration (−).
pub const NEWTON_TOLERANCE: f64 = 1e-6;

/// 6j. Torque-sensing and ramp capacities depend on the differentials' input
/// torques, which the solve itself decides: fixed-point passes with the
/// inputs of the current solution until they agree (to 1e-7 relative, at most
/// `TORQUE_PASSES`) keep the bias law exact within the step.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn torque_passes<T: Real>(
    m: &Model<T>,
    dl: &DrivelineModel<T>,
    s: &State<T>,
    o: &StepOut<T>,
    w: &WheelKinematics<T>,
    tires: &Tires<T>,
    brakes: &Brakes<T>,
    spins: &mut SpinSolve<T>,
) {
    let zero = T::zero();
    let one = T::one();
    let dt = m.dt;
    if let (true, Some(p)) = (m.driveline.torque_dependent, &spins.prep) {
        let mut inputs = spins.predicted;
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
            let mut change = zero;
            let mut size = one;
            for k in 0..3 {
                change = change.max((next[k] - inputs[k]).abs());
                size = size.max(next[k].abs());
            }
            if change <= T::from_f64(1e-7) * size {
                break;
            }
            inputs = next;
            let next_bounds = coupling_bounds(dl, &s.omega, &inputs, &s.clutch_cap);
            // Only a torque-dependent element at a bound, or one the new bounds
            // no longer contain, changes the solution.
            let mut needed = false;
            for k in 0..3 {
                if m.driveline.coupling[k].torque_dependent() {
                    let t = spins.sol.torque[k];
                    needed = needed
                        || !spins.sol.stick[k]
                        || t > next_bounds.hi[k]
                        || t < next_bounds.lo[k];
                }
            }
            spins.bounds = next_bounds;
            if !needed {
                break;
            }
            spins.sol = finish_driveline(dl, dt, &s.omega, p, &spins.bounds, &spins.sol.stick);
        }
    }
}

/// Input torques of the three differentials (front, center, rear) implied by a
/// wheel update: each wheel's delivered torque J_w Δω/dt + r F_x(end of step).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn diff_inputs<T: Real>(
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

/// The force and yaw moment the tires put on the body (body axes, N and N·m)
/// and the friction brakes' dissipation (W).
#[derive(Clone, Copy, Debug)]
struct BodyForces<T> {
    fx: T,
    fy: T,
    mz: T,
    p_brake: T,
}

/// 7. The wheels take their new spins: `o.fx`, `o.drive_torque`, `o.kappa`
/// and the tires' energy flows at the end of the step; the differentials'
/// input torques for next step's capacities.
#[inline(always)]
fn wheel_update<T: Real>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    steer: &SteerAngles<T>,
    w: &WheelKinematics<T>,
    tires: &Tires<T>,
    solved: &Solved<T>,
) -> BodyForces<T> {
    let zero = T::zero();
    let dt = m.dt;
    let (dw, last_eval_dw) = (&solved.dw, &solved.last_eval_dw);
    let (tau_b, k_b) = (&solved.brakes.tau, &solved.brakes.k);
    let mut fx_body = zero;
    let mut fy_body = zero;
    let mut mz = zero;
    let mut p_slip = zero;
    let mut p_roll = zero;
    let mut p_brake = zero;
    for i in 0..4 {
        // Tire force at the end of the step, linearised about the last
        // evaluation (at ω + Δω_prev): the wheel and the body feel the same
        // force, so momentum passes between them without loss.
        let step_from_eval = dw[i] - last_eval_dw[i];
        let fx = o.tire[i].fx + tires.damping[i] * step_from_eval / w.radius[i];
        let brake_end = tau_b[i] - k_b[i] * step_from_eval;
        // Delivered driveline torque recovered from the wheel's own equation:
        // J_w Δω/dt = T_drive − r F_x(end of step) + T_brake.
        o.drive_torque[i] = m.jw * dw[i] / dt + w.radius[i] * fx - brake_end;
        o.kappa[i] = w.end_slip(i, s.omega[i] + dw[i]);
        s.omega[i] += dw[i];
        o.fx[i] = fx;
        // Energy flows at the end-of-step wheel speed: slip power F_x(ωr − v)
        // plus lateral sliding −F_y v_lat, rolling resistance, brakes. (The
        // body has not moved yet: v_lat is the one of the slips above.)
        p_slip += fx * (s.omega[i] * w.radius[i] - w.v_long[i]) - o.tire[i].fy * w.v_lat[i];
        p_roll += tires.rolling[i] * w.v_long[i];
        p_brake -= brake_end * s.omega[i];
        let fxw = fx - tires.rolling[i];
        let (sd, cd) = (steer.sin_d[i], steer.cos_d[i]);
        let fxb = fxw * cd - o.tire[i].fy * sd;
        let fyb = fxw * sd + o.tire[i].fy * cd;
        fx_body += fxb;
        fy_body += fyb;
        mz += m.wx[i] * fyb - m.wy[i] * fxb;
    }
    o.p_tire_slip = p_slip;
    o.p_rolling = p_roll;
    // Input torques of the differentials, for next step's capacities.
    let td = &o.drive_torque;
    let front_in = td[0] + td[1];
    let rear_in = td[2] + td[3];
    s.diff_input_prev = s.diff_input;
    s.diff_input[FRONT] = front_in;
    s.diff_input[REAR] = rear_in;
    s.diff_input[CENTER] = front_in / m.driveline.final_front + rear_in / m.driveline.final_rear;
    BodyForces {
        fx: fx_body,
        fy: fy_body,
        mz,
        p_brake,
    }
}

/// 8. The prime mover's outputs, the gear loss, drag and grade power, and the
/// powertrain's energy states (explicit, after the wheels fixed the torque):
/// `o.pt`.
#[inline(always)]
fn powertrain_energy<T: Real>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    loads: &NormalLoads<T>,
    solved: &Solved<T>,
    forces: &BodyForces<T>,
) {
    let zero = T::zero();
    let dt = m.dt;
    let pt = &m.pt;
    let (tm, shaft, omega_m) = (solved.torque.tm, solved.torque.shaft, solved.omega_m);
    let c = &solved.clutch;
    let combustion = pt.kind == Powertrain::Combustion;
    o.motor_torque = tm;
    o.shaft_torque = shaft;
    o.motor_speed = T::select(combustion, c.w_engine, omega_m);
    o.p_gear_loss = (tm * c.ig - shaft) * omega_m;
    o.p_drag = loads.drag * s.vx;
    o.p_grade = loads.mg * m.sin_grade * s.vx;
    let mut po = PowertrainOut {
        p_brake: forces.p_brake,
        engine_speed: c.w_engine,
        gear: s.pt.gear,
        ..PowertrainOut::default()
    };
    match pt.kind {
        Powertrain::Ideal => {}
        Powertrain::Electric | Powertrain::SeriesHybrid => {
            let p_gen = if pt.kind == Powertrain::SeriesHybrid {
                genset_step(pt, &mut s.pt, dt, &mut po)
            } else {
                zero
            };
            let p_motor = motor_electric_power(pt, tm, omega_m);
            let p_term = p_motor + pt.aux - p_gen;
            let (i_b, loss) = battery_step(pt, &mut s.pt, p_term, dt);
            po.p_motor_elec = p_motor;
            po.p_gen = p_gen;
            po.p_battery = p_term;
            po.i_battery = i_b;
            po.p_battery_loss = loss;
        }
        Powertrain::Combustion => {
            // The engine runs all the time: fuelled while it delivers torque or
            // idles behind a slipping clutch; fuel cut while engine braking (T_e ≤ 0).
            let fuelled = tm > zero || !c.locked;
            po.engine_on = fuelled;
            po.fuel_rate = T::select(fuelled, fuel_rate(pt, tm.max(zero), c.w_engine), zero);
            po.p_clutch_loss = T::select(c.locked, zero, tm.max(zero) * (c.w_engine - c.w_kin));
            po.engine_speed = c.w_engine;
            let w_next = c.ig * m.driveline.motor_speed(&s.omega);
            shift(pt, &mut s.pt, w_next, solved.command, dt);
        }
    }
    o.pt = po;
}

/// 9. The body (UAB (17)–(19)): accelerations with the tire forces the wheels
/// felt, explicit update of v_x, v_y, ω_z, then the pose with the new
/// velocities (UAB (40)–(42)).
#[inline(always)]
fn body<T: Real>(
    m: &Model<T>,
    s: &mut State<T>,
    o: &mut StepOut<T>,
    loads: &NormalLoads<T>,
    f: &BodyForces<T>,
) {
    let dt = m.dt;
    let ax = (f.fx - loads.drag - loads.mg * m.sin_grade) / m.mass;
    let ay = f.fy / m.mass;
    let yaw_acc = f.mz / m.yaw_inertia;
    let dvx = ax + s.yaw_rate * s.vy;
    let dvy = ay - s.yaw_rate * s.vx;
    s.vx += dvx * dt;
    s.vy += dvy * dt;
    s.yaw_rate += yaw_acc * dt;
    s.dvx = dvx;
    s.dvy = dvy;
    s.dyaw = yaw_acc;
    s.ax += m.transfer_alpha * (ax - s.ax);
    s.ay += m.transfer_alpha * (ay - s.ay);
    o.ax = ax;
    o.ay = ay;
    o.yaw_accel = yaw_acc;
    s.heading += s.yaw_rate * dt;
    let (sin_h, cos_h) = (s.heading.sin(), s.heading.cos());
    s.sin_heading = sin_h;
    s.cos_heading = cos_h;
    s.x += (s.vx * cos_h - s.vy * sin_h) * dt;
    s.y += (s.vx * sin_h + s.vy * cos_h) * dt;
}

/// 9b. Kinematic path (UAB (37)–(39)): tan β = b tan δ / L and speed v_x / cos β,
/// so Ẋ = v_x (cos φ_t − tan β sin φ_t), Ẏ = v_x (sin φ_t + tan β cos φ_t).
#[inline(always)]
fn kinematic_path<T: Real>(m: &Model<T>, s: &mut State<T>, steer: &SteerAngles<T>) {
    let dt = m.dt;
    let tan_d = steer.tan_d;
    let tan_beta = m.b * tan_d / m.wheelbase;
    s.kheading += s.vx * tan_d / m.wheelbase * dt;
    let (sin_k, cos_k) = (s.kheading.sin(), s.kheading.cos());
    s.kx += s.vx * (cos_k - tan_beta * sin_k) * dt;
    s.ky += s.vx * (sin_k + tan_beta * cos_k) * dt;
}

/// 9c. Quarter cars (UAB (9)–(10)), semi-implicit Euler.
#[inline(always)]
fn quarter_cars<T: Real>(m: &Model<T>, s: &mut State<T>, loads: &NormalLoads<T>) {
    let dt = m.dt;
    if m.quarter_car {
        for i in 0..4 {
            let fs = m.k_s * (s.zu[i] - s.zs[i]) + m.c_s * (s.vzu[i] - s.vzs[i]);
            let ft = m.k_t * (loads.q[i] - s.zu[i]) + m.c_t * (loads.qdot[i] - s.vzu[i]);
            s.vzs[i] += fs / m.m_sprung[i] * dt;
            s.vzu[i] += (ft - fs) / m.m_unsprung * dt;
            s.zs[i] += s.vzs[i] * dt;
            s.zu[i] += s.vzu[i] * dt;
        }
    }
}
