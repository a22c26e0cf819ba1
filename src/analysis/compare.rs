//! Comparing the Monte Carlo runs of several securement methods side by side.
//!
//! In: the output folders of `railimpact run` (one per method, same quantity of interest). Out:
//! `comparison.md` (per method: the exceedance probability of the quantity at each of its
//! thresholds with its Clopper–Pearson interval, the cases not ok and on extrapolation, the
//! peak restraint force of each lashing or blocking over the ok cases, and how often each
//! breakable lashing broke), `comparison.svg` (the probabilities with their intervals against
//! the threshold, one line per method) and `comparison.parquet` (the probability rows).
//! A run's case table is read a row group at a time; only its peak restraint forces over the ok
//! cases are held (for their quantiles).

use super::mc::extent::Extent;
use super::mc::{exceedance_table, Flags, RunFacts};
use super::pipeline::ok_rows;
use crate::error::{Error, InputError, Result};
use crate::io::plot::{write_svg, Panel, Series, Style};
use crate::io::table::{read_parquet, ParquetGroups};
use crate::io::{write_atomic, write_table, Column, Table};
use crate::stats::ExceedanceRow;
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
}

fn column<'a>(t: &'a Table, name: &str, dir: &Path) -> Result<&'a Column> {
    t.column(name).ok_or_else(|| {
        Error::from(InputError::BadTable { file: dir.display().to_string(), reason: format!("no column `{name}`") })
    })
}

/// Reads the run in `dir`, for `quantity`.
pub fn read_method(dir: &Path, quantity: &str) -> Result<Method> {
    let json = dir.join("run.json");
    let text = crate::limits::read_text(&json, crate::limits::TEXT_FILE_MAX_BYTES)
        .map_err(|problem| InputError::File { file: json.display().to_string(), problem })?;
    let facts: RunFacts = serde_json::from_str(&text)
        .map_err(|e| InputError::BadTable { file: json.display().to_string(), reason: e.to_string() })?;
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
    // The case table a row group at a time: only the ok flags and the peak forces are kept.
    let groups = ParquetGroups::open(&dir.join("cases.parquet"), u64::MAX)?;
    let names: Vec<String> = groups.template().names.into_iter().filter(|n| n.starts_with("peak_force_")).collect();
    let mut ok_forces: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    // Cases, those not ok and the flag counts, as a run's first pass counts them.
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
        for (name, v) in names.iter().zip(&mut ok_forces) {
            let values = t.f64_column(name).unwrap_or_default();
            v.extend(values.into_iter().zip(&ok).filter(|(_, o)| **o).map(|(x, _)| x));
        }
        Ok(())
    })?;
    let peak_forces = names
        .iter()
        .zip(ok_forces)
        .map(|(name, mut v)| {
            v.sort_by(f64::total_cmp);
            let at = |p: f64| v.get(((v.len().max(1) - 1) as f64 * p).round() as usize).copied().unwrap_or(f64::NAN);
            let element = name.trim_start_matches("peak_force_").trim_end_matches("_n").to_string();
            (element, at(0.5), at(0.99), v.last().copied().unwrap_or(f64::NAN))
        })
        .collect();
    Ok(Method {
        dir: dir.display().to_string(),
        canonical: std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()),
        column_digests: paired_columns.into_iter().zip(digests.iter().map(|h| h.hex())).collect(),
        title: facts.title.clone(),
        facts,
        cases: extent.n as usize,
        not_ok: extent.n_failed as usize,
        flags: extent.flags,
        rows,
        peak_forces,
    })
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
    let limits: Vec<f64> = methods[0].rows.iter().map(|r| r.threshold).collect();
    let unit = unit_of(quantity);
    // Each run's intervals are at its own confidence level (`run --level`).
    let level = methods[0].facts.level;
    let one_level = methods.iter().all(|m| m.facts.level == level);
    let band = if one_level { format!("{:.0} % interval", 100.0 * level) } else { "interval".to_string() };
    let _ = write!(s, "| method | cases (not ok) |");
    for l in &limits {
        let _ = write!(s, " P(> {l}{unit}) [{band}] |");
    }
    let _ = writeln!(s, "\n|---|---|{}", "---|".repeat(limits.len()));
    for m in methods {
        let _ = write!(s, "| {} | {} ({}) |", m.title, m.cases, m.not_ok);
        for l in &limits {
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
    static_beside_dynamic(&mut s, methods, &limits, quantity);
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
    let _ = writeln!(
        s,
        "\n## Extrapolation\n\n| method | cases | extrapolated in speed | gear closed solid |\n|---|---|---|---|"
    );
    for m in methods {
        let share = |k: u64| 100.0 * k as f64 / m.cases.max(1) as f64;
        let (x, g) = (m.flags.loop_speed_extrapolated, m.flags.gear_solid);
        let _ = writeln!(s, "| {} | {} | {x} ({:.2} %) | {g} ({:.2} %) |", m.title, m.cases, share(x), share(g));
    }
    let _ = writeln!(s, "\nCases outside the tested loops rest on the study's rule for them (`draft_gear.speed_law`: the nearest tested loop, or the energy law); cases with a gear closed solid rest on the solid stiffness.\n\n![comparison](comparison.svg)");
    write_atomic(&out.join("comparison.md"), s.as_bytes())?;
    let mut series = Vec::new();
    let (k, label) = crate::io::plot::force_axis(quantity, limits.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
    let width = limits.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min).min(1.0) * k;
    for (i, m) in methods.iter().enumerate() {
        let dx = width * 0.04 * (i as f64 - (methods.len() as f64 - 1.0) / 2.0);
        series.push(Series {
            name: m.title.clone(),
            points: m.rows.iter().map(|r| (r.threshold * k + dx, r.probability)).collect(),
            style: Style::LinePoints,
        });
        let bars =
            m.rows.iter().flat_map(|r| [(r.threshold * k + dx, r.ci_low), (r.threshold * k + dx, r.ci_high)]).collect();
        series.push(Series { name: String::new(), points: bars, style: Style::Intervals });
    }
    let panel = Panel {
        title: if one_level {
            format!("P({quantity} > limit), {:.0} % Clopper-Pearson intervals", 100.0 * level)
        } else {
            format!("P({quantity} > limit), Clopper-Pearson intervals at each run's level")
        },
        x_label: format!("limit on {label}"),
        y_label: "probability per coupling".into(),
        series,
        log_y: false,
    };
    write_svg(&out.join("comparison.svg"), &[panel], 1)?;
    let rows: Vec<ExceedanceRow> = methods.iter().flat_map(|m| m.rows.iter().cloned()).collect();
    let mut t = exceedance_table(&rows);
    let label = |f: &dyn Fn(&Method) -> String| methods.iter().flat_map(|m| m.rows.iter().map(move |_| f(m))).collect();
    t.names.insert(0, "method".into());
    t.columns.insert(0, Column::Str(label(&|m| m.title.clone())));
    t.names.insert(1, "run".into());
    t.columns.insert(1, Column::Str(label(&|m| m.dir.clone())));
    write_table(&out.join("comparison.parquet"), &t)?;
    tx.commit()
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
        "\n## Static rule against dynamic probability\n\nThe loading rules' static check (EN 12195-1's longitudinal balance: friction plus half each direct lashing's breaking load towards the impact, a blocking counted as holding; UIC 1 g for ordinary, 4 g for hump or fly shunting), at the nominal values, beside the probability of {event} in the couplings simulated here.\n\n| method | holds at 1 g | holds at 4 g | P(> {limit}{unit}) |\n|---|---|---|---|"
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
