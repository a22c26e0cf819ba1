//! The study's own numeric keys (the cars, the ladings' masses, the draft gear, the solver),
//! declared once, in [`KEYS`]: the study-level twin of the elements' `ParamSpec` tables
//! (`crate::model::param`).
//!
//! A row ([`Key`]) says where the key is written (its [`Section`] and key, whose suffix names the
//! unit), the [`Unit`] with its conversion to SI, the values it may take, its default, why the
//! range is what it is, and the field of [`Study`] that holds it, in SI ([`Field`]). The table
//! drives parsing ([`read`]: the range check, the default, the missing key), the known keys of a
//! section ([`known`], for the unknown-key hint), `railimpact params` and the columns of a case
//! table (`Study::params`), `--set` and per-case values (`Study::set_param`), the support check of
//! a distribution (`Study::range`), the tables `--set` may create ([`is_section`]) and the error
//! messages ([`Key::reason`]: the range, the unit, and why).
//!
//! The ranges keep every value where the model means something and every derived number finite:
//! a mass of 1e308 t overflows to ∞ kg, an impact speed of 1e308 km/h makes the fragility bins
//! explode, and a friction switching speed near the impact speed turns the seed's local
//! linearisation (eq. 4.4) into a viscous damper that lets ladings slide while the case reports
//! rest.
//!
//! # Adding a key
//! One row in [`KEYS`], among the rows of its section (the order of the rows is the order of
//! `railimpact params`), and the field it fills, in SI, in the [`Study`] struct:
//! ```text
//! Key::new(SOLVER, "max_step_s", S, Range::POSITIVE, field!(solver.max_step_s)).defaults_to(1e-3),
//! ```
//! A key without `defaults_to` is required; one whose field is an `Option` (`optional!(path,
//! absent)`, with `absent` the value in effect when it is left out) may be left out. A key of a
//! group of named tables (`[lading.NAME]`) names its field with `[]`: `field!(ladings[].mass_kg)`.
//! A new unit is one more [`Unit`] constant. A new section is one [`Section`] constant and, at
//! its place in the file order in `parse.rs`, one [`read_table`] call (or, for a table that also
//! holds text keys, [`read`] and [`known`]); a new group also lists its names in [`instances`].
//! Rules that tie keys together (`step_s <= t_end_s`) stay in `parse.rs`.

use super::curves::KMH;
use super::reader::Reader;
use super::Study;
use crate::error::InputError;
use crate::kernel::adaptive::DEFAULT_TOLERANCE_M;
use crate::model::param::Range;

/// The table a key is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// A table of its own: `[solver]` holds `solver.step_s`.
    Table(&'static str),
    /// Each named table of a group: `[lading.NAME]` holds `lading.upper.mass_t`.
    Each(&'static str),
}

impl Section {
    /// The section's name in the file (`solver`, `lading`).
    pub const fn name(self) -> &'static str {
        match self {
            Section::Table(name) | Section::Each(name) => name,
        }
    }
}

pub const STRIKING_CAR: Section = Section::Table("striking_car");
pub const STRUCK_CAR: Section = Section::Table("struck_car");
pub const CAR: Section = Section::Each("car");
pub const COUPLER: Section = Section::Table("coupler");
pub const COUPLING: Section = Section::Each("coupling");
pub const LADING: Section = Section::Each("lading");
pub const DRAFT_GEAR: Section = Section::Table("draft_gear");
pub const SOLVER: Section = Section::Table("solver");

/// A file unit: its name as `params` prints it and messages name it, and its conversion to SI.
/// The two directions are written out (not one factor) so that each is the exact operation the
/// study has always used (`mm * 1e-3` and `m * 1e3`, `kmh * KMH` and `m_s / KMH`).
#[derive(Clone, Copy)]
pub struct Unit {
    pub name: &'static str,
    pub to_si: fn(f64) -> f64,
    pub from_si: fn(f64) -> f64,
}

const fn si(name: &'static str) -> Unit {
    fn same(v: f64) -> f64 {
        v
    }
    Unit { name, to_si: same, from_si: same }
}

pub const T: Unit = Unit { name: "t", to_si: |t| t * 1e3, from_si: |kg| kg / 1e3 };
pub const KM_H: Unit = Unit { name: "km/h", to_si: |kmh| kmh * KMH, from_si: |m_s| m_s / KMH };
pub const MM: Unit = Unit { name: "mm", to_si: |mm| mm * 1e-3, from_si: |m| m * 1e3 };
pub const S: Unit = si("s");
pub const M: Unit = si("m");
pub const M_S: Unit = si("m/s");
pub const M_S2: Unit = si("m/s2");
pub const N_PER_M: Unit = si("N/m");
pub const KN: Unit = Unit { name: "kN", to_si: |kn| kn * 1e3, from_si: |n| n / 1e3 };
/// A ratio.
pub const ONE: Unit = si("1");

/// The field of a [`Study`] that holds a key's value, in SI; `i` is the index of the named table
/// for a key of a group ([`Section::Each`]), 0 otherwise. Written with [`field!`] or
/// [`optional!`].
#[derive(Clone, Copy)]
pub enum Field {
    /// Always holds a value: the file's, or the key's default.
    Value { get: fn(&Study, usize) -> &f64, set: fn(&mut Study, usize) -> &mut f64 },
    /// `None` when the key is left out; `absent` is the value in effect then (SI), which
    /// `params` lists.
    Optional {
        get: fn(&Study, usize) -> &Option<f64>,
        set: fn(&mut Study, usize) -> &mut Option<f64>,
        absent: fn(&Study, usize) -> f64,
    },
}

/// `field!(solver.step_s)`, `field!(ladings[].mass_kg)`: a [`Field::Value`] by its path in [`Study`].
macro_rules! field {
    ($($f:ident).+) => {
        Field::Value { get: |s, _| &s.$($f).+, set: |s, _| &mut s.$($f).+ }
    };
    ($group:ident [] $(. $f:ident)+) => {
        Field::Value { get: |s, i| &s.$group[i]$(.$f)+, set: |s, i| &mut s.$group[i]$(.$f)+ }
    };
}

/// `optional!(draft_gear.solid_travel_m, absent)`: a [`Field::Optional`] by its path in
/// [`Study`], with the function that gives its value in effect when left out.
macro_rules! optional {
    ($($f:ident).+, $absent:expr) => {
        Field::Optional { get: |s, _| &s.$($f).+, set: |s, _| &mut s.$($f).+, absent: $absent }
    };
    ($group:ident [] $(. $f:ident)+, $absent:expr) => {
        Field::Optional { get: |s, i| &s.$group[i]$(.$f)+, set: |s, i| &mut s.$group[i]$(.$f)+, absent: $absent }
    };
}

/// `seed_car!(0, mass_kg)`, `seed_car!(1, speed_m_s)`: a [`Field::Value`] of car 0 or 1 of the
/// line, the seed's `[striking_car]` and `[struck_car]` (a required key or one with a default, so
/// the speed is always given once its table is read; before, it reads NaN like every other field
/// of a study not read yet).
macro_rules! seed_car {
    ($c:literal, mass_kg) => {
        Field::Value { get: |s, _| &s.cars[$c].mass_kg, set: |s, _| &mut s.cars[$c].mass_kg }
    };
    ($c:literal, speed_m_s) => {
        Field::Value {
            get: |s, _| s.cars[$c].speed_m_s.as_ref().unwrap_or(&f64::NAN),
            set: |s, _| s.cars[$c].speed_m_s.get_or_insert(f64::NAN),
        }
    };
}

/// One numeric key of a study.
#[derive(Clone, Copy)]
pub struct Key {
    pub section: Section,
    /// The key in its table; its suffix names the unit (`mass_t`, `speed_kmh`).
    pub key: &'static str,
    pub unit: Unit,
    /// The values it may take, in its unit.
    pub range: Range,
    /// Its value when left out, in its unit; `None`: required (or, for a [`Field::Optional`],
    /// absent).
    pub default: Option<f64>,
    /// Why the range is what it is, for the error message; empty when the range says it all.
    pub why: &'static str,
    pub field: Field,
    /// Whether the study has the key (`railimpact params` lists it, `--set` and a case table may
    /// set it); `None`: always. The energy law's travel exponent exists only for a gear file of
    /// two loops or more.
    pub listed: Option<fn(&Study) -> bool>,
    /// For a key of a group, whether named table `i` has it; `None`: every table. A car's speed
    /// is a key only of the two cars at the impact (each carries its group's).
    pub listed_at: Option<fn(&Study, usize) -> bool>,
}

impl Key {
    /// A required key (or, with a [`Field::Optional`], one that may be left out).
    pub const fn new(section: Section, key: &'static str, unit: Unit, range: Range, field: Field) -> Key {
        Key { section, key, unit, range, default: None, why: "", field, listed: None, listed_at: None }
    }

    /// The key with a default, in its unit.
    pub const fn defaults_to(self, value: f64) -> Key {
        Key { default: Some(value), ..self }
    }

    /// The key with the reason for its range.
    pub const fn because(self, why: &'static str) -> Key {
        Key { why, ..self }
    }

    /// The key, present only in a study for which `listed` holds.
    pub const fn only_if(self, listed: fn(&Study) -> bool) -> Key {
        Key { listed: Some(listed), ..self }
    }

    /// The key, present only in the named tables `i` of a group for which `listed_at` holds.
    pub const fn only_at(self, listed_at: fn(&Study, usize) -> bool) -> Key {
        Key { listed_at: Some(listed_at), ..self }
    }

    /// Whether `study` has the key.
    pub fn is_listed(&self, study: &Study) -> bool {
        self.listed.is_none_or(|listed| listed(study))
    }

    /// Whether named table `i` of `study` has the key.
    pub fn is_listed_at(&self, study: &Study, i: usize) -> bool {
        self.is_listed(study) && self.listed_at.is_none_or(|listed| listed(study, i))
    }

    /// What a value must be: `must lie in (0, 10000] t`, `must be > 0 s`, then why.
    pub fn reason(&self) -> String {
        let unit = if self.unit.name == "1" { String::new() } else { format!(" {}", self.unit.name) };
        let why = if self.why.is_empty() { String::new() } else { format!(": {}", self.why) };
        format!("{}{unit}{why}", self.range.describe())
    }

    /// Its value in `study` (named table `i`), in its unit; a key left out gives the value in effect.
    pub fn value(&self, study: &Study, i: usize) -> f64 {
        let si = match self.field {
            Field::Value { get, .. } => *get(study, i),
            Field::Optional { get, absent, .. } => get(study, i).unwrap_or_else(|| absent(study, i)),
        };
        (self.unit.from_si)(si)
    }

    /// Stores `value` (in its unit; `None`: left out) into `study` (named table `i`). Returns
    /// false for `None` on a key that must have a value.
    fn store(&self, study: &mut Study, i: usize, value: Option<f64>) -> bool {
        match (self.field, value) {
            (Field::Value { set, .. }, Some(v)) => *set(study, i) = (self.unit.to_si)(v),
            (Field::Value { .. }, None) => return false,
            (Field::Optional { set, .. }, v) => *set(study, i) = v.map(self.unit.to_si),
        }
        true
    }

    /// Sets `value` (in its unit, already checked against the range).
    pub fn set(&self, study: &mut Study, i: usize, value: f64) {
        self.store(study, i, Some(value));
    }
}

/// The largest gear travel the curve file tabulates (m): the solid travel when none is given.
fn largest_travel_m(s: &Study, _: usize) -> f64 {
    s.draft_gear.loops.loops.iter().map(|l| l.peak_travel_m()).fold(0.0, f64::max)
}

/// The closing speed (m/s): the loop speed when none is given.
fn closing_speed_m_s(s: &Study, _: usize) -> f64 {
    s.closing_speed_m_s()
}

/// The energy law's travel exponent fitted to the loops: the exponent when none is given.
/// Only called for a study that has the key ([`has_speed_law`]).
fn fitted_travel_exponent(s: &Study, _: usize) -> f64 {
    crate::fit::SpeedLaw::fit(&s.draft_gear.loops).map_or(f64::NAN, |law| law.travel_exponent)
}

/// Whether the gear file has a speed law to fit: two loops or more.
fn has_speed_law(s: &Study) -> bool {
    crate::fit::SpeedLaw::fit(&s.draft_gear.loops).is_some()
}

/// Whether the study is the seed's line, `[striking_car]` into `[struck_car]`.
fn seed_line(s: &Study) -> bool {
    !s.car_by_car
}

/// A car's speed left out: 0 (only the first struck car may leave it out: the struck group stands).
fn standing(_: &Study, _: usize) -> f64 {
    0.0
}

/// Whether car `i` is one of the two at the impact, the only ones with a speed.
fn at_impact(s: &Study, i: usize) -> bool {
    i == s.impact || i == s.impact + 1
}

/// A lading's free space left out: not limited (the rail impact test then judges no shift).
fn unlimited(_: &Study, _: usize) -> f64 {
    f64::INFINITY
}

/// Whether lading `i` gives its free space (listed and settable only then: not given, it has no
/// finite value).
fn space_towards_given(s: &Study, i: usize) -> bool {
    s.ladings[i].space_towards_impact_m.is_some()
}
fn space_away_given(s: &Study, i: usize) -> bool {
    s.ladings[i].space_away_from_impact_m.is_some()
}

/// A car without brakes: no brake force.
fn no_brakes(_: &Study, _: usize) -> f64 {
    0.0
}

/// A coupling's slack left out: the coupler's.
fn coupler_slack_m(s: &Study, _: usize) -> f64 {
    s.coupler.slack_m
}

/// Whether the study has a line given car by car.
fn car_by_car(s: &Study) -> bool {
    s.car_by_car
}

/// Whether the study's couplers have slack that matters: a line given car by car, or latching.
fn has_couplers(s: &Study) -> bool {
    s.car_by_car || s.coupler.latching
}

/// Why a lading's free space cannot be negative.
const SPACE_WHY: &str = "the free distance from the lading to the car end or the next lading, in that direction";
/// Masses of cars and ladings (t).
const MASS_T: Range = Range::left_open(0.0, 1e4);
/// Speeds (km/h): yard couplings, with a wide margin; the struck car's either way.
const SPEED_KMH: Range = Range::closed(0.0, 60.0);
const SIGNED_SPEED_KMH: Range = Range::closed(-60.0, 60.0);
const LOOP_SPEED_KMH: Range = Range::left_open(0.0, 60.0);
/// The friction switching speed v0 (m/s): at most 1 cm/s, well below any impact speed of
/// interest (0.5 km/h is 0.14 m/s).
const V0_M_S: Range = Range::left_open(0.0, 0.01);
const V0_WHY: &str = "the seed's friction linearisation (eq. 4.4) needs a switching speed well below the impact speeds";
/// The factor on a gear's loop forces: a gear at most ten times softer or stiffer than its table.
const FORCE_SCALE: Range = Range::left_open(0.0, 10.0);
/// The energy law's travel exponent `a` (`docs/gear.md`).
const TRAVEL_EXPONENT: Range = Range::closed(0.0, 2.0);
const TRAVEL_EXPONENT_WHY: &str = "travel and force both grow with speed";
/// A coupler's free slack (mm): up to a quarter metre, far beyond worn draft components.
const SLACK_MM: Range = Range::closed(0.0, 250.0);
/// A car's brake force (kN): up to 1000 kN, beyond the retarding force of any set brakes.
const BRAKE_KN: Range = Range::closed(0.0, 1000.0);
const POSITIVE: Range = Range::POSITIVE;
const NON_NEGATIVE: Range = Range::NON_NEGATIVE;

/// Every numeric key of a study, grouped by section, sections in file order. The draft gear's
/// `loop_speed_kmh` is the impact speed whose tested loop is used (left out: the case's closing
/// speed); `solid_travel_mm` is one gear's travel at which it goes solid (left out: the largest
/// tabulated travel); the default `solid_stiffness_n_per_m`, per gear travel, is the RRS
/// simulator's structure stiffness after the gears close, `ck = 2e8` N/m on a joint's
/// compression, read per gear (`2 ck`; studies/data/README.md, docs/gear.md): a simulator's
/// parameter, not a measurement (the seed's cases state their earlier 1e9 N/m). `force_scale`
/// multiplies the loops' forces; `travel_exponent` is the energy law's (left out: the one fitted
/// to the loops), a key only of a file of two loops or more. The text key `speed_law` is read in
/// `parse.rs`.
#[rustfmt::skip]
pub const KEYS: &[Key] = &[
    Key::new(STRIKING_CAR, "mass_t",                  T,       MASS_T,           seed_car!(0, mass_kg)).only_if(seed_line),
    Key::new(STRIKING_CAR, "speed_kmh",               KM_H,    SPEED_KMH,        seed_car!(0, speed_m_s)).only_if(seed_line),
    Key::new(STRUCK_CAR,   "mass_t",                  T,       MASS_T,           seed_car!(1, mass_kg)).only_if(seed_line),
    Key::new(STRUCK_CAR,   "speed_kmh",               KM_H,    SIGNED_SPEED_KMH, seed_car!(1, speed_m_s)).defaults_to(0.0).only_if(seed_line),
    Key::new(CAR,          "mass_t",                  T,       MASS_T,           field!(cars[].mass_kg)).only_if(car_by_car),
    Key::new(CAR,          "speed_kmh",               KM_H,    SIGNED_SPEED_KMH, optional!(cars[].speed_m_s, standing))
        .only_if(car_by_car).only_at(at_impact),
    Key::new(CAR,          "brake_force_kn",          KN,      BRAKE_KN,         optional!(cars[].brake_force_n, no_brakes)).only_if(car_by_car),
    Key::new(COUPLER,      "slack_mm",                MM,      SLACK_MM,         field!(coupler.slack_m)).defaults_to(25.0).only_if(has_couplers),
    Key::new(COUPLING,     "slack_mm",                MM,      SLACK_MM,         optional!(couplings[].slack_m, coupler_slack_m)).only_if(car_by_car),
    Key::new(LADING,       "mass_t",                  T,       MASS_T,           field!(ladings[].mass_kg)),
    Key::new(LADING,       "space_towards_impact_m",  M,       NON_NEGATIVE,     optional!(ladings[].space_towards_impact_m, unlimited))
        .because(SPACE_WHY).only_at(space_towards_given),
    Key::new(LADING,       "space_away_from_impact_m", M,      NON_NEGATIVE,     optional!(ladings[].space_away_from_impact_m, unlimited))
        .because(SPACE_WHY).only_at(space_away_given),
    Key::new(DRAFT_GEAR,   "loop_speed_kmh",          KM_H,    LOOP_SPEED_KMH,   optional!(draft_gear.loop_speed_m_s, closing_speed_m_s)),
    Key::new(DRAFT_GEAR,   "solid_travel_mm",         MM,      POSITIVE,         optional!(draft_gear.solid_travel_m, largest_travel_m)),
    Key::new(DRAFT_GEAR,   "solid_stiffness_n_per_m", N_PER_M, POSITIVE,         field!(draft_gear.solid_stiffness_n_per_m)).defaults_to(4e8),
    Key::new(DRAFT_GEAR,   "switching_speed_m_s",     M_S,     POSITIVE,         field!(draft_gear.switching_speed_m_s)).defaults_to(1e-3),
    Key::new(DRAFT_GEAR,   "force_scale",             ONE,     FORCE_SCALE,      field!(draft_gear.law.force_scale)).defaults_to(1.0),
    Key::new(DRAFT_GEAR,   "travel_exponent",         ONE,     TRAVEL_EXPONENT,  optional!(draft_gear.law.travel_exponent, fitted_travel_exponent))
        .because(TRAVEL_EXPONENT_WHY).only_if(has_speed_law),
    Key::new(SOLVER,       "step_s",                  S,       POSITIVE,         field!(solver.step_s)).defaults_to(1e-5),
    Key::new(SOLVER,       "tolerance_m",             M,       POSITIVE,         field!(solver.tolerance_m)).defaults_to(DEFAULT_TOLERANCE_M),
    Key::new(SOLVER,       "friction_switching_speed_m_s", M_S, V0_M_S,          field!(solver.friction_switching_speed_m_s))
        .defaults_to(1e-3).because(V0_WHY),
    Key::new(SOLVER,       "t_end_s",                 S,       POSITIVE,         field!(solver.t_end_s)).defaults_to(2.0),
    Key::new(SOLVER,       "settle_time_s",           S,       NON_NEGATIVE,     field!(solver.settle_time_s)).defaults_to(0.01),
    Key::new(SOLVER,       "energy_tolerance",        ONE,     POSITIVE,         field!(solver.energy_tolerance)).defaults_to(1e-3),
    Key::new(SOLVER,       "gravity_m_s2",            M_S2,    POSITIVE,         field!(solver.gravity_m_s2)).defaults_to(9.81),
    Key::new(SOLVER,       "output_interval_s",       S,       POSITIVE,         field!(solver.output_interval_s)).defaults_to(1e-3),
];

/// The rows of `section`, with their indices into [`KEYS`].
pub fn rows(section: Section) -> impl Iterator<Item = (usize, &'static Key)> {
    KEYS.iter().enumerate().filter(move |(_, k)| k.section == section)
}

/// The sections of [`KEYS`], in file order.
pub fn sections() -> Vec<Section> {
    let mut v: Vec<Section> = KEYS.iter().map(|k| k.section).collect();
    v.dedup();
    v
}

/// Whether `name` is a table of its own in [`KEYS`] (`--set` may create it).
pub fn is_section(name: &str) -> bool {
    KEYS.iter().any(|k| matches!(k.section, Section::Table(n) if n == name))
}

/// The row of `section.key`. Panics on a key the table does not have: the study code asks only
/// for its own keys.
pub fn row(section: Section, key: &str) -> usize {
    rows(section).find(|(_, k)| k.key == key).map(|(r, _)| r).expect("a key of the table")
}

/// The names of the tables of `group` in `study`, in file order.
pub fn instances<'s>(study: &'s Study, group: &str) -> Vec<&'s str> {
    match group {
        "lading" => study.ladings.iter().map(|l| l.name.as_str()).collect(),
        "car" => study.cars.iter().map(|c| c.name.as_str()).collect(),
        "coupling" => study.couplings.iter().map(|c| c.name.as_str()).collect(),
        other => unreachable!("group `{other}` of the key table lists no instances"),
    }
}

/// The keys a table of `section` may hold: `text` (the keys read by hand, first) and the rows.
pub fn known(section: Section, text: &[&'static str]) -> Vec<&'static str> {
    text.iter().copied().chain(rows(section).map(|(_, k)| k.key)).collect()
}

/// Reads the keys of `section` from table `t` into `study` (named table `i` of a group, 0
/// otherwise): each checked against its range, a left-out one set to its default.
pub fn read(t: &Reader, section: Section, study: &mut Study, i: usize) -> Result<(), InputError> {
    for (_, key) in rows(section) {
        let value = match t.number(key.key)? {
            Some(v) if key.range.contains(v) => Some(v),
            Some(_) => return Err(t.bad(key.key, t.raw(key.key).expect("read above"), &key.reason())),
            None => key.default,
        };
        if !key.store(study, i, value) {
            return Err(t.missing(key.key));
        }
    }
    Ok(())
}

/// Reads table `section` of the file's root, which holds only keys of the table, into `study`.
/// A table left out reads as empty unless `required`.
pub fn read_table(root: &Reader, section: Section, required: bool, study: &mut Study) -> Result<(), InputError> {
    let empty = toml::Table::new();
    let name = section.name();
    let t = match root.table(name)? {
        Some(t) => t,
        None if required => return Err(root.missing(name)),
        None => root.empty_table(name, &empty),
    };
    read(&t, section, study, 0)?;
    t.finish(&known(section, &[]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{parse_study, ParamId};
    use std::path::Path;

    /// The smallest study: only the required keys, so every other key takes its default.
    fn minimal() -> Study {
        let text = "[striking_car]\nmass_t = 80\nspeed_kmh = 6\n[struck_car]\nmass_t = 20\n\
                    [lading.crate]\nmass_t = 10\non = \"struck_car\"\nmu = 0.3\n\
                    [draft_gear]\ncurves = \"data/mt2_draft_gear.csv\"\n";
        let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
        parse_study(text, "minimal.toml", &studies, &[]).expect("a valid study")
    }

    #[test]
    fn rows_are_grouped_by_section_and_defaults_lie_in_their_ranges() {
        let sections = sections();
        for (i, s) in sections.iter().enumerate() {
            assert!(!sections[i + 1..].contains(s), "the rows of {s:?} are split");
        }
        for k in KEYS {
            if let Some(d) = k.default {
                assert!(k.range.contains(d), "{}.{}: default {d} outside its range", k.section.name(), k.key);
            }
        }
    }

    #[test]
    fn every_field_of_a_study_is_filled_by_a_row() {
        // The parser starts from NaN everywhere: a field no row fills would show here.
        let s = minimal();
        assert!(!format!("{s:?}").contains("NaN"), "{s:?}");
        assert_eq!(s.solver.step_s, 1e-5);
        assert_eq!(s.struck_speed_m_s(), 0.0);
        assert_eq!((s.draft_gear.loop_speed_m_s, s.draft_gear.solid_travel_m), (None, None));
    }

    /// The smallest line given car by car, with a coupling of its own slack.
    fn minimal_line() -> Study {
        let text = "[car.a]\nmass_t = 80\nspeed_kmh = 6\n[car.b]\nmass_t = 20\nbrake_force_kn = 10\n\
                    [car.c]\nmass_t = 20\n[consist]\norder = [\"a\", \"b\", \"c\"]\nimpact_after = \"a\"\n\
                    [coupling.bc]\nbetween = [\"b\", \"c\"]\nslack_mm = 30\n\
                    [lading.crate]\nmass_t = 10\non = \"b\"\nmu = 0.3\n\
                    space_towards_impact_m = 0.4\nspace_away_from_impact_m = 0.3\n\
                    [draft_gear]\ncurves = \"data/mt2_draft_gear.csv\"\n";
        let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
        parse_study(text, "minimal_line.toml", &studies, &[]).expect("a valid study")
    }

    #[test]
    fn each_row_sets_its_own_field_and_no_other() {
        let mut seen = vec![false; KEYS.len()];
        for base in [minimal(), minimal_line()] {
            for (row, k) in KEYS.iter().enumerate() {
                // A value inside the range, different from the current one.
                let id = ParamId::Key { row, index: 0 };
                let Some(name) = base.params().into_iter().find(|p| p.id == id).map(|p| p.name) else {
                    continue;
                };
                seen[row] = true;
                let old = k.value(&base, 0);
                let new = if k.range.contains(old * 0.5) && old != 0.0 { old * 0.5 } else { k.range.lo + 1e-3 };
                let mut s = base.clone();
                s.set_param(id, new).expect("in range");
                for (p, q) in base.params().iter().zip(s.params()) {
                    // A key left out reads as a value derived from others (the loop speed is the
                    // closing speed, a coupling's slack the coupler's): it may move.
                    let derived = match p.id {
                        ParamId::Key { row, index } => {
                            matches!(KEYS[row].field, Field::Optional { get, .. } if get(&base, index).is_none())
                        }
                        ParamId::Element { .. } | ParamId::Coupling { .. } => false,
                    };
                    if p.name == name {
                        assert!((q.value - new).abs() <= 1e-12 * new.abs(), "{name}: set {new}, reads {}", q.value);
                    } else if !derived {
                        assert_eq!(p.value.to_bits(), q.value.to_bits(), "setting {name} moved {}", p.name);
                    }
                }
            }
        }
        for (row, k) in KEYS.iter().enumerate() {
            assert!(seen[row], "{}.{} is listed in neither minimal study", k.section.name(), k.key);
        }
    }

    #[test]
    fn messages_name_the_range_the_unit_and_why() {
        let key = |s, k| &KEYS[row(s, k)];
        assert_eq!(key(STRIKING_CAR, "mass_t").reason(), "must lie in (0, 10000] t");
        assert_eq!(key(SOLVER, "settle_time_s").reason(), "must be >= 0 s");
        assert_eq!(key(SOLVER, "energy_tolerance").reason(), "must be > 0");
        assert!(key(SOLVER, "friction_switching_speed_m_s").reason().starts_with("must lie in (0, 0.01] m/s: "));
        let mut s = minimal();
        let id = s.param_id("struck_car.speed_kmh").expect("listed");
        assert_eq!(s.set_param(id, -61.0), Err("must lie in [-60, 60] km/h".to_string()));
    }
}
