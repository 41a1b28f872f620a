//! The files a sweep names: a vehicle (preset or TOML file) and a drive
//! cycle (shipped or CSV file), each relative to the sweep file.

use std::ops::Range;
use std::path::Path;

use diffsweep_reference::cycle::{builtin_names, intern};
use diffsweep_reference::files::strip_bom;
use diffsweep_reference::{
    builtin_cycle, load_vehicle_with_inputs, preset, DriveCycle, FileError, Params, PRESETS,
};

use super::reader::{hint, Reader};

/// A value naming either a built-in (checked by the caller first) or a file
/// relative to the sweep file: the file's path and text, or the error for an
/// unknown name (`unknown`, the built-ins `names`, what they are `builtin`)
/// or an unreadable file (`file`). A value is taken for a path if it ends in
/// `.ext` or contains a path separator.
struct Named<'n> {
    unknown: &'n str,
    builtin: &'n str,
    names: &'n [&'n str],
    file: &'n str,
    ext: &'n str,
}

fn read_named_file(
    rd: &Reader<'_>,
    s: &str,
    span: Range<usize>,
    dir: &Path,
    n: Named<'_>,
) -> Result<(std::path::PathBuf, String), FileError> {
    let looks_like_path =
        s.ends_with(&format!(".{}", n.ext)) || s.contains('/') || s.contains('\\');
    if !looks_like_path {
        return Err(rd.err(
            span,
            format!(
                "unknown {} `{s}`{}; expected {} ({}) or the path of a {} ending in .{}",
                n.unknown,
                hint(s, n.names),
                n.builtin,
                n.names.join(", "),
                n.file,
                n.ext
            ),
        ));
    }
    let path = dir.join(s);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        rd.err(
            span,
            format!("cannot read {} `{}`: {e}", n.file, path.display()),
        )
    })?;
    rd.inputs.borrow_mut().push(path.clone());
    Ok((path, strip_bom(&text).to_string()))
}

/// A drive cycle by shipped name or CSV path (relative to the sweep file).
pub(super) fn load_cycle(
    rd: &Reader<'_>,
    s: &str,
    span: Range<usize>,
    dir: &Path,
) -> Result<&'static DriveCycle, FileError> {
    if let Some(c) = builtin_cycle(s) {
        return Ok(c);
    }
    let names = builtin_names();
    let (path, text) = read_named_file(
        rd,
        s,
        span.clone(),
        dir,
        Named {
            unknown: "drive cycle",
            builtin: "a shipped cycle",
            names: &names,
            file: "drive-cycle file",
            ext: "csv",
        },
    )?;
    let name = path
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| s.to_string());
    let cycle = DriveCycle::parse_csv(&name, &text).map_err(|(line, msg)| {
        rd.err(
            span,
            format!("drive-cycle file `{}`, line {line}: {msg}", path.display()),
        )
    })?;
    Ok(intern(cycle))
}

/// The base vehicle by preset name or TOML path (relative to the sweep file).
pub(super) fn load_base_vehicle(
    rd: &Reader<'_>,
    s: &str,
    span: Range<usize>,
    dir: &Path,
) -> Result<Params, FileError> {
    if PRESETS.iter().any(|p| p.name == s) {
        return preset(s).map_err(|e| rd.err(span, e));
    }
    let presets: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
    let (path, text) = read_named_file(
        rd,
        s,
        span,
        dir,
        Named {
            unknown: "vehicle preset",
            builtin: "a preset",
            names: &presets,
            file: "vehicle file",
            ext: "toml",
        },
    )?;
    let (params, tables) = load_vehicle_with_inputs(&path.display().to_string(), &text, 0)?;
    rd.inputs.borrow_mut().extend(tables);
    Ok(params)
}
