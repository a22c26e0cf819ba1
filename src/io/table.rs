//! Column tables and their files: CSV or Parquet (arrow-rs), chosen by extension, always written
//! atomically (a temporary file in the same folder, then a rename), so an interrupted run never
//! leaves a truncated file under the final name.

pub use super::output::write_atomic;
use crate::error::{Error, Result};
use crate::kernel::CaseOutputs;
use crate::model::system::Topology;
use arrow::array::{ArrayRef, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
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

/// Parquet bytes of a table (one row group, Snappy-compressed).
pub fn to_parquet(t: &Table) -> Result<Vec<u8>, parquet::errors::ParquetError> {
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
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), arrays)?;
    let props = WriterProperties::builder().set_compression(Compression::SNAPPY).build();
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, schema, Some(props))?;
    w.write(&batch)?;
    w.close()?;
    Ok(buf)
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

/// Input columns followed by every per-case output and `status`, one row per case.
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
    let rows: Vec<Vec<f64>> = outputs.iter().map(|o| o.values(topo)).collect();
    for (c, name) in names.iter().enumerate() {
        if name == "steps" {
            t.push(name.clone(), Column::U64(outputs.iter().map(|o| o.steps).collect()));
        } else {
            t.push(name.clone(), Column::F64(rows.iter().map(|r| r[c]).collect()));
        }
    }
    t.push("status", Column::Str(outputs.iter().map(|o| o.status.as_str().to_string()).collect()));
    t
}

/// Reads a Parquet file written by [`write_table`] back (Float64, UInt64 and Utf8 columns; other
/// numeric columns as Float64), a regular file of at most 1 GiB.
pub fn read_parquet(path: &Path) -> Result<Table> {
    use arrow::array::Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let fail = |reason: String| Error::Output { path: path.to_path_buf(), reason };
    let f = crate::limits::open_file(path, crate::limits::CASE_TABLE_MAX_BYTES)
        .map_err(|problem| crate::error::InputError::File { file: path.display().to_string(), problem })?;
    let parquet = |source| Error::Parquet { path: path.to_path_buf(), source };
    let reader = ParquetRecordBatchReaderBuilder::try_new(f).map_err(parquet)?;
    let names: Vec<String> = reader.schema().fields().iter().map(|f| f.name().clone()).collect();
    // A table of no rows has no batches: its columns take their type from the schema.
    let empty: Vec<Column> = reader
        .schema()
        .fields()
        .iter()
        .map(|f| match f.data_type() {
            DataType::UInt64 => Column::U64(Vec::new()),
            DataType::Utf8 => Column::Str(Vec::new()),
            _ => Column::F64(Vec::new()),
        })
        .collect();
    let mut t = Table::default();
    let mut columns: Vec<Option<Column>> = vec![None; names.len()];
    for batch in reader.build().map_err(parquet)? {
        let batch = batch.map_err(|e| Error::Parquet { path: path.to_path_buf(), source: e.into() })?;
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
            columns[c] = Some(match (columns[c].take(), part) {
                (None, p) => p,
                (Some(Column::F64(mut a)), Column::F64(b)) => {
                    a.extend(b);
                    Column::F64(a)
                }
                (Some(Column::U64(mut a)), Column::U64(b)) => {
                    a.extend(b);
                    Column::U64(a)
                }
                (Some(Column::Str(mut a)), Column::Str(b)) => {
                    a.extend(b);
                    Column::Str(a)
                }
                _ => return Err(fail(format!("column `{}` changes type between row groups", names[c]))),
            });
        }
    }
    for ((n, c), e) in names.into_iter().zip(columns).zip(empty) {
        t.push(n, c.unwrap_or(e));
    }
    Ok(t)
}

impl Table {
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
