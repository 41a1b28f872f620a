//! Counts against the real binary: layouts × samples, id and trace ranges and
//! counting parameters are checked (exit 2 with the option or file:line:column,
//! never a panic, a wrap or an empty file), and `check` estimates the run time.

mod common;
use common::{diffsweep, run_sweep, stderr, Dir};

const TWO_LAYOUTS: &str = concat!(
    "samples = 4\n",
    sweep_part!(launch "0.02"),
    "\n",
    sweep_part!(open_locked),
    "\n",
    sweep_part!(vary_mass),
);

const ONE_LAYOUT: &str = concat!("samples = 4\n", sweep_part!(launch "0.02"));

/// `run` with `extra` options on `text`: asserts exit 2, no output, no panic;
/// returns stderr.
fn run_refused(tag: &str, text: &str, extra: &[&str]) -> String {
    let d = Dir::new(tag);
    let sweep = d.file("sweep.toml", text);
    let out = d.0.join("out.parquet");
    let o = run_sweep(&sweep, &out, &[&["--quiet"], extra].concat());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
    assert!(!err.contains("panicked"), "{tag}: {err}");
    assert!(!out.exists(), "{tag}: an output file was written");
    assert_eq!(
        std::fs::read_dir(&d.0).unwrap().count(),
        1,
        "{tag}: stray files"
    );
    err
}

/// Assert that `err` contains every one of `parts`; a failure names `what`.
fn assert_says(what: &str, err: &str, parts: &[&str]) {
    for p in parts {
        assert!(err.contains(p), "{what}: missing `{p}` in: {err}");
    }
}

/// [`run_refused`], and its stderr says every one of `says`.
fn run_refused_saying(tag: &str, text: &str, extra: &[&str], says: &[&str]) {
    assert_says(tag, &run_refused(tag, text, extra), says);
}

#[test]
fn layouts_times_samples_beyond_the_id_space_is_an_error_not_an_empty_file() {
    // 2 × 2⁶³ wraps to 0 in a u64: this used to plan 0 variants.
    run_refused_saying(
        "wrap0",
        TWO_LAYOUTS,
        &["--samples", "9223372036854775808"],
        &["--samples 9223372036854775808", "2 layouts"],
    );
    // 2 × (2⁶⁴ − 1) with an id range: this used to panic in the runner.
    run_refused_saying(
        "wrap-ids",
        TWO_LAYOUTS,
        &["--samples", "18446744073709551615", "--ids", "0..10"],
        &["--samples"],
    );
    // Above 2⁵³ with one layout.
    run_refused("above53", ONE_LAYOUT, &["--samples", "9007199254740993"]);
    // And the same in the file, with the place.
    let text = TWO_LAYOUTS.replace("samples = 4", "samples = 4503599627370497");
    run_refused_saying(
        "in-file",
        &text,
        &[],
        &["sweep.toml:1:11: 2 layouts × 4503599627370497 samples"],
    );
}

#[test]
fn the_last_ids_of_the_largest_sweep_run() {
    let d = Dir::new("top-ids");
    let sweep = d.file("sweep.toml", ONE_LAYOUT);
    let out = d.0.join("out.parquet");
    let o = run_sweep(
        &sweep,
        &out,
        &[
            "--backend",
            "cpu",
            "--samples",
            "9007199254740992",
            "--ids",
            "9007199254740988..9007199254740992",
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("4 variants ("), "{err}");
    assert!(out.exists());
    // One past the end is refused.
    run_refused_saying(
        "past-end",
        ONE_LAYOUT,
        &[
            "--samples",
            "9007199254740992",
            "--ids",
            "9007199254740988..9007199254740993",
        ],
        &["--ids"],
    );
}

#[test]
fn trace_ranges_that_overflow_are_refused() {
    for ids in [
        "0-18446744073709551615",
        "18446744073709551615",
        "1-0",
        "0-99999,100000-199999",
    ] {
        let err = run_refused(
            "trace",
            ONE_LAYOUT,
            &[
                "--samples",
                "300000",
                "--ids",
                "0..300000",
                "--trace",
                ids,
                "--trace-out",
                "/nonexistent-dir/t.parquet",
            ],
        );
        assert_says(ids, &err, &["--trace"]);
    }
}

/// `check --no-estimate` on `text` (and a vehicle file `veh.toml`): exit code and stderr.
fn check(tag: &str, text: &str, vehicle: &str) -> (Option<i32>, String) {
    let d = Dir::new(tag);
    d.file("veh.toml", vehicle);
    let sweep = d.file("sweep.toml", text);
    let o = diffsweep(&["check", sweep.to_str().unwrap(), "--no-estimate"]);
    (o.status.code(), stderr(&o))
}

/// [`check`] exits 2 and its stderr says every one of `says` (a failure
/// names `tag` and the sweep text).
fn check_refused(tag: &str, text: &str, vehicle: &str, says: &[&str]) {
    let (code, err) = check(tag, text, vehicle);
    assert_eq!(code, Some(2), "{tag} {text:?}: {err}");
    assert_says(&format!("{tag} {text:?}"), &err, says);
}

const CYCLE_SWEEP: &str = "samples = 2\n[maneuver]\nkind = \"drive_cycle\"\ncycle = \"udds\"\n";

#[test]
fn counting_parameters_take_whole_numbers_only() {
    // In [maneuver] and [sim], with the place.
    check_refused(
        "int-man",
        &format!("{CYCLE_SWEEP}cycle_repeats = 2.5\n"),
        "",
        &["sweep.toml:5:17: invalid parameter `maneuver.cycle_repeats` = 2.5: expected a whole number in [1, 100]"],
    );
    check_refused(
        "int-sim",
        &format!("{CYCLE_SWEEP}[sim]\nnewton_iterations = 1.5\n"),
        "",
        &["sweep.toml:6:21: ", "whole number"],
    );
    // In a vehicle file, pointing into it.
    check_refused(
        "int-veh",
        "samples = 2\nvehicle = \"veh.toml\"\n[maneuver]\nkind = \"launch\"\n",
        "[sim]\nnewton_iterations = 0.5\n",
        &["veh.toml:2:21: ", "whole number"],
    );
    // In [vary]: continuous distributions are refused, fractional levels too.
    for (dist, expect) in [
        ("{ uniform = [1, 3] }", "a uniform draws fractions"),
        (
            "{ normal = { mean = 2, sd = 0.5, min = 1, max = 3 } }",
            "a normal draws fractions",
        ),
        ("{ choice = [1, 2.5] }", "includes 2.5"),
        ("{ linspace = [1, 3, 4] }", "includes 1.666"),
        ("1.5", "found 1.5"),
    ] {
        check_refused(
            "int-vary",
            &format!("{CYCLE_SWEEP}[vary]\n\"maneuver.cycle_repeats\" = {dist}\n"),
            "",
            &[
                "sweep.toml:6:28: `maneuver.cycle_repeats` takes whole numbers only",
                expect,
            ],
        );
    }
    // Whole-number draws are accepted.
    for dist in [
        "{ choice = [1, 2] }",
        "{ linspace = [1, 3, 3] }",
        "2",
        "{ fixed = 3.0 }",
    ] {
        let (code, err) = check(
            "int-ok",
            &format!("{CYCLE_SWEEP}[vary]\n\"maneuver.cycle_repeats\" = {dist}\n"),
            "",
        );
        assert_eq!(code, Some(0), "{dist}: {err}");
    }
}

#[test]
fn huge_linspace_counts_are_refused() {
    check_refused(
        "linspace",
        "sampler = \"grid\"\n[maneuver]\nkind = \"launch\"\n[vary]\n\"vehicle.mass_kg\" = { linspace = [1900, 2100, 1000000000000] }\n",
        "",
        &["linspace takes at most 1000000 levels"],
    );
}

#[test]
fn check_estimates_the_run_time_on_the_chosen_backend() {
    let d = Dir::new("estimate");
    let sweep = d.file("sweep.toml", TWO_LAYOUTS);
    let s = sweep.to_str().unwrap();
    let o = diffsweep(&["check", s, "--backend", "cpu", "--threads", "1"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let line = out
        .lines()
        .find(|l| l.starts_with("time     "))
        .unwrap_or_else(|| panic!("no time line: {out}"));
    assert!(
        line.contains("on cpu, 1 threads")
            && line.contains("calibration run of 2 variants of this sweep"),
        "{line}"
    );
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // A trillion samples: far above an hour, so it warns (and still exits 0).
    let o = diffsweep(&["check", s, "--backend", "cpu", "--samples", "1000000000000"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("warning: the run would take about"), "{err}");
    // Skipped on request.
    let o = diffsweep(&["check", s, "--no-estimate"]);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("time     "));
    // A bad --threads is a usage error.
    let o = diffsweep(&["check", s, "--backend", "cpu", "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// A trace is held whole in memory before it is written: one too long for
/// that is refused before the run, with the `--trace-every` that would fit.
#[test]
fn a_trace_too_long_to_hold_is_refused_with_the_decimation_that_fits() {
    // 20000 s at 10 µs: 2·10⁹ steps, 2·10⁸ trace rows at the default --trace-every 10.
    let long =
        "samples = 1\n[maneuver]\nkind = \"launch\"\nduration_s = 20000.0\n[sim]\ndt_s = 1e-5\n";
    run_refused_saying(
        "trace-too-long",
        long,
        &["--trace", "0", "--trace-out", "/nonexistent-dir/t.parquet"],
        &["--trace: variant 0 would record", "use --trace-every"],
    );
}
