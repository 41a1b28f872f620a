//! Checkpoints: how a run survives SIGKILL or a power cut, and how
//! `--resume` continues it.
//!
//! Beside the results file `OUT` a run keeps the directory
//! `.OUT.diffsweep-checkpoint/` (the name of `OUT` after any symbolic link is
//! followed) holding
//!
//! - `lock`: locked (`flock`) by the live run, with its process id, so two
//!   runs on one output cannot interleave;
//! - `manifest.json`: the [`Fingerprint`] of everything that defines the
//!   rows (diffsweep version, hashes of the sweep text and of the model
//!   inputs read from the vehicle and drive-cycle files, seed, samples, id
//!   range, trace options, backend, rows per part) and when and by whom the
//!   run was started;
//! - one Parquet part per `checkpoint_rows` variant ids, in id order:
//!   `results-K.parquet` and, with traces, `traces-K.parquet` (the traces of
//!   the same ids). A part is written as `*.tmp`, flushed to disk, and
//!   renamed into place: traces first, results last, so a results part
//!   means a complete part;
//! - `own-traces.json`: the [`FileStamp`]s of the traces files the run's
//!   assembly renamed onto `--trace-out`, written before each rename, so
//!   that a run killed between the traces' rename and the results' is
//!   resumed over its own traces file (and never over anyone else's).
//!
//! When every part is there, the parts are concatenated into the output
//! without re-encoding ([`super::parquet::concat`]) under a temporary name,
//! renamed onto the output and the directory removed. A resumed run keeps
//! the complete leading parts (each checked to be a readable Parquet file
//! with the expected row count), removes the rest and computes from there;
//! every part depends only on its own ids, so the file is the one an
//! uninterrupted run writes. See docs/cli.md, "Output files, interrupts and
//! resume".

use std::fs::{self, File, OpenOptions};
use std::io::{ErrorKind, Read, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use parquet::file::metadata::ParquetMetaDataReader;
use serde::{Deserialize, Serialize};

mod part_writer;

use super::interrupt;
use super::parquet::concat;
use super::target::{refused, FileStamp, OutputExists, OutputTarget, Targets};
pub use part_writer::PartWriter;

/// The suffix of a checkpoint directory's name (`.OUT` + this).
pub const CHECKPOINT_SUFFIX: &str = ".diffsweep-checkpoint";

const MANIFEST: &str = "manifest.json";
const LOCK: &str = "lock";
const OWN_TRACES: &str = "own-traces.json";
const FORMAT: u32 = 1;

/// A stable 64-bit hash, in hex.
pub fn hash_hex(bytes: &[u8]) -> String {
    format!("{:016x}", twox_hash::XxHash64::oneshot(0, bytes))
}

/// Everything that defines the rows of a run: a resume is refused unless
/// the checkpoint's fingerprint equals the new run's.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    pub version: String,
    /// The sweep file's text.
    pub sweep_text_xxh64: String,
    /// The parsed model inputs (base parameters and configuration): what the
    /// vehicle file and the drive-cycle CSV contribute.
    pub model_xxh64: String,
    pub seed: u64,
    pub samples: u64,
    pub ids: Range<u64>,
    pub traces: Option<TraceFingerprint>,
    pub backend: String,
    /// Variant ids per part (`--checkpoint-rows`).
    pub checkpoint_rows: u64,
}

/// The trace options of a run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TraceFingerprint {
    pub ids_xxh64: String,
    pub n_ids: u64,
    pub every_steps: u32,
}

/// "`what` `then`, now `now`" when they differ.
fn was_now(d: &mut Vec<String>, what: &str, then: &u64, now: &u64) {
    if then != now {
        d.push(format!("{what} {then}, now {now}"));
    }
}

impl Fingerprint {
    /// Variant ids per part (at least 1, whatever a manifest says).
    fn rows_per_part(&self) -> u64 {
        self.checkpoint_rows.max(1)
    }

    /// Parts in all (`ceil(ids / checkpoint_rows)`).
    pub fn n_parts(&self) -> u64 {
        (self.ids.end - self.ids.start).div_ceil(self.rows_per_part())
    }

    /// The variant ids of part `k`.
    pub fn part_ids(&self, k: u64) -> Range<u64> {
        let rows = self.rows_per_part();
        let start = self.ids.start.saturating_add(k.saturating_mul(rows));
        start.min(self.ids.end)..start.saturating_add(rows).min(self.ids.end)
    }

    /// What differs between the checkpoint's run (`self`) and `now`, in words.
    pub fn differences(&self, now: &Fingerprint) -> Vec<String> {
        let mut d = Vec::new();
        if self.version != now.version {
            d.push(format!(
                "it was written by diffsweep {}, this is {}",
                self.version, now.version
            ));
        }
        if self.sweep_text_xxh64 != now.sweep_text_xxh64 {
            d.push("the sweep file's text changed".into());
        }
        if self.model_xxh64 != now.model_xxh64 {
            d.push("the model inputs changed (the vehicle or drive-cycle file)".into());
        }
        was_now(&mut d, "the seed was", &self.seed, &now.seed);
        was_now(&mut d, "the samples were", &self.samples, &now.samples);
        if self.ids != now.ids {
            d.push(format!(
                "the ids were {}..{}, now {}..{}",
                self.ids.start, self.ids.end, now.ids.start, now.ids.end
            ));
        }
        if self.traces != now.traces {
            d.push("the trace options (--trace, --trace-out, --trace-every) differ".into());
        }
        if self.backend != now.backend {
            d.push(format!(
                "it was computed by backend {}, this run uses {}",
                self.backend, now.backend
            ));
        }
        was_now(
            &mut d,
            "--checkpoint-rows was",
            &self.checkpoint_rows,
            &now.checkpoint_rows,
        );
        d
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    fingerprint: Fingerprint,
    started_unix_s: u64,
    pid: u32,
}

/// The checkpoint of a run, opened and locked.
pub struct Checkpoint {
    dir: PathBuf,
    /// The results path as given (for messages).
    out: PathBuf,
    /// Held for the life of the run.
    _lock: File,
    /// What defines the rows (with the run's `checkpoint_rows`).
    fp: Fingerprint,
    /// Parts complete when the run started (kept from a resumed run).
    resumed_parts: u64,
    /// Trace rows in those parts.
    resumed_trace_rows: u64,
    /// Stamps of the traces files this run (or the run it resumes) renamed
    /// onto `--trace-out`.
    own_traces: Vec<FileStamp>,
}

/// The stamps of the traces files that the checkpoint of `results` renamed
/// into place (none when it has no record).
pub fn own_traces(results: &OutputTarget) -> Vec<FileStamp> {
    read_own_traces(&dir_for(results))
}

fn read_own_traces(dir: &Path) -> Vec<FileStamp> {
    fs::read(dir.join(OWN_TRACES))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or_default()
}

/// `.NAME.diffsweep-checkpoint` beside the results file.
pub fn dir_for(target: &OutputTarget) -> PathBuf {
    target.dir().join(target.hidden_name(CHECKPOINT_SUFFIX))
}

fn now_unix_s() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

fn ago(unix_s: u64) -> String {
    let s = now_unix_s().saturating_sub(unix_s);
    match s {
        0..120 => format!("{s} s ago"),
        120..7200 => format!("{} min ago", s / 60),
        7200..172_800 => format!("{} h ago", s / 3600),
        _ => format!("{} days ago", s / 86_400),
    }
}

/// Flush a directory's entries to disk (best effort: not every file system
/// supports it, and a lost rename only means a part is computed again).
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// A checkpoint directory and the output it belongs to, for the decisions
/// (and messages) about a manifest found there.
struct At<'a> {
    dir: &'a Path,
    out: &'a str,
}

impl At<'_> {
    /// An unfinished run's checkpoint without `--resume`: refused, or with
    /// `force` discarded (no part kept).
    fn discard_unfinished(&self, m: &Manifest, force: bool) -> Result<(u64, Option<String>)> {
        let (dir, out) = (self.dir, self.out);
        let done = Checkpoint::complete_parts(dir, &m.fingerprint);
        let n = m.fingerprint.n_parts();
        if !force {
            return Err(refused(format!(
                "`{out}` has the checkpoint of an unfinished run in `{}` ({done} of {n} parts done; process {}, started {}); continue it with --resume or discard it with --force",
                dir.display(),
                m.pid,
                ago(m.started_unix_s)
            )));
        }
        Ok((
            0,
            Some(format!(
                "--force: discarded the checkpoint of an unfinished run ({done} of {n} parts done)"
            )),
        ))
    }

    /// `--resume` of the run `m` describes: refused unless its fingerprint
    /// equals `fp`; keeps its leading complete parts.
    fn resume(&self, m: &Manifest, fp: &Fingerprint) -> Result<(u64, Option<String>)> {
        let (dir, out) = (self.dir, self.out);
        let diffs = m.fingerprint.differences(fp);
        if !diffs.is_empty() {
            return Err(refused(format!(
                "cannot resume `{out}`: its checkpoint `{}` belongs to another run: {}; run without --resume (and with --force to discard the checkpoint) to start over",
                dir.display(),
                diffs.join("; ")
            )));
        }
        let done = Checkpoint::complete_parts(dir, fp);
        let n = fp.n_parts();
        let kept_rows = (done * fp.checkpoint_rows).min(fp.ids.end - fp.ids.start);
        Ok((
            done,
            Some(format!(
                "resuming `{out}`: {done} of {n} parts ({kept_rows} variants) kept from the checkpoint"
            )),
        ))
    }
}

/// Write `bytes` to `path` atomically (temporary file, flush, rename).
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    fs::rename(&tmp, path)?;
    if let Some(d) = path.parent() {
        sync_dir(d);
    }
    Ok(())
}

impl Checkpoint {
    /// Open (create or take over) the checkpoint of `target` for a run with
    /// fingerprint `fp` (its `checkpoint_rows` is `rows`, or on a resume the
    /// checkpoint's when `rows` is None). Refused (exit 2) when another run
    /// holds it, when it belongs to an unfinished run and neither `resume`
    /// nor `force` is given, or on a resume whose fingerprint differs.
    /// Returns a note for the user (resumed, discarded, nothing to resume).
    pub fn open(
        target: &OutputTarget,
        mut fp: Fingerprint,
        rows: Option<u64>,
        resume: bool,
        force: bool,
    ) -> Result<(Checkpoint, Option<String>)> {
        let dir = dir_for(target);
        let out = target.given.clone();
        let created = {
            let mut c = interrupt::lock();
            match fs::create_dir(&dir) {
                Ok(()) => {
                    c.remove_on_interrupt(&dir);
                    true
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => false,
                Err(e) => {
                    return Err(e).with_context(|| {
                        format!(
                            "cannot write `{}`: cannot create its checkpoint directory `{}`",
                            out.display(),
                            dir.display()
                        )
                    })
                }
            }
        };
        let r = Self::take_over(&dir, target, &mut fp, rows, resume, force);
        match r {
            Ok((lock, resumed_parts, note)) => {
                if !created {
                    interrupt::lock().remove_on_interrupt(&dir);
                }
                let resumed_trace_rows = if fp.traces.is_some() {
                    (0..resumed_parts)
                        .map(|k| parquet_rows(&dir.join(traces_name(k))).unwrap_or(0))
                        .sum()
                } else {
                    0
                };
                let own_traces = if resume {
                    read_own_traces(&dir)
                } else {
                    Vec::new()
                };
                let cp = Checkpoint {
                    dir,
                    out,
                    _lock: lock,
                    fp,
                    resumed_parts,
                    resumed_trace_rows,
                    own_traces,
                };
                Ok((cp, note))
            }
            Err(e) => {
                if created {
                    let mut c = interrupt::lock();
                    let _ = fs::remove_dir_all(&dir);
                    c.forget(&dir);
                }
                Err(e)
            }
        }
    }

    /// Lock `dir`, check its manifest against `fp`, clear what is not kept
    /// and write the manifest; returns the lock and the parts kept.
    fn take_over(
        dir: &Path,
        target: &OutputTarget,
        fp: &mut Fingerprint,
        rows: Option<u64>,
        resume: bool,
        force: bool,
    ) -> Result<(File, u64, Option<String>)> {
        let out = target.given.display().to_string();
        let io_ctx = || format!("cannot write `{out}`: checkpoint `{}`", dir.display());
        if !fs::symlink_metadata(dir).is_ok_and(|m| m.is_dir()) {
            return Err(refused(format!(
                "cannot write `{out}`: `{}` is in the way (diffsweep keeps its checkpoint directory there); move it away",
                dir.display()
            )));
        }
        let lock = Self::lock(dir, &out, io_ctx)?;
        let manifest = match fs::read(dir.join(MANIFEST)) {
            Ok(bytes) => Some(serde_json::from_slice::<Manifest>(&bytes)),
            Err(e) if e.kind() == ErrorKind::NotFound => None,
            Err(e) => return Err(e).with_context(io_ctx),
        };
        fp.checkpoint_rows = rows.unwrap_or(super::ROW_GROUP_ROWS as u64);
        let at = At { dir, out: &out };
        let (kept, note) = match manifest {
            // Nothing to keep: a fresh run, or one killed before its
            // manifest was written.
            None => {
                let note = resume
                    .then(|| format!("--resume: `{out}` has no checkpoint; running every variant"));
                (0, note)
            }
            Some(Err(e)) if !force => {
                return Err(refused(format!(
                    "the checkpoint `{}` of `{out}` is unreadable ({e}); discard it with --force",
                    dir.display()
                )))
            }
            Some(Err(_)) => (
                0,
                Some(format!(
                    "discarded the unreadable checkpoint `{}`",
                    dir.display()
                )),
            ),
            Some(Ok(m)) if !resume => at.discard_unfinished(&m, force)?,
            Some(Ok(m)) => {
                fp.checkpoint_rows = rows.unwrap_or(m.fingerprint.checkpoint_rows);
                at.resume(&m, fp)?
            }
        };
        Self::remove_all_but(dir, fp, kept, resume).with_context(io_ctx)?;
        let manifest = Manifest {
            format: FORMAT,
            fingerprint: fp.clone(),
            started_unix_s: now_unix_s(),
            pid: std::process::id(),
        };
        let bytes = serde_json::to_vec_pretty(&manifest)?;
        write_atomic(&dir.join(MANIFEST), &bytes).with_context(io_ctx)?;
        Ok((lock, kept, note))
    }

    /// Lock the checkpoint `dir` of output `out` and write this process's id
    /// into the lock file; refused when another run holds the lock (an I/O
    /// error has the context `io_ctx()`).
    fn lock(dir: &Path, out: &str, io_ctx: impl Fn() -> String + Copy) -> Result<File> {
        let mut lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(dir.join(LOCK))
            .with_context(io_ctx)?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = lock.read_to_string(&mut pid);
                return Err(refused(format!(
                    "another diffsweep run (process {}) is writing `{out}` now (its checkpoint `{}` is locked); wait for it to end or choose another --out",
                    pid.trim(),
                    dir.display()
                )));
            }
            Err(fs::TryLockError::Error(e)) => return Err(e).with_context(io_ctx),
        }
        lock.set_len(0).with_context(io_ctx)?;
        lock.write_all(std::process::id().to_string().as_bytes())
            .with_context(io_ctx)?;
        Ok(lock)
    }

    /// How many leading parts of `fp`'s run are complete in `dir`: each a
    /// readable Parquet file with the rows of its id range (and its traces).
    fn complete_parts(dir: &Path, fp: &Fingerprint) -> u64 {
        let n = fp.n_parts();
        (0..n)
            .take_while(|&k| {
                let ids = fp.part_ids(k);
                let ok = |p: PathBuf, rows: Option<u64>| {
                    parquet_rows(&p).is_some_and(|n| rows.is_none_or(|r| n == r))
                };
                ok(dir.join(results_name(k)), Some(ids.end - ids.start))
                    && (fp.traces.is_none() || ok(dir.join(traces_name(k)), None))
            })
            .count() as u64
    }

    /// Remove everything in `dir` but the lock, the manifest, the first
    /// `kept` parts and, on a resume, the record of its own traces.
    fn remove_all_but(
        dir: &Path,
        fp: &Fingerprint,
        kept: u64,
        resume: bool,
    ) -> std::io::Result<()> {
        let mut keep: Vec<String> = vec![LOCK.into(), MANIFEST.into()];
        if resume {
            keep.push(OWN_TRACES.into());
        }
        for k in 0..kept {
            keep.push(results_name(k));
            if fp.traces.is_some() {
                keep.push(traces_name(k));
            }
        }
        let _c = interrupt::lock();
        for e in fs::read_dir(dir)? {
            let e = e?;
            if keep.iter().any(|k| e.file_name() == k.as_str()) {
                continue;
            }
            interrupt::remove_path(&e.path())?;
        }
        Ok(())
    }

    /// Variant ids per part (`--checkpoint-rows`).
    pub fn rows_per_part(&self) -> u64 {
        self.fp.rows_per_part()
    }

    /// Parts in all (`ceil(ids / checkpoint_rows)`).
    pub fn n_parts(&self) -> u64 {
        self.fp.n_parts()
    }

    /// Trace rows in the parts kept from the interrupted run.
    pub fn resumed_trace_rows(&self) -> u64 {
        self.resumed_trace_rows
    }

    /// Parts kept from the interrupted run this one resumes (0 for a fresh run).
    pub fn resumed_parts(&self) -> u64 {
        self.resumed_parts
    }

    /// The first variant id to compute.
    pub fn first_id_to_run(&self) -> u64 {
        self.part_ids(self.resumed_parts).start
    }

    /// The variant ids of part `k`.
    pub fn part_ids(&self, k: u64) -> Range<u64> {
        self.fp.part_ids(k)
    }

    /// The part holding variant `id`.
    pub fn part_of(&self, id: u64) -> u64 {
        (id - self.fp.ids.start) / self.fp.rows_per_part()
    }

    /// The checkpoint directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn tmp(&self, name: &str) -> PathBuf {
        self.dir.join(format!("{name}.tmp"))
    }

    /// Rename part `k` (written to its `.tmp` names and flushed) into place:
    /// the traces first, the results last.
    fn commit_part(&self, k: u64) -> std::io::Result<()> {
        {
            let _c = interrupt::lock();
            if self.fp.traces.is_some() {
                fs::rename(self.tmp(&traces_name(k)), self.dir.join(traces_name(k)))?;
            }
            fs::rename(self.tmp(&results_name(k)), self.dir.join(results_name(k)))?;
        }
        sync_dir(&self.dir);
        Ok(())
    }

    /// Concatenate the parts into the outputs and rename them into place
    /// (the traces first), then remove the checkpoint. Each output is
    /// checked again just before its rename (still a regular file, and
    /// absent unless `force`).
    pub fn assemble(&self, targets: &Targets, force: bool) -> Result<()> {
        let parts = |name: fn(u64) -> String| -> Vec<PathBuf> {
            (0..self.n_parts())
                .map(|k| self.dir.join(name(k)))
                .collect()
        };
        let results = self
            .temp_output(&self.dir, "final-results.", ".tmp")
            .map_err(without_path)
            .with_context(|| format!("cannot write `{}`", self.out.display()))?;
        concat(&parts(results_name), results.as_file())
            .with_context(|| format!("cannot write `{}`", self.out.display()))?;
        let traces = match &targets.traces {
            Some(t) => {
                let prefix = t.hidden_name(".");
                // In the checkpoint directory when it is on the traces' file
                // system (nothing is left beside the traces if the run is
                // killed now), else beside the traces.
                let dir = if same_device(t.dir(), &self.dir) {
                    self.dir.as_path()
                } else {
                    t.dir()
                };
                let tmp = self
                    .temp_output(dir, &prefix.to_string_lossy(), ".partial")
                    .map_err(without_path)
                    .with_context(|| format!("cannot write `{}`", t.given.display()))?;
                concat(&parts(traces_name), tmp.as_file())
                    .with_context(|| format!("cannot write `{}`", t.given.display()))?;
                Some((tmp, t))
            }
            None => None,
        };
        {
            let mut c = interrupt::lock();
            targets.results.refresh().check_replaceable(force)?;
            if let Some((tmp, t)) = traces {
                let replace = force || t.is_one_of(&self.own_traces);
                t.refresh().check_replaceable(replace)?;
                self.record_own_traces(tmp.as_file())
                    .with_context(|| format!("cannot write `{}`", t.given.display()))?;
                let tmp_path = tmp.path().to_path_buf();
                persist(tmp, t, replace)?;
                c.forget(&tmp_path);
                c.kept(&t.given);
                kill_point("traces-renamed");
            }
            persist(results, &targets.results, force)?;
            c.kept(&targets.results.given);
        }
        for t in std::iter::once(&targets.results).chain(&targets.traces) {
            sync_dir(t.dir());
        }
        // The manifest first: a directory without one is never resumed.
        let mut c = interrupt::lock();
        let r =
            fs::remove_file(self.dir.join(MANIFEST)).and_then(|()| fs::remove_dir_all(&self.dir));
        c.forget(&self.dir);
        r.with_context(|| {
            format!(
                "`{}` was written, but its checkpoint `{}` could not be removed",
                self.out.display(),
                self.dir.display()
            )
        })
    }

    /// Add the stamp of the finished traces file `f` to the checkpoint's
    /// record, before it is renamed onto `--trace-out`.
    fn record_own_traces(&self, f: &File) -> std::io::Result<()> {
        f.sync_all()?;
        let mut own = self.own_traces.clone();
        own.extend(FileStamp::of(&f.metadata()?));
        let bytes = serde_json::to_vec(&own).map_err(std::io::Error::other)?;
        write_atomic(&self.dir.join(OWN_TRACES), &bytes)
    }

    /// A temporary file in `dir` with the default permissions (0666 less
    /// the umask), removed on an interrupt.
    fn temp_output(
        &self,
        dir: &Path,
        prefix: &str,
        suffix: &str,
    ) -> std::io::Result<tempfile::NamedTempFile> {
        let mut c = interrupt::lock();
        let f = super::target::temp_file_in(dir, prefix, suffix)?;
        if dir != self.dir {
            c.remove_on_interrupt(f.path());
        }
        Ok(f)
    }

    /// The run failed: keep the checkpoint if it holds complete parts (the
    /// returned note says so, and how to continue), otherwise remove it.
    pub fn abandon(self) -> Option<String> {
        let done = (0..self.n_parts())
            .take_while(|&k| self.dir.join(results_name(k)).exists())
            .count() as u64;
        let mut c = interrupt::lock();
        c.forget(&self.dir);
        if done == 0 {
            let _ = fs::remove_dir_all(&self.dir);
            return None;
        }
        Some(format!(
            "note: {done} of {} parts of `{}` are kept in `{}`; rerun with --resume to continue, or with --force to start over",
            self.n_parts(),
            self.out.display(),
            self.dir.display()
        ))
    }
}

/// An I/O error without the temporary file's name that tempfile appends
/// (`… at path "…"`): the messages name the user's path instead.
pub fn without_path(e: std::io::Error) -> std::io::Error {
    if e.raw_os_error().is_some() {
        return e;
    }
    let msg = e.to_string();
    match msg.rsplit_once(" at path ") {
        Some((head, _)) => std::io::Error::new(e.kind(), head.to_string()),
        None => e,
    }
}

/// Fail early if no file can be created beside `target` (a probe file is
/// created and removed).
pub fn check_dir_writable(target: &OutputTarget) -> Result<()> {
    tempfile::Builder::new()
        .prefix(".diffsweep-probe.")
        .tempfile_in(target.dir())
        .map(drop)
        .map_err(without_path)
        .with_context(|| format!("cannot write `{}`", target.given.display()))
}

/// `a` and `b` are on one file system (so a file renames from one to the other).
#[cfg(unix)]
fn same_device(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_device(_a: &Path, _b: &Path) -> bool {
    false
}

/// A test hook: with `DIFFSWEEP_KILL_AT=NAME` in the environment, the
/// process aborts at the kill point `NAME` (no clean-up runs, as under
/// SIGKILL), so the tests can stop a run at a moment too short to hit with
/// a signal.
fn kill_point(name: &str) {
    if std::env::var_os("DIFFSWEEP_KILL_AT").is_some_and(|v| v == name) {
        std::process::abort();
    }
}

/// The row count of a readable Parquet file.
fn parquet_rows(path: &Path) -> Option<u64> {
    let f = File::open(path).ok()?;
    let md = ParquetMetaDataReader::new().parse_and_finish(&f).ok()?;
    Some(md.file_metadata().num_rows() as u64)
}

fn results_name(k: u64) -> String {
    format!("results-{k:06}.parquet")
}

fn traces_name(k: u64) -> String {
    format!("traces-{k:06}.parquet")
}

/// Rename a finished temporary file onto its target (never over an
/// existing file unless `force`).
fn persist(tmp: tempfile::NamedTempFile, t: &OutputTarget, force: bool) -> Result<()> {
    let r = if force {
        tmp.persist(&t.path)
    } else {
        tmp.persist_noclobber(&t.path)
    };
    match r {
        Ok(_) => Ok(()),
        Err(e) if !force && t.refresh().exists() => {
            drop(e);
            Err(OutputExists(t.given.clone()).into())
        }
        Err(e) => Err(anyhow::Error::from(without_path(e.error))).with_context(|| {
            format!(
                "cannot rename the finished file onto `{}`",
                t.given.display()
            )
        }),
    }
}
