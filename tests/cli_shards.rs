//! Sharded sweeps end to end against the binary (docs/cluster.md): N shard
//! processes (N = 1, 3, 7; 100 variants, so 3 and 7 divide unevenly) give a
//! dataset folder whose rows equal one full run's, read by diffsweep, and by
//! pyarrow.dataset, polars and DuckDB (tests/py/check_dataset.py);
//! `status` and `compare` report missing, stale and stray parts; the shard
//! index from Slurm and Kubernetes variables; SIGKILL mid-shard then
//! `--resume`; `check --shards`.

#![cfg(unix)]

use std::path::Path;
use std::time::{Duration, Instant};

mod common;
mod shards_common;
use common::{assert_has, parquet_rows, Dir};
use shards_common::*;

/// The python3 that has pyarrow, polars and duckdb (see `python_or_skip`).
fn python() -> Option<String> {
    common::python_or_skip(
        "cli_shards",
        "pyarrow, polars, duckdb",
        "pyarrow, polars and DuckDB",
        "pyarrow polars duckdb",
    )
}

/// `ARGS` (e.g. `status ds`) run in `dir`, which must exit with `code`: its
/// standard output and error.
fn run_expecting(dir: &Path, args: &[&str], code: i32) -> (String, String) {
    let o = run(dir, args, &[]);
    let (out, err) = out_err(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {out}{err}");
    (out, err)
}

/// Comparison JSON without what names the inputs (the files read and
/// their merged metadata).
fn compare_json(dir: &Path, input: &str) -> serde_json::Value {
    let args = [
        "compare",
        input,
        "--json",
        "-",
        "--quiet",
        "--resamples",
        "200",
    ];
    let (out, _) = run_expecting(dir, &args, 0);
    let mut v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let obj = v.as_object_mut().unwrap();
    obj.remove("sources");
    obj.remove("metadata");
    v
}

#[test]
fn shard_processes_give_the_rows_of_one_full_run() {
    let d = Dir::new("shards-equal");
    d.file("s.toml", SWEEP);
    let full = full_run(&d.0);
    let want = parquet_rows(&full);
    assert_eq!(want.len(), 100);
    let full_compare = compare_json(&d.0, "r.parquet");
    let py = python();
    for n in [1u64, 3, 7] {
        let ds = format!("ds{n}");
        let t0 = Instant::now();
        run_shards(&d.0, &ds, n, &[]);
        println!("{n} shard processes: {:?}", t0.elapsed());
        let dir = d.0.join(&ds);
        assert_eq!(parts(&dir).len() as u64, n);
        assert!(dir.join("_diffsweep_dataset.json").is_file());
        assert!(
            dataset_rows(&dir) == want,
            "{n} shards: rows differ from the full run"
        );
        let o = run(&d.0, &["status", &ds], &[]);
        let (out, err) = out_err(&o);
        assert!(o.status.success(), "status {ds}: {out}{err}");
        assert_has(&out, &format!("complete  {n} of {n}"));
        assert_eq!(compare_json(&d.0, &ds), full_compare, "compare {ds}");
        if let Some(py) = &py {
            let what = format!("{n} shards, Python readers");
            let out = python_check(py, "check_dataset.py", &[&dir, &full], &what);
            for reader in [
                "pyarrow.dataset",
                "polars.scan_parquet",
                "duckdb.read_parquet",
            ] {
                assert_has(&out, &format!("{reader}: 100 rows"));
            }
        }
    }
}

/// The shell command `status` prints for shard `label`, run with the binary
/// under test (its words are plain in these tests).
fn run_printed_command(dir: &Path, status_out: &str, label: &str) {
    let line = status_out
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("diffsweep run") && l.contains(&format!("--shard {label} ")))
        .unwrap_or_else(|| panic!("no command for shard {label} in:\n{status_out}"));
    let words: Vec<&str> = line.split_whitespace().skip(1).collect();
    run_ok(dir, &words, &[]);
}

#[test]
fn status_and_compare_report_missing_stale_and_stray_parts() {
    let (d, want) = sweep_and_full_rows("shards-status");
    run_shards(&d.0, "ds", 3, &[]);
    let part = |k: u64| format!("part-{k:05}-of-00003.parquet");
    let ds = d.0.join("ds");

    // A missing shard: status says which and how to rerun it; compare refuses.
    std::fs::remove_file(ds.join(part(1))).unwrap();
    let (out, err) = run_expecting(&d.0, &["status", "ds"], 1);
    assert_has(&out, "complete  2 of 3: 0,2");
    assert_has(&out, "missing   1: 1");
    assert_has(&out, "diffsweep run s.toml --out ds --shard 1/3 --resume");
    assert_has(&out, "sbatch --array=1 --export=ALL,SHARDS=3");
    assert_has(&err, "`ds` is incomplete: shard 1 of 3 missing");
    let (_, cerr) = run_expecting(&d.0, &["compare", "ds"], 2);
    assert_has(&cerr, "incomplete dataset: shard 1 of 3 missing");
    let o = run(
        &d.0,
        &["compare", "ds", "--allow-partial", "--resamples", "100"],
        &[],
    );
    let (cout, cerr) = out_err(&o);
    assert!(o.status.success(), "{cerr}");
    assert_has(
        &cerr,
        "comparing the 2 complete shards only (67 of 100 variants)",
    );
    assert_has(&cout, "67 rows");
    run_printed_command(&d.0, &out, "1/3");
    assert!(dataset_rows(&ds) == want);

    // A stale part (another seed) and a stray one (another shard count).
    let other = d.0.join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::copy(d.0.join("s.toml"), other.join("s.toml")).unwrap();
    run_shards(&other, "ds", 3, &["--seed", "4"]);
    std::fs::copy(other.join("ds").join(part(2)), ds.join(part(2))).unwrap();
    std::fs::copy(
        other.join("ds").join(part(0)),
        ds.join("part-00000-of-00002.parquet"),
    )
    .unwrap();
    let (out, _) = run_expecting(&d.0, &["status", "ds"], 1);
    assert_has(&out, "stale     shard 2: its seed is 4, the dataset's 3");
    assert_has(&out, "stray     ds/part-00000-of-00002.parquet");
    assert_has(&out, "rm ds/part-00002-of-00003.parquet");
    let (_, cerr) = run_expecting(&d.0, &["compare", "ds"], 2);
    assert_has(&cerr, "shard 2 of 3 stale; 1 stray entry");
    // A stale part is not resumed over; --force replaces it.
    let rerun = [
        "run", "s.toml", "--out", "ds", "--shard", "2/3", "--resume", "--quiet",
    ];
    let o = run(&d.0, &rerun, &[]);
    let (_, rerr) = out_err(&o);
    assert_eq!(o.status.code(), Some(2), "{rerr}");
    assert_has(&rerr, "is stale (its seed is 4");
    let mut forced = rerun.to_vec();
    forced.push("--force");
    run_ok(&d.0, &forced, &[]);
    std::fs::remove_file(ds.join("part-00000-of-00002.parquet")).unwrap();
    assert!(run(&d.0, &["status", "ds"], &[]).status.success());
    assert!(dataset_rows(&ds) == want);

    // A shard of other rows into the folder is refused before it runs.
    let o = run(
        &d.0,
        &[
            "run", "s.toml", "--out", "ds", "--shard", "0/3", "--seed", "4",
        ],
        &[],
    );
    let (_, err) = out_err(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_has(
        &err,
        "holds a dataset of other rows (the seed was 3, now 4)",
    );
    let o = run(
        &d.0,
        &["run", "s.toml", "--out", "ds", "--shard", "0/4"],
        &[],
    );
    assert!(out_err(&o).1.contains("the shard count was 3, now 4"));
    assert!(
        dataset_rows(&ds) == want,
        "a refused run changed the dataset"
    );
}

#[test]
fn the_shard_comes_from_slurm_and_kubernetes_variables() {
    let (d, want) = sweep_and_full_rows("shards-env");
    let args = |spec: &'static str| -> Vec<&'static str> {
        vec![
            "run",
            "s.toml",
            "--out",
            "ds",
            "--shard",
            spec,
            "--backend",
            "cpu",
        ]
    };
    // Slurm: the count from SLURM_ARRAY_TASK_COUNT, or from MIN/MAX.
    let err = run_ok(
        &d.0,
        &args("auto"),
        &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
        ],
    );
    assert_has(
        &err,
        "shard 1/3 from SLURM_ARRAY_TASK_ID=1, N from SLURM_ARRAY_TASK_COUNT=3: variant ids 33..66",
    );
    let err = run_ok(
        &d.0,
        &args("auto"),
        &[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
        ],
    );
    assert_has(
        &err,
        "shard 0/3 from SLURM_ARRAY_TASK_ID=0, N from SLURM_ARRAY_TASK_MAX=2",
    );
    // Kubernetes: the index from JOB_COMPLETION_INDEX, the count given.
    let err = run_ok(&d.0, &args("auto/3"), &[("JOB_COMPLETION_INDEX", "2")]);
    assert_has(
        &err,
        "shard 2/3 from JOB_COMPLETION_INDEX=2, N from --shard auto/3",
    );
    assert!(dataset_rows(&d.0.join("ds")) == want);

    let refused = |spec: &'static str, env: &[(&str, &str)], says: &str| {
        let o = run(&d.0, &args(spec), env);
        let (_, err) = out_err(&o);
        assert_eq!(o.status.code(), Some(2), "{spec} {env:?}: {err}");
        assert!(err.contains(says), "{spec} {env:?}: {err}");
    };
    refused("auto", &[], "neither SLURM_ARRAY_TASK_ID");
    refused(
        "auto",
        &[("JOB_COMPLETION_INDEX", "1")],
        "give the Job's completions: --shard auto/N",
    );
    // A rerun of some tasks of an array must say the count.
    let rerun = [
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "1"),
    ];
    refused("auto", &rerun, "give it: --shard auto/N");
    refused(
        "auto/3",
        &[("SLURM_ARRAY_TASK_ID", "3")],
        "not a shard of 3",
    );
    refused(
        "auto/3",
        &[("SLURM_ARRAY_TASK_ID", "1"), ("JOB_COMPLETION_INDEX", "1")],
        "ambiguous",
    );
    let o = run(
        &d.0,
        &[
            "run", "s.toml", "--out", "x", "--shard", "1/3", "--ids", "0..5",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        out_err(&o).1.contains("cannot be used with"),
        "{}",
        out_err(&o).1
    );
    // The rerun with the count resumes nothing and rewrites nothing: the part is complete.
    let before = std::fs::read(d.0.join("ds/part-00001-of-00003.parquet")).unwrap();
    let err = run_ok(&d.0, &[&args("auto/3")[..], &["--resume"]].concat(), &rerun);
    assert_has(&err, "shard 1/3 is complete already");
    assert_eq!(
        std::fs::read(d.0.join("ds/part-00001-of-00003.parquet")).unwrap(),
        before
    );
    // Without --shard an array task runs the whole sweep, and says so.
    let err = run_ok(
        &d.0,
        &["run", "s.toml", "--out", "all.parquet", "--backend", "cpu"],
        &[("SLURM_ARRAY_TASK_ID", "1")],
    );
    assert_has(&err, "without --shard this run computes every variant");
    assert!(parquet_rows(&d.0.join("all.parquet")) == want);
}

/// 1200 variants of a 0.2 s launch: shard 1 of 3 takes most of a second
/// on one thread, in 20 checkpoint parts.
const LONG_SWEEP: &str = concat!(
    "seed = 3\nsamples = 600\nsampler = \"lhs\"\n",
    "[maneuver]\nkind = \"launch\"\nduration_s = 0.2\n",
    "[layouts]\n",
    "awd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"awd\" }\n",
    "rwd = { front = \"open\", center = \"open\", rear = \"open\", drive = \"rwd\" }\n",
    "[vary]\n\"vehicle.mass_kg\" = { uniform = [1900.0, 2100.0] }\n",
);

const LONG_SHARD: [&str; 13] = [
    "run",
    "s.toml",
    "--out",
    "ds",
    "--shard",
    "1/3",
    "--backend",
    "cpu",
    "--threads",
    "1",
    "--checkpoint-rows",
    "20",
    "--quiet",
];

/// Checkpoint parts written so far by shard 1 of 3 in `ds`.
fn parts_done(dir: &Path) -> usize {
    let ck = dir.join("ds/.part-00001-of-00003.parquet.diffsweep-checkpoint");
    std::fs::read_dir(ck).map_or(0, |es| {
        es.filter_map(|e| e.ok())
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with("results-") && n.ends_with(".parquet")
            })
            .count()
    })
}

#[test]
fn a_shard_killed_midway_resumes_to_the_uninterrupted_part() {
    let reference = Dir::new("shards-kill-ref");
    reference.file("s.toml", LONG_SWEEP);
    run_ok(&reference.0, &LONG_SHARD, &[]);
    let part = "ds/part-00001-of-00003.parquet";
    let want = std::fs::read(reference.0.join(part)).unwrap();

    let d = Dir::new("shards-kill");
    d.file("s.toml", LONG_SWEEP);
    let mut child = spawn(&d.0, &LONG_SHARD, &[]);
    let t0 = Instant::now();
    while parts_done(&d.0) < 3 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the shard ended before 3 of its 20 parts were seen"
        );
        assert!(t0.elapsed() < Duration::from_secs(60), "the shard hung");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = parts_done(&d.0);
    println!("killed after {done} of 20 parts");
    assert!(
        !d.0.join(part).exists(),
        "killed after the part was complete"
    );
    let (out, _) = run_expecting(&d.0, &["status", "ds"], 1);
    assert_has(
        &out,
        "started   shard 1: running, or killed (its checkpoint holds",
    );
    assert_has(&out, "of 20 parts");
    assert_has(&out, "--shard 1/3 --resume");
    run_expecting(&d.0, &["compare", "ds"], 2);

    let err = run_ok(&d.0, &[&LONG_SHARD[..12], &["--resume"]].concat(), &[]);
    assert_has(&err, "resuming");
    assert!(
        std::fs::read(d.0.join(part)).unwrap() == want,
        "the resumed part differs from the uninterrupted one"
    );
    assert_eq!(
        common::names(&d.0.join("ds")),
        ["_diffsweep_dataset.json", "part-00001-of-00003.parquet"]
    );
}

#[test]
fn check_prints_the_shard_plan() {
    let d = Dir::new("shards-check");
    d.file("s.toml", SWEEP);
    let args = [
        "check",
        "s.toml",
        "--shards",
        "7",
        "--backend",
        "cpu",
        "--threads",
        "1",
    ];
    let (out, _) = run_expecting(&d.0, &args, 0);
    assert_has(&out, "shards   7 shards of 14 or 15 variants each");
    let lines: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("shards"))
        .skip(2)
        .collect();
    assert_eq!(lines.len(), 7, "{out}");
    assert!(
        lines[0].contains("0..14") && lines[0].contains("14"),
        "{out}"
    );
    assert!(
        lines[6].contains("85..100") && lines[6].contains("15"),
        "{out}"
    );
    assert!(
        lines
            .iter()
            .all(|l| l.contains("under a second") || l.contains("about")),
        "{out}"
    );
    let o = run(
        &d.0,
        &["check", "s.toml", "--shards", "7", "--no-estimate"],
        &[],
    );
    let (out, _) = out_err(&o);
    assert!(
        out.lines().last().unwrap().trim_end().ends_with('-'),
        "{out}"
    );
    let o = run(
        &d.0,
        &["check", "s.toml", "--shards", "101", "--no-estimate"],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(out_err(&o).1.contains("give 1 to 100 shards"));
}
