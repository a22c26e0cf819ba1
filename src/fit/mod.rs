//! Fitting measured data to the smooth laws the model evaluates: the tested draft-gear loops
//! ([`loops`]) to a monotone tensor-Bernstein surface ([`gear_fit`]) by constrained least squares
//! ([`crate::linalg`]).

pub mod gear_fit;
pub mod loops;

pub use gear_fit::GearFit;
pub use loops::{GearLoop, GearLoops};
