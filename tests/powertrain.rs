//! Powertrain and energy (with the closed-loop drive-cycle driver),
//! validated against physics and published figures, not against itself:
//! energy conservation over a UDDS, speed tracking against Challenge X's
//! driver, plausible consumption, the series hybrid's thermostat, and the
//! expected trends of a battery-capacity sweep.

use diffsweep::reference::{
    builtin_cycle, preset, Channel, Config, Metric, Model, Params, Powertrain,
};
use diffsweep::reference::{ManeuverKind, G_MPS2};

mod common;
use common::simulate_ok;

fn cycle_config(cycle: &str, powertrain: Powertrain) -> Config {
    let mut cfg = Config::for_maneuver(ManeuverKind::DriveCycle);
    cfg.cycle = Some(builtin_cycle(cycle).expect("shipped cycle"));
    cfg.powertrain = powertrain;
    cfg
}

fn total_mass(p: &Params, cfg: &Config) -> f64 {
    Model::<f64>::new(p, cfg).unwrap().mass
}

/// Battery terminal energy = the sum of motor and inverter losses, gear
/// losses, brakes, tire slip, rolling resistance, drag, grade, accessories,
/// coupling dissipation and the change in kinetic energy, over a whole UDDS
/// (dt = 1 ms).
/// Each term is integrated from its own physical expression, so the balance
/// checks the model's bookkeeping, not an identity.
#[test]
fn energy_balance_closes_over_udds() {
    let p = preset("suv").unwrap();
    let cfg = cycle_config("udds", Powertrain::Electric);
    let r = simulate_ok(&p, &cfg, None);
    let kwh = |m: Metric| r.get(m);
    let duration_s = builtin_cycle("udds").unwrap().duration_s();
    let aux_kwh = p.battery.aux_power_w * duration_s / 3.6e6;
    let v_end = r.get(Metric::FinalSpeed);
    let dke_kwh = 0.5 * total_mass(&p, &cfg) * v_end * v_end / 3.6e6;
    let terms = [
        ("motor", kwh(Metric::MotorLoss)),
        ("gear", kwh(Metric::GearLoss)),
        ("brake", kwh(Metric::BrakeEnergy)),
        ("tire slip", kwh(Metric::TireSlipEnergy)),
        ("rolling", kwh(Metric::RollingEnergy)),
        ("drag", kwh(Metric::DragEnergy)),
        ("grade", kwh(Metric::GradeEnergy)),
        ("accessories", aux_kwh),
        ("couplings", r.get(Metric::CouplingDissipation) / 3.6e6),
        ("kinetic", dke_kwh),
    ];
    let sum: f64 = terms.iter().map(|t| t.1).sum();
    let terminal = kwh(Metric::BatteryEnergy);
    let err = (sum - terminal) / terminal;
    println!(
        "UDDS energy balance: terminal {terminal:.4} kWh, sum {sum:.4} kWh ({:+.3} %)",
        100.0 * err
    );
    for (n, v) in terms {
        println!("  {n:12} {v:.4} kWh");
    }
    assert!(
        err.abs() < 0.01,
        "energy balance off by {:.3} %",
        100.0 * err
    );
    // Every loss is a loss.
    for (n, v) in &terms[..7] {
        assert!(*v >= 0.0, "{n} = {v}");
    }
    // The battery's own loss and the energy the cells gave: chemical energy =
    // terminal energy + I²R, and the SOC drop times the capacity and a voltage
    // within the OCV table's range bounds it.
    let used_ah = (p.battery.initial_soc - r.get(Metric::FinalSoc)) * p.battery.capacity_ah;
    let chem_kwh = terminal + kwh(Metric::BatteryLoss);
    let v_mean = chem_kwh * 1000.0 / used_ah;
    println!("  mean cell-side voltage {v_mean:.1} V over {used_ah:.2} A·h");
    assert!(
        v_mean > 0.95 * p.battery.nominal_voltage_v && v_mean < 1.1 * p.battery.nominal_voltage_v
    );
}

/// Challenge X (seed 003) reports an RMS speed error of about 2.0 km/h for its
/// PID driver over the city cycle; ours must stay below 2 km/h on UDDS with
/// the SUV, and on the other shipped cycles, electric and combustion.
#[test]
fn driver_tracks_the_cycles() {
    let suv = preset("suv").unwrap();
    let seed = preset("seed002_engine").unwrap();
    for (vehicle, p, pt) in [
        ("suv", &suv, Powertrain::Electric),
        ("seed002_engine", &seed, Powertrain::Combustion),
    ] {
        for cycle in ["udds", "hwfet", "us06"] {
            let r = simulate_ok(p, &cycle_config(cycle, pt), None);
            let rms = r.get(Metric::RmsSpeedError);
            let km = r.get(Metric::Distance) / 1000.0;
            let expect_km = builtin_cycle(cycle).unwrap().distance_m() / 1000.0;
            println!("{vehicle} {pt} {cycle}: RMS speed error {rms:.3} km/h, {km:.2} km (cycle {expect_km:.2} km)");
            assert!(rms < 2.0, "{vehicle} {cycle}: {rms}");
            assert!(
                (km - expect_km).abs() < 0.01 * expect_km,
                "{vehicle} {cycle}: {km} km"
            );
        }
    }
}

/// UDDS consumption of the electric SUV (2525 kg with its 76 kW·h pack).
/// Plausible range 15–28 kW·h/100 km at the battery terminals: EPA's
/// unadjusted city figures for large electric SUVs of this mass (Audi e-tron,
/// Jaguar I-Pace, Tesla Model X; fueleconomy.gov city ratings of 39–50
/// kW·h/100 mi at the wall, i.e. ≈ 24–31 kW·h/100 km, are adjusted by ≈ 0.7
/// and include ≈ 10–15 % charging loss). Regeneration must recover a good share
/// of the braking energy: the same run with regeneration faded out (fade speed
/// 50 m/s) must use clearly more energy, the difference being the regenerated
/// energy less its round-trip losses.
#[test]
fn udds_consumption_is_plausible_and_regeneration_recovers_energy() {
    let p = preset("suv").unwrap();
    let cfg = cycle_config("udds", Powertrain::Electric);
    let with = simulate_ok(&p, &cfg, None);
    let mut q = p;
    q.brake.regen_fade_speed_mps = 50.0;
    let without = simulate_ok(&q, &cfg, None);
    let c_with = with.get(Metric::ElectricConsumption);
    let c_without = without.get(Metric::ElectricConsumption);
    let regen = with.get(Metric::RegenEnergy);
    println!(
        "UDDS: {c_with:.2} kWh/100 km with regeneration ({regen:.3} kWh regenerated), {c_without:.2} without; brakes {:.3} vs {:.3} kWh",
        with.get(Metric::BrakeEnergy),
        without.get(Metric::BrakeEnergy)
    );
    assert!((15.0..28.0).contains(&c_with), "{c_with}");
    assert!(regen > 0.2 * with.get(Metric::BatteryEnergy), "{regen}");
    assert!(c_without > 1.15 * c_with, "{c_without} vs {c_with}");
    assert!(without.get(Metric::BrakeEnergy) > 5.0 * with.get(Metric::BrakeEnergy).max(1e-3));
    // Motor losses are a plausible share of the traction energy (map peak 95 %).
    let loss_share = with.get(Metric::MotorLoss) / with.get(Metric::BatteryEnergy);
    assert!((0.05..0.4).contains(&loss_share), "{loss_share}");
}

/// The UAB series hybrid over three UDDS back to back: SOC stays in the
/// thermostat band [SOC_min, SOC_max] up to a small overshoot, the engine
/// starts only when SOC has fallen below SOC_min, and it stops above SOC_max.
#[test]
fn series_hybrid_thermostat_keeps_soc_in_band() {
    let mut p = preset("suv").unwrap();
    p.battery.capacity_ah = 40.0;
    p.battery.initial_soc = 0.7;
    p.maneuver.cycle_repeats = 3.0;
    let cfg = cycle_config("udds", Powertrain::SeriesHybrid);
    let r = simulate_ok(&p, &cfg, Some(10));
    let tr = r.trace.as_ref().unwrap();
    let soc = tr.column(Channel::Soc);
    let on = tr.column(Channel::EngineOn);
    let (lo, hi) = (p.battery.soc_min, p.battery.soc_max);
    let min = soc.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = soc.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let starts = r.get(Metric::EngineStarts);
    println!(
        "series hybrid 3×UDDS, 40 A·h: SOC {min:.4}…{max:.4}, {starts} starts, engine on {:.0} s, fuel {:.3} kg",
        r.get(Metric::EngineOnTime),
        r.get(Metric::FuelUsed)
    );
    assert!(starts >= 2.0, "the thermostat should cycle: {starts}");
    assert!(min > lo - 0.01 && max < hi + 0.01, "SOC {min}..{max}");
    assert!(
        (r.get(Metric::MinSoc) - min).abs() < 1e-3,
        "{}",
        r.get(Metric::MinSoc)
    );
    // Each start happens with SOC below SOC_min, each stop with SOC above SOC_max
    // (the engine stays on while it cranks, so look at the thermostat edges).
    for i in 1..on.len() {
        if on[i] > 0.5 && on[i - 1] < 0.5 {
            assert!(soc[i] < lo + 1e-3, "engine started at SOC {}", soc[i]);
        }
        if on[i] < 0.5 && on[i - 1] > 0.5 {
            assert!(soc[i] > hi - 1e-3, "engine stopped at SOC {}", soc[i]);
        }
    }
    // Fuel per generated kWh: BSFC near its best island over the generator efficiency.
    let g_per_kwh = 1000.0 * r.get(Metric::FuelUsed) / r.get(Metric::GeneratorEnergy);
    println!("  {g_per_kwh:.0} g per generated kWh");
    assert!((240.0..450.0).contains(&g_per_kwh), "{g_per_kwh}");
}

/// Battery capacity sweep: a larger pack makes a heavier vehicle; as a series
/// hybrid over three UDDS it needs fewer engine starts; as a battery-electric
/// vehicle over one UDDS it ends at a higher SOC (the extra mass costs less
/// energy than the extra capacity stores). The hybrid's final SOC is not
/// monotonic in capacity (the thermostat recharges small packs to SOC_max),
/// so the SOC trend is checked without the engine.
#[test]
fn battery_capacity_sweep_shows_the_expected_trends() {
    let hybrid = cycle_config("udds", Powertrain::SeriesHybrid);
    let electric = cycle_config("udds", Powertrain::Electric);
    let mut rows = Vec::new();
    for cap in [30.0, 60.0, 120.0, 240.0] {
        let mut p = preset("suv").unwrap();
        p.battery.capacity_ah = cap;
        p.battery.initial_soc = 0.7;
        let e = simulate_ok(&p, &electric, None);
        p.maneuver.cycle_repeats = 3.0;
        let h = simulate_ok(&p, &hybrid, None);
        let mass = total_mass(&p, &hybrid);
        let row = (
            cap,
            mass,
            h.get(Metric::EngineStarts),
            e.get(Metric::FinalSoc),
        );
        println!(
            "capacity {cap} A·h: mass {mass:.0} kg, hybrid {} starts (final SOC {:.3}), electric final SOC {:.3}",
            row.2,
            h.get(Metric::FinalSoc),
            row.3
        );
        rows.push(row);
    }
    for w in rows.windows(2) {
        let (a, b) = (w[0], w[1]);
        assert!(b.1 > a.1, "mass must grow with capacity");
        assert!(
            b.2 <= a.2,
            "starts must not grow with capacity: {a:?} {b:?}"
        );
        assert!(b.3 > a.3, "final SOC must grow with capacity: {a:?} {b:?}");
    }
    assert!(rows[0].2 > rows[3].2, "fewer starts for the largest pack");
}

/// Seed 002's vehicle run as the paper ran it: wide-open throttle from rest
/// through the launch clutch and the gearbox. A 160 kW, 1450 kg car reaches
/// 100 km/h in roughly 5–9 s (cars of this power-to-mass ratio, ≈ 110 W/kg,
/// are quoted at 6–8 s), shifting up through the gears on the way, and the
/// engine never exceeds its largest speed.
#[test]
fn seed002_engine_launch_shifts_and_accelerates() {
    let mut p = preset("seed002_engine").unwrap();
    p.maneuver.duration_s = 12.0;
    p.maneuver.target_speed_mps = 100.0 / 3.6;
    let mut cfg = Config::for_maneuver(ManeuverKind::Launch);
    cfg.powertrain = Powertrain::Combustion;
    let r = simulate_ok(&p, &cfg, Some(10));
    let t100 = r.get(Metric::TimeToSpeed);
    let tr = r.trace.as_ref().unwrap();
    let gears = tr.column(Channel::Gear);
    let w = tr.column(Channel::EngineSpeed);
    let top = gears.iter().cloned().fold(0.0, f64::max);
    let wmax = w.iter().cloned().fold(0.0, f64::max);
    println!("seed002 engine launch: 0–100 km/h {t100:.2} s, top gear {top}, peak engine speed {wmax:.0} rad/s");
    assert!((5.0..9.0).contains(&t100), "{t100}");
    assert!(top >= 3.0, "{top}");
    assert!(wmax <= p.engine.max_speed_radps, "{wmax}");
    // The traction limit still holds (dry road, launch): a_x ≤ μ g.
    assert!(r.get(Metric::PeakLongAccel) < 1.02 * G_MPS2);
    let fuel = r.get(Metric::FuelUsed);
    assert!(fuel > 0.0 && fuel < 0.2, "{fuel} kg");
}

/// Seed 002 case 2 with the engine and gearbox (sweeps/seed002_engine_case2_split.toml):
/// on split friction without traction control the Torsen axles out-pull the
/// open ones by a wide margin, as the paper reports (10.7 vs 5 m/s there).
#[test]
fn seed002_engine_split_launch_ranks_torsen_over_open() {
    use diffsweep::reference::{layout_preset, RoadSpec, Surface};
    let mut speeds = Vec::new();
    for name in ["s002_open_open", "s002_torsen_torsen"] {
        let mut p = preset("seed002_engine").unwrap();
        let lp = layout_preset(name).unwrap();
        for (k, v) in lp.sets {
            p.set(k, *v).unwrap();
        }
        p.maneuver.slip_limit = 0.0;
        let mut cfg = Config::for_maneuver(ManeuverKind::Launch);
        cfg.powertrain = Powertrain::Combustion;
        cfg.layout = lp.layout;
        cfg.road = RoadSpec::Split {
            left: Surface::Ice,
            right: Surface::Dry,
        };
        let r = simulate_ok(&p, &cfg, None);
        println!(
            "{name}: final speed {:.2} m/s, peak traction {:.0} N, fuel {:.3} kg",
            r.get(Metric::FinalSpeed),
            r.get(Metric::PeakTraction),
            r.get(Metric::FuelUsed)
        );
        speeds.push(r.get(Metric::FinalSpeed));
    }
    assert!(speeds[1] > 1.3 * speeds[0], "{speeds:?}");
}
