//! Monte Carlo reliability runs: sample the study's random inputs case by case, evaluate them in
//! lockstep batches, and estimate exceedance probabilities and fragility curves; merge shards.
//!
//! In: a study with distributions, [`McOptions`]. Out: an [`McRun`] (where the case table is, the
//! exceedance and fragility rows, the fitted fragility functions, the run's facts) that [`write_run`]
//! puts in a folder as `cases.parquet`, `exceedance.parquet`, `fragility.parquet`,
//! `fragility_fit.parquet`, `run.json` and `summary.md`.
//! Memory does not grow with the run: cases are computed a chunk at a time, each chunk goes to
//! the checkpoint folder and into the first pass of the statistics ([`tally`]), and the
//! second pass and `cases.parquet` stream the chunks back ([`case_stream`]).
//! Case `i`'s inputs depend only on `(seed, i)` ([`crate::sampling::design`]), and every case is
//! computed independently, so the Parquet files are bit-identical whatever the thread count,
//! batch size or sharding; [`merge`] of the shards of a run reproduces the unsharded files.
//!
//! [`driver`] makes the run, chunk by chunk, and [`cov`] is its `--target-cov` stopping rule;
//! [`plan`] says what it covers (quantities, thresholds, shard ranges); [`facts`] what it is
//! ([`RunFacts`], [`McRun`]) and the second pass that ends both a run and a [`merge`] of
//! [`shards`]; [`extent`] and [`tally`] are the two passes over the case table, which
//! [`case_stream`] streams and [`checkpoint`] keeps; [`provenance`] checks that stored cases are
//! those of the seed and design they claim; [`fragility`] holds the fitted fragility
//! functions; [`output`] and [`report`] write the files.

pub mod case_stream;
pub mod checkpoint;
pub mod cov;
pub mod driver;
pub mod extent;
pub mod facts;
pub mod fragility;
pub mod output;
pub mod plan;
pub mod provenance;
pub mod report;
pub mod shards;
pub mod tally;
#[cfg(test)]
mod tally_tests;

pub use driver::{run, McOptions, CHECKPOINT_CASES, COV_CHUNK};
pub use extent::Flags;
pub use facts::{McRun, RunFacts};
pub use output::{exceedance_table, fragility_table, write_run};
pub use plan::{output_names, quantities, shard_range, CASE_TABLE_DISK_BYTES, LHS_BYTES};
pub use shards::merge;
