//! A results file opened with a reader we did not write: pyarrow, from
//! Python (tests/py/check_results.py checks schema, row count, compression
//! and metadata). With `CI` set, a missing Python or pyarrow fails the test;
//! locally it skips with a loud message.

use std::path::Path;
use std::process::Command;

mod common;
use common::{Dir, BIN};

const SWEEP: &str = r#"name = "pyarrow check"
seed = 5
samples = 16
sampler = "lhs"
[maneuver]
kind = "launch"
duration_s = 0.2
[layouts]
awd = { front = "open", center = "open", rear = "open", drive = "awd" }
rwd = { front = "open", center = "open", rear = "open", drive = "rwd" }
[vary]
"vehicle.mass_kg" = { uniform = [1900.0, 2100.0] }
"tire.cornering_stiffness_n_per_rad" = { normal = { mean = 90000.0, sd = 5000.0 } }
"#;

fn python() -> Option<String> {
    for py in ["python3", "python"] {
        let ok = Command::new(py)
            .args(["-c", "import pyarrow"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
        if ok {
            return Some(py.to_string());
        }
    }
    None
}

fn json_list(items: &[&str]) -> String {
    let quoted: Vec<String> = items
        .iter()
        .map(|s| diffsweep::output::json_string(s))
        .collect();
    format!("[{}]", quoted.join(","))
}

#[test]
fn pyarrow_reads_the_results() {
    let Some(py) = python() else {
        if std::env::var_os("CI").is_some() {
            panic!(
                "CI is set but python3 with pyarrow is missing: .ci/run must `pip install pyarrow`"
            );
        }
        eprintln!("\n*** SKIPPED parquet_pyarrow: python3 with pyarrow not found (pip install pyarrow) ***\n");
        return;
    };
    let d = Dir::new("pyarrow");
    let sweep = d.file("s.toml", SWEEP);
    let out = d.0.join("r.parquet");
    let o = Command::new(BIN)
        .args([
            "run",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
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
