//! Case tables read from CSV or Parquet (by extension): one row per case, one numeric column per
//! parameter. Every cell must be present and finite; errors name the file, the row (counted from
//! 1, the header not counted) and the column.

use crate::error::InputError;
use arrow::array::{Array, Float32Array, Float64Array, Int32Array, Int64Array, UInt32Array, UInt64Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;

/// Column names and values (`columns[c][row]`).
pub type RawCases = (Vec<String>, Vec<Vec<f64>>);

/// Reads a case table.
pub fn read_cases(path: &Path) -> Result<RawCases, InputError> {
    let file = path.display().to_string();
    let unreadable = |reason: String| InputError::Unreadable { file: file.clone(), reason };
    let (names, columns) = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("parquet")) {
        let f = std::fs::File::open(path).map_err(|e| unreadable(e.to_string()))?;
        read_parquet(f, &file)?
    } else {
        let text = std::fs::read_to_string(path).map_err(|e| unreadable(e.to_string()))?;
        parse_csv(&text, &file)?
    };
    for (c, col) in columns.iter().enumerate() {
        if let Some(row) = col.iter().position(|v| !v.is_finite()) {
            return Err(InputError::BadRow {
                file,
                row: row + 1,
                column: names[c].clone(),
                value: format!("{}", col[row]),
                reason: "not a finite number".into(),
            });
        }
    }
    Ok((names, columns))
}

/// Parses CSV text with a header row.
pub fn parse_csv(text: &str, file: &str) -> Result<RawCases, InputError> {
    let table = |reason: String| InputError::BadTable { file: file.to_string(), reason };
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines.next().ok_or_else(|| table("the case table is empty".into()))?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().trim_matches('"').to_string()).collect();
    let mut columns = vec![Vec::new(); names.len()];
    for (r, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        for (c, name) in names.iter().enumerate() {
            let cell = cells.get(c).copied().unwrap_or("");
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
        if cells.len() > names.len() {
            return Err(table(format!("row {}: {} fields, the header has {}", r + 1, cells.len(), names.len())));
        }
    }
    Ok((names, columns))
}

fn read_parquet(f: std::fs::File, file: &str) -> Result<RawCases, InputError> {
    let syntax = |reason: String| InputError::Syntax { file: file.to_string(), reason };
    let reader = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| syntax(e.to_string()))?;
    let schema = reader.schema().clone();
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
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
            let any = col.as_any();
            let values: Vec<f64> = if let Some(a) = any.downcast_ref::<Float64Array>() {
                a.values().to_vec()
            } else if let Some(a) = any.downcast_ref::<Float32Array>() {
                a.values().iter().map(|&v| v as f64).collect()
            } else if let Some(a) = any.downcast_ref::<Int64Array>() {
                a.values().iter().map(|&v| v as f64).collect()
            } else if let Some(a) = any.downcast_ref::<Int32Array>() {
                a.values().iter().map(|&v| v as f64).collect()
            } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
                a.values().iter().map(|&v| v as f64).collect()
            } else if let Some(a) = any.downcast_ref::<UInt32Array>() {
                a.values().iter().map(|&v| v as f64).collect()
            } else {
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
