//! The f32 lanes' transcendental functions (`diffsweep_reference::lanes::math32`)
//! against the platform libm's f64 functions rounded to f32 (nearly always
//! the correctly rounded f32 result): the largest error in f32 ulp over 10⁶
//! points per range, over the ranges the model uses and over the whole f32
//! domain, must stay within the documented bounds (`math32::ULP_*`); the
//! special values (±0, ±inf, NaN, subnormals, huge arguments) give libm's
//! results; every dispatch level gives the same bits.
//!
//! `cargo test --release --test lanes_math32 -- --nocapture` prints the measured maxima.

use diffsweep_reference::lanes::{dispatch, math32, F32s, Kernel, Level};
use diffsweep_reference::Num;

const POINTS: usize = 1_000_000;
const W: usize = 16;

#[path = "common/splitmix.rs"]
mod splitmix;
use splitmix::SplitMix64 as Rng;

/// The total-order key of an f32: adjacent floats differ by 1 (−0 and +0 too).
fn key(x: f32) -> i64 {
    let b = x.to_bits() as i32 as i64;
    if b < 0 {
        i64::from(i32::MIN) - b
    } else {
        b
    }
}

/// Distance in ulp of `got` from `want`; NaN against NaN is 0, NaN against a number u32::MAX.
fn ulp(got: f32, want: f32) -> u32 {
    match (got.is_nan(), want.is_nan()) {
        (true, true) => 0,
        (false, false) => key(got).abs_diff(key(want)).min(u64::from(u32::MAX)) as u32,
        _ => u32::MAX,
    }
}

type LaneFn = fn(F32s<W>, F32s<W>) -> F32s<W>;
type ScalarFn = fn(f64, f64) -> f64;

/// Largest ulp error of `lanes` against `scalar` (in f64, rounded to f32).
fn max_ulp(points: &[(f32, f32)], lanes: LaneFn, scalar: ScalarFn) -> (u32, f32, f32) {
    let mut worst = (0, 0.0, 0.0);
    for chunk in points.chunks_exact(W) {
        let a = F32s::from_fn(|i| chunk[i].0);
        let b = F32s::from_fn(|i| chunk[i].1);
        let r = lanes(a, b);
        for (&got, &(x, y)) in r.0.iter().zip(chunk) {
            let want = scalar(f64::from(x), f64::from(y)) as f32;
            let e = ulp(got, want);
            if e > worst.0 {
                worst = (e, x, y);
            }
        }
    }
    worst
}

fn points(seed: u64, f: impl Fn(&mut Rng) -> (f64, f64)) -> Vec<(f32, f32)> {
    let mut rng = Rng(seed);
    (0..POINTS)
        .map(|_| {
            let (a, b) = f(&mut rng);
            (a as f32, b as f32)
        })
        .collect()
}

fn check(
    name: &str,
    bound: u32,
    lanes: LaneFn,
    scalar: ScalarFn,
    ranges: &[(&str, Vec<(f32, f32)>)],
) {
    let mut failures = Vec::new();
    for (range, pts) in ranges {
        let (e, a, b) = max_ulp(pts, lanes, scalar);
        println!("{name:6} {range:28} max {e} ulp (at {a:e}, {b:e})");
        if e > bound {
            failures.push(format!("{range}: {e} ulp at ({a:e}, {b:e})"));
        }
    }
    assert!(
        failures.is_empty(),
        "{name} beyond {bound} ulp: {failures:?}"
    );
}

fn unary(r: &mut Rng, lo: f64, hi: f64) -> (f64, f64) {
    (r.range(lo, hi), 0.0)
}

#[test]
fn exp_within_its_bound() {
    check(
        "exp",
        math32::ULP_EXP,
        |x, _| x.exp(),
        |x, _| x.exp(),
        &[
            ("model [-60, 60]", points(1, |r| unary(r, -60.0, 60.0))),
            ("domain [-103, 88.7]", points(2, |r| unary(r, -103.0, 88.7))),
            ("subnormal results", points(3, |r| unary(r, -103.0, -87.4))),
            (
                "tiny |x| 1e-38..1",
                points(4, |r| (r.signed_log(-38.0, 0.0), 0.0)),
            ),
        ],
    );
}

/// Largest errors of sin or cos over `points`: in ulp where |x| ≤ π/4 (no
/// reduction), and absolute (in units of 2⁻²⁴) beyond, where a result near a
/// zero of the function (cos at π/2, sin at π, …) has few significant bits in
/// f32 (the argument's own rounding is |x|·2⁻²⁴ there).
fn sin_cos_errors(points: &[(f32, f32)], lanes: LaneFn, scalar: ScalarFn) -> (u32, f64) {
    let (mut worst_ulp, mut worst_abs) = (0, 0.0f64);
    for chunk in points.chunks_exact(W) {
        let r = lanes(F32s::from_fn(|i| chunk[i].0), F32s::splat(0.0));
        for (&got, &(x, _)) in r.0.iter().zip(chunk) {
            let exact = scalar(f64::from(x), 0.0);
            if x.abs() <= std::f32::consts::FRAC_PI_4 {
                worst_ulp = worst_ulp.max(ulp(got, exact as f32));
            } else {
                worst_abs = worst_abs.max((f64::from(got) - exact).abs() * 2f64.powi(24));
            }
        }
    }
    (worst_ulp, worst_abs)
}

#[test]
fn sin_cos_within_their_bound() {
    let ranges = [
        ("model [-2π, 2π]", points(11, |r| unary(r, -6.3, 6.3))),
        (
            "road phase [-1e3, 1e3]",
            points(12, |r| unary(r, -1e3, 1e3)),
        ),
        (
            "reduction limit [-8192, 8192]",
            points(13, |r| unary(r, -8192.0, 8192.0)),
        ),
        (
            "domain 1e-38..1e38",
            points(14, |r| (r.signed_log(-38.0, 38.0), 0.0)),
        ),
    ];
    let abs_bound = f64::from(math32::ABS_SIN_COS) * 2f64.powi(24);
    let mut failures = Vec::new();
    for (name, lanes, scalar) in [
        (
            "sin",
            (|x: F32s<W>, _| x.sin()) as LaneFn,
            (|x: f64, _| x.sin()) as ScalarFn,
        ),
        ("cos", |x, _| x.cos(), |x, _| x.cos()),
        ("sincos", |x, _| x.sin_cos().0, |x, _| x.sin()),
        ("sincos", |x, _| x.sin_cos().1, |x, _| x.cos()),
    ] {
        for (range, pts) in &ranges {
            let (e, a) = sin_cos_errors(pts, lanes, scalar);
            println!("{name:6} {range:30} max {e} ulp (|x| ≤ π/4), {a:.2}·2⁻²⁴ absolute beyond");
            if e > math32::ULP_SIN_COS || a > abs_bound {
                failures.push(format!("{name} over {range}: {e} ulp, {a:.2}·2⁻²⁴"));
            }
        }
    }
    assert!(failures.is_empty(), "beyond the bounds: {failures:?}");
}

#[test]
fn tan_within_its_bound() {
    check(
        "tan",
        math32::ULP_TAN,
        |x, _| x.tan(),
        |x, _| x.tan(),
        &[
            (
                "model steer [-1.5, 1.5]",
                points(21, |r| unary(r, -1.5, 1.5)),
            ),
            (
                "domain 1e-38..1e38",
                points(23, |r| (r.signed_log(-38.0, 38.0), 0.0)),
            ),
        ],
    );
}

#[test]
fn atan_within_its_bound() {
    check(
        "atan",
        math32::ULP_ATAN,
        |x, _| x.atan(),
        |x, _| x.atan(),
        &[
            ("model [-20, 20]", points(31, |r| unary(r, -20.0, 20.0))),
            (
                "reduction edges [0.3, 3]",
                points(32, |r| unary(r, 0.3, 3.0)),
            ),
            (
                "domain 1e-38..1e38",
                points(33, |r| (r.signed_log(-38.0, 38.0), 0.0)),
            ),
        ],
    );
}

#[test]
fn atan2_within_its_bound() {
    check(
        "atan2",
        math32::ULP_ATAN2,
        |y, x| y.atan2(x),
        |y, x| y.atan2(x),
        &[
            (
                "model |v| 1e-3..1e2",
                points(41, |r| (r.signed_log(-3.0, 2.0), r.signed_log(-3.0, 2.0))),
            ),
            (
                "domain 1e-18..1e18",
                points(42, |r| {
                    (r.signed_log(-18.0, 18.0), r.signed_log(-18.0, 18.0))
                }),
            ),
        ],
    );
}

/// The values where approximations usually go wrong: libm's result (exactly
/// for zeros, infinities, NaN and results that are 0 or inf).
#[test]
fn special_values_are_libm_s() {
    let specials: [f32; 22] = [
        0.0,
        -0.0,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        1e-45,
        -1e-45,
        f32::MAX,
        f32::MIN,
        8192.0,
        -8192.0,
        8192.001,
        1e20,
        88.72283,
        88.8,
        -103.97,
        -104.0,
        1.0,
        0.41421357,
        2.4142137,
    ];
    let tol = |name: &str| match name {
        "exp" => math32::ULP_EXP,
        "sin" | "cos" => math32::ULP_SIN_COS,
        "tan" => math32::ULP_TAN,
        "atan" => math32::ULP_ATAN,
        _ => math32::ULP_ATAN2,
    };
    type Unary = (&'static str, fn(F32s<1>) -> F32s<1>, fn(f64) -> f64);
    let unary: [Unary; 5] = [
        ("exp", |x| x.exp(), f64::exp),
        ("sin", |x| x.sin(), f64::sin),
        ("cos", |x| x.cos(), f64::cos),
        ("tan", |x| x.tan(), f64::tan),
        ("atan", |x| x.atan(), f64::atan),
    ];
    for (name, lanes, scalar) in unary {
        for &x in &specials {
            let (got, want) = (lanes(F32s([x])).0[0], scalar(f64::from(x)) as f32);
            let exact =
                x == 0.0 || x.is_infinite() || x.is_nan() || want == 0.0 || want.is_infinite();
            let e = ulp(got, want);
            assert!(
                if exact { e == 0 } else { e <= tol(name) },
                "{name}({x:e}) = {got:e}, libm {want:e}"
            );
        }
    }
    for &y in &specials {
        for &x in &specials {
            let got = F32s([y]).atan2(F32s([x])).0[0];
            let want = f64::from(y).atan2(f64::from(x)) as f32;
            let exact = x == 0.0
                || y == 0.0
                || x.is_infinite()
                || y.is_infinite()
                || x.is_nan()
                || y.is_nan();
            let e = ulp(got, want);
            assert!(
                if exact {
                    e == 0
                } else {
                    e <= math32::ULP_ATAN2
                },
                "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}"
            );
        }
    }
}

/// Every function on the arguments at one dispatch level.
struct AllFunctions<'a>(&'a [f32]);

impl Kernel for AllFunctions<'_> {
    type Output = Vec<u32>;
    #[inline(always)]
    fn run(self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.0.len() * 6);
        for c in self.0.chunks_exact(W) {
            let x = F32s::<W>::from_fn(|i| c[i]);
            let (s, co) = x.sin_cos();
            for r in [x.exp(), s, co, x.tan(), x.atan(), x.atan2(co)] {
                out.extend(r.0.iter().map(|v| v.to_bits()));
            }
        }
        out
    }
}

#[test]
fn every_dispatch_level_gives_the_same_bits() {
    let mut rng = Rng(51);
    let xs: Vec<f32> = (0..100_000)
        .map(|_| rng.signed_log(-5.0, 3.0) as f32)
        .collect();
    let levels = Level::available();
    let base = dispatch(Level::Baseline, AllFunctions(&xs));
    for &l in &levels {
        assert_eq!(dispatch(l, AllFunctions(&xs)), base, "level {}", l.name());
    }
}
