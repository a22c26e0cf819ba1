//! The analyses: each combines the study, sampling, kernel, statistics and output layers through
//! the one evaluation pipeline ([`pipeline`]). Monte Carlo runs and their shards ([`mc`], with
//! its summary in [`report`] and its fitted fragility functions in [`fragility`]), rare exceedance
//! probabilities by subset simulation ([`rare`], its report in [`rare_report`]), sensitivity reports
//! ([`sensitivity`]), the step-size study ([`convergence`]), the seed paper's cases ([`paper`]) and
//! side-by-side comparisons of runs ([`compare`]).

pub mod checkpoint;
pub mod compare;
pub mod convergence;
pub mod fragility;
pub mod mc;
pub mod paper;
pub mod pipeline;
pub mod rare;
pub mod rare_report;
pub mod report;
pub mod sensitivity;

pub use pipeline::{evaluate_table, Evaluated};
