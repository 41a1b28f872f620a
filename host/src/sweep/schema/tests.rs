//! Every parameter and every vocabulary name is in the schemas, and the key
//! lists agree with the readers'.

use std::collections::BTreeSet;
use std::path::Path;

use diffsweep_reference::cycle::BUILTIN_CYCLES;
use diffsweep_reference::{
    DiffKind, Drive, ManeuverKind, Powertrain, RoadKind, SpeedControl, Surface, TireModel,
    Vertical, LAYOUT_PRESETS, PARAMS, PRESETS,
};
use serde_json::Value;

use super::super::dist::KINDS;
use super::super::parse::{required_surface_keys, surface_keys, MANEUVER_KEYS, TOP_KEYS};
use super::super::sampler::SamplerKind;
use super::tables::PLACES;
use super::{groups, sweep_schema, vehicle_schema};

/// The value at JSON pointer `ptr`, or a panic naming it.
fn at<'v>(v: &'v Value, ptr: &str) -> &'v Value {
    v.pointer(ptr)
        .unwrap_or_else(|| panic!("no `{ptr}` in the schema"))
}

/// The strings of the `enum` at `ptr`.
fn enum_at(v: &Value, ptr: &str) -> Vec<String> {
    at(v, &format!("{ptr}/enum"))
        .as_array()
        .unwrap_or_else(|| panic!("`{ptr}/enum` is not an array"))
        .iter()
        .map(|x| x.as_str().expect("enum values are strings").to_string())
        .collect()
}

/// The keys of the object at `ptr`.
fn keys_at(v: &Value, ptr: &str) -> BTreeSet<String> {
    at(v, ptr)
        .as_object()
        .unwrap_or_else(|| panic!("`{ptr}` is not an object"))
        .keys()
        .cloned()
        .collect()
}

/// The names of a vocabulary table.
fn names<T>(all: &[(T, &'static str, &'static str)]) -> Vec<String> {
    all.iter().map(|x| x.1.to_string()).collect()
}

#[test]
fn every_parameter_is_in_vary_with_its_range() {
    let s = sweep_schema();
    assert_eq!(
        keys_at(&s, "/properties/vary/properties").len(),
        PARAMS.len()
    );
    for d in PARAMS {
        let value = at(
            &s,
            &format!("/properties/vary/properties/{}/anyOf/0", d.path),
        );
        let ty = if d.integer { "integer" } else { "number" };
        assert_eq!(value["type"], ty, "{}", d.path);
        assert_eq!(value["minimum"].as_f64(), Some(d.min), "{}", d.path);
        assert_eq!(value["maximum"].as_f64(), Some(d.max), "{}", d.path);
        let doc = at(
            &s,
            &format!("/properties/vary/properties/{}/description", d.path),
        );
        assert!(doc.as_str().unwrap().contains(d.doc.trim()), "{}", d.path);
    }
}

#[test]
fn every_group_parameter_is_in_its_table() {
    let s = sweep_schema();
    let v = vehicle_schema();
    assert_eq!(
        keys_at(&v, "/properties"),
        groups()
            .into_iter()
            .chain(["name", "description", "base"])
            .map(String::from)
            .collect()
    );
    for d in PARAMS {
        let (group, field) = d.path.split_once('.').unwrap();
        // A nested table (`tire.front`) is an object of its own.
        let field_ptr = field.replace('.', "/properties/");
        let p = at(&v, &format!("/properties/{group}/properties/{field_ptr}"));
        assert_eq!(p["maximum"].as_f64(), Some(d.max), "{}", d.path);
        assert_eq!(p["default"].as_f64(), Some(d.default), "{}", d.path);
        if ["maneuver", "road", "sim"].contains(&group) {
            let p = at(&s, &format!("/properties/{group}/properties/{field}"));
            assert_eq!(p["minimum"].as_f64(), Some(d.min), "{}", d.path);
        }
    }
}

#[test]
fn the_keys_are_the_readers_keys() {
    let s = sweep_schema();
    let top: BTreeSet<String> = TOP_KEYS.iter().map(|k| k.to_string()).collect();
    assert_eq!(keys_at(&s, "/properties"), top);
    let maneuver = keys_at(&s, "/properties/maneuver/properties");
    for k in MANEUVER_KEYS {
        assert!(maneuver.contains(k), "{k}");
    }
    let params = PARAMS
        .iter()
        .filter(|d| d.path.starts_with("maneuver."))
        .count();
    assert_eq!(maneuver.len(), params + MANEUVER_KEYS.len());
}

#[test]
fn every_vocabulary_name_is_in_its_enum() {
    let s = sweep_schema();
    let layout = "/properties/layouts/additionalProperties/anyOf";
    let cases: Vec<(String, Vec<String>)> = vec![
        ("/properties/sampler".to_string(), names(SamplerKind::ALL)),
        ("/properties/tire_model".to_string(), names(TireModel::ALL)),
        ("/properties/vertical".to_string(), names(Vertical::ALL)),
        ("/properties/powertrain".to_string(), names(Powertrain::ALL)),
        (
            "/properties/maneuver/properties/kind".to_string(),
            names(ManeuverKind::ALL),
        ),
        (
            "/properties/maneuver/properties/speed_control".to_string(),
            names(SpeedControl::ALL),
        ),
        (
            "/properties/road/properties/kind".to_string(),
            names(RoadKind::ALL),
        ),
        (
            "/properties/road/properties/surface".to_string(),
            names(Surface::ALL),
        ),
        (
            "/properties/road/properties/patches/items/properties/surface".to_string(),
            names(Surface::ALL),
        ),
        (format!("{layout}/1/properties/drive"), names(Drive::ALL)),
        (
            format!("{layout}/0"),
            LAYOUT_PRESETS.iter().map(|l| l.name.to_string()).collect(),
        ),
        (
            "/properties/vehicle/anyOf/0".to_string(),
            PRESETS.iter().map(|p| p.name.to_string()).collect(),
        ),
        (
            "/properties/maneuver/properties/cycle/anyOf/0".to_string(),
            BUILTIN_CYCLES.iter().map(|c| c.0.to_string()).collect(),
        ),
    ];
    for (ptr, expected) in &cases {
        assert_eq!(&enum_at(&s, ptr), expected, "{ptr}");
        let docs = at(&s, &format!("{ptr}/x-taplo/docs/enumValues"));
        assert_eq!(docs.as_array().unwrap().len(), expected.len(), "{ptr}");
    }
    for place in PLACES {
        let diff = format!("{layout}/1/properties/{place}/anyOf");
        assert_eq!(enum_at(&s, &format!("{diff}/0")), names(DiffKind::ALL));
        let tables = keys_at(&s, &format!("{diff}/1/properties"));
        assert_eq!(tables, names(DiffKind::ALL).into_iter().collect());
        for (kind, name, _) in DiffKind::ALL {
            let keys = keys_at(&s, &format!("{diff}/1/properties/{name}/properties"));
            let expected: BTreeSet<String> = kind
                .parameter_keys()
                .iter()
                .map(|k| k.0.to_string())
                .collect();
            assert_eq!(keys, expected, "{place} {name}");
        }
    }
    let v = vehicle_schema();
    let presets: Vec<String> = PRESETS.iter().map(|p| p.name.to_string()).collect();
    assert_eq!(enum_at(&v, "/properties/base"), presets);
}

/// The distribution tables a `[vary]` entry takes (its `anyOf` after the
/// bare number), each `$ref` followed.
fn table_kinds(s: &Value, path: &str) -> Vec<String> {
    let forms = at(s, &format!("/properties/vary/properties/{path}/anyOf"));
    forms.as_array().unwrap()[1..]
        .iter()
        .map(|f| match f["$ref"].as_str() {
            Some(r) => at(s, r.trim_start_matches('#')),
            None => f,
        })
        .map(|f| f["required"][0].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn every_distribution_kind_is_a_form_of_a_continuous_parameter() {
    let s = sweep_schema();
    let kinds: Vec<&str> = KINDS.iter().map(|k| k.0).collect();
    assert_eq!(table_kinds(&s, "vehicle.mass_kg"), kinds);
    // A count takes no continuous distribution.
    assert_eq!(
        table_kinds(&s, "sim.newton_iterations"),
        ["fixed", "choice", "linspace"]
    );
}

/// A sweep with a `[road]` of `kind` holding `keys`.
fn road_sweep(kind: RoadKind, keys: &[&str]) -> String {
    let mut road = format!("[road]\nkind = \"{kind}\"\n");
    for k in keys {
        if *k == "patches" {
            road.push_str(
                "patches = [{ x_m = [0.0, 1.0], y_m = [0.0, 1.0], surface = \"ice\" }]\n",
            );
        } else {
            road.push_str(&format!("{k} = \"wet\"\n"));
        }
    }
    format!("samples = 2\n[maneuver]\nkind = \"launch\"\n{road}")
}

/// The required surface keys of each road kind are the ones the reader
/// refuses to do without.
#[test]
fn required_road_keys_are_the_readers() {
    for (kind, _, _) in RoadKind::ALL {
        let all = surface_keys(*kind);
        let parse = |keys: &[&str]| {
            crate::sweep::parse("sweep.toml", &road_sweep(*kind, keys), Path::new("."))
        };
        assert!(parse(all).is_ok(), "{kind}: {:?}", parse(all).err());
        for k in all {
            let without: Vec<&str> = all.iter().copied().filter(|x| x != k).collect();
            let required = required_surface_keys(*kind).contains(k);
            assert_eq!(parse(&without).is_err(), required, "{kind} without {k}");
        }
    }
}

#[test]
fn the_text_is_deterministic_json() {
    let a = super::to_text(&sweep_schema());
    assert_eq!(a, super::to_text(&sweep_schema()));
    let back: Value = serde_json::from_str(&a).unwrap();
    assert_eq!(back["$schema"], super::DRAFT);
}
