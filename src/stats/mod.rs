//! Statistics of per-case outputs: exceedance probabilities with Clopper–Pearson intervals, and
//! fragility (exceedance conditional on impact-speed bins).

pub mod exceedance;

pub use exceedance::{clopper_pearson, exceedance_rows, fragility_rows, ExceedanceRow, FragilityRow};
