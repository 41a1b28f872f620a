//! `diffsweep sensitivity`: variance-based (Sobol) sensitivity indices of the
//! metrics, and of the paired differences between layouts, from the results
//! of a sweep run with the Saltelli design (docs/sensitivity.md).
//!
//! [`design`] is the sampler (`sampler = "saltelli"`): which sample index is
//! which row of A, B and their mixes. [`analysis`] reads the rows back into
//! those matrices per metric and layout (and per pair of layouts, as paired
//! differences), dropping incomplete base samples; [`estimate`] computes the
//! indices and their bootstrap intervals; [`warnings`] flags what is not to
//! be trusted; [`render`] writes the terminal table, Markdown and JSON;
//! [`plots`] the tornado charts.

use std::path::PathBuf;

use anyhow::ensure;

use crate::compare::outputs::{write_text, OutputArgs};

pub mod analysis;
pub mod design;
pub mod estimate;
pub mod plots;
pub mod render;
mod warnings;

pub use analysis::{analyze, Options, Report};

/// Options of `diffsweep sensitivity` (the CLI wires these names as they are).
#[derive(clap::Args, Debug, Clone)]
pub struct SensitivityArgs {
    /// Result files (Parquet, from a sweep with sampler = "saltelli") or
    /// directories of them; shards of one run are joined.
    #[arg(required = true, value_name = "RESULTS")]
    pub results: Vec<PathBuf>,

    /// Metric to analyse (repeat or separate with commas); every metric with
    /// a value by default.
    #[arg(long = "metric", value_name = "NAME", value_delimiter = ',')]
    pub metrics: Vec<String>,

    /// Also estimate second-order indices (the sweep needs
    /// `[sensitivity] second_order = true`).
    #[arg(long)]
    pub second_order: bool,

    #[command(flatten)]
    pub output: OutputArgs,

    /// Bootstrap resamples (of the base samples) for the intervals.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub resamples: usize,

    /// Seed of the bootstrap (the same seed and data give the same intervals).
    #[arg(long, value_name = "SEED", default_value_t = 7)]
    pub seed: u64,

    /// Confidence level of every interval.
    #[arg(long, value_name = "LEVEL", default_value_t = 0.95)]
    pub confidence: f64,

    /// Warn about indices whose interval is wider than this.
    #[arg(long, value_name = "WIDTH", default_value_t = 0.1)]
    pub max_width: f64,

    /// Do not print the terminal table.
    #[arg(long)]
    pub quiet: bool,
}

impl Options {
    /// Validate the command-line options.
    pub fn from_args(a: &SensitivityArgs) -> anyhow::Result<Self> {
        let c = a.confidence;
        ensure!(
            c > 0.0 && c < 1.0,
            "--confidence {c}: must be strictly between 0 and 1"
        );
        let n = a.resamples;
        ensure!(
            n >= 2,
            "--resamples {n}: at least 2 are needed for an interval"
        );
        let w = a.max_width;
        ensure!(w > 0.0, "--max-width {w}: must be positive");
        Ok(Options {
            metrics: a.metrics.clone(),
            boot: estimate::Bootstrap {
                resamples: a.resamples,
                confidence: a.confidence,
                seed: a.seed,
            },
            second_order: a.second_order,
            max_width: a.max_width,
        })
    }
}

/// A bad option or input file: exit code 2 (the whole cause chain in one message).
fn bad_input(e: anyhow::Error) -> anyhow::Error {
    crate::cli::UsageError(format!("{e:#}")).into()
}

/// Run `diffsweep sensitivity`.
pub fn run(args: &SensitivityArgs) -> anyhow::Result<()> {
    crate::compare::outputs::catch_interrupts()?;
    let opts = Options::from_args(args).map_err(bad_input)?;
    args.output.check_writable(&args.results)?;
    let ds = crate::compare::data::load(&args.results).map_err(bad_input)?;
    let report = analyze(&ds, &opts).map_err(bad_input)?;
    if !args.quiet {
        crate::cli::print_stdout(&render::terminal(&report))?;
    }
    let plot_dir = args.output.plot_dir();
    let figures = match &plot_dir {
        Some(dir) => plots::draw_all(&report, dir)?,
        None => Vec::new(),
    };
    if args.output.json.is_some() {
        args.output.write_json(render::json(&report)?)?;
    }
    if let Some(path) = &args.output.report {
        write_text(
            path,
            &render::markdown(&report, &figures, path),
            "the report",
        )?;
    }
    Ok(())
}
