//! Output files of `diffsweep run`: Parquet results and traces (schema in
//! docs/results.md), written so that no file is ever lost or left half
//! written (docs/cli.md, "Output files, interrupts and resume").
//!
//! - [`target`]: where an output goes and whether it may go there (only
//!   regular files are replaced, never an input, results and traces are
//!   different files however spelled), checked before anything runs.
//! - [`checkpoint`]: completed row groups are committed as Parquet parts in
//!   a checkpoint directory beside the output, so a killed run can be
//!   resumed; at the end they are concatenated (no re-encoding) and renamed
//!   onto the output. Nothing ever appears at an output path unless the whole
//!   run succeeded, and output files get the default permissions (0666 less
//!   the umask).
//! - [`interrupt`]: SIGINT and SIGTERM remove the partial files and exit
//!   130 or 143.
//! - [`parquet`]: schemas, encoding, concatenation.
//!
//! Row groups are streamed as results arrive, so memory stays flat however
//! many variants run.

pub mod checkpoint;
pub mod interrupt;
pub mod parquet;
pub mod target;

pub use checkpoint::{Checkpoint, Fingerprint, PartWriter, TraceFingerprint};
pub use parquet::{results_schema, traces_schema, Metadata, ResultRow, ROW_GROUP_ROWS, ZSTD_LEVEL};
pub use target::{check_targets, OutputExists, OutputRefused, OutputTarget, Targets};

/// A JSON string literal.
pub fn json_string(s: &str) -> String {
    quoted(s, |c| (c as u32) < 0x20, false)
}

/// `s` in double quotes with `"`, `\`, newline, carriage return and tab
/// escaped as `\"`, `\\`, `\n`, `\r`, `\t`, and every other character that
/// `escaped` picks as `\uXXXX` (hex digits in upper case with `upper_hex`):
/// a JSON string, or a TOML basic string.
pub fn quoted(s: &str, escaped: fn(char) -> bool, upper_hex: bool) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if escaped(c) && upper_hex => out.push_str(&format!("\\u{:04X}", c as u32)),
            c if escaped(c) => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A JSON object of string values, keys in the given order.
pub fn json_object<'a>(pairs: impl IntoIterator<Item = (&'a str, &'a str)>) -> String {
    let body: Vec<String> = pairs
        .into_iter()
        .map(|(k, v)| format!("{}:{}", json_string(k), json_string(v)))
        .collect();
    format!("{{{}}}", body.join(","))
}

/// A short description of the machine (CPU model, architecture, logical CPUs).
pub fn cpu_device() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model} ({}, {cpus} logical CPUs)", std::env::consts::ARCH)
}
