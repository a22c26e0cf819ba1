//! The one evaluation pipeline every analysis uses: a table of cases over a study, evaluated by
//! the lockstep kernel on all cores, into per-case outputs and a column table.
//!
//! In: a study, its draft-gear fit, a [`CaseTable`] (explicit, sampled or from a Saltelli
//! design) or, where a case is not a row of parameter values (the seed paper's speeds with their
//! tested loops, the step-size study's solver settings), a function giving each case's study
//! ([`evaluate_studies`]); batch options, whose pool is the `--threads` of every command. Out:
//! [`Evaluated`]: each case's impact speed and outputs, in case order, whatever the grouping or
//! thread count; [`Evaluated::table`] makes the columns that `cases.parquet` and `eval` write
//! (inputs, every per-case output, `status`).

use crate::fit::GearFit;
use crate::io::table::outputs_table;
use crate::io::{Column, Table};
use crate::kernel::{evaluate_with, BatchOptions, Cancelled, CaseOutputs, Status};
use crate::model::system::Topology;
use crate::study::curves::KMH;
use crate::study::{topology, CaseTable, SetupCache, Study};
use rayon::prelude::*;

/// The evaluated cases of one table.
#[derive(Debug, Clone)]
pub struct Evaluated {
    /// The study's topology (the same for every case): it names the output columns.
    pub topology: Topology,
    /// Impact (closing) speed of each case (km/h).
    pub impact_speed_kmh: Vec<f64>,
    pub outputs: Vec<CaseOutputs>,
}

/// Evaluates every case of `table`. Cases are grouped by impact speed, so a group's lanes end at
/// similar times; `progress(k)` is told after each chunk of `k` cases. [`Cancelled`] when the
/// batch's cancel flag stopped it (never without one).
pub fn evaluate_table(
    study: &Study,
    fit: &GearFit,
    table: &CaseTable,
    batch: &BatchOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Evaluated, Cancelled> {
    evaluate_studies(study, fit, table.len(), |s, i| table.apply(s, i), batch, progress)
}

/// Evaluates `n` cases, `case(s, i)` setting case `i` into `s`, a copy of `study` that holds
/// `study` itself or another case (set-up is then proportional to what differs between cases:
/// the study is copied once per chunk, not per case): each case a variant of `study` in its
/// values only, not in the system's shape (whose topology names the outputs), with the
/// draft-gear fit `fit`. Grouped and reported as [`evaluate_table`].
pub fn evaluate_studies(
    study: &Study,
    fit: &GearFit,
    n: usize,
    case: impl Fn(&mut Study, usize) + Sync,
    batch: &BatchOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Evaluated, Cancelled> {
    let impact_speed_kmh: Vec<f64> = batch.install(|| {
        (0..n)
            .into_par_iter()
            .map_init(
                || study.clone(),
                |s, i| {
                    case(s, i);
                    s.closing_speed_m_s() / KMH
                },
            )
            .collect()
    });
    let init = || (study.clone(), SetupCache::new(study, fit));
    let make = |(s, cache): &mut (Study, SetupCache<'_>), i: usize| {
        case(s, i);
        cache.setup(s)
    };
    let outputs = evaluate_with(n, init, make, |i| impact_speed_kmh[i], batch, progress)?;
    Ok(Evaluated { topology: topology(study), impact_speed_kmh, outputs })
}

impl Evaluated {
    /// Whether each case ended [`Status::Ok`].
    pub fn ok(&self) -> Vec<bool> {
        self.outputs.iter().map(|o| o.status == Status::Ok).collect()
    }

    /// Cases whose status is not ok.
    pub fn not_ok(&self) -> usize {
        self.outputs.iter().filter(|o| o.status != Status::Ok).count()
    }

    /// RK4 steps taken over all cases.
    pub fn steps(&self) -> u64 {
        self.outputs.iter().map(|o| o.steps).sum()
    }

    /// Output `name` of every case (NaN where a case lacks it).
    pub fn column(&self, name: &str) -> Vec<f64> {
        let names = CaseOutputs::column_names(&self.topology);
        match names.iter().position(|n| n == name) {
            Some(c) => self
                .outputs
                .iter()
                .map(|o| {
                    let (mut k, mut x) = (0, f64::NAN);
                    o.each_value(&self.topology, &mut |v| {
                        if k == c {
                            x = v;
                        }
                        k += 1;
                    });
                    x
                })
                .collect(),
            None => vec![f64::NAN; self.outputs.len()],
        }
    }

    /// The case table: `leading` columns, the input columns of `table`, every per-case output and
    /// `status`.
    pub fn table(&self, leading: Vec<(String, Column)>, table: &CaseTable) -> Table {
        let mut t = Table::default();
        for (n, c) in leading {
            t.push(n, c);
        }
        let body = outputs_table(&self.topology, &table.names, &table.columns, &self.outputs);
        for (n, c) in body.names.into_iter().zip(body.columns) {
            t.push(n, c);
        }
        t
    }
}

/// Whether each row of a case table read back from a file has status ok.
pub fn ok_rows(cases: &Table) -> Vec<bool> {
    statuses(cases).into_iter().map(|s| s == Some(Status::Ok)).collect()
}

/// The status of each row of a case table read back from a file (`None`: not a status name;
/// empty without a `status` column).
pub fn statuses(cases: &Table) -> Vec<Option<Status>> {
    match cases.column("status") {
        Some(Column::Str(s)) => s.iter().map(|x| Status::parse(x)).collect(),
        _ => vec![],
    }
}
