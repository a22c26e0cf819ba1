//! The sensitivity run's files: `sobol.parquet`, `regression.parquet`, `sobol.svg` and
//! `report.md` with a plain-language reading of each quantity's indices. In: a finished
//! [`SensRun`]; out: one output folder, written atomically. A quantity the usable runs give no
//! estimate of has a row of NaN per parameter in both tables and "No estimate" with the reason in
//! the report; an interval the bootstrap cannot bound is NaN and "no estimate".

use super::run::{Estimate, QuantityIndices, SensRun};
use crate::error::Result;
use crate::io::plot::{write_bars, BarPanel};
use crate::io::{write_atomic, write_table, Column, Table};
use crate::stats::sobol::SobolIndex;
use std::fmt::Write;

/// Whether the quantity is one the usable runs give no estimate of.
fn no_estimate(qi: &QuantityIndices) -> bool {
    matches!(qi.estimate, Estimate::NoEstimate { .. })
}

/// `sobol.parquet`'s table: one row per quantity and parameter with indices (not for a quantity
/// that does not vary, nor an input without effect on it), and a row of NaN per parameter of a
/// quantity with no estimate.
pub fn sobol_table(run: &SensRun) -> Table {
    let mut cols: [Vec<f64>; 6] = Default::default();
    let (mut q, mut p) = (Vec::new(), Vec::new());
    for qi in &run.quantities {
        if no_estimate(qi) {
            for (name, _) in &run.parameters {
                q.push(qi.quantity.clone());
                p.push(name.clone());
                cols.iter_mut().for_each(|c| c.push(f64::NAN));
            }
            continue;
        }
        let Some(s) = &qi.sobol else { continue };
        for (i, ((name, _), ix)) in run.parameters.iter().zip(s).enumerate() {
            if !qi.has_indices(i) {
                continue;
            }
            q.push(qi.quantity.clone());
            p.push(name.clone());
            for (c, v) in cols.iter_mut().zip([ix.s1, ix.s1_low, ix.s1_high, ix.st, ix.st_low, ix.st_high]) {
                c.push(v);
            }
        }
    }
    let mut t = Table::default();
    t.push("quantity", Column::Str(q));
    t.push("parameter", Column::Str(p));
    for (name, c) in ["s1", "s1_low", "s1_high", "st", "st_low", "st_high"].into_iter().zip(cols) {
        t.push(name, Column::F64(c));
    }
    t
}

/// `regression.parquet`'s table: `quantity, parameter, src, srrc, r2, r2_rank`, with the rows of
/// [`sobol_table`] (NaN for a quantity with no estimate).
pub fn regression_table(run: &SensRun) -> Table {
    let (mut q, mut p, mut src, mut srrc, mut r2, mut r2r) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    for qi in &run.quantities {
        if no_estimate(qi) {
            for (name, _) in &run.parameters {
                q.push(qi.quantity.clone());
                p.push(name.clone());
                for c in [&mut src, &mut srrc, &mut r2, &mut r2r] {
                    c.push(f64::NAN);
                }
            }
            continue;
        }
        let Some(r) = &qi.regression else { continue };
        for (i, (name, _)) in run.parameters.iter().enumerate() {
            if !qi.has_indices(i) {
                continue;
            }
            q.push(qi.quantity.clone());
            p.push(name.clone());
            src.push(r.src[i]);
            srrc.push(r.srrc[i]);
            r2.push(r.r2);
            r2r.push(r.r2_rank);
        }
    }
    let mut t = Table::default();
    t.push("quantity", Column::Str(q));
    t.push("parameter", Column::Str(p));
    t.push("src", Column::F64(src));
    t.push("srrc", Column::F64(srrc));
    t.push("r2", Column::F64(r2));
    t.push("r2_rank", Column::F64(r2r));
    t
}

/// Writes `sobol.parquet`, `regression.parquet`, `sobol.svg` and `report.md` into the folder `tx`
/// (taken before the work), as a unit.
pub fn write_report(tx: crate::io::OutputDir, run: &SensRun) -> Result<()> {
    let dir = tx.path();
    write_table(&dir.join("sobol.parquet"), &sobol_table(run))?;
    write_table(&dir.join("regression.parquet"), &regression_table(run))?;
    write_bars(&dir.join("sobol.svg"), &sobol_panels(run))?;
    let mut s = String::new();
    design_section(&mut s, run);
    let _ = writeln!(s, "## Which inputs drive each output\n");
    for qi in &run.quantities {
        quantity_section(&mut s, run, qi);
    }
    facts_section(&mut s, run);
    write_atomic(&dir.join("report.md"), s.as_bytes())?;
    tx.commit()
}

/// `sobol.svg`'s panels: per quantity with indices, S1 and ST of each input (0 without indices).
fn sobol_panels(run: &SensRun) -> Vec<BarPanel> {
    let short: Vec<String> = run.parameters.iter().map(|(n, _)| n.clone()).collect();
    run.quantities
        .iter()
        .filter_map(|qi| {
            let s = qi.sobol.as_ref()?;
            Some(BarPanel {
                title: format!("Sobol' indices of {}", qi.quantity),
                y_label: "index".into(),
                categories: short.clone(),
                series: vec![
                    (
                        "S1".into(),
                        s.iter().enumerate().map(|(i, x)| if qi.has_indices(i) { x.s1 } else { 0.0 }).collect(),
                    ),
                    (
                        "ST".into(),
                        s.iter().enumerate().map(|(i, x)| if qi.has_indices(i) { x.st } else { 0.0 }).collect(),
                    ),
                ],
            })
        })
        .collect()
}

/// The report's title, what was varied and how, and the blocks left out.
fn design_section(s: &mut String, run: &SensRun) {
    let o = &run.options;
    // User-given text (title, file and parameter names) is escaped for Markdown.
    let md = crate::text::markdown;
    let _ = writeln!(s, "# Sensitivity report: {}\n", md(if run.title.is_empty() { &run.study } else { &run.title }));
    let _ = writeln!(s, "## What was varied, and how\n\n| parameter | distribution |\n|---|---|");
    for (n, dsc) in &run.parameters {
        let _ = writeln!(s, "| `{}` | {} |", md(n), md(dsc));
    }
    let _ = writeln!(s, "\nInputs independent. Saltelli design with a plain random base of N = {} rows: {} model runs ({} blocks of d + 2 used; {} runs not ok, their blocks left out). First-order indices S1 by the Saltelli (2010) estimator (outputs centred), total indices ST by Jansen's; {} bootstrap resamples of the blocks give the {:.0} % intervals. SRC and SRRC (rank) with their R² from the 2N independent rows.\n", o.samples, run.runs, run.blocks_used, run.failed_runs, o.bootstrap, 100.0 * o.level);
    if run.failed_runs > 0 {
        let _ = writeln!(
            s,
            "Whether a run ends ok may depend on its inputs (a case still moving at `solver.t_end_s` is a long slide), so the blocks left out need not be a random share of the design: the indices are those of the {} blocks that ran ok. Raising `solver.t_end_s` keeps them all.\n",
            run.blocks_used
        );
    }
    if run.blocks_used < run.min_blocks {
        let _ = writeln!(
            s,
            "**No estimate of any quantity**: only {} of the {} blocks ran ok, fewer than the {} ({} (d + 1), the floor of N) the indices and their bootstrap need.\n",
            run.blocks_used,
            o.samples,
            run.min_blocks,
            super::PER_INPUT
        );
    }
}

/// One quantity's section: its indices table with its notes, or why it has none.
fn quantity_section(s: &mut String, run: &SensRun, qi: &QuantityIndices) {
    let md = crate::text::markdown;
    let _ = writeln!(s, "### `{}`\n", qi.quantity);
    let sob = match (&qi.estimate, &qi.sobol) {
        (Estimate::Indices, Some(sob)) => sob,
        (Estimate::Constant { value }, _) => {
            let _ = writeln!(
                s,
                "This quantity does not vary over the design (every one of the {} runs of the {} usable blocks gave {value}), so it has no indices: no input changes it in these runs.\n",
                run.blocks_used * (run.parameters.len() + 2),
                run.blocks_used
            );
            return;
        }
        (Estimate::NoEstimate { .. }, _) | (Estimate::Indices, None) => {
            let reason =
                if let Estimate::NoEstimate { reason } = &qi.estimate { reason.as_str() } else { "no indices" };
            let _ =
                writeln!(s, "No estimate: {reason}. Its rows in `sobol.parquet` and `regression.parquet` are NaN.\n");
            return;
        }
    };
    let _ =
        writeln!(s, "| parameter | S1 | S1 interval | ST | ST interval | SRC | SRRC |\n|---|---|---|---|---|---|---|");
    let mut without = Vec::new();
    for (i, (n, _)) in run.parameters.iter().enumerate() {
        if !qi.has_indices(i) {
            without.push(format!("`{}`", md(n)));
            let _ = writeln!(s, "| `{}` | – | – | – | – | – | – |", md(n));
            continue;
        }
        let x = &sob[i];
        let (src, srrc) = qi.regression.as_ref().map_or((f64::NAN, f64::NAN), |r| (r.src[i], r.srrc[i]));
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            md(n),
            cell(x.s1),
            interval(x.s1_low, x.s1_high),
            cell(x.st),
            interval(x.st_low, x.st_high),
            cell(src),
            cell(srrc)
        );
    }
    if !without.is_empty() {
        let _ = writeln!(
            s,
            "\nNo effect: {} (every run with it changed gave exactly the output of its base run), so no indices.",
            without.join(", ")
        );
    }
    if sob.iter().enumerate().any(|(i, x)| qi.has_indices(i) && !(x.s1_low.is_finite() && x.st_low.is_finite())) {
        let _ = writeln!(
            s,
            "\nAn interval given as no estimate: too many of the bootstrap resamples miss every block in which the quantity moves for the others to bound it (NaN in `sobol.parquet`)."
        );
    }
    let _ = writeln!(s, "\n{}\n", reading(run, qi, sob));
}

/// The picture and the run's facts.
fn facts_section(s: &mut String, run: &SensRun) {
    let o = &run.options;
    let md = crate::text::markdown;
    let _ = writeln!(s, "![Sobol' indices](sobol.svg)\n\n## Run facts\n\n| fact | value |\n|---|---|");
    let _ = writeln!(
        s,
        "| study | `{}` |\n| railimpact version | {} |\n| seed | {} |\n| solver | {} |",
        md(&run.study),
        env!("CARGO_PKG_VERSION"),
        o.seed,
        run.solver
    );
    let _ = writeln!(
        s,
        "| wall time | {:.2} s |\n| throughput | {:.1} runs/s, {:.3e} case-steps/s |",
        run.wall_time_s,
        run.runs as f64 / run.wall_time_s,
        run.case_steps as f64 / run.wall_time_s
    );
}

/// A number of the indices table, or "no estimate" (NaN).
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "no estimate".into()
    }
}

/// An interval of the indices table, or "no estimate" when the bootstrap does not bound it.
fn interval(lo: f64, hi: f64) -> String {
    if lo.is_finite() && hi.is_finite() {
        format!("[{lo:.3}, {hi:.3}]")
    } else {
        "no estimate".into()
    }
}

/// A plain-language reading of one quantity's indices.
fn reading(run: &SensRun, qi: &QuantityIndices, sob: &[SobolIndex]) -> String {
    let order = qi.by_st();
    if order.is_empty() {
        // Not reached: a quantity no single input moves has no estimate (`run::indices_of`).
        return "No input changed it on its own.".into();
    }
    let name = |i: usize| crate::text::markdown(&run.parameters[i].0);
    let lead = order[0];
    // The lead is stated only when the bootstrap tells it ahead of the second at the level.
    let told = qi.lead_share.is_none_or(|share| share >= (1.0 + run.options.level) / 2.0);
    let mut t = format!(
        "{}: `{}` (ST = {:.2}, S1 = {:.2}): on its own it explains about {:.0} % of the variance of `{}`.",
        if told { "Leading driver" } else { "Largest total index" },
        name(lead),
        sob[lead].st,
        sob[lead].s1,
        100.0 * sob[lead].s1.clamp(0.0, 1.0),
        qi.quantity
    );
    if let (Some(&second), false) = (order.get(1), told) {
        let _ = write!(
            t,
            " It is not told apart from `{}` (ST = {:.2}): `{}` has the larger ST in only {:.0} % of the bootstrap resamples, fewer than the {:.1} % a lead at the {:.0} % level needs.",
            name(second),
            sob[second].st,
            name(lead),
            100.0 * qi.lead_share.unwrap_or(0.0),
            50.0 * (1.0 + run.options.level),
            100.0 * run.options.level
        );
    } else if let Some(&second) = order.get(1) {
        if sob[second].st > 0.05 {
            let _ = write!(t, " Next: `{}` (ST = {:.2}).", name(second), sob[second].st);
        }
    }
    let negligible: Vec<String> = order.iter().filter(|&&i| sob[i].st_high < 0.02).map(|&i| name(i)).collect();
    if !negligible.is_empty() {
        let _ = write!(
            t,
            " Negligible (ST below 0.02 at the interval's upper end): {}.",
            negligible.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
        );
    }
    let s1_sum: f64 = order.iter().map(|&i| sob[i].s1).sum();
    let _ = write!(t, " The first-order indices add up to {s1_sum:.2}");
    t.push_str(if s1_sum > 0.85 {
        ": the inputs act mostly additively."
    } else {
        ": interactions between inputs matter (the total indices exceed the first-order ones)."
    });
    if let Some(r) = &qi.regression {
        let _ = write!(t, " A linear fit explains R² = {:.2} of the variance (ranks: {:.2}).", r.r2, r.r2_rank);
    }
    t
}
