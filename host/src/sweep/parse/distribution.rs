//! A `[vary]` entry's value: a fixed number or one distribution table,
//! checked against the parameter's range and whole-number flag.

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
    let d = match v.get_ref() {
        DeValue::Integer(_) | DeValue::Float(_) => {
            Distribution::Fixed(number_of(v.get_ref()).unwrap_or(f64::NAN))
        }
        DeValue::Table(t) => distribution_table(rd, path, v, t)?,
        other => {
            return Err(rd.err(
                v.span(),
                format!("`{path}` is a {}; {}", other.type_str(), expected()),
            ))
        }
    };
    if def.integer {
        check_whole_draws(rd, path, &d, v.span())?;
    }
    check_support(rd, path, def, &d, v.span())?;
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

/// A distribution table: exactly one distribution key (plus `weights` with
/// `choice`).
fn distribution_table(
    rd: &Reader<'_>,
    path: &str,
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
            return Err(rd.err(
                k.span(),
                format!(
                    "`{path}`: unknown distribution `{key}`{}; {}",
                    hint(key, &kinds),
                    expected()
                ),
            ));
        }
    }
    if dist_keys.len() != 1 {
        return Err(rd.err(
            v.span(),
            format!(
                "`{path}`: give exactly one distribution, found {}; {}",
                dist_keys.len(),
                expected()
            ),
        ));
    }
    let (k, dv) = *dist_keys[0];
    let kind = k.get_ref().as_ref();
    let weights = t.get("weights");
    if weights.is_some() && kind != "choice" {
        let (wk, _) = t.get_key_value("weights").expect("present");
        return Err(rd.err(
            wk.span(),
            format!("`{path}`: `weights` only goes with `choice`"),
        ));
    }
    let ctx = format!("{path}: {kind}");
    Ok(match kind {
        "fixed" => Distribution::Fixed(rd.src.number(&ctx, dv)?),
        "uniform" => parse_uniform(rd, path, &ctx, dv)?,
        "choice" => parse_choice(rd, path, &ctx, dv, weights)?,
        "linspace" => parse_linspace(rd, path, &ctx, dv)?,
        "normal" | "lognormal" => parse_normal(rd, path, kind, dv)?,
        _ => unreachable!("checked against KINDS"),
    })
}

/// `{ uniform = [min, max] }`.
fn parse_uniform(
    rd: &Reader<'_>,
    path: &str,
    ctx: &str,
    dv: &Spanned<DeValue<'_>>,
) -> Result<Distribution, FileError> {
    let xs = rd.number_array(ctx, dv)?;
    if xs.len() != 2 || !less(xs[0], xs[1]) {
        return Err(rd.err(
            dv.span(),
            format!("`{path}`: uniform takes [min, max] with min < max, found {xs:?}"),
        ));
    }
    Ok(Distribution::Uniform {
        min: xs[0],
        max: xs[1],
    })
}

/// `{ choice = [...] }`, optionally with `weights = [...]`.
fn parse_choice(
    rd: &Reader<'_>,
    path: &str,
    ctx: &str,
    dv: &Spanned<DeValue<'_>>,
    weights: Option<&Spanned<DeValue<'_>>>,
) -> Result<Distribution, FileError> {
    let xs = rd.number_array(ctx, dv)?;
    if xs.is_empty() {
        return Err(rd.err(
            dv.span(),
            format!("`{path}`: choice needs at least one value"),
        ));
    }
    let w = match weights {
        None => None,
        Some(wv) => Some(parse_weights(rd, path, xs.len(), wv)?),
    };
    Ok(Distribution::choice(xs, w))
}

/// A choice's `weights`: `n` non-negative numbers with a positive, finite sum.
fn parse_weights(
    rd: &Reader<'_>,
    path: &str,
    n: usize,
    wv: &Spanned<DeValue<'_>>,
) -> Result<Vec<f64>, FileError> {
    let w = rd.number_array(&format!("{path}: weights"), wv)?;
    let sum: f64 = w.iter().sum();
    if w.len() != n
        || w.iter().any(|x| !(x.is_finite() && *x >= 0.0))
        || !less(0.0, sum)
        || !sum.is_finite()
    {
        return Err(rd.err(
            wv.span(),
            format!(
                "`{path}`: weights must be {n} non-negative numbers with a positive, finite sum, found {w:?}"
            ),
        ));
    }
    Ok(w)
}

/// `{ linspace = [start, stop, count] }`.
fn parse_linspace(
    rd: &Reader<'_>,
    path: &str,
    ctx: &str,
    dv: &Spanned<DeValue<'_>>,
) -> Result<Distribution, FileError> {
    let arr = dv.get_ref().as_array().filter(|a| a.len() == 3);
    let Some(arr) = arr else {
        return Err(rd.err(
            dv.span(),
            format!(
                "`{path}`: linspace takes [start, stop, count], found {}",
                dv.get_ref().type_str()
            ),
        ));
    };
    let start = rd.src.number(ctx, &arr[0])?;
    let stop = rd.src.number(ctx, &arr[1])?;
    let num = rd.integer(&format!("{path}: linspace count"), &arr[2])?;
    if num == 0 || (num == 1 && start != stop) {
        return Err(rd.err(
            arr[2].span(),
            format!("`{path}`: linspace needs a count of at least 2 (or 1 with start = stop), found {num}"),
        ));
    }
    if num > dist::MAX_LEVELS {
        return Err(rd.err(
            arr[2].span(),
            format!("`{path}`: linspace takes at most {} levels, found {num}; for a fine spread use {{ uniform = [start, stop] }}", dist::MAX_LEVELS),
        ));
    }
    Ok(Distribution::Linspace { start, stop, num })
}

/// Everything a sampler can draw from `d` must be an allowed value of `def`.
fn check_support(
    rd: &Reader<'_>,
    path: &str,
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
    Err(rd.err(
        span,
        format!(
            "`{path}`: {} leaves the allowed range{reach}; expected values in [{}, {}] {}",
            d.describe(),
            def.min,
            def.max,
            def.unit
        ),
    ))
}

/// A parameter that is a count (`integer` in the table) takes only whole
/// numbers: a fixed value, a choice or a linspace whose values are all whole;
/// continuous distributions are refused.
fn check_whole_draws(
    rd: &Reader<'_>,
    path: &str,
    d: &Distribution,
    span: Range<usize>,
) -> Result<(), FileError> {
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

/// A `normal` or `lognormal` table being read: its keys, for the errors.
struct NormalTable<'r, 't, 'a, 'v> {
    rd: &'r Reader<'a>,
    path: &'r str,
    kind: &'r str,
    example: &'static str,
    dv: &'v Spanned<DeValue<'t>>,
    t: &'v DeTable<'t>,
}

impl NormalTable<'_, '_, '_, '_> {
    /// The number at `key` with its place, if given.
    fn num(&self, key: &str) -> Result<Option<(f64, Range<usize>)>, FileError> {
        let (path, kind) = (self.path, self.kind);
        self.t
            .get(key)
            .map(|v| {
                self.rd
                    .src
                    .number(&format!("{path}: {kind}.{key}"), v)
                    .map(|x| (x, v.span()))
            })
            .transpose()
    }

    /// The number at `key` with its place, which must be given.
    fn need(&self, key: &str) -> Result<(f64, Range<usize>), FileError> {
        let (path, kind, example) = (self.path, self.kind, self.example);
        self.num(key)?.ok_or_else(|| {
            self.rd.err(
                self.dv.span(),
                format!("`{path}`: {kind} needs `{key}`; e.g. {example}"),
            )
        })
    }

    /// A normal's finite `mean`.
    fn mean(&self) -> Result<f64, FileError> {
        let path = self.path;
        let (mean, mspan) = self.need("mean")?;
        if !mean.is_finite() {
            return Err(self
                .rd
                .err(mspan, format!("`{path}`: the mean must be finite")));
        }
        Ok(mean)
    }

    /// A lognormal's μ, from exactly one of `median` (positive) and `mu`
    /// (finite); its `min`, when given, must be positive.
    fn log_location(&self, min: &Option<(f64, Range<usize>)>) -> Result<f64, FileError> {
        let (rd, path, example) = (self.rd, self.path, self.example);
        let mu = match (self.num("median")?, self.num("mu")?) {
            (Some((m, span)), None) => {
                if !(m > 0.0 && m.is_finite()) {
                    return Err(rd.err(
                        span,
                        format!("`{path}`: the lognormal median must be positive, found {m}"),
                    ));
                }
                libm::log(m)
            }
            (None, Some((mu, span))) => {
                if !mu.is_finite() {
                    return Err(rd.err(span, format!("`{path}`: mu must be finite")));
                }
                mu
            }
            _ => {
                return Err(rd.err(
                    self.dv.span(),
                    format!(
                        "`{path}`: lognormal needs exactly one of `median` and `mu`; e.g. {example}"
                    ),
                ))
            }
        };
        if let Some((m, span)) = min {
            if !less(0.0, *m) {
                return Err(rd.err(
                    span.clone(),
                    format!("`{path}`: a lognormal's min must be positive, found {m}"),
                ));
            }
        }
        Ok(mu)
    }

    /// The positive, finite spread at `key` (`sd` or `sigma`).
    fn spread(&self, key: &str) -> Result<f64, FileError> {
        let path = self.path;
        let (spread, sspan) = self.need(key)?;
        if !(spread > 0.0 && spread.is_finite()) {
            return Err(self.rd.err(
                sspan,
                format!("`{path}`: {key} must be positive, found {spread}"),
            ));
        }
        Ok(spread)
    }
}

/// `{ normal = { mean, sd, min?, max? } }` or
/// `{ lognormal = { median | mu, sigma, min?, max? } }`.
fn parse_normal(
    rd: &Reader<'_>,
    path: &str,
    kind: &str,
    dv: &Spanned<DeValue<'_>>,
) -> Result<Distribution, FileError> {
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
        rd,
        path,
        kind,
        example,
        dv,
        t,
    };
    let min = nt.num("min")?;
    let max = nt.num("max")?;
    if let (Some((a, _)), Some((b, span))) = (&min, &max) {
        if !less(*a, *b) {
            return Err(rd.err(
                span.clone(),
                format!("`{path}`: {kind} needs min < max, found min {a}, max {b}"),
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
            return Err(rd.err(
                dv.span(),
                format!("`{path}`: the truncation [min, max] holds (almost) none of the {kind}'s probability; widen it or move the centre"),
            ));
        }
    }
    Ok(d)
}
