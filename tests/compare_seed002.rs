//! Issue 7's model-level check on a small seed 002 sweep, simulated with the
//! reference model and compared end to end (Parquet → `compare::run` → JSON).
//!
//! The issue asks that torque-sensing ranks above open on peak tractive force
//! on the split-friction road (Holm-adjusted p < 0.01), and that on a uniform
//! road the difference is small and its interval reported honestly. The two
//! layouts are seed 002's extremes, the `s002_torsen_torsen` preset (Torsen
//! front and rear axle differentials, TBR 3, open center) against
//! `s002_open_open` (open everywhere), both 4WD: on the split road the open
//! axles hold each tarmac wheel to the torque its ice partner can take, while
//! the Torsen axles pass up to TBR times that to the tarmac side.

mod compare_common;

use compare_common::{args, s, simulate_results, Draw, Gen, TempDir};
use diffsweep::reference::{
    layout_preset, preset, Config, Layout, ManeuverKind, Params, RoadSpec, RunOptions, Surface,
    Variant,
};
use serde_json::Value;

/// (name, layout preset) of the two layouts compared; the first is expected
/// to win on the split road, the second is the baseline.
fn layouts() -> [(&'static str, &'static str); 2] {
    [
        ("torsen_torsen", "s002_torsen_torsen"),
        ("open_open", "s002_open_open"),
    ]
}

/// The preset's layout, with the parameter values it sets applied to `p`.
fn apply_preset(p: &mut Params, name: &str) -> Layout {
    let lp = layout_preset(name).unwrap();
    for (k, v) in lp.sets {
        p.set(k, *v).unwrap();
    }
    lp.layout
}

const SAMPLES: u64 = 16;

/// A launch of the seed 002 vehicle at 30 % throttle for 2.5 s, with mass and
/// per-side friction scales drawn per sample; the same draws for every layout.
fn sweep(road: RoadSpec, dir: &TempDir, name: &str) -> std::path::PathBuf {
    let base = preset("seed002").unwrap();
    let mut g = Gen(2002);
    let mut variants = Vec::new();
    let draws: Vec<[(String, f64); 3]> = (0..SAMPLES)
        .map(|_| {
            [
                ("vehicle.mass_kg".to_string(), g.range(1350.0, 1550.0)),
                ("road.mu_scale_left".to_string(), g.range(0.9, 1.1)),
                ("road.mu_scale_right".to_string(), g.range(0.9, 1.1)),
            ]
        })
        .collect();
    for (lname, lpreset) in layouts() {
        for (sample, d) in draws.iter().enumerate() {
            let mut p = base;
            let layout = apply_preset(&mut p, lpreset);
            p.maneuver.duration_s = 2.5;
            p.maneuver.throttle = 0.3;
            for (path, v) in d {
                p.set(path, *v).unwrap();
            }
            let mut config = Config::for_maneuver(ManeuverKind::Launch);
            config.layout = layout;
            config.road = road.clone();
            variants.push((
                Draw {
                    layout: lname.to_string(),
                    sample: sample as u64,
                    params: d.to_vec(),
                },
                Variant {
                    params: p,
                    config,
                    options: RunOptions::default(),
                },
            ));
        }
    }
    let (results, out) = simulate_results(
        &variants,
        vec![
            ("diffsweep.seed".into(), "2002".into()),
            ("diffsweep.backend".into(), "reference".into()),
            ("diffsweep.version".into(), env!("CARGO_PKG_VERSION").into()),
        ],
    );
    assert!(out
        .iter()
        .all(|r| r.status == diffsweep::reference::Status::Ok));
    let path = dir.path(&format!("{name}.parquet"));
    results.write(&path);
    path
}

fn compare(results: &std::path::Path, dir: &TempDir, name: &str) -> Value {
    let json = dir.path(&format!("{name}.json"));
    let report = dir.path(&format!("{name}.md"));
    let a = args(&[
        s(results),
        "--baseline",
        layouts()[1].0,
        "--json",
        s(&json),
        "--report",
        s(&report),
        "--quiet",
    ]);
    diffsweep::compare::run(&a).unwrap();
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(
        md.contains("## `peak_traction_n` (N)"),
        "report lacks the metric section"
    );
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

fn traction(an: &Value) -> (&Value, &Value) {
    let m = an["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "peak_traction_n")
        .expect("peak_traction_n compared");
    (m, &m["comparisons"][0])
}

/// The sweep on `road` compared (`name` names the files): the analysis;
/// prints the traction comparison.
fn compared_on(road: RoadSpec, dir: &TempDir, name: &str) -> Value {
    let results = sweep(road, dir, name);
    let an = compare(&results, dir, name);
    let (_, c) = traction(&an);
    eprintln!("{name}: {}", serde_json::to_string_pretty(c).unwrap());
    an
}

/// A JSON interval `[low, high]`.
fn interval(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

#[test]
fn split_friction_ranks_and_uniform_road_is_honest() {
    let dir = TempDir::new("compare-seed002");
    let (winner, open) = (layouts()[0].0, layouts()[1].0);

    // Split: left wheels on ice, right on dry.
    let split = RoadSpec::Split {
        left: Surface::Ice,
        right: Surface::Dry,
    };
    let an = compared_on(split, &dir, "split");
    let (m, c) = traction(&an);
    assert_eq!(c["a"], winner);
    assert_eq!(c["b"], open);
    assert_eq!(c["paired"], true, "same samples across layouts must pair");
    assert_eq!(c["test"], "wilcoxon_signed_rank");
    assert_eq!(c["n_a"], SAMPLES);
    let p_holm = c["p_holm"].as_f64().unwrap();
    assert!(p_holm < 0.01, "Holm-adjusted p {p_holm} not below 0.01");
    let split_diff = c["mean_diff"].as_f64().unwrap();
    assert!(split_diff > 0.0);
    let ci = interval(&c["diff_ci"]);
    assert!(
        ci[0] > 0.0,
        "split-road interval {ci:?} should exclude zero"
    );
    assert_eq!(m["best"], winner);
    assert_eq!(c["better"], winner);
    let p_best = m["summaries"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["group"] == winner)
        .unwrap()["p_best"]
        .as_f64()
        .unwrap();
    assert!(p_best > 0.99, "P(best) {p_best}");

    // Uniform dry road, same draws: the layouts barely differ.
    let uniform = RoadSpec::Uniform {
        surface: Surface::Dry,
    };
    let an = compared_on(uniform, &dir, "uniform");
    let (_, c) = traction(&an);
    let d = c["mean_diff"].as_f64().unwrap();
    let mean_open = c["mean_b"].as_f64().unwrap();
    let ci = interval(&c["diff_ci"]);
    let t_ci = interval(&c["t_test"]["ci"]);
    // Small: under 2 % of the force, and a small fraction of the split-road effect.
    assert!(
        d.abs() < 0.02 * mean_open,
        "uniform difference {d} N of {mean_open} N"
    );
    assert!(
        d.abs() < 0.2 * split_diff,
        "uniform {d} N vs split {split_diff} N"
    );
    // Honest: both intervals are finite, contain the estimate, and are narrow
    // compared with the split-road effect; an interval that excludes zero comes
    // with a small p-value and one that includes zero with a large one.
    for iv in [ci, t_ci] {
        assert!(
            iv[0].is_finite() && iv[1].is_finite() && iv[0] <= d && d <= iv[1],
            "{iv:?} vs {d}"
        );
        assert!(
            iv[1] - iv[0] < 0.2 * split_diff,
            "interval {iv:?} too wide to be informative"
        );
    }
    let p_t = c["t_test"]["p_value"].as_f64().unwrap();
    assert_eq!(
        t_ci[0] > 0.0 || t_ci[1] < 0.0,
        p_t < 0.05,
        "t interval and p disagree"
    );
    let md = std::fs::read_to_string(dir.path("uniform.md")).unwrap();
    let section = md
        .split("\n## ")
        .find(|s| s.starts_with("`peak_traction_n`"))
        .expect("peak_traction_n section in the report");
    let row = section
        .lines()
        .find(|l| l.starts_with(&format!("| {winner} − {open} |")) && l.contains("paired"))
        .expect("comparison row in the report");
    assert!(
        row.contains('[') && row.contains(']'),
        "interval missing from {row}"
    );
}
