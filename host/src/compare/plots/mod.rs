//! PNG and SVG plots of a comparison (plotters; text in the embedded DejaVu Sans).
//!
//! Per continuous metric: a box plot per group (box = quartiles, bar = median,
//! whiskers = 5 % and 95 % quantiles, dots = values beyond them, cross = mean),
//! ECDF overlays, and the metric against each varied parameter coloured by
//! group. Failure rates as bars with their Wilson intervals. From a trace
//! file: speed, yaw rate and sideslip against time and the X–Y path.

//!
//! [`chart`] draws one figure; this module chooses the figures and writes
//! each as PNG and SVG.

pub(crate) mod chart;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use plotters::prelude::*;

use crate::compare::outputs::write_via_temp;

use super::analysis::{Analysis, MetricResult, Options};
use super::data::{Dataset, TraceSet};
use chart::{draw, ensure_font, Spec, H, W};

/// One plot, written as PNG and SVG.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Figure {
    pub title: String,
    /// `box`, `ecdf`, `scatter`, `failure_rates`, `trace_speed`, `trace_yaw_rate`,
    /// `trace_sideslip` or `trace_path`.
    pub kind: &'static str,
    pub metric: Option<String>,
    pub param: Option<String>,
    pub png: PathBuf,
    pub svg: PathBuf,
}

/// A file name part from a column name.
pub(crate) fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// What a figure is, besides its drawing: its file stem in the plot folder
/// and the fields of its [`Figure`].
struct Meta {
    stem: String,
    title: String,
    kind: &'static str,
    metric: Option<String>,
    param: Option<String>,
}

/// Draw `spec` into `<dir>/<stem>.png` and `.svg`.
fn render(spec: Spec<'_>, dir: &Path, meta: Meta, groups: &[String]) -> Result<Figure> {
    let png = dir.join(format!("{}.png", meta.stem));
    let svg = dir.join(format!("{}.svg", meta.stem));
    let title = meta.title;
    write_via_temp(&png, |tmp| {
        let root = BitMapBackend::new(tmp, (W, H)).into_drawing_area();
        draw(&spec, &title, groups, &root)
    })
    .with_context(|| format!("writing {}", png.display()))?;
    write_via_temp(&svg, |tmp| {
        let root = SVGBackend::new(tmp, (W, H)).into_drawing_area();
        draw(&spec, &title, groups, &root)
    })
    .with_context(|| format!("writing {}", svg.display()))?;
    Ok(Figure {
        title,
        kind: meta.kind,
        metric: meta.metric,
        param: meta.param,
        png,
        svg,
    })
}

/// Draw every plot into `dir` (created if needed); returns the figures in report order.
pub fn draw_all(
    ds: &Dataset,
    an: &Analysis,
    trace: Option<&TraceSet>,
    dir: &Path,
    opts: &Options,
) -> Result<Vec<Figure>> {
    ensure_font()?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let params: Vec<String> = if opts.x_params.is_empty() {
        ds.varied_params().into_iter().map(String::from).collect()
    } else {
        opts.x_params.clone()
    };
    let mut figs = Vec::new();
    for m in &an.metrics {
        metric_figures(&mut figs, ds, an, m, &params, dir)?;
    }
    if an.failures.iter().any(|f| !f.rates.is_empty()) {
        let by = an.settings.by.as_str();
        let meta = Meta {
            stem: "failure_rates".into(),
            title: format!("failure rates by {by}"),
            kind: "failure_rates",
            metric: None,
            param: None,
        };
        figs.push(render(Spec::Rates { an }, dir, meta, &an.groups)?);
    }
    if let Some(tr) = trace {
        figs.extend(trace_figures(ds, an, tr, dir, opts)?);
    }
    Ok(figs)
}

/// A continuous metric's box plot, ECDF and one scatter per parameter of
/// `params` (none for a 0/1 flag, shown as a rate in the failure plot, or a
/// metric with no finite value).
fn metric_figures(
    figs: &mut Vec<Figure>,
    ds: &Dataset,
    an: &Analysis,
    m: &MetricResult,
    params: &[String],
    dir: &Path,
) -> Result<()> {
    let Some(col) = ds.metric(&m.name) else {
        return Ok(());
    };
    if m.kind == "flag" {
        return Ok(()); // 0/1: shown as rates in the failure plot, not as distributions.
    }
    let data: Vec<Vec<f64>> = per_group(an, |i| Some(col[i]).filter(|v| v.is_finite()));
    if data.iter().all(Vec::is_empty) {
        return Ok(());
    }
    let groups = &an.groups;
    let by = an.settings.by.as_str();
    let stem = slug(&m.name);
    let meta = |stem: String, title: String, kind, param: Option<&String>| Meta {
        stem,
        title,
        kind,
        metric: Some(m.name.clone()),
        param: param.cloned(),
    };
    let distributions = [
        (
            Spec::Box {
                metric: m,
                by,
                data: data.clone(),
            },
            "box",
            format!("{} by {by}", m.name),
        ),
        (
            Spec::Ecdf { metric: m, data },
            "ecdf",
            format!("{}: empirical CDF by {by}", m.name),
        ),
    ];
    for (spec, kind, title) in distributions {
        let meta = meta(format!("{stem}_{kind}"), title, kind, None);
        figs.push(render(spec, dir, meta, groups)?);
    }
    for p in params {
        let Some(pc) = ds.param(p) else { continue };
        let points: Vec<Vec<(f64, f64)>> = per_group(an, |i| {
            Some((pc[i], col[i])).filter(|(x, y)| x.is_finite() && y.is_finite())
        });
        let spec = Spec::Scatter {
            metric: m,
            param: p,
            points,
        };
        let title = format!("{} against {p}", m.name);
        let meta = meta(format!("{stem}_vs_{}", slug(p)), title, "scatter", Some(p));
        figs.push(render(spec, dir, meta, groups)?);
    }
    Ok(())
}

/// For each group, `value(row)` of its rows where that is `Some`.
fn per_group<T>(an: &Analysis, value: impl Fn(usize) -> Option<T>) -> Vec<Vec<T>> {
    an.group_rows
        .iter()
        .map(|rows| rows.iter().filter_map(|&i| value(i)).collect())
        .collect()
}

/// One trace plot: the channel it shows, its figure kind, and the x and y
/// channels with their axis titles.
struct TracePlot {
    channel: &'static str,
    kind: &'static str,
    x: &'static str,
    x_desc: &'static str,
    y: &'static str,
    y_desc: &'static str,
}

/// The trace plots, in report order.
const TRACE_PLOTS: [TracePlot; 4] = [
    TracePlot {
        channel: "vx_mps",
        kind: "trace_speed",
        x: "t_s",
        x_desc: "t [s]",
        y: "vx_mps",
        y_desc: "speed vx [m/s]",
    },
    TracePlot {
        channel: "yaw_rate_radps",
        kind: "trace_yaw_rate",
        x: "t_s",
        x_desc: "t [s]",
        y: "yaw_rate_radps",
        y_desc: "yaw rate [rad/s]",
    },
    TracePlot {
        channel: "sideslip_deg",
        kind: "trace_sideslip",
        x: "t_s",
        x_desc: "t [s]",
        y: "sideslip_deg",
        y_desc: "sideslip β [deg]",
    },
    TracePlot {
        channel: "y_m",
        kind: "trace_path",
        x: "x_m",
        x_desc: "X [m]",
        y: "y_m",
        y_desc: "Y [m] (axes not to scale)",
    },
];

/// The traced variants to draw: at most `trace_max` per group, as (group,
/// trace rows); an error when none is in the results.
fn traced_variants(
    ds: &Dataset,
    an: &Analysis,
    tr: &TraceSet,
    trace_max: usize,
) -> Result<Vec<(usize, Vec<usize>)>> {
    let mut group_of: HashMap<u64, usize> = HashMap::new();
    for (g, rows) in an.group_rows.iter().enumerate() {
        for &i in rows {
            group_of.entry(ds.variant_id[i]).or_insert(g);
        }
    }
    let mut per_group = vec![0usize; an.groups.len()];
    let mut chosen: Vec<(usize, Vec<usize>)> = Vec::new();
    let mut unmatched = 0;
    for (vid, rows) in tr.by_variant() {
        match group_of.get(&vid) {
            Some(&g) if per_group[g] < trace_max.max(1) => {
                per_group[g] += 1;
                chosen.push((g, rows));
            }
            Some(_) => {}
            None => unmatched += 1,
        }
    }
    if chosen.is_empty() {
        bail!(
            "none of the trace's {} variant ids appear in the results; pass the trace file written by the same run",
            unmatched
        );
    }
    if unmatched > 0 {
        eprintln!("note: {unmatched} traced variant(s) are not in the results and are not drawn");
    }
    Ok(chosen)
}

/// The speed, yaw-rate and sideslip against time and the X–Y path of the
/// traced variants.
fn trace_figures(
    ds: &Dataset,
    an: &Analysis,
    tr: &TraceSet,
    dir: &Path,
    opts: &Options,
) -> Result<Vec<Figure>> {
    let chosen = traced_variants(ds, an, tr, opts.trace_max)?;
    let col = |name: &str| -> Result<&[f64]> {
        tr.channel(name)
            .ok_or_else(|| anyhow!("the trace file has no `{name}` channel"))
    };
    let t = col("t_s")?;
    let lines = |x: &[f64], y: &[f64]| -> Vec<(usize, Vec<(f64, f64)>)> {
        chosen
            .iter()
            .map(|(g, rows)| (*g, rows.iter().map(|&i| (x[i], y[i])).collect()))
            .collect()
    };
    let n_drawn = chosen.len();
    let mut figs = Vec::new();
    for plot in &TRACE_PLOTS {
        let x = if plot.x == "t_s" { t } else { col(plot.x)? };
        let y = col(plot.y)?;
        let title = match plot.kind {
            "trace_path" => format!("X–Y path ({n_drawn} traced variants)"),
            _ => format!("{} against time ({n_drawn} traced variants)", plot.channel),
        };
        let spec = Spec::Lines {
            x_desc: plot.x_desc,
            y_desc: plot.y_desc,
            lines: lines(x, y),
        };
        let meta = Meta {
            stem: plot.kind.into(),
            title,
            kind: plot.kind,
            metric: None,
            param: None,
        };
        figs.push(render(spec, dir, meta, &an.groups)?);
    }
    Ok(figs)
}
