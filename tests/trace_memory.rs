//! Traces are streamed: the peak memory of a run does not grow with the
//! number of traced variants (chunks holding traces are cut to a byte
//! budget and trace row groups are small). Linux (reads the child's VmHWM).

#![cfg(target_os = "linux")]

use std::path::Path;
use std::process::Command;
use std::time::Duration;

mod common;
use common::{stderr, wait_with_peak_kb, Dir, BIN};

/// 400 variants of a 2 s launch, each traced at every step: 2000 rows of
/// about 0.6 kB, 1.2 MB per traced variant (470 MB for all 400 if a run
/// held them at once).
const SWEEP: &str = concat!(
    "seed = 1\nsamples = 400\n",
    sweep_part!(launch "2.0"),
    sweep_part!(vary_mass),
);

/// Peak resident memory (kB) of a run tracing `ids`, and its trace rows.
fn peak_kb(dir: &Path, ids: &str) -> (u64, u64) {
    let child = Command::new(BIN)
        .current_dir(dir)
        .args([
            "run",
            "s.toml",
            "--out",
            "r.parquet",
            "--trace",
            ids,
            "--trace-out",
            "t.parquet",
            "--trace-every",
            "1",
            "--backend",
            "cpu",
            "--threads",
            "2",
            "--force",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (o, peak) = wait_with_peak_kb(child, Duration::from_millis(10));
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let rows = err
        .lines()
        .find_map(|l| l.trim().strip_suffix("trace rows -> t.parquet"))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no trace row count in: {err}"));
    (peak, rows)
}

#[test]
fn four_hundred_traced_variants_use_less_than_twice_the_memory_of_ten() {
    let d = Dir::new("tracemem");
    d.file("s.toml", SWEEP);
    let (ten, rows10) = peak_kb(&d.0, "0-9");
    let (four_hundred, rows400) = peak_kb(&d.0, "0-399");
    println!("peak resident memory: 10 traced {ten} kB, 400 traced {four_hundred} kB");
    assert_eq!(rows10, 10 * 2000);
    assert_eq!(rows400, 400 * 2000);
    assert!(ten > 0, "could not read the child's memory use");
    assert!(
        four_hundred < 2 * ten,
        "400 traced variants peaked at {four_hundred} kB, 10 at {ten} kB: traces are not streamed"
    );
}
