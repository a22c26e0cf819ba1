//! Files out: column tables as CSV or Parquet ([`table`]), time histories ([`trace`]) and SVG
//! charts ([`plot`]). Every file is written atomically.

pub mod case_file;
pub mod plot;
pub mod table;
pub mod trace;

pub use table::{write_atomic, write_table, Column, Table};
