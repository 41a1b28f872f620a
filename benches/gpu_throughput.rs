//! GPU backend throughput against the CPU reference, in variant-steps per second.
//!
//! `cargo bench --bench gpu_throughput [-- --max N] [--counts 1000,10000] [--peak-tflops P] [--budget-ms MS]`
//!
//! Launch maneuver (suv preset, parameters spread a little), dt = 1 ms, 1 s
//! (1000 steps). For each variant count 10³…10⁶ (capped by `--max`, default
//! 10⁶) it times, end to end from `Variant`s to `VariantResult`s
//! (packing, upload, dispatches, readback), the GPU backend and the f64 CPU
//! reference on all cores. The CPU side is measured on at most 10⁴ variants and
//! scaled (its cost is linear in the count); what is skipped is printed. On
//! a software adapter (lavapipe) the maneuver is cut so that a count runs at
//! most 10⁸ variant-steps (10⁶ variants: 100 steps), which changes nothing
//! per step and keeps the row to about a minute on two cores.
//!
//! Fraction of FP32 peak: the f32 operations of one variant-step are counted
//! by running the reference's generic model over an operation-counting f32
//! (`common/flops.rs`) on the same variant; achieved FLOP/s = that count ×
//! the device's variant-steps/s. The peak is `--peak-tflops`, else the
//! adapter's from a short table of data-sheet figures (FP32, non-tensor,
//! boost clock), else, for a software adapter, cores × FLOPs/cycle × clock
//! from /proc/cpuinfo. The per-variant bytes each dispatch moves (model
//! read, state and accumulator read and written) divided by the steps per
//! dispatch give the memory traffic per variant-step.

#[path = "common/args.rs"]
mod args;
#[path = "common/flops.rs"]
mod flops;
#[path = "common/variants.rs"]
mod variants;

use args::arg;
use variants::variants_with;

use std::time::Instant;

use diffsweep::gpu::{layout, GpuBackend, GpuOptions};
use diffsweep::reference::*;

/// `n` launches of `duration_s` on the default layout.
fn variants(n: usize, duration_s: f64) -> Vec<Variant> {
    variants_with(ManeuverKind::Launch, n, duration_s, Layout::default())
}

/// FP32 peak (non-tensor, TFLOP/s, an FMA counted as 2) of cards by name,
/// from the vendors' data sheets at boost clock.
fn datasheet_peak_tflops(name: &str) -> Option<f64> {
    let n = name.to_ascii_lowercase();
    let table: [(&[&str], f64); 6] = [
        (&["h100", "pcie"], 51.2),
        (&["h100", "nvl"], 60.0),
        (&["h100"], 66.9), // SXM5
        (&["h200"], 66.9),
        (&["a100"], 19.5),
        (&["l40s"], 91.6),
    ];
    table
        .iter()
        .find(|(keys, _)| keys.iter().all(|k| n.contains(k)))
        .map(|(_, p)| *p)
}

/// Peak FP32 of this machine's CPU as lavapipe uses it: cores × FLOPs per
/// cycle × clock, with two FMA ports of the vector width llvmpipe names in
/// the adapter ("256 bits": 8 lanes), else the widest the CPU flags allow.
fn cpu_peak_tflops(adapter_name: &str) -> Option<(f64, String)> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let mhz: f64 = info
        .lines()
        .find(|l| l.starts_with("cpu MHz"))?
        .split(':')
        .nth(1)?
        .trim()
        .parse()
        .ok()?;
    let flags = info.lines().find(|l| l.starts_with("flags"))?;
    let has = |f: &str| flags.split_whitespace().any(|x| x == f);
    let llvmpipe_bits = adapter_name
        .split(" bits")
        .next()
        .and_then(|h| h.rsplit([' ', ',', '(']).next())
        .and_then(|b| b.parse::<f64>().ok());
    let lanes = if let Some(bits) = llvmpipe_bits {
        bits / 32.0
    } else if has("avx512f") {
        16.0
    } else if has("avx2") && has("fma") {
        8.0
    } else {
        4.0
    };
    let per_cycle = lanes * 2.0 * 2.0; // 2 ports × FMA = 2 FLOPs
    let cores = std::thread::available_parallelism().ok()?.get() as f64;
    let peak = cores * per_cycle * mhz * 1e6 / 1e12;
    Some((
        peak,
        format!("{cores} cores × {per_cycle} FLOP/cycle × {mhz:.0} MHz, /proc/cpuinfo"),
    ))
}

/// f32 operations of one variant-step of the benchmark's first variant.
fn ops_per_step(v: &Variant) -> flops::Ops {
    flops::reset();
    let r = simulate::<flops::Counted>(&v.params, &v.config, &v.options);
    assert_eq!(r.status, Status::Ok);
    flops::counts().per(r.steps)
}

fn main() {
    let max_arg: Option<usize> = arg("--max");
    let peak_arg: Option<f64> = arg("--peak-tflops");
    let mut opts = GpuOptions::default();
    if let Some(ms) = arg::<u64>("--budget-ms") {
        opts.dispatch_budget = std::time::Duration::from_millis(ms);
        opts.software_dispatch_budget = opts.dispatch_budget;
    }
    let counts: Vec<usize> =
        arg::<String>("--counts").map_or(vec![1_000, 10_000, 100_000, 1_000_000], |s| {
            s.split(',')
                .filter_map(|x| x.trim().parse().ok())
                .filter(|&n| n > 0)
                .collect()
        });
    let mut gpu = match GpuBackend::new(opts) {
        Ok(g) => g,
        Err(e) => {
            println!("skipped: no GPU backend ({e})");
            return;
        }
    };
    let info = gpu.adapter().clone();
    println!("adapter: {info}");
    let max = max_arg.unwrap_or(1_000_000);
    let full_steps = 1000u64;
    let dt = 1e-3;
    let ops = ops_per_step(&variants(1, full_steps as f64 * dt)[0]);
    println!(
        "f32 operations per variant-step (counted on the reference): {:.0} FLOPs \
         ({:.0} add/sub, {:.0} mul, {:.0} div), {:.1} transcendental ({:.1} sqrt, \
         {:.1} sin/cos/tan, {:.1} atan, {:.1} exp/pow), {:.0} compare/abs/neg",
        ops.flops(),
        ops.add,
        ops.mul,
        ops.div,
        ops.transcendental(),
        ops.sqrt,
        ops.trig,
        ops.atan,
        ops.exp,
        ops.cmp
    );
    let (peak, peak_src) = match (peak_arg, datasheet_peak_tflops(&info.name)) {
        (Some(p), _) => (Some(p), "--peak-tflops".to_string()),
        (None, Some(p)) => (Some(p), format!("data sheet of {}", info.name)),
        (None, None) if info.software => match cpu_peak_tflops(&info.name) {
            Some((p, src)) => (Some(p), src),
            None => (None, String::new()),
        },
        _ => (None, String::new()),
    };
    match peak {
        Some(p) => println!("FP32 peak: {p:.3} TFLOP/s ({peak_src})"),
        None => println!("FP32 peak: unknown for this adapter (give --peak-tflops)"),
    }
    let dispatch_bytes = std::mem::size_of::<layout::Model>()
        + 2 * std::mem::size_of::<layout::State>()
        + 2 * std::mem::size_of::<layout::Accumulator>();
    println!(
        "bytes per variant and dispatch: model {} read, state {} and accumulator {} read and written = {dispatch_bytes}",
        std::mem::size_of::<layout::Model>(),
        std::mem::size_of::<layout::State>(),
        std::mem::size_of::<layout::Accumulator>()
    );
    println!("variants  steps  gpu variant-steps/s  cpu variant-steps/s  gpu/cpu");
    for n in counts {
        if n > max {
            println!("{n:>8}  skipped (above --max {max})");
            continue;
        }
        let steps = if info.software {
            full_steps.min(100_000_000 / n as u64)
        } else {
            full_steps
        };
        let vs = variants(n, steps as f64 * dt);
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
        let report = gpu.last_report().clone();
        let rate = work / gpu_s;
        println!(
            "{n:>8}  {steps:>5}  {:>19.3e}  {:>19.3e}  {:>7.2}{}",
            rate,
            work / cpu_s,
            cpu_s / gpu_s,
            if cpu_n < n {
                "  (cpu scaled from 10^4)"
            } else {
                ""
            }
        );
        // Dispatches per variant: each variant is in one chunk, and every
        // dispatch of its chunk reads its model and state (a finished
        // variant returns at once, which this over-counts a little).
        let dispatches_per_variant = report.dispatches as f64 / report.chunks.max(1) as f64;
        let bytes_per_step = dispatch_bytes as f64 * dispatches_per_variant / steps as f64;
        let gflops = rate * ops.flops() / 1e9;
        println!(
            "          {:.1} GFLOP/s{}, {:.2} G transcendental/s; {} dispatches ({:.0} per chunk, <= {} steps each, longest {:.1} ms): {:.1} B/variant-step = {:.2} GB/s",
            gflops,
            peak.map_or(String::new(), |p| format!(
                " = {:.2} % of FP32 peak",
                100.0 * gflops / (p * 1e3)
            )),
            rate * ops.transcendental() / 1e9,
            report.dispatches,
            dispatches_per_variant,
            report.max_steps_per_dispatch,
            report.longest_dispatch_us as f64 / 1e3,
            bytes_per_step,
            rate * bytes_per_step / 1e9,
        );
        println!(
            "          device alone (upload+compute) {:.3e} variant-steps/s; host prepare {:.3} s, upload+compute {:.3} s, readback {:.3} s, finish {:.3} s",
            work / (report.compute_us.max(1) as f64 / 1e6),
            report.prepare_us as f64 / 1e6,
            report.compute_us as f64 / 1e6,
            report.readback_us as f64 / 1e6,
            report.finish_us as f64 / 1e6,
        );
    }
}
