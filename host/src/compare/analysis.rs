//! Grouping, per-group summaries, failure rates and pairwise comparisons.
//!
//! Everything [`analyze`] returns is plain data (serialised as the JSON
//! output); the terminal table, report and plots are drawn from it.

use std::collections::{BTreeMap, HashMap};

use anyhow::{bail, Result};
use rayon::prelude::*;
use serde::Serialize;

use super::data::Dataset;
use super::stats::{self, PMethod, Resampler, Statistic, TTest};
use super::CompareArgs;
use crate::reference::{closest, Reduction, METRICS};

/// Which direction of a metric is better: the `goal` column of `METRICS`
/// (serialised by its name: "higher", "lower", "none").
pub use crate::reference::Goal;

fn goal_name<S: serde::Serializer>(g: &Goal, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(g.name())
}

/// Validated options (from [`CompareArgs`] or built directly by a library user).
#[derive(Clone, Debug)]
pub struct Options {
    pub by: String,
    /// Metrics to compare; empty means every metric in the data.
    pub metrics: Vec<String>,
    pub baseline: Option<String>,
    pub resamples: usize,
    pub seed: u64,
    pub confidence: f64,
    pub grip_threshold: f64,
    /// Parameters to plot metrics against; empty means every varied one.
    pub x_params: Vec<String>,
    pub trace_max: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            by: "layout".into(),
            metrics: Vec::new(),
            baseline: None,
            resamples: 2000,
            seed: 7,
            confidence: 0.95,
            grip_threshold: 0.5,
            x_params: Vec::new(),
            trace_max: 6,
        }
    }
}

impl Options {
    /// Check the command-line options that need no data.
    pub fn from_args(a: &CompareArgs) -> Result<Self> {
        if !(a.confidence > 0.0 && a.confidence < 1.0) {
            bail!(
                "--confidence must be strictly between 0 and 1 (found {}); e.g. 0.95",
                a.confidence
            );
        }
        if a.resamples < 100 {
            bail!(
                "--resamples must be at least 100 (found {}); bootstrap intervals from fewer resamples are noise",
                a.resamples
            );
        }
        if !a.grip_threshold.is_finite() {
            bail!("--grip-threshold must be a finite number");
        }
        let mut metrics: Vec<String> = Vec::new();
        for m in &a.metrics {
            let m = m.trim();
            if !m.is_empty() && !metrics.iter().any(|x| x == m) {
                metrics.push(m.to_string());
            }
        }
        Ok(Options {
            by: a.by.clone(),
            metrics,
            baseline: a.baseline.clone(),
            resamples: a.resamples,
            seed: a.seed,
            confidence: a.confidence,
            grip_threshold: a.grip_threshold,
            x_params: a.x_params.clone(),
            trace_max: a.trace_max,
        })
    }
}

/// Summary of one metric in one group.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub group: String,
    /// Finite values used.
    pub n: usize,
    /// Rows without a finite value (failed variants, or "never" for first-time metrics).
    pub missing: usize,
    pub mean: f64,
    pub sd: f64,
    pub median: f64,
    pub p05: f64,
    pub p95: f64,
    pub min: f64,
    pub max: f64,
    /// Percentile-bootstrap interval of the mean.
    pub mean_ci: [f64; 2],
    /// Percentile-bootstrap interval of the median.
    pub median_ci: [f64; 2],
    /// Bootstrap probability that this group has the best mean (None when the metric has no goal).
    pub p_best: Option<f64>,
}

/// One pairwise comparison of group `a` against group `b` on one metric.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub metric: String,
    pub a: String,
    pub b: String,
    /// Whether rows were paired (same `sample` and parameters across groups: common random numbers).
    pub paired: bool,
    /// Pairs used (paired), or values of a and b (unpaired).
    pub n_a: usize,
    pub n_b: usize,
    pub mean_a: f64,
    pub mean_b: f64,
    /// mean(a) − mean(b) (for paired data, the mean of the paired differences).
    pub mean_diff: f64,
    /// `mean_diff` relative to |mean(b)|: the size of the difference, whatever its p-value.
    pub rel_diff: f64,
    /// Percentile-bootstrap interval of `mean_diff` (pairs resampled together when paired).
    pub diff_ci: [f64; 2],
    /// t interval and test of `mean_diff`: the paired t test (paired) or Welch's t (unpaired).
    pub t_test: Option<TTest>,
    /// The test used for the family: "wilcoxon_signed_rank" or "mann_whitney_u".
    pub test: &'static str,
    pub statistic: f64,
    pub p_value: f64,
    pub p_method: Option<PMethod>,
    /// Holm-adjusted p-value over every comparison of this run (all metrics and pairs).
    pub p_holm: f64,
    /// Cliff's delta of a against b: P(A > B) − P(A < B), in [−1, 1].
    pub cliffs_delta: f64,
    /// Which group is better by the metric's goal, where the Holm-adjusted p is
    /// below 1 − confidence.
    pub better: Option<String>,
}

/// One failure state's rate in one group.
#[derive(Clone, Debug, Serialize)]
pub struct Rate {
    pub state: String,
    /// What counts, in words.
    pub definition: String,
    pub count: usize,
    pub total: usize,
    pub rate: f64,
    /// Wilson score interval.
    pub ci: [f64; 2],
}

/// Failure rates of one group.
#[derive(Clone, Debug, Serialize)]
pub struct GroupRates {
    pub group: String,
    pub rows: usize,
    pub rates: Vec<Rate>,
}

/// The results for one metric.
#[derive(Clone, Debug, Serialize)]
pub struct MetricResult {
    pub name: String,
    pub unit: String,
    pub doc: String,
    /// "flag" (0/1) or "continuous".
    pub kind: &'static str,
    #[serde(serialize_with = "goal_name")]
    pub goal: Goal,
    pub summaries: Vec<Summary>,
    /// The group with the best mean by the goal (None without a goal or data).
    pub best: Option<String>,
    pub comparisons: Vec<Comparison>,
}

/// Settings the numbers depend on, recorded with them.
#[derive(Clone, Debug, Serialize)]
pub struct Settings {
    pub by: String,
    pub baseline: Option<String>,
    pub resamples: usize,
    pub seed: u64,
    pub confidence: f64,
    pub grip_threshold: f64,
    pub quantile_definition: &'static str,
    pub bootstrap: &'static str,
    /// Number of tests in the Holm family.
    pub holm_family: usize,
}

/// The whole comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Analysis {
    pub sources: Vec<String>,
    pub metadata: BTreeMap<String, String>,
    pub rows: usize,
    pub groups: Vec<String>,
    pub settings: Settings,
    /// Groups between which rows pair one to one (common random numbers), as [a, b].
    pub paired_groups: Vec<[String; 2]>,
    pub metrics: Vec<MetricResult>,
    pub failures: Vec<GroupRates>,
    /// Row indices of each group (not serialised; the plots use them).
    #[serde(skip)]
    pub group_rows: Vec<Vec<usize>>,
}

impl Analysis {
    /// The result for `metric`.
    pub fn metric(&self, name: &str) -> Option<&MetricResult> {
        self.metrics.iter().find(|m| m.name == name)
    }
}

fn hint(word: &str, candidates: &[String]) -> String {
    closest(word, candidates.iter().map(String::as_str))
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

/// The key that pairs a row with its counterpart in another group: every
/// column that describes the variant's draw, i.e. all but the grouping column,
/// the ids, the metrics and the status.
fn pairing_keys(ds: &Dataset, by: &str) -> Option<Vec<Vec<u64>>> {
    let sample = ds.sample.as_ref()?;
    let mut layout_ids: HashMap<&str, u64> = HashMap::new();
    Some(
        (0..ds.len())
            .map(|i| {
                let mut k = vec![sample[i]];
                if by != "layout" {
                    let n = layout_ids.len() as u64;
                    k.push(*layout_ids.entry(ds.layout[i].as_str()).or_insert(n));
                }
                for c in &ds.params {
                    if c.name != by {
                        k.push(c.values[i].to_bits());
                    }
                }
                for c in &ds.other {
                    if c.name != by {
                        k.push(stats::stream_id(&c.values.text(i)));
                    }
                }
                k
            })
            .collect(),
    )
}

/// For two groups, the row pairs (ia, ib) if their rows pair one to one.
fn pair_rows(keys: &[Vec<u64>], a: &[usize], b: &[usize]) -> Option<Vec<(usize, usize)>> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let mut map: HashMap<&[u64], usize> = HashMap::with_capacity(b.len());
    for &i in b {
        if map.insert(&keys[i], i).is_some() {
            return None;
        }
    }
    let mut seen: HashMap<&[u64], ()> = HashMap::with_capacity(a.len());
    let mut pairs = Vec::with_capacity(a.len());
    for &i in a {
        if seen.insert(&keys[i], ()).is_some() {
            return None;
        }
        pairs.push((i, *map.get(keys[i].as_slice())?));
    }
    Some(pairs)
}

const QUANTILE_DEF: &str = "Hyndman & Fan type 7 (linear interpolation, numpy's default)";
const BOOTSTRAP_DEF: &str =
    "percentile bootstrap, ChaCha8 seeded by (seed, what is resampled); paired data resampled by pair";

/// Group the rows and compute every statistic.
pub fn analyze(ds: &Dataset, opts: &Options) -> Result<Analysis> {
    let (values, numbers) = match ds.column_values(&opts.by) {
        Some(v) => v,
        None => {
            let cols = ds.groupable_columns();
            bail!(
                "cannot group by `{}`: no such column{}; columns: {}",
                opts.by,
                hint(&opts.by, &cols),
                cols.join(", ")
            )
        }
    };
    // Groups in order: by value for numeric columns, else by name.
    let mut groups: Vec<String> = Vec::new();
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut group_of = Vec::with_capacity(ds.len());
    for v in &values {
        let n = groups.len();
        let g = *index.entry(v.as_str()).or_insert_with(|| {
            groups.push(v.clone());
            n
        });
        group_of.push(g);
    }
    let mut order: Vec<usize> = (0..groups.len()).collect();
    match &numbers {
        Some(nums) => {
            let first: Vec<f64> = (0..groups.len())
                .map(|g| nums[group_of.iter().position(|&x| x == g).unwrap_or(0)])
                .collect();
            order.sort_by(|&a, &b| first[a].total_cmp(&first[b]));
        }
        None => order.sort_by(|&a, &b| groups[a].cmp(&groups[b])),
    }
    let mut rank = vec![0; groups.len()];
    for (r, &g) in order.iter().enumerate() {
        rank[g] = r;
    }
    let groups: Vec<String> = order.iter().map(|&g| groups[g].clone()).collect();
    let mut group_rows = vec![Vec::new(); groups.len()];
    for (i, &g) in group_of.iter().enumerate() {
        group_rows[rank[g]].push(i);
    }
    if groups.len() < 2 {
        eprintln!(
            "note: only one group (`{}` = {}); there is nothing to compare it with, so only its summary is shown",
            opts.by,
            groups.first().map(String::as_str).unwrap_or("?")
        );
    }
    if let Some(b) = &opts.baseline {
        if !groups.contains(b) {
            bail!(
                "baseline `{b}` is not a value of `{}`{}; groups: {}",
                opts.by,
                hint(b, &groups),
                groups.join(", ")
            );
        }
    }

    // Metrics: all by default, in METRICS order.
    let available: Vec<String> = METRICS
        .iter()
        .filter(|m| ds.metric(m.name).is_some())
        .map(|m| m.name.to_string())
        .collect();
    let metrics: Vec<String> = if opts.metrics.is_empty() {
        available.clone()
    } else {
        for m in &opts.metrics {
            if !available.contains(m) {
                bail!(
                    "unknown metric `{m}`{}; the results have: {}",
                    hint(m, &available),
                    available.join(", ")
                );
            }
        }
        opts.metrics.clone()
    };
    if metrics.is_empty() {
        bail!("the results have no metric columns (expected names from the metric table, e.g. `final_speed_mps`)");
    }
    for p in &opts.x_params {
        if ds.param(p).is_none() {
            let names: Vec<String> = ds.params.iter().map(|c| c.name.clone()).collect();
            bail!(
                "--x-param `{p}` is not a parameter column of the results{}; they have: {}",
                hint(p, &names),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            );
        }
    }

    // Which pairs of groups are compared, and which pair up row by row.
    let pairs: Vec<(usize, usize)> = match &opts.baseline {
        Some(b) => {
            let bi = groups.iter().position(|g| g == b).unwrap_or(0);
            (0..groups.len())
                .filter(|&g| g != bi)
                .map(|g| (g, bi))
                .collect()
        }
        None => (0..groups.len())
            .flat_map(|a| (a + 1..groups.len()).map(move |b| (a, b)))
            .collect(),
    };
    let keys = pairing_keys(ds, &opts.by);
    let row_pairs: Vec<Option<Vec<(usize, usize)>>> = pairs
        .iter()
        .map(|&(a, b)| {
            keys.as_ref()
                .and_then(|k| pair_rows(k, &group_rows[a], &group_rows[b]))
        })
        .collect();
    // All groups pair with the first one: resample whole draws for P(best).
    let all_paired: Option<Vec<Vec<usize>>> = keys.as_ref().and_then(|k| {
        let mut cols = vec![group_rows[0].clone()];
        for g in 1..groups.len() {
            let p = pair_rows(k, &group_rows[0], &group_rows[g])?;
            cols.push(p.into_iter().map(|(_, ib)| ib).collect());
        }
        Some(cols)
    });

    let mut results: Vec<MetricResult> = metrics
        .par_iter()
        .map(|name| {
            metric_result(
                ds,
                opts,
                name,
                &groups,
                &group_rows,
                &pairs,
                &row_pairs,
                all_paired.as_deref(),
            )
        })
        .collect();

    // Holm across the family: every comparison with a p-value.
    let flat: Vec<f64> = results
        .iter()
        .flat_map(|m| m.comparisons.iter().map(|c| c.p_value))
        .collect();
    let adjusted = stats::holm(&flat);
    let family = flat.iter().filter(|p| !p.is_nan()).count();
    let alpha = 1.0 - opts.confidence;
    let mut k = 0;
    for m in &mut results {
        let goal = m.goal;
        for c in &mut m.comparisons {
            c.p_holm = adjusted[k];
            k += 1;
            c.better = match goal {
                Goal::Neither => None,
                _ if c.p_holm.is_nan() || c.p_holm >= alpha || c.mean_diff == 0.0 => None,
                Goal::Higher if c.mean_diff > 0.0 => Some(c.a.clone()),
                Goal::Lower if c.mean_diff < 0.0 => Some(c.a.clone()),
                _ => Some(c.b.clone()),
            };
        }
    }

    let failures = failure_rates(ds, opts, &groups, &group_rows);
    let paired_groups = pairs
        .iter()
        .zip(&row_pairs)
        .filter(|(_, p)| p.is_some())
        .map(|(&(a, b), _)| [groups[a].clone(), groups[b].clone()])
        .collect();
    Ok(Analysis {
        sources: ds.sources.iter().map(|p| p.display().to_string()).collect(),
        metadata: ds.metadata.clone(),
        rows: ds.len(),
        groups,
        settings: Settings {
            by: opts.by.clone(),
            baseline: opts.baseline.clone(),
            resamples: opts.resamples,
            seed: opts.seed,
            confidence: opts.confidence,
            grip_threshold: opts.grip_threshold,
            quantile_definition: QUANTILE_DEF,
            bootstrap: BOOTSTRAP_DEF,
            holm_family: family,
        },
        paired_groups,
        metrics: results,
        failures,
        group_rows,
    })
}

/// Only `ok` variants enter the metric statistics: an `implausible` row keeps
/// its metrics in the file for inspection, but counts as a failure like a
/// `diverged` one (whose metrics are NaN), so its metrics are dropped here.
pub fn drop_failed_metrics(ds: &mut Dataset) {
    for c in &mut ds.metrics {
        for (x, status) in c.values.iter_mut().zip(&ds.status) {
            if status != "ok" {
                *x = f64::NAN;
            }
        }
    }
}

fn finite(col: &[f64], rows: &[usize]) -> Vec<f64> {
    rows.iter()
        .map(|&i| col[i])
        .filter(|v| v.is_finite())
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn metric_result(
    ds: &Dataset,
    opts: &Options,
    name: &str,
    groups: &[String],
    group_rows: &[Vec<usize>],
    pairs: &[(usize, usize)],
    row_pairs: &[Option<Vec<(usize, usize)>>],
    all_paired: Option<&[Vec<usize>]>,
) -> MetricResult {
    let def = METRICS.iter().find(|m| m.name == name);
    let col = ds.metric(name).unwrap_or(&[]);
    let goal = def.map_or(Goal::Neither, |d| d.goal);
    let conf = opts.confidence;
    let mut summaries: Vec<Summary> = groups
        .iter()
        .zip(group_rows)
        .map(|(g, rows)| {
            let x = finite(col, rows);
            let s = stats::sorted(&x);
            let mut rs = Resampler::new(opts.seed, &format!("mean|{name}|{g}"));
            let mean_ci = stats::bootstrap_ci(&x, Statistic::Mean, opts.resamples, conf, &mut rs);
            let mut rs = Resampler::new(opts.seed, &format!("median|{name}|{g}"));
            let median_ci =
                stats::bootstrap_ci(&x, Statistic::Median, opts.resamples, conf, &mut rs);
            Summary {
                group: g.clone(),
                n: x.len(),
                missing: rows.len() - x.len(),
                mean: stats::mean(&x),
                sd: stats::sd(&x),
                median: stats::quantile_sorted(&s, 0.5),
                p05: stats::quantile_sorted(&s, 0.05),
                p95: stats::quantile_sorted(&s, 0.95),
                min: s.first().copied().unwrap_or(f64::NAN),
                max: s.last().copied().unwrap_or(f64::NAN),
                mean_ci,
                median_ci,
                p_best: None,
            }
        })
        .collect();

    let best = match goal {
        Goal::Neither => None,
        _ => summaries
            .iter()
            .filter(|s| s.mean.is_finite())
            .min_by(|a, b| {
                let (x, y) = if goal == Goal::Higher {
                    (b.mean, a.mean)
                } else {
                    (a.mean, b.mean)
                };
                x.total_cmp(&y)
            })
            .map(|s| s.group.clone()),
    };
    if goal != Goal::Neither && groups.len() > 1 {
        let p = p_best(col, opts, name, group_rows, all_paired, goal);
        for (s, p) in summaries.iter_mut().zip(p) {
            s.p_best = p;
        }
    }

    let comparisons = pairs
        .iter()
        .zip(row_pairs)
        .map(|(&(a, b), rp)| compare_pair(col, opts, name, groups, group_rows, a, b, rp.as_deref()))
        .collect();

    MetricResult {
        name: name.to_string(),
        unit: def.map(|d| d.unit).unwrap_or("").to_string(),
        doc: def.map(|d| d.doc).unwrap_or("").to_string(),
        kind: match def.map(|d| d.reduction) {
            Some(Reduction::Flag) => "flag",
            _ => "continuous",
        },
        goal,
        summaries,
        best,
        comparisons,
    }
}

/// Bootstrap probability that each group has the best mean. Draws are
/// resampled together when every group pairs with the first (common random
/// numbers), otherwise each group is resampled on its own. Ties share the credit.
fn p_best(
    col: &[f64],
    opts: &Options,
    name: &str,
    group_rows: &[Vec<usize>],
    all_paired: Option<&[Vec<usize>]>,
    goal: Goal,
) -> Vec<Option<f64>> {
    let g = group_rows.len();
    let mut wins = vec![0.0f64; g];
    let mut rs = Resampler::new(opts.seed, &format!("p_best|{name}"));
    let sign = if goal == Goal::Higher { 1.0 } else { -1.0 };
    let mut means = vec![0.0; g];
    let credit = |means: &[f64], wins: &mut [f64]| {
        let best = means
            .iter()
            .map(|m| sign * m)
            .filter(|m| m.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        let winners: Vec<usize> = (0..g).filter(|&k| sign * means[k] == best).collect();
        for &k in &winners {
            wins[k] += 1.0 / winners.len() as f64;
        }
    };
    match all_paired {
        Some(cols) => {
            // Draws where every group has a finite value.
            let draws: Vec<usize> = (0..cols[0].len())
                .filter(|&d| cols.iter().all(|c| col[c[d]].is_finite()))
                .collect();
            if draws.is_empty() {
                return vec![None; g];
            }
            for _ in 0..opts.resamples {
                means.iter_mut().for_each(|m| *m = 0.0);
                for _ in 0..draws.len() {
                    let d = draws[rs.below(draws.len())];
                    for (k, c) in cols.iter().enumerate() {
                        means[k] += col[c[d]];
                    }
                }
                means.iter_mut().for_each(|m| *m /= draws.len() as f64);
                credit(&means, &mut wins);
            }
        }
        None => {
            let xs: Vec<Vec<f64>> = group_rows.iter().map(|r| finite(col, r)).collect();
            let mut buf = Vec::new();
            for _ in 0..opts.resamples {
                for (k, x) in xs.iter().enumerate() {
                    means[k] = if x.is_empty() {
                        f64::NAN
                    } else {
                        rs.resample_into(x, &mut buf);
                        stats::mean(&buf)
                    };
                }
                credit(&means, &mut wins);
            }
        }
    }
    wins.into_iter()
        .map(|w| Some(w / opts.resamples as f64))
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn compare_pair(
    col: &[f64],
    opts: &Options,
    name: &str,
    groups: &[String],
    group_rows: &[Vec<usize>],
    a: usize,
    b: usize,
    row_pairs: Option<&[(usize, usize)]>,
) -> Comparison {
    let conf = opts.confidence;
    let mut rs = Resampler::new(
        opts.seed,
        &format!("diff|{name}|{}|{}", groups[a], groups[b]),
    );
    let mut c = Comparison {
        metric: name.to_string(),
        a: groups[a].clone(),
        b: groups[b].clone(),
        paired: row_pairs.is_some(),
        n_a: 0,
        n_b: 0,
        mean_a: f64::NAN,
        mean_b: f64::NAN,
        mean_diff: f64::NAN,
        rel_diff: f64::NAN,
        diff_ci: [f64::NAN; 2],
        t_test: None,
        test: "mann_whitney_u",
        statistic: f64::NAN,
        p_value: f64::NAN,
        p_method: None,
        p_holm: f64::NAN,
        cliffs_delta: f64::NAN,
        better: None,
    };
    let (xa, xb) = match row_pairs {
        Some(pairs) => {
            let (xa, xb): (Vec<f64>, Vec<f64>) = pairs
                .iter()
                .map(|&(i, j)| (col[i], col[j]))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .unzip();
            let d: Vec<f64> = xa.iter().zip(&xb).map(|(x, y)| x - y).collect();
            c.test = "wilcoxon_signed_rank";
            c.mean_diff = stats::mean(&d);
            c.diff_ci = stats::bootstrap_ci(&d, Statistic::Mean, opts.resamples, conf, &mut rs);
            c.t_test = stats::one_sample_t(&d, conf);
            match stats::wilcoxon_signed_rank(&d) {
                Some(w) => {
                    c.statistic = w.statistic;
                    c.p_value = w.p_value;
                    c.p_method = Some(w.method);
                }
                None if !d.is_empty() => {
                    // Every difference is zero: no evidence of any difference.
                    c.statistic = 0.0;
                    c.p_value = 1.0;
                }
                None => {}
            }
            (xa, xb)
        }
        None => {
            let xa = finite(col, &group_rows[a]);
            let xb = finite(col, &group_rows[b]);
            c.mean_diff = stats::mean(&xa) - stats::mean(&xb);
            c.diff_ci = stats::bootstrap_mean_diff_ci(&xa, &xb, opts.resamples, conf, &mut rs);
            c.t_test = stats::welch_t(&xa, &xb, conf);
            if let Some(u) = stats::mann_whitney_u(&xa, &xb) {
                c.statistic = u.u1;
                c.p_value = u.p_value;
                c.p_method = Some(u.method);
            }
            (xa, xb)
        }
    };
    c.n_a = xa.len();
    c.n_b = xb.len();
    c.mean_a = stats::mean(&xa);
    c.mean_b = stats::mean(&xb);
    c.cliffs_delta = stats::cliffs_delta(&xa, &xb);
    c.rel_diff = c.mean_diff / c.mean_b.abs();
    c
}

fn failure_rates(
    ds: &Dataset,
    opts: &Options,
    groups: &[String],
    group_rows: &[Vec<usize>],
) -> Vec<GroupRates> {
    let conf = opts.confidence;
    groups
        .iter()
        .zip(group_rows)
        .map(|(g, rows)| {
            let mut rates = Vec::new();
            let mut push = |state: &str, definition: String, count: usize, total: usize| {
                rates.push(Rate {
                    state: state.to_string(),
                    definition,
                    count,
                    total,
                    rate: if total == 0 {
                        f64::NAN
                    } else {
                        count as f64 / total as f64
                    },
                    ci: stats::wilson(count, total, conf),
                });
            };
            let ok: Vec<usize> = rows
                .iter()
                .copied()
                .filter(|&i| ds.status[i] == "ok")
                .collect();
            for (metric, state) in [("spin_out", "spin_out"), ("lift_off", "lift_off")] {
                if let Some(col) = ds.metric(metric) {
                    let vals: Vec<f64> =
                        ok.iter().map(|&i| col[i]).filter(|v| !v.is_nan()).collect();
                    let k = vals.iter().filter(|&&v| v >= 0.5).count();
                    push(
                        state,
                        format!("`{metric}` = 1, among variants that ran to the end"),
                        k,
                        vals.len(),
                    );
                }
            }
            if let Some(col) = ds.metric("peak_grip_utilization") {
                let vals: Vec<f64> = ok.iter().map(|&i| col[i]).filter(|v| !v.is_nan()).collect();
                let k = vals.iter().filter(|&&v| v > opts.grip_threshold).count();
                push(
                    "grip_above_threshold",
                    format!(
                        "`peak_grip_utilization` > {}, among variants that ran to the end",
                        opts.grip_threshold
                    ),
                    k,
                    vals.len(),
                );
            }
            for status in ["implausible", "diverged", "invalid"] {
                let k = rows.iter().filter(|&&i| ds.status[i] == status).count();
                push(
                    status,
                    format!("status `{status}`, among all variants"),
                    k,
                    rows.len(),
                );
            }
            GroupRates {
                group: g.clone(),
                rows: rows.len(),
                rates,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairing_requires_one_to_one_keys() {
        let keys = vec![vec![0], vec![1], vec![0], vec![1], vec![1]];
        assert_eq!(
            pair_rows(&keys, &[0, 1], &[3, 2]),
            Some(vec![(0, 2), (1, 3)])
        );
        assert_eq!(pair_rows(&keys, &[0, 1], &[3, 4]), None);
        assert_eq!(pair_rows(&keys, &[0, 1], &[2]), None);
    }
}
