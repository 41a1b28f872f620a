//! The benches' workload: the suv preset with its mass and cornering
//! stiffness spread a little, so that the work of the variants is not
//! identical.

use diffsweep_reference::{preset, Config, Layout, ManeuverKind, RunOptions, Variant};

/// `n` variants of a `kind` maneuver of `duration_s` on `layout`; a
/// maneuver other than a launch starts at 80 km/h and steers from 0.2 s.
pub fn variants_with(
    kind: ManeuverKind,
    n: usize,
    duration_s: f64,
    layout: Layout,
) -> Vec<Variant> {
    let base = preset("suv").expect("suv preset");
    (0..n)
        .map(|i| {
            let mut p = base;
            p.vehicle.mass_kg = 1900.0 + (i % 97) as f64 * 3.0;
            p.set(
                "tire.cornering_stiffness_n_per_rad",
                80000.0 + (i % 89) as f64 * 200.0,
            )
            .expect("a parameter");
            p.maneuver.duration_s = duration_s;
            if kind != ManeuverKind::Launch {
                p.maneuver.initial_speed_mps = 80.0 / 3.6;
                p.maneuver.steer_start_s = 0.2;
            }
            let mut config = Config::for_maneuver(kind);
            config.layout = layout;
            Variant {
                params: p,
                config,
                options: RunOptions::default(),
            }
        })
        .collect()
}
