//! Reading the elements of a study: each lading's friction contact, `[link.NAME]` spring-dampers
//! and `[securement.NAME]` tables, into [`ElementInput`]s. An element's numeric keys come from its
//! kind's parameter table (`crate::model::param::ParamSpec`), so parsing, `params`, `--set`,
//! sampling and the error messages all read the same table; the placing keys (`between`,
//! `restrains`, `lading`) are read here by the kind's [`Attach`].

use super::reader::Reader;
use super::{ElementInput, Lading};
use crate::error::InputError;
use crate::model::element::{Attach, Context};
use crate::model::Kind;
use toml::Value;

/// Reads the numeric keys of an element of `kind` from table `t`, and its cross-checks.
pub fn read_values(t: &Reader, kind: Kind) -> Result<Vec<Option<f64>>, InputError> {
    let values = kind.params().iter().map(|spec| t.param(spec)).collect::<Result<Vec<_>, _>>()?;
    let si: Vec<f64> =
        kind.params().iter().zip(&values).map(|(p, v)| v.map_or(f64::INFINITY, |v| v * p.to_si)).collect();
    if let Err((key, reason)) = kind.check(&si) {
        let v = t.raw(key).cloned().unwrap_or(Value::String("(default)".into()));
        return Err(t.bad(key, &v, reason));
    }
    Ok(values)
}

/// The numeric keys of `kind`, for `finish`.
fn keys(kind: Kind, placing: &[&'static str]) -> Vec<&'static str> {
    placing.iter().copied().chain(kind.params().iter().map(|p| p.key)).collect()
}

/// The bodies an element or a lading may name: the cars (in the seed's line only
/// `struck_car`), and the ladings after them.
pub struct Bodies {
    /// Each car that may be named, with its body index.
    pub cars: Vec<(String, usize)>,
    /// The number of cars (the first lading's body index).
    pub n_cars: usize,
    pub ladings: Vec<String>,
}

impl Bodies {
    /// The bodies of `study` so far, with `ladings` named.
    pub fn of(study: &super::Study, ladings: &[&str]) -> Self {
        let cars = if !study.car_by_car {
            vec![("struck_car".to_string(), 1)]
        } else {
            study.cars.iter().enumerate().map(|(c, car)| (car.name.clone(), c)).collect()
        };
        Bodies { cars, n_cars: study.n_cars(), ladings: ladings.iter().map(|n| n.to_string()).collect() }
    }

    /// How messages name the cars: `` `struck_car` `` in the seed's line, else "a car".
    pub fn car_phrase(&self) -> &'static str {
        if self.cars.len() == 1 && self.cars[0].0 == "struck_car" {
            "`struck_car`"
        } else {
            "a car"
        }
    }
}

/// Resolves a body name: a car by its index (the seed's `struck_car` = 1), lading `j` =
/// `n_cars + j`.
pub fn body_index(name: &str, bodies: &Bodies) -> Option<usize> {
    if let Some((_, c)) = bodies.cars.iter().find(|(n, _)| n == name) {
        return Some(*c);
    }
    bodies.ladings.iter().position(|n| *n == name).map(|j| bodies.n_cars + j)
}

/// The friction contact of `lading` (index `j`, body `n_cars + j`) with its support, from the
/// lading's table.
pub fn contact(t: &Reader, lading: &Lading, j: usize, n_cars: usize) -> Result<ElementInput, InputError> {
    Ok(ElementInput {
        kind: Kind::Friction,
        prefix: t.prefix().to_string(),
        name: lading.name.clone(),
        anchor: lading.support,
        body: n_cars + j,
        sign: 1.0,
        values: read_values(t, Kind::Friction)?,
    })
}

/// All keys a lading table may hold: the study's lading keys, `on`, its contact's.
pub fn lading_keys() -> Vec<&'static str> {
    let mut placing = super::keys::known(super::keys::LADING, &[]);
    placing.push("on");
    keys(Kind::Friction, &placing)
}

/// `[link.NAME]` tables.
pub fn links(t: &Reader, names: &Bodies) -> Result<Vec<ElementInput>, InputError> {
    let mut out = Vec::new();
    for (name, value) in t.entries() {
        let l = t.named_table(name, value)?;
        let (a, b) = between(&l, names, false)?;
        out.push(ElementInput {
            kind: Kind::SpringDamper,
            prefix: l.prefix().to_string(),
            name: name.clone(),
            anchor: a,
            body: b,
            sign: 1.0,
            values: read_values(&l, Kind::SpringDamper)?,
        });
        l.finish(&keys(Kind::SpringDamper, &["between"]))?;
    }
    Ok(out)
}

/// `between = [A, B]`: two different bodies (the struck car or ladings); with `to_lading`, the
/// second must be a lading.
fn between(l: &Reader, names: &Bodies, to_lading: bool) -> Result<(usize, usize), InputError> {
    let arr = l.array("between")?.ok_or_else(|| l.missing("between"))?;
    let v = Value::Array(arr.clone());
    let [a, b] = arr.as_slice() else {
        return Err(l.bad("between", &v, "must name two bodies, e.g. [\"struck_car\", \"coil\"]"));
    };
    let mut ends = [0; 2];
    for (end, x) in ends.iter_mut().zip([a, b]) {
        let name = x.as_str().ok_or_else(|| l.bad("between", &v, "must name bodies as strings"))?;
        *end = body_index(name, names).ok_or_else(|| {
            let car = names.car_phrase();
            l.bad("between", &v, &format!("names `{name}`, which is neither {car} nor a lading of this study"))
        })?;
    }
    if ends[0] == ends[1] {
        return Err(l.bad("between", &v, "ties a body to itself: name two different bodies"));
    }
    if to_lading && ends[1] < names.n_cars {
        return Err(l.bad("between", &v, "must be [ANCHOR, LADING]: the second body must be a lading"));
    }
    Ok((ends[0], ends[1]))
}

/// `[securement.NAME]` tables.
pub fn securement(
    t: &Reader,
    names: &Bodies,
    lading_car: &dyn Fn(usize) -> usize,
) -> Result<Vec<ElementInput>, InputError> {
    let kinds: Vec<&str> = Kind::ALL.iter().filter(|k| is_securement(**k)).map(|k| k.name()).collect();
    let mut out = Vec::new();
    for (name, value) in t.entries() {
        let l = t.named_table(name, value)?;
        let kind_name = l.required_string("kind")?;
        let kind = Kind::from_name(kind_name).filter(|k| is_securement(*k)).ok_or_else(|| {
            l.bad("kind", &Value::String(kind_name.into()), &format!("unknown kind; known: {}", kinds.join(", ")))
        })?;
        let (anchor, body, sign, placing): (usize, usize, f64, &[&str]) = match kind.attach() {
            Attach::Directed => {
                let (a, b) = between(&l, names, true)?;
                (a, b, restrains(&l)?, &["kind", "between", "restrains"])
            }
            Attach::Lading => {
                let on = l.required_string("lading")?;
                let b = body_index(on, names)
                    .filter(|b| *b >= names.n_cars)
                    .ok_or_else(|| l.bad("lading", &Value::String(on.into()), "must name a lading of this study"))?;
                (lading_car(b - names.n_cars), b, 1.0, &["kind", "lading"])
            }
            Attach::Contact | Attach::Pair => unreachable!("not a securement kind"),
        };
        out.push(ElementInput {
            kind,
            prefix: l.prefix().to_string(),
            name: name.clone(),
            anchor,
            body,
            sign,
            values: read_values(&l, kind)?,
        });
        l.finish(&keys(kind, placing))?;
    }
    Ok(out)
}

fn is_securement(k: Kind) -> bool {
    matches!(k.attach(), Attach::Directed | Attach::Lading)
}

/// `restrains = "towards_impact"` (default, +1) or `"away_from_impact"` (−1).
fn restrains(l: &Reader) -> Result<f64, InputError> {
    match l.string("restrains")? {
        None | Some("towards_impact") => Ok(1.0),
        Some("away_from_impact") => Ok(-1.0),
        Some(other) => Err(l.bad(
            "restrains",
            &Value::String(other.into()),
            "must be \"towards_impact\" (resists the lading lagging towards the impacted end) or \"away_from_impact\"",
        )),
    }
}

/// Refuses elements that pull a body with a net force at rest (unbalanced pretension): such a
/// study would not start at rest. Returns the offending element's index and the body.
pub fn unbalanced_at_rest(elements: &[ElementInput], n_cars: usize, n_bodies: usize) -> Option<(usize, usize, f64)> {
    let mut net = vec![0.0_f64; n_bodies];
    let mut scale = vec![0.0; n_bodies];
    let mut culprit = vec![None; n_bodies];
    for (i, e) in elements.iter().enumerate() {
        let ctx = Context { normal_force_n: 0.0, inv_v0_s_per_m: 0.0, sign: e.sign };
        let c = e.kind.coefficients(&e.si_values(), &ctx);
        let f = e.kind.eval::<f64>(&c, 0.0, 0.0).force_n;
        if f != 0.0 {
            net[e.body] += f;
            net[e.anchor] -= f;
            for b in [e.body, e.anchor] {
                scale[b] += f.abs();
                culprit[b].get_or_insert(i);
            }
        }
    }
    // Ladings first: a lading pulled off balance is what the user set up; the car only reacts.
    (n_cars..n_bodies)
        .chain(0..n_cars)
        .find(|&b| net[b].abs() > 1e-9 * scale[b])
        .map(|b| (culprit[b].expect("a force acts"), b, net[b]))
}
