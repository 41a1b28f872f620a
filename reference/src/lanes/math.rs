//! Lane-wise transcendental functions of [`F64s`]: branch-free polynomial and
//! rational approximations after an argument reduction (the Cephes library's
//! double-precision coefficients, S. L. Moshier, *Methods and Programs for
//! Mathematical Functions*, 1989), without fused multiply-adds, so that every
//! dispatch level gives the same bits.
//!
//! Error bounds, in units in the last place of the correctly rounded result,
//! measured against the platform libm (Rust's `f64` methods) by
//! tests/lanes_math.rs on 10⁶ points per range, over the range the model uses
//! and over the whole domain (log-uniform magnitudes from 1e-300 to 1e300 of
//! both signs, and ±0, ±inf, NaN, subnormals). The tests fail above the
//! `ULP_*` constants below, which are the documented bounds:
//!
//! | function | bound | notes |
//! |---|---|---|
//! | `exp` | [`ULP_EXP`] | finite for x ≤ 709.78; overflow gives inf, underflow 0 or the subnormal; subnormal results within 1 ulp of the subnormal spacing |
//! | `sin`, `cos` | [`ULP_SIN_COS`] | Cody–Waite reduction by π/4 in three parts up to the magnitude [`TRIG_REDUCTION_LIMIT`]; lanes beyond it call libm (exact, slow) |
//! | `tan` | [`ULP_TAN`] | sin/cos of one reduction |
//! | `atan` | [`ULP_ATAN`] | three-interval reduction, rational approximation |
//! | `atan2` | [`ULP_ATAN2`] | IEEE special cases of ±0, ±inf as libm |
//! | `sqrt` | 0 | the hardware's correctly rounded square root |
//! | `powf` | 0 | libm's `pow` lane by lane (not vectorized: the model's only use is the viscous coupling law) |

// The coefficients are written as Cephes publishes them (more digits than an
// f64 holds); the compiler rounds each to the nearest f64.
#![allow(clippy::excessive_precision)]

use super::{F64s, M64s};
use crate::real::{Mask, Num};

/// The sign bit of an f64.
pub const SIGN_BIT: u64 = 1 << 63;
/// The exponent field of an f64.
pub const EXP_MASK: u64 = 0x7ff0_0000_0000_0000;

/// Largest error of [`exp`] (ulp).
pub const ULP_EXP: u64 = 2;
/// Largest error of [`sin_cos`] (ulp), |x| ≤ [`TRIG_REDUCTION_LIMIT`] (libm's beyond).
pub const ULP_SIN_COS: u64 = 2;
/// Largest error of [`tan`] (ulp).
pub const ULP_TAN: u64 = 3;
/// Largest error of [`atan`] (ulp).
pub const ULP_ATAN: u64 = 1;
/// Largest error of [`atan2`] (ulp).
pub const ULP_ATAN2: u64 = 2;

/// |x| beyond which `sin`, `cos`, `tan` hand the lane to libm (rad): the
/// three-part π/4 of the reduction keeps the reduced argument exact to the
/// last bit below it.
pub const TRIG_REDUCTION_LIMIT: f64 = 1.0e6;

/// 1.5·2⁵²: adding and subtracting it rounds |x| < 2⁵¹ to the nearest integer,
/// and the low bits of the sum hold that integer (two's complement).
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

#[inline(always)]
fn splat<const N: usize>(x: f64) -> F64s<N> {
    F64s::splat(x)
}

/// Horner's scheme, highest coefficient first.
#[inline(always)]
fn poly<const N: usize, const K: usize>(x: F64s<N>, c: [f64; K]) -> F64s<N> {
    let mut r = splat(c[0]);
    for &ck in &c[1..] {
        r = r * x + splat(ck);
    }
    r
}

/// x rounded to the nearest integer (ties to even) and that integer's bits
/// (two's complement in the low bits), for |x| < 2⁵¹.
#[inline(always)]
fn round_int<const N: usize>(x: F64s<N>) -> (F64s<N>, M64s<N>) {
    let m = splat(ROUND_MAGIC);
    let t = x + m;
    let magic_bits = m.to_bits();
    (t - m, t.to_bits().zip(magic_bits, u64::wrapping_sub))
}

/// 2ⁿ for integral n in [−1022, 1023].
#[inline(always)]
fn pow2<const N: usize>(n: F64s<N>) -> F64s<N> {
    let (_, k) = round_int(n);
    F64s::from_bits(k.map(|k| k.wrapping_add(1023) << 52))
}

/// The NaN lanes of x.
#[inline(always)]
fn is_nan<const N: usize>(x: F64s<N>) -> M64s<N> {
    !x.eq(x)
}

/// `x` with the sign bit of `s` xor-ed in.
#[inline(always)]
fn xor_sign<const N: usize>(x: F64s<N>, s: M64s<N>) -> F64s<N> {
    F64s::from_bits(x.to_bits().zip(s, |a, b| a ^ (b & SIGN_BIT)))
}

/// eˣ: x = n ln 2 + r, |r| ≤ ln2/2 (ln 2 in two parts), e^r = 1 + 2r P(r²)/(Q(r²) − r P(r²)),
/// scaled by 2ⁿ in two halves so that results near overflow and in the
/// subnormal range are rounded once.
#[inline(always)]
pub fn exp<const N: usize>(x: F64s<N>) -> F64s<N> {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const C1: f64 = 6.931_457_519_531_25e-1;
    const C2: f64 = 1.428_606_820_309_417_232_12e-6;
    const P: [f64; 3] = [
        1.261_771_930_748_105_908_78e-4,
        3.029_944_077_074_419_613_00e-2,
        9.999_999_999_999_999_999_10e-1,
    ];
    const Q: [f64; 4] = [
        3.001_985_051_386_644_550_42e-6,
        2.524_483_403_496_841_041_92e-3,
        2.272_655_482_081_550_287_66e-1,
        2.000_000_000_000_000_000_09,
    ];
    // Beyond these e^x is inf or 0 to the last bit; the clamp keeps n in range.
    let xc = x.max(splat(-746.0)).min(splat(710.0));
    let (n, _) = round_int(xc * splat(LOG2E));
    let r = (xc - n * splat(C1)) - n * splat(C2);
    let rr = r * r;
    let px = r * poly(rr, P);
    let er = splat(1.0) + splat(2.0) * (px / (poly(rr, Q) - px));
    let (n1, _) = round_int(n * splat(0.5));
    let n2 = n - n1;
    let y = er * pow2(n1) * pow2(n2);
    F64s::select(is_nan(x), x, y)
}

/// (sin x, cos x): x = j π/4 + z with j even (π/4 in three parts), the
/// sine or cosine polynomial of z by j; lanes with |x| > [`TRIG_REDUCTION_LIMIT`]
/// (and ±inf) come from libm.
#[inline(always)]
pub fn sin_cos<const N: usize>(x: F64s<N>) -> (F64s<N>, F64s<N>) {
    const FOPI: f64 = 4.0 / std::f64::consts::PI;
    const DP1: f64 = 7.853_981_256_484_985_351_56e-1;
    const DP2: f64 = 3.774_894_707_930_798_176_68e-8;
    const DP3: f64 = 2.695_151_429_079_059_526_45e-15;
    const SIN: [f64; 6] = [
        1.589_623_015_765_465_680_60e-10,
        -2.505_074_776_285_780_728_66e-8,
        2.755_731_362_138_572_452_13e-6,
        -1.984_126_982_958_953_859_96e-4,
        8.333_333_333_322_118_588_78e-3,
        -1.666_666_666_666_663_072_95e-1,
    ];
    const COS: [f64; 6] = [
        -1.135_853_652_138_768_173_00e-11,
        2.087_570_084_197_473_167_78e-9,
        -2.755_731_417_929_673_881_12e-7,
        2.480_158_728_885_170_453_48e-5,
        -1.388_888_888_887_305_641_16e-3,
        4.166_666_666_666_659_292_18e-2,
    ];
    let ax = x.abs();
    let huge = !ax.le(splat(TRIG_REDUCTION_LIMIT)) & !is_nan(x);
    let axr = F64s::select(huge, splat(0.0), ax);
    // j = floor(|x| 4/π), made even.
    let v = axr * splat(FOPI);
    let (r, _) = round_int(v);
    let fl = r - F64s::select(r.gt(v), splat(1.0), splat(0.0));
    let (_, jb) = round_int(fl);
    let odd = jb.map(|j| j & 1);
    let odd_mask = odd.map(|o| 0u64.wrapping_sub(o));
    let y = fl + F64s::select(odd_mask, splat(1.0), splat(0.0));
    let j = jb.zip(odd, u64::wrapping_add);
    let z = ((axr - y * splat(DP1)) - y * splat(DP2)) - y * splat(DP3);
    let zz = z * z;
    let ps = z + z * zz * poly(zz, SIN);
    let pc = splat(1.0) - zz * splat(0.5) + zz * zz * poly(zz, COS);
    // j ∈ {0, 2, 4, 6}: bit 1 swaps the polynomials, bit 2 negates sin, bit 1 ^ bit 2 cos.
    let swap = j.map(|j| 0u64.wrapping_sub((j >> 1) & 1));
    let sin_neg = j.map(|j| ((j >> 2) & 1) << 63);
    let cos_neg = j.map(|j| (((j >> 2) ^ (j >> 1)) & 1) << 63);
    let s = xor_sign(
        F64s::select(swap, pc, ps),
        sin_neg.zip(x.to_bits(), |a, b| a ^ b),
    );
    let c = xor_sign(F64s::select(swap, ps, pc), cos_neg);
    if huge.any() {
        let mut s = s;
        let mut c = c;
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
pub fn tan<const N: usize>(x: F64s<N>) -> F64s<N> {
    let (s, c) = sin_cos(x);
    s / c
}

/// atan x: |x| > tan 3π/8 → π/2 + atan(−1/|x|), |x| > 0.66 → π/4 + atan((|x|−1)/(|x|+1)),
/// then z + z³ P(z²)/Q(z²); the sign of x (−0 included) is put back.
#[inline(always)]
pub fn atan<const N: usize>(x: F64s<N>) -> F64s<N> {
    const T3P8: f64 = 2.414_213_562_373_095_048_80;
    const MOREBITS: f64 = 6.123_233_995_736_765_886_130e-17;
    const P: [f64; 5] = [
        -8.750_608_600_031_904_122_785e-1,
        -1.615_753_718_733_365_076_637e1,
        -7.500_855_792_314_704_667_340e1,
        -1.228_866_684_490_136_173_410e2,
        -6.485_021_904_942_025_371_773e1,
    ];
    const Q: [f64; 6] = [
        1.0,
        2.485_846_490_142_306_297_962e1,
        1.650_270_098_316_988_542_046e2,
        4.328_810_604_912_902_668_951e2,
        4.853_903_996_359_136_964_868e2,
        1.945_506_571_482_613_964_425e2,
    ];
    let ax = x.abs();
    let big = ax.gt(splat(T3P8));
    let small = ax.le(splat(0.66));
    let one = splat(1.0);
    let zero = splat(0.0);
    let num = F64s::select(big, -one, F64s::select(small, ax, ax - one));
    let den = F64s::select(big, ax, F64s::select(small, one, ax + one));
    let t = num / den;
    let base = F64s::select(
        big,
        splat(std::f64::consts::FRAC_PI_2),
        F64s::select(small, zero, splat(std::f64::consts::FRAC_PI_4)),
    );
    let extra = F64s::select(
        big,
        splat(MOREBITS),
        F64s::select(small, zero, splat(0.5 * MOREBITS)),
    );
    let z = t * t;
    let p = z * poly(z, P) / poly(z, Q);
    let r = base + ((t * p + t) + extra);
    xor_sign(r, x.to_bits())
}

/// atan2(y, x), the angle of (x, y) in [−π, π], with libm's results for
/// ±0 and ±inf arguments.
#[inline(always)]
pub fn atan2<const N: usize>(y: F64s<N>, x: F64s<N>) -> F64s<N> {
    const PI_HI: f64 = std::f64::consts::PI;
    const PI_LO: f64 = 1.224_646_799_147_353_207_2e-16;
    let (ax, ay) = (x.abs(), y.abs());
    let zero = splat(0.0);
    let inf = splat(f64::INFINITY);
    let a = atan(ay / ax);
    // 0/0 and inf/inf: the angles of the axes and diagonals.
    let a = F64s::select(ax.eq(zero) & ay.eq(zero), zero, a);
    let a = F64s::select(
        ax.eq(inf) & ay.eq(inf),
        splat(std::f64::consts::FRAC_PI_4),
        a,
    );
    let x_neg = x.to_bits().map(|b| 0u64.wrapping_sub(b >> 63));
    let a = F64s::select(x_neg, (splat(PI_HI) - a) + splat(PI_LO), a);
    // On the y axis (x = ±0, or y = ±inf with x finite) exactly π/2.
    let on_y_axis = (ax.eq(zero) & ay.gt(zero)) | (ay.eq(inf) & ax.lt(inf));
    let a = F64s::select(on_y_axis, splat(std::f64::consts::FRAC_PI_2), a);
    xor_sign(a, y.to_bits())
}

/// xᵉ: libm's `pow`, lane by lane.
#[inline(always)]
pub fn powf<const N: usize>(x: F64s<N>, e: F64s<N>) -> F64s<N> {
    x.zip(e, f64::powf)
}
