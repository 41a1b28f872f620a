//! Parquet output of results and traces (issue "Sweeps from the CLI"); the
//! schema is documented in docs/results.md.
//!
//! Both files are written to a temporary file beside the destination and
//! renamed onto it only once complete, so a run that fails or is killed never
//! leaves a file (truncated or not) at the output path. Row groups are
//! streamed as results arrive, so memory stays flat however many variants run.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use diffsweep_reference::{VariantResult, CHANNELS, METRICS, N_CHANNELS};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;
use tempfile::NamedTempFile;

/// Rows per Parquet row group (a row group is flushed whenever this many
/// rows have arrived, so at most this many rows are buffered).
pub const ROW_GROUP_ROWS: usize = 65_536;

/// zstd level of every column.
pub const ZSTD_LEVEL: i32 = 3;

/// The output path exists and `--force` was not given.
#[derive(Debug)]
pub struct OutputExists(pub PathBuf);

impl std::fmt::Display for OutputExists {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` already exists; pass --force to overwrite it (it was left untouched)",
            self.0.display()
        )
    }
}

impl std::error::Error for OutputExists {}

/// Fail early if `path` exists and may not be overwritten.
pub fn check_writable(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        return Err(OutputExists(path.to_path_buf()).into());
    }
    if path.is_dir() {
        bail!("`{}` is a directory; expected a file path", path.display());
    }
    Ok(())
}

/// A file written under a temporary name in the destination's directory and
/// renamed onto the destination by [`AtomicFile::commit`]; dropped
/// uncommitted, the temporary file is removed.
pub struct AtomicFile {
    tmp: NamedTempFile,
    dest: PathBuf,
    force: bool,
}

impl AtomicFile {
    pub fn create(dest: &Path, force: bool) -> Result<Self> {
        check_writable(dest, force)?;
        let dir = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".partial")
            .tempfile_in(&dir)
            .with_context(|| {
                format!(
                    "cannot create a temporary file in `{}` for `{}`",
                    dir.display(),
                    dest.display()
                )
            })?;
        Ok(AtomicFile {
            tmp,
            dest: dest.to_path_buf(),
            force,
        })
    }

    /// The temporary file's path.
    pub fn temp_path(&self) -> &Path {
        self.tmp.path()
    }

    /// A second handle to the temporary file, for the Parquet writer.
    pub fn handle(&self) -> Result<File> {
        Ok(self.tmp.as_file().try_clone()?)
    }

    /// Flush to disk and rename onto the destination (never replacing an
    /// existing file unless forced).
    pub fn commit(self) -> Result<()> {
        self.tmp
            .as_file()
            .sync_all()
            .with_context(|| format!("cannot flush `{}`", self.tmp.path().display()))?;
        let dest = self.dest.clone();
        let r = if self.force {
            self.tmp.persist(&dest)
        } else {
            self.tmp.persist_noclobber(&dest)
        };
        match r {
            Ok(_) => Ok(()),
            Err(e) if !self.force && dest.exists() => {
                drop(e);
                Err(OutputExists(dest).into())
            }
            Err(e) => Err(anyhow::Error::from(e.error)).with_context(|| {
                format!("cannot rename the finished file onto `{}`", dest.display())
            }),
        }
    }
}

/// Key-value metadata as written to the file.
pub type Metadata = Vec<(String, String)>;

/// Writer settings. Dictionary encoding only for the two string columns
/// (`layout`, `status`: a handful of distinct values): on the float columns
/// it hashed every value into a dictionary that the writer then abandoned
/// for plain encoding (distinct draws and metrics), a quarter of a short
/// sweep's run time on the writer thread (perf, 2-step maneuvers); zstd
/// compresses the constant and NaN columns as well without it.
fn properties(metadata: &Metadata) -> Result<WriterProperties> {
    Ok(WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(ZSTD_LEVEL)?))
        .set_dictionary_enabled(false)
        .set_column_dictionary_enabled(ColumnPath::from("layout"), true)
        .set_column_dictionary_enabled(ColumnPath::from("status"), true)
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_created_by(format!("diffsweep {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
        .build())
}

fn field(name: &str, ty: DataType, unit: Option<&str>) -> Field {
    let f = Field::new(name, ty, false);
    match unit {
        Some(u) => f.with_metadata(std::collections::BTreeMap::from([(
            "unit".to_string(),
            u.to_string(),
        )])),
        None => f,
    }
}

/// The results schema: `variant_id`, `layout`, `sample`, one Float64 per
/// varied parameter (with its unit), every metric in `METRICS` order, `status`.
pub fn results_schema(params: &[(String, String)]) -> SchemaRef {
    let mut fields = vec![
        field("variant_id", DataType::UInt64, None),
        field("layout", DataType::Utf8, None),
        field("sample", DataType::UInt64, None),
    ];
    for (path, unit) in params {
        fields.push(field(path, DataType::Float64, Some(unit)));
    }
    for m in METRICS {
        fields.push(field(m.name, DataType::Float64, Some(m.unit)));
    }
    fields.push(field("status", DataType::Utf8, None));
    Arc::new(Schema::new(fields))
}

/// The traces schema: `variant_id`, then one Float64 per `CHANNELS` entry.
pub fn traces_schema() -> SchemaRef {
    let mut fields = vec![field("variant_id", DataType::UInt64, None)];
    for c in CHANNELS {
        fields.push(field(c.name, DataType::Float64, None));
    }
    Arc::new(Schema::new(fields))
}

/// One finished variant, as a row of the results file.
pub struct ResultRow<'a> {
    pub id: u64,
    pub layout: &'a str,
    pub sample: u64,
    pub values: &'a [f64],
    pub result: &'a VariantResult,
}

/// Streams result rows into a Parquet file.
pub struct ResultsWriter {
    writer: ArrowWriter<File>,
    file: AtomicFile,
    schema: SchemaRef,
    n_params: usize,
    rows: u64,
}

impl ResultsWriter {
    /// `params` are the varied parameters' (path, unit) in column order.
    pub fn create(
        dest: &Path,
        force: bool,
        params: &[(String, String)],
        metadata: &Metadata,
    ) -> Result<Self> {
        let file = AtomicFile::create(dest, force)?;
        let schema = results_schema(params);
        let writer =
            ArrowWriter::try_new(file.handle()?, schema.clone(), Some(properties(metadata)?))?;
        Ok(ResultsWriter {
            writer,
            file,
            schema,
            n_params: params.len(),
            rows: 0,
        })
    }

    pub fn temp_path(&self) -> &Path {
        self.file.temp_path()
    }

    /// Append rows (in any number; row groups are cut at [`ROW_GROUP_ROWS`]).
    pub fn write(&mut self, rows: &[ResultRow<'_>]) -> Result<()> {
        if rows.is_empty() {
            return Ok(());
        }
        let mut cols: Vec<ArrayRef> = vec![
            Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.id))),
            Arc::new(StringArray::from_iter_values(rows.iter().map(|r| r.layout))),
            Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.sample))),
        ];
        for p in 0..self.n_params {
            cols.push(Arc::new(Float64Array::from_iter_values(
                rows.iter().map(|r| r.values[p]),
            )));
        }
        for m in 0..METRICS.len() {
            cols.push(Arc::new(Float64Array::from_iter_values(
                rows.iter().map(|r| r.result.metrics[m]),
            )));
        }
        cols.push(Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.result.status.name()),
        )));
        let batch = RecordBatch::try_new(self.schema.clone(), cols)?;
        self.writer.write(&batch)?;
        self.rows += rows.len() as u64;
        Ok(())
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Write the footer and close, leaving the file under its temporary name.
    pub fn close(self) -> Result<AtomicFile> {
        self.writer.close()?;
        Ok(self.file)
    }
}

/// Streams trace rows (long form) into a Parquet file.
pub struct TracesWriter {
    writer: ArrowWriter<File>,
    file: AtomicFile,
    schema: SchemaRef,
}

impl TracesWriter {
    pub fn create(dest: &Path, force: bool, metadata: &Metadata) -> Result<Self> {
        let file = AtomicFile::create(dest, force)?;
        let schema = traces_schema();
        let writer =
            ArrowWriter::try_new(file.handle()?, schema.clone(), Some(properties(metadata)?))?;
        Ok(TracesWriter {
            writer,
            file,
            schema,
        })
    }

    /// Append the trace of one variant (row-major, [`N_CHANNELS`] per row).
    pub fn write(&mut self, id: u64, data: &[f64]) -> Result<()> {
        let rows = data.len() / N_CHANNELS;
        if rows == 0 {
            return Ok(());
        }
        let mut cols: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from_iter_values(
            std::iter::repeat_n(id, rows),
        ))];
        for c in 0..N_CHANNELS {
            cols.push(Arc::new(Float64Array::from_iter_values(
                (0..rows).map(|r| data[r * N_CHANNELS + c]),
            )));
        }
        self.writer
            .write(&RecordBatch::try_new(self.schema.clone(), cols)?)?;
        Ok(())
    }

    pub fn close(self) -> Result<AtomicFile> {
        self.writer.close()?;
        Ok(self.file)
    }
}

/// A JSON string literal.
pub fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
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
