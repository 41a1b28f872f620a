//! The `[sensitivity]` table and the Saltelli design's sizes (sampler
//! `saltelli`, docs/sensitivity.md).

use toml::de::{DeTable, DeValue};

use diffsweep_reference::FileError;

use super::super::sampler::SamplerKind;
use super::reader::{entries, Reader};
use super::SaltelliSpec;
use crate::sensitivity::design::group_size;

const KEYS: &[&str] = &["second_order"];

/// `second_order` of `[sensitivity]` (false when the table is absent); the
/// table is refused with any sampler but `saltelli`.
fn second_order(
    rd: &Reader<'_>,
    top: &DeTable<'_>,
    sampler: SamplerKind,
) -> Result<bool, FileError> {
    let Some((key, v)) = top.get_key_value("sensitivity") else {
        return Ok(false);
    };
    if sampler != SamplerKind::Saltelli {
        return Err(rd.err(
            key.span(),
            format!("[sensitivity] needs sampler = \"saltelli\" (found sampler \"{sampler}\"): only the Saltelli design has the rows the Sobol indices need"),
        ));
    }
    let t = rd.table("sensitivity", v)?;
    rd.only_keys_in(t, KEYS, "[sensitivity]")?;
    let mut second = false;
    for (k, v) in entries(t) {
        if k.get_ref().as_ref() == "second_order" {
            second = match v.get_ref() {
                DeValue::Boolean(b) => *b,
                other => {
                    return Err(rd.err(
                        v.span(),
                        format!(
                            "`second_order` must be true or false, found {}",
                            other.type_str()
                        ),
                    ))
                }
            };
        }
    }
    Ok(second)
}

/// The Saltelli design of a sweep with `base` base samples and `dims`
/// stochastic parameters (None for other samplers), and its rows per layout.
pub(super) fn saltelli(
    rd: &Reader<'_>,
    top: &DeTable<'_>,
    sampler: SamplerKind,
    base: u64,
    dims: usize,
) -> Result<(Option<SaltelliSpec>, u64), FileError> {
    let second = second_order(rd, top, sampler)?;
    if sampler != SamplerKind::Saltelli {
        return Ok((None, base));
    }
    let spec = SaltelliSpec {
        base_samples: base,
        second_order: second,
    };
    let at = top.get("samples").map_or(0..0, |v| v.span());
    let rows = spec.rows(dims).map_err(|e| rd.err(at, e))?;
    Ok((Some(spec), rows))
}

impl SaltelliSpec {
    /// Sample rows per layout: base × (d + 2), or base × (2d + 2) with
    /// second order; an error when that overflows.
    pub fn rows(&self, dims: usize) -> Result<u64, String> {
        let g = group_size(dims, self.second_order);
        self.base_samples.checked_mul(g).ok_or_else(|| {
            format!(
                "{} base samples × {g} rows per base sample overflow 64 bits; use fewer samples",
                self.base_samples
            )
        })
    }
}
