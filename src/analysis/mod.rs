//! The analyses: each combines the study, sampling, kernel, statistics and output layers through
//! the one evaluation pipeline ([`pipeline`]). Monte Carlo runs and their shards ([`mc`], with
//! its summary in [`report`]), sensitivity reports ([`sensitivity`]), the step-size study
//! ([`convergence`]) and the seed paper's cases ([`paper`]).

pub mod convergence;
pub mod mc;
pub mod paper;
pub mod pipeline;
pub mod report;
pub mod sensitivity;

pub use pipeline::{evaluate_table, Evaluated};
