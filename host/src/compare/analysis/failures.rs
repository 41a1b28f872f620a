//! Failure rates per group (spin-out, lift-off, grip above the threshold,
//! and each failed status), with Wilson intervals.

use super::super::data::Dataset;
use super::super::stats;
use super::{GroupRates, Options, Rate};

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

/// The failure rates of each group.
pub(super) fn failure_rates(
    ds: &Dataset,
    opts: &Options,
    groups: &[String],
    group_rows: &[Vec<usize>],
) -> Vec<GroupRates> {
    groups
        .iter()
        .zip(group_rows)
        .map(|(g, rows)| GroupRates {
            group: g.clone(),
            rows: rows.len(),
            rates: group_rates(ds, opts, rows),
        })
        .collect()
}

/// `count` of `total` with its Wilson interval at `confidence`.
fn rate(state: &str, definition: String, count: usize, total: usize, confidence: f64) -> Rate {
    Rate {
        state: state.to_string(),
        definition,
        count,
        total,
        rate: if total == 0 {
            f64::NAN
        } else {
            count as f64 / total as f64
        },
        ci: stats::wilson(count, total, confidence),
    }
}

/// The rates of one group (rows `rows`): the flag metrics and the grip
/// threshold among the `ok` rows, then each failed status among all rows.
fn group_rates(ds: &Dataset, opts: &Options, rows: &[usize]) -> Vec<Rate> {
    let conf = opts.confidence;
    let mut rates = Vec::new();
    let ok: Vec<usize> = rows
        .iter()
        .copied()
        .filter(|&i| ds.status[i] == "ok")
        .collect();
    let ok_values =
        |col: &[f64]| -> Vec<f64> { ok.iter().map(|&i| col[i]).filter(|v| !v.is_nan()).collect() };
    for (metric, state) in [("spin_out", "spin_out"), ("lift_off", "lift_off")] {
        if let Some(col) = ds.metric(metric) {
            let vals = ok_values(col);
            let k = vals.iter().filter(|&&v| v >= 0.5).count();
            rates.push(rate(
                state,
                format!("`{metric}` = 1, among variants that ran to the end"),
                k,
                vals.len(),
                conf,
            ));
        }
    }
    if let Some(col) = ds.metric("peak_grip_utilization") {
        let vals = ok_values(col);
        let k = vals.iter().filter(|&&v| v > opts.grip_threshold).count();
        rates.push(rate(
            "grip_above_threshold",
            format!(
                "`peak_grip_utilization` > {}, among variants that ran to the end",
                opts.grip_threshold
            ),
            k,
            vals.len(),
            conf,
        ));
    }
    for status in ["implausible", "diverged", "invalid"] {
        let k = rows.iter().filter(|&&i| ds.status[i] == status).count();
        rates.push(rate(
            status,
            format!("status `{status}`, among all variants"),
            k,
            rows.len(),
            conf,
        ));
    }
    rates
}
