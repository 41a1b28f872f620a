//! Time-trace channels (for plots), defined once.

/// One trace channel: column name with unit.
#[derive(Clone, Copy, Debug)]
pub struct ChannelDef {
    pub name: &'static str,
    pub doc: &'static str,
}

macro_rules! channels {
    ($( $variant:ident = $name:literal, $doc:literal; )*) => {
        /// Index of each channel within a trace row.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(usize)]
        pub enum Channel { $( #[doc = $doc] $variant, )* }
        /// The channel table, in [`Channel`] order.
        pub static CHANNELS: &[ChannelDef] = &[ $( ChannelDef { name: $name, doc: $doc }, )* ];
        /// Number of channels.
        pub const N_CHANNELS: usize = [$(Channel::$variant),*].len();
    };
}

channels! {
    Time = "t_s", "time";
    X = "x_m", "global X of the centre of gravity";
    Y = "y_m", "global Y of the centre of gravity";
    Heading = "heading_rad", "yaw angle φ";
    Vx = "vx_mps", "longitudinal speed (body x)";
    Vy = "vy_mps", "lateral speed (body y)";
    YawRate = "yaw_rate_radps", "yaw rate ω_z";
    Ax = "ax_mps2", "longitudinal acceleration of the CG (body x)";
    Ay = "ay_mps2", "lateral acceleration of the CG (body y)";
    Steer = "steer_rad", "driver (bicycle) steer angle δ";
    Sideslip = "sideslip_deg", "body sideslip angle β";
    Roll = "roll_rad", "body roll angle φ of the sprung mass (ISO 8855: > 0 right side down)";
    RollRate = "roll_rate_radps", "body roll rate";
    Pitch = "pitch_rad", "body pitch angle θ of the sprung mass (ISO 8855: > 0 nose down)";
    PitchRate = "pitch_rate_radps", "body pitch rate";
    MotorTorque = "motor_torque_nm", "motor torque T_m";
    MotorSpeed = "motor_speed_radps", "motor speed ω_m";
    ShaftTorque = "shaft_torque_nm", "motor torque after the gearing efficiency, at the motor shaft";
    KinX = "kin_x_m", "X of the kinematic (no-slip) path";
    KinY = "kin_y_m", "Y of the kinematic (no-slip) path";
    OmegaFl = "omega_fl_radps", "wheel speed, front left";
    OmegaFr = "omega_fr_radps", "wheel speed, front right";
    OmegaRl = "omega_rl_radps", "wheel speed, rear left";
    OmegaRr = "omega_rr_radps", "wheel speed, rear right";
    FxFl = "fx_fl_n", "tire longitudinal force, front left";
    FxFr = "fx_fr_n", "tire longitudinal force, front right";
    FxRl = "fx_rl_n", "tire longitudinal force, rear left";
    FxRr = "fx_rr_n", "tire longitudinal force, rear right";
    FyFl = "fy_fl_n", "tire lateral force, front left";
    FyFr = "fy_fr_n", "tire lateral force, front right";
    FyRl = "fy_rl_n", "tire lateral force, rear left";
    FyRr = "fy_rr_n", "tire lateral force, rear right";
    FzFl = "fz_fl_n", "normal load, front left";
    FzFr = "fz_fr_n", "normal load, front right";
    FzRl = "fz_rl_n", "normal load, rear left";
    FzRr = "fz_rr_n", "normal load, rear right";
    SlipFl = "slip_fl", "longitudinal slip ratio, front left";
    SlipFr = "slip_fr", "longitudinal slip ratio, front right";
    SlipRl = "slip_rl", "longitudinal slip ratio, rear left";
    SlipRr = "slip_rr", "longitudinal slip ratio, rear right";
    AlphaFl = "alpha_fl_rad", "slip angle the tire feels (after the lateral relaxation), front left";
    AlphaFr = "alpha_fr_rad", "slip angle the tire feels (after the lateral relaxation), front right";
    AlphaRl = "alpha_rl_rad", "slip angle the tire feels (after the lateral relaxation), rear left";
    AlphaRr = "alpha_rr_rad", "slip angle the tire feels (after the lateral relaxation), rear right";
    MuFl = "mu_fl", "peak friction coefficient under the front-left wheel";
    MuFr = "mu_fr", "peak friction coefficient under the front-right wheel";
    MuRl = "mu_rl", "peak friction coefficient under the rear-left wheel";
    MuRr = "mu_rr", "peak friction coefficient under the rear-right wheel";
    GripFl = "grip_fl", "gripping utilisation factor K, front left";
    GripFr = "grip_fr", "gripping utilisation factor K, front right";
    GripRl = "grip_rl", "gripping utilisation factor K, rear left";
    GripRr = "grip_rr", "gripping utilisation factor K, rear right";
    DriveFl = "drive_torque_fl_nm", "driveline torque delivered to the front-left wheel (recovered from its spin equation)";
    DriveFr = "drive_torque_fr_nm", "driveline torque delivered to the front-right wheel";
    DriveRl = "drive_torque_rl_nm", "driveline torque delivered to the rear-left wheel";
    DriveRr = "drive_torque_rr_nm", "driveline torque delivered to the rear-right wheel";
    CouplingFront = "coupling_front_nm", "coupling torque of the front differential (positive moves torque from left to right)";
    CouplingCenter = "coupling_center_nm", "coupling torque of the center differential (positive moves torque from front to rear)";
    CouplingRear = "coupling_rear_nm", "coupling torque of the rear differential (positive moves torque from left to right)";
    SlipSpeedFront = "diff_speed_front_radps", "output speed difference of the front differential (left − right), end of step";
    SlipSpeedCenter = "diff_speed_center_radps", "output speed difference of the center differential (front − rear), end of step";
    SlipSpeedRear = "diff_speed_rear_radps", "output speed difference of the rear differential (left − right), end of step";
    CapLoFront = "capacity_lo_front_nm", "lower torque bound of the front friction coupling this step";
    CapLoCenter = "capacity_lo_center_nm", "lower torque bound of the center friction coupling this step";
    CapLoRear = "capacity_lo_rear_nm", "lower torque bound of the rear friction coupling this step";
    CapHiFront = "capacity_hi_front_nm", "upper torque bound of the front friction coupling this step";
    CapHiCenter = "capacity_hi_center_nm", "upper torque bound of the center friction coupling this step";
    CapHiRear = "capacity_hi_rear_nm", "upper torque bound of the rear friction coupling this step";
    VRef = "cycle_speed_mps", "drive-cycle target speed (0 for other maneuvers)";
    BrakeTorque = "brake_torque_nm", "friction-brake torque of all four wheels together";
    Soc = "soc", "battery state of charge after the step (NaN without a battery)";
    BatteryPower = "battery_power_w", "battery terminal power, + discharge";
    GeneratorPower = "generator_power_w", "engine-generator electrical output, + charging";
    EngineSpeed = "engine_speed_radps", "engine speed (genset or combustion engine)";
    EngineOn = "engine_on", "1 while the engine is fuelled";
    Gear = "gear", "engaged gear (combustion powertrain)";
    FuelRate = "fuel_rate_gps", "fuel mass flow";
}

/// A decimated time trace: `rows` rows of [`N_CHANNELS`] values, row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Every `decimation`-th step was recorded (plus step 0).
    pub decimation: u32,
    pub data: Vec<f64>,
}

impl Trace {
    /// Number of recorded rows.
    pub fn rows(&self) -> usize {
        self.data.len() / N_CHANNELS
    }
    /// One row.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * N_CHANNELS..(i + 1) * N_CHANNELS]
    }
    /// One channel as a column.
    pub fn column(&self, c: Channel) -> Vec<f64> {
        (0..self.rows()).map(|i| self.row(i)[c as usize]).collect()
    }
}
