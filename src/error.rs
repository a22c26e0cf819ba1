//! Error types of the library, one enum per layer.
//!
//! [`InputError`] is everything a user can get wrong in a study file, a `--set` override or a curve
//! file: each variant names the file, the key (or line and column) and the offending value, and
//! renders as one line. The binary maps it to exit code 2. [`Error`] adds the failures that are not
//! the input's fault (a result file that cannot be written). [`DesignError`] is the sampling layer's
//! (kept here so that every layer may use it). Of the crate this module imports only the two
//! errors of the kernel's batch runner that [`Error`] wraps, `kernel::batch::PoolError` and
//! `kernel::Cancelled`.

pub mod problems;

pub use problems::{FileProblem, OutputProblem};
use std::path::PathBuf;

/// A bad input: a study file, an override, or a draft-gear curve file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("{file}: cannot read: {reason}")]
    Unreadable { file: String, reason: String },
    #[error("{file}: {problem}")]
    File { file: String, problem: FileProblem },
    #[error("{file}: {reason}")]
    Syntax { file: String, reason: String },
    #[error("{file}: missing required key `{key}`")]
    Missing { file: String, key: String },
    #[error("{file}: unknown key `{key}`{hint}")]
    Unknown { file: String, key: String, hint: String },
    #[error("{file}: key `{key}` = {value}: {reason}")]
    BadValue { file: String, key: String, value: String, reason: String },
    #[error("{file}: line {line}, column `{column}` = {value}: {reason}")]
    BadCell { file: String, line: usize, column: String, value: String, reason: String },
    #[error("{file}: row {row}, column `{column}` = {value}: {reason}")]
    BadRow { file: String, row: usize, column: String, value: String, reason: String },
    #[error("{file}: {reason}")]
    BadTable { file: String, reason: String },
    #[error("{file}: the case table is empty (no columns or no rows)")]
    EmptyCases { file: String },
    #[error("{file}: unknown column `{column}`: not a parameter of {study} (see `railimpact params`)")]
    UnknownColumn { file: String, column: String, study: String },
    #[error("{file}: column `{column}` appears twice")]
    DuplicateColumn { file: String, column: String },
    #[error("{file}: column `{column}` has {rows} rows, expected {expected}")]
    RaggedColumn { file: String, column: String, rows: usize, expected: usize },
    #[error("{file}: no parameter is random: give the uncertain ones as distributions, e.g. speed_kmh = {{ dist = \"uniform\", min = 5.0, max = 8.0 }}")]
    NoRandomInputs { file: String },
    #[error("{shard}: {reason}")]
    BadShard { shard: String, reason: String },
    #[error("{shard}: belongs to another run: its {what} differs from {first}'s")]
    ShardMismatch { shard: String, what: &'static str, first: String },
    #[error("{file}: {source}")]
    Design { file: String, source: DesignError },
    #[error("{file}: key `{key}` {reason}")]
    BadDistribution { file: String, key: String, reason: String },
    #[error("{arg}: {reason}")]
    BadArgument { arg: String, reason: String },
    #[error("--set {arg}: {reason}")]
    BadOverride { arg: String, reason: String },
    #[error("{arg} {name}: not a per-case output of {study} (one of: {known})")]
    UnknownQuantity { arg: String, name: String, study: String, known: String },
    #[error("{arg} {value}: must be a finite number")]
    NonFinite { arg: String, value: f64 },
    #[error("--p0 {p0}: must lie in (0, 0.5]")]
    P0OutOfRange { p0: f64 },
    #[error("--per-level {per_level} with --p0 {p0}: N·p0 = {} must be a whole number of chains, at least 2", *per_level as f64 * p0)]
    ChainsNotWhole { per_level: usize, p0: f64 },
}

/// Why a design cannot be made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DesignError {
    #[error("sampling.correlation cannot be combined with method = \"latin_hypercube\" here; use random sampling for correlated inputs")]
    LatinWithCorrelation,
    #[error("sampling.correlation: the rank correlations are inconsistent (the correlation matrix is not positive definite)")]
    NotPositiveDefinite,
}

/// Any failure of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Input(#[from] InputError),
    /// Renders the path only: `source` is the error's source, which a chain printer (anyhow's
    /// `{:#}`) appends once.
    #[error("{path}")]
    Io { path: PathBuf, source: std::io::Error },
    /// An output path the user must fix (exit code 2).
    #[error("{path}: {problem}")]
    OutputPath { path: PathBuf, problem: OutputProblem },
    #[error("{path}: {reason}")]
    Output { path: PathBuf, reason: String },
    #[error("{path}: {source}")]
    Parquet { path: PathBuf, source: parquet::errors::ParquetError },
    #[error("{path}: drawing failed: {source}")]
    Plot { path: PathBuf, source: Box<dyn std::error::Error + Send + Sync> },
    #[error("{method}: {reason}")]
    Method { method: &'static str, reason: String },
    #[error(transparent)]
    ThreadPool(#[from] crate::kernel::batch::PoolError),
    /// The run's cancel flag stopped it (the Python package's Ctrl-C); nothing was written.
    #[error(transparent)]
    Cancelled(#[from] crate::kernel::Cancelled),
}

impl Error {
    /// True when the user's input is at fault (exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input(_) | Error::OutputPath { .. })
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
