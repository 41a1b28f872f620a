//! Reading a vehicle file.
//!
//! A vehicle file is TOML with optional `name`, `description` and `base` (a
//! preset to start from) and one table per parameter group, keys as in
//! [`crate::PARAMS`], plus the user tables `motor.efficiency_map`,
//! `engine.fuel_map` and `battery.soc_table` ([`super::maps`]). Anything not
//! given keeps the base's value (or the documented default).

use std::path::{Path, PathBuf};

use super::files::{apply_param_tables_except, key_span, FileError, Source};
use super::maps::{read_maps, MAP_KEYS};
use crate::params::Params;
use crate::presets::{preset, PRESETS};

/// Read a vehicle file. `depth` guards against `base` cycles.
pub fn load_vehicle(file: &str, text: &str, depth: usize) -> Result<Params, FileError> {
    load_vehicle_with_inputs(file, text, depth).map(|(p, _)| p)
}

/// Read a vehicle file and list the table files it named (CSV, resolved
/// relative to the vehicle file's folder).
pub fn load_vehicle_with_inputs(
    file: &str,
    text: &str,
    depth: usize,
) -> Result<(Params, Vec<PathBuf>), FileError> {
    let src = Source { name: file, text };
    let doc = src.parse()?;
    let table = doc.get_ref();
    let mut params = Params::default();
    for key in ["name", "description"] {
        if let Some(v) = table.get(key) {
            src.string(key, v)?;
        }
    }
    if let Some(b) = table.get("base") {
        let base = src.string("base", b)?;
        if depth > 4 {
            return Err(src.error(b.span(), "`base` chain too deep (a cycle?)"));
        }
        let p = PRESETS
            .iter()
            .find(|p| p.name == base)
            .ok_or_else(|| src.error(b.span(), preset(base).err().unwrap_or_default()))?;
        params = load_vehicle(&format!("<preset {}>", p.name), p.text, depth + 1)?;
    }
    apply_param_tables_except(
        &src,
        table,
        &mut params,
        &["name", "description", "base"],
        &MAP_KEYS,
    )?;
    let dir = Path::new(file).parent().unwrap_or(Path::new(""));
    let mut inputs = Vec::new();
    let maps = read_maps(&src, table, dir, &mut inputs)?;
    params.maps = crate::maps::ComponentMaps {
        motor: maps.motor.or(params.maps.motor),
        fuel: maps.fuel.or(params.maps.fuel),
        battery: maps.battery.or(params.maps.battery),
    };
    // A rule between parameters is reported at the key of the parameter it
    // names, where this file gives it.
    params
        .validate()
        .map_err(|e| match key_span(table, &e.path) {
            Some(span) => src.error(span, e.to_string()),
            None => FileError {
                file: file.to_string(),
                line: 0,
                column: 0,
                message: e.to_string(),
            },
        })?;
    Ok((params, inputs))
}
