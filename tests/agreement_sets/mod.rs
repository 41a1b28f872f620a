//! The seeded random variant sets shared by the GPU agreement test
//! (`tests/gpu_agreement.rs`, where the sets are described) and the
//! CPU identity test (`tests/model_identity.rs`): every layout kind, maneuver,
//! road kind, tire law, vertical model and powertrain, drive cycles included.

// Not every test binary that includes this module uses every generator.
#![allow(dead_code)]

use std::fmt::Write as _;

use diffsweep::reference::{
    Config, DiffKind, Drive, Layout, ManeuverKind, Params, Patch, Powertrain, RoadSpec, RunOptions,
    SpeedControl, Surface, TireModel, Variant, Vertical,
};
use diffsweep::reference::{Metric, Status, VariantResult, METRICS, N_METRICS};

#[path = "../common/splitmix.rs"]
mod splitmix;
/// The fixtures' generator (SplitMix64).
pub use splitmix::SplitMix64 as Rng;

pub const SEED: u64 = 0x6469_6666_7377_6565; // "diffswee"

/// [`random_variant`] with differential kinds and coupling parameters drawn
/// too (from a generator of their own, so that the rest of the variant is
/// the one `random_variant` gives).
pub fn random_variant_any(rng: &mut Rng, i: usize) -> Variant {
    let mut v = random_variant(rng, i);
    let mut own = Rng(SEED ^ 0x636f_7570_6c69_6e67 ^ i as u64); // "coupling"
    random_differentials(&mut own, &mut v);
    v
}

/// A coupling parameter's draw: uniform in [lo, hi), or the parameter's
/// value scaled by such a draw.
#[derive(Clone, Copy, Debug)]
enum Draw {
    Set(f64, f64),
    Scale(f64, f64),
}
use Draw::{Scale, Set};

/// The coupling parameters `diff.PLACE_NAME` of [`random_differentials`],
/// each drawn for the front, center and rear places in turn.
const COUPLING_DRAWS: &[(&str, [Draw; 3])] = &[
    ("viscous_c", [Scale(0.3, 3.0); 3]),
    ("viscous_n", [Set(0.3, 1.5); 3]),
    ("tbr", [Set(1.5, 5.0); 3]),
    (
        "clutch_preload_nm",
        [Set(0.0, 150.0), Set(0.0, 250.0), Set(0.0, 150.0)],
    ),
    ("clutch_ramp", [Set(0.0, 1.0); 3]),
    ("active_gain_nms", [Scale(0.3, 3.0); 3]),
    ("active_lag_s", [Set(0.02, 0.3); 3]),
    ("active_max_nm", [Scale(0.5, 1.5); 3]),
];

pub fn random_differentials(rng: &mut Rng, v: &mut Variant) {
    let p = &mut v.params;
    // Differentials: a third of the variants all open, the others a kind drawn
    // at each place (open included), with random coupling parameters.
    let kinds = DiffKind::ALL;
    let kind = |rng: &mut Rng| kinds[rng.below(kinds.len())].0;
    let all_open = rng.chance(1.0 / 3.0);
    let (front, center, rear) = if all_open {
        (DiffKind::Open, DiffKind::Open, DiffKind::Open)
    } else {
        (kind(rng), kind(rng), kind(rng))
    };
    for (name, draws) in COUPLING_DRAWS {
        for (place, draw) in ["front", "center", "rear"].iter().zip(draws) {
            let path = format!("diff.{place}_{name}");
            let value = match *draw {
                Set(lo, hi) => rng.range(lo, hi),
                Scale(lo, hi) => p.get(&path).expect(&path) * rng.range(lo, hi),
            };
            p.set(&path, value).expect(&path);
        }
    }
    let l = &mut v.config.layout;
    (l.front, l.center, l.rear) = (front, center, rear);
}

/// The maneuvers `random_variant` cycles through: all but `drive_cycle`
/// (whose variants need a cycle and come from `random_cycle_variant`).
pub fn gpu_maneuvers() -> Vec<ManeuverKind> {
    ManeuverKind::ALL
        .iter()
        .map(|m| m.0)
        .filter(|m| *m != ManeuverKind::DriveCycle)
        .collect()
}

/// Variant `i` of the agreement set with open differentials and no drive
/// cycle: the combination of discrete choices is cycled through by `i`, the
/// numbers drawn at random, the powertrain drawn from a generator of its own
/// (ideal, electric or series hybrid).
pub fn random_variant(rng: &mut Rng, i: usize) -> Variant {
    random_variant_with(rng, i, false)
}

/// [`random_variant`], with the combustion powertrain among the draws where
/// `combustion` is set (else its share goes to the series hybrid).
pub fn random_variant_with(rng: &mut Rng, i: usize, combustion: bool) -> Variant {
    let maneuvers = gpu_maneuvers();
    let maneuver = maneuvers[i % maneuvers.len()];
    let road_kind = (i / 8) % 4;
    let drive = Drive::ALL[(i / 32) % Drive::ALL.len()].0;
    let tire_model = [TireModel::MagicFormula, TireModel::Exponential][(i / 160) % 2];
    let vertical = [Vertical::Static, Vertical::QuarterCar][(i / 320) % 2];

    let mut p = diffsweep::reference::preset(if rng.chance(0.7) { "suv" } else { "seed002" })
        .expect("preset");
    let v = &mut p.vehicle;
    v.mass_kg *= rng.range(0.75, 1.3);
    v.cg_to_front_m *= rng.range(0.85, 1.15);
    v.cg_to_rear_m *= rng.range(0.85, 1.15);
    v.cg_height_m = rng.range(0.4, 0.75);
    v.track_front_m *= rng.range(0.9, 1.1);
    v.track_rear_m *= rng.range(0.9, 1.1);
    v.yaw_inertia_kgm2 *= rng.range(0.8, 1.2);
    v.drag_coefficient *= rng.range(0.7, 1.3);
    v.load_transfer_lag_s = rng.range(0.0, 0.1);
    let t = &mut p.tire;
    t.cornering_stiffness_n_per_rad *= rng.range(0.6, 1.4);
    t.exp_slip_shape = rng.range(8.0, 40.0);
    t.wheel_inertia_kgm2 *= rng.range(0.7, 1.3);
    t.inflation_pressure_pa *= rng.range(0.8, 1.2);
    // Per-axle tires (docs/model.md §4): the plain values on both axles, then
    // the rear's cornering stiffness and each axle's relaxation length apart.
    p.spread_tire_to_axles();
    p.tire_rear.cornering_stiffness_n_per_rad *= rng.range(0.85, 1.2);
    p.tire_front.relaxation_length_m = rng.range(0.0, 0.8);
    p.tire_rear.relaxation_length_m = rng.range(0.0, 0.8);
    let s = &mut p.suspension;
    s.spring_npm *= rng.range(0.7, 1.4);
    s.damper_nspm *= rng.range(0.7, 1.4);
    s.unsprung_mass_kg *= rng.range(0.8, 1.2);
    let d = &mut p.driveline;
    d.center_torque_ratio = rng.range(0.5, 2.0);
    d.front_torque_ratio = rng.range(0.8, 1.25);
    d.rear_torque_ratio = rng.range(0.8, 1.25);
    d.reduction_ratio *= rng.range(0.9, 1.1);
    d.final_drive_front *= rng.range(0.9, 1.1);
    d.final_drive_rear *= rng.range(0.9, 1.1);
    d.efficiency = rng.range(0.85, 0.98);
    let mo = &mut p.motor;
    mo.peak_torque_nm *= rng.range(0.6, 1.3);
    mo.peak_power_w *= rng.range(0.6, 1.2);
    mo.rotor_inertia_kgm2 *= rng.range(0.5, 2.0);
    let r = &mut p.road;
    r.mu_scale_left = rng.range(0.5, 1.1);
    r.mu_scale_right = if rng.chance(0.5) {
        r.mu_scale_left
    } else {
        rng.range(0.5, 1.1)
    };
    r.grade_rad = rng.range(-0.08, 0.08);
    r.split_y_m = rng.range(-0.3, 0.3);
    r.transition_x_m = rng.range(0.5, 25.0);
    if vertical == Vertical::QuarterCar {
        r.wave_amplitude_m = rng.range(0.0, 0.03);
        r.wave_length_m = rng.range(3.0, 20.0);
        if rng.chance(0.5) {
            // ISO 8608 classes A to D.
            r.roughness_m3 = 10f64.powf(rng.range(-5.0, -3.0));
            r.profile_seed = rng.below(1000) as f64;
        }
    }
    let m = &mut p.maneuver;
    m.duration_s = rng.range(1.0, 3.0);
    m.initial_speed_mps = match maneuver {
        ManeuverKind::Launch => {
            if rng.chance(0.5) {
                0.0
            } else {
                rng.range(0.0, 8.0)
            }
        }
        ManeuverKind::SteadyTurn => rng.range(8.0, 20.0),
        _ => rng.range(10.0, 30.0),
    };
    m.target_speed_mps = rng.range(5.0, 30.0);
    m.throttle = rng.range(0.3, 1.0);
    m.pedal_rise_s = rng.range(0.0, 0.3);
    m.steer_amplitude_rad = rng.range(0.02, 0.15) * if rng.chance(0.5) { 1.0 } else { -1.0 };
    m.steer_rate_radps = rng.range(0.3, 3.0);
    m.steer_start_s = rng.range(0.1, 0.6);
    m.dwell_s = rng.range(0.1, 0.5);
    m.sine_frequency_hz = rng.range(0.5, 1.5);
    m.radius_m = rng.range(30.0, 200.0);
    m.speed_kp *= rng.range(0.5, 2.0);
    m.speed_ki *= rng.range(0.5, 2.0);
    m.slip_limit = if rng.chance(0.5) {
        0.0
    } else {
        rng.range(0.05, 0.3)
    };
    m.tc_recovery_s = rng.range(0.05, 0.3);
    // Half the launches and coast-downs hold their lane (from a generator of
    // its own: the rest of each variant is as without it).
    let mut lane = Rng(SEED ^ 0x6c61_6e65 ^ i as u64); // "lane"
    if matches!(maneuver, ManeuverKind::Launch | ManeuverKind::CoastDown) && lane.chance(0.5) {
        m.lane_preview_m = lane.range(3.0, 30.0);
    }
    p.sim.dt_s = [0.0005, 0.001, 0.002][rng.below(3)];
    p.sim.newton_iterations = rng.below(9) as f64;
    p.sim.slip_speed_floor_mps = rng.range(0.3, 1.0);
    p.metrics.spin_out_sideslip_rad = rng.range(0.2, 0.5);

    let road = match road_kind {
        0 => RoadSpec::Uniform {
            surface: rng.surface(),
        },
        1 => RoadSpec::Split {
            left: rng.surface(),
            right: rng.surface(),
        },
        2 => RoadSpec::Transition {
            first: rng.surface(),
            then: rng.surface(),
        },
        _ => {
            // Every 4th patch road has the maximum number of patches (the
            // worst case of the loop budget).
            let n = if (i / 32).is_multiple_of(4) {
                diffsweep::reference::MAX_PATCHES
            } else {
                1 + rng.below(diffsweep::reference::MAX_PATCHES)
            };
            let patches = (0..n)
                .map(|_| {
                    let x0 = rng.range(-5.0, 40.0);
                    let y0 = rng.range(-4.0, 3.0);
                    Patch {
                        x_m: [x0, x0 + rng.range(1.0, 30.0)],
                        y_m: [y0, y0 + rng.range(0.5, 4.0)],
                        surface: rng.surface(),
                    }
                })
                .collect();
            RoadSpec::Patches {
                base: rng.surface(),
                patches,
            }
        }
    };
    let speed_control = if maneuver != ManeuverKind::Launch
        && maneuver != ManeuverKind::CoastDown
        && rng.chance(0.2)
    {
        SpeedControl::ALL[rng.below(SpeedControl::ALL.len())].0
    } else {
        maneuver.default_speed_control()
    };
    // The powertrain (ideal 30 %, electric 30 %, series hybrid and
    // combustion 20 % each; series hybrid 40 % without combustion), with its parameters drawn from a generator of
    // its own (so the rest of each variant does not depend on the choice).
    let mut own = Rng(SEED ^ 0x706f_7765_7274_7261 ^ i as u64); // "powertra"
    let powertrain = match own.below(10) {
        0..=2 => Powertrain::Ideal,
        3..=5 => {
            random_battery(&mut own, &mut p);
            Powertrain::Electric
        }
        k if k <= 7 || !combustion => {
            random_battery(&mut own, &mut p);
            random_engine(&mut own, &mut p);
            random_genset(&mut own, &mut p);
            Powertrain::SeriesHybrid
        }
        _ => {
            random_engine(&mut own, &mut p);
            random_gearbox(&mut own, &mut p);
            Powertrain::Combustion
        }
    };
    Variant {
        params: p,
        config: Config {
            layout: Layout {
                drive,
                ..Layout::default()
            },
            maneuver,
            speed_control,
            road,
            tire_model,
            vertical,
            powertrain,
            cycle: None,
        },
        options: RunOptions::default(),
    }
}

/// Each parameter `(path, lo, hi)` in turn gets a uniform draw in [lo, hi)
/// (written without the range check: the sets choose their ranges).
pub fn draw_uniform(rng: &mut Rng, p: &mut Params, ranges: &[(&str, f64, f64)]) {
    for &(path, lo, hi) in ranges {
        let d = diffsweep::reference::param_def(path).expect("a parameter path");
        (d.set)(p, rng.range(lo, hi));
    }
}

/// Battery, motor-map and brake parameters of an electric variant, drawn so
/// that the battery's power limits, the SOC tapers near empty and full and
/// the motor map's edges are all reached in some variants.
pub fn random_battery(rng: &mut Rng, p: &mut Params) {
    draw_uniform(
        rng,
        p,
        &[
            ("battery.capacity_ah", 20.0, 200.0),
            ("battery.nominal_voltage_v", 300.0, 800.0),
            ("battery.internal_resistance_ohm", 0.01, 0.3),
            ("battery.max_discharge_power_w", 20e3, 300e3),
            ("battery.max_charge_power_w", 5e3, 120e3),
            ("battery.coulombic_efficiency", 0.9, 1.0),
        ],
    );
    let b = &mut p.battery;
    b.initial_soc = match rng.below(4) {
        0 => rng.range(0.0, 0.08),
        1 => rng.range(0.93, 1.0),
        _ => rng.range(0.1, 0.9),
    };
    b.aux_power_w = rng.range(0.0, 3000.0);
    // The pack's mass is added to the vehicle's: keep the total within the
    // range of the ideal variants (whose vehicle dynamics the set covers), as
    // if the drawn mass were that of the whole vehicle. Packs that make the
    // vehicle heavier than that expose outliers of the vehicle dynamics that
    // the ideal powertrain with the same total mass shows as well (docs/gpu.md).
    let pack = b.pack_mass_kg();
    p.vehicle.mass_kg = (p.vehicle.mass_kg - pack).max(0.5 * p.vehicle.mass_kg);
    p.motor.peak_efficiency = rng.range(0.85, 0.97);
    let br = &mut p.brake;
    br.max_torque_nm = rng.range(2000.0, 12000.0);
    br.front_share = rng.range(0.4, 0.8);
    br.regen_fade_speed_mps = if rng.chance(0.2) {
        0.0
    } else {
        rng.range(0.5, 5.0)
    };
}

/// Engine parameters (series hybrid and combustion).
pub fn random_engine(rng: &mut Rng, p: &mut Params) {
    draw_uniform(
        rng,
        p,
        &[
            ("engine.max_power_w", 80e3, 200e3),
            ("engine.inertia_kgm2", 0.1, 0.4),
            ("engine.friction_torque_nm", 5.0, 25.0),
            ("engine.min_bsfc_gpkwh", 220.0, 280.0),
            ("engine.idle_fuel_gps", 0.1, 0.3),
        ],
    );
}

/// Genset and thermostat band around the initial SOC, so that the engine
/// starts (cranks, then runs under its governor) in some variants and stops
/// in others.
pub fn random_genset(rng: &mut Rng, p: &mut Params) {
    draw_uniform(
        rng,
        p,
        &[
            ("genset.power_w", 20e3, 80e3),
            ("genset.speed_radps", 200.0, 400.0),
            ("genset.crank_torque_nm", 30.0, 100.0),
            ("genset.speed_kp", 0.02, 0.1),
            ("genset.speed_ki", 0.1, 0.4),
        ],
    );
    let b = &mut p.battery;
    b.soc_min = (b.initial_soc + rng.range(-0.05, 0.1)).clamp(0.0, 0.95);
    b.soc_max = (b.soc_min + rng.range(0.001, 0.2)).min(1.0);
}

/// Gearbox shift speeds and time in gear, so that short runs shift.
pub fn random_gearbox(rng: &mut Rng, p: &mut Params) {
    let gb = &mut p.gearbox;
    let f = rng.range(0.85, 1.3);
    gb.upshift_speed_radps *= f;
    gb.light_upshift_speed_radps *= f;
    gb.min_gear_time_s = rng.range(0.1, 0.8);
    gb.efficiency = rng.range(0.9, 0.99);
}

/// Short user drive cycles for the agreement set (20–60 s: pull-aways,
/// cruising, braking, stops; the last one sampled every 0.5 s).
pub fn test_cycles() -> Vec<&'static diffsweep::reference::DriveCycle> {
    // Two sin² humps of 28 s with a 4 s stop between them (a schedule that
    // only touches 0 for an instant makes the driver's brake hold at v_ref = 0
    // hinge on the rounding of t: the f32 reference then differs from f64 by
    // one step of full brake).
    let mut hump = String::from("time_s,speed_mps\n");
    for k in 0..=120 {
        let t = 0.5 * k as f64;
        let tau = if t <= 28.0 {
            t
        } else if t < 32.0 {
            0.0
        } else {
            t - 32.0
        };
        let v = 14.0 * (std::f64::consts::PI * tau / 28.0).sin().powi(2);
        let _ = writeln!(hump, "{t},{v:.4}");
    }
    [
        ("stop_go_20", "time_s,speed_mps\n0,0\n1,0\n5,8\n9,10\n12,10\n15,4\n17,0\n20,0\n".to_string()),
        ("town_30", "time_s,speed_mps\n0,0\n4,6\n8,6\n10,12\n16,14\n20,14\n24,5\n27,0\n30,0\n".to_string()),
        ("two_stops_45", "time_s,speed_mps\n0,0\n3,5\n8,11\n12,11\n15,3\n17,0\n20,0\n24,9\n30,15\n36,15\n41,4\n43,0\n45,0\n".to_string()),
        ("humps_60", hump),
    ]
    .into_iter()
    .map(|(name, csv)| {
        diffsweep::reference::cycle::intern(
            diffsweep::reference::DriveCycle::parse_csv(name, &csv).expect("test cycle"),
        )
    })
    .collect()
}

/// Drive-cycle variant `i`: a random variant (ideal or electric, every road
/// kind and layout) on one of the test cycles, from rest, with random
/// driver gains, brakes and dt; every 8th runs its cycle twice.
pub fn random_cycle_variant(rng: &mut Rng, i: usize, combustion: bool) -> Variant {
    let cycles = test_cycles();
    let mut v = random_variant_with(rng, i, combustion);
    let p = &mut v.params;
    let m = &mut p.maneuver;
    m.initial_speed_mps = 0.0;
    m.cycle_kp = rng.range(0.5, 2.5);
    m.cycle_ki = rng.range(0.0, 0.6);
    m.cycle_kd = if rng.chance(0.3) {
        rng.range(0.0, 0.1)
    } else {
        0.0
    };
    m.cycle_feedforward = rng.range(0.8, 1.2);
    // A quarter of the cycles with the lane hold (own generator, as above).
    let mut lane = Rng(SEED ^ 0x6379_6c61_6e65 ^ i as u64); // "cylane"
    if lane.chance(0.25) {
        m.lane_preview_m = lane.range(5.0, 30.0);
    }
    let cycle = cycles[i % cycles.len()];
    m.cycle_repeats = if i.is_multiple_of(8) && cycle.duration_s() <= 30.0 {
        2.0
    } else {
        1.0
    };
    p.sim.dt_s = [0.001, 0.002][rng.below(2)];
    p.brake.max_torque_nm = rng.range(2000.0, 12000.0);
    p.brake.front_share = rng.range(0.4, 0.8);
    p.brake.regen_fade_speed_mps = rng.range(0.0, 5.0);
    // Ramps, not just level ground.
    p.road.grade_rad = rng.range(-0.04, 0.04);
    // Left-right symmetric roads (uniform or a transition, equal μ scales):
    // the drive-cycle driver does not steer, so on split μ or patches the
    // vehicle yaws away under braking and a 20–60 s run's lateral metrics
    // are ill-conditioned (see the module doc).
    p.road.mu_scale_right = p.road.mu_scale_left;
    v.config.road = if i.is_multiple_of(2) {
        RoadSpec::Uniform {
            surface: rng.surface(),
        }
    } else {
        RoadSpec::Transition {
            first: rng.surface(),
            then: rng.surface(),
        }
    };
    v.config.maneuver = ManeuverKind::DriveCycle;
    v.config.speed_control = ManeuverKind::DriveCycle.default_speed_control();
    v.config.cycle = Some(cycle);
    v
}

/// Drive-cycle variants in the agreement set.
pub const N_CYCLE_VARIANTS: usize = 160;

pub fn agreement_set(couplings: bool, combustion: bool) -> Vec<Variant> {
    let mut rng = Rng(SEED);
    let mut vs: Vec<Variant> = (0..2400)
        .map(|i| {
            if couplings {
                random_variant_any(&mut rng, i)
            } else {
                random_variant_with(&mut rng, i, combustion)
            }
        })
        .collect();
    // A few invalid ones: rejected on both sides without touching the device.
    for k in [17usize, 801, 1999] {
        vs[k].params.vehicle.mass_kg = -1.0;
    }
    // Long runs that cross many dispatches (≥ 20 000 steps at the worst-case
    // loop count: 8 patches, 8 Newton iterations).
    let mut long_launch = random_variant(&mut rng, 3 * 8); // launch on a patch road
    long_launch.params.maneuver.duration_s = 20.0;
    long_launch.params.sim.dt_s = 0.001;
    long_launch.params.sim.newton_iterations = 8.0;
    long_launch.params.maneuver.initial_speed_mps = 0.0;
    long_launch.config.road = RoadSpec::Patches {
        base: Surface::Dry,
        patches: (0..diffsweep::reference::MAX_PATCHES)
            .map(|k| Patch {
                x_m: [k as f64 * 12.0, k as f64 * 12.0 + 6.0],
                y_m: [-3.0, 3.0],
                surface: [Surface::Wet, Surface::Snow][k % 2],
            })
            .collect(),
    };
    vs.push(long_launch);
    let mut long_turn = random_variant(&mut rng, 2); // steady turn
    long_turn.params.maneuver.duration_s = 12.0;
    long_turn.params.sim.dt_s = 0.001;
    vs.push(long_turn);
    // Drive cycles (from a generator of their own: the variants above are
    // unchanged by them).
    let mut crng = Rng(SEED ^ 0x6379_636c_6573); // "cycles"
    vs.extend((0..N_CYCLE_VARIANTS).map(|i| random_cycle_variant(&mut crng, i, combustion)));
    vs
}

/// Variants with a coupling element get the ideal powertrain (the vehicle
/// mass restored to what was drawn before the pack was taken out of it), so
/// that `coupling_agreement_on_random_variants` measures the coupled
/// driveline alone; the combination with a battery or engine is measured by
/// `coupled_powertrain_agreement_on_random_variants`.
pub fn coupled_to_ideal(vs: &mut [Variant]) {
    for v in vs.iter_mut() {
        if has_coupling(&v.config.layout) && v.config.powertrain != Powertrain::Ideal {
            let pack = if v.config.powertrain.has_battery() {
                v.params.battery.pack_mass_kg()
            } else {
                0.0
            };
            let m = v.params.vehicle.mass_kg;
            v.params.vehicle.mass_kg = (m + pack).min(2.0 * m);
            v.config.powertrain = Powertrain::Ideal;
        }
    }
}

/// Whether any place of the layout has a coupling element (a kind other than open).
pub fn has_coupling(l: &Layout) -> bool {
    [l.front, l.center, l.rear]
        .iter()
        .any(|k| *k != DiffKind::Open)
}

/// The chaos probe's perturbations: `p` with one parameter that every variant
/// uses scaled by 1 ± `rel` (the mass up and down, both axles' cornering
/// stiffness, each side's friction). A metric that one of them moves beyond
/// a test's tolerance is ill-conditioned at that variant.
pub fn perturbed(p: &Params, rel: f64) -> Vec<Params> {
    let scaled = |f: fn(&mut Params, f64)| {
        let mut q = *p;
        f(&mut q, rel);
        q
    };
    vec![
        scaled(|q, r| q.vehicle.mass_kg *= 1.0 + r),
        scaled(|q, r| q.vehicle.mass_kg *= 1.0 - r),
        scaled(|q, r| {
            q.tire_front.cornering_stiffness_n_per_rad *= 1.0 + r;
            q.tire_rear.cornering_stiffness_n_per_rad *= 1.0 + r;
        }),
        scaled(|q, r| q.road.mu_scale_right *= 1.0 + r),
        scaled(|q, r| q.road.mu_scale_left *= 1.0 + r),
    ]
}

/// (atol, rtol) of metric `m` for f32 arithmetic (the GPU, the f32 lanes)
/// against the f64 oracle, in the metric's unit: its row's `tolerance`
/// (reference `metrics::Tolerance`) for this step and the reference's
/// distance travelled (tests/gpu_agreement.rs's module doc).
pub fn f32_tolerance(m: usize, dt: f64, reference: &[f64; N_METRICS]) -> (f64, f64) {
    let distance = reference[Metric::Distance as usize].abs();
    METRICS[m].tolerance.bounds(dt, distance)
}

/// Metrics of f32 results `got` outside [`f32_tolerance`] against the
/// oracle's `want`, with the error in units of the tolerance (> 1 is out).
pub fn out_of_f32_tolerance(
    got: &VariantResult,
    want: &VariantResult,
    dt: f64,
) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    if got.status != want.status || want.status != Status::Ok {
        return out;
    }
    for m in 0..N_METRICS {
        let (g, r) = (got.metrics[m], want.metrics[m]);
        if g.is_nan() && r.is_nan() {
            continue;
        }
        let (atol, rtol) = f32_tolerance(m, dt, &want.metrics);
        let tol = atol + rtol * r.abs();
        let err = (g - r).abs();
        let ratio = if tol > 0.0 {
            err / tol
        } else if err == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        if ratio.is_nan() || ratio > 1.0 {
            out.push((m, if ratio.is_nan() { f64::INFINITY } else { ratio }));
        }
    }
    out
}

/// [`agreement_set`] with half its variants without the traction control on
/// a compliant driveline (docs/model.md §6: K_w 5·10³–10⁵ N·m/rad, β_w
/// 0–2000 N·m·s/rad), drawn from a generator of their own per variant.
/// (The traction control on a compliant driveline is left out: its variants
/// are sensitive to rounding, docs/gpu.md. tests/model_identity.rs keeps the
/// plain sets: the rigid driveline's results there stay bit for bit.)
pub fn compliant_agreement_set(couplings: bool, combustion: bool) -> Vec<Variant> {
    let mut vs = agreement_set(couplings, combustion);
    for (i, v) in vs.iter_mut().enumerate() {
        let mut shafts = Rng(SEED ^ 0x7368_6166_7473_0000 ^ i as u64); // "shafts"
        if shafts.chance(0.5) && v.params.maneuver.slip_limit == 0.0 {
            let d = &mut v.params.driveline;
            d.shaft_stiffness_nmprad = shafts.range(5.0e3, 1.0e5);
            d.shaft_damping_nmsprad = shafts.range(0.0, 2.0e3);
        }
    }
    vs
}
