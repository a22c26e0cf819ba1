//! The sensitivity run: the Saltelli design of a study's random inputs through the one evaluation
//! pipeline, then Sobol' indices (bootstrap intervals) and SRC/SRRC for every quantity and every
//! exceedance indicator. In: a [`Study`] and [`SensOptions`]; out: a [`SensRun`], which
//! [`super::report`] writes.

use crate::analysis::options;
use crate::analysis::pipeline::evaluate_table;
use crate::error::{InputError, Result};
use crate::kernel::BatchOptions;
use crate::sampling::saltelli::saltelli_row;
use crate::stats::regression::{regression, Regression};
use crate::stats::sobol::{sobol_with_replicates, SobolIndex};
use crate::study::{gear_fit, CaseTable, Study};
use std::time::Instant;

/// How a sensitivity run is made.
#[derive(Debug, Clone)]
pub struct SensOptions {
    /// Base sample size `N`: `N (d + 2)` model runs.
    pub samples: usize,
    pub seed: u64,
    pub bootstrap: usize,
    pub level: f64,
    pub extra_thresholds: Vec<(String, f64)>,
    pub batch: BatchOptions,
}

/// What the usable blocks allow to say of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub enum Estimate {
    /// Indices: [`QuantityIndices::sobol`] and [`QuantityIndices::regression`] hold them.
    Indices,
    /// Every run of the usable blocks (at least [`min_blocks`] of them) gave this same value: no
    /// input changes the quantity over the design.
    Constant { value: f64 },
    /// The usable runs do not support indices (too few blocks, or the quantity moves in a
    /// handful of them only): the reason, as the report states it.
    NoEstimate { reason: String },
}

/// The indices of one quantity.
#[derive(Debug, Clone)]
pub struct QuantityIndices {
    /// An output name, or `1{output > threshold}`.
    pub quantity: String,
    /// Whether the usable runs support indices, and if not why.
    pub estimate: Estimate,
    /// `Some` exactly when `estimate` is [`Estimate::Indices`]. An interval the bootstrap cannot
    /// bound is NaN ([`crate::stats::sobol`]).
    pub sobol: Option<Vec<SobolIndex>>,
    pub regression: Option<Regression>,
    /// Per input: it has no effect on the quantity (every `AB⁽ⁱ⁾` run gave exactly the output of
    /// its `A` run). Such an input gets a note and no indices, like a quantity that does not vary.
    pub no_effect: Vec<bool>,
    /// With two inputs or more with indices: the share of the bootstrap resamples in which the
    /// input of the largest total index ([`QuantityIndices::by_st`]'s first) has a larger one
    /// than the second ([`crate::stats::sobol::Replicates::st_ahead_share`]).
    pub lead_share: Option<f64>,
}

impl QuantityIndices {
    /// Whether input `i` gets indices for this quantity.
    pub fn has_indices(&self, i: usize) -> bool {
        self.sobol.is_some() && !self.no_effect[i]
    }

    /// The inputs with indices by total index, largest first (ties in input order).
    pub fn by_st(&self) -> Vec<usize> {
        let Some(sob) = &self.sobol else { return Vec::new() };
        let mut order: Vec<usize> = (0..sob.len()).filter(|&i| self.has_indices(i)).collect();
        order.sort_by(|&a, &b| sob[b].st.total_cmp(&sob[a].st));
        order
    }
}

/// A finished sensitivity run.
#[derive(Debug, Clone)]
pub struct SensRun {
    pub study: String,
    pub title: String,
    pub parameters: Vec<(String, String)>,
    pub options: SensOptions,
    pub runs: usize,
    pub blocks_used: usize,
    /// The fewest usable blocks any estimate needs ([`min_blocks`]).
    pub min_blocks: usize,
    pub failed_runs: usize,
    /// Runs not ok by status: not settled at `solver.t_end_s`, unstable.
    pub not_settled_runs: usize,
    pub unstable_runs: usize,
    pub wall_time_s: f64,
    pub case_steps: u64,
    pub step_s: f64,
    /// The integrator, as [`crate::study::Solver::describe`] names it.
    pub solver: String,
    pub quantities: Vec<QuantityIndices>,
}

/// Base samples needed per coefficient of the regression: `N >= PER_INPUT (d + 1)`, so that the
/// `2N` rows of `A` and `B` give the `d + 1` coefficients of SRC/SRRC ten rows each (the usual rule
/// of thumb), and the Sobol' estimators and their bootstrap more than a handful of blocks.
pub const PER_INPUT: usize = 5;
/// Fewest usable blocks in which a quantity's `A` or `B` run takes a value other than its most
/// common one, for indices of it (the fewest outcomes of each kind a fragility fit rests on,
/// [`crate::stats::fragility_fit::MIN_OUTCOMES`]): an exceedance indicator crossed in fewer
/// blocks has indices resting on those few, and a bootstrap that misses all of them in a good
/// share of its resamples.
pub const MIN_MOVING_BLOCKS: usize = crate::stats::fragility_fit::MIN_OUTCOMES;

/// Fewest usable blocks for any estimate: the floor of N itself, [`PER_INPUT`] `(d + 1)` for `d`
/// inputs (ten of the `2N` rows per regression coefficient, and more than a handful of blocks
/// for the Sobol' estimators and their bootstrap). A design whose blocks not ok leave fewer
/// gives no estimate; one that leaves none is refused.
pub fn min_blocks(d: usize) -> usize {
    PER_INPUT * (d + 1)
}
/// Memory the design and its outputs may take (bytes): every one of the `N (d + 2)` runs is held.
pub const SENSITIVITY_BYTES: u64 = 8 << 30;

impl SensOptions {
    /// Checks the options against the study before anything runs, each refusal naming its
    /// option: the level, the bootstrap count and the thresholds' values
    /// ([`crate::analysis::options`]), random, independent inputs, N large enough for their
    /// number, a design that fits in memory, and thresholds that name outputs. [`run`] calls it
    /// first; the command line and the Python package call it before they open an output folder.
    pub fn check(&self, study: &Study) -> Result<(), InputError> {
        options::check_level(self.level)?;
        options::check_bootstrap(self.bootstrap)?;
        options::check_thresholds(&self.extra_thresholds)?;
        check_design(study, self)?;
        crate::analysis::mc::quantities(study, &self.extra_thresholds).map(|_| ())
    }
}

/// Random, independent inputs, N large enough for their number, and a design that fits in
/// memory.
fn check_design(study: &Study, opts: &SensOptions) -> Result<(), InputError> {
    if study.random.is_empty() {
        return Err(InputError::NoRandomInputs { file: study.file.clone() });
    }
    if !study.sampling.correlations.is_empty() {
        return Err(InputError::BadTable {
            file: study.file.clone(),
            reason: "sampling.correlation: Sobol' indices assume independent inputs; remove the correlations for a sensitivity run".into(),
        });
    }
    let d = study.random.len();
    let arg = format!("--samples {}", opts.samples);
    let min = min_blocks(d);
    if opts.samples < min {
        return Err(InputError::BadArgument {
            arg,
            reason: format!(
                "must be >= {min} for {d} random inputs: N large enough for the number of inputs, {PER_INPUT} (d + 1), so that the regression has ten of the 2N rows per coefficient"
            ),
        });
    }
    // Per run: its inputs (twice: rows and columns), its outputs and their table, and the
    // bookkeeping of a case (a few hundred bytes).
    let per_run = 8 * (2 * d + 2 * crate::analysis::mc::output_names(study).len()) as u64 + 512;
    let bytes = (opts.samples as u64).checked_mul((d + 2) as u64).and_then(|r| r.checked_mul(per_run));
    if bytes.is_none_or(|b| b > SENSITIVITY_BYTES) {
        return Err(InputError::BadArgument {
            arg,
            reason: format!(
                "N (d + 2) = {} x {} runs of about {per_run} bytes each are more than the {} GiB a sensitivity run may hold",
                opts.samples,
                d + 2,
                SENSITIVITY_BYTES >> 30
            ),
        });
    }
    Ok(())
}

/// Runs the Saltelli design of `study` and computes every index.
pub fn run(study: &Study, opts: &SensOptions, progress: &(dyn Fn(usize) + Sync)) -> Result<SensRun> {
    opts.check(study)?;
    let quantities = crate::analysis::mc::quantities(study, &opts.extra_thresholds)?;
    let fit = gear_fit(study)?;
    let d = study.random.len();
    let (n, runs) = (opts.samples, opts.samples * (d + 2));
    let rows: Vec<Vec<f64>> = (0..runs)
        .map(|r| {
            let u = saltelli_row(opts.seed, d, r / (d + 2), r % (d + 2));
            u.iter().zip(&study.random).map(|(&u, p)| p.dist.quantile(u)).collect()
        })
        .collect();
    let names: Vec<String> = study.random.iter().map(|r| r.name.clone()).collect();
    let columns: Vec<Vec<f64>> = (0..d).map(|k| rows.iter().map(|r| r[k]).collect()).collect();
    let table = CaseTable::new(study, names.clone(), columns.clone(), "Saltelli design")?;
    let started = Instant::now();
    let ev = evaluate_table(study, &fit, &table, &opts.batch, progress)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let ok = ev.ok();
    let blocks: Vec<usize> = (0..n).filter(|&j| (0..d + 2).all(|k| ok[j * (d + 2) + k])).collect();
    let count = |s: crate::kernel::Status| ev.outputs.iter().filter(|o| o.status == s).count();
    let (not_settled, unstable) = (count(crate::kernel::Status::NotSettled), count(crate::kernel::Status::Unstable));
    let failed_runs = ok.iter().filter(|o| !**o).count();
    if blocks.is_empty() {
        return Err(no_block(study, n, d, failed_runs, not_settled, unstable).into());
    }
    let column = |name: &str| ev.column(name);
    let mut result = Vec::new();
    for (q, thresholds) in &quantities {
        let y = column(q);
        result.push(indices_of(q.clone(), &y, &blocks, &columns, d, opts));
        for &t in thresholds {
            let ind: Vec<f64> = y.iter().map(|&v| if v > t { 1.0 } else { 0.0 }).collect();
            result.push(indices_of(format!("1{{{q} > {t}}}"), &ind, &blocks, &columns, d, opts));
        }
    }
    Ok(SensRun {
        study: study.file.clone(),
        title: study.title.clone(),
        parameters: study.random.iter().map(|r| (r.name.clone(), r.dist.describe())).collect(),
        options: opts.clone(),
        runs,
        blocks_used: blocks.len(),
        min_blocks: min_blocks(d),
        failed_runs,
        not_settled_runs: not_settled,
        unstable_runs: unstable,
        wall_time_s,
        case_steps: ev.steps(),
        step_s: study.solver.step_s,
        solver: study.solver.describe(),
        quantities: result,
    })
}

/// The refusal of a design none of whose `n` blocks ran ok: nothing to estimate from.
fn no_block(study: &Study, n: usize, d: usize, failed: usize, not_settled: usize, unstable: usize) -> InputError {
    let t_end = study.solver.t_end_s;
    let what = if not_settled > 0 {
        format!(
            "raise solver.t_end_s (e.g. --set solver.t_end_s={}) so that the cases settle{}",
            2.0 * t_end,
            if unstable > 0 { ", and see docs/undecided.md for the unstable ones" } else { "" }
        )
    } else {
        "the runs are unstable: check the study's values and its solver (`railimpact convergence`, docs/undecided.md)"
            .into()
    };
    InputError::BadTable {
        file: study.file.clone(),
        reason: format!(
            "sensitivity: none of the {n} blocks of d + 2 = {} runs ended ok ({failed} of {} runs not ok: {not_settled} not settled at solver.t_end_s = {t_end} s, {unstable} unstable), so no index can be estimated; nothing was written: {what}",
            d + 2,
            n * (d + 2)
        ),
    }
}

/// The value most of `v` take (the first of equally common ones, by bits) and how many take it.
fn mode(v: &[f64]) -> (f64, usize) {
    let mut s: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
    s.sort_unstable();
    let (mut best, mut best_n, mut i) = (s.first().copied().unwrap_or(0), 0, 0);
    while i < s.len() {
        let k = s[i..].iter().take_while(|&&b| b == s[i]).count();
        if k > best_n {
            (best, best_n) = (s[i], k);
        }
        i += k;
    }
    (f64::from_bits(best), best_n)
}

/// The indices of one quantity `y` (every run of the design) over the usable `blocks`, or why
/// the data do not support them: fewer than [`min_blocks`] usable blocks; the quantity moving
/// (its `A` or `B` run away from its most common value) in fewer than [`MIN_MOVING_BLOCKS`]
/// of them, or only in runs with one input changed; a variance that is not finite. A quantity
/// that takes one value in every usable run is [`Estimate::Constant`].
pub fn indices_of(
    quantity: String,
    y: &[f64],
    blocks: &[usize],
    x: &[Vec<f64>],
    d: usize,
    opts: &SensOptions,
) -> QuantityIndices {
    let at = |k: usize| blocks.iter().map(|&j| y[j * (d + 2) + k]).collect::<Vec<f64>>();
    let (fa, fb) = (at(0), at(1));
    let fab: Vec<Vec<f64>> = (0..d).map(|i| at(2 + i)).collect();
    let no_effect: Vec<bool> = fab.iter().map(|f| f.iter().zip(&fa).all(|(u, v)| u.to_bits() == v.to_bits())).collect();
    let none = |estimate: Estimate| QuantityIndices {
        quantity: quantity.clone(),
        estimate,
        sobol: None,
        regression: None,
        no_effect: vec![false; d],
        lead_share: None,
    };
    let (k, min) = (blocks.len(), min_blocks(d));
    if k < min {
        return none(Estimate::NoEstimate {
            reason: format!(
                "only {k} of the {} blocks ran ok, fewer than the {min} ({PER_INPUT} (d + 1), the floor of N) the indices and their bootstrap need",
                opts.samples
            ),
        });
    }
    let independent: Vec<f64> = fa.iter().chain(&fb).copied().collect();
    let (common, _) = mode(&independent);
    let away = |v: f64| v.to_bits() != common.to_bits();
    let moving = (0..k).filter(|&j| away(fa[j]) || away(fb[j])).count();
    let moving_ab = fab.iter().flatten().filter(|&&v| away(v)).count();
    if moving == 0 && moving_ab == 0 {
        return none(Estimate::Constant { value: common });
    }
    if moving == 0 {
        return none(Estimate::NoEstimate {
            reason: format!(
                "every A and B run of the {k} usable blocks gave {common}, and only {moving_ab} of the runs with one input changed did not: it moves too rarely over this design for indices"
            ),
        });
    }
    if moving < MIN_MOVING_BLOCKS {
        return none(Estimate::NoEstimate {
            reason: format!(
                "an A or B run other than {common} in only {moving} of the {k} usable blocks, fewer than the {MIN_MOVING_BLOCKS} the indices and their bootstrap need"
            ),
        });
    }
    let Some((sobol, reps)) =
        sobol_with_replicates(&fa, &fb, &fab, opts.bootstrap, opts.level, opts.seed ^ 0x5eed_b007)
    else {
        return none(Estimate::NoEstimate {
            reason: "its variance over the A and B runs is not a finite number".into(),
        });
    };
    if no_effect.iter().all(|&n| n) {
        return none(Estimate::NoEstimate {
            reason: format!(
                "it differs between the A and B runs, yet every run with one input changed gave exactly the output of its A run in all {k} usable blocks: only inputs changed together move it here, which first-order and total indices of single inputs do not resolve"
            ),
        });
    }
    // Regression on the independent rows A and B of the used blocks.
    let rows: Vec<usize> = blocks.iter().flat_map(|&j| [j * (d + 2), j * (d + 2) + 1]).collect();
    let xs: Vec<Vec<f64>> = x.iter().map(|c| rows.iter().map(|&r| c[r]).collect()).collect();
    let ys: Vec<f64> = rows.iter().map(|&r| y[r]).collect();
    let mut qi = QuantityIndices {
        quantity,
        estimate: Estimate::Indices,
        sobol: Some(sobol),
        regression: regression(&xs, &ys),
        no_effect,
        lead_share: None,
    };
    if let [first, second, ..] = qi.by_st()[..] {
        qi.lead_share = Some(reps.st_ahead_share(first, second));
    }
    qi
}
