//! Physical and definitional consistency of a parameter set: the relations
//! between parameters that every vehicle must satisfy, each range being fine on
//! its own. One table, [`RULES`]; each rule has a name (quoted in the error),
//! what it requires, and its check. A base vehicle that breaks one is an error
//! when it is loaded or checked (exit 2); a sampled variant that breaks one is
//! `invalid` with the rule in its message. docs/model.md §9 lists them.

use crate::config::{Config, Powertrain};
use crate::params::{ParamError, Params, PARAMS};
use crate::sim::{run_duration_s, BodyGeometry};
use crate::G_MPS2;

/// One consistency rule.
pub struct Rule {
    /// Short name, quoted in the error message.
    pub name: &'static str,
    /// What the rule requires and why it is a hard constraint.
    pub doc: &'static str,
    /// `Err` with the parameter to blame, its value and what was expected.
    pub check: fn(&Params, &Config) -> Result<(), ParamError>,
}

impl std::fmt::Debug for Rule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Rule({})", self.name)
    }
}

/// A broken rule: the parameter to blame, its value and what was expected
/// ([`check_rules`] adds the rule's name).
fn fail(path: &str, value: f64, expected: String) -> Result<(), ParamError> {
    Err(ParamError {
        path: path.into(),
        value,
        expected,
    })
}

/// [`fail`] where `broken` holds (`expected` is only written then), else `Ok`.
fn fail_if(
    broken: bool,
    path: &str,
    value: f64,
    expected: impl FnOnce() -> String,
) -> Result<(), ParamError> {
    if broken {
        fail(path, value, expected())
    } else {
        Ok(())
    }
}

/// Mass the wheels carry: the vehicle plus the traction pack of the
/// powertrains that have one (kg).
fn total_mass_kg(p: &Params, cfg: &Config) -> f64 {
    let pack = if cfg.powertrain.has_battery() {
        p.battery.pack_mass_kg()
    } else {
        0.0
    };
    p.vehicle.mass_kg + pack
}

/// The rules, in the order they are checked.
pub static RULES: &[Rule] = &[
    Rule {
        name: "unsprung_below_sprung",
        doc: "The unsprung mass of a corner is at most the sprung mass it carries: m_u ≤ m_c/2, m_c = m·min(a, b)/(2L) the static mass of the lightest corner (with the pack). Road vehicles have m_u/m_c ≈ 0.1–0.2; above ½ the body would be lighter than its wheels.",
        check: |p, cfg| {
            let v = &p.vehicle;
            let m = total_mass_kg(p, cfg);
            let corner = m * v.cg_to_front_m.min(v.cg_to_rear_m)
                / (2.0 * (v.cg_to_front_m + v.cg_to_rear_m));
            let mu = p.suspension.unsprung_mass_kg;
            fail_if(mu > 0.5 * corner, "suspension.unsprung_mass_kg", mu, || {
                format!(
                    "at most the sprung mass of the lightest corner, {:.1} kg (half its static mass {:.1} kg, from {:.0} kg in all)",
                    0.5 * corner,
                    corner,
                    m
                )
            })
        },
    },
    Rule {
        name: "stands_on_grade",
        doc: "At rest on the road grade α both axles carry load: b·cos α − h_g·sin α > 0 and a·cos α + h_g·sin α > 0 (UAB (3)–(5) with no acceleration); otherwise the vehicle tips over backwards (forwards) before it moves.",
        check: |p, _| {
            let v = &p.vehicle;
            let (s, c) = p.road.grade_rad.sin_cos();
            let front = v.cg_to_rear_m * c - v.cg_height_m * s;
            let rear = v.cg_to_front_m * c + v.cg_height_m * s;
            let tips = front <= 0.0 || rear <= 0.0;
            fail_if(tips, "road.grade_rad", p.road.grade_rad, || {
                let limit = if front <= 0.0 {
                    (v.cg_to_rear_m / v.cg_height_m).atan()
                } else {
                    -(v.cg_to_front_m / v.cg_height_m).atan()
                };
                format!(
                    "a grade the vehicle stands on: within atan(a/h_g) and atan(b/h_g) of level, here {limit:.3} rad with cg_height_m = {}",
                    v.cg_height_m
                )
            })
        },
    },
    Rule {
        name: "wheels_clear",
        doc: "The front and rear wheels of a side do not overlap: wheelbase L = a + b > 2 r_0.",
        check: |p, _| {
            let v = &p.vehicle;
            let l = v.cg_to_front_m + v.cg_to_rear_m;
            let r = p.tire.unloaded_radius_m;
            fail_if(l <= 2.0 * r, "tire.unloaded_radius_m", r, || {
                format!("below half the wheelbase a + b = {l} m (front and rear wheels overlap)")
            })
        },
    },
    Rule {
        name: "tire_holds_static_load",
        doc: "The static load of the heavier axle's wheel compresses the rolling radius by less than half (UAB (13)): m g max(a, b)/L / (a_1 + a_2 p_w) < r_0/2.",
        check: |p, _| {
            let v = &p.vehicle;
            let t = &p.tire;
            let c_z =
                t.radius_stiffness_base_npm + t.radius_stiffness_per_pa * t.inflation_pressure_pa;
            let max_static = v.mass_kg * G_MPS2 * v.cg_to_rear_m.max(v.cg_to_front_m)
                / (v.cg_to_front_m + v.cg_to_rear_m);
            let half_compressed = max_static / c_z > 0.5 * t.unloaded_radius_m;
            let k = t.radius_stiffness_base_npm;
            fail_if(half_compressed, "tire.radius_stiffness_base_npm", k, || {
                format!(
                    "a rolling-radius stiffness a_1 + a_2·p_w above {:.0} N/m, so the static axle load compresses the radius by less than half",
                    2.0 * max_static / t.unloaded_radius_m
                )
            })
        },
    },
    Rule {
        name: "motor_base_speed",
        doc: "The motor's base speed P_peak/T_peak (where constant torque meets constant power) is at most its largest speed.",
        check: |p, _| {
            let m = &p.motor;
            let base_above_max = m.peak_power_w > 0.0
                && m.peak_torque_nm > 0.0
                && m.peak_power_w / m.peak_torque_nm > m.max_speed_radps;
            fail_if(base_above_max, "motor.max_speed_radps", m.max_speed_radps, || {
                format!(
                    "at least the base speed peak_power_w / peak_torque_nm = {:.1} rad/s",
                    m.peak_power_w / m.peak_torque_nm
                )
            })
        },
    },
    Rule {
        name: "step_within_run",
        doc: "The step sim.dt_s is no longer than the run (maneuver.duration_s, or the drive cycle's length times its repeats).",
        check: |p, cfg| {
            let run = run_duration_s(p, cfg);
            fail_if(p.sim.dt_s > run, "sim.dt_s", p.sim.dt_s, || {
                let what = if cfg.cycle.is_some() && cfg.maneuver == crate::ManeuverKind::DriveCycle {
                    "the drive cycle's length"
                } else {
                    "maneuver.duration_s"
                };
                format!("a step no longer than {what} = {run} s")
            })
        },
    },
    Rule {
        name: "soc_band",
        doc: "Series hybrid: the thermostat band is not empty, battery.soc_min < battery.soc_max (UAB (47)–(50)).",
        check: |p, cfg| {
            let b = &p.battery;
            let empty = cfg.powertrain == Powertrain::SeriesHybrid && b.soc_min >= b.soc_max;
            fail_if(empty, "battery.soc_min", b.soc_min, || {
                format!("below battery.soc_max = {}", b.soc_max)
            })
        },
    },
    Rule {
        name: "engine_speeds",
        doc: "Engine (combustion, series hybrid): stall < idle < largest speed, and the speed of maximum power at most the largest speed.",
        check: |p, cfg| {
            let e = &p.engine;
            if !matches!(cfg.powertrain, Powertrain::SeriesHybrid | Powertrain::Combustion) {
                return Ok(());
            }
            let ordered =
                e.stall_speed_radps < e.idle_speed_radps && e.idle_speed_radps < e.max_speed_radps;
            fail_if(!ordered, "engine.idle_speed_radps", e.idle_speed_radps, || {
                format!(
                    "between engine.stall_speed_radps = {} and engine.max_speed_radps = {}",
                    e.stall_speed_radps, e.max_speed_radps
                )
            })?;
            let peak = e.speed_at_max_power_radps;
            fail_if(peak > e.max_speed_radps, "engine.speed_at_max_power_radps", peak, || {
                format!("at most engine.max_speed_radps = {}", e.max_speed_radps)
            })
        },
    },
    Rule {
        name: "genset_speed",
        doc: "Series hybrid: the genset's set speed lies above the engine's idle speed and at most at its largest speed.",
        check: |p, cfg| {
            let (e, gs) = (&p.engine, &p.genset);
            let outside = cfg.powertrain == Powertrain::SeriesHybrid
                && !(gs.speed_radps > e.idle_speed_radps && gs.speed_radps <= e.max_speed_radps);
            fail_if(outside, "genset.speed_radps", gs.speed_radps, || {
                format!(
                    "above engine.idle_speed_radps = {} and at most engine.max_speed_radps = {}",
                    e.idle_speed_radps, e.max_speed_radps
                )
            })
        },
    },
    Rule {
        name: "gear_ratios",
        doc: "Combustion: gear 1 is used, the used ratios decrease, and no gear follows an unused (0) one.",
        check: |p, cfg| {
            if cfg.powertrain != Powertrain::Combustion {
                return Ok(());
            }
            let (ratios, n) = gear_ratios(p);
            if n == 0 {
                return fail("gearbox.gear_1", ratios[0], "a ratio above 0".into());
            }
            for g in 1..6 {
                let rising = g < n && ratios[g] >= ratios[g - 1];
                fail_if(rising, GEAR_PATHS[g], ratios[g], || {
                    format!("below the previous gear's ratio {}", ratios[g - 1])
                })?;
                let after_unused = g >= n && ratios[g] != 0.0;
                fail_if(after_unused, GEAR_PATHS[g], ratios[g], || {
                    "0, since a lower gear is unused (0)".into()
                })?;
            }
            Ok(())
        },
    },
    Rule {
        name: "shift_hysteresis",
        doc: "Combustion: after a light-throttle upshift the engine turns faster than the downshift speed, else the box hunts between two gears.",
        check: |p, cfg| {
            if cfg.powertrain != Powertrain::Combustion {
                return Ok(());
            }
            let gb = &p.gearbox;
            let (ratios, n) = gear_ratios(p);
            let lowest_up = gb.upshift_speed_radps.min(gb.light_upshift_speed_radps);
            let down = gb.downshift_speed_radps;
            for g in 1..n {
                let after = lowest_up * ratios[g] / ratios[g - 1];
                fail_if(after <= down, "gearbox.downshift_speed_radps", down, || {
                    format!(
                        "below the engine speed after a light-throttle upshift into gear {} ({after:.1} rad/s), else the box hunts",
                        g + 1
                    )
                })?;
            }
            Ok(())
        },
    },
    Rule {
        name: "body_stands",
        doc: "The suspension holds the sprung mass up against its own weight: K_φf + K_φr > m_s g cos α h′ (roll about the roll axis) and K_θ > m_s g cos α (h_s − h_θ) (pitch), with the battery pack's mass where the powertrain has one (docs/model.md §2).",
        check: |p, cfg| {
            let pack = if cfg.powertrain.has_battery() {
                p.battery.pack_mass_kg()
            } else {
                0.0
            };
            BodyGeometry::new(p, p.vehicle.mass_kg + pack).map(|_| ())
        },
    },
];

const GEAR_PATHS: [&str; 6] = [
    "gearbox.gear_1",
    "gearbox.gear_2",
    "gearbox.gear_3",
    "gearbox.gear_4",
    "gearbox.gear_5",
    "gearbox.gear_6",
];

/// The six ratios and how many leading ones are used (> 0).
fn gear_ratios(p: &Params) -> ([f64; 6], usize) {
    let gb = &p.gearbox;
    let ratios = [
        gb.gear_1, gb.gear_2, gb.gear_3, gb.gear_4, gb.gear_5, gb.gear_6,
    ];
    let n = ratios.iter().take_while(|r| **r > 0.0).count();
    (ratios, n)
}

/// Every rule of [`RULES`] that applies to `cfg` (the ranges are assumed checked).
pub fn check_rules(p: &Params, cfg: &Config) -> Result<(), ParamError> {
    for r in RULES {
        (r.check)(p, cfg).map_err(|e| ParamError {
            expected: format!("{} (rule `{}`)", e.expected, r.name),
            ..e
        })?;
    }
    Ok(())
}

/// Ranges of every parameter, then the rules: what a variant must pass to be simulated.
pub fn check(p: &Params, cfg: &Config) -> Result<(), ParamError> {
    for d in PARAMS {
        d.check((d.get)(p))?;
    }
    check_rules(p, cfg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::{preset, preset_names};
    use crate::ManeuverKind;

    /// A suspension too soft to hold the body up is refused before a run,
    /// naming the roll (or pitch) stiffness; the pack's mass counts.
    #[test]
    fn a_body_that_cannot_stand_is_refused() {
        let cfg = Config::for_maneuver(ManeuverKind::Launch);
        let mut p = preset("suv").unwrap();
        p.body.roll_stiffness_front_nmprad = 100.0;
        p.body.roll_stiffness_rear_nmprad = 100.0;
        let e = check(&p, &cfg).unwrap_err();
        assert_eq!(e.path, "body.roll_stiffness_front_nmprad");
        assert!(e.expected.contains("rule `body_stands`"), "{e}");
        let mut p = preset("suv").unwrap();
        p.body.pitch_stiffness_nmprad = 1.0;
        assert_eq!(
            check(&p, &cfg).unwrap_err().path,
            "body.pitch_stiffness_nmprad"
        );
        // Just stiff enough without a pack, too soft with the electric pack.
        let mut p = preset("suv").unwrap();
        let bare = BodyGeometry::new(&p, p.vehicle.mass_kg).unwrap();
        let gravity = p.body.roll_stiffness_front_nmprad + p.body.roll_stiffness_rear_nmprad
            - bare.roll_stiffness_net;
        p.body.roll_stiffness_front_nmprad = 0.5 * gravity * 1.001;
        p.body.roll_stiffness_rear_nmprad = 0.5 * gravity * 1.001;
        assert!(check(&p, &cfg).is_ok());
        let electric = Config {
            powertrain: Powertrain::Electric,
            ..cfg
        };
        assert!(check(&p, &electric).is_err());
    }

    #[test]
    fn presets_pass_every_rule_with_every_powertrain() {
        for name in preset_names() {
            let p = preset(name).unwrap();
            for pt in [
                Powertrain::Ideal,
                Powertrain::Electric,
                Powertrain::SeriesHybrid,
            ] {
                let cfg = Config {
                    powertrain: pt,
                    ..Config::for_maneuver(ManeuverKind::DriveCycle)
                };
                check(&p, &cfg).unwrap_or_else(|e| panic!("{name} {pt}: {e}"));
            }
        }
        let cfg = Config {
            powertrain: Powertrain::Combustion,
            ..Config::default()
        };
        check(&preset("seed002_engine").unwrap(), &cfg).unwrap();
    }

    /// The car: 772 kg with 3197 kg of unsprung mass per corner.
    #[test]
    fn heavy_unsprung_mass_is_rejected_with_the_rule() {
        let mut p = Params::default();
        p.vehicle.mass_kg = 772.0;
        p.suspension.unsprung_mass_kg = 3197.0;
        let e = check(&p, &Config::default()).unwrap_err();
        assert_eq!(e.path, "suspension.unsprung_mass_kg");
        assert!(e.to_string().contains("unsprung_below_sprung"), "{e}");
    }

    #[test]
    fn each_rule_can_fail() {
        let cfg = Config::default();
        let mut p = Params::default();
        p.road.grade_rad = 0.6;
        p.vehicle.cg_height_m = 3.0;
        assert!(check(&p, &cfg)
            .unwrap_err()
            .expected
            .contains("stands_on_grade"));
        let mut p = Params::default();
        p.tire.unloaded_radius_m = 1.5;
        assert!(check(&p, &cfg)
            .unwrap_err()
            .expected
            .contains("wheels_clear"));
        let mut p = Params::default();
        p.battery.soc_min = 0.9;
        let hybrid = Config {
            powertrain: Powertrain::SeriesHybrid,
            ..Config::default()
        };
        assert!(check(&p, &cfg).is_ok());
        assert!(check(&p, &hybrid)
            .unwrap_err()
            .expected
            .contains("soc_band"));
    }
}
