//! Files in and out: case tables read ([`case_file`]); column tables written as CSV or Parquet and
//! Parquet tables read back (checkpoints, shards, merges: [`table`]), time histories ([`trace`])
//! and SVG charts ([`plot`]) written. Every file is written atomically and replaces only a file
//! the tool wrote ([`output`]); a command's folder is written as a unit, replaces only a folder
//! the tool wrote (told by the marker it reads there), and is checked and locked before the
//! command computes ([`output_dir`]).

pub mod case_file;
pub mod output;
pub mod output_dir;
pub mod plot;
pub mod table;
pub mod trace;

pub use output::{check_writable_file, write_atomic};
pub use output_dir::OutputDir;
pub use table::{write_table, Column, Table};
