//! Run every maneuver once with the `suv` preset and print its metrics.
//!
//! `cargo run --release -p diffsweep-reference --example maneuvers [VEHICLE]`

use diffsweep_reference::*;

fn main() {
    let vehicle = std::env::args().nth(1).unwrap_or_else(|| "suv".into());
    let base = match preset(&vehicle) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    for (kind, _, _) in ManeuverKind::ALL {
        let mut p = base;
        let cfg = Config::for_maneuver(*kind);
        match kind {
            ManeuverKind::Launch => {}
            ManeuverKind::CoastDown => p.maneuver.initial_speed_mps = 30.0,
            ManeuverKind::SteadyTurn => {
                p.maneuver.initial_speed_mps = 14.0;
                p.maneuver.duration_s = 20.0;
            }
            _ => p.maneuver.initial_speed_mps = 80.0 / 3.6,
        }
        let t0 = std::time::Instant::now();
        let r = simulate::<f64>(&p, &cfg, &RunOptions::default());
        let el = t0.elapsed().as_secs_f64();
        println!(
            "== {} ({}; {} steps in {:.3} s = {:.2} M steps/s)",
            kind,
            r.status.name(),
            r.steps,
            el,
            r.steps as f64 / el / 1e6
        );
        for (d, v) in METRICS.iter().zip(r.metrics.iter()) {
            println!("   {:<28} {:>12.5}", d.name, v);
        }
    }
}
