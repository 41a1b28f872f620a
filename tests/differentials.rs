//! Every differential at every place: the laws hold at every step, stiff
//! couplings stay stable, and the seeds' comparisons come out as published.
//! Each test prints its figures so a reader can see the margins.

// Places are indexed 0..3 (front, center, rear) as in the model and the trace.
#![allow(clippy::needless_range_loop)]

use diffsweep_reference::*;

mod common;
use common::{scale_of, simulate_ok, wheel_torques_and_speeds};

const PLACES: [&str; 3] = ["front", "center", "rear"];

fn layout_with(place: usize, kind: DiffKind, drive: Drive) -> Layout {
    let mut l = Layout {
        drive,
        ..Layout::default()
    };
    match place {
        0 => l.front = kind,
        1 => l.center = kind,
        _ => l.rear = kind,
    }
    l
}

fn preset_layout(p: &Params, name: &str) -> (Params, Layout) {
    let lp = layout_preset(name).unwrap();
    let mut q = *p;
    for (k, v) in lp.sets {
        q.set(k, *v).unwrap();
    }
    (q, lp.layout)
}

fn run(
    p: &Params,
    layout: Layout,
    road: RoadSpec,
    kind: ManeuverKind,
    trace: bool,
) -> VariantResult {
    let mut cfg = Config::for_maneuver(kind);
    cfg.layout = layout;
    cfg.road = road;
    simulate_ok(p, &cfg, trace.then_some(1))
}

fn split() -> RoadSpec {
    RoadSpec::Split {
        left: Surface::Ice,
        right: Surface::Dry,
    }
}

/// The worst violation of each place's law over a run. The coupling torque is
/// recovered from the wheels' own spin equations (the delivered torques) and
/// the slip speed from the wheel speeds, independently of what the solver
/// reports, so a wrong solve shows up here.
fn check_laws(p: &Params, layout: &Layout, r: &VariantResult, label: &str) {
    let tr = r.trace.as_ref().unwrap();
    let d = &p.driveline;
    let kinds = [layout.front, layout.center, layout.rear];
    let center_present = !matches!(layout.drive, Drive::Fwd | Drive::Rwd);
    let mut worst = [0.0f64; 3];
    let mut worst_bias = 0.0f64;
    let mut min_dissipation = 0.0f64;
    for i in 0..tr.rows() {
        let row = tr.row(i);
        let (td, w) = wheel_torques_and_speeds(row);
        let (w_max, t_scale) = (scale_of(&w), scale_of(&td));
        for k in 0..3 {
            if k == 1 && !center_present {
                continue;
            }
            let lo = row[Channel::CapLoFront as usize + k];
            let hi = row[Channel::CapHiFront as usize + k];
            // Output torques (a, b), output speeds and the nominal split u of this differential.
            let (ta, tb, wa, wb, u) = match k {
                0 => (td[0], td[1], w[0], w[1], d.front_torque_ratio),
                2 => (td[2], td[3], w[2], w[3], d.rear_torque_ratio),
                _ => {
                    let cf = (w[0] + d.front_torque_ratio * w[1]) / (1.0 + d.front_torque_ratio);
                    let cr = (w[2] + d.rear_torque_ratio * w[3]) / (1.0 + d.rear_torque_ratio);
                    let u = match layout.drive {
                        Drive::Awd => d.center_torque_ratio,
                        Drive::FrontPrimary => 0.0,
                        _ => f64::INFINITY,
                    };
                    (
                        (td[0] + td[1]) / d.final_drive_front,
                        (td[2] + td[3]) / d.final_drive_rear,
                        d.final_drive_front * cf,
                        d.final_drive_rear * cr,
                        u,
                    )
                }
            };
            // T_a = T_in/(1+u) − T, T_b = u T_in/(1+u) + T  ⇒  T = (T_b − u T_a)/(1+u).
            let t = if u.is_infinite() {
                -ta
            } else {
                (tb - u * ta) / (1.0 + u)
            };
            let slip = wa - wb;
            min_dissipation = min_dissipation.min(t * slip / t_scale);
            let e = match kinds[k] {
                DiffKind::Open => t.abs() / t_scale,
                DiffKind::Locked => slip.abs() / w_max,
                DiffKind::Viscous => {
                    let place = p.diff.place(k);
                    let law = place.viscous_c * slip.signum() * slip.abs().powf(place.viscous_n);
                    if place.viscous_n == 1.0 {
                        (t - law).abs() / t_scale
                    } else if slip.abs() > 0.5 {
                        // Secant linearisation about the start of the step: exact
                        // for a constant slip speed, O(Δ(Δω)/Δω) off within a step.
                        ((t - law).abs() / law.abs().max(1.0)) * 1e-3
                    } else {
                        0.0
                    }
                }
                DiffKind::Torsen => {
                    let tbr = p.diff.place(k).tbr;
                    let nb = if u > 0.0 && u.is_finite() { tb / u } else { tb };
                    if ta > 0.05 * t_scale && nb > 0.05 * t_scale {
                        worst_bias = worst_bias.max(((ta / nb).max(nb / ta) - tbr).max(0.0) / tbr);
                    }
                    ((t - hi).max(lo - t)).max(0.0) / t_scale
                }
                DiffKind::ClutchLsd | DiffKind::Active => ((t - hi).max(lo - t)).max(0.0) / t_scale,
            };
            worst[k] = worst[k].max(e);
        }
    }
    println!(
        "{label}: worst law residual front {:.2e}, center {:.2e}, rear {:.2e}; bias excess {:.2e}; min dissipation {:.2e}",
        worst[0], worst[1], worst[2], worst_bias, min_dissipation
    );
    for k in 0..3 {
        assert!(
            worst[k] < 1e-6,
            "{label}: {} law violated ({:e})",
            PLACES[k],
            worst[k]
        );
    }
    assert!(
        worst_bias < 1e-6,
        "{label}: torque bias ratio exceeded by {worst_bias:e}"
    );
    assert!(
        min_dissipation > -1e-9,
        "{label}: coupling produced energy ({min_dissipation:e})"
    );
}

/// [`check_laws`] on a traced [`run`] of `kind` on `road`.
fn check_laws_of_run(p: &Params, layout: Layout, road: RoadSpec, kind: ManeuverKind, label: &str) {
    let r = run(p, layout, road, kind, true);
    check_laws(p, &layout, &r, label);
}

#[test]
fn the_laws_hold_at_every_step_of_every_run() {
    let base = preset("suv").unwrap();
    let kinds = [
        DiffKind::Open,
        DiffKind::Locked,
        DiffKind::Viscous,
        DiffKind::Torsen,
        DiffKind::ClutchLsd,
        DiffKind::Active,
    ];
    for place in 0..3 {
        for kind in kinds {
            let layout = layout_with(place, kind, Drive::Awd);
            let mut p = base;
            p.maneuver.duration_s = 3.0;
            p.maneuver.slip_limit = 0.0; // open-loop pedal: the couplings work hardest
            let at = PLACES[place];
            let label = format!("{kind} at {at} (split-μ launch)");
            check_laws_of_run(&p, layout, split(), ManeuverKind::Launch, &label);
            let mut q = base;
            q.maneuver.duration_s = 4.0;
            q.maneuver.initial_speed_mps = 20.0;
            let dry = RoadSpec::Uniform {
                surface: Surface::Dry,
            };
            let label = format!("{kind} at {at} (fishhook)");
            check_laws_of_run(&q, layout, dry, ManeuverKind::Fishhook, &label);
        }
    }
    // A degressive viscous law (n < 1) and the on-demand center couplings.
    let mut p = base;
    p.maneuver.duration_s = 3.0;
    p.diff.center_viscous_n = 0.5;
    for drive in [Drive::Awd, Drive::FrontPrimary, Drive::RearPrimary] {
        for kind in [
            DiffKind::Viscous,
            DiffKind::Active,
            DiffKind::ClutchLsd,
            DiffKind::Locked,
        ] {
            let layout = layout_with(1, kind, drive);
            let label = format!("{kind} center, {drive}");
            check_laws_of_run(&p, layout, split(), ManeuverKind::Launch, &label);
        }
    }
}

#[test]
fn torque_sensing_bias_never_exceeds_tbr_while_differentiating() {
    // The split-μ launch differentiates the axles hardest; report the worst bias.
    let mut p = preset("seed002").unwrap();
    p.maneuver.duration_s = 4.0;
    p.maneuver.slip_limit = 0.0;
    let (p, layout) = preset_layout(&p, "s002_torsen_torsen");
    let r = run(&p, layout, split(), ManeuverKind::Launch, true);
    let tr = r.trace.as_ref().unwrap();
    let mut worst = 0.0f64;
    let mut reached = 0.0f64;
    for i in 0..tr.rows() {
        let row = tr.row(i);
        for (a, b) in [
            (Channel::DriveFl, Channel::DriveFr),
            (Channel::DriveRl, Channel::DriveRr),
        ] {
            let (ta, tb) = (row[a as usize], row[b as usize]);
            if ta > 10.0 && tb > 10.0 {
                let bias = (ta / tb).max(tb / ta);
                reached = reached.max(bias);
                worst = worst.max(bias / p.diff.front_tbr - 1.0);
            }
        }
    }
    println!(
        "torsen TBR {}: largest output-torque ratio {reached:.4} (excess {:.2e})",
        p.diff.front_tbr,
        worst.max(0.0)
    );
    assert!(worst < 1e-6, "bias ratio exceeded: {reached}");
    assert!(
        reached > 0.95 * p.diff.front_tbr,
        "the bias was never reached ({reached}): the test would prove nothing"
    );
}

#[test]
fn stiff_couplings_are_stable_with_light_wheels() {
    let mut p = preset("suv").unwrap();
    p.tire.wheel_inertia_kgm2 = 0.5;
    let stiff = 1.0e4; // N·m·(s/rad)^n: every viscous coupling
    let d = &mut p.diff;
    (d.front_viscous_c, d.center_viscous_c, d.rear_viscous_c) = (stiff, stiff, stiff);
    p.maneuver.duration_s = 4.0;
    p.maneuver.slip_limit = 0.0;
    for kind in [DiffKind::Locked, DiffKind::Viscous] {
        let layout = Layout {
            front: kind,
            center: kind,
            rear: kind,
            drive: Drive::Awd,
        };
        for (label, road, maneuver, v0) in [
            ("split-μ launch", split(), ManeuverKind::Launch, 0.0),
            (
                "fishhook",
                RoadSpec::Uniform {
                    surface: Surface::Dry,
                },
                ManeuverKind::Fishhook,
                22.0,
            ),
        ] {
            let mut q = p;
            q.maneuver.initial_speed_mps = v0;
            let r = run(&q, layout, road, maneuver, true);
            let tr = r.trace.as_ref().unwrap();
            let n = tr.rows();
            // Step-to-step jitter (second difference) of each coupling torque, early vs late.
            let jitter = |from: usize, to: usize, k: usize| {
                (from.max(1)..to.min(n - 1))
                    .map(|i| {
                        let c = |j: usize| tr.row(j)[Channel::CouplingFront as usize + k];
                        (c(i + 1) - 2.0 * c(i) + c(i - 1)).abs()
                    })
                    .fold(0.0, f64::max)
            };
            for k in 0..3 {
                let early = jitter(0, n / 2, k);
                let late = jitter(n / 2, n, k);
                let slip = (0..n)
                    .map(|i| tr.row(i)[Channel::SlipSpeedFront as usize + k].abs())
                    .fold(0.0, f64::max);
                println!(
                    "{kind} ×3, J_w 0.5 kg·m², {label}: {} coupling jitter early {early:.3e} N·m, late {late:.3e} N·m; max |Δω| {slip:.3e} rad/s",
                    PLACES[k]
                );
                assert!(
                    late <= 1.5 * early + 1.0,
                    "{kind} {label} {}: growing oscillation",
                    PLACES[k]
                );
                assert!(
                    slip < 0.5,
                    "{kind} {label} {}: the coupling let the outputs slip {slip} rad/s",
                    PLACES[k]
                );
            }
            assert!(r.get(Metric::CouplingDissipation) >= -1e-6);
        }
    }
}

fn seed002_launch(name: &str, road: RoadSpec, tbr: Option<f64>) -> (VariantResult, f64) {
    seed002_launch_slip(name, road, tbr, None)
}

/// [`seed002_launch`] with the traction control's slip limit set.
fn seed002_launch_slip(
    name: &str,
    road: RoadSpec,
    tbr: Option<f64>,
    slip_limit: Option<f64>,
) -> (VariantResult, f64) {
    let mut p = preset("seed002").unwrap();
    p.maneuver.duration_s = 5.0;
    if let Some(k) = slip_limit {
        p.maneuver.slip_limit = k;
    }
    let (mut p, layout) = preset_layout(&p, name);
    if let Some(t) = tbr {
        p.diff.front_tbr = t;
        p.diff.rear_tbr = t;
    }
    let r = run(&p, layout, road, ManeuverKind::Launch, true);
    // Sustained traction: mean of Σ F_x from 1 s to 3 s (rows every 1 ms),
    // after the start-up and before the yaw of a strongly biased car carries
    // its right wheels over the split line (a TBR 5 car's at ≈ 3.1 s).
    let tr = r.trace.as_ref().unwrap();
    let window: Vec<f64> = (1000..3000)
        .map(|i| (0..4).map(|k| tr.row(i)[Channel::FxFl as usize + k]).sum())
        .collect();
    let sustained = window.iter().sum::<f64>() / window.len() as f64;
    (r, sustained)
}

/// The slip of the peak of a magic-formula curve with E = 1 (the built-in
/// ice): F ∝ sin(C atan(atan(B κ))) peaks where atan(atan(B κ)) = π/(2C).
fn peak_slip_e1(surface: Surface) -> f64 {
    let mf = surface.magic_formula();
    assert_eq!(mf.e, 1.0);
    (std::f64::consts::FRAC_PI_2 / mf.c).tan().tan() / mf.b
}

/// The sustained-traction window of a split-friction launch is a split-friction
/// measurement: the right wheels stay on the dry side (peak friction above
/// ice's) for its first 3 s.
fn assert_right_wheels_on_dry_for_3_s(r: &VariantResult) {
    let tr = r.trace.as_ref().unwrap();
    for i in 0..3000 {
        for ch in [Channel::MuFr, Channel::MuRr] {
            let mu = tr.row(i)[ch as usize];
            assert!(
                mu > 0.5,
                "row {i}: a right wheel is off the dry side (μ {mu})"
            );
        }
    }
}

#[test]
fn seed002_case2_split_friction_torsen_outpulls_open() {
    // The seed ran without traction control; without it, the open axles'
    // traction is an inertial transient of the ice wheels' spin-up (docs/model.md
    // §"Deviations from the seeds"). With the traction control holding the
    // wheels at the ice curve's peak slip, the open axles deliver twice the
    // ice wheels' peak grip, μ_ice m g = 0.1 · 1450 kg · g = 1422 N: the state
    // the seed's 1410 N describes.
    let k_ice = peak_slip_e1(Surface::Ice);
    let launch = |name, tbr| seed002_launch_slip(name, split(), tbr, Some(k_ice));
    let (open, open_s) = launch("s002_open_open", None);
    let (ts, ts_s) = launch("s002_torsen_torsen", None);
    let (ts5, ts5_s) = launch("s002_torsen_torsen", Some(5.0));
    let (ts2, ts2_s) = launch("s002_torsen_torsen", Some(2.0));
    let peak_ratio = ts.get(Metric::PeakTraction) / open.get(Metric::PeakTraction);
    let sust_ratio = ts_s / open_s;
    println!(
        "seed 002 case 2 (ice left, dry right, 5 s, traction control at the ice peak slip {k_ice:.3}): \
         open peak {:.0} N (sustained {:.0} N), final {:.2} m/s; \
         Torsen TBR 3 peak {:.0} N (sustained {:.0} N), final {:.2} m/s; ratio peak {peak_ratio:.3}, sustained {sust_ratio:.3} \
         (quasi-static theory (1+TBR)/2 = 2.0; seed: 4050 vs 1410 N = 2.87, 10.7 vs 5 m/s)",
        open.get(Metric::PeakTraction),
        open_s,
        open.get(Metric::FinalSpeed),
        ts.get(Metric::PeakTraction),
        ts_s,
        ts.get(Metric::FinalSpeed)
    );
    for r in [&open, &ts, &ts2, &ts5] {
        assert_right_wheels_on_dry_for_3_s(r);
    }
    for (tbr, r, sust) in [(2.0, &ts2, ts2_s), (3.0, &ts, ts_s), (5.0, &ts5, ts5_s)] {
        let ratio = r.get(Metric::PeakTraction) / open.get(Metric::PeakTraction);
        let bound = 0.9 * (1.0 + tbr) / 2.0;
        println!(
            "  TBR {tbr}: peak {:.0} N = {ratio:.3}× open, sustained {:.3}× (at least 0.9 (1 + TBR)/2 = {bound:.2})",
            r.get(Metric::PeakTraction),
            sust / open_s
        );
        assert!(ratio >= bound, "TBR {tbr}: peak traction ratio {ratio}");
        assert!(sust / open_s >= bound, "TBR {tbr}: sustained ratio");
    }
    // Open axles carry twice the ice wheels' grip, as the seed's 1410 N.
    assert!((open.get(Metric::PeakTraction) / 1410.0 - 1.0).abs() < 0.25);
    assert!(sust_ratio >= 2.0, "sustained traction ratio {sust_ratio}");
    assert!(peak_ratio >= 2.0, "peak traction ratio {peak_ratio}");
    assert!(ts.get(Metric::FinalSpeed) > 2.0 * open.get(Metric::FinalSpeed));
}

/// (largest |Y| (m), final heading (rad), mean steer over the second half (rad))
/// of a traced run.
fn lane_figures(r: &VariantResult) -> (f64, f64, f64) {
    let tr = r.trace.as_ref().unwrap();
    let n = tr.rows();
    let y = (0..n)
        .map(|i| tr.row(i)[Channel::Y as usize].abs())
        .fold(0.0, f64::max);
    let steer = (n / 2..n)
        .map(|i| tr.row(i)[Channel::Steer as usize])
        .sum::<f64>()
        / (n - n / 2) as f64;
    (y, tr.row(n - 1)[Channel::Heading as usize], steer)
}

/// The lane hold (`maneuver.lane_preview_m`) on split friction, ice left:
/// without it a launch of seed 002's Torsen (TBR 3) car, traction control
/// off, 40 % pedal, yaws towards the ice (the tarmac wheels pull harder;
/// at full pedal its right wheels reach the ice within 1.2 s); with it the
/// driver counter-steers (to the right, δ < 0) and the car stays on its
/// line, a tenth or less of the free car's offset.
#[test]
fn lane_hold_keeps_a_torsen_launch_on_its_line_on_split_friction() {
    let (mut p, layout) = preset_layout(&preset("seed002").unwrap(), "s002_torsen_torsen");
    p.maneuver.duration_s = 4.0;
    p.maneuver.slip_limit = 0.0;
    p.maneuver.throttle = 0.4;
    let free = run(&p, layout, split(), ManeuverKind::Launch, true);
    p.maneuver.lane_preview_m = 10.0;
    let held = run(&p, layout, split(), ManeuverKind::Launch, true);
    let (y_free, psi_free, _) = lane_figures(&free);
    let (y_held, psi_held, steer_held) = lane_figures(&held);
    println!(
        "Torsen launch on split friction, 4 s, 40 % pedal: steer 0: |Y| up to {y_free:.2} m, heading {psi_free:.3} rad; \
         lane hold (10 m): |Y| up to {y_held:.3} m, heading {psi_held:.4} rad, mean steer {steer_held:.4} rad"
    );
    assert!(y_free > 0.3 && psi_free > 0.03);
    assert!(y_held < 0.1 * y_free && psi_held.abs() < 0.1 * psi_free && steer_held < 0.0);
}

#[test]
fn seed002_case1_low_then_high_friction_open_and_torsen_are_close() {
    let road = RoadSpec::Transition {
        first: Surface::Ice,
        then: Surface::Dry,
    };
    let (open, _) = seed002_launch("s002_open_open", road.clone(), None);
    let (ts, _) = seed002_launch("s002_torsen_torsen", road, None);
    for m in [Metric::PeakTraction, Metric::FinalSpeed, Metric::Distance] {
        let (a, b) = (open.get(m), ts.get(m));
        let rel = (a - b).abs() / a.abs().max(b.abs());
        println!("seed 002 case 1 (ice for 2 m, then dry): {} open {a:.2}, Torsen {b:.2}, Δ {:.2} % (limit 10 %)", METRICS[m as usize].name, rel * 100.0);
        assert!(rel < 0.10);
    }
}

fn seed004(name: &str, road: RoadSpec) -> VariantResult {
    // Seed 004 runs without ASR or ESP: no traction control.
    let mut p = preset("seed002").unwrap();
    p.maneuver.duration_s = 5.0;
    p.maneuver.slip_limit = 0.0;
    let (p, layout) = preset_layout(&p, name);
    run(&p, layout, road, ManeuverKind::Launch, false)
}

const S004_4WD: [&str; 5] = [
    "s004_ass_center",
    "s004_pss_center",
    "s004_open_center",
    "s004_ts_center",
    "s004_open_pss_center",
];

#[test]
fn seed004_high_adherence_every_4wd_layout_beats_2wd() {
    let dry = RoadSpec::Uniform {
        surface: Surface::Dry,
    };
    let fwd = seed004("fwd", dry.clone()).get(Metric::FinalSpeed);
    let rwd = seed004("rwd", dry.clone()).get(Metric::FinalSpeed);
    println!("seed 004 high adherence, 5 s WOT: FWD {fwd:.2} m/s, RWD {rwd:.2} m/s");
    for name in S004_4WD {
        let v = seed004(name, dry.clone()).get(Metric::FinalSpeed);
        println!("  {name}: {v:.2} m/s");
        assert!(v > fwd.max(rwd), "{name}");
    }
}

#[test]
fn seed004_split_friction_rear_drive_is_worst() {
    let rwd = seed004("rwd", split()).get(Metric::FinalSpeed);
    println!("seed 004 split-μ, 5 s WOT: RWD {rwd:.2} m/s");
    for name in ["fwd"].into_iter().chain(S004_4WD) {
        let v = seed004(name, split()).get(Metric::FinalSpeed);
        println!("  {name}: {v:.2} m/s");
        assert!(v > rwd, "{name}");
    }
}

#[test]
fn seed004_torque_sensing_on_the_rear_axle_yaws_more_than_on_the_front() {
    let front = seed004("fwd_ts_front", split());
    let rear = seed004("rwd_ts_rear", split());
    println!(
        "seed 004 2WD split-μ, TS3 TBR 2.07: front-axle peak yaw acc {:.3} rad/s², yaw rate {:.3} rad/s, sideslip {:.1}°; \
         rear-axle {:.3} rad/s², {:.3} rad/s, {:.1}°",
        front.get(Metric::PeakYawAccel),
        front.get(Metric::PeakYawRate),
        front.get(Metric::PeakSideslip),
        rear.get(Metric::PeakYawAccel),
        rear.get(Metric::PeakYawRate),
        rear.get(Metric::PeakSideslip)
    );
    assert!(rear.get(Metric::PeakYawAccel) > front.get(Metric::PeakYawAccel));
    // The mechanism: the rear axle loses cornering grip to its longitudinal slip (oversteer).
    assert!(rear.get(Metric::PeakSideslip) > front.get(Metric::PeakSideslip));
}

/// Seed 004's extreme double step steer with wide open throttle (its
/// Figures 24–25; the settings of `sweeps/seed004_double_step_steer.toml`,
/// which the seed does not give): the body sideslip's minimum and maximum
/// (deg) over the run, and the final speed (m/s), of layout `name`.
fn seed004_double_step(name: &str) -> (f64, f64, f64) {
    let mut p = preset("suv").unwrap();
    p.maneuver.slip_limit = 0.0;
    p.maneuver.throttle = 1.0;
    p.maneuver.initial_speed_mps = 20.0;
    p.maneuver.steer_amplitude_rad = 0.05;
    p.maneuver.steer_rate_radps = 0.6;
    p.maneuver.steer_start_s = 0.5;
    p.maneuver.dwell_s = 1.0;
    p.maneuver.duration_s = 5.0;
    let (p, layout) = preset_layout(&p, name);
    let mut cfg = Config::for_maneuver(ManeuverKind::DoubleStepSteer);
    cfg.speed_control = SpeedControl::Throttle;
    cfg.layout = layout;
    let m = Model::<f64>::new(&p, &cfg).unwrap();
    let mut s = State::initial(&m);
    let mut o = StepOut::default();
    let (mut low, mut high) = (0.0f64, 0.0f64);
    for _ in 0..m.n_steps {
        step(&m, &mut s, &mut o);
        let beta = (s.vy / s.vx.abs().max(1.0)).atan().to_degrees();
        low = low.min(beta);
        high = high.max(beta);
    }
    (low, high, s.vx)
}

#[test]
fn seed004_double_step_steer_front_drive_is_the_most_stable() {
    // Seed 004 (Fig. 25): "The front wheel driven car seems to be the most
    // stable", i.e. the smallest sideslip excursion; the rear-driven car,
    // oversteering under full throttle, spins.
    let range = |(low, high, _): (f64, f64, f64)| high - low;
    let fwd = seed004_double_step("fwd");
    let rwd = seed004_double_step("rwd");
    println!(
        "seed 004 double step steer, WOT: FWD sideslip [{:.2}, {:.2}]°, RWD [{:.2}, {:.2}]° (final v_x {:.1} m/s)",
        fwd.0, fwd.1, rwd.0, rwd.1, rwd.2
    );
    assert!(range(rwd) > 10.0 * range(fwd), "RWD {rwd:?} vs FWD {fwd:?}");
    for name in S004_4WD {
        let r = seed004_double_step(name);
        println!("  {name}: sideslip [{:.2}, {:.2}]°", r.0, r.1);
        assert!(range(r) > range(fwd), "{name}: {r:?} vs FWD {fwd:?}");
        assert!(range(r) < range(rwd), "{name}: {r:?} vs RWD {rwd:?}");
    }
}

#[test]
fn layouts_parse_from_presets_and_tables() {
    use diffsweep_reference::files::{parse_layout, Source};
    let text = "a = \"s004_ts_center\"\nb = { front = { torsen = { tbr = 2.2 } }, center = { viscous = { c = 55.0, n = 0.4 } }, rear = \"locked\", drive = \"awd\" }\nc = { front = { torsen = { tbb = 2.0 } } }\nd = { center = \"lockd\" }\n";
    let src = Source {
        name: "s.toml",
        text,
    };
    let doc = src.parse().unwrap();
    let t = doc.get_ref();
    let (l, sets) = parse_layout(&src, "a", t.get("a").unwrap()).unwrap();
    assert_eq!(l.center, DiffKind::Torsen);
    assert_eq!(sets, vec![("diff.center_tbr".to_string(), 3.0)]);
    let (l, sets) = parse_layout(&src, "b", t.get("b").unwrap()).unwrap();
    assert_eq!(
        (l.front, l.center, l.rear),
        (DiffKind::Torsen, DiffKind::Viscous, DiffKind::Locked)
    );
    assert!(sets.contains(&("diff.front_tbr".to_string(), 2.2)));
    assert!(sets.contains(&("diff.center_viscous_n".to_string(), 0.4)));
    let e = parse_layout(&src, "c", t.get("c").unwrap()).unwrap_err();
    assert!(
        e.to_string().contains("did you mean `tbr`") && e.line == 3,
        "{e}"
    );
    let e = parse_layout(&src, "d", t.get("d").unwrap()).unwrap_err();
    assert!(
        e.to_string().contains("did you mean `locked`") && e.line == 4,
        "{e}"
    );
}

/// With Torsen TBR 5 axles on split friction the traction control holds the
/// motor torque where the ice wheels stay at the slip limit: no saw-tooth
/// (an extrapolation of the coupling input torques after a cut made it swing
/// between 0 and ≈ 290 N·m at ≈ 30 Hz; docs/model.md §6).
#[test]
fn traction_control_holds_the_torque_with_torsen_axles() {
    let k_ice = peak_slip_e1(Surface::Ice);
    for (tbr, k) in [(5.0, k_ice), (5.0, 0.12), (3.0, 0.12)] {
        let (r, _) = seed002_launch_slip("s002_torsen_torsen", split(), Some(tbr), Some(k));
        let tr = r.trace.as_ref().unwrap();
        let tm: Vec<f64> = (1000..3000)
            .map(|i| tr.row(i)[Channel::MotorTorque as usize])
            .collect();
        let (lo, hi) = tm
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
        let mean = tm.iter().sum::<f64>() / tm.len() as f64;
        println!(
            "TBR {tbr}, slip limit {k:.3}: motor torque over 1-3 s {lo:.1}..{hi:.1} N·m, mean {mean:.1}"
        );
        assert!(
            hi - lo < 0.1 * mean,
            "TBR {tbr}: the torque swings {lo}..{hi}"
        );
    }
}
