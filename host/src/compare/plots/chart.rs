//! Drawing one [`Spec`] on a plotters backend: the box plot, ECDF, scatter,
//! failure-rate bars and line plots, with the shared axes, palette and font.

use std::sync::OnceLock;

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::super::analysis::{Analysis, MetricResult};
use super::super::stats;

pub(crate) const W: u32 = 960;
pub(crate) const H: u32 = 600;
pub(crate) const FONT: &str = "sans-serif";
static DEJAVU: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Register the embedded DejaVu Sans once.
pub(crate) fn ensure_font() -> Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU)
            .map_err(|_| "the embedded DejaVu Sans font did not load".to_string())
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Tableau 10: distinguishable, and still readable for most colour-blind readers.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of group `g`.
pub(crate) fn colour(g: usize) -> RGBColor {
    PALETTE[g % PALETTE.len()]
}

/// Drawing errors as `anyhow` errors.
trait Plt<T> {
    fn plt(self) -> Result<T>;
}

impl<T, E: std::fmt::Display> Plt<T> for std::result::Result<T, E> {
    fn plt(self) -> Result<T> {
        self.map_err(|e| anyhow!("drawing failed: {e}"))
    }
}

/// A padded range covering `values` (a unit span around a constant).
fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let min_span = 1e-9 + 1e-6 * lo.abs().max(hi.abs());
    if span < min_span {
        let h = (0.05 * lo.abs()).max(0.5);
        return (lo - h, hi + h);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// A categorical x axis: positions 0, 1, … labelled with the category names.
#[derive(Clone)]
struct Categories {
    labels: Vec<String>,
}

impl Ranged for Categories {
    type FormatOption = plotters::coord::ranged1d::NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let n = self.labels.len().max(1) as f64;
        let frac = (value + 0.5) / n;
        limit.0 + (frac * (limit.1 - limit.0) as f64).round() as i32
    }
    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, _hint: Hint) -> Vec<f64> {
        (0..self.labels.len()).map(|i| i as f64).collect()
    }
    fn range(&self) -> std::ops::Range<f64> {
        -0.5..self.labels.len().max(1) as f64 - 0.5
    }
}

impl plotters::coord::ranged1d::ValueFormatter<f64> for Categories {
    fn format_ext(&self, value: &f64) -> String {
        let i = value.round();
        if (value - i).abs() < 1e-9 && i >= 0.0 && (i as usize) < self.labels.len() {
            self.labels[i as usize].clone()
        } else {
            String::new()
        }
    }
}

/// Tick labels for an axis over [lo, hi]: enough digits to tell ticks apart,
/// exponent form for large magnitudes.
fn tick_format(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let step = ((hi - lo) / 10.0).abs().max(f64::MIN_POSITIVE);
    let mag = lo.abs().max(hi.abs());
    let step_exp = step.log10().floor() as i32;
    move |v: &f64| {
        if *v == 0.0 {
            "0".to_string()
        } else if !(1e-3..1e6).contains(&mag) {
            let digits = (mag.log10().floor() as i32 - step_exp).clamp(1, 12) as usize;
            format!("{:.*e}", digits, v)
        } else {
            format!("{:.*}", (-step_exp).clamp(0, 12) as usize, v)
        }
    }
}

/// A metric's axis title, with its unit.
fn axis_label(m: &MetricResult) -> String {
    if m.unit.is_empty() || m.unit == "-" {
        m.name.clone()
    } else {
        format!("{} [{}]", m.name, m.unit)
    }
}

/// What one figure shows.
pub(super) enum Spec<'a> {
    Box {
        metric: &'a MetricResult,
        by: &'a str,
        data: Vec<Vec<f64>>,
    },
    Ecdf {
        metric: &'a MetricResult,
        data: Vec<Vec<f64>>,
    },
    Scatter {
        metric: &'a MetricResult,
        param: &'a str,
        points: Vec<Vec<(f64, f64)>>,
    },
    Rates {
        an: &'a Analysis,
    },
    Lines {
        x_desc: &'a str,
        y_desc: &'a str,
        /// (group, points) per traced variant.
        lines: Vec<(usize, Vec<(f64, f64)>)>,
    },
}

/// Draw `spec` titled `title` on `root` (`groups` names the groups by index).
pub(super) fn draw<DB: DrawingBackend>(
    spec: &Spec<'_>,
    title: &str,
    groups: &[String],
    root: &DrawingArea<DB, Shift>,
) -> Result<()> {
    root.fill(&WHITE).plt()?;
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(title, (FONT, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(80);
    match spec {
        Spec::Box { metric, by, data } => draw_box(&mut builder, metric, by, data, groups)?,
        Spec::Ecdf { metric, data } => draw_ecdf(&mut builder, metric, data, groups)?,
        Spec::Scatter {
            metric,
            param,
            points,
        } => draw_scatter(&mut builder, metric, param, points, groups)?,
        Spec::Rates { an } => draw_rates(&mut builder, an)?,
        Spec::Lines {
            x_desc,
            y_desc,
            lines,
        } => draw_lines(&mut builder, x_desc, y_desc, lines, groups)?,
    }
    root.present().plt()?;
    Ok(())
}

/// A box per group: box = quartiles, bar = median, whiskers = 5 % and 95 %
/// quantiles, dots = values beyond them, cross = mean.
fn draw_box<DB: DrawingBackend>(
    builder: &mut ChartBuilder<'_, '_, DB>,
    metric: &MetricResult,
    by: &str,
    data: &[Vec<f64>],
    groups: &[String],
) -> Result<()> {
    let (ylo, yhi) = range_of(data.iter().flatten().copied());
    let axis = Categories {
        labels: groups.to_vec(),
    };
    let mut chart = builder.build_cartesian_2d(axis, ylo..yhi).plt()?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc(by)
        .y_desc(axis_label(metric))
        .y_label_formatter(&tick_format(ylo, yhi))
        .label_style((FONT, 15))
        .draw()
        .plt()?;
    for (i, s) in sorted_groups(data) {
        let q = |p| stats::quantile_sorted(&s, p);
        let (p05, q1, med, q3, p95) = (q(0.05), q(0.25), q(0.5), q(0.75), q(0.95));
        let c = colour(i);
        let xc = i as f64;
        let hw = 0.3;
        chart
            .draw_series([
                Rectangle::new([(xc - hw, q1), (xc + hw, q3)], c.mix(0.25).filled()),
                Rectangle::new([(xc - hw, q1), (xc + hw, q3)], c.stroke_width(2)),
            ])
            .plt()?;
        let line = |pts: Vec<(f64, f64)>, w: u32| PathElement::new(pts, c.stroke_width(w));
        chart
            .draw_series([
                line(vec![(xc - hw, med), (xc + hw, med)], 3),
                line(vec![(xc, q3), (xc, p95)], 2),
                line(vec![(xc, q1), (xc, p05)], 2),
                line(vec![(xc - hw / 2.0, p95), (xc + hw / 2.0, p95)], 2),
                line(vec![(xc - hw / 2.0, p05), (xc + hw / 2.0, p05)], 2),
            ])
            .plt()?;
        chart
            .draw_series(
                s.iter()
                    .filter(|&&v| v < p05 || v > p95)
                    .map(|&v| Circle::new((xc, v), 3, c.filled())),
            )
            .plt()?;
        let mean = stats::mean(&data[i]);
        chart
            .draw_series([Cross::new((xc, mean), 6, BLACK.stroke_width(2))])
            .plt()?;
    }
    Ok(())
}

/// The empirical CDF of each group.
fn draw_ecdf<DB: DrawingBackend>(
    builder: &mut ChartBuilder<'_, '_, DB>,
    metric: &MetricResult,
    data: &[Vec<f64>],
    groups: &[String],
) -> Result<()> {
    let (xlo, xhi) = range_of(data.iter().flatten().copied());
    let mut chart = builder.build_cartesian_2d(xlo..xhi, 0.0..1.02).plt()?;
    chart
        .configure_mesh()
        .x_desc(axis_label(metric))
        .x_label_formatter(&tick_format(xlo, xhi))
        .y_desc("fraction of variants ≤ x")
        .label_style((FONT, 15))
        .draw()
        .plt()?;
    for (i, s) in sorted_groups(data) {
        let n = s.len() as f64;
        let mut pts = vec![(xlo, 0.0)];
        for (k, &v) in s.iter().enumerate() {
            pts.push((v, k as f64 / n));
            pts.push((v, (k + 1) as f64 / n));
        }
        pts.push((xhi, 1.0));
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
            .plt()?
            .label(format!("{} (n {})", groups[i], s.len()))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

/// The metric against a parameter, coloured by group.
fn draw_scatter<DB: DrawingBackend>(
    builder: &mut ChartBuilder<'_, '_, DB>,
    metric: &MetricResult,
    param: &str,
    points: &[Vec<(f64, f64)>],
    groups: &[String],
) -> Result<()> {
    let (xlo, xhi) = range_of(points.iter().flatten().map(|p| p.0));
    let (ylo, yhi) = range_of(points.iter().flatten().map(|p| p.1));
    let mut chart = builder.build_cartesian_2d(xlo..xhi, ylo..yhi).plt()?;
    let unit = crate::reference::param_def(param)
        .map(|d| format!("{param} [{}]", d.unit))
        .unwrap_or_else(|| param.to_string());
    chart
        .configure_mesh()
        .x_desc(unit)
        .y_desc(axis_label(metric))
        .x_label_formatter(&tick_format(xlo, xhi))
        .y_label_formatter(&tick_format(ylo, yhi))
        .label_style((FONT, 15))
        .draw()
        .plt()?;
    for (i, pts) in points.iter().enumerate() {
        if pts.is_empty() {
            continue;
        }
        let c = colour(i);
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.mix(0.75).filled())))
            .plt()?
            .label(groups[i].clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// The failure rates as bars per state and group, with Wilson intervals.
fn draw_rates<DB: DrawingBackend>(
    builder: &mut ChartBuilder<'_, '_, DB>,
    an: &Analysis,
) -> Result<()> {
    let states: Vec<String> = an
        .failures
        .first()
        .map(|f| f.rates.iter().map(|r| r.state.clone()).collect())
        .unwrap_or_default();
    let g = an.failures.len().max(1);
    let top = an
        .failures
        .iter()
        .flat_map(|f| f.rates.iter().map(|r| r.ci[1]))
        .fold(0.0f64, f64::max);
    let top = (100.0 * top * 1.1).clamp(5.0, 100.0);
    let axis = Categories {
        labels: states.clone(),
    };
    let mut chart = builder.build_cartesian_2d(axis, 0.0..top).plt()?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("failure state")
        .y_desc("rate [%] with Wilson interval")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 15))
        .draw()
        .plt()?;
    let bw = 0.8 / g as f64;
    for (gi, f) in an.failures.iter().enumerate() {
        let c = colour(gi);
        let bars: Vec<_> = f
            .rates
            .iter()
            .enumerate()
            .map(|(si, r)| {
                let x0 = si as f64 - 0.4 + gi as f64 * bw;
                let v = if r.rate.is_finite() {
                    100.0 * r.rate
                } else {
                    0.0
                };
                Rectangle::new([(x0, 0.0), (x0 + bw * 0.9, v)], c.mix(0.8).filled())
            })
            .collect();
        chart
            .draw_series(bars)
            .plt()?
            .label(f.group.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
        let whiskers: Vec<_> = f
            .rates
            .iter()
            .enumerate()
            .flat_map(|(si, r)| {
                let xm = si as f64 - 0.4 + gi as f64 * bw + bw * 0.45;
                let (lo, hi) = (100.0 * r.ci[0], 100.0 * r.ci[1]);
                let cap = bw * 0.2;
                [
                    PathElement::new(vec![(xm, lo), (xm, hi)], BLACK.stroke_width(1)),
                    PathElement::new(vec![(xm - cap, lo), (xm + cap, lo)], BLACK.stroke_width(1)),
                    PathElement::new(vec![(xm - cap, hi), (xm + cap, hi)], BLACK.stroke_width(1)),
                ]
            })
            .collect();
        chart.draw_series(whiskers).plt()?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// One line per traced variant, coloured by group (each group in the legend once).
fn draw_lines<DB: DrawingBackend>(
    builder: &mut ChartBuilder<'_, '_, DB>,
    x_desc: &str,
    y_desc: &str,
    lines: &[(usize, Vec<(f64, f64)>)],
    groups: &[String],
) -> Result<()> {
    let (xlo, xhi) = range_of(lines.iter().flat_map(|l| l.1.iter().map(|p| p.0)));
    let (ylo, yhi) = range_of(lines.iter().flat_map(|l| l.1.iter().map(|p| p.1)));
    let mut chart = builder.build_cartesian_2d(xlo..xhi, ylo..yhi).plt()?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&tick_format(xlo, xhi))
        .y_label_formatter(&tick_format(ylo, yhi))
        .label_style((FONT, 15))
        .draw()
        .plt()?;
    let mut labelled = vec![false; groups.len()];
    for (gi, pts) in lines {
        let c = colour(*gi);
        let s = chart
            .draw_series(LineSeries::new(
                pts.iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite()),
                c.mix(0.85).stroke_width(2),
            ))
            .plt()?;
        if !labelled[*gi] {
            labelled[*gi] = true;
            s.label(groups[*gi].clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
            });
        }
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// Each group's values sorted, with the group's index; empty groups left out.
fn sorted_groups(data: &[Vec<f64>]) -> impl Iterator<Item = (usize, Vec<f64>)> + '_ {
    data.iter()
        .enumerate()
        .filter(|(_, x)| !x.is_empty())
        .map(|(i, x)| (i, stats::sorted(x)))
}

fn legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    pos: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(pos)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()
        .plt()
}
