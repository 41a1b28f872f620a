//! The GPU backend against the reference: the real WGSL kernels on whatever
//! Vulkan adapter is present (CI: Mesa's lavapipe), device f32 against the
//! reference in f64.
//!
//! `agreement_on_random_variants`: 2400 seeded random variants covering every
//! maneuver but `drive_cycle` × road kind (patches included) × drive layout
//! (all five) × tire law × vertical model (each of the 640 combinations at
//! least 3 times), with open differentials, random vehicle, tire, driveline,
//! road and maneuver parameters, 1–3 s maneuvers at dt 0.5–2 ms, Newton
//! iterations 0–8, traction control on and off, plus long runs (up to 20 000
//! steps, about 75 dispatches) and a few invalid variants; and 160 drive-cycle
//! variants (`random_cycle_variant`) on four short user cycles built here
//! (20, 30, 45 and 60 s with pull-aways, cruising, braking and stops; the
//! 20 s and 30 s ones run twice in every 8th variant), from rest, at dt 1–2
//! ms, with random driver gains, brakes (torque, front share, regeneration
//! fade) and grade. The powertrain is drawn from a generator of its own: ideal
//! 30 %, electric 30 %, series hybrid 40 % (random battery: capacity,
//! voltage, resistance, power limits, coulombic efficiency, SOC near empty,
//! near full or between, accessory load, motor peak efficiency; engine and
//! genset with a thermostat band around the initial SOC, so that engines
//! crank, start and stop). The pack's mass is taken out of the drawn vehicle
//! mass, so that the total mass stays in the range of the ideal variants:
//! heavier vehicles expose two outliers of the vehicle dynamics that are not
//! the powertrain's (CHANGELOG.md). Drive-cycle variants run on left-right
//! symmetric roads (uniform or a transition, equal μ scales): the drive-cycle
//! driver does not steer, so on split μ or patches the vehicle yaws away under
//! braking and the lateral metrics of a 20–60 s run are ill-conditioned (the
//! f32 reference alone left the tolerance on 15 of 160 such variants, against
//! 5 on symmetric roads). Every powertrain but combustion appears at least 25
//! times with and without a drive cycle. `combustion_agreement_on_random_variants`
//! draws combustion for 20 % of the same set instead of hybrids (random
//! engine, gearbox shift speeds, time in gear and efficiency).
//! Every metric is compared with the tolerance of its row of the metric
//! table (`METRICS[m].tolerance`, read by [`tolerance`]):
//!
//!   |gpu − ref| ≤ atol + rtol·|ref|.
//!
//! Why these tolerances. The device computes in f32 (unit roundoff 6e-8) with
//! transcendental functions less accurate than Rust's (lavapipe's `atan` is
//! off by up to ~3e-6 absolute, `exp` by ~5e-7 relative), and its compiler may
//! fuse multiply-adds. Over 10³–10⁴ steps these errors accumulate in the
//! integrated states to ~1e-5 relative in a well-conditioned run, so a
//! relative tolerance of 2e-3 leaves a wide margin for the f32 arithmetic and
//! stays far below what a wrong equation, a wrong branch or a lost step
//! produces (percent-level and more; see `a_wrong_step_count_is_caught`). The
//! absolute parts cover quantities that pass through zero, in the metric's own
//! unit: a fraction of the smallest physically meaningful value (1 mm of path,
//! 1 mm/s, 0.01 m/s², a few N, …). Time metrics built on thresholds
//! (time_to_speed, time above the grip threshold, lift-off time) may shift by
//! a few steps when the signal grazes the threshold: their absolute tolerance
//! is 3 steps (dt·3) plus 2 % of the time. Flags (spin_out, lift_off) must be
//! equal. Positions are integrated sums of ~10⁴ f32 increments: their absolute
//! part grows with the distance travelled (1e-4·distance), as the f32 spacing
//! of the position itself does.
//!
//! Energy metrics (kWh): 10 J (as motor_work_j: 2.8e-6 kWh) plus 2e-3
//! relative: the step's energy flows (gear loss, tire slip, rolling, drag,
//! grade, brakes) and the powertrain's (battery terminal energy and I²R loss,
//! regeneration, motor loss, generator), integrated with Kahan compensation
//! like the other integrals. The brake energy is exactly 0 on both sides
//! without a drive cycle (no brake demand). SOC (final and minimum): 1e-6
//! plus 2e-3 relative. Fuel mass: 1 mg plus 2e-3 relative. The per-100-km
//! figures (electric kWh, fuel L): 1e-3 plus the absolute tolerance of the
//! integral they are made of per distance travelled (100·10 J/km,
//! 100·(1 mg / 0.745 kg/L)/km — the test keeps the default fuel density), so a
//! run of a few metres is held to what its energy or fuel is held to. RMS
//! speed error: 1e-3 km/h plus 2e-3 relative. Engine-on time: the time rule
//! (3·dt + 2 %); engine starts: exact. A metric the reference gives as NaN
//! (battery metrics without a battery, generator and starts but for the
//! series hybrid, fuel and engine-on time without an engine, the RMS speed
//! error without a drive cycle) must be NaN on the device: a finite value
//! against a NaN, either way round, is out of tolerance.
//!
//! At least 99.5 % of the variants must agree on every metric; every other one
//! must have the same status and be shown chaotic: the reference itself, run
//! in f32 or in f64 with the mass perturbed by 1e-6, moves the same metric out
//! of tolerance — the difference is what f32 rounding does to this variant,
//! not a shader bug. On failure the worst variants (parameters and both metric
//! sets) are written to `<target>/tmp/gpu_agreement/worst_variants.txt`
//! (`worst_variants_coupled.txt` for the coupled test; the summaries go to
//! `summary.txt` and `summary_coupled.txt`, so the two tests, which run in
//! parallel, do not overwrite each other's).
//!
//! `coupling_agreement_on_random_variants` (docs/gpu.md, "Tolerances and
//! agreement") runs the same variants with a differential kind drawn at every
//! place (a third all open; every kind at every place at least 50 times;
//! random viscous C and n, torque bias ratio, clutch preload and ramp, active
//! gain, lag and limit, drawn from a generator of their own so the rest of
//! each variant is unchanged) on the device, under the same criteria; its
//! variants with a coupling element have the ideal powertrain and its
//! drive-cycle variants (all open) are left out, so that it measures the
//! coupled driveline alone. `coupled_powertrain_agreement_on_random_variants`
//! keeps the drawn powertrains on the coupled variants and the drive-cycle
//! variants.
//!
//! In CI (`CI` set) a missing adapter fails the test; locally it is skipped
//! with a loud message.

// Metric loops index several parallel arrays by the METRICS position.
#![allow(clippy::needless_range_loop)]

use std::fmt::Write as _;
use std::path::PathBuf;

mod agreement_sets;

use agreement_sets::*;
use diffsweep::gpu::{FaultInjection, GpuBackend, GpuOptions, RunReport};
use diffsweep::reference::{
    simulate, simulate_batch, DiffKind, Drive, ManeuverKind, Metric, Params, Powertrain, RoadSpec,
    Status, Surface, Variant, VariantResult, METRICS, N_METRICS,
};

// ---------------------------------------------------------------- helpers

fn backend(opts: GpuOptions) -> Option<GpuBackend> {
    match GpuBackend::new(opts) {
        Ok(b) => {
            eprintln!("GPU adapter: {}", b.adapter());
            Some(b)
        }
        Err(e) => {
            if std::env::var_os("CI").is_some() {
                panic!(
                    "CI is set, so the GPU tests must run, but the GPU backend is unavailable: {e}"
                );
            }
            eprintln!(
                "\n**************** SKIPPED: no GPU backend ({e}) ****************\n\
                 install Mesa's lavapipe: apt-get install -y mesa-vulkan-drivers libvulkan1\n"
            );
            None
        }
    }
}

/// One run of `variants` on a fresh backend built with `opts` (None where no
/// GPU backend is available, as `backend`).
struct DeviceRun {
    got: Vec<VariantResult>,
    report: RunReport,
    warnings: Vec<String>,
}

fn run_on_device(opts: GpuOptions, variants: &[Variant]) -> Option<DeviceRun> {
    let mut gpu = backend(opts)?;
    let got = gpu.simulate(variants);
    let report = gpu.last_report().clone();
    let warnings = gpu.take_warnings();
    Some(DeviceRun {
        got,
        report,
        warnings,
    })
}

/// Asserts that every one of `n` variants ran on the device, with no fallback,
/// invalid variant or warning.
fn assert_wholly_on_device(run: &DeviceRun, n: usize) {
    let r = &run.report;
    assert_eq!((r.on_gpu, r.on_cpu), (n, 0), "{r:?}");
    assert_eq!((r.fallback, r.invalid), (0, 0), "{r:?}");
    assert!(run.warnings.is_empty(), "{:?}", run.warnings);
}

/// Quiet options of the device-loss tests: chunks of 100, the device lost after two.
fn losing_device(no_fresh_device: bool) -> GpuOptions {
    GpuOptions {
        max_chunk: 100,
        fault: FaultInjection {
            lose_device_after_chunks: Some(2),
            no_fresh_device,
        },
        ..quiet()
    }
}

/// Default options without warnings printed (the tests read them).
fn quiet() -> GpuOptions {
    GpuOptions {
        print_warnings: false,
        ..GpuOptions::default()
    }
}

fn evidence_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gpu_agreement");
    std::fs::create_dir_all(&d).expect("create the evidence directory");
    d
}

fn describe(
    i: usize,
    v: &Variant,
    gpu: &VariantResult,
    cpu: &VariantResult,
    bad: &[(usize, f64)],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "=== variant {i}: {:?} gpu / {:?} reference",
        gpu.status, cpu.status
    );
    let _ = writeln!(s, "config: {:?}", v.config);
    let _ = writeln!(s, "params: {:?}", v.params);
    let _ = writeln!(
        s,
        "messages: gpu {:?} / reference {:?}",
        gpu.message, cpu.message
    );
    let _ = writeln!(
        s,
        "{:<30} {:>16} {:>16} {:>10}",
        "metric", "gpu (f32)", "reference (f64)", "err/tol"
    );
    for m in 0..N_METRICS {
        let ratio = bad
            .iter()
            .find(|b| b.0 == m)
            .map(|b| format!("{:.2}", b.1))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{:<30} {:>16.8e} {:>16.8e} {:>10}",
            METRICS[m].name, gpu.metrics[m], cpu.metrics[m], ratio
        );
    }
    s
}

// ---------------------------------------------------------------- the tests

/// Every differential kind at every place, where the place exists (the
/// center element only with a center: awd, front_primary, rear_primary),
/// each at least 50 times.
fn coverage_of_places(variants: &[Variant]) {
    let mut per_place = std::collections::BTreeMap::new();
    for v in variants {
        let l = &v.config.layout;
        let has_center = !matches!(l.drive, Drive::Fwd | Drive::Rwd);
        *per_place.entry(("front", l.front.name())).or_insert(0usize) += 1;
        *per_place.entry(("rear", l.rear.name())).or_insert(0usize) += 1;
        if has_center {
            *per_place
                .entry(("center", l.center.name()))
                .or_insert(0usize) += 1;
        }
    }
    assert_eq!(per_place.len(), 3 * DiffKind::ALL.len(), "{per_place:?}");
    assert!(per_place.values().all(|&n| n >= 50), "{per_place:?}");
}

#[test]
fn agreement_on_random_variants() {
    check_agreement(false, false);
}

/// The same set with the combustion powertrain drawn for a fifth of the
/// variants: 2561/2562 (docs/gpu.md, "Tolerances and agreement").
#[test]
fn combustion_agreement_on_random_variants() {
    check_agreement(false, true);
}

/// A coupling element together with a battery or engine powertrain or a
/// drive cycle on the device: 2559/2562 (99.883 %), 3 outliers, all chaotic
/// (docs/gpu.md, "Tolerances and agreement").
#[test]
fn coupled_powertrain_agreement_on_random_variants() {
    check_agreement_with(true, false, true);
}

/// The same with every differential kind at every place on the device, the
/// coupled layouts with the ideal powertrain (docs/gpu.md, "Tolerances and
/// agreement").
#[test]
fn coupling_agreement_on_random_variants() {
    check_agreement(true, false);
}

/// The perturbations of the chaos probe: 1e-6 (the scale of f32 rounding) of
/// parameters every variant uses, and one Newton iteration more or fewer (a
/// metric that depends on how far the stiff wheel solve is iterated is
/// ill-conditioned numerically, whatever the arithmetic).
fn gpu_perturbations(p: &Params) -> Vec<Params> {
    let mut out = perturbed(p, 1e-6);
    for step in [1.0, -1.0] {
        let mut q = *p;
        q.sim.newton_iterations = (q.sim.newton_iterations + step).clamp(0.0, 8.0);
        out.push(q);
    }
    out
}

fn check_agreement(couplings: bool, combustion: bool) {
    check_agreement_with(couplings, combustion, false)
}

fn check_agreement_with(couplings: bool, combustion: bool, coupled_powertrains: bool) {
    let Some(mut gpu) = backend(GpuOptions::default()) else {
        return;
    };
    let mut variants = compliant_agreement_set(couplings, combustion);
    if couplings && !coupled_powertrains {
        // The coupling elements' test: the drive-cycle variants (open
        // layouts, the subject of the open test) are left out.
        variants.truncate(variants.len() - N_CYCLE_VARIANTS);
        coupled_to_ideal(&mut variants);
    }
    let n = variants.len();
    let t0 = std::time::Instant::now();
    let on_gpu = gpu.simulate(&variants);
    let gpu_time = t0.elapsed();
    let report = gpu.last_report().clone();
    let t0 = std::time::Instant::now();
    let reference = simulate_batch(&variants);
    let cpu_time = t0.elapsed();
    assert_eq!(on_gpu.len(), n);
    assert_eq!(
        report.fallback, 0,
        "no variant may fall back to the CPU here: {report:?}"
    );
    assert_eq!(report.invalid, 3);
    assert_eq!(report.on_gpu, n - 3);
    assert!(
        report.dispatches >= 70,
        "the long variants must cross many dispatches: {report:?}"
    );

    // Coverage of the discrete choices.
    let mut seen = std::collections::BTreeSet::new();
    for v in variants
        .iter()
        .filter(|v| v.config.maneuver != ManeuverKind::DriveCycle)
    {
        seen.insert((
            v.config.maneuver.name(),
            v.config.road.kind().name(),
            v.config.layout.drive.name(),
            v.config.tire_model.name(),
            v.config.vertical.name(),
        ));
    }
    assert_eq!(
        seen.len(),
        gpu_maneuvers().len() * 4 * Drive::ALL.len() * 2 * 2,
        "every combination is covered"
    );
    if couplings {
        coverage_of_places(&variants);
    }
    // Each powertrain, with and without a drive cycle (the coupled test has
    // neither: its variants with a coupling element have the ideal powertrain).
    for pt in Powertrain::ALL
        .iter()
        .filter(|_| !couplings || coupled_powertrains)
        .map(|p| p.0)
        .filter(|p| combustion || *p != Powertrain::Combustion)
    {
        for cycle in [false, true] {
            let count = variants
                .iter()
                .filter(|v| {
                    v.config.powertrain == pt
                        && (v.config.maneuver == ManeuverKind::DriveCycle) == cycle
                })
                .count();
            assert!(count >= 25, "{pt} (drive cycle {cycle}): {count} variants");
        }
    }

    let mut within = 0usize;
    let mut statuses = [0usize; 4];
    let mut worst_ratio = [0.0f64; N_METRICS];
    let mut worst_rel = [0.0f64; N_METRICS];
    let mut outliers = Vec::new();
    let mut status_mismatch = Vec::new();
    for i in 0..n {
        let (g, r) = (&on_gpu[i], &reference[i]);
        statuses[match r.status {
            Status::Ok => 0,
            Status::Diverged => 1,
            Status::Invalid => 2,
            Status::Implausible => 3,
        }] += 1;
        if g.status != r.status {
            status_mismatch.push(i);
            continue;
        }
        if r.status == Status::Invalid {
            assert_eq!(g.message, r.message, "variant {i}: same rejection message");
            within += 1;
            continue;
        }
        if r.status == Status::Diverged {
            within += 1;
            continue;
        }
        assert_eq!(g.steps, r.steps, "variant {i}: steps");
        let dt = variants[i].params.sim.dt_s;
        for m in 0..N_METRICS {
            let (a, b) = (g.metrics[m], r.metrics[m]);
            if a.is_finite() && b.is_finite() {
                let (atol, rtol) = f32_tolerance(m, dt, &r.metrics);
                let tol = atol + rtol * b.abs();
                if tol > 0.0 {
                    worst_ratio[m] = worst_ratio[m].max((a - b).abs() / tol);
                }
                if b.abs() > 1e-6 {
                    worst_rel[m] = worst_rel[m].max((a - b).abs() / b.abs());
                }
            }
        }
        let bad = out_of_f32_tolerance(g, r, dt);
        if bad.is_empty() {
            within += 1;
        } else {
            outliers.push((i, bad));
        }
    }

    // The outliers must be chaotic: the reference itself moves the same
    // metrics out of tolerance under f32 arithmetic or a 1e-6 perturbation.
    let mut unexplained = Vec::new();
    for (i, bad) in &outliers {
        let v = &variants[*i];
        let r = &reference[*i];
        let dt = v.params.sim.dt_s;
        let r32 = simulate::<f32>(&v.params, &v.config, &v.options);
        let mut sensitive: Vec<usize> = out_of_f32_tolerance(&r32, r, dt)
            .into_iter()
            .map(|b| b.0)
            .collect();
        let mut status_equal = r32.status == r.status;
        // Perturbations of 1e-6 (the scale of f32 rounding) of parameters that
        // every variant uses: a metric they move out of tolerance is
        // ill-conditioned at this variant.
        for pert in gpu_perturbations(&v.params) {
            let rp = simulate::<f64>(&pert, &v.config, &v.options);
            status_equal = status_equal && rp.status == r.status;
            sensitive.extend(out_of_f32_tolerance(&rp, r, dt).into_iter().map(|b| b.0));
        }
        if !(status_equal && bad.iter().all(|b| sensitive.contains(&b.0))) {
            unexplained.push(*i);
        }
    }

    let fraction = within as f64 / n as f64;
    let mut summary = String::new();
    let _ = writeln!(
        summary,
        "GPU agreement: {within}/{n} variants within tolerance ({:.3} %); {} chaotic outliers, {} unexplained, {} status mismatches",
        100.0 * fraction,
        outliers.len() - unexplained.len(),
        unexplained.len(),
        status_mismatch.len()
    );
    let _ = writeln!(
        summary,
        "statuses (reference): ok {}, diverged {}, invalid {}, implausible {}; GPU {:.2} s ({} chunks, {} dispatches, ≤ {} steps/dispatch, longest {} ms), CPU reference f64 {:.2} s",
        statuses[0], statuses[1], statuses[2], statuses[3],
        gpu_time.as_secs_f64(), report.chunks, report.dispatches, report.max_steps_per_dispatch,
        report.longest_dispatch_us / 1000, cpu_time.as_secs_f64()
    );
    let _ = writeln!(
        summary,
        "{:<30} {:>14} {:>14}",
        "metric", "worst rel err", "worst err/tol"
    );
    for m in 0..N_METRICS {
        let _ = writeln!(
            summary,
            "{:<30} {:>14.3e} {:>14.3}",
            METRICS[m].name, worst_rel[m], worst_ratio[m]
        );
    }
    for (i, bad) in &outliers {
        let names: Vec<String> = bad
            .iter()
            .map(|(m, r)| format!("{} ({r:.1}×tol)", METRICS[*m].name))
            .collect();
        let _ = writeln!(
            summary,
            "outlier {i} ({}, {}, {}, {}): {}{}",
            variants[*i].config.powertrain,
            variants[*i].config.maneuver,
            variants[*i].config.road.kind(),
            variants[*i].config.layout.drive,
            names.join(", "),
            if unexplained.contains(i) {
                "  <-- NOT CHAOTIC"
            } else {
                "  (chaotic)"
            }
        );
    }
    println!("{summary}");
    let dir = evidence_dir();
    let tag = match (couplings, coupled_powertrains, combustion) {
        (true, true, _) => "_coupled_powertrains",
        (true, false, _) => "_coupled",
        (false, _, true) => "_combustion",
        _ => "",
    };
    std::fs::write(dir.join(format!("summary{tag}.txt")), &summary).expect("write the summary");

    let failed = fraction < 0.995 || !unexplained.is_empty() || !status_mismatch.is_empty();
    let worst_path = dir.join(format!("worst_variants{tag}.txt"));
    if failed {
        let mut ranked: Vec<(usize, f64)> = outliers
            .iter()
            .map(|(i, bad)| (*i, bad.iter().map(|b| b.1).fold(0.0, f64::max)))
            .collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut text = summary.clone();
        for &i in &status_mismatch {
            text.push_str(&describe(i, &variants[i], &on_gpu[i], &reference[i], &[]));
        }
        for (i, _) in ranked.iter().take(20) {
            let bad = &outliers.iter().find(|o| o.0 == *i).expect("outlier").1;
            text.push_str(&describe(
                *i,
                &variants[*i],
                &on_gpu[*i],
                &reference[*i],
                bad,
            ));
        }
        std::fs::write(&worst_path, text).expect("write the worst variants");
        panic!(
            "GPU and reference disagree beyond tolerance; worst variants written to {}\n{summary}",
            worst_path.display()
        );
    } else {
        let _ = std::fs::remove_file(&worst_path);
    }
}

/// The agreement test would see a lost step or a loop cut short: one step
/// fewer on the device (the same variants run for duration − dt) moves the
/// metrics of most variants out of tolerance.
#[test]
fn a_wrong_step_count_is_caught() {
    let Some(mut gpu) = backend(GpuOptions::default()) else {
        return;
    };
    let mut rng = Rng(SEED ^ 1);
    let variants: Vec<Variant> = (0..200).map(|i| random_variant(&mut rng, i)).collect();
    let reference = simulate_batch(&variants);
    let short: Vec<Variant> = variants
        .iter()
        .map(|v| {
            let mut v = v.clone();
            v.params.maneuver.duration_s -= 20.0 * v.params.sim.dt_s;
            v
        })
        .collect();
    let on_gpu = gpu.simulate(&short);
    let caught = (0..variants.len())
        .filter(|&i| {
            reference[i].status == Status::Ok
                && !out_of_f32_tolerance(&on_gpu[i], &reference[i], variants[i].params.sim.dt_s)
                    .is_empty()
        })
        .count();
    let ok = reference.iter().filter(|r| r.status == Status::Ok).count();
    assert!(
        caught as f64 > 0.9 * ok as f64,
        "20 steps missing went unseen in {} of {ok} variants",
        ok - caught
    );
}

/// Splitting the steps across dispatches is exact: the state round-trips
/// through storage buffers bit for bit, so 7 steps per dispatch and the
/// default give identical results, and so do small and large chunks.
#[test]
fn dispatch_and_chunk_sizes_do_not_change_results() {
    let Some(mut gpu) = backend(GpuOptions::default()) else {
        return;
    };
    let mut rng = Rng(SEED ^ 2);
    let mut variants: Vec<Variant> = (0..300).map(|i| random_variant(&mut rng, i)).collect();
    // Drive cycles, two different ones, spread over the chunks: each chunk
    // carries its own cycle table.
    let other = diffsweep::reference::cycle::intern(
        diffsweep::reference::DriveCycle::parse_csv(
            "short_b",
            "time_s,speed_mps\n0,0\n1.5,4\n2.5,4\n4,0\n",
        )
        .expect("cycle"),
    );
    let cycles = [short_cycle(), other];
    for k in (0..300).step_by(23) {
        let v = &mut variants[k];
        v.config.maneuver = ManeuverKind::DriveCycle;
        v.config.speed_control = ManeuverKind::DriveCycle.default_speed_control();
        v.config.cycle = Some(cycles[(k / 23) % 2]);
        v.params.maneuver.initial_speed_mps = 0.0;
        v.params.sim.dt_s = 0.002;
    }
    let a = gpu.simulate(&variants);
    let Some(mut small) = backend(GpuOptions {
        max_chunk: 64,
        max_steps_per_dispatch: 7,
        ..GpuOptions::default()
    }) else {
        return;
    };
    let b = small.simulate(&variants);
    assert!(small.last_report().chunks >= 5);
    assert_identical(&a, &b, "chunked");
}

fn assert_identical(a: &[VariantResult], b: &[VariantResult], what: &str) {
    assert_eq!(a.len(), b.len());
    for i in 0..a.len() {
        assert_eq!(a[i].status, b[i].status, "{what}: variant {i}");
        assert_eq!(a[i].steps, b[i].steps, "{what}: variant {i}");
        let pairs = a[i].metrics.iter().zip(&b[i].metrics);
        for (def, (x, y)) in METRICS.iter().zip(pairs) {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{what}: variant {i} metric {}",
                def.name
            );
        }
    }
}

/// 500 random variants (from `SEED ^ salt`), their run on an undisturbed
/// device in chunks of 100 (the other options from `base`) and their run on
/// a device lost after two chunks ([`losing_device`]); None without a device.
fn device_loss_runs(
    salt: u64,
    base: GpuOptions,
    no_fresh_device: bool,
) -> Option<(Vec<Variant>, DeviceRun, DeviceRun)> {
    let mut rng = Rng(SEED ^ salt);
    let variants: Vec<Variant> = (0..500).map(|i| random_variant(&mut rng, i)).collect();
    let clean_opts = GpuOptions {
        max_chunk: 100,
        ..base
    };
    let clean = run_on_device(clean_opts, &variants)?;
    let lossy = run_on_device(losing_device(no_fresh_device), &variants)?;
    Some((variants, clean, lossy))
}

/// Assert that one of `run`'s warnings mentions `needle`; `what` says why.
fn assert_warned(run: &DeviceRun, needle: &str, what: &str) {
    assert!(
        run.warnings.iter().any(|w| w.contains(needle)),
        "{what}: {:?}",
        run.warnings
    );
}

/// A device lost in the middle of a sweep: the finished chunks are kept, the
/// rest runs on a fresh device; nothing is lost or duplicated, and the results
/// are those of an undisturbed run.
#[test]
fn device_loss_mid_sweep_reruns_the_rest_on_a_fresh_device() {
    let Some((_, clean, lossy)) = device_loss_runs(3, GpuOptions::default(), false) else {
        return;
    };
    let report = &lossy.report;
    assert_eq!(report.device_resets, 1, "{report:?}");
    assert_eq!(report.on_gpu, 500, "{report:?}");
    assert_eq!(report.fallback, 0, "{report:?}");
    assert_warned(&lossy, "GPU failed", "the loss must be reported");
    assert_identical(&lossy.got, &clean.got, "after a device loss");
}

/// When no fresh device can be had, the rest falls back to the CPU reference
/// (f64), with a warning; the finished GPU chunks are kept as they were.
#[test]
fn device_loss_without_a_fresh_device_falls_back_to_the_cpu() {
    let Some((variants, clean, lossy)) = device_loss_runs(4, quiet(), true) else {
        return;
    };
    let expected_cpu = simulate_batch(&variants);
    let (got, report) = (&lossy.got, &lossy.report);
    assert_eq!(report.on_gpu, 200, "{report:?}");
    assert_eq!(report.fallback, 300, "{report:?}");
    assert_eq!(report.on_cpu, 300, "{report:?}");
    assert_warned(&lossy, "CPU reference", "the fallback must be reported");
    assert_identical(&got[..200], &clean.got[..200], "finished GPU chunks");
    assert_identical(&got[200..], &expected_cpu[200..], "CPU fallback");
    // CPU results are the reference's, messages included.
    for i in 200..500 {
        assert_eq!(got[i].message, expected_cpu[i].message, "variant {i}");
    }
}

/// Every differential kind at every place runs on the device, whatever the
/// powertrain, within the coupled layouts' loop budget.
#[test]
fn coupling_kinds_run_on_the_device() {
    let mut rng = Rng(SEED ^ 6);
    let mut variants: Vec<Variant> = (0..18).map(|i| random_variant(&mut rng, i)).collect();
    let kinds: Vec<DiffKind> = DiffKind::ALL.iter().map(|k| k.0).collect();
    for (k, v) in variants.iter_mut().enumerate() {
        let kind = kinds[k % kinds.len()];
        let l = &mut v.config.layout;
        match k / kinds.len() {
            0 => l.front = kind,
            1 => l.center = kind,
            _ => l.rear = kind,
        }
        l.drive = Drive::Awd;
    }
    // The drawn powertrains are kept: a coupled layout runs on the device
    // with a battery or engine too.
    let coupled_with_powertrain = variants
        .iter()
        .filter(|v| has_coupling(&v.config.layout) && v.config.powertrain != Powertrain::Ideal)
        .count();
    assert!(coupled_with_powertrain >= 5, "{coupled_with_powertrain}");
    let with_coupling = variants
        .iter()
        .filter(|v| has_coupling(&v.config.layout))
        .count();
    assert_eq!(with_coupling, 15);

    let Some(run) = run_on_device(quiet(), &variants) else {
        return;
    };
    assert_wholly_on_device(&run, variants.len());
    assert!(run.got.iter().all(|r| r.status == Status::Ok));
    let max_steps = run.report.max_steps_per_dispatch;
    assert!(max_steps <= diffsweep::gpu::MAX_STEPS_PER_DISPATCH_COUPLED);
}

/// A short drive cycle (3 s: pull away, cruise, brake to a stop) for the
/// routing test, so its CPU runs stay quick.
fn short_cycle() -> &'static diffsweep::reference::DriveCycle {
    let csv = "time_s,speed_mps\n0,0\n1,3\n2,4\n2.6,1\n3,0\n";
    diffsweep::reference::cycle::intern(
        diffsweep::reference::DriveCycle::parse_csv("short", csv).expect("short cycle"),
    )
}

/// Every powertrain runs on the device, with and without a drive cycle. On
/// the device the reference's NaN metrics are NaN, and the brake energy is 0
/// without a drive cycle.
#[test]
fn powertrains_and_drive_cycles_on_the_device() {
    let mut rng = Rng(SEED ^ 7);
    let powertrains: Vec<Powertrain> = Powertrain::ALL.iter().map(|p| p.0).collect();
    assert_eq!(powertrains.len(), 4);
    let cycle = short_cycle();
    let mut variants: Vec<Variant> = Vec::new();
    for k in 0..16 {
        let mut v = random_variant(&mut rng, k);
        v.config.powertrain = powertrains[k % 4];
        if (k / 4) % 2 == 1 {
            v.config.maneuver = ManeuverKind::DriveCycle;
            v.config.speed_control = ManeuverKind::DriveCycle.default_speed_control();
            v.config.cycle = Some(cycle);
            v.config.road = RoadSpec::Uniform {
                surface: Surface::Dry,
            };
        }
        variants.push(v);
    }
    let n_combustion = variants
        .iter()
        .filter(|v| v.config.powertrain == Powertrain::Combustion)
        .count();
    assert_eq!(n_combustion, 4);
    let want = simulate_batch(&variants);
    assert!(
        // Rolling starts on a cycle that starts at rest are `implausible`
        // (the cycle is not tracked), but run to the end all the same.
        want.iter()
            .all(|r| matches!(r.status, Status::Ok | Status::Implausible)),
        "every variant of this test must be valid and run: {:?}",
        want.iter().map(|r| &r.message).collect::<Vec<_>>()
    );

    let Some(run) = run_on_device(quiet(), &variants) else {
        return;
    };
    assert_wholly_on_device(&run, variants.len());
    let got = &run.got;
    for (i, v) in variants.iter().enumerate() {
        assert_eq!(got[i].status, want[i].status, "variant {i}");
        for m in 0..N_METRICS {
            assert_eq!(
                got[i].metrics[m].is_nan(),
                want[i].metrics[m].is_nan(),
                "variant {i} ({}) metric {}: NaN on one side only",
                v.config.powertrain,
                METRICS[m].name
            );
        }
        if v.config.maneuver != ManeuverKind::DriveCycle {
            assert_eq!(got[i].get(Metric::BrakeEnergy), 0.0, "variant {i}");
            assert_eq!(want[i].get(Metric::BrakeEnergy), 0.0, "variant {i}");
        }
    }
}

/// Invalid parameters never reach the device; a variant asking for a trace
/// runs on the CPU reference (traces are CPU-only) and gets its trace.
#[test]
fn invalid_and_traced_variants() {
    let Some(mut gpu) = backend(quiet()) else {
        return;
    };
    let mut rng = Rng(SEED ^ 5);
    let mut variants: Vec<Variant> = (0..6).map(|i| random_variant(&mut rng, i)).collect();
    variants[1].params.sim.dt_s = 1.0; // out of range
    variants[3].options.trace_decimation = Some(10);
    let got = gpu.simulate(&variants);
    let report = gpu.last_report().clone();
    assert_eq!(report.invalid, 1);
    assert_eq!(report.on_cpu, 1);
    assert_eq!(report.on_gpu, 4);
    let want1 = simulate::<f64>(
        &variants[1].params,
        &variants[1].config,
        &variants[1].options,
    );
    assert_eq!(got[1].status, Status::Invalid);
    assert_eq!(got[1].message, want1.message);
    assert_eq!(got[1].steps, 0);
    let want3 = simulate::<f64>(
        &variants[3].params,
        &variants[3].config,
        &variants[3].options,
    );
    assert_identical(&got[3..4], std::slice::from_ref(&want3), "traced variant");
    let (a, b) = (
        got[3].trace.as_ref().expect("trace"),
        want3.trace.as_ref().expect("trace"),
    );
    assert_eq!(a.decimation, b.decimation);
    assert!(
        a.data
            .iter()
            .zip(&b.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
            && a.data.len() == b.data.len()
    );
    assert!(gpu.take_warnings().iter().any(|w| w.contains("trace")));
}

// ------------------------------------------------ user component tables

/// User tables for variant `i` (reference/src/maps.rs): a motor map of its
/// own shape (absolute N·m × rad/s for even i, fractions with relative
/// values for odd i), an engine fuel map (fuel flow in kg/s, or relative BSFC
/// on fraction axes) and a SOC table (absolute or relative OCV and R).
fn user_tables(i: usize) -> diffsweep::reference::maps::ComponentMaps {
    use diffsweep::reference::maps::*;
    let even = i.is_multiple_of(2);
    let shape = |rows: usize, cols: usize, lo: f64, hi: f64| -> Vec<f64> {
        (0..rows * cols)
            .map(|k| {
                let (r, c) = (
                    (k / cols) as f64 / (rows - 1) as f64,
                    (k % cols) as f64 / (cols - 1) as f64,
                );
                lo + (hi - lo) * (1.0 - (r - 0.5).powi(2) - (c - 0.4).powi(2)).clamp(0.0, 1.0)
            })
            .collect()
    };
    // Relative values go with fraction axes, absolute ones with N·m and rad/s.
    let map2 = |torque: Vec<f64>, speed: Vec<f64>, (lo, hi): (f64, f64), value: MapValue| {
        let values = shape(torque.len(), speed.len(), lo, hi);
        let relative = value.is_relative();
        Map2 {
            torque,
            torque_relative: relative,
            speed,
            speed_relative: relative,
            values,
            value,
            origin: format!("gpu-test {value:?}"),
        }
    };
    let motor = if even {
        let torque = vec![0.0, 40.0, 120.0, 300.0, 600.0, 1200.0];
        let speed = vec![0.0, 50.0, 150.0, 400.0, 800.0, 1200.0, 2000.0];
        map2(torque, speed, (0.55, 0.96), MapValue::Efficiency)
    } else {
        let speed = (0..12).map(|k| 0.01 + 0.09 * k as f64).collect();
        map2(
            vec![0.02, 0.2, 0.5, 1.0],
            speed,
            (0.6, 1.0),
            MapValue::EfficiencyRelative,
        )
    };
    let fuel = if even {
        let torque = vec![0.0, 50.0, 150.0, 300.0];
        map2(
            torque,
            vec![50.0, 200.0, 400.0, 700.0],
            (0.2e-3, 9e-3),
            MapValue::FuelFlow,
        )
    } else {
        let torque = vec![0.05, 0.3, 0.6, 1.0];
        map2(
            torque,
            vec![0.1, 0.5, 0.9, 1.4],
            (2.0, 1.0),
            MapValue::BsfcRelative,
        )
    };
    let soc = SocTable {
        soc: vec![0.0, 0.15, 0.5, 0.85, 1.0],
        ocv: Some(if even {
            vec![300.0, 345.0, 365.0, 385.0, 410.0]
        } else {
            vec![0.8, 0.93, 0.99, 1.05, 1.12]
        }),
        ocv_relative: !even,
        resistance: Some(if even {
            vec![0.12, 0.08, 0.06, 0.07, 0.09]
        } else {
            vec![2.0, 1.3, 1.0, 1.1, 1.5]
        }),
        resistance_relative: !even,
        origin: "gpu-test soc".into(),
    };
    ComponentMaps {
        motor: Some(intern_map(motor)),
        fuel: Some(intern_map(fuel)),
        battery: Some(intern_soc_table(soc)),
    }
}

/// Drive-cycle variants with user tables (all three tables, both unit
/// kinds, electric, series-hybrid and combustion) agree with the f64 reference
/// within the metric table's tolerances, like the built-in shapes; a
/// metric out of tolerance must be one the f32 reference moves out too
/// (ill-conditioned, not a table bug). A table with an axis longer than the
/// device takes is refused by `--backend gpu`'s run.
#[test]
fn user_tables_agree_with_the_reference() {
    let Some(mut gpu) = backend(quiet()) else {
        return;
    };
    let mut rng = Rng(SEED ^ 18);
    // Each powertrain with tables 8 times (the random draw's other
    // parameters kept; 24 variants keep the test to a few minutes on lavapipe).
    let kinds = [
        Powertrain::Electric,
        Powertrain::SeriesHybrid,
        Powertrain::Combustion,
    ];
    let mut variants: Vec<Variant> = (0..24)
        .map(|i| {
            let mut v = random_cycle_variant(&mut rng, i, i % 3 == 2);
            v.config.powertrain = kinds[i % 3];
            v.params.maps = user_tables(i);
            v
        })
        .collect();
    let got = gpu.simulate(&variants);
    assert_eq!(
        gpu.last_report().on_gpu,
        variants.len(),
        "{:?}",
        gpu.last_report()
    );
    let want = simulate_batch(&variants);
    let mut within = 0;
    for (i, v) in variants.iter().enumerate() {
        assert_eq!(
            got[i].status, want[i].status,
            "variant {i}: {:?}",
            want[i].message
        );
        let dt = v.params.sim.dt_s;
        let bad = out_of_f32_tolerance(&got[i], &want[i], dt);
        if bad.is_empty() {
            within += 1;
            continue;
        }
        let r32 = simulate::<f32>(&v.params, &v.config, &v.options);
        let sensitive: Vec<usize> = out_of_f32_tolerance(&r32, &want[i], dt)
            .iter()
            .map(|b| b.0)
            .collect();
        let unexplained: Vec<&str> = bad
            .iter()
            .filter(|b| !sensitive.contains(&b.0))
            .map(|b| METRICS[b.0].name)
            .collect();
        assert!(
            unexplained.is_empty(),
            "variant {i} ({}): {unexplained:?} out of tolerance",
            v.config.powertrain
        );
    }
    eprintln!(
        "user tables: {within}/{} variants within tolerance",
        variants.len()
    );
    assert!(
        within * 10 >= variants.len() * 9,
        "{within}/{}",
        variants.len()
    );
    // The table lookups matter: the same variants without tables differ.
    let builtin: Vec<Variant> = variants
        .iter()
        .map(|v| {
            let mut b = v.clone();
            b.params.maps = Default::default();
            b
        })
        .collect();
    let plain = simulate_batch(&builtin[..12]);
    let electric = (0..12)
        .find(|&i| variants[i].config.powertrain == Powertrain::Electric)
        .expect("an electric variant among the first 12");
    let loss = |r: &VariantResult| r.get(Metric::MotorLoss);
    assert!(
        loss(&plain[electric]) != loss(&want[electric]),
        "{}",
        loss(&want[electric])
    );

    // An axis of 66 points is refused, naming the table.
    let mut long = (*user_tables(0).motor.unwrap()).clone();
    long.speed = (0..66).map(|k| 30.0 * k as f64).collect();
    long.values = vec![0.9; long.torque.len() * 66];
    long.origin = "long.csv".into();
    variants[0].params.maps.motor = Some(diffsweep::reference::maps::intern_map(long));
    let err = diffsweep::backend::Backend::run(&mut gpu, &variants[..1])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("long.csv") && err.contains("66 points") && err.contains("at most 65"),
        "{err}"
    );
}
