//! From a validated study to what the kernel runs: the draft-gear fit of its loops, and the
//! topology, parameters, control and initial state of one case, all in SI.
//!
//! The line of cars becomes the topology's cars, couplings and brakes here: the seed's line is
//! `striking_car` (0) into `struck_car` (1); a line given car by car keeps its order. The impact
//! coupling's loop is the impact speed's (or `draft_gear.loop_speed_kmh`), picked here; every
//! other coupling picks its own when its gears first load (`crate::model::coupling`), from the
//! fit's surface with the same law options. Each coupling is built by its kind
//! (`model::coupling`) from its parameters. Cars within a group start at their group's speed,
//! their couplings latched in mode `latching`, bunched (`s = 0`, or where a screw coupling's
//! pretension balances its buffers) or stretched (`s = −slack`).
//!
//! Elements become kernel slots here (top-over lashings, which act through the normal forces,
//! become none); each element's coefficients come from its kind's own `coefficients`, with the
//! normal force of its friction contact, `1/v0`, and its direction.

use super::Study;
use crate::error::InputError;
use crate::fit::{GearFit, LawOptions};
use crate::kernel::{Control, Setup};
use crate::model::brake;
use crate::model::coupling::{Build, Coupling, CouplingKind};
use crate::model::element::{Attach, Context};
use crate::model::gear::GearLaw;
use crate::model::gear_surface::GearSurface;
use crate::model::slot::Slot;
use crate::model::system::{Params, Topology};
use std::sync::Arc;

/// The fit of a study's draft-gear loops (errors name the curve file), refused if the loops
/// create energy up to the study's solid travel under its speed law (the curve file was checked
/// up to its largest tabulated travel, the default solid travel, when it was read).
pub fn gear_fit(study: &Study) -> Result<GearFit, InputError> {
    let g = &study.draft_gear;
    let file = g.curves_path.display().to_string();
    let fit = GearFit::fit(&g.loops, &file)?;
    let beyond = g.solid_travel_m.is_some_and(|s| s > fit.largest_travel_m);
    if beyond || (g.law.rule == crate::fit::SpeedRule::Energy && !fit.speed_independent()) {
        super::curves::check_energy(&g.loops, &fit, &file, g.solid_travel_m, &g.law)?;
    }
    Ok(fit)
}

/// The elements that act in the motion (every one but those acting through normal forces).
fn acting(study: &Study) -> Vec<usize> {
    (0..study.elements.len()).filter(|&e| study.elements[e].kind.attach() != Attach::Lading).collect()
}

/// The shape of `study`'s system, the same for every case of it.
pub fn topology(study: &Study) -> Topology {
    let (names, braked): (Vec<String>, Vec<bool>) =
        study.cars.iter().map(|c| (c.name.clone(), c.brake_force_n.is_some_and(|b| b > 0.0))).unzip();
    let mut topo = Topology::new(
        names,
        study.impact,
        braked,
        study.ladings.iter().map(|l| l.support).collect(),
        acting(study)
            .into_iter()
            .map(|e| {
                let el = &study.elements[e];
                Slot {
                    kind: el.kind,
                    anchor: el.anchor,
                    body: el.body,
                    name: el.name.clone(),
                    outputs: el.kind.outputs(&el.si_values()),
                }
            })
            .collect(),
    );
    let kinds: Vec<CouplingKind> = (0..topo.n_couplings()).map(|k| study.coupling_kind(k)).collect();
    topo.per_coupling_outputs |=
        study.car_by_car || study.coupler.latching || kinds.iter().any(|&k| k != CouplingKind::Aar);
    topo.with_couplings(kinds)
}

/// Each car's mass (kg), speed before impact (m/s) and brake force (N, 0: none), in line order.
fn cars(study: &Study) -> Vec<(f64, f64, f64)> {
    let (v_striking, v_struck) = (study.striking_speed_m_s(), study.struck_speed_m_s());
    let speed = |c: usize| if c <= study.impact { v_striking } else { v_struck };
    study.cars.iter().enumerate().map(|(c, car)| (car.mass_kg, speed(c), car.brake_force_n.unwrap_or(0.0))).collect()
}

/// The slack of coupling `k` (m).
fn slack_m(study: &Study, k: usize) -> f64 {
    study.couplings.iter().find(|c| c.after == k).and_then(|c| c.slack_m).unwrap_or(study.coupler.slack_m)
}

/// Coupling `k` of `study` by its kind, the impact coupling's loop `law` (the others pick theirs
/// at onset).
fn coupling(study: &Study, k: usize, law: &GearLaw<f64>) -> Coupling<f64> {
    let build =
        Build { gear: law, slack_m: slack_m(study, k), latching: study.coupler.latching, impact: k == study.impact };
    study.coupling_kind(k).coupling(&study.coupling_si(k), &build)
}

/// Builds the case of `study` with draft-gear fit `fit`.
pub fn setup(study: &Study, fit: &GearFit) -> Setup {
    SetupCache::new(study, fit).setup(study)
}

/// What the cases of one study share in their set-up, built once: the topology, and the draft-gear
/// fit's surface for the study's law options (built again only for a case whose options differ).
/// [`SetupCache::setup`] gives exactly what [`setup`] gives for each case that is a variant of
/// the cache's study in values only (the topology is the cache's study's, as the output columns
/// are: `crate::analysis::evaluate_studies`).
#[derive(Debug, Clone)]
pub struct SetupCache<'a> {
    fit: &'a GearFit,
    topology: Arc<Topology>,
    surface: (LawOptions, GearSurface<f64>),
}

impl<'a> SetupCache<'a> {
    /// The cache of the cases of `study` (and of its variants in values only) with the fit `fit`.
    pub fn new(study: &Study, fit: &'a GearFit) -> Self {
        let law = study.draft_gear.law;
        SetupCache { fit, topology: Arc::new(topology(study)), surface: (law, fit.surface(&law)) }
    }

    /// The topology of every case of the cache.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// The case of `study`, a variant of the cache's study in its values only.
    pub fn setup(&mut self, study: &Study) -> Setup {
        if self.surface.0 != study.draft_gear.law {
            self.surface = (study.draft_gear.law, self.fit.surface(&study.draft_gear.law));
        }
        build(study, self.fit, &self.topology, &self.surface.1)
    }
}

fn build(study: &Study, fit: &GearFit, topology: &Arc<Topology>, surface: &GearSurface<f64>) -> Setup {
    let line = cars(study);
    let nc = line.len();
    let mut mass_kg: Vec<f64> = line.iter().map(|c| c.0).collect();
    mass_kg.extend(study.ladings.iter().map(|l| l.mass_kg));
    let normal = study.normal_force_n();
    let inv_v0_s_per_m = 1.0 / study.solver.friction_switching_speed_m_s;
    let closing_m_s = study.striking_speed_m_s() - study.struck_speed_m_s();
    let gear = &study.draft_gear;
    let loop_speed_m_s = gear.loop_speed_m_s.unwrap_or(closing_m_s);
    let elements = acting(study)
        .into_iter()
        .map(|e| {
            let el = &study.elements[e];
            let normal_force_n = if el.kind.attach() == Attach::Contact { normal[el.body - nc] } else { 0.0 };
            // "Towards the impact" is towards the impacted end of the lading's own car.
            let sign = if el.body >= nc { el.sign * topology.side(study.lading_car(el.body - nc)) } else { el.sign };
            el.kind.coefficients(&el.si_values(), &Context { normal_force_n, inv_v0_s_per_m, sign })
        })
        .collect();
    let law = fit.law_with(
        loop_speed_m_s,
        &gear.law,
        gear.solid_travel_m,
        gear.solid_stiffness_n_per_m,
        gear.switching_speed_m_s,
    );
    let params = Params {
        inv_mass_per_kg: mass_kg.iter().map(|m| 1.0 / m).collect(),
        mass_kg,
        elements,
        couplings: (0..nc - 1).map(|k| coupling(study, k, &law)).collect(),
        brakes: line.iter().map(|c| brake::coefficients(c.2, inv_v0_s_per_m)).collect(),
        surface: *surface,
    };
    let s = &study.solver;
    let control = Control {
        method: s.method,
        tolerance_m: s.tolerance_m,
        ..Control::rk4(s.step_s, s.t_end_s, s.settle_time_s, s.energy_tolerance)
    };
    let mut y0 = vec![0.0; topology.state_len()];
    for (c, car) in line.iter().enumerate() {
        y0[topology.v(c)] = car.1;
    }
    for j in 0..topology.n_ladings() {
        y0[topology.v(nc + j)] = line[study.lading_car(j)].1;
    }
    // Where each coupling within a group starts: opened by its slack when stretched, else where
    // its kind rests when coupled (bunched, or a screw coupling's pretension balanced).
    let start_m: Vec<f64> = (0..nc - 1)
        .map(|k| match k == study.impact {
            true => 0.0,
            false if study.coupler.stretched => -slack_m(study, k),
            false => topology.couplings[k].coupled_closing_m(&params.couplings[k]),
        })
        .collect();
    if start_m.iter().any(|&s| s != 0.0) {
        // Counted away from the impact coupling, which starts at contact (`s = x_k − x_{k+1}`).
        for k in study.impact + 1..nc - 1 {
            y0[topology.x(k + 1)] = y0[topology.x(k)] - start_m[k];
        }
        for k in (0..study.impact).rev() {
            y0[topology.x(k)] = y0[topology.x(k + 1)] + start_m[k];
        }
        for j in 0..topology.n_ladings() {
            y0[topology.x(nc + j)] = y0[topology.x(study.lading_car(j))];
        }
    }
    let loop_speed_extrapolated = fit.extrapolated(loop_speed_m_s);
    Setup {
        topology: Arc::clone(topology),
        params,
        control,
        y0,
        loop_speed_m_s,
        loop_speed_extrapolated,
        keep_end: false,
    }
}
