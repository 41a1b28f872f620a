//! The top-level keys and tables of a sweep file, each read by one function
//! in the order [`super::parse`] calls them (which is the order of the errors
//! a file with several mistakes reports first).

use std::ops::Range;
use std::path::Path;

use diffsweep_reference::cycle::builtin_names;
use diffsweep_reference::files::parse_layout;
use diffsweep_reference::params::{axle_conflict_message, axle_counterparts, closest_param};
use diffsweep_reference::{
    param_def, preset, Config, FileError, Layout, ManeuverKind, Powertrain, SpeedControl,
    TireModel, Vertical, PARAMS,
};
use toml::de::DeTable;

use super::super::sampler::SamplerKind;
use super::distribution::parse_distribution;
use super::inputs::{load_base_vehicle, load_cycle};
use super::reader::{entries, names, Reader};
use super::{check_sample_limit, LayoutSpec, VarySpec};

/// Every top-level key of a sweep file.
pub(crate) const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "seed",
    "samples",
    "sampler",
    "vehicle",
    "tire_model",
    "vertical",
    "powertrain",
    "maneuver",
    "road",
    "sim",
    "layouts",
    "vary",
    "sensitivity",
];

/// The keys of `[maneuver]` that are not maneuver.* parameters.
pub(crate) const MANEUVER_KEYS: [&str; 3] = ["kind", "speed_control", "cycle"];

/// Refuse a top-level key the format does not have.
pub(super) fn check_top_keys(rd: &Reader<'_>, top: &DeTable<'_>) -> Result<(), FileError> {
    rd.only_keys(top, TOP_KEYS, |key, h| {
        let group_note = if PARAMS
            .iter()
            .any(|d| d.path.starts_with(&format!("{key}.")))
        {
            format!(
                "; parameters of group `{key}` are set in [vary] (a number is a fixed value, e.g. \"{key}.…\" = 1.0) or in a vehicle file"
            )
        } else {
            String::new()
        };
        format!(
            "unknown key `{key}`{h}{group_note}; expected one of: {}",
            TOP_KEYS.join(", ")
        )
    })
}

/// The sweep's name (the file stem when not given), description, seed and
/// sampler.
pub(super) struct Header {
    pub(super) name: String,
    pub(super) description: Option<String>,
    pub(super) seed: u64,
    pub(super) sampler: SamplerKind,
}

pub(super) fn header(rd: &Reader<'_>, file: &str, top: &DeTable<'_>) -> Result<Header, FileError> {
    let opt_string = |k: &str| -> Result<Option<String>, FileError> {
        top.get(k)
            .map(|v| rd.src.string(k, v).map(str::to_string))
            .transpose()
    };
    let name = opt_string("name")?.unwrap_or_else(|| {
        Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| file.to_string())
    });
    let description = opt_string("description")?;
    let seed = top
        .get("seed")
        .map(|v| rd.integer("seed", v))
        .transpose()?
        .unwrap_or(0);
    let sampler = match top.get("sampler") {
        Some(v) => {
            let s = rd.src.string("sampler", v)?;
            SamplerKind::parse(s).map_err(|e| rd.err(v.span(), e))?
        }
        None => SamplerKind::Random,
    };
    Ok(Header {
        name,
        description,
        seed,
        sampler,
    })
}

/// Load the base vehicle into `rd.params` (the preset "suv" when not given)
/// and return the `vehicle` value as written.
pub(super) fn vehicle(
    rd: &mut Reader<'_>,
    top: &DeTable<'_>,
    dir: &Path,
) -> Result<String, FileError> {
    match top.get("vehicle") {
        Some(v) => {
            let s = rd.src.string("vehicle", v)?.to_string();
            rd.params = load_base_vehicle(rd, &s, v.span(), dir)?;
            Ok(s)
        }
        None => {
            rd.params = preset("suv").map_err(|e| rd.err(0..0, e))?;
            Ok("suv".to_string())
        }
    }
}

/// The discrete model choices given at the top: tire model, vertical model
/// and powertrain.
pub(super) fn choices(rd: &Reader<'_>, top: &DeTable<'_>) -> Result<Config, FileError> {
    let string_at = |key: &str| {
        top.get(key)
            .map(|v| rd.src.string(key, v).map(|s| (s, v.span())))
            .transpose()
    };
    let mut config = Config::default();
    if let Some((s, span)) = string_at("tire_model")? {
        config.tire_model = TireModel::parse(s).map_err(|e| rd.err(span, e))?;
    }
    if let Some((s, span)) = string_at("vertical")? {
        config.vertical = Vertical::parse(s).map_err(|e| rd.err(span, e))?;
    }
    if let Some((s, span)) = string_at("powertrain")? {
        config.powertrain = Powertrain::parse(s).map_err(|e| rd.err(span, e))?;
    }
    Ok(config)
}

/// The `[maneuver]` table: its kind, speed control or drive cycle, and
/// parameters.
pub(super) fn maneuver(
    rd: &mut Reader<'_>,
    top: &DeTable<'_>,
    dir: &Path,
    config: &mut Config,
) -> Result<(), FileError> {
    let (mkey, mval) = top.get_key_value("maneuver").ok_or_else(|| {
        rd.err(
            0..0,
            "missing [maneuver] table: a sweep needs at least `[maneuver]` with `kind = \"launch\"` (or another maneuver)",
        )
    })?;
    let mtable = rd.table("maneuver", mval)?;
    let kind_v = mtable.get("kind").ok_or_else(|| {
        rd.err(
            mkey.span(),
            format!(
                "[maneuver] needs `kind`, one of: {}",
                names(ManeuverKind::ALL)
            ),
        )
    })?;
    let kind_s = rd.src.string("kind", kind_v)?;
    config.maneuver = ManeuverKind::parse(kind_s).map_err(|e| rd.err(kind_v.span(), e))?;
    config.speed_control = config.maneuver.default_speed_control();
    let is_cycle = config.maneuver == ManeuverKind::DriveCycle;
    for (k, v) in entries(mtable) {
        match k.get_ref().as_ref() {
            "kind" => {}
            "speed_control" if is_cycle => {
                return Err(rd.err(
                    k.span(),
                    "`speed_control` does not apply to maneuver `drive_cycle`: its driver follows the cycle (gains `cycle_kp`, `cycle_ki`, `cycle_kd`, `cycle_feedforward`)",
                ))
            }
            "speed_control" => {
                let s = rd.src.string("speed_control", v)?;
                config.speed_control = SpeedControl::parse(s).map_err(|e| rd.err(v.span(), e))?;
            }
            "cycle" if !is_cycle => {
                return Err(rd.err(
                    k.span(),
                    format!(
                        "`cycle` applies only to maneuver `drive_cycle`, not `{}`",
                        config.maneuver
                    ),
                ))
            }
            "cycle" => {
                let s = rd.src.string("cycle", v)?;
                config.cycle = Some(load_cycle(rd, s, v.span(), dir)?);
            }
            _ => rd.set_param("maneuver", k, v, &MANEUVER_KEYS)?,
        }
    }
    if is_cycle && config.cycle.is_none() {
        return Err(rd.err(
            kind_v.span(),
            format!(
                "maneuver `drive_cycle` needs `cycle` in [maneuver]: a shipped cycle ({}) or the path of a CSV file with columns time_s,speed_mps",
                builtin_names().join(", ")
            ),
        ));
    }
    Ok(())
}

/// The `[sim]` table: parameters only.
pub(super) fn sim(rd: &mut Reader<'_>, top: &DeTable<'_>) -> Result<(), FileError> {
    if let Some(v) = top.get("sim") {
        let t = rd.table("sim", v)?;
        for (k, v) in entries(t) {
            rd.set_param("sim", k, v, &[])?;
        }
    }
    Ok(())
}

/// The `[layouts]` table (one open layout when not given).
pub(super) fn layouts(rd: &Reader<'_>, top: &DeTable<'_>) -> Result<Vec<LayoutSpec>, FileError> {
    let Some((lkey, lval)) = top.get_key_value("layouts") else {
        return Ok(vec![LayoutSpec {
            name: "open".into(),
            layout: Layout::default(),
            sets: Vec::new(),
        }]);
    };
    let t = rd.table("layouts", lval)?;
    if t.is_empty() {
        return Err(rd.err(
            lkey.span(),
            "[layouts] is empty: name at least one layout, e.g. open = { front = \"open\", center = \"open\", rear = \"open\" }",
        ));
    }
    entries(t)
        .into_iter()
        .map(|(k, v)| {
            let lname = k.get_ref().as_ref();
            let (layout, sets) = parse_layout(&rd.src, lname, v)?;
            Ok(LayoutSpec {
                name: lname.to_string(),
                layout,
                sets,
            })
        })
        .collect()
}

/// The `[vary]` table: each entry's parameter and distribution, with the
/// place of each key.
pub(super) fn vary(
    rd: &mut Reader<'_>,
    top: &DeTable<'_>,
    layouts: &[LayoutSpec],
) -> Result<(Vec<VarySpec>, Vec<Range<usize>>), FileError> {
    let mut vary: Vec<VarySpec> = Vec::new();
    let mut vary_spans: Vec<Range<usize>> = Vec::new();
    let Some(v) = top.get("vary") else {
        return Ok((vary, vary_spans));
    };
    let t = rd.table("vary", v)?;
    for (k, v) in entries(t) {
        let path = k.get_ref().as_ref();
        let def = vary_param(rd, path, k.span(), layouts)?;
        let d = parse_distribution(rd, path, def, v)?;
        rd.set_at.push((path.to_string(), k.span()));
        vary_spans.push(k.span());
        vary.push(VarySpec {
            path: path.to_string(),
            def,
            dist: d,
        });
    }
    Ok((vary, vary_spans))
}

/// The parameter a `[vary]` key names: known, not set elsewhere in the file
/// and not set by a layout.
fn vary_param(
    rd: &Reader<'_>,
    path: &str,
    span: Range<usize>,
    layouts: &[LayoutSpec],
) -> Result<&'static diffsweep_reference::ParamDef, FileError> {
    let Some(def) = param_def(path) else {
        let h = closest_param(path)
            .map(|c| format!(" (did you mean `{c}`?)"))
            .unwrap_or_default();
        let note = if !path.contains('.') {
            "; keys of [vary] are parameter paths such as \"vehicle.mass_kg\" (quote them); `diffsweep params` lists them"
        } else {
            "; `diffsweep params` lists every parameter"
        };
        return Err(rd.err(span, format!("unknown parameter `{path}`{h}{note}")));
    };
    if let Some((_, at)) = rd.set_at.iter().find(|(p, _)| p == path) {
        let (line, _) = rd.src.line_col(at.start);
        return Err(rd.err(
            span,
            format!("`{path}` is already set on line {line}; set it in one place (in [vary] it may be a fixed number)"),
        ));
    }
    for other in axle_counterparts(path) {
        if let Some((_, at)) = rd.set_at.iter().find(|(p, _)| *p == other) {
            let (line, _) = rd.src.line_col(at.start);
            return Err(rd.err(
                span,
                format!("{} (line {line})", axle_conflict_message(path, &other)),
            ));
        }
    }
    if let Some(l) = layouts
        .iter()
        .find(|l| l.sets.iter().any(|(p, _)| p == path))
    {
        return Err(rd.err(
            span,
            format!(
                "`{path}` is set by layout `{}`; a parameter a layout sets cannot also be varied",
                l.name
            ),
        ));
    }
    Ok(def)
}

/// The sample count: `samples` (checked against the sampler's limits), or
/// for a grid the product of the levels (`samples` may only repeat it).
pub(super) fn samples(
    rd: &Reader<'_>,
    top: &DeTable<'_>,
    sampler: SamplerKind,
    vary: &[VarySpec],
    vary_spans: &[Range<usize>],
) -> Result<u64, FileError> {
    if sampler == SamplerKind::Grid {
        let product = grid_points(rd, vary, vary_spans)?;
        if let Some(v) = top.get("samples") {
            let n = rd.integer("samples", v)?;
            if n != product {
                return Err(rd.err(
                    v.span(),
                    format!("with sampler = \"grid\" the sample count is the product of the levels ({product}); found samples = {n} (leave `samples` out)"),
                ));
            }
        }
        return Ok(product);
    }
    let dims = vary.iter().filter(|v| !v.dist.is_fixed()).count();
    let v = top.get("samples").ok_or_else(|| {
        rd.err(0..0, format!("missing `samples`: how many uncertainty draws each layout sees (sampler \"{sampler}\")"))
    })?;
    let n = rd.integer("samples", v)?;
    check_sample_limit(sampler, n, dims).map_err(|e| rd.err(v.span(), e))?;
    Ok(n)
}

/// The number of grid points: the product of every entry's level count
/// (each entry must have discrete levels).
fn grid_points(
    rd: &Reader<'_>,
    vary: &[VarySpec],
    vary_spans: &[Range<usize>],
) -> Result<u64, FileError> {
    let mut product: u64 = 1;
    for (v, span) in vary.iter().zip(vary_spans) {
        let Some(levels) = v.dist.levels() else {
            return Err(rd.err(
                span.clone(),
                format!(
                    "sampler \"grid\" needs discrete levels, but `{}` is {}; use {{ linspace = [start, stop, count] }} or an unweighted {{ choice = [...] }}, or another sampler",
                    v.path,
                    if v.dist.kind() == "choice" { "a weighted choice" } else { v.dist.kind() }
                ),
            ));
        };
        product = product
            .checked_mul(levels.len() as u64)
            .ok_or_else(|| rd.err(span.clone(), "the grid has more than 2^64 points"))?;
    }
    Ok(product)
}
