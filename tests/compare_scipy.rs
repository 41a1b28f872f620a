//! Every deterministic statistic of `diffsweep compare` against scipy.stats
//! (and numpy) on fixed data, to 1e-6 (relative, or absolute near zero).
//!
//! The reference values come from `tests/py/compare_scipy.py`. Without
//! python3 + scipy the test fails when `CI` is set and skips loudly otherwise.

use diffsweep::compare::stats::{self, PMethod};
use serde_json::{json, Value};

mod common;
mod compare_common;
use common::{python_or_skip, python_reference};
use compare_common::Gen;

fn close(what: &str, ours: f64, reference: f64) {
    let tol = 1e-6 * reference.abs().max(1e-3);
    assert!(
        (ours - reference).abs() <= tol || (ours.is_nan() && reference.is_nan()),
        "{what}: ours {ours:e}, scipy {reference:e} (difference {:e}, tolerance {tol:e})",
        (ours - reference).abs()
    );
}

/// A t-test's statistic, degrees of freedom, p-value and interval against
/// scipy's `rv` (each check named `what` and the quantity).
fn close_t(what: &str, t: &stats::TTest, rv: &Value) {
    close(&format!("{what} t"), t.t, f(&rv["t"]));
    close(&format!("{what} df"), t.df, f(&rv["df"]));
    close(&format!("{what} p"), t.p_value, f(&rv["p_value"]));
    close(&format!("{what} CI low"), t.ci[0], f(&rv["ci"][0]));
    close(&format!("{what} CI high"), t.ci[1], f(&rv["ci"][1]));
}

/// `check(i, case, reference)` for each of `ours` and its reference
/// result in `r[key]`, in order.
fn each<T>(ours: &[T], r: &Value, key: &str, check: impl Fn(usize, &T, &Value)) {
    let reference = r[key].as_array().unwrap();
    for (i, (case, rv)) in ours.iter().zip(reference).enumerate() {
        check(i, case, rv);
    }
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
        (0..40).map(|_| g.unit() * 0.2).collect(),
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
    let r = python_reference(&python, "compare_scipy.py", &[&input, &output]);
    eprintln!(
        "reference: scipy {} numpy {}",
        r["scipy_version"], r["numpy_version"]
    );

    each(&summary, &r, "summary", |i, x, rv| {
        close(&format!("mean #{i}"), stats::mean(x), f(&rv["mean"]));
        if x.len() > 1 {
            close(&format!("sd #{i}"), stats::sd(x), f(&rv["sd"]));
        } else {
            assert!(stats::sd(x).is_nan());
        }
        for (p, q) in probs.iter().zip(rv["quantiles"].as_array().unwrap()) {
            close(&format!("quantile {p} #{i}"), stats::quantile(x, *p), f(q));
        }
        let median = stats::quantile(x, 0.5);
        close(&format!("median #{i}"), stats::median(x), median);
    });
    each(&our_w, &r, "wilcoxon", |i, w, rv| {
        let what = format!("wilcoxon #{i}");
        close(
            &format!("{what} statistic"),
            w.statistic,
            f(&rv["statistic"]),
        );
        close(&format!("{what} p"), w.p_value, f(&rv["p_value"]));
    });
    each(&our_u, &r, "mann_whitney", |i, u, rv| {
        close(&format!("Mann–Whitney #{i} U"), u.u1, f(&rv["u1"]));
        close(
            &format!("Mann–Whitney #{i} p"),
            u.p_value,
            f(&rv["p_value"]),
        );
    });
    each(&welch, &r, "welch", |i, (x, y, c), rv| {
        let t = stats::welch_t(x, y, *c).unwrap();
        close_t(&format!("Welch #{i}"), &t, rv);
    });
    each(&one_sample, &r, "one_sample_t", |i, (d, c), rv| {
        let t = stats::one_sample_t(d, *c).unwrap();
        close_t(&format!("paired #{i}"), &t, rv);
    });
    each(&wilson, &r, "wilson", |i, (k, n, c), rv| {
        let ci = stats::wilson(*k, *n, *c);
        close(&format!("Wilson #{i} low"), ci[0], f(&rv[0]));
        close(&format!("Wilson #{i} high"), ci[1], f(&rv[1]));
    });
    each(&t_critical, &r, "t_critical", |i, (a, df), rv| {
        let t = stats::t_critical(*a, *df);
        close(&format!("t critical #{i}"), t, f(rv));
    });
    each(&normal_q, &r, "normal_quantile", |_, p, rv| {
        close(
            &format!("normal quantile {p}"),
            stats::normal_quantile(*p),
            f(rv),
        );
    });
    each(&holm_fams, &r, "holm", |i, fam, rv| {
        let ours = stats::holm(fam);
        for (j, (o, e)) in ours.iter().zip(rv.as_array().unwrap()).enumerate() {
            close(&format!("Holm #{i}[{j}]"), *o, f(e));
        }
    });
    each(&cliff, &r, "cliffs_delta", |i, (x, y), rv| {
        let delta = stats::cliffs_delta(x, y);
        close(&format!("Cliff's delta #{i}"), delta, f(rv));
    });
    let _ = std::fs::remove_dir_all(&dir);
}
