//! Every numeric, sweepable model parameter, defined once.
//!
//! The [`params!`] table below is the single source of truth for each parameter's
//! path (as users type it in sweep and vehicle files), unit, default, allowed
//! range and meaning. The [`Params`] struct, [`PARAMS`] (the table used for
//! validation, sweep files, Parquet columns and docs) and the defaults are all
//! generated from it, so they cannot drift apart.

use std::fmt;

/// One row of the parameter table.
#[derive(Clone, Copy)]
pub struct ParamDef {
    /// Path as typed in files, e.g. `vehicle.mass_kg`.
    pub path: &'static str,
    /// SI unit (`-` for dimensionless).
    pub unit: &'static str,
    /// Default value (the `suv` preset starts from these).
    pub default: f64,
    /// Smallest allowed value (inclusive).
    pub min: f64,
    /// Largest allowed value (inclusive).
    pub max: f64,
    /// What the parameter means.
    pub doc: &'static str,
    /// Whether only whole numbers are allowed (a count such as `maneuver.cycle_repeats`).
    pub integer: bool,
    /// Whether this is a plain `tire.*` value of a per-axle tire parameter: it
    /// sets `tire.front.*` and `tire.rear.*` alike (docs/model.md §4).
    pub axles: bool,
    /// Read the value from a parameter set.
    pub get: fn(&Params) -> f64,
    /// Write the value into a parameter set.
    pub set: fn(&mut Params, f64),
}

impl fmt::Debug for ParamDef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ParamDef({})", self.path)
    }
}

/// `true` for a parameter marked `integer` in the table.
macro_rules! is_integer {
    () => {
        false
    };
    (integer $($rest:ident)*) => {
        true
    };
    ($other:ident $($rest:ident)*) => {
        is_integer!($($rest)*)
    };
}

/// The path of a group as typed in files: its name, or for the per-axle tire
/// sets `tire.front` and `tire.rear`.
macro_rules! group_path {
    (tire_front) => {
        "tire.front"
    };
    (tire_rear) => {
        "tire.rear"
    };
    ($group:ident) => {
        stringify!($group)
    };
}

macro_rules! params {
    ($( $(#[doc = $gdoc:expr])* $group:ident : $gty:ident {
        $( $(#[doc = $doc:expr])+ $field:ident : $unit:literal = $default:expr, [$min:expr, $max:expr] $(, $flag:ident)*; )*
        $( per_axle $aty:ident ($front:ident, $rear:ident) {
            $( $(#[doc = $adoc:expr])+ $afield:ident : $aunit:literal = $adefault:expr, [$amin:expr, $amax:expr]; )*
        } )?
    } )*) => {
        $(
            $(#[doc = $gdoc])*
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct $gty {
                $( $(#[doc = $doc])+ #[doc = concat!("\n\nUnit: `", $unit, "`; default ", stringify!($default), "; allowed [", stringify!($min), ", ", stringify!($max), "].")] pub $field: f64, )*
                $( $(
                    #[doc = concat!("Both axles (`", group_path!($front), ".*` and `", group_path!($rear), ".*`):", $($adoc),+)]
                    #[doc = concat!("\n\nUnit: `", $aunit, "`; default ", stringify!($adefault), "; allowed [", stringify!($amin), ", ", stringify!($amax), "].")]
                    pub $afield: f64,
                )* )?
            }
            impl Default for $gty {
                fn default() -> Self {
                    Self { $( $field: $default, )* $( $( $afield: $adefault, )* )? }
                }
            }
            $(
                /// The tire-force parameters of one axle (`tire.front.*` or `tire.rear.*`).
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct $aty {
                    $( $(#[doc = $adoc])+ #[doc = concat!("\n\nUnit: `", $aunit, "`.")] pub $afield: f64, )*
                }
                impl Default for $aty {
                    fn default() -> Self {
                        Self { $( $afield: $adefault, )* }
                    }
                }
            )?
        )*

        /// All numeric parameters of one variant, grouped as in files (`group.field`;
        /// `tire_front` and `tire_rear` are `tire.front.*` and `tire.rear.*`).
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        pub struct Params {
            $(
                $(#[doc = $gdoc])* pub $group: $gty,
                $(
                    #[doc = concat!("The front axle's tire-force parameters (`", group_path!($front), ".*`).")]
                    pub $front: $aty,
                    #[doc = concat!("The rear axle's tire-force parameters (`", group_path!($rear), ".*`).")]
                    pub $rear: $aty,
                )?
            )*
            /// The vehicle file's user tables (motor map, fuel map, battery
            /// curves; `crate::maps`), none by default: the built-in shapes.
            pub maps: crate::maps::ComponentMaps,
        }

        /// The parameter table, in a fixed order (the GPU packs parameters in this order):
        /// each group's rows; for the tires then the plain per-axle rows (`axles`),
        /// the front axle's and the rear axle's.
        pub static PARAMS: &[ParamDef] = &[
            $(
                $(
                    ParamDef {
                        path: concat!(stringify!($group), ".", stringify!($field)),
                        unit: $unit,
                        default: $default,
                        min: $min,
                        max: $max,
                        doc: concat!($($doc),+),
                        integer: is_integer!($($flag)*),
                        axles: false,
                        get: |p: &Params| p.$group.$field,
                        set: |p: &mut Params, v: f64| p.$group.$field = v,
                    },
                )*
                $(
                    $( ParamDef {
                        path: concat!(stringify!($group), ".", stringify!($afield)),
                        unit: $aunit,
                        default: $adefault,
                        min: $amin,
                        max: $amax,
                        doc: concat!("Both axles (`", group_path!($front), ".*` and `", group_path!($rear), ".*`):", $($adoc),+),
                        integer: false,
                        axles: true,
                        get: |p: &Params| p.$group.$afield,
                        set: |p: &mut Params, v: f64| {
                            p.$group.$afield = v;
                            p.$front.$afield = v;
                            p.$rear.$afield = v;
                        },
                    }, )*
                    $( ParamDef {
                        path: concat!(group_path!($front), ".", stringify!($afield)),
                        unit: $aunit,
                        default: $adefault,
                        min: $amin,
                        max: $amax,
                        doc: concat!("Front axle:", $($adoc),+),
                        integer: false,
                        axles: false,
                        get: |p: &Params| p.$front.$afield,
                        set: |p: &mut Params, v: f64| p.$front.$afield = v,
                    }, )*
                    $( ParamDef {
                        path: concat!(group_path!($rear), ".", stringify!($afield)),
                        unit: $aunit,
                        default: $adefault,
                        min: $amin,
                        max: $amax,
                        doc: concat!("Rear axle:", $($adoc),+),
                        integer: false,
                        axles: false,
                        get: |p: &Params| p.$rear.$afield,
                        set: |p: &mut Params, v: f64| p.$rear.$afield = v,
                    }, )*
                )?
            )*
        ];
    };
}

params! {
    /// Body: mass, geometry, aerodynamics, rolling resistance (UAB (3)–(8), (17)–(19)).
    vehicle: Vehicle {
        /// Vehicle mass including wheels, without a traction battery pack (the `electric` and `series_hybrid`
        /// powertrains add the pack mass C_Ah·V_nom / specific energy).
        mass_kg: "kg" = 2050.0, [50.0, 100000.0];
        /// Horizontal distance from the centre of gravity to the front axle (a).
        cg_to_front_m: "m" = 1.30, [0.05, 10.0];
        /// Horizontal distance from the centre of gravity to the rear axle (b).
        cg_to_rear_m: "m" = 1.55, [0.05, 10.0];
        /// Centre-of-gravity height above ground (h_g).
        cg_height_m: "m" = 0.65, [0.0, 5.0];
        /// Front track width (B_1).
        track_front_m: "m" = 1.62, [0.3, 5.0];
        /// Rear track width (B_2).
        track_rear_m: "m" = 1.62, [0.3, 5.0];
        /// Yaw moment of inertia about the centre of gravity (J_z).
        yaw_inertia_kgm2: "kg·m²" = 3700.0, [1.0, 1.0e7];
        /// Aerodynamic drag coefficient (c_x).
        drag_coefficient: "-" = 0.36, [0.0, 3.0];
        /// Frontal area (A_f).
        frontal_area_m2: "m²" = 2.8, [0.0, 50.0];
        /// Height of the aerodynamic drag resultant above ground (h_w).
        drag_height_m: "m" = 0.75, [0.0, 5.0];
        /// Air density (ρ).
        air_density_kgpm3: "kg/m³" = 1.2, [0.0, 2.0];
        /// Time constant of a first-order low-pass on the accelerations that drive the load transfer (the body's
        /// roll and pitch and the direct transfer through the roll and pitch centres); 0 = the previous step's
        /// accelerations. The roll and pitch of the sprung mass (`body.*`) carry the transfer's dynamics; this is an
        /// optional extra filter (docs/model.md §2).
        load_transfer_lag_s: "s" = 0.0, [0.0, 2.0];
        /// Rolling-resistance coefficient (f, UAB (12)).
        rolling_resistance: "-" = 0.012, [0.0, 0.3];
    }
    /// Wheels and tires (UAB (13), (20), (30); seed 002 eq. (11); Pacejka 2012 ch. 4 and 7). The tire-force
    /// parameters here set both axles (`tire.front.*`, `tire.rear.*`); the wheel and rolling-radius ones are one
    /// per vehicle.
    tire: Tire {
        /// Spin inertia of one wheel with its half shaft (J_w).
        wheel_inertia_kgm2: "kg·m²" = 1.3, [0.01, 100.0];
        /// Unloaded tire radius (r_0).
        unloaded_radius_m: "m" = 0.385, [0.1, 2.0];
        /// Radial rolling-radius stiffness at zero inflation pressure (a_1 in c_z = a_1 + a_2·p_w, UAB (13)).
        radius_stiffness_base_npm: "N/m" = 300000.0, [1000.0, 1.0e9];
        /// Pressure sensitivity of the rolling-radius stiffness (a_2 in c_z = a_1 + a_2·p_w).
        radius_stiffness_per_pa: "N/(m·Pa)" = 1.5, [0.0, 1.0e4];
        /// Inflation pressure (p_w).
        inflation_pressure_pa: "Pa" = 240000.0, [0.0, 2.0e6];
        per_axle TireAxle (tire_front, tire_rear) {
            /// Cornering stiffness of one tire on dry road at the nominal load F_z0: the slope dF_y/dα at zero slip (K_y0); at other loads K_y = c₁ F_z0 sin(2 atan(F_z/(c₂ F_z0))) through it, on other surfaces times the surface's factor (docs/model.md §4).
            cornering_stiffness_n_per_rad: "N/rad" = 90000.0, [100.0, 1.0e7];
            /// Load at which the cornering stiffness peaks, in nominal loads (c₂ in K_y = c₁ F_z0 sin(2 atan(F_z/(c₂ F_z0))); Pacejka's p_Ky2).
            cornering_stiffness_load_ratio: "-" = 1.7, [0.2, 20.0];
            /// Nominal load F_z0 of the tire: the load of `cornering_stiffness_n_per_rad` and of the peak friction D, dfz = (F_z − F_z0)/F_z0.
            nominal_load_n: "N" = 5000.0, [100.0, 1.0e6];
            /// Change of the peak friction with load: μ = D (1 + p_D2 dfz), floored at 0.05 D (Pacejka's p_Dx2, p_Dy2; negative: friction falls with load).
            friction_load_sensitivity: "-" = -0.08, [-0.5, 0.5];
            /// Lateral relaxation length σ: the slip angle the tire feels lags the kinematic one by σ/max(|v_l|, v_ε) (first order; 0 = no lag).
            relaxation_length_m: "m" = 0.5, [0.0, 10.0];
            /// Shape parameter A of the UAB exponential slip law F_x = μ F_z (1 − e^(−A s)) (UAB (30)).
            exp_slip_shape: "-" = 20.0, [0.1, 1000.0];
        }
    }
    /// Quarter-car vertical dynamics per corner (UAB (9)–(11)); used with `vertical = quarter_car`.
    suspension: Suspension {
        /// Unsprung mass of one corner (m_u).
        unsprung_mass_kg: "kg" = 45.0, [1.0, 5000.0];
        /// Suspension spring rate of one corner (k_s).
        spring_npm: "N/m" = 38000.0, [100.0, 1.0e8];
        /// Suspension damping of one corner (c_s).
        damper_nspm: "N·s/m" = 3800.0, [0.0, 1.0e7];
        /// Tire vertical stiffness (k_t).
        tire_stiffness_npm: "N/m" = 260000.0, [1000.0, 1.0e9];
        /// Tire vertical damping (c_t).
        tire_damping_nspm: "N·s/m" = 150.0, [0.0, 1.0e6];
    }
    /// Sprung-mass roll and pitch (docs/model.md §2): the body above the suspension (`vehicle.mass_kg` with the
    /// pack, less four `suspension.unsprung_mass_kg`) rolls about the axis through the roll centres and pitches
    /// about the pitch centre; the load transfer per axle follows from the roll stiffness split and the centres.
    body: Body {
        /// Front axle: Roll stiffness of the front suspension at the wheels, springs and anti-roll bar together:
        /// the roll moment the axle takes per rad of body roll (K_φf).
        roll_stiffness_front_nmprad: "N·m/rad" = 80000.0, [0.0, 1.0e8];
        /// Rear axle: Roll stiffness of the rear suspension at the wheels, springs and anti-roll bar together (K_φr).
        roll_stiffness_rear_nmprad: "N·m/rad" = 65000.0, [0.0, 1.0e8];
        /// Front axle: Roll damping of the front suspension at the wheels: roll moment per rad/s of roll rate (C_φf).
        roll_damping_front_nmsprad: "N·m·s/rad" = 5000.0, [0.0, 1.0e7];
        /// Rear axle: Roll damping of the rear suspension at the wheels (C_φr).
        roll_damping_rear_nmsprad: "N·m·s/rad" = 5000.0, [0.0, 1.0e7];
        /// Front axle: Height of the front roll centre above ground (h_rf): the sprung mass's lateral force on this
        /// axle reaches the wheels there, without rolling the body.
        roll_centre_height_front_m: "m" = 0.08, [-1.0, 5.0];
        /// Rear axle: Height of the rear roll centre above ground (h_rr).
        roll_centre_height_rear_m: "m" = 0.12, [-1.0, 5.0];
        /// Roll moment of inertia of the sprung mass about its own centre of gravity (I_xs; the roll axis's
        /// m_s h'² is added).
        roll_inertia_kgm2: "kg·m²" = 800.0, [0.1, 1.0e7];
        /// Pitch stiffness of the suspension at the wheels: pitch moment per rad of body pitch (K_θ; the springs
        /// alone: 2 k_s (a² + b²)).
        pitch_stiffness_nmprad: "N·m/rad" = 311000.0, [0.0, 1.0e9];
        /// Pitch damping of the suspension at the wheels: pitch moment per rad/s of pitch rate (C_θ).
        pitch_damping_nmsprad: "N·m·s/rad" = 31000.0, [0.0, 1.0e8];
        /// Height of the pitch centre above ground (h_p): the longitudinal force between body and wheels acts
        /// there, so it stands for anti-dive and anti-squat together (0 = none: all longitudinal transfer but the
        /// unsprung masses' goes through the springs; the sprung CG height: the body does not pitch).
        pitch_centre_height_m: "m" = 0.0, [-1.0, 5.0];
        /// Pitch moment of inertia of the sprung mass about its own centre of gravity (I_ys; the pitch axis's
        /// m_s h_p'² is added).
        pitch_inertia_kgm2: "kg·m²" = 3400.0, [0.1, 1.0e8];
    }
    /// Driveline ratios (UAB (25), (36)). Torque path: motor → reduction → center
    /// differential → front/rear final drives → axle differentials → wheels.
    driveline: Driveline {
        /// Motor-to-center-differential reduction ratio (u_m).
        reduction_ratio: "-" = 2.6, [0.1, 100.0];
        /// Front final-drive ratio (u_1), center-differential output to front axle differential carrier.
        final_drive_front: "-" = 4.1, [0.1, 100.0];
        /// Rear final-drive ratio (u_2), center-differential output to rear axle differential carrier.
        final_drive_rear: "-" = 4.1, [0.1, 100.0];
        /// Internal ratio of the center differential u_d = T_rear / T_front (1 = symmetric, UAB (25)).
        center_torque_ratio: "-" = 1.0, [0.01, 100.0];
        /// Internal ratio of the front axle differential u_d = T_right / T_left (1 = symmetric).
        front_torque_ratio: "-" = 1.0, [0.01, 100.0];
        /// Internal ratio of the rear axle differential u_d = T_right / T_left (1 = symmetric).
        rear_torque_ratio: "-" = 1.0, [0.01, 100.0];
        /// Mechanical efficiency of the gearing from motor to wheels (η_tr, UAB (44)).
        efficiency: "-" = 0.96, [0.1, 1.0];
        /// Torsional stiffness of the driveline between the motor shaft (rotor and reduction gear, and through a
        /// locked clutch the engine) and the wheels, referred to the wheels: the torque at the driven wheels together
        /// per radian of twist while they turn together (K_w; seed 004's k_DL, seed 003's half-shaft stiffness).
        /// 0 with no damping = rigid (docs/model.md §6).
        shaft_stiffness_nmprad: "N·m/rad" = 0.0, [0.0, 1.0e9];
        /// Torsional damping of the same compliance, referred to the wheels (β_w; seed 004's β_DL).
        shaft_damping_nmsprad: "N·m·s/rad" = 0.0, [0.0, 1.0e8];
    }
    /// Traction motor: constant torque up to the base speed, constant power above it.
    motor: Motor {
        /// Peak motor torque (constant-torque region).
        peak_torque_nm: "N·m" = 720.0, [0.0, 1.0e5];
        /// Peak motor power (constant-power region starts at peak_power_w / peak_torque_nm).
        peak_power_w: "W" = 260000.0, [0.0, 1.0e8];
        /// Maximum motor speed; the envelope falls to zero above it.
        max_speed_radps: "rad/s" = 1600.0, [1.0, 1.0e5];
        /// Rotor inertia, plus reduction-gear inertia referred to the motor shaft (J_m).
        rotor_inertia_kgm2: "kg·m²" = 0.06, [0.0, 100.0];
        /// Peak efficiency of the motor with its inverter; the built-in map (docs/model.md §10) is scaled to it, and
        /// so is a user map of `efficiency_relative` values (no effect on one of absolute `efficiency` values).
        peak_efficiency: "-" = 0.95, [0.5, 1.0];
    }
    /// Friction brakes and their blending with regeneration (powertrains with a battery regenerate first).
    brake: Brake {
        /// Largest friction-brake torque of all four wheels together.
        max_torque_nm: "N·m" = 12000.0, [0.0, 1.0e6];
        /// Share of the friction-brake torque on the front axle (split equally left/right).
        front_share: "-" = 0.6, [0.0, 1.0];
        /// Regeneration fades out linearly below this vehicle speed (friction brakes take over).
        regen_fade_speed_mps: "m/s" = 2.0, [0.0, 50.0];
    }
    /// Traction battery (UAB (51)); used by the `electric` and `series_hybrid` powertrains.
    battery: Battery {
        /// Capacity C_Ah. Pack mass C_Ah·V_nom / specific energy is added to `vehicle.mass_kg`.
        capacity_ah: "A·h" = 200.0, [1.0, 5000.0];
        /// Nominal pack voltage V_nom: the built-in open-circuit-voltage curve V_oc(SOC) is scaled to it, and so is a
        /// user `soc_table`'s `ocv_relative` (not its `ocv_v`); it always sets the pack mass.
        nominal_voltage_v: "V" = 380.0, [12.0, 2000.0];
        /// Internal resistance of the pack (a user `soc_table`'s `resistance_relative` is scaled to it; its
        /// `resistance_ohm` replaces it).
        internal_resistance_ohm: "Ω" = 0.06, [0.0, 10.0];
        /// Largest discharge power at the terminals.
        max_discharge_power_w: "W" = 300000.0, [0.0, 1.0e7];
        /// Largest charge power at the terminals.
        max_charge_power_w: "W" = 120000.0, [0.0, 1.0e7];
        /// Coulombic efficiency η_b, applied to the charging current (UAB (51)).
        coulombic_efficiency: "-" = 0.98, [0.5, 1.0];
        /// State of charge at t = 0.
        initial_soc: "-" = 0.8, [0.0, 1.0];
        /// Pack-level specific energy, for the pack mass.
        specific_energy_whpkg: "W·h/kg" = 160.0, [10.0, 1000.0];
        /// Accessory (auxiliary) electrical load drawn from the battery.
        aux_power_w: "W" = 600.0, [0.0, 1.0e5];
        /// Thermostat: the engine-generator starts when SOC falls below this (Challenge X band 60–80 %).
        soc_min: "-" = 0.6, [0.0, 1.0];
        /// Thermostat: the engine-generator stops when SOC rises above this.
        soc_max: "-" = 0.8, [0.0, 1.0];
    }
    /// Combustion engine: the generic engine of seed 002 (P = θ P_max g(Ω/Ω_p), g(x) = x + x² − x³),
    /// used by the `combustion` powertrain and as the series hybrid's generator drive.
    engine: Engine {
        /// Maximum power P_max (seed 002 Table 3: 160 kW).
        max_power_w: "W" = 160000.0, [1000.0, 1.0e7];
        /// Speed at maximum power Ω_p (seed 002: 4600 rpm).
        speed_at_max_power_radps: "rad/s" = 481.7, [10.0, 5000.0];
        /// Largest engine speed; no torque above it.
        max_speed_radps: "rad/s" = 680.0, [10.0, 5000.0];
        /// Stall speed (seed 002: 550 rpm); no torque below it.
        stall_speed_radps: "rad/s" = 57.6, [1.0, 5000.0];
        /// Idle speed: the launch clutch slips while the gearbox input turns slower.
        idle_speed_radps: "rad/s" = 83.8, [1.0, 5000.0];
        /// Rotational inertia of the engine (with flywheel and, in a genset, the generator referred to it), J_e.
        inertia_kgm2: "kg·m²" = 0.2, [0.001, 100.0];
        /// Friction (closed-throttle) torque of the engine, opposing its rotation.
        friction_torque_nm: "N·m" = 15.0, [0.0, 1.0e4];
        /// Lowest brake-specific fuel consumption; the built-in BSFC map is scaled to it, and so is a user
        /// `fuel_map` of `bsfc_relative` values (no effect on `bsfc_gpkwh` or `fuel_gps` maps).
        min_bsfc_gpkwh: "g/(kW·h)" = 240.0, [100.0, 1000.0];
        /// Fuel flow at idle with no load.
        idle_fuel_gps: "g/s" = 0.17, [0.0, 100.0];
        /// Fuel density, for consumption in L/100 km (gasoline 0.745 kg/L).
        fuel_density_kgpl: "kg/L" = 0.745, [0.1, 2.0];
    }
    /// Series-hybrid engine-generator set (UAB (47)–(50)) under thermostat control.
    genset: Genset {
        /// Electrical power the generator delivers while the engine runs at its set speed.
        power_w: "W" = 60000.0, [0.0, 1.0e7];
        /// Engine speed held while running (throttle by a PI on the speed error).
        speed_radps: "rad/s" = 314.0, [1.0, 5000.0];
        /// Generator efficiency η_g (mechanical → electrical, and back when cranking).
        efficiency: "-" = 0.93, [0.1, 1.0];
        /// Generator torque (at the engine shaft) that cranks the engine up to idle at a start.
        crank_torque_nm: "N·m" = 60.0, [0.0, 1.0e4];
        /// Proportional gain of the engine-speed controller (throttle per rad/s).
        speed_kp: "s/rad" = 0.05, [0.0, 100.0];
        /// Integral gain of the engine-speed controller (throttle per rad).
        speed_ki: "1/rad" = 0.2, [0.0, 1000.0];
    }
    /// Gearbox of the `combustion` powertrain (between engine and the driveline's reduction), with a
    /// shift schedule on engine speed. Ratios of unused gears are 0; used ratios must decrease.
    gearbox: Gearbox {
        /// First-gear ratio.
        gear_1: "-" = 3.6, [0.0, 20.0];
        /// Second-gear ratio.
        gear_2: "-" = 2.1, [0.0, 20.0];
        /// Third-gear ratio.
        gear_3: "-" = 1.4, [0.0, 20.0];
        /// Fourth-gear ratio.
        gear_4: "-" = 1.0, [0.0, 20.0];
        /// Fifth-gear ratio.
        gear_5: "-" = 0.8, [0.0, 20.0];
        /// Sixth-gear ratio.
        gear_6: "-" = 0.0, [0.0, 20.0];
        /// Engine speed above which it shifts up at full throttle (near Ω_p, for performance).
        upshift_speed_radps: "rad/s" = 500.0, [1.0, 5000.0];
        /// Engine speed above which it shifts up at closed throttle; linear in throttle between the two.
        light_upshift_speed_radps: "rad/s" = 230.0, [1.0, 5000.0];
        /// Engine speed below which it shifts down.
        downshift_speed_radps: "rad/s" = 110.0, [1.0, 5000.0];
        /// Shortest time between two shifts (hysteresis).
        min_gear_time_s: "s" = 0.8, [0.0, 100.0];
        /// Gearbox efficiency.
        efficiency: "-" = 0.97, [0.1, 1.0];
    }
    /// Road: friction scaling, grade, geometry of split/transition surfaces, height profile.
    road: Road {
        /// Friction scale applied to every surface on the left of the split line (or everywhere for non-split roads).
        mu_scale_left: "-" = 1.0, [0.0, 5.0];
        /// Friction scale applied to every surface on the right of the split line (or everywhere for non-split roads).
        mu_scale_right: "-" = 1.0, [0.0, 5.0];
        /// Longitudinal road slope α_s, positive uphill.
        grade_rad: "rad" = 0.0, [-0.6, 0.6];
        /// Global Y of the split line: wheels with Y above it are on the left surface.
        split_y_m: "m" = 0.0, [-1000.0, 1000.0];
        /// Global X at which a `transition` road changes from its first to its second surface.
        transition_x_m: "m" = 2.0, [-1.0e6, 1.0e6];
        /// Amplitude of a sinusoidal road-height profile q(X) (0 = flat).
        wave_amplitude_m: "m" = 0.0, [0.0, 0.5];
        /// Wavelength of the sinusoidal road-height profile.
        wave_length_m: "m" = 10.0, [0.1, 1000.0];
        /// Roughness of each side's own height profile: ISO 8608's displacement PSD at n₀ = 0.1 cycles/m, G_d(n₀),
        /// with G_d(n) = G_d(n₀)(n/n₀)⁻² over 0.011–2.8 cycles/m (class A 16e-6, B 64e-6, C 256e-6, D 1024e-6;
        /// 0 = smooth). Used with `vertical = quarter_car` (docs/model.md §2).
        roughness_m3: "m³" = 0.0, [0.0, 0.1];
        /// Seed of the rough profiles: equal values give the same left and right profiles, any other value others
        /// (sweep it to draw roads).
        profile_seed: "-" = 0.0, [-1.0e15, 1.0e15];
    }
    /// Maneuver inputs (what each maneuver uses is listed in docs/model.md).
    maneuver: Maneuver {
        /// Speed at t = 0 (and the held speed for constant-speed maneuvers).
        initial_speed_mps: "m/s" = 0.0, [0.0, 100.0];
        /// Speed whose first crossing is reported as `time_to_speed_s`.
        target_speed_mps: "m/s" = 27.7778, [0.1, 150.0];
        /// Simulated time.
        duration_s: "s" = 10.0, [0.001, 20000.0];
        /// Throttle (fraction of the motor envelope) for open-throttle maneuvers.
        throttle: "-" = 1.0, [0.0, 1.0];
        /// Time over which the driver presses the accelerator from 0 to `throttle` (open-throttle maneuvers).
        pedal_rise_s: "s" = 0.2, [0.0, 100.0];
        /// Road-wheel steer amplitude (driver angle δ, before Ackermann).
        steer_amplitude_rad: "rad" = 0.1, [-0.7, 0.7];
        /// Road-wheel steer rate for ramps.
        steer_rate_radps: "rad/s" = 0.8, [0.001, 100.0];
        /// Time at which the steer input starts.
        steer_start_s: "s" = 1.0, [0.0, 20000.0];
        /// Hold time of a step or of the fishhook/sine-with-dwell dwell.
        dwell_s: "s" = 0.5, [0.0, 20000.0];
        /// Frequency of the sine-with-dwell steer input.
        sine_frequency_hz: "Hz" = 0.7, [0.01, 20.0];
        /// Turn radius of the steady-turn maneuver.
        radius_m: "m" = 100.0, [1.0, 1.0e5];
        /// Proportional gain of the speed-hold controller (command fraction per m/s of error).
        speed_kp: "1/(m/s)" = 0.6, [0.0, 1000.0];
        /// Integral gain of the speed-hold controller.
        speed_ki: "1/m" = 0.3, [0.0, 1000.0];
        /// Traction control: positive drive torque is cut to what keeps every wheel's slip at or below
        /// this (an ideal slip limiter; 0 disables it, as seed 002 ran).
        slip_limit: "-" = 0.12, [0.0, 10.0];
        /// Time in which the traction control may restore the full motor torque after a cut.
        tc_recovery_s: "s" = 0.1, [0.001, 100.0];
        /// Proportional gain of the yaw-rate controller of the steady turn and the lane hold (rad of steer per rad/s
        /// of error).
        yaw_kp: "s" = 0.05, [0.0, 100.0];
        /// Integral gain of the yaw-rate controller of the steady turn and the lane hold (rad of steer per rad of
        /// accumulated error).
        yaw_ki: "-" = 0.4, [0.0, 1000.0];
        /// Straight maneuvers (launch, coast down, drive cycle): the driver steers to hold the start line Y = 0, by
        /// pure pursuit of the point on it this far ahead and the yaw-rate controller of `yaw_kp`, `yaw_ki`; 0 = the
        /// steer stays at 0 (open loop).
        lane_preview_m: "m" = 0.0, [0.0, 1000.0];
        /// Drive-cycle driver: proportional gain on the speed error (demanded acceleration per m/s of error).
        cycle_kp: "1/s" = 1.2, [0.0, 1000.0];
        /// Drive-cycle driver: integral gain (demanded acceleration per m of accumulated error).
        cycle_ki: "1/s²" = 0.3, [0.0, 1000.0];
        /// Drive-cycle driver: derivative gain (demanded acceleration per m/s² of error rate).
        cycle_kd: "-" = 0.0, [0.0, 100.0];
        /// Drive-cycle driver: weight of the cycle's own acceleration in the demand (feed-forward, 1 = full).
        cycle_feedforward: "-" = 1.0, [0.0, 2.0];
        /// Number of back-to-back passes of the drive cycle (integer); the run lasts that many cycle lengths.
        cycle_repeats: "-" = 1.0, [1.0, 100.0], integer;
    }
    /// Differential parameters at each place (used by the kind the layout selects there).
    diff: Diff {
        /// Front axle: Viscous coupling coefficient C in T = C sgn(Δω)|Δω|ⁿ (seed 004 PSS).
        front_viscous_c: "N·m·(s/rad)^n" = 20.0, [0.0, 1.0e6];
        /// Front axle: Viscous coupling exponent n (1 = Newtonian; silicone fluids are degressive, n < 1).
        front_viscous_n: "-" = 1.0, [0.05, 2.0];
        /// Front axle: Torque bias ratio T_high/T_low of a torque-sensing differential (Torsen; seed 004 TS1–TS3).
        front_tbr: "-" = 2.5, [1.0, 50.0];
        /// Front axle: Clutch-pack LSD preload torque (capacity at zero input torque).
        front_clutch_preload_nm: "N·m" = 40.0, [0.0, 1.0e5];
        /// Front axle: Clutch-pack LSD ramp: capacity added per N·m of differential input torque.
        front_clutch_ramp: "-" = 0.3, [0.0, 10.0];
        /// Front axle: Active clutch (seed 004 ASS): commanded clutch torque per rad/s of output speed difference.
        front_active_gain_nms: "N·m·s/rad" = 60.0, [0.0, 1.0e6];
        /// Front axle: Active clutch: time constant of the first-order hydraulic lag.
        front_active_lag_s: "s" = 0.1, [0.001, 10.0];
        /// Front axle: Active clutch: largest clutch torque.
        front_active_max_nm: "N·m" = 800.0, [0.0, 1.0e5];
        /// Center: Viscous coupling coefficient C in T = C sgn(Δω)|Δω|ⁿ (seed 004 PSS).
        center_viscous_c: "N·m·(s/rad)^n" = 40.0, [0.0, 1.0e6];
        /// Center: Viscous coupling exponent n (1 = Newtonian; silicone fluids are degressive, n < 1).
        center_viscous_n: "-" = 1.0, [0.05, 2.0];
        /// Center: Torque bias ratio T_high/T_low of a torque-sensing differential (Torsen; seed 004 TS1–TS3).
        center_tbr: "-" = 3.0, [1.0, 50.0];
        /// Center: Clutch-pack LSD preload torque (capacity at zero input torque).
        center_clutch_preload_nm: "N·m" = 80.0, [0.0, 1.0e5];
        /// Center: Clutch-pack LSD ramp: capacity added per N·m of differential input torque.
        center_clutch_ramp: "-" = 0.3, [0.0, 10.0];
        /// Center: Active clutch (seed 004 ASS): commanded clutch torque per rad/s of output speed difference.
        center_active_gain_nms: "N·m·s/rad" = 120.0, [0.0, 1.0e6];
        /// Center: Active clutch: time constant of the first-order hydraulic lag.
        center_active_lag_s: "s" = 0.1, [0.001, 10.0];
        /// Center: Active clutch: largest clutch torque.
        center_active_max_nm: "N·m" = 1500.0, [0.0, 1.0e5];
        /// Rear axle: Viscous coupling coefficient C in T = C sgn(Δω)|Δω|ⁿ (seed 004 PSS).
        rear_viscous_c: "N·m·(s/rad)^n" = 20.0, [0.0, 1.0e6];
        /// Rear axle: Viscous coupling exponent n (1 = Newtonian; silicone fluids are degressive, n < 1).
        rear_viscous_n: "-" = 1.0, [0.05, 2.0];
        /// Rear axle: Torque bias ratio T_high/T_low of a torque-sensing differential (Torsen; seed 004 TS1–TS3).
        rear_tbr: "-" = 2.5, [1.0, 50.0];
        /// Rear axle: Clutch-pack LSD preload torque (capacity at zero input torque).
        rear_clutch_preload_nm: "N·m" = 40.0, [0.0, 1.0e5];
        /// Rear axle: Clutch-pack LSD ramp: capacity added per N·m of differential input torque.
        rear_clutch_ramp: "-" = 0.3, [0.0, 10.0];
        /// Rear axle: Active clutch (seed 004 ASS): commanded clutch torque per rad/s of output speed difference.
        rear_active_gain_nms: "N·m·s/rad" = 60.0, [0.0, 1.0e6];
        /// Rear axle: Active clutch: time constant of the first-order hydraulic lag.
        rear_active_lag_s: "s" = 0.1, [0.001, 10.0];
        /// Rear axle: Active clutch: largest clutch torque.
        rear_active_max_nm: "N·m" = 800.0, [0.0, 1.0e5];
    }
    /// Integration and numerical regularisation.
    sim: Sim {
        /// Fixed integration step.
        dt_s: "s" = 0.001, [1.0e-5, 0.01];
        /// Speed floor in the slip denominators, so slip stays defined from standstill; raised where `sim.dt_s`
        /// exceeds the body update's low-speed stability limit (docs/model.md §3).
        slip_speed_floor_mps: "m/s" = 0.5, [0.01, 10.0];
        /// Most Newton iterations of the implicit wheel-spin update after the first, linearised one (integer); fewer once converged.
        newton_iterations: "-" = 2.0, [0.0, 8.0], integer;
        /// Speed floor of the brake/rolling-resistance sign regularisation.
        rolling_speed_floor_mps: "m/s" = 0.2, [0.001, 10.0];
    }
    /// Thresholds used by the metrics.
    metrics: MetricsCfg {
        /// |Body sideslip| above which a variant is flagged as spun out (while above 3 m/s).
        spin_out_sideslip_rad: "rad" = 0.35, [0.01, 3.2];
        /// Gripping utilisation factor above which stability is considered lost (UAB: 0.5).
        grip_threshold: "-" = 0.5, [0.0, 10.0];
    }
}

/// The eight parameters of the differential at one place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffPlace {
    pub viscous_c: f64,
    pub viscous_n: f64,
    pub tbr: f64,
    pub clutch_preload_nm: f64,
    pub clutch_ramp: f64,
    pub active_gain_nms: f64,
    pub active_lag_s: f64,
    pub active_max_nm: f64,
}

macro_rules! diff_place {
    ($d:expr, $($f:ident => $g:ident),*) => {
        DiffPlace { $($g: $d.$f,)* }
    };
}

impl Diff {
    /// Parameters at place 0 (front), 1 (center) or 2 (rear).
    pub fn place(&self, k: usize) -> DiffPlace {
        match k {
            0 => {
                diff_place!(self, front_viscous_c => viscous_c, front_viscous_n => viscous_n, front_tbr => tbr,
                front_clutch_preload_nm => clutch_preload_nm, front_clutch_ramp => clutch_ramp,
                front_active_gain_nms => active_gain_nms, front_active_lag_s => active_lag_s, front_active_max_nm => active_max_nm)
            }
            1 => {
                diff_place!(self, center_viscous_c => viscous_c, center_viscous_n => viscous_n, center_tbr => tbr,
                center_clutch_preload_nm => clutch_preload_nm, center_clutch_ramp => clutch_ramp,
                center_active_gain_nms => active_gain_nms, center_active_lag_s => active_lag_s, center_active_max_nm => active_max_nm)
            }
            _ => {
                diff_place!(self, rear_viscous_c => viscous_c, rear_viscous_n => viscous_n, rear_tbr => tbr,
                rear_clutch_preload_nm => clutch_preload_nm, rear_clutch_ramp => clutch_ramp,
                rear_active_gain_nms => active_gain_nms, rear_active_lag_s => active_lag_s, rear_active_max_nm => active_max_nm)
            }
        }
    }
}

impl Params {
    /// The tire-force parameters of the front (0) or rear (1) axle.
    pub fn tire_axle(&self, axle: usize) -> TireAxle {
        if axle == 0 {
            self.tire_front
        } else {
            self.tire_rear
        }
    }

    /// Copy the plain `tire.*` tire-force values to both axles: what setting
    /// them by path does, for code that writes `p.tire` fields directly.
    pub fn spread_tire_to_axles(&mut self) {
        for d in PARAMS.iter().filter(|d| d.axles) {
            (d.set)(self, (d.get)(self));
        }
    }
}

/// The paths that contradict `path` when one source (a vehicle file, the
/// `[vary]` table) gives both: for a plain per-axle `tire.x`, `tire.front.x`
/// and `tire.rear.x`; for those, `tire.x`. Empty for every other path.
pub fn axle_counterparts(path: &str) -> Vec<String> {
    let axle_field = path
        .strip_prefix("tire.front.")
        .or_else(|| path.strip_prefix("tire.rear."));
    if let Some(field) = axle_field {
        return vec![format!("tire.{field}")];
    }
    match param_def(path) {
        Some(d) if d.axles => {
            let field = &path["tire.".len()..];
            vec![format!("tire.front.{field}"), format!("tire.rear.{field}")]
        }
        _ => Vec::new(),
    }
}

/// Why `path` and `other` (its [`axle_counterparts`]) cannot both be given in one source.
pub fn axle_conflict_message(path: &str, other: &str) -> String {
    format!(
        "`{path}` contradicts `{other}` given in the same file: a plain `tire.*` tire-force value sets both axles, \
         `tire.front.*` and `tire.rear.*` one axle each; give either the plain value or the per-axle ones"
    )
}

/// A parameter value outside its allowed range, or a relation between parameters violated.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Parameter path, e.g. `vehicle.mass_kg`.
    pub path: String,
    /// The offending value.
    pub value: f64,
    /// What was expected, e.g. `a value in [50, 100000] kg`.
    pub expected: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid parameter `{}` = {}: expected {}",
            self.path, self.value, self.expected
        )
    }
}

impl std::error::Error for ParamError {}

/// Look a parameter up by path.
pub fn param_def(path: &str) -> Option<&'static ParamDef> {
    PARAMS.iter().find(|d| d.path == path)
}

/// The closest known parameter path, for "did you mean" hints.
pub fn closest_param(path: &str) -> Option<&'static str> {
    crate::util::closest(path, PARAMS.iter().map(|d| d.path))
}

fn fmt_num(x: f64) -> String {
    if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x}")
    }
}

impl ParamDef {
    /// Check one value against this parameter's range.
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        let in_range = value.is_finite() && value >= self.min && value <= self.max;
        let whole = !self.integer || value.fract() == 0.0;
        if in_range && whole {
            return Ok(());
        }
        let (lo, hi) = (fmt_num(self.min), fmt_num(self.max));
        Err(ParamError {
            path: self.path.to_string(),
            value,
            expected: if self.integer {
                format!("a whole number in [{lo}, {hi}] (this parameter is a count)")
            } else {
                format!("a finite value in [{lo}, {hi}] {}", self.unit)
            },
        })
    }
}

impl Params {
    /// Read a parameter by path.
    pub fn get(&self, path: &str) -> Option<f64> {
        param_def(path).map(|d| (d.get)(self))
    }

    /// Write a parameter by path (unchecked; call [`Params::validate`] after).
    pub fn set(&mut self, path: &str, value: f64) -> Result<(), String> {
        match param_def(path) {
            Some(d) => {
                (d.set)(self, value);
                Ok(())
            }
            None => Err(match closest_param(path) {
                Some(c) => format!("unknown parameter `{path}` (did you mean `{c}`?)"),
                None => format!("unknown parameter `{path}`"),
            }),
        }
    }

    /// Check every parameter against its range and the relations between
    /// them (crate::consistency) under the default configuration.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::consistency::check(self, &crate::config::Config::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain rows marked `axles` and the rows of `tire.front` and
    /// `tire.rear`: the same fields with the same unit, default and range.
    #[test]
    fn axle_sets_mirror_the_plain_tire_rows() {
        let plain: Vec<&ParamDef> = PARAMS.iter().filter(|d| d.axles).collect();
        assert_eq!(plain.len(), 6);
        for prefix in ["tire.front.", "tire.rear."] {
            let axle: Vec<&ParamDef> = PARAMS
                .iter()
                .filter(|d| d.path.starts_with(prefix))
                .collect();
            assert_eq!(axle.len(), plain.len(), "{prefix}");
            for (a, p) in axle.iter().zip(&plain) {
                assert_eq!(a.path.strip_prefix(prefix), p.path.strip_prefix("tire."));
                assert_eq!(
                    (a.unit, a.default, a.min, a.max),
                    (p.unit, p.default, p.min, p.max)
                );
                assert!(!a.axles);
            }
        }
    }

    #[test]
    fn a_plain_tire_value_sets_both_axles_and_an_axle_value_one() {
        let mut p = Params::default();
        p.set("tire.relaxation_length_m", 0.7).unwrap();
        assert_eq!(p.tire_axle(0).relaxation_length_m, 0.7);
        assert_eq!(p.tire_axle(1).relaxation_length_m, 0.7);
        p.set("tire.front.relaxation_length_m", 0.3).unwrap();
        assert_eq!(p.tire_axle(0).relaxation_length_m, 0.3);
        assert_eq!(p.tire_axle(1).relaxation_length_m, 0.7);
        // A later plain value is again both axles'.
        p.set("tire.relaxation_length_m", 0.4).unwrap();
        assert_eq!(p.tire_axle(0).relaxation_length_m, 0.4);
        // Direct writes reach the axles through spread_tire_to_axles.
        p.tire.cornering_stiffness_n_per_rad = 77000.0;
        assert_eq!(p.tire_axle(1).cornering_stiffness_n_per_rad, 90000.0);
        p.spread_tire_to_axles();
        assert_eq!(p.tire_axle(1).cornering_stiffness_n_per_rad, 77000.0);
    }

    #[test]
    fn counterparts_are_the_other_forms_of_a_tire_force_key() {
        assert_eq!(
            axle_counterparts("tire.nominal_load_n"),
            ["tire.front.nominal_load_n", "tire.rear.nominal_load_n"]
        );
        assert_eq!(
            axle_counterparts("tire.rear.nominal_load_n"),
            ["tire.nominal_load_n"]
        );
        assert!(axle_counterparts("tire.unloaded_radius_m").is_empty());
        assert!(axle_counterparts("vehicle.mass_kg").is_empty());
    }
}
