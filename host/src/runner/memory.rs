//! A run held in memory: the same plan → chunks → backend pipeline as
//! [`super::run`], with the rows kept as Arrow record batches instead of
//! being written to Parquet (the Python package hands them to pyarrow
//! through the Arrow C data interface). No file is written, no checkpoint
//! kept and no signal handler installed; the caller watches the progress
//! and may cancel.

use std::collections::{BTreeSet, HashMap};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;
use arrow_array::RecordBatch;
use arrow_schema::{Schema, SchemaRef};

use super::{chunk_size, metadata, param_columns, pipeline, Chunking, Computed, RunSummary};
use crate::backend::Backend;
use crate::output::parquet::results_batch;
use crate::output::results_schema;
use crate::sweep::Plan;

/// The rows of a run: the results schema with the results file's key-value
/// metadata as schema metadata (docs/results.md), and the batches in
/// variant-id order.
pub struct MemoryRun {
    pub schema: SchemaRef,
    pub batches: Vec<RecordBatch>,
    pub summary: RunSummary,
}

/// What the caller of [`run_in_memory`] watches and controls.
#[derive(Debug, Default)]
pub struct Watch {
    /// Variants done so far (updated after each chunk).
    pub done: AtomicU64,
    /// Set to stop the run after the chunk in flight (it then fails with
    /// [`Cancelled`]).
    pub cancel: AtomicBool,
}

/// The error of a run stopped through [`Watch::cancel`].
#[derive(Debug)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the run was cancelled")
    }
}

impl std::error::Error for Cancelled {}

/// The results schema of `plan` with the metadata of a run of `ids` on
/// `backend` (the key-value metadata `diffsweep run` writes).
pub fn results_schema_with_metadata(
    plan: &Plan,
    backend: &dyn Backend,
    ids: &Range<u64>,
) -> SchemaRef {
    let params = param_columns(plan);
    let md: HashMap<String, String> = metadata(plan, backend, ids).into_iter().collect();
    let schema = results_schema(&params);
    Arc::new(Schema::new_with_metadata(schema.fields().clone(), md))
}

/// Run `ids` of the plan on `backend` (`chunk` variants per backend call,
/// None: the backend's preference) into record batches, one per chunk.
pub fn run_in_memory(
    plan: &Plan,
    backend: &mut dyn Backend,
    ids: Range<u64>,
    chunk: Option<usize>,
    watch: &Watch,
) -> Result<MemoryRun> {
    let start = Instant::now();
    let schema = results_schema_with_metadata(plan, &*backend, &ids);
    let no_traces = BTreeSet::new();
    let chunking = Chunking {
        chunk: chunk_size(chunk, &*backend),
        parts: None,
        trace_ids: &no_traces,
        trace_every: 1,
    };
    let (batches, mut summary) = pipeline(plan, backend, ids, &chunking, |rx| {
        collect_chunks(plan, &schema, rx, watch)
    })?;
    summary.wall = start.elapsed();
    Ok(MemoryRun {
        schema,
        batches,
        summary,
    })
}

/// The writer stage of a run in memory: each computed chunk as a record
/// batch, counted in the summary; stops with [`Cancelled`] when asked.
fn collect_chunks(
    plan: &Plan,
    schema: &SchemaRef,
    rx: std::sync::mpsc::Receiver<Computed>,
    watch: &Watch,
) -> Result<(Vec<RecordBatch>, RunSummary)> {
    let n_params = plan.sweep.vary.len();
    let mut batches = Vec::new();
    let mut sum = RunSummary::default();
    for (specs, out) in rx {
        if watch.cancel.load(Ordering::Relaxed) {
            return Err(Cancelled.into());
        }
        let rows = super::result_rows(plan, &specs, &out);
        batches.push(results_batch(schema, n_params, &rows)?);
        sum.count_chunk(&specs, &out);
        watch.done.fetch_add(specs.len() as u64, Ordering::Relaxed);
    }
    Ok((batches, sum))
}
