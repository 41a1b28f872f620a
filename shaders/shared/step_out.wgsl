// What one step computed, read by the step and metrics kernels (not shared
// with the host: it lives in private memory). Mirrors `StepOut` of
// reference/src/sim.rs.

// The forces of the state the step started from.
struct StepOut {
    t: f32,
    steer: f32,
    tire: array<TireOut, 4>,
    // Longitudinal tire force applied to wheel and body alike (N).
    fx: vec4<f32>,
    fz: vec4<f32>,
    kappa: vec4<f32>,
    alpha: vec4<f32>,
    mu: vec4<f32>,
    motor_torque: f32,
    shaft_torque: f32,
    motor_speed: f32,
    // Driveline torque delivered to each wheel (N·m).
    drive_torque: vec4<f32>,
    // Coupling torque and end-of-step output speed difference at each
    // differential (front, center, rear); the torque is 0 for open ones.
    coupling_torque: array<f32, 3>,
    coupling_slip: array<f32, 3>,
    ax: f32,
    ay: f32,
    yaw_accel: f32,
    lifted: bool,
    // Energy flows of the step (W): gear loss between motor and driveline
    // (tm − shaft)·ω_m, tire slip (longitudinal and lateral), rolling
    // resistance, drag, grade. The reference's brake power and powertrain
    // flows are not carried: the device runs only the ideal powertrain
    // without brake demand, where they are 0.
    p_gear_loss: f32,
    p_tire_slip: f32,
    p_rolling: f32,
    p_drag: f32,
    p_grade: f32,
}
