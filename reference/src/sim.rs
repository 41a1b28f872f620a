//! The model's data and the run loop: the derived `Model`, the `State`, what
//! a step computed (`StepOut`), and `run`/`simulate` with metrics, divergence
//! detection and traces. The step itself, as its list of stages, is in
//! `step.rs` (docs/model.md §"Step order").

use crate::accumulate::Accumulator;
use crate::config::{Config, ManeuverKind, Powertrain, Vertical};
use crate::driveline::DrivelineModel;
use crate::driver::{DriverModel, DriverState};
use crate::metrics::{Metric, N_METRICS};
use crate::params::{ParamError, Params};
use crate::powertrain::{initial_gear, PowertrainModel, PowertrainOut, PowertrainState};
use crate::real::{Flag, Real};
use crate::road::RoadModel;
pub use crate::step::{
    step, DEMAND_DIVISOR_FLOOR, NEWTON_TOLERANCE, TC_SLIP_RATE_FLOOR, TORQUE_PASSES,
    TORQUE_PASS_TOLERANCE,
};
use crate::tire::{TireAxleModel, TireOut};
use crate::trace::{Channel, Trace, N_CHANNELS};
use crate::G_MPS2;

mod body;

pub use body::BodyGeometry;

crate::model_structs! {
    /// Everything the step reads, in the model's number type: derived once per
    /// variant from [`Params`] and [`Config`].
    pub struct Model<T> => ModelGpu {
        /// Total mass, the traction battery included (kg).
        mass: T,
        /// Yaw moment of inertia (kg·m²).
        yaw_inertia: T,
        /// Distances of the CG to the front and rear axle (m).
        a: T,
        b: T,
        /// Wheelbase a + b (m).
        wheelbase: T,
        /// CG height (m).
        cg_height: T,
        /// Filter factor dt / (τ + dt) of the accelerations that drive the load
        /// transfer (−; 1 = the previous step's).
        transfer_alpha: T,
        /// Static axle loads m g cos α · b/L and m g cos α · a/L (N).
        fz_axle: [T; 2],
        /// Sprung mass m_s = m − 4 m_u (kg).
        sprung_mass: T,
        /// Direct lateral transfer per unit a_y of each axle: its sprung share
        /// through its roll centre plus its unsprung masses at the wheel
        /// centres, m_s,j h_rj + 2 m_u r_0 (kg·m).
        roll_direct: [T; 2],
        /// Roll stiffness (N·m/rad) and damping (N·m·s/rad) of each axle.
        roll_stiffness: [T; 2],
        roll_damping: [T; 2],
        /// m_s h': the roll moment per unit a_y, h' the sprung CG above the roll axis (kg·m).
        roll_arm_mass: T,
        /// Net roll stiffness K_φf + K_φr − m_s g cos α h' (N·m/rad).
        roll_stiffness_net: T,
        /// Roll inertia of the sprung mass about the roll axis (kg·m²).
        roll_inertia: T,
        /// Direct longitudinal transfer per unit specific force: m_s h_p + 4 m_u r_0 (kg·m).
        pitch_direct: T,
        /// Pitch-centre height h_p (m).
        pitch_centre: T,
        /// Height of the drag line above the pitch centre, h_w − h_p (m).
        pitch_drag_arm: T,
        /// Pitch stiffness (N·m/rad) and damping (N·m·s/rad).
        pitch_stiffness: T,
        pitch_damping: T,
        /// m_s h_p': the pitch moment per unit specific force, h_p' the sprung CG above the pitch centre (kg·m).
        pitch_arm_mass: T,
        /// Net pitch stiffness K_θ − m_s g cos α h_p' (N·m/rad).
        pitch_stiffness_net: T,
        /// Pitch inertia of the sprung mass about the pitch axis (kg·m²).
        pitch_inertia: T,
        /// Half tracks, front and rear (m).
        half_track: [T; 2],
        /// Wheel positions relative to the CG in body axes (m).
        wx: [T; 4],
        wy: [T; 4],
        /// ½ ρ c_x A_f (kg/m).
        drag_k: T,
        /// Height of the drag force's line of action (m).
        drag_height: T,
        /// Rolling-resistance coefficient f (−).
        f_roll: T,
        /// sin and cos of the road grade (−).
        sin_grade: T,
        cos_grade: T,
        /// Wheel spin inertia (kg·m²).
        jw: T,
        /// Unloaded tire radius (m).
        r0: T,
        /// Rolling-radius stiffness c_z = a_1 + a_2 p_w (N/m).
        c_z: T,
        /// Tire-force law of the front (0) and rear (1) tires.
        tire: [TireAxleModel<T>; 2],
        /// Exponential tire law (else the magic formula).
        tire_exponential: bool,
        /// Quarter-car vertical dynamics (else static).
        quarter_car: bool,
        /// Static corner loads on level ground (N): the quarter cars' tire loads at z_u = q.
        fz_static: [T; 4],
        /// The quarter cars' heave spring, K_h = 4 k_s (N/m), and damper,
        /// C_h = 4 c_s (N·s/m), between the body and the unsprung masses'
        /// mean height Σ w_i z_u,i, and the weights w_i: the static load shares (−).
        heave_stiffness: T,
        heave_damping: T,
        heave_share: [T; 4],
        /// Unsprung mass of a corner (kg).
        m_unsprung: T,
        /// Tire vertical stiffness (N/m) and damping (N·s/m).
        k_t: T,
        c_t: T,
        /// Motor, differentials and couplings.
        driveline: DrivelineModel<T>,
        /// Surfaces and height profile.
        road: RoadModel<T>,
        /// Maneuver inputs.
        driver: DriverModel<T>,
        /// Time step (s).
        dt: T,
        /// Newton iterations of the wheel-spin update after the linearised one.
        newton_iterations: u32,
        /// Traction-control slip limit (−; 0 = off).
        slip_limit: T,
        /// Rate at which the traction control may restore shaft torque (N·m/s).
        tc_rate: T,
        /// Speed floor of the slip denominators (m/s).
        v_floor: T,
        /// Speed floor of the rolling-resistance sign (m/s).
        v_roll_floor: T,
        /// Initial speed (m/s).
        v0: T,
        /// Target speed of `time_to_speed_s` (m/s).
        v_target: T,
        /// Simulated time n_steps·dt (s).
        duration: T,
        /// Sideslip beyond which the run counts as a spin-out (rad).
        spin_out_sideslip: T,
        /// Grip utilisation above which `time_grip_above_threshold_s` counts (−).
        grip_threshold: T,
        /// Battery, motor map, brakes, engine and gearbox.
        pt: PowertrainModel<T>,
        /// Σ c_i: total wheel torque per unit shaft torque (−).
        sum_c: T,
        /// Speed below which a friction brake's torque is regularised (rad/s).
        brake_floor: T,
        /// Whether the maneuver follows a drive cycle.
        drive_cycle: bool,
    }
    cpu {
        /// Steps to integrate.
        n_steps: u64,
    }
    gpu {
        /// Steps to integrate (the CPU's u64, checked to fit by the host).
        n_steps: u32,
        /// The drive cycle's samples in the chunk's cycle buffer: first
        /// sample and count (set per chunk by the host; 0, 0 without a cycle).
        cycle_offset: u32,
        cycle_len: u32,
    }

    /// The integrated state of one variant.
    pub struct State<T> => StateGpu {
        /// Body-frame velocities of the CG (m/s) and yaw rate (rad/s).
        vx: T,
        vy: T,
        yaw_rate: T,
        /// Global pose of the CG: position (m) and heading (rad).
        x: T,
        y: T,
        heading: T,
        /// sin and cos of the heading (−; carried so each step evaluates them once).
        sin_heading: T,
        cos_heading: T,
        /// Kinematic (no-slip) path, UAB (37)–(39): position (m), heading (rad).
        kx: T,
        ky: T,
        kheading: T,
        /// Wheel spins (rad/s).
        omega: [T; 4],
        /// Slip angles the tires feel, lagging the kinematic ones by the
        /// lateral relaxation length (rad).
        alpha_lag: [T; 4],
        /// Time derivatives of v_x, v_y (m/s²) and ω_z (rad/s²) in the previous
        /// step: the predictor of the end-of-step wheel-centre speeds used in the slips.
        dvx: T,
        dvy: T,
        dyaw: T,
        /// CG accelerations in body axes of the previous step, low-passed over
        /// `vehicle.load_transfer_lag_s` (m/s²): what drives the load transfer.
        ax: T,
        ay: T,
        /// Body roll φ (rad; ISO 8855, > 0 right side down) and its rate (rad/s).
        roll: T,
        roll_rate: T,
        /// Body pitch θ (rad; ISO 8855, > 0 nose down) and its rate (rad/s).
        pitch: T,
        pitch_rate: T,
        /// Quarter cars: body heave z (m, up, from static) and its rate (m/s);
        /// each unsprung mass's height z_u (m, from static) and its rate (m/s).
        heave: T,
        heave_rate: T,
        zu: [T; 4],
        vzu: [T; 4],
        /// The driver's controller states.
        drv: DriverState<T>,
        /// Motor shaft speed (rad/s) and the driveline's twist referred to the
        /// motor shaft, ∫(ω_m − Σ c_i ω_i) dt (rad): states where the driveline
        /// is compliant; rigid, Σ c_i ω_i and 0.
        motor_speed: T,
        shaft_twist: T,
        /// Shaft torque the traction control allowed in the previous step (N·m).
        tc_torque: T,
        /// Which friction couplings were stuck at the end of the previous step (the
        /// warm start of the active-set solve).
        stick: [Flag<T>; 3],
        /// Active-clutch capacity at each place (the hydraulic lag's state), N·m.
        clutch_cap: [T; 3],
        /// Input torque of each differential in the previous step (N·m), for the
        /// torque-sensing and ramp capacities.
        diff_input: [T; 3],
        /// The same one step earlier (N·m; for the extrapolated prediction).
        diff_input_prev: [T; 3],
        /// SOC, engine, gear.
        pt: PowertrainState<T>,
    }
    cpu {
        /// Step counter.
        k: u64,
    }
    gpu {
        /// Step counter.
        k: u32,
        /// STATUS_RUNNING, STATUS_OK or STATUS_DIVERGED.
        status: u32,
        /// Kahan compensation terms of the body's velocities (m/s, rad/s),
        /// heading (rad) and position (m): an f32 adaptation, docs/gpu.md.
        vx_comp: f32,
        vy_comp: f32,
        yaw_rate_comp: f32,
        heading_comp: f32,
        x_comp: f32,
        y_comp: f32,
        /// The same for the kinematic path.
        kheading_comp: f32,
        kx_comp: f32,
        ky_comp: f32,
    }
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
        let body = BodyGeometry::new(p, mass)?;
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
            fz_axle: [
                mass * g * p.road.grade_rad.cos() * v.cg_to_rear_m / l,
                mass * g * p.road.grade_rad.cos() * v.cg_to_front_m / l,
            ]
            .map(t),
            sprung_mass: t(body.sprung_mass),
            roll_direct: body.roll_direct.map(t),
            roll_stiffness: [
                p.body.roll_stiffness_front_nmprad,
                p.body.roll_stiffness_rear_nmprad,
            ]
            .map(t),
            roll_damping: [
                p.body.roll_damping_front_nmsprad,
                p.body.roll_damping_rear_nmsprad,
            ]
            .map(t),
            roll_arm_mass: t(body.roll_arm_mass),
            roll_stiffness_net: t(body.roll_stiffness_net),
            roll_inertia: t(body.roll_inertia),
            pitch_direct: t(body.pitch_direct),
            pitch_centre: t(p.body.pitch_centre_height_m),
            pitch_drag_arm: t(v.drag_height_m - p.body.pitch_centre_height_m),
            pitch_stiffness: t(p.body.pitch_stiffness_nmprad),
            pitch_damping: t(p.body.pitch_damping_nmsprad),
            pitch_arm_mass: t(body.pitch_arm_mass),
            pitch_stiffness_net: t(body.pitch_stiffness_net),
            pitch_inertia: t(body.pitch_inertia),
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
            tire: [0, 1].map(|k| TireAxleModel::new(&p.tire_axle(k))),
            tire_exponential: cfg.tire_model == crate::config::TireModel::Exponential,
            quarter_car: cfg.vertical == Vertical::QuarterCar,
            fz_static: fz_static.map(t),
            heave_stiffness: t(4.0 * s.spring_npm),
            heave_damping: t(4.0 * s.damper_nspm),
            heave_share: fz_static.map(|f| t(f / (mass * g))),
            m_unsprung: t(s.unsprung_mass_kg),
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
                lane_preview: t(m.lane_preview_m),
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
            alpha_lag: [zero; 4],
            dvx: zero,
            dvy: zero,
            dyaw: zero,
            ax: zero,
            ay: zero,
            roll: zero,
            roll_rate: zero,
            pitch: m.initial_pitch(),
            pitch_rate: zero,
            heave: zero,
            heave_rate: zero,
            zu: [zero; 4],
            vzu: [zero; 4],
            motor_speed: m.driveline.motor_speed(&omega),
            shaft_twist: zero,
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

crate::local_struct! {
    /// What one step computed (the forces of the state it started from).
    pub struct StepOut<T> {
        /// Time at the start of the step (s).
        t: T,
        /// Average road-wheel steer angle δ (rad).
        steer: T,
        /// Tire forces of each wheel.
        tire: [TireOut<T>; 4],
        /// Longitudinal tire force applied to wheel and body alike: the linearised
        /// end-of-step value of the implicit update (N).
        fx: [T; 4],
        /// Normal loads (N).
        fz: [T; 4],
        /// Longitudinal slips κ (−) and slip angles α (rad).
        kappa: [T; 4],
        alpha: [T; 4],
        /// Peak friction coefficient under each wheel at its load (−).
        mu: [T; 4],
        /// Motor torque (N·m), shaft torque into the driveline (N·m), motor
        /// (or engine) speed (rad/s).
        motor_torque: T,
        shaft_torque: T,
        motor_speed: T,
        /// Driveline torque delivered to each wheel, recovered from its spin equation (N·m).
        drive_torque: [T; 4],
        /// Coupling torque at each differential (front, center, rear), N·m.
        coupling_torque: [T; 3],
        /// Output speed difference of each differential at the end of the step, rad/s.
        coupling_slip: [T; 3],
        /// Capacity bounds [lo, hi] of each friction coupling this step, N·m.
        coupling_lo: [T; 3],
        coupling_hi: [T; 3],
        /// CG accelerations in body axes (m/s²) and yaw acceleration (rad/s²).
        ax: T,
        ay: T,
        yaw_accel: T,
        /// Whether a wheel left the ground.
        lifted: Flag<T>,
        /// Drive cycle: the schedule's speed (m/s).
        v_ref: T,
        /// Friction-brake torque demanded of all wheels together (N·m).
        brake_torque: T,
        /// Energy flows of the step (W): gear loss between prime mover and
        /// driveline, tire slip (longitudinal and lateral), rolling resistance,
        /// drag, grade.
        p_gear_loss: T,
        p_tire_slip: T,
        p_rolling: T,
        p_drag: T,
        p_grade: T,
        /// What the powertrain did.
        pt: PowertrainOut<T>,
    }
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
    pub(crate) fn failed(status: Status, message: String, steps: u64) -> Self {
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

/// States leaving these bounds are reported as divergence: body speed (m/s)
/// and wheel spin (rad/s).
pub const MAX_SPEED_MPS: f64 = 200.0;
pub const MAX_WHEEL_SPEED_RADPS: f64 = 5000.0;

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

/// Append one trace row: the channels of `CHANNELS` after a step.
pub(crate) fn record<T: Real>(data: &mut Vec<f64>, m: &Model<T>, s: &State<T>, o: &StepOut<T>) {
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
    row[Channel::Roll as usize] = f(s.roll);
    row[Channel::RollRate as usize] = f(s.roll_rate);
    row[Channel::Pitch as usize] = f(s.pitch);
    row[Channel::PitchRate as usize] = f(s.pitch_rate);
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
