//! Comparing the Monte Carlo runs of several securement methods side by side.
//!
//! In: the output folders of `railimpact run` (one per method, same quantity of interest). Out:
//! `comparison.md` (per method: the exceedance probability of the quantity at each of its
//! thresholds with its Clopper–Pearson interval, the cases not ok and on extrapolation, the
//! peak restraint force of each lashing or blocking over the ok cases, and how often each
//! breakable lashing broke), `comparison.svg` (per method the exceedance curve of the quantity,
//! its empirical survival function `P(X > x)` from every case, as a step line with its pointwise
//! Clopper–Pearson band on a log probability axis, the thresholds as vertical lines, the legend
//! below the chart), `comparison.parquet` (the probability rows) and `curves.parquet` (the
//! curves' points). A run's case table is read a row group at a time; only the quantity's values
//! (for the curve) and its peak restraint forces over the ok cases (for their quantiles) are held.

use super::mc::extent::Extent;
use super::mc::tally::{SURVIVAL_GRID, TOP};
use super::mc::{exceedance_table, Flags, RunFacts};
use super::pipeline::{ok_rows, statuses};
use super::undecided::bound;
use crate::error::{Error, InputError, Result};
use crate::io::plot::{write_curves, Curve, CurvesPanel};
use crate::io::table::{read_parquet, ParquetGroups};
use crate::io::{write_atomic, write_table, Column, Table};
use crate::stats::{survival_from_counts, Bound, ExceedanceRow, SurvivalPoint};
use std::fmt::Write;
use std::path::Path;

/// What the pairing check ([`super::pairing`]) found, for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Pairing {
    pub paired: bool,
    /// What was checked and found equal (paired), or what differs (not paired).
    pub notes: Vec<String>,
    /// Random inputs some runs have and others not: the securement's own.
    pub own_inputs: Vec<String>,
}

/// One method's run as the comparison reads it.
#[derive(Debug, Clone)]
pub struct Method {
    pub dir: String,
    /// The folder, resolved (to tell one run given twice).
    pub canonical: std::path::PathBuf,
    /// Its `run.json`.
    pub facts: RunFacts,
    /// Digests of the `impact_speed_kmh` column and of each random input's column, case by case
    /// ([`super::pairing`]).
    pub column_digests: Vec<(String, String)>,
    pub title: String,
    pub cases: usize,
    pub not_ok: usize,
    pub flags: Flags,
    /// The exceedance rows of the quantity.
    pub rows: Vec<ExceedanceRow>,
    /// Per `peak_force_<NAME>_n` column: name, median, 99th percentile and largest value (N).
    pub peak_forces: Vec<(String, f64, f64, f64)>,
    /// The quantity's empirical survival function ([`exceedance_curve`]), at the run's level.
    pub curve: Vec<SurvivalPoint>,
}

/// Runs with at most this many cases holding a value get a point at every distinct value; larger
/// ones a grid of [`SURVIVAL_GRID`] values in the body and the [`TOP`] largest values exactly (as a
/// run's own exceedance picture).
pub const EVERY_CASE_UP_TO: usize = 2000;

/// The empirical survival function `P(X > x)` of one run's quantity, counted as its exceedance
/// rows count ([`crate::stats::decide`]): `n` cases, `values` those with an exact value or a lower
/// bound (`true`: a lower bound, the running maximum of a case not settled), `n_exact` the cases
/// with an exact value that is not NaN. At each x the probability is over the cases decided at x
/// (exact values, and lower bounds past x, which count above it), the others undecided at x
/// (lower bounds not past it, unknown values), with its Clopper–Pearson interval at `level`.
/// Points: every distinct value up to [`EVERY_CASE_UP_TO`] values, else a grid of
/// [`SURVIVAL_GRID`] values from the smallest to the largest and the [`TOP`] largest values; and
/// each of `thresholds`, so that the curve passes through the exceedance rows. Every point's count
/// is exact.
pub fn exceedance_curve(
    n: u64,
    n_exact: u64,
    values: &[(f64, bool)],
    thresholds: &[f64],
    level: f64,
) -> Vec<SurvivalPoint> {
    let mut all: Vec<f64> = values.iter().map(|v| v.0).filter(|v| !v.is_nan()).collect();
    let mut lower: Vec<f64> = values.iter().filter(|v| v.1 && !v.0.is_nan()).map(|v| v.0).collect();
    all.sort_by(f64::total_cmp);
    lower.sort_by(f64::total_cmp);
    let above = |sorted: &[f64], x: f64| (sorted.len() - sorted.partition_point(|&v| v <= x)) as u64;
    let finite: Vec<f64> = all.iter().copied().filter(|v| v.is_finite()).collect();
    let mut grid_at: Vec<f64> = thresholds.to_vec();
    let mut top: Vec<(f64, bool)> = values.iter().copied().filter(|v| !v.0.is_nan()).collect();
    if top.len() > EVERY_CASE_UP_TO {
        if let (Some(&lo), Some(&hi)) = (finite.first(), finite.last()) {
            let g = SURVIVAL_GRID;
            grid_at.extend((0..g).map(|k| lo + (hi - lo) * k as f64 / (g - 1) as f64));
        }
        top.sort_by(|a, b| b.0.total_cmp(&a.0));
        top.truncate(TOP);
    }
    let grid: Vec<(f64, u64, u64)> = grid_at.iter().map(|&x| (x, above(&all, x), above(&lower, x))).collect();
    survival_from_counts(n, n_exact, &grid, &top, level)
}

/// A step line's `(x, P)` vertices and its band's `(x, low, high)` vertices ([`steps`]).
pub type Steps = (Vec<(f64, f64)>, Vec<(f64, f64, f64)>);

/// The survival points as a step function for drawing: the line's `(x, P)` vertices and the band's
/// `(x, low, high)` vertices. `P(X > x)` holds from one point to the next; the line starts at 1 at
/// the first point (every decided case lies at or above it) and stops at the last point with
/// `P > 0` continued to the next point (the largest value, where `P = 0`, which a log axis cannot
/// show). Points without an estimate (no case decided) are left out.
pub fn steps(points: &[SurvivalPoint]) -> Steps {
    let pts: Vec<&SurvivalPoint> = points.iter().filter(|p| p.probability.is_finite()).collect();
    let (mut line, mut band) = (Vec::new(), Vec::new());
    let Some(first) = pts.first() else { return (line, band) };
    // A vertex equal to the one before (a point where the curve does not step) is left out.
    fn push<T: PartialEq + Copy>(v: &mut Vec<T>, x: T) {
        if v.last() != Some(&x) {
            v.push(x);
        }
    }
    line.push((first.value, 1.0));
    for w in pts.windows(2) {
        let (p, next) = (w[0], w[1]);
        if p.probability <= 0.0 {
            break;
        }
        for x in [p.value, next.value] {
            push(&mut line, (x, p.probability));
            push(&mut band, (x, p.ci_low, p.ci_high));
        }
    }
    (line, band)
}

fn column<'a>(t: &'a Table, name: &str, dir: &Path) -> Result<&'a Column> {
    t.column(name).ok_or_else(|| {
        Error::from(InputError::BadTable { file: dir.display().to_string(), reason: format!("no column `{name}`") })
    })
}

/// Reads the run in `dir`, for `quantity`.
pub fn read_method(dir: &Path, quantity: &str) -> Result<Method> {
    let facts = read_facts(dir)?;
    let rows = read_rows(dir, quantity)?;
    let cases = read_cases(dir, quantity, &facts)?;
    let thresholds: Vec<f64> = rows.iter().map(|r| r.threshold).collect();
    let curve = exceedance_curve(cases.extent.n, cases.n_exact, &cases.values, &thresholds, facts.level);
    Ok(Method {
        dir: dir.display().to_string(),
        canonical: std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()),
        column_digests: cases.column_digests,
        title: facts.title.clone(),
        facts,
        cases: cases.extent.n as usize,
        not_ok: cases.extent.n_failed as usize,
        flags: cases.extent.flags,
        rows,
        peak_forces: cases.peak_forces,
        curve,
    })
}

/// The run's `run.json`.
fn read_facts(dir: &Path) -> Result<RunFacts> {
    let json = dir.join("run.json");
    let text = crate::limits::read_text(&json, crate::limits::TEXT_FILE_MAX_BYTES)
        .map_err(|problem| InputError::File { file: json.display().to_string(), problem })?;
    Ok(serde_json::from_str(&text)
        .map_err(|e| InputError::BadTable { file: json.display().to_string(), reason: e.to_string() })?)
}

/// The exceedance rows of `quantity` in the run's `exceedance.parquet` (at least one).
fn read_rows(dir: &Path, quantity: &str) -> Result<Vec<ExceedanceRow>> {
    let exc = read_parquet(&dir.join("exceedance.parquet"))?;
    let f = |name: &str| exc.f64_column(name);
    let (
        Column::Str(q),
        Some(th),
        Some(k),
        Some(n),
        Some(nf),
        Some(und),
        Some(p),
        Some(lo),
        Some(hi),
        Some(pc),
        Some(hc),
    ) = (
        column(&exc, "quantity", dir)?,
        f("threshold"),
        f("exceed_count"),
        f("n"),
        f("n_failed"),
        f("undecided"),
        f("probability"),
        f("ci_low"),
        f("ci_high"),
        f("probability_conservative"),
        f("ci_high_conservative"),
    )
    else {
        return Err(InputError::BadTable {
            file: dir.display().to_string(),
            reason: "exceedance.parquet lacks its columns (a run of an older version: run it again)".into(),
        }
        .into());
    };
    let rows: Vec<_> = (0..q.len())
        .filter(|&i| q[i] == quantity)
        .map(|i| ExceedanceRow {
            quantity: quantity.to_string(),
            threshold: th[i],
            n: n[i] as u64,
            n_failed: nf[i] as u64,
            undecided: und[i] as u64,
            exceed_count: k[i] as u64,
            probability: p[i],
            ci_low: lo[i],
            ci_high: hi[i],
            probability_conservative: pc[i],
            ci_high_conservative: hc[i],
        })
        .collect();
    if rows.is_empty() {
        return Err(InputError::BadArgument {
            arg: format!("--quantity {quantity}"),
            reason: format!("{} has no exceedance rows for it", dir.display()),
        }
        .into());
    }
    Ok(rows)
}

/// What the comparison keeps of a run's case table.
struct CasesRead {
    /// Cases, those not ok and the flag counts, as a run's first pass counts them.
    extent: Extent,
    /// The quantity's exact values and lower bounds (`true`), and the exact values not NaN.
    values: Vec<(f64, bool)>,
    n_exact: u64,
    /// Per `peak_force_<NAME>_n` column: name, median, 99th percentile and largest (N).
    peak_forces: Vec<(String, f64, f64, f64)>,
    /// Digests of the paired columns ([`Method::column_digests`]).
    column_digests: Vec<(String, String)>,
}

/// The run's `cases.parquet` a row group at a time: only the quantity's values, the ok cases'
/// peak forces and the paired columns' digests are kept.
fn read_cases(dir: &Path, quantity: &str, facts: &RunFacts) -> Result<CasesRead> {
    let groups = ParquetGroups::open(&dir.join("cases.parquet"), u64::MAX)?;
    let template = groups.template();
    if template.column(quantity).is_none() {
        return Err(InputError::BadTable {
            file: dir.join("cases.parquet").display().to_string(),
            reason: format!("no column `{quantity}`"),
        }
        .into());
    }
    let names: Vec<String> = template.names.into_iter().filter(|n| n.starts_with("peak_force_")).collect();
    let (mut values, mut n_exact) = (Vec::new(), 0u64);
    let mut ok_forces: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut extent = Extent::new(&[], &[]);
    let paired_columns: Vec<String> = std::iter::once("impact_speed_kmh".to_string())
        .chain(facts.random_inputs.iter().map(|(n, _)| n.clone()))
        .collect();
    let mut digests = vec![crate::digest::Fnv::new(); paired_columns.len()];
    groups.for_each(|t| {
        extent.add(&t);
        for (name, h) in paired_columns.iter().zip(&mut digests) {
            for v in t.f64_column(name).unwrap_or_default() {
                h.update(&v.to_bits().to_le_bytes());
            }
        }
        let ok = ok_rows(&t);
        let x = t.f64_column(quantity).unwrap_or_default();
        for (&v, s) in x.iter().zip(statuses(&t)) {
            match bound(s, quantity) {
                Bound::Exact => {
                    n_exact += !v.is_nan() as u64;
                    values.push((v, false));
                }
                Bound::AtLeast => values.push((v, true)),
                Bound::Unknown => {}
            }
        }
        for (name, v) in names.iter().zip(&mut ok_forces) {
            let values = t.f64_column(name).unwrap_or_default();
            v.extend(values.into_iter().zip(&ok).filter(|(_, o)| **o).map(|(x, _)| x));
        }
        Ok(())
    })?;
    Ok(CasesRead {
        extent,
        values,
        n_exact,
        peak_forces: peak_force_quantiles(&names, ok_forces),
        column_digests: paired_columns.into_iter().zip(digests.iter().map(|h| h.hex())).collect(),
    })
}

/// Per `peak_force_<NAME>_n` column: the element's name, the median, 99th percentile and largest
/// of its values over the ok cases (N; NaN without one).
fn peak_force_quantiles(names: &[String], ok_forces: Vec<Vec<f64>>) -> Vec<(String, f64, f64, f64)> {
    names
        .iter()
        .zip(ok_forces)
        .map(|(name, mut v)| {
            v.sort_by(f64::total_cmp);
            let at = |p: f64| v.get(((v.len().max(1) - 1) as f64 * p).round() as usize).copied().unwrap_or(f64::NAN);
            let element = name.trim_start_matches("peak_force_").trim_end_matches("_n").to_string();
            (element, at(0.5), at(0.99), v.last().copied().unwrap_or(f64::NAN))
        })
        .collect()
}

/// Writes `comparison.md`, `comparison.svg` and `comparison.parquet` into the folder `tx` (taken
/// before the work), as a unit.
pub fn write_comparison(
    tx: crate::io::OutputDir,
    methods: &[Method],
    quantity: &str,
    command: &str,
    pairing: &Pairing,
) -> Result<()> {
    let out = tx.path();
    let mut s = String::new();
    pairing_header(&mut s, quantity, command, pairing);
    let limits: Vec<f64> = methods[0].rows.iter().map(|r| r.threshold).collect();
    // Each run's intervals are at its own confidence level (`run --level`).
    let level = methods[0].facts.level;
    let one_level = methods.iter().all(|m| m.facts.level == level);
    probability_table(&mut s, methods, &limits, quantity, one_level);
    static_beside_dynamic(&mut s, methods, &limits, quantity);
    restraint_table(&mut s, methods);
    extrapolation_table(&mut s, methods);
    picture_note(&mut s, methods, quantity, one_level);
    write_atomic(&out.join("comparison.md"), s.as_bytes())?;
    write_curves(&out.join("comparison.svg"), &curves_panel(methods, quantity, &limits, one_level))?;
    write_table(&out.join("comparison.parquet"), &comparison_table(methods))?;
    write_table(&out.join("curves.parquet"), &curves_table(methods, quantity))?;
    tx.commit()
}

/// The report's title, its command, and whether the runs are paired (and the inputs that are
/// some methods' own).
fn pairing_header(s: &mut String, quantity: &str, command: &str, pairing: &Pairing) {
    let _ = writeln!(s, "# Securement methods compared: P({quantity} > limit)\n");
    let _ = writeln!(s, "From `{command}`.\n");
    if pairing.paired {
        let _ = writeln!(s, "Paired comparison: {}.", pairing.notes.join("; "));
    } else {
        let _ = writeln!(
            s,
            "**Not a paired comparison** (`--unpaired`): {}. Differences between the methods mix with differences of the sampled couplings.",
            pairing.notes.join("; ")
        );
    }
    if !pairing.own_inputs.is_empty() {
        let names: Vec<String> = pairing.own_inputs.iter().map(|n| format!("`{n}`")).collect();
        let _ = writeln!(s, "Random inputs of some methods only (the securement's own): {}.", names.join(", "));
    }
    s.push('\n');
}

/// Per method its cases and, at each of the first run's limits, the exceedance probability with
/// its interval and counts; then the runs' levels when they differ.
fn probability_table(s: &mut String, methods: &[Method], limits: &[f64], quantity: &str, one_level: bool) {
    let unit = unit_of(quantity);
    let level = methods[0].facts.level;
    let band = if one_level { format!("{:.0} % interval", 100.0 * level) } else { "interval".to_string() };
    let _ = write!(s, "| method | cases (not ok) |");
    for l in limits {
        let _ = write!(s, " P(> {l}{unit}) [{band}] |");
    }
    let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(limits.len()));
    for m in methods {
        let _ = write!(s, "| {} | {} ({}) |", m.title, m.cases, m.not_ok);
        for l in limits {
            match m.rows.iter().find(|r| r.threshold == *l) {
                Some(r) => {
                    let decided = r.n - r.undecided;
                    let p = if decided > 0 { format!("{:.4}", r.probability) } else { "no estimate".into() };
                    let _ = write!(
                        s,
                        " {p} [{:.4}, {:.4}] ({}/{decided}{}) |",
                        r.ci_low,
                        r.ci_high,
                        r.exceed_count,
                        if r.undecided > 0 { format!(", {} undecided", r.undecided) } else { String::new() }
                    );
                }
                None => s.push_str(" – |"),
            }
        }
        s.push('\n');
    }
    if !one_level {
        let levels: Vec<String> =
            methods.iter().map(|m| format!("{} {:.0} %", m.title, 100.0 * m.facts.level)).collect();
        let _ = writeln!(
            s,
            "\nThe runs' intervals are at different confidence levels (`run --level`): {}.",
            levels.join(", ")
        );
    }
}

/// Per method and restraint: its peak force's median, 99th percentile and largest over the ok
/// cases, and how often it broke.
fn restraint_table(s: &mut String, methods: &[Method]) {
    let _ = writeln!(s, "\n## Restraint forces and breaks (ok cases)\n");
    let _ = writeln!(
        s,
        "| method | element | median peak force | 99th percentile | largest | broke in |\n|---|---|---|---|---|---|"
    );
    for m in methods {
        for (e, med, p99, max) in &m.peak_forces {
            let broke = m.flags.broken.iter().find(|(b, _)| b == e).map_or("–".to_string(), |(_, k)| {
                format!("{k} of {} cases ({:.2} %)", m.cases, 100.0 * *k as f64 / m.cases.max(1) as f64)
            });
            // No ok case: no force to state.
            let kn = |v: f64| if v.is_finite() { format!("{:.0} kN", v / 1e3) } else { "–".to_string() };
            let _ = writeln!(s, "| {} | `{e}` | {} | {} | {} | {broke} |", m.title, kn(*med), kn(*p99), kn(*max));
        }
    }
}

/// Per method the cases outside the tested loops and with a gear closed solid.
fn extrapolation_table(s: &mut String, methods: &[Method]) {
    let _ = writeln!(
        s,
        "\n## Extrapolation\n\n| method | cases | extrapolated in speed | gear closed solid |\n|---|---|---|---|"
    );
    for m in methods {
        let share = |k: u64| 100.0 * k as f64 / m.cases.max(1) as f64;
        let (x, g) = (m.flags.loop_speed_extrapolated, m.flags.gear_solid);
        let _ = writeln!(s, "| {} | {} | {x} ({:.2} %) | {g} ({:.2} %) |", m.title, m.cases, share(x), share(g));
    }
    let _ = writeln!(s, "\nCases outside the tested loops rest on the study's rule for them (`draft_gear.speed_law`: the nearest tested loop, or the energy law); cases with a gear closed solid rest on the solid stiffness.");
}

/// `comparison.parquet`: every method's exceedance rows, led by the method's title and folder.
fn comparison_table(methods: &[Method]) -> Table {
    let rows: Vec<ExceedanceRow> = methods.iter().flat_map(|m| m.rows.iter().cloned()).collect();
    let mut t = exceedance_table(&rows);
    let label = |f: &dyn Fn(&Method) -> String| methods.iter().flat_map(|m| m.rows.iter().map(move |_| f(m))).collect();
    t.names.insert(0, "method".into());
    t.columns.insert(0, Column::Str(label(&|m| m.title.clone())));
    t.names.insert(1, "run".into());
    t.columns.insert(1, Column::Str(label(&|m| m.dir.clone())));
    t
}

/// The lower end of the picture's probability axis, `1 / (2N)` with `N` the most cases of any run
/// (`1 / N` is the smallest probability above 0 such a run can show: its step is drawn above the
/// axis, not on it), and `N`.
fn axis_floor(methods: &[Method]) -> (f64, usize) {
    let most = methods.iter().map(|m| m.cases).max().unwrap_or(0).max(1);
    (0.5 / most as f64, most)
}

/// The picture: each method's exceedance curve as a step line with its band, the limits as
/// vertical lines, the legend below the chart.
fn curves_panel(methods: &[Method], quantity: &str, limits: &[f64], one_level: bool) -> CurvesPanel {
    let max_abs = methods
        .iter()
        .flat_map(|m| m.curve.iter().map(|p| p.value))
        .chain(limits.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0, |m: f64, v| m.max(v.abs()));
    let (k, label) = crate::io::plot::force_axis(quantity, max_abs);
    let level = methods[0].facts.level;
    let (floor, most) = axis_floor(methods);
    let at = if one_level { format!("{:.0} %", 100.0 * level) } else { "each run's level".to_string() };
    let curves = methods
        .iter()
        .map(|m| {
            let (line, band) = steps(&m.curve);
            Curve {
                name: m.title.clone(),
                line: line.into_iter().map(|(x, p)| (x * k, p)).collect(),
                band: band.into_iter().map(|(x, lo, hi)| (x * k, lo, hi)).collect(),
            }
        })
        .collect();
    // A force is shown in kN or MN (`force_axis`), anything else in its own unit.
    let unit = if label.ends_with("(kN)") {
        " kN"
    } else if label.ends_with("(MN)") {
        " MN"
    } else {
        unit_of(quantity)
    };
    let shown: Vec<String> = limits.iter().map(|l| format!("{}{unit}", l * k)).collect();
    CurvesPanel {
        title: format!("P({label} > x) per method, every case"),
        x_label: format!("x: {label}"),
        y_label: "probability of exceedance per coupling".into(),
        curves,
        verticals: limits.iter().map(|l| l * k).collect(),
        y_floor: floor,
        notes: vec![
            format!(
                "shaded: pointwise Clopper-Pearson band ({at}); vertical lines: the limits ({})",
                shown.join(", ")
            ),
            format!(
                "each curve stops at its largest value (P = 0 there); probability axis from 1/{} to 1 (1/(2N), N = {most} cases)",
                2 * most
            ),
        ],
    }
}

/// `curves.parquet`: the points of each method's curve (the exact counts the picture is drawn
/// from).
fn curves_table(methods: &[Method], quantity: &str) -> Table {
    let points = || methods.iter().flat_map(|m| m.curve.iter().map(move |p| (m, p)));
    let mut t = Table::default();
    t.push("method", Column::Str(points().map(|(m, _)| m.title.clone()).collect()));
    t.push("run", Column::Str(points().map(|(m, _)| m.dir.clone()).collect()));
    t.push("quantity", Column::Str(points().map(|_| quantity.to_string()).collect()));
    t.push("value", Column::F64(points().map(|(_, p)| p.value).collect()));
    t.push("n", Column::U64(points().map(|(m, _)| m.cases as u64).collect()));
    t.push("undecided", Column::U64(points().map(|(_, p)| p.undecided).collect()));
    t.push("exceed_count", Column::U64(points().map(|(_, p)| p.exceed_count).collect()));
    t.push("probability", Column::F64(points().map(|(_, p)| p.probability).collect()));
    t.push("ci_low", Column::F64(points().map(|(_, p)| p.ci_low).collect()));
    t.push("ci_high", Column::F64(points().map(|(_, p)| p.ci_high).collect()));
    t
}

/// The paragraph on `comparison.svg`, and the picture.
fn picture_note(s: &mut String, methods: &[Method], quantity: &str, one_level: bool) {
    let (_, most) = axis_floor(methods);
    let level = if one_level { format!("{:.0} %", 100.0 * methods[0].facts.level) } else { "each run's".to_string() };
    let _ = writeln!(
        s,
        "\nThe picture shows, per method, the empirical survival function P(`{quantity}` > x) over x from the run's `cases.parquet` (a step line through its exact value at every distinct value of a run of up to {EVERY_CASE_UP_TO} cases with a value, else at {SURVIVAL_GRID} values evenly over its range and at each of its {TOP} largest values, and at each limit, where it equals the table's probability), with its pointwise {level} Clopper–Pearson interval shaded (pointwise: each x's interval at that level, not a band for the whole curve at once), on a log probability axis from 1/(2N) to 1 (N = {most}, the most cases of any run; 1/N is the smallest probability above 0 a run of N cases can show): band ends below 1/(2N) are drawn at it, and each curve stops at its largest value, past which P = 0. The limits are the thin dark vertical lines; the legend is below the chart. Cases not ok enter each curve as they enter the table: the running maximum of a case not settled at `t_end` is a lower bound, counted above every x it has passed and undecided beyond; any other value of a case not ok (an unstable case, or a quantity that is not a running maximum) is undecided at every x; P(X > x) is over the cases decided at x, the undecided ones left out of it. `curves.parquet` holds the curves' points with their counts.\n\n![comparison](comparison.svg)"
    );
}

/// The loading rules' static verdict (from each run's `run.json`) beside the probability of a
/// damaging shift at the smallest limit.
fn static_beside_dynamic(s: &mut String, methods: &[Method], limits: &[f64], quantity: &str) {
    let Some(&limit) = limits.first() else {
        return;
    };
    let unit = unit_of(quantity);
    let event = if quantity.starts_with("slip") {
        format!("a shift past {limit}{unit}")
    } else {
        format!("`{quantity}` above {limit}{unit}")
    };
    let _ = writeln!(
        s,
        "\n## Static rule against dynamic probability\n\nThe loading rules' static check (EN 12195-1's longitudinal balance `f_mu mu N + sum R >= f_s m a` towards either end of the car, with its friction share and safety factor, each restraint counted by its capacity and a blocking without a strength as holding: `docs/rail-test.md`; UIC 1 g for ordinary, 4 g for hump or fly shunting), at the nominal values, 'yes' where it holds both ways, beside the probability of {event} in the couplings simulated here.\n\n| method | holds at 1 g | holds at 4 g | P(> {limit}{unit}) |\n|---|---|---|---|"
    );
    for m in methods {
        let verdict = |g: f64| {
            let v: Vec<bool> = m.facts.static_check.iter().filter(|(_, a, _)| *a == g).map(|(_, _, h)| *h).collect();
            match (v.is_empty(), v.iter().all(|h| *h)) {
                (true, _) => "–",
                (false, true) => "yes",
                (false, false) => "no",
            }
        };
        let p = m.rows.iter().find(|r| r.threshold == limit).map_or("–".to_string(), |r| {
            if r.n > r.undecided {
                format!("{:.4}", r.probability)
            } else {
                "no estimate".to_string()
            }
        });
        let _ = writeln!(s, "| {} | {} | {} | {p} |", m.title, verdict(1.0), verdict(4.0));
    }
}

/// The unit of a per-case output from its name's suffix (`slip_lading_1_m`: " m"), with its
/// leading space; empty for a name without one.
fn unit_of(quantity: &str) -> &'static str {
    const UNITS: [(&str, &str); 5] = [("_m_s2", " m/s²"), ("_kmh", " km/h"), ("_m", " m"), ("_n", " N"), ("_j", " J")];
    UNITS.iter().find(|(suffix, _)| quantity.ends_with(suffix)).map_or("", |(_, u)| u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::clopper_pearson;

    #[test]
    fn exceedance_curve_of_a_tiny_sample_and_its_steps() {
        // Values 1, 2, 3, 4, every one exact; the limit 2.5.
        let values: Vec<(f64, bool)> = [1.0, 2.0, 3.0, 4.0].iter().map(|&v| (v, false)).collect();
        let c = exceedance_curve(4, 4, &values, &[2.5], 0.95);
        let got: Vec<(f64, u64, f64)> = c.iter().map(|p| (p.value, p.exceed_count, p.probability)).collect();
        assert_eq!(got, [(1.0, 3, 0.75), (2.0, 2, 0.5), (2.5, 2, 0.5), (3.0, 1, 0.25), (4.0, 0, 0.0)]);
        // P(X > 2.5) = 2/4 with the exact binomial interval for 2 of 4 at 95 %: [0.0676, 0.9324].
        let at = c[2];
        assert_eq!((at.ci_low, at.ci_high), clopper_pearson(2, 4, 0.95));
        assert!((at.ci_low - 0.067586).abs() < 1e-5 && (at.ci_high - 0.932414).abs() < 1e-5, "{at:?}");
        // The step line: 1 before the smallest value, each probability held to the next value,
        // stopped at the largest value (P = 0 there); the band steps with it.
        let (line, band) = steps(&c);
        let expected =
            [(1.0, 1.0), (1.0, 0.75), (2.0, 0.75), (2.0, 0.5), (2.5, 0.5), (3.0, 0.5), (3.0, 0.25), (4.0, 0.25)];
        assert_eq!(line, expected);
        let (lo, hi) = clopper_pearson(1, 4, 0.95);
        assert_eq!(band.last(), Some(&(4.0, lo, hi)));
        assert_eq!(band.len(), line.len() - 1);
    }

    #[test]
    fn exceedance_curve_counts_lower_bounds_and_undecided_cases_as_the_table() {
        // Exact 1 and 2, a lower bound 3 (a case not settled), one unknown value: n = 4.
        let c = exceedance_curve(4, 2, &[(1.0, false), (2.0, false), (3.0, true)], &[2.5], 0.95);
        let at = c.iter().find(|p| p.value == 2.5).unwrap();
        // Above 2.5: the bound 3 (past it); decided: the two exact values and the bound.
        assert_eq!((at.exceed_count, at.undecided), (1, 1));
        assert!((at.probability - 1.0 / 3.0).abs() < 1e-15);
        let row = &crate::stats::exceedance_rows(
            "slip_lading_1_m",
            &[2.5],
            &[1.0, 2.0, 3.0, f64::NAN],
            &[Bound::Exact, Bound::Exact, Bound::AtLeast, Bound::Unknown],
            0.95,
        )[0];
        assert_eq!((at.exceed_count, at.undecided, at.probability), (row.exceed_count, row.undecided, row.probability));
        // A large run: a grid and the largest values, still exact at the limit.
        let values: Vec<(f64, bool)> = (0..5000).map(|i| (i as f64 / 5000.0, false)).collect();
        let c = exceedance_curve(5000, 5000, &values, &[0.3], 0.95);
        assert!(c.len() <= SURVIVAL_GRID + TOP + 1, "{}", c.len());
        let at = c.iter().find(|p| p.value == 0.3).unwrap();
        assert_eq!(at.exceed_count, values.iter().filter(|v| v.0 > 0.3).count() as u64);
    }
}
