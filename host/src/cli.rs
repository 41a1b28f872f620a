//! The `diffsweep` command line (docs/cli.md). Arguments are parsed by clap,
//! then validated into the sweep, plan and run configuration, so everything
//! passes one validation path. Exit codes: 0 success, 1 the run failed,
//! 2 bad input or usage (the error names the file, line and column).

use std::collections::BTreeSet;
use std::io::Write;
use std::ops::Range;
use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Args, Parser, Subcommand};
use diffsweep_reference::{
    DiffKind, Drive, FileError, Finish, ManeuverKind, Reduction, RoadKind, SpeedControl, Surface,
    TireModel, Vertical, CHANNELS, LAYOUT_PRESETS, METRICS, PARAMS, PRESETS,
};

use crate::backend::{self, BackendChoice, BackendUnavailable};
use crate::output::{OutputExists, OutputRefused};
use crate::runner::{self, CheckpointOptions, RunConfig};
use crate::sweep::{self, dist, Plan, SamplerKind, Sweep};

/// Declares a public error type that is one message, shown as it is
/// (`main` tells them apart by type to choose the exit code).
#[doc(hidden)]
#[macro_export]
macro_rules! message_error {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug)]
        pub struct $name(pub String);

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(&self.0)
            }
        }

        impl std::error::Error for $name {}
    };
}

message_error!(
    /// Bad usage: exit code 2.
    UsageError
);

fn usage(msg: impl Into<String>) -> anyhow::Error {
    UsageError(msg.into()).into()
}

const EXAMPLES: &str = "\
Examples:
  diffsweep run sweeps/quickstart.toml --out quickstart.parquet
  diffsweep check sweeps/seed002_case2_split.toml
  diffsweep presets
  diffsweep params

Sweep files are described in docs/sweeps.md, result files in docs/results.md.";

const RUN_EXAMPLES: &str = "\
Examples:
  diffsweep run sweeps/quickstart.toml --out quickstart.parquet
  diffsweep run sweeps/uab_fishhook.toml --out fishhook.parquet --samples 4096 --seed 7
  diffsweep run sweeps/quickstart.toml --out shard0.parquet --ids 0..256
  diffsweep run sweeps/quickstart.toml --out dataset --shard 3/8
  diffsweep run sweeps/quickstart.toml --out q.parquet --trace 0,5,10-12 --trace-out q_traces.parquet --force";

/// Monte Carlo design-space explorer for 4WD electric-vehicle drivelines.
#[derive(Parser, Debug)]
#[command(name = "diffsweep", version, after_help = EXAMPLES)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a sweep and write one Parquet row per variant.
    #[command(after_help = RUN_EXAMPLES)]
    Run(RunArgs),
    /// Validate a sweep file and print its plan without simulating.
    #[command(after_help = "Example:\n  diffsweep check sweeps/quickstart.toml")]
    Check(CheckArgs),
    /// List the vehicles, surfaces, road kinds, layouts, maneuvers and samplers.
    Presets,
    /// List every model parameter (the paths of [vary]), metric and trace channel.
    Params,
    /// List the GPU adapters (Vulkan) with their driver and key limits.
    Devices,
    /// Compare layouts statistically from result files.
    Compare(crate::compare::CompareArgs),
    /// Say which shards of a dataset folder are complete, missing or stale,
    /// and how to complete it (docs/cluster.md).
    #[command(after_help = "Example:\n  diffsweep status results/quickstart")]
    Status(crate::shard::StatusArgs),
    /// Sobol sensitivity indices of the metrics and of layout differences
    /// (results of a sweep with sampler = "saltelli").
    #[command(
        after_help = "Example:\n  diffsweep sensitivity split_mu.parquet --metric final_speed_mps --report sens.md"
    )]
    Sensitivity(crate::sensitivity::SensitivityArgs),
    /// Print the JSON Schema of sweep files (or vehicle files) for editors
    /// to complete and validate them (docs/schema.md).
    #[command(after_help = crate::sweep::schema::EXAMPLES)]
    Schema(crate::sweep::schema::SchemaArgs),
}

/// Options shared by `run` and `check`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// The sweep file (TOML; see docs/sweeps.md).
    #[arg(value_name = "SWEEP.toml")]
    pub sweep: PathBuf,
    /// Override the file's seed.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Override the file's sample count (uncertainty draws per layout; the
    /// base samples with sampler = "saltelli").
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Results file (Parquet) to write.
    #[arg(long, short, value_name = "PATH")]
    pub out: PathBuf,
    /// Which backend simulates.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Worker threads of the CPU backend (default: one per logical CPU).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run only these variant ids, `START..END` (end excluded): a shard of the sweep.
    #[arg(long, value_name = "START..END")]
    pub ids: Option<String>,
    /// Run shard K of N (balanced id ranges) into the dataset folder --out:
    /// `K/N`, or `auto` / `auto/N` for K (and N) from a Slurm array or a
    /// Kubernetes Indexed Job (docs/cluster.md).
    #[arg(long, value_name = "K/N", conflicts_with_all = ["ids", "trace"])]
    pub shard: Option<String>,
    /// Record time series of these variant ids, e.g. `0,7,100-110` (ranges inclusive).
    #[arg(long, value_name = "IDS", requires = "trace_out")]
    pub trace: Option<String>,
    /// Where the traces go (Parquet, long form).
    #[arg(long, value_name = "PATH", requires = "trace")]
    pub trace_out: Option<PathBuf>,
    /// Record a trace row every N integration steps.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub trace_every: u32,
    /// Overwrite existing output files (regular files only, never an input of
    /// the run); without --resume, also discard the checkpoint an interrupted
    /// run of this --out left.
    #[arg(long)]
    pub force: bool,
    /// Continue the run of this --out that was killed (SIGKILL, power cut,
    /// crash) from its checkpoint; the sweep, options and version must be the
    /// same (see docs/cli.md).
    #[arg(long)]
    pub resume: bool,
    /// Variants per checkpoint part: a killed run loses at most this many
    /// (default 65536; a resume takes the checkpoint's).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_rows: Option<u64>,
    /// No progress bar, notes or summary (errors are still printed).
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// The backend whose run time is estimated (as `run --backend`).
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Worker threads of the CPU backend for the estimate (default: one per logical CPU).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Skip the calibration run: print the plan without the run-time estimate.
    #[arg(long)]
    pub no_estimate: bool,
    /// Print the plan of N shards: ids and estimated time of each (docs/cluster.md).
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
}

/// Above this estimated run time (s) `check` warns.
pub const LONG_RUN_S: f64 = 3600.0;

/// Parse the arguments, run, and return the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return e.exit_code();
        }
    };
    match dispatch(&cli) {
        Ok(()) => 0,
        // `diffsweep check ... | head -1`: the reader has gone; stop quietly.
        Err(e) if is_broken_pipe(&e) => 0,
        Err(e) => {
            let msg: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("error: {}", msg.join(": "));
            exit_code(&e)
        }
    }
}

/// 2 for bad input or usage, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    let usage = e.chain().any(|c| {
        c.is::<FileError>()
            || c.is::<UsageError>()
            || c.is::<OutputExists>()
            || c.is::<OutputRefused>()
            || c.is::<BackendUnavailable>()
    });
    if usage {
        2
    } else {
        1
    }
}

/// Whether the error is a write to a closed pipe (the reader exited).
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Write `text` to standard output (an error, not a panic, on a closed pipe).
pub fn print_stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

fn dispatch(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Run(a) => cmd_run(a),
        Command::Check(a) => cmd_check(a),
        Command::Presets => print_stdout(&presets_text()),
        Command::Params => print_stdout(&params_text()),
        Command::Devices => print_stdout(&devices_text()),
        Command::Compare(a) => crate::compare::run(a),
        Command::Status(a) => crate::shard::status::run(a),
        Command::Sensitivity(a) => crate::sensitivity::run(a),
        Command::Schema(a) => print_stdout(&crate::sweep::schema::text_for(a)),
    }
}

/// Load the sweep with the command-line overrides.
pub fn load_sweep(a: &SweepArgs) -> Result<Sweep> {
    with_overrides(sweep::load(&a.sweep)?, a.seed, a.samples)
}

/// The sweep with `--seed` and `--samples` applied (a bad count is a usage error).
pub fn with_overrides(mut s: Sweep, seed: Option<u64>, samples: Option<u64>) -> Result<Sweep> {
    if let Some(seed) = seed {
        s = s.with_seed(seed);
    }
    if let Some(n) = samples {
        s = s
            .with_samples(n)
            .map_err(|e| usage(format!("--samples {n}: {e}")))?;
    }
    Ok(s)
}

/// Parse `START..END`.
pub fn parse_id_range(s: &str, n: u64) -> Result<Range<u64>> {
    let bad = || {
        usage(format!(
            "--ids `{s}`: expected START..END with START < END <= {n} (the sweep's variant count)"
        ))
    };
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let a: u64 = a.trim().parse().map_err(|_| bad())?;
    let b: u64 = b.trim().parse().map_err(|_| bad())?;
    if a >= b || b > n {
        return Err(bad());
    }
    Ok(a..b)
}

/// Most variants one run traces.
const MAX_TRACED: u64 = 100_000;

/// Parse `0,7,100-110`.
pub fn parse_id_list(s: &str, ids: &Range<u64>) -> Result<BTreeSet<u64>> {
    let mut out = BTreeSet::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || {
            usage(format!(
                "--trace `{s}`: `{part}` is not a variant id or an inclusive range A-B"
            ))
        };
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (
                a.trim().parse::<u64>().map_err(|_| bad())?,
                b.trim().parse::<u64>().map_err(|_| bad())?,
            ),
            None => {
                let x = part.parse::<u64>().map_err(|_| bad())?;
                (x, x)
            }
        };
        if a > b {
            return Err(bad());
        }
        let count = (b - a).saturating_add(1);
        if a < ids.start || b >= ids.end {
            return Err(usage(format!(
                "--trace `{s}`: `{part}` is outside the variant ids being run ({}..{})",
                ids.start, ids.end
            )));
        }
        if count.saturating_add(out.len() as u64) > MAX_TRACED {
            return Err(usage(format!(
                "--trace `{s}`: more than 100000 traced variants; trace fewer"
            )));
        }
        out.extend(a..=b);
    }
    if out.is_empty() {
        return Err(usage(format!("--trace `{s}`: no variant ids given")));
    }
    Ok(out)
}

/// The backend `--backend` and `--threads` ask for, with its note for
/// stderr; a bad choice is a usage error (an unavailable one keeps its own
/// error, also exit 2).
pub fn open_backend(
    choice: BackendChoice,
    threads: Option<usize>,
) -> Result<(Box<dyn backend::Backend>, Option<String>)> {
    backend::select(choice, threads).map_err(|e| {
        if e.is::<BackendUnavailable>() {
            e
        } else {
            usage(e.to_string())
        }
    })
}

fn cmd_run(a: &RunArgs) -> Result<()> {
    // From here on SIGINT and SIGTERM remove what this run wrote and exit
    // 130 or 143 (crate::output::interrupt).
    crate::output::interrupt::install()?;
    let sweep = load_sweep(&a.sweep)?;
    let plan = Plan::new(sweep);
    let n = plan.n_variants();
    let shard = crate::shard::run::prepare(a, &plan)?;
    if let (Some(s), false) = (&shard, a.quiet) {
        s.notes.iter().for_each(|n| eprintln!("{n}"));
    }
    if shard.as_ref().is_some_and(|s| s.done) {
        return Ok(());
    }
    let out = shard
        .as_ref()
        .map_or_else(|| a.out.clone(), |s| s.part.clone());
    let ids = match (&shard, &a.ids) {
        (Some(s), _) => s.ids.clone(),
        (None, Some(s)) => parse_id_range(s, n)?,
        (None, None) => 0..n,
    };
    let trace_ids = match &a.trace {
        Some(s) => parse_id_list(s, &ids)?,
        None => BTreeSet::new(),
    };
    if a.trace_every == 0 {
        bail!(usage("--trace-every must be at least 1"));
    }
    runner::check_trace_sizes(&plan, &trace_ids, a.trace_every)?;
    // Refuse unusable outputs before a backend is opened or anything runs
    // (the runner checks again).
    crate::output::check_targets(
        &out,
        a.trace_out.as_deref(),
        a.force,
        a.resume,
        plan.sweep.input_files(),
    )?;
    let (mut be, note) = open_backend(a.backend, a.threads)?;
    if let (Some(note), false) = (note, a.quiet) {
        eprintln!("{note}");
    }
    let cfg = RunConfig {
        ids,
        out: out.clone(),
        trace_ids,
        trace_out: a.trace_out.clone(),
        trace_every: a.trace_every,
        force: a.force,
        progress: !a.quiet,
        chunk: None,
        extra_metadata: shard.map(|s| s.metadata(&plan)).unwrap_or_default(),
    };
    let ck = CheckpointOptions {
        resume: a.resume,
        rows: a.checkpoint_rows,
    };
    let sum = runner::run_with(&plan, be.as_mut(), &cfg, &ck)?;
    if !a.quiet {
        eprintln!("{}", sum.line(&out));
        if sum.resumed > 0 {
            eprintln!(
                "  resumed: {} earlier variants kept from the checkpoint",
                sum.resumed
            );
        }
        if let Some((id, m)) = &sum.first_invalid {
            eprintln!("  first invalid variant: {id}: {m}");
        }
        if let Some((id, m)) = &sum.first_diverged {
            eprintln!("  first diverged variant: {id}: {m}");
        }
        if let Some((id, m)) = &sum.first_implausible {
            eprintln!("  first implausible variant: {id}: {m}");
        }
        if let Some(t) = &a.trace_out {
            eprintln!("  {} trace rows -> {}", sum.trace_rows, t.display());
        }
    }
    Ok(())
}

fn cmd_check(a: &CheckArgs) -> Result<()> {
    let sweep = load_sweep(&a.sweep)?;
    let plan = Plan::new(sweep);
    print_stdout(&plan_text(&plan))?;
    if a.no_estimate {
        if let Some(k) = a.shards {
            print_stdout(&crate::shard::status::plan_text(
                plan.n_variants(),
                k,
                None,
            )?)?;
        }
        return Ok(());
    }
    let (mut be, _) = open_backend(a.backend, a.threads)?;
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let est = sweep::estimate::estimate(&plan, be.as_mut(), threads)?;
    print_stdout(&estimate_text(&est, &be.device(), threads))?;
    if let Some(k) = a.shards {
        let seconds = Some(est.seconds());
        print_stdout(&crate::shard::status::plan_text(
            plan.n_variants(),
            k,
            seconds,
        )?)?;
    }
    if est.seconds() > LONG_RUN_S {
        eprintln!(
            "warning: the run would take about {} on {}; use fewer samples, a larger sim.dt_s, a faster backend, or split it into shards with --ids",
            sweep::estimate::human_duration(est.seconds()),
            est.backend
        );
    }
    Ok(())
}

/// The run-time lines of `diffsweep check`.
pub fn estimate_text(est: &sweep::estimate::Estimate, device: &str, threads: usize) -> String {
    let on = if crate::backend::is_cpu_backend(est.backend) {
        format!("{}, {threads} threads", est.backend)
    } else {
        format!("{}, {device}", est.backend)
    };
    let seconds = est.seconds();
    let about = if seconds < 1.0 {
        "under a second".to_string()
    } else {
        format!("about {}", sweep::estimate::human_duration(seconds))
    };
    format!(
        "time     {about} on {on} (estimated from a calibration run of {} variants of this sweep, {} steps each: {:.3e} variant-steps/s)\n",
        est.variants,
        est.steps_per_variant,
        est.steps_per_s
    )
}

/// The plan as `diffsweep check` prints it.
pub fn plan_text(plan: &Plan) -> String {
    use std::fmt::Write;
    let s = &plan.sweep;
    let p = &s.base;
    let mut o = String::new();
    let _ = writeln!(o, "sweep    {} ({})", s.name, s.file);
    if let Some(d) = &s.description {
        let _ = writeln!(o, "         {d}");
    }
    let _ = writeln!(o, "vehicle  {}", s.vehicle);
    maneuver_line(&mut o, s);
    let _ = writeln!(
        o,
        "road     {}; friction scale left {} right {}",
        road_text(s),
        p.road.mu_scale_left,
        p.road.mu_scale_right
    );
    let _ = writeln!(
        o,
        "model    tire {}, vertical {}, powertrain {}",
        s.config.tire_model, s.config.vertical, s.config.powertrain
    );
    let _ = writeln!(o, "sampler  {} (seed {})", s.sampler, s.seed);
    if s.sampler == SamplerKind::Sobol && !s.samples.is_power_of_two() {
        let _ = writeln!(
            o,
            "         note: Sobol points balance best at a power of two; {} is not (nearest: {})",
            s.samples,
            s.samples.next_power_of_two()
        );
    }
    crate::sensitivity::design::plan_note(&mut o, s);
    let _ = writeln!(
        o,
        "variants {} layouts x {} samples = {} (variant_id = layout_index * {} + sample)",
        s.layouts.len(),
        s.samples,
        plan.n_variants(),
        s.samples
    );
    layout_lines(&mut o, s);
    vary_lines(&mut o, s);
    let steps = plan.estimated_steps();
    let _ = writeln!(o, "work     {steps:.4e} variant-steps (estimated)");
    o
}

/// The `maneuver` line of [`plan_text`].
fn maneuver_line(o: &mut String, s: &Sweep) {
    use std::fmt::Write;
    let p = &s.base;
    match s.config.cycle {
        Some(c) => {
            let _ = writeln!(
                o,
                "maneuver drive_cycle {} ({:.0} s, {:.2} km) × {}, {} s at dt {} s",
                c.name,
                c.duration_s(),
                c.distance_m() / 1000.0,
                p.maneuver.cycle_repeats.round(),
                diffsweep_reference::run_duration_s(p, &s.config),
                p.sim.dt_s
            );
        }
        None => {
            let _ = writeln!(
                o,
                "maneuver {} (speed control {}), {} s at dt {} s",
                s.config.maneuver, s.config.speed_control, p.maneuver.duration_s, p.sim.dt_s
            );
        }
    }
}

/// The road of [`plan_text`], in words.
fn road_text(s: &Sweep) -> String {
    let p = &s.base;
    match &s.config.road {
        diffsweep_reference::RoadSpec::Uniform { surface } => format!("uniform {surface}"),
        diffsweep_reference::RoadSpec::Split { left, right } => {
            format!(
                "split: left {left}, right {right} (split line y = {} m)",
                p.road.split_y_m
            )
        }
        diffsweep_reference::RoadSpec::Transition { first, then } => {
            format!(
                "transition: {first}, then {then} beyond x = {} m",
                p.road.transition_x_m
            )
        }
        diffsweep_reference::RoadSpec::Patches { base, patches } => {
            format!("patches: base {base}, {} patches", patches.len())
        }
    }
}

/// The `layouts` lines of [`plan_text`].
fn layout_lines(o: &mut String, s: &Sweep) {
    use std::fmt::Write;
    let _ = writeln!(o, "layouts");
    for (i, l) in s.layouts.iter().enumerate() {
        let _ = write!(
            o,
            "  {i:>3} {:<16} front {}, center {}, rear {}, drive {}",
            l.name, l.layout.front, l.layout.center, l.layout.rear, l.layout.drive
        );
        for (path, x) in &l.sets {
            let _ = write!(o, ", {path} = {x}");
        }
        let _ = writeln!(o);
    }
}

/// The `varied` lines of [`plan_text`].
fn vary_lines(o: &mut String, s: &Sweep) {
    use std::fmt::Write;
    if s.vary.is_empty() {
        let _ = writeln!(o, "varied   nothing (every sample is the same variant)");
    } else {
        let _ = writeln!(
            o,
            "varied ({} entries, {} sampled)",
            s.vary.len(),
            s.stochastic_dims()
        );
        let w = s.vary.iter().map(|v| v.path.len()).max().unwrap_or(0);
        for v in &s.vary {
            let (lo, hi) = v.dist.support();
            let _ = writeln!(
                o,
                "  {:<w$} [{}] {}; values in [{lo:.6}, {hi:.6}]",
                v.path,
                v.def.unit,
                v.dist.describe(),
                w = w
            );
        }
    }
}

fn vocab<T>(o: &mut String, title: &str, all: &[(T, &str, &str)]) {
    use std::fmt::Write;
    let _ = writeln!(o, "{title}");
    for (_, name, doc) in all {
        let _ = writeln!(o, "  {name:<18} {doc}");
    }
}

/// What `diffsweep presets` prints.
pub fn presets_text() -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "vehicles (vehicle = \"NAME\", or the path of a vehicle file)"
    );
    for p in PRESETS {
        let _ = writeln!(o, "  {:<18} {}", p.name, p.description);
    }
    vocab(&mut o, "surfaces", Surface::ALL);
    vocab(&mut o, "road kinds ([road] kind)", RoadKind::ALL);
    vocab(
        &mut o,
        "differentials (layouts: front, center, rear)",
        DiffKind::ALL,
    );
    vocab(&mut o, "drives (layouts: drive)", Drive::ALL);
    let _ = writeln!(o, "layout presets ([layouts] NAME = \"PRESET\")");
    for lp in LAYOUT_PRESETS {
        let _ = writeln!(o, "  {:<22} {}", lp.name, lp.description);
    }
    vocab(&mut o, "maneuvers ([maneuver] kind)", ManeuverKind::ALL);
    vocab(
        &mut o,
        "speed controls ([maneuver] speed_control)",
        SpeedControl::ALL,
    );
    let _ = writeln!(
        o,
        "drive cycles ([maneuver] cycle = \"NAME\", or the path of a CSV file)"
    );
    for (name, description, _) in diffsweep_reference::BUILTIN_CYCLES {
        let _ = writeln!(o, "  {name:<18} {description}");
    }
    vocab(
        &mut o,
        "powertrains (powertrain = \"NAME\")",
        diffsweep_reference::Powertrain::ALL,
    );
    vocab(&mut o, "tire models (tire_model)", TireModel::ALL);
    vocab(&mut o, "vertical models (vertical)", Vertical::ALL);
    vocab(&mut o, "samplers (sampler)", SamplerKind::ALL);
    let _ = writeln!(o, "distributions ([vary])");
    for (k, d) in dist::KINDS {
        let _ = writeln!(o, "  {k:<18} {d}");
    }
    o
}

/// What `diffsweep params` prints.
pub fn params_text() -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "parameters (paths for [vary]; [maneuver], [road] and [sim] also take their own group's fields)");
    for d in PARAMS {
        let _ = writeln!(
            o,
            "  {:<44} {:<10} default {:<10} range [{}, {}]\n      {}",
            d.path, d.unit, d.default, d.min, d.max, d.doc
        );
    }
    let _ = writeln!(o, "metrics (result columns, in order)");
    for m in METRICS {
        let red = match m.reduction {
            Reduction::Peak => "peak",
            Reduction::Final => "final",
            Reduction::Integral => "integral",
            Reduction::TimeAbove => "time above",
            Reduction::FirstTime => "first time",
            Reduction::Flag => "flag 0/1",
            Reduction::Min => "minimum",
            Reduction::Count => "count",
            Reduction::SmoothedPeak => "smoothed peak",
        };
        let red = match m.finish {
            Finish::Keep => red.to_string(),
            f => format!("{red}, then {f}"),
        };
        let _ = writeln!(o, "  {:<30} {:<8} {:<10} {}", m.name, m.unit, red, m.doc);
    }
    let _ = writeln!(o, "trace channels (trace columns, after variant_id)");
    for c in CHANNELS {
        let _ = writeln!(o, "  {:<22} {}", c.name, c.doc);
    }
    o
}

/// The `devices` listing: every Vulkan adapter wgpu finds, best first.
fn devices_text() -> String {
    use std::fmt::Write;
    let adapters = crate::gpu::list_adapters();
    let mut o = String::new();
    if adapters.is_empty() {
        let _ = writeln!(
            o,
            "no Vulkan adapter found (install a Vulkan driver, e.g. Debian's mesa-vulkan-drivers for the software one); --backend auto will use the CPU"
        );
        return o;
    }
    for (i, a) in adapters.iter().enumerate() {
        let _ = writeln!(
            o,
            "[{i}] {}{}",
            a.name,
            if a.software { " (software)" } else { "" }
        );
        let _ = writeln!(
            o,
            "    type {}, backend {}, driver {} {}",
            a.device_type, a.backend, a.driver, a.driver_info
        );
        let _ = writeln!(
            o,
            "    max storage binding {} MiB, max buffer {} MiB, workgroups/dim {}, invocations/workgroup {}",
            a.max_storage_buffer_binding_size >> 20,
            a.max_buffer_size >> 20,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup
        );
        let _ = writeln!(o, "    variants per chunk {}", a.chunk_capacity());
    }
    o
}
