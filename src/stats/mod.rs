//! Statistics of per-case outputs: exceedance probabilities with Clopper–Pearson intervals, and
//! fragility (exceedance conditional on impact-speed bins), Sobol' indices and regression
//! coefficients for sensitivity.

pub mod exceedance;
pub mod regression;
pub mod sobol;

pub use exceedance::{clopper_pearson, exceedance_rows, fragility_rows, ExceedanceRow, FragilityRow};
