//! The point estimates of `diffsweep sensitivity` (first order, total effect
//! and second order) against `SALib.analyze.sobol` on the same rows of a
//! real sweep, to 1e-6, for each layout and for the paired difference.
//!
//! The reference values come from `tests/py/sensitivity_salib.py`, which
//! reads the Parquet file with pyarrow and orders the rows by `sample`
//! (SALib's order). Without python3 + SALib the test fails when `CI` is set
//! and skips loudly otherwise.

use std::ffi::OsStr;

use serde_json::Value;

mod common;
use common::{diffsweep, python_or_skip, python_reference, run_sweep_ok, stderr, Dir};

/// 64 base samples × (2·3 + 2) rows × 2 layouts = 1024 variants of 300 steps.
const SWEEP: &str = include_str!("data/sensitivity_salib.toml");

const METRICS: &str = "final_speed_mps,peak_traction_n,peak_long_accel_mps2";

fn close(what: &str, ours: f64, salib: f64, worst: &mut f64) {
    *worst = worst.max((ours - salib).abs());
    assert!(
        (ours - salib).abs() <= 1e-6,
        "{what}: ours {ours:e}, SALib {salib:e} (difference {:e})",
        (ours - salib).abs()
    );
}

#[test]
fn point_estimates_match_salib() {
    let Some(python) = python_or_skip(
        "sensitivity_salib",
        "SALib.analyze.sobol, pyarrow, numpy",
        "SALib, pyarrow and numpy",
        "SALib pyarrow",
    ) else {
        return;
    };
    let dir = Dir::new("sensitivity-salib");
    let sweep = dir.file("s.toml", SWEEP);
    let results = dir.0.join("r.parquet");
    run_sweep_ok(&sweep, &results, &["--backend", "cpu"]);
    let o = diffsweep(&[
        "sensitivity",
        results.to_str().unwrap(),
        "--metric",
        METRICS,
        "--second-order",
        "--json",
        "-",
        "--quiet",
        "--resamples",
        "50",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ours: Value = serde_json::from_slice(&o.stdout).unwrap();

    let reference = dir.0.join("salib.json");
    let salib = python_reference(
        &python,
        "sensitivity_salib.py",
        &[
            results.as_os_str(),
            OsStr::new(METRICS),
            reference.as_os_str(),
        ],
    );
    let names: Vec<&str> = salib["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();

    let mut checked = 0;
    let mut worst = 0.0f64;
    for t in ours["results"].as_array().unwrap() {
        let key = format!(
            "{}/{}",
            t["metric"].as_str().unwrap(),
            t["subject"].as_str().unwrap()
        );
        let r = &salib["results"][&key];
        assert!(r.is_object(), "SALib has no result for {key}");
        assert!(t["undefined"].is_null(), "{key}: {}", t["undefined"]);
        for p in t["parameters"].as_array().unwrap() {
            let name = p["parameter"].as_str().unwrap();
            let i = names.iter().position(|n| *n == name).unwrap();
            close(
                &format!("{key} S1 {name}"),
                p["first"].as_f64().unwrap(),
                r["S1"][i].as_f64().unwrap(),
                &mut worst,
            );
            close(
                &format!("{key} ST {name}"),
                p["total"].as_f64().unwrap(),
                r["ST"][i].as_f64().unwrap(),
                &mut worst,
            );
            checked += 2;
        }
        for s in t["second_order"].as_array().unwrap() {
            let j = names.iter().position(|n| *n == s["a"]).unwrap();
            let k = names.iter().position(|n| *n == s["b"]).unwrap();
            let what = format!("{key} S2 {} x {}", names[j], names[k]);
            close(
                &what,
                s["second"].as_f64().unwrap(),
                r["S2"][j][k].as_f64().unwrap(),
                &mut worst,
            );
            checked += 1;
        }
    }
    eprintln!("{checked} indices checked; largest difference from SALib {worst:e}");
    // 3 metrics × 3 subjects × (3 × 2 + 3) indices.
    assert_eq!(checked, 81);
}
