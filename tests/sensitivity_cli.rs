//! `diffsweep sensitivity` end to end on a real sweep: a split-μ launch with
//! open differentials, where the friction of the ice side decides the
//! speed, the mass barely matters and `road.transition_x_m` is not read at
//! all (it places a transition road's change of surface; this road is
//! split). Also: id-range shards of the Saltelli design joined give the
//! same indices as one run, a missing shard loses exactly its base samples,
//! and the bad inputs of the design and the command.

use std::path::Path;

use serde_json::Value;

mod common;
use common::{diffsweep, diffsweep_ok, run_sweep_ok, stderr, Dir};

/// 128 base samples × (3 + 2) rows × 2 layouts = 1280 variants of 400 steps.
const SWEEP: &str = include_str!("data/sensitivity_cli.toml");

const VARIANTS: u64 = 1280;

/// `diffsweep sensitivity FILES --json -` parsed.
fn indices(files: &[&Path], extra: &[&str]) -> Value {
    let mut args = vec!["sensitivity".to_string()];
    args.extend(files.iter().map(|p| p.display().to_string()));
    args.extend(["--json", "-", "--quiet"].map(String::from));
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = diffsweep(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The result of `metric` for `subject`.
fn result<'a>(v: &'a Value, metric: &str, subject: &str) -> &'a Value {
    v["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["metric"] == metric && r["subject"] == subject)
        .unwrap_or_else(|| panic!("no result for {metric} / {subject}"))
}

fn param<'a>(r: &'a Value, path: &str) -> &'a Value {
    r["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["parameter"] == path)
        .unwrap()
}

fn ci(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

#[test]
fn ice_friction_dominates_and_shards_give_the_same_indices() {
    let dir = Dir::new("sensitivity");
    let sweep = dir.file("split.toml", SWEEP);
    let full = dir.0.join("full.parquet");
    run_sweep_ok(&sweep, &full, &["--backend", "cpu"]);
    let metrics = ["--metric", "final_speed_mps,peak_traction_n"];
    let one = indices(&[&full], &metrics);

    for subject in ["open", "locked"] {
        let r = result(&one, "final_speed_mps", subject);
        let top = &r["parameters"][0];
        assert_eq!(top["parameter"], "road.mu_scale_left", "{subject}: {r}");
        assert!(top["total"].as_f64().unwrap() > 0.5, "{subject}: {top}");
        // Not read by the maneuver: both indices have 0 in their interval.
        let p = param(r, "road.transition_x_m");
        for what in ["first", "total"] {
            let (x, c) = (p[what].as_f64().unwrap(), ci(&p[format!("{what}_ci")]));
            assert!(c[0] <= 0.0 && 0.0 <= c[1], "{subject} {what}: {c:?}");
            assert!(x.abs() <= c[1] - c[0] + 1e-12, "{subject} {what}: {x}");
        }
    }
    // The paired difference: the ice friction drives each layout's peak
    // traction almost alone, while the mass, nearly a common mode of the
    // two layouts, takes a clear share of the difference's variance
    // (docs/sensitivity.md, "Reading a paired-difference index").
    let d = result(&one, "peak_traction_n", "open − locked");
    assert_eq!(d["kind"], "difference");
    assert_eq!(d["base_samples_used"], 128);
    let total = |r: &Value, path: &str| param(r, path)["total"].as_f64().unwrap();
    let mass_in_difference = total(d, "vehicle.mass_kg");
    assert!(
        ci(&param(d, "vehicle.mass_kg")["total_ci"])[0] > 0.1,
        "the mass matters to the difference: {d}"
    );
    for subject in ["open", "locked"] {
        let r = result(&one, "peak_traction_n", subject);
        assert_eq!(r["parameters"][0]["parameter"], "road.mu_scale_left", "{r}");
        let mass = total(r, "vehicle.mass_kg");
        println!("peak traction, {subject}: S_T of the mass {mass:.3}; of the difference {mass_in_difference:.3}");
        assert!(
            mass < mass_in_difference / 2.0,
            "{subject}: the mass's share of the layout ({mass}) is not well below its share of the difference ({mass_in_difference})"
        );
    }

    // Shards at boundaries inside base samples' groups, joined.
    let cuts = [0, 333, 701, VARIANTS];
    let shards: Vec<_> = cuts
        .windows(2)
        .map(|w| {
            let p = dir.0.join(format!("shard_{}.parquet", w[0]));
            let ids = format!("{}..{}", w[0], w[1]);
            run_sweep_ok(&sweep, &p, &["--backend", "cpu", "--ids", &ids]);
            p
        })
        .collect();
    let refs: Vec<&Path> = shards.iter().map(|p| p.as_path()).collect();
    let joined = indices(&refs, &metrics);
    assert_eq!(one["results"], joined["results"]);

    // Without the last shard, the base samples with a row in it are lost.
    let part = indices(&refs[..2], &metrics);
    let r = result(&part, "final_speed_mps", "locked");
    let first_lost = (701 - 640) / 5; // locked rows start at id 640; 5 rows per base sample
    assert_eq!(r["lost"]["missing"], 128 - first_lost);
    assert_eq!(r["base_samples_used"], first_lost);
    let warning = r["warnings"][0].as_str().unwrap();
    assert!(warning.contains("rows missing from the files"), "{warning}");

    // Report and plots.
    let report = dir.0.join("sens.md");
    let report_args = [
        "sensitivity",
        full.to_str().unwrap(),
        "--metric",
        "final_speed_mps",
        "--report",
        report.to_str().unwrap(),
        "--quiet",
    ];
    diffsweep_ok(&report_args);
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(md.contains("| `road.mu_scale_left` |"), "{md}");
    let plots = dir.0.join("sens_plots");
    for stem in ["open", "locked", "open---locked"] {
        let f = |ext: &str| plots.join(format!("sobol_final_speed_mps_{stem}.{ext}"));
        for ext in ["png", "svg"] {
            assert!(md.contains(&format!("sens_plots/sobol_final_speed_mps_{stem}.{ext}")));
        }
        let dec = png::Decoder::new(std::io::BufReader::new(
            std::fs::File::open(f("png")).unwrap(),
        ));
        let info = dec.read_info().unwrap().info().clone();
        assert_eq!((info.width, info.height), (960, 600), "{stem}");
        let svg = std::fs::read_to_string(f("svg")).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let text: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
        for label in [
            "road.mu_scale_left",
            "vehicle.mass_kg",
            "total effect ST",
            "first order S1",
        ] {
            assert!(
                text.iter().any(|t| t.contains(label)),
                "{stem}: no `{label}` in the SVG"
            );
        }
    }

    // A second report onto the first is refused without --force, before
    // anything is read, and the first report is kept.
    let o = diffsweep(&report_args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("already exists; pass --force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&report).unwrap(), md);
    diffsweep_ok(&[&report_args[..], &["--force"]].concat());
}

#[test]
fn check_describes_the_design_and_samples_sets_the_base() {
    let dir = Dir::new("sensitivity-check");
    let sweep = dir.file("s.toml", SWEEP);
    let o = diffsweep(&["check", sweep.to_str().unwrap(), "--samples", "32"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        out.contains("Saltelli design: 32 base samples x 5 rows (A, B, 3 A_B mixes) = 160 samples per layout"),
        "{out}"
    );
    assert!(
        out.contains("variants 2 layouts x 160 samples = 320"),
        "{out}"
    );
    let second = dir.file(
        "s2.toml",
        &format!("{SWEEP}\n[sensitivity]\nsecond_order = true\n"),
    );
    let o = diffsweep(&["check", second.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("128 base samples x 8 rows"), "{out}");
}

/// `check FILE` exits 2 with an error containing `message`.
fn refused(dir: &Dir, text: &str, message: &str) {
    let f = dir.file("bad.toml", text);
    let o = diffsweep(&["check", f.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(message), "{err}");
}

#[test]
fn bad_designs_are_refused() {
    let dir = Dir::new("sensitivity-bad");
    refused(
        &dir,
        &format!(
            "{}\n[sensitivity]\nsecond_order = true\n",
            SWEEP.replace("\"saltelli\"", "\"sobol\"")
        ),
        "[sensitivity] needs sampler = \"saltelli\" (found sampler \"sobol\")",
    );
    refused(
        &dir,
        &format!("{SWEEP}\n[sensitivity]\nsecond = true\n"),
        "unknown key `second` in [sensitivity]",
    );
    refused(
        &dir,
        &format!("{SWEEP}\n[sensitivity]\nsecond_order = 1\n"),
        "`second_order` must be true or false",
    );
    let fixed_only = SWEEP.split("[vary]").next().unwrap().to_string()
        + "[vary]\n\"vehicle.mass_kg\" = 2000.0\n";
    refused(
        &dir,
        &fixed_only,
        "sampler \"saltelli\" needs at least one varied parameter",
    );
}

#[test]
fn sensitivity_refuses_results_without_the_design() {
    let dir = Dir::new("sensitivity-input");
    let sweep = dir.file(
        "s.toml",
        &SWEEP
            .replace("\"saltelli\"", "\"sobol\"")
            .replace("samples = 128", "samples = 8"),
    );
    let out = dir.0.join("r.parquet");
    run_sweep_ok(&sweep, &out, &["--backend", "cpu"]);
    let o = diffsweep(&["sensitivity", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("not run with sampler = \"saltelli\""),
        "{}",
        stderr(&o)
    );

    let salt = dir.file("t.toml", &SWEEP.replace("samples = 128", "samples = 4"));
    let out = dir.0.join("t.parquet");
    run_sweep_ok(&salt, &out, &["--backend", "cpu"]);
    let o = diffsweep(&["sensitivity", out.to_str().unwrap(), "--second-order"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("second_order = true"), "{}", stderr(&o));
    let o = diffsweep(&["sensitivity", out.to_str().unwrap(), "--metric", "nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--metric nope"), "{}", stderr(&o));
}

#[test]
fn any_id_range_of_the_design_computes_alone() {
    use diffsweep::reference::RunOptions;
    use diffsweep::sensitivity::design::{locate, Role};
    use diffsweep::sweep::{parse, Plan};
    let text = format!("{SWEEP}\n[sensitivity]\nsecond_order = true\n");
    let plan = Plan::new(parse("s.toml", &text, Path::new(".")).unwrap());
    let n = plan.n_variants();
    assert_eq!(n, 2 * 128 * 8);
    let none = |_| RunOptions::default();
    let full = plan.variants(0..n, &none);
    for r in [0..1, 5..13, 1000..1029, 1023..1025, n - 3..n] {
        for v in plan.variants(r.clone(), &none) {
            let f = &full[v.id as usize];
            let bits = |x: &[f64]| x.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&v.values), bits(&f.values), "id {}", v.id);
        }
    }
    // The mixes, on the plan's values: A_B^(i) is A with column i from B,
    // B_A^(i) is B with column i from A, and every layout sees the same rows.
    let rows = 128 * 8;
    for v in &full[..rows] {
        let (j, role) = locate(v.sample, 3, true);
        let row = |k: u64| &full[(j * 8 + k) as usize].values;
        let (a, b) = (row(0), row(7));
        let (from, other, i) = match role {
            Role::AB(i) => (b, a, i),
            Role::BA(i) => (a, b, i),
            _ => continue,
        };
        for c in 0..3 {
            let want = if c == i { from[c] } else { other[c] };
            assert_eq!(v.values[c].to_bits(), want.to_bits(), "sample {}", v.sample);
        }
        assert_eq!(full[v.id as usize + rows].values, v.values);
    }
}
