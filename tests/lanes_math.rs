//! The lane-wise transcendental functions (`diffsweep_reference::lanes::math`)
//! against the platform libm (Rust's `f64` methods): the largest error in ulp
//! over 10⁶ points per range, over the ranges the model uses and over the whole
//! domain, must stay within the documented bounds (`math::ULP_*`); the special
//! values (±0, ±inf, NaN, subnormals, huge arguments) give libm's results;
//! every dispatch level gives the same bits.
//!
//! `cargo test --release --test lanes_math -- --nocapture` prints the measured maxima.

use diffsweep_reference::lanes::{dispatch, math, F64s, Kernel, Level};
use diffsweep_reference::Num;

const POINTS: usize = 1_000_000;
const W: usize = 8;

#[path = "common/splitmix.rs"]
mod splitmix;
/// The fixtures' generator (SplitMix64, seeded: the same points every run).
use splitmix::SplitMix64 as Rng;

/// The total-order key of an f64: adjacent doubles differ by 1 (−0 and +0 too).
fn key(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    if b < 0 {
        i64::MIN - b
    } else {
        b
    }
}

/// Distance in ulp of `got` from `want`; NaN against NaN is 0, NaN against a number u64::MAX.
fn ulp(got: f64, want: f64) -> u64 {
    match (got.is_nan(), want.is_nan()) {
        (true, true) => 0,
        (false, false) => key(got).abs_diff(key(want)),
        _ => u64::MAX,
    }
}

type LaneFn = fn(F64s<W>, F64s<W>) -> F64s<W>;

/// Largest ulp error of `lanes` against `scalar` over the points, and the worst argument.
fn max_ulp(points: &[(f64, f64)], lanes: LaneFn, scalar: fn(f64, f64) -> f64) -> (u64, f64, f64) {
    let mut worst = (0, 0.0, 0.0);
    for chunk in points.chunks_exact(W) {
        let a = F64s::from_fn(|i| chunk[i].0);
        let b = F64s::from_fn(|i| chunk[i].1);
        let r = lanes(a, b);
        for (&got, &(x, y)) in r.0.iter().zip(chunk) {
            let e = ulp(got, scalar(x, y));
            if e > worst.0 {
                worst = (e, x, y);
            }
        }
    }
    worst
}

fn points(seed: u64, f: impl Fn(&mut Rng) -> (f64, f64)) -> Vec<(f64, f64)> {
    let mut rng = Rng(seed);
    (0..POINTS).map(|_| f(&mut rng)).collect()
}

/// Check one function over named ranges against `bound` ulp.
fn check(
    name: &str,
    bound: u64,
    lanes: LaneFn,
    scalar: fn(f64, f64) -> f64,
    ranges: &[(&str, Vec<(f64, f64)>)],
) {
    for (range, pts) in ranges {
        let (e, a, b) = max_ulp(pts, lanes, scalar);
        println!("{name:6} {range:28} max {e} ulp (at {a:e}, {b:e})");
        assert!(
            e <= bound,
            "{name} over {range}: {e} ulp at ({a:e}, {b:e}) > bound {bound}"
        );
    }
}

fn unary(r: &mut Rng, lo: f64, hi: f64) -> (f64, f64) {
    (r.range(lo, hi), 0.0)
}

#[test]
fn exp_within_its_bound() {
    check(
        "exp",
        math::ULP_EXP,
        |x, _| x.exp(),
        |x, _| x.exp(),
        &[
            ("model [-60, 60]", points(1, |r| unary(r, -60.0, 60.0))),
            (
                "domain [-745.2, 709.8]",
                points(2, |r| unary(r, -745.2, 709.8)),
            ),
            ("subnormal results", points(3, |r| unary(r, -745.2, -708.0))),
            (
                "tiny |x| 1e-300..1",
                points(4, |r| (r.signed_log(-300.0, 0.0), 0.0)),
            ),
        ],
    );
}

#[test]
fn sin_cos_within_their_bound() {
    for (name, lanes, scalar) in [
        (
            "sin",
            (|x: F64s<W>, _| x.sin()) as LaneFn,
            (|x: f64, _| x.sin()) as fn(f64, f64) -> f64,
        ),
        ("cos", |x, _| x.cos(), |x, _| x.cos()),
        ("sincos", |x, _| x.sin_cos().0, |x, _| x.sin()),
        ("sincos", |x, _| x.sin_cos().1, |x, _| x.cos()),
    ] {
        check(
            name,
            math::ULP_SIN_COS,
            lanes,
            scalar,
            &[
                ("model [-2π, 2π]", points(11, |r| unary(r, -6.3, 6.3))),
                (
                    "road phase [-1e4, 1e4]",
                    points(12, |r| unary(r, -1e4, 1e4)),
                ),
                (
                    "reduction limit [-1e6, 1e6]",
                    points(13, |r| unary(r, -1e6, 1e6)),
                ),
                (
                    "domain 1e-300..1e300",
                    points(14, |r| (r.signed_log(-300.0, 300.0), 0.0)),
                ),
            ],
        );
    }
}

#[test]
fn tan_within_its_bound() {
    check(
        "tan",
        math::ULP_TAN,
        |x, _| x.tan(),
        |x, _| x.tan(),
        &[
            (
                "model steer [-1.5, 1.5]",
                points(21, |r| unary(r, -1.5, 1.5)),
            ),
            ("[-1e4, 1e4]", points(22, |r| unary(r, -1e4, 1e4))),
            (
                "domain 1e-300..1e300",
                points(23, |r| (r.signed_log(-300.0, 300.0), 0.0)),
            ),
        ],
    );
}

#[test]
fn atan_within_its_bound() {
    check(
        "atan",
        math::ULP_ATAN,
        |x, _| x.atan(),
        |x, _| x.atan(),
        &[
            ("model [-20, 20]", points(31, |r| unary(r, -20.0, 20.0))),
            (
                "reduction edges [0.5, 3]",
                points(32, |r| unary(r, 0.5, 3.0)),
            ),
            (
                "domain 1e-300..1e300",
                points(33, |r| (r.signed_log(-300.0, 300.0), 0.0)),
            ),
        ],
    );
}

#[test]
fn atan2_within_its_bound() {
    check(
        "atan2",
        math::ULP_ATAN2,
        |y, x| y.atan2(x),
        |y, x| y.atan2(x),
        &[
            (
                "model |v| 1e-3..1e2",
                points(41, |r| (r.signed_log(-3.0, 2.0), r.signed_log(-3.0, 2.0))),
            ),
            (
                "domain 1e-300..1e300",
                points(42, |r| {
                    (r.signed_log(-300.0, 300.0), r.signed_log(-300.0, 300.0))
                }),
            ),
        ],
    );
}

/// The values where approximations usually go wrong: exactly libm's result
/// (the sign of zero and of infinities included).
#[test]
fn special_values_are_libm_s() {
    let specials = [
        0.0,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        f64::MAX,
        f64::MIN,
        1e6,
        -1e6,
        1.0000001e6,
        1e22,
        1e300,
        709.782712893384,
        709.8,
        -745.133_219_101_941_1,
        -745.2,
        -708.4,
        1.0,
        -1.0,
        0.66,
        2.414213562373095,
    ];
    let tol = |name: &str| match name {
        "exp" => math::ULP_EXP,
        "sin" | "cos" => math::ULP_SIN_COS,
        "tan" => math::ULP_TAN,
        "atan" => math::ULP_ATAN,
        _ => math::ULP_ATAN2,
    };
    type Unary = (&'static str, fn(F64s<1>) -> F64s<1>, fn(f64) -> f64);
    let unary: [Unary; 5] = [
        ("exp", |x| x.exp(), f64::exp),
        ("sin", |x| x.sin(), f64::sin),
        ("cos", |x| x.cos(), f64::cos),
        ("tan", |x| x.tan(), f64::tan),
        ("atan", |x| x.atan(), f64::atan),
    ];
    for (name, lanes, scalar) in unary {
        for &x in &specials {
            let (got, want) = (lanes(F64s([x])).0[0], scalar(x));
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
            let (got, want) = (F64s([y]).atan2(F64s([x])).0[0], y.atan2(x));
            let exact = x == 0.0
                || y == 0.0
                || x.is_infinite()
                || y.is_infinite()
                || x.is_nan()
                || y.is_nan();
            let e = ulp(got, want);
            assert!(
                if exact { e == 0 } else { e <= math::ULP_ATAN2 },
                "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}"
            );
        }
    }
}

/// A NaN in one lane stays in that lane.
#[test]
fn nan_stays_in_its_lane() {
    let x = F64s::<W>::from_fn(|i| if i == 3 { f64::NAN } else { 0.1 * i as f64 });
    for r in [
        x.exp(),
        x.sin(),
        x.cos(),
        x.tan(),
        x.atan(),
        x.atan2(x + F64s::splat(1.0)),
        x.sqrt(),
    ] {
        for i in 0..W {
            assert_eq!(r.0[i].is_nan(), i == 3, "lane {i}: {:?}", r.0);
        }
    }
}

/// Every function on `POINTS` arguments at one dispatch level.
struct AllFunctions<'a>(&'a [f64]);

impl Kernel for AllFunctions<'_> {
    type Output = Vec<u64>;
    #[inline(always)]
    fn run(self) -> Vec<u64> {
        let mut out = Vec::with_capacity(self.0.len() * 6);
        for c in self.0.chunks_exact(W) {
            let x = F64s::<W>::from_fn(|i| c[i]);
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
    let xs: Vec<f64> = (0..100_000).map(|_| rng.signed_log(-5.0, 3.0)).collect();
    let levels = Level::available();
    println!(
        "levels: {:?}",
        levels.iter().map(|l| l.name()).collect::<Vec<_>>()
    );
    let base = dispatch(Level::Baseline, AllFunctions(&xs));
    for &l in &levels {
        assert!(
            dispatch(l, AllFunctions(&xs)) == base,
            "{} differs from the baseline",
            l.name()
        );
    }
}

/// Arithmetic, comparisons, `select`, min/max/clamp, abs, sign, sqrt and
/// `is_finite` on lanes give the scalar oracle's bits lane by lane (NaN,
/// ±0 and ±inf included): a stage moved onto lanes differs from the oracle
/// only through the transcendental functions.
#[test]
fn exact_operations_match_the_scalar_bits() {
    let mut rng = Rng(61);
    let special = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        5e-324,
    ];
    let draw = |r: &mut Rng| {
        if r.next() & 3 == 0 {
            special[(r.next() % special.len() as u64) as usize]
        } else {
            r.signed_log(-5.0, 5.0)
        }
    };
    for _ in 0..20_000 {
        let a: [f64; W] = core::array::from_fn(|_| draw(&mut rng));
        let b: [f64; W] = core::array::from_fn(|_| draw(&mut rng));
        let c: [f64; W] = core::array::from_fn(|_| draw(&mut rng));
        let (la, lb, lc) = (F64s(a), F64s(b), F64s(c));
        let lanes: [F64s<W>; 12] = [
            la + lb,
            la - lb,
            la * lb,
            la / lb,
            -la,
            la.min(lb),
            la.max(lb),
            la.clamp(lb, lc),
            la.abs(),
            la.sign(),
            la.sqrt(),
            F64s::select(la.lt(lb) | lb.eq(lc), la, lc),
        ];
        for l in 0..W {
            let (x, y, z) = (a[l], b[l], c[l]);
            let scalar: [f64; 12] = [
                x + y,
                x - y,
                x * y,
                x / y,
                -x,
                Num::min(x, y),
                Num::max(x, y),
                Num::clamp(x, y, z),
                x.abs(),
                Num::sign(x),
                x.sqrt(),
                if x < y || y == z { x } else { z },
            ];
            for (k, (lane, s)) in lanes.iter().zip(scalar).enumerate() {
                assert_eq!(
                    lane.0[l].to_bits(),
                    s.to_bits(),
                    "op {k} on ({x:e}, {y:e}, {z:e})"
                );
            }
            let masks = [
                la.lt(lb),
                la.le(lb),
                la.gt(lb),
                la.ge(lb),
                la.eq(lb),
                la.is_finite(),
            ];
            let bools = [x < y, x <= y, x > y, x >= y, x == y, x.is_finite()];
            for (k, (m, want)) in masks.iter().zip(bools).enumerate() {
                assert_eq!(m.lane(l), want, "comparison {k} on ({x:e}, {y:e})");
            }
        }
    }
}
