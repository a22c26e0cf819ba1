//! Column tables and their files: CSV or Parquet (arrow-rs), chosen by extension, always written
//! atomically (a temporary file in the same folder, then a rename), so an interrupted run never
//! leaves a truncated file under the final name.

pub use super::output::write_atomic;
use crate::error::{Error, Result};
use crate::kernel::CaseOutputs;
use crate::model::system::Topology;
use arrow_array::RecordBatch;
use arrow_array::{ArrayRef, Float64Array, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_writer::{compute_leaves, ArrowColumnChunk, ArrowRowGroupWriterFactory};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use rayon::prelude::*;
use std::path::Path;
use std::sync::Arc;

/// One column of values.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    F64(Vec<f64>),
    U64(Vec<u64>),
    Str(Vec<String>),
}

impl Column {
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::U64(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn cell(&self, row: usize) -> String {
        match self {
            Column::F64(v) => format!("{}", v[row]),
            Column::U64(v) => v[row].to_string(),
            Column::Str(v) => csv_quote(&v[row]),
        }
    }
}

fn csv_quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Named columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Column>,
}

impl Table {
    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        self.names.push(name.into());
        self.columns.push(column);
    }
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.names.iter().position(|n| n == name).map(|i| &self.columns[i])
    }
}

/// CSV text of a table (header row, then one row per record).
pub fn to_csv(t: &Table) -> String {
    let mut s = t.names.iter().map(|n| csv_quote(n)).collect::<Vec<_>>().join(",");
    s.push('\n');
    for r in 0..t.rows() {
        let row: Vec<String> = t.columns.iter().map(|c| c.cell(r)).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// The Arrow schema of a table's columns (Float64, UInt64, Utf8; none nullable).
fn schema_of(t: &Table) -> Arc<Schema> {
    let fields: Vec<Field> = t
        .names
        .iter()
        .zip(&t.columns)
        .map(|(n, c)| {
            let ty = match c {
                Column::F64(_) => DataType::Float64,
                Column::U64(_) => DataType::UInt64,
                Column::Str(_) => DataType::Utf8,
            };
            Field::new(n, ty, false)
        })
        .collect();
    Arc::new(Schema::new(fields))
}

/// How every Parquet file here is written: Snappy, the tool's mark in the key-value metadata
/// ([`super::output::is_own_file`]), the writer's defaults otherwise.
pub fn writer_properties() -> WriterProperties {
    let mark = parquet::file::metadata::KeyValue::new(super::output::PARQUET_MARK_KEY.into(), "railimpact".to_string());
    WriterProperties::builder().set_compression(Compression::SNAPPY).set_key_value_metadata(Some(vec![mark])).build()
}

/// A table as one Arrow record batch, with the schema its Parquet files have.
pub fn arrow_batch(t: &Table) -> Result<RecordBatch, parquet::errors::ParquetError> {
    record_batch(&schema_of(t), t)
}

fn record_batch(schema: &Arc<Schema>, t: &Table) -> Result<RecordBatch, parquet::errors::ParquetError> {
    let arrays: Vec<ArrayRef> = t
        .columns
        .iter()
        .map(|c| -> ArrayRef {
            match c {
                Column::F64(v) => Arc::new(Float64Array::from(v.clone())),
                Column::U64(v) => Arc::new(UInt64Array::from(v.clone())),
                Column::Str(v) => Arc::new(StringArray::from(v.clone())),
            }
        })
        .collect();
    Ok(RecordBatch::try_new(schema.clone(), arrays)?)
}

/// A Parquet file written a row group at a time (Snappy-compressed), so that a table larger than
/// memory can be streamed out: every [`ParquetSink::write_group`] is one row group (or more, past
/// the writer's row limit per group, as `ArrowWriter` splits it).
///
/// The columns of a group are encoded in parallel, on the current rayon pool, with arrow-rs's
/// low-level column writers (the pattern of the example at `ArrowColumnWriter`), then appended in
/// schema order: the bytes are those `ArrowWriter::write` gives, whatever the thread count.
pub struct ParquetSink<W: std::io::Write + Send> {
    schema: Arc<Schema>,
    names: Vec<String>,
    writer: SerializedFileWriter<W>,
    factory: ArrowRowGroupWriterFactory,
    max_group_rows: usize,
}

impl<W: std::io::Write + Send> ParquetSink<W> {
    /// A file with the columns (names and types) of `template`, which need hold no rows.
    pub fn new(out: W, template: &Table) -> Result<Self, parquet::errors::ParquetError> {
        let schema = schema_of(template);
        let props = writer_properties();
        let max_group_rows = props.max_row_group_row_count().unwrap_or(usize::MAX).max(1);
        // ArrowWriter writes the file's header and the Arrow schema into its metadata; what is
        // left of it is its file writer and its factory of column writers.
        let (writer, factory) = ArrowWriter::try_new(out, schema.clone(), Some(props))?.into_serialized_writer()?;
        Ok(ParquetSink { schema, names: template.names.clone(), writer, factory, max_group_rows })
    }

    /// Writes `t` (the template's columns) as one row group.
    pub fn write_group(&mut self, t: &Table) -> Result<(), parquet::errors::ParquetError> {
        if t.names != self.names {
            return Err(parquet::errors::ParquetError::General("a row group with other columns".into()));
        }
        let batch = record_batch(&self.schema, t)?;
        let mut start = 0;
        while start < batch.num_rows() {
            let rows = self.max_group_rows.min(batch.num_rows() - start);
            self.write_rows(&batch.slice(start, rows))?;
            start += rows;
        }
        Ok(())
    }

    /// One row group of `batch`'s rows: each column encoded on its own rayon task.
    fn write_rows(&mut self, batch: &RecordBatch) -> Result<(), parquet::errors::ParquetError> {
        let index = self.writer.flushed_row_groups().len();
        let writers = self.factory.create_column_writers(index)?;
        let fields = self.schema.fields();
        // One leaf per column: every column is flat (Float64, UInt64, Utf8).
        let chunks: Vec<Result<ArrowColumnChunk, _>> = writers
            .into_par_iter()
            .enumerate()
            .map(|(c, mut w)| {
                for leaf in compute_leaves(&fields[c], batch.column(c))? {
                    w.write(&leaf)?;
                }
                w.close()
            })
            .collect();
        let mut group = self.writer.next_row_group()?;
        for chunk in chunks {
            chunk?.append_to_row_group(&mut group)?;
        }
        group.close()?;
        Ok(())
    }

    /// Writes the footer and hands back the output.
    pub fn finish(self) -> Result<W, parquet::errors::ParquetError> {
        self.writer.into_inner()
    }
}

/// Parquet bytes of a table (one row group, Snappy-compressed).
pub fn to_parquet(t: &Table) -> Result<Vec<u8>, parquet::errors::ParquetError> {
    let mut sink = ParquetSink::new(Vec::new(), t)?;
    sink.write_group(t)?;
    sink.finish()
}

/// Writes a table as Parquet (`.parquet`) or CSV (anything else), atomically.
pub fn write_table(path: &Path, t: &Table) -> Result<()> {
    let is_parquet = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    let bytes = if is_parquet {
        to_parquet(t).map_err(|source| Error::Parquet { path: path.to_path_buf(), source })?
    } else {
        to_csv(t).into_bytes()
    };
    write_atomic(path, &bytes)
}

/// Cases per task when the output columns are filled in parallel.
const OUTPUT_CHUNK_CASES: usize = 4096;

/// Input columns followed by every per-case output and `status`, one row per case. The output
/// columns are filled a chunk of cases per rayon task (on the current pool), then joined in case
/// order: the same columns whatever the thread count.
pub fn outputs_table(
    topo: &Topology,
    input_names: &[String],
    input_columns: &[Vec<f64>],
    outputs: &[CaseOutputs],
) -> Table {
    let mut t = Table::default();
    for (n, c) in input_names.iter().zip(input_columns) {
        t.push(n.clone(), Column::F64(c.clone()));
    }
    let names = CaseOutputs::column_names(topo);
    let parts: Vec<Vec<Vec<f64>>> = outputs
        .par_chunks(OUTPUT_CHUNK_CASES)
        .map(|chunk| {
            let mut columns: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(chunk.len())).collect();
            for o in chunk {
                let mut c = 0;
                o.each_value(topo, &mut |v| {
                    columns[c].push(v);
                    c += 1;
                });
            }
            columns
        })
        .collect();
    let columns: Vec<Vec<f64>> = (0..names.len())
        .into_par_iter()
        .map(|c| {
            let mut column = Vec::with_capacity(outputs.len());
            for part in &parts {
                column.extend_from_slice(&part[c]);
            }
            column
        })
        .collect();
    for (name, column) in names.into_iter().zip(columns) {
        if name == "steps" {
            t.push(name, Column::U64(outputs.iter().map(|o| o.steps).collect()));
        } else {
            t.push(name, Column::F64(column));
        }
    }
    t.push("status", Column::Str(outputs.iter().map(|o| o.status.as_str().to_string()).collect()));
    t
}

/// Reads a Parquet file written by [`write_table`] back (Float64, UInt64 and Utf8 columns; other
/// numeric columns as Float64), a regular file of at most 1 GiB.
pub fn read_parquet(path: &Path) -> Result<Table> {
    let groups = ParquetGroups::open(path, crate::limits::CASE_TABLE_MAX_BYTES)?;
    let mut t = groups.template();
    groups.for_each(|g| t.append(g).map_err(|reason| Error::Output { path: path.to_path_buf(), reason }))?;
    Ok(t)
}

/// Most cells (rows × columns) of one row group that [`ParquetGroups`] decodes: what a streamed
/// read holds in memory at once.
pub const GROUP_MAX_CELLS: u64 = crate::limits::CASE_TABLE_MAX_CELLS;

/// A Parquet file read one row group at a time, so that memory is bounded by its largest row
/// group (at most [`GROUP_MAX_CELLS`]), not by the file.
pub struct ParquetGroups {
    path: std::path::PathBuf,
    file: std::fs::File,
    meta: parquet::arrow::arrow_reader::ArrowReaderMetadata,
}

impl ParquetGroups {
    /// Opens a regular file of at most `max_bytes` and reads its footer; refuses a row group of
    /// more than [`GROUP_MAX_CELLS`] cells.
    pub fn open(path: &Path, max_bytes: u64) -> Result<ParquetGroups> {
        use parquet::arrow::arrow_reader::{ArrowReaderMetadata, ArrowReaderOptions};
        let file = crate::limits::open_file(path, max_bytes)
            .map_err(|problem| crate::error::InputError::File { file: path.display().to_string(), problem })?;
        let meta = ArrowReaderMetadata::load(&file, ArrowReaderOptions::new())
            .map_err(|source| Error::Parquet { path: path.to_path_buf(), source })?;
        let columns = meta.schema().fields().len() as u64;
        for g in meta.metadata().row_groups() {
            if (g.num_rows().max(0) as u64).saturating_mul(columns) > GROUP_MAX_CELLS {
                return Err(Error::Output {
                    path: path.to_path_buf(),
                    reason: format!(
                        "a row group of {} rows × {columns} columns is more than the {GROUP_MAX_CELLS} cells read at once",
                        g.num_rows()
                    ),
                });
            }
        }
        Ok(ParquetGroups { path: path.to_path_buf(), file, meta })
    }

    /// Rows in the file, from its footer.
    pub fn rows(&self) -> u64 {
        self.meta.metadata().row_groups().iter().map(|g| g.num_rows().max(0) as u64).sum()
    }

    /// A table of the file's columns with no rows (their types from the schema).
    pub fn template(&self) -> Table {
        let mut t = Table::default();
        for f in self.meta.schema().fields() {
            let c = match f.data_type() {
                DataType::UInt64 => Column::U64(Vec::new()),
                DataType::Utf8 => Column::Str(Vec::new()),
                _ => Column::F64(Vec::new()),
            };
            t.push(f.name().clone(), c);
        }
        t
    }

    /// Calls `f` with each row group in file order, as a table.
    pub fn for_each(&self, mut f: impl FnMut(Table) -> Result<()>) -> Result<()> {
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let path = &self.path;
        let parquet = |source| Error::Parquet { path: path.to_path_buf(), source };
        for (i, g) in self.meta.metadata().row_groups().iter().enumerate() {
            let file = self.file.try_clone().map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
            let reader = ParquetRecordBatchReaderBuilder::new_with_metadata(file, self.meta.clone())
                .with_row_groups(vec![i])
                .with_batch_size((g.num_rows().max(1) as usize).min(1 << 20))
                .build()
                .map_err(parquet)?;
            let mut t = self.template();
            for batch in reader {
                let batch = batch.map_err(|e| parquet(e.into()))?;
                t.append(batch_table(path, &t.names, &batch)?)
                    .map_err(|reason| Error::Output { path: path.to_path_buf(), reason })?;
            }
            f(t)?;
        }
        Ok(())
    }
}

/// One record batch as a table with columns `names`.
fn batch_table(path: &Path, names: &[String], batch: &RecordBatch) -> Result<Table> {
    use arrow_array::Array;
    let fail = |reason: String| Error::Output { path: path.to_path_buf(), reason };
    let mut t = Table::default();
    for (c, col) in batch.columns().iter().enumerate() {
        let any = col.as_any();
        let part = if let Some(a) = any.downcast_ref::<Float64Array>() {
            Column::F64(a.values().to_vec())
        } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
            Column::U64(a.values().to_vec())
        } else if let Some(a) = any.downcast_ref::<StringArray>() {
            Column::Str((0..a.len()).map(|i| a.value(i).to_string()).collect())
        } else if let Some(v) = super::case_file::numeric_values(col.as_ref()) {
            Column::F64(v)
        } else {
            return Err(fail(format!("column `{}` has unsupported type {}", names[c], col.data_type())));
        };
        t.push(names[c].clone(), part);
    }
    Ok(t)
}

impl Table {
    /// Rows `range` of the table, as a table of its own.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Table {
        let mut t = Table::default();
        for (n, c) in self.names.iter().zip(&self.columns) {
            let part = match c {
                Column::F64(v) => Column::F64(v[range.clone()].to_vec()),
                Column::U64(v) => Column::U64(v[range.clone()].to_vec()),
                Column::Str(v) => Column::Str(v[range.clone()].to_vec()),
            };
            t.push(n.clone(), part);
        }
        t
    }

    /// Appends the rows of `other`, which must have the same columns of the same types.
    pub fn append(&mut self, other: Table) -> std::result::Result<(), String> {
        if self.names != other.names {
            return Err("the tables have different columns".into());
        }
        for (a, b) in self.columns.iter_mut().zip(other.columns) {
            match (a, b) {
                (Column::F64(a), Column::F64(b)) => a.extend(b),
                (Column::U64(a), Column::U64(b)) => a.extend(b),
                (Column::Str(a), Column::Str(b)) => a.extend(b),
                _ => return Err("a column has a different type".into()),
            }
        }
        Ok(())
    }

    /// A numeric column as `f64` (U64 converted).
    pub fn f64_column(&self, name: &str) -> Option<Vec<f64>> {
        match self.column(name)? {
            Column::F64(v) => Some(v.clone()),
            Column::U64(v) => Some(v.iter().map(|&x| x as f64).collect()),
            Column::Str(_) => None,
        }
    }
}
