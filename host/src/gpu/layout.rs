//! What the host and the shaders share, as the shaders see it: the WGSL
//! declarations of the model's structs and the constants, and the GPU-only
//! glue (the metric accumulator, the outcome, the dispatch parameters).
//!
//! The model's structs are declared once, in the reference
//! (`diffsweep_reference::layout::model_structs!`): the CPU struct, its Pod
//! twin (`ModelGpu`, `StateGpu`, …, uploaded byte for byte), the description
//! of the twin's members and the conversion (`to_gpu`). [`wgsl_layout`] writes
//! the WGSL declarations of every struct of [`structs`] (shared, naga-checked)
//! and [`local_structs`] (what a step computes, private memory) and every
//! constant of [`constants`], each from the reference's own public constant
//! or vocabulary; the result is checked in as `shaders/shared/layout.wgsl`.
//! `tests/gpu_layout.rs` reads every member's offset and size back from the
//! compiled WGSL with naga and compares it with `offset_of!`/`size_of`.
//!
//! Rules that keep the layout trivially identical on both sides: every member
//! is a 4-byte scalar (`f32`, `u32`), a fixed array of them, or another shared
//! struct (or an array of those). There is no `vec3` and no `vec4` in shared
//! structs, so every alignment is 4 and neither side inserts padding.
//!
//! Adding a field to the model: add it, with its doc and unit, to the struct's
//! declaration in `reference/` and set it where the struct is built (e.g.
//! `Model::new`); the Pod twin, the conversion and the WGSL follow
//! (regenerate the layout file: `DIFFSWEEP_BLESS=1 cargo test --release --test
//! gpu_layout`).

use core::mem::{align_of, offset_of, size_of};

use diffsweep_reference::accumulate::Accumulator as RefAccumulator;
use diffsweep_reference::cycle::DriveCycle;
use diffsweep_reference::driveline::{self as dl, gpu::CouplingModelGpu, gpu::DrivelineModelGpu};
use diffsweep_reference::driver::{
    self as dr,
    gpu::{DriverModelGpu, DriverStateGpu},
};
use diffsweep_reference::layout::{code_constants, Code};
pub use diffsweep_reference::layout::{Member, StructInfo, Wgsl as WgslType};
use diffsweep_reference::powertrain::{
    self as pt,
    gpu::{PowertrainModelGpu, PowertrainStateGpu},
    PowertrainOut,
};
use diffsweep_reference::road::gpu::{RoadModelGpu, SurfaceCoefGpu};
use diffsweep_reference::sim::{
    self,
    gpu::{ModelGpu, StateGpu},
};
use diffsweep_reference::tire::{self, TireOut};
use diffsweep_reference::{
    DiffKind, Finish, ManeuverKind, Metric, MetricDef, Model as RefModel, NanRule, Powertrain,
    Reduction, RoadKind, SpeedControl, State as RefState, StepOut, MAX_PATCHES, METRICS, N_METRICS,
};

/// Everything the step reads, one per variant (the reference's `Model<f32>`).
pub type Model = ModelGpu;
/// The integrated state of one variant, kept on the device across dispatches
/// (the reference's `State<f32>`).
pub type State = StateGpu;

/// The GPU-only structs (no reference twin): the Rust struct (Pod) and the
/// description of its members.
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

        /// The GPU-only structs, in declaration order.
        fn glue_structs() -> Vec<StructInfo> {
            vec![ $( $name::info(), )* ]
        }
    };
}

gpu_structs! {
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

/// Every struct shared with the host, dependencies first: the model's (from
/// the reference's declarations) and the GPU-only glue.
pub fn structs() -> Vec<StructInfo> {
    let mut s = vec![
        SurfaceCoefGpu::info(),
        tire::gpu::TireAxleModelGpu::info(),
        CouplingModelGpu::info(),
        DrivelineModelGpu::info(),
        RoadModelGpu::info(),
        DriverModelGpu::info(),
        PowertrainModelGpu::info(),
        ModelGpu::info(),
        DriverStateGpu::info(),
        PowertrainStateGpu::info(),
        StateGpu::info(),
    ];
    s.extend(glue_structs());
    s
}

/// The structs of what a step computes (private memory, not shared with the
/// host), dependencies first.
pub fn local_structs() -> Vec<StructInfo> {
    vec![
        TireOut::<f32>::info(),
        PowertrainOut::<f32>::info(),
        StepOut::<f32>::info(),
    ]
}

/// Invocations per workgroup of the `step` kernel.
pub const WORKGROUP_SIZE: u32 = 64;
/// `State::status` codes.
pub const STATUS_RUNNING: u32 = 0;
pub const STATUS_OK: u32 = 1;
pub const STATUS_DIVERGED: u32 = 2;
/// The reference's iteration counts, as the loop-budget arithmetic reads them.
pub const ACTIVE_SET_ITERATIONS: u32 = dl::ACTIVE_SET_ITERATIONS as u32;
pub const TORQUE_PASSES: u32 = sim::TORQUE_PASSES as u32;
/// Halvings of the drive-cycle segment search (cycle.wgsl `cycle_sample`):
/// enough for [`MAX_CYCLE_SAMPLES`] samples.
pub const CYCLE_SEARCH_STEPS: u32 = 16;
/// Most samples of a drive cycle the device runs (longer ones run on the CPU).
pub const MAX_CYCLE_SAMPLES: usize = (1 << CYCLE_SEARCH_STEPS) + 1;

/// A constant as (name, WGSL type, value text).
type Constant = (String, &'static str, String);

fn u32_const(name: &str, v: u32) -> Constant {
    (name.into(), "u32", format!("{v}u"))
}

/// A reference constant (f64), rounded once to f32.
fn f32_const(name: &str, v: f64) -> Constant {
    (name.into(), "f32", f32_text(v as f32))
}

/// A table of the reference as a WGSL `array<f32, N>` constant.
fn f32_array(name: &str, x: &[f64]) -> Constant {
    let items: Vec<String> = x.iter().map(|v| f32_text(*v as f32)).collect();
    (
        name.into(),
        match x.len() {
            6 => "array<f32, 6>",
            7 => "array<f32, 7>",
            11 => "array<f32, 11>",
            n => panic!("no WGSL table type for {n} elements"),
        },
        format!("array<f32, {}>({})", x.len(), items.join(", ")),
    )
}

/// Every constant the shaders use, each from its reference (or GPU glue)
/// constant of the same name.
pub fn constants() -> Vec<Constant> {
    let mut c = vec![
        u32_const("WORKGROUP_SIZE", WORKGROUP_SIZE),
        u32_const("MAX_PATCHES", MAX_PATCHES as u32),
        u32_const("ROUGH_BANDS", diffsweep_reference::road::ROUGH_BANDS as u32),
        u32_const("N_METRICS", N_METRICS as u32),
        u32_const("STATUS_RUNNING", STATUS_RUNNING),
        u32_const("STATUS_OK", STATUS_OK),
        u32_const("STATUS_DIVERGED", STATUS_DIVERGED),
        u32_const("CYCLE_SEARCH_STEPS", CYCLE_SEARCH_STEPS),
        f32_const("MAX_SPEED_MPS", sim::MAX_SPEED_MPS),
        f32_const("MAX_WHEEL_SPEED_RADPS", sim::MAX_WHEEL_SPEED_RADPS),
        f32_const("G_MPS2", diffsweep_reference::G_MPS2),
        // 2π and 180/π rounded to f32, as the reference's `T::from_f64(..)` does.
        f32_const("TWO_PI", core::f64::consts::TAU),
        f32_const("DEG_PER_RAD", 180.0 / core::f64::consts::PI),
        f32_const("FZ_FLOOR_N", tire::FZ_FLOOR_N),
        f32_const(
            "SMOOTHING_TIME_S",
            diffsweep_reference::metrics::SMOOTHING_TIME_S,
        ),
        f32_const("LOCKED_CAPACITY_NM", dl::LOCKED_CAPACITY_NM),
        f32_const("VISCOUS_SPEED_FLOOR_RADPS", dl::VISCOUS_SPEED_FLOOR_RADPS),
        u32_const("ACTIVE_SET_ITERATIONS", ACTIVE_SET_ITERATIONS),
        u32_const("TORQUE_PASSES", TORQUE_PASSES),
        f32_const("NEWTON_TOLERANCE", sim::NEWTON_TOLERANCE),
        f32_const("SOC_TAPER", pt::SOC_TAPER),
        f32_const("ENGINE_TAPER", pt::ENGINE_TAPER),
        f32_const("TORQUE_SCALE_FLOOR_NM", pt::TORQUE_SCALE_FLOOR_NM),
        f32_const("ELECTRIC_SPEED_FLOOR_RADPS", pt::ELECTRIC_SPEED_FLOOR_RADPS),
        f32_const("R_INT_FLOOR_OHM", pt::R_INT_FLOOR_OHM),
        f32_const("MATCHED_POWER_SHARE", pt::MATCHED_POWER_SHARE),
        f32_const("ENGINE_TORQUE_FLOOR_NM", pt::ENGINE_TORQUE_FLOOR_NM),
        f32_const(
            "ENGINE_FRICTION_SPEED_RADPS",
            pt::ENGINE_FRICTION_SPEED_RADPS,
        ),
        f32_const("MU_FZ_FLOOR_N", tire::MU_FZ_FLOOR_N),
        f32_const("MU_FLOOR", tire::MU_FLOOR),
        f32_const("TANH_ARG_LIMIT", tire::TANH_ARG_LIMIT),
        f32_const("MU_LOAD_FLOOR", tire::MU_LOAD_FLOOR),
        f32_const("RELAX_EXP_LIMIT", tire::RELAX_EXP_LIMIT),
        f32_const("R_BX1", tire::R_BX1),
        f32_const("R_BX2", tire::R_BX2),
        f32_const("R_BY1", tire::R_BY1),
        f32_const("R_BY2", tire::R_BY2),
        f32_const("SINE_DWELL_SECOND_PEAK", dr::SINE_DWELL_SECOND_PEAK),
        f32_const("PEDAL_RISE_FLOOR_S", dr::PEDAL_RISE_FLOOR_S),
        f32_const("LANE_PREVIEW_FLOOR_M", dr::LANE_PREVIEW_FLOOR_M),
        f32_const("LANE_HOLD_STEER_LIMIT_RAD", dr::LANE_HOLD_STEER_LIMIT_RAD),
        f32_const("MOTOR_SPEED_FLOOR_RADPS", dl::MOTOR_SPEED_FLOOR_RADPS),
        f32_const("MOTOR_TAPER", dl::MOTOR_TAPER),
        f32_const("TC_SLIP_RATE_FLOOR", sim::TC_SLIP_RATE_FLOOR),
        f32_const("TORQUE_PASS_TOLERANCE", sim::TORQUE_PASS_TOLERANCE),
        f32_const("DEMAND_DIVISOR_FLOOR", sim::DEMAND_DIVISOR_FLOOR),
        f32_array("MOTOR_MAP_TORQUE", &pt::MOTOR_MAP_TORQUE),
        f32_array("MOTOR_MAP_SPEED", &pt::MOTOR_MAP_SPEED),
        f32_array("OCV_SOC", &pt::OCV_SOC),
        f32_array("OCV_CURVE", &pt::OCV_CURVE),
        f32_array("BSFC_TORQUE", &pt::BSFC_TORQUE),
        f32_array("BSFC_SPEED", &pt::BSFC_SPEED),
    ];
    c.extend(code_constants::<DiffKind>());
    c.extend(code_constants::<RoadKind>());
    c.extend(code_constants::<Powertrain>());
    c.extend(code_constants::<ManeuverKind>());
    c.extend(code_constants::<SpeedControl>());
    c.extend(metric_constants());
    c
}

/// The metric table for the shaders: each metric's index (M_*), the codes of
/// the reductions, finishes and NaN rules, and per metric its reduction,
/// per-step scale, finish, finish source and NaN rule.
fn metric_constants() -> Vec<Constant> {
    let mut c: Vec<Constant> = METRICS
        .iter()
        .enumerate()
        .map(|(i, def)| u32_const(&metric_const(def.name), i as u32))
        .collect();
    c.extend(code_constants::<Reduction>());
    c.extend(code_constants::<Finish>());
    c.extend(code_constants::<NanRule>());
    type CodeOf<'a> = &'a dyn Fn(&MetricDef) -> u32;
    let tables: [(&str, CodeOf); 4] = [
        ("METRIC_REDUCTION", &|d| d.reduction.code()),
        ("METRIC_FINISH", &|d| d.finish.code()),
        // A metric without a source names itself (never read).
        ("METRIC_OF", &|d| {
            d.of.map_or_else(
                || Metric::by_name(d.name).expect("in METRICS") as u32,
                |src| src as u32,
            )
        }),
        ("METRIC_NAN_RULE", &|d| d.defined.code()),
    ];
    for (name, code) in tables {
        let items: Vec<String> = METRICS.iter().map(|d| format!("{}u", code(d))).collect();
        c.push((
            name.into(),
            &PER_METRIC_U32,
            format!("array<u32, {N_METRICS}>({})", items.join(", ")),
        ));
    }
    c.extend(METRICS.iter().enumerate().map(|(i, d)| metric_row(i, d)));
    c
}

/// WGSL of the struct of [`metric_row`]'s constants.
const METRIC_ROW_STRUCT: &str =
    "\n// One metric's row as `metrics_reduce` reads it: index, reduction code and\n\
// factor on signal · dt. Passed as a constant at each call, so the reduction\n\
// is chosen when the shader is compiled.\n\
struct MetricRow {\n    index: u32,\n    reduction: u32,\n    step_scale: f32,\n}\n";

/// `ROW_<COLUMN>`: metric `i`'s index, reduction and step scale as one constant.
fn metric_row(i: usize, d: &MetricDef) -> Constant {
    (
        metric_row_const(d.name),
        "MetricRow",
        format!(
            "MetricRow({i}u, {}u, {})",
            d.reduction.code(),
            f32_text(d.step_scale() as f32)
        ),
    )
}

/// WGSL types of the per-metric tables.
static PER_METRIC_U32: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| format!("array<u32, {N_METRICS}>"));

/// Name of a metric's row constant in WGSL (`metrics_reduce`'s argument):
/// `ROW_` + the column name in capitals.
pub fn metric_row_const(column: &str) -> String {
    format!("ROW_{}", column.to_uppercase())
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

/// The WGSL declaration of one struct, with its doc.
fn wgsl_struct(w: &mut String, s: &StructInfo) {
    w.push('\n');
    for line in s.doc.lines() {
        w.push_str(&format!("//{line}\n"));
    }
    w.push_str(&format!("struct {} {{\n", s.name));
    for m in &s.members {
        // The member's doc as one trailing comment: the declaration reads
        // one member per line.
        let doc: Vec<&str> = m.doc.lines().map(str::trim).collect();
        let doc = doc.join(" ");
        if doc.is_empty() {
            w.push_str(&format!("    {}: {},\n", m.name, m.wgsl));
        } else {
            w.push_str(&format!("    {}: {}, // {doc}\n", m.name, m.wgsl));
        }
    }
    w.push_str("}\n");
}

/// The WGSL text of every struct and constant (the first part of every
/// shader; checked in as `shaders/shared/layout.wgsl`).
pub fn wgsl_layout() -> String {
    let mut w = String::new();
    w.push_str(
        "// GENERATED from the reference's model_structs! declarations and\n\
         // constants by host/src/gpu/layout.rs: do not edit. Regenerate with\n\
         // DIFFSWEEP_BLESS=1 cargo test --release --test gpu_layout\n\
         // (tests/gpu_layout.rs checks that this file is current and that naga\n\
         // lays every member out where Rust does).\n\n",
    );
    for (name, ty, value) in constants() {
        w.push_str(&format!("const {name}: {ty} = {value};\n"));
    }
    for s in structs() {
        wgsl_struct(&mut w, &s);
    }
    w.push_str(METRIC_ROW_STRUCT);
    w.push_str("\n// What one step computes: in private memory, not shared with the host.\n");
    for s in local_structs() {
        wgsl_struct(&mut w, &s);
    }
    w
}

/// Why a valid model cannot run on the device.
#[derive(Clone, Debug, PartialEq)]
pub enum PackError {
    /// More steps than the device's u32 step counter holds.
    TooManySteps(u64),
    /// A drive cycle with more samples than the device's segment search covers.
    CycleTooLong(usize),
}

/// Pack a derived model (the reference's `Model::<f32>::new`) for the device:
/// its `to_gpu`, with the step count and the cycle length checked.
/// `cycle_offset` is left 0: the host sets it per chunk, where the cycle's
/// samples lie in the chunk's cycle buffer ([`pack_cycle`]).
pub fn pack_model(m: &RefModel<f32>) -> Result<Model, PackError> {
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
    Ok(Model {
        n_steps,
        cycle_offset: 0,
        cycle_len,
        ..m.to_gpu()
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

/// The initial state: the reference's `State::initial`, packed (step 0,
/// running, the compensations and the gear's step count 0).
pub fn pack_state(m: &RefModel<f32>) -> State {
    State {
        k: 0,
        status: STATUS_RUNNING,
        ..RefState::initial(m).to_gpu()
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
