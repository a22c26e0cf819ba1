//! Rare exceedance probabilities of one per-case output by subset simulation (Au & Beck 2001,
//! Prob. Eng. Mech. 16(4) 263–277), with the lockstep kernel evaluating every chain step.
//!
//! In: a study with random inputs and [`RareOptions`] (quantity, threshold, seed, N, p0, ...). The
//! inputs are mapped to independent standard normals ([`NormalSpace`]: each input's quantile of
//! Φ(z), correlated inputs through the copula's Cholesky factor); subset simulation
//! ([`crate::sampling::subset::subset_simulation_bounded`]) draws the
//! points, and every batch it asks for (the N level-0 points, then one batch of N·p0 candidates per
//! Markov-chain step) becomes one [`CaseTable`] evaluated by [`evaluate_table`] on all cores. A case
//! whose status is not `ok` tells what [`super::undecided`] says: a case not settled at
//! `solver.t_end_s` gives a lower bound of a running maximum (a candidate past the level is in
//! it), anything else nothing; undecided samples and candidates are counted per level, and a
//! level with more of them than [`RareOptions::max_undecided_share`] of N stops the run with
//! exit code 2 (raise `solver.t_end_s`) instead of returning a low estimate. Out: a
//! [`RareRun`] (the estimate, its CoV and interval, the levels, the tail curve, the design point in
//! engineering units, the run's facts) that [`write_rare`] puts in a folder as `rare.json`,
//! `levels.parquet`, `tail.parquet`, `report.md` and `tail.svg`. The seed fixes every random number
//! and the kernel's outputs do not depend on the thread count, so the files are bit-identical for
//! any `--threads`.
//!
//! [`driver`] makes the run ([`RareOptions`], the checks, the subset simulation over the pipeline, the
//! tail band); [`facts`] what comes out ([`RareRun`], [`RareFacts`]); [`output`] and [`report`]
//! the files.

pub mod driver;
pub mod facts;
pub mod output;
pub mod report;

pub use driver::{lognormal_interval, run, RareOptions, MAX_UNDECIDED_SHARE, RARE_BYTES, TEST_UTILISATION};
pub use facts::{DesignInput, RareFacts, RareRun};
pub use output::{levels_table, tail_table, write_rare};
