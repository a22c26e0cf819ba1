//! `summary.md` of a Monte Carlo run and its pictures: exceedance curves with their confidence
//! bands, fragility curves against impact speed, histograms of the sampled inputs, and the run's
//! facts.

use super::mc::McRun;
use crate::error::Result;
use crate::io::plot::{write_svg, Panel, Series, Style};
use crate::io::write_atomic;
use std::fmt::Write;
use std::path::Path;

fn exceedance_panels(run: &McRun) -> Vec<Panel> {
    run.facts
        .quantities
        .iter()
        .map(|(q, _)| {
            let rows: Vec<_> =
                run.exceedance.iter().filter(|r| &r.quantity == q && r.probability.is_finite()).collect();
            let s = |name: &str, f: &dyn Fn(&crate::stats::ExceedanceRow) -> f64| Series {
                name: name.into(),
                points: rows.iter().map(|r| (r.threshold, f(r))).collect(),
                style: if name == "P(exceed)" { Style::LinePoints } else { Style::Line },
            };
            Panel {
                title: format!("P({q} > threshold)"),
                x_label: q.clone(),
                y_label: "probability".into(),
                series: vec![
                    s("P(exceed)", &|r| r.probability),
                    s(&format!("{:.0} % CI low", 100.0 * run.facts.level), &|r| r.ci_low),
                    s(&format!("{:.0} % CI high", 100.0 * run.facts.level), &|r| r.ci_high),
                ],
            }
        })
        .collect()
}

/// The limits a fragility picture shows: the explicit thresholds, or three points of the grid.
fn shown_limits(run: &McRun, q: &str, explicit: &[f64]) -> Vec<f64> {
    if !explicit.is_empty() {
        return explicit.to_vec();
    }
    let grid: Vec<f64> = run.exceedance.iter().filter(|r| r.quantity == q).map(|r| r.threshold).collect();
    [grid.len() / 4, grid.len() / 2, 3 * grid.len() / 4].iter().filter_map(|&i| grid.get(i).copied()).collect()
}

fn fragility_panels(run: &McRun) -> Vec<Panel> {
    run.facts
        .quantities
        .iter()
        .map(|(q, explicit)| {
            let series = shown_limits(run, q, explicit)
                .into_iter()
                .map(|limit| Series {
                    name: format!("> {limit:.4}"),
                    points: run
                        .fragility
                        .iter()
                        .filter(|r| &r.quantity == q && r.threshold == limit && r.exceedance.probability.is_finite())
                        .map(|r| (0.5 * (r.speed_low_kmh + r.speed_high_kmh), r.exceedance.probability))
                        .collect(),
                    style: Style::LinePoints,
                })
                .collect();
            Panel {
                title: format!("fragility: P({q} > limit | speed)"),
                x_label: "impact speed (km/h)".into(),
                y_label: "probability".into(),
                series,
            }
        })
        .collect()
}

fn histogram_panels(run: &McRun) -> Vec<Panel> {
    run.facts
        .random_inputs
        .iter()
        .filter_map(|(name, desc)| {
            let v = run.cases.f64_column(name)?;
            let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            let bins = 24;
            let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
            let mut counts = vec![0u64; bins];
            for x in &v {
                counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
            }
            let mut points = Vec::new();
            for (i, c) in counts.iter().enumerate() {
                let f = *c as f64 / (v.len() as f64 * width);
                points.push((lo + i as f64 * width, f));
                points.push((lo + (i + 1) as f64 * width, f));
            }
            Some(Panel {
                title: format!("{name}: {desc}"),
                x_label: name.clone(),
                y_label: "density (histogram)".into(),
                series: vec![Series { name: "sampled".into(), points, style: Style::Line }],
            })
        })
        .collect()
}

/// Writes `summary.md`, `exceedance.svg`, `fragility.svg` and `inputs.svg` into `dir`.
pub fn write_summary(dir: &Path, run: &McRun) -> Result<()> {
    write_svg(&dir.join("exceedance.svg"), &exceedance_panels(run), 2)?;
    write_svg(&dir.join("fragility.svg"), &fragility_panels(run), 2)?;
    write_svg(&dir.join("inputs.svg"), &histogram_panels(run), 2)?;
    let f = &run.facts;
    let n = run.cases.rows();
    let failed = run.exceedance.first().map_or(0, |r| r.n_failed);
    let mut s = String::new();
    // User-given text (title, file and parameter names) is escaped for Markdown.
    let md = crate::text::markdown;
    let _ = writeln!(s, "# Monte Carlo run: {}\n", md(if f.title.is_empty() { &f.study } else { &f.title }));
    let _ = writeln!(s, "| fact | value |\n|---|---|");
    let _ = writeln!(s, "| study | `{}` |", md(&f.study));
    let _ = writeln!(s, "| railimpact version | {} |", f.version);
    let _ = writeln!(s, "| seed | {} |", f.seed);
    let _ = writeln!(
        s,
        "| cases | {n} (of --samples {}; case ids {}..{}){} |",
        f.samples,
        f.case_range.0,
        f.case_range.1,
        f.shard.map_or(String::new(), |(k, m)| format!(", shard {k}/{m}"))
    );
    let _ = writeln!(s, "| cases not ok | {failed} (counted in `n_failed`, excluded from the probabilities) |");
    let fl = &run.flags;
    let _ = writeln!(
        s,
        "| cases outside the tested loops | {} (`loop_speed_extrapolated`: the nearest tested loop was used) |",
        fl.loop_speed_extrapolated
    );
    let _ = writeln!(s, "| cases with a gear closed solid | {} (`gear_solid`: past the solid travel) |", fl.gear_solid);
    for (e, k) in &fl.broken {
        let _ =
            writeln!(s, "| cases in which `{e}` broke | {k} of {n} ({:.2} %) |", 100.0 * *k as f64 / n.max(1) as f64);
    }
    let _ = writeln!(s, "| sampling | {} |", f.sampling);
    let _ = writeln!(s, "| RK4 step h | {} s |", f.step_s);
    let _ = writeln!(s, "| friction switching speed v0 | {} m/s |", f.friction_switching_speed_m_s);
    let _ = writeln!(s, "| confidence level | {} (Clopper–Pearson) |", f.level);
    if let Some(c) = f.target_cov {
        let _ = writeln!(s, "| target coefficient of variation | {c} |");
    }
    let _ = writeln!(s, "| wall time | {:.2} s |", f.wall_time_s);
    let _ = writeln!(
        s,
        "| throughput | {:.1} cases/s, {:.3e} case-steps/s |\n",
        n as f64 / f.wall_time_s,
        f.case_steps as f64 / f.wall_time_s
    );
    let _ = writeln!(s, "## Random inputs\n\n| parameter | distribution |\n|---|---|");
    for (name, d) in &f.random_inputs {
        let _ = writeln!(s, "| `{}` | {} |", md(name), md(d));
    }
    for (a, b, r) in &f.correlations {
        let _ = writeln!(s, "\nRank (Spearman) correlation {r} between `{}` and `{}` (Gaussian copula).", md(a), md(b));
    }
    let _ = writeln!(s, "\n![sampled inputs](inputs.svg)\n");
    let _ = writeln!(s, "## Exceedance probabilities\n");
    let _ = writeln!(
        s,
        "| quantity | threshold | exceed / ok cases | probability | {:.0} % interval |\n|---|---|---|---|---|",
        100.0 * f.level
    );
    for (q, explicit) in &f.quantities {
        for r in run.exceedance.iter().filter(|r| &r.quantity == q) {
            if explicit.is_empty() && !shown_limits(run, q, explicit).contains(&r.threshold) {
                continue;
            }
            let _ = writeln!(
                s,
                "| `{q}` | {:.4} | {} / {} | {:.4e} | [{:.4e}, {:.4e}] |",
                r.threshold,
                r.exceed_count,
                r.n - r.n_failed,
                r.probability,
                r.ci_low,
                r.ci_high
            );
        }
    }
    let _ = writeln!(s, "\nQuantities without thresholds in the study or on the command line are reported on an automatic grid of 25 thresholds from 0 to the largest value seen (all of them in `exceedance.parquet`; three shown here).\n");
    let _ = writeln!(s, "![exceedance curves](exceedance.svg)\n\n## Fragility against impact speed\n");
    let _ = writeln!(s, "`fragility.parquet` holds P(quantity > limit | impact speed in a 0.5 km/h bin) with intervals, for every threshold.\n\n![fragility curves](fragility.svg)");
    write_atomic(&dir.join("summary.md"), s.as_bytes())
}
