//! Reading a vehicle file.
//!
//! A vehicle file is TOML with optional `name`, `description` and `base` (a
//! preset to start from) and one table per parameter group, keys as in
//! [`crate::PARAMS`]. Anything not given keeps the base's value (or the
//! documented default).

use super::files::{apply_param_tables, FileError, Source};
use crate::params::Params;
use crate::presets::{preset, PRESETS};

/// Read a vehicle file. `depth` guards against `base` cycles.
pub fn load_vehicle(file: &str, text: &str, depth: usize) -> Result<Params, FileError> {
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
    apply_param_tables(&src, table, &mut params, &["name", "description", "base"])?;
    params.validate().map_err(|e| FileError {
        file: file.to_string(),
        line: 0,
        column: 0,
        message: e.to_string(),
    })?;
    Ok(params)
}
