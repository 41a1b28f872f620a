//! The [`Reader`] that walks a sweep document, and the small value readers
//! (tables, integers, number arrays, surfaces) every section uses.

use std::cell::RefCell;
use std::ops::Range;
use std::path::PathBuf;

use diffsweep_reference::{closest, param_def, FileError, Params, Source, Surface, PARAMS};
use toml::de::{DeString, DeTable, DeValue};
use toml::Spanned;

pub(super) type Entry<'t, 'a> = (&'t Spanned<DeString<'a>>, &'t Spanned<DeValue<'a>>);

/// A table's entries in file order (the parsed map is sorted by key).
pub(super) fn entries<'t, 'a>(t: &'t DeTable<'a>) -> Vec<Entry<'t, 'a>> {
    let mut v: Vec<_> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

/// `a < b`, false when either is NaN (so `!less(a, b)` rejects NaN too).
pub(super) fn less(a: f64, b: f64) -> bool {
    a < b
}

/// " (did you mean `c`?)" for the candidate closest to `word`, or nothing.
pub(super) fn hint(word: &str, candidates: &[&str]) -> String {
    closest(word, candidates.iter().copied())
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

/// The names of a vocabulary table, comma-separated.
pub(super) fn names<T>(all: &[(T, &str, &str)]) -> String {
    all.iter().map(|x| x.1).collect::<Vec<_>>().join(", ")
}

/// The state of one sweep file's reading: the source for errors, the
/// parameters set so far and where each was set.
pub(super) struct Reader<'a> {
    pub(super) src: Source<'a>,
    pub(super) params: Params,
    pub(super) set_at: Vec<(String, Range<usize>)>,
    /// Files read besides the sweep file (vehicle, drive cycle).
    pub(super) inputs: RefCell<Vec<PathBuf>>,
}

impl<'a> Reader<'a> {
    pub(super) fn new(src: Source<'a>) -> Self {
        Reader {
            src,
            params: Params::default(),
            set_at: Vec::new(),
            inputs: RefCell::new(Vec::new()),
        }
    }

    pub(super) fn err(&self, span: Range<usize>, msg: impl Into<String>) -> FileError {
        self.src.error(span, msg)
    }

    pub(super) fn integer(&self, key: &str, v: &Spanned<DeValue<'_>>) -> Result<u64, FileError> {
        let bad = |found: &str| {
            self.err(
                v.span(),
                format!("`{key}` must be a non-negative integer, found {found}"),
            )
        };
        match v.get_ref() {
            DeValue::Integer(i) => {
                let s: String = i.as_str().chars().filter(|c| *c != '_').collect();
                if s.starts_with('-') {
                    return Err(bad(&s));
                }
                let body = s.trim_start_matches('+');
                let body = body
                    .trim_start_matches("0x")
                    .trim_start_matches("0o")
                    .trim_start_matches("0b");
                u64::from_str_radix(body, i.radix())
                    .map_err(|_| bad(&format!("{s} (too large for 64 bits)")))
            }
            DeValue::Float(f) => Err(bad(&format!("the float {}", f.as_str()))),
            other => Err(bad(other.type_str())),
        }
    }

    /// Set a parameter from a `key = number` inside a group table.
    pub(super) fn set_param(
        &mut self,
        group: &str,
        key: &Spanned<DeString<'_>>,
        v: &Spanned<DeValue<'_>>,
        other_keys: &[&str],
    ) -> Result<(), FileError> {
        let k = key.get_ref().as_ref();
        let path = format!("{group}.{k}");
        let Some(def) = param_def(&path) else {
            return Err(self.unknown_group_key(group, key, other_keys));
        };
        let x = self.src.number(&path, v)?;
        def.check(x)
            .map_err(|e| self.err(v.span(), e.to_string()))?;
        (def.set)(&mut self.params, x);
        self.set_at.push((path, v.span()));
        Ok(())
    }

    /// The error for a key of [`group`] that is neither one of `other_keys`
    /// nor a parameter of the group.
    fn unknown_group_key(
        &self,
        group: &str,
        key: &Spanned<DeString<'_>>,
        other_keys: &[&str],
    ) -> FileError {
        let k = key.get_ref().as_ref();
        let mut cands: Vec<&str> = other_keys.to_vec();
        let fields: Vec<&str> = PARAMS
            .iter()
            .filter_map(|d| d.path.strip_prefix(group)?.strip_prefix('.'))
            .collect();
        cands.extend(&fields);
        let elsewhere = PARAMS
            .iter()
            .find(|d| d.path.split_once('.').map(|x| x.1) == Some(k))
            .map(|d| {
                format!(
                    " (`{k}` is a parameter of another group: set \"{}\" in [vary])",
                    d.path
                )
            })
            .unwrap_or_default();
        let h = hint(k, &cands);
        self.err(
            key.span(),
            format!(
                "unknown key `{k}` in [{group}]{h}{elsewhere}; expected one of: {}",
                cands.join(", ")
            ),
        )
    }

    pub(super) fn surface(
        &self,
        what: &str,
        v: &Spanned<DeValue<'_>>,
    ) -> Result<Surface, FileError> {
        let s = self.src.string(what, v)?;
        Surface::parse(s).map_err(|e| self.err(v.span(), format!("`{what}`: {e}")))
    }

    /// `v` as the type `as_type` takes it to (e.g. `DeValue::as_table`), or
    /// the error `message(found)` at `v` (`found` is the type `v` has).
    pub(super) fn typed<'t, 'b, T: ?Sized>(
        &self,
        v: &'t Spanned<DeValue<'b>>,
        as_type: impl FnOnce(&'t DeValue<'b>) -> Option<&'t T>,
        message: impl FnOnce(&str) -> String,
    ) -> Result<&'t T, FileError> {
        as_type(v.get_ref()).ok_or_else(|| self.err(v.span(), message(v.get_ref().type_str())))
    }

    /// A value that must be a table (`[key]`).
    pub(super) fn table<'t, 'b>(
        &self,
        key: &str,
        v: &'t Spanned<DeValue<'b>>,
    ) -> Result<&'t DeTable<'b>, FileError> {
        self.typed(v, DeValue::as_table, |found| {
            format!("`{key}` must be a table ([{key}]), found {found}")
        })
    }

    /// A value that must be an array of numbers.
    pub(super) fn number_array(
        &self,
        key: &str,
        v: &Spanned<DeValue<'_>>,
    ) -> Result<Vec<f64>, FileError> {
        let arr = self.typed(v, DeValue::as_array, |found| {
            format!("`{key}` must be an array of numbers, found {found}")
        })?;
        arr.iter().map(|x| self.src.number(key, x)).collect()
    }

    /// Refuse the first key of `t` not in `keys`, at its place, with the
    /// message `message(key, hint)` (`hint` is the "did you mean" or nothing).
    pub(super) fn only_keys(
        &self,
        t: &DeTable<'_>,
        keys: &[&str],
        message: impl Fn(&str, &str) -> String,
    ) -> Result<(), FileError> {
        for (k, _) in entries(t) {
            let key = k.get_ref().as_ref();
            if !keys.contains(&key) {
                return Err(self.err(k.span(), message(key, &hint(key, keys))));
            }
        }
        Ok(())
    }

    /// [`Reader::only_keys`] with the message of a table named `place`:
    /// "unknown key `k` in PLACE (did you mean …); expected one of: KEYS".
    pub(super) fn only_keys_in(
        &self,
        t: &DeTable<'_>,
        keys: &[&str],
        place: &str,
    ) -> Result<(), FileError> {
        self.only_keys(t, keys, |key, h| {
            format!(
                "unknown key `{key}` in {place}{h}; expected one of: {}",
                keys.join(", ")
            )
        })
    }
}
