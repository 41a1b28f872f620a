// GENERATED from host/src/gpu/layout.rs: do not edit. Regenerate with
// DIFFSWEEP_BLESS=1 cargo test --release --test gpu_layout
// (tests/gpu_layout.rs checks that this file is current and that naga
// lays every member out where Rust does).

const WORKGROUP_SIZE: u32 = 64u;
const MAX_PATCHES: u32 = 8u;
const N_METRICS: u32 = 47u;
const STATUS_RUNNING: u32 = 0u;
const STATUS_OK: u32 = 1u;
const STATUS_DIVERGED: u32 = 2u;
const NO_STEP: u32 = 4294967295u;
const MAX_SPEED_MPS: f32 = 200.0;
const MAX_WHEEL_SPEED_RADPS: f32 = 5000.0;
const G_MPS2: f32 = 9.81;
const FZ_FLOOR_N: f32 = 1.0;
const COUPLING_NONE: u32 = 0u;
const COUPLING_LOCKED: u32 = 1u;
const COUPLING_VISCOUS: u32 = 2u;
const COUPLING_TORSEN: u32 = 3u;
const COUPLING_CLUTCH: u32 = 4u;
const COUPLING_ACTIVE: u32 = 5u;
const LOCKED_CAPACITY_NM: f32 = 1000000000000.0;
const VISCOUS_SPEED_FLOOR_RADPS: f32 = 0.05;
const ACTIVE_SET_ITERATIONS: u32 = 8u;
const TORQUE_PASSES: u32 = 6u;
const NEWTON_TOLERANCE: f32 = 1e-6;
const KWH_PER_J: f32 = 2.777778e-7;
const ROAD_UNIFORM: u32 = 0u;
const ROAD_SPLIT: u32 = 1u;
const ROAD_TRANSITION: u32 = 2u;
const ROAD_PATCHES: u32 = 3u;
const MANEUVER_LAUNCH: u32 = 0u;
const MANEUVER_COAST_DOWN: u32 = 1u;
const MANEUVER_STEADY_TURN: u32 = 2u;
const MANEUVER_FISHHOOK: u32 = 3u;
const MANEUVER_STEP_STEER: u32 = 4u;
const MANEUVER_DOUBLE_STEP_STEER: u32 = 5u;
const MANEUVER_RAMP_STEER: u32 = 6u;
const MANEUVER_SINE_DWELL: u32 = 7u;
const MANEUVER_DRIVE_CYCLE: u32 = 8u;
const SPEED_CONTROL_HOLD: u32 = 0u;
const SPEED_CONTROL_THROTTLE: u32 = 1u;
const SPEED_CONTROL_RELEASE: u32 = 2u;
const M_FINAL_SPEED_MPS: u32 = 0u;
const M_DISTANCE_M: u32 = 1u;
const M_TIME_TO_SPEED_S: u32 = 2u;
const M_AVG_ACCEL_MPS2: u32 = 3u;
const M_PEAK_LONG_ACCEL_MPS2: u32 = 4u;
const M_PEAK_TRACTION_N: u32 = 5u;
const M_PEAK_SIDESLIP_DEG: u32 = 6u;
const M_PEAK_YAW_RATE_RADPS: u32 = 7u;
const M_PEAK_YAW_ACCEL_RADPS2: u32 = 8u;
const M_PEAK_LAT_ACCEL_MPS2: u32 = 9u;
const M_PEAK_GRIP_UTILIZATION: u32 = 10u;
const M_TIME_GRIP_ABOVE_THRESHOLD_S: u32 = 11u;
const M_PEAK_WHEEL_SLIP: u32 = 12u;
const M_LIFT_OFF: u32 = 13u;
const M_LIFT_OFF_TIME_S: u32 = 14u;
const M_SPIN_OUT: u32 = 15u;
const M_MAX_PATH_DEVIATION_M: u32 = 16u;
const M_FINAL_PATH_DEVIATION_M: u32 = 17u;
const M_FINAL_X_M: u32 = 18u;
const M_FINAL_Y_M: u32 = 19u;
const M_FINAL_HEADING_RAD: u32 = 20u;
const M_FINAL_YAW_RATE_RADPS: u32 = 21u;
const M_FINAL_STEER_RAD: u32 = 22u;
const M_FINAL_LAT_ACCEL_MPS2: u32 = 23u;
const M_PEAK_STEER_RAD: u32 = 24u;
const M_MOTOR_WORK_J: u32 = 25u;
const M_PEAK_MOTOR_POWER_W: u32 = 26u;
const M_COUPLING_DISSIPATION_J: u32 = 27u;
const M_BATTERY_ENERGY_KWH: u32 = 28u;
const M_BATTERY_LOSS_KWH: u32 = 29u;
const M_FINAL_SOC: u32 = 30u;
const M_MIN_SOC: u32 = 31u;
const M_REGEN_ENERGY_KWH: u32 = 32u;
const M_MOTOR_LOSS_KWH: u32 = 33u;
const M_GENERATOR_ENERGY_KWH: u32 = 34u;
const M_ELECTRIC_KWH_PER_100KM: u32 = 35u;
const M_BRAKE_ENERGY_KWH: u32 = 36u;
const M_GEAR_LOSS_KWH: u32 = 37u;
const M_TIRE_SLIP_ENERGY_KWH: u32 = 38u;
const M_ROLLING_ENERGY_KWH: u32 = 39u;
const M_DRAG_ENERGY_KWH: u32 = 40u;
const M_GRADE_ENERGY_KWH: u32 = 41u;
const M_FUEL_USED_KG: u32 = 42u;
const M_FUEL_L_PER_100KM: u32 = 43u;
const M_ENGINE_ON_TIME_S: u32 = 44u;
const M_ENGINE_STARTS: u32 = 45u;
const M_RMS_SPEED_ERROR_KMH: u32 = 46u;

// Magic-formula coefficients of one surface (reference `road::SurfaceCoef`).
struct SurfaceCoef32 {
    // Stiffness factor B.
    b: f32,
    // Shape factor C.
    c: f32,
    // Peak factor D (peak friction coefficient).
    d: f32,
    // Curvature factor E.
    e: f32,
}

// The driveline (reference `driveline::DrivelineModel`).
struct DrivelineModel {
    // Kinematic coefficients: ω_m = Σ c_i ω_i; wheel i receives c_i·T_shaft.
    c: array<f32, 4>,
    // Motor inertia J_m (kg·m²).
    jm: f32,
    // Gearing efficiency η_tr.
    eta: f32,
    // Peak motor torque (N·m).
    peak_torque: f32,
    // Peak motor power (W).
    peak_power: f32,
    // Maximum motor speed (rad/s).
    max_speed: f32,
    // Final drives front and rear (for the center's input torque).
    final_front: f32,
    final_rear: f32,
    // 1 where any place has a coupling element (reference `has_couplings`).
    has_couplings: u32,
    // 1 where a capacity depends on the input torque (reference `torque_dependent`).
    torque_dependent: u32,
    // COUPLING_* code of the element at each place (front, center, rear).
    coupling_kind: array<u32, 3>,
    // Δω = gᵀ ω of each place's outputs (reference `CouplingModel::g`).
    coupling_g: array<array<f32, 4>, 3>,
    // The rest of `CouplingModel`, per place: viscous law C and n, torque-sensing bound factors k_a and k_b, clutch preload and ramp, active-clutch gain, lag and limit.
    visc_c: array<f32, 3>,
    visc_n: array<f32, 3>,
    bias_ka: array<f32, 3>,
    bias_kb: array<f32, 3>,
    preload: array<f32, 3>,
    ramp: array<f32, 3>,
    active_gain: array<f32, 3>,
    active_lag: array<f32, 3>,
    active_max: array<f32, 3>,
}

// The road (reference `road::RoadModel`).
struct RoadModel {
    // ROAD_UNIFORM, ROAD_SPLIT, ROAD_TRANSITION or ROAD_PATCHES.
    kind: u32,
    // Number of patches in use (≤ MAX_PATCHES).
    n_patches: u32,
    // Uniform: [s, s]; split: [left, right]; transition: [first, then]; patches: [base, base].
    surf: array<SurfaceCoef32, 2>,
    // Patch rectangles [x_min, x_max, y_min, y_max] (m).
    patch_rect: array<array<f32, 4>, 8>,
    // Surface inside each patch.
    patch_surf: array<SurfaceCoef32, 8>,
    mu_scale_left: f32,
    mu_scale_right: f32,
    split_y: f32,
    transition_x: f32,
    wave_amplitude: f32,
    // 2π / wavelength (rad/m).
    wave_number: f32,
}

// Maneuver inputs (reference `driver::DriverModel`).
struct DriverModel {
    // MANEUVER_* code.
    kind: u32,
    // SPEED_CONTROL_* code.
    speed_control: u32,
    v_hold: f32,
    throttle: f32,
    pedal_rise: f32,
    amplitude: f32,
    rate: f32,
    t0: f32,
    dwell: f32,
    freq: f32,
    radius: f32,
    speed_kp: f32,
    speed_ki: f32,
    yaw_kp: f32,
    yaw_ki: f32,
    wheelbase: f32,
}

// Everything the step reads (reference `sim::Model<f32>`), one per variant.
struct Model {
    mass: f32,
    yaw_inertia: f32,
    a: f32,
    b: f32,
    wheelbase: f32,
    cg_height: f32,
    transfer_alpha: f32,
    half_track: array<f32, 2>,
    wx: array<f32, 4>,
    wy: array<f32, 4>,
    drag_k: f32,
    drag_height: f32,
    f_roll: f32,
    sin_grade: f32,
    cos_grade: f32,
    jw: f32,
    r0: f32,
    c_z: f32,
    c_alpha: f32,
    exp_shape: f32,
    // 1 = exponential tire law, 0 = magic formula.
    tire_exponential: u32,
    // 1 = quarter-car vertical dynamics, 0 = static.
    quarter_car: u32,
    fz_static: array<f32, 4>,
    m_sprung: array<f32, 4>,
    m_unsprung: f32,
    k_s: f32,
    c_s: f32,
    k_t: f32,
    c_t: f32,
    driveline: DrivelineModel,
    road: RoadModel,
    driver: DriverModel,
    dt: f32,
    // Steps to integrate (the reference's u64, checked to fit on the host).
    n_steps: u32,
    newton_iterations: u32,
    slip_limit: f32,
    tc_rate: f32,
    v_floor: f32,
    v_roll_floor: f32,
    v0: f32,
    v_target: f32,
    duration: f32,
    spin_out_sideslip: f32,
    grip_threshold: f32,
}

// Controller states (reference `driver::DriverState`).
struct DriverState {
    speed_int: f32,
    yaw_int: f32,
}

// The integrated state of one variant (reference `sim::State<f32>`), kept on the device across dispatches.
struct State {
    // Step counter.
    k: u32,
    // STATUS_RUNNING, STATUS_OK or STATUS_DIVERGED.
    status: u32,
    vx: f32,
    vy: f32,
    yaw_rate: f32,
    x: f32,
    y: f32,
    heading: f32,
    sin_heading: f32,
    cos_heading: f32,
    kx: f32,
    ky: f32,
    kheading: f32,
    omega: array<f32, 4>,
    dvx: f32,
    dvy: f32,
    dyaw: f32,
    ax: f32,
    ay: f32,
    zs: array<f32, 4>,
    vzs: array<f32, 4>,
    zu: array<f32, 4>,
    vzu: array<f32, 4>,
    drv: DriverState,
    tc_torque: f32,
    // 1 where the friction coupling at that place was stuck at the end of the previous step (the warm start of the active-set solve).
    stick: array<u32, 3>,
    // Active-clutch capacity at each place (the hydraulic lag's state), N·m.
    clutch_cap: array<f32, 3>,
    // Input torque of each differential in the previous step (N·m).
    diff_input: array<f32, 3>,
    // The same one step earlier (for the extrapolated prediction).
    diff_input_prev: array<f32, 3>,
}

// Running metric reductions (reference `sim::Accumulator`), kept on the device across dispatches. Differences from the reference, for f32: the integrals carry a Kahan compensation term, and the time metrics are exact step counts converted at the end. Only the ideal powertrain and the maneuvers other than `drive_cycle` run on the device, so the battery, engine and speed-tracking metrics are NaN (written at the end) and the brake energy is 0 (no brake demand).
struct Accumulator {
    // Indexed by the M_* constants, as the reference's `m`.
    m: array<f32, 47>,
    // Kahan compensation of M_DISTANCE_M, M_MOTOR_WORK_J and M_COUPLING_DISSIPATION_J.
    distance_comp: f32,
    work_comp: f32,
    dissipation_comp: f32,
    // Kahan compensation of the energy integrals M_GEAR_LOSS_KWH, M_TIRE_SLIP_ENERGY_KWH, M_ROLLING_ENERGY_KWH, M_DRAG_ENERGY_KWH and M_GRADE_ENERGY_KWH.
    gear_loss_comp: f32,
    tire_slip_comp: f32,
    rolling_comp: f32,
    drag_comp: f32,
    grade_comp: f32,
    // Step at whose end the speed first reached the target (NO_STEP: never).
    time_to_speed_step: u32,
    // Steps with grip above the threshold, and with a lifted wheel.
    grip_steps: u32,
    lift_steps: u32,
    // Largest |v_y|/v_x seen while v_x > 0 and faster than 1 m/s.
    peak_slip_ratio: f32,
    // Largest |β| seen while v_x ≤ 0.
    peak_beta_backward: f32,
    // tan of the spin-out threshold (f32::MAX at or past 90°).
    tan_spin: f32,
    peak_dev2: f32,
    // Steer and lateral acceleration of the last step (for the Final metrics).
    last_steer: f32,
    last_ay: f32,
}

// What comes back per variant.
struct Outcome {
    // STATUS_OK or STATUS_DIVERGED when finished; STATUS_RUNNING otherwise.
    status: u32,
    // Steps integrated.
    steps: u32,
    // METRICS order; NaN where the reference gives NaN.
    metrics: array<f32, 47>,
}

// Per-dispatch parameters (uniform buffer; four u32 keep it 16 bytes).
struct Dispatch {
    // Variants in this chunk.
    count: u32,
    // Steps each unfinished variant advances in this dispatch.
    steps: u32,
    pad0: u32,
    pad1: u32,
}
