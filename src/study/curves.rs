//! Draft-gear test loops read from a CSV file (travel and force per gear, one loop per tested
//! impact speed), converted to SI and validated.
//!
//! Format (`docs/gear.md`), one row per tabulated point, header required:
//! `impact_speed_kmh,branch,travel_mm,force_kn` with `branch` = `load` (gear closing) or `unload`
//! (gear opening). A file holds one loop or several, one per tested impact speed; a one-loop file
//! is a gear whose loop does not depend on speed. The rows of one loop form one block (a speed
//! that comes back after another speed's rows repeats a loop and is refused, naming both blocks'
//! rows); inside its block a loop's rows may come in any order. Each branch of each loop is sorted
//! by travel and must be non-decreasing in force, with travel >= 0, force >= 0, and at least three
//! points. A loop may not cross itself: its unloading branch must not lie above its loading branch
//! (compared at every tabulated travel of each branch within their common travel range, the other
//! branch interpolated linearly); the error names the rows on either side of the crossing. Nor
//! may a loop create energy as the model evaluates it ([`check_energy`]): the fitted branches and
//! their continuations past their last rows, up to the largest tabulated travel (the default solid
//! travel; a study's own solid travel and speed law are checked with the study).
//! Bounds keep the fit finite: speeds up to 1000 km/h, travels up to 10 000 mm, forces up to
//! 10^7 kN, at most 100 000 rows, and a loop's largest force must be > 0. A leading UTF-8
//! byte-order mark is ignored.

use crate::error::InputError;
use std::path::Path;

use crate::fit::loops::{GearLoop, GearLoops};
use crate::fit::{GearFit, LawOptions};

pub const KMH: f64 = 1.0 / 3.6;

/// Most data rows of a curve file.
pub const MAX_ROWS: usize = 100_000;
/// Largest accepted value of each column (`branch` has none).
const MAX_VALUE: [f64; 4] = [1000.0, f64::INFINITY, 10_000.0, 1e7];

/// Reads and validates a curve file.
pub fn read_curves(path: &Path) -> Result<GearLoops, InputError> {
    let file = path.display().to_string();
    let text = crate::limits::read_text(path, crate::limits::TEXT_FILE_MAX_BYTES)
        .map_err(|problem| InputError::File { file: file.clone(), problem })?;
    parse_curves(&text, &file)
}

/// The header of a curve file, its columns in order.
const COLUMNS: [&str; 4] = ["impact_speed_kmh", "branch", "travel_mm", "force_kn"];

/// Parses curve-file text; `file` names the source in errors.
pub fn parse_curves(text: &str, file: &str) -> Result<GearLoops, InputError> {
    let mut lines = crate::limits::strip_bom(text).lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    check_header(lines.next().map(|(_, header)| header), file)?;
    let mut loops = read_loops(lines, file)?;
    sort_loops(&mut loops);
    for lp in &loops {
        check_branches(lp, file)?;
    }
    for lp in &loops {
        check_shape(lp, file)?;
    }
    let loops = GearLoops { loops };
    // The loops as the model evaluates them, continuations included, up to the default solid
    // travel (the largest tabulated one); a study's own solid travel and speed law are checked
    // with the study (`kernel_setup::gear_fit`).
    let fit = GearFit::fit(&loops, file)?;
    check_energy(&loops, &fit, file, None, &LawOptions::SEED)?;
    Ok(loops)
}

fn table_err(file: &str, reason: String) -> InputError {
    InputError::BadTable { file: file.to_string(), reason }
}

/// The header line (`None`: the file has no line) must name [`COLUMNS`] in order.
fn check_header(header: Option<&str>, file: &str) -> Result<(), InputError> {
    let header = header.ok_or_else(|| table_err(file, "empty curve file".into()))?;
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    if header != COLUMNS {
        return Err(table_err(file, format!("header is `{}`, expected `{}`", header.join(","), COLUMNS.join(","))));
    }
    Ok(())
}

/// The data rows `(index from 0, text)` gathered into loops, one per speed, in the order their
/// blocks come, each branch's points (SI) and line numbers in row order.
fn read_loops<'a>(lines: impl Iterator<Item = (usize, &'a str)>, file: &str) -> Result<Vec<GearLoop>, InputError> {
    let mut loops: Vec<GearLoop> = Vec::new();
    // Per loop: the first and last line of its block.
    let mut block: Vec<(usize, usize)> = Vec::new();
    // Loop index by the bits of its speed (positive and finite, so equal bits = equal speeds).
    let mut by_speed: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    for (row, (index, line)) in lines.enumerate() {
        let line_no = index + 1;
        if row >= MAX_ROWS {
            return Err(table_err(file, format!("line {line_no}: more than {MAX_ROWS} data rows")));
        }
        let r = CurveRow::split(line, line_no, file)?;
        let speed = r.speed_kmh()? * KMH;
        let point = r.point()?;
        let next = loops.len();
        let at = *by_speed.entry(speed.to_bits()).or_insert(next);
        if at == next {
            loops.push(GearLoop { impact_speed_m_s: speed, load: vec![], unload: vec![], lines: [vec![], vec![]] });
            block.push((line_no, line_no));
        } else if at != next - 1 {
            let (first, last) = block[at];
            return Err(table_err(
                file,
                format!(
                    "line {line_no}: the loop at {} km/h repeats: its rows are lines {first}-{last}, and \
                     another loop's rows came between (one block of rows per speed)",
                    r.cells[0]
                ),
            ));
        }
        block[at].1 = line_no;
        let lp = &mut loops[at];
        let b = r.branch()?;
        [&mut lp.load, &mut lp.unload][b].push(point);
        lp.lines[b].push(line_no);
    }
    if loops.is_empty() {
        return Err(table_err(file, "no data rows".into()));
    }
    Ok(loops)
}

/// One data row of a curve file, split into its cells.
struct CurveRow<'a> {
    file: &'a str,
    line_no: usize,
    cells: Vec<&'a str>,
}

impl<'a> CurveRow<'a> {
    /// The cells of `line`, as many as [`COLUMNS`].
    fn split(line: &'a str, line_no: usize, file: &'a str) -> Result<CurveRow<'a>, InputError> {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != COLUMNS.len() {
            return Err(table_err(file, format!("line {line_no}: {} fields, expected {}", cells.len(), COLUMNS.len())));
        }
        Ok(CurveRow { file, line_no, cells })
    }

    fn err(&self, col: usize, reason: &str) -> InputError {
        InputError::BadCell {
            file: self.file.to_string(),
            line: self.line_no,
            column: COLUMNS[col].to_string(),
            value: self.cells[col].to_string(),
            reason: reason.to_string(),
        }
    }

    /// Column `col` as a finite number in `[0, MAX_VALUE[col]]`.
    fn number(&self, col: usize) -> Result<f64, InputError> {
        let v: f64 = self.cells[col].parse().map_err(|_| self.err(col, "not a number"))?;
        if !v.is_finite() {
            return Err(self.err(col, "not finite"));
        }
        if v < 0.0 {
            return Err(self.err(col, "must be >= 0"));
        }
        if v > MAX_VALUE[col] {
            return Err(self.err(col, &format!("must be <= {}", crate::text::compact(MAX_VALUE[col]))));
        }
        Ok(v)
    }

    /// The loop's impact speed (km/h), > 0.
    fn speed_kmh(&self) -> Result<f64, InputError> {
        let speed_kmh = self.number(0)?;
        if speed_kmh <= 0.0 {
            return Err(self.err(0, "must be > 0"));
        }
        Ok(speed_kmh)
    }

    /// The point (travel m, force N).
    fn point(&self) -> Result<(f64, f64), InputError> {
        Ok((self.number(2)? * 1e-3, self.number(3)? * 1e3))
    }

    /// The branch: 0 loading, 1 unloading.
    fn branch(&self) -> Result<usize, InputError> {
        match self.cells[1] {
            "load" => Ok(0),
            "unload" => Ok(1),
            _ => Err(self.err(1, "must be `load` or `unload`")),
        }
    }
}

/// Each branch sorted by travel, carrying its line numbers; then the loops by speed.
fn sort_loops(loops: &mut [GearLoop]) {
    for lp in loops.iter_mut() {
        for (b, branch) in [&mut lp.load, &mut lp.unload].into_iter().enumerate() {
            let mut order: Vec<usize> = (0..branch.len()).collect();
            order.sort_by(|&i, &j| branch[i].0.total_cmp(&branch[j].0));
            *branch = order.iter().map(|&i| branch[i]).collect();
            lp.lines[b] = order.iter().map(|&i| lp.lines[b][i]).collect();
        }
    }
    loops.sort_by(|a, b| a.impact_speed_m_s.total_cmp(&b.impact_speed_m_s));
}

/// Each branch of a sorted loop: at least three points, no travel twice, force non-decreasing.
fn check_branches(lp: &GearLoop, file: &str) -> Result<(), InputError> {
    let kmh = lp.impact_speed_m_s / KMH;
    for (b, (name, branch)) in [("load", &lp.load), ("unload", &lp.unload)].into_iter().enumerate() {
        if branch.len() < 3 {
            return Err(table_err(
                file,
                format!("loop at {kmh} km/h: branch `{name}` has {} points, at least 3 needed", branch.len()),
            ));
        }
        let lines = &lp.lines[b];
        for (i, w) in branch.windows(2).enumerate() {
            let (l0, l1) = (lines[i].min(lines[i + 1]), lines[i].max(lines[i + 1]));
            if w[1].0 == w[0].0 {
                return Err(table_err(
                    file,
                    format!(
                        "lines {l0} and {l1}: loop at {kmh} km/h: branch `{name}` has travel {} mm twice",
                        w[0].0 * 1e3
                    ),
                ));
            }
            if w[1].1 < w[0].1 {
                return Err(table_err(
                    file,
                    format!(
                        "lines {l0} and {l1}: loop at {kmh} km/h: branch `{name}` is not monotone: force \
                         falls from {} kN at {} mm to {} kN at {} mm",
                        w[0].1 * 1e-3,
                        w[0].0 * 1e3,
                        w[1].1 * 1e-3,
                        w[1].0 * 1e3
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A loop carries force somewhere and does not cross itself.
fn check_shape(lp: &GearLoop, file: &str) -> Result<(), InputError> {
    let kmh = lp.impact_speed_m_s / KMH;
    if lp.peak_force_n() <= 0.0 {
        return Err(table_err(file, format!("loop at {kmh} km/h: every force is 0")));
    }
    if let Some((x, unload, load)) = unload_above_load(lp) {
        return Err(table_err(
            file,
            format!(
                "{}: loop at {kmh} km/h crosses itself: the unloading branch lies above the loading \
                 branch at {} mm ({} kN > {} kN)",
                crossing_lines(lp, x),
                crate::text::compact(x * 1e3),
                crate::text::compact(unload * 1e-3),
                crate::text::compact(load * 1e-3)
            ),
        ));
    }
    Ok(())
}

/// Refuses loops that create energy as the model evaluates them: [`GearFit::crossing`] with the
/// solid travel `solid_travel_m` (`None`: the largest tabulated travel) and the law `options`;
/// the error names the loop (or the two loops a speed between them is made from) and the rows
/// on either side of the crossing, or the branch's last row when it lies beyond it.
pub fn check_energy(
    loops: &GearLoops,
    fit: &GearFit,
    file: &str,
    solid_travel_m: Option<f64>,
    options: &LawOptions,
) -> Result<(), InputError> {
    let Some(c) = fit.crossing(loops, solid_travel_m, options) else {
        return Ok(());
    };
    let ls = &loops.loops;
    // Five significant digits: the crossing's travel is a sampled one, not a tabulated one.
    let short = |x: f64| crate::text::compact(format!("{x:.4e}").parse().unwrap_or(x));
    let mm = |x: f64| short(x * 1e3);
    let kmh = |v: f64| short(v / KMH);
    let (lo, hi) = (&ls[c.loops.0], &ls[c.loops.1]);
    let (rows, which) = if c.loops.0 == c.loops.1 {
        let beyond = [("loading", &lo.load), ("unloading", &lo.unload)]
            .iter()
            .filter(|(_, b)| b.last().is_some_and(|p| c.travel_m > p.0))
            .map(|(name, b)| format!(", beyond the {name} branch's last row ({} mm)", mm(b[b.len() - 1].0)))
            .next()
            .unwrap_or_default();
        (crossing_lines(lo, c.travel_m), format!("loop at {} km/h{beyond}", kmh(lo.impact_speed_m_s)))
    } else {
        let block = |lp: &GearLoop| {
            let all = lp.lines[0].iter().chain(&lp.lines[1]);
            let (first, last) = (all.clone().min().copied().unwrap_or(0), all.max().copied().unwrap_or(0));
            format!("{first}-{last}")
        };
        (
            format!("lines {} and {}", block(lo), block(hi)),
            format!(
                "the fitted loop at {} km/h, between the loops at {} and {} km/h",
                kmh(c.speed_m_s),
                kmh(lo.impact_speed_m_s),
                kmh(hi.impact_speed_m_s)
            ),
        )
    };
    let solid = solid_travel_m.unwrap_or(fit.largest_travel_m);
    let solid_is = match solid_travel_m {
        Some(_) => format!("the solid travel draft_gear.solid_travel_mm = {} mm", mm(solid)),
        None => format!("the default solid travel, the largest tabulated one, {} mm", mm(solid)),
    };
    let range = if c.checked_to_m > solid * (1.0 + 1e-12) {
        format!("travels checked up to {} mm: {solid_is}, at the energy law's slowest stretch", mm(c.checked_to_m))
    } else {
        format!("travels checked up to {solid_is}")
    };
    Err(InputError::BadTable {
        file: file.to_string(),
        reason: format!(
            "{rows}: {which}: the loop creates energy: as the model evaluates it (the fitted \
             branches and their continuations), the unloading branch lies above the loading branch at \
             {} mm ({} kN > {} kN; {range})",
            mm(c.travel_m),
            short(c.unload_n * 1e-3),
            short(c.load_n * 1e-3)
        ),
    })
}

/// The file lines of the tabulated points on either side of travel `x` in both branches
/// (`lines 12-13 (load), 30-31 (unload)`): the rows between which a loop crosses itself; a travel
/// beyond a branch's last row (or before its first) names that row.
fn crossing_lines(lp: &GearLoop, x: f64) -> String {
    let around = |branch: &[(f64, f64)], lines: &[usize], name: &str| -> String {
        let i = branch.partition_point(|p| p.0 < x);
        if i < branch.len() && branch[i].0 == x {
            format!("{} ({name})", lines[i])
        } else if i == branch.len() {
            format!("{} ({name}, its last row)", lines[i - 1])
        } else if i == 0 {
            format!("{} ({name}, its first row)", lines[0])
        } else {
            let (a, b) = (lines[i - 1], lines[i]);
            format!("{}-{} ({name})", a.min(b), a.max(b))
        }
    };
    format!("lines {}, {}", around(&lp.load, &lp.lines[0], "load"), around(&lp.unload, &lp.lines[1], "unload"))
}

/// Linear interpolation of a branch sorted by travel, inside its travel range.
fn interpolate(branch: &[(f64, f64)], x: f64) -> f64 {
    let i = branch.partition_point(|p| p.0 < x);
    if i == 0 {
        return branch[0].1;
    }
    if i == branch.len() {
        return branch[i - 1].1;
    }
    let ((x0, f0), (x1, f1)) = (branch[i - 1], branch[i]);
    f0 + (f1 - f0) * (x - x0) / (x1 - x0)
}

/// The first travel (with the unloading and loading forces there) at which the unloading branch
/// lies above the loading branch, checked at the tabulated travels of both branches within their
/// common range; a relative slack of 1e-9 of the loop's peak force absorbs rounding.
fn unload_above_load(lp: &GearLoop) -> Option<(f64, f64, f64)> {
    let (load, unload) = (&lp.load, &lp.unload);
    let lo = load[0].0.max(unload[0].0);
    let hi = load[load.len() - 1].0.min(unload[unload.len() - 1].0);
    let slack = 1e-9 * lp.peak_force_n();
    let mut xs: Vec<f64> = load.iter().chain(unload).map(|p| p.0).filter(|&x| x >= lo && x <= hi).collect();
    xs.sort_by(f64::total_cmp);
    xs.into_iter().find_map(|x| {
        let (u, l) = (interpolate(unload, x), interpolate(load, x));
        (u > l + slack).then_some((x, u, l))
    })
}
