//! Terminal table, Markdown report and JSON of an [`Analysis`].

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::analysis::{Analysis, Comparison, Goal, MetricResult};
use super::plots::Figure;

/// A number in 4 significant digits, in exponent form when very large or small.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "–".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let a = x.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.3e}");
    }
    let digits = 3 - a.log10().floor() as i32;
    let s = format!("{:.*}", digits.max(0) as usize, x);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A p-value.
pub fn pval(p: f64) -> String {
    if p.is_nan() {
        "–".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// A relative difference in percent.
fn rel(r: f64) -> String {
    if r.is_finite() {
        format!("{:+.2}%", 100.0 * r)
    } else {
        "–".into()
    }
}

fn interval(ci: [f64; 2]) -> String {
    format!("[{}, {}]", num(ci[0]), num(ci[1]))
}

fn unit_suffix(m: &MetricResult) -> String {
    if m.unit.is_empty() || m.unit == "-" {
        String::new()
    } else {
        format!(" {}", m.unit)
    }
}

fn goal_text(g: Goal) -> &'static str {
    match g {
        Goal::Higher => "higher is better",
        Goal::Lower => "lower is better",
        Goal::Neither => "no better direction",
    }
}

fn pad_table(rows: &[Vec<String>], right: &[bool]) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for r in rows {
        let mut line = String::from("  ");
        for (c, cell) in r.iter().enumerate() {
            let pad = width[c] - cell.chars().count();
            if right.get(c).copied().unwrap_or(true) {
                line.push_str(&" ".repeat(pad));
                line.push_str(cell);
            } else {
                line.push_str(cell);
                line.push_str(&" ".repeat(pad));
            }
            line.push_str("  ");
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn comparison_line(c: &Comparison, unit: &str) -> String {
    let test = if c.paired {
        format!("paired (n {}), Wilcoxon", c.n_a)
    } else {
        let welch = c
            .t_test
            .map(|t| format!(", Welch p {}", pval(t.p_value)))
            .unwrap_or_default();
        format!("unpaired (n {} / {}){welch}, Mann–Whitney", c.n_a, c.n_b)
    };
    let verdict = match &c.better {
        Some(g) => format!("  → {g} better"),
        None => String::new(),
    };
    format!(
        "{} − {}: Δ {}{unit} {} ({}) ; {test} p {} (Holm {}) ; Cliff's δ {}{verdict}",
        c.a,
        c.b,
        num(c.mean_diff),
        interval(c.diff_ci),
        rel(c.rel_diff),
        pval(c.p_value),
        pval(c.p_holm),
        num(c.cliffs_delta)
    )
}

/// The terminal table: one block per metric (best group marked `*`), then the failure rates.
pub fn terminal(an: &Analysis) -> String {
    let mut out = String::new();
    let pct = (an.settings.confidence * 100.0).round();
    let _ = writeln!(
        out,
        "diffsweep compare: {} rows from {} file(s), grouped by `{}` ({} groups); {pct}% intervals, {} bootstrap resamples, seed {}",
        an.rows,
        an.sources.len(),
        an.settings.by,
        an.groups.len(),
        an.settings.resamples,
        an.settings.seed
    );
    if !an.paired_groups.is_empty() {
        let _ = writeln!(
            out,
            "paired by common random numbers: {}",
            an.paired_groups
                .iter()
                .map(|p| format!("{}–{}", p[0], p[1]))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    for m in &an.metrics {
        let unit = unit_suffix(m);
        let _ = writeln!(
            out,
            "\n{} [{}] ({}{})",
            m.name,
            if m.unit.is_empty() { "-" } else { &m.unit },
            goal_text(m.goal),
            if m.kind == "flag" { "; 0/1 flag" } else { "" }
        );
        let mut rows = vec![vec![
            "".to_string(),
            an.settings.by.clone(),
            "n".into(),
            "mean".into(),
            format!("mean {pct}% CI"),
            "sd".into(),
            "median".into(),
            format!("median {pct}% CI"),
            "p5".into(),
            "p95".into(),
            "P(best)".into(),
        ]];
        for s in &m.summaries {
            let mark = if m.best.as_deref() == Some(s.group.as_str()) {
                "*"
            } else {
                ""
            };
            let n = if s.missing > 0 {
                format!("{} (+{} NaN)", s.n, s.missing)
            } else {
                s.n.to_string()
            };
            rows.push(vec![
                mark.into(),
                s.group.clone(),
                n,
                num(s.mean),
                interval(s.mean_ci),
                num(s.sd),
                num(s.median),
                interval(s.median_ci),
                num(s.p05),
                num(s.p95),
                s.p_best.map(|p| format!("{p:.3}")).unwrap_or("–".into()),
            ]);
        }
        let right = [
            false, false, true, true, true, true, true, true, true, true, true,
        ];
        out.push_str(&pad_table(&rows, &right));
        for c in &m.comparisons {
            let _ = writeln!(out, "    {}", comparison_line(c, &unit));
        }
    }
    if !an.failures.is_empty() {
        let _ = writeln!(out, "\nfailure rates ({pct}% Wilson intervals)");
        let mut rows = vec![{
            let mut h = vec![an.settings.by.clone(), "rows".into()];
            if let Some(f) = an.failures.first() {
                h.extend(f.rates.iter().map(|r| r.state.clone()));
            }
            h
        }];
        for g in &an.failures {
            let mut r = vec![g.group.clone(), g.rows.to_string()];
            r.extend(g.rates.iter().map(|r| {
                format!(
                    "{}/{} {:.1}% [{:.1}, {:.1}]",
                    r.count,
                    r.total,
                    100.0 * r.rate,
                    100.0 * r.ci[0],
                    100.0 * r.ci[1]
                )
            }));
            rows.push(r);
        }
        out.push_str(&pad_table(&rows, &[false]));
    }
    let _ = writeln!(
        out,
        "\n* best mean by the metric's goal; Δ = mean difference with its bootstrap interval; Holm over {} tests.",
        an.settings.holm_family
    );
    out
}

/// The JSON document (NaN as null).
pub fn json(an: &Analysis) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(an)?)
}

/// Where plots go when only `--report` is given: `<stem>_plots/` beside the report.
pub fn default_plot_dir(report: &Path) -> PathBuf {
    let stem = report
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "report".into());
    report
        .parent()
        .unwrap_or(Path::new(""))
        .join(format!("{stem}_plots"))
}

/// `target` relative to directory `base` (both made absolute first); the
/// absolute path where there is no common prefix.
fn relative(target: &Path, base: &Path) -> String {
    let abs = |p: &Path| -> PathBuf {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        // Lexically normalise `.` and `..`.
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                std::path::Component::CurDir => {}
                std::path::Component::ParentDir => {
                    out.pop();
                }
                c => out.push(c),
            }
        }
        out
    };
    let (t, b) = (abs(target), abs(base));
    let tc: Vec<_> = t.components().collect();
    let bc: Vec<_> = b.components().collect();
    let common = tc.iter().zip(&bc).take_while(|(x, y)| x == y).count();
    if common <= 1 {
        return t.display().to_string();
    }
    let mut rel = PathBuf::new();
    for _ in common..bc.len() {
        rel.push("..");
    }
    for c in &tc[common..] {
        rel.push(c);
    }
    rel.to_string_lossy().replace('\\', "/")
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The Markdown report, with `figures` embedded (paths relative to `report_path`).
pub fn markdown(an: &Analysis, figures: &[Figure], report_path: &Path) -> String {
    let base = report_path.parent().unwrap_or(Path::new("."));
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let pct = (an.settings.confidence * 100.0).round();
    let embed = |out: &mut String, f: &Figure| {
        let _ = writeln!(
            out,
            "![{}]({})  \n[SVG]({})\n",
            f.title,
            relative(&f.png, base),
            relative(&f.svg, base)
        );
    };
    let mut out = String::new();
    let _ = writeln!(out, "# diffsweep compare: by `{}`\n", an.settings.by);
    let _ = writeln!(
        out,
        "{} rows in {} group(s): {}.\n",
        an.rows,
        an.groups.len(),
        an.groups
            .iter()
            .map(|g| format!("`{g}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(out, "## Inputs and settings\n");
    for s in &an.sources {
        let _ = writeln!(out, "- result file `{s}`");
    }
    for (k, v) in &an.metadata {
        if k != "diffsweep.sweep_toml" {
            let _ = writeln!(out, "- `{k}`: {v}");
        }
    }
    let st = &an.settings;
    let _ = writeln!(
        out,
        "- {pct}% intervals; {} bootstrap resamples ({}), seed {}",
        st.resamples, st.bootstrap, st.seed
    );
    let _ = writeln!(out, "- quantiles: {}", st.quantile_definition);
    let _ = writeln!(
        out,
        "- Holm correction over the family of all {} comparisons below",
        st.holm_family
    );
    if an.paired_groups.is_empty() {
        let _ = writeln!(
            out,
            "- no groups pair row by row: unpaired tests (Welch's t, Mann–Whitney U)"
        );
    } else {
        let _ = writeln!(
            out,
            "- paired by common random numbers (same `sample` and parameters): {}",
            an.paired_groups
                .iter()
                .map(|p| format!("`{}`–`{}`", p[0], p[1]))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(toml) = an.metadata.get("diffsweep.sweep_toml") {
        let _ = writeln!(
            out,
            "\n<details><summary>Sweep file</summary>\n\n```toml\n{}\n```\n\n</details>",
            toml.trim_end()
        );
    }
    let _ = writeln!(
        out,
        "\nSee docs/compare.md for what each statistic means and when to trust it.\n"
    );

    let _ = writeln!(out, "## Summary\n");
    let _ = writeln!(
        out,
        "| metric | unit | goal | best | P(best) | significantly better (Holm) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for m in &an.metrics {
        let best = m.best.clone().unwrap_or_else(|| "–".into());
        let pb = m
            .summaries
            .iter()
            .find(|s| Some(&s.group) == m.best.as_ref())
            .and_then(|s| s.p_best)
            .map(|p| format!("{p:.3}"))
            .unwrap_or_else(|| "–".into());
        let wins: Vec<String> = m
            .comparisons
            .iter()
            .filter_map(|c| {
                let loser = if c.better.as_ref() == Some(&c.a) {
                    &c.b
                } else {
                    &c.a
                };
                c.better.as_ref().map(|w| format!("{w} > {loser}"))
            })
            .collect();
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} |",
            m.name,
            md_escape(&m.unit),
            goal_text(m.goal),
            best,
            pb,
            if wins.is_empty() {
                "–".into()
            } else {
                wins.join(", ")
            }
        );
    }

    for m in &an.metrics {
        let unit = unit_suffix(m);
        let _ = writeln!(
            out,
            "\n## `{}`{}\n",
            m.name,
            if unit.is_empty() {
                String::new()
            } else {
                format!(" ({})", unit.trim())
            }
        );
        let _ = writeln!(
            out,
            "{} ({}; {}).\n",
            m.doc.trim(),
            m.kind,
            goal_text(m.goal)
        );
        let _ = writeln!(
            out,
            "| {} | n | missing | mean | mean {pct}% CI | sd | median | median {pct}% CI | p5 | p95 | P(best) |",
            an.settings.by
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
        for s in &m.summaries {
            let g = if m.best.as_deref() == Some(s.group.as_str()) {
                format!("**{}** (best)", s.group)
            } else {
                s.group.clone()
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                md_escape(&g),
                s.n,
                s.missing,
                num(s.mean),
                interval(s.mean_ci),
                num(s.sd),
                num(s.median),
                interval(s.median_ci),
                num(s.p05),
                num(s.p95),
                s.p_best.map(|p| format!("{p:.3}")).unwrap_or("–".into())
            );
        }
        if !m.comparisons.is_empty() {
            let _ = writeln!(
                out,
                "\n| comparison | pairing | n | Δ mean{unit} | Δ / mean(b) | Δ {pct}% CI (bootstrap) | Δ {pct}% CI (t) | test | p | p (Holm) | Cliff's δ | better |"
            );
            let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
            for c in &m.comparisons {
                let test = if c.paired {
                    "Wilcoxon signed-rank".to_string()
                } else {
                    format!(
                        "Mann–Whitney U (Welch's t p {})",
                        c.t_test.map(|t| pval(t.p_value)).unwrap_or("–".into())
                    )
                };
                let _ = writeln!(
                    out,
                    "| {} − {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    md_escape(&c.a),
                    md_escape(&c.b),
                    if c.paired { "paired" } else { "unpaired" },
                    if c.paired {
                        c.n_a.to_string()
                    } else {
                        format!("{} / {}", c.n_a, c.n_b)
                    },
                    num(c.mean_diff),
                    rel(c.rel_diff),
                    interval(c.diff_ci),
                    c.t_test.map(|t| interval(t.ci)).unwrap_or("–".into()),
                    test,
                    pval(c.p_value),
                    pval(c.p_holm),
                    num(c.cliffs_delta),
                    c.better.as_deref().map(md_escape).unwrap_or("–".into())
                );
            }
        }
        out.push('\n');
        for f in figures
            .iter()
            .filter(|f| f.metric.as_deref() == Some(m.name.as_str()))
        {
            embed(&mut out, f);
        }
    }

    let _ = writeln!(out, "\n## Failure rates\n");
    if let Some(first) = an.failures.first() {
        for r in &first.rates {
            let _ = writeln!(out, "- `{}`: {}", r.state, r.definition);
        }
        let _ = writeln!(out);
        let mut header = format!("| {} | rows |", an.settings.by);
        let mut rule = String::from("|---|---|");
        for r in &first.rates {
            let _ = write!(header, " {} |", r.state);
            rule.push_str("---|");
        }
        let _ = writeln!(out, "{header}\n{rule}");
        for g in &an.failures {
            let mut line = format!("| {} | {} |", md_escape(&g.group), g.rows);
            for r in &g.rates {
                let _ = write!(
                    line,
                    " {}/{} = {:.1}% [{:.1}, {:.1}] |",
                    r.count,
                    r.total,
                    100.0 * r.rate,
                    100.0 * r.ci[0],
                    100.0 * r.ci[1]
                );
            }
            let _ = writeln!(out, "{line}");
        }
        let _ = writeln!(out, "\nIntervals: {pct}% Wilson score.\n");
    }
    for f in figures.iter().filter(|f| f.kind == "failure_rates") {
        embed(&mut out, f);
    }
    let traces: Vec<&Figure> = figures
        .iter()
        .filter(|f| f.kind.starts_with("trace"))
        .collect();
    if !traces.is_empty() {
        let _ = writeln!(out, "## Time traces\n");
        for f in traces {
            embed(&mut out, f);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(1234.567), "1235");
        assert_eq!(num(12.3456), "12.35");
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(-0.012345), "-0.01235");
        assert_eq!(num(2.5e7), "2.500e7");
        assert_eq!(num(f64::NAN), "–");
        assert_eq!(pval(0.5), "0.5000");
        assert_eq!(pval(1.5e-7), "1.5e-7");
    }

    #[test]
    fn relative_paths() {
        assert_eq!(
            relative(Path::new("/a/b/p/x.png"), Path::new("/a/b")),
            "p/x.png"
        );
        assert_eq!(
            relative(Path::new("/a/p/x.png"), Path::new("/a/b")),
            "../p/x.png"
        );
        assert_eq!(
            default_plot_dir(Path::new("out/r.md")),
            PathBuf::from("out/r_plots")
        );
    }
}
