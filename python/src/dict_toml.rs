//! A sweep given as a Python dict: written out as the TOML text of a sweep
//! file with the same keys (so the sweep parser checks it, and the results
//! record it in `diffsweep.sweep_toml`), with a map from each place in that
//! text back to the dict key it came from, so that an error names the key
//! (`sweep["vary"]["vehicle.mass_kg"]: ...`) rather than a line of text the
//! user never saw.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// The file name a dict sweep has in the parser (and in the results'
/// `diffsweep.sweep_file`).
pub const DICT_FILE: &str = "<dict>";

/// The TOML text of a dict and where each key's entry lies in it.
pub struct DictToml {
    pub text: String,
    /// (line, first column, last column, key path): 1-based, in characters.
    spans: Vec<(usize, usize, usize, String)>,
}

impl DictToml {
    /// The dict key (as Python indexing, `sweep["a"]["b"]`) at `line`:`column`
    /// of the text: the innermost entry there, or the line's entry.
    pub fn key_at(&self, line: usize, column: usize) -> Option<&str> {
        let on_line = self.spans.iter().filter(|s| s.0 == line);
        let inner = on_line
            .clone()
            .filter(|s| s.1 <= column && column <= s.2)
            .min_by_key(|s| s.2 - s.1);
        inner
            .or_else(|| on_line.max_by_key(|s| s.2 - s.1))
            .map(|s| s.3.as_str())
    }
}

/// The sweep file text of `dict`.
pub fn to_toml(dict: &Bound<'_, PyDict>) -> PyResult<DictToml> {
    let mut w = Writer {
        out: DictToml {
            text: String::new(),
            spans: Vec::new(),
        },
        line: 1,
        line_start: 0,
    };
    let entries = entries(dict, "sweep")?;
    // Plain keys first: TOML puts everything after a [table] header in it.
    for (key, path, value) in entries.iter().filter(|e| !e.2.is_instance_of::<PyDict>()) {
        w.entry(key, path, value)?;
        w.newline();
    }
    for (key, path, value) in entries.iter().filter(|e| e.2.is_instance_of::<PyDict>()) {
        let start = w.column();
        w.push(&format!("[{}]", toml_key(key)));
        w.span(start, path);
        w.newline();
        for (k, p, v) in self::entries(value.cast::<PyDict>()?, path)? {
            w.entry(&k, &p, &v)?;
            w.newline();
        }
    }
    Ok(w.out)
}

/// The (key, key path, value) entries of a dict, in order.
fn entries<'py>(
    dict: &Bound<'py, PyDict>,
    path: &str,
) -> PyResult<Vec<(String, String, Bound<'py, PyAny>)>> {
    dict.iter()
        .map(|(k, v)| {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{path}: the keys of a sweep dict are strings, found {}",
                    k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ))
            })?;
            let p = format!("{path}[{}]", python_string(&key));
            Ok((key, p, v))
        })
        .collect()
}

struct Writer {
    out: DictToml,
    line: usize,
    /// Byte offset of the current line in the text.
    line_start: usize,
}

impl Writer {
    fn push(&mut self, s: &str) {
        self.out.text.push_str(s);
    }
    fn newline(&mut self) {
        self.out.text.push('\n');
        self.line += 1;
        self.line_start = self.out.text.len();
    }
    /// The 1-based column (in characters) of the next character.
    fn column(&self) -> usize {
        self.out.text[self.line_start..].chars().count() + 1
    }
    /// Record that the text from column `start` to here is `path`'s.
    fn span(&mut self, start: usize, path: &str) {
        let end = self.column().saturating_sub(1).max(start);
        self.out
            .spans
            .push((self.line, start, end, path.to_string()));
    }
    /// `key = value`.
    fn entry(&mut self, key: &str, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let start = self.column();
        self.push(&toml_key(key));
        self.push(" = ");
        self.value(path, value)?;
        self.span(start, path);
        Ok(())
    }
    fn value(&mut self, path: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
        if let Ok(d) = v.cast::<PyDict>() {
            self.push("{ ");
            for (i, (k, p, x)) in entries(d, path)?.iter().enumerate() {
                if i > 0 {
                    self.push(", ");
                }
                self.entry(k, p, x)?;
            }
            self.push(" }");
        } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
            self.push("[");
            for (i, x) in v.try_iter()?.enumerate() {
                if i > 0 {
                    self.push(", ");
                }
                let start = self.column();
                let p = format!("{path}[{i}]");
                self.value(&p, &x?)?;
                self.span(start, &p);
            }
            self.push("]");
        } else {
            let text = scalar(path, v)?;
            self.push(&text);
        }
        Ok(())
    }
}

/// A string, bool, int, float or path as a TOML value.
fn scalar(path: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.is_truthy()? { "true" } else { "false" }.into());
    }
    if v.is_instance_of::<PyInt>() {
        let n: i64 = v.extract().map_err(|_| {
            PyTypeError::new_err(format!("{path}: {v} does not fit in a 64-bit integer"))
        })?;
        return Ok(n.to_string());
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml_float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml_string(&s.to_cow()?));
    }
    if v.hasattr("__fspath__")? {
        let s: String = v.call_method0("__fspath__")?.extract()?;
        return Ok(toml_string(&s));
    }
    Err(PyTypeError::new_err(format!(
        "{path}: a sweep dict holds strings, numbers, booleans, paths, lists and dicts, found {}",
        v.get_type().name()?
    )))
}

fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        let inf = if x > 0.0 { "inf" } else { "-inf" };
        inf.into()
    } else {
        // Debug keeps a `.0` or an exponent: a TOML float, read back to the bit.
        format!("{x:?}")
    }
}

/// A TOML key: bare when it can be, else a basic string.
fn toml_key(k: &str) -> String {
    let bare = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        k.to_string()
    } else {
        toml_string(k)
    }
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    diffsweep::output::quoted(s, char::is_control, true)
}

/// A string as Python writes it in an index (`"vehicle.mass_kg"`).
fn python_string(s: &str) -> String {
    format!("{s:?}")
}
