//! The statistics of `diffsweep compare`, as plain functions of slices.
//!
//! Each deterministic function here is checked against scipy.stats on fixed
//! data in `tests/compare_scipy.rs` (to 1e-6); the definitions follow scipy's
//! where scipy has one, so a user can reproduce any number:
//!
//! - quantiles: Hyndman & Fan type 7, linear interpolation between order
//!   statistics (`numpy.quantile(method="linear")`, R's default);
//! - standard deviation: the sample one (divisor n − 1);
//! - Wilcoxon signed-rank: zeros dropped (`zero_method="wilcox"`), exact null
//!   distribution for n ≤ 50 without ties, else the normal approximation with
//!   the tie correction and no continuity correction;
//! - Mann–Whitney U: exact when one sample has at most 8 values and there are
//!   no ties (scipy's `method="auto"` rule), else the normal approximation with
//!   tie and continuity corrections;
//! - Welch's t: unequal variances, Welch–Satterthwaite degrees of freedom;
//! - Wilson score interval without continuity correction;
//! - Holm's step-down adjustment.
//!
//! All tests are two-sided. The bootstrap draws its indices from ChaCha8
//! seeded by the user's seed and a stream derived from what is resampled, so
//! every interval is reproducible and independent of which other metrics or
//! groups were selected.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::function::beta::beta_reg;
use statrs::function::erf::erfc;

/// Arithmetic mean (NaN for no values).
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    // Two passes: the correction term removes most of the rounding of the first.
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    m + x.iter().map(|v| v - m).sum::<f64>() / n
}

/// Sample variance, divisor n − 1 (NaN for fewer than two values).
pub fn variance(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = mean(x);
    let ss: f64 = x.iter().map(|v| (v - m) * (v - m)).sum();
    let comp: f64 = x.iter().map(|v| v - m).sum();
    (ss - comp * comp / x.len() as f64) / (x.len() - 1) as f64
}

/// Sample standard deviation, divisor n − 1.
pub fn sd(x: &[f64]) -> f64 {
    variance(x).sqrt()
}

/// Sort a copy, NaN-free input expected (NaNs sort last).
pub fn sorted(x: &[f64]) -> Vec<f64> {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// Quantile `p` ∈ [0, 1] of already sorted values, Hyndman & Fan type 7:
/// h = (n − 1)·p, interpolate linearly between the order statistics ⌊h⌋ and ⌈h⌉.
pub fn quantile_sorted(s: &[f64], p: f64) -> f64 {
    if s.is_empty() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let h = (s.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(s.len() - 1);
    let frac = h - lo as f64;
    if frac == 0.0 {
        s[lo]
    } else {
        s[lo] + frac * (s[hi] - s[lo])
    }
}

/// Quantile `p` (type 7) of unsorted values.
pub fn quantile(x: &[f64], p: f64) -> f64 {
    quantile_sorted(&sorted(x), p)
}

/// Median (type 7, i.e. the mean of the two middle values for even n).
pub fn median(x: &[f64]) -> f64 {
    quantile(x, 0.5)
}

/// Median that reorders `buf` in place (O(n), for the bootstrap).
pub fn median_in_place(buf: &mut [f64]) -> f64 {
    let n = buf.len();
    if n == 0 {
        return f64::NAN;
    }
    let (_, &mut upper, _) = buf.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        upper
    } else {
        // The largest of the lower half is the other middle value.
        let lower = buf[..n / 2]
            .iter()
            .copied()
            .max_by(f64::total_cmp)
            .unwrap_or(upper);
        0.5 * (lower + upper)
    }
}

/// Average ranks (1-based, ties get the mean of their ranks) and the sizes of
/// the tie groups with more than one member.
pub fn rank_average(x: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut ranks = vec![0.0; x.len()];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i + 1;
        while j < idx.len() && x[idx[j]] == x[idx[i]] {
            j += 1;
        }
        // Positions i..j (0-based) share the ranks i+1..=j.
        let r = (i + 1 + j) as f64 / 2.0;
        for &k in &idx[i..j] {
            ranks[k] = r;
        }
        if j - i > 1 {
            ties.push(j - i);
        }
        i = j;
    }
    (ranks, ties)
}

fn tie_term(ties: &[usize]) -> f64 {
    ties.iter()
        .map(|&t| {
            let t = t as f64;
            t * t * t - t
        })
        .sum()
}

/// Standard normal upper tail P(Z > z), accurate far into the tail.
pub fn normal_sf(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// Standard normal quantile Φ⁻¹(p).
pub fn normal_quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    // Φ⁻¹(p) = −√2 · erfc⁻¹(2p).
    -std::f64::consts::SQRT_2 * statrs::function::erf::erfc_inv(2.0 * p)
}

/// Two-sided p-value of Student's t with `df` degrees of freedom:
/// P(|T| ≥ |t|) = I_{df/(df+t²)}(df/2, 1/2), computed without cancellation.
pub fn t_two_sided_p(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if t.is_infinite() {
        return 0.0;
    }
    beta_reg(df / 2.0, 0.5, df / (df + t * t)).clamp(0.0, 1.0)
}

/// The critical value t* with P(|T| ≥ t*) = `alpha` (so t* = t_{1−α/2, df}),
/// by bisection on [`t_two_sided_p`] (monotone in |t|) to full precision.
pub fn t_critical(alpha: f64, df: f64) -> f64 {
    if !(alpha > 0.0 && alpha < 1.0) || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    let mut hi = 1.0;
    while t_two_sided_p(hi, df) > alpha {
        hi *= 2.0;
        if hi > 1e300 {
            return f64::INFINITY;
        }
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if t_two_sided_p(mid, df) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// How a p-value was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PMethod {
    /// From the exact permutation distribution.
    Exact,
    /// From the normal approximation.
    Normal,
    /// From Student's t distribution.
    StudentT,
}

/// Wilcoxon signed-rank test of paired differences against zero.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Wilcoxon {
    /// Differences that were not zero (zeros are dropped).
    pub n_nonzero: usize,
    /// Sum of the ranks of the positive differences, R⁺.
    pub r_plus: f64,
    /// Sum of the ranks of the negative differences, R⁻.
    pub r_minus: f64,
    /// min(R⁺, R⁻): scipy's two-sided statistic.
    pub statistic: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    pub method: PMethod,
}

/// Wilcoxon signed-rank test (two-sided) of `d` (paired differences a − b).
/// Returns `None` when no difference is non-zero.
pub fn wilcoxon_signed_rank(d: &[f64]) -> Option<Wilcoxon> {
    let nz: Vec<f64> = d.iter().copied().filter(|v| *v != 0.0).collect();
    let n = nz.len();
    if n == 0 {
        return None;
    }
    let abs: Vec<f64> = nz.iter().map(|v| v.abs()).collect();
    let (ranks, ties) = rank_average(&abs);
    let r_plus: f64 = nz
        .iter()
        .zip(&ranks)
        .filter(|(v, _)| **v > 0.0)
        .map(|(_, r)| r)
        .sum();
    let total = (n * (n + 1)) as f64 / 2.0;
    let r_minus = total - r_plus;
    let statistic = r_plus.min(r_minus);
    let (p_value, method) = if n <= 50 && ties.is_empty() {
        // Exact null distribution: the number of subsets of {1..n} with each sum.
        let max = n * (n + 1) / 2;
        let mut count = vec![0.0f64; max + 1];
        count[0] = 1.0;
        for k in 1..=n {
            for s in (k..=max).rev() {
                count[s] += count[s - k];
            }
        }
        let t = statistic.round() as usize;
        let below: f64 = count[..=t].iter().sum();
        let p = 2.0 * below / 2f64.powi(n as i32);
        (p.min(1.0), PMethod::Exact)
    } else {
        let nf = n as f64;
        let mn = nf * (nf + 1.0) / 4.0;
        let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term(&ties) / 48.0;
        let p = if var <= 0.0 {
            1.0
        } else {
            let z = (statistic - mn) / var.sqrt();
            (2.0 * normal_sf(z.abs())).min(1.0)
        };
        (p, PMethod::Normal)
    };
    Some(Wilcoxon {
        n_nonzero: n,
        r_plus,
        r_minus,
        statistic,
        p_value,
        method,
    })
}

/// Mann–Whitney U test of two independent samples.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct MannWhitney {
    /// U of the first sample: the number of pairs (x, y) with x > y, ties counting ½.
    pub u1: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    pub method: PMethod,
}

/// ln C(n, k).
fn ln_choose(n: usize, k: usize) -> f64 {
    use statrs::function::gamma::ln_gamma;
    ln_gamma(n as f64 + 1.0) - ln_gamma(k as f64 + 1.0) - ln_gamma((n - k) as f64 + 1.0)
}

/// Number of arrangements with each value of U for sizes m ≤ n: the
/// coefficients of the Gaussian binomial ∏_{i=1}^{m} (1 − q^{n+i}) / (1 − q^i),
/// in exact integer arithmetic (the caller checks C(m+n, m) fits).
fn mwu_counts(m: usize, n: usize) -> Vec<i128> {
    let deg = m * n;
    let mut poly = vec![0i128; deg + 1];
    poly[0] = 1;
    for i in 1..=m {
        let shift = n + i;
        // Multiply by (1 − q^shift), highest degree first.
        for k in (shift..=deg).rev() {
            poly[k] -= poly[k - shift];
        }
        // Divide by (1 − q^i): r[k] = p[k] + r[k − i].
        for k in i..=deg {
            poly[k] += poly[k - i];
        }
    }
    poly
}

/// Mann–Whitney U test (two-sided) of `x` against `y`. `None` if either is empty.
pub fn mann_whitney_u(x: &[f64], y: &[f64]) -> Option<MannWhitney> {
    let (n1, n2) = (x.len(), y.len());
    if n1 == 0 || n2 == 0 {
        return None;
    }
    let all: Vec<f64> = x.iter().chain(y).copied().collect();
    let (ranks, ties) = rank_average(&all);
    let r1: f64 = ranks[..n1].iter().sum();
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let nn = (n1 * n2) as f64;
    let u2 = nn - u1;
    let u = u1.max(u2);
    let (m, n) = (n1.min(n2), n1.max(n2));
    let exact = (n1 <= 8 || n2 <= 8) && ties.is_empty() && ln_choose(m + n, m) < 87.0;
    let (p_value, method) = if exact {
        let counts = mwu_counts(m, n);
        let total: f64 = counts.iter().map(|&c| c as f64).sum();
        let u = u.round() as usize;
        let upper: f64 = counts[u..].iter().map(|&c| c as f64).sum();
        ((2.0 * upper / total).min(1.0), PMethod::Exact)
    } else {
        let nt = (n1 + n2) as f64;
        let s2 = nn / 12.0 * ((nt + 1.0) - tie_term(&ties) / (nt * (nt - 1.0)));
        let p = if s2 <= 0.0 {
            1.0
        } else {
            let z = (u - nn / 2.0 - 0.5) / s2.sqrt();
            (2.0 * normal_sf(z)).clamp(0.0, 1.0)
        };
        (p, PMethod::Normal)
    };
    Some(MannWhitney {
        u1,
        p_value,
        method,
    })
}

/// A t test with the interval of its mean (difference).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct TTest {
    /// Mean (paired) or difference of means (Welch), first minus second.
    pub estimate: f64,
    pub t: f64,
    pub df: f64,
    /// Two-sided p-value.
    pub p_value: f64,
    /// Confidence interval of `estimate`.
    pub ci: [f64; 2],
}

/// Welch's unequal-variance t test of mean(x) − mean(y), with its interval.
/// `None` with fewer than two values in either sample.
pub fn welch_t(x: &[f64], y: &[f64], confidence: f64) -> Option<TTest> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    let (n1, n2) = (x.len() as f64, y.len() as f64);
    let (v1, v2) = (variance(x) / n1, variance(y) / n2);
    let estimate = mean(x) - mean(y);
    let se = (v1 + v2).sqrt();
    let df = (v1 + v2).powi(2) / (v1 * v1 / (n1 - 1.0) + v2 * v2 / (n2 - 1.0));
    Some(t_result(estimate, se, df, confidence))
}

/// One-sample t test of mean(d) against zero (the paired t test of differences).
pub fn one_sample_t(d: &[f64], confidence: f64) -> Option<TTest> {
    if d.len() < 2 {
        return None;
    }
    let n = d.len() as f64;
    let se = (variance(d) / n).sqrt();
    Some(t_result(mean(d), se, n - 1.0, confidence))
}

fn t_result(estimate: f64, se: f64, df: f64, confidence: f64) -> TTest {
    if se == 0.0 {
        // No spread: the estimate is exact (p 1 if it is zero, else 0).
        return TTest {
            estimate,
            t: if estimate == 0.0 {
                f64::NAN
            } else {
                estimate.signum() * f64::INFINITY
            },
            df,
            p_value: if estimate == 0.0 { 1.0 } else { 0.0 },
            ci: [estimate, estimate],
        };
    }
    let t = estimate / se;
    let q = t_critical(1.0 - confidence, df);
    TTest {
        estimate,
        t,
        df,
        p_value: t_two_sided_p(t, df),
        ci: [estimate - q * se, estimate + q * se],
    }
}

/// Wilson score interval of a proportion k/n at `confidence` (no continuity
/// correction). [0, 1] when n is 0.
pub fn wilson(k: usize, n: usize, confidence: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let nf = n as f64;
    let p = k as f64 / nf;
    let z = normal_quantile(0.5 + confidence / 2.0);
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let centre = p + z2 / (2.0 * nf);
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    [
        ((centre - half) / denom).max(0.0),
        ((centre + half) / denom).min(1.0),
    ]
}

/// Holm's step-down adjustment. NaN entries are not part of the family and stay NaN.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    idx.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = idx.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0f64;
    for (rank, &i) in idx.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// Cliff's delta: P(X > Y) − P(X < Y) over all pairs, from the rank sum in
/// O(n log n) (δ = 2·U₁/(n₁n₂) − 1). NaN if either sample is empty.
pub fn cliffs_delta(x: &[f64], y: &[f64]) -> f64 {
    if x.is_empty() || y.is_empty() {
        return f64::NAN;
    }
    let all: Vec<f64> = x.iter().chain(y).copied().collect();
    let (ranks, _) = rank_average(&all);
    let r1: f64 = ranks[..x.len()].iter().sum();
    let u1 = r1 - (x.len() * (x.len() + 1)) as f64 / 2.0;
    2.0 * u1 / (x.len() * y.len()) as f64 - 1.0
}

/// The bootstrap's random source: ChaCha8 from (seed, stream).
pub struct Resampler {
    rng: ChaCha8Rng,
}

/// A 64-bit FNV-1a hash, to turn a description of what is resampled into a stream id.
pub fn stream_id(key: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in key.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Resampler {
    /// A generator for `seed` on the stream named `key`.
    pub fn new(seed: u64, key: &str) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream_id(key));
        Resampler { rng }
    }

    /// A uniform integer in [0, n) (Lemire's multiply-and-reject, unbiased). n > 0.
    pub fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        let mut m = (self.rng.next_u64() as u128) * (n as u128);
        if (m as u64) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u64) < threshold {
                m = (self.rng.next_u64() as u128) * (n as u128);
            }
        }
        (m >> 64) as usize
    }

    /// Fill `out` with a resample (with replacement) of `x`.
    pub fn resample_into(&mut self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        for _ in 0..x.len() {
            out.push(x[self.below(x.len())]);
        }
    }
}

/// Which statistic a bootstrap interval is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Statistic {
    Mean,
    Median,
}

impl Statistic {
    /// Evaluate on a buffer it may reorder.
    pub fn eval(self, buf: &mut [f64]) -> f64 {
        match self {
            Statistic::Mean => mean(buf),
            Statistic::Median => median_in_place(buf),
        }
    }
}

/// Percentile bootstrap interval of `stat` of `x`: `resamples` resamples with
/// replacement, the interval between the type-7 quantiles (1 − c)/2 and
/// (1 + c)/2 of the replicates. [NaN, NaN] for no values or no resamples.
pub fn bootstrap_ci(
    x: &[f64],
    stat: Statistic,
    resamples: usize,
    confidence: f64,
    rs: &mut Resampler,
) -> [f64; 2] {
    if x.is_empty() || resamples == 0 {
        return [f64::NAN; 2];
    }
    let mut buf = Vec::with_capacity(x.len());
    let mut reps = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        rs.resample_into(x, &mut buf);
        reps.push(stat.eval(&mut buf));
    }
    percentile_interval(&mut reps, confidence)
}

/// Percentile bootstrap interval of mean(x) − mean(y) for independent samples.
pub fn bootstrap_mean_diff_ci(
    x: &[f64],
    y: &[f64],
    resamples: usize,
    confidence: f64,
    rs: &mut Resampler,
) -> [f64; 2] {
    if x.is_empty() || y.is_empty() || resamples == 0 {
        return [f64::NAN; 2];
    }
    let mut bx = Vec::with_capacity(x.len());
    let mut by = Vec::with_capacity(y.len());
    let mut reps = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        rs.resample_into(x, &mut bx);
        rs.resample_into(y, &mut by);
        reps.push(mean(&bx) - mean(&by));
    }
    percentile_interval(&mut reps, confidence)
}

/// The central `confidence` interval of bootstrap replicates (sorted in place).
pub fn percentile_interval(reps: &mut [f64], confidence: f64) -> [f64; 2] {
    reps.sort_by(f64::total_cmp);
    let a = (1.0 - confidence) / 2.0;
    [quantile_sorted(reps, a), quantile_sorted(reps, 1.0 - a)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_type7_by_hand() {
        let s = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile_sorted(&s, 0.0), 1.0);
        assert_eq!(quantile_sorted(&s, 1.0), 8.0);
        // h = 3·0.5 = 1.5 → 2 + 0.5·(4 − 2)
        assert_eq!(quantile_sorted(&s, 0.5), 3.0);
        // h = 3·0.05 = 0.15 → 1 + 0.15·1
        assert!((quantile_sorted(&s, 0.05) - 1.15).abs() < 1e-12);
        let mut b = [4.0, 1.0, 8.0, 2.0];
        assert_eq!(median_in_place(&mut b), 3.0);
        let mut b = [5.0, 1.0, 3.0];
        assert_eq!(median_in_place(&mut b), 3.0);
    }

    #[test]
    fn ranks_average_ties() {
        let (r, t) = rank_average(&[3.0, 1.0, 3.0, 2.0]);
        assert_eq!(r, vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(t, vec![2]);
    }

    #[test]
    fn mwu_counts_are_the_gaussian_binomial() {
        // [4 choose 2]_q = 1 + q + 2q² + q³ + q⁴
        assert_eq!(mwu_counts(2, 2), vec![1, 1, 2, 1, 1]);
        let c = mwu_counts(3, 5);
        assert_eq!(c.iter().sum::<i128>(), 56); // C(8, 3)
    }

    #[test]
    fn t_critical_inverts_the_p_value() {
        for df in [1.0, 2.5, 7.0, 30.0, 1e4] {
            let q = t_critical(0.05, df);
            assert!((t_two_sided_p(q, df) - 0.05).abs() < 1e-13, "df {df}");
        }
        // Large df tends to the normal 1.959963984540054.
        assert!((t_critical(0.05, 1e9) - 1.959963984540054).abs() < 1e-6);
    }

    #[test]
    fn resampler_is_unbiased_enough_and_reproducible() {
        let mut a = Resampler::new(3, "x");
        let mut b = Resampler::new(3, "x");
        let mut c = Resampler::new(3, "y");
        let va: Vec<usize> = (0..100).map(|_| a.below(7)).collect();
        let vb: Vec<usize> = (0..100).map(|_| b.below(7)).collect();
        let vc: Vec<usize> = (0..100).map(|_| c.below(7)).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[a.below(7)] += 1;
        }
        for k in counts {
            assert!((9_500..10_500).contains(&k), "{counts:?}");
        }
    }
}
