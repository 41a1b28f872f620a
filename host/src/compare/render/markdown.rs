//! The Markdown report: inputs and settings, a summary table, one section
//! per metric with its comparisons and figures, the failure rates and the
//! trace figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::super::analysis::{Analysis, Comparison, MetricResult, MIN_GROUP_N};
use super::super::plots::Figure;
use super::{
    goal_text, interval, num, p_best_text, pair_list, pval, rate_text, rel, summary_stats,
    unit_suffix,
};

/// `target` relative to directory `base` (both made absolute first); the
/// absolute path where there is no common prefix.
pub(crate) fn relative(target: &Path, base: &Path) -> String {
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

/// Embeds figures in the report, with paths relative to the report's folder.
struct Embed<'a> {
    base: &'a Path,
}

impl Embed<'_> {
    fn figure(&self, out: &mut String, f: &Figure) {
        let _ = writeln!(
            out,
            "![{}]({})  \n[SVG]({})\n",
            f.title,
            relative(&f.png, self.base),
            relative(&f.svg, self.base)
        );
    }
}

/// The Markdown report, with `figures` embedded (paths relative to `report_path`).
pub fn markdown(an: &Analysis, figures: &[Figure], report_path: &Path) -> String {
    let base = report_path.parent().unwrap_or(Path::new("."));
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let embed = Embed { base };
    let pct = (an.settings.confidence * 100.0).round();
    let mut out = String::new();
    inputs_section(&mut out, an, pct);
    summary_section(&mut out, an);
    for m in &an.metrics {
        metric_section(&mut out, an, m, pct);
        for f in figures
            .iter()
            .filter(|f| f.metric.as_deref() == Some(m.name.as_str()))
        {
            embed.figure(&mut out, f);
        }
    }
    failure_section(&mut out, an, pct);
    for f in figures.iter().filter(|f| f.kind == "failure_rates") {
        embed.figure(&mut out, f);
    }
    let traces: Vec<&Figure> = figures
        .iter()
        .filter(|f| f.kind.starts_with("trace"))
        .collect();
    if !traces.is_empty() {
        let _ = writeln!(out, "## Time traces\n");
        for f in traces {
            embed.figure(&mut out, f);
        }
    }
    out
}

/// The title, the groups, and the inputs and settings the numbers depend on.
fn inputs_section(out: &mut String, an: &Analysis, pct: f64) {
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
            pair_list(&an.paired_groups, "`")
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
}

/// One row per metric: its best group and the significant wins.
fn summary_section(out: &mut String, an: &Analysis) {
    let _ = writeln!(out, "## Summary\n");
    let pct = (an.settings.confidence * 100.0).round();
    let _ = writeln!(
        out,
        "Best mean among groups with at least {MIN_GROUP_N} values; Δ = best − runner-up with its {pct}% interval; decisive = Holm p < {} and |Δ| above the metric's resolution.\n",
        num(1.0 - an.settings.confidence)
    );
    let _ = writeln!(
        out,
        "| metric | unit | goal | best | P(best) | runner-up | Δ | {pct}% CI | verdict | significantly better (Holm) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    for (m, h) in an.metrics.iter().zip(&an.headlines) {
        let dash = || "–".to_string();
        let best = m.best.clone().unwrap_or_else(dash);
        let pb = p_best_text(
            m.summaries
                .iter()
                .find(|s| Some(&s.group) == m.best.as_ref())
                .and_then(|s| s.p_best),
        );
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
        let verdict = if h.decisive {
            "decisive".to_string()
        } else {
            h.note.clone().unwrap_or_default()
        };
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            m.name,
            md_escape(&m.unit),
            goal_text(m.goal),
            best,
            pb,
            h.runner_up.clone().unwrap_or_else(dash),
            num(h.diff),
            interval(h.diff_ci),
            md_escape(&verdict),
            if wins.is_empty() {
                "–".into()
            } else {
                wins.join(", ")
            }
        );
    }
    let l = &an.left_out;
    if !l.is_empty() {
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        let _ = writeln!(
            out,
            "\nLeft out (not compared, not in the Holm family; `--all` compares them): NaN in every row: {}; constant within resolution: {}.",
            list(&l.all_nan),
            list(&l.constant)
        );
    }
    let _ = writeln!(out);
}

/// A metric's section: its heading and doc, the summary table and the
/// comparisons table (the figures follow it).
fn metric_section(out: &mut String, an: &Analysis, m: &MetricResult, pct: f64) {
    let unit = unit_suffix(m);
    let heading_unit = match unit.trim() {
        "" => String::new(),
        u => format!(" ({u})"),
    };
    let _ = writeln!(out, "\n## `{}`{heading_unit}\n", m.name);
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
            "| {} | {} | {} | {} | {} |",
            md_escape(&g),
            s.n,
            s.missing,
            summary_stats(s).join(" | "),
            p_best_text(s.p_best)
        );
    }
    if !m.comparisons.is_empty() {
        let _ = writeln!(
            out,
            "\n| comparison | pairing | n | Δ mean{unit} | Δ / mean(b) | Δ {pct}% CI (bootstrap) | Δ {pct}% CI (t) | test | p | p (Holm) | Cliff's δ | better |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        for c in &m.comparisons {
            comparison_row(out, c);
        }
    }
    for w in &m.warnings {
        let _ = writeln!(out, "\n> **Warning:** {}", md_escape(w));
    }
    out.push('\n');
}

/// One row of a metric's comparisons table.
fn comparison_row(out: &mut String, c: &Comparison) {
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

/// The failure rates: what each counts, then one row per group.
fn failure_section(out: &mut String, an: &Analysis, pct: f64) {
    let _ = writeln!(out, "\n## Failure rates\n");
    let Some(first) = an.failures.first() else {
        return;
    };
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
            let _ = write!(line, " {} |", rate_text(r, " = "));
        }
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(out, "\nIntervals: {pct}% Wilson score.\n");
}
