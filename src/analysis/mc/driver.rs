//! One Monte Carlo run: the study's random inputs sampled case by case, evaluated a chunk at a
//! time through the one pipeline, each chunk checkpointed (when asked) and counted by the first
//! pass ([`super::tally`]) and the CoV tracker ([`super::cov`]) before the next is computed.
//!
//! In: a study with distributions and [`McOptions`] (checked first by [`McOptions::check`]).
//! Out: an [`McRun`] (the second pass made by [`McRun::from_cases`]). Case `i`'s inputs depend
//! only on `(seed, i)` ([`crate::sampling::design`]), and a chunk starts at a multiple of its size
//! whichever shard it is in, so a resumed, sharded or re-threaded run computes the same cases.

use super::case_stream::CaseChunks;
use super::checkpoint::{Checkpoint, RunArgs};
use super::cov::CovTracker;
use super::extent::Extent;
use super::facts::{McRun, RunFacts};
use super::plan::{check_size, quantities, shard_range};
use crate::analysis::options;
use crate::analysis::pipeline::evaluate_table;
use crate::error::{InputError, Result};
use crate::fit::GearFit;
use crate::io::{Column, Table};
use crate::kernel::BatchOptions;
use crate::sampling::design::Design;
use crate::study::{gear_fit, CaseTable, Study};
use std::time::Instant;

/// Cases per chunk when sampling towards a target coefficient of variation.
pub const COV_CHUNK: usize = 1024;
/// Cases per checkpointed chunk otherwise (chunks start at multiples of it).
pub const CHECKPOINT_CASES: usize = 4096;

/// How a run is made.
#[derive(Debug, Clone)]
pub struct McOptions {
    pub samples: usize,
    pub seed: u64,
    /// Shard `k` of `m` (1-based): a contiguous block of the case ids.
    pub shard: Option<(usize, usize)>,
    /// Stop sampling once the smallest requested probability has this coefficient of variation.
    pub target_cov: Option<f64>,
    /// Confidence level of the intervals.
    pub level: f64,
    /// Thresholds added on the command line, `(quantity, value)`.
    pub extra_thresholds: Vec<(String, f64)>,
    pub batch: BatchOptions,
    /// Where finished chunks are kept so that a killed run can resume (see [`checkpoint`]);
    /// `None`: no checkpoint.
    pub checkpoint: Option<std::path::PathBuf>,
}

impl McOptions {
    /// Checks the options against the study before anything runs, each refusal naming its
    /// option: the bounds of [`crate::analysis::options`] (shard, level, target CoV, thresholds,
    /// samples), random inputs to sample, `--target-cov` only where the sample size may be
    /// decided as the run goes and with explicit thresholds, a case table that fits
    /// ([`check_size`]) and thresholds that name outputs ([`quantities`]). [`run`] calls it first;
    /// the command line and the Python package call it before they open an output folder.
    pub fn check(&self, study: &Study) -> Result<(), InputError> {
        let bad = |reason: &str| InputError::BadTable { file: study.file.clone(), reason: reason.into() };
        options::check_shard(self.shard)?;
        options::check_level(self.level)?;
        options::check_target_cov(self.target_cov)?;
        options::check_thresholds(&self.extra_thresholds)?;
        if study.random.is_empty() {
            return Err(InputError::NoRandomInputs { file: study.file.clone() });
        }
        options::check_samples(self.samples)?;
        if self.target_cov.is_some() && (self.shard.is_some() || study.sampling.latin_hypercube) {
            return Err(bad(
                "--target-cov needs plain random sampling and no --shard (the sample size is decided as it runs)",
            ));
        }
        let (first, end) = shard_range(self.samples as u64, self.shard);
        check_size(study, end - first, self.samples)?;
        let quantities = quantities(study, &self.extra_thresholds)?;
        if self.target_cov.is_some() && quantities.iter().all(|(_, t)| t.is_empty()) {
            return Err(bad(
                "--target-cov needs explicit thresholds ([thresholds] in the study, or --threshold NAME=VALUE): the probability it makes precise is the smallest of theirs",
            ));
        }
        Ok(())
    }
}

/// Runs the study's Monte Carlo.
/// `progress(k)` is told after each batch of `k` cases.
pub fn run(study: &Study, opts: &McOptions, progress: &(dyn Fn(usize) + Sync)) -> Result<McRun> {
    opts.check(study)?;
    let (first, end) = shard_range(opts.samples as u64, opts.shard);
    let quantities = quantities(study, &opts.extra_thresholds)?;
    let fit = gear_fit(study)?;
    let design = study.design(opts.seed, opts.samples)?;
    let checkpoint = open_checkpoint(study, opts, &quantities)?;
    let sampler = Sampler { study, opts, fit: &fit, design: &design, checkpoint: checkpoint.as_ref(), progress };
    let started = Instant::now();
    let (cases, extent) = sampler.sample(&quantities, first, end)?;
    // An empty shard (more shards than cases) is valid: its tables have no rows.
    let wall_time_s = started.elapsed().as_secs_f64();
    let last = extent.last_id.map_or(first, |v| v + 1);
    let facts = run_facts(study, opts, &design, quantities, (first, last), wall_time_s, extent.case_steps);
    McRun::from_cases(facts, cases, extent)
}

/// How the design is drawn, as `run.json` and the checkpoint name it.
fn sampling_name(study: &Study) -> &'static str {
    if study.sampling.latin_hypercube {
        "latin_hypercube"
    } else {
        "random"
    }
}

/// The run's checkpoint folder, opened for what the run is (`None`: no checkpoint asked for).
fn open_checkpoint(study: &Study, opts: &McOptions, quantities: &[(String, Vec<f64>)]) -> Result<Option<Checkpoint>> {
    let Some(dir) = &opts.checkpoint else { return Ok(None) };
    let args = RunArgs {
        build_id: crate::build_id::build_id(),
        model_digest: study.model_digest(),
        seed: opts.seed,
        samples: opts.samples,
        shard: opts.shard,
        sampling: sampling_name(study).into(),
        level: opts.level,
        quantities: quantities.to_vec(),
        target_cov: opts.target_cov,
    };
    Ok(Some(Checkpoint::open(dir, &args)?))
}

/// What the chunks of one run are made from.
struct Sampler<'a> {
    study: &'a Study,
    opts: &'a McOptions,
    fit: &'a GearFit,
    design: &'a Design,
    checkpoint: Option<&'a Checkpoint>,
    progress: &'a (dyn Fn(usize) + Sync),
}

impl Sampler<'_> {
    /// The cases `[first, end)` chunk by chunk, counted by the first pass and, with a target
    /// CoV, stopped once it is reached: the case table's parts and the first pass.
    fn sample(&self, quantities: &[(String, Vec<f64>)], first: u64, end: u64) -> Result<(CaseChunks, Extent)> {
        let chunk_cases = if self.opts.target_cov.is_some() { COV_CHUNK } else { CHECKPOINT_CASES } as u64;
        let mut tracker = CovTracker::new(quantities);
        // The columns, from a table of no cases (an empty shard's whole table).
        let mut cases = CaseChunks::new(self.evaluate(&[])?);
        let input_names: Vec<String> = self.study.random.iter().map(|r| r.name.clone()).collect();
        let mut extent = Extent::new(quantities, &input_names);
        let mut next = first;
        while next < end {
            // Chunks start at multiples of the chunk size, whichever shard this is.
            let stop = ((next / chunk_cases + 1) * chunk_cases).min(end);
            let chunk = self.chunk(next, stop)?;
            tracker.add(&chunk);
            extent.add(&chunk);
            match self.checkpoint {
                Some(c) => cases.push_file(c.chunk_path(next)),
                None => cases.push_table(chunk),
            }
            next = stop;
            if self.opts.target_cov.is_some_and(|target| tracker.cov() <= target) {
                break;
            }
        }
        Ok((cases, extent))
    }

    /// The cases `[next, stop)`: from the checkpoint when it holds them, else evaluated (and
    /// stored in the checkpoint).
    fn chunk(&self, next: u64, stop: u64) -> Result<Table> {
        if let Some(t) = self.checkpoint.map(|c| c.load(next, stop - next, self.design)).transpose()?.flatten() {
            (self.progress)(t.rows());
            return Ok(t);
        }
        let ids: Vec<u64> = (next..stop).collect();
        let t = self.evaluate(&ids)?;
        if let Some(c) = self.checkpoint {
            c.store(next, &t)?;
        }
        Ok(t)
    }

    fn evaluate(&self, ids: &[u64]) -> Result<Table> {
        evaluate_cases(self.study, self.fit, self.design, ids, &self.opts.batch, self.progress)
    }
}

/// What the run was: its inputs, options and design, the cases it covered and its cost.
fn run_facts(
    study: &Study,
    opts: &McOptions,
    design: &Design,
    quantities: Vec<(String, Vec<f64>)>,
    case_range: (u64, u64),
    wall_time_s: f64,
    case_steps: u64,
) -> RunFacts {
    RunFacts {
        version: env!("CARGO_PKG_VERSION").into(),
        build_id: crate::build_id::build_id(),
        study: study.file.clone(),
        title: study.title.clone(),
        seed: opts.seed,
        samples: opts.samples,
        shard: opts.shard,
        case_range,
        sampling: sampling_name(study).into(),
        random_inputs: study.random.iter().map(|r| (r.name.clone(), r.dist.describe())).collect(),
        correlations: study
            .sampling
            .correlations
            .iter()
            .map(|&(i, j, r)| (study.random[i].name.clone(), study.random[j].name.clone(), r))
            .collect(),
        level: opts.level,
        quantities,
        step_s: study.solver.step_s,
        solver: study.solver.describe(),
        friction_switching_speed_m_s: study.solver.friction_switching_speed_m_s,
        target_cov: opts.target_cov,
        model_digest: study.model_digest(),
        cases_digest: String::new(),
        wall_time_s,
        case_steps,
        static_check: crate::analysis::rail_test::static_check(study)
            .into_iter()
            .map(|v| (v.lading, v.accel_g, v.holds))
            .collect(),
        design: Some(design.spec()),
    }
}

fn evaluate_cases(
    study: &Study,
    fit: &GearFit,
    design: &Design,
    ids: &[u64],
    batch: &BatchOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Table> {
    let table = CaseTable::sampled(study, design.names.clone(), design.columns(ids), "sampled inputs")?;
    let ev = evaluate_table(study, fit, &table, batch, progress)?;
    let leading = vec![
        ("case_id".to_string(), Column::U64(ids.to_vec())),
        ("impact_speed_kmh".to_string(), Column::F64(ev.impact_speed_kmh.clone())),
    ];
    Ok(ev.table(leading, &table))
}
