//! The per-case outputs and their column names, which every command and later file keeps.
//!
//! Columns: `slip_lading_<i>_m` (max |x_i − x_c|, lading i counted from 1 in study order),
//! `slip_on_support_<i>_m` (max |x_i − x_support|), `final_slip_lading_<i>_m` and
//! `final_slip_on_support_<i>_m` (signed, at the end; negative = the lading has moved towards the
//! impacted end of the struck car, i.e. lags behind it), `max_gear_travel_m`,
//! `peak_coupler_force_n`, `peak_accel_<body>_m_s2` (body = `striking_car`, `struck_car`,
//! `lading_<i>`), `energy_residual_j`, `initial_energy_j`, `end_time_s`, `steps`, `status`.

use super::case::{code, Track};
use crate::model::system::{Topology, FIRST_LADING, STRUCK_CAR};
use crate::study::Study;

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Came to rest before `t_end` with a closed energy balance.
    Ok,
    /// A non-finite state, or an energy residual over tolerance.
    Unstable,
    /// Still moving at `t_end`.
    NotSettled,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Unstable => "unstable",
            Status::NotSettled => "not_settled",
        }
    }
    fn from_code(c: f64) -> Status {
        if c == code::OK {
            Status::Ok
        } else if c == code::NOT_SETTLED {
            Status::NotSettled
        } else {
            Status::Unstable
        }
    }
}

/// The outputs of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseOutputs {
    pub status: Status,
    pub slip_lading_m: Vec<f64>,
    pub slip_on_support_m: Vec<f64>,
    pub final_slip_lading_m: Vec<f64>,
    pub final_slip_on_support_m: Vec<f64>,
    pub max_gear_travel_m: f64,
    pub peak_coupler_force_n: f64,
    pub peak_accel_m_s2: Vec<f64>,
    pub energy_residual_j: f64,
    pub initial_energy_j: f64,
    pub end_time_s: f64,
    pub steps: u64,
}

impl CaseOutputs {
    /// Collects one lane's outputs from its track and final state.
    pub fn from_track(topo: &Topology, track: &Track<f64>, y: &[f64], step_s: f64) -> Self {
        let xc = y[topo.x(STRUCK_CAR)];
        let final_slip_lading_m = (0..topo.n_ladings()).map(|j| y[topo.x(FIRST_LADING + j)] - xc).collect();
        let final_slip_on_support_m =
            topo.support.iter().enumerate().map(|(j, &s)| y[topo.x(FIRST_LADING + j)] - y[topo.x(s)]).collect();
        CaseOutputs {
            status: Status::from_code(track.status),
            slip_lading_m: track.max_slip_lading_m.clone(),
            slip_on_support_m: track.max_slip_on_support_m.clone(),
            final_slip_lading_m,
            final_slip_on_support_m,
            max_gear_travel_m: track.max_gear_travel_m,
            peak_coupler_force_n: track.peak_coupler_force_n,
            peak_accel_m_s2: track.peak_accel_m_s2.clone(),
            energy_residual_j: track.energy_residual_j,
            initial_energy_j: track.initial_energy_j,
            end_time_s: track.steps * step_s,
            steps: track.steps as u64,
        }
    }

    /// Numeric outputs as `(column name, value)`, in the documented order (`status` excluded).
    pub fn numeric_columns(&self) -> Vec<(String, f64)> {
        let mut c = Vec::new();
        let per_lading = |c: &mut Vec<(String, f64)>, stem: &str, v: &[f64]| {
            for (j, x) in v.iter().enumerate() {
                c.push((format!("{stem}_{}_m", j + 1), *x));
            }
        };
        per_lading(&mut c, "slip_lading", &self.slip_lading_m);
        per_lading(&mut c, "slip_on_support", &self.slip_on_support_m);
        per_lading(&mut c, "final_slip_lading", &self.final_slip_lading_m);
        per_lading(&mut c, "final_slip_on_support", &self.final_slip_on_support_m);
        c.push(("max_gear_travel_m".into(), self.max_gear_travel_m));
        c.push(("peak_coupler_force_n".into(), self.peak_coupler_force_n));
        for (b, a) in self.peak_accel_m_s2.iter().enumerate() {
            c.push((format!("peak_accel_{}_m_s2", Study::body_column_name(b)), *a));
        }
        c.push(("energy_residual_j".into(), self.energy_residual_j));
        c.push(("initial_energy_j".into(), self.initial_energy_j));
        c.push(("end_time_s".into(), self.end_time_s));
        c.push(("steps".into(), self.steps as f64));
        c
    }
}
