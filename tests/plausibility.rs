//! No silent wrong answers (issue 12): a variant is `ok` only if physically
//! plausible (reference/src/plausibility.rs), and physically inconsistent
//! inputs are rejected with the rule they break (reference/src/consistency.rs).
//! Run against the real binary where the issue says so.

mod common;

use std::fs::File;
use std::path::Path;

use arrow_array::{Array, Float64Array, StringArray};
use common::{diffsweep, diffsweep_ok, run_sweep_ok, stderr, Dir};
use diffsweep::reference::plausibility::{classify, ACCEL_FRICTION_MULTIPLE};
use diffsweep::reference::{
    builtin_cycle, preset, simulate, Config, ManeuverKind, Metric, Powertrain, RunOptions, Status,
    G_MPS2,
};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// One column of a results file: numbers (NaN for nulls) or text.
fn column(path: &Path, name: &str) -> (Vec<f64>, Vec<String>) {
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let (mut nums, mut texts) = (Vec::new(), Vec::new());
    for batch in b.build().unwrap() {
        let batch = batch.unwrap();
        let c = batch
            .column_by_name(name)
            .unwrap_or_else(|| panic!("no column {name}"));
        if let Some(f) = c.as_any().downcast_ref::<Float64Array>() {
            nums.extend((0..f.len()).map(|i| if f.is_null(i) { f64::NAN } else { f.value(i) }));
        } else if let Some(s) = c.as_any().downcast_ref::<StringArray>() {
            texts.extend((0..s.len()).map(|i| s.value(i).to_string()));
        }
    }
    (nums, texts)
}

/// The fishhook with every varied parameter near the limits of its
/// range: before the plausibility rules, 107 rows came back `ok` with a peak
/// lateral acceleration above 100 m/s² (up to 6311), fed by lift-off clamping
/// that let Σ R_z exceed the weight. Now no `ok` row exceeds 2 μ_max g; since
/// the loads add up (the body's roll and pitch, docs/model.md §2) no row
/// reaches the bound at all (with the earlier load transfer 65 of the 1200
/// were `implausible` for it), and the rows that cannot run are `invalid`
/// (inconsistent inputs, or a suspension too soft for the mass and CG drawn;
/// the roll and pitch stiffnesses are drawn wide too).
#[test]
fn wide_fishhook_has_no_ok_row_above_the_friction_bound() {
    let base = std::fs::read_to_string("sweeps/uab_fishhook.toml").unwrap();
    // The fixed values of the two maneuver parameters varied below are dropped.
    let head: String = base[..base.find("[vary]").unwrap()]
        .lines()
        .filter(|l| !l.starts_with("steer_amplitude_rad") && !l.starts_with("initial_speed_mps"))
        .map(|l| format!("{l}\n"))
        .collect();
    // Each varied parameter, uniform over [low, high] (as written in TOML).
    let wide: [(&str, &str, &str); 21] = [
        ("vehicle.mass_kg", "50.0", "20000.0"),
        ("vehicle.cg_height_m", "0.0", "5.0"),
        ("vehicle.track_front_m", "0.3", "5.0"),
        ("vehicle.track_rear_m", "0.3", "5.0"),
        ("vehicle.cg_to_front_m", "0.05", "10.0"),
        ("vehicle.cg_to_rear_m", "0.05", "10.0"),
        ("vehicle.yaw_inertia_kgm2", "1.0", "1.0e6"),
        ("vehicle.load_transfer_lag_s", "0.0", "2.0"),
        ("tire.cornering_stiffness_n_per_rad", "100.0", "1.0e7"),
        ("tire.nominal_load_n", "100.0", "1.0e6"),
        ("tire.friction_load_sensitivity", "-0.5", "0.5"),
        ("tire.relaxation_length_m", "0.0", "10.0"),
        ("tire.wheel_inertia_kgm2", "0.01", "100.0"),
        ("suspension.unsprung_mass_kg", "1.0", "800.0"),
        // Wide enough that the median variant's body stands (rule
        // `body_stands`, checked when the sweep loads) at the median mass and CG.
        ("body.roll_stiffness_front_nmprad", "1.0e4", "2.0e6"),
        ("body.roll_stiffness_rear_nmprad", "1.0e4", "2.0e6"),
        ("body.pitch_stiffness_nmprad", "1.0e4", "4.0e6"),
        ("road.mu_scale_left", "0.0", "5.0"),
        ("road.mu_scale_right", "0.0", "5.0"),
        ("maneuver.steer_amplitude_rad", "-0.7", "0.7"),
        ("maneuver.initial_speed_mps", "1.0", "60.0"),
    ];
    let vary: String = wide
        .iter()
        .map(|(name, low, high)| format!("\"{name}\" = {{ uniform = [{low}, {high}] }}\n"))
        .collect();
    let sweep = format!("{head}[vary]\n{vary}");
    let d = Dir::new("plaus-fishhook");
    let file = d.file("wide.toml", &sweep);
    let out = d.0.join("wide.parquet");
    let err = run_sweep_ok(&file, &out, &["--samples", "400", "--backend", "cpu"]);
    let (_, status) = column(&out, "status");
    // Each row that is not ok says why in its `message` (null, read as "", when ok).
    let (_, message) = column(&out, "message");
    for (s, m) in status.iter().zip(&message) {
        assert_eq!(m.is_empty(), s == "ok", "status {s}, message `{m}`");
        if s == "implausible" {
            assert!(
                [
                    "tracked_cycle",
                    "acceleration_within_friction",
                    "energy_balance"
                ]
                .iter()
                .any(|rule| m.contains(rule)),
                "an implausible row's message names no rule: {m}"
            );
        }
    }
    let (ay, _) = column(&out, "peak_lat_accel_mps2");
    let (mu_l, _) = column(&out, "road.mu_scale_left");
    let (mu_r, _) = column(&out, "road.mu_scale_right");
    let count = |s: &str| status.iter().filter(|x| *x == s).count();
    let mut above = 0;
    let mut worst = 0.0f64;
    for i in 0..status.len() {
        // Dry: peak friction D = 1 times the larger side scale.
        let bound = ACCEL_FRICTION_MULTIPLE * mu_l[i].max(mu_r[i]) * G_MPS2 + 0.1;
        if status[i] == "ok" {
            worst = worst.max(ay[i] / bound);
            if ay[i] > bound {
                above += 1;
            }
        }
    }
    let implausible_high = (0..status.len())
        .filter(|&i| status[i] == "implausible" && ay[i] > 100.0)
        .count();
    println!(
        "wide fishhook: {} variants: {} ok, {} implausible ({implausible_high} of them above 100 m/s²), {} invalid, {} diverged; \
         ok rows above 2 μ_max g: {above}; largest ok a_y / bound {worst:.3}",
        status.len(),
        count("ok"),
        count("implausible"),
        count("invalid"),
        count("diverged")
    );
    println!(
        "{}",
        err.lines()
            .filter(|l| l.contains("first"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(above, 0);
    compare_counts_implausible_as_failure(&d, &out, &status);
    assert!(count("ok") > 150, "the wide sweep must run enough rows");
    let over_friction = message
        .iter()
        .filter(|m| m.contains("acceleration_within_friction"))
        .count();
    assert_eq!(
        over_friction, 0,
        "with loads that add up no row exceeds the bound"
    );
    assert!(
        count("invalid") > 0,
        "the wide sweep must exercise the consistency rules"
    );
    assert!(count("ok") > 0);
}

/// `compare` counts `implausible` rows as failures (per group, among all
/// variants) and leaves their metrics out of the statistics, like `diverged`.
fn compare_counts_implausible_as_failure(d: &Dir, results: &Path, status: &[String]) {
    let json = d.0.join("compare.json");
    diffsweep_ok(&[
        "compare",
        results.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--quiet",
    ]);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let (mut failed, mut counted) = (0u64, 0u64);
    for g in j["failures"].as_array().unwrap() {
        for r in g["rates"].as_array().unwrap() {
            if r["state"] == "implausible" {
                failed += r["count"].as_u64().unwrap();
            }
        }
    }
    let metric = j["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "peak_lat_accel_mps2")
        .unwrap();
    for s in metric["summaries"].as_array().unwrap() {
        counted += s["n"].as_u64().unwrap();
    }
    let n = |want: &str| status.iter().filter(|x| *x == want).count() as u64;
    assert_eq!(failed, n("implausible"), "implausible counted as failures");
    assert_eq!(counted, n("ok"), "only ok rows enter the metric statistics");
}

/// Every shipped sweep still gives all (at least 95 %) `ok` rows at a small
/// sample count.
#[test]
fn shipped_sweeps_stay_ok() {
    let d = Dir::new("plaus-shipped");
    let mut failures = Vec::new();
    let mut sweeps: Vec<_> = std::fs::read_dir("sweeps")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    sweeps.sort();
    for s in sweeps {
        let name = s.file_stem().unwrap().to_str().unwrap().to_string();
        let out = d.0.join(format!("{name}.parquet"));
        let err = run_sweep_ok(&s, &out, &["--samples", "3", "--backend", "cpu"]);
        let (_, status) = column(&out, "status");
        let n_ok = status.iter().filter(|x| *x == "ok").count();
        println!("{name}: {n_ok}/{} ok", status.len());
        if (n_ok as f64) < 0.95 * status.len() as f64 {
            failures.push(format!("{name}: {n_ok}/{}: {err}", status.len()));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Each rule catches what it is for: the same finished runs with one metric
/// made wrong are `implausible`, naming the rule; metrics are kept.
#[test]
fn each_rule_flags_a_wrong_metric() {
    let p = preset("suv").unwrap();
    let mut cfg = Config::for_maneuver(ManeuverKind::DriveCycle);
    cfg.cycle = builtin_cycle("us06");
    cfg.powertrain = Powertrain::Electric;
    let q = p;
    let good = simulate::<f64>(&q, &cfg, &RunOptions::default());
    assert_eq!(good.status, Status::Ok, "{:?}", good.message);
    type Wrong = fn(f64) -> f64;
    let cases: [(Metric, Wrong, &str); 4] = [
        (Metric::Distance, |x| 0.5 * x, "tracked_cycle"),
        (Metric::MotorWork, |x| 1.1 * x, "energy_balance"),
        (Metric::DragEnergy, |x| 1.5 * x, "energy_balance"),
        // Dry road: the bound is 2·1·g + 0.1 = 19.72 m/s².
        (
            Metric::PeakLatAccel,
            |_| 20.0,
            "acceleration_within_friction",
        ),
    ];
    for (metric, wrong, rule) in cases {
        let mut r = good.clone();
        let value = wrong(r.get(metric));
        r.metrics[metric as usize] = value;
        classify(&q, &cfg, &mut r);
        assert_eq!(r.status, Status::Implausible, "{metric:?}");
        let msg = r.message.clone().unwrap();
        println!("{metric:?} = {value}: {msg}");
        assert!(msg.contains(rule), "{msg}");
        assert_eq!(r.get(metric), value, "metrics are kept");
    }
    // A launch (mechanical balance with the wheels' spin energy at the end).
    let launch = simulate::<f64>(
        &p,
        &Config::for_maneuver(ManeuverKind::Launch),
        &RunOptions::default(),
    );
    assert_eq!(launch.status, Status::Ok, "{:?}", launch.message);
    let mut r = launch.clone();
    r.metrics[Metric::TireSlipEnergy as usize] += 0.1 * r.get(Metric::MotorWork) / 3.6e6;
    classify(&p, &Config::for_maneuver(ManeuverKind::Launch), &mut r);
    assert_eq!(r.status, Status::Implausible);
}

/// A base vehicle that breaks a consistency rule is an error at `check` time
/// (exit 2), naming the rule and the key; a sampled variant that breaks one is
/// `invalid` with the rule in its message. The car: 772 kg with
/// 3197 kg of unsprung mass per corner.
#[test]
fn inconsistent_inputs_are_rejected_with_the_rule() {
    let d = Dir::new("plaus-consistency");
    d.file(
        "car.toml",
        "base = \"suv\"\n[vehicle]\nmass_kg = 772.0\n[suspension]\nunsprung_mass_kg = 3197.0\n",
    );
    let sweep = d.file(
        "sweep.toml",
        "name = \"t\"\nseed = 1\nsamples = 2\nvehicle = \"car.toml\"\n[maneuver]\nkind = \"launch\"\nduration_s = 0.5\n[layouts]\nawd = \"open\"\n",
    );
    let o = diffsweep(&["check", sweep.to_str().unwrap()]);
    let err = stderr(&o);
    println!("check: {err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("unsprung_below_sprung") && err.contains("suspension.unsprung_mass_kg"),
        "{err}"
    );
    // At the key of the parameter the rule names (line 5 of car.toml).
    assert!(err.contains("car.toml:5:1:"), "{err}");
    // Sampled: the unsprung mass varied across the rule's bound.
    let sweep = d.file(
        "vary.toml",
        "name = \"t\"\nseed = 1\nsamples = 40\nvehicle = \"suv\"\n[maneuver]\nkind = \"launch\"\nduration_s = 0.2\n[layouts]\nawd = \"open\"\n[vary]\n\"suspension.unsprung_mass_kg\" = { uniform = [20.0, 400.0] }\n",
    );
    let out = d.0.join("vary.parquet");
    let err = run_sweep_ok(&sweep, &out, &["--backend", "cpu"]);
    let (_, status) = column(&out, "status");
    let (m_u, _) = column(&out, "suspension.unsprung_mass_kg");
    // SUV: the lightest corner carries 2050·1.30/(2·2.85) = 467.5 kg, so the
    // bound is 233.8 kg.
    for (s, m) in status.iter().zip(&m_u) {
        assert_eq!(s == "invalid", *m > 233.8, "{m} kg: {s}");
    }
    assert!(err.contains("unsprung_below_sprung"), "{err}");
}

/// docs/model.md lists every consistency and plausibility rule by name.
#[test]
fn every_rule_is_documented() {
    let doc = std::fs::read_to_string("docs/model.md").unwrap();
    let consistency = diffsweep::reference::consistency::RULES
        .iter()
        .map(|r| r.name);
    let plausibility = diffsweep::reference::plausibility::RULES
        .iter()
        .map(|r| r.name);
    for name in consistency.chain(plausibility) {
        assert!(
            doc.contains(&format!("| `{name}` |")),
            "docs/model.md lacks rule `{name}`"
        );
    }
}
