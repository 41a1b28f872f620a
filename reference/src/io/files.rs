//! Reading TOML with locations: every error names the file, line and column
//! and says what was expected. Vehicle files ([`super::vehicle`]) and the
//! layouts of a sweep file ([`parse_layout`]) are read with these helpers, and
//! so is the sweep file itself in host/.

use std::fmt;
use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::params::{closest_param, param_def, Params, PARAMS};

/// An error at a place in a text file.
#[derive(Clone, Debug, PartialEq)]
pub struct FileError {
    /// File name as given by the user (or `<preset NAME>`).
    pub file: String,
    /// 1-based line and column (0 when the error has no location).
    pub line: usize,
    pub column: usize,
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(
                f,
                "{}:{}:{}: {}",
                self.file, self.line, self.column, self.message
            )
        } else {
            write!(f, "{}: {}", self.file, self.message)
        }
    }
}

impl std::error::Error for FileError {}

/// A text with its name, to turn byte spans into line and column.
#[derive(Clone, Copy, Debug)]
pub struct Source<'a> {
    pub name: &'a str,
    pub text: &'a str,
}

impl<'a> Source<'a> {
    /// 1-based (line, column) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rfind('\n').map_or(offset, |p| offset - p - 1) + 1;
        (line, col)
    }

    /// An error located at a span.
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> FileError {
        let (line, column) = self.line_col(span.start);
        FileError {
            file: self.name.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    /// Parse the whole text as a TOML table.
    pub fn parse(&self) -> Result<Spanned<DeTable<'a>>, FileError> {
        DeTable::parse(self.text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let msg = e.message().trim().to_string();
            self.error(span, format!("not valid TOML: {msg}"))
        })
    }

    /// A number (TOML integer or float) as f64.
    pub fn number(&self, key: &str, v: &Spanned<DeValue<'_>>) -> Result<f64, FileError> {
        number_of(v.get_ref()).ok_or_else(|| {
            self.error(
                v.span(),
                format!("`{key}` must be a number, found {}", v.get_ref().type_str()),
            )
        })
    }

    /// A string.
    pub fn string<'v>(&self, key: &str, v: &'v Spanned<DeValue<'_>>) -> Result<&'v str, FileError> {
        v.get_ref().as_str().ok_or_else(|| {
            self.error(
                v.span(),
                format!("`{key}` must be a string, found {}", v.get_ref().type_str()),
            )
        })
    }
}

/// The text without a leading UTF-8 byte-order mark (editors on Windows
/// write one; TOML and CSV readers here accept it). Strip it before building a
/// [`Source`], so spans and columns refer to the text that is parsed.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// " (did you mean `c`?)" for the candidate closest to `word`, or nothing.
pub(crate) fn did_you_mean<'c>(
    word: &str,
    candidates: impl IntoIterator<Item = &'c str>,
) -> String {
    crate::util::closest(word, candidates)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

/// The numeric value of a TOML integer or float.
pub fn number_of(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Integer(i) => {
            let s: String = i.as_str().chars().filter(|c| *c != '_').collect();
            let (neg, body) = match s.strip_prefix('-') {
                Some(b) => (true, b.to_string()),
                None => (false, s.trim_start_matches('+').to_string()),
            };
            let body = body
                .trim_start_matches("0x")
                .trim_start_matches("0o")
                .trim_start_matches("0b");
            // i128: the magnitude of i64::MIN and of integers beyond i64 too.
            let x = i128::from_str_radix(body, i.radix()).ok()? as f64;
            Some(if neg { -x } else { x })
        }
        DeValue::Float(f) => {
            let s: String = f.as_str().chars().filter(|c| *c != '_').collect();
            match s.as_str() {
                "inf" | "+inf" => Some(f64::INFINITY),
                "-inf" => Some(f64::NEG_INFINITY),
                "nan" | "+nan" | "-nan" => Some(f64::NAN),
                other => other.parse().ok(),
            }
        }
        _ => None,
    }
}

/// Apply `[group] field = value` tables to a parameter set, checking each key
/// against the parameter table and each value against its range.
pub fn apply_param_tables(
    src: &Source<'_>,
    table: &DeTable<'_>,
    params: &mut Params,
    skip_keys: &[&str],
) -> Result<(), FileError> {
    apply_param_tables_except(src, table, params, skip_keys, &[])
}

/// [`apply_param_tables`], leaving the `group.field` keys `other_paths` (read
/// by another reader: a vehicle file's user tables) alone.
pub fn apply_param_tables_except(
    src: &Source<'_>,
    table: &DeTable<'_>,
    params: &mut Params,
    skip_keys: &[&str],
    other_paths: &[&str],
) -> Result<(), FileError> {
    let groups: Vec<&str> = {
        let mut g: Vec<&str> = PARAMS
            .iter()
            .map(|d| d.path.split('.').next().unwrap_or(""))
            .collect();
        g.dedup();
        g
    };
    let mut given = Vec::new();
    for (key, value) in table.iter() {
        let k = key.get_ref().as_ref();
        if skip_keys.contains(&k) {
            continue;
        }
        let Some(group) = value.get_ref().as_table() else {
            let hint = did_you_mean(k, groups.iter().copied().chain(skip_keys.iter().copied()));
            return Err(src.error(
                key.span(),
                format!(
                    "unknown key `{k}`{hint}; expected a parameter table ({}) or one of: {}",
                    groups.join(", "),
                    skip_keys.join(", ")
                ),
            ));
        };
        if !groups.contains(&k) {
            let hint = did_you_mean(k, groups.iter().copied());
            return Err(src.error(
                key.span(),
                format!(
                    "unknown parameter table `[{k}]`{hint}; expected one of: {}",
                    groups.join(", ")
                ),
            ));
        }
        apply_group(src, k, group, params, other_paths, &mut given)?;
    }
    Ok(())
}

/// Where a parameter's key stands in a parameter-table file: the span of the
/// key of `path` (`vehicle.mass_kg`, `tire.front.relaxation_length_m`),
/// following its groups' tables; None where the file does not give it (the
/// value came from a `base` or the defaults).
pub fn key_span(table: &DeTable<'_>, path: &str) -> Option<Range<usize>> {
    let mut t = table;
    let mut parts = path.split('.').peekable();
    while let Some(part) = parts.next() {
        let (key, value) = t.iter().find(|(k, _)| k.get_ref().as_ref() == part)?;
        if parts.peek().is_none() {
            return Some(key.span());
        }
        t = value.get_ref().as_table()?;
    }
    None
}

/// Whether `prefix` (`tire.front`) is a table of parameters nested in a group.
fn is_sub_group(prefix: &str) -> bool {
    PARAMS.iter().any(|d| {
        d.path
            .strip_prefix(prefix)
            .is_some_and(|rest| rest.starts_with('.'))
    })
}

/// Set the parameters of one group table (`[tire]`, or the nested
/// `[tire.front]`), refusing a value whose per-axle counterpart the same file
/// gives too (`given`: the paths set so far, with their keys' places).
fn apply_group(
    src: &Source<'_>,
    prefix: &str,
    group: &DeTable<'_>,
    params: &mut Params,
    other_paths: &[&str],
    given: &mut Vec<(String, Range<usize>)>,
) -> Result<(), FileError> {
    for (fkey, fval) in group.iter() {
        let path = format!("{prefix}.{}", fkey.get_ref().as_ref());
        if other_paths.contains(&path.as_str()) {
            continue;
        }
        if let Some(sub) = fval.get_ref().as_table() {
            if is_sub_group(&path) {
                apply_group(src, &path, sub, params, other_paths, given)?;
                continue;
            }
        }
        let Some(def) = param_def(&path) else {
            let hint = closest_param(&path)
                .map(|c| format!(" (did you mean `{c}`?)"))
                .unwrap_or_default();
            return Err(src.error(fkey.span(), format!("unknown parameter `{path}`{hint}")));
        };
        let x = src.number(&path, fval)?;
        def.check(x)
            .map_err(|e| src.error(fval.span(), e.to_string()))?;
        let counterparts = crate::params::axle_counterparts(&path);
        if let Some((other, at)) = given.iter().find(|(p, _)| counterparts.contains(p)) {
            let (line, _) = src.line_col(at.start);
            return Err(src.error(
                fkey.span(),
                format!(
                    "{} (line {line})",
                    crate::params::axle_conflict_message(&path, other)
                ),
            ));
        }
        (def.set)(params, x);
        given.push((path, fkey.span()));
    }
    Ok(())
}

/// Parse one named layout of a sweep file: either the name of a layout preset
/// (`"s004_ts_center"`) or a table such as
/// `{ front = "open", center = { torsen = { tbr = 3.0 } }, rear = "locked", drive = "awd" }`.
///
/// Returns the differential kinds and the parameter values the layout sets
/// (differential parameters live in the parameter table, `diff.<place>_*`, so
/// they stay sweepable).
pub fn parse_layout(
    src: &Source<'_>,
    name: &str,
    value: &Spanned<DeValue<'_>>,
) -> Result<(crate::config::Layout, Vec<(String, f64)>), FileError> {
    use crate::config::{layout_preset, Drive, Layout};
    if let Some(preset) = value.get_ref().as_str() {
        let p = layout_preset(preset)
            .map_err(|e| src.error(value.span(), format!("layout `{name}`: {e}")))?;
        return Ok((
            p.layout,
            p.sets.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        ));
    }
    let Some(table) = value.get_ref().as_table() else {
        return Err(src.error(
            value.span(),
            format!(
                "layout `{name}` must be a layout preset name or a table such as {{ front = \"open\", center = \"open\", rear = \"open\" }}, found {}",
                value.get_ref().type_str()
            ),
        ));
    };
    let mut layout = Layout::default();
    let mut sets = Vec::new();
    const KEYS: [&str; 4] = ["front", "center", "rear", "drive"];
    for (key, v) in table.iter() {
        let k = key.get_ref().as_ref();
        match k {
            "front" | "center" | "rear" => {
                let kind = layout_diff(src, name, k, v, &mut sets)?;
                match k {
                    "front" => layout.front = kind,
                    "center" => layout.center = kind,
                    _ => layout.rear = kind,
                }
            }
            "drive" => {
                let s = src.string("drive", v)?;
                layout.drive = Drive::parse(s)
                    .map_err(|e| src.error(v.span(), format!("layout `{name}`: {e}")))?;
            }
            _ => {
                let hint = did_you_mean(k, KEYS);
                return Err(src.error(
                    key.span(),
                    format!(
                        "unknown key `{k}` in layout `{name}`{hint}; expected one of: {}",
                        KEYS.join(", ")
                    ),
                ));
            }
        }
    }
    Ok((layout, sets))
}

/// The differential at place `k` (`front`, `center` or `rear`) of layout
/// `name`: a kind's name, or `{ KIND = { parameters } }` whose parameters
/// are pushed onto `sets` as `diff.<place>_<field>`.
fn layout_diff(
    src: &Source<'_>,
    name: &str,
    k: &str,
    v: &Spanned<DeValue<'_>>,
    sets: &mut Vec<(String, f64)>,
) -> Result<crate::config::DiffKind, FileError> {
    use crate::config::DiffKind;
    match v.get_ref() {
        DeValue::String(s) => DiffKind::parse(s)
            .map_err(|e| src.error(v.span(), format!("layout `{name}`, `{k}`: {e}"))),
        DeValue::Table(t) => {
            let mut it = t.iter();
            let (Some((kind_key, params)), None) = (it.next(), it.next()) else {
                return Err(src.error(
                    v.span(),
                    format!("layout `{name}`, `{k}`: expected exactly one differential, e.g. {{ torsen = {{ tbr = 3.0 }} }}"),
                ));
            };
            let kind = DiffKind::parse(kind_key.get_ref())
                .map_err(|e| src.error(kind_key.span(), format!("layout `{name}`, `{k}`: {e}")))?;
            let Some(ptable) = params.get_ref().as_table() else {
                return Err(src.error(
                    params.span(),
                    format!("layout `{name}`, `{k}`: the parameters of `{}` must be a table", kind.name()),
                ));
            };
            diff_params(src, name, k, kind, ptable, sets)?;
            Ok(kind)
        }
        other => Err(src.error(
            v.span(),
            format!(
                "layout `{name}`, `{k}` must be a differential name (string) or a table {{ KIND = {{ ... }} }}, found {}",
                other.type_str()
            ),
        )),
    }
}

/// The parameters `ptable` of differential `kind` at place `k` of layout
/// `name`, each checked and pushed onto `sets`.
fn diff_params(
    src: &Source<'_>,
    name: &str,
    k: &str,
    kind: crate::config::DiffKind,
    ptable: &DeTable<'_>,
    sets: &mut Vec<(String, f64)>,
) -> Result<(), FileError> {
    let allowed = kind.parameter_keys();
    for (pk, pv) in ptable.iter() {
        let pkey = pk.get_ref().as_ref();
        let Some((_, field)) = allowed.iter().find(|(key, _)| *key == pkey) else {
            let names: Vec<&str> = allowed.iter().map(|(key, _)| *key).collect();
            let hint = did_you_mean(pkey, names.iter().copied());
            let expected = if names.is_empty() {
                "it takes no parameters".to_string()
            } else {
                format!("expected one of: {}", names.join(", "))
            };
            return Err(src.error(
                pk.span(),
                format!(
                    "layout `{name}`, `{k}`: unknown parameter `{pkey}` of `{}`{hint}; {expected}",
                    kind.name()
                ),
            ));
        };
        let path = format!("diff.{k}_{field}");
        let x = src.number(&path, pv)?;
        let def = param_def(&path).expect("every differential parameter is in the table");
        def.check(x)
            .map_err(|e| src.error(pv.span(), format!("layout `{name}`: {e}")))?;
        sets.push((path, x));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `key_span` finds a key through its groups' tables, nested and inline
    /// ones included, and nothing for a key the file does not give.
    #[test]
    fn key_span_follows_the_group_tables() {
        let text = "base = \"suv\"\n[vehicle]\nmass_kg = 900.0\n[tire.front]\nrelaxation_length_m = 0.3\n[body]\nroll = { x = 1 }\n";
        let src = Source {
            name: "v.toml",
            text,
        };
        let doc = src.parse().unwrap();
        let table = doc.get_ref();
        let at = |path: &str| key_span(table, path).map(|s| src.line_col(s.start));
        assert_eq!(at("vehicle.mass_kg"), Some((3, 1)));
        assert_eq!(at("tire.front.relaxation_length_m"), Some((5, 1)));
        assert_eq!(at("body.roll.x"), Some((7, 10)));
        assert_eq!(at("vehicle.cg_height_m"), None);
        assert_eq!(at("tire.rear.relaxation_length_m"), None);
        assert_eq!(at("base.x"), None);
    }
}
