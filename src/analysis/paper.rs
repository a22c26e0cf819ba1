//! The seed paper's Table 1 reproduced: its three double-stack cases at 5, 6, 7 and 8 km/h, each
//! speed with the draft-gear loop tested at that speed (seed Section 4.4, Figures 6–9).
//!
//! In: `paper_case1.toml`, `paper_case2.toml`, `paper_case3.toml` from a studies folder. Out: one
//! [`PaperRow`] per case and speed; [`write_outputs`] writes them as CSV and Parquet with
//! pictures like Figures 6–8 (slip against impact speed) and Figure 9 (the fitted loops over the
//! tabulated points), the fit's residuals, and a Markdown table.
//!
//! The cases go through the one evaluation pipeline ([`evaluate_studies`]) on the scalar path,
//! the reference the lockstep path is tested against, one case per task on the pool of the
//! options given (`--threads`); each case is independent and deterministic, so the rows are the
//! same bits whatever the thread count.

use super::pipeline::evaluate_studies;
use crate::error::{InputError, Result};
use crate::fit::GearFit;
use crate::io::plot::{write_svg, Panel, Series, Style};
use crate::io::{write_atomic, write_table, Column, Table};
use crate::kernel::{BatchOptions, CaseOutputs, Kernel};
use crate::model::gear::gear_force;
use crate::study::{curves::KMH, gear_fit, load_study, Study};
use std::path::Path;

/// Impact speeds of the seed's Figures 6–8 (km/h).
pub const SPEEDS_KMH: [f64; 4] = [5.0, 6.0, 7.0, 8.0];
/// The seed's Table 1 cases.
pub const CASES: [&str; 3] = ["case1", "case2", "case3"];

/// One case at one speed.
#[derive(Debug, Clone)]
pub struct PaperRow {
    pub case: String,
    pub v_impact_kmh: f64,
    pub outputs: CaseOutputs,
}

impl PaperRow {
    /// `max |x_2 − x_1|`: the upper lading stands on the lower one in every paper case.
    pub fn slip_between_m(&self) -> f64 {
        self.outputs.slip_on_support_m[1]
    }
}

/// A paper case: its name, study and fitted draft gear.
#[derive(Debug, Clone)]
pub struct PaperCase {
    pub name: String,
    pub study: Study,
    pub fit: GearFit,
}

/// Loads the paper's case studies from `studies_dir`, checking each is a double stack.
pub fn load_cases(studies_dir: &Path) -> Result<Vec<PaperCase>> {
    CASES
        .iter()
        .map(|case| {
            let path = studies_dir.join(format!("paper_{case}.toml"));
            let mut study = load_study(&path, &[])?;
            // The seed's method, whatever the file says: the paper is RK4 at its fixed step.
            study.solver.method = crate::kernel::Method::Rk4;
            let double_stack = !study.car_by_car
                && study.ladings.len() == 2
                && study.ladings[0].support == 1
                && study.ladings[1].support == 2;
            if !double_stack {
                return Err(InputError::BadTable {
                    file: study.file.clone(),
                    reason: "a paper case must be a double stack: lading 1 on struck_car, lading 2 on lading 1".into(),
                }
                .into());
            }
            let fit = gear_fit(&study)?;
            Ok(PaperCase { name: case.to_string(), study, fit })
        })
        .collect()
}

/// A paper case at impact speed `v_kmh`, with the draft-gear loop tested at that speed.
fn at_speed(study: &Study, v_kmh: f64) -> Study {
    let mut s = study.clone();
    s.set_impact_speed_m_s(v_kmh * KMH);
    s.draft_gear.loop_speed_m_s = Some(v_kmh * KMH);
    s
}

/// Runs every case at every speed through the pipeline on the scalar path, one case per task
/// on `batch`'s pool (its kernel and chunking are the paper's own).
pub fn run(cases: &[PaperCase], batch: &BatchOptions) -> Result<Vec<PaperRow>> {
    let batch = BatchOptions { kernel: Kernel::Scalar, chunk_cases: 1, ..batch.clone() };
    let mut rows = Vec::with_capacity(cases.len() * SPEEDS_KMH.len());
    for c in cases {
        let speed = |s: &mut Study, i: usize| *s = at_speed(&c.study, SPEEDS_KMH[i]);
        let ev = evaluate_studies(&c.study, &c.fit, SPEEDS_KMH.len(), speed, &batch, &|_| {})?;
        let case_rows = SPEEDS_KMH.iter().zip(ev.outputs);
        rows.extend(case_rows.map(|(&v, outputs)| PaperRow { case: c.name.clone(), v_impact_kmh: v, outputs }));
    }
    Ok(rows)
}

/// The documented columns of `paper_cases.csv` / `.parquet`, plus status and energy residual.
pub fn table(rows: &[PaperRow]) -> Table {
    let mut t = Table::default();
    let f = |g: &dyn Fn(&PaperRow) -> f64| Column::F64(rows.iter().map(g).collect());
    t.push("case", Column::Str(rows.iter().map(|r| r.case.clone()).collect()));
    t.push("v_impact_kmh", f(&|r| r.v_impact_kmh));
    t.push("slip_lading_1_m", f(&|r| r.outputs.slip_lading_m[0]));
    t.push("slip_lading_2_m", f(&|r| r.outputs.slip_lading_m[1]));
    t.push("slip_between_m", f(&|r| r.slip_between_m()));
    t.push("max_gear_travel_m", f(&|r| r.outputs.max_gear_travel_m));
    t.push("peak_coupler_force_n", f(&|r| r.outputs.peak_coupler_force_n));
    t.push("energy_residual_j", f(&|r| r.outputs.energy_residual_j));
    t.push("status", Column::Str(rows.iter().map(|r| r.outputs.status.as_str().to_string()).collect()));
    t
}

/// A Markdown table of the rows (the README's reproduction table).
pub fn markdown(rows: &[PaperRow]) -> String {
    let mut s = String::from(
        "| case | v_impact_kmh | slip_lading_1_m | slip_lading_2_m | slip_between_m | max_gear_travel_m | peak_coupler_force_n | status |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {:.4} | {:.4} | {:.5} | {:.4} | {:.0} | {} |\n",
            r.case,
            r.v_impact_kmh,
            r.outputs.slip_lading_m[0],
            r.outputs.slip_lading_m[1],
            r.slip_between_m(),
            r.outputs.max_gear_travel_m,
            r.outputs.peak_coupler_force_n,
            r.outputs.status.as_str()
        ));
    }
    s
}

/// The fit's residuals per loop and branch.
pub fn residual_table(fit: &GearFit) -> Table {
    let r = &fit.residuals;
    let mut t = Table::default();
    t.push("impact_speed_kmh", Column::F64(r.iter().map(|b| b.impact_speed_m_s / KMH).collect()));
    t.push("branch", Column::Str(r.iter().map(|b| b.branch.to_string()).collect()));
    t.push("points", Column::U64(r.iter().map(|b| b.points as u64).collect()));
    t.push("max_abs_residual_n", Column::F64(r.iter().map(|b| b.max_abs_n).collect()));
    t.push("rms_residual_n", Column::F64(r.iter().map(|b| b.rms_n).collect()));
    t.push("loop_peak_force_n", Column::F64(r.iter().map(|b| b.loop_peak_force_n).collect()));
    t.push("max_relative_residual", Column::F64(r.iter().map(|b| b.max_relative()).collect()));
    t
}

/// Writes every output of the paper command into the folder `tx` (taken before the work), as a unit.
pub fn write_outputs(tx: crate::io::OutputDir, cases: &[PaperCase], rows: &[PaperRow]) -> Result<()> {
    let out = tx.path();
    let t = table(rows);
    write_table(&out.join("paper_cases.csv"), &t)?;
    write_table(&out.join("paper_cases.parquet"), &t)?;
    write_atomic(&out.join("paper_cases.md"), markdown(rows).as_bytes())?;
    let figures =
        [("figure6_case1.svg", "case1", "6"), ("figure7_case2.svg", "case2", "7"), ("figure8_case3.svg", "case3", "8")];
    for (file, case, fig) in figures {
        let Some(PaperCase { study, .. }) = cases.iter().find(|c| c.name == case) else {
            continue;
        };
        let mine: Vec<&PaperRow> = rows.iter().filter(|r| r.case == case).collect();
        let series = |name: &str, g: &dyn Fn(&PaperRow) -> f64| Series {
            name: name.to_string(),
            points: mine.iter().map(|r| (r.v_impact_kmh, g(r))).collect(),
            style: Style::LinePoints,
        };
        let l = &study.ladings;
        let panel = Panel {
            title: format!(
                "Figure {fig}: {case}, m1 = {} t, m2 = {} t, mu1 = {}, mu2 = {}",
                l[0].mass_kg / 1e3,
                l[1].mass_kg / 1e3,
                study.elements[0].value_of("mu").unwrap_or(0.0),
                study.elements[1].value_of("mu").unwrap_or(0.0)
            ),
            x_label: "impact speed v_L (km/h)".into(),
            y_label: "relative displacement (m)".into(),
            series: vec![
                series("1st lading to car", &|r| r.outputs.slip_lading_m[0]),
                series("2nd lading to car", &|r| r.outputs.slip_lading_m[1]),
                series("2nd lading to 1st", &|r| r.slip_between_m()),
            ],
            log_y: false,
        };
        write_svg(&out.join(file), &[panel], 1)?;
    }
    if let Some(PaperCase { study, fit, .. }) = cases.first() {
        write_table(&out.join("gear_fit_residuals.csv"), &residual_table(fit))?;
        write_svg(&out.join("figure9_gear_loops.svg"), &loop_panels(study, fit), 2)?;
    }
    tx.commit()
}

/// Figure 9: each fitted loop (lines) over its tabulated points (markers), in mm and kN.
pub fn loop_panels(study: &Study, fit: &GearFit) -> Vec<Panel> {
    let g = &study.draft_gear;
    g.loops
        .loops
        .iter()
        .map(|lp| {
            let law = fit.law(lp.impact_speed_m_s, g.solid_travel_m, g.solid_stiffness_n_per_m, g.switching_speed_m_s);
            let x_max = lp.peak_travel_m();
            let curve = |closing: f64| -> Vec<(f64, f64)> {
                (1..=200)
                    .map(|i| {
                        let x = x_max * i as f64 / 200.0;
                        (x * 1e3, gear_force(&law, x, closing) * 1e-3)
                    })
                    .collect()
            };
            let pts = |b: &[(f64, f64)]| b.iter().map(|&(x, f)| (x * 1e3, f * 1e-3)).collect();
            Panel {
                title: format!("Figure 9: v_L = {} km/h", lp.impact_speed_m_s / KMH),
                x_label: "draft gear travel (mm)".into(),
                y_label: "force (kN)".into(),
                series: vec![
                    Series { name: "loading, fitted".into(), points: curve(1.0), style: Style::Line },
                    Series { name: "unloading, fitted".into(), points: curve(-1.0), style: Style::Line },
                    Series { name: "loading, table".into(), points: pts(&lp.load), style: Style::Points },
                    Series { name: "unloading, table".into(), points: pts(&lp.unload), style: Style::Points },
                ],
                log_y: false,
            }
        })
        .collect()
}
