//! `railimpact`: railway freight car-to-car end impact and the slip of the ladings it causes.
//!
//! The deterministic model is Chen, Han & Han (2012), "A numerical model for railroad freight
//! car-to-car end impact" (cited as *seed eq. N*). Data flows one way:
//!
//! ```text
//! study (TOML, validated) -> fit (draft-gear loops) -> kernel (RK4 step loop) <- model (forces, pure)
//!                                                      kernel outputs -> io (CSV, Parquet, SVG)
//! ```

pub mod convergence;
pub mod error;
pub mod fit;
pub mod io;
pub mod kernel;
pub mod limits;
pub mod mc;
pub mod model;
pub mod paper;
pub mod report;
pub mod sampling;
pub mod sensitivity;
pub mod stats;
pub mod study;
pub mod text;

pub use error::{Error, InputError, Result};
