//! `diffsweep schema` (docs/schema.md): the JSON Schema of sweep files, read
//! by Python's `jsonschema` (tests/py/check_schema.py, draft-07, after a
//! check against the draft's meta-schema), accepts every shipped sweep file
//! and rejects every bad sweep of the CLI tests (tests/bad_sweeps/) that a
//! schema can catch: wrong types, unknown keys, unknown names, values out of
//! range and the rules between keys of one table. The others are listed
//! below with the reason, and the test checks that the schema does accept
//! them (so a schema that learns to catch one moves it out of the list). The
//! vehicle schema (`--vehicle`) accepts the shipped presets and rejects the
//! CLI tests' misspelt vehicle file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

mod bad_sweeps;
mod common;
use bad_sweeps::{Bad, ALL, GOOD, MISSPELT_VEHICLE, REGRESSIONS, VOCABULARY};
use common::{diffsweep, stderr, Dir};

/// Bad sweeps a schema cannot catch, with why: each is a rule across tables,
/// a computation, or about another file.
const NOT_FOR_A_SCHEMA: &[(&str, &str)] = &[
    (
        "range-normal",
        "an untruncated normal's reach (mean ± 8.1 sd) is computed from two keys; the schema bounds only its truncation",
    ),
    (
        "novehicle",
        "the vehicle file does not exist: the schema sees a path, not the file",
    ),
    (
        "twice",
        "a parameter set in both [maneuver] and [vary] is a rule across two tables",
    ),
    (
        "nominal",
        "the median variant's consistency (sim.dt_s against maneuver.duration_s) is the model's validation",
    ),
    (
        "reg-infinite-weights",
        "weights whose sum overflows to infinity: a schema cannot add",
    ),
];

/// Bad inputs of the CLI tests that are not sweep texts a schema could read
/// (tests/cli_errors.rs), with why.
const NOT_SWEEP_TEXTS: &[(&str, &str)] = &[
    ("nofile", "the sweep file does not exist"),
    ("syntax", "not TOML: there is no document to validate"),
    (
        "cyc-csv",
        "the error is in the drive-cycle CSV, not the sweep",
    ),
    ("bom", "a byte-order mark is accepted, not an error"),
    (
        "vehfile",
        "the error is in the vehicle file: checked with --vehicle below",
    ),
];

/// Sweeps the reader accepts that use every form it takes (grid levels,
/// weights, `mu`, truncation bounds beyond the parameter's range, every road
/// kind, drive cycles, a count given as 2.0, differential tables of every
/// kind, a vehicle file): the schema must accept them too.
const ACCEPTED: &[(&str, &str)] = &[
    (
        "grid",
        r#"sampler = "grid"
vehicle = "veh.toml"
[maneuver]
kind = "launch"
duration_s = 0.05
[vary]
"vehicle.mass_kg" = { linspace = [1900.0, 2100.0, 3] }
"tire.cornering_stiffness_n_per_rad" = { choice = [80000.0, 90000.0] }
"vehicle.cg_height_m" = { fixed = 0.6 }
"sim.newton_iterations" = { linspace = [1, 4, 4] }
"road.mu_scale_left" = 0.9
"#,
    ),
    (
        "distributions",
        r#"samples = 4
sampler = "sobol"
[maneuver]
kind = "steady_turn"
duration_s = 0.05
speed_control = "hold"
[road]
kind = "transition"
first = "dry"
then = "snow"
transition_x_m = 5.0
[sim]
dt_s = 0.001
[vary]
"vehicle.mass_kg" = { normal = { mean = 2000.0, sd = 10.0, min = 0.0, max = 1e9 } }
"tire.cornering_stiffness_n_per_rad" = { lognormal = { mu = 11.4, sigma = 0.05 } }
"driveline.final_drive_front" = { choice = [3.5, 3.9, 4.1], weights = [1, 2, 0] }
"sim.newton_iterations" = { choice = [2, 3] }
"#,
    ),
    (
        "patches",
        r#"samples = 2
sampler = "lhs"
tire_model = "exponential"
vertical = "quarter_car"
[maneuver]
kind = "launch"
duration_s = 0.05
[road]
kind = "patches"
base = "wet"
patches = [{ x_m = [0.0, 10.0], y_m = [-1.0, 0.0], surface = "ice" }]
[layouts]
open = "open"
every = { front = { viscous = { c = 20.0, n = 1.0 } }, center = { clutch_lsd = { preload_nm = 50.0, ramp = 0.2 } }, rear = { active = { gain_nms = 60.0, lag_s = 0.1, max_nm = 500.0 } }, drive = "rear_primary" }
ts = { front = { torsen = {} }, rear = "locked", drive = "fwd" }
"#,
    ),
    (
        "saltelli",
        r#"samples = 4
sampler = "saltelli"
[maneuver]
kind = "launch"
duration_s = 0.05
[sensitivity]
second_order = true
[vary]
"vehicle.mass_kg" = { uniform = [1900.0, 2100.0] }
"#,
    ),
    (
        "cycle",
        r#"name = "cycle"
description = "a drive cycle"
seed = 0x10
samples = 2
powertrain = "electric"
[maneuver]
kind = "drive_cycle"
cycle = "hwfet"
cycle_repeats = 2.0
[road]
surface = "dry"
"#,
    ),
];

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A schema test's setup: the python3 with jsonschema (CI installs it:
/// .ci/setup), a fresh folder and the schema `diffsweep schema ARGS` wrote
/// into it.
struct SchemaCheck {
    py: String,
    dir: Dir,
    schema: PathBuf,
}

impl SchemaCheck {
    /// The calling test's setup in folder `dir` with the sweep schema; None
    /// (the test skipped) without python3 and jsonschema.
    fn sweep(dir: &str) -> Option<SchemaCheck> {
        SchemaCheck::start(dir, "sweep.schema.json", &[])
    }

    /// [`SchemaCheck::sweep`] with the vehicle schema.
    fn vehicle(dir: &str) -> Option<SchemaCheck> {
        SchemaCheck::start(dir, "vehicle.schema.json", &["--vehicle"])
    }

    fn start(dir: &str, name: &str, args: &[&str]) -> Option<SchemaCheck> {
        // The test harness runs each test on a thread named after it.
        let thread = std::thread::current();
        let test = thread.name().unwrap_or("a schema test");
        let py = common::python_or_skip(test, "jsonschema, tomllib", "jsonschema", "jsonschema")?;
        let dir = Dir::new(dir);
        let mut all = vec!["schema"];
        all.extend(args);
        let o = diffsweep(&all);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let schema = dir.file(name, &String::from_utf8(o.stdout).unwrap());
        Some(SchemaCheck { py, dir, schema })
    }

    /// Each file's validity under the schema (file → error, `None` when valid).
    fn validate(&self, files: &[PathBuf]) -> BTreeMap<PathBuf, Option<String>> {
        let o = Command::new(&self.py)
            .arg(repo("tests/py/check_schema.py"))
            .arg(&self.schema)
            .args(files)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "check_schema.py failed:\n{out}{}",
            stderr(&o)
        );
        let rows: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(rows.len(), files.len(), "{out}");
        rows.iter()
            .map(|r| {
                let file = PathBuf::from(r["file"].as_str().unwrap());
                let error = r["error"].as_str().map(str::to_string);
                assert_eq!(r["valid"].as_bool(), Some(error.is_none()), "{r}");
                (file, error)
            })
            .collect()
    }

    /// Assert that the schema accepts every one of `files`.
    fn assert_all_valid(&self, files: &[PathBuf]) {
        for (file, error) in self.validate(files) {
            assert_eq!(error, None, "{} is refused by the schema", file.display());
        }
    }
}

/// Each `(tag, text)` written to `d` as `tag.toml`; their paths.
fn write_cases<'a>(d: &Dir, cases: impl IntoIterator<Item = (&'a str, &'a str)>) -> Vec<PathBuf> {
    cases
        .into_iter()
        .map(|(tag, text)| d.file(&format!("{tag}.toml"), text))
        .collect()
}

/// The `.toml` files of the repository folder `folder`, sorted.
fn toml_files_in(folder: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

/// Every bad sweep text of the corpus: (tag, text).
fn corpus() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = ALL
        .iter()
        .flat_map(|cases| cases.iter())
        .map(|c: &Bad| (c.tag.to_string(), c.text()))
        .collect();
    v.extend(
        VOCABULARY
            .iter()
            .enumerate()
            .map(|(i, (from, to, _))| (format!("vocab-{i}"), GOOD.replacen(from, to, 1))),
    );
    v.extend(
        REGRESSIONS
            .iter()
            .map(|(t, s)| (t.to_string(), s.to_string())),
    );
    v
}

#[test]
fn the_schema_accepts_every_shipped_sweep_and_the_good_one() {
    let Some(check) = SchemaCheck::sweep("schema-good") else {
        return;
    };
    let mut files = toml_files_in("sweeps");
    assert!(files.len() >= 10, "{files:?}");
    files.push(check.dir.file("good.toml", GOOD));
    check.assert_all_valid(&files);
}

#[test]
fn the_schema_accepts_every_form_the_reader_takes() {
    let Some(check) = SchemaCheck::sweep("schema-forms") else {
        return;
    };
    let d = &check.dir;
    d.file("veh.toml", "base = \"suv\"\n[vehicle]\nmass_kg = 2000.0\n");
    let files = write_cases(d, ACCEPTED.iter().copied());
    for f in &files {
        let o = diffsweep(&["check", f.to_str().unwrap(), "--no-estimate"]);
        assert_eq!(o.status.code(), Some(0), "{}: {}", f.display(), stderr(&o));
    }
    check.assert_all_valid(&files);
}

#[test]
fn the_schema_rejects_the_bad_sweeps_it_can_catch() {
    let Some(check) = SchemaCheck::sweep("schema-bad") else {
        return;
    };
    let cases = corpus();
    let files = write_cases(
        &check.dir,
        cases.iter().map(|(t, s)| (t.as_str(), s.as_str())),
    );
    let results = check.validate(&files);
    let mut wrong = Vec::new();
    for ((tag, _), file) in cases.iter().zip(&files) {
        let excluded = NOT_FOR_A_SCHEMA.iter().any(|(t, _)| t == tag);
        match (&results[file], excluded) {
            (None, false) => wrong.push(format!("{tag}: accepted by the schema")),
            (Some(e), true) => wrong.push(format!(
                "{tag}: now refused by the schema ({e}); take it out of NOT_FOR_A_SCHEMA"
            )),
            _ => {}
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    for (tag, _) in NOT_FOR_A_SCHEMA {
        assert!(cases.iter().any(|(t, _)| t == tag), "{tag} is no case");
    }
    for (tag, _) in NOT_SWEEP_TEXTS {
        assert!(!cases.iter().any(|(t, _)| t == tag), "{tag} is a case");
    }
    let caught = cases.len() - NOT_FOR_A_SCHEMA.len();
    assert!(caught >= 30, "only {caught} cases caught");
}

#[test]
fn the_vehicle_schema_accepts_the_presets_and_rejects_a_misspelt_key() {
    let Some(check) = SchemaCheck::vehicle("schema-vehicle") else {
        return;
    };
    let mut files = toml_files_in("reference/presets");
    assert!(!files.is_empty());
    let bad = check.dir.file("car.toml", MISSPELT_VEHICLE);
    files.push(bad.clone());
    for (file, error) in check.validate(&files) {
        if file == bad {
            let e = error.expect("the misspelt vehicle file is refused");
            assert!(e.contains("mass_kgg"), "{e}");
        } else {
            assert_eq!(error, None, "{} is refused", file.display());
        }
    }
}
