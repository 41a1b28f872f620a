//! The CPU reference (f64) gives exactly the results it gave when
//! `tests/data/model_identity.txt` was written, bit for bit: a guard for
//! refactorings of the model that must not change a figure.
//!
//! The variants are the three seeded random sets of the GPU agreement test
//! (`tests/agreement_sets`): open differentials with ideal, electric and
//! series-hybrid powertrains; the same with combustion drawn instead of some
//! hybrids; and a differential kind drawn at every place (every coupling
//! kind). Together about 7700 variants over every layout kind, maneuver (drive
//! cycles included), road kind, tire law, vertical model and powertrain, plus
//! a few invalid variants. Every 50th variant is traced (every 7th step), so
//! the trace channels are covered too.
//!
//! The file holds one digest (xxHash64 of the f64 bit patterns, in variant order)
//! per set and metric, one for the statuses, steps and messages, and one for
//! the traces. A mismatch names the metrics that changed. A change that is
//! meant to change the model rewrites the file with
//! `DIFFSWEEP_BLESS=1 cargo test --release --test model_identity` (say so in
//! the commit). `DIFFSWEEP_DUMP=FILE` also writes every value, one line per
//! variant, for a before/after comparison of what changed and by how much.

mod agreement_sets;

use std::fmt::Write as _;
use std::hash::Hasher;
use std::path::Path;

use agreement_sets::*;
use diffsweep::reference::{simulate_batch, Variant, VariantResult, METRICS};
use twox_hash::XxHash64;

const DIGEST_FILE: &str = "tests/data/model_identity.txt";

/// The three sets, named.
fn sets() -> Vec<(&'static str, Vec<Variant>)> {
    vec![
        ("open", agreement_set(false, false)),
        ("combustion", agreement_set(false, true)),
        ("couplings", agreement_set(true, false)),
    ]
}

/// Trace every 50th variant, every 7th step.
fn with_traces(mut vs: Vec<Variant>) -> Vec<Variant> {
    for v in vs.iter_mut().step_by(50) {
        v.options.trace_decimation = Some(7);
    }
    vs
}

fn digest(values: impl Iterator<Item = u64>) -> u64 {
    let mut h = XxHash64::with_seed(0);
    for v in values {
        h.write_u64(v);
    }
    h.finish()
}

/// Digest lines of one set: `set key digest`.
fn digest_lines(set: &str, results: &[VariantResult]) -> Vec<String> {
    let mut lines = Vec::new();
    for (k, def) in METRICS.iter().enumerate() {
        let d = digest(results.iter().map(|r| r.metrics[k].to_bits()));
        lines.push(format!("{set} {} {d:016x}", def.name));
    }
    let outcome = {
        let mut h = XxHash64::with_seed(0);
        for r in results {
            h.write(r.status.name().as_bytes());
            h.write_u64(r.steps);
            h.write(r.message.as_deref().unwrap_or("").as_bytes());
            h.write_u8(0);
        }
        h.finish()
    };
    lines.push(format!("{set} status,steps,message {outcome:016x}"));
    let traces = digest(
        results
            .iter()
            .filter_map(|r| r.trace.as_ref())
            .flat_map(|t| t.data.iter().map(|x| x.to_bits())),
    );
    lines.push(format!("{set} traces {traces:016x}"));
    lines
}

/// Every value of every variant, for `DIFFSWEEP_DUMP`.
fn dump_lines(set: &str, results: &[VariantResult], out: &mut String) {
    for (i, r) in results.iter().enumerate() {
        let _ = write!(out, "{set} {i} {} {}", r.status.name(), r.steps);
        for x in r.metrics {
            let _ = write!(out, " {x:e}");
        }
        out.push('\n');
    }
}

#[test]
fn reference_results_are_bit_identical_to_the_recorded_ones() {
    let mut lines = Vec::new();
    let mut dump = String::new();
    for (name, vs) in sets() {
        let results = simulate_batch(&with_traces(vs));
        assert!(
            results.iter().filter(|r| r.trace.is_some()).count() > 10,
            "{name}: traced variants missing"
        );
        lines.extend(digest_lines(name, &results));
        dump_lines(name, &results, &mut dump);
    }
    if let Some(path) = std::env::var_os("DIFFSWEEP_DUMP") {
        std::fs::write(&path, &dump).expect("write the dump");
    }
    let got = lines.join("\n") + "\n";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(DIGEST_FILE);
    if std::env::var_os("DIFFSWEEP_BLESS").is_some() {
        std::fs::write(&path, &got).expect("write the digests");
        return;
    }
    let want = std::fs::read_to_string(&path).expect("tests/data/model_identity.txt");
    let changed: Vec<String> = got
        .lines()
        .zip(want.lines())
        .filter(|(g, w)| g != w)
        .map(|(g, _)| g.rsplit_once(' ').map_or(g, |(k, _)| k).to_string())
        .collect();
    assert_eq!(
        got.lines().count(),
        want.lines().count(),
        "the digest file has another set of metrics: re-bless it if the metric table changed on purpose"
    );
    assert!(
        changed.is_empty(),
        "the reference's results changed for: {}\n(DIFFSWEEP_DUMP=FILE writes every value for a comparison; \
         DIFFSWEEP_BLESS=1 records the new results when the change is meant)",
        changed.join(", ")
    );
}
