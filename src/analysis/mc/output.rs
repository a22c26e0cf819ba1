//! A run's files: the `exceedance.parquet` and `fragility.parquet` tables, and [`write_run`],
//! which puts every file of a run (`cases.parquet`, the tables, `fragility_fit.parquet`,
//! `run.json`, `summary.md` and its pictures) in a folder as a unit.

use super::facts::{McRun, RunFacts};
use super::{fragility, report};
use crate::error::Result;
use crate::io::{write_atomic, write_table, Column, Table};
use crate::stats::{ExceedanceRow, FragilityRow};

/// `exceedance.parquet`'s table.
pub fn exceedance_table(rows: &[ExceedanceRow]) -> Table {
    let mut t = Table::default();
    t.push("quantity", Column::Str(rows.iter().map(|r| r.quantity.clone()).collect()));
    t.push("threshold", Column::F64(rows.iter().map(|r| r.threshold).collect()));
    push_counts(&mut t, rows.iter());
    t
}

fn push_counts<'a>(t: &mut Table, rows: impl Iterator<Item = &'a ExceedanceRow> + Clone) {
    t.push("n", Column::U64(rows.clone().map(|r| r.n).collect()));
    t.push("n_failed", Column::U64(rows.clone().map(|r| r.n_failed).collect()));
    t.push("undecided", Column::U64(rows.clone().map(|r| r.undecided).collect()));
    t.push("exceed_count", Column::U64(rows.clone().map(|r| r.exceed_count).collect()));
    t.push("probability", Column::F64(rows.clone().map(|r| r.probability).collect()));
    t.push("ci_low", Column::F64(rows.clone().map(|r| r.ci_low).collect()));
    t.push("ci_high", Column::F64(rows.clone().map(|r| r.ci_high).collect()));
    t.push("probability_conservative", Column::F64(rows.clone().map(|r| r.probability_conservative).collect()));
    t.push("ci_high_conservative", Column::F64(rows.map(|r| r.ci_high_conservative).collect()));
}

/// `fragility.parquet`'s table.
pub fn fragility_table(rows: &[FragilityRow]) -> Table {
    let mut t = Table::default();
    t.push("quantity", Column::Str(rows.iter().map(|r| r.quantity.clone()).collect()));
    t.push("threshold", Column::F64(rows.iter().map(|r| r.threshold).collect()));
    t.push("speed_low_kmh", Column::F64(rows.iter().map(|r| r.speed_low_kmh).collect()));
    t.push("speed_high_kmh", Column::F64(rows.iter().map(|r| r.speed_high_kmh).collect()));
    push_counts(&mut t, rows.iter().map(|r| &r.exceedance));
    t
}

/// Writes a run's files into the folder `tx` (taken before the work) as a unit; `run.json`
/// records the digest of the `cases.parquet` bytes it was written with.
pub fn write_run(tx: crate::io::OutputDir, run: &McRun) -> Result<()> {
    let dir = tx.path();
    let cases_digest = run.cases.write_parquet(&dir.join("cases.parquet"))?;
    write_table(&dir.join("exceedance.parquet"), &exceedance_table(&run.stats.exceedance))?;
    write_table(&dir.join("fragility.parquet"), &fragility_table(&run.stats.fragility))?;
    write_table(&dir.join("fragility_fit.parquet"), &fragility::fit_table(&run.stats.fragility_fit))?;
    let facts = RunFacts { cases_digest, ..run.facts.clone() };
    let json = serde_json::to_string_pretty(&facts).expect("facts serialise");
    write_atomic(&dir.join("run.json"), json.as_bytes())?;
    report::write_summary(dir, run)?;
    tx.commit()
}
