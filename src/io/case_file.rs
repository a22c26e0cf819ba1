//! Case tables read from CSV or Parquet (by extension): one row per case, one numeric column per
//! parameter. Every cell must be present and finite; errors name the file, the row (counted from
//! 1, the header not counted) and the column. A table may be at most 1 GiB, 10^4 columns, 10^6
//! rows and 10^8 cells ([`crate::limits`]), refused before its cells are read: a CSV is counted in a first
//! pass that keeps none of its text, then read line by line into columns of the counted length (8
//! bytes a cell, `docs/input.md` has the measured memory); a Parquet file's footer is bounded
//! before it is decoded. A CSV may start with a UTF-8 byte-order mark; a Parquet column may hold
//! any integer or floating-point type.

use crate::error::{FileProblem, InputError};
use crate::limits::{
    CASE_TABLE_MAX_BYTES, CASE_TABLE_MAX_CELLS, CASE_TABLE_MAX_COLUMNS, CASE_TABLE_MAX_ROWS, PARQUET_FOOTER_MAX_BYTES,
};
use arrow_array::{
    Array, Float32Array, Float64Array, Int16Array, Int32Array, Int64Array, Int8Array, UInt16Array, UInt32Array,
    UInt64Array, UInt8Array,
};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::io::{BufRead, Read, Seek, SeekFrom};
use std::path::Path;

/// Column names and values (`columns[c][row]`).
pub type RawCases = (Vec<String>, Vec<Vec<f64>>);

/// Reads a case table.
pub fn read_cases(path: &Path) -> Result<RawCases, InputError> {
    let file = path.display().to_string();
    let refused = |problem: FileProblem| InputError::File { file: file.clone(), problem };
    let f = crate::limits::open_file(path, CASE_TABLE_MAX_BYTES).map_err(refused)?;
    let (names, columns) = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("parquet")) {
        read_parquet(f, &file)?
    } else {
        read_csv(f, &file, CASE_TABLE_MAX_BYTES)?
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
    read_csv(std::io::Cursor::new(text.as_bytes()), file, u64::MAX)
}

/// The shape of a CSV table, counted in one pass that keeps none of its text: the header's
/// columns, the data rows (lines after the header that are not blank) and the bytes.
#[derive(Debug, Default)]
struct Shape {
    columns: u64,
    rows: u64,
    bytes: u64,
}

fn shape(mut r: impl Read) -> std::io::Result<Shape> {
    const BOM: &[u8] = "\u{feff}".as_bytes();
    let mut buf = vec![0u8; 1 << 16];
    let mut shape = Shape { columns: 1, ..Shape::default() };
    let (mut header, mut blank, mut start) = (true, true, true);
    let end_line = |blank: bool, header: &mut bool, rows: &mut u64| {
        if !blank {
            if *header {
                *header = false;
            } else {
                *rows += 1;
            }
        }
    };
    loop {
        let n = match r.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        shape.bytes += n as u64;
        let mut bytes = &buf[..n];
        if std::mem::take(&mut start) && bytes.starts_with(BOM) {
            bytes = &bytes[BOM.len()..];
        }
        for &b in bytes {
            match b {
                b'\n' => {
                    end_line(blank, &mut header, &mut shape.rows);
                    blank = true;
                }
                b',' => {
                    blank = false;
                    shape.columns += u64::from(header);
                }
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => {}
                _ => blank = false,
            }
        }
    }
    end_line(blank, &mut header, &mut shape.rows);
    Ok(shape)
}

/// Reads a CSV table of at most `max_bytes` from `r`: counted first ([`shape`]), refused there
/// beyond the limits, then read line by line into columns of the counted length.
fn read_csv<R: Read + Seek>(mut r: R, file: &str, max_bytes: u64) -> Result<RawCases, InputError> {
    let refused = |problem: FileProblem| InputError::File { file: file.to_string(), problem };
    let io = |e: std::io::Error| {
        refused(match e.kind() {
            std::io::ErrorKind::InvalidData => FileProblem::NotUtf8,
            kind => FileProblem::Unreadable { kind },
        })
    };
    let table = |reason: String| InputError::BadTable { file: file.to_string(), reason };
    let too_large = || refused(FileProblem::TooLarge { limit_bytes: max_bytes });
    let too_many_cells = || refused(FileProblem::TooManyCells { limit_cells: CASE_TABLE_MAX_CELLS });
    let too_many_columns = |columns: u64| {
        table(format!(
            "the header has {columns} columns, more than the limit of {CASE_TABLE_MAX_COLUMNS} for a case table"
        ))
    };
    let too_many_rows = |rows: u64| table(too_many_rows_reason(rows));
    let counted = shape((&mut r).take(max_bytes.saturating_add(1))).map_err(io)?;
    if counted.bytes > max_bytes {
        return Err(too_large());
    }
    if counted.columns > CASE_TABLE_MAX_COLUMNS {
        return Err(too_many_columns(counted.columns));
    }
    if counted.rows > CASE_TABLE_MAX_ROWS {
        return Err(too_many_rows(counted.rows));
    }
    if counted.rows.saturating_mul(counted.columns) > CASE_TABLE_MAX_CELLS {
        return Err(too_many_cells());
    }
    r.seek(SeekFrom::Start(0)).map_err(io)?;
    // The same limits again as the lines are read: the file may have changed since it was counted.
    let mut reader = std::io::BufReader::new(r.take(max_bytes.saturating_add(1)));
    let mut line = String::new();
    let mut read = 0u64;
    let mut next_line = |line: &mut String| -> Result<bool, InputError> {
        line.clear();
        let n = reader.read_line(line).map_err(io)?;
        read += n as u64;
        if read > max_bytes {
            return Err(too_large());
        }
        Ok(n > 0)
    };
    let mut first = true;
    let names: Vec<String> = loop {
        if !next_line(&mut line)? {
            return Err(table("the case table is empty".into()));
        }
        let text = if std::mem::take(&mut first) { crate::limits::strip_bom(&line) } else { &line };
        if text.trim().is_empty() {
            continue;
        }
        let columns = text.bytes().filter(|&b| b == b',').count() as u64 + 1;
        if columns > CASE_TABLE_MAX_COLUMNS {
            return Err(too_many_columns(columns));
        }
        break text.split(',').map(|s| s.trim().trim_matches('"').to_string()).collect();
    };
    let capacity = usize::try_from(counted.rows).unwrap_or(0);
    let mut columns: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(capacity)).collect();
    let mut r = 0;
    while next_line(&mut line)? {
        if line.trim().is_empty() {
            continue;
        }
        if r as u64 >= CASE_TABLE_MAX_ROWS {
            return Err(too_many_rows(r as u64 + 1));
        }
        if ((r + 1) as u64).saturating_mul(names.len() as u64) > CASE_TABLE_MAX_CELLS {
            return Err(too_many_cells());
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
        r += 1;
    }
    Ok((names, columns))
}

fn too_many_rows_reason(rows: u64) -> String {
    format!(
        "it has {rows} rows, more than the limit of {CASE_TABLE_MAX_ROWS} cases for a case table \
         (`eval` holds each case's outputs, about 2 kB, until it writes them)"
    )
}

fn read_parquet(mut f: std::fs::File, file: &str) -> Result<RawCases, InputError> {
    let syntax = |reason: String| InputError::Syntax { file: file.to_string(), reason };
    let table = |reason: String| InputError::BadTable { file: file.to_string(), reason };
    // The footer (the file's last 8 bytes: its metadata's length, then `PAR1`) is bounded before
    // the metadata is decoded: decoding takes memory in proportion to it, whatever it holds.
    let mut tail = [0u8; 8];
    let footer = f.seek(SeekFrom::End(-8)).and_then(|_| f.read_exact(&mut tail)).ok().and_then(|()| {
        (&tail[4..] == b"PAR1").then(|| u64::from(u32::from_le_bytes([tail[0], tail[1], tail[2], tail[3]])))
    });
    if let Some(bytes) = footer.filter(|&b| b > PARQUET_FOOTER_MAX_BYTES) {
        return Err(table(format!(
            "its metadata (footer) is {} MiB, more than the limit of {} MiB for a case table",
            bytes >> 20,
            PARQUET_FOOTER_MAX_BYTES >> 20
        )));
    }
    f.seek(SeekFrom::Start(0)).map_err(|e| syntax(e.to_string()))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(f).map_err(|e| syntax(e.to_string()))?;
    let schema = reader.schema().clone();
    if schema.fields().len() as u64 > CASE_TABLE_MAX_COLUMNS {
        return Err(table(format!(
            "it has {} columns, more than the limit of {CASE_TABLE_MAX_COLUMNS} for a case table",
            schema.fields().len()
        )));
    }
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let rows = u64::try_from(reader.metadata().file_metadata().num_rows()).unwrap_or(u64::MAX);
    if rows > CASE_TABLE_MAX_ROWS {
        return Err(table(too_many_rows_reason(rows)));
    }
    if rows.saturating_mul(names.len() as u64) > CASE_TABLE_MAX_CELLS {
        let problem = FileProblem::TooManyCells { limit_cells: CASE_TABLE_MAX_CELLS };
        return Err(InputError::File { file: file.to_string(), problem });
    }
    // Columns of the stated length (checked above), so that they never grow by doubling.
    let capacity = usize::try_from(rows).unwrap_or(0);
    let mut columns: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(capacity)).collect();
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
