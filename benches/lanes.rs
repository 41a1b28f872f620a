//! The tire law and the transcendental functions on SIMD lanes against the
//! scalar f64 oracle, one thread.
//!
//! `cargo bench --bench lanes [-- --quick]`
//!
//! - Tire law: `tire_input` + `tire_forces` per wheel evaluation (ns), on
//!   4096 tires of mixed surfaces and loads at the slips of a launch, for each
//!   law: the scalar oracle (the step's calls today) and `F64s<4>`, `F64s<8>`
//!   (`tire_forces_by_lane`) at every dispatch level this CPU has.
//! - Transcendentals alone: libm's scalar `atan`, `sin`+`cos`, `exp`, `atan2`
//!   against the lane functions (ns per value).
//!
//! Each figure is the median of five repetitions; the ratio is the scalar
//! oracle's time over the row's. A custom harness like the other benches: the
//! points are few and the levels need the run-time dispatch.

use std::hint::black_box;
use std::time::Instant;

use diffsweep_reference::lanes::{dispatch, F64s, Kernel, Level, M64s};
use diffsweep_reference::road::SurfaceCoef;
use diffsweep_reference::tire::{
    gather_surfaces, tire_forces, tire_forces_by_lane, tire_input, TireAxleModel,
};
use diffsweep_reference::{preset, Num, Surface};

const TIRES: usize = 4096;

#[path = "../tests/common/splitmix.rs"]
mod splitmix;
/// The fixtures' generator (SplitMix64, seeded: the same points every run).
use splitmix::SplitMix64 as Rng;

/// One wheel evaluation's inputs (the scalar oracle's layout: one tire after another).
#[derive(Clone, Copy)]
struct Tire {
    axle: TireAxleModel<f64>,
    surf: SurfaceCoef<f64>,
    scale: f64,
    fz: f64,
    kappa: f64,
    alpha: f64,
}

/// The same inputs N tires per lane group (the lane backend's layout).
#[derive(Clone, Copy)]
struct TireLanes<const N: usize> {
    axle: TireAxleModel<F64s<N>>,
    surf: SurfaceCoef<F64s<N>>,
    scale: F64s<N>,
    fz: F64s<N>,
    kappa: F64s<N>,
    alpha: F64s<N>,
}

fn tires() -> Vec<Tire> {
    let p = preset("suv").unwrap();
    let axles = [
        TireAxleModel::new(&p.tire_axle(0)),
        TireAxleModel::new(&p.tire_axle(1)),
    ];
    let surfaces: Vec<SurfaceCoef<f64>> =
        Surface::ALL.iter().map(|s| SurfaceCoef::of(s.0)).collect();
    let mut r = Rng(7);
    (0..TIRES)
        .map(|i| Tire {
            axle: axles[i % 2],
            surf: surfaces[(r.unit() * surfaces.len() as f64) as usize],
            scale: r.range(0.5, 1.0),
            fz: r.range(2000.0, 7000.0),
            kappa: r.range(-0.3, 0.3),
            alpha: r.range(-0.1, 0.1),
        })
        .collect()
}

fn to_lanes<const N: usize>(ts: &[Tire]) -> Vec<TireLanes<N>> {
    ts.chunks_exact(N)
        .map(|c| {
            let f = |g: fn(&Tire) -> f64| F64s::from_fn(|l| g(&c[l]));
            TireLanes {
                axle: TireAxleModel::gather(core::array::from_fn(|l| &c[l].axle)),
                surf: gather_surfaces(core::array::from_fn(|l| &c[l].surf)),
                scale: f(|t| t.scale),
                fz: f(|t| t.fz),
                kappa: f(|t| t.kappa),
                alpha: f(|t| t.alpha),
            }
        })
        .collect()
}

/// Median of five timings of `f` (s).
fn median(mut f: impl FnMut() -> f64) -> f64 {
    let mut t: Vec<f64> = (0..5).map(|_| f()).collect();
    t.sort_by(f64::total_cmp);
    t[2]
}

/// The tire law over the lane groups `reps` times; seconds per repetition.
/// (No closure inside `run`: a closure would be compiled without the level's
/// instructions.)
#[derive(Clone, Copy)]
struct TireKernel<'a, const N: usize> {
    groups: &'a [TireLanes<N>],
    exponential: bool,
    reps: usize,
}

impl<const N: usize> Kernel for TireKernel<'_, N> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        let law = M64s::<N>::splat_bits(if self.exponential { u64::MAX } else { 0 });
        let t0 = Instant::now();
        for _ in 0..self.reps {
            let mut acc = F64s::<N>::zero();
            for g in black_box(self.groups) {
                let tin = tire_input(&g.axle, &g.surf, g.scale, g.fz, g.kappa, g.alpha);
                let o = tire_forces_by_lane(&tin, law);
                acc += o.fx + o.fy + o.dfx_dkappa + o.grip;
            }
            black_box(acc);
        }
        t0.elapsed().as_secs_f64() / self.reps as f64
    }
}

/// The scalar oracle over the tires `reps` times; seconds per repetition.
fn tire_scalar(ts: &[Tire], exponential: bool, reps: usize) -> f64 {
    median(|| {
        let t0 = Instant::now();
        for _ in 0..reps {
            let mut acc = 0.0;
            for t in black_box(ts) {
                let tin = tire_input(&t.axle, &t.surf, t.scale, t.fz, t.kappa, t.alpha);
                let o = tire_forces(&tin, exponential);
                acc += o.fx + o.fy + o.dfx_dkappa + o.grip;
            }
            black_box(acc);
        }
        t0.elapsed().as_secs_f64() / reps as f64
    })
}

/// A transcendental function on lanes and its libm counterpart.
trait Function {
    const NAME: &'static str;
    fn lanes<const N: usize>(x: F64s<N>) -> F64s<N>;
    fn scalar(x: f64) -> f64;
}

macro_rules! function {
    ($t:ident, $name:literal, |$x:ident| $lanes:expr, |$s:ident| $scalar:expr) => {
        struct $t;
        impl Function for $t {
            const NAME: &'static str = $name;
            #[inline(always)]
            fn lanes<const N: usize>($x: F64s<N>) -> F64s<N> {
                $lanes
            }
            #[inline(always)]
            fn scalar($s: f64) -> f64 {
                $scalar
            }
        }
    };
}

function!(Atan, "atan", |x| x.atan(), |x| x.atan());
function!(
    SinCos,
    "sin+cos",
    |x| {
        let (s, c) = x.sin_cos();
        s + c
    },
    |x| x.sin() + x.cos()
);
function!(Exp, "exp", |x| x.exp(), |x| x.exp());
function!(Atan2, "atan2", |x| x.atan2(F64s::splat(0.7)), |x| x
    .atan2(0.7));

/// `F` over the arguments `reps` times on N lanes; seconds per repetition.
struct FnKernel<'a, F, const N: usize> {
    xs: &'a [F64s<N>],
    reps: usize,
    f: std::marker::PhantomData<F>,
}

impl<F: Function, const N: usize> Kernel for FnKernel<'_, F, N> {
    type Output = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        let t0 = Instant::now();
        for _ in 0..self.reps {
            let mut acc = F64s::<N>::zero();
            for &x in black_box(self.xs) {
                acc += F::lanes(x);
            }
            black_box(acc);
        }
        t0.elapsed().as_secs_f64() / self.reps as f64
    }
}

fn fn_scalar<F: Function>(xs: &[f64], reps: usize) -> f64 {
    median(|| {
        let t0 = Instant::now();
        for _ in 0..reps {
            let mut acc = 0.0;
            for &x in black_box(xs) {
                acc += F::scalar(x);
            }
            black_box(acc);
        }
        t0.elapsed().as_secs_f64() / reps as f64
    })
}

fn row(what: &str, secs: f64, n: usize, oracle: f64) {
    println!(
        "{what:34} {:9.2} ns   {:6.2}x",
        secs / n as f64 * 1e9,
        oracle / secs
    );
}

fn tire_rows(ts: &[Tire], exponential: bool, reps: usize) {
    let name = if exponential {
        "exponential"
    } else {
        "magic formula"
    };
    let (l4, l8) = (to_lanes::<4>(ts), to_lanes::<8>(ts));
    let oracle = tire_scalar(ts, exponential, reps);
    row(
        &format!("{name}: scalar f64 (oracle)"),
        oracle,
        ts.len(),
        oracle,
    );
    for level in Level::available() {
        let k4 = TireKernel {
            groups: &l4,
            exponential,
            reps,
        };
        let t4 = median(|| dispatch(level, k4));
        row(
            &format!("{name}: F64s<4> {}", level.name()),
            t4,
            ts.len(),
            oracle,
        );
        let k8 = TireKernel {
            groups: &l8,
            exponential,
            reps,
        };
        let t8 = median(|| dispatch(level, k8));
        row(
            &format!("{name}: F64s<8> {}", level.name()),
            t8,
            ts.len(),
            oracle,
        );
    }
}

fn function_rows<F: Function>(xs: &[f64], reps: usize) {
    let l4: Vec<F64s<4>> = xs
        .chunks_exact(4)
        .map(|c| F64s::from_fn(|i| c[i]))
        .collect();
    let l8: Vec<F64s<8>> = xs
        .chunks_exact(8)
        .map(|c| F64s::from_fn(|i| c[i]))
        .collect();
    let oracle = fn_scalar::<F>(xs, reps);
    row(
        &format!("{}: libm scalar", F::NAME),
        oracle,
        xs.len(),
        oracle,
    );
    let pd = std::marker::PhantomData::<F>;
    for level in Level::available() {
        let t4 = median(|| {
            dispatch(
                level,
                FnKernel {
                    xs: &l4,
                    reps,
                    f: pd,
                },
            )
        });
        row(
            &format!("{}: F64s<4> {}", F::NAME, level.name()),
            t4,
            xs.len(),
            oracle,
        );
        let t8 = median(|| {
            dispatch(
                level,
                FnKernel {
                    xs: &l8,
                    reps,
                    f: pd,
                },
            )
        });
        row(
            &format!("{}: F64s<8> {}", F::NAME, level.name()),
            t8,
            xs.len(),
            oracle,
        );
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 20 } else { 200 };
    println!(
        "levels on this CPU: {:?} (best {})",
        Level::available(),
        Level::detect().name()
    );
    println!("\ntire law per wheel evaluation (1 thread, {TIRES} tires)        vs oracle");
    let ts = tires();
    tire_rows(&ts, false, reps);
    tire_rows(&ts, true, reps);
    println!("\ntranscendentals per value (1 thread, 4096 arguments in [-3, 3])   vs libm");
    let mut r = Rng(9);
    let xs: Vec<f64> = (0..4096).map(|_| r.range(-3.0, 3.0)).collect();
    function_rows::<Atan>(&xs, reps);
    function_rows::<SinCos>(&xs, reps);
    function_rows::<Exp>(&xs, reps);
    function_rows::<Atan2>(&xs, reps);
}
