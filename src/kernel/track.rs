//! What the step loops record for each lane as a case runs: its status, its step count and time,
//! and the running extremes the per-case outputs are made of ([`Track`]), updated at each
//! step's start by [`observe_extremes`] (RK4 and the adaptive method alike; the adaptive method
//! adds the extremes inside its steps). Nothing here allocates after [`Track::new`].

use crate::model::system::{mechanical_energy, Coupler, Params, Topology};
use crate::model::Lane;

/// Status codes held in a lane while running (f64 so they live in the lane type).
pub mod code {
    pub const RUNNING: f64 = 0.0;
    pub const OK: f64 = 1.0;
    pub const UNSTABLE: f64 = 2.0;
    pub const NOT_SETTLED: f64 = 3.0;
}

/// What the step loop tracks for each lane.
#[derive(Clone)]
pub struct Track<L: Copy> {
    /// One of [`code`].
    pub status: L,
    /// Steps taken.
    pub steps: L,
    /// Consecutive steps the rest criterion has held.
    pub rest_steps: L,
    /// `max |x_i − x_c|` per lading, `x_c` its own car's (m).
    pub max_slip_lading_m: Vec<L>,
    /// The largest slip per lading towards the impacted end of its car, starting at 0 (m):
    /// `max (x_c − x_i)` on a struck car, `max (x_i − x_c)` on a car of the striking group.
    pub max_towards_impact_m: Vec<L>,
    /// The largest slip per lading away from the impacted end of its car, starting at 0 (m).
    pub max_away_from_impact_m: Vec<L>,
    /// `max |x_i − x_support|` per lading (m).
    pub max_slip_on_support_m: Vec<L>,
    /// `max Δx` of one gear, of any coupling, in buff or draft (m).
    pub max_gear_travel_m: L,
    /// The largest buff force of any coupling (N).
    pub peak_coupler_force_n: L,
    /// Per coupling: the largest buff force (N), the largest draft force (N), the largest travel
    /// of one gear in buff or draft (m).
    pub peak_buff_force_n: Vec<L>,
    pub peak_draft_force_n: Vec<L>,
    pub max_coupling_travel_m: Vec<L>,
    /// The largest value of each coupling's internal states, in state order.
    pub max_state: Vec<L>,
    /// 1 once a coupling picked its loop at a speed outside the tested loops.
    pub loop_extrapolated: L,
    /// `max |ẍ|` per body (m/s²).
    pub peak_accel_m_s2: Vec<L>,
    /// `max |f|` per element (N).
    pub peak_element_force_n: Vec<L>,
    /// 1 once element `e` has broken, else 0.
    pub broken: Vec<L>,
    /// Energy held by elements when they broke (J).
    pub work_break_j: L,
    /// Permanent deformation per element: a lashing's stretch, a blocking's crushed depth (m).
    pub permanent_m: Vec<L>,
    /// Work dissipated in yielding and crushing (J).
    pub work_plastic_j: L,
    /// Mechanical energy at the start: kinetic plus stored (J).
    pub initial_energy_j: L,
    /// `E₀ − (E_kin + E_stored + W_gear + W_friction + W_damping + W_break + W_plastic + W_brake)`
    /// at the end (J; `W_plastic` where an element can deform, `W_brake` where a car has brakes).
    pub energy_residual_j: L,
    /// Adaptive method: the case's time (s).
    pub time_s: L,
    /// Adaptive method: time over which the rest criterion has held (s).
    pub rest_time_s: L,
    /// Adaptive method: rejected trial steps.
    pub rejected: L,
    /// Adaptive method: 1 when the step collapsed below its floor (the case is then unstable).
    pub collapsed: L,
}

impl<L: Lane> Track<L> {
    #[inline(always)]
    pub fn new(topo: &Topology, p: &Params<L>, y0: &[L]) -> Self {
        let z = L::splat(0.0);
        let mut t = Track {
            status: z,
            steps: z,
            rest_steps: z,
            max_slip_lading_m: vec![z; topo.n_ladings()],
            max_towards_impact_m: vec![z; topo.n_ladings()],
            max_away_from_impact_m: vec![z; topo.n_ladings()],
            max_slip_on_support_m: vec![z; topo.n_ladings()],
            max_gear_travel_m: z,
            peak_coupler_force_n: z,
            peak_buff_force_n: vec![z; topo.n_couplings()],
            peak_draft_force_n: vec![z; topo.n_couplings()],
            max_coupling_travel_m: vec![z; topo.n_couplings()],
            max_state: vec![z; topo.n_states()],
            loop_extrapolated: z,
            peak_accel_m_s2: vec![z; topo.n_bodies()],
            peak_element_force_n: vec![z; topo.n_elements()],
            broken: vec![z; topo.n_elements()],
            work_break_j: z,
            permanent_m: vec![z; topo.n_elements()],
            work_plastic_j: z,
            initial_energy_j: z,
            energy_residual_j: z,
            time_s: z,
            rest_time_s: z,
            rejected: z,
            collapsed: z,
        };
        t.reset(topo, p, y0);
        t
    }

    /// In place, the track [`Track::new`] gives for a fresh case of the same topology, without
    /// allocating (a queue reuses one track to load each case into its lane).
    #[inline(always)]
    pub fn reset(&mut self, topo: &Topology, p: &Params<L>, y0: &[L]) {
        let z = L::splat(0.0);
        self.status = L::splat(code::RUNNING);
        for x in [
            &mut self.steps,
            &mut self.rest_steps,
            &mut self.max_gear_travel_m,
            &mut self.peak_coupler_force_n,
            &mut self.loop_extrapolated,
            &mut self.work_break_j,
            &mut self.work_plastic_j,
            &mut self.energy_residual_j,
            &mut self.time_s,
            &mut self.rest_time_s,
            &mut self.rejected,
            &mut self.collapsed,
        ] {
            *x = z;
        }
        for v in [
            &mut self.max_slip_lading_m,
            &mut self.max_towards_impact_m,
            &mut self.max_away_from_impact_m,
            &mut self.max_slip_on_support_m,
            &mut self.peak_buff_force_n,
            &mut self.peak_draft_force_n,
            &mut self.max_coupling_travel_m,
            &mut self.max_state,
            &mut self.peak_accel_m_s2,
            &mut self.peak_element_force_n,
            &mut self.broken,
            &mut self.permanent_m,
        ] {
            v.fill(z);
        }
        self.initial_energy_j = mechanical_energy(topo, p, y0);
    }

    /// The lanes whose case is still running.
    #[inline(always)]
    pub fn running(&self) -> L::Mask {
        self.status.le(L::splat(code::RUNNING + 0.5))
    }
}

/// Updates the running extremes with a state and its derivative evaluation (RK4: a step's start
/// and its `K1`), with every coupling's quantities of it.
#[inline(always)]
pub(crate) fn observe_extremes<L: Lane>(
    topo: &Topology,
    y: &[L],
    dydt: &[L],
    element_force_n: &[L],
    couplers: &[Coupler<L>],
    running: L::Mask,
    track: &mut Track<L>,
) {
    let first = topo.first_lading();
    for j in 0..topo.n_ladings() {
        let s = topo.support[j];
        let car = topo.lading_car[j];
        let rel = y[topo.x(first + j)] - y[topo.x(car)];
        let towards = towards_impact(topo, car, rel);
        track.max_slip_lading_m[j] = keep_max(running, track.max_slip_lading_m[j], rel.abs());
        track.max_towards_impact_m[j] = keep_max(running, track.max_towards_impact_m[j], towards);
        track.max_away_from_impact_m[j] = keep_max(running, track.max_away_from_impact_m[j], -towards);
        let on_support = if s == car { rel } else { y[topo.x(first + j)] - y[topo.x(s)] };
        track.max_slip_on_support_m[j] = keep_max(running, track.max_slip_on_support_m[j], on_support.abs());
    }
    for (k, c) in couplers.iter().enumerate() {
        track.max_gear_travel_m = keep_max(running, track.max_gear_travel_m, c.travel_m);
        track.max_gear_travel_m = keep_max(running, track.max_gear_travel_m, c.draft_travel_m);
        track.peak_coupler_force_n = keep_max(running, track.peak_coupler_force_n, c.buff_force_n.abs());
        let travel = c.travel_m.max(c.draft_travel_m);
        track.max_coupling_travel_m[k] = keep_max(running, track.max_coupling_travel_m[k], travel);
        track.peak_buff_force_n[k] = keep_max(running, track.peak_buff_force_n[k], c.buff_force_n);
        track.peak_draft_force_n[k] = keep_max(running, track.peak_draft_force_n[k], c.draft_force_n);
    }
    let base = topo.first_state();
    for (i, m) in track.max_state.iter_mut().enumerate() {
        *m = keep_max(running, *m, y[base + i]);
    }
    for b in 0..topo.n_bodies() {
        track.peak_accel_m_s2[b] = keep_max(running, track.peak_accel_m_s2[b], dydt[topo.v(b)].abs());
    }
    for (e, f) in element_force_n.iter().enumerate() {
        track.peak_element_force_n[e] = keep_max(running, track.peak_element_force_n[e], f.abs());
    }
}

/// A lading's slip `rel = x_i − x_car` measured towards the impacted end of its car: −x on a
/// car of the struck group, +x on one of the striking group.
#[inline(always)]
pub(crate) fn towards_impact<L: Lane>(topo: &Topology, car: usize, rel: L) -> L {
    if topo.side(car) > 0.0 {
        -rel
    } else {
        rel
    }
}

/// `max(m, v)` in the lanes of `mask`, `m` elsewhere (a function, not a closure, so that it
/// always inlines into the ISA's entry point).
#[inline(always)]
pub(crate) fn keep_max<L: Lane>(mask: L::Mask, m: L, v: L) -> L {
    L::select(mask, m.max(v), m)
}
