//! A results file opened with a reader we did not write: pyarrow, from
//! Python (tests/py/check_results.py checks schema, row count, compression
//! and metadata). With `CI` set, a missing Python or pyarrow fails the test;
//! locally it skips with a loud message.

use std::path::Path;
use std::process::Command;

mod common;
use common::{python_or_skip, run_sweep_ok, Dir};

const SWEEP: &str = concat!(
    "name = \"pyarrow check\"\nseed = 5\nsamples = 16\nsampler = \"lhs\"\n",
    sweep_part!(launch "0.2"),
    "[layouts]\n",
    sweep_part!(awd),
    sweep_part!(rwd),
    sweep_part!(vary_mass),
    "\"tire.cornering_stiffness_n_per_rad\" = { normal = { mean = 90000.0, sd = 5000.0 } }\n",
);

fn json_list(items: &[&str]) -> String {
    let quoted: Vec<String> = items
        .iter()
        .map(|s| diffsweep::output::json_string(s))
        .collect();
    format!("[{}]", quoted.join(","))
}

#[test]
fn pyarrow_reads_the_results() {
    let Some(py) = python_or_skip("parquet_pyarrow", "pyarrow", "pyarrow", "pyarrow") else {
        return;
    };
    let d = Dir::new("pyarrow");
    let sweep = d.file("s.toml", SWEEP);
    let out = d.0.join("r.parquet");
    run_sweep_ok(&sweep, &out, &["--quiet"]);
    let metrics: Vec<&str> = diffsweep::reference::METRICS
        .iter()
        .map(|m| m.name)
        .collect();
    let expected = format!(
        "{{\"rows\":32,\"samples\":16,\"seed\":5,\"params\":{},\"metrics\":{},\"layouts\":{},\"sweep_toml\":{}}}",
        json_list(&["vehicle.mass_kg", "tire.cornering_stiffness_n_per_rad"]),
        json_list(&metrics),
        json_list(&["awd", "rwd"]),
        diffsweep::output::json_string(SWEEP)
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_results.py");
    let o = Command::new(&py)
        .arg(&script)
        .arg(&out)
        .arg(&expected)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "pyarrow check failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}
