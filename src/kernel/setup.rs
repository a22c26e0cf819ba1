//! From a validated study and its fitted draft gear to what the step loop reads: topology,
//! parameters, control and initial state of one case, all in SI and checked before the loop.

use super::case::Control;
use crate::fit::GearFit;
use crate::model::system::{Params, Topology};
use crate::study::Study;

/// Everything one case needs to run.
#[derive(Debug, Clone)]
pub struct Setup {
    pub topology: Topology,
    pub params: Params<f64>,
    pub control: Control<f64>,
    /// Initial state: all bodies at x = 0; the struck car and its ladings at the struck car's
    /// speed, the striking car at its own (seed: initial values after eqs. 3.2–3.4).
    pub y0: Vec<f64>,
    /// The impact speed whose loop the draft gear uses (m/s).
    pub loop_speed_m_s: f64,
}

/// Builds the case of `study` with draft-gear fit `fit`.
pub fn setup(study: &Study, fit: &GearFit) -> Setup {
    let topology = Topology {
        support: study.ladings.iter().map(|l| l.support).collect(),
        links: study.links.iter().map(|l| (l.a, l.b)).collect(),
    };
    let mut mass_kg = vec![study.striking_car.mass_kg, study.struck_car.mass_kg];
    mass_kg.extend(study.ladings.iter().map(|l| l.mass_kg));
    let normal = study.normal_force_n();
    let closing_m_s = study.striking_car.speed_m_s - study.struck_car.speed_m_s;
    let gear = &study.draft_gear;
    let loop_speed_m_s = gear.loop_speed_m_s.unwrap_or(closing_m_s);
    let params = Params {
        inv_mass_per_kg: mass_kg.iter().map(|m| 1.0 / m).collect(),
        mass_kg,
        friction_capacity_n: study.ladings.iter().zip(&normal).map(|(l, n)| l.mu * n).collect(),
        contact_k_n_per_m: study.ladings.iter().map(|l| l.k_n_per_m).collect(),
        contact_c_n_s_per_m: study.ladings.iter().map(|l| l.c_n_s_per_m).collect(),
        link_k_n_per_m: study.links.iter().map(|l| l.k_n_per_m).collect(),
        link_c_n_s_per_m: study.links.iter().map(|l| l.c_n_s_per_m).collect(),
        inv_v0_s_per_m: 1.0 / study.solver.friction_switching_speed_m_s,
        gear: fit.law(loop_speed_m_s, gear.solid_travel_m, gear.solid_stiffness_n_per_m, gear.switching_speed_m_s),
    };
    let s = &study.solver;
    let control = Control {
        step_s: s.step_s,
        max_steps: (s.t_end_s / s.step_s - 1e-9).ceil(),
        rest_speed_m_s: s.friction_switching_speed_m_s,
        settle_steps: (s.settle_time_s / s.step_s).round().max(1.0),
        energy_tolerance: s.energy_tolerance,
    };
    let mut y0 = vec![0.0; topology.state_len()];
    y0[topology.v(0)] = study.striking_car.speed_m_s;
    for b in 1..topology.n_bodies() {
        y0[topology.v(b)] = study.struck_car.speed_m_s;
    }
    Setup { topology, params, control, y0, loop_speed_m_s }
}
