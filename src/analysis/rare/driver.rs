//! One subset simulation run: the options checked against the study, the inputs mapped to
//! standard normals, every batch the method asks for evaluated through the one pipeline, and the
//! estimate, its interval and the tail band collected into a [`RareRun`].

use super::facts::{DesignInput, RareFacts, RareRun};
use crate::analysis::options;
use crate::analysis::pipeline::evaluate_table;
use crate::error::{Error, InputError, Result};
use crate::fit::GearFit;
use crate::kernel::BatchOptions;
use crate::sampling::normal_space::NormalSpace;
use crate::sampling::subset::{subset_simulation_bounded, StopReason, SubsetError, SubsetOptions, SubsetResult, Value};
use crate::study::{gear_fit, CaseTable, Study};
use std::time::Instant;

/// How a subset simulation run is made.
#[derive(Debug, Clone)]
pub struct RareOptions {
    /// The per-case output, e.g. `slip_lading_1_m`.
    pub quantity: String,
    /// The target threshold T (the quantity's unit).
    pub threshold: f64,
    pub seed: u64,
    /// Samples per level, N.
    pub per_level: usize,
    /// Conditional probability per level, p0 ∈ (0, 0.5].
    pub p0: f64,
    /// Confidence level of the interval.
    pub level: f64,
    /// Most levels, level 0 included.
    pub max_levels: usize,
    /// Largest share of a level's N samples that may be undecided (not settled below the level,
    /// or unstable) before the run stops.
    pub max_undecided_share: f64,
    pub batch: BatchOptions,
    /// Estimate the rail impact test's P(fail) instead: each sample runs the test (its impacts
    /// in sequence), and the quantity is [`TEST_UTILISATION`], the test's margin, failing at 1.
    pub rail_test: Option<crate::analysis::rail_test::TestOptions>,
}

/// The quantity of `rare --rail-test`: the largest demand over capacity of the rail impact test
/// (`crate::analysis::rail_test::verdict::utilisation`), at least 1 exactly where the test fails.
pub const TEST_UTILISATION: &str = "test_utilisation";

/// Default of [`RareOptions::max_undecided_share`]: 1 % of N, a tenth of the N·p0 samples above
/// the level at p0 = 0.1, so that the undecided samples could move a conditional probability by
/// at most about a tenth of itself.
pub const MAX_UNDECIDED_SHARE: f64 = 0.01;

/// Memory subset simulation may take for its samples (bytes): N points of every level are kept
/// (their values for the tail curve, the last level's points).
pub const RARE_BYTES: u64 = 8 << 30;

impl RareOptions {
    /// Checks the options against the study before anything runs, each refusal naming its
    /// option: random inputs, a quantity the study (or the rail impact test) outputs, a finite
    /// threshold, p0 in (0, 0.5] with N·p0 whole chains, the level
    /// ([`crate::analysis::options::check_level`]), at least one level, a share of undecided
    /// samples in [0, 1], and samples that fit in [`RARE_BYTES`]. [`run`] calls it first; the
    /// command line and the Python package call it before they open an output folder.
    pub fn check(&self, study: &Study) -> Result<(), InputError> {
        if study.random.is_empty() {
            return Err(InputError::NoRandomInputs { file: study.file.clone() });
        }
        let outputs = match self.rail_test {
            Some(_) => vec![TEST_UTILISATION.to_string()],
            None => crate::analysis::mc::output_names(study),
        };
        if !outputs.contains(&self.quantity) {
            return Err(InputError::UnknownQuantity {
                arg: "--quantity".into(),
                name: self.quantity.clone(),
                study: study.file.clone(),
                known: outputs.join(", "),
            });
        }
        if !self.threshold.is_finite() {
            return Err(InputError::NonFinite { arg: "--threshold".into(), value: self.threshold });
        }
        if !(self.p0 > 0.0 && self.p0 <= 0.5) {
            return Err(InputError::P0OutOfRange { p0: self.p0 });
        }
        let chains = self.per_level as f64 * self.p0;
        if (chains - chains.round()).abs() > 1e-9 * chains.max(1.0) || chains.round() < 2.0 {
            return Err(InputError::ChainsNotWhole { per_level: self.per_level, p0: self.p0 });
        }
        options::check_level(self.level)?;
        if self.max_levels == 0 {
            return Err(InputError::BadArgument { arg: "--max-levels 0".into(), reason: "must be >= 1".into() });
        }
        if !(0.0..=1.0).contains(&self.max_undecided_share) {
            return Err(InputError::BadArgument {
                arg: format!("--max-undecided-share {}", self.max_undecided_share),
                reason: "must lie in [0, 1]".into(),
            });
        }
        self.check_memory(study)
    }

    /// Refuses samples that would not fit in [`RARE_BYTES`]: per sample its point (d numbers)
    /// and a few numbers of bookkeeping, and its value kept for every level reached (at most 64
    /// levels kept in this estimate: P̂ >= p0^64).
    fn check_memory(&self, study: &Study) -> Result<(), InputError> {
        let d = study.random.len() as u64;
        let levels = self.max_levels.min(64) as u64;
        let bytes = (self.per_level as u64).checked_mul(8 * (2 * d + 8) + 24 * levels);
        if bytes.is_none_or(|b| b > RARE_BYTES) {
            return Err(InputError::BadArgument {
                arg: format!("--per-level {}", self.per_level),
                reason: format!(
                    "{} samples per level of {d} inputs over up to {levels} levels take more than the {} GiB a run may hold",
                    self.per_level,
                    RARE_BYTES >> 30
                ),
            });
        }
        Ok(())
    }
}

/// Runs subset simulation for P(quantity > threshold). `progress(k)` is told after each batch of
/// `k` model runs.
pub fn run(study: &Study, opts: &RareOptions, progress: &(dyn Fn(usize) + Sync)) -> Result<RareRun> {
    opts.check(study)?;
    let fit = gear_fit(study)?;
    let names: Vec<String> = study.random.iter().map(|r| r.name.clone()).collect();
    let space = NormalSpace::new(study.random.iter().map(|r| r.dist.clone()).collect(), &study.sampling.correlations)
        .map_err(|source| InputError::Design { file: study.file.clone(), source })?;
    let mut samples =
        Samples { study, fit: &fit, names: &names, space: &space, opts, progress, failure: None, steps: 0 };
    let started = Instant::now();
    let sopts = SubsetOptions {
        per_level: opts.per_level,
        p0: opts.p0,
        max_levels: opts.max_levels,
        seed: opts.seed,
        level: opts.level,
        max_undecided_share: opts.max_undecided_share,
    };
    // The options were checked above, so what is left is a failure of the method itself, or
    // too many cases that did not settle in time.
    let result = subset_simulation_bounded(space.dims(), opts.threshold, &sopts, |points| samples.values(points));
    if let Some(e) = samples.failure {
        return Err(e);
    }
    let result = result.map_err(|e| subset_failure(study, opts, e))?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let design_point = design_point(study, &space, &names, &result);
    let facts = rare_facts(study, opts, &result, design_point, wall_time_s, samples.steps);
    let tail = tail_band(&result, opts.level);
    Ok(RareRun { facts, result, tail })
}

/// What subset simulation's batches of points are evaluated with, and what the evaluations
/// left: the first failure (after which every point is [`Value::Failed`]) and the case-steps.
struct Samples<'a> {
    study: &'a Study,
    fit: &'a GearFit,
    names: &'a [String],
    space: &'a NormalSpace,
    opts: &'a RareOptions,
    progress: &'a (dyn Fn(usize) + Sync),
    failure: Option<Error>,
    steps: u64,
}

impl Samples<'_> {
    /// The quantity of each point (standard normal coordinates), as subset simulation takes it.
    fn values(&mut self, points: &[Vec<f64>]) -> Vec<Value> {
        if self.failure.is_some() {
            return vec![Value::Failed; points.len()];
        }
        let values =
            CaseTable::new(self.study, self.names.to_vec(), self.space.columns(points), "subset-simulation samples")
                .map_err(Error::from)
                .and_then(|table| match &self.opts.rail_test {
                    Some(test) => self.test_values(&table, test),
                    None => self.output_values(&table),
                });
        values.unwrap_or_else(|e| {
            self.failure = Some(e);
            vec![Value::Failed; points.len()]
        })
    }

    /// `--rail-test`: the rail impact test's utilisation of each case, failed where the test
    /// could not be judged.
    fn test_values(&self, table: &CaseTable, test: &crate::analysis::rail_test::TestOptions) -> Result<Vec<Value>> {
        let u = crate::analysis::rail_test::sampled::utilisations(
            self.study,
            self.fit,
            table,
            test,
            &self.opts.batch,
            self.progress,
        )?;
        Ok(u.into_iter()
            .map(|x| match x {
                Some((v, true)) => Value::Exact(v),
                _ => Value::Failed,
            })
            .collect())
    }

    /// The quantity of each case, bounded by what its status allows ([`crate::analysis::undecided`]).
    fn output_values(&mut self, table: &CaseTable) -> Result<Vec<Value>> {
        let ev = evaluate_table(self.study, self.fit, table, &self.opts.batch, self.progress)?;
        self.steps += ev.steps();
        let quantity = &self.opts.quantity;
        let values = ev.column(quantity);
        Ok(ev
            .outputs
            .iter()
            .zip(values)
            .map(|(o, v)| match crate::analysis::undecided::bound(Some(o.status), quantity) {
                crate::stats::Bound::Exact => Value::Exact(v),
                crate::stats::Bound::AtLeast => Value::AtLeast(v),
                crate::stats::Bound::Unknown => Value::Failed,
            })
            .collect())
    }
}

/// A failure of subset simulation as the library's error: too many undecided samples is the
/// input's (exit code 2, with the remedy), anything else the method's.
fn subset_failure(study: &Study, opts: &RareOptions, e: SubsetError) -> Error {
    match e {
        SubsetError::TooManyUndecided { level, threshold, undecided, n, .. } => Error::from(InputError::BadTable {
            file: study.file.clone(),
            reason: format!(
                "rare stopped at level {level}: {undecided} of its {n} samples ({:.1} %) cannot be told above or below {} {threshold} (cases still moving at solver.t_end_s = {} s below it, or unstable), more than the {} % allowed (--max-undecided-share); nothing was written: raise solver.t_end_s (e.g. --set solver.t_end_s={}) so that these cases settle",
                100.0 * undecided as f64 / n as f64,
                opts.quantity,
                study.solver.t_end_s,
                100.0 * opts.max_undecided_share,
                2.0 * study.solver.t_end_s
            ),
        }),
        e => Error::Method { method: "subset simulation", reason: e.to_string() },
    }
}

/// The design point in engineering units: each input's value and unit beside its standard
/// normal coordinate.
fn design_point(study: &Study, space: &NormalSpace, names: &[String], r: &SubsetResult) -> Option<Vec<DesignInput>> {
    r.design_point.as_ref().map(|d| {
        let x = space.to_inputs(&d.u);
        let params = study.params();
        let unit = |n: &str| params.iter().find(|p| p.name == n).map_or("", |p| p.unit).to_string();
        names
            .iter()
            .zip(x)
            .zip(&d.u)
            .map(|((n, x), &u)| DesignInput { name: n.clone(), value: x, unit: unit(n), u })
            .collect()
    })
}

/// What the run was and found, as `rare.json` holds it.
fn rare_facts(
    study: &Study,
    opts: &RareOptions,
    result: &SubsetResult,
    design_point: Option<Vec<DesignInput>>,
    wall_time_s: f64,
    case_steps: u64,
) -> RareFacts {
    let cov = result.cov.max(result.cov_genealogy);
    let p = result.probability;
    RareFacts {
        version: env!("CARGO_PKG_VERSION").into(),
        build_id: crate::build_id::build_id(),
        study: study.file.clone(),
        title: study.title.clone(),
        method: format!(
            "subset simulation (Au & Beck 2001) with adaptive conditional sampling (Papaioannou et al. 2015), \
             lockstep chains; interval lognormal on max(Au-Beck CoV, genealogical CoV) at level {}",
            opts.level
        ),
        quantity: opts.quantity.clone(),
        threshold: opts.threshold,
        probability: p,
        cov,
        cov_au_beck: result.cov,
        cov_genealogy: result.cov_genealogy,
        ci_low: result.ci_low,
        ci_high: result.ci_high,
        level: opts.level,
        target_reached: result.target_reached,
        final_threshold: result.final_threshold,
        stop: match &result.stop {
            StopReason::TargetReached => "target_reached".into(),
            StopReason::MaxLevels => "max_levels".into(),
            StopReason::Stalled { level, value } => format!("stalled at level {level}: quantity saturates at {value}"),
        },
        model_runs: result.model_runs,
        crude_mc_runs_same_cov: if p > 0.0 && cov.is_finite() { (1.0 - p) / (p * cov * cov) } else { f64::INFINITY },
        n_failed: result.levels.iter().map(|l| l.n_failed).sum(),
        seed: opts.seed,
        per_level: opts.per_level,
        p0: opts.p0,
        max_levels: opts.max_levels,
        max_undecided_share: opts.max_undecided_share,
        inputs: study.random.iter().map(|r| (r.name.clone(), r.dist.describe())).collect(),
        correlations: study
            .sampling
            .correlations
            .iter()
            .map(|&(i, j, r)| (study.random[i].name.clone(), study.random[j].name.clone(), r))
            .collect(),
        design_point,
        design_point_quantity: result.design_point.as_ref().map(|d| d.quantity),
        levels: result.levels.clone(),
        step_s: study.solver.step_s,
        solver: study.solver.describe(),
        t_end_s: study.solver.t_end_s,
        wall_time_s,
        case_steps,
    }
}

/// The lognormal interval of one tail point: ln P ∈ ln P̂ + s²/2 ± z s, s² = ln(1 + δ²) (as the
/// estimate's own interval in `sampling::subset`).
pub fn lognormal_interval(p: f64, cov: f64, level: f64) -> (f64, f64) {
    use statrs::distribution::{ContinuousCDF, Normal};
    if !(p > 0.0 && cov.is_finite()) {
        return (0.0, if p > 0.0 { 1.0 } else { 0.0 });
    }
    let z = Normal::standard().inverse_cdf(0.5 + 0.5 * level);
    let s2 = cov.mul_add(cov, 1.0).ln();
    let s = s2.sqrt();
    ((p * (0.5 * s2 - z * s).exp()).min(1.0), (p * (0.5 * s2 + z * s).exp()).min(1.0))
}

/// Tail points with their band: δ(y) by Au & Beck's formula, scaled by the ratio of the final
/// interval's CoV to Au & Beck's (the genealogical correction, known only at the end), so that the
/// band ends exactly at the estimate's interval.
fn tail_band(r: &SubsetResult, level: f64) -> Vec<(f64, f64, f64, f64, f64)> {
    let scale = if r.cov > 0.0 && r.cov.is_finite() { (r.cov.max(r.cov_genealogy) / r.cov).max(1.0) } else { 1.0 };
    let last = r.tail.len().saturating_sub(1);
    r.tail
        .iter()
        .enumerate()
        .map(|(i, &(y, p, d))| {
            let cov = d * scale;
            let (lo, hi) =
                if i == last && r.target_reached { (r.ci_low, r.ci_high) } else { lognormal_interval(p, cov, level) };
            (y, p, cov, lo, hi)
        })
        .collect()
}
