//! The standard normal distribution: CDF Φ, survival function and quantile Φ⁻¹.
//!
//! Computed with the `libm` crate (a pure-Rust port of musl's libm) rather
//! than the platform's maths library, so that a sweep's parameter columns are
//! bit-identical on every machine: the platform `exp`/`ln`/`erfc` may differ
//! in the last bit between C libraries.

use std::f64::consts::{PI, SQRT_2};

/// Φ(z) = P(Z ≤ z) for a standard normal Z.
pub fn cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / SQRT_2)
}

/// 1 − Φ(z), without the cancellation of `1.0 - cdf(z)` in the upper tail.
pub fn sf(z: f64) -> f64 {
    0.5 * libm::erfc(z / SQRT_2)
}

/// Φ⁻¹(p): the z with Φ(z) = p, for p in (0, 1). Returns −∞ at 0, +∞ at 1 and
/// NaN outside [0, 1].
///
/// Acklam's rational approximation (relative error below 1.2·10⁻⁹) refined by
/// two Halley steps on Φ(z) − p, which brings it to a few ulps. The upper half
/// is computed as −Φ⁻¹(1 − p), where 1 − p is exact for p ≥ 0.5.
pub fn ppf(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    if p > 0.5 {
        -lower_ppf(1.0 - p)
    } else {
        lower_ppf(p)
    }
}

/// Φ⁻¹(p) for p in (0, 0.5].
fn lower_ppf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    let mut x = if p < P_LOW {
        let q = libm::sqrt(-2.0 * libm::log(p));
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley's method on f(x) = Φ(x) − p: f' = φ(x), f''/f' = −x.
    for _ in 0..2 {
        let e = cdf(x) - p;
        let u = e * libm::sqrt(2.0 * PI) * libm::exp(0.5 * x * x);
        let step = u / (1.0 + 0.5 * x * u);
        if !step.is_finite() {
            break;
        }
        x -= step;
    }
    x
}

/// A standard normal truncated to [lo, hi] (either may be infinite), by
/// inversion: the `u`-quantile of the truncated law. Monotone in `u`, so
/// stratified unit points stay stratified. `lo < hi` and `P(lo < Z < hi) > 0`
/// are the caller's to check (see [`interval_mass`]).
pub fn truncated_quantile(u: f64, lo: f64, hi: f64) -> f64 {
    if lo > 0.0 {
        // Upper tail: mirror it into the lower one, where Φ has full precision.
        return -truncated_quantile(1.0 - u, -hi, -lo);
    }
    let p_lo = cdf(lo);
    let p_hi = cdf(hi);
    let z = ppf(p_lo + u * (p_hi - p_lo));
    z.clamp(lo, hi)
}

/// P(lo < Z < hi) for a standard normal Z, computed in whichever tail keeps precision.
pub fn interval_mass(lo: f64, hi: f64) -> f64 {
    if lo > 0.0 {
        sf(lo) - sf(hi)
    } else {
        cdf(hi) - cdf(lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_quantiles() {
        // Reference values from scipy.stats.norm.ppf.
        let cases = [
            (0.975, 1.959_963_984_540_054),
            (0.5, 0.0),
            (0.841_344_746_068_542_9, 1.0),
            (1e-10, -6.361_340_902_404_056),
            (0.01, -2.326_347_874_040_841),
        ];
        for (p, z) in cases {
            assert!((ppf(p) - z).abs() < 1e-13 * (1.0 + z.abs()), "ppf({p})");
        }
    }

    #[test]
    fn round_trip() {
        for k in 1..2000 {
            let p = k as f64 / 2000.0;
            let back = cdf(ppf(p));
            assert!((back - p).abs() <= 1e-13 * p, "{p}");
        }
        for e in 2..300 {
            let p = 10f64.powi(-e);
            let back = cdf(ppf(p));
            assert!((back / p - 1.0).abs() < 1e-12, "{p}: {back}");
        }
    }

    #[test]
    fn truncated_stays_inside() {
        for k in 0..=100 {
            let u = (k as f64 + 0.5) / 101.0;
            for (lo, hi) in [
                (-1.0, 2.0),
                (3.0, 9.0),
                (-9.0, -4.0),
                (f64::NEG_INFINITY, 0.5),
            ] {
                let z = truncated_quantile(u, lo, hi);
                assert!(z >= lo && z <= hi, "{u} {lo} {hi} {z}");
            }
        }
        // The median of a symmetric truncation is 0.
        assert!(truncated_quantile(0.5, -2.0, 2.0).abs() < 1e-15);
    }
}
