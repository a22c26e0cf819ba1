//! Study files: one impact configuration per TOML file, read, overridden and validated into SI.
//!
//! In: a study path and `--set NAME=VALUE` overrides. Out: a [`Study`] whose every number has been
//! checked (positive masses, finite speeds, `μ >= 0`, …) and converted to SI, with its draft-gear
//! loops loaded. Keys carry their unit (`mass_t`, `speed_kmh`, `k_n_per_m`); a parameter's name is
//! its dotted path in the file (`striking_car.speed_kmh`, `lading.upper.mu`). Every error names
//! the file (or `--set`), the key and the value; see [`crate::error::InputError`].

pub mod curves;
pub mod params;
mod parse;
pub mod random;
mod reader;

pub use curves::{GearLoop, GearLoops};
pub use params::{Param, ParamId};
pub use parse::{apply_override, load_study, parse_study};

/// A car: the striking car or the struck car.
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    pub mass_kg: f64,
    /// Speed before impact along +x (m/s).
    pub speed_m_s: f64,
}

/// A lading standing on the struck car or on another lading.
#[derive(Debug, Clone, PartialEq)]
pub struct Lading {
    pub name: String,
    pub mass_kg: f64,
    /// Body index of the support (1 = struck car, 2 + j = lading j).
    pub support: usize,
    /// Friction coefficient of the contact with the support.
    pub mu: f64,
    /// Spring stiffness of the contact with the support (N/m).
    pub k_n_per_m: f64,
    /// Damping of the contact with the support (N s/m).
    pub c_n_s_per_m: f64,
}

/// A spring-damper between two bodies (strap, blocking, cushion), seed eq. 3.4.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    pub a: usize,
    pub b: usize,
    pub k_n_per_m: f64,
    pub c_n_s_per_m: f64,
}

/// The draft gears (two equal ones in series).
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
}

/// Integrator and stopping settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Solver {
    /// RK4 step `h` (s).
    pub step_s: f64,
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
    pub striking_car: Car,
    pub struck_car: Car,
    pub ladings: Vec<Lading>,
    pub links: Vec<Link>,
    pub draft_gear: DraftGear,
    pub solver: Solver,
    /// Parameters given as distributions, in file order (their nominal value is the mean).
    pub random: Vec<random::RandomInput>,
    /// How the random inputs are sampled.
    pub sampling: random::Sampling,
    /// Thresholds of interest by per-case output name (`[thresholds]`).
    pub thresholds: Vec<(String, Vec<f64>)>,
}

impl Study {
    /// Name of body `b` as used in column names (`striking_car`, `struck_car`, `lading_1`, …).
    pub fn body_column_name(b: usize) -> String {
        match b {
            0 => "striking_car".into(),
            1 => "struck_car".into(),
            _ => format!("lading_{}", b - 1),
        }
    }

    /// Name of body `b` as written in the study file.
    pub fn body_name(&self, b: usize) -> &str {
        match b {
            0 => "striking_car",
            1 => "struck_car",
            _ => &self.ladings[b - 2].name,
        }
    }

    /// Weight borne by each lading's contact with its support: its own and everything on it (N).
    pub fn normal_force_n(&self) -> Vec<f64> {
        let n = self.ladings.len();
        let mut carried: Vec<f64> = self.ladings.iter().map(|l| l.mass_kg).collect();
        // Supports form a tree rooted at the struck car (validated); pass masses down it.
        for j in 0..n {
            let mut s = self.ladings[j].support;
            while s >= 2 {
                carried[s - 2] += self.ladings[j].mass_kg;
                s = self.ladings[s - 2].support;
            }
        }
        carried.iter().map(|m| m * self.solver.gravity_m_s2).collect()
    }
}
