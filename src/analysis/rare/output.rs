//! A subset simulation run's files: `levels.parquet`, `tail.parquet`, `rare.json`, and (through
//! [`super::report`]) `report.md` and `tail.svg`.

use super::facts::{RareFacts, RareRun};
use super::report::write_report;
use crate::error::Result;
use crate::io::{write_atomic, write_table, Column, Table};

/// `levels.parquet`'s table.
pub fn levels_table(f: &RareFacts) -> Table {
    let l = &f.levels;
    let mut t = Table::default();
    t.push("level", Column::U64(l.iter().map(|r| r.level as u64).collect()));
    t.push("threshold", Column::F64(l.iter().map(|r| r.threshold).collect()));
    t.push("conditional_probability", Column::F64(l.iter().map(|r| r.conditional_probability).collect()));
    t.push("n", Column::U64(l.iter().map(|r| r.n as u64).collect()));
    t.push("acceptance_rate", Column::F64(l.iter().map(|r| r.acceptance_rate.unwrap_or(f64::NAN)).collect()));
    t.push("n_failed", Column::U64(l.iter().map(|r| r.n_failed as u64).collect()));
    t.push("n_undecided", Column::U64(l.iter().map(|r| r.n_undecided as u64).collect()));
    t.push("n_rejected_undecided", Column::U64(l.iter().map(|r| r.n_rejected_undecided as u64).collect()));
    t.push("n_chains", Column::U64(l.iter().map(|r| r.n_chains as u64).collect()));
    t.push("gamma", Column::F64(l.iter().map(|r| r.gamma).collect()));
    t.push("cov", Column::F64(l.iter().map(|r| r.cov).collect()));
    t
}

/// `tail.parquet`'s table.
pub fn tail_table(run: &RareRun) -> Table {
    let mut t = Table::default();
    let col = |f: fn(&(f64, f64, f64, f64, f64)) -> f64| Column::F64(run.tail.iter().map(f).collect());
    t.push("threshold", col(|p| p.0));
    t.push("probability", col(|p| p.1));
    t.push("cov", col(|p| p.2));
    t.push("ci_low", col(|p| p.3));
    t.push("ci_high", col(|p| p.4));
    t
}

/// Writes the run's files into the folder `tx` (taken before the work), as a unit.
pub fn write_rare(tx: crate::io::OutputDir, run: &RareRun, command: &str) -> Result<()> {
    let dir = tx.path();
    write_table(&dir.join("levels.parquet"), &levels_table(&run.facts))?;
    write_table(&dir.join("tail.parquet"), &tail_table(run))?;
    let json = serde_json::to_string_pretty(&run.facts).expect("facts serialise");
    write_atomic(&dir.join("rare.json"), json.as_bytes())?;
    write_report(dir, run, command)?;
    tx.commit()
}
