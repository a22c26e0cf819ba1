//! Sensitivity reports: which uncertain input drives each output and each exceedance event.
//!
//! In: a study with independent random inputs, [`SensOptions`]. Out: a [`SensRun`] with Sobol'
//! first-order and total indices (bootstrap intervals) and SRC/SRRC with R², for each output of
//! interest and for the indicator `1{quantity > threshold}` of each threshold (the sensitivity of
//! the failure event itself); [`write_report`] writes `sobol.parquet`, `regression.parquet` and
//! `report.md` with bar charts.
//!
//! The design is Saltelli's, `N (d + 2)` runs ([`crate::sampling::saltelli`]); the regression uses
//! its `2N` independent rows (`A` and `B`). Correlated inputs are refused: Sobol' indices assume
//! independence. A block `j` any of whose `d + 2` runs did not end `ok` is left out of the
//! estimates, and counted; a design with no block left is refused, one with fewer than
//! [`min_blocks`] gives no estimate of any quantity. A quantity that moves in too few blocks
//! ([`MIN_MOVING_BLOCKS`]) gets no estimate; one that takes a single value in every usable run
//! gets a note that no input changes it, and no indices ([`Estimate`]).

mod report;
mod run;

pub use report::{regression_table, sobol_table, write_report};
pub use run::{
    indices_of, min_blocks, run, Estimate, QuantityIndices, SensOptions, SensRun, MIN_MOVING_BLOCKS, PER_INPUT,
    SENSITIVITY_BYTES,
};
