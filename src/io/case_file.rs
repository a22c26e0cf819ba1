//! Case tables read from CSV or Parquet (by extension): one row per case, one numeric column per
//! parameter. Every cell must be present and finite; errors name the file, the row (counted from
//! 1, the header not counted) and the column. A table may be at most 1 GiB and 10^8 cells
//! ([`crate::limits`]); a CSV may start with a UTF-8 byte-order mark; a Parquet column may hold
//! any integer or floating-point type.

use crate::error::{FileProblem, InputError};
use crate::limits::{CASE_TABLE_MAX_BYTES, CASE_TABLE_MAX_CELLS};
use arrow_array::{
    Array, Float32Array, Float64Array, Int16Array, Int32Array, Int64Array, Int8Array, UInt16Array, UInt32Array,
    UInt64Array, UInt8Array,
};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;

/// Column names and values (`columns[c][row]`).
pub type RawCases = (Vec<String>, Vec<Vec<f64>>);

/// Reads a case table.
pub fn read_cases(path: &Path) -> Result<RawCases, InputError> {
    let file = path.display().to_string();
    let refused = |problem: FileProblem| InputError::File { file: file.clone(), problem };
    let (names, columns) = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("parquet")) {
        let f = crate::limits::open_file(path, CASE_TABLE_MAX_BYTES).map_err(refused)?;
        read_parquet(f, &file)?
    } else {
        let text = crate::limits::read_text(path, CASE_TABLE_MAX_BYTES).map_err(refused)?;
        parse_csv(&text, &file)?
    };
    for (c, col) in columns.iter().enumerate() {
        if let Some(row) = col.iter().position(|v| !v.is_finite()) {
            return Err(InputError::BadRow {
                file,
                row: row + 1,
                column: names[c].clone(),
                value: crate::text::compact(col[row]),
                reason: "not a finite number".into(),
            });
        }
    }
    Ok((names, columns))
}

/// Parses CSV text with a header row.
pub fn parse_csv(text: &str, file: &str) -> Result<RawCases, InputError> {
    let table = |reason: String| InputError::BadTable { file: file.to_string(), reason };
    let mut lines = crate::limits::strip_bom(text).lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().ok_or_else(|| table("the case table is empty".into()))?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().trim_matches('"').to_string()).collect();
    let mut columns = vec![Vec::new(); names.len()];
    for (r, line) in lines.enumerate() {
        if ((r + 1) as u64).saturating_mul(names.len() as u64) > CASE_TABLE_MAX_CELLS {
            let problem = FileProblem::TooManyCells { limit_cells: CASE_TABLE_MAX_CELLS };
            return Err(InputError::File { file: file.to_string(), problem });
        }
        let mut cells = line.split(',').map(str::trim);
        for (c, name) in names.iter().enumerate() {
            let cell = cells.next().unwrap_or("");
            let bad = |reason: &str| InputError::BadRow {
                file: file.to_string(),
                row: r + 1,
                column: name.clone(),
                value: if cell.is_empty() { "(empty)".into() } else { cell.to_string() },
                reason: reason.to_string(),
            };
            if cell.is_empty() {
                return Err(bad("missing value"));
            }
            columns[c].push(cell.parse::<f64>().map_err(|_| bad("not a number"))?);
        }
        let extra = cells.count();
        if extra > 0 {
            return Err(table(format!(
                "row {}: {} fields, the header has {}",
                r + 1,
                names.len() + extra,
                names.len()
            )));
        }
    }
    Ok((names, columns))
}

fn read_parquet(f: std::fs::File, file: &str) -> Result<RawCases, InputError> {
    let syntax = |reason: String| InputError::Syntax { file: file.to_string(), reason };
    let reader = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| syntax(e.to_string()))?;
    let schema = reader.schema().clone();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let rows = u64::try_from(reader.metadata().file_metadata().num_rows()).unwrap_or(u64::MAX);
    if rows.saturating_mul(names.len() as u64) > CASE_TABLE_MAX_CELLS {
        let problem = FileProblem::TooManyCells { limit_cells: CASE_TABLE_MAX_CELLS };
        return Err(InputError::File { file: file.to_string(), problem });
    }
    let mut columns = vec![Vec::new(); names.len()];
    let mut row0 = 0;
    for batch in reader.build().map_err(|e| syntax(e.to_string()))? {
        let batch = batch.map_err(|e| syntax(e.to_string()))?;
        for (c, col) in batch.columns().iter().enumerate() {
            if let Some(i) = (0..col.len()).find(|&i| col.is_null(i)) {
                return Err(InputError::BadRow {
                    file: file.to_string(),
                    row: row0 + i + 1,
                    column: names[c].clone(),
                    value: "null".into(),
                    reason: "missing value".into(),
                });
            }
            let Some(values) = numeric_values(col.as_ref()) else {
                return Err(InputError::BadTable {
                    file: file.to_string(),
                    reason: format!("column `{}` has type {}, expected a number", names[c], col.data_type()),
                });
            };
            columns[c].extend(values);
        }
        row0 += batch.num_rows();
    }
    Ok((names, columns))
}

/// The values of an integer or floating-point column as `f64` (`None` for any other type).
pub fn numeric_values(col: &dyn Array) -> Option<Vec<f64>> {
    macro_rules! try_types {
        ($($t:ty),*) => {
            $(if let Some(a) = col.as_any().downcast_ref::<$t>() {
                return Some(a.values().iter().map(|&v| v as f64).collect());
            })*
        };
    }
    try_types!(
        Float64Array,
        Float32Array,
        Int8Array,
        Int16Array,
        Int32Array,
        Int64Array,
        UInt8Array,
        UInt16Array,
        UInt32Array,
        UInt64Array
    );
    None
}
