//! Sobol indices from the outputs of a Saltelli design, with percentile
//! bootstrap intervals (resampling base samples, i.e. whole groups).
//!
//! With the outputs centred by their mean over every row (as
//! `SALib.analyze.sobol` does; it also divides by the standard deviation,
//! which cancels) and V the population variance of the A and B outputs:
//!
//! - first order (Saltelli et al. 2010, Table 2 (b)):
//!   S_i = mean(f(B)·(f(A_B^i) − f(A))) / V;
//! - total effect (Jansen 1999, Saltelli et al. 2010 Table 2 (f)):
//!   ST_i = mean((f(A) − f(A_B^i))²) / (2V);
//! - second order (Saltelli 2002): S_ik = mean(f(B_A^i)·f(A_B^k) − f(A)·f(B)) / V − S_i − S_k.
//!
//! These are SALib's estimators exactly, so the point estimates agree with
//! `SALib.analyze.sobol` on the same rows (`tests/sensitivity_salib.rs`).

use crate::compare::stats::{percentile_interval, Resampler};

/// The outputs of the kept base samples (all of the same length n).
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    /// `ab[i]`: the outputs of A_B^(i).
    pub ab: Vec<Vec<f64>>,
    /// `ba[i]`: the outputs of B_A^(i) (second order only).
    pub ba: Option<Vec<Vec<f64>>>,
}

impl Outputs {
    /// Base samples n.
    pub fn len(&self) -> usize {
        self.a.len()
    }

    /// Whether there are no base samples.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    /// Every output value (A, B and the mixes).
    fn values(&self) -> impl Iterator<Item = &f64> {
        let ba = self.ba.iter().flatten().flatten();
        self.a
            .iter()
            .chain(&self.b)
            .chain(self.ab.iter().flatten())
            .chain(ba)
    }

    /// Mean and population variance of every output value.
    pub fn moments(&self) -> (f64, f64) {
        let n = self.values().count() as f64;
        let mean = self.values().sum::<f64>() / n;
        let var = self.values().map(|y| (y - mean) * (y - mean)).sum::<f64>() / n;
        (mean, var)
    }

    /// The outputs less `m`.
    fn shifted(&self, m: f64) -> Outputs {
        let sub = |v: &Vec<f64>| v.iter().map(|y| y - m).collect::<Vec<f64>>();
        Outputs {
            a: sub(&self.a),
            b: sub(&self.b),
            ab: self.ab.iter().map(sub).collect(),
            ba: self.ba.as_ref().map(|ba| ba.iter().map(sub).collect()),
        }
    }
}

/// Point values of the indices.
#[derive(Clone, Debug, PartialEq)]
pub struct Indices {
    /// First-order index of each parameter.
    pub first: Vec<f64>,
    /// Total-effect index of each parameter.
    pub total: Vec<f64>,
    /// Second-order index of each pair (i, k), i < k, in row-major order.
    pub second: Vec<f64>,
    /// V: the population variance of the (centred) A and B outputs.
    pub variance: f64,
}

/// The pairs (i, k), i < k, of `d` parameters in row-major order.
pub fn pairs(d: usize) -> Vec<(usize, usize)> {
    (0..d)
        .flat_map(|i| (i + 1..d).map(move |k| (i, k)))
        .collect()
}

/// The indices of centred outputs `o` on base samples `rows` (all of them,
/// or a bootstrap resample).
fn indices_on(o: &Outputs, rows: &[usize]) -> Indices {
    let n = rows.len() as f64;
    let mean_of = |f: &dyn Fn(usize) -> f64| rows.iter().map(|&j| f(j)).sum::<f64>() / n;
    let ab_mean = (mean_of(&|j| o.a[j]) + mean_of(&|j| o.b[j])) / 2.0;
    let variance = rows
        .iter()
        .map(|&j| (o.a[j] - ab_mean).powi(2) + (o.b[j] - ab_mean).powi(2))
        .sum::<f64>()
        / (2.0 * n);
    let d = o.ab.len();
    let first: Vec<f64> = (0..d)
        .map(|i| mean_of(&|j| o.b[j] * (o.ab[i][j] - o.a[j])) / variance)
        .collect();
    let total: Vec<f64> = (0..d)
        .map(|i| 0.5 * mean_of(&|j| (o.a[j] - o.ab[i][j]).powi(2)) / variance)
        .collect();
    let second = match &o.ba {
        Some(ba) => pairs(d)
            .into_iter()
            .map(|(i, k)| {
                let v = mean_of(&|j| ba[i][j] * o.ab[k][j] - o.a[j] * o.b[j]) / variance;
                v - first[i] - first[k]
            })
            .collect(),
        None => Vec::new(),
    };
    Indices {
        first,
        total,
        second,
        variance,
    }
}

/// The indices with their bootstrap intervals.
#[derive(Clone, Debug)]
pub struct Estimate {
    pub point: Indices,
    pub first_ci: Vec<[f64; 2]>,
    pub total_ci: Vec<[f64; 2]>,
    pub second_ci: Vec<[f64; 2]>,
}

/// Bootstrap settings.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Bootstrap {
    pub resamples: usize,
    pub confidence: f64,
    pub seed: u64,
}

/// The point indices of `o` (centred by the mean of every output, as SALib does).
pub fn point(o: &Outputs) -> Indices {
    let (m, _) = o.moments();
    let all: Vec<usize> = (0..o.len()).collect();
    indices_on(&o.shifted(m), &all)
}

/// The indices of `o` with percentile bootstrap intervals: `boot.resamples`
/// resamples of the base samples with replacement (drawn from the stream
/// `key` of `boot.seed`, so the same data and seed give the same intervals).
/// `o` must have at least two base samples.
pub fn estimate(o: &Outputs, boot: Bootstrap, key: &str) -> Estimate {
    let (m, _) = o.moments();
    let c = o.shifted(m);
    let n = c.len();
    let all: Vec<usize> = (0..n).collect();
    let point = indices_on(&c, &all);
    let mut rs = Resampler::new(boot.seed, key);
    let mut reps: Vec<Indices> = Vec::with_capacity(boot.resamples);
    let mut rows = vec![0usize; n];
    for _ in 0..boot.resamples {
        rows.iter_mut().for_each(|r| *r = rs.below(n));
        reps.push(indices_on(&c, &rows));
    }
    let interval = |get: &dyn Fn(&Indices) -> f64| {
        if reps.is_empty() {
            return [f64::NAN; 2];
        }
        let mut v: Vec<f64> = reps.iter().map(get).collect();
        percentile_interval(&mut v, boot.confidence)
    };
    let d = point.first.len();
    Estimate {
        first_ci: (0..d).map(|i| interval(&|x| x.first[i])).collect(),
        total_ci: (0..d).map(|i| interval(&|x| x.total[i])).collect(),
        second_ci: (0..point.second.len())
            .map(|p| interval(&|x| x.second[p]))
            .collect(),
        point,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = x0 + 2·x1 on a hand-made design: S and ST follow from the rows.
    #[test]
    fn additive_model_by_hand() {
        // A = [[0,0],[1,1]], B = [[1,0],[0,1]] → A_B^0 = [[1,0],[0,1]], A_B^1 = [[0,0],[1,1]].
        let f = |x0: f64, x1: f64| x0 + 2.0 * x1;
        let o = Outputs {
            a: vec![f(0.0, 0.0), f(1.0, 1.0)],
            b: vec![f(1.0, 0.0), f(0.0, 1.0)],
            ab: vec![
                vec![f(1.0, 0.0), f(0.0, 1.0)],
                vec![f(0.0, 0.0), f(1.0, 1.0)],
            ],
            ba: None,
        };
        let p = point(&o);
        // A_B^1 equals A (column 1 of A and B agree): no first-order or total effect.
        assert_eq!(p.total[1], 0.0);
        assert_eq!(p.first[1], 0.0);
        // Centred outputs: mean 1.75 over all 8 values.
        let m: f64 = 1.75;
        let a = [0.0 - m, 3.0 - m];
        let b = [1.0 - m, 2.0 - m];
        let ab0 = [1.0 - m, 2.0 - m];
        let mab: f64 = (a[0] + a[1] + b[0] + b[1]) / 4.0;
        let v = ((a[0] - mab).powi(2) + (a[1] - mab).powi(2))
            + ((b[0] - mab).powi(2) + (b[1] - mab).powi(2));
        let v = v / 4.0;
        let s0 = (b[0] * (ab0[0] - a[0]) + b[1] * (ab0[1] - a[1])) / 2.0 / v;
        let t0 = 0.5 * ((a[0] - ab0[0]).powi(2) + (a[1] - ab0[1]).powi(2)) / 2.0 / v;
        assert!((p.first[0] - s0).abs() < 1e-15);
        assert!((p.total[0] - t0).abs() < 1e-15);
        assert!((p.variance - v).abs() < 1e-15);
    }

    #[test]
    fn pairs_are_row_major() {
        assert_eq!(pairs(3), vec![(0, 1), (0, 2), (1, 2)]);
        assert!(pairs(1).is_empty());
    }
}
