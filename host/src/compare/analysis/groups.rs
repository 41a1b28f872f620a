//! Grouping the rows, choosing the pairs of groups to compare and pairing
//! their rows one to one where the sweep used common random numbers.

use std::collections::HashMap;

use anyhow::{bail, Result};

use super::super::data::Dataset;
use super::super::stats;
use super::Options;
use crate::reference::closest;

/// " (did you mean `c`?)" for the candidate closest to `word`, or nothing.
pub(super) fn hint(word: &str, candidates: &[String]) -> String {
    closest(word, candidates.iter().map(String::as_str))
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

/// The groups of the rows by the `--by` column, in order (by value for a
/// numeric column, else by name), and each group's row indices.
pub(super) struct Groups {
    pub(super) names: Vec<String>,
    pub(super) rows: Vec<Vec<usize>>,
}

impl Groups {
    /// Group the rows of `ds` by the column `by`.
    pub(super) fn of(ds: &Dataset, by: &str) -> Result<Self> {
        let (values, numbers) = match ds.column_values(by) {
            Some(v) => v,
            None => {
                let cols = ds.groupable_columns();
                bail!(
                    "cannot group by `{}`: no such column{}; columns: {}",
                    by,
                    hint(by, &cols),
                    cols.join(", ")
                )
            }
        };
        let mut groups: Vec<String> = Vec::new();
        let mut index: HashMap<&str, usize> = HashMap::new();
        let mut group_of = Vec::with_capacity(ds.len());
        for v in &values {
            let n = groups.len();
            let g = *index.entry(v.as_str()).or_insert_with(|| {
                groups.push(v.clone());
                n
            });
            group_of.push(g);
        }
        let mut order: Vec<usize> = (0..groups.len()).collect();
        match &numbers {
            Some(nums) => {
                let first: Vec<f64> = (0..groups.len())
                    .map(|g| nums[group_of.iter().position(|&x| x == g).unwrap_or(0)])
                    .collect();
                order.sort_by(|&a, &b| first[a].total_cmp(&first[b]));
            }
            None => order.sort_by(|&a, &b| groups[a].cmp(&groups[b])),
        }
        let mut rank = vec![0; groups.len()];
        for (r, &g) in order.iter().enumerate() {
            rank[g] = r;
        }
        let names: Vec<String> = order.iter().map(|&g| groups[g].clone()).collect();
        let mut rows = vec![Vec::new(); names.len()];
        for (i, &g) in group_of.iter().enumerate() {
            rows[rank[g]].push(i);
        }
        Ok(Groups { names, rows })
    }
}

/// Which pairs of groups are compared, and which of them pair up row by row.
pub(super) struct Pairing {
    /// (a, b) group indices of each comparison.
    pub(super) pairs: Vec<(usize, usize)>,
    /// For each of `pairs`, the row pairs (ia, ib) when the rows pair one to one.
    pub(super) row_pairs: Vec<Option<Vec<(usize, usize)>>>,
    /// When every group pairs with the first: each group's rows in the order
    /// of the first group's draws (to resample whole draws for P(best)).
    pub(super) all_paired: Option<Vec<Vec<usize>>>,
}

impl Pairing {
    pub(super) fn new(ds: &Dataset, opts: &Options, groups: &Groups) -> Self {
        let n = groups.names.len();
        let pairs: Vec<(usize, usize)> = match &opts.baseline {
            Some(b) => {
                let bi = groups.names.iter().position(|g| g == b).unwrap_or(0);
                (0..n).filter(|&g| g != bi).map(|g| (g, bi)).collect()
            }
            None => (0..n)
                .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
                .collect(),
        };
        let group_rows = &groups.rows;
        let keys = pairing_keys(ds, &opts.by);
        let row_pairs = pairs
            .iter()
            .map(|&(a, b)| {
                keys.as_ref()
                    .and_then(|k| pair_rows(k, &group_rows[a], &group_rows[b]))
            })
            .collect();
        let all_paired = keys.as_ref().and_then(|k| {
            let mut cols = vec![group_rows[0].clone()];
            for g in 1..n {
                let p = pair_rows(k, &group_rows[0], &group_rows[g])?;
                cols.push(p.into_iter().map(|(_, ib)| ib).collect());
            }
            Some(cols)
        });
        Pairing {
            pairs,
            row_pairs,
            all_paired,
        }
    }

    /// The compared pairs whose rows pair one to one, by name.
    pub(super) fn paired_groups(&self, names: &[String]) -> Vec<[String; 2]> {
        self.pairs
            .iter()
            .zip(&self.row_pairs)
            .filter(|(_, p)| p.is_some())
            .map(|(&(a, b), _)| [names[a].clone(), names[b].clone()])
            .collect()
    }
}

/// The key that pairs a row with its counterpart in another group: every
/// column that describes the variant's draw, i.e. all but the grouping column,
/// the ids, the metrics and the status.
fn pairing_keys(ds: &Dataset, by: &str) -> Option<Vec<Vec<u64>>> {
    let sample = ds.sample.as_ref()?;
    let mut layout_ids: HashMap<&str, u64> = HashMap::new();
    Some(
        (0..ds.len())
            .map(|i| {
                let mut k = vec![sample[i]];
                if by != "layout" {
                    let n = layout_ids.len() as u64;
                    k.push(*layout_ids.entry(ds.layout[i].as_str()).or_insert(n));
                }
                for c in &ds.params {
                    if c.name != by {
                        k.push(c.values[i].to_bits());
                    }
                }
                for c in &ds.other {
                    if c.name != by {
                        k.push(stats::stream_id(&c.values.text(i)));
                    }
                }
                k
            })
            .collect(),
    )
}

/// For two groups, the row pairs (ia, ib) if their rows pair one to one.
pub(super) fn pair_rows(
    keys: &[Vec<u64>],
    a: &[usize],
    b: &[usize],
) -> Option<Vec<(usize, usize)>> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let mut map: HashMap<&[u64], usize> = HashMap::with_capacity(b.len());
    for &i in b {
        if map.insert(&keys[i], i).is_some() {
            return None;
        }
    }
    let mut seen: HashMap<&[u64], ()> = HashMap::with_capacity(a.len());
    let mut pairs = Vec::with_capacity(a.len());
    for &i in a {
        if seen.insert(&keys[i], ()).is_some() {
            return None;
        }
        pairs.push((i, *map.get(keys[i].as_slice())?));
    }
    Some(pairs)
}
