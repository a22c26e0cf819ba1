//! The draft gear checked against itself and against its library: the speed law's fit, each
//! tested loop left out and predicted from the others, and the couplings of the rail impact test.
//!
//! In: a study (its cars, ladings, solver and curve file) and further curve files of the library.
//! Out: [`LooRow`]s (each loop of the study's curve file left out, the case simulated at that loop's
//! speed with the loops left, by the nearest-loop rule and by the energy law, against the case with
//! every loop) and [`ImpactRow`]s (each curve file at the test speeds, by each rule), written by
//! [`write_outputs`] as CSV and a Markdown report (`results/gears/`).

use crate::error::Result;
use crate::fit::{GearFit, GearLoops, SpeedRule};
use crate::io::{write_atomic, write_table, Column, Table};
use crate::kernel::{simulate, CaseOutputs};
use crate::study::{curves::KMH, gear_fit, setup, Study};
use rayon::prelude::*;
use std::fmt::Write as _;

/// The speeds of MIL-STD-810 Method 526's rail impact test, 6 and 8 mph (km/h).
pub const TEST_SPEEDS_KMH: [f64; 2] = [9.7, 12.9];

/// The three figures compared: one gear's largest travel, the peak coupler force and the lower
/// lading's slip to the car.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    pub travel_m: f64,
    pub force_n: f64,
    pub slip_m: f64,
}

impl Figures {
    fn of(o: &CaseOutputs) -> Figures {
        Figures { travel_m: o.max_gear_travel_m, force_n: o.peak_coupler_force_n, slip_m: o.slip_lading_m[0] }
    }

    /// Relative errors against `reference`.
    pub fn errors(&self, reference: &Figures) -> Figures {
        let rel = |a: f64, b: f64| (a - b) / b;
        Figures {
            travel_m: rel(self.travel_m, reference.travel_m),
            force_n: rel(self.force_n, reference.force_n),
            slip_m: rel(self.slip_m, reference.slip_m),
        }
    }
}

/// One loop left out and predicted by one rule.
#[derive(Debug, Clone)]
pub struct LooRow {
    pub left_out_kmh: f64,
    pub rule: SpeedRule,
    /// Extrapolated (the loop left out lay outside the others) or interpolated.
    pub extrapolated: bool,
    pub predicted: Figures,
    pub reference: Figures,
}

/// `study` with the loops `loops`, its rule `rule`, struck at `speed_kmh` with that speed's loop.
fn variant(study: &Study, loops: GearLoops, rule: SpeedRule, speed_kmh: f64) -> Study {
    let mut s = study.clone();
    s.draft_gear.loops = loops;
    s.draft_gear.law.rule = rule;
    s.set_impact_speed_m_s(speed_kmh * KMH);
    s.draft_gear.loop_speed_m_s = Some(speed_kmh * KMH);
    s
}

fn run(study: &Study) -> Result<(CaseOutputs, GearFit)> {
    let fit = gear_fit(study)?;
    Ok((simulate(&setup(study, &fit)), fit))
}

/// Each loop of `study`'s curve file left out (files of two loops or more): the case at its speed
/// by each rule with the loops left, against the case with every loop.
pub fn leave_one_out(study: &Study) -> Result<Vec<LooRow>> {
    let all = &study.draft_gear.loops.loops;
    if all.len() < 2 {
        return Ok(vec![]);
    }
    let jobs: Vec<(usize, Option<SpeedRule>)> = (0..all.len())
        .flat_map(|i| [None, Some(SpeedRule::Nearest), Some(SpeedRule::Energy)].map(|r| (i, r)))
        .collect();
    let outs: Vec<(CaseOutputs, bool)> = jobs
        .par_iter()
        .map(|&(i, rule)| {
            let kmh = all[i].impact_speed_m_s / KMH;
            let loops = match rule {
                None => study.draft_gear.loops.clone(),
                Some(_) => GearLoops {
                    loops: all.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, l)| l.clone()).collect(),
                },
            };
            let s = variant(study, loops, rule.unwrap_or(SpeedRule::Nearest), kmh);
            let (o, fit) = run(&s)?;
            Ok((o, fit.extrapolated(kmh * KMH)))
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for i in 0..all.len() {
        let (reference, _) = &outs[3 * i];
        for k in 1..3 {
            let (o, extrapolated) = &outs[3 * i + k];
            rows.push(LooRow {
                left_out_kmh: all[i].impact_speed_m_s / KMH,
                rule: jobs[3 * i + k].1.unwrap_or(SpeedRule::Nearest),
                extrapolated: *extrapolated,
                predicted: Figures::of(o),
                reference: Figures::of(reference),
            });
        }
    }
    Ok(rows)
}

/// One curve file at one test speed by one rule.
#[derive(Debug, Clone)]
pub struct ImpactRow {
    pub entry: String,
    pub speed_kmh: f64,
    pub rule: SpeedRule,
    pub figures: Figures,
    pub gear_solid: bool,
    pub extrapolated: bool,
    pub ok: bool,
}

/// Every curve file of `entries` (name, loops) in `study` at each test speed, by each rule.
pub fn test_speed_impacts(study: &Study, entries: &[(String, GearLoops)]) -> Result<Vec<ImpactRow>> {
    let jobs: Vec<(usize, f64, SpeedRule)> = (0..entries.len())
        .flat_map(|e| {
            TEST_SPEEDS_KMH.iter().flat_map(move |&v| [SpeedRule::Nearest, SpeedRule::Energy].map(|r| (e, v, r)))
        })
        .collect();
    jobs.par_iter()
        .map(|&(e, v, rule)| {
            let s = variant(study, entries[e].1.clone(), rule, v);
            let (o, _) = run(&s)?;
            Ok(ImpactRow {
                entry: entries[e].0.clone(),
                speed_kmh: v,
                rule,
                figures: Figures::of(&o),
                gear_solid: o.gear_solid,
                extrapolated: o.loop_speed_extrapolated,
                ok: o.status.as_str() == "ok",
            })
        })
        .collect()
}

fn pct(x: f64) -> String {
    format!("{:+.1} %", 100.0 * x)
}

/// The leave-one-out rows as a table.
pub fn loo_table(rows: &[LooRow]) -> Table {
    let mut t = Table::default();
    let f = |g: &dyn Fn(&LooRow) -> f64| Column::F64(rows.iter().map(g).collect());
    t.push("left_out_kmh", f(&|r| r.left_out_kmh));
    t.push("rule", Column::Str(rows.iter().map(|r| r.rule.as_str().to_string()).collect()));
    t.push("extrapolated", Column::Str(rows.iter().map(|r| r.extrapolated.to_string()).collect()));
    t.push("max_gear_travel_m", f(&|r| r.predicted.travel_m));
    t.push("peak_coupler_force_n", f(&|r| r.predicted.force_n));
    t.push("slip_lading_1_m", f(&|r| r.predicted.slip_m));
    t.push("reference_max_gear_travel_m", f(&|r| r.reference.travel_m));
    t.push("reference_peak_coupler_force_n", f(&|r| r.reference.force_n));
    t.push("reference_slip_lading_1_m", f(&|r| r.reference.slip_m));
    t
}

/// The report: the speed law's fit, the leave-one-out table, the test-speed impacts.
pub fn markdown(study: &Study, fit: &GearFit, loo: &[LooRow], impacts: &[ImpactRow]) -> String {
    let mut s = String::new();
    let g = &study.draft_gear;
    let _ = writeln!(s, "# Draft gear: speed law, leave-one-out, test speeds\n");
    let _ = writeln!(
        s,
        "Study `{}`, curve file `{}`, solver {}, solid stiffness {:e} N/m past {} mm.\n",
        study.file,
        g.curves_path.display(),
        study.solver.describe(),
        g.solid_stiffness_n_per_m,
        g.solid_travel_m.unwrap_or(fit.largest_travel_m) * 1e3
    );
    match &fit.speed_law {
        None => {
            let _ = writeln!(s, "One loop: a speed-independent gear; no speed law, no case extrapolated in speed.\n");
        }
        Some(sl) => {
            let _ = writeln!(s, "## Speed law (energy per stroke)\n");
            let _ = writeln!(s, "Outside the tested speeds the nearest loop V_e is stretched: travel by (V/V_e)^a, force by (V/V_e)^(2 − a), so the loading work per stroke grows as V² (`docs/gear.md`).\n");
            let _ = writeln!(s, "| parameter | value | standard error |\n|---|---|---|");
            let _ = writeln!(
                s,
                "| travel exponent a (fitted, ln x_m = c + a ln V) | {:.4} | {:.4} |",
                sl.travel_exponent, sl.travel_exponent_se
            );
            let _ = writeln!(s, "| energy exponent (assumed) | 2 | — |");
            let _ = writeln!(
                s,
                "| energy exponent fitted freely (check, unused) | {:.4} | {:.4} |\n",
                sl.work_exponent_fitted, sl.work_exponent_se
            );
            let _ = writeln!(s, "| loop (km/h) | tested travel (mm) | fitted (mm) | residual | loading work (kJ) | free fit (kJ) | residual |\n|---|---|---|---|---|---|---|");
            for r in &sl.residuals {
                let _ = writeln!(
                    s,
                    "| {} | {:.2} | {:.2} | {} | {:.2} | {:.2} | {} |",
                    r.impact_speed_m_s / KMH,
                    r.travel_m * 1e3,
                    r.travel_fitted_m * 1e3,
                    pct(r.travel_fitted_m / r.travel_m - 1.0),
                    r.work_j * 1e-3,
                    r.work_fitted_j * 1e-3,
                    pct(r.work_fitted_j / r.work_j - 1.0)
                );
            }
            let _ = writeln!(s, "\nInside the tested speeds the law is the fitted surface (largest residual {:.4} % of a loop's peak force).\n", 100.0 * fit.worst_relative_residual());
        }
    }
    if !loo.is_empty() {
        let _ = writeln!(s, "## Leave one loop out\n");
        let _ = writeln!(s, "Each loop left out; the study's case at that loop's speed with the loops left (by the nearest-loop rule and by the energy law), against the case with every loop. Errors relative to that reference.\n");
        let _ = writeln!(s, "| left out (km/h) | where | rule | travel (mm) | error | peak force (kN) | error | slip lading 1 (m) | error |\n|---|---|---|---|---|---|---|---|---|");
        for r in loo {
            let e = r.predicted.errors(&r.reference);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.1} (ref {:.1}) | {} | {:.0} (ref {:.0}) | {} | {:.4} (ref {:.4}) | {} |",
                r.left_out_kmh,
                if r.extrapolated { "outside" } else { "inside" },
                r.rule.as_str(),
                r.predicted.travel_m * 1e3,
                r.reference.travel_m * 1e3,
                pct(e.travel_m),
                r.predicted.force_n * 1e-3,
                r.reference.force_n * 1e-3,
                pct(e.force_n),
                r.predicted.slip_m,
                r.reference.slip_m,
                pct(e.slip_m)
            );
        }
        s.push('\n');
    }
    if !impacts.is_empty() {
        let _ = writeln!(s, "## The rail impact test's speeds\n");
        let _ = writeln!(s, "| curve file | speed (km/h) | rule | travel (mm) | peak force (kN) | slip lading 1 (m) | gear solid | extrapolated | status ok |\n|---|---|---|---|---|---|---|---|---|");
        for r in impacts {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.1} | {:.0} | {:.4} | {} | {} | {} |",
                r.entry,
                r.speed_kmh,
                r.rule.as_str(),
                r.figures.travel_m * 1e3,
                r.figures.force_n * 1e-3,
                r.figures.slip_m,
                r.gear_solid,
                r.extrapolated,
                r.ok
            );
        }
    }
    s
}

/// Writes `gears.md`, `leave_one_out.csv` and `test_speeds.csv` into the folder `tx` (taken
/// before the work), as a unit.
pub fn write_outputs(tx: crate::io::OutputDir, report: &str, loo: &[LooRow], impacts: &[ImpactRow]) -> Result<()> {
    let dir = tx.path();
    write_atomic(&dir.join("gears.md"), report.as_bytes())?;
    write_table(&dir.join("leave_one_out.csv"), &loo_table(loo))?;
    let mut t = Table::default();
    let f = |g: &dyn Fn(&ImpactRow) -> f64| Column::F64(impacts.iter().map(g).collect());
    t.push("entry", Column::Str(impacts.iter().map(|r| r.entry.clone()).collect()));
    t.push("impact_speed_kmh", f(&|r| r.speed_kmh));
    t.push("rule", Column::Str(impacts.iter().map(|r| r.rule.as_str().to_string()).collect()));
    t.push("max_gear_travel_m", f(&|r| r.figures.travel_m));
    t.push("peak_coupler_force_n", f(&|r| r.figures.force_n));
    t.push("slip_lading_1_m", f(&|r| r.figures.slip_m));
    t.push("gear_solid", Column::Str(impacts.iter().map(|r| r.gear_solid.to_string()).collect()));
    t.push("loop_speed_extrapolated", Column::Str(impacts.iter().map(|r| r.extrapolated.to_string()).collect()));
    write_table(&dir.join("test_speeds.csv"), &t)?;
    tx.commit()
}
