//! Tornado charts of the indices (PNG and SVG, plotters with `compare`'s
//! embedded font and palette): one per metric and subject, the parameters
//! ranked by total effect from the top, a bar for the total effect and a
//! narrower one for the first-order index, each with its interval.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::compare::outputs::write_via_temp;

use super::analysis::{Report, Target};
use crate::compare::plots::chart::{colour, ensure_font, FONT, H, W};
use crate::compare::plots::slug;

/// One chart, written as PNG and SVG.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Figure {
    pub title: String,
    /// Index into [`Report::results`].
    pub result: usize,
    pub metric: String,
    pub subject: String,
    pub png: PathBuf,
    pub svg: PathBuf,
}

/// Drawing errors as `anyhow` errors.
fn plt<T, E: std::fmt::Display>(r: std::result::Result<T, E>) -> Result<T> {
    r.map_err(|e| anyhow!("drawing failed: {e}"))
}

/// The x range: [0, 1] widened to every interval.
fn x_range(t: &Target) -> (f64, f64) {
    let mut lo: f64 = 0.0;
    let mut hi: f64 = 1.0;
    for p in &t.parameters {
        for v in p.first_ci.iter().chain(&p.total_ci) {
            if v.is_finite() {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
    }
    (lo - 0.02, hi + 0.02)
}

/// Draw the tornado chart of `t` on `root`.
fn draw<DB: DrawingBackend>(t: &Target, title: &str, root: &DrawingArea<DB, Shift>) -> Result<()> {
    plt(root.fill(&WHITE))?;
    let n = t.parameters.len();
    let (xlo, xhi) = x_range(t);
    let label_width = t
        .parameters
        .iter()
        .map(|p| p.parameter.chars().count())
        .max()
        .unwrap_or(8) as u32;
    let mut chart = plt(ChartBuilder::on(root)
        .caption(title, (FONT, 20))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size((label_width * 8 + 16).min(W / 2))
        .build_cartesian_2d(xlo..xhi, -0.5..n as f64 - 0.5))?;
    let names: Vec<String> = t.parameters.iter().map(|p| p.parameter.clone()).collect();
    // Rank 0 (largest total effect) at the top.
    let y_of = |rank: usize| (n - 1 - rank) as f64;
    let label = move |y: &f64| {
        let r = y.round();
        if (y - r).abs() > 1e-9 || r < 0.0 || r as usize >= n {
            return String::new();
        }
        names[n - 1 - r as usize].clone()
    };
    plt(chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n.max(1))
        .y_label_formatter(&label)
        .x_desc("Sobol index (bar: estimate, whisker: interval)")
        .label_style((FONT, 14))
        .draw())?;
    let (total_c, first_c) = (colour(0), colour(1));
    for (rank, p) in t.parameters.iter().enumerate() {
        let y = y_of(rank);
        for (v, ci, c, off, hw) in [
            (p.total, p.total_ci, total_c, 0.15, 0.14),
            (p.first, p.first_ci, first_c, -0.15, 0.1),
        ] {
            if !v.is_finite() {
                continue;
            }
            let yc = y + off;
            plt(chart.draw_series([Rectangle::new(
                [(0.0, yc - hw), (v, yc + hw)],
                c.mix(0.7).filled(),
            )]))?;
            if ci.iter().all(|x| x.is_finite()) {
                let s = BLACK.stroke_width(2);
                plt(chart.draw_series([
                    PathElement::new(vec![(ci[0], yc), (ci[1], yc)], s),
                    PathElement::new(vec![(ci[0], yc - hw / 2.0), (ci[0], yc + hw / 2.0)], s),
                    PathElement::new(vec![(ci[1], yc - hw / 2.0), (ci[1], yc + hw / 2.0)], s),
                ]))?;
            }
        }
    }
    legend(&mut chart, total_c, first_c)?;
    plt(root.present())?;
    Ok(())
}

/// The legend: which bar is which index.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    total_c: RGBColor,
    first_c: RGBColor,
) -> Result<()> {
    let entries = [("total effect ST", total_c), ("first order S1", first_c)];
    for (name, c) in entries {
        plt(chart.draw_series([Rectangle::new([(0.0, 0.0), (0.0, 0.0)], c.filled())]))?
            .label(name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
    }
    plt(chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .position(SeriesLabelPosition::LowerRight)
        .draw())
}

/// Draw `t` into `<dir>/<stem>.png` and `.svg`.
fn render(t: &Target, result: usize, dir: &Path) -> Result<Figure> {
    let stem = format!("sobol_{}_{}", slug(&t.metric), slug(&t.subject));
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let title = format!("Sobol indices of {} ({} {})", t.metric, t.kind, t.subject);
    write_via_temp(&png, |tmp| {
        let root = BitMapBackend::new(tmp, (W, H)).into_drawing_area();
        draw(t, &title, &root)
    })
    .with_context(|| format!("writing {}", png.display()))?;
    write_via_temp(&svg, |tmp| {
        let root = SVGBackend::new(tmp, (W, H)).into_drawing_area();
        draw(t, &title, &root)
    })
    .with_context(|| format!("writing {}", svg.display()))?;
    Ok(Figure {
        title,
        result,
        metric: t.metric.clone(),
        subject: t.subject.clone(),
        png,
        svg,
    })
}

/// Draw a chart for every result with indices into `dir` (created if needed).
pub fn draw_all(r: &Report, dir: &Path) -> Result<Vec<Figure>> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating the plot directory {}", dir.display()))?;
    ensure_font()?;
    r.results
        .iter()
        .enumerate()
        .filter(|(_, t)| t.undefined.is_none() && !t.parameters.is_empty())
        .map(|(i, t)| render(t, i, dir))
        .collect()
}
