//! Files out: column tables as CSV or Parquet ([`table`]), time histories ([`trace`]) and SVG
//! charts ([`plot`]). Every file is written atomically, a run's folder as a unit, and output
//! paths are checked before a run starts ([`output`]).

pub mod case_file;
pub mod output;
pub mod plot;
pub mod table;
pub mod trace;

pub use output::{check_writable_dir, check_writable_file, write_atomic, OutputDir};
pub use table::{write_table, Column, Table};
