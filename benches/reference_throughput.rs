//! CPU reference throughput in variant-steps per second.
//!
//! `cargo bench --bench reference_throughput [-- --quick] [drive_cycle]`
//! (`drive_cycle`: only the UDDS section)
//!
//! For each maneuver (10 s launch, fishhook; dt = 1 ms) and variant count
//! (10³, 10⁴, 10⁵) it runs the f64 reference on 1 and 2 threads and prints the
//! median rate of a few repetitions. At 10⁵ variants the maneuver is cut to
//! 1 s (10⁸ variant-steps per repetition), which changes nothing per step.
//! A custom harness: criterion's ≥10 samples per point would need minutes per
//! point at these sizes on 2 cores.

#[path = "common/variants.rs"]
mod variants;

use variants::variants_with;

use std::time::Instant;

use diffsweep_reference::*;

fn variants(kind: ManeuverKind, n: usize, duration_s: f64) -> Vec<Variant> {
    variants_with(kind, n, duration_s, Layout::default())
}

/// Rate of one layout on one thread (median of three), variant-steps/s.
fn layout_rate(kind: ManeuverKind, layout: Layout, n: usize) -> f64 {
    let vs = variants_with(kind, n, 10.0, layout);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut rates: Vec<f64> = (0..3)
        .map(|_| {
            let t0 = Instant::now();
            let r = pool.install(|| simulate_batch(&vs));
            assert!(r.iter().all(|x| x.status == Status::Ok));
            (n as f64 * 10_000.0) / t0.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[1]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    if std::env::args().any(|a| a == "drive_cycle") {
        drive_cycles(quick);
        return;
    }
    println!("differential cost (1 thread, 10 s, dt 1 ms, relative to all-open in the same run)");
    println!("maneuver   layout                          variant-steps/s   vs open");
    let n = if quick { 100 } else { 400 };
    for kind in [ManeuverKind::Launch, ManeuverKind::Fishhook] {
        let all = |k: DiffKind| Layout {
            front: k,
            center: k,
            rear: k,
            drive: Drive::Awd,
        };
        let open = layout_rate(kind, Layout::default(), n);
        println!(
            "{:<10} {:<30} {:>16.3e}   {:>6.3}",
            kind.name(),
            "open ×3",
            open,
            1.0
        );
        for k in [
            DiffKind::Locked,
            DiffKind::Viscous,
            DiffKind::Torsen,
            DiffKind::ClutchLsd,
            DiffKind::Active,
        ] {
            let r = layout_rate(kind, all(k), n);
            println!(
                "{:<10} {:<30} {:>16.3e}   {:>6.3}",
                kind.name(),
                format!("{k} ×3"),
                r,
                r / open
            );
        }
    }
    println!();
    let counts: &[usize] = if quick {
        &[1000]
    } else {
        &[1000, 10_000, 100_000]
    };
    println!("maneuver   variants threads  steps/variant  variant-steps/s (median)   per thread");
    for kind in [ManeuverKind::Launch, ManeuverKind::Fishhook] {
        for &n in counts {
            let duration = if n >= 100_000 { 1.0 } else { 10.0 };
            let vs = variants(kind, n, duration);
            let steps = (duration / 1e-3).round() as u64;
            for threads in [1usize, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let reps = if n >= 10_000 { 1 } else { 3 };
                let mut rates = vec![];
                for _ in 0..reps {
                    let t0 = Instant::now();
                    let r = pool.install(|| simulate_batch(&vs));
                    let el = t0.elapsed().as_secs_f64();
                    assert!(r.iter().all(|x| x.status == Status::Ok));
                    rates.push((n as u64 * steps) as f64 / el);
                }
                rates.sort_by(f64::total_cmp);
                let med = rates[rates.len() / 2];
                println!(
                    "{:<10} {:>8} {:>7} {:>14} {:>20.3e}   {:>12.3e}",
                    kind.name(),
                    n,
                    threads,
                    steps,
                    med,
                    med / threads as f64
                );
            }
        }
    }
    drive_cycles(quick);
}

/// Full UDDS (1 369 000 steps per variant at dt = 1 ms): 1000 electric
/// variants (50 with `--quick`, or `DIFFSWEEP_BENCH_UDDS_VARIANTS`), and a
/// tenth of that for the ideal and series-hybrid powertrains, on all threads,
/// each with a 10 s launch of the same variants in the same run as the
/// yardstick.
fn drive_cycles(quick: bool) {
    let n: usize = std::env::var("DIFFSWEEP_BENCH_UDDS_VARIANTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if quick { 50 } else { 1000 });
    let threads = rayon::current_num_threads();
    println!();
    println!("drive cycle UDDS, {threads} threads, dt 1 ms");
    println!("powertrain      variants   variant-steps/s   launch (10 s) variant-steps/s   ratio");
    for pt in [
        Powertrain::Electric,
        Powertrain::Ideal,
        Powertrain::SeriesHybrid,
    ] {
        let n = if pt == Powertrain::Electric {
            n
        } else {
            (n / 10).max(2)
        };
        let mut vs = variants(ManeuverKind::Launch, n, 10.0);
        for v in vs.iter_mut() {
            v.config.powertrain = pt;
        }
        let t0 = Instant::now();
        let r = simulate_batch(&vs);
        let launch = (n as f64 * 10_000.0) / t0.elapsed().as_secs_f64();
        assert!(r.iter().all(|x| x.status == Status::Ok));
        let udds = builtin_cycle("udds").unwrap();
        for v in vs.iter_mut() {
            v.config.maneuver = ManeuverKind::DriveCycle;
            v.config.cycle = Some(udds);
        }
        let steps = (udds.duration_s() / 1e-3).round();
        let t0 = Instant::now();
        let r = simulate_batch(&vs);
        let rate = n as f64 * steps / t0.elapsed().as_secs_f64();
        assert!(r.iter().all(|x| x.status == Status::Ok));
        println!(
            "{:<15} {:>8} {:>17.3e}   {:>29.3e}   {:>5.3}",
            pt.name(),
            n,
            rate,
            launch,
            rate / launch
        );
    }
}
