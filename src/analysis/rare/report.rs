//! `report.md` and `tail.svg` of a subset simulation run: the estimate with its interval, what crude
//! Monte Carlo would have cost, the levels, the tail curve on a log probability axis with its band
//! and the intermediate thresholds, the inputs, the design point in engineering units, the run's
//! facts and a plain reading.

use super::facts::{RareFacts, RareRun};
use crate::error::Result;
use crate::io::plot::{force_axis, write_svg, Panel, Series, Style};
use crate::io::write_atomic;
use std::fmt::Write;
use std::path::Path;

fn tail_panel(run: &RareRun) -> Panel {
    let f = &run.facts;
    let max = run.tail.iter().map(|p| p.0.abs()).fold(f.threshold.abs(), f64::max);
    let (k, label) = force_axis(&f.quantity, max);
    // At most about 800 points drawn (every k-th, and the last), so the picture stays small.
    let stride = (run.tail.len() / 800).max(1);
    let last = run.tail.len().saturating_sub(1);
    let pts: Vec<_> = run
        .tail
        .iter()
        .enumerate()
        .filter(|(i, p)| p.1 > 0.0 && (i % stride == 0 || *i == last))
        .map(|(_, p)| p)
        .collect();
    let mut p_level = 1.0;
    let levels = f
        .levels
        .iter()
        .map(|l| {
            p_level *= l.conditional_probability;
            (l.threshold * k, p_level)
        })
        .filter(|p| p.1 > 0.0)
        .collect();
    Panel {
        title: format!("P({label} > y) by subset simulation, {:.0} % band", 100.0 * f.level),
        x_label: format!("y: {label}"),
        y_label: "probability of exceedance".into(),
        series: vec![
            Series {
                name: "tail curve".into(),
                points: pts.iter().map(|p| (p.0 * k, p.1)).collect(),
                style: Style::Line,
            },
            Series {
                name: String::new(),
                points: pts.iter().flat_map(|p| [(p.0 * k, p.3), (p.0 * k, p.4)]).collect(),
                style: Style::Band,
            },
            Series { name: "level thresholds".into(), points: levels, style: Style::Points },
        ],
        log_y: true,
    }
}

/// Writes `report.md` and `tail.svg` into `dir`; `command` is the command line that made the run.
pub fn write_report(dir: &Path, run: &RareRun, command: &str) -> Result<()> {
    write_svg(&dir.join("tail.svg"), &[tail_panel(run)], 1)?;
    let f = &run.facts;
    let mut s = String::new();
    let title = if f.title.is_empty() { &f.study } else { &f.title };
    let _ = writeln!(s, "# Rare event: P({} > {}) — {title}\n", f.quantity, f.threshold);
    let _ = writeln!(s, "```sh\n{command}\n```\n");
    result_table(&mut s, f);
    let _ = writeln!(s, "## Reading\n\n{}\n", reading(run));
    let _ = writeln!(s, "![tail curve](tail.svg)\n");
    levels_table(&mut s, f);
    inputs_section(&mut s, f);
    design_point_section(&mut s, f);
    run_section(&mut s, f);
    write_atomic(&dir.join("report.md"), s.as_bytes())
}

/// The result: the estimate (of T, or of the last threshold reached), its CoV and interval, the
/// cost against crude Monte Carlo, the runs not ok and why the run stopped.
fn result_table(s: &mut String, f: &RareFacts) {
    let pct = 100.0 * f.level;
    let _ = writeln!(s, "| result | value |\n|---|---|");
    if f.probability <= 0.0 {
        let _ = writeln!(
            s,
            "| probability | no estimate (P̂ = 0: no sample above {}; see the reading) |",
            f.final_threshold
        );
    } else if f.final_threshold == f.threshold {
        let _ = writeln!(s, "| probability | {:.4e} |", f.probability);
    } else {
        // The estimate is of the last threshold reached, not of T.
        let _ = writeln!(
            s,
            "| probability | {:.4e}, of P({} > {}), not of the threshold {} (see the reading) |",
            f.probability, f.quantity, f.final_threshold, f.threshold
        );
    }
    if f.probability > 0.0 {
        let _ = writeln!(
            s,
            "| coefficient of variation | {:.3} (Au & Beck {:.3}, genealogical {:.3}; the larger is used) |",
            f.cov, f.cov_au_beck, f.cov_genealogy
        );
        let _ = writeln!(s, "| {pct:.0} % interval | [{:.4e}, {:.4e}] |", f.ci_low, f.ci_high);
    } else {
        let _ = writeln!(s, "| coefficient of variation | – (no sample above {}: P̂ = 0 has none) |", f.final_threshold);
        let _ = writeln!(
            s,
            "| {pct:.0} % interval | [0, {:.4e}] (the estimate of the level before: P({} > {}) is at most it) |",
            f.ci_high, f.quantity, f.final_threshold
        );
    }
    let _ = writeln!(s, "| model runs | {} ({} levels) |", f.model_runs, f.levels.len());
    if f.probability > 0.0 && f.crude_mc_runs_same_cov.is_finite() {
        let _ = writeln!(
            s,
            "| crude Monte Carlo runs for the same CoV | {:.3e} ((1 − P)/(P δ²)) |",
            f.crude_mc_runs_same_cov
        );
    } else {
        let _ = writeln!(s, "| crude Monte Carlo runs for the same CoV | – (no CoV to match) |");
    }
    let _ = writeln!(
        s,
        "| runs not ok | {} (a run not settled at `solver.t_end_s` whose running maximum is past a level counts in it; the others are undecided: {} level samples counted as not above their level, {} candidates rejected; a level with more than {} % of N undecided stops the run) |",
        f.n_failed,
        f.levels.iter().map(|l| l.n_undecided).sum::<usize>(),
        f.levels.iter().map(|l| l.n_rejected_undecided).sum::<usize>(),
        100.0 * f.max_undecided_share
    );
    let _ = writeln!(s, "| stop | {} |\n", f.stop);
}

/// Per level: its threshold, conditional probability, samples, chains and their statistics.
fn levels_table(s: &mut String, f: &RareFacts) {
    let _ = writeln!(s, "## Levels\n");
    let _ = writeln!(
        s,
        "| level | threshold | conditional probability | samples | chains | acceptance | γ | δ | not ok | undecided | rejected undecided |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for l in &f.levels {
        let acc = l.acceptance_rate.map_or("–".to_string(), |a| format!("{a:.3}"));
        // A level with no sample above its threshold has no δ (p_j = 0).
        let delta = if l.cov.is_finite() { format!("{:.3}", l.cov) } else { "–".to_string() };
        let _ = writeln!(
            s,
            "| {} | {:.6} | {:.4} | {} | {} | {acc} | {:.2} | {delta} | {} | {} | {} |",
            l.level,
            l.threshold,
            l.conditional_probability,
            l.n,
            l.n_chains,
            l.gamma,
            l.n_failed,
            l.n_undecided,
            l.n_rejected_undecided
        );
    }
}

/// The random inputs and their correlations.
fn inputs_section(s: &mut String, f: &RareFacts) {
    let _ = writeln!(s, "\n## Inputs\n\n| parameter | distribution |\n|---|---|");
    for (n, d) in &f.inputs {
        let _ = writeln!(s, "| `{n}` | {d} |");
    }
    for (a, b, r) in &f.correlations {
        let _ = writeln!(s, "\nRank (Spearman) correlation {r} between `{a}` and `{b}` (Gaussian copula).");
    }
}

/// The design point, or that there is none.
fn design_point_section(s: &mut String, f: &RareFacts) {
    let _ = writeln!(s, "\n## Design point\n");
    match (&f.design_point, f.design_point_quantity) {
        (Some(dp), Some(y)) => {
            let r = dp.iter().map(|d| d.u * d.u).sum::<f64>().sqrt();
            let _ = writeln!(
                s,
                "The most likely failing inputs: of all samples above {} the one with the largest standard-normal density (|u| = {r:.3}; {} = {y:.6} there).\n",
                f.threshold, f.quantity
            );
            let _ = writeln!(s, "| parameter | value | unit | u (standard normal) |\n|---|---|---|---|");
            for d in dp {
                let _ = writeln!(s, "| `{}` | {:.6} | {} | {:.3} |", d.name, d.value, d.unit, d.u);
            }
        }
        _ => {
            let _ = writeln!(s, "No sample exceeded {}: there is no design point.", f.threshold);
        }
    }
}

/// The run's facts.
fn run_section(s: &mut String, f: &RareFacts) {
    let _ = writeln!(s, "\n## Run\n\n| fact | value |\n|---|---|");
    let _ = writeln!(s, "| study | `{}` |", f.study);
    let _ = writeln!(s, "| railimpact version | {} |", f.version);
    let _ = writeln!(s, "| method | {} |", f.method);
    let _ = writeln!(s, "| seed | {} |", f.seed);
    let _ = writeln!(s, "| samples per level N, p0, most levels | {}, {}, {} |", f.per_level, f.p0, f.max_levels);
    let _ = writeln!(s, "| solver, t_end | {}, {} s |", f.solver, f.t_end_s);
    let _ = writeln!(s, "| wall time | {:.2} s |", f.wall_time_s);
    let _ = writeln!(
        s,
        "| throughput | {:.1} runs/s, {:.3e} case-steps/s |",
        f.model_runs as f64 / f.wall_time_s,
        f.case_steps as f64 / f.wall_time_s
    );
}

/// A plain-language reading of the result: only what the samples support (no probability of T
/// when the levels did not reach it, no estimate from no sample above it).
fn reading(run: &RareRun) -> String {
    let f = &run.facts;
    if f.probability <= 0.0 {
        let bound = if f.levels.len() > 1 && f.ci_high < 1.0 {
            format!(
                "The samples bound it from above by the estimate of the level before, P ≤ {:.3e} (itself an estimate).",
                f.ci_high
            )
        } else {
            "Level 0 is the only level, so the samples bound it by nothing below 1.".into()
        };
        return format!(
            "No estimate of P({} > {}): no sample exceeded {} ({}), so P̂ = 0, which says only that the event is too rare for these samples to reach, not that it cannot happen. {bound} A quantity that saturates below the threshold stops here; one that does not may be reached with more samples per level (--per-level) or more levels (--max-levels).",
            f.quantity, f.threshold, f.final_threshold, f.stop
        );
    }
    if !f.target_reached {
        return format!(
            "The run stopped before reaching {} ({}): P̂ = {:.3e} estimates P({} > {:.6}), the last threshold reached, which bounds the probability asked for from above; P({} > {}) itself has no estimate here ({:.0} % interval of the bound [{:.3e}, {:.3e}]).",
            f.threshold,
            f.stop,
            f.probability,
            f.quantity,
            f.final_threshold,
            f.quantity,
            f.threshold,
            100.0 * f.level,
            f.ci_low,
            f.ci_high
        );
    }
    let per = 1.0 / f.probability;
    let ratio = f.crude_mc_runs_same_cov / f.model_runs as f64;
    let cost = if ratio >= 1.0 {
        format!("{ratio:.0} times as many")
    } else {
        format!("{ratio:.2} times as many: crude Monte Carlo is the cheaper method at this probability")
    };
    let mut s = format!(
        "In about one coupling in {per:.3e}, `{}` exceeds {} (P = {:.3e}, {:.0} % interval [{:.3e}, {:.3e}]). Subset simulation used {} model runs; crude Monte Carlo would need about {:.2e} runs for the same CoV {:.2}, {cost}.",
        f.quantity,
        f.threshold,
        f.probability,
        100.0 * f.level,
        f.ci_low,
        f.ci_high,
        f.model_runs,
        f.crude_mc_runs_same_cov,
        f.cov,
    );
    if let Some(dp) = &f.design_point {
        let lead = dp.iter().max_by(|a, b| a.u.abs().total_cmp(&b.u.abs()));
        if let Some(d) = lead {
            let _ = write!(
                s,
                " The input furthest out at the design point is `{}`: {:.4} {} (u = {:.2} in standard-normal space).",
                d.name, d.value, d.unit, d.u
            );
        }
    }
    s
}
