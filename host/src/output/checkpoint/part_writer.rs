//! Writing a run's rows into the checkpoint's parts as they arrive.

use anyhow::{Context, Result};
use arrow_schema::SchemaRef;
use parquet::file::properties::WriterProperties;

use super::super::interrupt;
use super::super::parquet::{results_batch, trace_batch, ParquetFile, ResultRow};
use super::{results_name, traces_name, Checkpoint};

/// Writes the parts of a run as its rows arrive (in id order).
pub struct PartWriter<'c> {
    cp: &'c Checkpoint,
    results_schema: SchemaRef,
    n_params: usize,
    results_props: WriterProperties,
    traces: Option<(SchemaRef, WriterProperties)>,
    /// The part being written, with its files.
    open: Option<(u64, ParquetFile, Option<ParquetFile>)>,
}

impl<'c> PartWriter<'c> {
    pub fn new(
        cp: &'c Checkpoint,
        results_schema: SchemaRef,
        n_params: usize,
        results_props: WriterProperties,
        traces: Option<(SchemaRef, WriterProperties)>,
    ) -> Self {
        PartWriter {
            cp,
            results_schema,
            n_params,
            results_props,
            traces,
            open: None,
        }
    }

    /// Write `rows` (consecutive ids) and their traces; every part completed
    /// by them is committed.
    pub fn write(&mut self, rows: &[ResultRow<'_>]) -> Result<()> {
        let mut rest = rows;
        while let Some(first) = rest.first() {
            let k = self.cp.part_of(first.id);
            let end = self.cp.part_ids(k).end;
            let n = rest.iter().take_while(|r| r.id < end).count();
            let (seg, tail) = rest.split_at(n);
            let (out, dir) = (self.cp.out.display(), self.cp.dir.display());
            let ctx = || format!("cannot write `{out}` (checkpoint part {k} in `{dir}`)");
            self.write_segment(k, seg).with_context(ctx)?;
            if seg[seg.len() - 1].id + 1 == end {
                self.finish_part().with_context(ctx)?;
            }
            rest = tail;
        }
        Ok(())
    }

    fn write_segment(&mut self, k: u64, seg: &[ResultRow<'_>]) -> Result<()> {
        if self.open.as_ref().is_none_or(|(open_k, ..)| *open_k != k) {
            anyhow::ensure!(self.open.is_none(), "part {k} began before the last ended");
            let _c = interrupt::lock();
            let results = ParquetFile::create(
                &self.cp.tmp(&results_name(k)),
                self.results_schema.clone(),
                self.results_props.clone(),
            )?;
            let traces = match &self.traces {
                Some((schema, props)) => Some(ParquetFile::create(
                    &self.cp.tmp(&traces_name(k)),
                    schema.clone(),
                    props.clone(),
                )?),
                None => None,
            };
            self.open = Some((k, results, traces));
        }
        let (_, results, traces) = self.open.as_mut().expect("opened above");
        results.write(&results_batch(&self.results_schema, self.n_params, seg)?)?;
        if let (Some(tw), Some((schema, _))) = (traces.as_mut(), &self.traces) {
            for r in seg {
                if let Some(tr) = &r.result.trace {
                    if let Some(b) = trace_batch(schema, r.id, &tr.data)? {
                        tw.write(&b)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn finish_part(&mut self) -> Result<()> {
        let (k, results, traces) = self.open.take().expect("a part is open");
        if let Some(t) = traces {
            t.finish()?;
        }
        results.finish()?;
        self.cp.commit_part(k)?;
        Ok(())
    }

    /// Every row has been written: no part may be left open.
    pub fn close(self) -> Result<()> {
        match self.open {
            None => Ok(()),
            Some((k, ..)) => anyhow::bail!("checkpoint part {k} was left incomplete"),
        }
    }
}
