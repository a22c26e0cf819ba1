//! The per-case outputs and their column names, which every command and later file keeps.
//!
//! Columns, in this order: `slip_lading_<i>_m` (max |x_i − x_c|, lading i counted from 1 in study
//! order), `slip_on_support_<i>_m` (max |x_i − x_support|), `final_slip_lading_<i>_m` and
//! `final_slip_on_support_<i>_m` (signed, at the end; negative = the lading has moved towards the
//! impacted end of the struck car, i.e. lags behind it), `max_gear_travel_m`,
//! `peak_coupler_force_n`, `peak_accel_<body>_m_s2` (body = `striking_car`, `struck_car`,
//! `lading_<i>`), `energy_residual_j`, `initial_energy_j`, `end_time_s`, `steps`; then the signed
//! extremes `slip_towards_impact_lading_<i>_m` (max of x_c − x_i, >= 0) and
//! `slip_away_from_impact_lading_<i>_m` (max of x_i − x_c, >= 0); the work terms `work_gear_j`,
//! `work_friction_j`, `work_damping_j`, `work_lashing_break_j`, and `work_plastic_j` (yielding
//! and crushing) where an element can deform; the 0/1 flags
//! `loop_speed_extrapolated` (a coupling picked its loop at a speed outside the tested loops,
//! whose nearest one was used) and `gear_solid` (a gear or buffer closed past its solid travel,
//! `CouplingLaw::solid_travel_m`); and each element's outputs,
//! `peak_force_<NAME>_n`, `broken_<NAME>`, `broken_free_<NAME>`, `yielded_<NAME>`,
//! `permanent_stretch_<NAME>_m` and `crushed_depth_<NAME>_m` as its kind and parameters give
//! them (`model::element::Output`); then, for a line given car by car (more than two
//! cars, or brakes; `Topology::per_coupling_outputs`), `work_brake_j` and, per coupling `i`
//! counted from the impact end (1 = the impact coupling, then the struck group's away from it,
//! then the striking group's away from it), `peak_coupler_force_<i>_n` (largest buff force),
//! `peak_draft_force_<i>_n` (largest draft force), `max_gear_travel_<i>_m` (largest travel of
//! one gear or buffer in buff or draft) and the largest value of each of its kind's internal
//! states (`max_unit_stroke_<i>_m`: `CouplingLaw::STATE_OUTPUTS`). `peak_coupler_force_n` is the largest buff force of any coupling,
//! `max_gear_travel_m` the largest travel of any, and a car's acceleration column is named after
//! the car (`peak_accel_<CAR>_m_s2`). Slips are measured from the lading's own car, "towards the
//! impact" towards that car's impacted end (a final slip is negative towards it). `status` is
//! kept apart as a [`Status`].

use super::control::Method;
use super::setup::Setup;
use super::track::towards_impact;
use super::track::{code, Track};
use crate::model::element::{Output, COEFFS};
use crate::model::system::Topology;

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
    pub const ALL: [Status; 3] = [Status::Ok, Status::Unstable, Status::NotSettled];

    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Unstable => "unstable",
            Status::NotSettled => "not_settled",
        }
    }
    /// The status called `s` in an output file.
    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| x.as_str() == s)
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

/// The state a case ended in, kept for a case that continues from it (the next impact of a
/// test sequence: `Setup::keep_end`): the final state vector and every element's coefficients
/// (a lashing's stretch, a broken element's flag).
#[derive(Debug, Clone, PartialEq)]
pub struct EndState {
    pub y: Vec<f64>,
    pub elements: Vec<[f64; COEFFS]>,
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
    /// Steps tried, accepted or rejected (adaptive method; = `steps` for RK4). Not a column.
    pub trial_steps: u64,
    /// The adaptive step collapsed below its floor: why the case is unstable. Not a column.
    pub step_collapsed: bool,
    pub slip_towards_impact_m: Vec<f64>,
    pub slip_away_from_impact_m: Vec<f64>,
    pub work_gear_j: f64,
    pub work_friction_j: f64,
    pub work_damping_j: f64,
    pub work_lashing_break_j: f64,
    pub loop_speed_extrapolated: bool,
    pub gear_solid: bool,
    /// `max |f|` of each element (N), in topology order.
    pub element_peak_force_n: Vec<f64>,
    /// Whether each element broke.
    pub element_broken: Vec<bool>,
    /// Each element's permanent deformation (m): a lashing's stretch, a blocking's crushed depth.
    pub element_permanent_m: Vec<f64>,
    /// Work dissipated in yielding and crushing (J); a column only where an element can deform.
    pub work_plastic_j: f64,
    /// Work dissipated by the brakes (J).
    pub work_brake_j: f64,
    /// Per coupling, in output order (from the impact end): the largest buff force (N), draft
    /// force (N) and gear travel (m).
    pub coupling_peak_buff_force_n: Vec<f64>,
    pub coupling_peak_draft_force_n: Vec<f64>,
    pub coupling_max_travel_m: Vec<f64>,
    /// The largest value of each coupling's internal states (a cushioning unit's stroke, m), in
    /// state order.
    pub coupling_max_state: Vec<f64>,
    /// The state it ended in, when its setup asked to keep it. Not a column.
    pub end: Option<Box<EndState>>,
}

impl CaseOutputs {
    /// Collects one lane's outputs from its track and final state.
    pub fn from_track(s: &Setup, track: &Track<f64>, y: &[f64]) -> Self {
        let topo = &s.topology;
        let first = topo.first_lading();
        // Signed so that negative is towards the impacted end of the lading's car.
        let signed =
            |j: usize, from: usize| -towards_impact(topo, topo.lading_car[j], y[topo.x(first + j)] - y[topo.x(from)]);
        let final_slip_lading_m = (0..topo.n_ladings()).map(|j| signed(j, topo.lading_car[j])).collect();
        let final_slip_on_support_m = topo.support.iter().enumerate().map(|(j, &s)| signed(j, s)).collect();
        let order = topo.coupling_order();
        let solid = (0..topo.n_couplings())
            .any(|k| track.max_coupling_travel_m[k] > topo.couplings[k].solid_travel_m(&s.params.couplings[k]));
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
            end_time_s: match s.control.method {
                Method::Rk4 => track.steps * s.control.step_s,
                Method::Adaptive => track.time_s,
            },
            steps: track.steps as u64,
            trial_steps: (track.steps + track.rejected) as u64,
            step_collapsed: track.collapsed > 0.5,
            slip_towards_impact_m: track.max_towards_impact_m.clone(),
            slip_away_from_impact_m: track.max_away_from_impact_m.clone(),
            work_gear_j: y[topo.w_gear()],
            work_friction_j: y[topo.w_friction()],
            work_damping_j: y[topo.w_damping()],
            work_lashing_break_j: track.work_break_j,
            loop_speed_extrapolated: s.loop_speed_extrapolated || track.loop_extrapolated > 0.5,
            gear_solid: solid,
            element_peak_force_n: track.peak_element_force_n.clone(),
            element_broken: track.broken.iter().map(|&b| b > 0.5).collect(),
            element_permanent_m: track.permanent_m.clone(),
            work_plastic_j: track.work_plastic_j,
            work_brake_j: y[topo.w_brake()],
            coupling_peak_buff_force_n: order.iter().map(|&k| track.peak_buff_force_n[k]).collect(),
            coupling_peak_draft_force_n: order.iter().map(|&k| track.peak_draft_force_n[k]).collect(),
            coupling_max_travel_m: order.iter().map(|&k| track.max_coupling_travel_m[k]).collect(),
            coupling_max_state: track.max_state.clone(),
            end: None,
        }
    }

    /// Outputs of a case of `topo` that never ran (all zero): gives the column names.
    pub fn zero(topo: &Topology) -> Self {
        let (n, ne) = (topo.n_ladings(), topo.n_elements());
        CaseOutputs {
            status: Status::Ok,
            slip_lading_m: vec![0.0; n],
            slip_on_support_m: vec![0.0; n],
            final_slip_lading_m: vec![0.0; n],
            final_slip_on_support_m: vec![0.0; n],
            max_gear_travel_m: 0.0,
            peak_coupler_force_n: 0.0,
            peak_accel_m_s2: vec![0.0; topo.n_bodies()],
            energy_residual_j: 0.0,
            initial_energy_j: 0.0,
            end_time_s: 0.0,
            steps: 0,
            trial_steps: 0,
            step_collapsed: false,
            slip_towards_impact_m: vec![0.0; n],
            slip_away_from_impact_m: vec![0.0; n],
            work_gear_j: 0.0,
            work_friction_j: 0.0,
            work_damping_j: 0.0,
            work_lashing_break_j: 0.0,
            loop_speed_extrapolated: false,
            gear_solid: false,
            element_peak_force_n: vec![0.0; ne],
            element_broken: vec![false; ne],
            element_permanent_m: vec![0.0; ne],
            work_plastic_j: 0.0,
            work_brake_j: 0.0,
            coupling_peak_buff_force_n: vec![0.0; topo.n_couplings()],
            coupling_peak_draft_force_n: vec![0.0; topo.n_couplings()],
            coupling_max_travel_m: vec![0.0; topo.n_couplings()],
            coupling_max_state: vec![0.0; topo.n_states()],
            end: None,
        }
    }

    /// The numeric column names of a case of `topo`, in the documented order.
    pub fn column_names(topo: &Topology) -> Vec<String> {
        let mut names = Vec::new();
        CaseOutputs::zero(topo).visit(topo, &mut |n, _| names.push(n()));
        names
    }

    /// Numeric outputs as `(column name, value)`, in the documented order (`status` excluded).
    pub fn numeric_columns(&self, topo: &Topology) -> Vec<(String, f64)> {
        let mut c = Vec::new();
        self.visit(topo, &mut |n, v| c.push((n(), v)));
        c
    }

    /// The numeric values alone, in the order of [`CaseOutputs::column_names`].
    pub fn values(&self, topo: &Topology) -> Vec<f64> {
        let mut c = Vec::new();
        self.each_value(topo, &mut |v| c.push(v));
        c
    }

    /// Calls `f` on each numeric value, in the order of [`CaseOutputs::column_names`], without
    /// allocating.
    pub fn each_value(&self, topo: &Topology, f: &mut dyn FnMut(f64)) {
        self.visit(topo, &mut |_, v| f(v));
    }

    /// Calls `f(name, value)` for every numeric output in the documented order; `name` makes the
    /// column name when called (per-case values need no names: [`CaseOutputs::each_value`]).
    fn visit(&self, topo: &Topology, f: &mut dyn FnMut(&dyn Fn() -> String, f64)) {
        let per_lading = |f: &mut dyn FnMut(&dyn Fn() -> String, f64), stem: &str, v: &[f64]| {
            for (j, x) in v.iter().enumerate() {
                f(&|| format!("{stem}_{}_m", j + 1), *x);
            }
        };
        per_lading(f, "slip_lading", &self.slip_lading_m);
        per_lading(f, "slip_on_support", &self.slip_on_support_m);
        per_lading(f, "final_slip_lading", &self.final_slip_lading_m);
        per_lading(f, "final_slip_on_support", &self.final_slip_on_support_m);
        f(&|| "max_gear_travel_m".into(), self.max_gear_travel_m);
        f(&|| "peak_coupler_force_n".into(), self.peak_coupler_force_n);
        for (b, a) in self.peak_accel_m_s2.iter().enumerate() {
            f(&|| format!("peak_accel_{}_m_s2", topo.body_name(b)), *a);
        }
        f(&|| "energy_residual_j".into(), self.energy_residual_j);
        f(&|| "initial_energy_j".into(), self.initial_energy_j);
        f(&|| "end_time_s".into(), self.end_time_s);
        f(&|| "steps".into(), self.steps as f64);
        per_lading(f, "slip_towards_impact_lading", &self.slip_towards_impact_m);
        per_lading(f, "slip_away_from_impact_lading", &self.slip_away_from_impact_m);
        f(&|| "work_gear_j".into(), self.work_gear_j);
        f(&|| "work_friction_j".into(), self.work_friction_j);
        f(&|| "work_damping_j".into(), self.work_damping_j);
        f(&|| "work_lashing_break_j".into(), self.work_lashing_break_j);
        if topo.any_deformable() {
            f(&|| "work_plastic_j".into(), self.work_plastic_j);
        }
        f(&|| "loop_speed_extrapolated".into(), flag(self.loop_speed_extrapolated));
        f(&|| "gear_solid".into(), flag(self.gear_solid));
        for (e, slot) in topo.elements.iter().enumerate() {
            for out in slot.outputs {
                match out {
                    Output::PeakForce => f(&|| format!("peak_force_{}_n", slot.name), self.element_peak_force_n[e]),
                    Output::Broken => f(&|| format!("broken_{}", slot.name), flag(self.element_broken[e])),
                    Output::BrokenFree => f(&|| format!("broken_free_{}", slot.name), flag(self.element_broken[e])),
                    Output::Yielded => f(&|| format!("yielded_{}", slot.name), flag(self.element_permanent_m[e] > 0.0)),
                    Output::PermanentStretch => {
                        f(&|| format!("permanent_stretch_{}_m", slot.name), self.element_permanent_m[e])
                    }
                    Output::CrushedDepth => {
                        f(&|| format!("crushed_depth_{}_m", slot.name), self.element_permanent_m[e])
                    }
                }
            }
        }
        if topo.per_coupling_outputs {
            f(&|| "work_brake_j".into(), self.work_brake_j);
            for i in 0..self.coupling_peak_buff_force_n.len() {
                f(&|| format!("peak_coupler_force_{}_n", i + 1), self.coupling_peak_buff_force_n[i]);
                f(&|| format!("peak_draft_force_{}_n", i + 1), self.coupling_peak_draft_force_n[i]);
                f(&|| format!("max_gear_travel_{}_m", i + 1), self.coupling_max_travel_m[i]);
            }
            let base = topo.first_state();
            for (i, &k) in topo.coupling_order().iter().enumerate() {
                for (n, stem) in topo.couplings[k].state_outputs().iter().enumerate() {
                    let v = self.coupling_max_state[topo.state_offset[k] - base + n];
                    f(&|| format!("{stem}_{}_m", i + 1), v);
                }
            }
        }
    }
}

fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}
