//! Draft-gear test loops read from a CSV file (travel and force per gear, one loop per tested
//! impact speed), converted to SI and validated.
//!
//! Format, one row per tabulated point, header required:
//! `impact_speed_kmh,branch,travel_mm,force_kn` with `branch` = `load` (gear closing) or `unload`
//! (gear opening). Rows may come in any order; each branch of each loop is sorted by travel and
//! must be non-decreasing in force, with travel >= 0, force >= 0, and at least three points.

use crate::error::InputError;
use std::path::Path;

pub use crate::fit::loops::{Branch, GearLoop, GearLoops};

pub const KMH: f64 = 1.0 / 3.6;

/// Reads and validates a curve file.
pub fn read_curves(path: &Path) -> Result<GearLoops, InputError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::Unreadable { file: file.clone(), reason: e.to_string() })?;
    parse_curves(&text, &file)
}

/// Parses curve-file text; `file` names the source in errors.
pub fn parse_curves(text: &str, file: &str) -> Result<GearLoops, InputError> {
    const COLUMNS: [&str; 4] = ["impact_speed_kmh", "branch", "travel_mm", "force_kn"];
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let table_err = |reason: String| InputError::BadTable { file: file.to_string(), reason };
    let (_, header) = lines.next().ok_or_else(|| table_err("empty curve file".into()))?;
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    if header != COLUMNS {
        return Err(table_err(format!("header is `{}`, expected `{}`", header.join(","), COLUMNS.join(","))));
    }
    let mut loops: Vec<GearLoop> = Vec::new();
    for (index, line) in lines {
        let line_no = index + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != COLUMNS.len() {
            return Err(table_err(format!("line {line_no}: {} fields, expected {}", cells.len(), COLUMNS.len())));
        }
        let cell_err = |col: usize, reason: &str| InputError::BadCell {
            file: file.to_string(),
            line: line_no,
            column: COLUMNS[col].to_string(),
            value: cells[col].to_string(),
            reason: reason.to_string(),
        };
        let number = |col: usize| -> Result<f64, InputError> {
            let v: f64 = cells[col].parse().map_err(|_| cell_err(col, "not a number"))?;
            if !v.is_finite() {
                return Err(cell_err(col, "not finite"));
            }
            if v < 0.0 {
                return Err(cell_err(col, "must be >= 0"));
            }
            Ok(v)
        };
        let speed_kmh = number(0)?;
        if speed_kmh <= 0.0 {
            return Err(cell_err(0, "must be > 0"));
        }
        let point = (number(2)? * 1e-3, number(3)? * 1e3);
        let speed = speed_kmh * KMH;
        let lp = match loops.iter_mut().find(|l| l.impact_speed_m_s == speed) {
            Some(lp) => lp,
            None => {
                loops.push(GearLoop { impact_speed_m_s: speed, load: vec![], unload: vec![] });
                loops.last_mut().expect("just pushed")
            }
        };
        match cells[1] {
            "load" => lp.load.push(point),
            "unload" => lp.unload.push(point),
            _ => return Err(cell_err(1, "must be `load` or `unload`")),
        }
    }
    if loops.is_empty() {
        return Err(table_err("no data rows".into()));
    }
    loops.sort_by(|a, b| a.impact_speed_m_s.total_cmp(&b.impact_speed_m_s));
    for lp in &mut loops {
        let kmh = lp.impact_speed_m_s / KMH;
        for (name, branch) in [("load", &mut lp.load), ("unload", &mut lp.unload)] {
            if branch.len() < 3 {
                return Err(table_err(format!(
                    "loop at {kmh} km/h: branch `{name}` has {} points, at least 3 needed",
                    branch.len()
                )));
            }
            branch.sort_by(|a, b| a.0.total_cmp(&b.0));
            for w in branch.windows(2) {
                if w[1].0 == w[0].0 {
                    return Err(table_err(format!(
                        "loop at {kmh} km/h: branch `{name}` has travel {} mm twice",
                        w[0].0 * 1e3
                    )));
                }
                if w[1].1 < w[0].1 {
                    return Err(table_err(format!(
                        "loop at {kmh} km/h: branch `{name}` is not monotone: force falls from \
                         {} kN at {} mm to {} kN at {} mm",
                        w[0].1 * 1e-3,
                        w[0].0 * 1e3,
                        w[1].1 * 1e-3,
                        w[1].0 * 1e3
                    )));
                }
            }
        }
    }
    Ok(GearLoops { loops })
}
