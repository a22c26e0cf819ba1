//! Study files: one impact configuration per TOML file, read, overridden and validated into SI.
//!
//! In: a study path and `--set NAME=VALUE` overrides. Out: a [`Study`] whose every number has been
//! checked (positive masses, finite speeds, `μ >= 0`, …) and converted to SI, with its draft-gear
//! loops loaded. Keys carry their unit (`mass_t`, `speed_kmh`, `k_n_per_m`); a parameter's name is
//! its dotted path in the file (`striking_car.speed_kmh`, `lading.upper.mu`). Every error names
//! the file (or `--set`), the key and the value; see [`crate::error::InputError`].
//!
//! Two kinds of table declare the numeric keys, each once: the study's own keys (cars, lading
//! masses, draft gear, solver) in [`keys::KEYS`], and each element's in its model file. Both drive
//! parsing (`parse`, `elements`), listing and setting ([`params`]), the support check of a
//! distribution ([`random`], with `dist_table` reading a `dist` table into a typed distribution)
//! and the messages. [`setup`] (in `kernel_setup`) turns a validated study into kernel input.

pub mod cases;
pub mod curves;
mod dist_table;
mod elements;
mod kernel_setup;
pub mod keys;
mod line;
pub mod params;
mod parse;
pub mod random;
mod reader;

pub use cases::CaseTable;
pub use kernel_setup::{gear_fit, setup, topology, SetupCache};
pub use params::{Param, ParamId};
pub use parse::{apply_override, load_study, parse_study};

use crate::fit::GearLoops;

use crate::model::coupling::CouplingKind;
use crate::model::element::Attach;
use crate::model::Kind;

/// A car of the line: one of a line given car by car (`[car.NAME]`; its keys: the `[car]` rows of
/// [`keys::KEYS`]), or one of the seed's two, `[striking_car]` and `[struck_car]` (their rows).
#[derive(Debug, Clone, PartialEq)]
pub struct LineCar {
    pub name: String,
    pub mass_kg: f64,
    /// Its group's speed before impact along +x (m/s): only on the car at the impact (the
    /// striking group's, required) and on the first struck car (the struck group's, default 0).
    /// Read through [`Study::striking_speed_m_s`] and [`Study::struck_speed_m_s`], the striking
    /// group's set through [`Study::set_impact_speed_m_s`]: the study holds each speed here only.
    pub speed_m_s: Option<f64>,
    /// The largest force of its brakes (N); `None`: no brakes.
    pub brake_force_n: Option<f64>,
}

/// The couplers of the line (`[coupler]`).
#[derive(Debug, Clone, PartialEq)]
pub struct CouplerInput {
    /// `mode = "latching"` (true) or `"buff_only"`.
    pub latching: bool,
    /// Free slack of every coupler (m), unless a `[coupling.NAME]` table says otherwise.
    pub slack_m: f64,
    /// `slack_start = "stretched"` (true: couplings within a group start at `s = −slack`) or
    /// `"bunched"` (`s = 0`).
    pub stretched: bool,
    /// `kind = "aar" | "cushioning" | "buffers"`: every coupling's unless its own table says.
    pub kind: CouplingKind,
    /// The kind's parameters, in its table's order and its file units (every one given or
    /// defaulted).
    pub values: Vec<Option<f64>>,
}

/// One coupling whose slack differs (`[coupling.NAME]`, `between = [A, B]`).
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingInput {
    pub name: String,
    /// The coupling between car `after` and car `after + 1` of the line.
    pub after: usize,
    /// Its slack (m); `None`: the coupler's.
    pub slack_m: Option<f64>,
    /// Its kind; `None`: the coupler's.
    pub kind: Option<CouplingKind>,
    /// Its own values of its kind's parameters (file units; `None`: the coupler's if the kind is
    /// the coupler's, else the default).
    pub values: Vec<Option<f64>>,
}

/// A lading standing on a car or on another lading. Its contact with the support is
/// the friction element of the same index in [`Study::elements`].
#[derive(Debug, Clone, PartialEq)]
pub struct Lading {
    pub name: String,
    pub mass_kg: f64,
    /// Body index of the support (a car `c` = `c`, lading `j` = `n_cars + j`; in the seed's line
    /// 1 = struck car, 2 + j = lading j).
    pub support: usize,
    /// The free distance it may shift towards its car's impacted end, and away from it, before
    /// it meets the car end or the next lading (m; `space_towards_impact_m`,
    /// `space_away_from_impact_m`): what the rail impact test's verdict measures its shift
    /// against. `None`: not given, no limit.
    pub space_towards_impact_m: Option<f64>,
    pub space_away_from_impact_m: Option<f64>,
}

/// An element of the model as a study places it: its kind, the bodies it joins, and its parameter
/// values in file units (in the order of the kind's parameter table).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementInput {
    pub kind: Kind,
    /// Dotted prefix of its keys: `lading.lower` (a contact), `link.strap`, `securement.front`.
    pub prefix: String,
    /// Its name in output columns (the last part of the prefix).
    pub name: String,
    /// Body index of the anchor (a contact's support, a link's first body).
    pub anchor: usize,
    /// Body index of the body it acts on (a lading, or a link's second body).
    pub body: usize,
    /// +1: restrains motion towards the impact; −1: away from it (directed elements only).
    pub sign: f64,
    /// Values in file units; `None` for an optional parameter that is absent.
    pub values: Vec<Option<f64>>,
}

impl ElementInput {
    /// The value of parameter `key` in file units, if the element has it.
    pub fn value_of(&self, key: &str) -> Option<f64> {
        self.kind.params().iter().position(|p| p.key == key).and_then(|i| self.values[i])
    }

    /// Values in SI, an absent optional one as `+∞`.
    pub fn si_values(&self) -> Vec<f64> {
        self.kind.params().iter().zip(&self.values).map(|(p, v)| v.map_or(f64::INFINITY, |v| v * p.to_si)).collect()
    }
}

/// The draft gears (two equal ones in series); its numbers are the `[draft_gear]` rows of
/// [`keys::KEYS`].
#[derive(Debug, Clone, PartialEq)]
pub struct DraftGear {
    /// The curve file, resolved against the study file's folder.
    pub curves_path: std::path::PathBuf,
    /// The tested loops read from it.
    pub loops: GearLoops,
    /// Impact speed whose loop is used (m/s); `None`: the case's closing speed.
    pub loop_speed_m_s: Option<f64>,
    /// Travel of one gear at which it goes solid (m); `None`: the largest tabulated travel.
    pub solid_travel_m: Option<f64>,
    /// Stiffness past the solid travel (N/m).
    pub solid_stiffness_n_per_m: f64,
    /// Branch switching speed `v_g` of the regularised hysteresis (m/s).
    pub switching_speed_m_s: f64,
    /// The rule outside the tested speeds, the factor on the loops' forces, the energy law's
    /// travel exponent ([`crate::fit::LawOptions`]).
    pub law: crate::fit::LawOptions,
}

/// Integrator and stopping settings: `method`, and the `[solver]` rows of [`keys::KEYS`] (their
/// ranges and defaults are there).
#[derive(Debug, Clone, PartialEq)]
pub struct Solver {
    /// The integrator (`method = "rk4"` or `"adaptive"`).
    pub method: crate::kernel::Method,
    /// RK4 step `h` (s); method `rk4` only.
    pub step_s: f64,
    /// Local error tolerance on positions (m); method `adaptive` only.
    pub tolerance_m: f64,
    /// Friction switching speed `v0` of seed eq. 4.4 (m/s).
    pub friction_switching_speed_m_s: f64,
    /// Latest end of a case (s).
    pub t_end_s: f64,
    /// How long the rest criterion must hold to end a case (s).
    pub settle_time_s: f64,
    /// Allowed energy residual as a fraction of the initial kinetic energy.
    pub energy_tolerance: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity_m_s2: f64,
    /// Sampling interval of `--trace` output (s).
    pub output_interval_s: f64,
}

/// A validated study, SI units throughout.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The file it came from, as given.
    pub file: String,
    pub title: String,
    /// The line of cars, in line order along +x: the cars given car by car, or the seed's two,
    /// `striking_car` into `struck_car`.
    pub cars: Vec<LineCar>,
    /// Whether the line was given car by car (`[car.NAME]`, `[consist]`); false: the seed's form,
    /// `[striking_car]` into `[struck_car]`, which keeps the seed's keys, defaults (a `buff_only`
    /// coupler, ladings on `struck_car`) and output columns.
    pub car_by_car: bool,
    /// The impact coupling follows car `impact` (0 in the seed's line).
    pub impact: usize,
    pub coupler: CouplerInput,
    pub couplings: Vec<CouplingInput>,
    pub ladings: Vec<Lading>,
    /// Every element: the ladings' contacts (lading `j`'s is element `j`), then the links, then
    /// the securement, in file order.
    pub elements: Vec<ElementInput>,
    pub draft_gear: DraftGear,
    pub solver: Solver,
    /// Parameters given as distributions, in file order (their nominal value is the mean).
    pub random: Vec<random::RandomInput>,
    /// How the random inputs are sampled.
    pub sampling: random::Sampling,
    /// Thresholds of interest by per-case output name (`[thresholds]`).
    pub thresholds: Vec<(String, Vec<f64>)>,
}

impl Solver {
    /// The integrator as reports name it: `adaptive (Rosenbrock 2(3)), tolerance 1e-5 m` or
    /// `rk4, h = 1e-5 s`.
    pub fn describe(&self) -> String {
        match self.method {
            crate::kernel::Method::Adaptive => {
                format!("adaptive (Rosenbrock 2(3)), tolerance {:e} m", self.tolerance_m)
            }
            crate::kernel::Method::Rk4 => format!("rk4, h = {:e} s", self.step_s),
        }
    }
}

impl Study {
    /// A digest of everything that decides the cases' results: every parameter and distribution
    /// after `--set`, the elements, the loops read from the curve file, the solver settings, the
    /// sampling and the thresholds. The paths the study and the curve file were given by are left
    /// out, so a shard run from another folder still matches.
    pub fn model_digest(&self) -> String {
        let mut s = self.clone();
        s.file = String::new();
        s.draft_gear.curves_path = std::path::PathBuf::new();
        crate::digest::digest(format!("{s:?}").as_bytes())
    }

    /// The number of cars of the line (2 in the seed's line).
    pub fn n_cars(&self) -> usize {
        self.cars.len()
    }

    /// The striking group's speed (m/s): the impact speed.
    pub fn striking_speed_m_s(&self) -> f64 {
        self.cars[self.impact].speed_m_s.unwrap_or(0.0)
    }

    /// The struck group's speed (m/s).
    pub fn struck_speed_m_s(&self) -> f64 {
        self.cars[self.impact + 1].speed_m_s.unwrap_or(0.0)
    }

    /// The closing speed of the impact coupling before impact (m/s).
    pub fn closing_speed_m_s(&self) -> f64 {
        self.striking_speed_m_s() - self.struck_speed_m_s()
    }

    /// The mass of the car at the impact on the striking side (kg).
    pub fn striking_mass_kg(&self) -> f64 {
        self.cars[self.impact].mass_kg
    }

    /// The mass of the first struck car (kg).
    pub fn struck_mass_kg(&self) -> f64 {
        self.cars[self.impact + 1].mass_kg
    }

    /// Name of body `b` as written in the study file.
    pub fn body_name(&self, b: usize) -> &str {
        match self.cars.get(b) {
            Some(car) => &car.name,
            None => &self.ladings[b - self.n_cars()].name,
        }
    }

    /// Sets the striking group's speed (m/s), in a line given car by car or in the seed's line:
    /// the one setter of the impact speed.
    pub fn set_impact_speed_m_s(&mut self, speed_m_s: f64) {
        let impact = self.impact;
        self.cars[impact].speed_m_s = Some(speed_m_s);
    }

    /// The kind of coupling `k` (between car `k` and car `k + 1`).
    pub fn coupling_kind(&self, k: usize) -> CouplingKind {
        self.couplings.iter().find(|c| c.after == k).and_then(|c| c.kind).unwrap_or(self.coupler.kind)
    }

    /// The SI values of coupling `k`'s kind parameters: its own, else the coupler's (same
    /// kind), else the default.
    pub fn coupling_si(&self, k: usize) -> Vec<f64> {
        let kind = self.coupling_kind(k);
        let own = self.couplings.iter().find(|c| c.after == k);
        let inherit = kind == self.coupler.kind;
        kind.params()
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                let mine = own.and_then(|c| c.values.get(i).copied().flatten());
                let shared = if inherit { self.coupler.values.get(i).copied().flatten() } else { None };
                mine.or(shared).or(spec.default).map_or(f64::INFINITY, |v| v * spec.to_si)
            })
            .collect()
    }

    /// The car lading `j` ultimately stands on.
    pub fn lading_car(&self, j: usize) -> usize {
        let nc = self.n_cars();
        let mut b = self.ladings[j].support;
        while b >= nc {
            b = self.ladings[b - nc].support;
        }
        b
    }

    /// The normal force on each lading's friction contact (N): the weight of the lading and of
    /// everything stacked on it, plus the clamping force of the top-over lashings over it or over
    /// anything stacked on it.
    pub fn normal_force_n(&self) -> Vec<f64> {
        let mut mass_kg: Vec<f64> = self.ladings.iter().map(|l| l.mass_kg).collect();
        let mut clamp_n = vec![0.0; self.ladings.len()];
        let nc = self.n_cars();
        for e in self.elements.iter().filter(|e| e.kind.attach() == Attach::Lading) {
            clamp_n[e.body - nc] += e.kind.clamping_force_n(&e.si_values());
        }
        let own = (mass_kg.clone(), clamp_n.clone());
        // Supports form trees rooted at the cars (validated); pass the loads down them.
        for j in 0..self.ladings.len() {
            let mut s = self.ladings[j].support;
            while s >= nc {
                mass_kg[s - nc] += own.0[j];
                clamp_n[s - nc] += own.1[j];
                s = self.ladings[s - nc].support;
            }
        }
        mass_kg.iter().zip(&clamp_n).map(|(m, c)| m * self.solver.gravity_m_s2 + c).collect()
    }
}
