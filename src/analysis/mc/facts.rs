//! What a Monte Carlo run is: its facts, kept in `run.json` ([`RunFacts`]: what `merge` checks
//! shards against), and its result ([`McRun`]: where the case table is, the first pass's counts,
//! the statistics of the second pass). A run and the merge of its shards both end here, in
//! [`McRun::from_cases`], the second pass over the case table.

use super::case_stream::CaseChunks;
use super::extent::Extent;
use super::tally::{Counts, RunStats};
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// The facts of a run, kept in `run.json` (and what `merge` checks shards against).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunFacts {
    pub version: String,
    /// The build that computed the cases ([`crate::build_id`]): shards of one run share it.
    #[serde(default)]
    pub build_id: String,
    pub study: String,
    pub title: String,
    pub seed: u64,
    pub samples: usize,
    pub shard: Option<(usize, usize)>,
    /// Case ids `[first, end)` of this run.
    pub case_range: (u64, u64),
    pub sampling: String,
    pub random_inputs: Vec<(String, String)>,
    pub correlations: Vec<(String, String, f64)>,
    pub level: f64,
    /// Quantities reported, with their explicit thresholds (empty: automatic grid).
    pub quantities: Vec<(String, Vec<f64>)>,
    pub step_s: f64,
    /// The integrator, as [`crate::study::Solver::describe`] names it.
    #[serde(default)]
    pub solver: String,
    pub friction_switching_speed_m_s: f64,
    pub target_cov: Option<f64>,
    pub wall_time_s: f64,
    pub case_steps: u64,
    /// [`Study::model_digest`] of the resolved study: shards of one run share it.
    #[serde(default)]
    pub model_digest: String,
    /// Digest of the `cases.parquet` bytes written beside this file.
    #[serde(default)]
    pub cases_digest: String,
    /// The loading rules' static check at the nominal values (`crate::analysis::rail_test`):
    /// per lading and longitudinal acceleration (g), whether the securement holds.
    #[serde(default)]
    pub static_check: Vec<(String, f64, bool)>,
    /// The design the cases were drawn from (less seed and size): `merge` draws a few cases'
    /// inputs again from it and the stated seed, and compares them with the shard's cases.
    #[serde(default)]
    pub design: Option<crate::sampling::design::DesignSpec>,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct McRun {
    pub facts: RunFacts,
    /// Where the case table is (streamed into `cases.parquet` by [`write_run`]).
    pub cases: CaseChunks,
    /// The first pass's counts and ranges: cases, failures, steps, the flag counts (how many
    /// cases rest on extrapolation, how many lashings broke), value ranges.
    pub extent: Extent,
    /// Exceedance and fragility rows, fitted fragility functions, survival curves, histograms.
    pub stats: RunStats,
}

impl McRun {
    /// Cases in the run.
    pub fn rows(&self) -> u64 {
        self.extent.n
    }

    /// The second pass over the cases of a run (or of merged shards, the same way): exceedance
    /// and fragility rows, fits, survival curves and histograms.
    pub fn from_cases(facts: RunFacts, cases: CaseChunks, extent: Extent) -> Result<McRun> {
        let mut counts = Counts::new(&extent, &facts.quantities);
        cases.for_each(|t| {
            counts.add(t);
            Ok(())
        })?;
        Ok(McRun { stats: counts.finish(&extent, facts.level), facts, cases, extent })
    }
}
