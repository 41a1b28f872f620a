//! The terminal table, Markdown report and JSON of a sensitivity [`Report`]
//! (number formats and table padding shared with `compare`).

use std::fmt::Write as _;
use std::path::Path;

use super::analysis::{Report, Target};
use super::plots::Figure;
use crate::compare::render::{num, pad_table};

/// An index with three decimals (they live in about [0, 1]).
fn index(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "–".into()
    }
}

fn index_ci(ci: [f64; 2]) -> String {
    format!("[{}, {}]", index(ci[0]), index(ci[1]))
}

/// A target's title: metric, unit and subject.
fn title(t: &Target) -> String {
    let unit = if t.unit.is_empty() || t.unit == "-" {
        String::new()
    } else {
        format!(" [{}]", t.unit)
    };
    let what = match t.kind {
        "layout" => format!("layout {}", t.subject),
        _ => format!("difference {}", t.subject),
    };
    format!("{}{unit}, {what}", t.metric)
}

/// The design and settings line.
fn header(r: &Report) -> String {
    let d = &r.design;
    format!(
        "diffsweep sensitivity: {} file(s); Saltelli design of {} base samples x {} rows over {} parameter(s){}; layouts {}; {}% intervals from {} bootstrap resamples, seed {}",
        r.sources.len(),
        d.base_samples,
        d.group_size,
        d.parameters.len(),
        if d.second_order { " (with second-order rows)" } else { "" },
        r.layouts.join(", "),
        (r.boot.confidence * 100.0).round(),
        r.boot.resamples,
        r.boot.seed
    )
}

/// The rows of a target's table: ranked parameters, then second-order pairs.
fn rows(t: &Target) -> Vec<Vec<String>> {
    let mut rows = vec![vec![
        "parameter".into(),
        "total ST".into(),
        "interval".into(),
        "first S1".into(),
        "interval".into(),
    ]];
    for p in &t.parameters {
        rows.push(vec![
            p.parameter.clone(),
            index(p.total),
            index_ci(p.total_ci),
            index(p.first),
            index_ci(p.first_ci),
        ]);
    }
    for s in &t.second_order {
        rows.push(vec![
            format!("{} × {}", s.a, s.b),
            String::new(),
            String::new(),
            format!("S2 {}", index(s.second)),
            index_ci(s.ci),
        ]);
    }
    rows
}

/// The terminal text: a block per metric and subject, parameters ranked by total effect.
pub fn terminal(r: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{}\n", header(r));
    for t in &r.results {
        let _ = writeln!(
            out,
            "{}: {} base samples used, mean {}, variance {}",
            title(t),
            t.base_samples_used,
            num(t.mean),
            num(t.variance)
        );
        if t.undefined.is_none() {
            out.push_str(&pad_table(&rows(t), &[false, true, false, true, false]));
        }
        for w in &t.warnings {
            let _ = writeln!(out, "  warning: {w}");
        }
        out.push('\n');
    }
    if let Some(list) = undefined_list(r) {
        let _ = writeln!(out, "not analysed (NaN in every row): {list}");
    }
    out
}

/// The metrics left out (NaN in every row), comma-separated; None if none.
fn undefined_list(r: &Report) -> Option<String> {
    (!r.undefined_metrics.is_empty()).then(|| r.undefined_metrics.join(", "))
}

/// The JSON document (NaN as null).
pub fn json(r: &Report) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(r)?)
}

/// A Markdown table of a target.
fn markdown_table(out: &mut String, t: &Target, pct: f64) {
    let _ = writeln!(
        out,
        "| parameter | total effect ST | {pct}% interval | first order S1 | {pct}% interval |"
    );
    let _ = writeln!(out, "|---|---:|---|---:|---|");
    for p in &t.parameters {
        let (st, st_ci) = (index(p.total), index_ci(p.total_ci));
        let (s1, s1_ci) = (index(p.first), index_ci(p.first_ci));
        let _ = writeln!(
            out,
            "| `{}` | {st} | {st_ci} | {s1} | {s1_ci} |",
            p.parameter
        );
    }
    if !t.second_order.is_empty() {
        let _ = writeln!(out, "\n| pair | second order S2 | {pct}% interval |");
        let _ = writeln!(out, "|---|---:|---|");
        for s in &t.second_order {
            let (s2, ci) = (index(s.second), index_ci(s.ci));
            let _ = writeln!(out, "| `{}` × `{}` | {s2} | {ci} |", s.a, s.b);
        }
    }
    out.push('\n');
}

/// The Markdown report, with `figures` embedded (paths relative to `report_path`).
pub fn markdown(r: &Report, figures: &[Figure], report_path: &Path) -> String {
    let base = match report_path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let pct = (r.boot.confidence * 100.0).round();
    let mut out = String::from("# diffsweep sensitivity\n\n");
    let _ = writeln!(out, "{}.\n", header(r));
    for s in &r.sources {
        let _ = writeln!(out, "- result file `{s}`");
    }
    let _ = writeln!(
        out,
        "- parameters: {}\n- a difference `a − b` is layout a's metric less layout b's on the same design row (common random numbers); docs/sensitivity.md says how to read its indices\n",
        r.design
            .parameters
            .iter()
            .map(|p| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (i, t) in r.results.iter().enumerate() {
        let _ = writeln!(out, "## {}\n", title(t));
        let _ = writeln!(
            out,
            "{} base samples used; mean {}, variance {}.\n",
            t.base_samples_used,
            num(t.mean),
            num(t.variance)
        );
        if t.undefined.is_none() {
            markdown_table(&mut out, t, pct);
        }
        for w in &t.warnings {
            let _ = writeln!(out, "> warning: {w}\n");
        }
        for f in figures.iter().filter(|f| f.result == i) {
            let rel = |p: &Path| crate::compare::render::relative_path(p, base);
            let _ = writeln!(
                out,
                "![{}]({})  \n[SVG]({})\n",
                f.title,
                rel(&f.png),
                rel(&f.svg)
            );
        }
    }
    if let Some(list) = undefined_list(r) {
        let _ = writeln!(out, "Not analysed (NaN in every row): {list}.");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_format() {
        assert_eq!(index(0.12345), "0.123");
        assert_eq!(index(f64::NAN), "–");
        assert_eq!(index_ci([-0.01, 1.0]), "[-0.010, 1.000]");
    }
}
