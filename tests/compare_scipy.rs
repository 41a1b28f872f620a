//! Every deterministic statistic of `diffsweep compare` against scipy.stats
//! (and numpy) on fixed data, to 1e-6 (relative, or absolute near zero).
//!
//! The reference values come from `tests/py/compare_scipy.py`. Without
//! python3 + scipy the test fails when `CI` is set and skips loudly otherwise.

use std::path::PathBuf;
use std::process::Command;

use diffsweep::compare::stats::{self, PMethod};
use serde_json::{json, Value};

mod common;
use common::python_or_skip;

/// Deterministic test data: a SplitMix64 stream mapped to floats.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Roughly normal (sum of 12 uniforms − 6), scaled.
    fn normal(&mut self, mean: f64, sd: f64) -> f64 {
        let s: f64 = (0..12).map(|_| self.uniform()).sum();
        mean + sd * (s - 6.0)
    }
    fn normals(&mut self, n: usize, mean: f64, sd: f64) -> Vec<f64> {
        (0..n).map(|_| self.normal(mean, sd)).collect()
    }
    /// Values rounded to `step`, so there are ties.
    fn rounded(&mut self, n: usize, mean: f64, sd: f64, step: f64) -> Vec<f64> {
        (0..n)
            .map(|_| (self.normal(mean, sd) / step).round() * step)
            .collect()
    }
}

fn close(what: &str, ours: f64, reference: f64) {
    let tol = 1e-6 * reference.abs().max(1e-3);
    assert!(
        (ours - reference).abs() <= tol || (ours.is_nan() && reference.is_nan()),
        "{what}: ours {ours:e}, scipy {reference:e} (difference {:e}, tolerance {tol:e})",
        (ours - reference).abs()
    );
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

#[test]
fn statistics_match_scipy() {
    let Some(python) = python_or_skip(
        "compare_scipy",
        "scipy.stats, numpy",
        "scipy and numpy",
        "scipy",
    ) else {
        return;
    };
    let mut g = Gen(20_240_607);

    // Data sets.
    let summary: Vec<Vec<f64>> = vec![
        vec![3.0],
        vec![1.0, 2.0],
        vec![5.0, 1.0, 4.0, 2.0, 3.0],
        g.normals(17, 10.0, 2.0),
        g.rounded(40, 0.0, 1.0, 0.5),
        g.normals(201, -3.0, 0.1),
        (0..100).map(|i| 1e6 + i as f64 * 1e-3).collect(),
    ];
    let probs = [0.0, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0];

    let wilcoxon: Vec<Vec<f64>> = vec![
        g.normals(7, 0.5, 1.0),        // exact, small
        g.normals(20, 0.3, 1.0),       // exact
        g.normals(50, 0.1, 1.0),       // exact at the limit
        g.normals(51, 0.2, 1.0),       // normal approximation
        g.normals(300, 0.05, 1.0),     // normal approximation, large
        g.rounded(30, 0.4, 1.0, 0.25), // ties → normal with tie correction
        {
            let mut d = g.normals(25, 1.0, 0.5); // zeros dropped, no ties → exact on 22
            d[3] = 0.0;
            d[10] = 0.0;
            d[20] = 0.0;
            d
        },
        {
            let mut d = g.rounded(60, 0.0, 1.0, 0.5); // zeros and ties
            d[0] = 0.0;
            d
        },
        vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], // all positive: the most extreme exact p
    ];

    let mwu: Vec<(Vec<f64>, Vec<f64>)> = vec![
        (g.normals(5, 0.0, 1.0), g.normals(6, 1.0, 1.0)), // exact
        (g.normals(8, 0.0, 1.0), g.normals(30, 0.6, 1.0)), // exact (one side ≤ 8)
        (g.normals(3, 0.0, 1.0), g.normals(200, 0.6, 1.0)), // exact, very unequal
        (g.normals(9, 0.0, 1.0), g.normals(12, 0.6, 1.0)), // asymptotic
        (g.normals(150, 0.0, 1.0), g.normals(170, 0.2, 1.5)), // asymptotic, large
        (g.rounded(7, 0.0, 1.0, 0.5), g.rounded(7, 0.5, 1.0, 0.5)), // ties → asymptotic
        (g.rounded(60, 0.0, 1.0, 1.0), g.rounded(45, 0.3, 1.0, 1.0)), // heavy ties
    ];

    let welch: Vec<(Vec<f64>, Vec<f64>, f64)> = vec![
        (g.normals(5, 0.0, 1.0), g.normals(7, 1.0, 3.0), 0.95),
        (g.normals(40, 100.0, 5.0), g.normals(25, 103.0, 1.0), 0.95),
        (g.normals(2, 0.0, 1.0), g.normals(2, 0.5, 1.0), 0.9),
        (g.normals(300, 0.0, 1.0), g.normals(280, 0.01, 1.0), 0.99),
    ];
    let one_sample: Vec<(Vec<f64>, f64)> = vec![
        (g.normals(3, 1.0, 1.0), 0.95),
        (g.normals(30, 0.2, 1.0), 0.95),
        (g.normals(500, -0.05, 2.0), 0.8),
    ];
    let wilson = [
        (0usize, 10usize, 0.95),
        (10, 10, 0.95),
        (1, 1, 0.95),
        (3, 17, 0.95),
        (50, 100, 0.9),
        (7, 1000, 0.99),
        (999, 1000, 0.95),
    ];
    let t_critical = [
        (0.05, 1.0),
        (0.05, 2.0),
        (0.05, 4.3),
        (0.01, 29.0),
        (0.2, 1234.5),
        (0.05, 0.7),
    ];
    let normal_q = [0.5, 0.975, 0.995, 0.025, 1e-10, 0.8];
    let holm_fams: Vec<Vec<f64>> = vec![
        vec![0.01, 0.04, 0.03, 0.005],
        vec![0.5, f64::NAN, 0.001, 0.2, 0.2, 0.9],
        vec![1e-12, 0.3, 0.3],
        (0..40).map(|_| g.uniform() * 0.2).collect(),
    ];
    let cliff: Vec<(Vec<f64>, Vec<f64>)> = vec![
        (g.normals(13, 0.0, 1.0), g.normals(9, 0.5, 1.0)),
        (g.rounded(30, 0.0, 1.0, 0.5), g.rounded(20, 0.2, 1.0, 0.5)),
        (vec![1.0, 1.0, 1.0], vec![1.0, 1.0]),
    ];

    // Our side, and the methods we chose (passed to scipy explicitly).
    let our_w: Vec<_> = wilcoxon
        .iter()
        .map(|d| stats::wilcoxon_signed_rank(d).expect("non-zero differences"))
        .collect();
    let our_u: Vec<_> = mwu
        .iter()
        .map(|(x, y)| stats::mann_whitney_u(x, y).expect("non-empty"))
        .collect();
    let method = |m: PMethod| match m {
        PMethod::Exact => "exact",
        _ => "normal",
    };
    // The method rules are as documented: check they picked what was meant.
    let w_methods: Vec<&str> = our_w.iter().map(|w| method(w.method)).collect();
    assert_eq!(
        w_methods,
        ["exact", "exact", "exact", "normal", "normal", "normal", "exact", "normal", "exact"]
    );
    let u_methods: Vec<&str> = our_u.iter().map(|u| method(u.method)).collect();
    assert_eq!(
        u_methods,
        ["exact", "exact", "exact", "normal", "normal", "normal", "normal"]
    );

    let cases = json!({
        "summary": summary.iter().map(|x| json!({"x": x, "p": probs})).collect::<Vec<_>>(),
        "wilcoxon": wilcoxon.iter().zip(&w_methods).map(|(d, m)| json!({"d": d, "method": m})).collect::<Vec<_>>(),
        "mann_whitney": mwu.iter().zip(&u_methods).map(|((x, y), m)| json!({"x": x, "y": y, "method": m})).collect::<Vec<_>>(),
        "welch": welch.iter().map(|(x, y, c)| json!({"x": x, "y": y, "confidence": c})).collect::<Vec<_>>(),
        "one_sample_t": one_sample.iter().map(|(d, c)| json!({"d": d, "confidence": c})).collect::<Vec<_>>(),
        "wilson": wilson.iter().map(|(k, n, c)| json!({"k": k, "n": n, "confidence": c})).collect::<Vec<_>>(),
        "t_critical": t_critical.iter().map(|(a, df)| json!({"alpha": a, "df": df})).collect::<Vec<_>>(),
        "normal_quantile": normal_q,
        "holm": holm_fams,
        "cliffs_delta": cliff.iter().map(|(x, y)| json!({"x": x, "y": y})).collect::<Vec<_>>(),
    });
    let dir = std::env::temp_dir().join(format!("diffsweep-compare-scipy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("cases.json");
    let output = dir.join("reference.json");
    std::fs::write(&input, serde_json::to_string(&cases).unwrap()).unwrap();
    let script: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "tests",
        "py",
        "compare_scipy.py",
    ]
    .iter()
    .collect();
    let run = Command::new(&python)
        .arg(&script)
        .arg(&input)
        .arg(&output)
        .output()
        .expect("running the scipy reference script");
    assert!(
        run.status.success(),
        "{} failed:\n{}",
        script.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    eprintln!(
        "reference: scipy {} numpy {}",
        r["scipy_version"], r["numpy_version"]
    );

    for (i, (x, rv)) in summary
        .iter()
        .zip(r["summary"].as_array().unwrap())
        .enumerate()
    {
        close(&format!("mean #{i}"), stats::mean(x), f(&rv["mean"]));
        if x.len() > 1 {
            close(&format!("sd #{i}"), stats::sd(x), f(&rv["sd"]));
        } else {
            assert!(stats::sd(x).is_nan());
        }
        for (p, q) in probs.iter().zip(rv["quantiles"].as_array().unwrap()) {
            close(&format!("quantile {p} #{i}"), stats::quantile(x, *p), f(q));
        }
        close(
            &format!("median #{i}"),
            stats::median(x),
            stats::quantile(x, 0.5),
        );
    }
    for (i, (w, rv)) in our_w
        .iter()
        .zip(r["wilcoxon"].as_array().unwrap())
        .enumerate()
    {
        close(
            &format!("wilcoxon statistic #{i}"),
            w.statistic,
            f(&rv["statistic"]),
        );
        close(&format!("wilcoxon p #{i}"), w.p_value, f(&rv["p_value"]));
    }
    for (i, (u, rv)) in our_u
        .iter()
        .zip(r["mann_whitney"].as_array().unwrap())
        .enumerate()
    {
        close(&format!("Mann–Whitney U #{i}"), u.u1, f(&rv["u1"]));
        close(
            &format!("Mann–Whitney p #{i}"),
            u.p_value,
            f(&rv["p_value"]),
        );
    }
    for (i, ((x, y, c), rv)) in welch.iter().zip(r["welch"].as_array().unwrap()).enumerate() {
        let t = stats::welch_t(x, y, *c).unwrap();
        close(&format!("Welch t #{i}"), t.t, f(&rv["t"]));
        close(&format!("Welch df #{i}"), t.df, f(&rv["df"]));
        close(&format!("Welch p #{i}"), t.p_value, f(&rv["p_value"]));
        close(&format!("Welch CI low #{i}"), t.ci[0], f(&rv["ci"][0]));
        close(&format!("Welch CI high #{i}"), t.ci[1], f(&rv["ci"][1]));
    }
    for (i, ((d, c), rv)) in one_sample
        .iter()
        .zip(r["one_sample_t"].as_array().unwrap())
        .enumerate()
    {
        let t = stats::one_sample_t(d, *c).unwrap();
        close(&format!("paired t #{i}"), t.t, f(&rv["t"]));
        close(&format!("paired df #{i}"), t.df, f(&rv["df"]));
        close(&format!("paired p #{i}"), t.p_value, f(&rv["p_value"]));
        close(&format!("paired CI low #{i}"), t.ci[0], f(&rv["ci"][0]));
        close(&format!("paired CI high #{i}"), t.ci[1], f(&rv["ci"][1]));
    }
    for (i, ((k, n, c), rv)) in wilson
        .iter()
        .zip(r["wilson"].as_array().unwrap())
        .enumerate()
    {
        let ci = stats::wilson(*k, *n, *c);
        close(&format!("Wilson low #{i}"), ci[0], f(&rv[0]));
        close(&format!("Wilson high #{i}"), ci[1], f(&rv[1]));
    }
    for (i, ((a, df), rv)) in t_critical
        .iter()
        .zip(r["t_critical"].as_array().unwrap())
        .enumerate()
    {
        close(
            &format!("t critical #{i}"),
            stats::t_critical(*a, *df),
            f(rv),
        );
    }
    for (p, rv) in normal_q
        .iter()
        .zip(r["normal_quantile"].as_array().unwrap())
    {
        close(
            &format!("normal quantile {p}"),
            stats::normal_quantile(*p),
            f(rv),
        );
    }
    for (i, (fam, rv)) in holm_fams
        .iter()
        .zip(r["holm"].as_array().unwrap())
        .enumerate()
    {
        let ours = stats::holm(fam);
        for (j, (o, e)) in ours.iter().zip(rv.as_array().unwrap()).enumerate() {
            close(&format!("Holm #{i}[{j}]"), *o, f(e));
        }
    }
    for (i, ((x, y), rv)) in cliff
        .iter()
        .zip(r["cliffs_delta"].as_array().unwrap())
        .enumerate()
    {
        close(
            &format!("Cliff's delta #{i}"),
            stats::cliffs_delta(x, y),
            f(rv),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
