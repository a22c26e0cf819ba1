//! The analyses: each combines the study, sampling, kernel, statistics and output layers through
//! the one evaluation pipeline ([`pipeline`]). Monte Carlo runs and their shards ([`mc`], with
//! its summary in [`report`]), sensitivity reports ([`sensitivity`]), the step-size study
//! ([`convergence`]), the seed paper's cases ([`paper`]) and side-by-side comparisons of runs
//! ([`compare`]).

pub mod checkpoint;
pub mod compare;
pub mod convergence;
pub mod mc;
pub mod paper;
pub mod pipeline;
pub mod report;
pub mod sensitivity;

pub use pipeline::{evaluate_table, Evaluated};
