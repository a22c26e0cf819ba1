//! One Monte Carlo run: the study's random inputs sampled case by case, evaluated a chunk at a
//! time through the one pipeline, each chunk checkpointed (when asked) and counted by the first
//! pass ([`super::tally`]) and the CoV tracker ([`super::cov`]) before the next is computed.
//!
//! In: a study with distributions and [`McOptions`]. Out: an [`McRun`] (the second pass made by
//! [`McRun::from_cases`]). Case `i`'s inputs depend only on `(seed, i)`
//! ([`crate::sampling::design`]), and a chunk starts at a multiple of its size whichever shard it
//! is in, so a resumed, sharded or re-threaded run computes the same cases.

use super::case_stream::CaseChunks;
use super::checkpoint::{Checkpoint, RunArgs};
use super::cov::CovTracker;
use super::extent::Extent;
use super::facts::{McRun, RunFacts};
use super::plan::{check_size, quantities, shard_range};
use crate::analysis::pipeline::evaluate_table;
use crate::error::{Error, InputError, Result};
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

/// Runs the study's Monte Carlo.
/// `progress(k)` is told after each batch of `k` cases.
pub fn run(study: &Study, opts: &McOptions, progress: &(dyn Fn(usize) + Sync)) -> Result<McRun> {
    let bad = |reason: String| -> Error { InputError::BadTable { file: study.file.clone(), reason }.into() };
    if study.random.is_empty() {
        return Err(InputError::NoRandomInputs { file: study.file.clone() }.into());
    }
    if opts.samples == 0 {
        return Err(InputError::BadArgument { arg: "--samples 0".into(), reason: "must be >= 1".into() }.into());
    }
    if opts.target_cov.is_some() && (opts.shard.is_some() || study.sampling.latin_hypercube) {
        return Err(bad(
            "--target-cov needs plain random sampling and no --shard (the sample size is decided as it runs)".into(),
        ));
    }
    let n = opts.samples as u64;
    let (first, end) = shard_range(n, opts.shard);
    check_size(study, end - first, opts.samples)?;
    let quantities = quantities(study, &opts.extra_thresholds)?;
    if opts.target_cov.is_some() && quantities.iter().all(|(_, t)| t.is_empty()) {
        return Err(bad(
            "--target-cov needs explicit thresholds ([thresholds] in the study, or --threshold NAME=VALUE): the probability it makes precise is the smallest of theirs".into(),
        ));
    }
    let fit = gear_fit(study)?;
    let design = study.design(opts.seed, opts.samples)?;
    let sampling = if study.sampling.latin_hypercube { "latin_hypercube" } else { "random" };
    let checkpoint = match &opts.checkpoint {
        None => None,
        Some(dir) => {
            let args = RunArgs {
                build_id: crate::build_id::build_id(),
                model_digest: study.model_digest(),
                seed: opts.seed,
                samples: opts.samples,
                shard: opts.shard,
                sampling: sampling.into(),
                level: opts.level,
                quantities: quantities.clone(),
                target_cov: opts.target_cov,
            };
            Some(Checkpoint::open(dir, &args)?)
        }
    };
    let chunk_cases = if opts.target_cov.is_some() { COV_CHUNK } else { CHECKPOINT_CASES } as u64;
    let mut tracker = CovTracker::new(&quantities);
    let started = Instant::now();
    // The columns, from a table of no cases (an empty shard's whole table).
    let mut cases = CaseChunks::new(evaluate_cases(study, &fit, &design, &[], &opts.batch, progress)?);
    let input_names: Vec<String> = study.random.iter().map(|r| r.name.clone()).collect();
    let mut extent = Extent::new(&quantities, &input_names);
    let mut next = first;
    while next < end {
        // Chunks start at multiples of the chunk size, whichever shard this is.
        let stop = ((next / chunk_cases + 1) * chunk_cases).min(end);
        let stored = match &checkpoint {
            Some(c) => c.load(next, stop - next, &design)?,
            None => None,
        };
        let chunk = match stored {
            Some(t) => {
                progress(t.rows());
                t
            }
            None => {
                let ids: Vec<u64> = (next..stop).collect();
                let t = evaluate_cases(study, &fit, &design, &ids, &opts.batch, progress)?;
                if let Some(c) = &checkpoint {
                    c.store(next, &t)?;
                }
                t
            }
        };
        tracker.add(&chunk);
        extent.add(&chunk);
        match &checkpoint {
            Some(c) => cases.push_file(c.chunk_path(next)),
            None => cases.push_table(chunk),
        }
        next = stop;
        if opts.target_cov.is_some_and(|target| tracker.cov() <= target) {
            break;
        }
    }
    // An empty shard (more shards than cases) is valid: its tables have no rows.
    let wall_time_s = started.elapsed().as_secs_f64();
    let case_steps = extent.case_steps;
    let last = extent.last_id.map_or(first, |v| v + 1);
    let s = &study.sampling;
    let facts = RunFacts {
        version: env!("CARGO_PKG_VERSION").into(),
        build_id: crate::build_id::build_id(),
        study: study.file.clone(),
        title: study.title.clone(),
        seed: opts.seed,
        samples: opts.samples,
        shard: opts.shard,
        case_range: (first, last),
        sampling: sampling.into(),
        random_inputs: study.random.iter().map(|r| (r.name.clone(), r.dist.describe())).collect(),
        correlations: s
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
    };
    McRun::from_cases(facts, cases, extent)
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
