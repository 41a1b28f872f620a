//! Reading the user tables of a vehicle file ([`crate::maps`]): each key
//! (`motor.efficiency_map`, `engine.fuel_map`, `battery.soc_table`) is either a
//! CSV path, relative to the vehicle file, or an inline TOML table. Every
//! error names the file (the CSV, or the vehicle file for an inline table), the
//! key, the line and column, and what was expected. Formats: docs/sweeps.md,
//! "User tables".

use std::path::Path;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::files::{number_of, strip_bom, FileError, Source};
use crate::maps::{intern_map, intern_soc_table, ComponentMaps, Map2, MapValue, SocTable};

/// The table keys of a vehicle file, as `group.field`.
pub const MAP_KEYS: [&str; 3] = [
    "motor.efficiency_map",
    "engine.fuel_map",
    "battery.soc_table",
];

/// Units of a torque axis: (name, factor to SI, relative).
const TORQUE_UNITS: [(&str, f64, bool); 2] =
    [("torque_nm", 1.0, false), ("torque_fraction", 1.0, true)];
/// Units of a speed axis.
const SPEED_UNITS: [(&str, f64, bool); 3] = [
    ("speed_radps", 1.0, false),
    ("speed_rpm", std::f64::consts::PI / 30.0, false),
    ("speed_fraction", 1.0, true),
];
/// Values of a motor map: (name, factor to SI, kind).
const MOTOR_VALUES: [(&str, f64, MapValue); 2] = [
    ("efficiency", 1.0, MapValue::Efficiency),
    ("efficiency_relative", 1.0, MapValue::EfficiencyRelative),
];
/// Values of an engine fuel map.
const FUEL_VALUES: [(&str, f64, MapValue); 3] = [
    ("bsfc_gpkwh", 1.0 / 3.6e9, MapValue::Bsfc),
    ("bsfc_relative", 1.0, MapValue::BsfcRelative),
    ("fuel_gps", 1e-3, MapValue::FuelFlow),
];

/// A place in a file (1-based line and column).
#[derive(Clone, Copy, Debug, Default)]
struct At {
    line: usize,
    column: usize,
}

/// A number or a name with its place.
type Cell<V> = (V, At);

/// A 2-D table as read, before its checks.
struct RawMap {
    torque_unit: Cell<String>,
    speed_unit: Cell<String>,
    value_unit: Cell<String>,
    torque: Vec<Cell<f64>>,
    speed: Vec<Cell<f64>>,
    values: Vec<Vec<Cell<f64>>>,
    /// Place of each row (for a row of the wrong length).
    row_at: Vec<At>,
}

/// Errors of one table: its file and key.
#[derive(Clone, Copy)]
struct Ctx<'a> {
    file: &'a str,
    key: &'a str,
}

impl Ctx<'_> {
    fn err(&self, at: At, msg: impl std::fmt::Display) -> FileError {
        FileError {
            file: self.file.to_string(),
            line: at.line,
            column: at.column,
            message: format!("`{}`: {msg}", self.key),
        }
    }
}

/// Read the tables of a vehicle file's `[motor]`, `[engine]` and `[battery]`
/// groups (the other keys are the parameter reader's). `dir` is the vehicle
/// file's folder; the CSV files read are pushed onto `inputs`.
pub fn read_maps(
    src: &Source<'_>,
    table: &DeTable<'_>,
    dir: &Path,
    inputs: &mut Vec<std::path::PathBuf>,
) -> Result<ComponentMaps, FileError> {
    let mut maps = ComponentMaps::default();
    for key in MAP_KEYS {
        let (group, field) = key.split_once('.').expect("keys are group.field");
        let Some(v) = table
            .get(group)
            .and_then(|g| g.get_ref().as_table())
            .and_then(|g| g.get(field))
        else {
            continue;
        };
        let start = v.span().start;
        let files = (dir, &mut *inputs);
        match key {
            "battery.soc_table" => {
                let t = read_table(
                    src,
                    key,
                    v,
                    files,
                    |ctx, text| soc_from_csv(ctx, text).and_then(|(c, at)| build_soc(ctx, c, at)),
                    |ctx, t| build_soc(ctx, soc_columns_from_toml(src, ctx, t)?, at_of(src, start)),
                )?;
                maps.battery = Some(intern_soc_table(t));
            }
            _ => {
                let m = read_table(
                    src,
                    key,
                    v,
                    files,
                    |ctx, text| build_map(ctx, map_from_csv(ctx, text)?),
                    |ctx, t| build_map(ctx, map_from_toml(src, ctx, t, start)?),
                )?;
                if key == "engine.fuel_map" {
                    maps.fuel = Some(intern_map(m));
                } else {
                    maps.motor = Some(intern_map(m));
                }
            }
        }
    }
    Ok(maps)
}

/// The CSV text a string value names, read relative to `dir`.
fn read_csv(
    src: &Source<'_>,
    key: &str,
    v: &Spanned<DeValue<'_>>,
    dir: &Path,
    inputs: &mut Vec<std::path::PathBuf>,
) -> Result<Option<(String, String)>, FileError> {
    let Some(s) = v.get_ref().as_str() else {
        if v.get_ref().as_table().is_some() {
            return Ok(None);
        }
        return Err(src.error(
            v.span(),
            format!(
                "`{key}` must be the path of a CSV file or an inline table, found {}",
                v.get_ref().type_str()
            ),
        ));
    };
    let path = dir.join(s);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        src.error(
            v.span(),
            format!(
                "`{key}`: cannot read the table file `{}`: {e}",
                path.display()
            ),
        )
    })?;
    inputs.push(path.clone());
    Ok(Some((
        path.display().to_string(),
        strip_bom(&text).to_string(),
    )))
}

/// A table value of `key`: a CSV file (`csv` reads its text) or an inline
/// table (`inline` reads it, with the vehicle file's source).
fn read_table<R>(
    src: &Source<'_>,
    key: &str,
    v: &Spanned<DeValue<'_>>,
    (dir, inputs): (&Path, &mut Vec<std::path::PathBuf>),
    csv: impl FnOnce(Ctx<'_>, &str) -> Result<R, FileError>,
    inline: impl FnOnce(Ctx<'_>, &DeTable<'_>) -> Result<R, FileError>,
) -> Result<R, FileError> {
    match read_csv(src, key, v, dir, inputs)? {
        Some((file, text)) => csv(Ctx { file: &file, key }, &text),
        None => {
            let t = v.get_ref().as_table().expect("read_csv checked");
            inline(
                Ctx {
                    file: src.name,
                    key,
                },
                t,
            )
        }
    }
}

/// The columns of an inline SOC table: its keys are the column names.
fn soc_columns_from_toml(
    src: &Source<'_>,
    ctx: Ctx<'_>,
    t: &DeTable<'_>,
) -> Result<Vec<Column>, FileError> {
    t.iter()
        .map(|(k, val)| {
            let name = (k.get_ref().to_string(), at_of(src, k.span().start));
            toml_numbers(src, ctx, k.get_ref(), val).map(|xs| (name, xs))
        })
        .collect()
}

fn at_of(src: &Source<'_>, offset: usize) -> At {
    let (line, column) = src.line_col(offset);
    At { line, column }
}

/// The cells of a CSV line with their columns (1-based).
fn csv_cells(line: &str, ln: usize) -> Vec<Cell<&str>> {
    let mut out = Vec::new();
    let mut start = 0;
    for part in line.split(',') {
        let lead = part.len() - part.trim_start().len();
        out.push((
            part.trim(),
            At {
                line: ln,
                column: start + lead + 1,
            },
        ));
        start += part.len() + 1;
    }
    out
}

/// The data lines of a CSV text: (1-based line, text), blank and `#` lines left out.
fn csv_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
}

fn csv_number(ctx: Ctx<'_>, what: &str, (s, at): Cell<&str>) -> Result<Cell<f64>, FileError> {
    let x: f64 = s
        .parse()
        .map_err(|_| ctx.err(at, format!("{what} `{s}` is not a number")))?;
    Ok((x, at))
}

/// The header of a 2-D CSV map: `VALUE @ TORQUE_AXIS x SPEED_AXIS`.
const MAP_HEADER: &str = "`VALUE @ TORQUE_AXIS x SPEED_AXIS` (e.g. `efficiency @ torque_nm x speed_rpm`) followed by the speed axis";

fn map_from_csv(ctx: Ctx<'_>, text: &str) -> Result<RawMap, FileError> {
    let mut lines = csv_lines(text);
    let Some((hl, header)) = lines.next() else {
        return Err(ctx.err(
            At { line: 1, column: 1 },
            format!("empty table file: expected a header {MAP_HEADER}"),
        ));
    };
    let cells = csv_cells(header, hl);
    let (corner, at) = cells[0];
    let parsed = corner.split_once('@').and_then(|(v, axes)| {
        let (t, s) = axes.split_once(" x ")?;
        Some((v.trim(), t.trim(), s.trim()))
    });
    let Some((value, torque, speed)) = parsed else {
        return Err(ctx.err(at, format!("header cell `{corner}`: expected {MAP_HEADER}")));
    };
    let speed_axis = cells[1..]
        .iter()
        .map(|c| csv_number(ctx, "speed-axis value", *c))
        .collect::<Result<Vec<_>, _>>()?;
    let mut raw = RawMap {
        torque_unit: (torque.to_string(), at),
        speed_unit: (speed.to_string(), at),
        value_unit: (value.to_string(), at),
        torque: Vec::new(),
        speed: speed_axis,
        values: Vec::new(),
        row_at: Vec::new(),
    };
    for (ln, line) in lines {
        let cells = csv_cells(line, ln);
        raw.torque
            .push(csv_number(ctx, "torque-axis value", cells[0])?);
        let row = cells[1..]
            .iter()
            .map(|c| csv_number(ctx, "table value", *c))
            .collect::<Result<Vec<_>, _>>()?;
        raw.values.push(row);
        raw.row_at.push(At {
            line: ln,
            column: 1,
        });
    }
    Ok(raw)
}

/// The numbers of a TOML array (`key = [...]`).
fn toml_numbers(
    src: &Source<'_>,
    ctx: Ctx<'_>,
    key: &str,
    v: &Spanned<DeValue<'_>>,
) -> Result<Vec<Cell<f64>>, FileError> {
    let Some(arr) = v.get_ref().as_array() else {
        return Err(src.error(
            v.span(),
            format!(
                "`{}.{key}` must be an array of numbers, found {}",
                ctx.key,
                v.get_ref().type_str()
            ),
        ));
    };
    arr.iter()
        .map(|x| {
            number_of(x.get_ref())
                .map(|n| (n, at_of(src, x.span().start)))
                .ok_or_else(|| {
                    src.error(
                        x.span(),
                        format!(
                            "`{}.{key}`: expected a number, found {}",
                            ctx.key,
                            x.get_ref().type_str()
                        ),
                    )
                })
        })
        .collect()
}

/// An inline map: `{ TORQUE_AXIS = [...], SPEED_AXIS = [...], VALUE = [[...], ...] }`.
fn map_from_toml(
    src: &Source<'_>,
    ctx: Ctx<'_>,
    t: &DeTable<'_>,
    start: usize,
) -> Result<RawMap, FileError> {
    let here = at_of(src, start);
    let find = |names: &[&str], what: &str| {
        let found: Vec<_> = t
            .iter()
            .filter(|(k, _)| names.contains(&k.get_ref().as_ref()))
            .collect();
        match found.as_slice() {
            [(k, v)] => Ok((k.get_ref().to_string(), at_of(src, k.span().start), *v)),
            _ => Err(ctx.err(
                here,
                format!(
                    "expected exactly one {what} key, one of: {}",
                    names.join(", ")
                ),
            )),
        }
    };
    let names = |u: &[(&'static str, f64, bool)]| u.iter().map(|x| x.0).collect::<Vec<_>>();
    let value_names: Vec<&str> = if ctx.key == "motor.efficiency_map" {
        MOTOR_VALUES.iter().map(|x| x.0).collect()
    } else {
        FUEL_VALUES.iter().map(|x| x.0).collect()
    };
    let (tn, tat, tv) = find(&names(&TORQUE_UNITS), "torque-axis")?;
    let (sn, sat, sv) = find(&names(&SPEED_UNITS), "speed-axis")?;
    let (vn, vat, vv) = find(&value_names, "value")?;
    for (k, _) in t.iter() {
        let k = k.get_ref().as_ref();
        if k != tn && k != sn && k != vn {
            return Err(ctx.err(
                at_of(src, start),
                format!("unknown key `{k}` of the inline table; expected {tn}, {sn} and {vn}"),
            ));
        }
    }
    let rows = vv.get_ref().as_array().ok_or_else(|| {
        src.error(
            vv.span(),
            format!(
                "`{}.{vn}` must be an array of rows (arrays of numbers)",
                ctx.key
            ),
        )
    })?;
    let mut values = Vec::new();
    let mut row_at = Vec::new();
    for r in rows.iter() {
        values.push(toml_numbers(src, ctx, &vn, r)?);
        row_at.push(at_of(src, r.span().start));
    }
    Ok(RawMap {
        torque_unit: (tn.clone(), tat),
        speed_unit: (sn.clone(), sat),
        value_unit: (vn.clone(), vat),
        torque: toml_numbers(src, ctx, &tn, tv)?,
        speed: toml_numbers(src, ctx, &sn, sv)?,
        values,
        row_at,
    })
}

/// A unit by name from a list, or an error listing the list.
fn unit_of<K: Copy>(
    ctx: Ctx<'_>,
    what: &str,
    (name, at): &Cell<String>,
    list: &[(&str, f64, K)],
) -> Result<(f64, K), FileError> {
    list.iter()
        .find(|u| u.0 == name)
        .map(|u| (u.1, u.2))
        .ok_or_else(|| {
            let names: Vec<&str> = list.iter().map(|u| u.0).collect();
            ctx.err(
                *at,
                format!(
                    "unknown {what} `{name}`; expected one of: {}",
                    names.join(", ")
                ),
            )
        })
}

/// An axis checked (at least two points, finite, ≥ 0, strictly increasing,
/// at most `max`) and scaled to SI.
fn axis(
    ctx: Ctx<'_>,
    what: &str,
    xs: &[Cell<f64>],
    factor: f64,
    max: f64,
    header: At,
) -> Result<Vec<f64>, FileError> {
    if xs.len() < 2 {
        return Err(ctx.err(
            header,
            format!("the {what} needs at least two points, found {}", xs.len()),
        ));
    }
    let mut prev: Option<f64> = None;
    for &(x, at) in xs {
        if !x.is_finite() || x < 0.0 || x > max {
            return Err(ctx.err(
                at,
                format!("{what} value {x} is outside [0, {max}] or not finite"),
            ));
        }
        if let Some(p) = prev.filter(|p| x <= *p) {
            return Err(ctx.err(
                at,
                format!("the {what} must increase strictly: {x} after {p}"),
            ));
        }
        prev = Some(x);
    }
    Ok(xs.iter().map(|(x, _)| x * factor).collect())
}

/// The allowed range of a map's values, as written (before the unit factor).
fn value_range(kind: MapValue) -> (f64, f64, &'static str) {
    match kind {
        MapValue::Efficiency | MapValue::EfficiencyRelative => (0.0, 1.0, "in (0, 1]"),
        MapValue::Bsfc => (0.0, 1e4, "in (0, 10000] g/(kW·h)"),
        MapValue::BsfcRelative => (0.0, 100.0, "in (0, 100]"),
        MapValue::FuelFlow => (-1.0, 1e4, "in [0, 10000] g/s"),
    }
}

fn build_map(ctx: Ctx<'_>, raw: RawMap) -> Result<Map2, FileError> {
    let (tf, t_rel) = unit_of(ctx, "torque axis", &raw.torque_unit, &TORQUE_UNITS)?;
    let (sf, s_rel) = unit_of(ctx, "speed axis", &raw.speed_unit, &SPEED_UNITS)?;
    let value_list: &[(&str, f64, MapValue)] = if ctx.key == "motor.efficiency_map" {
        &MOTOR_VALUES
    } else {
        &FUEL_VALUES
    };
    let (vf, kind) = unit_of(ctx, "value", &raw.value_unit, value_list)?;
    let tmax = if t_rel { 10.0 } else { 1e6 };
    let smax = if s_rel { 10.0 } else { 1e6 };
    let torque = axis(ctx, "torque axis", &raw.torque, tf, tmax, raw.torque_unit.1)?;
    let speed = axis(ctx, "speed axis", &raw.speed, sf, smax, raw.speed_unit.1)?;
    if raw.values.len() != torque.len() {
        return Err(ctx.err(
            raw.torque_unit.1,
            format!(
                "{} rows of values for {} torque-axis points",
                raw.values.len(),
                torque.len()
            ),
        ));
    }
    let (lo, hi, range) = value_range(kind);
    let mut values = Vec::with_capacity(torque.len() * speed.len());
    for (row, at) in raw.values.iter().zip(&raw.row_at) {
        if row.len() != speed.len() {
            return Err(ctx.err(
                *at,
                format!(
                    "this row has {} values; the speed axis has {} points",
                    row.len(),
                    speed.len()
                ),
            ));
        }
        for &(x, at) in row {
            if !x.is_finite() || x <= lo || x > hi {
                return Err(ctx.err(at, format!("value {x} must be finite and {range}")));
            }
            values.push(x * vf);
        }
    }
    Ok(Map2 {
        torque,
        torque_relative: t_rel,
        speed,
        speed_relative: s_rel,
        values,
        value: kind,
        origin: ctx.file.to_string(),
    })
}

/// A named column of numbers.
type Column = (Cell<String>, Vec<Cell<f64>>);

fn soc_from_csv(ctx: Ctx<'_>, text: &str) -> Result<(Vec<Column>, At), FileError> {
    let mut lines = csv_lines(text);
    let Some((hl, header)) = lines.next() else {
        return Err(ctx.err(
            At { line: 1, column: 1 },
            "empty table file: expected a header such as `soc,ocv_v,resistance_ohm`",
        ));
    };
    let mut cols: Vec<Column> = csv_cells(header, hl)
        .into_iter()
        .map(|(n, at)| ((n.to_string(), at), Vec::new()))
        .collect();
    for (ln, line) in lines {
        let cells = csv_cells(line, ln);
        if cells.len() != cols.len() {
            return Err(ctx.err(
                At {
                    line: ln,
                    column: 1,
                },
                format!(
                    "this row has {} values; the header has {} columns",
                    cells.len(),
                    cols.len()
                ),
            ));
        }
        for (col, cell) in cols.iter_mut().zip(cells) {
            let what = format!("`{}` value", col.0 .0);
            col.1.push(csv_number(ctx, &what, cell)?);
        }
    }
    Ok((
        cols,
        At {
            line: hl,
            column: 1,
        },
    ))
}

/// Columns of a SOC table: (name, relative).
const OCV_UNITS: [(&str, f64, bool); 2] = [("ocv_v", 1.0, false), ("ocv_relative", 1.0, true)];
const R_UNITS: [(&str, f64, bool); 2] = [
    ("resistance_ohm", 1.0, false),
    ("resistance_relative", 1.0, true),
];

fn build_soc(ctx: Ctx<'_>, cols: Vec<Column>, at: At) -> Result<SocTable, FileError> {
    let mut soc = None;
    let mut ocv = None;
    let mut r = None;
    for ((name, nat), xs) in &cols {
        let slot = if name == "soc" {
            &mut soc
        } else if let Some(u) = OCV_UNITS.iter().find(|u| u.0 == name) {
            ocv.replace((u.2, xs, *nat)).map_or(Ok(()), |_| {
                Err(ctx.err(*nat, "two open-circuit-voltage columns"))
            })?;
            continue;
        } else if let Some(u) = R_UNITS.iter().find(|u| u.0 == name) {
            r.replace((u.2, xs, *nat))
                .map_or(Ok(()), |_| Err(ctx.err(*nat, "two resistance columns")))?;
            continue;
        } else {
            return Err(ctx.err(*nat, format!("unknown column `{name}`; expected soc and ocv_v or ocv_relative and/or resistance_ohm or resistance_relative")));
        };
        *slot = Some((xs, *nat));
    }
    let Some((soc_xs, soc_at)) = soc else {
        return Err(ctx.err(at, "no `soc` column (state of charge, 0 to 1)"));
    };
    if ocv.is_none() && r.is_none() {
        return Err(ctx.err(at, "expected an open-circuit-voltage column (ocv_v or ocv_relative) and/or a resistance column (resistance_ohm or resistance_relative)"));
    }
    let soc = axis(ctx, "SOC axis", soc_xs, 1.0, 1.0, soc_at)?;
    let curve = |c: Option<(bool, &Vec<Cell<f64>>, At)>,
                 positive: bool|
     -> Result<(Option<Vec<f64>>, bool), FileError> {
        let Some((rel, xs, cat)) = c else {
            return Ok((None, false));
        };
        if xs.len() != soc.len() {
            return Err(ctx.err(
                cat,
                format!("{} values for {} SOC points", xs.len(), soc.len()),
            ));
        }
        for &(x, at) in xs {
            if !x.is_finite() || x < 0.0 || (positive && x == 0.0) || x > 1e4 {
                let want = if positive { "positive" } else { "at least 0" };
                return Err(ctx.err(at, format!("value {x} must be finite and {want}")));
            }
        }
        Ok((Some(xs.iter().map(|(x, _)| *x).collect()), rel))
    };
    let (ocv, ocv_relative) = curve(ocv, true)?;
    let (resistance, resistance_relative) = curve(r, false)?;
    Ok(SocTable {
        soc,
        ocv,
        ocv_relative,
        resistance,
        resistance_relative,
        origin: ctx.file.to_string(),
    })
}
