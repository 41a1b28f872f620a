//! The lane backend against the scalar oracle and the NumPy peer, in one run.
//!
//! `cargo bench --bench lane_backend [-- --quick] [--no-numpy]`
//!
//! 1. Per core (1 thread), variant-steps per second, 10 s launches of the suv
//!    preset at dt = 1 ms on split friction (left dry, right ice): all-open
//!    AWD (the workload), and two coupled layouts (Torsen at every
//!    place; clutch LSD axles with an active centre); f64 lanes (`--backend
//!    cpu`) and f32 lanes (`--backend cpu-f32`) against the scalar oracle
//!    (`simulate_batch`) on the same variants.
//! 2. The NumPy peer (benches/peers/numpy_launch.py: a lean 4-wheel open
//!    launch, explicit Euler, vectorized over 10⁴ variants) in the same
//!    window, and the lanes' rate over it.
//! 3. Scaling: lanes on both threads at 10³ … 10⁶ variants (1 s launches;
//!    `--quick` stops at 10⁵), fed in chunks of 16 384 as `diffsweep run`
//!    does; and 2 threads against 1 at 10⁴.
//! 4. The fraction of the machine's FP64 peak: the model's operations per
//!    variant-step (counted on the model itself, benches/common/flops.rs)
//!    times the rate, over cores × clock × FP64 operations per cycle of the
//!    lanes' instruction set (with and without FMA: the lanes do not fuse).
//!
//! Every figure is a median of three repetitions unless it says otherwise.

#[path = "common/flops.rs"]
mod flops;
#[path = "common/variants.rs"]
mod variants;

use std::time::Instant;

use diffsweep_reference::lanes::backend::{
    f32_lanes_at, lanes_at, simulate_lanes, simulate_lanes_f32,
};
use diffsweep_reference::lanes::Level;
use diffsweep_reference::*;

const CHUNK: usize = 16_384;

/// The suv launches on split friction (left dry, right ice).
fn split_launches(n: usize, duration_s: f64, layout: Layout) -> Vec<Variant> {
    let mut vs = variants::variants_with(ManeuverKind::Launch, n, duration_s, layout);
    for v in vs.iter_mut() {
        v.config.road = RoadSpec::Split {
            left: Surface::Dry,
            right: Surface::Ice,
        };
    }
    vs
}

fn steps_of(vs: &[Variant]) -> u64 {
    vs.iter()
        .map(|v| run_steps(&v.params, &v.config) as u64)
        .sum()
}

/// Median rate (variant-steps/s) of `f` over `reps` runs on `threads` threads.
fn rate(
    threads: usize,
    reps: usize,
    vs: &[Variant],
    f: fn(&[Variant]) -> Vec<VariantResult>,
) -> f64 {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let steps = steps_of(vs) as f64;
    let mut rates: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            let r = pool.install(|| chunked(vs, f));
            let el = t0.elapsed().as_secs_f64();
            assert!(r.iter().all(|x| x.status == Status::Ok), "every variant ok");
            steps / el
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}

fn chunked(vs: &[Variant], f: fn(&[Variant]) -> Vec<VariantResult>) -> Vec<VariantResult> {
    vs.chunks(CHUNK).flat_map(f).collect()
}

/// The NumPy peer's rate, or why there is none.
fn numpy_rate(variants: usize, duration_s: f64) -> Result<f64, String> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/peers/numpy_launch.py");
    let out = std::process::Command::new("python3")
        .args([
            script,
            "--variants",
            &variants.to_string(),
            "--duration",
            &duration_s.to_string(),
        ])
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "numpy_launch.py failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    print!("  {text}");
    text.split_whitespace()
        .find_map(|w| w.strip_prefix("rate="))
        .and_then(|r| r.parse().ok())
        .ok_or_else(|| format!("no rate in {text:?}"))
}

/// Clock (Hz) from /proc/cpuinfo, if it says.
fn clock_hz() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let mhz = info
        .lines()
        .find(|l| l.starts_with("cpu MHz"))?
        .split(':')
        .nth(1)?
        .trim()
        .parse::<f64>()
        .ok()?;
    Some(mhz * 1e6)
}

/// FP64 operations per cycle per core at `level`, without and with FMA
/// (two vector pipes of that width).
fn fp64_per_cycle(level: Level) -> (f64, f64) {
    let width = match level {
        Level::Avx512 => 8.0,
        Level::Avx2 => 4.0,
        Level::Baseline => 2.0,
    };
    (2.0 * width, 4.0 * width)
}

fn ops_per_step(v: &Variant) -> flops::Ops {
    flops::reset();
    let r = simulate::<flops::Counted>(&v.params, &v.config, &v.options);
    flops::counts().per(r.steps)
}

fn per_core(quick: bool, numpy: bool) {
    let level = Level::detect();
    println!(
        "per core (1 thread), 10 s split-friction launches, dt 1 ms; lanes: {} f64 or {} f32 lanes, {}",
        lanes_at(level),
        f32_lanes_at(level),
        level.name()
    );
    println!(
        "layout                         variants   oracle steps/s   lanes steps/s   lanes/oracle   f32 lanes steps/s   f32/oracle"
    );
    let n = if quick { 64 } else { 400 };
    let torsen = Layout {
        front: DiffKind::Torsen,
        center: DiffKind::Torsen,
        rear: DiffKind::Torsen,
        drive: Drive::Awd,
    };
    let clutch = Layout {
        front: DiffKind::ClutchLsd,
        center: DiffKind::Active,
        rear: DiffKind::ClutchLsd,
        drive: Drive::Awd,
    };
    let mut open_lanes = (0.0, 0.0);
    let mut counted = Vec::new();
    for (name, layout) in [
        ("open ×3", Layout::default()),
        ("torsen ×3", torsen),
        ("clutch axles, active centre", clutch),
    ] {
        let vs = split_launches(n, 10.0, layout);
        let oracle = rate(1, 3, &vs, simulate_batch);
        let lanes = rate(1, 3, &vs, simulate_lanes);
        let lanes32 = rate(1, 3, &vs, simulate_lanes_f32);
        if open_lanes.0 == 0.0 {
            open_lanes = (lanes, lanes32);
        }
        println!(
            "{name:<30} {n:>8} {oracle:>16.3e} {lanes:>15.3e} {:>14.2} {lanes32:>19.3e} {:>12.2}",
            lanes / oracle,
            lanes32 / oracle
        );
        counted.push((name, ops_per_step(&vs[0]), lanes));
    }
    if numpy {
        let (pv, pd) = if quick { (2000, 1.0) } else { (10_000, 2.0) };
        println!("NumPy peer (1 core, {pv} variants, {pd} s split launch):");
        match numpy_rate(pv, pd) {
            Ok(r) => println!(
                "  lanes (open ×3) / NumPy: f64 {:.2}, f32 {:.2}  (NumPy {r:.3e} variant-steps/s)",
                open_lanes.0 / r,
                open_lanes.1 / r
            ),
            Err(e) => println!("  not measured: {e}"),
        }
    }
    println!("FP64 operations per variant-step and the fraction of one core's FP64 peak:");
    let (plain, fma) = fp64_per_cycle(level);
    match clock_hz() {
        Some(hz) => {
            for (name, ops, lanes) in counted {
                let per_s = ops.flops() * lanes;
                println!(
                    "  {name:<30} {:>6.0} flops/step ({:.0} transcendental) → {:.2e} flop/s: {:.1} % of {:.1} GFLOP/s (no FMA), {:.1} % of {:.1} GFLOP/s (FMA)",
                    ops.flops(),
                    ops.transcendental(),
                    per_s,
                    100.0 * per_s / (plain * hz),
                    plain * hz / 1e9,
                    100.0 * per_s / (fma * hz),
                    fma * hz / 1e9
                );
            }
        }
        None => println!("  no clock in /proc/cpuinfo"),
    }
}

fn scaling(quick: bool) {
    println!();
    println!("scaling: lanes, 1 s split launches (1000 steps), open ×3, chunks of {CHUNK}");
    println!("variants  threads  variant-steps/s   per thread   reps");
    let counts: &[usize] = if quick {
        &[1000, 10_000, 100_000]
    } else {
        &[1000, 10_000, 100_000, 1_000_000]
    };
    for &n in counts {
        let vs = split_launches(n, 1.0, Layout::default());
        let reps = if n >= 100_000 { 1 } else { 3 };
        let r = rate(2, reps, &vs, simulate_lanes);
        println!("{n:>8} {:>8} {r:>16.3e} {:>12.3e} {reps:>6}", 2, r / 2.0);
        if n == 10_000 {
            let one = rate(1, 3, &vs, simulate_lanes);
            println!(
                "{n:>8} {:>8} {one:>16.3e} {one:>12.3e} {:>6}   2 threads / 1 thread: {:.2}",
                1,
                3,
                r / one
            );
        }
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let numpy = !std::env::args().any(|a| a == "--no-numpy");
    per_core(quick, numpy);
    scaling(quick);
}
