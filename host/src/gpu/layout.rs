//! The one source of truth for everything the host and the shaders share:
//! the `#[repr(C)]` structs in storage buffers and the constants.
//!
//! Each struct is declared once, in [`gpu_structs!`] below. The macro emits the
//! Rust struct (Pod, so it is uploaded byte for byte) and a description of its
//! members from which [`wgsl_layout`] writes the WGSL declarations that every
//! shader is compiled with (checked in as `shaders/shared/layout.wgsl`). The
//! constants come from Rust tables ([`wgsl_constants`]): the maneuver, speed
//! control and road codes from the reference's vocabularies, the metric
//! indices from [`METRICS`]. `tests/gpu_layout.rs` reads every member's offset
//! and size back from the compiled WGSL with naga and compares it with
//! `offset_of!`/`size_of`, so a drift between the two sides cannot go unseen.
//!
//! Rules that keep the layout trivially identical on both sides: every member
//! is a 4-byte scalar (`f32`, `u32`), a fixed array of them, or another struct
//! of this file (or an array of those). There is no `vec3` and no `vec4` in
//! shared structs, so every alignment is 4 and neither side inserts padding.
//!
//! Adding a field (e.g. a differential's lock torque): add it to the Rust
//! model in `reference/`, add one line to the matching struct here and one line
//! in [`pack_model`]; the WGSL follows, the layout test checks it.

use core::mem::{align_of, offset_of, size_of};

use diffsweep_reference::accumulate::Accumulator as RefAccumulator;
use diffsweep_reference::cycle::DriveCycle;
use diffsweep_reference::driveline as dl;
use diffsweep_reference::road::SurfaceCoef;
use diffsweep_reference::{
    ManeuverKind, Metric, MetricDef, Model as RefModel, Powertrain, SpeedControl,
    State as RefState, MAX_PATCHES, METRICS, N_METRICS,
};

/// A type that has a WGSL spelling with the same size and alignment.
pub trait WgslType {
    /// The type as written in WGSL.
    fn wgsl() -> String;
}

impl WgslType for f32 {
    fn wgsl() -> String {
        "f32".into()
    }
}

impl WgslType for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}

impl<T: WgslType, const N: usize> WgslType for [T; N] {
    fn wgsl() -> String {
        format!("array<{}, {}>", T::wgsl(), N)
    }
}

/// One member of a shared struct, as the Rust compiler laid it out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Member {
    pub name: &'static str,
    /// WGSL type text.
    pub wgsl: String,
    pub offset: usize,
    pub size: usize,
    pub doc: &'static str,
}

/// A struct shared with the shaders.
#[derive(Clone, Debug)]
pub struct StructInfo {
    pub name: &'static str,
    pub doc: &'static str,
    pub size: usize,
    pub align: usize,
    pub members: Vec<Member>,
}

macro_rules! gpu_structs {
    ($( $(#[doc = $sdoc:literal])* struct $name:ident { $( $(#[doc = $fdoc:literal])* $field:ident : $ty:ty, )* } )*) => {
        $(
            $(#[doc = $sdoc])*
            #[repr(C)]
            #[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
            pub struct $name { $( $(#[doc = $fdoc])* pub $field: $ty, )* }

            impl WgslType for $name {
                fn wgsl() -> String {
                    stringify!($name).into()
                }
            }

            impl $name {
                /// Layout as the Rust compiler produced it.
                pub fn info() -> StructInfo {
                    StructInfo {
                        name: stringify!($name),
                        doc: concat!($($sdoc),*),
                        size: size_of::<$name>(),
                        align: align_of::<$name>(),
                        members: vec![ $( Member {
                            name: stringify!($field),
                            wgsl: <$ty as WgslType>::wgsl(),
                            offset: offset_of!($name, $field),
                            size: size_of::<$ty>(),
                            doc: concat!($($fdoc),*),
                        }, )* ],
                    }
                }
            }
        )*

        /// Every shared struct, in declaration order (dependencies first).
        pub fn structs() -> Vec<StructInfo> {
            vec![ $( $name::info(), )* ]
        }
    };
}

gpu_structs! {
    /// Magic-formula coefficients of one surface (reference `road::SurfaceCoef`).
    struct SurfaceCoef32 {
        /// Stiffness factor B.
        b: f32,
        /// Shape factor C.
        c: f32,
        /// Peak factor D (peak friction coefficient).
        d: f32,
        /// Curvature factor E.
        e: f32,
    }

    /// The driveline (reference `driveline::DrivelineModel`).
    struct DrivelineModel {
        /// Kinematic coefficients: ω_m = Σ c_i ω_i; wheel i receives c_i·T_shaft.
        c: [f32; 4],
        /// Motor inertia J_m (kg·m²).
        jm: f32,
        /// Gearing efficiency η_tr.
        eta: f32,
        /// Peak motor torque (N·m).
        peak_torque: f32,
        /// Peak motor power (W).
        peak_power: f32,
        /// Maximum motor speed (rad/s).
        max_speed: f32,
        /// Final drives front and rear (for the center's input torque).
        final_front: f32,
        final_rear: f32,
        /// 1 where any place has a coupling element (reference `has_couplings`).
        has_couplings: u32,
        /// 1 where a capacity depends on the input torque (reference `torque_dependent`).
        torque_dependent: u32,
        /// COUPLING_* code of the element at each place (front, center, rear).
        coupling_kind: [u32; 3],
        /// Δω = gᵀ ω of each place's outputs (reference `CouplingModel::g`).
        coupling_g: [[f32; 4]; 3],
        /// The rest of `CouplingModel`, per place: viscous law C and n,
        /// torque-sensing bound factors k_a and k_b, clutch preload and ramp,
        /// active-clutch gain, lag and limit.
        visc_c: [f32; 3],
        visc_n: [f32; 3],
        bias_ka: [f32; 3],
        bias_kb: [f32; 3],
        preload: [f32; 3],
        ramp: [f32; 3],
        active_gain: [f32; 3],
        active_lag: [f32; 3],
        active_max: [f32; 3],
    }

    /// The road (reference `road::RoadModel`).
    struct RoadModel {
        /// ROAD_UNIFORM, ROAD_SPLIT, ROAD_TRANSITION or ROAD_PATCHES.
        kind: u32,
        /// Number of patches in use (≤ MAX_PATCHES).
        n_patches: u32,
        /// Uniform: [s, s]; split: [left, right]; transition: [first, then]; patches: [base, base].
        surf: [SurfaceCoef32; 2],
        /// Patch rectangles [x_min, x_max, y_min, y_max] (m).
        patch_rect: [[f32; 4]; MAX_PATCHES],
        /// Surface inside each patch.
        patch_surf: [SurfaceCoef32; MAX_PATCHES],
        mu_scale_left: f32,
        mu_scale_right: f32,
        split_y: f32,
        transition_x: f32,
        wave_amplitude: f32,
        /// 2π / wavelength (rad/m).
        wave_number: f32,
    }

    /// Maneuver inputs (reference `driver::DriverModel`).
    struct DriverModel {
        /// MANEUVER_* code.
        kind: u32,
        /// SPEED_CONTROL_* code.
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
        /// Drive cycle: the driver's PI(D) gains and feed-forward factor.
        cycle_kp: f32,
        cycle_ki: f32,
        cycle_kd: f32,
        cycle_ff: f32,
        /// What the driver knows of the vehicle for the feed-forward: total
        /// mass, ½ρc_xA, rolling force f·m·g·cos α, grade force m·g·sin α, and
        /// the rolling-sign speed floor.
        mass: f32,
        drag_k: f32,
        roll_force: f32,
        grade_force: f32,
        v_roll_floor: f32,
    }

    /// Battery, motor map, brakes, engine, genset and gearbox (reference
    /// `powertrain::PowertrainModel`).
    struct PowertrainModel {
        /// POWERTRAIN_* code.
        kind: u32,
        /// 1 for the powertrains with a traction battery.
        has_battery: u32,
        /// Motor efficiency map (absolute: the relative map times the peak efficiency).
        motor_eff: [[f32; 7]; 6],
        motor_peak_torque: f32,
        motor_max_speed: f32,
        /// Battery capacity (A·s).
        capacity_as: f32,
        v_nom: f32,
        r_int: f32,
        p_discharge: f32,
        p_charge: f32,
        eta_coulomb: f32,
        soc0: f32,
        /// Accessory load (W; 0 without a battery).
        aux: f32,
        soc_min: f32,
        soc_max: f32,
        /// Largest friction-brake torque of all wheels together (N·m).
        brake_max: f32,
        /// Friction-brake share of each wheel (sums to 1).
        brake_share: [f32; 4],
        regen_fade: f32,
        /// Engine: largest power, speed at it, largest and stall speeds, idle
        /// speed, inertia, friction torque.
        e_pmax: f32,
        e_wp: f32,
        e_wmax: f32,
        e_stall: f32,
        e_idle: f32,
        e_inertia: f32,
        e_friction: f32,
        /// Lowest BSFC (kg/J) and the relative BSFC map.
        bsfc_min: f32,
        bsfc: [[f32; 7]; 6],
        /// Idle fuel flow (kg/s) and fuel density (kg/L).
        idle_fuel: f32,
        fuel_density: f32,
        /// Genset: electrical power, set speed, efficiency, crank torque, PI gains.
        g_power: f32,
        g_speed: f32,
        g_eff: f32,
        g_crank: f32,
        g_kp: f32,
        g_ki: f32,
        /// Gearbox: ratios (0 = unused), gears in use, shift speeds, shortest
        /// time in gear, efficiency.
        gears: [f32; 6],
        n_gears: u32,
        upshift: f32,
        light_upshift: f32,
        downshift: f32,
        min_gear_time: f32,
        gb_eff: f32,
    }

    /// Everything the step reads (reference `sim::Model<f32>`), one per variant.
    struct Model {
        mass: f32,
        yaw_inertia: f32,
        a: f32,
        b: f32,
        wheelbase: f32,
        cg_height: f32,
        transfer_alpha: f32,
        half_track: [f32; 2],
        wx: [f32; 4],
        wy: [f32; 4],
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
        /// 1 = exponential tire law, 0 = magic formula.
        tire_exponential: u32,
        /// 1 = quarter-car vertical dynamics, 0 = static.
        quarter_car: u32,
        fz_static: [f32; 4],
        m_sprung: [f32; 4],
        m_unsprung: f32,
        k_s: f32,
        c_s: f32,
        k_t: f32,
        c_t: f32,
        driveline: DrivelineModel,
        road: RoadModel,
        driver: DriverModel,
        dt: f32,
        /// Steps to integrate (the reference's u64, checked to fit on the host).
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
        /// Battery, motor map and brakes.
        pt: PowertrainModel,
        /// Σ c_i: total wheel torque per unit shaft torque.
        sum_c: f32,
        /// Speed below which a friction brake's torque is regularised (rad/s).
        brake_floor: f32,
        /// 1 where the maneuver follows a drive cycle.
        drive_cycle: u32,
        /// The cycle's samples in the chunk's cycle buffer: first sample and
        /// count (set per chunk by the host; 0, 0 without a cycle).
        cycle_offset: u32,
        cycle_len: u32,
    }

    /// Controller states (reference `driver::DriverState`; its
    /// `cycle_cursor` is not carried: the device finds the segment by a
    /// search of fixed length, see cycle.wgsl).
    struct DriverState {
        speed_int: f32,
        yaw_int: f32,
        /// Drive cycle: the previous speed error (m/s), and 1 where the last
        /// demand saturated (the integral then holds).
        cycle_err_prev: f32,
        saturated: u32,
    }

    /// The integrated state of one variant (reference `sim::State<f32>`), kept
    /// on the device across dispatches.
    struct State {
        /// Step counter.
        k: u32,
        /// STATUS_RUNNING, STATUS_OK or STATUS_DIVERGED.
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
        omega: [f32; 4],
        dvx: f32,
        dvy: f32,
        dyaw: f32,
        ax: f32,
        ay: f32,
        zs: [f32; 4],
        vzs: [f32; 4],
        zu: [f32; 4],
        vzu: [f32; 4],
        drv: DriverState,
        tc_torque: f32,
        /// 1 where the friction coupling at that place was stuck at the end of
        /// the previous step (the warm start of the active-set solve).
        stick: [u32; 3],
        /// Active-clutch capacity at each place (the hydraulic lag's state), N·m.
        clutch_cap: [f32; 3],
        /// Input torque of each differential in the previous step (N·m).
        diff_input: [f32; 3],
        /// The same one step earlier (for the extrapolated prediction).
        diff_input_prev: [f32; 3],
        /// Battery state of charge, with its Kahan compensation term.
        soc: f32,
        soc_comp: f32,
        /// Generator electrical power of the last step (W, + charging).
        p_gen: f32,
        /// Engine speed (rad/s): the genset's, or the combustion engine's.
        engine_speed: f32,
        /// Thermostat state (series hybrid): 1 = on.
        engine_on: u32,
        /// Integral of the genset's engine-speed error (rad).
        genset_int: f32,
        /// Engaged gear, 1-based (combustion).
        gear: u32,
        /// Steps since the last shift (the reference's `gear_time` is this
        /// times dt; counted exactly, as the time metrics are).
        gear_steps: u32,
        /// Kahan compensation terms of the body's velocities, heading and
        /// position (an f32 adaptation: see docs/gpu.md).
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

    /// Running metric reductions (reference `accumulate::Accumulator`, in
    /// f32), kept on the device across dispatches: one slot per metric of
    /// `METRICS`, reduced as its row says (shaders/metrics.wgsl).
    struct Accumulator {
        /// Each metric's reduced value, indexed by the M_* constants.
        m: [f32; N_METRICS],
        /// Kahan compensation of each sum (Integral and TimeAbove metrics; 0 elsewhere).
        comp: [f32; N_METRICS],
        /// Largest |β| seen while v_x ≤ 0 (the peak sideslip's second part).
        peak_beta_backward: f32,
        /// tan of the spin-out threshold (f32::MAX at or past 90°).
        tan_spin: f32,
    }

    /// What comes back per variant.
    struct Outcome {
        /// STATUS_OK or STATUS_DIVERGED when finished; STATUS_RUNNING otherwise.
        status: u32,
        /// Steps integrated.
        steps: u32,
        /// METRICS order; NaN where the reference gives NaN.
        metrics: [f32; N_METRICS],
    }

    /// Per-dispatch parameters (uniform buffer; four u32 keep it 16 bytes).
    struct Dispatch {
        /// Variants in this chunk.
        count: u32,
        /// Steps each unfinished variant advances in this dispatch.
        steps: u32,
        /// Always 0: a zero the shader compiler cannot see, which keeps the
        /// Kahan compensations from being folded away (real.wgsl `opaque`).
        zero: u32,
        pad1: u32,
    }
}

/// Invocations per workgroup of the `step` kernel.
pub const WORKGROUP_SIZE: u32 = 64;
/// `State::status` codes.
pub const STATUS_RUNNING: u32 = 0;
pub const STATUS_OK: u32 = 1;
pub const STATUS_DIVERGED: u32 = 2;
/// Divergence bounds of the reference's `run` (sim.rs MAX_SPEED_MPS, MAX_WHEEL_SPEED_RADPS).
pub const MAX_SPEED_MPS: f32 = 200.0;
pub const MAX_WHEEL_SPEED_RADPS: f32 = 5000.0;
/// Minimum load inside the lateral stiffness factor (reference tire.rs `FZ_FLOOR_N`).
pub const FZ_FLOOR_N: f32 = 1.0;

/// Active-set iterations of the friction solve (reference driveline.rs
/// `finish_driveline`, the literal 8 there).
pub const ACTIVE_SET_ITERATIONS: u32 = 8;
/// Fixed-point passes of the torque-dependent capacities per step (reference
/// sim.rs `TORQUE_PASSES`, private there).
pub const TORQUE_PASSES: u32 = 6;
/// Halvings of the drive-cycle segment search (cycle.wgsl `cycle_sample`):
/// enough for [`MAX_CYCLE_SAMPLES`] samples.
pub const CYCLE_SEARCH_STEPS: u32 = 16;
/// Most samples of a drive cycle the device runs (longer ones run on the CPU).
pub const MAX_CYCLE_SAMPLES: usize = (1 << CYCLE_SEARCH_STEPS) + 1;

/// A table of the reference as a WGSL `array<f32, N>` constant.
fn f32_array(x: &[f64]) -> String {
    let items: Vec<String> = x.iter().map(|v| f32_text(*v as f32)).collect();
    format!("array<f32, {}>({})", x.len(), items.join(", "))
}

/// Every constant the shaders use: (name, WGSL type, value text).
pub fn constants() -> Vec<(String, &'static str, String)> {
    let mut c: Vec<(String, &'static str, String)> = vec![
        ("WORKGROUP_SIZE".into(), "u32", format!("{WORKGROUP_SIZE}u")),
        ("MAX_PATCHES".into(), "u32", format!("{MAX_PATCHES}u")),
        ("N_METRICS".into(), "u32", format!("{N_METRICS}u")),
        ("STATUS_RUNNING".into(), "u32", format!("{STATUS_RUNNING}u")),
        ("STATUS_OK".into(), "u32", format!("{STATUS_OK}u")),
        (
            "STATUS_DIVERGED".into(),
            "u32",
            format!("{STATUS_DIVERGED}u"),
        ),
        ("MAX_SPEED_MPS".into(), "f32", f32_text(MAX_SPEED_MPS)),
        (
            "MAX_WHEEL_SPEED_RADPS".into(),
            "f32",
            f32_text(MAX_WHEEL_SPEED_RADPS),
        ),
        (
            "G_MPS2".into(),
            "f32",
            f32_text(diffsweep_reference::G_MPS2 as f32),
        ),
        (
            "FZ_FLOOR_N".into(),
            "f32",
            // reference/src/tire.rs FZ_FLOOR_N (private there; see docs/gpu.md).
            f32_text(FZ_FLOOR_N),
        ),
        (
            "COUPLING_NONE".into(),
            "u32",
            format!("{}u", dl::COUPLING_NONE),
        ),
        (
            "COUPLING_LOCKED".into(),
            "u32",
            format!("{}u", dl::COUPLING_LOCKED),
        ),
        (
            "COUPLING_VISCOUS".into(),
            "u32",
            format!("{}u", dl::COUPLING_VISCOUS),
        ),
        (
            "COUPLING_TORSEN".into(),
            "u32",
            format!("{}u", dl::COUPLING_TORSEN),
        ),
        (
            "COUPLING_CLUTCH".into(),
            "u32",
            format!("{}u", dl::COUPLING_CLUTCH),
        ),
        (
            "COUPLING_ACTIVE".into(),
            "u32",
            format!("{}u", dl::COUPLING_ACTIVE),
        ),
        (
            "LOCKED_CAPACITY_NM".into(),
            "f32",
            f32_text(dl::LOCKED_CAPACITY_NM as f32),
        ),
        (
            "VISCOUS_SPEED_FLOOR_RADPS".into(),
            "f32",
            f32_text(dl::VISCOUS_SPEED_FLOOR_RADPS as f32),
        ),
        (
            "ACTIVE_SET_ITERATIONS".into(),
            "u32",
            format!("{ACTIVE_SET_ITERATIONS}u"),
        ),
        ("TORQUE_PASSES".into(), "u32", format!("{TORQUE_PASSES}u")),
        (
            "NEWTON_TOLERANCE".into(),
            "f32",
            f32_text(diffsweep_reference::sim::NEWTON_TOLERANCE as f32),
        ),
        (
            "ROAD_UNIFORM".into(),
            "u32",
            format!("{}u", diffsweep_reference::road::ROAD_UNIFORM),
        ),
        (
            "ROAD_SPLIT".into(),
            "u32",
            format!("{}u", diffsweep_reference::road::ROAD_SPLIT),
        ),
        (
            "ROAD_TRANSITION".into(),
            "u32",
            format!("{}u", diffsweep_reference::road::ROAD_TRANSITION),
        ),
        (
            "ROAD_PATCHES".into(),
            "u32",
            format!("{}u", diffsweep_reference::road::ROAD_PATCHES),
        ),
    ];
    use diffsweep_reference::powertrain as pt;
    c.push((
        "CYCLE_SEARCH_STEPS".into(),
        "u32",
        format!("{CYCLE_SEARCH_STEPS}u"),
    ));
    c.push(("SOC_TAPER".into(), "f32", f32_text(pt::SOC_TAPER as f32)));
    c.push((
        "MOTOR_MAP_TORQUE".into(),
        "array<f32, 6>",
        f32_array(&pt::MOTOR_MAP_TORQUE),
    ));
    c.push((
        "MOTOR_MAP_SPEED".into(),
        "array<f32, 7>",
        f32_array(&pt::MOTOR_MAP_SPEED),
    ));
    c.push(("OCV_SOC".into(), "array<f32, 11>", f32_array(&pt::OCV_SOC)));
    c.push((
        "BSFC_TORQUE".into(),
        "array<f32, 6>",
        f32_array(&pt::BSFC_TORQUE),
    ));
    c.push((
        "BSFC_SPEED".into(),
        "array<f32, 7>",
        f32_array(&pt::BSFC_SPEED),
    ));
    c.push((
        "OCV_CURVE".into(),
        "array<f32, 11>",
        f32_array(&pt::OCV_CURVE),
    ));
    for (i, (_, name, _)) in Powertrain::ALL.iter().enumerate() {
        c.push((
            format!("POWERTRAIN_{}", name.to_uppercase()),
            "u32",
            format!("{i}u"),
        ));
    }
    for (i, (_, name, _)) in ManeuverKind::ALL.iter().enumerate() {
        c.push((
            format!("MANEUVER_{}", name.to_uppercase()),
            "u32",
            format!("{i}u"),
        ));
    }
    for (i, (_, name, _)) in SpeedControl::ALL.iter().enumerate() {
        c.push((
            format!("SPEED_CONTROL_{}", name.to_uppercase()),
            "u32",
            format!("{i}u"),
        ));
    }
    c.extend(metric_constants());
    c
}

/// WGSL types of the per-metric tables.
static PER_METRIC_U32: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| format!("array<u32, {N_METRICS}>"));
static PER_METRIC_F32: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| format!("array<f32, {N_METRICS}>"));

/// The metric table for the shaders: each metric's index (M_*), the codes of
/// the reductions, finishes and NaN rules (positions in their `ALL`), and per
/// metric its reduction, per-step scale, finish, finish source and NaN rule.
fn metric_constants() -> Vec<(String, &'static str, String)> {
    use diffsweep_reference::{Finish, NanRule, Reduction};
    let mut c: Vec<(String, &'static str, String)> = Vec::new();
    for (i, def) in METRICS.iter().enumerate() {
        c.push((metric_const(def.name), "u32", format!("{i}u")));
    }
    vocabulary_codes("REDUCTION", Reduction::ALL, &mut c);
    vocabulary_codes("FINISH", Finish::ALL, &mut c);
    vocabulary_codes("NAN_RULE", NanRule::ALL, &mut c);
    let per_metric = |code: &dyn Fn(&MetricDef) -> usize| -> String {
        let items: Vec<String> = METRICS.iter().map(|d| format!("{}u", code(d))).collect();
        format!("array<u32, {N_METRICS}>({})", items.join(", "))
    };
    let ty: &'static str = &PER_METRIC_U32;
    type Code<'a> = &'a dyn Fn(&MetricDef) -> usize;
    let tables: [(&str, Code); 4] = [
        ("METRIC_REDUCTION", &|d| {
            code_of(Reduction::ALL, d.reduction)
        }),
        ("METRIC_FINISH", &|d| code_of(Finish::ALL, d.finish)),
        // A metric without a source names itself (never read).
        ("METRIC_OF", &|d| {
            d.of.map_or_else(
                || Metric::by_name(d.name).expect("in METRICS"),
                |src| src as usize,
            )
        }),
        ("METRIC_NAN_RULE", &|d| code_of(NanRule::ALL, d.defined)),
    ];
    for (name, code) in tables {
        c.push((name.into(), ty, per_metric(code)));
    }
    let scales: Vec<f64> = METRICS.iter().map(|d| d.step_scale()).collect();
    c.push((
        "METRIC_STEP_SCALE".into(),
        &PER_METRIC_F32,
        f32_array(&scales),
    ));
    c
}

/// A vocabulary's codes as WGSL constants: `PREFIX_NAME` = its position in `ALL`.
fn vocabulary_codes<V>(
    prefix: &str,
    all: &[(V, &str, &str)],
    c: &mut Vec<(String, &'static str, String)>,
) {
    for (i, (_, name, _)) in all.iter().enumerate() {
        c.push((
            format!("{prefix}_{}", name.to_uppercase()),
            "u32",
            format!("{i}u"),
        ));
    }
}

/// The code of a vocabulary value: its position in `ALL`.
fn code_of<V: PartialEq>(all: &[(V, &str, &str)], v: V) -> usize {
    all.iter()
        .position(|x| x.0 == v)
        .expect("every value is in ALL")
}

/// Name of a metric's index constant in WGSL: `M_` + the column name in capitals.
pub fn metric_const(column: &str) -> String {
    format!("M_{}", column.to_uppercase())
}

/// An f32 as a WGSL literal that parses back to the same value.
fn f32_text(x: f32) -> String {
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// The WGSL text of every shared struct and constant (the first part of every
/// shader; checked in as `shaders/shared/layout.wgsl`).
pub fn wgsl_layout() -> String {
    let mut w = String::new();
    w.push_str(
        "// GENERATED from host/src/gpu/layout.rs: do not edit. Regenerate with\n\
         // DIFFSWEEP_BLESS=1 cargo test --release --test gpu_layout\n\
         // (tests/gpu_layout.rs checks that this file is current and that naga\n\
         // lays every member out where Rust does).\n\n",
    );
    for (name, ty, value) in constants() {
        w.push_str(&format!("const {name}: {ty} = {value};\n"));
    }
    for s in structs() {
        w.push('\n');
        for line in s.doc.lines() {
            w.push_str(&format!("//{line}\n"));
        }
        w.push_str(&format!("struct {} {{\n", s.name));
        for m in &s.members {
            if !m.doc.is_empty() {
                for line in m.doc.lines() {
                    w.push_str(&format!("    //{line}\n"));
                }
            }
            w.push_str(&format!("    {}: {},\n", m.name, m.wgsl));
        }
        w.push_str("}\n");
    }
    w
}

fn b2u(b: bool) -> u32 {
    u32::from(b)
}

fn pack_surface(s: &SurfaceCoef<f32>) -> SurfaceCoef32 {
    SurfaceCoef32 {
        b: s.b,
        c: s.c,
        d: s.d,
        e: s.e,
    }
}

/// Code of a maneuver: its position in [`ManeuverKind::ALL`] (MANEUVER_* in WGSL).
pub fn maneuver_code(k: ManeuverKind) -> u32 {
    ManeuverKind::ALL
        .iter()
        .position(|(v, _, _)| *v == k)
        .expect("every maneuver is in ManeuverKind::ALL") as u32
}

/// Code of a powertrain: its position in [`Powertrain::ALL`] (POWERTRAIN_* in WGSL).
pub fn powertrain_code(k: Powertrain) -> u32 {
    Powertrain::ALL
        .iter()
        .position(|(v, _, _)| *v == k)
        .expect("every powertrain is in Powertrain::ALL") as u32
}

/// Whether the device simulates this powertrain (all four are ported).
pub fn powertrain_on_device(k: Powertrain) -> bool {
    matches!(
        k,
        Powertrain::Ideal
            | Powertrain::Electric
            | Powertrain::SeriesHybrid
            | Powertrain::Combustion
    )
}

/// Code of a speed control: its position in [`SpeedControl::ALL`].
pub fn speed_control_code(k: SpeedControl) -> u32 {
    SpeedControl::ALL
        .iter()
        .position(|(v, _, _)| *v == k)
        .expect("every speed control is in SpeedControl::ALL") as u32
}

/// Why a valid model cannot run on the device.
#[derive(Clone, Debug, PartialEq)]
pub enum PackError {
    /// More steps than the device's u32 step counter holds.
    TooManySteps(u64),
    /// A powertrain the shaders do not simulate (none at present: kept so
    /// that a new powertrain cannot reach the device unported).
    Powertrain(Powertrain),
    /// A drive cycle with more samples than the device's segment search covers.
    CycleTooLong(usize),
}

/// Pack a derived model (the reference's `Model::<f32>::new`) for the device.
///
/// Every powertrain, with or without a drive cycle (`mass` includes the
/// pack). `cycle_offset` is left 0: the host sets it per chunk, where the cycle's
/// samples lie in the chunk's cycle buffer ([`pack_cycle`]).
pub fn pack_model(m: &RefModel<f32>) -> Result<Model, PackError> {
    if !powertrain_on_device(m.pt.kind) {
        return Err(PackError::Powertrain(m.pt.kind));
    }
    let cycle_len = match (m.drive_cycle, m.driver.cycle) {
        (true, Some(c)) => {
            if c.time_s.len() > MAX_CYCLE_SAMPLES {
                return Err(PackError::CycleTooLong(c.time_s.len()));
            }
            c.time_s.len() as u32
        }
        _ => 0,
    };
    let n_steps = u32::try_from(m.n_steps).map_err(|_| PackError::TooManySteps(m.n_steps))?;
    if n_steps == u32::MAX {
        return Err(PackError::TooManySteps(m.n_steps));
    }
    let d = &m.driveline;
    let r = &m.road;
    let dr = &m.driver;
    let p = &m.pt;
    Ok(Model {
        mass: m.mass,
        yaw_inertia: m.yaw_inertia,
        a: m.a,
        b: m.b,
        wheelbase: m.wheelbase,
        cg_height: m.cg_height,
        transfer_alpha: m.transfer_alpha,
        half_track: m.half_track,
        wx: m.wx,
        wy: m.wy,
        drag_k: m.drag_k,
        drag_height: m.drag_height,
        f_roll: m.f_roll,
        sin_grade: m.sin_grade,
        cos_grade: m.cos_grade,
        jw: m.jw,
        r0: m.r0,
        c_z: m.c_z,
        c_alpha: m.c_alpha,
        exp_shape: m.exp_shape,
        tire_exponential: b2u(m.tire_exponential),
        quarter_car: b2u(m.quarter_car),
        fz_static: m.fz_static,
        m_sprung: m.m_sprung,
        m_unsprung: m.m_unsprung,
        k_s: m.k_s,
        c_s: m.c_s,
        k_t: m.k_t,
        c_t: m.c_t,
        driveline: DrivelineModel {
            c: d.c,
            jm: d.jm,
            eta: d.eta,
            peak_torque: d.peak_torque,
            peak_power: d.peak_power,
            max_speed: d.max_speed,
            final_front: d.final_front,
            final_rear: d.final_rear,
            has_couplings: b2u(d.has_couplings),
            torque_dependent: b2u(d.torque_dependent),
            coupling_kind: d.coupling.map(|c| c.kind),
            coupling_g: d.coupling.map(|c| c.g),
            visc_c: d.coupling.map(|c| c.visc_c),
            visc_n: d.coupling.map(|c| c.visc_n),
            bias_ka: d.coupling.map(|c| c.bias_ka),
            bias_kb: d.coupling.map(|c| c.bias_kb),
            preload: d.coupling.map(|c| c.preload),
            ramp: d.coupling.map(|c| c.ramp),
            active_gain: d.coupling.map(|c| c.active_gain),
            active_lag: d.coupling.map(|c| c.active_lag),
            active_max: d.coupling.map(|c| c.active_max),
        },
        road: RoadModel {
            kind: r.kind,
            n_patches: r.n_patches as u32,
            surf: [pack_surface(&r.surf[0]), pack_surface(&r.surf[1])],
            patch_rect: r.patch_rect,
            patch_surf: core::array::from_fn(|k| pack_surface(&r.patch_surf[k])),
            mu_scale_left: r.mu_scale_left,
            mu_scale_right: r.mu_scale_right,
            split_y: r.split_y,
            transition_x: r.transition_x,
            wave_amplitude: r.wave_amplitude,
            wave_number: r.wave_number,
        },
        driver: DriverModel {
            kind: maneuver_code(dr.kind),
            speed_control: speed_control_code(dr.speed_control),
            v_hold: dr.v_hold,
            throttle: dr.throttle,
            pedal_rise: dr.pedal_rise,
            amplitude: dr.amplitude,
            rate: dr.rate,
            t0: dr.t0,
            dwell: dr.dwell,
            freq: dr.freq,
            radius: dr.radius,
            speed_kp: dr.speed_kp,
            speed_ki: dr.speed_ki,
            yaw_kp: dr.yaw_kp,
            yaw_ki: dr.yaw_ki,
            wheelbase: dr.wheelbase,
            cycle_kp: dr.cycle_kp,
            cycle_ki: dr.cycle_ki,
            cycle_kd: dr.cycle_kd,
            cycle_ff: dr.cycle_ff,
            mass: dr.mass,
            drag_k: dr.drag_k,
            roll_force: dr.roll_force,
            grade_force: dr.grade_force,
            v_roll_floor: dr.v_roll_floor,
        },
        dt: m.dt,
        n_steps,
        newton_iterations: m.newton_iterations,
        slip_limit: m.slip_limit,
        tc_rate: m.tc_rate,
        v_floor: m.v_floor,
        v_roll_floor: m.v_roll_floor,
        v0: m.v0,
        v_target: m.v_target,
        duration: m.duration,
        spin_out_sideslip: m.spin_out_sideslip,
        grip_threshold: m.grip_threshold,
        pt: PowertrainModel {
            kind: powertrain_code(p.kind),
            has_battery: b2u(p.has_battery),
            motor_eff: p.motor_eff,
            motor_peak_torque: p.motor_peak_torque,
            motor_max_speed: p.motor_max_speed,
            capacity_as: p.capacity_as,
            v_nom: p.v_nom,
            r_int: p.r_int,
            p_discharge: p.p_discharge,
            p_charge: p.p_charge,
            eta_coulomb: p.eta_coulomb,
            soc0: p.soc0,
            aux: p.aux,
            soc_min: p.soc_min,
            soc_max: p.soc_max,
            brake_max: p.brake_max,
            brake_share: p.brake_share,
            regen_fade: p.regen_fade,
            e_pmax: p.e_pmax,
            e_wp: p.e_wp,
            e_wmax: p.e_wmax,
            e_stall: p.e_stall,
            e_idle: p.e_idle,
            e_inertia: p.e_inertia,
            e_friction: p.e_friction,
            bsfc_min: p.bsfc_min,
            bsfc: p.bsfc,
            idle_fuel: p.idle_fuel,
            fuel_density: p.fuel_density,
            g_power: p.g_power,
            g_speed: p.g_speed,
            g_eff: p.g_eff,
            g_crank: p.g_crank,
            g_kp: p.g_kp,
            g_ki: p.g_ki,
            gears: p.gears,
            n_gears: p.n_gears,
            upshift: p.upshift,
            light_upshift: p.light_upshift,
            downshift: p.downshift,
            min_gear_time: p.min_gear_time,
            gb_eff: p.gb_eff,
        },
        sum_c: m.sum_c,
        brake_floor: m.brake_floor,
        drive_cycle: b2u(m.drive_cycle),
        cycle_offset: 0,
        cycle_len,
    })
}

/// A drive cycle's samples for the device's cycle buffer: (time, speed)
/// pairs rounded to f32, as the f32 reference's `T::from_f64` would.
pub fn pack_cycle(c: &DriveCycle) -> Vec<f32> {
    c.time_s
        .iter()
        .zip(&c.speed_mps)
        .flat_map(|(t, v)| [*t as f32, *v as f32])
        .collect()
}

/// The initial state: the reference's `State::initial`, packed.
pub fn pack_state(m: &RefModel<f32>) -> State {
    let s = RefState::initial(m);
    State {
        k: 0,
        status: STATUS_RUNNING,
        vx: s.vx,
        vy: s.vy,
        yaw_rate: s.yaw_rate,
        x: s.x,
        y: s.y,
        heading: s.heading,
        sin_heading: s.sin_heading,
        cos_heading: s.cos_heading,
        kx: s.kx,
        ky: s.ky,
        kheading: s.kheading,
        omega: s.omega,
        dvx: s.dvx,
        dvy: s.dvy,
        dyaw: s.dyaw,
        ax: s.ax,
        ay: s.ay,
        zs: s.zs,
        vzs: s.vzs,
        zu: s.zu,
        vzu: s.vzu,
        drv: DriverState {
            speed_int: s.drv.speed_int,
            yaw_int: s.drv.yaw_int,
            cycle_err_prev: s.drv.cycle_err_prev,
            saturated: b2u(s.drv.saturated),
        },
        tc_torque: s.tc_torque,
        stick: s.stick.map(b2u),
        clutch_cap: s.clutch_cap,
        diff_input: s.diff_input,
        diff_input_prev: s.diff_input_prev,
        soc: s.pt.soc,
        soc_comp: 0.0,
        p_gen: s.pt.p_gen,
        engine_speed: s.pt.engine_speed,
        engine_on: b2u(s.pt.engine_on),
        genset_int: s.pt.speed_int,
        gear: s.pt.gear,
        gear_steps: 0,
        vx_comp: 0.0,
        vy_comp: 0.0,
        yaw_rate_comp: 0.0,
        heading_comp: 0.0,
        x_comp: 0.0,
        y_comp: 0.0,
        kheading_comp: 0.0,
        kx_comp: 0.0,
        ky_comp: 0.0,
    }
}

/// The initial accumulator: the reference's `Accumulator::<f32>::new`
/// (infinity, which WGSL may assume away, as f32::MAX).
pub fn pack_accumulator(m: &RefModel<f32>) -> Accumulator {
    let a = RefAccumulator::new(m);
    Accumulator {
        m: a.m,
        comp: a.comp,
        peak_beta_backward: a.peak_beta_backward,
        tan_spin: a.tan_spin.min(f32::MAX),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_literals_round_trip() {
        for x in [200.0f32, 9.81, 1.0, 5000.0, 1e-9, f32::MAX] {
            let t = f32_text(x);
            assert_eq!(t.parse::<f32>().unwrap(), x, "{t}");
            assert!(t.contains('.') || t.contains('e'), "{t}");
        }
    }

    #[test]
    fn no_padding_anywhere() {
        for s in structs() {
            let mut end = 0;
            for m in &s.members {
                assert_eq!(m.offset, end, "{}.{} is not packed", s.name, m.name);
                end += m.size;
            }
            assert_eq!(end, s.size, "{} has tail padding", s.name);
            assert_eq!(s.align, 4, "{} is not 4-aligned", s.name);
        }
    }
}
