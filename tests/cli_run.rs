//! `diffsweep run`, `check`, `presets`, `params` end to end: output safety
//! (no overwrite without --force, nothing left at the output path by a killed
//! run; more in tests/cli_output_safety.rs and tests/cli_resume.rs),
//! backends, the summary line and the example sweeps.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{names, run_sweep_ok, Dir, BIN};

fn small(samples: u64, duration_s: f64) -> String {
    format!(
        r#"name = "small"
seed = 3
samples = {samples}
sampler = "lhs"
[maneuver]
kind = "launch"
duration_s = {duration_s}
[layouts]
awd = {{ front = "open", center = "open", rear = "open", drive = "awd" }}
rwd = {{ front = "open", center = "open", rear = "open", drive = "rwd" }}
[vary]
"vehicle.mass_kg" = {{ uniform = [1900.0, 2100.0] }}
"#
    )
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn run_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new(BIN);
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn run_writes_results_and_a_summary() {
    let d = Dir::new("summary");
    let sweep = d.file("s.toml", &small(6, 0.2));
    let out = d.0.join("r.parquet");
    let err = run_sweep_ok(&sweep, &out, &["--backend", "cpu"]);
    assert!(out.exists());
    assert!(
        err.contains("12 variants (12 ok, 0 diverged, 0 invalid, 0 implausible)"),
        "{err}"
    );
    assert!(err.contains("variant-steps/s"), "{err}");
    // No temporary file is left beside the result.
    let names = names(&d.0);
    assert_eq!(names.len(), 2, "{names:?}");
    // --quiet prints nothing on success.
    let o = run(&["run", s(&sweep), "--out", s(&out), "--force", "--quiet"]);
    assert!(o.status.success());
    assert!(
        o.stderr.is_empty() && o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn existing_output_is_never_overwritten_without_force() {
    let d = Dir::new("force");
    let sweep = d.file("s.toml", &small(2, 0.05));
    let out = d.file("r.parquet", "precious bytes");
    let o = run(&["run", s(&sweep), "--out", s(&out), "--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("already exists") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious bytes");
    // The trace output is protected the same way.
    let out2 = d.0.join("r2.parquet");
    let o = run(&[
        "run",
        s(&sweep),
        "--out",
        s(&out2),
        "--trace",
        "0",
        "--trace-out",
        s(&out),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious bytes");
    assert!(
        !out2.exists(),
        "no results file may appear when the run is refused"
    );
    // With --force it is replaced by a Parquet file.
    let o = run(&["run", s(&sweep), "--out", s(&out), "--force", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
    assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
}

/// Kill the process while it runs (SIGKILL: no destructor runs) and check
/// that nothing exists at the output path. The run is first seen to be under
/// way: its checkpoint directory exists beside the output (tests/cli_resume.rs
/// resumes from it).
#[test]
fn a_run_killed_midway_leaves_no_file_at_the_output_path() {
    let d = Dir::new("kill");
    let sweep = d.file("s.toml", &small(20_000, 1.0));
    let out = d.0.join("r.parquet");
    let mut child = Command::new(BIN)
        .args([
            "run",
            s(&sweep),
            "--out",
            s(&out),
            "--threads",
            "1",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let checkpoint = d.0.join(".r.parquet.diffsweep-checkpoint");
    while !checkpoint.join("manifest.json").exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run must still be going"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.exists(), "a killed run left a file at the output path");
    let names = names(&d.0);
    assert_eq!(
        names.len(),
        2,
        "only the sweep and the checkpoint directory: {names:?}"
    );
    assert!(checkpoint.is_dir());
}

#[test]
fn gpu_backend_without_an_adapter_fails_clearly_and_auto_falls_back() {
    let d = Dir::new("backend");
    let sweep = d.file("s.toml", &small(2, 0.05));
    let out = d.0.join("r.parquet");
    // Hide every Vulkan driver from the loader: no adapter at all.
    let no_driver = [
        ("VK_ICD_FILENAMES", "/nonexistent.json"),
        ("VK_DRIVER_FILES", "/nonexistent.json"),
    ];
    let o = run_env(
        &["run", s(&sweep), "--out", s(&out), "--backend", "gpu"],
        &no_driver,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no usable GPU adapter") && err.contains("--backend cpu"),
        "{err}"
    );
    assert!(!out.exists());
    let o = run_env(
        &["run", s(&sweep), "--out", s(&out), "--backend", "auto"],
        &no_driver,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("backend auto: using cpu"), "{err}");
}

#[test]
fn gpu_backend_runs_on_the_software_adapter_and_devices_lists_it() {
    // CI installs Mesa's lavapipe (.ci/setup); there the GPU backend must run.
    let o = run(&["devices"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    if text.contains("no Vulkan adapter") {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must have a Vulkan adapter (lavapipe): {text}"
        );
        eprintln!("SKIPPED: no Vulkan adapter on this machine");
        return;
    }
    assert!(
        text.contains("backend Vulkan") && text.contains("variants per chunk"),
        "{text}"
    );
    let d = Dir::new("gpu_run");
    let sweep = d.file("s.toml", &small(3, 0.2));
    let out = d.0.join("r.parquet");
    let err = run_sweep_ok(&sweep, &out, &["--backend", "gpu"]);
    assert!(err.contains("backend gpu:"), "{err}");
    assert!(out.exists());
}

#[test]
fn check_prints_the_plan_without_simulating() {
    let d = Dir::new("check");
    let sweep = d.file("s.toml", &small(1000, 10.0));
    let o = run(&["check", s(&sweep), "--samples", "500", "--seed", "9"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for part in [
        "2 layouts x 500 samples = 1000",
        "lhs (seed 9)",
        "vehicle.mass_kg",
        "uniform [1900, 2100)",
        "awd",
        "rwd",
        "1.0000e7 variant-steps",
    ] {
        assert!(text.contains(part), "missing `{part}` in:\n{text}");
    }
    let names: Vec<_> = std::fs::read_dir(&d.0).unwrap().collect();
    assert_eq!(names.len(), 1, "check must not write anything");
}

#[test]
fn presets_and_params_list_the_vocabularies() {
    let o = run(&["presets"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for name in [
        "suv",
        "seed002",
        "dry",
        "wet",
        "snow",
        "ice",
        "uniform",
        "split",
        "transition",
        "patches",
        "open",
        "launch",
        "coast_down",
        "steady_turn",
        "fishhook",
        "step_steer",
        "double_step_steer",
        "ramp_steer",
        "sine_dwell",
        "drive_cycle",
        "locked",
        "viscous",
        "torsen",
        "clutch_lsd",
        "active",
        "sobol",
        "lhs",
        "grid",
        "lognormal",
    ] {
        assert!(
            text.lines()
                .any(|l| l.split_whitespace().next() == Some(name)),
            "`{name}` not listed:\n{text}"
        );
    }
    let o = run(&["params"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for d in diffsweep::reference::PARAMS {
        assert!(text.contains(d.path), "{}", d.path);
    }
    for m in diffsweep::reference::METRICS {
        assert!(text.contains(m.name), "{}", m.name);
    }
}

#[test]
fn help_has_examples() {
    for args in [vec!["--help"], vec!["run", "--help"]] {
        let o = run(&args);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success());
        assert!(
            text.contains("Examples:") && text.contains("diffsweep run sweeps/quickstart.toml"),
            "{text}"
        );
    }
}

/// Every example sweep validates, and a few of its variants run to `ok`.
#[test]
fn example_sweeps_are_valid_and_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let expected = [
        "quickstart.toml",
        "seed002_case1_transition.toml",
        "seed002_case2_split.toml",
        "seed004_accel_high.toml",
        "seed004_accel_low.toml",
        "seed004_accel_split.toml",
        "seed004_double_step_steer.toml",
        "seed004_step_steer.toml",
        "uab_fishhook.toml",
    ];
    for e in expected {
        assert!(
            files.iter().any(|f| f.ends_with(e)),
            "missing example sweeps/{e}"
        );
    }
    let d = Dir::new("examples");
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            text.starts_with('#'),
            "{}: must open with a comment saying what it reproduces",
            f.display()
        );
        let o = run(&["check", s(f)]);
        assert!(
            o.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let out = d.0.join("x.parquet");
        let o = run(&["run", s(f), "--out", s(&out), "--samples", "2", "--force"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{}: {err}", f.display());
        assert!(
            err.contains(" 0 diverged, 0 invalid"),
            "{}: {err}",
            f.display()
        );
    }
}
