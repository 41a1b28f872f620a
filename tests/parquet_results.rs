//! The results and traces files, read back with the parquet crate's Arrow
//! reader: the exact schema, metadata, values that match the sampling plan,
//! thread-count independence, sharding, traces and streaming row groups.

use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use arrow_array::{Array, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::DataType;
use diffsweep::reference::{CHANNELS, METRICS};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

mod common;
use common::{run_sweep_ok, wait_with_peak_kb, Dir, BIN};

const SWEEP: &str = r#"name = "parquet test"
seed = 99
samples = 40
sampler = "sobol"
vehicle = "suv"
[maneuver]
kind = "launch"
duration_s = 0.3
[road]
kind = "split"
left = "ice"
right = "dry"
[layouts]
awd = { front = "open", center = "open", rear = "open", drive = "awd" }
fwd = { front = "open", center = "open", rear = "open", drive = "fwd" }
[vary]
"vehicle.mass_kg" = { normal = { mean = 2000.0, sd = 50.0, min = 1850.0, max = 2150.0 } }
"driveline.final_drive_front" = { choice = [3.5, 3.9, 4.1] }
"road.mu_scale_right" = 0.95
"#;

/// A fresh directory `tag` holding `SWEEP` as s.toml, and that file's path.
fn with_sweep(tag: &str) -> (Dir, PathBuf) {
    let d = Dir::new(tag);
    let sweep = d.file("s.toml", SWEEP);
    (d, sweep)
}

struct Read {
    batches: Vec<RecordBatch>,
    kv: HashMap<String, String>,
    row_groups: usize,
}

fn read(path: &Path) -> Read {
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let md = b.metadata().clone();
    let kv = md
        .file_metadata()
        .key_value_metadata()
        .map(|v| {
            v.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let batches = b.build().unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    Read {
        batches,
        kv,
        row_groups: md.num_row_groups(),
    }
}

/// Column `name` of every batch of `r`, as an `A`, mapped by `values`.
fn column<A: Array + 'static, T>(r: &Read, name: &str, values: impl Fn(&A) -> Vec<T>) -> Vec<T> {
    r.batches
        .iter()
        .flat_map(|b| {
            let c = b.column_by_name(name).unwrap().as_any().downcast_ref::<A>();
            values(c.unwrap())
        })
        .collect()
}

fn u64s(r: &Read, name: &str) -> Vec<u64> {
    column(r, name, |c: &UInt64Array| c.values().to_vec())
}

fn f64_bits(r: &Read, name: &str) -> Vec<u64> {
    column(r, name, |c: &Float64Array| {
        c.values().iter().map(|x| x.to_bits()).collect()
    })
}

fn f64s(r: &Read, name: &str) -> Vec<f64> {
    column(r, name, |c: &Float64Array| c.values().to_vec())
}

fn strings(r: &Read, name: &str) -> Vec<String> {
    column(r, name, |c: &StringArray| {
        (0..c.len()).map(|i| c.value(i).to_string()).collect()
    })
}

fn all_columns(r: &Read) -> Vec<(String, Vec<u64>)> {
    let schema = r.batches[0].schema();
    schema
        .fields()
        .iter()
        .map(|f| {
            let v = match f.data_type() {
                DataType::UInt64 => u64s(r, f.name()),
                DataType::Float64 => f64_bits(r, f.name()),
                DataType::Utf8 => strings(r, f.name())
                    .iter()
                    .map(|s| {
                        s.bytes()
                            .fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(b as u64))
                    })
                    .collect(),
                other => panic!("unexpected type {other}"),
            };
            (f.name().clone(), v)
        })
        .collect()
}

#[test]
fn schema_metadata_and_values_match_the_plan() {
    let (d, sweep) = with_sweep("schema");
    let out = d.0.join("r.parquet");
    run_sweep_ok(&sweep, &out, &["--quiet"]);
    let r = read(&out);
    let schema = r.batches[0].schema();
    let mut expect: Vec<(String, DataType)> = vec![
        ("variant_id".into(), DataType::UInt64),
        ("layout".into(), DataType::Utf8),
        ("sample".into(), DataType::UInt64),
        ("vehicle.mass_kg".into(), DataType::Float64),
        ("driveline.final_drive_front".into(), DataType::Float64),
        ("road.mu_scale_right".into(), DataType::Float64),
    ];
    for m in METRICS {
        expect.push((m.name.into(), DataType::Float64));
    }
    expect.push(("status".into(), DataType::Utf8));
    expect.push(("message".into(), DataType::Utf8));
    let got: Vec<(String, DataType)> = schema
        .fields()
        .iter()
        .map(|f| (f.name().clone(), f.data_type().clone()))
        .collect();
    assert_eq!(got, expect);
    assert_eq!(
        schema
            .field_with_name("vehicle.mass_kg")
            .unwrap()
            .metadata()["unit"],
        "kg"
    );

    assert_eq!(r.row_groups, 1);
    assert_eq!(r.kv["diffsweep.sweep_toml"], SWEEP);
    assert_eq!(r.kv["diffsweep.version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(r.kv["diffsweep.backend"], "cpu");
    assert!(!r.kv["diffsweep.device"].is_empty());
    assert_eq!(r.kv["diffsweep.seed"], "99");
    assert_eq!(r.kv["diffsweep.samples"], "40");
    assert_eq!(r.kv["diffsweep.sampler"], "sobol");
    assert_eq!(r.kv["diffsweep.id_range"], "0..80");
    assert!(r.kv["diffsweep.metric_units"].contains("\"final_speed_mps\":\"m/s\""));

    // Rows: ids in order, layout and sample from the id, values from the plan.
    let plan = diffsweep::sweep::Plan::new(
        diffsweep::sweep::parse("s.toml", SWEEP, Path::new(".")).unwrap(),
    );
    let ids = u64s(&r, "variant_id");
    assert_eq!(ids, (0..80).collect::<Vec<_>>());
    let layouts = strings(&r, "layout");
    let samples = u64s(&r, "sample");
    let mass = f64_bits(&r, "vehicle.mass_kg");
    let fd = f64_bits(&r, "driveline.final_drive_front");
    let status = strings(&r, "status");
    for i in 0..80usize {
        let v = plan.variant(i as u64);
        assert_eq!(layouts[i], if i < 40 { "awd" } else { "fwd" });
        assert_eq!(samples[i], (i % 40) as u64);
        assert_eq!(mass[i], v.values[0].to_bits());
        assert_eq!(fd[i], v.values[1].to_bits());
        assert_eq!(status[i], "ok");
    }
    // Common random numbers in the file: sample s has the same draws in both layouts.
    for s in 0..40 {
        assert_eq!(mass[s], mass[s + 40]);
        assert_eq!(fd[s], fd[s + 40]);
    }
    // Flags are 0/1 and metrics are finite for ok rows.
    let lift = f64_bits(&r, "lift_off");
    assert!(lift
        .iter()
        .all(|b| *b == 0f64.to_bits() || *b == 1f64.to_bits()));
    let speed = f64_bits(&r, "final_speed_mps");
    assert!(speed.iter().all(|b| f64::from_bits(*b).is_finite()));
}

/// 1 and 2 threads give byte-identical files (no thread count or time is
/// recorded in the file, and the results do not depend on scheduling).
#[test]
fn thread_count_does_not_change_a_byte() {
    let (d, sweep) = with_sweep("threads");
    let a = d.0.join("a.parquet");
    let b = d.0.join("b.parquet");
    run_sweep_ok(&sweep, &a, &["--threads", "1", "--quiet"]);
    run_sweep_ok(&sweep, &b, &["--threads", "2", "--quiet"]);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

/// `--backend cpu-f32` records its name, gives every row the f64 lanes'
/// status, metrics close to theirs (f32 arithmetic: 1e-3 relative for the
/// distance and final speed of these launches) and the same bytes on 1 and
/// 2 threads.
#[test]
fn f32_lanes_write_their_own_rows() {
    let (d, sweep) = with_sweep("f32");
    let [f64_out, a, b] = ["f64", "a", "b"].map(|n| d.0.join(format!("{n}.parquet")));
    run_sweep_ok(&sweep, &f64_out, &["--quiet", "--backend", "cpu"]);
    run_sweep_ok(
        &sweep,
        &a,
        &["--quiet", "--backend", "cpu-f32", "--threads", "1"],
    );
    run_sweep_ok(
        &sweep,
        &b,
        &["--quiet", "--backend", "cpu-f32", "--threads", "2"],
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let (r64, r32) = (read(&f64_out), read(&a));
    assert_eq!(r32.kv["diffsweep.backend"], "cpu-f32");
    assert_eq!(strings(&r32, "status"), strings(&r64, "status"));
    for name in ["distance_m", "final_speed_mps"] {
        let (x, y) = (f64s(&r32, name), f64s(&r64, name));
        for (i, (a, b)) in x.iter().zip(&y).enumerate() {
            assert!(
                (a - b).abs() <= 1e-3 * b.abs().max(1.0),
                "{name} row {i}: f32 lanes {a}, f64 lanes {b}"
            );
        }
    }
}

/// Shards [0, n) and [n, 2n) run separately hold exactly the rows of [0, 2n).
#[test]
fn shards_concatenate_to_the_whole_run() {
    let (d, sweep) = with_sweep("shards");
    let [whole, s0, s1] = ["whole", "s0", "s1"].map(|n| d.0.join(format!("{n}.parquet")));
    run_sweep_ok(&sweep, &whole, &["--quiet", "--ids", "0..60"]);
    let shard0 = ["--quiet", "--ids", "0..30", "--threads", "1"];
    run_sweep_ok(&sweep, &s0, &shard0);
    run_sweep_ok(&sweep, &s1, &["--quiet", "--ids", "30..60"]);
    let (w, a, b) = (read(&whole), read(&s0), read(&s1));
    assert_eq!(a.kv["diffsweep.id_range"], "0..30");
    for ((name, wv), ((_, av), (_, bv))) in all_columns(&w)
        .into_iter()
        .zip(all_columns(&a).into_iter().zip(all_columns(&b)))
    {
        let joined: Vec<u64> = av.into_iter().chain(bv).collect();
        assert_eq!(joined, wv, "column {name}");
    }
}

/// Traces: long form, one row per recorded step of each traced variant, the
/// channels in `CHANNELS` order; the results are unchanged by tracing.
#[test]
fn traces_are_long_form_and_do_not_change_results() {
    let (d, sweep) = with_sweep("traces");
    let [out, plain, tr] = ["r", "plain", "t"].map(|n| d.0.join(format!("{n}.parquet")));
    let trace = ["--trace", "3,41-42", "--trace-out", tr.to_str().unwrap()];
    run_sweep_ok(
        &sweep,
        &out,
        &[&["--quiet"], &trace[..], &["--trace-every", "20"]].concat(),
    );
    run_sweep_ok(&sweep, &plain, &["--quiet"]);
    let t = read(&tr);
    let schema = t.batches[0].schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let mut expect = vec!["variant_id"];
    expect.extend(CHANNELS.iter().map(|c| c.name));
    assert_eq!(names, expect);
    assert_eq!(names[1], "t_s");
    let ids = u64s(&t, "variant_id");
    // 0.3 s at 1 ms = 300 steps; every 20th (0, 20, ..., 280) plus the last = 16 rows.
    for id in [3u64, 41, 42] {
        assert_eq!(ids.iter().filter(|x| **x == id).count(), 16, "variant {id}");
    }
    assert_eq!(ids.len(), 48);
    let time: Vec<f64> = f64_bits(&t, "t_s")
        .into_iter()
        .map(f64::from_bits)
        .collect();
    assert!(time[..16].windows(2).all(|w| w[1] > w[0]));
    assert_eq!(t.kv["diffsweep.trace_ids"], "3,41,42");
    let (a, b) = (read(&out), read(&plain));
    for ((n, x), (_, y)) in all_columns(&a).into_iter().zip(all_columns(&b)) {
        assert_eq!(x, y, "column {n}");
    }
}

/// 10⁶ one-step variants: the file has many row groups (streamed, not held
/// in memory) and the process's resident memory stays far below what the
/// results would take in memory (10⁶ rows × 33 columns × 8 B ≈ 260 MB).
#[test]
fn a_million_variants_stream_in_flat_memory() {
    let d = Dir::new("million");
    let sweep = d.file(
        "s.toml",
        r#"seed = 1
samples = 1000000
sampler = "sobol"
[maneuver]
kind = "launch"
duration_s = 0.001
[vary]
"vehicle.mass_kg" = { uniform = [1800.0, 2200.0] }
"#,
    );
    let out = d.0.join("r.parquet");
    let child = Command::new(BIN)
        .args(["run", sweep.to_str().unwrap(), "--out"])
        .args([out.to_str().unwrap(), "--quiet"])
        .spawn()
        .unwrap();
    let (o, peak_kb) = wait_with_peak_kb(child, Duration::from_millis(25));
    assert!(o.status.success());
    let b = ParquetRecordBatchReaderBuilder::try_new(File::open(&out).unwrap()).unwrap();
    let md = b.metadata();
    assert_eq!(md.file_metadata().num_rows(), 1_000_000);
    assert!(
        md.num_row_groups() >= 15,
        "{} row groups",
        md.num_row_groups()
    );
    if cfg!(target_os = "linux") {
        assert!(peak_kb > 0, "could not read the child's memory use");
        assert!(
            peak_kb < 150_000,
            "peak resident memory {peak_kb} kB: results are not streamed"
        );
    }
}
