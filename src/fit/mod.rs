//! Fitting measured data to the smooth laws the model evaluates: the draft-gear loops
//! ([`gear_fit`]) by constrained least squares ([`nnls`]).

pub mod gear_fit;
pub mod nnls;

pub use gear_fit::GearFit;
