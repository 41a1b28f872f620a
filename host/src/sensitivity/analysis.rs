//! From the rows of a Saltelli sweep to the indices of every metric, for
//! each layout and for the paired difference of every pair of layouts.
//!
//! Rows are matched to the design by their `sample` (the design row, shared
//! by every layout: common random numbers). A base sample enters a metric's
//! estimate only when all of its group's rows are present, `ok`, and have a
//! finite value of the metric (for a difference: in both layouts); otherwise
//! the whole base sample is dropped, since the estimators need A, B and every
//! mix of the same base point. Which base samples were lost, and why, is
//! reported with the result.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};
use rayon::prelude::*;
use serde::Serialize;

use super::design::{locate, DesignInfo, Role, METADATA_KEY};
use super::estimate::{estimate, pairs, Bootstrap, Estimate, Outputs};
use crate::compare::data::Dataset;
use crate::compare::render::num;
use crate::reference::METRICS;

/// Validated options of `diffsweep sensitivity`.
#[derive(Clone, Debug)]
pub struct Options {
    /// Metrics to analyse; empty means every metric in the data.
    pub metrics: Vec<String>,
    pub boot: Bootstrap,
    /// Compute second-order indices (the design must have the B_A rows).
    pub second_order: bool,
    /// Intervals wider than this are flagged.
    pub max_width: f64,
}

/// Base samples a layout lost, and why.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Lost {
    /// Base samples with a row absent from the files (e.g. a missing shard).
    pub missing: usize,
    /// Base samples with a variant that is not `ok`.
    pub failed: usize,
    /// Base samples whose rows are all `ok` but the metric is NaN in one.
    pub undefined: usize,
    /// The first lost base samples (at most [`LOST_LISTED`]).
    pub bases: Vec<u64>,
}

/// How many lost base samples a result lists.
pub const LOST_LISTED: usize = 10;

/// The indices of one parameter.
#[derive(Clone, Debug, Serialize)]
pub struct ParamIndices {
    pub parameter: String,
    pub first: f64,
    pub first_ci: [f64; 2],
    pub total: f64,
    pub total_ci: [f64; 2],
}

/// A second-order index.
#[derive(Clone, Debug, Serialize)]
pub struct PairIndex {
    pub a: String,
    pub b: String,
    pub second: f64,
    pub ci: [f64; 2],
}

/// The indices of one metric for one layout or one difference of layouts.
#[derive(Clone, Debug, Serialize)]
pub struct Target {
    pub metric: String,
    pub unit: String,
    /// `layout` or `difference`.
    pub kind: &'static str,
    /// The layout's name, or `a − b` for a difference.
    pub subject: String,
    /// The layout, or the two layouts (the difference is the first less the second).
    pub layouts: Vec<String>,
    pub base_samples_used: usize,
    pub lost: Lost,
    /// Mean and population variance of the outputs used.
    pub mean: f64,
    pub variance: f64,
    /// Parameters ranked by total effect, largest first (empty when undefined).
    pub parameters: Vec<ParamIndices>,
    pub second_order: Vec<PairIndex>,
    /// Why no indices were computed, if so.
    pub undefined: Option<String>,
    pub warnings: Vec<String>,
}

/// The whole analysis.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub sources: Vec<String>,
    pub design: DesignInfo,
    pub layouts: Vec<String>,
    /// The bootstrap's settings (`resamples`, `confidence`, `seed` in the JSON).
    #[serde(flatten)]
    pub boot: Bootstrap,
    pub max_width: f64,
    pub results: Vec<Target>,
    /// Metrics left out because they are NaN in every row.
    pub undefined_metrics: Vec<String>,
}

/// The design recorded in the files' metadata.
pub fn design_of(ds: &Dataset) -> Result<DesignInfo> {
    let text = ds.metadata.get(METADATA_KEY).ok_or_else(|| {
        anyhow!(
            "the results were not run with sampler = \"saltelli\" (no `{METADATA_KEY}` metadata; sampler: {}): sensitivity indices need the Saltelli design's rows (docs/sensitivity.md)",
            ds.metadata.get("diffsweep.sampler").map_or("unknown", String::as_str)
        )
    })?;
    if text.contains(" | ") {
        bail!(
            "the files come from different Saltelli designs ({text}); pass the shards of one run"
        );
    }
    for key in [
        "diffsweep.seed",
        "diffsweep.samples",
        "diffsweep.total_variants",
    ] {
        if let Some(v) = ds.metadata.get(key).filter(|v| v.contains(" | ")) {
            bail!("the files come from different runs (`{key}`: {v}): their rows are not one design; pass the shards of one run");
        }
    }
    serde_json::from_str(text)
        .map_err(|e| anyhow!("`{METADATA_KEY}` is not a design ({e}): {text}"))
}

/// Layout names in variant-id order.
fn layouts_in_order(ds: &Dataset) -> Vec<String> {
    let mut first: BTreeMap<&str, u64> = BTreeMap::new();
    for (l, id) in ds.layout.iter().zip(&ds.variant_id) {
        let e = first.entry(l.as_str()).or_insert(*id);
        *e = (*e).min(*id);
    }
    let mut v: Vec<(&str, u64)> = first.into_iter().collect();
    v.sort_by_key(|(_, id)| *id);
    v.into_iter().map(|(l, _)| l.to_string()).collect()
}

/// For each layout, the dataset row of each design row (sample index).
fn row_index(ds: &Dataset, layouts: &[String], rows: u64) -> Result<Vec<Vec<Option<usize>>>> {
    let sample = ds
        .sample
        .as_ref()
        .ok_or_else(|| anyhow!("the results have no `sample` column"))?;
    let mut idx = vec![vec![None; rows as usize]; layouts.len()];
    for (r, (l, &s)) in ds.layout.iter().zip(sample).enumerate() {
        let li = layouts.iter().position(|x| x == l).expect("a known layout");
        if s >= rows {
            bail!(
                "row with variant id {} has sample {s}, beyond the design's {rows} rows per layout",
                ds.variant_id[r]
            );
        }
        idx[li][s as usize] = Some(r);
    }
    Ok(idx)
}

/// Why a base sample is lost for one layout (worst reason), if it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Loss {
    Undefined,
    Failed,
    Missing,
}

/// The values of one metric in one layout: per design row, or the reason the row is unusable.
type Column = Vec<Result<f64, Loss>>;

fn column(ds: &Dataset, rows: &[Option<usize>], metric: &[f64]) -> Column {
    rows.iter()
        .map(|r| match r {
            None => Err(Loss::Missing),
            Some(r) if ds.status[*r] != "ok" => Err(Loss::Failed),
            Some(r) if !metric[*r].is_finite() => Err(Loss::Undefined),
            Some(r) => Ok(metric[*r]),
        })
        .collect()
}

/// The paired difference a − b of two columns.
fn difference(a: &Column, b: &Column) -> Column {
    a.iter()
        .zip(b)
        .map(|(x, y)| match (x, y) {
            (Ok(x), Ok(y)) => Ok(x - y),
            (Err(e), Ok(_)) | (Ok(_), Err(e)) => Err(*e),
            (Err(e), Err(f)) => Err((*e).max(*f)),
        })
        .collect()
}

/// The outputs of the complete base samples of `col`, and the lost ones.
fn outputs(col: &Column, design: &DesignInfo, second: bool) -> (Outputs, Lost) {
    let d = design.parameters.len();
    let g = design.group_size as usize;
    let mut o = Outputs {
        ab: vec![Vec::new(); d],
        ba: second.then(|| vec![Vec::new(); d]),
        ..Outputs::default()
    };
    let mut lost = Lost::default();
    for (j, group) in col.chunks(g).enumerate() {
        if let Some(worst) = group.iter().filter_map(|x| x.err()).max() {
            match worst {
                Loss::Missing => lost.missing += 1,
                Loss::Failed => lost.failed += 1,
                Loss::Undefined => lost.undefined += 1,
            }
            if lost.bases.len() < LOST_LISTED {
                lost.bases.push(j as u64);
            }
            continue;
        }
        for (k, y) in group.iter().enumerate() {
            let y = *y.as_ref().expect("checked above");
            let (_, role) = locate(k as u64, d, design.second_order);
            match role {
                Role::A => o.a.push(y),
                Role::B => o.b.push(y),
                Role::AB(i) => o.ab[i].push(y),
                Role::BA(i) => {
                    if let Some(ba) = &mut o.ba {
                        ba[i].push(y);
                    }
                }
            }
        }
    }
    (o, lost)
}

/// Whether outputs with this mean and variance do not vary (beyond rounding).
fn constant(mean: f64, variance: f64) -> bool {
    let sd = variance.sqrt();
    sd == 0.0 || sd <= 1e-10 * mean.abs()
}

/// The target of one column.
fn target(
    col: &Column,
    design: &DesignInfo,
    opts: &Options,
    metric: &str,
    layouts: Vec<String>,
) -> Target {
    let (o, lost) = outputs(col, design, opts.second_order);
    let kind = if layouts.len() == 1 {
        "layout"
    } else {
        "difference"
    };
    let subject = layouts.join(" − ");
    let (mean, variance) = if o.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        o.moments()
    };
    let mut t = Target {
        metric: metric.to_string(),
        unit: METRICS
            .iter()
            .find(|m| m.name == metric)
            .map_or("", |m| m.unit)
            .to_string(),
        kind,
        subject,
        layouts,
        base_samples_used: o.len(),
        lost,
        mean,
        variance,
        parameters: Vec::new(),
        second_order: Vec::new(),
        undefined: None,
        warnings: Vec::new(),
    };
    if o.len() < 2 {
        t.undefined = Some(format!(
            "{} of {} base samples are complete; at least 2 are needed",
            o.len(),
            design.base_samples
        ));
    } else if constant(mean, variance) {
        t.undefined = Some(format!(
            "the output does not vary (variance {} around a mean of {}): there is no variance to attribute",
            num(variance),
            num(mean)
        ));
    } else {
        let key = format!("sensitivity/{metric}/{}", t.subject);
        fill_indices(&mut t, &estimate(&o, opts.boot, &key), design);
    }
    super::warnings::add(&mut t, design, opts);
    t
}

/// Put the estimate's indices into `t`, parameters ranked by total effect.
fn fill_indices(t: &mut Target, e: &Estimate, design: &DesignInfo) {
    let names = &design.parameters;
    t.parameters = (0..names.len())
        .map(|i| ParamIndices {
            parameter: names[i].clone(),
            first: e.point.first[i],
            first_ci: e.first_ci[i],
            total: e.point.total[i],
            total_ci: e.total_ci[i],
        })
        .collect();
    t.parameters.sort_by(|a, b| {
        b.total
            .total_cmp(&a.total)
            .then(a.parameter.cmp(&b.parameter))
    });
    t.second_order = pairs(names.len())
        .into_iter()
        .zip(e.point.second.iter().zip(&e.second_ci))
        .map(|((i, k), (s, ci))| PairIndex {
            a: names[i].clone(),
            b: names[k].clone(),
            second: *s,
            ci: *ci,
        })
        .collect();
}

/// The metrics to analyse: those asked for, or every metric with a finite value.
fn chosen_metrics(ds: &Dataset, opts: &Options) -> Result<(Vec<String>, Vec<String>)> {
    let names: Vec<String> = ds.metrics.iter().map(|c| c.name.clone()).collect();
    for m in &opts.metrics {
        if !names.contains(m) {
            bail!(
                "--metric {m}: not a metric of the results (they have: {})",
                names.join(", ")
            );
        }
    }
    let wanted = |n: &String| opts.metrics.is_empty() || opts.metrics.contains(n);
    let defined = |n: &String| {
        ds.metric(n)
            .is_some_and(|v| v.iter().any(|x| x.is_finite()))
    };
    let chosen = names
        .iter()
        .filter(|n| wanted(n) && defined(n))
        .cloned()
        .collect();
    let undefined = names
        .iter()
        .filter(|n| wanted(n) && !defined(n))
        .cloned()
        .collect();
    Ok((chosen, undefined))
}

/// Analyse `ds` (rows of a Saltelli sweep, failed variants' metrics already NaN or kept).
pub fn analyze(ds: &Dataset, opts: &Options) -> Result<Report> {
    let design = design_of(ds)?;
    if opts.second_order && !design.second_order {
        bail!("--second-order needs the design's B_A rows: run the sweep with [sensitivity] second_order = true");
    }
    let layouts = layouts_in_order(ds);
    let rows = design.base_samples * design.group_size;
    let index = row_index(ds, &layouts, rows)?;
    let (metrics, undefined_metrics) = chosen_metrics(ds, opts)?;
    // (metric, subject's layouts, column) of every result, in output order.
    let mut tasks: Vec<(&str, Vec<String>, Column)> = Vec::new();
    for m in &metrics {
        let values = ds.metric(m).expect("a chosen metric");
        let cols: Vec<Column> = index.iter().map(|r| column(ds, r, values)).collect();
        let diffs: Vec<(Vec<String>, Column)> = pairs(layouts.len())
            .into_iter()
            .map(|(a, b)| {
                let names = vec![layouts[a].clone(), layouts[b].clone()];
                (names, difference(&cols[a], &cols[b]))
            })
            .collect();
        for (l, c) in layouts.iter().zip(cols) {
            tasks.push((m, vec![l.clone()], c));
        }
        for (names, d) in diffs {
            tasks.push((m, names, d));
        }
    }
    // Each bootstrap has its own stream, so the threads do not change the numbers.
    let results: Vec<Target> = tasks
        .par_iter()
        .map(|(m, names, col)| target(col, &design, opts, m, names.clone()))
        .collect();
    Ok(Report {
        sources: ds.sources.iter().map(|p| p.display().to_string()).collect(),
        design,
        layouts,
        boot: opts.boot,
        max_width: opts.max_width,
        results,
        undefined_metrics,
    })
}
