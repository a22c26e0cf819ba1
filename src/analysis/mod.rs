//! The analyses: each combines the study, sampling, kernel, statistics and output layers through
//! the one evaluation pipeline ([`pipeline`]). Monte Carlo runs and their shards ([`mc`], their
//! case table streamed in parts by [`mc::case_stream`] and counted in two passes by
//! [`mc::tally`], with the summary in [`mc::report`] and the fitted fragility functions in
//! [`mc::fragility`]; the build check of merged shards in [`build_check`]), rare exceedance
//! probabilities by subset simulation ([`rare`], its report in [`rare::report`]), sensitivity
//! reports ([`sensitivity`]), the step-size study ([`convergence`]), the seed paper's cases
//! ([`paper`]), the standard rail impact test with its static check ([`rail_test`]) and
//! side-by-side comparisons of runs ([`compare`], checked to be paired by
//! [`pairing`]), the draft gear's checks ([`gears`]: its speed law with one loop left out, its
//! library at the rail impact test's speeds). What the value of a case that is not ok is worth: [`undecided`].
//! The bounds of every workflow's options, checked once for the command line and the Python
//! package alike: [`options`].

pub mod build_check;
pub mod compare;
pub mod convergence;
pub mod gears;
pub mod mc;
pub mod options;
pub mod pairing;
pub mod paper;
pub mod pipeline;
pub mod rail_test;
pub mod rare;
pub mod sensitivity;
pub mod undecided;

pub use pipeline::{evaluate_table, Evaluated};
