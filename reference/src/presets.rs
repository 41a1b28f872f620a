//! Vehicle presets: vehicle files shipped inside the crate (`reference/presets/`),
//! read by [`crate::io::vehicle`].

use crate::io::vehicle::load_vehicle;
use crate::params::Params;

/// A named vehicle.
#[derive(Clone, Debug)]
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    pub text: &'static str,
}

/// The built-in vehicles.
pub static PRESETS: &[Preset] = &[
    Preset {
        name: "suv",
        description: "mid-size 4WD electric SUV, 2050 kg, 260 kW (the parameter defaults)",
        text: include_str!("../presets/suv.toml"),
    },
    Preset {
        name: "sedan",
        description: "mid-size 4WD electric sedan tuned near neutral (per-axle tires and roll stiffness), 1550 kg, 200 kW",
        text: include_str!("../presets/sedan.toml"),
    },
    Preset {
        name: "seed002",
        description:
            "the 4WD vehicle of seed 002 Table 3: 1450 kg, a 1.5 m, b 1.7 m, h 0.45 m, 160 kW",
        text: include_str!("../presets/seed002.toml"),
    },
    Preset {
        name: "seed002_engine",
        description:
            "the seed 002 vehicle with its 160 kW generic engine, launch clutch and five-speed gearbox (powertrain = combustion)",
        text: include_str!("../presets/seed002_engine.toml"),
    },
];

/// The names of the built-in vehicles.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.name).collect()
}

/// Parameters of a built-in vehicle.
pub fn preset(name: &str) -> Result<Params, String> {
    match PRESETS.iter().find(|p| p.name == name) {
        Some(p) => {
            load_vehicle(&format!("<preset {}>", p.name), p.text, 0).map_err(|e| e.to_string())
        }
        None => {
            let hint = crate::io::files::did_you_mean(name, PRESETS.iter().map(|p| p.name));
            Err(format!(
                "unknown vehicle preset `{name}`{hint}; expected one of: {}",
                preset_names().join(", ")
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_load_and_validate() {
        for p in PRESETS {
            preset(p.name).unwrap();
        }
    }

    #[test]
    fn seed002_matches_table_3() {
        let p = preset("seed002").unwrap();
        assert_eq!(p.vehicle.mass_kg, 1450.0);
        assert_eq!(p.vehicle.cg_to_front_m, 1.5);
        assert_eq!(p.vehicle.cg_to_rear_m, 1.7);
        assert_eq!(p.vehicle.cg_height_m, 0.45);
        assert_eq!(p.vehicle.rolling_resistance, 0.018);
        assert_eq!(p.vehicle.drag_coefficient, 0.4);
        assert_eq!(p.vehicle.frontal_area_m2, 2.6);
        assert_eq!(p.vehicle.air_density_kgpm3, 1.18);
        assert_eq!(p.motor.peak_power_w, 160000.0);
    }

    #[test]
    fn presets_set_their_body_and_axles() {
        let suv = preset("suv").unwrap();
        assert_eq!(suv.body, crate::params::Body::default());
        let sedan = preset("sedan").unwrap();
        assert_eq!(sedan.tire_axle(0).cornering_stiffness_n_per_rad, 75000.0);
        assert_eq!(sedan.tire_axle(1).cornering_stiffness_n_per_rad, 78000.0);
        assert_eq!(sedan.body.roll_stiffness_front_nmprad, 52400.0);
        let seed = preset("seed002").unwrap();
        assert_eq!(seed.body.roll_stiffness_rear_nmprad, 43000.0);
        assert_eq!(seed.body.roll_centre_height_front_m, 0.08);
    }

    #[test]
    fn errors_have_locations_and_hints() {
        let e = load_vehicle("v.toml", "[vehicle]\nmas_kg = 3\n", 0).unwrap_err();
        assert_eq!((e.line, e.column), (2, 1));
        assert!(e.message.contains("did you mean `vehicle.mass_kg`"), "{e}");
        let e = load_vehicle("v.toml", "[vehicle]\nmass_kg = -3\n", 0).unwrap_err();
        assert!(
            e.message.contains("vehicle.mass_kg") && e.message.contains("[50, 100000]"),
            "{e}"
        );
        let e = load_vehicle("v.toml", "[vehicle]\nmass_kg = \"heavy\"\n", 0).unwrap_err();
        assert!(e.message.contains("must be a number"), "{e}");
        let e = load_vehicle("v.toml", "base = \"suvv\"\n", 0).unwrap_err();
        assert!(e.message.contains("did you mean `suv`"), "{e}");
    }
}
