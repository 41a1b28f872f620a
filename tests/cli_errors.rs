//! Bad input: every class of mistake exits with code 2, prints the file, line
//! and column and what was expected, and leaves no output file.

use std::path::Path;
use std::process::Command;

mod common;
use common::{diffsweep, diffsweep_in, names, run_sweep, run_sweep_ok, stderr, Dir, BIN};

const GOOD: &str = r#"name = "errors"
seed = 1
samples = 4
sampler = "random"
vehicle = "suv"

[maneuver]
kind = "launch"
duration_s = 0.05

[road]
kind = "split"
left = "ice"
right = "dry"

[layouts]
open = { front = "open", center = "open", rear = "open" }

[vary]
"vehicle.mass_kg" = { uniform = [1900.0, 2100.0] }
"#;

/// Run `diffsweep run` on `text` (written as sweep.toml) and return stderr,
/// asserting exit code 2 and no output file.
fn run_bad(tag: &str, text: &str) -> String {
    let d = Dir::new(tag);
    let sweep = d.file("sweep.toml", text);
    let out = d.0.join("out.parquet");
    let o = run_sweep(&sweep, &out, &["--quiet"]);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{tag}: expected exit 2, stderr: {err}"
    );
    assert!(!out.exists(), "{tag}: an output file was written");
    let leftovers = names(&d.0);
    assert_eq!(leftovers.len(), 1, "{tag}: stray files {leftovers:?}");
    // `check` agrees.
    let c = diffsweep(&["check", sweep.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(2), "{tag}: check must fail too");
    err
}

/// `diffsweep check SWEEP`, asserting exit code 2; returns stderr.
fn check_fails(sweep: &Path) -> String {
    let o = diffsweep(&["check", sweep.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{}: {err}", sweep.display());
    err
}

/// The expected "FILE:LINE:COLUMN: " prefix of an error at `needle` in `text`.
fn at(text: &str, needle: &str) -> String {
    let off = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    let line = text[..off].matches('\n').count() + 1;
    let col = off - text[..off].rfind('\n').map_or(0, |p| p + 1) + 1;
    format!("sweep.toml:{line}:{col}: ")
}

/// Assert that `err` contains every one of `parts`; a failure names `tag`.
fn assert_has(tag: &str, err: &str, parts: &[&str]) {
    for p in parts {
        assert!(err.contains(p), "{tag}: missing `{p}` in: {err}");
    }
}

/// One bad sweep: `GOOD` with each `(from, to)` of `edits` replaced in turn
/// (every occurrence), the text the error must point at, and what it says.
struct Bad {
    tag: &'static str,
    edits: &'static [(&'static str, &'static str)],
    at: &'static str,
    says: &'static [&'static str],
}

/// Each case through [`run_bad`]: its error starts at the case's `at` and
/// contains its `says` (a failure names the case's tag).
fn assert_bad_cases(cases: &[Bad]) {
    for c in cases {
        let text = c
            .edits
            .iter()
            .fold(GOOD.to_string(), |t, (from, to)| t.replace(from, to));
        let err = run_bad(c.tag, &text);
        assert_has(c.tag, &err, &[&at(&text, c.at)]);
        assert_has(c.tag, &err, c.says);
    }
}

#[test]
fn the_good_file_is_good() {
    let d = Dir::new("good");
    let sweep = d.file("sweep.toml", GOOD);
    let out = d.0.join("out.parquet");
    run_sweep_ok(&sweep, &out, &["--quiet"]);
    assert!(out.exists());
}

#[test]
fn unknown_top_level_key_suggests_the_right_one() {
    assert_bad_cases(&[Bad {
        tag: "topkey",
        edits: &[("sampler = ", "samplr = ")],
        at: "samplr",
        says: &[
            "unknown key `samplr`",
            "did you mean `sampler`",
            "expected one of",
        ],
    }]);
}

#[test]
fn unknown_parameter_in_vary_suggests_the_right_one() {
    assert_bad_cases(&[Bad {
        tag: "param",
        edits: &[("vehicle.mass_kg", "vehicle.mas_kg")],
        at: "\"vehicle.mas_kg\"",
        says: &[
            "unknown parameter `vehicle.mas_kg`",
            "did you mean `vehicle.mass_kg`",
        ],
    }]);
}

#[test]
fn unknown_key_in_maneuver_suggests_the_right_one() {
    assert_bad_cases(&[Bad {
        tag: "mkey",
        edits: &[("duration_s = 0.05", "duraton_s = 0.05")],
        at: "duraton_s",
        says: &[
            "unknown key `duraton_s` in [maneuver]",
            "did you mean `duration_s`",
        ],
    }]);
}

#[test]
fn unknown_distribution_suggests_the_right_one() {
    assert_bad_cases(&[Bad {
        tag: "dist",
        edits: &[(
            "{ uniform = [1900.0, 2100.0] }",
            "{ unifrom = [1900.0, 2100.0] }",
        )],
        at: "unifrom",
        says: &["unknown distribution `unifrom`", "did you mean `uniform`"],
    }]);
}

#[test]
fn wrong_types_say_what_was_expected() {
    assert_bad_cases(&[
        Bad {
            tag: "type-samples",
            edits: &[("samples = 4", "samples = \"four\"")],
            at: "\"four\"",
            says: &["`samples` must be a non-negative integer, found string"],
        },
        Bad {
            tag: "type-duration",
            edits: &[("duration_s = 0.05", "duration_s = \"long\"")],
            at: "\"long\"",
            says: &["must be a number, found string"],
        },
        Bad {
            tag: "type-vary",
            edits: &[("{ uniform = [1900.0, 2100.0] }", "true")],
            at: "true",
            says: &[
                "`vehicle.mass_kg` is a boolean",
                "expected a number (a fixed value) or a table",
            ],
        },
        Bad {
            tag: "type-seed",
            edits: &[("seed = 1", "seed = 1.5")],
            at: "1.5",
            says: &["`seed` must be a non-negative integer, found the float 1.5"],
        },
    ]);
}

#[test]
fn values_out_of_range_are_rejected_before_running() {
    assert_bad_cases(&[
        Bad {
            tag: "range-uniform",
            edits: &[("[1900.0, 2100.0]", "[10.0, 2100.0]")],
            at: "{ uniform",
            says: &["leaves the allowed range", "[50, 100000] kg"],
        },
        // An untruncated normal reaches about ±8.1 sd at the extreme draws.
        Bad {
            tag: "range-normal",
            edits: &[(
                "{ uniform = [1900.0, 2100.0] }",
                "{ normal = { mean = 100.0, sd = 10.0 } }",
            )],
            at: "{ normal",
            says: &["leaves the allowed range", "truncate it with `min`/`max`"],
        },
        Bad {
            tag: "range-fixed",
            edits: &[("duration_s = 0.05", "duration_s = -1.0")],
            at: "-1.0",
            says: &[
                "maneuver.duration_s",
                "expected a finite value in [0.001, 20000] s",
            ],
        },
        Bad {
            tag: "range-samples",
            edits: &[("samples = 4", "samples = 0")],
            at: "0\nsampler",
            says: &["at least 1"],
        },
    ]);
}

#[test]
fn unknown_presets_and_names_suggest_the_right_one() {
    assert_bad_cases(&[
        Bad {
            tag: "preset",
            edits: &[("vehicle = \"suv\"", "vehicle = \"suvv\"")],
            at: "\"suvv\"",
            says: &[
                "unknown vehicle preset `suvv`",
                "did you mean `suv`",
                "seed002",
            ],
        },
        Bad {
            tag: "surface",
            edits: &[("left = \"ice\"", "left = \"icy\"")],
            at: "\"icy\"",
            says: &["unknown surface `icy`", "did you mean `ice`"],
        },
        Bad {
            tag: "maneuver",
            edits: &[("kind = \"launch\"", "kind = \"lanch\"")],
            at: "\"lanch\"",
            says: &["did you mean `launch`"],
        },
        Bad {
            tag: "sampler",
            edits: &[("sampler = \"random\"", "sampler = \"sobl\"")],
            at: "\"sobl\"",
            says: &["did you mean `sobol`"],
        },
    ]);
}

#[test]
fn unreadable_files_are_named() {
    // The sweep file itself.
    let d = Dir::new("nofile");
    let missing = d.0.join("missing.toml");
    let out = d.0.join("out.parquet");
    let o = run_sweep(&missing, &out, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_has(
        "nofile",
        &err,
        &["missing.toml", "cannot read the sweep file"],
    );
    assert!(!out.exists());

    // A vehicle file it names.
    assert_bad_cases(&[Bad {
        tag: "novehicle",
        edits: &[("vehicle = \"suv\"", "vehicle = \"vehicles/nowhere.toml\"")],
        at: "\"vehicles/nowhere.toml\"",
        says: &["cannot read vehicle file", "nowhere.toml"],
    }]);

    // Not TOML at all.
    let err = run_bad("syntax", &GOOD.replace("[road]", "[road"));
    assert_has("syntax", &err, &["sweep.toml:", "not valid TOML"]);
}

#[test]
fn errors_inside_a_vehicle_file_point_into_it() {
    let d = Dir::new("vehfile");
    d.file("car.toml", "base = \"suv\"\n[vehicle]\nmass_kgg = 1500\n");
    let text = GOOD.replace("vehicle = \"suv\"", "vehicle = \"car.toml\"");
    let err = check_fails(&d.file("sweep.toml", &text));
    assert_has(
        "vehfile",
        &err,
        &["car.toml:3:1:", "did you mean `vehicle.mass_kg`"],
    );
    assert!(!d.0.join("out.parquet").exists());
}

#[test]
fn unknown_differentials_are_rejected() {
    assert_bad_cases(&[
        Bad {
            tag: "diff",
            edits: &[("front = \"open\"", "front = \"opn\"")],
            at: "\"opn\"",
            says: &["layout `open`, `front`", "did you mean `open`"],
        },
        Bad {
            tag: "diff-key",
            edits: &[("center = \"open\"", "centre = \"open\"")],
            at: "centre",
            says: &[
                "unknown key `centre` in layout `open`",
                "did you mean `center`",
            ],
        },
    ]);
}

/// A differential's parameter table only takes that kind's parameters, each
/// in its allowed range; a layout preset name must exist.
#[test]
fn differential_parameters_and_presets_are_checked() {
    assert_bad_cases(&[
        Bad {
            tag: "diff-param",
            edits: &[(
                "front = \"open\"",
                "front = { torsen = { tbr = 3.0, preload_nm = 10.0 } }",
            )],
            at: "preload_nm",
            says: &[
                "unknown parameter `preload_nm` of `torsen`",
                "expected one of: tbr",
            ],
        },
        Bad {
            tag: "diff-range",
            edits: &[("rear = \"open\"", "rear = { torsen = { tbr = 0.5 } }")],
            at: "0.5",
            says: &["layout `open`"],
        },
        Bad {
            tag: "diff-preset",
            edits: &[(
                "open = { front = \"open\", center = \"open\", rear = \"open\" }",
                "ts = \"s004_ts_centre\"",
            )],
            at: "\"s004_ts_centre\"",
            says: &[
                "unknown layout preset `s004_ts_centre`",
                "did you mean `s004_ts_center`",
            ],
        },
    ]);
}

#[test]
fn inconsistent_settings_are_rejected() {
    assert_bad_cases(&[
        // The same parameter set in [maneuver] and [vary].
        Bad {
            tag: "twice",
            edits: &[("[vary]\n", "[vary]\n\"maneuver.duration_s\" = 1.0\n")],
            at: "\"maneuver.duration_s\"",
            says: &["already set on line 9"],
        },
        // A grid needs discrete levels.
        Bad {
            tag: "grid",
            edits: &[
                ("sampler = \"random\"", "sampler = \"grid\""),
                ("samples = 4\n", ""),
            ],
            at: "\"vehicle.mass_kg\"",
            says: &["needs discrete levels", "linspace"],
        },
        // A road key that belongs to another road kind.
        Bad {
            tag: "roadkey",
            edits: &[("right = \"dry\"", "right = \"dry\"\nsurface = \"wet\"")],
            at: "surface = \"wet\"",
            says: &["does not apply to a road of kind \"split\""],
        },
        // The median variant fails the model's validation (step longer than the run).
        Bad {
            tag: "nominal",
            edits: &[
                ("[road]", "[sim]\ndt_s = 0.01\n\n[road]"),
                ("duration_s = 0.05", "duration_s = 0.005"),
            ],
            at: "0.01\n",
            says: &["invalid", "sim.dt_s"],
        },
    ]);
}

#[test]
fn bad_command_line_values_exit_2() {
    let d = Dir::new("cli");
    let sweep = d.file("sweep.toml", GOOD);
    let out = d.0.join("out.parquet");
    for extra in [
        vec!["--ids", "3..2"],
        vec!["--ids", "0..5"],
        vec!["--threads", "0"],
        vec!["--trace", "9", "--trace-out", "t.parquet"],
        vec!["--backend", "tpu"],
        vec!["--trace", "1"],
    ] {
        let mut args = vec![
            "run",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend(&extra);
        let o = diffsweep_in(&d.0, &args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(!out.exists(), "{extra:?}");
        assert!(!Path::new(&d.0.join("t.parquet")).exists());
    }
}

/// The edit of `GOOD` into a drive cycle (UDDS) sweep.
const TO_CYCLE: (&str, &str) = (
    "kind = \"launch\"\nduration_s = 0.05",
    "kind = \"drive_cycle\"\ncycle = \"udds\"",
);

/// Drive cycles: a missing or unknown cycle, a cycle on another maneuver, a
/// speed control on a drive cycle, an unknown powertrain, and a user CSV with a
/// bad line (the error names the CSV file and its line).
#[test]
fn drive_cycle_mistakes_are_named() {
    assert_bad_cases(&[
        Bad {
            tag: "cyc-missing",
            edits: &[TO_CYCLE, ("cycle = \"udds\"", "")],
            at: "\"drive_cycle\"",
            says: &["needs `cycle`", "udds, hwfet, us06"],
        },
        Bad {
            tag: "cyc-unknown",
            edits: &[TO_CYCLE, ("cycle = \"udds\"", "cycle = \"uds\"")],
            at: "\"uds\"",
            says: &["unknown drive cycle `uds`", "did you mean `udds`"],
        },
        Bad {
            tag: "cyc-wrong-maneuver",
            edits: &[("duration_s = 0.05", "duration_s = 0.05\ncycle = \"udds\"")],
            at: "cycle =",
            says: &["applies only to maneuver `drive_cycle`"],
        },
        Bad {
            tag: "cyc-speed-control",
            edits: &[
                TO_CYCLE,
                (
                    "cycle = \"udds\"",
                    "cycle = \"udds\"\nspeed_control = \"hold\"",
                ),
            ],
            at: "speed_control",
            says: &["does not apply to maneuver `drive_cycle`"],
        },
        Bad {
            tag: "cyc-powertrain",
            edits: &[
                TO_CYCLE,
                (
                    "vehicle = \"suv\"",
                    "vehicle = \"suv\"\npowertrain = \"hybrid\"",
                ),
            ],
            at: "\"hybrid\"",
            says: &["unknown powertrain `hybrid`", "series_hybrid"],
        },
    ]);

    let d = Dir::new("cyc-csv");
    d.file("mine.csv", "time_s,speed_mps\n0,0\n1,2\n1,3\n");
    let text = GOOD
        .replace(TO_CYCLE.0, TO_CYCLE.1)
        .replace("cycle = \"udds\"", "cycle = \"mine.csv\"");
    let err = check_fails(&d.file("sweep.toml", &text));
    assert_has(
        "cyc-csv",
        &err,
        &[
            &at(&text, "\"mine.csv\""),
            "mine.csv`, line 4",
            "does not increase",
        ],
    );
}

/// A user cycle CSV runs, relative to the sweep file, and lasts its length.
#[test]
fn user_drive_cycle_runs() {
    let d = Dir::new("cyc-user");
    d.file("short.csv", "time_s,speed_mps\n0,0\n4,4\n6,4\n8,0\n");
    let text = GOOD
        .replace(TO_CYCLE.0, "kind = \"drive_cycle\"\ncycle = \"short.csv\"")
        .replace(
            "vehicle = \"suv\"",
            "vehicle = \"suv\"\npowertrain = \"electric\"",
        );
    let sweep = d.file("sweep.toml", &text);
    let out = d.0.join("out.parquet");
    run_sweep_ok(&sweep, &out, &["--quiet", "--backend", "cpu"]);
    assert!(out.exists());
}

#[test]
fn vocabulary_errors_use_words_not_type_names() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "kind = \"launch\"",
            "kind = \"lanch\"",
            "unknown maneuver `lanch` (did you mean `launch`?)",
        ),
        (
            "kind = \"split\"",
            "kind = \"splt\"",
            "unknown road kind `splt`",
        ),
        ("left = \"ice\"", "left = \"icy\"", "unknown surface `icy`"),
        (
            "sampler = \"random\"",
            "sampler = \"rand\"",
            "unknown sampler `rand`",
        ),
        (
            "front = \"open\"",
            "front = \"opne\"",
            "unknown differential `opne`",
        ),
        (
            "vehicle = \"suv\"",
            "vehicle = \"suv\"\ntire_model = \"magic\"",
            "unknown tire model `magic`",
        ),
        (
            "vehicle = \"suv\"",
            "vehicle = \"suv\"\nvertical = \"quarter\"",
            "unknown vertical model `quarter`",
        ),
        (
            "duration_s = 0.05",
            "duration_s = 0.05\nspeed_control = \"holdd\"",
            "unknown speed control `holdd`",
        ),
        (
            "rear = \"open\" }",
            "rear = \"open\", drive = \"4wd\" }",
            "unknown drive `4wd`",
        ),
    ];
    for (from, to, expect) in cases {
        let text = GOOD.replacen(from, to, 1);
        let err = run_bad("vocab", &text);
        assert_has(expect, &err, &[expect, "expected one of"]);
        let lower = err.to_lowercase();
        for type_name in [
            "maneuverkind",
            "roadkind",
            "diffkind",
            "samplerkind",
            "tiremodel",
            "speedcontrol",
        ] {
            assert!(!lower.contains(type_name), "{expect}: type name in: {err}");
        }
    }
}

#[test]
fn a_byte_order_mark_is_accepted_in_every_input() {
    let d = Dir::new("bom");
    d.file("veh.toml", "\u{feff}[vehicle]\nmass_kg = 2000.0\n");
    d.file("cycle.csv", "\u{feff}time_s,speed_mps\n0,0\n5,3\n10,0\n");
    let sweeps = [
        format!("\u{feff}{GOOD}"),
        GOOD.replace("vehicle = \"suv\"", "vehicle = \"veh.toml\"")
            .replace("\"vehicle.mass_kg\" = { uniform = [1900.0, 2100.0] }", ""),
        "samples = 2\n[maneuver]\nkind = \"drive_cycle\"\ncycle = \"cycle.csv\"\n".to_string(),
    ];
    for text in &sweeps {
        let sweep = d.file("sweep.toml", text);
        let o = diffsweep(&["check", sweep.to_str().unwrap(), "--no-estimate"]);
        assert_eq!(o.status.code(), Some(0), "{text}: {}", stderr(&o));
    }
    // An error on the first line after a BOM still has the right column.
    let sweep = d.file("sweep.toml", "\u{feff}samplez = 2\n");
    let err = stderr(&diffsweep(&["check", sweep.to_str().unwrap()]));
    assert_has("bom", &err, &["sweep.toml:1:1: unknown key `samplez`"]);
}

#[test]
fn a_closed_pipe_ends_listings_quietly() {
    let d = Dir::new("pipe");
    let sweep = d.file("sweep.toml", GOOD);
    let commands: [&[&str]; 4] = [
        &["check", sweep.to_str().unwrap(), "--backend", "cpu"],
        &["params"],
        &["presets"],
        &["check", sweep.to_str().unwrap(), "--no-estimate"],
    ];
    for args in commands {
        // The reading end is closed before the command starts, so its first
        // write fails with EPIPE (as under `| head -1` once head has exited).
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = Command::new(BIN)
            .args(args)
            .stdout(writer)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}
