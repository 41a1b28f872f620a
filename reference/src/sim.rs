//! The model as one time step: `step(&model, &mut state, &mut out)`, and the
//! run loop with metrics, divergence detection and traces.
//!
//! Step order (docs/model.md §"Step order"; shaders/step.wgsl follows it):
//! 1. driver: steer δ and motor command at time t;
//! 2. per-wheel steer angles (Ackermann, UAB (1)–(2));
//! 3. normal loads: static split, longitudinal and lateral transfer from the
//!    previous step's accelerations, quarter-car dynamic part (UAB (3)–(11));
//! 4. rolling radii (UAB (13)); wheel-centre velocities (UAB (22)–(23));
//! 5. slips κ and α; friction under each wheel (road);
//! 6. tire forces (magic formula or exponential law, friction ellipse);
//! 7. motor torque at the current motor speed; implicit wheel-spin update;
//! 8. body accelerations (UAB (17)–(19)), explicit update of v_x, v_y, ω_z,
//!    then positions with the new velocities (UAB (40)–(42)) and the kinematic
//!    path (UAB (37)–(39)); quarter-car update;
//! 9. metrics.

use crate::accumulate::Accumulator;
use crate::config::{Config, ManeuverKind, Powertrain, Vertical};
use crate::driveline::{
    coupling_bounds, finish_driveline, motor_envelope, open_sensitivity, prepare_driveline,
    shaft_sensitivity, shift_shaft, solve_open, DrivelineModel, CENTER, COUPLING_ACTIVE, FRONT,
    REAR,
};
use crate::driver::{driver, DriverModel, DriverState};
use crate::metrics::{Metric, N_METRICS};
use crate::params::{ParamError, Params};
use crate::powertrain::{
    battery_step, engine_max_torque, engine_torque, fuel_rate, gear_ratio, genset_step,
    initial_gear, limit_by_battery, motor_electric_power, shift, PowertrainModel, PowertrainOut,
    PowertrainState,
};
use crate::real::Real;
use crate::road::RoadModel;
use crate::tire::{combine, long_force, tire_forces, TireIn, TireOut};
use crate::trace::{Channel, Trace, N_CHANNELS};
use crate::G_MPS2;

/// Everything the step reads, in the model's number type: derived once per
/// variant from [`Params`] and [`Config`].
#[derive(Clone, Copy, Debug)]
pub struct Model<T> {
    pub mass: T,
    pub yaw_inertia: T,
    pub a: T,
    pub b: T,
    pub wheelbase: T,
    pub cg_height: T,
    /// Load-transfer filter factor dt / (τ + dt) (1 = no filter).
    pub transfer_alpha: T,
    /// Half tracks, front and rear (m).
    pub half_track: [T; 2],
    /// Wheel positions relative to the CG in body axes (m).
    pub wx: [T; 4],
    pub wy: [T; 4],
    /// ½ ρ c_x A_f (kg/m).
    pub drag_k: T,
    pub drag_height: T,
    pub f_roll: T,
    pub sin_grade: T,
    pub cos_grade: T,
    pub jw: T,
    pub r0: T,
    /// Rolling-radius stiffness c_z = a_1 + a_2 p_w (N/m).
    pub c_z: T,
    pub c_alpha: T,
    pub exp_shape: T,
    pub tire_exponential: bool,
    pub quarter_car: bool,
    /// Static corner loads on level ground (N), for the quarter-car sprung masses.
    pub fz_static: [T; 4],
    pub m_sprung: [T; 4],
    pub m_unsprung: T,
    pub k_s: T,
    pub c_s: T,
    pub k_t: T,
    pub c_t: T,
    pub driveline: DrivelineModel<T>,
    pub road: RoadModel<T>,
    pub driver: DriverModel<T>,
    pub dt: T,
    pub n_steps: u64,
    /// Newton iterations of the wheel-spin update after the linearised one.
    pub newton_iterations: u32,
    /// Traction-control slip limit (0 = off).
    pub slip_limit: T,
    /// Rate at which the traction control may restore shaft torque (N·m/s).
    pub tc_rate: T,
    pub v_floor: T,
    pub v_roll_floor: T,
    pub v0: T,
    pub v_target: T,
    pub duration: T,
    pub spin_out_sideslip: T,
    pub grip_threshold: T,
    /// Battery, motor map, brakes, engine and gearbox.
    pub pt: PowertrainModel<T>,
    /// Σ c_i: total wheel torque per unit shaft torque.
    pub sum_c: T,
    /// Speed below which a friction brake's torque is regularised (rad/s).
    pub brake_floor: T,
    /// Whether the maneuver follows a drive cycle.
    pub drive_cycle: bool,
}

impl<T: Real> Model<T> {
    /// Validate the parameters and derive the model.
    pub fn new(p: &Params, cfg: &Config) -> Result<Self, ParamError> {
        crate::consistency::check(p, cfg)?;
        let pt = PowertrainModel::<T>::new(p, cfg.powertrain);
        let v = &p.vehicle;
        // Total mass: the vehicle plus the traction battery pack.
        let mass = v.mass_kg + pt.pack_mass.to_f64();
        let l = v.cg_to_front_m + v.cg_to_rear_m;
        let hf = 0.5 * v.track_front_m;
        let hr = 0.5 * v.track_rear_m;
        let g = G_MPS2;
        let fz_axle = [
            mass * g * v.cg_to_rear_m / l,
            mass * g * v.cg_to_front_m / l,
        ];
        let fz_static = [
            fz_axle[0] / 2.0,
            fz_axle[0] / 2.0,
            fz_axle[1] / 2.0,
            fz_axle[1] / 2.0,
        ];
        let s = &p.suspension;
        let m_sprung = fz_static.map(|f| (f / g - s.unsprung_mass_kg).max(0.1 * f / g));
        let m = &p.maneuver;
        let t = |x: f64| T::from_f64(x);
        let drive_cycle = cfg.maneuver == ManeuverKind::DriveCycle;
        if drive_cycle && cfg.cycle.is_none() {
            return Err(ParamError {
                path: "maneuver.cycle".into(),
                value: f64::NAN,
                expected: "a drive cycle (`udds`, `hwfet`, `us06` or a CSV file) for maneuver `drive_cycle`".into(),
            });
        }
        let n_steps = run_steps(p, cfg) as u64;
        let dline = DrivelineModel::<T>::new(p, &cfg.layout);
        let sum_c = dline.c.iter().fold(0.0, |a, c| a + c.to_f64());
        Ok(Model {
            mass: t(mass),
            yaw_inertia: t(v.yaw_inertia_kgm2),
            a: t(v.cg_to_front_m),
            b: t(v.cg_to_rear_m),
            wheelbase: t(l),
            cg_height: t(v.cg_height_m),
            transfer_alpha: t(p.sim.dt_s / (v.load_transfer_lag_s + p.sim.dt_s)),
            half_track: [t(hf), t(hr)],
            wx: [
                v.cg_to_front_m,
                v.cg_to_front_m,
                -v.cg_to_rear_m,
                -v.cg_to_rear_m,
            ]
            .map(t),
            wy: [hf, -hf, hr, -hr].map(t),
            drag_k: t(0.5 * v.air_density_kgpm3 * v.drag_coefficient * v.frontal_area_m2),
            drag_height: t(v.drag_height_m),
            f_roll: t(v.rolling_resistance),
            sin_grade: t(p.road.grade_rad.sin()),
            cos_grade: t(p.road.grade_rad.cos()),
            jw: t(p.tire.wheel_inertia_kgm2),
            r0: t(p.tire.unloaded_radius_m),
            c_z: t(p.tire.radius_stiffness_base_npm
                + p.tire.radius_stiffness_per_pa * p.tire.inflation_pressure_pa),
            c_alpha: t(p.tire.cornering_stiffness_n_per_rad),
            exp_shape: t(p.tire.exp_slip_shape),
            tire_exponential: cfg.tire_model == crate::config::TireModel::Exponential,
            quarter_car: cfg.vertical == Vertical::QuarterCar,
            fz_static: fz_static.map(t),
            m_sprung: m_sprung.map(t),
            m_unsprung: t(s.unsprung_mass_kg),
            k_s: t(s.spring_npm),
            c_s: t(s.damper_nspm),
            k_t: t(s.tire_stiffness_npm),
            c_t: t(s.tire_damping_nspm),
            driveline: dline,
            road: RoadModel::new(&cfg.road, p),
            driver: DriverModel {
                kind: cfg.maneuver,
                speed_control: cfg.speed_control,
                v_hold: t(m.initial_speed_mps),
                throttle: t(m.throttle),
                pedal_rise: t(m.pedal_rise_s),
                amplitude: t(m.steer_amplitude_rad),
                rate: t(m.steer_rate_radps),
                t0: t(m.steer_start_s),
                dwell: t(m.dwell_s),
                freq: t(m.sine_frequency_hz),
                radius: t(m.radius_m),
                speed_kp: t(m.speed_kp),
                speed_ki: t(m.speed_ki),
                yaw_kp: t(m.yaw_kp),
                yaw_ki: t(m.yaw_ki),
                wheelbase: t(l),
                cycle: if drive_cycle { cfg.cycle } else { None },
                cycle_kp: t(m.cycle_kp),
                cycle_ki: t(m.cycle_ki),
                cycle_kd: t(m.cycle_kd),
                cycle_ff: t(m.cycle_feedforward),
                mass: t(mass),
                drag_k: t(0.5 * v.air_density_kgpm3 * v.drag_coefficient * v.frontal_area_m2),
                roll_force: t(v.rolling_resistance * mass * g * p.road.grade_rad.cos()),
                grade_force: t(mass * g * p.road.grade_rad.sin()),
                v_roll_floor: t(p.sim.rolling_speed_floor_mps),
            },
            dt: t(p.sim.dt_s),
            n_steps,
            newton_iterations: p.sim.newton_iterations.round() as u32,
            slip_limit: t(m.slip_limit),
            tc_rate: t(p.motor.peak_torque_nm * p.driveline.efficiency / m.tc_recovery_s),
            v_floor: t(crate::stability::effective_slip_floor_mps(p, cfg, mass)),
            v_roll_floor: t(p.sim.rolling_speed_floor_mps),
            v0: t(m.initial_speed_mps),
            v_target: t(m.target_speed_mps),
            duration: t(n_steps as f64 * p.sim.dt_s),
            spin_out_sideslip: t(p.metrics.spin_out_sideslip_rad),
            grip_threshold: t(p.metrics.grip_threshold),
            pt,
            sum_c: t(sum_c),
            brake_floor: t(p.sim.rolling_speed_floor_mps / p.tire.unloaded_radius_m),
            drive_cycle,
        })
    }
}

/// Simulated time of a variant (s): `maneuver.duration_s`, or for a drive
/// cycle its length times `maneuver.cycle_repeats`.
pub fn run_duration_s(p: &Params, cfg: &Config) -> f64 {
    match (cfg.maneuver, cfg.cycle) {
        (ManeuverKind::DriveCycle, Some(c)) => c.duration_s() * p.maneuver.cycle_repeats.round(),
        _ => p.maneuver.duration_s,
    }
}

/// Integration steps of the run: [`run_duration_s`] / `sim.dt_s`, rounded
/// (what [`Model::new`] takes as `n_steps`).
pub fn run_steps(p: &Params, cfg: &Config) -> f64 {
    (run_duration_s(p, cfg) / p.sim.dt_s).round()
}

/// The integrated state of one variant.
#[derive(Clone, Copy, Debug)]
pub struct State<T> {
    /// Step counter.
    pub k: u64,
    /// Body-frame velocities of the CG (m/s) and yaw rate (rad/s).
    pub vx: T,
    pub vy: T,
    pub yaw_rate: T,
    /// Global pose of the CG.
    pub x: T,
    pub y: T,
    pub heading: T,
    /// sin and cos of the heading (carried so each step evaluates them once).
    pub sin_heading: T,
    pub cos_heading: T,
    /// Kinematic (no-slip) path, UAB (37)–(39).
    pub kx: T,
    pub ky: T,
    pub kheading: T,
    /// Wheel spins (rad/s).
    pub omega: [T; 4],
    /// Time derivatives of v_x, v_y and ω_z in the previous step: the predictor of
    /// the end-of-step wheel-centre speeds used in the slips.
    pub dvx: T,
    pub dvy: T,
    pub dyaw: T,
    /// CG accelerations in body axes, low-passed over the load-transfer lag (m/s²).
    pub ax: T,
    pub ay: T,
    /// Quarter-car states per corner: sprung and unsprung displacement (m) and velocity (m/s).
    pub zs: [T; 4],
    pub vzs: [T; 4],
    pub zu: [T; 4],
    pub vzu: [T; 4],
    pub drv: DriverState<T>,
    /// Shaft torque the traction control allowed in the previous step (N·m).
    pub tc_torque: T,
    /// Which friction couplings were stuck at the end of the previous step (the
    /// warm start of the active-set solve).
    pub stick: [bool; 3],
    /// Active-clutch capacity at each place (the hydraulic lag's state), N·m.
    pub clutch_cap: [T; 3],
    /// Input torque of each differential in the previous step (N·m), for the
    /// torque-sensing and ramp capacities.
    pub diff_input: [T; 3],
    /// The same one step earlier (for the extrapolated prediction).
    pub diff_input_prev: [T; 3],
    /// SOC, engine, gear.
    pub pt: PowertrainState<T>,
}

impl<T: Real> State<T> {
    /// At rest or rolling freely straight ahead at the maneuver's initial speed.
    pub fn initial(m: &Model<T>) -> Self {
        let zero = T::zero();
        let v0 = m.v0;
        // Free rolling at the static loaded radius.
        let omega = core::array::from_fn(|i| v0 / (m.r0 - m.fz_static[i] / m.c_z));
        State {
            k: 0,
            vx: v0,
            vy: zero,
            yaw_rate: zero,
            x: zero,
            y: zero,
            heading: zero,
            sin_heading: zero,
            cos_heading: T::one(),
            kx: zero,
            ky: zero,
            kheading: zero,
            omega,
            dvx: zero,
            dvy: zero,
            dyaw: zero,
            ax: zero,
            ay: zero,
            zs: [zero; 4],
            vzs: [zero; 4],
            zu: [zero; 4],
            vzu: [zero; 4],
            tc_torque: m.driveline.peak_torque * m.driveline.eta,
            stick: [true; 3],
            clutch_cap: [zero; 3],
            diff_input: [zero; 3],
            diff_input_prev: [zero; 3],
            drv: DriverState {
                speed_int: zero,
                yaw_int: zero,
                cycle_cursor: 0,
                cycle_err_prev: zero,
                saturated: false,
            },
            pt: {
                let mut pt = m.pt.initial_state();
                // A rolling start engages the gear the shift schedule would settle on.
                if m.pt.kind == Powertrain::Combustion {
                    pt.gear = initial_gear(&m.pt, m.driveline.motor_speed(&omega));
                }
                pt
            },
        }
    }
}

/// What one step computed (the forces of the state it started from).
#[derive(Clone, Copy, Debug, Default)]
pub struct StepOut<T> {
    pub t: T,
    pub steer: T,
    pub tire: [TireOut<T>; 4],
    /// Longitudinal tire force applied to wheel and body alike: the linearised
    /// end-of-step value of the implicit update (N).
    pub fx: [T; 4],
    pub fz: [T; 4],
    pub kappa: [T; 4],
    pub alpha: [T; 4],
    pub mu: [T; 4],
    pub motor_torque: T,
    pub shaft_torque: T,
    pub motor_speed: T,
    /// Driveline torque delivered to each wheel, recovered from its spin equation (N·m).
    pub drive_torque: [T; 4],
    /// Coupling torque at each differential (front, center, rear), N·m.
    pub coupling_torque: [T; 3],
    /// Output speed difference of each differential at the end of the step, rad/s.
    pub coupling_slip: [T; 3],
    /// Capacity bounds [lo, hi] of each friction coupling this step, N·m.
    pub coupling_lo: [T; 3],
    pub coupling_hi: [T; 3],
    /// CG accelerations (body axes) and yaw acceleration.
    pub ax: T,
    pub ay: T,
    pub yaw_accel: T,
    pub lifted: bool,
    /// Drive cycle: the schedule's speed (m/s).
    pub v_ref: T,
    /// Friction-brake torque demanded of all wheels together (N·m).
    pub brake_torque: T,
    /// Energy flows of the step (W): gear loss between prime mover and
    /// driveline, tire slip (longitudinal and lateral), rolling resistance,
    /// drag, grade.
    pub p_gear_loss: T,
    pub p_tire_slip: T,
    pub p_rolling: T,
    pub p_drag: T,
    pub p_grade: T,
    pub pt: PowertrainOut<T>,
}

/// Advance one step of `m.dt`.
#[inline(always)]
pub fn step<T: Real>(m: &Model<T>, s: &mut State<T>, o: &mut StepOut<T>) {
    let zero = T::zero();
    let one = T::one();
    let half = T::from_f64(0.5);
    let g = T::from_f64(G_MPS2);
    let dt = m.dt;
    let t = T::from_f64(s.k as f64) * dt;
    o.t = t;

    // 1. driver
    let d = driver(&m.driver, &mut s.drv, t, s.vx, s.yaw_rate, dt);
    o.steer = d.steer;

    // 2. Ackermann steer angles of the front wheels (UAB (1)–(2)): cot δ_l = cot δ − B/2L.
    // Only tan δ_ij is needed: cos δ = 1/√(1 + tan²δ), sin δ = tan δ · cos δ.
    let tan_d = d.steer.tan();
    let bf = m.half_track[0];
    let tan_l = m.wheelbase * tan_d / (m.wheelbase - bf * tan_d);
    let tan_r = m.wheelbase * tan_d / (m.wheelbase + bf * tan_d);
    let cos_l = one / (one + tan_l * tan_l).sqrt();
    let cos_r = one / (one + tan_r * tan_r).sqrt();
    let sin_d = [tan_l * cos_l, tan_r * cos_r, zero, zero];
    let cos_d = [cos_l, cos_r, one, one];

    // 3. normal loads (UAB (3)–(8), (11))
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
    let mut q = [zero; 4];
    let mut qdot = [zero; 4];
    let mut gx = [zero; 4];
    let mut gy = [zero; 4];
    for i in 0..4 {
        gx[i] = s.x + m.wx[i] * cos_h - m.wy[i] * sin_h;
        gy[i] = s.y + m.wx[i] * sin_h + m.wy[i] * cos_h;
        let mut fz = fz_qs[i];
        if m.quarter_car {
            let (qi, dq) = m.road.height_at(gx[i]);
            // Global X velocity of the wheel centre.
            let vwx = (s.vx - s.yaw_rate * m.wy[i]) * cos_h - (s.vy + s.yaw_rate * m.wx[i]) * sin_h;
            q[i] = qi;
            qdot[i] = dq * vwx;
            fz += m.k_t * (qi - s.zu[i]) + m.c_t * (qdot[i] - s.vzu[i]);
        }
        lifted = lifted || fz <= zero;
        o.fz[i] = fz.max(zero);
    }
    o.lifted = lifted;

    // 4–6. radii, wheel-centre velocities, slips, friction, tire forces
    let mut tau = [zero; 4];
    let mut damping = [zero; 4];
    let mut radius = [zero; 4];
    let mut rolling = [zero; 4];
    let mut tins = [TireIn::<T>::default(); 4];
    // Largest slip stiffness each wheel can meet (at zero slip): decides whether
    // the spin update is stiff enough to need Newton iterations.
    let mut stiff = false;
    let mut v_long = [zero; 4];
    let mut v_lat4 = [zero; 4];
    let mut den = [zero; 4];
    for i in 0..4 {
        let fz = o.fz[i];
        let r = (m.r0 - fz / m.c_z).max(half * m.r0);
        let vxw = s.vx - s.yaw_rate * m.wy[i];
        let vyw = s.vy + s.yaw_rate * m.wx[i];
        let (sd, cd) = (sin_d[i], cos_d[i]);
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
        v_long[i] = vl;
        v_lat4[i] = v_lat;
        den[i] = dn;
        let (sc, scale) = m.road.surface_at(gx[i], gy[i], i % 2 == 0);
        let mu = sc.d * scale;
        let tin = TireIn {
            kappa,
            alpha,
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
        rolling[i] = m.f_roll * fz * (vl / vl.abs().max(m.v_roll_floor));
        tins[i] = tin;
        let k0 = if m.tire_exponential {
            m.exp_shape
        } else {
            sc.b * sc.c
        } * mu
            * fz;
        stiff = stiff || dt * r * r * k0 / dn > m.jw;
        radius[i] = r;
        tau[i] = -r * tf.fx;
        // −∂τ/∂ω = r (∂F_x/∂κ)(r/den); only the stabilising part is implicit.
        damping[i] = (r * r * tf.dfx_dkappa / dn).max(zero);
        o.tire[i] = tf;
        o.kappa[i] = kappa;
        o.alpha[i] = alpha;
        o.mu[i] = mu;
    }

    // 7. motor and implicit wheel-spin update
    // Slip of wheel i at the end of the step for a wheel speed ω_i + Δω_i.
    let end_slip = move |i: usize, w: T| (w * radius[i] - v_long[i]) / den[i];
    let omega_m = m.driveline.motor_speed(&s.omega);
    let pt = &m.pt;
    let combustion = pt.kind == Powertrain::Combustion;
    // Combustion path: engine → launch clutch → gear i_g → the driveline's
    // input shaft (ω_m). The clutch slips while i_g ω_m is below idle; the
    // engine's inertia joins the driveline (J_e i_g²) once it is locked.
    let ig = if combustion {
        gear_ratio(pt, s.pt.gear)
    } else {
        one
    };
    let w_kin = ig * omega_m;
    let clutch_locked = w_kin >= pt.e_idle;
    let w_engine = w_kin.max(pt.e_idle);
    // Drive cycle: the driver's force demand becomes an accelerator command
    // (fraction of what the prime mover can give now) or a brake demand.
    let mut command = d.command;
    let mut brake_demand = zero;
    // The motor's torque envelope at this speed (electric and ideal paths):
    // the drive cycle's capacity, the command's torque, the regeneration cap.
    let envelope = if combustion {
        zero
    } else {
        motor_envelope(&m.driveline, omega_m)
    };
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
        let fric = T::select(clutch_locked, pt.e_friction, zero);
        if te_req >= -fric {
            let raw =
                (te_req + fric) / (engine_max_torque(pt, w_engine) + fric).max(T::from_f64(1e-6));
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
    let (mut tm, mut shaft) = if combustion {
        let throttle = command.clamp(zero, one);
        // Full load to engine braking, continuously, through a locked clutch;
        // nothing is dragged through a slipping one.
        let te = engine_torque(pt, throttle, w_engine, clutch_locked);
        let eff = pt.gb_eff * m.driveline.eta;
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
    // Friction brakes: what regeneration did not cover, shared by the wheels,
    // with a regularised sign of the wheel speed (implicit below the floor).
    let regen_wheel = T::select(shaft < zero, -shaft * m.sum_c, zero);
    let brake_fric = (brake_demand - regen_wheel).max(zero);
    o.brake_torque = brake_fric;
    let brake_at = move |i: usize, w: T| -> (T, T) {
        let b = brake_fric * pt.brake_share[i];
        let x = w / m.brake_floor;
        let k = T::select(x.abs() < one, b / m.brake_floor, zero);
        (-b * x.clamp(-one, one), k)
    };
    let mut tau_b = [zero; 4];
    let mut k_b = [zero; 4];
    if brake_fric > zero {
        for i in 0..4 {
            (tau_b[i], k_b[i]) = brake_at(i, s.omega[i]);
        }
    }
    // The driveline with the engine's inertia where the clutch is locked.
    let dl_engine;
    let dl: &DrivelineModel<T> = if combustion {
        dl_engine = DrivelineModel {
            jm: m.driveline.jm + T::select(clutch_locked, pt.e_inertia * ig * ig, zero),
            ..m.driveline
        };
        &dl_engine
    } else {
        &m.driveline
    };
    let total = |tau: &[T; 4], k: &[T; 4], tb: &[T; 4], kb: &[T; 4]| -> ([T; 4], [T; 4]) {
        (
            core::array::from_fn(|i| tau[i] + tb[i]),
            core::array::from_fn(|i| k[i] + kb[i]),
        )
    };
    let (mut tau_s, mut damp_s) = total(&tau, &damping, &tau_b, &k_b);
    // The traction control starts from the torque it allowed last step, raised
    // at most at its recovery rate, so that each step's cut is a small correction.
    let tc_active = m.slip_limit > zero && shaft > zero;
    if tc_active {
        let allowed = s.tc_torque.max(zero) + m.tc_rate * dt;
        if shaft > allowed {
            tm = tm * allowed / shaft;
            shaft = allowed;
        }
    }
    // Active clutches: capacity follows K·|Δω| through the hydraulic lag.
    for k in 0..3 {
        let c = &dl.coupling[k];
        if c.kind == COUPLING_ACTIVE {
            let cmd = (c.active_gain * c.slip_speed(&s.omega).abs()).min(c.active_max);
            s.clutch_cap[k] += dt / (c.active_lag + dt) * (cmd - s.clutch_cap[k]);
        }
    }
    // Input torques predicted by linear extrapolation of the last two steps:
    // the torque-dependent capacities then usually start converged.
    let mut predicted = s.diff_input;
    for k in 0..3 {
        predicted[k] += s.diff_input[k] - s.diff_input_prev[k];
    }
    let mut bounds = coupling_bounds(dl, &s.omega, &predicted, &s.clutch_cap);
    let zero4 = [zero; 4];
    let guess = s.stick;
    // Layouts with coupling elements keep the prepared (factorised) system, so
    // the traction control and the torque passes only redo the cheap part.
    let coupled = m.driveline.has_couplings;
    let mut prep = if coupled {
        Some(prepare_driveline(
            dl, m.jw, dt, shaft, &s.omega, &tau_s, &damp_s, &zero4, &bounds,
        ))
    } else {
        None
    };
    let mut sol = match &prep {
        Some(p) => finish_driveline(dl, dt, &s.omega, p, &bounds, &guess),
        None => solve_open(dl, m.jw, dt, shaft, &s.omega, &tau_s, &damp_s, &zero4),
    };
    // Traction control (ideal slip limiter): cut a positive shaft torque to what
    // keeps every wheel's end-of-step slip at or below the limit, using the
    // sensitivity ∂Δω/∂T_shaft of the same solve; then solve again.
    let over = (0..4).any(|i| end_slip(i, s.omega[i] + sol.dw[i]) > m.slip_limit);
    if tc_active && over {
        let sens = match &prep {
            Some(p) => shaft_sensitivity(dl, dt, p, &sol.stick),
            None => open_sensitivity(dl, m.jw, dt, &damp_s),
        };
        let mut cut = zero;
        for i in 0..4 {
            let k_end = end_slip(i, s.omega[i] + sol.dw[i]);
            let dk_dt = radius[i] / den[i] * sens[i];
            if dk_dt > T::from_f64(1e-12) && k_end > m.slip_limit {
                cut = cut.max((k_end - m.slip_limit) / dk_dt);
            }
        }
        let cut = cut.min(shaft);
        if cut > zero {
            let ratio = (shaft - cut) / shaft;
            shaft -= cut;
            tm *= ratio;
            sol = match &mut prep {
                Some(p) => {
                    shift_shaft(dl, p, -cut);
                    finish_driveline(dl, dt, &s.omega, p, &bounds, &guess)
                }
                None => solve_open(dl, m.jw, dt, shaft, &s.omega, &tau_s, &damp_s, &zero4),
            };
        }
    }
    if tc_active {
        s.tc_torque = shaft;
    }
    // Newton iterations: re-evaluate the longitudinal tire force at the new
    // wheel speeds and solve again, so the stiff, concave slip law is solved, not
    // just linearised. They matter where the spin–slip coupling can be stiff
    // (dt·r²·∂F/∂κ|₀/v > J_w: low speed, launch); elsewhere the linearised update
    // suffices. `newton_iterations` is a cap: the iteration stops once no
    // wheel's end-of-step slip moved by more than NEWTON_TOLERANCE, so a step
    // that converges does not depend on the cap.
    let iterations = if stiff { m.newton_iterations } else { 0 };
    let mut last_eval_dw = zero4;
    // Slip of each wheel at its last evaluation (the start of the step first).
    let mut eval_slip = o.kappa;
    for _ in 0..iterations {
        for i in 0..4 {
            let mut tin = tins[i];
            let k = end_slip(i, s.omega[i] + sol.dw[i]);
            // A slip that changed sign since the last evaluation is evaluated
            // at zero slip instead, the inflection point of both slip laws:
            // tangents taken on the flat parts on either side can send the
            // iteration back and forth across it without converging; from the
            // steepest point it lands short of the root and then converges.
            if k * eval_slip[i] < zero {
                last_eval_dw[i] = v_long[i] / radius[i] - s.omega[i];
                tin.kappa = zero;
            } else {
                last_eval_dw[i] = sol.dw[i];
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
            tau[i] = -radius[i] * tf.fx;
            damping[i] = (radius[i] * radius[i] * tf.dfx_dkappa / den[i]).max(zero);
            o.tire[i] = tf;
            if brake_fric > zero {
                // At the same evaluation point as the tire.
                (tau_b[i], k_b[i]) = brake_at(i, s.omega[i] + last_eval_dw[i]);
            }
        }
        (tau_s, damp_s) = total(&tau, &damping, &tau_b, &k_b);
        if coupled {
            let p = prepare_driveline(
                dl,
                m.jw,
                dt,
                shaft,
                &s.omega,
                &tau_s,
                &damp_s,
                &last_eval_dw,
                &bounds,
            );
            sol = finish_driveline(dl, dt, &s.omega, &p, &bounds, &sol.stick);
            prep = Some(p);
        } else {
            sol = solve_open(
                dl,
                m.jw,
                dt,
                shaft,
                &s.omega,
                &tau_s,
                &damp_s,
                &last_eval_dw,
            );
        }
        let mut change = zero;
        for i in 0..4 {
            change = change.max(radius[i] * (sol.dw[i] - last_eval_dw[i]).abs() / den[i]);
        }
        if change <= T::from_f64(NEWTON_TOLERANCE) {
            break;
        }
    }
    // Torque-sensing and ramp capacities depend on the differentials' input
    // torques, which the solve itself decides: fixed-point passes with the
    // inputs of the current solution until they agree (to 1e-7 relative, at most
    // `TORQUE_PASSES`) keep the bias law exact within the step.
    if let (true, Some(p)) = (m.driveline.torque_dependent, &prep) {
        let mut inputs = predicted;
        for _ in 0..TORQUE_PASSES {
            let next = diff_inputs(
                m,
                &sol.dw,
                &last_eval_dw,
                &o.tire,
                &damping,
                &radius,
                &tau_b,
                &k_b,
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
                    let t = sol.torque[k];
                    needed =
                        needed || !sol.stick[k] || t > next_bounds.hi[k] || t < next_bounds.lo[k];
                }
            }
            bounds = next_bounds;
            if !needed {
                break;
            }
            sol = finish_driveline(dl, dt, &s.omega, p, &bounds, &sol.stick);
        }
    }
    s.stick = sol.stick;
    let dw = sol.dw;
    o.coupling_torque = sol.torque;
    o.coupling_slip = sol.slip_end;
    o.coupling_lo = bounds.lo;
    o.coupling_hi = bounds.hi;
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
        let fx = o.tire[i].fx + damping[i] * step_from_eval / radius[i];
        let brake_end = tau_b[i] - k_b[i] * step_from_eval;
        // Delivered driveline torque recovered from the wheel's own equation:
        // J_w Δω/dt = T_drive − r F_x(end of step) + T_brake.
        o.drive_torque[i] = m.jw * dw[i] / dt + radius[i] * fx - brake_end;
        o.kappa[i] = end_slip(i, s.omega[i] + dw[i]);
        s.omega[i] += dw[i];
        o.fx[i] = fx;
        // Energy flows at the end-of-step wheel speed: slip power F_x(ωr − v)
        // plus lateral sliding −F_y v_lat, rolling resistance, brakes. (The
        // body has not moved yet: v_lat is the one of the slips above.)
        p_slip += fx * (s.omega[i] * radius[i] - v_long[i]) - o.tire[i].fy * v_lat4[i];
        p_roll += rolling[i] * v_long[i];
        p_brake -= brake_end * s.omega[i];
        let fxw = fx - rolling[i];
        let (sd, cd) = (sin_d[i], cos_d[i]);
        let fxb = fxw * cd - o.tire[i].fy * sd;
        let fyb = fxw * sd + o.tire[i].fy * cd;
        fx_body += fxb;
        fy_body += fyb;
        mz += m.wx[i] * fyb - m.wy[i] * fxb;
    }
    o.motor_torque = tm;
    o.shaft_torque = shaft;
    o.motor_speed = T::select(combustion, w_engine, omega_m);
    o.v_ref = d.v_ref;
    o.p_gear_loss = (tm * ig - shaft) * omega_m;
    o.p_tire_slip = p_slip;
    o.p_rolling = p_roll;
    o.p_drag = drag * s.vx;
    o.p_grade = mg * m.sin_grade * s.vx;
    // Powertrain energy (explicit, after the wheels fixed the torque).
    let mut po = PowertrainOut {
        p_brake,
        engine_speed: w_engine,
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
            let fuelled = tm > zero || !clutch_locked;
            po.engine_on = fuelled;
            po.fuel_rate = T::select(fuelled, fuel_rate(pt, tm.max(zero), w_engine), zero);
            po.p_clutch_loss = T::select(clutch_locked, zero, tm.max(zero) * (w_engine - w_kin));
            po.engine_speed = w_engine;
            let w_next = ig * m.driveline.motor_speed(&s.omega);
            shift(pt, &mut s.pt, w_next, command, dt);
        }
    }
    o.pt = po;
    // Input torques of the differentials, for next step's capacities.
    let td = &o.drive_torque;
    let front_in = td[0] + td[1];
    let rear_in = td[2] + td[3];
    s.diff_input_prev = s.diff_input;
    s.diff_input[FRONT] = front_in;
    s.diff_input[REAR] = rear_in;
    s.diff_input[CENTER] = front_in / m.driveline.final_front + rear_in / m.driveline.final_rear;

    // 8. body (UAB (17)–(19)) and paths (UAB (37)–(42))
    let ax = (fx_body - drag - mg * m.sin_grade) / m.mass;
    let ay = fy_body / m.mass;
    let yaw_acc = mz / m.yaw_inertia;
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
    // Kinematic path (37)–(39): tan β = b tan δ / L and speed v_x / cos β, so
    // Ẋ = v_x (cos φ_t − tan β sin φ_t), Ẏ = v_x (sin φ_t + tan β cos φ_t).
    let tan_beta = m.b * tan_d / m.wheelbase;
    s.kheading += s.vx * tan_d / m.wheelbase * dt;
    let (sin_k, cos_k) = (s.kheading.sin(), s.kheading.cos());
    s.kx += s.vx * (cos_k - tan_beta * sin_k) * dt;
    s.ky += s.vx * (sin_k + tan_beta * cos_k) * dt;

    // Quarter cars (UAB (9)–(10)), semi-implicit Euler.
    if m.quarter_car {
        for i in 0..4 {
            let fs = m.k_s * (s.zu[i] - s.zs[i]) + m.c_s * (s.vzu[i] - s.vzs[i]);
            let ft = m.k_t * (q[i] - s.zu[i]) + m.c_t * (qdot[i] - s.vzu[i]);
            s.vzs[i] += fs / m.m_sprung[i] * dt;
            s.vzu[i] += (ft - fs) / m.m_unsprung * dt;
            s.zs[i] += s.vzs[i] * dt;
            s.zu[i] += s.vzu[i] * dt;
        }
    }
    s.k += 1;
}

/// Fixed-point passes of the torque-dependent coupling capacities per step.
const TORQUE_PASSES: usize = 6;

/// The Newton iteration of a wheel-spin update has converged when no wheel's
/// end-of-step slip moved by more than this in its last iteration (−).
pub const NEWTON_TOLERANCE: f64 = 1e-6;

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

/// Outcome of one variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Ran to the end.
    Ok,
    /// A state became non-finite or left its physical bounds; metrics are NaN.
    Diverged,
    /// Parameters rejected before simulating; metrics are NaN.
    Invalid,
    /// Ran to the end but broke a plausibility rule (`crate::plausibility`);
    /// metrics kept as computed, the broken rules in the message.
    Implausible,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Invalid => "invalid",
            Status::Implausible => "implausible",
        }
    }
}

/// Result of one variant.
#[derive(Clone, Debug, PartialEq)]
pub struct VariantResult {
    pub status: Status,
    /// Indexed by [`Metric`]; see [`crate::METRICS`].
    pub metrics: [f64; N_METRICS],
    /// Why the variant is invalid or implausible, or where it diverged.
    pub message: Option<String>,
    /// Steps actually integrated.
    pub steps: u64,
    pub trace: Option<Trace>,
}

impl VariantResult {
    /// One metric.
    pub fn get(&self, m: Metric) -> f64 {
        self.metrics[m as usize]
    }
    fn failed(status: Status, message: String, steps: u64) -> Self {
        VariantResult {
            status,
            metrics: [f64::NAN; N_METRICS],
            message: Some(message),
            steps,
            trace: None,
        }
    }
}

/// Options that do not change the physics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Record a trace row every this many steps (None: no trace).
    pub trace_decimation: Option<u32>,
}

/// States leaving these bounds are reported as divergence.
const MAX_SPEED_MPS: f64 = 200.0;
const MAX_WHEEL_SPEED_RADPS: f64 = 5000.0;

/// Simulate one variant from its parameters and configuration.
pub fn simulate<T: Real>(p: &Params, cfg: &Config, opts: &RunOptions) -> VariantResult {
    let m = match Model::<T>::new(p, cfg) {
        Ok(m) => m,
        Err(e) => return VariantResult::failed(Status::Invalid, e.to_string(), 0),
    };
    let mut r = run(&m, opts);
    crate::plausibility::classify(p, cfg, &mut r);
    r
}

/// Run a derived model to its end.
pub fn run<T: Real>(m: &Model<T>, opts: &RunOptions) -> VariantResult {
    let mut s = State::initial(m);
    let mut o = StepOut::default();
    let mut acc = Accumulator::new(m);
    let mut trace = opts.trace_decimation.map(|dec| {
        let dec = dec.max(1);
        Trace {
            decimation: dec,
            data: Vec::with_capacity(((m.n_steps / dec as u64) as usize + 2) * N_CHANNELS),
        }
    });
    let vmax = T::from_f64(MAX_SPEED_MPS);
    let wmax = T::from_f64(MAX_WHEEL_SPEED_RADPS);
    for k in 0..m.n_steps {
        step(m, &mut s, &mut o);
        let bad = !(s.vx.is_finite() && s.vy.is_finite() && s.yaw_rate.is_finite())
            || s.vx.abs() > vmax
            || s.vy.abs() > vmax
            || s.omega.iter().any(|w| !w.is_finite() || w.abs() > wmax);
        if bad {
            return VariantResult::failed(
                Status::Diverged,
                format!("state left its bounds at t = {:.4} s", o.t.to_f64()),
                k + 1,
            );
        }
        acc.update(m, &s, &o);
        if let Some(tr) = trace.as_mut() {
            if k % tr.decimation as u64 == 0 || k + 1 == m.n_steps {
                record(&mut tr.data, m, &s, &o);
            }
        }
    }
    VariantResult {
        status: Status::Ok,
        metrics: acc.finish(m),
        message: None,
        steps: m.n_steps,
        trace,
    }
}

fn record<T: Real>(data: &mut Vec<f64>, m: &Model<T>, s: &State<T>, o: &StepOut<T>) {
    let mut row = [0.0; N_CHANNELS];
    let f = |x: T| x.to_f64();
    row[Channel::Time as usize] = f(o.t); // time at the start of the step
    row[Channel::X as usize] = f(s.x);
    row[Channel::Y as usize] = f(s.y);
    row[Channel::Heading as usize] = f(s.heading);
    row[Channel::Vx as usize] = f(s.vx);
    row[Channel::Vy as usize] = f(s.vy);
    row[Channel::YawRate as usize] = f(s.yaw_rate);
    row[Channel::Ax as usize] = f(o.ax);
    row[Channel::Ay as usize] = f(o.ay);
    row[Channel::Steer as usize] = f(o.steer);
    row[Channel::Sideslip as usize] = sideslip(s).to_degrees();
    row[Channel::MotorTorque as usize] = f(o.motor_torque);
    row[Channel::MotorSpeed as usize] = f(o.motor_speed);
    row[Channel::ShaftTorque as usize] = f(o.shaft_torque);
    row[Channel::KinX as usize] = f(s.kx);
    row[Channel::KinY as usize] = f(s.ky);
    for i in 0..4 {
        row[Channel::OmegaFl as usize + i] = f(s.omega[i]);
        row[Channel::FxFl as usize + i] = f(o.fx[i]);
        row[Channel::FyFl as usize + i] = f(o.tire[i].fy);
        row[Channel::FzFl as usize + i] = f(o.fz[i]);
        row[Channel::SlipFl as usize + i] = f(o.kappa[i]);
        row[Channel::AlphaFl as usize + i] = f(o.alpha[i]);
        row[Channel::MuFl as usize + i] = f(o.mu[i]);
        row[Channel::GripFl as usize + i] = f(o.tire[i].grip);
        row[Channel::DriveFl as usize + i] = f(o.drive_torque[i]);
    }
    row[Channel::VRef as usize] = f(o.v_ref);
    row[Channel::BrakeTorque as usize] = f(o.brake_torque);
    row[Channel::Soc as usize] = if m.pt.has_battery {
        f(s.pt.soc)
    } else {
        f64::NAN
    };
    row[Channel::BatteryPower as usize] = f(o.pt.p_battery);
    row[Channel::GeneratorPower as usize] = f(o.pt.p_gen);
    row[Channel::EngineSpeed as usize] = f(o.pt.engine_speed);
    row[Channel::EngineOn as usize] = if o.pt.engine_on { 1.0 } else { 0.0 };
    row[Channel::Gear as usize] = o.pt.gear as f64;
    row[Channel::FuelRate as usize] = f(o.pt.fuel_rate) * 1000.0;
    for k in 0..3 {
        row[Channel::CouplingFront as usize + k] = f(o.coupling_torque[k]);
        row[Channel::SlipSpeedFront as usize + k] = f(o.coupling_slip[k]);
        row[Channel::CapLoFront as usize + k] = f(o.coupling_lo[k]);
        row[Channel::CapHiFront as usize + k] = f(o.coupling_hi[k]);
    }
    data.extend_from_slice(&row);
}

/// Body sideslip β = atan2(v_y, v_x) in rad, 0 below 1 m/s.
fn sideslip<T: Real>(s: &State<T>) -> f64 {
    let (vx, vy) = (s.vx.to_f64(), s.vy.to_f64());
    if vx.hypot(vy) > 1.0 {
        vy.atan2(vx)
    } else {
        0.0
    }
}
