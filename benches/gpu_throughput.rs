//! GPU backend throughput against the CPU reference, in variant-steps per second.
//!
//! `cargo bench --bench gpu_throughput [-- --max N]`
//!
//! Launch maneuver (suv preset, parameters spread a little), dt = 1 ms. For each
//! variant count 10³…10⁶ (capped by `--max`, default 10⁵ on a software adapter,
//! 10⁶ otherwise) it times, end to end from `Variant`s to `VariantResult`s
//! (packing, upload, dispatches, readback), the GPU backend and the f64 CPU
//! reference on all cores. The CPU side is measured on at most 10⁴ variants and
//! scaled (its cost is linear in the count); what is skipped is printed.

use std::time::Instant;

use diffsweep::gpu::{GpuBackend, GpuOptions};
use diffsweep::reference::*;

fn variants(n: usize, duration_s: f64) -> Vec<Variant> {
    let base = preset("suv").expect("suv preset");
    (0..n)
        .map(|i| {
            let mut p = base;
            p.vehicle.mass_kg = 1900.0 + (i % 97) as f64 * 3.0;
            p.tire.cornering_stiffness_n_per_rad = 80000.0 + (i % 89) as f64 * 200.0;
            p.maneuver.duration_s = duration_s;
            Variant {
                params: p,
                config: Config::for_maneuver(ManeuverKind::Launch),
                options: RunOptions::default(),
            }
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let max_arg = args
        .iter()
        .position(|a| a == "--max")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse::<usize>().ok());
    let mut gpu = match GpuBackend::new(GpuOptions::default()) {
        Ok(g) => g,
        Err(e) => {
            println!("skipped: no GPU backend ({e})");
            return;
        }
    };
    let info = gpu.adapter().clone();
    println!("adapter: {info}");
    let max = max_arg.unwrap_or(if info.software { 100_000 } else { 1_000_000 });
    let duration = 1.0;
    let steps = (duration / 1e-3_f64).round() as u64;
    println!("variants  steps  gpu variant-steps/s  cpu variant-steps/s  gpu/cpu");
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        if n > max {
            println!("{n:>8}  skipped (above --max {max}; a software adapter would take minutes)");
            continue;
        }
        let vs = variants(n, duration);
        let t0 = Instant::now();
        let r = gpu.simulate(&vs);
        let gpu_s = t0.elapsed().as_secs_f64();
        assert!(r.iter().all(|x| x.status == Status::Ok));
        let cpu_n = n.min(10_000);
        let t0 = Instant::now();
        let rc = simulate_batch(&vs[..cpu_n]);
        let cpu_s = t0.elapsed().as_secs_f64() * n as f64 / cpu_n as f64;
        assert!(rc.iter().all(|x| x.status == Status::Ok));
        let work = (n as u64 * steps) as f64;
        println!(
            "{n:>8}  {steps:>5}  {:>19.3e}  {:>19.3e}  {:>7.2}{}",
            work / gpu_s,
            work / cpu_s,
            cpu_s / gpu_s,
            if cpu_n < n {
                "  (cpu scaled from 10^4)"
            } else {
                ""
            }
        );
    }
}
