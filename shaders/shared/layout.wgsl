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
const ROAD_UNIFORM: u32 = 0u;
const ROAD_SPLIT: u32 = 1u;
const ROAD_TRANSITION: u32 = 2u;
const ROAD_PATCHES: u32 = 3u;
const CYCLE_SEARCH_STEPS: u32 = 16u;
const SOC_TAPER: f32 = 0.05;
const MOTOR_MAP_TORQUE: array<f32, 6> = array<f32, 6>(0.05, 0.1, 0.25, 0.5, 0.75, 1.0);
const MOTOR_MAP_SPEED: array<f32, 7> = array<f32, 7>(0.02, 0.1, 0.25, 0.4, 0.6, 0.8, 1.0);
const OCV_SOC: array<f32, 11> = array<f32, 11>(0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0);
const BSFC_TORQUE: array<f32, 6> = array<f32, 6>(0.05, 0.1, 0.25, 0.5, 0.75, 1.0);
const BSFC_SPEED: array<f32, 7> = array<f32, 7>(0.15, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3);
const OCV_CURVE: array<f32, 11> = array<f32, 11>(0.811, 0.932, 0.959, 0.978, 0.992, 1.005, 1.022, 1.041, 1.062, 1.089, 1.13);
const POWERTRAIN_IDEAL: u32 = 0u;
const POWERTRAIN_ELECTRIC: u32 = 1u;
const POWERTRAIN_SERIES_HYBRID: u32 = 2u;
const POWERTRAIN_COMBUSTION: u32 = 3u;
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
const REDUCTION_PEAK: u32 = 0u;
const REDUCTION_FINAL: u32 = 1u;
const REDUCTION_INTEGRAL: u32 = 2u;
const REDUCTION_TIME_ABOVE: u32 = 3u;
const REDUCTION_FIRST_TIME: u32 = 4u;
const REDUCTION_FLAG: u32 = 5u;
const REDUCTION_MIN: u32 = 6u;
const REDUCTION_COUNT: u32 = 7u;
const FINISH_KEEP: u32 = 0u;
const FINISH_SQRT: u32 = 1u;
const FINISH_SIDESLIP_DEG: u32 = 2u;
const FINISH_PER_100KM: u32 = 3u;
const FINISH_LITRES_PER_100KM: u32 = 4u;
const FINISH_RMS_KMH: u32 = 5u;
const NAN_RULE_ALWAYS: u32 = 0u;
const NAN_RULE_BATTERY: u32 = 1u;
const NAN_RULE_SERIES_HYBRID: u32 = 2u;
const NAN_RULE_ENGINE: u32 = 3u;
const NAN_RULE_DRIVE_CYCLE: u32 = 4u;
const METRIC_REDUCTION: array<u32, 47> = array<u32, 47>(1u, 2u, 4u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 3u, 0u, 5u, 3u, 5u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 0u, 2u, 0u, 2u, 2u, 2u, 1u, 6u, 2u, 2u, 2u, 1u, 2u, 2u, 2u, 2u, 2u, 2u, 2u, 1u, 3u, 7u, 2u);
const METRIC_FINISH: array<u32, 47> = array<u32, 47>(0u, 0u, 0u, 0u, 0u, 0u, 2u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 3u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 4u, 0u, 0u, 5u);
const METRIC_OF: array<u32, 47> = array<u32, 47>(0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 10u, 11u, 12u, 13u, 14u, 15u, 16u, 17u, 18u, 19u, 20u, 21u, 22u, 23u, 24u, 25u, 26u, 27u, 28u, 29u, 30u, 31u, 32u, 33u, 34u, 28u, 36u, 37u, 38u, 39u, 40u, 41u, 42u, 42u, 44u, 45u, 46u);
const METRIC_NAN_RULE: array<u32, 47> = array<u32, 47>(0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 2u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 3u, 3u, 3u, 2u, 4u);
const METRIC_STEP_SCALE: array<f32, 47> = array<f32, 47>(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.777778e-7, 2.777778e-7, 1.0, 1.0, 2.777778e-7, 2.777778e-7, 2.777778e-7, 1.0, 2.777778e-7, 2.777778e-7, 2.777778e-7, 2.777778e-7, 2.777778e-7, 2.777778e-7, 1.0, 1.0, 1.0, 1.0, 1.0);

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
    // Drive cycle: the driver's PI(D) gains and feed-forward factor.
    cycle_kp: f32,
    cycle_ki: f32,
    cycle_kd: f32,
    cycle_ff: f32,
    // What the driver knows of the vehicle for the feed-forward: total mass, ½ρc_xA, rolling force f·m·g·cos α, grade force m·g·sin α, and the rolling-sign speed floor.
    mass: f32,
    drag_k: f32,
    roll_force: f32,
    grade_force: f32,
    v_roll_floor: f32,
}

// Battery, motor map, brakes, engine, genset and gearbox (reference `powertrain::PowertrainModel`).
struct PowertrainModel {
    // POWERTRAIN_* code.
    kind: u32,
    // 1 for the powertrains with a traction battery.
    has_battery: u32,
    // Motor efficiency map (absolute: the relative map times the peak efficiency).
    motor_eff: array<array<f32, 7>, 6>,
    motor_peak_torque: f32,
    motor_max_speed: f32,
    // Battery capacity (A·s).
    capacity_as: f32,
    v_nom: f32,
    r_int: f32,
    p_discharge: f32,
    p_charge: f32,
    eta_coulomb: f32,
    soc0: f32,
    // Accessory load (W; 0 without a battery).
    aux: f32,
    soc_min: f32,
    soc_max: f32,
    // Largest friction-brake torque of all wheels together (N·m).
    brake_max: f32,
    // Friction-brake share of each wheel (sums to 1).
    brake_share: array<f32, 4>,
    regen_fade: f32,
    // Engine: largest power, speed at it, largest and stall speeds, idle speed, inertia, friction torque.
    e_pmax: f32,
    e_wp: f32,
    e_wmax: f32,
    e_stall: f32,
    e_idle: f32,
    e_inertia: f32,
    e_friction: f32,
    // Lowest BSFC (kg/J) and the relative BSFC map.
    bsfc_min: f32,
    bsfc: array<array<f32, 7>, 6>,
    // Idle fuel flow (kg/s) and fuel density (kg/L).
    idle_fuel: f32,
    fuel_density: f32,
    // Genset: electrical power, set speed, efficiency, crank torque, PI gains.
    g_power: f32,
    g_speed: f32,
    g_eff: f32,
    g_crank: f32,
    g_kp: f32,
    g_ki: f32,
    // Gearbox: ratios (0 = unused), gears in use, shift speeds, shortest time in gear, efficiency.
    gears: array<f32, 6>,
    n_gears: u32,
    upshift: f32,
    light_upshift: f32,
    downshift: f32,
    min_gear_time: f32,
    gb_eff: f32,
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
    // Battery, motor map and brakes.
    pt: PowertrainModel,
    // Σ c_i: total wheel torque per unit shaft torque.
    sum_c: f32,
    // Speed below which a friction brake's torque is regularised (rad/s).
    brake_floor: f32,
    // 1 where the maneuver follows a drive cycle.
    drive_cycle: u32,
    // The cycle's samples in the chunk's cycle buffer: first sample and count (set per chunk by the host; 0, 0 without a cycle).
    cycle_offset: u32,
    cycle_len: u32,
}

// Controller states (reference `driver::DriverState`; its `cycle_cursor` is not carried: the device finds the segment by a search of fixed length, see cycle.wgsl).
struct DriverState {
    speed_int: f32,
    yaw_int: f32,
    // Drive cycle: the previous speed error (m/s), and 1 where the last demand saturated (the integral then holds).
    cycle_err_prev: f32,
    saturated: u32,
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
    // Battery state of charge, with its Kahan compensation term.
    soc: f32,
    soc_comp: f32,
    // Generator electrical power of the last step (W, + charging).
    p_gen: f32,
    // Engine speed (rad/s): the genset's, or the combustion engine's.
    engine_speed: f32,
    // Thermostat state (series hybrid): 1 = on.
    engine_on: u32,
    // Integral of the genset's engine-speed error (rad).
    genset_int: f32,
    // Engaged gear, 1-based (combustion).
    gear: u32,
    // Steps since the last shift (the reference's `gear_time` is this times dt; counted exactly, as the time metrics are).
    gear_steps: u32,
    // Kahan compensation terms of the body's velocities, heading and position (an f32 adaptation: see docs/gpu.md).
    vx_comp: f32,
    vy_comp: f32,
    yaw_rate_comp: f32,
    heading_comp: f32,
    x_comp: f32,
    y_comp: f32,
    // The same for the kinematic path.
    kheading_comp: f32,
    kx_comp: f32,
    ky_comp: f32,
}

// Running metric reductions (reference `accumulate::Accumulator`, in f32), kept on the device across dispatches: one slot per metric of `METRICS`, reduced as its row says (shaders/metrics.wgsl).
struct Accumulator {
    // Each metric's reduced value, indexed by the M_* constants.
    m: array<f32, 47>,
    // Kahan compensation of each sum (Integral and TimeAbove metrics; 0 elsewhere).
    comp: array<f32, 47>,
    // Largest |β| seen while v_x ≤ 0 (the peak sideslip's second part).
    peak_beta_backward: f32,
    // tan of the spin-out threshold (f32::MAX at or past 90°).
    tan_spin: f32,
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
    // Always 0: a zero the shader compiler cannot see, which keeps the Kahan compensations from being folded away (real.wgsl `opaque`).
    zero: u32,
    pad1: u32,
}
