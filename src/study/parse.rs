//! From TOML text (plus `--set` overrides) to a validated [`Study`]: the sections in file order,
//! each numeric key read by its row of the key table ([`super::keys`]) or of its element's
//! parameter table, the text keys (`title`, `on`, `method`, `curves`, `speed_law`) and the rules that tie keys
//! together read here.

use super::curves::read_curves;
use super::keys;
use super::reader::Reader;
use super::{elements, line, CouplerInput, DraftGear, Lading, LineCar, Solver, Study};
use crate::error::InputError;
use crate::fit::GearLoops;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The integrator when `solver.method` is left out.
const DEFAULT_METHOD: crate::kernel::Method = crate::kernel::Method::Adaptive;

/// Reads `path`, applies `overrides` (`NAME=VALUE`, in order) and validates.
pub fn load_study(path: &Path, overrides: &[String]) -> Result<Study, InputError> {
    let file = path.display().to_string();
    let text = crate::limits::read_text(path, crate::limits::TEXT_FILE_MAX_BYTES)
        .map_err(|problem| InputError::File { file: file.clone(), problem })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_study(&text, &file, dir, overrides)
}

/// Parses study text; `file` names it in errors, `dir` resolves the curve file.
pub fn parse_study(text: &str, file: &str, dir: &Path, overrides: &[String]) -> Result<Study, InputError> {
    let mut table: Table = text.parse().map_err(|e: toml::de::Error| InputError::Syntax {
        file: file.to_string(),
        reason: one_line_toml_error(text, &e),
    })?;
    let mut overridden = BTreeSet::new();
    for arg in overrides {
        overridden.insert(apply_override(&mut table, arg)?);
    }
    let extracted = super::random::extract(&mut table, file, &overridden)?;
    let root = Reader::new(file, "", &table, &overridden);
    let mut study = read_root(&root, dir)?;
    super::random::attach(&mut study, extracted, &overridden)?;
    Ok(study)
}

fn one_line_toml_error(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().lines().next().unwrap_or("invalid TOML").to_string();
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {col}: {message}")
        }
        None => message,
    }
}

/// Applies `NAME=VALUE` to the raw table; returns NAME. VALUE is read as a TOML value (a number,
/// a quoted string, an inline table); anything that is not valid TOML is taken as a bare string.
pub fn apply_override(table: &mut Table, arg: &str) -> Result<String, InputError> {
    let bad = |reason: String| InputError::BadOverride { arg: arg.to_string(), reason };
    let (name, raw) = arg.split_once('=').ok_or_else(|| bad("expected NAME=VALUE".into()))?;
    let name = name.trim();
    let raw = raw.trim();
    if name.is_empty() || name.split('.').any(str::is_empty) {
        return Err(bad("the name must be a dotted key like striking_car.speed_kmh".into()));
    }
    let value = match format!("v = {raw}").parse::<Table>() {
        Ok(mut t) => t.remove("v").expect("parsed v"),
        Err(_) => Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = name.split('.').collect();
    let mut current = &mut *table;
    for (depth, part) in parts[..parts.len() - 1].iter().enumerate() {
        let here = parts[..=depth].join(".");
        // Only the top-level sections may be created by an override; a lading or a link named
        // in NAME must exist in the file.
        let creatable = depth == 0 && (keys::is_section(part) || ["sampling", "thresholds"].contains(part));
        if !current.contains_key(*part) {
            if !creatable {
                return Err(bad(format!("the study has no table `{here}`")));
            }
            current.insert(part.to_string(), Value::Table(Table::new()));
        }
        current = match current.get_mut(*part) {
            Some(Value::Table(t)) => t,
            _ => return Err(bad(format!("`{here}` is not a table"))),
        };
    }
    current.insert(parts[parts.len() - 1].to_string(), value);
    Ok(name.to_string())
}

/// A study before its sections are read: every number NaN until its key is read.
fn blank(file: &str) -> Study {
    Study {
        file: file.to_string(),
        title: String::new(),
        cars: Vec::new(),
        car_by_car: false,
        impact: 0,
        coupler: CouplerInput {
            latching: false,
            slack_m: f64::NAN,
            stretched: false,
            kind: Default::default(),
            values: Vec::new(),
        },
        couplings: Vec::new(),
        ladings: Vec::new(),
        elements: Vec::new(),
        draft_gear: DraftGear {
            curves_path: PathBuf::new(),
            loops: GearLoops { loops: Vec::new() },
            loop_speed_m_s: None,
            solid_travel_m: None,
            solid_stiffness_n_per_m: f64::NAN,
            switching_speed_m_s: f64::NAN,
            law: crate::fit::LawOptions { force_scale: f64::NAN, ..crate::fit::LawOptions::SEED },
        },
        solver: Solver {
            method: DEFAULT_METHOD,
            step_s: f64::NAN,
            tolerance_m: f64::NAN,
            friction_switching_speed_m_s: f64::NAN,
            t_end_s: f64::NAN,
            settle_time_s: f64::NAN,
            energy_tolerance: f64::NAN,
            gravity_m_s2: f64::NAN,
            output_interval_s: f64::NAN,
        },
        random: Vec::new(),
        sampling: Default::default(),
        thresholds: Vec::new(),
    }
}

fn read_root(root: &Reader, dir: &Path) -> Result<Study, InputError> {
    const KNOWN: [&str; 8] =
        ["title", "striking_car", "struck_car", "lading", "link", "securement", "draft_gear", "solver"];
    let mut study = blank(root.file);
    study.title = root.string("title")?.unwrap_or("").to_string();
    let car_by_car = line::read_cars(root, &mut study)?;
    study.car_by_car = car_by_car;
    if car_by_car {
        for seed in ["striking_car", "struck_car"] {
            if root.table(seed)?.is_some() {
                let v = Value::String(format!("[{seed}]"));
                return Err(root.bad(
                    seed,
                    &v,
                    "a line given by [car.NAME] tables has no [striking_car] or [struck_car]",
                ));
            }
        }
    } else {
        // The seed's form: a line of two cars, the impact after the first.
        study.cars = [keys::STRIKING_CAR, keys::STRUCK_CAR]
            .map(|seed| LineCar { name: seed.name().into(), mass_kg: f64::NAN, speed_m_s: None, brake_force_n: None })
            .to_vec();
        study.impact = 0;
        keys::read_table(root, keys::STRIKING_CAR, true, &mut study)?;
        keys::read_table(root, keys::STRUCK_CAR, true, &mut study)?;
    }
    line::read_couplers(root, &mut study, car_by_car)?;
    if let Some(t) = root.table("lading")? {
        read_ladings(&t, &mut study)?;
    }
    let lading_names: Vec<String> = study.ladings.iter().map(|l| l.name.clone()).collect();
    let names = elements::Bodies::of(&study, &lading_names.iter().map(String::as_str).collect::<Vec<_>>());
    let nc = study.n_cars();
    if let Some(t) = root.table("link")? {
        let links = elements::links(&t, &names)?;
        study.elements.extend(links);
    }
    if let Some(t) = root.table("securement")? {
        let lading_car = |j: usize| study.lading_car(j);
        let secured = elements::securement(&t, &names, &lading_car)?;
        let ladings = &study.ladings;
        if let Some((i, body, net_n)) = elements::unbalanced_at_rest(&secured, nc, nc + ladings.len()) {
            let e = &secured[i];
            let name = study.body_name(body).to_string();
            return Err(InputError::BadValue {
                file: root.file.to_string(),
                key: format!("{}.pretension_n", e.prefix),
                value: format!("{}", e.value_of("pretension_n").unwrap_or(0.0)),
                reason: format!(
                    "the pretensioned elements pull `{name}` with a net {net_n} N at rest; pretension comes in opposed lashings that balance"
                ),
            });
        }
        study.elements.extend(secured);
    }
    let empty = Table::new();
    let solver = root.table("solver")?.unwrap_or_else(|| root.empty_table("solver", &empty));
    read_solver(&solver, &mut study)?;
    line::check_method(&solver, &study)?;
    let gear = root.table("draft_gear")?.ok_or_else(|| root.missing("draft_gear"))?;
    read_gear(&gear, dir, &mut study)?;
    let known: Vec<&str> = KNOWN.iter().chain(&line::SECTIONS).copied().collect();
    root.finish(&known)?;
    Ok(study)
}

fn read_ladings(t: &Reader, study: &mut Study) -> Result<(), InputError> {
    let lading_names: Vec<&str> = t.entries().map(|(k, _)| k.as_str()).collect();
    let nc = study.n_cars();
    for (name, value) in t.entries() {
        let l = t.named_table(name, value)?;
        let on = l.required_string("on")?;
        let names = elements::Bodies::of(study, &lading_names);
        let support = elements::body_index(on, &names).ok_or_else(|| {
            let reason = format!("must be {} or the name of another lading", names.car_phrase());
            l.bad("on", &Value::String(on.into()), &reason)
        })?;
        let j = study.ladings.len();
        if support == nc + j {
            return Err(l.bad("on", &Value::String(on.into()), "a lading cannot stand on itself"));
        }
        study.ladings.push(Lading {
            name: name.clone(),
            mass_kg: f64::NAN,
            support,
            space_towards_impact_m: None,
            space_away_from_impact_m: None,
        });
        keys::read(&l, keys::LADING, study, j)?;
        study.elements.push(elements::contact(&l, &study.ladings[j], j, nc)?);
        l.finish(&elements::lading_keys())?;
    }
    // Every chain of supports must reach a car.
    let ladings = &study.ladings;
    for lading in ladings {
        let mut s = lading.support;
        let mut hops = 0;
        while s >= nc {
            s = ladings[s - nc].support;
            hops += 1;
            if hops > ladings.len() {
                let l = t.table(&lading.name)?.expect("read above");
                let on = Value::String(l.required_string("on")?.to_string());
                return Err(l.bad("on", &on, "the ladings stand on each other in a circle"));
            }
        }
    }
    Ok(())
}

fn read_solver(t: &Reader, study: &mut Study) -> Result<(), InputError> {
    if let Some(name) = t.string("method")? {
        study.solver.method = crate::kernel::Method::parse(name)
            .ok_or_else(|| t.bad("method", &Value::String(name.into()), "must be \"rk4\" or \"adaptive\""))?;
    }
    keys::read(t, keys::SOLVER, study, 0)?;
    t.finish(&keys::known(keys::SOLVER, &["method"]))?;
    let s = &study.solver;
    if s.step_s > s.t_end_s {
        let v = Value::Float(s.step_s);
        return Err(t.bad("step_s", &v, "must not exceed solver.t_end_s"));
    }
    if let Some(reason) = crate::limits::check_step_count(s.step_s, s.t_end_s) {
        // Blame t_end_s when only it came from --set.
        let (key, v) = if t.overridden("t_end_s") && !t.overridden("step_s") {
            ("t_end_s", s.t_end_s)
        } else {
            ("step_s", s.step_s)
        };
        return Err(t.bad(key, &Value::Float(v), &reason));
    }
    Ok(())
}

fn read_gear(t: &Reader, dir: &Path, study: &mut Study) -> Result<(), InputError> {
    let curves = t.required_string("curves")?;
    let curves_path = dir.join(curves);
    if let Err(problem) = crate::limits::check_input_file(&curves_path, crate::limits::TEXT_FILE_MAX_BYTES) {
        let reason = format!("{}: {problem}", curves_path.display());
        return Err(t.bad("curves", &Value::String(curves.into()), &reason));
    }
    study.draft_gear.loops = read_curves(&curves_path)?;
    study.draft_gear.curves_path = curves_path;
    if let Some(name) = t.string("speed_law")? {
        study.draft_gear.law.rule = crate::fit::SpeedRule::parse(name)
            .ok_or_else(|| t.bad("speed_law", &Value::String(name.into()), "must be \"nearest\" or \"energy\""))?;
    }
    keys::read(t, keys::DRAFT_GEAR, study, 0)?;
    t.finish(&keys::known(keys::DRAFT_GEAR, &["curves", "speed_law"]))
}
