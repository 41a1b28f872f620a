//! JSON Schemas (draft-07) of sweep files and vehicle files, printed by
//! `diffsweep schema` so that editors (taplo / Even Better TOML) complete and
//! validate them (docs/schema.md).
//!
//! Everything is generated from the tables the readers use: the parameter
//! table ([`PARAMS`]: paths, units, ranges, defaults, docs), the vocabularies
//! (`ALL` of each `vocabulary!` enum, with their docs), the vehicle and layout
//! presets, the shipped drive cycles, the `[vary]` distribution kinds
//! ([`dist::KINDS`]) and the readers' own key lists, so a new entry in any of
//! them appears in the schema without editing this module.
//!
//! A schema checks what one value or one table can show: types, unknown keys
//! (`additionalProperties: false` wherever the reader refuses unknown keys),
//! vocabulary names, parameter ranges, whole numbers, the shapes of the
//! distributions, and the rules between keys that JSON Schema can state
//! (`if`/`then`: a drive cycle needs `cycle`, a grid needs discrete levels, a
//! road kind takes its own surface keys). Rules across tables (a parameter set
//! twice, the median variant's consistency, the reach of an untruncated
//! normal) stay with `diffsweep check`.

mod tables;
mod vary;
mod vehicle;

use diffsweep_reference::{ParamDef, PARAMS};
use serde_json::{json, Map, Value};

pub use tables::sweep_schema;
pub use vehicle::vehicle_schema;

/// The draft the schemas are written in (taplo, VS Code and Python's
/// `jsonschema` all read it).
pub const DRAFT: &str = "http://json-schema.org/draft-07/schema#";

/// `diffsweep schema`'s options.
#[derive(clap::Args, Debug, Clone)]
pub struct SchemaArgs {
    /// The schema of vehicle files instead of sweep files.
    #[arg(long)]
    pub vehicle: bool,
}

/// `diffsweep schema --help` examples.
pub const EXAMPLES: &str = "\
Examples:
  diffsweep schema > sweep.schema.json
  diffsweep schema --vehicle > vehicle.schema.json

Then `#:schema ./sweep.schema.json` as a sweep file's first line, or a
.taplo.toml rule, makes taplo / Even Better TOML use it (docs/schema.md).";

/// What `diffsweep schema` prints for these options.
pub fn text_for(a: &SchemaArgs) -> String {
    if a.vehicle {
        to_text(&vehicle_schema())
    } else {
        to_text(&sweep_schema())
    }
}

/// A schema as the text `diffsweep schema` prints (pretty JSON, newline-terminated).
pub fn to_text(schema: &Value) -> String {
    let mut s = serde_json::to_string_pretty(schema).expect("a JSON value serialises");
    s.push('\n');
    s
}

/// A string that is one of `values` (name, description), with each
/// description for editors (taplo's `x-taplo.docs.enumValues`).
fn names_schema<'a>(
    description: &str,
    values: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Value {
    let (names, docs): (Vec<&str>, Vec<&str>) =
        values.into_iter().map(|(n, d)| (n, d.trim())).unzip();
    json!({
        "type": "string",
        "description": description,
        "enum": names,
        "x-taplo": { "docs": { "enumValues": docs } },
    })
}

/// [`names_schema`] of a vocabulary table (a `vocabulary!` enum's `ALL`).
fn vocabulary_schema<T>(description: &str, all: &[(T, &'static str, &'static str)]) -> Value {
    names_schema(description, all.iter().map(|x| (x.1, x.2)))
}

/// A string naming a built-in (`names`) or a file: one ending in `.ext` or
/// holding a path separator, as the readers tell them apart.
fn named_or_path_schema<'a>(
    description: &str,
    names: impl IntoIterator<Item = (&'a str, &'a str)>,
    ext: &str,
) -> Value {
    json!({
        "description": description,
        "anyOf": [
            names_schema(description, names),
            {
                "type": "string",
                "pattern": format!(r"\.{ext}$|[/\\]"),
                "description": format!("the path of a .{ext} file, relative to the sweep file"),
            },
        ],
    })
}

/// The values a parameter takes: a number (a whole number for a count) in
/// its allowed range.
fn param_value(d: &ParamDef) -> Value {
    let mut v = Map::new();
    let ty = if d.integer { "integer" } else { "number" };
    v.insert("type".into(), ty.into());
    // JSON has no infinity: an unbounded side has no keyword.
    if d.min.is_finite() {
        v.insert("minimum".into(), json!(d.min));
    }
    if d.max.is_finite() {
        v.insert("maximum".into(), json!(d.max));
    }
    Value::Object(v)
}

/// What a parameter is, for the editor's hover: its doc, unit, range and default.
fn param_doc(d: &ParamDef) -> String {
    let whole = if d.integer { ", whole numbers" } else { "" };
    format!(
        "{} Unit: {}; allowed [{}, {}]{whole}; default {}.",
        d.doc.trim(),
        d.unit,
        d.min,
        d.max,
        d.default
    )
}

/// A parameter set as `key = number` in a group table.
fn param_property(d: &ParamDef) -> Value {
    let mut v = param_value(d);
    let o = v.as_object_mut().expect("param_value is an object");
    o.insert("description".into(), param_doc(d).into());
    o.insert("default".into(), json!(d.default));
    v
}

/// The parameters of `group` (`maneuver`, `road`, ...) as properties keyed by
/// their field name; a nested group (`tire.front`) as a table of its own.
fn group_properties(group: &str) -> Map<String, Value> {
    let mut props = Map::new();
    for d in PARAMS {
        let Some(field) = d.path.strip_prefix(group).and_then(|r| r.strip_prefix('.')) else {
            continue;
        };
        match field.split_once('.') {
            None => {
                props.insert(field.to_string(), param_property(d));
            }
            Some((sub, _)) if !props.contains_key(sub) => {
                let path = format!("{group}.{sub}");
                let doc = format!("`{path}.*`: the parameters of this table (docs/parameters.md)");
                props.insert(
                    sub.to_string(),
                    closed_object(&doc, group_properties(&path)),
                );
            }
            Some(_) => {}
        }
    }
    props
}

/// The parameter groups in table order (`vehicle`, `tire`, ...).
fn groups() -> Vec<&'static str> {
    let mut g: Vec<&str> = PARAMS
        .iter()
        .map(|d| d.path.split('.').next().unwrap_or(""))
        .collect();
    g.dedup();
    g
}

/// An object schema: these properties, nothing else.
fn closed_object(description: &str, properties: Map<String, Value>) -> Value {
    json!({
        "type": "object",
        "description": description,
        "additionalProperties": false,
        "properties": properties,
    })
}

#[cfg(test)]
mod tests;
