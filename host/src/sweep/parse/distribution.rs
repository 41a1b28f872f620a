//! A `[vary]` entry's value: a fixed number or one distribution table,
//! checked against the parameter's range and whole-number flag.

use std::fmt::Display;
use std::ops::Range;

use diffsweep_reference::files::number_of;
use diffsweep_reference::{FileError, ParamDef};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::super::dist::{self, Distribution};
use super::reader::{entries, hint, less, Reader};

/// The distribution of `[vary]` entry `path` (parameter `def`).
pub(super) fn parse_distribution(
    rd: &Reader<'_>,
    path: &str,
    def: &'static ParamDef,
    v: &Spanned<DeValue<'_>>,
) -> Result<Distribution, FileError> {
    let entry = VaryEntry { rd, path };
    let d = match v.get_ref() {
        DeValue::Integer(_) | DeValue::Float(_) => {
            Distribution::Fixed(number_of(v.get_ref()).unwrap_or(f64::NAN))
        }
        DeValue::Table(t) => entry.distribution_table(v, t)?,
        other => {
            return Err(rd.err(
                v.span(),
                format!("`{path}` is a {}; {}", other.type_str(), expected()),
            ))
        }
    };
    if def.integer {
        entry.check_whole_draws(&d, v.span())?;
    }
    entry.check_support(def, &d, v.span())?;
    Ok(d)
}

/// What a `[vary]` value may be, for the errors.
fn expected() -> String {
    format!(
        "expected a number (a fixed value) or a table with one of: {}",
        dist::KINDS
            .iter()
            .map(|(k, d)| format!("{k} ({d})"))
            .collect::<Vec<_>>()
            .join("; ")
    )
}

/// The `[vary]` entry being read: the reader and the parameter's path, which
/// every error names.
#[derive(Clone, Copy)]
struct VaryEntry<'r, 'a> {
    rd: &'r Reader<'a>,
    path: &'r str,
}

impl VaryEntry<'_, '_> {
    /// The error "`path`: MESSAGE" at `span`.
    fn fail(&self, span: Range<usize>, message: impl Display) -> FileError {
        self.rd.err(span, format!("`{}`: {message}", self.path))
    }

    /// A distribution table: exactly one distribution key (plus `weights`
    /// with `choice`).
    fn distribution_table(
        &self,
        v: &Spanned<DeValue<'_>>,
        t: &DeTable<'_>,
    ) -> Result<Distribution, FileError> {
        let kinds: Vec<&str> = dist::KINDS.iter().map(|k| k.0).collect();
        let es = entries(t);
        let dist_keys: Vec<_> = es
            .iter()
            .filter(|(k, _)| k.get_ref().as_ref() != "weights")
            .collect();
        for (k, _) in &es {
            let key = k.get_ref().as_ref();
            if key != "weights" && !kinds.contains(&key) {
                let h = hint(key, &kinds);
                let message = format!("unknown distribution `{key}`{h}; {}", expected());
                return Err(self.fail(k.span(), message));
            }
        }
        if dist_keys.len() != 1 {
            let n = dist_keys.len();
            let message = format!("give exactly one distribution, found {n}; {}", expected());
            return Err(self.fail(v.span(), message));
        }
        let (k, dv) = *dist_keys[0];
        let kind = k.get_ref().as_ref();
        let weights = t.get("weights");
        if weights.is_some() && kind != "choice" {
            let (wk, _) = t.get_key_value("weights").expect("present");
            return Err(self.fail(wk.span(), "`weights` only goes with `choice`"));
        }
        let value = DistValue {
            entry: *self,
            kind,
            ctx: format!("{}: {kind}", self.path),
            dv,
        };
        Ok(match kind {
            "fixed" => Distribution::Fixed(self.rd.src.number(&value.ctx, dv)?),
            "uniform" => value.uniform()?,
            "choice" => value.choice(weights)?,
            "linspace" => value.linspace()?,
            "normal" | "lognormal" => value.normal()?,
            _ => unreachable!("checked against KINDS"),
        })
    }

    /// Everything a sampler can draw from `d` must be an allowed value of `def`.
    fn check_support(
        &self,
        def: &ParamDef,
        d: &Distribution,
        span: Range<usize>,
    ) -> Result<(), FileError> {
        let (lo, hi) = d.support();
        let bad = |x: f64| def.check(x).is_err();
        if lo.is_finite() && hi.is_finite() && !bad(lo) && !bad(hi) {
            return Ok(());
        }
        let reach = match d {
            Distribution::Normal { .. } | Distribution::LogNormal { .. } => format!(
                " (the {} reaches [{lo:.6}, {hi:.6}] at the most extreme draws; truncate it with `min`/`max`)",
                d.kind()
            ),
            _ => format!(" (it spans [{lo}, {hi}])"),
        };
        Err(self.fail(
            span,
            format!(
                "{} leaves the allowed range{reach}; expected values in [{}, {}] {}",
                d.describe(),
                def.min,
                def.max,
                def.unit
            ),
        ))
    }

    /// A parameter that is a count (`integer` in the table) takes only whole
    /// numbers: a fixed value, a choice or a linspace whose values are all
    /// whole; continuous distributions are refused.
    fn check_whole_draws(&self, d: &Distribution, span: Range<usize>) -> Result<(), FileError> {
        let (rd, path) = (self.rd, self.path);
        let values = match d {
            Distribution::Fixed(x) => vec![*x],
            Distribution::Choice { values, .. } => values.clone(),
            Distribution::Linspace { .. } => d.levels().unwrap_or_default(),
            _ => {
                return Err(rd.err(
                    span,
                    format!(
                        "`{path}` takes whole numbers only (it is a count), but a {} draws fractions; use a fixed value, {{ choice = [1, 2, 3] }} or {{ linspace = [start, stop, count] }} with whole-number levels",
                        d.kind()
                    ),
                ))
            }
        };
        match values.iter().find(|x| x.is_finite() && x.fract() != 0.0) {
            Some(x) if matches!(d, Distribution::Fixed(_)) => Err(rd.err(
                span,
                format!("`{path}` takes whole numbers only (it is a count), found {x}"),
            )),
            Some(x) => Err(rd.err(
                span,
                format!(
                    "`{path}` takes whole numbers only (it is a count); {} includes {x}",
                    d.describe()
                ),
            )),
            None => Ok(()),
        }
    }
}

/// The value of a `[vary]` entry's distribution key being read: the entry,
/// the distribution's kind, `path: kind` (what number errors are about) and
/// the value.
struct DistValue<'s, 'a, 't> {
    entry: VaryEntry<'s, 'a>,
    kind: &'s str,
    ctx: String,
    dv: &'s Spanned<DeValue<'t>>,
}

impl DistValue<'_, '_, '_> {
    /// `{ uniform = [min, max] }`.
    fn uniform(&self) -> Result<Distribution, FileError> {
        let xs = self.entry.rd.number_array(&self.ctx, self.dv)?;
        if xs.len() != 2 || !less(xs[0], xs[1]) {
            return Err(self.entry.fail(
                self.dv.span(),
                format!("uniform takes [min, max] with min < max, found {xs:?}"),
            ));
        }
        Ok(Distribution::Uniform {
            min: xs[0],
            max: xs[1],
        })
    }

    /// `{ choice = [...] }`, optionally with `weights = [...]`.
    fn choice(&self, weights: Option<&Spanned<DeValue<'_>>>) -> Result<Distribution, FileError> {
        let xs = self.entry.rd.number_array(&self.ctx, self.dv)?;
        if xs.is_empty() {
            let message = "choice needs at least one value";
            return Err(self.entry.fail(self.dv.span(), message));
        }
        let w = match weights {
            None => None,
            Some(wv) => Some(self.weights(xs.len(), wv)?),
        };
        Ok(Distribution::choice(xs, w))
    }

    /// A choice's `weights`: `n` non-negative numbers with a positive, finite sum.
    fn weights(&self, n: usize, wv: &Spanned<DeValue<'_>>) -> Result<Vec<f64>, FileError> {
        let path = self.entry.path;
        let w = self
            .entry
            .rd
            .number_array(&format!("{path}: weights"), wv)?;
        let sum: f64 = w.iter().sum();
        if w.len() != n
            || w.iter().any(|x| !(x.is_finite() && *x >= 0.0))
            || !less(0.0, sum)
            || !sum.is_finite()
        {
            return Err(self.entry.fail(
                wv.span(),
                format!(
                    "weights must be {n} non-negative numbers with a positive, finite sum, found {w:?}"
                ),
            ));
        }
        Ok(w)
    }

    /// `{ linspace = [start, stop, count] }`.
    fn linspace(&self) -> Result<Distribution, FileError> {
        let (rd, path, dv) = (self.entry.rd, self.entry.path, self.dv);
        let arr = dv.get_ref().as_array().filter(|a| a.len() == 3);
        let Some(arr) = arr else {
            return Err(self.entry.fail(
                dv.span(),
                format!(
                    "linspace takes [start, stop, count], found {}",
                    dv.get_ref().type_str()
                ),
            ));
        };
        let start = rd.src.number(&self.ctx, &arr[0])?;
        let stop = rd.src.number(&self.ctx, &arr[1])?;
        let num = rd.integer(&format!("{path}: linspace count"), &arr[2])?;
        if num == 0 || (num == 1 && start != stop) {
            return Err(self.entry.fail(
                arr[2].span(),
                format!(
                    "linspace needs a count of at least 2 (or 1 with start = stop), found {num}"
                ),
            ));
        }
        if num > dist::MAX_LEVELS {
            return Err(self.entry.fail(
                arr[2].span(),
                format!("linspace takes at most {} levels, found {num}; for a fine spread use {{ uniform = [start, stop] }}", dist::MAX_LEVELS),
            ));
        }
        Ok(Distribution::Linspace { start, stop, num })
    }

    /// `{ normal = { mean, sd, min?, max? } }` or
    /// `{ lognormal = { median | mu, sigma, min?, max? } }`.
    fn normal(&self) -> Result<Distribution, FileError> {
        let (rd, path, kind, dv) = (self.entry.rd, self.entry.path, self.kind, self.dv);
        let normal = kind == "normal";
        let keys: &[&str] = if normal {
            &["mean", "sd", "min", "max"]
        } else {
            &["median", "mu", "sigma", "min", "max"]
        };
        let example = if normal {
            "{ normal = { mean = 1450.0, sd = 50.0 } } (optionally min, max)"
        } else {
            "{ lognormal = { median = 1.0, sigma = 0.1 } } (or mu = ln median; optionally min, max)"
        };
        let t = rd.typed(dv, DeValue::as_table, |found| {
            format!("`{path}`: {kind} takes a table such as {example}, found {found}")
        })?;
        rd.only_keys(t, keys, |key, h| {
            format!(
                "`{path}`: unknown key `{key}` in {kind}{h}; expected: {}",
                keys.join(", ")
            )
        })?;
        let nt = NormalTable {
            value: self,
            example,
            t,
        };
        let min = nt.num("min")?;
        let max = nt.num("max")?;
        if let (Some((a, _)), Some((b, span))) = (&min, &max) {
            if !less(*a, *b) {
                return Err(self.entry.fail(
                    span.clone(),
                    format!("{kind} needs min < max, found min {a}, max {b}"),
                ));
            }
        }
        let d = if normal {
            let mean = nt.mean()?;
            Distribution::Normal {
                mean,
                sd: nt.spread("sd")?,
                min: min.map(|m| m.0),
                max: max.map(|m| m.0),
            }
        } else {
            let mu = nt.log_location(&min)?;
            Distribution::LogNormal {
                mu,
                sigma: nt.spread("sigma")?,
                min: min.map(|m| m.0),
                max: max.map(|m| m.0),
            }
        };
        if let Some((lo, hi)) = dist::standard_bounds(&d) {
            if !dist::truncation_ok(lo, hi) {
                return Err(self.entry.fail(
                    dv.span(),
                    format!("the truncation [min, max] holds (almost) none of the {kind}'s probability; widen it or move the centre"),
                ));
            }
        }
        Ok(d)
    }
}

/// A `normal` or `lognormal` table being read: its keys, for the errors.
struct NormalTable<'n, 's, 'a, 't> {
    value: &'n DistValue<'s, 'a, 't>,
    example: &'static str,
    t: &'s DeTable<'t>,
}

impl NormalTable<'_, '_, '_, '_> {
    /// The error "`path`: MESSAGE" at `span`.
    fn fail(&self, span: Range<usize>, message: impl Display) -> FileError {
        self.value.entry.fail(span, message)
    }

    /// The number at `key` with its place, if given.
    fn num(&self, key: &str) -> Result<Option<(f64, Range<usize>)>, FileError> {
        let (path, kind) = (self.value.entry.path, self.value.kind);
        self.t
            .get(key)
            .map(|v| {
                self.value
                    .entry
                    .rd
                    .src
                    .number(&format!("{path}: {kind}.{key}"), v)
                    .map(|x| (x, v.span()))
            })
            .transpose()
    }

    /// The number at `key` with its place, which must be given.
    fn need(&self, key: &str) -> Result<(f64, Range<usize>), FileError> {
        let (kind, example) = (self.value.kind, self.example);
        self.num(key)?.ok_or_else(|| {
            self.fail(
                self.value.dv.span(),
                format!("{kind} needs `{key}`; e.g. {example}"),
            )
        })
    }

    /// A normal's finite `mean`.
    fn mean(&self) -> Result<f64, FileError> {
        let (mean, mspan) = self.need("mean")?;
        if !mean.is_finite() {
            return Err(self.fail(mspan, "the mean must be finite"));
        }
        Ok(mean)
    }

    /// A lognormal's μ, from exactly one of `median` (positive) and `mu`
    /// (finite); its `min`, when given, must be positive.
    fn log_location(&self, min: &Option<(f64, Range<usize>)>) -> Result<f64, FileError> {
        let example = self.example;
        let mu = match (self.num("median")?, self.num("mu")?) {
            (Some((m, span)), None) => {
                if !(m > 0.0 && m.is_finite()) {
                    return Err(self.fail(
                        span,
                        format!("the lognormal median must be positive, found {m}"),
                    ));
                }
                libm::log(m)
            }
            (None, Some((mu, span))) => {
                if !mu.is_finite() {
                    return Err(self.fail(span, "mu must be finite"));
                }
                mu
            }
            _ => {
                return Err(self.fail(
                    self.value.dv.span(),
                    format!("lognormal needs exactly one of `median` and `mu`; e.g. {example}"),
                ))
            }
        };
        if let Some((m, span)) = min {
            if !less(0.0, *m) {
                return Err(self.fail(
                    span.clone(),
                    format!("a lognormal's min must be positive, found {m}"),
                ));
            }
        }
        Ok(mu)
    }

    /// The positive, finite spread at `key` (`sd` or `sigma`).
    fn spread(&self, key: &str) -> Result<f64, FileError> {
        let (spread, sspan) = self.need(key)?;
        if !(spread > 0.0 && spread.is_finite()) {
            return Err(self.fail(sspan, format!("{key} must be positive, found {spread}")));
        }
        Ok(spread)
    }
}
