//! `summary.md` of a Monte Carlo run and its pictures: exceedance curves from every case (the
//! empirical survival function) with Clopper–Pearson bands on a log probability axis, binned
//! fragility estimates with error bars under the fitted lognormal fragility and its band, the fits
//! and the pairs left out (with the reason), histograms of the sampled inputs, and the run's facts.
//! Forces are shown in kN or MN.

use super::facts::McRun;
use super::fragility::curve_with_band;
use crate::error::Result;
use crate::io::plot::{force_axis, write_svg, Panel, Series, Style};
use crate::io::write_atomic;
use std::fmt::Write;
use std::path::Path;

/// The largest |value| of a quantity or an input over the cases (for its axis unit).
fn max_abs(run: &McRun, q: &str) -> f64 {
    run.extent.max_abs(q)
}

/// Each quantity's empirical survival function (every case in the tail, a grid of 400 values in
/// the body), with its Clopper–Pearson band, on a log probability axis.
fn exceedance_panels(run: &McRun) -> Vec<Panel> {
    run.stats
        .survival
        .iter()
        .map(|(q, curve)| {
            let (factor, label) = force_axis(q, max_abs(run, q));
            let positive: Vec<_> = curve.iter().filter(|p| p.probability > 0.0).collect();
            Panel {
                title: format!("P({label} > y), every case"),
                x_label: format!("y: {label}"),
                y_label: "probability of exceedance".into(),
                series: vec![
                    Series {
                        name: "empirical survival function".into(),
                        points: positive.iter().map(|p| (p.value * factor, p.probability)).collect(),
                        style: Style::Line,
                    },
                    Series {
                        name: String::new(),
                        points: positive
                            .iter()
                            .flat_map(|p| [(p.value * factor, p.ci_low), (p.value * factor, p.ci_high)])
                            .collect(),
                        style: Style::Band,
                    },
                ],
                log_y: true,
            }
        })
        .collect()
}

/// The limits a fragility picture shows: the explicit thresholds, or the middle of the grid.
fn shown_limits(run: &McRun, q: &str, explicit: &[f64]) -> Vec<f64> {
    if !explicit.is_empty() {
        return explicit.to_vec();
    }
    let grid: Vec<f64> = run.stats.exceedance.iter().filter(|r| r.quantity == q).map(|r| r.threshold).collect();
    [grid.len() / 4, grid.len() / 2, 3 * grid.len() / 4].iter().filter_map(|&i| grid.get(i).copied()).collect()
}

/// One panel per shown (quantity, limit): the binned estimates with their Clopper–Pearson
/// intervals as error bars, and the fitted lognormal fragility with its band over them.
fn fragility_panels(run: &McRun) -> Vec<Panel> {
    let mut panels = Vec::new();
    for (q, explicit) in &run.facts.quantities {
        let (factor, label) = force_axis(q, max_abs(run, q));
        let limits = shown_limits(run, q, explicit);
        let limits = if explicit.is_empty() { limits.get(1).copied().into_iter().collect() } else { limits };
        for limit in limits {
            let bins: Vec<_> = run
                .stats
                .fragility
                .iter()
                .filter(|r| &r.quantity == q && r.threshold == limit && r.exceedance.probability.is_finite())
                .collect();
            let mid = |r: &crate::stats::FragilityRow| 0.5 * (r.speed_low_kmh + r.speed_high_kmh);
            let mut series = vec![
                Series {
                    name: "binned (0.5 km/h), Clopper-Pearson".into(),
                    points: bins.iter().map(|r| (mid(r), r.exceedance.probability)).collect(),
                    style: Style::Points,
                },
                Series {
                    name: String::new(),
                    points: bins
                        .iter()
                        .flat_map(|r| [(mid(r), r.exceedance.ci_low), (mid(r), r.exceedance.ci_high)])
                        .collect(),
                    style: Style::Intervals,
                },
            ];
            let fit = run.stats.fragility_fit.iter().find(|f| &f.quantity == q && f.threshold == limit);
            if let (Some(f), Some(first), Some(last)) = (fit, bins.first(), bins.last()) {
                let (a, b) = (first.speed_low_kmh.max(1e-3), last.speed_high_kmh);
                let grid: Vec<f64> = (0..=120).map(|i| a + (b - a) * i as f64 / 120.0).collect();
                let pts: Vec<(f64, f64, f64)> = grid.iter().map(|&v| curve_with_band(&f.fit, v)).collect();
                series.push(Series {
                    name: format!("fit: θ = {:.2} km/h, β = {:.3}", f.fit.median_kmh, f.fit.beta),
                    points: grid.iter().zip(&pts).map(|(&v, p)| (v, p.0)).collect(),
                    style: Style::Line,
                });
                series.push(Series {
                    name: String::new(),
                    points: grid.iter().zip(&pts).flat_map(|(&v, p)| [(v, p.1), (v, p.2)]).collect(),
                    style: Style::Band,
                });
            }
            panels.push(Panel {
                title: format!("P({label} > {} | speed)", fmt_value(limit * factor)),
                x_label: "impact speed (km/h)".into(),
                y_label: "probability".into(),
                series,
                log_y: false,
            });
        }
    }
    panels
}

/// A threshold for a title or table: 4 significant digits.
fn fmt_value(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{}", (v * 1e4).round() / 1e4)
    }
}

fn histogram_panels(run: &McRun) -> Vec<Panel> {
    run.facts
        .random_inputs
        .iter()
        .filter_map(|(name, desc)| {
            let (k, label) = force_axis(name, max_abs(run, name));
            let h = run.stats.histograms.iter().find(|h| &h.name == name)?;
            // Density in the axis unit: x scaled by k, density by 1/k.
            let points = h.steps().into_iter().map(|(x, f)| (x * k, f / k)).collect();
            Some(Panel {
                title: format!("{name}: {desc}"),
                x_label: label,
                y_label: "density (histogram)".into(),
                series: vec![Series { name: "sampled".into(), points, style: Style::Line }],
                log_y: false,
            })
        })
        .collect()
}

/// The fitted fragility functions of the explicit thresholds (all of them in
/// `fragility_fit.parquet`), and every (quantity, threshold) left out, with the reason.
fn write_fits(s: &mut String, run: &McRun) {
    let f = &run.facts;
    let _ = writeln!(s, "\n## Fitted fragility functions\n");
    let _ = writeln!(
        s,
        "P(quantity > threshold | v) = Φ(ln(v/θ)/β), fitted by maximum likelihood to the 0/1 outcome of every case decided at the threshold against its impact speed v (Baker 2015), the speeds rounded to the middle of their 0.01 km/h bin; {:.0} % profile-likelihood intervals. `fragility_fit.parquet` holds the fit of every quantity and threshold that identifies one ({} fits); the band in `fragility.svg` is the envelope of the curves over the two intervals. A fit is reported only when it rests on at least {} exceedances and {} cases that do not exceed, and the interval of θ lies inside the impact speeds the cases span; otherwise it is left out, with the reason, below.\n",
        100.0 * f.level,
        run.stats.fragility_fit.len(),
        crate::stats::fragility_fit::MIN_OUTCOMES,
        crate::stats::fragility_fit::MIN_OUTCOMES
    );
    let _ = writeln!(s, "| quantity | threshold | θ (km/h) | θ interval | β | β interval | exceed / cases |\n|---|---|---|---|---|---|---|");
    for r in run
        .stats
        .fragility_fit
        .iter()
        .filter(|r| f.quantities.iter().any(|(q, t)| q == &r.quantity && t.contains(&r.threshold)))
    {
        let x = &r.fit;
        let _ = writeln!(
            s,
            "| `{}` | {} | {:.3} | [{:.3}, {:.3}] | {:.3} | [{:.3}, {:.3}] | {} / {} |",
            r.quantity,
            fmt_value(r.threshold),
            x.median_kmh,
            x.median_low_kmh,
            x.median_high_kmh,
            x.beta,
            x.beta_low,
            x.beta_high,
            x.n_exceed,
            x.n
        );
    }
    if run.stats.fragility_unfitted.is_empty() {
        let _ = writeln!(s, "\nEvery quantity and threshold identifies a fragility.");
        return;
    }
    let _ = writeln!(
        s,
        "\nLeft out of `fragility_fit.parquet` ({} pairs), not identifiable from these cases:\n",
        run.stats.fragility_unfitted.len()
    );
    for u in &run.stats.fragility_unfitted {
        let _ = writeln!(s, "- `{}` > {}: {}", u.quantity, fmt_value(u.threshold), u.reason);
    }
}

/// Writes `summary.md`, `exceedance.svg`, `fragility.svg` and `inputs.svg` into `dir`.
pub fn write_summary(dir: &Path, run: &McRun) -> Result<()> {
    write_svg(&dir.join("exceedance.svg"), &exceedance_panels(run), 2)?;
    write_svg(&dir.join("fragility.svg"), &fragility_panels(run), 2)?;
    write_svg(&dir.join("inputs.svg"), &histogram_panels(run), 2)?;
    let f = &run.facts;
    let n = run.rows();
    let failed = run.stats.exceedance.first().map_or(0, |r| r.n_failed);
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
    let _ = writeln!(
        s,
        "| cases not ok | {failed} (counted in `n_failed`; a case not settled at `solver.t_end_s` still exceeds every threshold its running maximum has passed, and is `undecided` at the others; an unstable case is undecided at every threshold) |"
    );
    let fl = &run.extent.flags;
    let share = |k: u64| 100.0 * k as f64 / n.max(1) as f64;
    let _ = writeln!(
        s,
        "| cases resting on extrapolation in speed | {} of {n} ({:.2} %) (`loop_speed_extrapolated`: outside the tested loops, by `draft_gear.speed_law`) |",
        fl.loop_speed_extrapolated,
        share(fl.loop_speed_extrapolated)
    );
    let _ = writeln!(
        s,
        "| cases resting on a solid gear | {} of {n} ({:.2} %) (`gear_solid`: past the solid travel, `draft_gear.solid_stiffness_n_per_m` carried the rest) |",
        fl.gear_solid,
        share(fl.gear_solid)
    );
    for (e, k) in &fl.broken {
        let _ = writeln!(s, "| cases in which `{e}` broke | {k} of {n} ({:.2} %) |", share(*k));
    }
    let _ = writeln!(s, "| sampling | {} |", f.sampling);
    let _ = writeln!(s, "| solver | {} |", f.solver);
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
        "| quantity | threshold | exceed / decided cases | undecided | probability | {:.0} % interval | conservative (undecided as exceeding) |\n|---|---|---|---|---|---|---|",
        100.0 * f.level
    );
    for (q, explicit) in &f.quantities {
        for r in run.stats.exceedance.iter().filter(|r| &r.quantity == q) {
            if explicit.is_empty() && !shown_limits(run, q, explicit).contains(&r.threshold) {
                continue;
            }
            // No case decided at the threshold: no estimate (its interval is all of [0, 1]).
            let p = if r.n > r.undecided { format!("{:.4e}", r.probability) } else { "no estimate".into() };
            let _ = writeln!(
                s,
                "| `{q}` | {:.4} | {} / {} | {} | {p} | [{:.4e}, {:.4e}] | {:.4e} (≤ {:.4e}) |",
                r.threshold,
                r.exceed_count,
                r.n - r.undecided,
                r.undecided,
                r.ci_low,
                r.ci_high,
                r.probability_conservative,
                r.ci_high_conservative
            );
        }
    }
    let _ = writeln!(s, "\nThe probability is `exceed / (n − undecided)` over the cases decided at the threshold, with its Clopper–Pearson interval; the conservative reading counts every undecided case as an exceedance, `(exceed + undecided) / n`, with the upper end of its interval. The exceedance curves count the same way at every value.\n");
    let _ = writeln!(s, "\nQuantities without thresholds in the study or on the command line are reported on an automatic grid of 25 thresholds from 0 to the largest value seen (all of them in `exceedance.parquet`; three shown here).\n");
    let _ = writeln!(s, "![exceedance curves](exceedance.svg)\n\n## Fragility against impact speed\n");
    let _ = writeln!(s, "`fragility.parquet` holds P(quantity > limit | impact speed in a 0.5 km/h bin) with intervals, for every threshold.\n\n![fragility curves](fragility.svg)");
    write_fits(&mut s, run);
    write_atomic(&dir.join("summary.md"), s.as_bytes())
}
