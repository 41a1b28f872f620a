// GENERATED from the reference's model_structs! declarations and
// constants by host/src/gpu/layout.rs: do not edit. Regenerate with
// DIFFSWEEP_BLESS=1 cargo test --release --test gpu_layout
// (tests/gpu_layout.rs checks that this file is current and that naga
// lays every member out where Rust does).

const WORKGROUP_SIZE: u32 = 64u;
const MAX_PATCHES: u32 = 8u;
const ROUGH_BANDS: u32 = 8u;
const N_METRICS: u32 = 47u;
const STATUS_RUNNING: u32 = 0u;
const STATUS_OK: u32 = 1u;
const STATUS_DIVERGED: u32 = 2u;
const CYCLE_SEARCH_STEPS: u32 = 16u;
const MAX_SPEED_MPS: f32 = 200.0;
const MAX_WHEEL_SPEED_RADPS: f32 = 5000.0;
const G_MPS2: f32 = 9.81;
const TWO_PI: f32 = 6.2831855;
const DEG_PER_RAD: f32 = 57.29578;
const FZ_FLOOR_N: f32 = 1.0;
const SMOOTHING_TIME_S: f32 = 0.05;
const LOCKED_CAPACITY_NM: f32 = 1000000000000.0;
const VISCOUS_SPEED_FLOOR_RADPS: f32 = 0.05;
const ACTIVE_SET_ITERATIONS: u32 = 8u;
const TORQUE_PASSES: u32 = 6u;
const NEWTON_TOLERANCE: f32 = 1e-6;
const SOC_TAPER: f32 = 0.05;
const ENGINE_TAPER: f32 = 0.05;
const TORQUE_SCALE_FLOOR_NM: f32 = 1e-9;
const ELECTRIC_SPEED_FLOOR_RADPS: f32 = 0.001;
const R_INT_FLOOR_OHM: f32 = 1e-9;
const MATCHED_POWER_SHARE: f32 = 0.95;
const ENGINE_TORQUE_FLOOR_NM: f32 = 1e-6;
const ENGINE_FRICTION_SPEED_RADPS: f32 = 10.0;
const MU_FZ_FLOOR_N: f32 = 1e-9;
const MU_FLOOR: f32 = 1e-6;
const TANH_ARG_LIMIT: f32 = 60.0;
const MU_LOAD_FLOOR: f32 = 0.05;
const RELAX_EXP_LIMIT: f32 = 60.0;
const R_BX1: f32 = 13.0;
const R_BX2: f32 = 10.0;
const R_BY1: f32 = 10.6;
const R_BY2: f32 = 7.8;
const SINE_DWELL_SECOND_PEAK: f32 = 0.75;
const PEDAL_RISE_FLOOR_S: f32 = 1e-9;
const LANE_PREVIEW_FLOOR_M: f32 = 0.001;
const LANE_HOLD_STEER_LIMIT_RAD: f32 = 0.7;
const MOTOR_SPEED_FLOOR_RADPS: f32 = 1e-6;
const MOTOR_TAPER: f32 = 0.05;
const TC_SLIP_RATE_FLOOR: f32 = 1e-12;
const TORQUE_PASS_TOLERANCE: f32 = 1e-7;
const DEMAND_DIVISOR_FLOOR: f32 = 1e-6;
const MOTOR_MAP_TORQUE: array<f32, 6> = array<f32, 6>(0.05, 0.1, 0.25, 0.5, 0.75, 1.0);
const MOTOR_MAP_SPEED: array<f32, 7> = array<f32, 7>(0.02, 0.1, 0.25, 0.4, 0.6, 0.8, 1.0);
const OCV_SOC: array<f32, 11> = array<f32, 11>(0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0);
const OCV_CURVE: array<f32, 11> = array<f32, 11>(0.811, 0.932, 0.959, 0.978, 0.992, 1.005, 1.022, 1.041, 1.062, 1.089, 1.13);
const BSFC_TORQUE: array<f32, 6> = array<f32, 6>(0.05, 0.1, 0.25, 0.5, 0.75, 1.0);
const BSFC_SPEED: array<f32, 7> = array<f32, 7>(0.15, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3);
const COUPLING_OPEN: u32 = 0u;
const COUPLING_LOCKED: u32 = 1u;
const COUPLING_VISCOUS: u32 = 2u;
const COUPLING_TORSEN: u32 = 3u;
const COUPLING_CLUTCH_LSD: u32 = 4u;
const COUPLING_ACTIVE: u32 = 5u;
const ROAD_UNIFORM: u32 = 0u;
const ROAD_SPLIT: u32 = 1u;
const ROAD_TRANSITION: u32 = 2u;
const ROAD_PATCHES: u32 = 3u;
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
const REDUCTION_SMOOTHED_PEAK: u32 = 8u;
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
const METRIC_REDUCTION: array<u32, 47> = array<u32, 47>(1u, 2u, 4u, 1u, 0u, 8u, 0u, 0u, 0u, 0u, 0u, 3u, 0u, 5u, 3u, 5u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 0u, 2u, 0u, 2u, 2u, 2u, 1u, 6u, 2u, 2u, 2u, 1u, 2u, 2u, 2u, 2u, 2u, 2u, 2u, 1u, 3u, 7u, 2u);
const METRIC_FINISH: array<u32, 47> = array<u32, 47>(0u, 0u, 0u, 0u, 0u, 0u, 2u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 3u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 4u, 0u, 0u, 5u);
const METRIC_OF: array<u32, 47> = array<u32, 47>(0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 10u, 11u, 12u, 13u, 14u, 15u, 16u, 17u, 18u, 19u, 20u, 21u, 22u, 23u, 24u, 25u, 26u, 27u, 28u, 29u, 30u, 31u, 32u, 33u, 34u, 28u, 36u, 37u, 38u, 39u, 40u, 41u, 42u, 42u, 44u, 45u, 46u);
const METRIC_NAN_RULE: array<u32, 47> = array<u32, 47>(0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 2u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 3u, 3u, 3u, 2u, 4u);
const ROW_FINAL_SPEED_MPS: MetricRow = MetricRow(0u, 1u, 1.0);
const ROW_DISTANCE_M: MetricRow = MetricRow(1u, 2u, 1.0);
const ROW_TIME_TO_SPEED_S: MetricRow = MetricRow(2u, 4u, 1.0);
const ROW_AVG_ACCEL_MPS2: MetricRow = MetricRow(3u, 1u, 1.0);
const ROW_PEAK_LONG_ACCEL_MPS2: MetricRow = MetricRow(4u, 0u, 1.0);
const ROW_PEAK_TRACTION_N: MetricRow = MetricRow(5u, 8u, 1.0);
const ROW_PEAK_SIDESLIP_DEG: MetricRow = MetricRow(6u, 0u, 1.0);
const ROW_PEAK_YAW_RATE_RADPS: MetricRow = MetricRow(7u, 0u, 1.0);
const ROW_PEAK_YAW_ACCEL_RADPS2: MetricRow = MetricRow(8u, 0u, 1.0);
const ROW_PEAK_LAT_ACCEL_MPS2: MetricRow = MetricRow(9u, 0u, 1.0);
const ROW_PEAK_GRIP_UTILIZATION: MetricRow = MetricRow(10u, 0u, 1.0);
const ROW_TIME_GRIP_ABOVE_THRESHOLD_S: MetricRow = MetricRow(11u, 3u, 1.0);
const ROW_PEAK_WHEEL_SLIP: MetricRow = MetricRow(12u, 0u, 1.0);
const ROW_LIFT_OFF: MetricRow = MetricRow(13u, 5u, 1.0);
const ROW_LIFT_OFF_TIME_S: MetricRow = MetricRow(14u, 3u, 1.0);
const ROW_SPIN_OUT: MetricRow = MetricRow(15u, 5u, 1.0);
const ROW_MAX_PATH_DEVIATION_M: MetricRow = MetricRow(16u, 0u, 1.0);
const ROW_FINAL_PATH_DEVIATION_M: MetricRow = MetricRow(17u, 1u, 1.0);
const ROW_FINAL_X_M: MetricRow = MetricRow(18u, 1u, 1.0);
const ROW_FINAL_Y_M: MetricRow = MetricRow(19u, 1u, 1.0);
const ROW_FINAL_HEADING_RAD: MetricRow = MetricRow(20u, 1u, 1.0);
const ROW_FINAL_YAW_RATE_RADPS: MetricRow = MetricRow(21u, 1u, 1.0);
const ROW_FINAL_STEER_RAD: MetricRow = MetricRow(22u, 1u, 1.0);
const ROW_FINAL_LAT_ACCEL_MPS2: MetricRow = MetricRow(23u, 1u, 1.0);
const ROW_PEAK_STEER_RAD: MetricRow = MetricRow(24u, 0u, 1.0);
const ROW_MOTOR_WORK_J: MetricRow = MetricRow(25u, 2u, 1.0);
const ROW_PEAK_MOTOR_POWER_W: MetricRow = MetricRow(26u, 0u, 1.0);
const ROW_COUPLING_DISSIPATION_J: MetricRow = MetricRow(27u, 2u, 1.0);
const ROW_BATTERY_ENERGY_KWH: MetricRow = MetricRow(28u, 2u, 2.777778e-7);
const ROW_BATTERY_LOSS_KWH: MetricRow = MetricRow(29u, 2u, 2.777778e-7);
const ROW_FINAL_SOC: MetricRow = MetricRow(30u, 1u, 1.0);
const ROW_MIN_SOC: MetricRow = MetricRow(31u, 6u, 1.0);
const ROW_REGEN_ENERGY_KWH: MetricRow = MetricRow(32u, 2u, 2.777778e-7);
const ROW_MOTOR_LOSS_KWH: MetricRow = MetricRow(33u, 2u, 2.777778e-7);
const ROW_GENERATOR_ENERGY_KWH: MetricRow = MetricRow(34u, 2u, 2.777778e-7);
const ROW_ELECTRIC_KWH_PER_100KM: MetricRow = MetricRow(35u, 1u, 1.0);
const ROW_BRAKE_ENERGY_KWH: MetricRow = MetricRow(36u, 2u, 2.777778e-7);
const ROW_GEAR_LOSS_KWH: MetricRow = MetricRow(37u, 2u, 2.777778e-7);
const ROW_TIRE_SLIP_ENERGY_KWH: MetricRow = MetricRow(38u, 2u, 2.777778e-7);
const ROW_ROLLING_ENERGY_KWH: MetricRow = MetricRow(39u, 2u, 2.777778e-7);
const ROW_DRAG_ENERGY_KWH: MetricRow = MetricRow(40u, 2u, 2.777778e-7);
const ROW_GRADE_ENERGY_KWH: MetricRow = MetricRow(41u, 2u, 2.777778e-7);
const ROW_FUEL_USED_KG: MetricRow = MetricRow(42u, 2u, 1.0);
const ROW_FUEL_L_PER_100KM: MetricRow = MetricRow(43u, 1u, 1.0);
const ROW_ENGINE_ON_TIME_S: MetricRow = MetricRow(44u, 3u, 1.0);
const ROW_ENGINE_STARTS: MetricRow = MetricRow(45u, 7u, 1.0);
const ROW_RMS_SPEED_ERROR_KMH: MetricRow = MetricRow(46u, 2u, 1.0);

// Magic-formula coefficients of one surface (dimensionless): the
// longitudinal set of seed 002 Table 2 and the lateral shape (docs/model.md §4).
struct SurfaceCoef {
    b: f32, // Stiffness factor B (−).
    c: f32, // Shape factor C (−).
    d: f32, // Peak factor D: the peak friction coefficient μ_p at the nominal load (−).
    e: f32, // Curvature factor E (−).
    cy: f32, // Lateral shape factor C_y (−).
    ey: f32, // Lateral curvature factor E_y (−).
    ky_scale: f32, // Factor on the tire's dry cornering stiffness on this surface (−).
}

// The tire-force law of one axle's tires, derived from its `tire.front.*`
// or `tire.rear.*` set (docs/model.md §4).
struct TireAxleModel {
    ky_peak: f32, // c₁ F_z0: the largest cornering stiffness over loads, on dry road (N/rad).
    ky_load_inv: f32, // 1/(c₂ F_z0): K_y = ky_peak sin(2 atan(F_z ky_load_inv)) (1/N).
    fz0_inv: f32, // 1/F_z0, for dfz = F_z/F_z0 − 1 (1/N).
    mu_load: f32, // p_D2 in μ = D (1 + p_D2 dfz) (−).
    relax_rate: f32, // 1/σ, the inverse relaxation length (1/m; 1e9 for σ = 0, no lag).
    exp_shape: f32, // Shape A of the exponential law (−).
}

// The coupling element across the outputs of one differential.
struct CouplingModel {
    kind: u32, // The differential's kind (COUPLING_* on the device; `Open`: no element).
    g: array<f32, 4>, // Δω = gᵀ ω: speed of output a minus speed of output b (rad/s), at the differential's outputs (before the final drives for the center); g is dimensionless.
    visc_c: f32, // Viscous law T = C sgn(Δω)|Δω|ⁿ: C (N·m·(s/rad)ⁿ) and n (−).
    visc_n: f32,
    bias_ka: f32, // Torque-sensing bound factors: T ∈ [−k_a|T_in|, k_b|T_in|] (−; derived from u and TBR).
    bias_kb: f32,
    preload: f32, // Clutch-pack LSD: capacity = preload (N·m) + ramp (−)·|T_in|.
    ramp: f32,
    active_gain: f32, // Active clutch: commanded capacity gain·|Δω| (N·m per rad/s), first-order lag (s), limit (N·m).
    active_lag: f32,
    active_max: f32,
}

// The driveline in the form the step reads.
struct DrivelineModel {
    c: array<f32, 4>, // Kinematic coefficients (−): ω_m = Σ c_i ω_i, and wheel i receives c_i·T_shaft.
    jm: f32, // Motor inertia J_m (kg·m²).
    shaft_stiffness: f32, // Torsional stiffness (N·m/rad) and damping (N·m·s/rad) of the driveline's compliance, referred to the motor shaft: K_m = K_w/(Σc)², β_m = β_w/(Σc)² (both 0: rigid).
    shaft_damping: f32,
    eta: f32, // Gearing efficiency η_tr (−).
    peak_torque: f32, // Motor envelope: peak torque (N·m), peak power (W), largest speed (rad/s).
    peak_power: f32,
    max_speed: f32,
    final_front: f32, // Final drives front and rear (−; for the center's input torque).
    final_rear: f32,
    coupling: array<CouplingModel, 3>, // Coupling element at each place ([`FRONT`], [`CENTER`], [`REAR`]).
    has_couplings: u32, // Whether any place has a coupling element (otherwise the cheaper open solve runs).
    torque_dependent: u32, // Whether any coupling's capacity depends on the input torque (torque-sensing, clutch ramp).
}

// The road in the form the step reads.
struct RoadModel {
    kind: u32, // Road kind (ROAD_* on the device).
    surf: array<SurfaceCoef, 2>, // Uniform: [s, s]; split: [left, right]; transition: [first, then]; patches: [base, base].
    n_patches: u32, // Patches in use (≤ MAX_PATCHES; 0 unless patches).
    patch_rect: array<array<f32, 4>, 8>, // Patch rectangles [x_min, x_max, y_min, y_max] (m).
    patch_surf: array<SurfaceCoef, 8>, // Surface inside each patch.
    mu_scale_left: f32, // Friction scale of the left and right side (−).
    mu_scale_right: f32,
    split_y: f32, // Split road: lateral position Y of the split line (m).
    transition_x: f32, // Transition road: distance X where the second surface starts (m).
    wave_amplitude: f32, // Height profile amplitude (m).
    wave_number: f32, // 2π / wavelength (rad/m).
    rough: u32, // Whether the roughness is on (`road.roughness_m3` > 0).
    rough_amplitude: array<array<f32, 8>, 2>, // Roughness of the left (0) and right (1) side, one sinusoid per octave band: amplitude (m), wave number (rad/m), phase (rad).
    rough_wave_number: array<array<f32, 8>, 2>,
    rough_phase: array<array<f32, 8>, 2>,
}

// Maneuver inputs in the model's number type.
struct DriverModel {
    kind: u32, // The maneuver (MANEUVER_* on the device).
    speed_control: u32, // How the speed is held (SPEED_CONTROL_* on the device).
    v_hold: f32, // Speed to hold (m/s).
    throttle: f32, // Throttle of the throttle maneuvers (−, fraction of the envelope).
    pedal_rise: f32, // Time the pedal takes to reach the throttle (s).
    amplitude: f32, // Steer amplitude (rad) and ramp rate (rad/s).
    rate: f32,
    t0: f32, // Steer start (s) and dwell (s).
    dwell: f32,
    freq: f32, // Sine-with-dwell frequency (Hz).
    radius: f32, // Steady-turn radius (m).
    speed_kp: f32, // Speed-hold PI gains on the speed error, giving the command: proportional (s/m) and integral (1/m).
    speed_ki: f32,
    yaw_kp: f32, // Yaw-rate PI gains of the steady turn, giving the steer angle: proportional (s) and integral (−).
    yaw_ki: f32,
    wheelbase: f32, // Wheelbase (m; for the steady-turn feed-forward L/R and the lane hold's L κ).
    lane_preview: f32, // Lane hold of the straight maneuvers: preview distance of the pure pursuit (m; 0 = no steering).
    cycle_kp: f32, // Drive cycle: the driver's PID gains on the speed error, giving the demanded acceleration: proportional (1/s), integral (1/s²) and derivative (−), and the feed-forward factor on the schedule's acceleration (−).
    cycle_ki: f32,
    cycle_kd: f32,
    cycle_ff: f32,
    mass: f32, // What the driver knows of the vehicle for the feed-forward: total mass (kg), ½ρc_xA (kg/m), rolling force f·m·g·cos α (N), grade force m·g·sin α (N), and the rolling-sign speed floor (m/s).
    drag_k: f32,
    roll_force: f32,
    grade_force: f32,
    v_roll_floor: f32,
}

// Powertrain data in the model's number type.
struct PowertrainModel {
    kind: u32, // The powertrain (POWERTRAIN_* on the device).
    has_battery: u32, // Whether it has a traction battery.
    motor_eff: array<array<f32, 7>, 6>, // Motor efficiency map (−; absolute: the relative map times the peak efficiency), rows MOTOR_MAP_TORQUE, columns MOTOR_MAP_SPEED.
    motor_peak_torque: f32, // Motor peak torque (N·m) and largest speed (rad/s), the map's scales.
    motor_max_speed: f32,
    capacity_as: f32, // Battery capacity (A·s).
    v_nom: f32, // Battery nominal voltage (V) and internal resistance (Ω).
    r_int: f32,
    p_discharge: f32, // Battery's largest discharge and charge power (W).
    p_charge: f32,
    eta_coulomb: f32, // Coulombic efficiency of charging (−).
    soc0: f32, // Initial, lowest and highest state of charge (−).
    aux: f32, // Accessory load (W; 0 without a battery).
    soc_min: f32,
    soc_max: f32,
    brake_max: f32, // Largest friction-brake torque of all wheels together (N·m).
    brake_share: array<f32, 4>, // Friction-brake share of each wheel (−, sums to 1).
    regen_fade: f32, // Speed below which regeneration fades out (m/s).
    e_pmax: f32, // Engine: largest power (W), speed at it (rad/s), largest and stall speeds (rad/s), idle speed (rad/s), inertia (kg·m²), friction torque (N·m).
    e_wp: f32,
    e_wmax: f32,
    e_stall: f32,
    e_idle: f32,
    e_inertia: f32,
    e_friction: f32,
    bsfc_min: f32, // Lowest BSFC (kg/J), and the relative BSFC map (−; rows BSFC_TORQUE, columns BSFC_SPEED).
    bsfc: array<array<f32, 7>, 6>,
    idle_fuel: f32, // Idle fuel flow (kg/s).
    fuel_density: f32, // Fuel density (kg/L).
    g_power: f32, // Genset: electrical power (W), set speed (rad/s), efficiency (−), crank torque (N·m), PI gains on the speed error giving the throttle: proportional (s/rad) and integral (1/rad).
    g_speed: f32,
    g_eff: f32,
    g_crank: f32,
    g_kp: f32,
    g_ki: f32,
    gears: array<f32, 6>, // Gearbox ratios (−; 0 = unused).
    n_gears: u32, // Gears in use.
    upshift: f32, // Shift speeds of the engine: full-load and light-load upshift, downshift (rad/s).
    light_upshift: f32,
    downshift: f32,
    min_gear_time: f32, // Shortest time in gear (s).
    gb_eff: f32, // Gearbox efficiency (−).
    motor_map_scale: array<f32, 3>, // User motor map (`motor.efficiency_map`): what its torque and speed coordinates are divided by (N·m and rad/s: the peak torque and largest speed for fraction axes, else 1) and what its values are multiplied by (`motor.peak_efficiency` for relative values, else 1).
    fuel_map_scale: array<f32, 2>, // User fuel map (`engine.fuel_map`): what its speed coordinate is divided by (rad/s: Ω_p for a fraction axis, else 1) and what its values are multiplied by (kg/J: the lowest BSFC for relative values, else 1).
    fuel_map_torque_relative: u32, // Whether the fuel map's torque axis is a fraction of T_max(Ω).
    fuel_map_flow: u32, // Whether the fuel map gives the fuel flow (kg/s) rather than BSFC.
    soc_table_scale: array<f32, 2>, // User SOC table (`battery.soc_table`): what its OCV (V) and resistance (Ω) are multiplied by (the nominal voltage and internal resistance for relative columns, else 1).
    motor_table: array<u32, 3>, // Where the user motor map lies in the chunk's table buffer: offset, torque points, speed points (0 points: the built-in map; set by the host).
    fuel_table: array<u32, 3>, // The same for the fuel map.
    soc_table: array<u32, 4>, // The SOC table: offset, SOC points (0: built-in curves), whether it has an OCV column, whether it has a resistance column.
}

// Everything the step reads, in the model's number type: derived once per
// variant from [`Params`] and [`Config`].
struct Model {
    mass: f32, // Total mass, the traction battery included (kg).
    yaw_inertia: f32, // Yaw moment of inertia (kg·m²).
    a: f32, // Distances of the CG to the front and rear axle (m).
    b: f32,
    wheelbase: f32, // Wheelbase a + b (m).
    cg_height: f32, // CG height (m).
    transfer_alpha: f32, // Filter factor dt / (τ + dt) of the accelerations that drive the load transfer (−; 1 = the previous step's).
    fz_axle: array<f32, 2>, // Static axle loads m g cos α · b/L and m g cos α · a/L (N).
    sprung_mass: f32, // Sprung mass m_s = m − 4 m_u (kg).
    roll_direct: array<f32, 2>, // Direct lateral transfer per unit a_y of each axle: its sprung share through its roll centre plus its unsprung masses at the wheel centres, m_s,j h_rj + 2 m_u r_0 (kg·m).
    roll_stiffness: array<f32, 2>, // Roll stiffness (N·m/rad) and damping (N·m·s/rad) of each axle.
    roll_damping: array<f32, 2>,
    roll_arm_mass: f32, // m_s h': the roll moment per unit a_y, h' the sprung CG above the roll axis (kg·m).
    roll_stiffness_net: f32, // Net roll stiffness K_φf + K_φr − m_s g cos α h' (N·m/rad).
    roll_inertia: f32, // Roll inertia of the sprung mass about the roll axis (kg·m²).
    pitch_direct: f32, // Direct longitudinal transfer per unit specific force: m_s h_p + 4 m_u r_0 (kg·m).
    pitch_centre: f32, // Pitch-centre height h_p (m).
    pitch_drag_arm: f32, // Height of the drag line above the pitch centre, h_w − h_p (m).
    pitch_stiffness: f32, // Pitch stiffness (N·m/rad) and damping (N·m·s/rad).
    pitch_damping: f32,
    pitch_arm_mass: f32, // m_s h_p': the pitch moment per unit specific force, h_p' the sprung CG above the pitch centre (kg·m).
    pitch_stiffness_net: f32, // Net pitch stiffness K_θ − m_s g cos α h_p' (N·m/rad).
    pitch_inertia: f32, // Pitch inertia of the sprung mass about the pitch axis (kg·m²).
    half_track: array<f32, 2>, // Half tracks, front and rear (m).
    wx: array<f32, 4>, // Wheel positions relative to the CG in body axes (m).
    wy: array<f32, 4>,
    drag_k: f32, // ½ ρ c_x A_f (kg/m).
    drag_height: f32, // Height of the drag force's line of action (m).
    f_roll: f32, // Rolling-resistance coefficient f (−).
    sin_grade: f32, // sin and cos of the road grade (−).
    cos_grade: f32,
    jw: f32, // Wheel spin inertia (kg·m²).
    r0: f32, // Unloaded tire radius (m).
    c_z: f32, // Rolling-radius stiffness c_z = a_1 + a_2 p_w (N/m).
    tire: array<TireAxleModel, 2>, // Tire-force law of the front (0) and rear (1) tires.
    tire_exponential: u32, // Exponential tire law (else the magic formula).
    quarter_car: u32, // Quarter-car vertical dynamics (else static).
    fz_static: array<f32, 4>, // Static corner loads on level ground (N): the quarter cars' tire loads at z_u = q.
    heave_stiffness: f32, // The quarter cars' heave spring, K_h = 4 k_s (N/m), and damper, C_h = 4 c_s (N·s/m), between the body and the unsprung masses' mean height Σ w_i z_u,i, and the weights w_i: the static load shares (−).
    heave_damping: f32,
    heave_share: array<f32, 4>,
    m_unsprung: f32, // Unsprung mass of a corner (kg).
    k_t: f32, // Tire vertical stiffness (N/m) and damping (N·s/m).
    c_t: f32,
    driveline: DrivelineModel, // Motor, differentials and couplings.
    road: RoadModel, // Surfaces and height profile.
    driver: DriverModel, // Maneuver inputs.
    dt: f32, // Time step (s).
    newton_iterations: u32, // Newton iterations of the wheel-spin update after the linearised one.
    slip_limit: f32, // Traction-control slip limit (−; 0 = off).
    tc_rate: f32, // Rate at which the traction control may restore shaft torque (N·m/s).
    v_floor: f32, // Speed floor of the slip denominators (m/s).
    v_roll_floor: f32, // Speed floor of the rolling-resistance sign (m/s).
    v0: f32, // Initial speed (m/s).
    v_target: f32, // Target speed of `time_to_speed_s` (m/s).
    duration: f32, // Simulated time n_steps·dt (s).
    spin_out_sideslip: f32, // Sideslip beyond which the run counts as a spin-out (rad).
    grip_threshold: f32, // Grip utilisation above which `time_grip_above_threshold_s` counts (−).
    pt: PowertrainModel, // Battery, motor map, brakes, engine and gearbox.
    sum_c: f32, // Σ c_i: total wheel torque per unit shaft torque (−).
    brake_floor: f32, // Speed below which a friction brake's torque is regularised (rad/s).
    drive_cycle: u32, // Whether the maneuver follows a drive cycle.
    n_steps: u32, // Steps to integrate (the CPU's u64, checked to fit by the host).
    cycle_offset: u32, // The drive cycle's samples in the chunk's cycle buffer: first sample and count (set per chunk by the host; 0, 0 without a cycle).
    cycle_len: u32,
}

// Controller states carried between steps.
struct DriverState {
    speed_int: f32, // Integral of the speed error (m).
    yaw_int: f32, // Integral of the yaw-rate error (rad; steady turn and lane hold).
    cycle_err_prev: f32, // Drive cycle: previous speed error (m/s).
    saturated: u32, // Drive cycle: whether the last demand saturated (set by the step; the integral then holds: anti-windup).
}

// Energy states carried between steps.
struct PowertrainState {
    soc: f32, // Battery state of charge (−).
    engine_speed: f32, // Engine speed (rad/s): the genset's, or the combustion engine's.
    engine_on: u32, // Thermostat state E (series hybrid) / engine fuelled.
    speed_int: f32, // Integral of the genset's engine-speed error (rad).
    p_gen: f32, // Generator electrical power of the last step (W, + charging).
    gear: u32, // Engaged gear, 1-based (combustion).
    soc_comp: f32, // Kahan compensation of `soc` (−; an f32 adaptation, docs/gpu.md).
    gear_steps: u32, // Steps since the last shift (the CPU's `gear_time` is this times dt; counted exactly, as the time metrics are).
}

// The integrated state of one variant.
struct State {
    vx: f32, // Body-frame velocities of the CG (m/s) and yaw rate (rad/s).
    vy: f32,
    yaw_rate: f32,
    x: f32, // Global pose of the CG: position (m) and heading (rad).
    y: f32,
    heading: f32,
    sin_heading: f32, // sin and cos of the heading (−; carried so each step evaluates them once).
    cos_heading: f32,
    kx: f32, // Kinematic (no-slip) path, UAB (37)–(39): position (m), heading (rad).
    ky: f32,
    kheading: f32,
    omega: array<f32, 4>, // Wheel spins (rad/s).
    alpha_lag: array<f32, 4>, // Slip angles the tires feel, lagging the kinematic ones by the lateral relaxation length (rad).
    dvx: f32, // Time derivatives of v_x, v_y (m/s²) and ω_z (rad/s²) in the previous step: the predictor of the end-of-step wheel-centre speeds used in the slips.
    dvy: f32,
    dyaw: f32,
    ax: f32, // CG accelerations in body axes of the previous step, low-passed over `vehicle.load_transfer_lag_s` (m/s²): what drives the load transfer.
    ay: f32,
    roll: f32, // Body roll φ (rad; ISO 8855, > 0 right side down) and its rate (rad/s).
    roll_rate: f32,
    pitch: f32, // Body pitch θ (rad; ISO 8855, > 0 nose down) and its rate (rad/s).
    pitch_rate: f32,
    heave: f32, // Quarter cars: body heave z (m, up, from static) and its rate (m/s); each unsprung mass's height z_u (m, from static) and its rate (m/s).
    heave_rate: f32,
    zu: array<f32, 4>,
    vzu: array<f32, 4>,
    drv: DriverState, // The driver's controller states.
    motor_speed: f32, // Motor shaft speed (rad/s) and the driveline's twist referred to the motor shaft, ∫(ω_m − Σ c_i ω_i) dt (rad): states where the driveline is compliant; rigid, Σ c_i ω_i and 0.
    shaft_twist: f32,
    tc_torque: f32, // Shaft torque the traction control allowed in the previous step (N·m).
    stick: array<u32, 3>, // Which friction couplings were stuck at the end of the previous step (the warm start of the active-set solve).
    clutch_cap: array<f32, 3>, // Active-clutch capacity at each place (the hydraulic lag's state), N·m.
    diff_input: array<f32, 3>, // Input torque of each differential in the previous step (N·m), for the torque-sensing and ramp capacities.
    diff_input_prev: array<f32, 3>, // The same one step earlier (N·m; for the extrapolated prediction).
    pt: PowertrainState, // SOC, engine, gear.
    k: u32, // Step counter.
    status: u32, // STATUS_RUNNING, STATUS_OK or STATUS_DIVERGED.
    vx_comp: f32, // Kahan compensation terms of the body's velocities (m/s, rad/s), heading (rad) and position (m): an f32 adaptation, docs/gpu.md.
    vy_comp: f32,
    yaw_rate_comp: f32,
    heading_comp: f32,
    x_comp: f32,
    y_comp: f32,
    kheading_comp: f32, // The same for the kinematic path.
    kx_comp: f32,
    ky_comp: f32,
}

// Running metric reductions (reference `accumulate::Accumulator`, in f32), kept on the device across dispatches: one slot per metric of `METRICS`, reduced as its row says (shaders/metrics.wgsl).
struct Accumulator {
    m: array<f32, 47>, // Each metric's reduced value, indexed by the M_* constants.
    comp: array<f32, 47>, // Kahan compensation of each sum (Integral and TimeAbove metrics; 0 elsewhere).
    peak_beta_backward: f32, // Largest |β| seen while v_x ≤ 0 (the peak sideslip's second part).
    tan_spin: f32, // tan of the spin-out threshold (f32::MAX at or past 90°).
}

// What comes back per variant.
struct Outcome {
    status: u32, // STATUS_OK or STATUS_DIVERGED when finished; STATUS_RUNNING otherwise.
    steps: u32, // Steps integrated.
    metrics: array<f32, 47>, // METRICS order; NaN where the reference gives NaN.
}

// Per-dispatch parameters (uniform buffer; four u32 keep it 16 bytes).
struct Dispatch {
    count: u32, // Variants in this chunk.
    steps: u32, // Steps each unfinished variant advances in this dispatch.
    zero: u32, // Always 0: a zero the shader compiler cannot see, which keeps the Kahan compensations from being folded away (real.wgsl `opaque`).
    pad1: u32,
}

// One metric's row as `metrics_reduce` reads it: index, reduction code and
// factor on signal · dt. Passed as a constant at each call, so the reduction
// is chosen when the shader is compiled.
struct MetricRow {
    index: u32,
    reduction: u32,
    step_scale: f32,
}

// What one step computes: in private memory, not shared with the host.

// Combined-slip forces of one tire in the wheel frame.
struct TireOut {
    fy0: f32, // Pure-slip lateral force F_y0 before combination (N), kept so the longitudinal force can be re-evaluated at a new slip (Newton iteration).
    fx: f32, // Longitudinal (circumferential) force R_x (N).
    fy: f32, // Lateral force R_y (N).
    dfx_dkappa: f32, // ∂F_x/∂κ at the current point, for the implicit wheel-spin update (N).
    grip: f32, // Gripping utilisation factor K = √(F_x² + F_y²)/(μ_p F_z), UAB (43) (−).
}

// What the powertrain did in one step (for metrics and traces).
struct PowertrainOut {
    p_motor_elec: f32, // Motor electrical input power (W; negative when regenerating).
    p_battery: f32, // Battery terminal power (W, + discharge).
    i_battery: f32, // Battery current (A, + discharge).
    p_battery_loss: f32, // The battery's I²R loss (W).
    p_gen: f32, // Generator electrical output (W, + charging; negative while cranking).
    p_brake: f32, // Friction-brake dissipation (W).
    fuel_rate: f32, // Fuel mass flow (kg/s).
    engine_speed: f32, // Engine speed (rad/s; combustion).
    gear: u32, // Engaged gear (combustion).
    engine_on: bool, // Whether the engine is fuelled this step.
    engine_start: bool, // Whether the engine was started this step.
    p_clutch_loss: f32, // Gear and clutch losses of the combustion path (W).
}

// What one step computed (the forces of the state it started from).
struct StepOut {
    t: f32, // Time at the start of the step (s).
    steer: f32, // Average road-wheel steer angle δ (rad).
    tire: array<TireOut, 4>, // Tire forces of each wheel.
    fx: array<f32, 4>, // Longitudinal tire force applied to wheel and body alike: the linearised end-of-step value of the implicit update (N).
    fz: array<f32, 4>, // Normal loads (N).
    kappa: array<f32, 4>, // Longitudinal slips κ (−) and slip angles α (rad).
    alpha: array<f32, 4>,
    mu: array<f32, 4>, // Peak friction coefficient under each wheel at its load (−).
    motor_torque: f32, // Motor torque (N·m), shaft torque into the driveline (N·m), motor (or engine) speed (rad/s).
    shaft_torque: f32,
    motor_speed: f32,
    drive_torque: array<f32, 4>, // Driveline torque delivered to each wheel, recovered from its spin equation (N·m).
    coupling_torque: array<f32, 3>, // Coupling torque at each differential (front, center, rear), N·m.
    coupling_slip: array<f32, 3>, // Output speed difference of each differential at the end of the step, rad/s.
    coupling_lo: array<f32, 3>, // Capacity bounds [lo, hi] of each friction coupling this step, N·m.
    coupling_hi: array<f32, 3>,
    ax: f32, // CG accelerations in body axes (m/s²) and yaw acceleration (rad/s²).
    ay: f32,
    yaw_accel: f32,
    lifted: bool, // Whether a wheel left the ground.
    v_ref: f32, // Drive cycle: the schedule's speed (m/s).
    brake_torque: f32, // Friction-brake torque demanded of all wheels together (N·m).
    p_gear_loss: f32, // Energy flows of the step (W): gear loss between prime mover and driveline, tire slip (longitudinal and lateral), rolling resistance, drag, grade.
    p_tire_slip: f32,
    p_rolling: f32,
    p_drag: f32,
    p_grade: f32,
    pt: PowertrainOut, // What the powertrain did.
}
