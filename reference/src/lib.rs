//! # diffsweep-reference
//!
//! The CPU reference implementation of the diffsweep vehicle model: a planar
//! four-wheel vehicle with load transfer, four wheel-spin degrees of freedom,
//! magic-formula (or exponential) tires, a road with per-wheel friction, and a
//! motor-driven driveline of open differentials. It is the default backend and
//! the oracle the WGSL shaders are checked against. It has no GPU dependency.
//!
//! The equations, units, step order and sources are in `docs/model.md`.
//! Reading files (TOML, CSV) and writing the documentation tables live apart
//! from the physics, in [`io`].
//!
//! ```
//! use diffsweep_reference::*;
//! let params = preset("suv").unwrap();
//! let cfg = Config::for_maneuver(ManeuverKind::Launch);
//! let r = simulate::<f64>(&params, &cfg, &RunOptions::default());
//! assert_eq!(r.status, Status::Ok);
//! assert!(r.get(Metric::FinalSpeed) > 20.0);
//! ```

// Index loops over the four wheels mirror the WGSL kernels line by line (WGSL
// has no iterators), so the two can be read side by side.
#![allow(clippy::needless_range_loop)]

pub mod accumulate;
pub mod batch;
pub mod config;
pub mod consistency;
pub mod cycle;
pub mod driveline;
pub mod driver;
pub mod io;
pub mod lanes;
pub mod layout;
pub mod maps;
pub mod metrics;
pub mod params;
pub mod plausibility;
pub mod powertrain;
pub mod presets;
pub mod real;
pub mod road;
pub mod sim;
pub mod stability;
pub mod step;
pub mod tire;
pub mod trace;
mod util;

/// Standard gravity (m/s²).
pub const G_MPS2: f64 = 9.81;

pub use batch::{simulate_batch, simulate_batch_with_threads, Variant};
pub use config::{
    layout_preset, Config, DiffKind, Drive, Layout, LayoutPreset, MagicFormula, ManeuverKind,
    Patch, Powertrain, RoadKind, RoadSpec, SpeedControl, Surface, TireModel, Vertical,
    LAYOUT_PRESETS, MAX_PATCHES,
};
pub use cycle::{builtin_cycle, DriveCycle, BUILTIN_CYCLES};
pub use io::files::{FileError, Source};
pub use io::vehicle::{load_vehicle, load_vehicle_with_inputs};
/// The file readers under their earlier paths (`files::Source`, ...).
pub use io::{doc_tables, files};
pub use metrics::{
    Finish, Goal, Metric, MetricDef, NanRule, Reduction, Tolerance, ToleranceRule, KWH_PER_J,
    METRICS, N_METRICS,
};
pub use params::{param_def, ParamDef, ParamError, Params, PARAMS};
pub use presets::{preset, preset_names, PRESETS};
pub use real::{Mask, Num, Real};
pub use sim::{
    run, run_duration_s, run_steps, simulate, step, Model, RunOptions, State, Status, StepOut,
    VariantResult,
};
pub use trace::{Channel, ChannelDef, Trace, CHANNELS, N_CHANNELS};
pub use util::{closest, edit_distance};
