//! The `[road]` table: its kind, surfaces and patches.

use std::ops::Range;

use diffsweep_reference::{FileError, Patch, RoadKind, RoadSpec, Surface, MAX_PATCHES};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::reader::{entries, less, names, Reader};

/// Every key that names a surface (or the patches) of some road kind.
const ALL_SURFACE_KEYS: &[&str] = &[
    "surface", "left", "right", "first", "then", "base", "patches",
];

/// A `[road]` table (`table_span` is its header, for the errors of a missing key).
pub(super) fn parse_road(
    rd: &mut Reader<'_>,
    table_span: Range<usize>,
    t: &DeTable<'_>,
) -> Result<RoadSpec, FileError> {
    let kind = road_kind(rd, t)?;
    set_road_params(rd, t, kind)?;
    let req = |rd: &Reader<'_>, key: &str| -> Result<Surface, FileError> {
        match t.get(key) {
            Some(v) => rd.surface(key, v),
            None => Err(rd.err(
                table_span.clone(),
                format!(
                    "a road of kind \"{kind}\" needs `{key}` (a surface: {})",
                    names(Surface::ALL)
                ),
            )),
        }
    };
    let opt = |rd: &Reader<'_>, key: &str| -> Result<Surface, FileError> {
        t.get(key).map_or(Ok(Surface::Dry), |v| rd.surface(key, v))
    };
    Ok(match kind {
        RoadKind::Uniform => RoadSpec::Uniform {
            surface: opt(rd, "surface")?,
        },
        RoadKind::Split => RoadSpec::Split {
            left: req(rd, "left")?,
            right: req(rd, "right")?,
        },
        RoadKind::Transition => RoadSpec::Transition {
            first: req(rd, "first")?,
            then: req(rd, "then")?,
        },
        RoadKind::Patches => RoadSpec::Patches {
            base: opt(rd, "base")?,
            patches: parse_patches(rd, table_span, t)?,
        },
    })
}

/// The road's `kind` (uniform when not given).
fn road_kind(rd: &Reader<'_>, t: &DeTable<'_>) -> Result<RoadKind, FileError> {
    match t.get("kind") {
        Some(v) => {
            let s = rd.src.string("kind", v)?;
            RoadKind::parse(s).map_err(|e| rd.err(v.span(), format!("[road] {e}")))
        }
        None => Ok(RoadKind::Uniform),
    }
}

/// The surface keys a road of `kind` takes.
pub(crate) fn surface_keys(kind: RoadKind) -> &'static [&'static str] {
    match kind {
        RoadKind::Uniform => &["surface"],
        RoadKind::Split => &["left", "right"],
        RoadKind::Transition => &["first", "then"],
        RoadKind::Patches => &["base", "patches"],
    }
}

/// The surface keys a road of `kind` must have (`surface` and `base`
/// default to dry).
pub(crate) fn required_surface_keys(kind: RoadKind) -> &'static [&'static str] {
    match kind {
        RoadKind::Uniform => &[],
        RoadKind::Split => &["left", "right"],
        RoadKind::Transition => &["first", "then"],
        RoadKind::Patches => &["patches"],
    }
}

/// Set the road parameters of `[road]`, refusing a surface key that belongs
/// to another kind of road.
fn set_road_params(rd: &mut Reader<'_>, t: &DeTable<'_>, kind: RoadKind) -> Result<(), FileError> {
    let surface_keys = surface_keys(kind);
    let mut own: Vec<&str> = vec!["kind"];
    own.extend(surface_keys);
    for (k, v) in entries(t) {
        let key = k.get_ref().as_ref();
        if key == "kind" || surface_keys.contains(&key) {
            continue;
        }
        if ALL_SURFACE_KEYS.contains(&key) {
            return Err(rd.err(
                k.span(),
                format!(
                    "`{key}` does not apply to a road of kind \"{kind}\", which takes: {}",
                    surface_keys.join(", ")
                ),
            ));
        }
        rd.set_param("road", k, v, &own)?;
    }
    Ok(())
}

/// The `patches` array of a road of kind "patches".
fn parse_patches(
    rd: &Reader<'_>,
    table_span: Range<usize>,
    t: &DeTable<'_>,
) -> Result<Vec<Patch>, FileError> {
    let Some(pv) = t.get("patches") else {
        return Err(rd.err(
            table_span,
            "a road of kind \"patches\" needs `patches = [{ x_m = [x0, x1], y_m = [y0, y1], surface = \"ice\" }, ...]`",
        ));
    };
    let arr = rd.typed(pv, DeValue::as_array, |found| {
        format!("`patches` must be an array of tables, found {found}")
    })?;
    if arr.is_empty() || arr.len() > MAX_PATCHES {
        return Err(rd.err(
            pv.span(),
            format!(
                "`patches` must hold 1 to {MAX_PATCHES} patches, found {}",
                arr.len()
            ),
        ));
    }
    arr.iter().map(|p| parse_patch(rd, p)).collect()
}

fn parse_patch(rd: &Reader<'_>, p: &Spanned<DeValue<'_>>) -> Result<Patch, FileError> {
    const KEYS: &[&str] = &["x_m", "y_m", "surface"];
    let t = rd.typed(p, DeValue::as_table, |found| {
        format!("a patch must be a table {{ x_m = [x0, x1], y_m = [y0, y1], surface = \"ice\" }}, found {found}")
    })?;
    rd.only_keys_in(t, KEYS, "a patch")?;
    let range = |key: &str| -> Result<[f64; 2], FileError> {
        let v = t.get(key).ok_or_else(|| {
            rd.err(
                p.span(),
                format!("a patch needs `{key} = [min, max]` (metres)"),
            )
        })?;
        let xs = rd.number_array(key, v)?;
        if xs.len() != 2 || !less(xs[0], xs[1]) {
            return Err(rd.err(
                v.span(),
                format!("`{key}` must be [min, max] with min < max (metres), found {xs:?}"),
            ));
        }
        Ok([xs[0], xs[1]])
    };
    let surface = match t.get("surface") {
        Some(v) => rd.surface("surface", v)?,
        None => return Err(rd.err(p.span(), "a patch needs `surface`")),
    };
    Ok(Patch {
        x_m: range("x_m")?,
        y_m: range("y_m")?,
        surface,
    })
}
