//! Fitting measured data to the smooth laws the model evaluates: the tested draft-gear loops
//! ([`loops`]) to a monotone tensor-Bernstein surface ([`gear_fit`]) by constrained least squares
//! ([`crate::linalg`]), and the law that carries them beyond their tested speeds ([`speed_law`]).

pub mod gear_fit;
pub mod loops;
pub mod speed_law;

pub use gear_fit::{Crossing, GearFit, LawOptions};
pub use loops::{GearLoop, GearLoops};
pub use speed_law::{SpeedLaw, SpeedRule};
