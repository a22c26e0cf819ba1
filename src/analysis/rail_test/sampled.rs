//! The probability of passing the rail impact test: the study's random inputs (friction, masses,
//! restraint strengths, the gear's scale) sampled, and the whole test run per sample.
//!
//! In: a study with distributions and [`SampledOptions`]. Out: a [`SampledRun`]: per sample and
//! impact one row (inputs, every per-case output, the impact's verdict and failure modes, the
//! load's state after it, the test's verdict), and the counts the summary is made of. Sample
//! `i`'s inputs depend only on `(seed, i)` (`crate::sampling::design`), and a sample's four
//! impacts run one after another in the lanes of the worker that holds it
//! (`kernel::evaluate_sequences`: the lanes carry a sample's state from one impact to the next),
//! so the rows are bit-identical whatever the thread count, and a shard (`--shard k/m`, a
//! contiguous block of sample ids) gives exactly the rows of the whole run's block.
//!
//! P(pass) counts the samples whose four impacts all pass; a sample with an impact not `ok` and
//! no failure is undecided, counted against passing in the conservative P(pass) and as the
//! range between the two. Intervals are Clopper–Pearson (exact) at `level`.

use super::sequence::{impact_setup, Carried};
use super::verdict::{judge_sequence, test_verdict, Mode, Verdict};
use super::{TestOptions, IMPACTS};
use crate::analysis::mc::shard_range;
use crate::analysis::options;
use crate::error::{Error, InputError, Result};
use crate::io::{Column, Table};
use crate::kernel::{evaluate_sequences, BatchOptions, CaseOutputs};
use crate::stats::exceedance::clopper_pearson;
use crate::study::{gear_fit, topology, CaseTable, SetupCache, Study};

/// How a sampled test is run.
#[derive(Debug, Clone)]
pub struct SampledOptions {
    pub samples: usize,
    pub seed: u64,
    /// Shard `k` of `m` (1-based): a contiguous block of the sample ids.
    pub shard: Option<(usize, usize)>,
    /// Confidence level of the intervals.
    pub level: f64,
    pub batch: BatchOptions,
    pub test: TestOptions,
}

/// One sample's test.
#[derive(Debug, Clone)]
pub struct SampleTest {
    pub verdicts: Vec<Verdict>,
    /// `pass`, `fail` or `undecided`, and the impact (from 1) it first failed at.
    pub verdict: &'static str,
    pub first_failed: Option<usize>,
}

/// A sampled run of the test.
#[derive(Debug, Clone)]
pub struct SampledRun {
    /// The study file, its title and model digest.
    pub study: String,
    pub title: String,
    pub model_digest: String,
    pub samples: usize,
    pub seed: u64,
    pub shard: Option<(usize, usize)>,
    pub level: f64,
    pub test: TestOptions,
    /// The random inputs and their laws.
    pub inputs: Vec<(String, String)>,
    pub first_id: u64,
    pub tests: Vec<SampleTest>,
    /// One row per sample and impact.
    pub table: Table,
}

/// A probability with its interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Share {
    pub count: u64,
    pub p: f64,
    pub ci: (f64, f64),
}

impl Share {
    fn of(count: u64, n: u64, level: f64) -> Share {
        Share {
            count,
            p: if n == 0 { f64::NAN } else { count as f64 / n as f64 },
            ci: clopper_pearson(count, n, level),
        }
    }
}

/// What a sampled run says.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub n: u64,
    /// Samples that passed every impact (conservative: undecided ones count as not passing).
    pub pass: Share,
    /// Samples that passed or are undecided (the optimistic end).
    pub pass_or_undecided: Share,
    pub undecided: u64,
    /// Per failure mode: the share of samples failing by it at some impact.
    pub modes: Vec<(Mode, Share)>,
    /// Per impact: the share of samples failed by then (at it or before), and per mode the share
    /// failing by it at that impact.
    pub failed_by_impact: Vec<Share>,
    pub modes_by_impact: Vec<Vec<(Mode, Share)>>,
}

impl SampledOptions {
    /// Checks the options against the study before anything runs, each refusal naming its
    /// option: the shard and the level ([`crate::analysis::options`]), random inputs to sample,
    /// at least one sample. [`run`] calls it first; the command line calls it before it opens an
    /// output folder.
    pub fn check(&self, study: &Study) -> Result<(), InputError> {
        options::check_shard(self.shard)?;
        options::check_level(self.level)?;
        if study.random.is_empty() {
            return Err(InputError::NoRandomInputs { file: study.file.clone() });
        }
        options::check_samples(self.samples)
    }
}

/// Runs the test on every sample of the study's random inputs (this shard's block of them).
pub fn run(study: &Study, opts: &SampledOptions, progress: &(dyn Fn(usize) + Sync)) -> Result<SampledRun> {
    opts.check(study)?;
    let fit = gear_fit(study)?;
    let design = study.design(opts.seed, opts.samples)?;
    let (first, end) = shard_range(opts.samples as u64, opts.shard);
    let ids: Vec<u64> = (first..end).collect();
    let table = CaseTable::sampled(study, design.names.clone(), design.columns(&ids), "sampled inputs")?;
    let test = opts.test;
    let sequences = sequences(study, &fit, &table, &test, &opts.batch, progress)?;
    let topo = topology(study);
    let mut tests = Vec::with_capacity(sequences.len());
    let mut rows = Rows::new(study, &topo, &table);
    let mut s = study.clone();
    for (i, seq) in sequences.iter().enumerate() {
        table.apply(&mut s, i);
        let (afters, verdicts): (Vec<Carried>, Vec<Verdict>) =
            judge_sequence(&s, &topo, seq, test.mode).into_iter().unzip();
        let (verdict, first_failed) = test_verdict(&verdicts.iter().collect::<Vec<_>>());
        for (r, out) in seq.iter().enumerate() {
            rows.push(ids[i], r, &test, &table, i, out, &verdicts[r], &afters[r], verdict, first_failed);
        }
        tests.push(SampleTest { verdicts, verdict, first_failed });
    }
    Ok(SampledRun {
        study: study.file.clone(),
        title: study.title.clone(),
        model_digest: study.model_digest(),
        samples: opts.samples,
        seed: opts.seed,
        shard: opts.shard,
        level: opts.level,
        test,
        inputs: study.random.iter().map(|r| (r.name.clone(), r.dist.describe())).collect(),
        first_id: first,
        tests,
        table: rows.table(),
    })
}

/// The test on every case of `table`: each case's impacts, in sequence (or independently).
pub fn sequences(
    study: &Study,
    fit: &crate::fit::GearFit,
    table: &CaseTable,
    test: &TestOptions,
    batch: &BatchOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Vec<CaseOutputs>>> {
    let init = || (study.clone(), SetupCache::new(study, fit));
    let make = |(s, cache): &mut (Study, SetupCache<'_>), i: usize, r: usize, end: Option<&crate::kernel::EndState>| {
        table.apply(s, i);
        let (speed_kmh, reverse) = test.impact(r);
        let prev = end.map(|e| (e, IMPACTS[r - 1].1));
        impact_setup(s, cache, speed_kmh, reverse, prev, test.mode)
    };
    evaluate_sequences(table.len(), IMPACTS.len(), init, make, batch, progress).map_err(Error::from)
}

/// The test's margin on every case of `table` (`verdict::utilisation`, the largest over its
/// impacts), and whether the case's test is decided (passed or failed; not undecided); `None`
/// where nothing in the study can fail. What `rare --rail-test` estimates P(margin >= 1) of.
pub fn utilisations(
    study: &Study,
    fit: &crate::fit::GearFit,
    table: &CaseTable,
    test: &TestOptions,
    batch: &BatchOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Option<(f64, bool)>>> {
    let seqs = sequences(study, fit, table, test, batch, progress)?;
    let topo = topology(study);
    let mut s = study.clone();
    Ok(seqs
        .iter()
        .enumerate()
        .map(|(i, seq)| {
            table.apply(&mut s, i);
            let judged = judge_sequence(&s, &topo, seq, test.mode);
            let most = judged
                .iter()
                .zip(seq)
                .filter_map(|((after, v), out)| super::verdict::utilisation(&s, &topo, out, after, v))
                .reduce(f64::max);
            let (word, _) = test_verdict(&judged.iter().map(|(_, v)| v).collect::<Vec<_>>());
            most.map(|u| (u, word != "undecided"))
        })
        .collect())
}

/// The summary of a run (or of merged shards' tests).
pub fn summary(tests: &[SampleTest], level: f64) -> Summary {
    let n = tests.len() as u64;
    let count = |f: &dyn Fn(&SampleTest) -> bool| tests.iter().filter(|t| f(t)).count() as u64;
    let pass = count(&|t| t.verdict == "pass");
    let undecided = count(&|t| t.verdict == "undecided");
    let modes =
        Mode::ALL.iter().map(|&m| (m, Share::of(count(&|t| t.verdicts.iter().any(|v| v.has(m))), n, level))).collect();
    let failed_by_impact = (0..IMPACTS.len())
        .map(|k| Share::of(count(&|t| t.first_failed.is_some_and(|f| f <= k + 1)), n, level))
        .collect();
    let modes_by_impact = (0..IMPACTS.len())
        .map(|k| Mode::ALL.iter().map(|&m| (m, Share::of(count(&|t| t.verdicts[k].has(m)), n, level))).collect())
        .collect();
    Summary {
        n,
        pass: Share::of(pass, n, level),
        pass_or_undecided: Share::of(pass + undecided, n, level),
        undecided,
        modes,
        failed_by_impact,
        modes_by_impact,
    }
}

/// The rows of the run's table, column by column.
struct Rows {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    ids: Vec<u64>,
    impact: Vec<u64>,
    status: Vec<String>,
    verdict: Vec<String>,
    test_verdict: Vec<String>,
    first_failed: Vec<u64>,
    topo: crate::model::system::Topology,
    ladings: usize,
}

impl Rows {
    fn new(study: &Study, topo: &crate::model::system::Topology, table: &CaseTable) -> Rows {
        let mut names = vec!["speed_kmh".to_string(), "reverse".to_string()];
        names.extend(table.names.iter().cloned());
        names.extend(CaseOutputs::column_names(topo));
        for m in Mode::ALL {
            names.push(format!("fail_{}", m.as_str()));
        }
        for j in 0..study.ladings.len() {
            names.push(format!("offset_after_lading_{}_m", j + 1));
            names.push(format!("reach_towards_lading_{}_m", j + 1));
            names.push(format!("reach_away_lading_{}_m", j + 1));
        }
        let columns = vec![Vec::new(); names.len()];
        Rows {
            names,
            columns,
            ids: vec![],
            impact: vec![],
            status: vec![],
            verdict: vec![],
            test_verdict: vec![],
            first_failed: vec![],
            topo: topo.clone(),
            ladings: study.ladings.len(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        id: u64,
        r: usize,
        test: &TestOptions,
        table: &CaseTable,
        i: usize,
        out: &CaseOutputs,
        v: &Verdict,
        after: &Carried,
        test_verdict: &str,
        first_failed: Option<usize>,
    ) {
        let (speed, reverse) = test.impact(r);
        let mut row = vec![speed, if reverse { 1.0 } else { 0.0 }];
        row.extend(table.columns.iter().map(|c| c[i]));
        out.each_value(&self.topo, &mut |x| row.push(x));
        row.extend(Mode::ALL.iter().map(|&m| if v.has(m) { 1.0 } else { 0.0 }));
        for j in 0..self.ladings {
            row.extend([after.offset_towards_m[j], after.reach_towards_m[j], after.reach_away_m[j]]);
        }
        for (c, x) in self.columns.iter_mut().zip(row) {
            c.push(x);
        }
        self.ids.push(id);
        self.impact.push(r as u64 + 1);
        self.status.push(out.status.as_str().into());
        self.verdict.push(v.word().into());
        self.test_verdict.push(test_verdict.into());
        self.first_failed.push(first_failed.map_or(0, |k| k as u64));
    }

    fn table(self) -> Table {
        let mut t = Table::default();
        t.push("case_id", Column::U64(self.ids));
        t.push("impact", Column::U64(self.impact));
        for (n, c) in self.names.into_iter().zip(self.columns) {
            t.push(n, Column::F64(c));
        }
        t.push("status", Column::Str(self.status));
        t.push("verdict", Column::Str(self.verdict));
        t.push("test_verdict", Column::Str(self.test_verdict));
        t.push("first_failed_impact", Column::U64(self.first_failed));
        t
    }
}
