//! The command-line test binary: the commands end to end, output paths, output folders
//! (ownership, one writer, written as a unit), resuming a run,
//! `sensitivity`, `compare` and `--shard env`.

#[path = "../common/mod.rs"]
mod common;

mod cars;
mod commands;
mod compare;
mod docs;
mod layers;
mod output_paths;
mod ownership;
mod resume;
mod sensitivity;
mod shard_env;
