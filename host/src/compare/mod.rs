//! `diffsweep compare`: statistical comparison of layouts from result files.
//!
//! The pipeline is: [`data`] reads one or more Parquet result files (or a
//! directory of part files) into a [`data::Dataset`]; [`analysis`] groups the
//! rows (by `layout` unless told otherwise) and computes, per group and metric,
//! the summary statistics, bootstrap intervals, failure rates and the pairwise
//! tests (paired where the sweep used common random numbers); [`render`] turns
//! the result into the terminal table, the Markdown report and JSON; [`plots`]
//! draws the PNG and SVG figures. The statistics themselves are in [`stats`],
//! each checked against scipy in `tests/compare_scipy.rs`. What each number
//! means and when to trust it is in `docs/compare.md`.

use std::path::PathBuf;

pub mod analysis;
pub mod data;
pub mod outputs;
pub mod plots;
pub mod render;
pub mod stats;

pub use analysis::{analyze, Analysis, Options};
pub use data::{load, Dataset};
pub use outputs::OutputArgs;

/// Options of `diffsweep compare` (the CLI wires these names as they are).
#[derive(clap::Args, Debug, Clone)]
pub struct CompareArgs {
    /// Result files (Parquet, as written by `diffsweep run`), dataset folders
    /// (`run --shard`) or directories of part files.
    #[arg(required = true, value_name = "RESULTS")]
    pub results: Vec<PathBuf>,

    /// Compare the complete shards of a dataset folder that has missing,
    /// stale or stray parts (with a warning) instead of refusing it.
    #[arg(long)]
    pub allow_partial: bool,

    /// Column to group rows by: `layout`, any other column of the results, or `file`
    /// (the file a row came from).
    #[arg(long, value_name = "COLUMN", default_value = "layout")]
    pub by: String,

    /// Metric to compare (repeat or separate with commas); by default every
    /// metric that varies (see `--all`). A metric named here is always shown.
    #[arg(
        long = "metric",
        visible_alias = "metrics",
        value_name = "NAME",
        value_delimiter = ','
    )]
    pub metrics: Vec<String>,

    /// Compare every metric, also those NaN in every row or constant across
    /// rows (left out by default, and then not counted in the Holm family).
    #[arg(long, conflicts_with = "metrics")]
    pub all: bool,

    /// Compare every other group against this one only (default: every pair).
    #[arg(long, value_name = "LAYOUT")]
    pub baseline: Option<String>,

    #[command(flatten)]
    pub output: OutputArgs,

    /// A trace file (long form: `variant_id` then one column per channel) for the
    /// speed, yaw-rate and sideslip against time plots and the X–Y path.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,

    /// Most traced variants drawn per group in the trace plots.
    #[arg(long, value_name = "N", default_value_t = 6)]
    pub trace_max: usize,

    /// Varied parameter (column path, e.g. `vehicle.mass_kg`) to plot metrics
    /// against (repeatable); every varied parameter by default.
    #[arg(long = "x-param", value_name = "PATH", value_delimiter = ',')]
    pub x_params: Vec<String>,

    /// Bootstrap resamples for the intervals and the probability of being best.
    #[arg(long, value_name = "N", default_value_t = 2000)]
    pub resamples: usize,

    /// Seed of the bootstrap (the same seed and data give the same numbers).
    #[arg(long, value_name = "SEED", default_value_t = 7)]
    pub seed: u64,

    /// Confidence level of every interval.
    #[arg(long, value_name = "LEVEL", default_value_t = 0.95)]
    pub confidence: f64,

    /// Grip utilization above which a variant counts as having lost stability.
    #[arg(long, value_name = "K", default_value_t = 0.5)]
    pub grip_threshold: f64,

    /// Do not print the terminal table.
    #[arg(long)]
    pub quiet: bool,
}

/// A bad option or input file of `compare`: exit code 2 (the whole cause chain
/// in one message).
fn bad_input(e: anyhow::Error) -> anyhow::Error {
    crate::cli::UsageError(format!("{e:#}")).into()
}

/// The comparison `--json` writes, of `ds` (read with `args`' options, or
/// by [`load_dataset`]): the statistics the Python package returns.
pub fn json_of(mut ds: Dataset, args: &CompareArgs) -> anyhow::Result<String> {
    let opts = Options::from_args(args).map_err(bad_input)?;
    analysis::drop_failed_metrics(&mut ds);
    let an = analyze(&ds, &opts).map_err(bad_input)?;
    render::json(&an)
}

/// The dataset of `args.results`, read as `diffsweep compare` reads it.
pub fn load_dataset(args: &CompareArgs) -> anyhow::Result<Dataset> {
    let load = data::LoadOptions {
        by_file: args.by == "file",
        allow_partial: args.allow_partial,
    };
    data::load_with(&args.results, load).map_err(bad_input)
}

/// Run `diffsweep compare`.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    use anyhow::Context;
    crate::compare::outputs::catch_interrupts()?;
    let opts = Options::from_args(args).map_err(bad_input)?;
    let inputs: Vec<PathBuf> = args.results.iter().chain(&args.trace).cloned().collect();
    args.output.check_writable(&inputs)?;
    let load = data::LoadOptions {
        by_file: opts.by == "file",
        allow_partial: args.allow_partial,
    };
    let mut ds = data::load_with(&args.results, load).map_err(bad_input)?;
    analysis::drop_failed_metrics(&mut ds);
    let an = analyze(&ds, &opts).map_err(bad_input)?;
    if !args.quiet {
        crate::cli::print_stdout(&render::terminal(&an))?;
    }
    let plot_dir = args.output.plot_dir();
    let mut figures = Vec::new();
    if let Some(dir) = &plot_dir {
        let trace = match &args.trace {
            Some(p) => Some(
                data::load_trace(p)
                    .with_context(|| format!("reading trace {}", p.display()))
                    .map_err(bad_input)?,
            ),
            None => None,
        };
        figures = plots::draw_all(&ds, &an, trace.as_ref(), dir, &opts)?;
    }
    if args.output.json.is_some() {
        args.output.write_json(render::json(&an)?)?;
    }
    if let Some(path) = &args.output.report {
        outputs::write_text(path, &render::markdown(&an, &figures, path), "the report")?;
    }
    Ok(())
}
