//! `compare`'s inputs against the real binary: a file given twice, shards that
//! overlap, repeated variant ids with other values, and usage errors (exit 2).

use std::path::{Path, PathBuf};

mod common;
use common::{diffsweep, run_sweep_ok, stderr, Dir};

const SWEEP: &str = concat!(
    "samples = 4\nseed = 3\n",
    sweep_part!(launch "0.05"),
    "\n",
    sweep_part!(open_locked),
    "\n",
    sweep_part!(vary_mass),
);

/// `run` the sweep into `name` with extra options.
fn run(d: &Dir, name: &str, extra: &[&str]) -> PathBuf {
    let sweep = d.0.join("sweep.toml");
    if !sweep.exists() {
        std::fs::write(&sweep, SWEEP).unwrap();
    }
    let out = d.0.join(name);
    run_sweep_ok(
        &sweep,
        &out,
        &[&["--backend", "cpu", "--quiet"], extra].concat(),
    );
    out
}

/// `compare FILES --json -` (plus `extra`): exit code, the JSON, stderr.
fn compare(files: &[&Path], extra: &[&str]) -> (Option<i32>, serde_json::Value, String) {
    let mut args = vec!["compare".to_string()];
    args.extend(files.iter().map(|p| p.display().to_string()));
    args.extend(["--json", "-", "--quiet", "--resamples", "200"].map(String::from));
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = diffsweep(&args);
    let json = serde_json::from_slice(&o.stdout).unwrap_or(serde_json::Value::Null);
    (o.status.code(), json, stderr(&o))
}

/// The JSON without the list of files read (which names the inputs).
fn stats(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("sources");
    v
}

#[test]
fn a_file_given_twice_is_read_once() {
    let d = Dir::new("cmp-twice");
    let a = run(&d, "a.parquet", &[]);
    let (code, once, err) = compare(&[&a], &[]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(once["rows"], 8);
    // The same path twice, and another spelling of it.
    let other = d.0.join(".").join("a.parquet");
    for second in [a.clone(), other] {
        let (code, twice, err) = compare(&[&a, &second], &[]);
        assert_eq!(code, Some(0), "{err}");
        assert!(
            err.contains("is the same file as") && err.contains("read once"),
            "{err}"
        );
        assert_eq!(stats(twice), stats(once.clone()), "the statistics changed");
    }
}

#[test]
fn identical_repeated_rows_are_counted_once() {
    let d = Dir::new("cmp-overlap");
    let full = run(&d, "full.parquet", &[]);
    let copy = d.0.join("copy.parquet");
    std::fs::copy(&full, &copy).unwrap();
    let (_, once, _) = compare(&[&full], &[]);
    let (code, both, err) = compare(&[&full, &copy], &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("8 rows of") && err.contains("identically") && err.contains("counted once"),
        "{err}"
    );
    assert_eq!(both["rows"], 8);
    assert_eq!(stats(both)["metrics"], stats(once.clone())["metrics"]);
    // Overlapping shards of one run: the union is the full run.
    let s1 = run(&d, "s1.parquet", &["--ids", "0..5"]);
    let s2 = run(&d, "s2.parquet", &["--ids", "3..8"]);
    let (code, shards, err) = compare(&[&s1, &s2], &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("2 rows of") && err.contains("variant id 3"),
        "{err}"
    );
    assert_eq!(shards["rows"], 8);
    assert_eq!(stats(shards)["metrics"], stats(once)["metrics"]);
}

#[test]
fn repeated_ids_with_other_values_are_an_error_naming_both_files() {
    let d = Dir::new("cmp-clash");
    let a = run(&d, "a.parquet", &[]);
    let b = run(&d, "b.parquet", &["--seed", "11"]);
    let (code, _, err) = compare(&[&a, &b], &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("variant id 0 is in both")
            && err.contains(&a.display().to_string())
            && err.contains(&b.display().to_string())
            && err.contains("--by file"),
        "{err}"
    );
    // Comparing two runs by file is what repeated ids are for.
    let (code, by_file, err) = compare(&[&a, &b], &["--by", "file"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(by_file["rows"], 16);
}

#[test]
fn compare_usage_errors_exit_2() {
    let d = Dir::new("cmp-usage");
    let a = run(&d, "a.parquet", &[]);
    let missing = d.0.join("missing.parquet");
    let not_parquet = d.0.join("sweep.toml");
    let cases: Vec<(Vec<&Path>, Vec<&str>, &str)> = vec![
        (vec![&a], vec!["--confidence", "2"], "--confidence"),
        (vec![&a], vec!["--resamples", "10"], "--resamples"),
        (vec![&a], vec!["--by", "nosuch"], "cannot group by `nosuch`"),
        (vec![&a], vec!["--baseline", "nosuch"], "baseline `nosuch`"),
        (
            vec![&a],
            vec!["--metric", "nosuch"],
            "unknown metric `nosuch`",
        ),
        (vec![&a], vec!["--x-param", "nosuch"], "--x-param `nosuch`"),
        (vec![&missing], vec![], "missing.parquet"),
        (vec![&not_parquet], vec![], "sweep.toml"),
    ];
    for (files, extra, expect) in cases {
        let (code, _, err) = compare(&files, &extra);
        assert_eq!(code, Some(2), "{extra:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(expect),
            "{extra:?}: {err}"
        );
    }
}
