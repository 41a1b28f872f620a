//! Run the SUV preset over a shipped drive cycle and print the energy metrics.
//!
//! `cargo run --release -p diffsweep-reference --example drive_cycle -- udds electric [repeats]`

use diffsweep_reference::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cycle = args.get(1).map(String::as_str).unwrap_or("udds");
    let pt = args.get(2).map(String::as_str).unwrap_or("electric");
    let repeats: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let preset_name = args.get(4).map(String::as_str).unwrap_or("suv");
    let mut p = preset(preset_name).expect("preset");
    p.maneuver.cycle_repeats = repeats;
    if let Some(soc) = args.get(5).and_then(|s| s.parse().ok()) {
        p.battery.initial_soc = soc;
    }
    let mut cfg = Config::for_maneuver(ManeuverKind::DriveCycle);
    cfg.cycle = Some(builtin_cycle(cycle).expect("cycle name"));
    cfg.powertrain = Powertrain::parse(pt).expect("powertrain");
    let t0 = std::time::Instant::now();
    let r = simulate::<f64>(&p, &cfg, &RunOptions::default());
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "status {:?} {:?}, {} steps in {secs:.2} s ({:.2} M steps/s)",
        r.status,
        r.message,
        r.steps,
        r.steps as f64 / secs / 1e6
    );
    for (d, v) in METRICS.iter().zip(r.metrics.iter()) {
        println!("{:32} {v:>14.6} {}", d.name, d.unit);
    }
}
