//! The run loop: plan → chunks of variants → backend → Parquet, with a
//! progress bar; the Parquet writing of one chunk overlaps the computation of
//! the next. Memory is bounded by a few chunks plus one row group, whatever
//! the number of variants; chunks with traced variants are cut so that the
//! time series they hold stay under [`TRACE_CHUNK_BYTES`], so memory stays
//! flat in the number of traced variants too.
//!
//! The rows are committed part by part to a checkpoint beside the output
//! (`crate::output::checkpoint`), which `--resume` continues after a kill;
//! SIGINT and SIGTERM are handled by `crate::output::interrupt`.

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::ops::Range;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use diffsweep_reference::{
    run_steps, RunOptions, Status, Variant, VariantResult, METRICS, N_CHANNELS,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::backend::Backend;
use crate::output::checkpoint::hash_hex;
use crate::output::parquet::properties;
use crate::output::{
    self, interrupt, json_object, json_string, results_schema, traces_schema, Checkpoint,
    Fingerprint, Metadata, PartWriter, ResultRow, TraceFingerprint,
};
use crate::sweep::{Plan, VariantSpec};

pub mod memory;

/// The time series of the traced variants in one chunk stay under this
/// many bytes (a chunk is cut after the traced variant that crosses it, so
/// one variant with a longer trace still runs alone).
pub const TRACE_CHUNK_BYTES: usize = 4 << 20;

/// How a run keeps its checkpoint (docs/cli.md).
#[derive(Clone, Debug, Default)]
pub struct CheckpointOptions {
    /// Continue the checkpoint an interrupted run of the same output left.
    pub resume: bool,
    /// Variant ids per checkpoint part (None: [`output::ROW_GROUP_ROWS`],
    /// or the checkpoint's own on a resume).
    pub rows: Option<u64>,
}

/// What to run and where to write it.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// Variant ids to run (a shard of the plan, or all of it).
    pub ids: Range<u64>,
    pub out: PathBuf,
    /// Variants whose time series go to `trace_out`.
    pub trace_ids: BTreeSet<u64>,
    pub trace_out: Option<PathBuf>,
    /// Record every this many steps.
    pub trace_every: u32,
    pub force: bool,
    /// Draw a progress bar (only if stderr is a terminal).
    pub progress: bool,
    /// Variants per backend call (None: the backend's preference).
    pub chunk: Option<usize>,
    /// Key-value metadata added after [`metadata`]'s (a shard's part: its
    /// shard and model hash, crate::shard).
    pub extra_metadata: Metadata,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    pub variants: u64,
    pub ok: u64,
    pub diverged: u64,
    pub invalid: u64,
    /// Ran to the end but broke a plausibility rule.
    pub implausible: u64,
    /// Integration steps actually taken.
    pub steps: u64,
    pub wall: Duration,
    /// The first non-ok variant of each kind, with its message.
    pub first_diverged: Option<(u64, String)>,
    pub first_invalid: Option<(u64, String)>,
    pub first_implausible: Option<(u64, String)>,
    pub trace_rows: u64,
    /// Variants kept from the checkpoint of the interrupted run this one
    /// resumed (not counted above).
    pub resumed: u64,
}

impl RunSummary {
    /// The one-line summary printed at the end of a run.
    pub fn line(&self, out: &std::path::Path) -> String {
        let secs = self.wall.as_secs_f64().max(1e-9);
        format!(
            "{} variants ({} ok, {} diverged, {} invalid, {} implausible) in {:.2} s: {:.3} M variant-steps/s, {:.0} variants/s -> {}",
            self.variants,
            self.ok,
            self.diverged,
            self.invalid,
            self.implausible,
            secs,
            self.steps as f64 / secs / 1e6,
            self.variants as f64 / secs,
            out.display()
        )
    }
}

/// The key-value metadata of a results file (docs/results.md).
pub fn metadata(plan: &Plan, backend: &dyn Backend, ids: &Range<u64>) -> Metadata {
    let s = &plan.sweep;
    let layouts: Vec<String> = s
        .layouts
        .iter()
        .map(|l| {
            let mut obj = format!(
                "{{\"name\":{},\"front\":{},\"center\":{},\"rear\":{},\"drive\":{}",
                json_string(&l.name),
                json_string(l.layout.front.name()),
                json_string(l.layout.center.name()),
                json_string(l.layout.rear.name()),
                json_string(l.layout.drive.name()),
            );
            let sets: Vec<String> = l
                .sets
                .iter()
                .map(|(p, x)| format!("{}:{}", json_string(p), json_number(*x)))
                .collect();
            obj.push_str(&format!(",\"sets\":{{{}}}}}", sets.join(",")));
            obj
        })
        .collect();
    let units: Vec<(&str, &str)> = METRICS.iter().map(|m| (m.name, m.unit)).collect();
    let param_units: Vec<(&str, &str)> = s
        .vary
        .iter()
        .map(|v| (v.path.as_str(), v.def.unit))
        .collect();
    let dists: Vec<(String, String)> = s
        .vary
        .iter()
        .map(|v| (v.path.clone(), v.dist.describe()))
        .collect();
    let mut m: Metadata = vec![
        ("diffsweep.sweep_toml".into(), s.text.clone()),
        ("diffsweep.sweep_file".into(), s.file.clone()),
        ("diffsweep.sweep_name".into(), s.name.clone()),
        ("diffsweep.version".into(), env!("CARGO_PKG_VERSION").into()),
        ("diffsweep.backend".into(), backend.name().into()),
        ("diffsweep.device".into(), backend.device()),
        ("diffsweep.seed".into(), s.seed.to_string()),
        ("diffsweep.samples".into(), s.samples.to_string()),
        ("diffsweep.sampler".into(), s.sampler.name().into()),
        ("diffsweep.vehicle".into(), s.vehicle.clone()),
        ("diffsweep.maneuver".into(), s.config.maneuver.name().into()),
        (
            "diffsweep.powertrain".into(),
            s.config.powertrain.name().into(),
        ),
        (
            "diffsweep.cycle".into(),
            s.config.cycle.map(|c| c.name.clone()).unwrap_or_default(),
        ),
        (
            "diffsweep.layouts".into(),
            format!("[{}]", layouts.join(",")),
        ),
        (
            "diffsweep.variant_id".into(),
            "layout_index * samples + sample".into(),
        ),
        (
            "diffsweep.total_variants".into(),
            plan.n_variants().to_string(),
        ),
        (
            "diffsweep.id_range".into(),
            format!("{}..{}", ids.start, ids.end),
        ),
        (
            "diffsweep.varied".into(),
            json_object(dists.iter().map(|(a, b)| (a.as_str(), b.as_str()))),
        ),
        ("diffsweep.param_units".into(), json_object(param_units)),
        ("diffsweep.metric_units".into(), json_object(units)),
    ];
    m.extend(crate::sensitivity::design::metadata(s));
    m
}

fn json_number(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".into()
    }
}

/// The fingerprint of what defines the rows of this run (its
/// `checkpoint_rows` is filled in by [`Checkpoint::open`]).
fn fingerprint(plan: &Plan, backend: &dyn Backend, cfg: &RunConfig) -> Fingerprint {
    let s = &plan.sweep;
    let trace_ids: Vec<String> = cfg.trace_ids.iter().map(u64::to_string).collect();
    Fingerprint {
        version: env!("CARGO_PKG_VERSION").into(),
        sweep_text_xxh64: hash_hex(s.text.as_bytes()),
        model_xxh64: model_xxh64(s),
        seed: s.seed,
        samples: s.samples,
        ids: cfg.ids.clone(),
        traces: cfg.trace_out.as_ref().map(|_| TraceFingerprint {
            ids_xxh64: hash_hex(trace_ids.join(",").as_bytes()),
            n_ids: cfg.trace_ids.len() as u64,
            every_steps: cfg.trace_every,
        }),
        backend: backend.name().into(),
        checkpoint_rows: 0,
    }
}

/// The hash of a sweep's parsed model inputs (base parameters and
/// configuration: what the vehicle and drive-cycle files contribute).
pub fn model_xxh64(s: &crate::sweep::Sweep) -> String {
    hash_hex(format!("{:?}|{:?}", s.base, s.config).as_bytes())
}

/// Bytes of the time series a variant records (0 without a trace).
fn trace_bytes(v: &Variant) -> usize {
    match v.options.trace_decimation {
        Some(every) => trace_bytes_every(v, every),
        None => 0,
    }
}

/// Bytes of the time series of `v` recorded every `every` steps.
fn trace_bytes_every(v: &Variant, every: u32) -> usize {
    let steps = run_steps(&v.params, &v.config).max(0.0);
    let rows = (steps / every.max(1) as f64).min(1e12) as usize + 2;
    rows.saturating_mul(N_CHANNELS * 8)
}

/// Largest time series one traced variant may hold in memory (bytes): a
/// trace is recorded whole before it is written.
pub const MAX_TRACE_BYTES: usize = 256 << 20;

/// Refuse (as a usage error) a trace that would not fit in
/// [`MAX_TRACE_BYTES`], saying which `--trace-every` would.
pub fn check_trace_sizes(plan: &Plan, trace_ids: &BTreeSet<u64>, every: u32) -> Result<()> {
    for &id in trace_ids {
        let v = plan.variant(id).variant;
        let bytes = trace_bytes_every(&v, every);
        if bytes > MAX_TRACE_BYTES {
            let needed = (bytes as f64 / MAX_TRACE_BYTES as f64 * every as f64).ceil();
            return Err(crate::cli::UsageError(format!(
                "--trace: variant {id} would record {:.1} GiB of time series at --trace-every {every} \
                 (at most {} MiB per variant); use --trace-every {needed:.0} or more",
                bytes as f64 / (1u64 << 30) as f64,
                MAX_TRACE_BYTES >> 20
            ))
            .into());
        }
    }
    Ok(())
}

/// How many of `specs` (from the start) form one chunk: all of them unless
/// their traces exceed [`TRACE_CHUNK_BYTES`]; at least one.
fn trace_cut(specs: &[VariantSpec]) -> usize {
    let mut bytes = 0usize;
    for (i, v) in specs.iter().enumerate() {
        let b = trace_bytes(&v.variant);
        if b > 0 && i > 0 && bytes.saturating_add(b) > TRACE_CHUNK_BYTES {
            return i;
        }
        bytes = bytes.saturating_add(b);
    }
    specs.len()
}

/// Run `cfg.ids` of the plan on `backend`, writing the results (and traces),
/// with a fresh checkpoint. Nothing appears at the output paths unless the
/// whole run succeeds.
pub fn run(plan: &Plan, backend: &mut dyn Backend, cfg: &RunConfig) -> Result<RunSummary> {
    run_with(plan, backend, cfg, &CheckpointOptions::default())
}

/// [`run`] with checkpoint options: `--resume`, `--checkpoint-rows`.
pub fn run_with(
    plan: &Plan,
    backend: &mut dyn Backend,
    cfg: &RunConfig,
    ck: &CheckpointOptions,
) -> Result<RunSummary> {
    let start = Instant::now();
    let s = &plan.sweep;
    let targets = output::check_targets(
        &cfg.out,
        cfg.trace_out.as_deref(),
        cfg.force,
        ck.resume,
        s.input_files(),
    )?;
    anyhow::ensure!(ck.rows != Some(0), "--checkpoint-rows must be at least 1");
    if let Some(t) = &targets.traces {
        output::checkpoint::check_dir_writable(t)?;
    }
    let mut md = metadata(plan, &*backend, &cfg.ids);
    md.extend(cfg.extra_metadata.iter().cloned());
    let trace_md = cfg.trace_out.as_ref().map(|_| {
        let mut t = md.clone();
        t.push((
            "diffsweep.trace_every_steps".into(),
            cfg.trace_every.to_string(),
        ));
        t.push((
            "diffsweep.trace_ids".into(),
            cfg.trace_ids
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(","),
        ));
        t
    });
    interrupt::lock().set_outputs(
        std::iter::once(cfg.out.clone())
            .chain(cfg.trace_out.clone())
            .collect(),
    );
    let (cp, note) = Checkpoint::open(
        &targets.results,
        fingerprint(plan, &*backend, cfg),
        ck.rows,
        ck.resume,
        cfg.force,
    )?;
    if cfg.progress {
        for n in note.into_iter().chain(stale_partial_notes(&targets)) {
            eprintln!("{n}");
        }
    }
    let computed = compute(plan, backend, cfg, &cp, &md, trace_md.as_ref());
    let finished = computed.and_then(|sum| cp.assemble(&targets, cfg.force).map(|()| sum));
    match finished {
        Ok(mut sum) => {
            sum.wall = start.elapsed();
            Ok(sum)
        }
        Err(e) => {
            if let Some(note) = cp.abandon() {
                eprintln!("{note}");
            }
            Err(e)
        }
    }
}

/// A note for each `.NAME.*.partial` file beside an output (left by a run
/// killed while writing it).
fn stale_partial_notes(targets: &output::Targets) -> Vec<String> {
    std::iter::once(&targets.results)
        .chain(&targets.traces)
        .flat_map(|t| t.stale_partials())
        .map(|p| {
            format!(
                "note: `{}` is the partial file of an interrupted run; it is not used (delete it)",
                p.display()
            )
        })
        .collect()
}

/// The pipeline over the ids not yet in the checkpoint: a planner thread,
/// the backend on this thread, a Parquet writer thread.
///
/// The three stages run one chunk apart: a planner samples chunk k + 2
/// while the backend computes chunk k + 1 and a writer encodes and writes
/// chunk k (Parquet encoding and zstd are a real share of a run with short
/// maneuvers on a GPU, and so is the sampling when the device computes the
/// chunk in less time than one core plans it). Each channel holds one chunk,
/// so memory stays bounded by about five chunks.
fn compute(
    plan: &Plan,
    backend: &mut dyn Backend,
    cfg: &RunConfig,
    cp: &Checkpoint,
    md: &Metadata,
    trace_md: Option<&Metadata>,
) -> Result<RunSummary> {
    let first = cp.first_id_to_run();
    let resumed = first - cfg.ids.start;
    let bar = progress_bar(cfg, resumed);
    let parts = part_writer(plan, cp, md, trace_md)?;
    let chunking = Chunking {
        chunk: chunk_size(cfg.chunk, &*backend),
        parts: Some(cp),
        trace_ids: &cfg.trace_ids,
        trace_every: cfg.trace_every,
    };
    let writer_bar = bar.clone();
    let written = pipeline(plan, backend, first..cfg.ids.end, &chunking, move |rx| {
        write_chunks(plan, parts, rx, &writer_bar)
    });
    interrupt::lock().set_bar(None);
    bar.finish_and_clear();
    let mut sum = written?;
    sum.resumed = resumed;
    sum.trace_rows += cp.resumed_trace_rows();
    Ok(sum)
}

/// Variants per backend call: `chunk`, or the backend's preference.
pub(crate) fn chunk_size(chunk: Option<usize>, backend: &dyn Backend) -> u64 {
    chunk.unwrap_or_else(|| backend.preferred_chunk()).max(1) as u64
}

/// How the planner cuts `ids` into chunks, and which variants it traces.
pub(crate) struct Chunking<'a> {
    /// Variants per chunk at most.
    pub chunk: u64,
    /// The checkpoint whose parts smaller chunks end at (None: no parts).
    pub parts: Option<&'a Checkpoint>,
    pub trace_ids: &'a BTreeSet<u64>,
    /// Record every this many steps (for the ids in `trace_ids`).
    pub trace_every: u32,
}

/// The three stages over `ids`: a planner thread, the backend on this
/// thread, and `write` on a thread of its own, which consumes the computed
/// chunks in id order (the Parquet parts of a run, or batches in memory).
/// A backend error comes first, then `write`'s.
pub(crate) fn pipeline<S: Send>(
    plan: &Plan,
    backend: &mut dyn Backend,
    ids: Range<u64>,
    chunking: &Chunking<'_>,
    write: impl FnOnce(std::sync::mpsc::Receiver<Computed>) -> Result<S> + Send,
) -> Result<S> {
    let (plan_tx, plan_rx) = std::sync::mpsc::sync_channel::<Planned>(1);
    let (tx, rx) = std::sync::mpsc::sync_channel::<Computed>(1);
    let (computed, written) = std::thread::scope(|scope| {
        scope.spawn(move || plan_chunks(plan, chunking, ids, plan_tx));
        let writer = scope.spawn(move || write(rx));
        let computed = run_chunks(backend, &plan_rx, &tx);
        // Stop the planner (if the run stopped early) before waiting for it.
        drop(plan_rx);
        drop(tx);
        let written = writer.join().expect("the writer thread panicked");
        (computed, written)
    });
    computed?;
    written
}

/// A chunk as planned: the specs and the variants the backend runs.
pub(crate) type Planned = (Vec<VariantSpec>, Vec<Variant>);
/// A chunk as computed: the specs and their results.
pub(crate) type Computed = (Vec<VariantSpec>, Vec<VariantResult>);

/// The progress bar over `cfg.ids` (hidden unless asked for and stderr is a
/// terminal), starting at the `resumed` variants already done.
fn progress_bar(cfg: &RunConfig, resumed: u64) -> ProgressBar {
    if !(cfg.progress && std::io::stderr().is_terminal()) {
        return ProgressBar::hidden();
    }
    let total = cfg.ids.end - cfg.ids.start;
    let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{wide_bar}] {human_pos}/{human_len} variants  {per_sec}  ETA {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    b.set_position(resumed);
    interrupt::lock().set_bar(Some(b.clone()));
    b
}

/// The results' parameter columns: each varied parameter's path and unit.
fn param_columns(plan: &Plan) -> Vec<(String, String)> {
    plan.sweep
        .vary
        .iter()
        .map(|v| (v.path.clone(), v.def.unit.to_string()))
        .collect()
}

/// The writer of the checkpoint's parts: the results (one column per varied
/// parameter) and, with `trace_md`, the traces.
fn part_writer<'c>(
    plan: &Plan,
    cp: &'c Checkpoint,
    md: &Metadata,
    trace_md: Option<&Metadata>,
) -> Result<PartWriter<'c>> {
    let params = param_columns(plan);
    Ok(PartWriter::new(
        cp,
        results_schema(&params),
        params.len(),
        properties(md, output::ROW_GROUP_ROWS)?,
        match trace_md {
            Some(t) => Some((
                traces_schema(),
                properties(t, output::parquet::TRACE_ROW_GROUP_ROWS)?,
            )),
            None => None,
        },
    ))
}

/// The planner stage: sample the chunks of `ids` and send them on. Chunks
/// smaller than a checkpoint part end at part boundaries, so a resumed run
/// cuts each part into the same chunks as an uninterrupted one (larger
/// ones, e.g. a GPU's, are left whole; the writer splits them into parts).
fn plan_chunks(
    plan: &Plan,
    chunking: &Chunking<'_>,
    ids: Range<u64>,
    plan_tx: std::sync::mpsc::SyncSender<Planned>,
) {
    let trace_opts = |id: u64| RunOptions {
        trace_decimation: chunking
            .trace_ids
            .contains(&id)
            .then_some(chunking.trace_every),
    };
    let chunk = chunking.chunk;
    let mut at = ids.start;
    while at < ids.end {
        let mut end = ids.end.min(at.saturating_add(chunk));
        if let Some(cp) = chunking.parts.filter(|cp| chunk <= cp.rows_per_part()) {
            end = end.min(cp.part_ids(cp.part_of(at)).end);
        }
        let mut specs = plan.variants(at..end, &trace_opts);
        specs.truncate(trace_cut(&specs));
        at += specs.len() as u64;
        let variants: Vec<Variant> = specs.iter().map(|v| v.variant.clone()).collect();
        if plan_tx.send((specs, variants)).is_err() {
            // The run stopped on an error; it is reported there.
            break;
        }
    }
}

/// The backend stage: run each planned chunk and send its results on.
fn run_chunks(
    backend: &mut dyn Backend,
    plan_rx: &std::sync::mpsc::Receiver<Planned>,
    tx: &std::sync::mpsc::SyncSender<Computed>,
) -> Result<()> {
    for (specs, variants) in plan_rx.iter() {
        let (at, end) = (specs[0].id, specs[specs.len() - 1].id + 1);
        let out = backend.run(&variants).with_context(|| {
            format!("backend {} failed on variants {at}..{end}", backend.name())
        })?;
        anyhow::ensure!(
            out.len() == specs.len(),
            "backend {} returned {} results for {} variants",
            backend.name(),
            out.len(),
            specs.len()
        );
        if tx.send((specs, out)).is_err() {
            // The writer stopped on an error; it reports it below.
            break;
        }
    }
    Ok(())
}

/// The writer stage: write each computed chunk's rows to the parts and
/// count them in the summary.
fn write_chunks(
    plan: &Plan,
    mut parts: PartWriter<'_>,
    rx: std::sync::mpsc::Receiver<Computed>,
    bar: &ProgressBar,
) -> Result<RunSummary> {
    let mut sum = RunSummary::default();
    for (specs, out) in rx {
        parts.write(&result_rows(plan, &specs, &out))?;
        sum.count_chunk(&specs, &out);
        bar.inc(specs.len() as u64);
    }
    parts.close()?;
    Ok(sum)
}

/// One computed chunk's rows as the writers take them.
pub(crate) fn result_rows<'a>(
    plan: &'a Plan,
    specs: &'a [VariantSpec],
    out: &'a [VariantResult],
) -> Vec<ResultRow<'a>> {
    let layouts = &plan.sweep.layouts;
    specs
        .iter()
        .zip(out)
        .map(|(v, r)| ResultRow {
            id: v.id,
            layout: &layouts[v.layout].name,
            sample: v.sample,
            values: &v.values,
            result: r,
        })
        .collect()
}

impl RunSummary {
    /// Count every result of one computed chunk.
    pub(crate) fn count_chunk(&mut self, specs: &[VariantSpec], out: &[VariantResult]) {
        for (v, r) in specs.iter().zip(out) {
            self.count(v.id, r);
        }
    }

    /// Count variant `id`'s result `r`.
    pub(crate) fn count(&mut self, id: u64, r: &VariantResult) {
        self.variants += 1;
        self.steps += r.steps;
        let msg = || r.message.clone().unwrap_or_default();
        match r.status {
            Status::Ok => self.ok += 1,
            Status::Diverged => {
                self.diverged += 1;
                self.first_diverged.get_or_insert_with(|| (id, msg()));
            }
            Status::Invalid => {
                self.invalid += 1;
                self.first_invalid.get_or_insert_with(|| (id, msg()));
            }
            Status::Implausible => {
                self.implausible += 1;
                self.first_implausible.get_or_insert_with(|| (id, msg()));
            }
        }
        if let Some(tr) = r.trace.as_ref() {
            self.trace_rows += tr.rows() as u64;
        }
    }
}
