//! Helpers shared by the end-to-end CLI tests (each test binary uses a subset).
#![allow(dead_code)]

use std::ffi::OsStr;
use std::fmt::Debug;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::Duration;

use arrow_array::{Array, Float64Array, StringArray, UInt64Array};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// The `diffsweep` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_diffsweep");

/// A fresh temporary directory, removed with everything in it when dropped.
/// `.0` is its path.
pub struct Dir(pub PathBuf, tempfile::TempDir);

impl Dir {
    pub fn new(tag: &str) -> Self {
        let t = tempfile::Builder::new()
            .prefix(&format!("diffsweep-{tag}-"))
            .tempdir()
            .unwrap();
        Dir(t.path().to_path_buf(), t)
    }

    /// Write `text` to `name` inside the directory and return its path.
    pub fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

/// Run the binary with `args` to the end: its exit status, stdout and stderr.
pub fn diffsweep<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// [`diffsweep`] in the working directory `dir`.
pub fn diffsweep_in<S: AsRef<OsStr>>(dir: &Path, args: &[S]) -> Output {
    Command::new(BIN)
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

/// A finished run's stderr as text (invalid UTF-8 replaced).
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// [`diffsweep`], asserting that it succeeds (the panic shows the arguments
/// and stderr); returns stderr.
pub fn diffsweep_ok<S: AsRef<OsStr> + Debug>(args: &[S]) -> String {
    let o = diffsweep(args);
    let err = stderr(&o);
    assert!(o.status.success(), "{args:?}: {err}");
    err
}

/// The arguments `run SWEEP --out OUT` followed by `extra`.
fn run_args<'a>(sweep: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "run",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    args
}

/// `diffsweep run SWEEP --out OUT` followed by `extra`, as given.
pub fn run_sweep(sweep: &Path, out: &Path, extra: &[&str]) -> Output {
    diffsweep(&run_args(sweep, out, extra))
}

/// [`run_sweep`], asserting that it succeeds (see [`diffsweep_ok`]); returns
/// stderr.
pub fn run_sweep_ok(sweep: &Path, out: &Path, extra: &[&str]) -> String {
    diffsweep_ok(&run_args(sweep, out, extra))
}

/// The names of the entries of `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The first of `python3` and `python` that can `import MODULES`, or `None`.
pub fn python_with(modules: &str) -> Option<String> {
    ["python3", "python"]
        .into_iter()
        .find(|exe| {
            Command::new(exe)
                .args(["-c", &format!("import {modules}")])
                .output()
                .map(|o| o.status.success())
                .unwrap_or(false)
        })
        .map(str::to_string)
}

/// [`python_with`] for the test `test`; without such a Python the test
/// fails when `CI` is set and is skipped loudly (`None`) otherwise. `what`
/// names the modules for people, `pip` the packages to install.
pub fn python_or_skip(test: &str, modules: &str, what: &str, pip: &str) -> Option<String> {
    let py = python_with(modules);
    if py.is_none() {
        if std::env::var_os("CI").is_some() {
            panic!(
                "CI is set but python3 with {what} is missing: .ci/run must `pip install {pip}`"
            );
        }
        eprintln!("\n*** SKIPPED {test}: python3 with {what} not found (pip install {pip}) ***\n");
    }
    py
}

/// Assert that `text` contains `part`, showing both where it does not.
#[track_caller]
pub fn assert_has(text: &str, part: &str) {
    assert!(text.contains(part), "{part:?} is not in:\n{text}");
}

/// Run the reference script `tests/py/SCRIPT` with `python` and `args`, the
/// last of which is the file it writes its JSON to; that JSON. Panics with the
/// script's standard error where it fails.
pub fn python_reference<S: AsRef<OsStr>>(
    python: &str,
    script: &str,
    args: &[S],
) -> serde_json::Value {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests", "py", script]
        .iter()
        .collect();
    let run = Command::new(python)
        .arg(&path)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("running the reference script {}: {e}", path.display()));
    assert!(
        run.status.success(),
        "{} failed:\n{}",
        path.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    let output = args.last().expect("the output file is the last argument");
    serde_json::from_str(&std::fs::read_to_string(output.as_ref()).unwrap()).unwrap()
}

/// Wait for `child`, sampling its peak resident memory (VmHWM, kB) from
/// /proc every `poll` until it exits: its output and that peak (0 where
/// /proc cannot be read).
pub fn wait_with_peak_kb(mut child: Child, poll: Duration) -> (Output, u64) {
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0u64;
    loop {
        if let Ok(s) = std::fs::read_to_string(&status_file) {
            let hwm = s.lines().find_map(|l| l.strip_prefix("VmHWM:"));
            if let Some(v) = hwm {
                let kb: u64 = v.trim().trim_end_matches("kB").trim().parse().unwrap_or(0);
                peak = peak.max(kb);
            }
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(poll);
    }
    (child.wait_with_output().unwrap(), peak)
}

/// Pieces of the tests' sweep files, as string literals for `concat!`, so
/// that each piece is written once: `sweep_part!(launch "0.05")` is a
/// `[maneuver]` launch of that duration (s); `awd`, `rwd` and `fwd` are
/// `[layouts]` lines, open differentials driving those wheels; `open_locked`
/// is a `[layouts]` table of an open and a locked-centre layout; `vary_mass`
/// is a `[vary]` table of the vehicle mass, uniform in [1900, 2100] kg.
#[macro_export]
macro_rules! sweep_part {
    (launch $duration_s:literal) => {
        concat!("[maneuver]\nkind = \"launch\"\nduration_s = ", $duration_s, "\n")
    };
    (awd) => {
        "awd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"awd\" }\n"
    };
    (rwd) => {
        "rwd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"rwd\" }\n"
    };
    (fwd) => {
        "fwd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"fwd\" }\n"
    };
    (open_locked) => {
        "[layouts]\nopen = \"open\"\nlocked = { front = \"open\", center = \"locked\", rear = \"open\" }\n"
    };
    (vary_mass) => {
        "[vary]\n\"vehicle.mass_kg\" = { uniform = [1900.0, 2100.0] }\n"
    };
}

/// The reference model on `p` and `cfg` in f64, asserting that it ends
/// `Ok` (the panic shows its message); `trace_decimation` as in
/// [`RunOptions`](diffsweep::reference::RunOptions).
pub fn simulate_ok(
    p: &diffsweep::reference::Params,
    cfg: &diffsweep::reference::Config,
    trace_decimation: Option<u32>,
) -> diffsweep::reference::VariantResult {
    use diffsweep::reference::{simulate, RunOptions, Status};
    let r = simulate::<f64>(p, cfg, &RunOptions { trace_decimation });
    assert_eq!(r.status, Status::Ok, "{:?}", r.message);
    r
}

/// A trace row's delivered drive torques (N·m) and spin speeds (rad/s) of
/// the four wheels, FL, FR, RL, RR.
pub fn wheel_torques_and_speeds(row: &[f64]) -> ([f64; 4], [f64; 4]) {
    use diffsweep::reference::Channel;
    let at = |first: Channel| std::array::from_fn(|k| row[first as usize + k]);
    (at(Channel::DriveFl), at(Channel::OmegaFl))
}

/// The largest magnitude in `v`, and at least 1 (a scale for residuals).
pub fn scale_of(v: &[f64; 4]) -> f64 {
    v.iter().map(|x| x.abs()).fold(1.0, f64::max)
}

/// Every row of a Parquet file, each value as text (floats by their bits).
pub fn parquet_rows(path: &Path) -> Vec<Vec<String>> {
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(path).unwrap()).unwrap();
    let mut out = Vec::new();
    for batch in b.build().unwrap() {
        let batch = batch.unwrap();
        let cols: Vec<Vec<String>> = batch
            .columns()
            .iter()
            .map(|c| column_text(c.as_ref()))
            .collect();
        for r in 0..batch.num_rows() {
            out.push(cols.iter().map(|c| c[r].clone()).collect());
        }
    }
    out
}

fn column_text(c: &dyn Array) -> Vec<String> {
    match c.data_type() {
        DataType::UInt64 => {
            let a = c.as_any().downcast_ref::<UInt64Array>().unwrap();
            a.values().iter().map(|x| x.to_string()).collect()
        }
        DataType::Float64 => {
            let a = c.as_any().downcast_ref::<Float64Array>().unwrap();
            a.values()
                .iter()
                .map(|x| format!("{:016x}", x.to_bits()))
                .collect()
        }
        DataType::Utf8 => {
            let a = c.as_any().downcast_ref::<StringArray>().unwrap();
            (0..a.len())
                .map(|i| {
                    if a.is_null(i) {
                        "<null>".into()
                    } else {
                        a.value(i).to_string()
                    }
                })
                .collect()
        }
        other => panic!("unexpected column type {other}"),
    }
}
