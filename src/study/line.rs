//! Reading the line of cars: `[car.NAME]` tables, their order `[consist]`, the couplers
//! `[coupler]` and per-coupling exceptions `[coupling.NAME]` (issue 17, `docs/model-cars.md`).
//!
//! In: the file's root table. Out: the study's cars in line order along +x, the impact coupling,
//! the couplers. The numeric keys (`car.NAME.mass_t`, `speed_kmh`, `brake_force_kn`,
//! `coupler.slack_mm`, `coupling.NAME.slack_mm`) are rows of the key table ([`super::keys`]); the
//! text keys (`order`, `impact_after`, `mode`, `slack_start`, `between`) and the rules that tie
//! the cars together are read here. A study without `[car]` tables is the seed's line,
//! `[striking_car]` into `[struck_car]`, whose coupler is `buff_only` unless `[coupler]` says
//! otherwise (so every study of before keeps its results); a line given car by car couples
//! `latching` by default.

use super::keys;
use super::reader::{name_problem, Reader};
use super::{CouplingInput, LineCar, Study};
use crate::error::InputError;
use crate::model::coupling::CouplingKind;
use toml::{Table, Value};

/// The sections of a line given car by car, and of the couplers.
pub const SECTIONS: [&str; 4] = ["car", "consist", "coupler", "coupling"];

/// Reads `[consist]` and the `[car.NAME]` tables into `study.cars` (line order) and
/// `study.impact`. Returns false when the study has no `[car]` tables (the seed's line).
pub fn read_cars(root: &Reader, study: &mut Study) -> Result<bool, InputError> {
    let Some(cars) = root.table("car")? else {
        if root.table("consist")?.is_some() {
            return Err(root.missing("car"));
        }
        return Ok(false);
    };
    let consist = root.table("consist")?.ok_or_else(|| root.missing("consist"))?;
    let order = consist.array("order")?.ok_or_else(|| consist.missing("order"))?;
    let order_value = Value::Array(order.clone());
    let mut names: Vec<&str> = Vec::new();
    for v in order {
        let name = v.as_str().ok_or_else(|| consist.bad("order", &order_value, "must name cars as strings"))?;
        if names.contains(&name) {
            return Err(consist.bad("order", &order_value, &format!("names car `{name}` twice")));
        }
        if cars.table(name)?.is_none() {
            return Err(consist.bad(
                "order",
                &order_value,
                &format!("names car `{name}`, which has no [car.{name}] table"),
            ));
        }
        if let Some(problem) = name_problem(name) {
            return Err(consist.bad("order", &order_value, &format!("car `{name}`: {problem}")));
        }
        names.push(name);
    }
    if names.len() < 2 {
        return Err(consist.bad("order", &order_value, "must name at least two cars"));
    }
    for (name, _) in cars.entries() {
        if !names.contains(&name.as_str()) {
            return Err(consist.bad("order", &order_value, &format!("leaves out car `{name}`")));
        }
    }
    let after = consist.required_string("impact_after")?;
    let after_value = Value::String(after.into());
    let impact = names
        .iter()
        .position(|n| *n == after)
        .ok_or_else(|| consist.bad("impact_after", &after_value, "must name a car of consist.order"))?;
    if impact + 1 == names.len() {
        return Err(consist.bad("impact_after", &after_value, "names the last car: no car is struck"));
    }
    consist.finish(&["order", "impact_after"])?;
    study.impact = impact;
    for (i, name) in names.iter().enumerate() {
        let t = cars.table(name)?.expect("checked above");
        study.cars.push(LineCar { name: name.to_string(), mass_kg: f64::NAN, speed_m_s: None, brake_force_n: None });
        keys::read(&t, keys::CAR, study, i)?;
        // One speed per group: on the car at the impact (required), on the first struck car.
        let speed = study.cars[i].speed_m_s;
        if i == impact && speed.is_none() {
            return Err(t.missing("speed_kmh"));
        }
        if speed.is_some() && i != impact && i != impact + 1 {
            let v = t.raw("speed_kmh").cloned().unwrap_or(Value::Float(0.0));
            return Err(t.bad("speed_kmh", &v, "only the two cars at the impact carry a speed: each is its group's"));
        }
        t.finish(&keys::known(keys::CAR, &[]))?;
    }
    let (v_striking, v_struck) = (study.cars[impact].speed_m_s.unwrap_or(0.0), study.struck_speed_m_s());
    if v_striking <= v_struck {
        let t = cars.table(names[impact])?.expect("checked above");
        let v = t.raw("speed_kmh").cloned().expect("required above");
        return Err(t.bad(
            "speed_kmh",
            &v,
            "the moving group must be faster than the cars it runs into: they would never meet",
        ));
    }
    Ok(true)
}

/// Reads `[coupler]` and the `[coupling.NAME]` tables (after the cars: a coupling names two
/// neighbouring cars).
pub fn read_couplers(root: &Reader, study: &mut Study, line: bool) -> Result<(), InputError> {
    let empty = Table::new();
    let t = root.table("coupler")?.unwrap_or_else(|| root.empty_table("coupler", &empty));
    study.coupler.latching = match t.string("mode")? {
        None => line,
        Some("latching") => true,
        Some("buff_only") => false,
        Some(other) => {
            return Err(t.bad("mode", &Value::String(other.into()), "must be \"latching\" or \"buff_only\""));
        }
    };
    study.coupler.stretched = match t.string("slack_start")? {
        None | Some("bunched") => false,
        Some("stretched") => true,
        Some(other) => {
            return Err(t.bad("slack_start", &Value::String(other.into()), "must be \"bunched\" or \"stretched\""));
        }
    };
    keys::read(&t, keys::COUPLER, study, 0)?;
    study.coupler.kind = read_kind(&t)?.unwrap_or_default();
    study.coupler.values = study.coupler.kind.params().iter().map(|spec| t.param(spec)).collect::<Result<_, _>>()?;
    t.finish(&known_keys(keys::COUPLER, &["mode", "slack_start", "kind"], study.coupler.kind))?;
    let Some(couplings) = root.table("coupling")? else {
        return check_kinds(&t, None, study);
    };
    for (name, value) in couplings.entries() {
        let c = couplings.named_table(name, value)?;
        let arr = c.array("between")?.ok_or_else(|| c.missing("between"))?;
        let v = Value::Array(arr.clone());
        let ends: Vec<Option<usize>> =
            arr.iter().map(|x| x.as_str().and_then(|n| study.cars.iter().position(|car| car.name == n))).collect();
        let after = match ends.as_slice() {
            [Some(a), Some(b)] if *b == *a + 1 => *a,
            [Some(a), Some(b)] if *a == *b + 1 => *b,
            _ => return Err(c.bad("between", &v, "must name two neighbouring cars of consist.order")),
        };
        if study.couplings.iter().any(|x| x.after == after) {
            return Err(c.bad("between", &v, "names a coupling another [coupling] table already sets"));
        }
        let i = study.couplings.len();
        let kind = read_kind(&c)?;
        let effective = kind.unwrap_or(study.coupler.kind);
        // Only the keys the table gives: the others are the coupler's (same kind) or defaults.
        let values = effective
            .params()
            .iter()
            .map(|spec| if c.raw(spec.key).is_some() { c.param(spec) } else { Ok(None) })
            .collect::<Result<_, _>>()?;
        study.couplings.push(CouplingInput { name: name.clone(), after, slack_m: None, kind, values });
        keys::read(&c, keys::COUPLING, study, i)?;
        c.finish(&known_keys(keys::COUPLING, &["between", "kind"], effective))?;
        check_kinds(&c, Some(after), study)?;
    }
    check_kinds(&t, None, study)
}

/// The `kind` of a `[coupler]` or `[coupling.NAME]` table, if given.
fn read_kind(t: &Reader) -> Result<Option<CouplingKind>, InputError> {
    let Some(name) = t.string("kind")? else {
        return Ok(None);
    };
    CouplingKind::from_name(name).map(Some).ok_or_else(|| {
        let kinds: Vec<String> = CouplingKind::ALL.iter().map(|k| format!("\"{}\"", k.name())).collect();
        t.bad("kind", &Value::String(name.into()), &format!("must be one of {}", kinds.join(", ")))
    })
}

/// The keys of a coupler or coupling table: its text keys, its rows and its kind's parameters.
fn known_keys(section: keys::Section, text: &[&'static str], kind: CouplingKind) -> Vec<&'static str> {
    let mut known = keys::known(section, text);
    known.extend(kind.params().iter().map(|p| p.key));
    known
}

/// Checks the couplings table `t` sets (coupling `after`, or every coupling that takes the
/// coupler's values when `after` is `None`): each kind's own rule over its values, and a
/// tightened screw coupling without slack.
fn check_kinds(t: &Reader, after: Option<usize>, study: &Study) -> Result<(), InputError> {
    let n = study.n_cars() - 1;
    for k in (0..n).filter(|&k| after.is_none_or(|a| a == k)) {
        let own =
            study.couplings.iter().any(|c| c.after == k && (c.kind.is_some() || c.values.iter().any(Option::is_some)));
        if after.is_none() && own {
            continue;
        }
        let kind = study.coupling_kind(k);
        let si = study.coupling_si(k);
        let bad = |key: &str, reason: &str| {
            let v = t.raw(key).cloned().unwrap_or(Value::String("(default)".into()));
            t.bad(key, &v, reason)
        };
        kind.check(&si).map_err(|(key, reason)| bad(key, reason))?;
        let coupled = k != study.impact;
        if let Some(reason) = kind.check_slack(&si, slack_of(study, k)).filter(|_| coupled) {
            return Err(bad(reason.0, reason.1));
        }
    }
    Ok(())
}

/// The slack of coupling `k` (m).
fn slack_of(study: &Study, k: usize) -> f64 {
    study.couplings.iter().find(|c| c.after == k).and_then(|c| c.slack_m).unwrap_or(study.coupler.slack_m)
}

/// Refuses the adaptive method (`[solver]` table `t`) for a line with a coupling kind it cannot
/// integrate (a cushioning unit's stroke).
pub fn check_method(t: &Reader, study: &Study) -> Result<(), InputError> {
    if study.solver.method != crate::kernel::Method::Adaptive {
        return Ok(());
    }
    let n = study.n_cars() - 1;
    match (0..n).map(|k| study.coupling_kind(k)).find(|k| !k.implicit()) {
        None => Ok(()),
        Some(kind) => Err(t.bad(
            "method",
            &Value::String("adaptive".into()),
            &format!(
                "the adaptive method cannot integrate a `{}` coupling (its internal state): use \"rk4\"",
                kind.name()
            ),
        )),
    }
}
