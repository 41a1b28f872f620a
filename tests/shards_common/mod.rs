//! Helpers of the sharded-sweep tests (tests/cli_shards.rs,
//! tests/cluster_templates.rs): the binary without the scheduler's
//! environment, shard processes, rows read back.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

use std::ffi::OsStr;

use crate::common::{parquet_rows, Dir};

/// The `diffsweep` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_diffsweep");

/// The variables a shard index or count can come from (removed from every
/// child, so a test run inside a Slurm job is not confused by its own).
pub const SCHEDULER_VARS: [&str; 7] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "SHARDS",
];

/// 100 variants of a 0.05 s launch (two layouts × 50 samples): 3 and 7
/// shards divide it unevenly.
pub const SWEEP: &str = concat!(
    "name = \"shards\"\nseed = 3\nsamples = 50\nsampler = \"lhs\"\n",
    "[maneuver]\nkind = \"launch\"\nduration_s = 0.05\n",
    "[layouts]\n",
    "awd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"awd\" }\n",
    "rwd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"rwd\" }\n",
    "[vary]\n\"vehicle.mass_kg\" = { uniform = [1900.0, 2100.0] }\n",
);

/// `diffsweep ARGS` in `dir`, with `env` set and no other scheduler variable.
pub fn command(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut c = Command::new(BIN);
    c.current_dir(dir).args(args);
    for v in SCHEDULER_VARS {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

/// Run [`command`] to the end.
pub fn run(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    command(dir, args, env).output().unwrap()
}

/// stdout and stderr as text.
pub fn out_err(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// [`run`], asserting success; returns stderr.
pub fn run_ok(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let o = run(dir, args, env);
    let (_, err) = out_err(&o);
    assert!(o.status.success(), "{args:?} {env:?}: {err}");
    err
}

/// Start [`command`] with stderr piped.
pub fn spawn(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Child {
    command(dir, args, env)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Run all `n` shards of `s.toml` into `out` in `dir` as `n` processes at
/// once (one CPU thread each), asserting that each succeeds.
pub fn run_shards(dir: &Path, out: &str, n: u64, extra: &[&str]) {
    let children: Vec<(String, Child)> = (0..n)
        .map(|k| {
            let shard = format!("{k}/{n}");
            let mut args = vec![
                "run",
                "s.toml",
                "--out",
                out,
                "--shard",
                &shard,
                "--backend",
                "cpu",
                "--threads",
                "1",
                "--quiet",
            ];
            args.extend(extra);
            let child = spawn(dir, &args, &[]);
            (shard, child)
        })
        .collect();
    for (shard, child) in children {
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "shard {shard}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// A full run of `s.toml` in `dir` into `r.parquet` on the CPU; its path.
pub fn full_run(dir: &Path) -> PathBuf {
    full_run_on(dir, "cpu", &[])
}

/// A full run of `s.toml` in `dir` into `r.parquet` on `backend`, with the
/// variables `env`; its path.
pub fn full_run_on(dir: &Path, backend: &str, env: &[(&str, &str)]) -> PathBuf {
    let args = [
        "run",
        "s.toml",
        "--out",
        "r.parquet",
        "--backend",
        backend,
        "--quiet",
    ];
    run_ok(dir, &args, env);
    dir.join("r.parquet")
}

/// A fresh folder (tagged `tag`) holding [`SWEEP`] as `s.toml`, and the rows
/// of its [`full_run`].
pub fn sweep_and_full_rows(tag: &str) -> (Dir, Vec<Vec<String>>) {
    let d = Dir::new(tag);
    d.file("s.toml", SWEEP);
    let rows = parquet_rows(&full_run(&d.0));
    (d, rows)
}

/// Run the check script `tests/py/SCRIPT` with `py` and `args`; its standard
/// output. Fails with `what`, its output and its errors where it fails.
pub fn python_check<S: AsRef<OsStr>>(py: &str, script: &str, args: &[S], what: &str) -> String {
    let o = Command::new(py)
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/py")
                .join(script),
        )
        .args(args)
        .output()
        .unwrap();
    let (out, err) = out_err(&o);
    assert!(o.status.success(), "{what}:\n{out}\n{err}");
    out
}

/// The part files of the dataset folder `ds`, sorted by name.
pub fn parts(ds: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(ds)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("part-"))
        })
        .collect();
    v.sort();
    v
}

/// The rows of the parts of `ds`, in part order.
pub fn dataset_rows(ds: &Path) -> Vec<Vec<String>> {
    parts(ds).iter().flat_map(|p| parquet_rows(p)).collect()
}
