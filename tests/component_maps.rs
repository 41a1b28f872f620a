//! User tables of vehicle files (docs/sweeps.md, "User tables"; docs/model.md
//! §10): the motor efficiency map, the engine fuel map and the battery's SOC
//! table, read from CSV or inline TOML.
//!
//! - A user motor map equal to the built-in shape (written here from the
//!   built-in constants) gives bit-identical metrics on a UDDS sweep.
//! - A map of another shape: the run's motor loss and battery energy equal
//!   what this file's own bilinear interpolation of the same map predicts
//!   over the traced operating points (every step traced), and the change of
//!   the battery energy from the built-in map is the change of the predicted
//!   motor loss.
//! - A flat OCV and constant-resistance SOC table: the battery loss and the
//!   final SOC equal the closed form I = 2P/(V + √(V² − 4RP)) over the traced
//!   terminal power.
//! - A fuel-flow map on a combustion car: the fuel used equals this file's
//!   integration of the map over the traced engine torque and speed.
//!
//! Tolerances: the predictions use the run's own traced values in f64, so they
//! differ from the run only by the rounding of a differently ordered
//! interpolation and of the (compensated) metric sums over ~40 000 steps:
//! relative 1e-9 of the integral.

mod common;

use std::path::Path;

use common::Dir;
use diffsweep::reference::powertrain::{MOTOR_MAP, MOTOR_MAP_SPEED, MOTOR_MAP_TORQUE};
use diffsweep::reference::{simulate_batch, Channel, Metric, RunOptions, Variant, VariantResult};

/// A 40 s cycle: pull away, cruise at 15 m/s, brake, stand.
const SHORT_CYCLE: &str = "time_s,speed_mps\n0,0\n2,0\n12,15\n22,15\n30,5\n36,0\n40,0\n";

/// A sweep over `vehicle.toml` and `cycle` in `dir`: two layouts, `samples`
/// battery capacities.
fn sweep_text(powertrain: &str, cycle: &str, samples: u32) -> String {
    format!(
        "name = \"maps\"\nseed = 5\nsamples = {samples}\nvehicle = \"vehicle.toml\"\npowertrain = \"{powertrain}\"\n\
         [maneuver]\nkind = \"drive_cycle\"\ncycle = \"{cycle}\"\n\
         [layouts]\nopen = \"open\"\ntorsen = \"s002_torsen_torsen\"\n\
         [vary]\n\"battery.capacity_ah\" = {{ uniform = [120.0, 300.0] }}\n"
    )
}

/// The variants of a sweep file, every step traced if `traced`.
fn variants(dir: &Path, text: &str, traced: bool) -> Vec<Variant> {
    let sweep = diffsweep::sweep::parse("s.toml", text, dir).unwrap_or_else(|e| panic!("{e}"));
    let plan = diffsweep::sweep::Plan::new(sweep);
    let opts = |_| RunOptions {
        trace_decimation: traced.then_some(1),
    };
    plan.variants(0..plan.n_variants(), &opts)
        .into_iter()
        .map(|s| s.variant)
        .collect()
}

fn run(dir: &Path, text: &str, traced: bool) -> Vec<VariantResult> {
    let r = simulate_batch(&variants(dir, text, traced));
    for x in &r {
        assert!(x.message.is_none(), "{:?}", x.message);
    }
    r
}

/// The sweep `text` run with the preset `suv` as it is, then with `d`'s
/// `motor.csv` as its motor map.
fn builtin_and_user_map(
    d: &Dir,
    text: &str,
    traced: bool,
) -> (Vec<VariantResult>, Vec<VariantResult>) {
    d.file("vehicle.toml", "base = \"suv\"\n");
    let builtin = run(&d.0, text, traced);
    d.file(
        "vehicle.toml",
        "base = \"suv\"\n[motor]\nefficiency_map = \"motor.csv\"\n",
    );
    (builtin, run(&d.0, text, traced))
}

fn metric(r: &VariantResult, m: Metric) -> f64 {
    r.metrics[m as usize]
}

/// The built-in motor map as a user CSV: absolute efficiencies (the relative
/// shape times the suv's peak efficiency 0.95) on the built-in fraction axes.
fn builtin_motor_csv() -> String {
    let speeds: Vec<String> = MOTOR_MAP_SPEED.iter().map(|x| x.to_string()).collect();
    let mut s = format!(
        "# the built-in shape\nefficiency @ torque_fraction x speed_fraction,{}\n",
        speeds.join(",")
    );
    for (t, row) in MOTOR_MAP_TORQUE.iter().zip(MOTOR_MAP) {
        let vals: Vec<String> = row.iter().map(|x| (x * 0.95).to_string()).collect();
        s += &format!("{t},{}\n", vals.join(","));
    }
    s
}

#[test]
fn a_user_map_equal_to_the_built_in_shape_gives_identical_results() {
    let d = Dir::new("maps-identity");
    d.file("motor.csv", &builtin_motor_csv());
    let text = sweep_text("electric", "udds", 1);
    let (builtin, user) = builtin_and_user_map(&d, &text, false);
    assert!(variants(&d.0, &text, false)[0].params.maps.motor.is_some());
    assert_eq!(builtin.len(), 2);
    for (b, u) in builtin.iter().zip(&user) {
        let bits = |r: &VariantResult| r.metrics.map(f64::to_bits);
        assert_eq!(bits(b), bits(u), "{:?}\n{:?}", b.metrics, u.metrics);
        assert!(metric(b, Metric::MotorLoss) > 0.0);
    }
}

/// This file's own map: rows of torque (N·m), columns of speed (rad/s).
struct TestMap {
    torque: Vec<f64>,
    speed: Vec<f64>,
    eta: Vec<Vec<f64>>,
}

/// Bilinear interpolation clamped at the edges, written independently of
/// the model's (index by search, weights by the fraction of the cell).
fn interpolate(axis: &[f64], x: f64) -> (usize, f64) {
    let x = x.clamp(axis[0], axis[axis.len() - 1]);
    let i = axis
        .windows(2)
        .position(|w| x <= w[1])
        .unwrap_or(axis.len() - 2);
    (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
}

impl TestMap {
    fn at(&self, t: f64, w: f64) -> f64 {
        let (i, a) = interpolate(&self.torque, t);
        let (j, b) = interpolate(&self.speed, w);
        let e = &self.eta;
        (1.0 - a) * ((1.0 - b) * e[i][j] + b * e[i][j + 1])
            + a * ((1.0 - b) * e[i + 1][j] + b * e[i + 1][j + 1])
    }

    fn csv(&self, value: &str) -> String {
        let mut s = format!(
            "{value} @ torque_nm x speed_rpm,{}\n",
            self.speed
                .iter()
                .map(|w| (w * 30.0 / std::f64::consts::PI).to_string())
                .collect::<Vec<_>>()
                .join(",")
        );
        for (t, row) in self.torque.iter().zip(&self.eta) {
            let vals: Vec<String> = row.iter().map(|x| x.to_string()).collect();
            s += &format!("{t},{}\n", vals.join(","));
        }
        s
    }
}

/// A map unlike the built-in one: low efficiency at light load, a sweet spot
/// at mid torque and speed. Speeds in rpm steps of 1000 (converted to rad/s).
fn odd_motor_map() -> TestMap {
    let rpm = [0.0, 1000.0, 2000.0, 4000.0, 8000.0, 16000.0];
    TestMap {
        torque: vec![0.0, 50.0, 150.0, 400.0, 720.0],
        speed: rpm
            .iter()
            .map(|r| r * std::f64::consts::PI / 30.0)
            .collect(),
        eta: vec![
            vec![0.50, 0.55, 0.60, 0.62, 0.60, 0.55],
            vec![0.60, 0.78, 0.85, 0.88, 0.86, 0.80],
            vec![0.65, 0.80, 0.86, 0.88, 0.86, 0.80],
            vec![0.60, 0.78, 0.85, 0.87, 0.85, 0.80],
            vec![0.55, 0.75, 0.84, 0.86, 0.85, 0.80],
        ],
    }
}

/// ∫ (P_elec − T ω) dt over a trace of every step (kWh), P_elec = Tω/η
/// motoring and Tω·η generating.
fn predicted_motor_loss_kwh(r: &VariantResult, eta: &dyn Fn(f64, f64) -> f64, dt: f64) -> f64 {
    let tr = r.trace.as_ref().expect("traced");
    let (tq, w) = (
        tr.column(Channel::MotorTorque),
        tr.column(Channel::MotorSpeed),
    );
    let mut sum = 0.0;
    for (t, w) in tq.iter().zip(&w) {
        let p = t * w;
        let e = eta(t.abs(), w.abs());
        let p_elec = if p >= 0.0 { p / e } else { p * e };
        sum += (p_elec - p) * dt;
    }
    sum / 3.6e6
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs().max(1e-12),
        "{what}: run {a} vs predicted {b} (rel {:.2e})",
        (a - b).abs() / b.abs()
    );
}

/// A folder with the short cycle and `odd_motor_map` as `motor.csv`, the
/// map, and an electric sweep over them.
fn odd_map_on_the_short_cycle(tag: &str) -> (Dir, TestMap, String) {
    let d = Dir::new(tag);
    d.file("short.csv", SHORT_CYCLE);
    let map = odd_motor_map();
    d.file("motor.csv", &map.csv("efficiency"));
    (d, map, sweep_text("electric", "short.csv", 1))
}

#[test]
fn a_different_motor_map_changes_the_energy_by_the_predicted_loss() {
    let (d, map, text) = odd_map_on_the_short_cycle("maps-motor");
    let (builtin, user) = builtin_and_user_map(&d, &text, true);
    let dt = 0.001;
    let (tpk, wmax, peak) = (720.0, 1600.0, 0.95);
    let builtin_eta = |t: f64, w: f64| {
        let m = TestMap {
            torque: MOTOR_MAP_TORQUE.iter().map(|x| x * tpk).collect(),
            speed: MOTOR_MAP_SPEED.iter().map(|x| x * wmax).collect(),
            eta: MOTOR_MAP
                .iter()
                .map(|r| r.map(|x| x * peak).to_vec())
                .collect(),
        };
        m.at(t, w)
    };
    for (b, u) in builtin.iter().zip(&user) {
        let pred_b = predicted_motor_loss_kwh(b, &builtin_eta, dt);
        let pred_u = predicted_motor_loss_kwh(u, &|t, w| map.at(t, w), dt);
        close(
            metric(b, Metric::MotorLoss),
            pred_b,
            1e-9,
            "built-in motor loss",
        );
        close(
            metric(u, Metric::MotorLoss),
            pred_u,
            1e-9,
            "user motor loss",
        );
        // The map moves the loss by a visible amount, and the battery energy
        // by that amount plus the change in I²R loss of the terminal power.
        assert!(
            (pred_u - pred_b).abs() > 0.05 * pred_b,
            "{pred_u} vs {pred_b}"
        );
        let trace_b = b.trace.as_ref().unwrap().column(Channel::MotorTorque);
        let trace_u = u.trace.as_ref().unwrap().column(Channel::MotorTorque);
        let same_points = trace_b == trace_u;
        let d_energy = metric(u, Metric::BatteryEnergy) - metric(b, Metric::BatteryEnergy);
        if same_points {
            close(d_energy, pred_u - pred_b, 1e-7, "battery energy change");
        }
        assert!(same_points, "the map changed the operating points");
    }
}

#[test]
fn a_flat_ocv_table_gives_the_closed_form_battery_current() {
    let d = Dir::new("maps-battery");
    d.file("short.csv", SHORT_CYCLE);
    d.file(
        "cell.csv",
        "# flat OCV, constant resistance\nsoc,ocv_v,resistance_ohm\n0,360,0.08\n0.5,360,0.08\n1,360,0.08\n",
    );
    d.file(
        "vehicle.toml",
        "base = \"suv\"\n[battery]\nsoc_table = \"cell.csv\"\n",
    );
    let v = variants(&d.0, &sweep_text("electric", "short.csv", 1), true);
    let r = simulate_batch(&v);
    let dt = 0.001;
    for (x, var) in r.iter().zip(&v) {
        let b = &var.params.battery;
        let tr = x.trace.as_ref().unwrap();
        let (volts, ohm, cap_as) = (360.0, 0.08, b.capacity_ah * 3600.0);
        let (mut loss, mut soc) = (0.0, b.initial_soc);
        for p in tr.column(Channel::BatteryPower) {
            let i = 2.0 * p / (volts + (volts * volts - 4.0 * ohm * p).max(0.0).sqrt());
            loss += i * i * ohm * dt;
            let eta = if i < 0.0 { b.coulombic_efficiency } else { 1.0 };
            soc -= eta * i * dt / cap_as;
        }
        close(
            metric(x, Metric::BatteryLoss),
            loss / 3.6e6,
            1e-9,
            "battery loss",
        );
        close(metric(x, Metric::FinalSoc), soc, 1e-12, "final SOC");
        assert!(loss > 0.0);
    }
}

#[test]
fn a_fuel_flow_map_gives_the_integrated_fuel() {
    let d = Dir::new("maps-fuel");
    d.file("short.csv", SHORT_CYCLE);
    // Fuel flow (g/s) over engine torque (N·m) × speed (rpm).
    let map = TestMap {
        torque: vec![0.0, 50.0, 100.0, 200.0, 400.0],
        speed: [600.0, 1500.0, 3000.0, 6500.0]
            .iter()
            .map(|r| r * std::f64::consts::PI / 30.0)
            .collect(),
        eta: vec![
            vec![0.15, 0.30, 0.60, 1.30],
            vec![0.80, 1.90, 3.80, 8.50],
            vec![1.50, 3.70, 7.40, 16.0],
            vec![2.90, 7.20, 14.5, 31.0],
            vec![5.80, 14.2, 28.8, 60.0],
        ],
    };
    d.file("fuel.csv", &map.csv("fuel_gps"));
    d.file(
        "vehicle.toml",
        "base = \"suv\"\n[engine]\nfuel_map = \"fuel.csv\"\n",
    );
    let r = run(&d.0, &sweep_text("combustion", "short.csv", 1), true);
    let dt = 0.001;
    for x in &r {
        let tr = x.trace.as_ref().unwrap();
        let on = tr.column(Channel::EngineOn);
        let tq = tr.column(Channel::MotorTorque);
        let w = tr.column(Channel::EngineSpeed);
        let mut fuel_g = 0.0;
        for k in 0..on.len() {
            if on[k] == 1.0 {
                fuel_g += map.at(tq[k].max(0.0), w[k]) * dt;
            }
        }
        close(
            metric(x, Metric::FuelUsed),
            fuel_g / 1000.0,
            1e-9,
            "fuel used",
        );
        assert!(fuel_g > 1.0, "{fuel_g} g");
    }
}

#[test]
fn inline_tables_equal_their_csv_twins() {
    let (d, map, text) = odd_map_on_the_short_cycle("maps-inline");
    d.file(
        "vehicle.toml",
        "base = \"suv\"\n[motor]\nefficiency_map = \"motor.csv\"\n",
    );
    let csv = variants(&d.0, &text, false);
    let rows: Vec<String> = map
        .eta
        .iter()
        .map(|r| {
            format!(
                "[{}]",
                r.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    let rpm: Vec<String> = map
        .speed
        .iter()
        .map(|w| (w * 30.0 / std::f64::consts::PI).to_string())
        .collect();
    let torque: Vec<String> = map.torque.iter().map(|x| x.to_string()).collect();
    d.file(
        "vehicle.toml",
        &format!(
            "base = \"suv\"\n[motor.efficiency_map]\ntorque_nm = [{}]\nspeed_rpm = [{}]\nefficiency = [{}]\n",
            torque.join(", "),
            rpm.join(", "),
            rows.join(", ")
        ),
    );
    let inline = variants(&d.0, &text, false);
    let (a, b) = (
        csv[0].params.maps.motor.unwrap(),
        inline[0].params.maps.motor.unwrap(),
    );
    assert_eq!(a.values, b.values);
    assert_eq!(a.torque, b.torque);
    assert_eq!(a.speed, b.speed);
}

#[test]
fn the_scaling_parameters_scale_relative_tables_only() {
    let d = Dir::new("maps-scale");
    d.file("short.csv", SHORT_CYCLE);
    let map = odd_motor_map();
    d.file("motor.csv", &map.csv("efficiency"));
    d.file("rel.csv", &map.csv("efficiency_relative"));
    let text = |file: &str, peak: f64| {
        format!("base = \"suv\"\n[motor]\npeak_efficiency = {peak}\nefficiency_map = \"{file}\"\n")
    };
    let loss = |vehicle: String| {
        d.file("vehicle.toml", &vehicle);
        let r = run(&d.0, &sweep_text("electric", "short.csv", 1), false);
        metric(&r[0], Metric::MotorLoss)
    };
    // Absolute efficiencies: motor.peak_efficiency has no effect.
    assert_eq!(loss(text("motor.csv", 0.95)), loss(text("motor.csv", 0.7)));
    // Relative ones are multiplied by it: a lower peak, a larger loss.
    assert!(loss(text("rel.csv", 0.7)) > 1.2 * loss(text("rel.csv", 0.95)));
}

#[test]
fn the_shipped_example_map_loads_and_runs() {
    let sweep = diffsweep::sweep::load(Path::new("sweeps/udds_measured_motor.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let inputs: Vec<String> = sweep
        .input_files()
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        inputs.iter().any(|p| p.ends_with("pm25_motor.csv")),
        "{inputs:?}"
    );
    let plan = diffsweep::sweep::Plan::new(sweep);
    let v = plan.variant(0).variant;
    let m = v.params.maps.motor.expect("the example's motor map");
    assert_eq!((m.torque.len(), m.speed.len()), (11, 10));
    assert!(m.values.iter().all(|e| (0.68..0.90).contains(e)));
}

mod bad_sweeps;

/// Each bad table: `check` exits 2 with file:line:column and what was
/// expected, and writes nothing.
#[test]
fn bad_tables_are_named_with_file_and_line() {
    for b in bad_sweeps::BAD_TABLES {
        let d = Dir::new(b.tag);
        d.file("car.toml", b.vehicle);
        if !b.csv.is_empty() {
            d.file("table.csv", b.csv);
        }
        let sweep = d.file(
            "sweep.toml",
            &bad_sweeps::GOOD.replace("vehicle = \"suv\"", "vehicle = \"car.toml\""),
        );
        let out = d.0.join("out.parquet");
        let o = common::run_sweep(&sweep, &out, &["--quiet", "--backend", "cpu"]);
        let err = common::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", b.tag);
        assert!(
            err.contains(b.at),
            "{}: expected `{}` in: {err}",
            b.tag,
            b.at
        );
        for s in b.says {
            assert!(err.contains(s), "{}: expected `{s}` in: {err}", b.tag);
        }
        assert!(!out.exists(), "{}", b.tag);
    }
}

/// A table longer than the GPU's axis limit is refused on `--backend gpu`
/// (exit 2, naming the file and axis, nothing written) and runs on the CPU.
#[test]
fn a_table_beyond_the_gpu_limit_is_refused_on_the_gpu_backend() {
    let d = Dir::new("maps-gpu-limit");
    let speeds: Vec<String> = (0..70).map(|k| (25 * k).to_string()).collect();
    let mut csv = format!(
        "efficiency @ torque_nm x speed_radps,{}\n",
        speeds.join(",")
    );
    for t in [0, 100, 400, 800] {
        csv += &format!("{t}{}\n", ",0.9".repeat(70));
    }
    d.file("big.csv", &csv);
    d.file(
        "car.toml",
        "base = \"suv\"\n[motor]\nefficiency_map = \"big.csv\"\n",
    );
    let sweep = d.file(
        "s.toml",
        "samples = 2\nvehicle = \"car.toml\"\npowertrain = \"electric\"\n[maneuver]\nkind = \"launch\"\nduration_s = 0.2\n[layouts]\nopen = \"open\"\n",
    );
    let out = d.0.join("out.parquet");
    let o = common::run_sweep(&sweep, &out, &["--quiet", "--backend", "gpu"]);
    let err = common::stderr(&o);
    if err.contains("no usable GPU adapter") && std::env::var_os("CI").is_none() {
        eprintln!("\n**************** SKIPPED (GPU part): no GPU adapter ****************\n{err}");
    } else {
        assert_eq!(o.status.code(), Some(2), "{err}");
        for s in ["big.csv", "speed axis has 70 points", "at most 65"] {
            assert!(err.contains(s), "expected `{s}` in: {err}");
        }
        assert!(!out.exists());
    }
    common::run_sweep_ok(&sweep, &out, &["--quiet", "--backend", "cpu"]);
    assert!(out.exists());
}
