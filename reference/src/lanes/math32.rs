//! Lane-wise transcendental functions of [`F32s`], the f32 twins of
//! [`super::math`]: the Cephes library's single-precision polynomials (S. L.
//! Moshier, *Methods and Programs for Mathematical Functions*, 1989; `expf`,
//! `sinf`/`cosf`, `atanf`) after the same argument reductions, branch-free and
//! without fused multiply-adds, so every dispatch level gives the same bits.
//!
//! Error bounds in ulp of the f32 result, measured by tests/lanes_math.rs
//! against the platform libm's f64 functions rounded to f32, on 10⁶ points per
//! range over the range the model uses and over the whole domain; the tests
//! fail above the `ULP_*` constants below:
//!
//! | function | bound | notes |
//! |---|---|---|
//! | `exp` | [`ULP_EXP`] | finite for x ≤ 88.72; overflow inf, underflow 0 or the subnormal |
//! | `sin`, `cos` | [`ULP_SIN_COS`] for \|x\| ≤ π/4, absolute [`ABS_SIN_COS`] beyond | π/4 in three parts up to [`TRIG_REDUCTION_LIMIT`]; lanes beyond it call libm |
//! | `tan` | [`ULP_TAN`] for \|x\| ≤ 1.5 | sin/cos of one reduction |
//! | `atan` | [`ULP_ATAN`] | three-interval reduction, one division, polynomial |
//! | `atan2` | [`ULP_ATAN2`] | IEEE special cases of ±0, ±inf as libm |
//! | `sqrt` | 0 | the hardware's correctly rounded square root |
//! | `powf` | libm | libm's `powf` lane by lane |

#![allow(clippy::excessive_precision)]

use super::{F32s, M32s};
use crate::real::{Mask, Num};

/// The sign bit of an f32.
pub const SIGN_BIT: u32 = 1 << 31;
/// The exponent field of an f32.
pub const EXP_MASK: u32 = 0x7f80_0000;

/// Largest error of [`exp`] (ulp).
pub const ULP_EXP: u32 = 2;
/// Largest error of [`sin_cos`] (ulp) for |x| ≤ π/4 (no reduction).
pub const ULP_SIN_COS: u32 = 2;
/// Largest absolute error of [`sin_cos`] for π/4 < |x| ≤ [`TRIG_REDUCTION_LIMIT`]
/// (libm's beyond): 2⁻²³. In ulp of the result it is unbounded near the
/// functions' zeros, where an f32 result keeps few significant bits (the
/// argument itself is only known to |x|·2⁻²⁴ there).
pub const ABS_SIN_COS: f32 = 1.0 / 8_388_608.0;
/// Largest error of [`tan`] (ulp) for |x| ≤ 1.5 (the model's steer angles)
/// and beyond [`TRIG_REDUCTION_LIMIT`].
pub const ULP_TAN: u32 = 4;
/// Largest error of [`atan`] (ulp).
pub const ULP_ATAN: u32 = 3;
/// Largest error of [`atan2`] (ulp).
pub const ULP_ATAN2: u32 = 3;

/// |x| beyond which `sin`, `cos`, `tan` hand the lane to libm (rad).
pub const TRIG_REDUCTION_LIMIT: f32 = 8192.0;

/// 1.5·2²³: adding and subtracting it rounds |x| < 2²² to the nearest integer,
/// and the low bits of the sum hold that integer (two's complement).
const ROUND_MAGIC: f32 = 12_582_912.0;

#[inline(always)]
fn splat<const N: usize>(x: f32) -> F32s<N> {
    F32s::splat(x)
}

/// Horner's scheme, highest coefficient first.
#[inline(always)]
fn poly<const N: usize, const K: usize>(x: F32s<N>, c: [f32; K]) -> F32s<N> {
    let mut r = splat(c[0]);
    for &ck in &c[1..] {
        r = r * x + splat(ck);
    }
    r
}

/// x rounded to the nearest integer (ties to even) and that integer's bits,
/// for |x| < 2²².
#[inline(always)]
fn round_int<const N: usize>(x: F32s<N>) -> (F32s<N>, M32s<N>) {
    let m = splat(ROUND_MAGIC);
    let t = x + m;
    let magic_bits = m.to_bits();
    (t - m, t.to_bits().zip(magic_bits, u32::wrapping_sub))
}

/// 2ⁿ for integral n in [−126, 127].
#[inline(always)]
fn pow2<const N: usize>(n: F32s<N>) -> F32s<N> {
    let (_, k) = round_int(n);
    F32s::from_bits(k.map(|k| k.wrapping_add(127) << 23))
}

#[inline(always)]
fn is_nan<const N: usize>(x: F32s<N>) -> M32s<N> {
    !x.eq(x)
}

/// `x` with the sign bit of `s` xor-ed in.
#[inline(always)]
fn xor_sign<const N: usize>(x: F32s<N>, s: M32s<N>) -> F32s<N> {
    F32s::from_bits(x.to_bits().zip(s, |a, b| a ^ (b & SIGN_BIT)))
}

/// eˣ: x = n ln 2 + r (ln 2 in two parts), e^r = 1 + r + r² P(r), scaled by
/// 2ⁿ in two halves so results near overflow and subnormal ones round once.
#[inline(always)]
pub fn exp<const N: usize>(x: F32s<N>) -> F32s<N> {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const C1: f32 = 0.693_359_375;
    const C2: f32 = -2.121_944_40e-4;
    const P: [f32; 6] = [
        1.987_569_150_0e-4,
        1.398_199_950_7e-3,
        8.333_451_907_3e-3,
        4.166_579_589_4e-2,
        1.666_666_545_9e-1,
        5.000_000_120_1e-1,
    ];
    let xc = x.max(splat(-104.0)).min(splat(89.0));
    let (n, _) = round_int(xc * splat(LOG2E));
    let r = (xc - n * splat(C1)) - n * splat(C2);
    let er = poly(r, P) * (r * r) + r + splat(1.0);
    let (n1, _) = round_int(n * splat(0.5));
    let n2 = n - n1;
    let y = er * pow2(n1) * pow2(n2);
    F32s::select(is_nan(x), x, y)
}

/// (sin x, cos x): x = j π/4 + z with j even (π/4 in three parts), the sine or
/// cosine polynomial of z by j; lanes beyond [`TRIG_REDUCTION_LIMIT`] (and
/// ±inf) come from libm.
#[inline(always)]
pub fn sin_cos<const N: usize>(x: F32s<N>) -> (F32s<N>, F32s<N>) {
    const FOPI: f32 = 1.273_239_544_735_16;
    const DP1: f32 = 0.785_156_25;
    const DP2: f32 = 2.418_756_484_985_351_562_5e-4;
    const DP3: f32 = 3.774_894_977_445_941_08e-8;
    const SIN: [f32; 3] = [-1.951_529_589_1e-4, 8.332_160_873_6e-3, -1.666_665_461_1e-1];
    const COS: [f32; 3] = [
        2.443_315_711_809_948e-5,
        -1.388_731_625_493_765e-3,
        4.166_664_568_298_827e-2,
    ];
    let ax = x.abs();
    let huge = !ax.le(splat(TRIG_REDUCTION_LIMIT)) & !is_nan(x);
    let axr = F32s::select(huge, splat(0.0), ax);
    let v = axr * splat(FOPI);
    let (r, _) = round_int(v);
    let fl = r - F32s::select(r.gt(v), splat(1.0), splat(0.0));
    let (_, jb) = round_int(fl);
    let odd = jb.map(|j| j & 1);
    let odd_mask = odd.map(|o| 0u32.wrapping_sub(o));
    let y = fl + F32s::select(odd_mask, splat(1.0), splat(0.0));
    let j = jb.zip(odd, u32::wrapping_add);
    let z = ((axr - y * splat(DP1)) - y * splat(DP2)) - y * splat(DP3);
    let zz = z * z;
    let ps = z + z * zz * poly(zz, SIN);
    let pc = splat(1.0) - zz * splat(0.5) + zz * zz * poly(zz, COS);
    let swap = j.map(|j| 0u32.wrapping_sub((j >> 1) & 1));
    let sin_neg = j.map(|j| ((j >> 2) & 1) << 31);
    let cos_neg = j.map(|j| (((j >> 2) ^ (j >> 1)) & 1) << 31);
    let s = xor_sign(
        F32s::select(swap, pc, ps),
        sin_neg.zip(x.to_bits(), |a, b| a ^ b),
    );
    let c = xor_sign(F32s::select(swap, ps, pc), cos_neg);
    if huge.any() {
        let (mut s, mut c) = (s, c);
        for i in 0..N {
            if huge.lane(i) {
                s.0[i] = x.0[i].sin();
                c.0[i] = x.0[i].cos();
            }
        }
        return (s, c);
    }
    (s, c)
}

/// tan x = sin x / cos x of one reduction.
#[inline(always)]
pub fn tan<const N: usize>(x: F32s<N>) -> F32s<N> {
    let (s, c) = sin_cos(x);
    s / c
}

/// atan x: |x| > tan 3π/8 → π/2 + atan(−1/|x|), |x| > tan π/8 → π/4 +
/// atan((|x|−1)/(|x|+1)), then z + z³ P(z²); the sign of x is put back.
#[inline(always)]
pub fn atan<const N: usize>(x: F32s<N>) -> F32s<N> {
    const T3P8: f32 = 2.414_213_562_373_095;
    const TP8: f32 = 0.414_213_562_373_095_0;
    const P: [f32; 4] = [
        8.053_744_495_38e-2,
        -1.387_768_560_32e-1,
        1.997_771_064_78e-1,
        -3.333_294_915_39e-1,
    ];
    let ax = x.abs();
    let big = ax.gt(splat(T3P8));
    let small = ax.le(splat(TP8));
    let one = splat(1.0);
    let num = F32s::select(big, -one, F32s::select(small, ax, ax - one));
    let den = F32s::select(big, ax, F32s::select(small, one, ax + one));
    let t = num / den;
    let base = F32s::select(
        big,
        splat(std::f32::consts::FRAC_PI_2),
        F32s::select(small, splat(0.0), splat(std::f32::consts::FRAC_PI_4)),
    );
    let z = t * t;
    let r = base + (poly(z, P) * z * t + t);
    xor_sign(r, x.to_bits())
}

/// atan2(y, x) in [−π, π], with libm's results for ±0 and ±inf arguments.
#[inline(always)]
pub fn atan2<const N: usize>(y: F32s<N>, x: F32s<N>) -> F32s<N> {
    const PI_HI: f32 = std::f32::consts::PI;
    const PI_LO: f32 = -8.742_278e-8;
    let (ax, ay) = (x.abs(), y.abs());
    let zero = splat(0.0);
    let inf = splat(f32::INFINITY);
    let a = atan(ay / ax);
    let a = F32s::select(ax.eq(zero) & ay.eq(zero), zero, a);
    let a = F32s::select(
        ax.eq(inf) & ay.eq(inf),
        splat(std::f32::consts::FRAC_PI_4),
        a,
    );
    let x_neg = x.to_bits().map(|b| 0u32.wrapping_sub(b >> 31));
    let a = F32s::select(x_neg, (splat(PI_HI) - a) + splat(PI_LO), a);
    let on_y_axis = (ax.eq(zero) & ay.gt(zero)) | (ay.eq(inf) & ax.lt(inf));
    let a = F32s::select(on_y_axis, splat(std::f32::consts::FRAC_PI_2), a);
    xor_sign(a, y.to_bits())
}

/// xᵉ: libm's `powf`, lane by lane.
#[inline(always)]
pub fn powf<const N: usize>(x: F32s<N>, e: F32s<N>) -> F32s<N> {
    x.zip(e, f32::powf)
}
