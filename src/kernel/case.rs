//! Advancing cases from impact to rest: the step loop, its stopping rule, and what it tracks.
//!
//! In: a topology, parameters and [`Control`] for one case or one case per lane, and the initial
//! state. Out: a [`Track`] per lane holding the maxima the per-case outputs need and the case's
//! status. Lanes whose case has ended are masked and stop changing; the loop ends when every lane
//! has ended. The loop allocates nothing and does no IO; an [`Observer`] may look at each step
//! (the single-case trace uses one; the batch path passes [`NoObserver`]).
//!
//! Stopping rule, checked at the start of every step on the state `y_n`:
//! - *unstable*: some state entry is not finite;
//! - *settled* (status ok): for `settle_steps` consecutive steps the draft gear was open and
//!   opening (`Δx <= 0` and `Δv <= 0`) and every lading–support pair and every link moved with a
//!   relative speed `|Δv| <= v0` (inside friction's stick band). Without springs this state is
//!   absorbing: the struck car and its ladings then feel only internal, linearised friction, which
//!   damps every relative speed; the window guards spring links against a momentary zero crossing;
//! - *not settled*: `t_end` was reached first.
//!
//! A settled case whose energy balance misses by more than `energy_tolerance × E₀` is unstable.

use super::rk4::{finish_step, first_stage, Workspace};
use crate::model::system::{mechanical_energy, Coupler, Params, Topology, FIRST_LADING, STRUCK_CAR};
use crate::model::Lane;

/// Status codes held in a lane while running (f64 so they live in the lane type).
pub mod code {
    pub const RUNNING: f64 = 0.0;
    pub const OK: f64 = 1.0;
    pub const UNSTABLE: f64 = 2.0;
    pub const NOT_SETTLED: f64 = 3.0;
}

/// Solver settings of one case (or one per lane).
#[derive(Debug, Clone, Copy)]
pub struct Control<L> {
    /// RK4 step `h` (s).
    pub step_s: L,
    /// Largest number of steps, `ceil(t_end / h)`.
    pub max_steps: L,
    /// Relative speed below which a pair counts as at rest (m/s): the friction switching speed.
    pub rest_speed_m_s: L,
    /// Consecutive steps the rest criterion must hold.
    pub settle_steps: L,
    /// Allowed energy-balance residual as a fraction of the initial kinetic energy.
    pub energy_tolerance: L,
}

/// What the step loop tracks for each lane.
#[derive(Debug, Clone)]
pub struct Track<L> {
    /// One of [`code`].
    pub status: L,
    /// Steps taken.
    pub steps: L,
    /// Consecutive steps the rest criterion has held.
    pub rest_steps: L,
    /// `max |x_i − x_c|` per lading (m).
    pub max_slip_lading_m: Vec<L>,
    /// `max |x_i − x_support|` per lading (m).
    pub max_slip_on_support_m: Vec<L>,
    /// `max Δx` of one gear (m).
    pub max_gear_travel_m: L,
    /// `max |F_c|` (N).
    pub peak_coupler_force_n: L,
    /// `max |ẍ|` per body (m/s²).
    pub peak_accel_m_s2: Vec<L>,
    /// Kinetic energy at the start (J).
    pub initial_energy_j: L,
    /// `E₀ − (E_kin + E_spring + W_gear + W_friction + W_damping)` at the end (J).
    pub energy_residual_j: L,
}

impl<L: Lane> Track<L> {
    pub fn new(topo: &Topology, p: &Params<L>, y0: &[L]) -> Self {
        let z = L::splat(0.0);
        Track {
            status: L::splat(code::RUNNING),
            steps: z,
            rest_steps: z,
            max_slip_lading_m: vec![z; topo.n_ladings()],
            max_slip_on_support_m: vec![z; topo.n_ladings()],
            max_gear_travel_m: z,
            peak_coupler_force_n: z,
            peak_accel_m_s2: vec![z; topo.n_bodies()],
            initial_energy_j: mechanical_energy(topo, p, y0),
            energy_residual_j: z,
        }
    }
}

/// Looks at each step of a run (for traces); called with the state at the step's start.
pub trait Observer<L> {
    fn on_step(&mut self, step: usize, y: &[L], dydt: &[L], coupler: &Coupler<L>, contact_force_n: &[L]);
}

/// An observer that does nothing.
pub struct NoObserver;

impl<L> Observer<L> for NoObserver {
    #[inline(always)]
    fn on_step(&mut self, _: usize, _: &[L], _: &[L], _: &Coupler<L>, _: &[L]) {}
}

/// Runs every lane from `y` (initial state, advanced in place) until all have ended.
#[inline(always)]
pub fn run<L: Lane, O: Observer<L>>(
    topo: &Topology,
    p: &Params<L>,
    ctl: &Control<L>,
    y: &mut [L],
    ws: &mut Workspace<L>,
    track: &mut Track<L>,
    observer: &mut O,
) {
    let zero = L::splat(0.0);
    let one = L::splat(1.0);
    let running_code = L::splat(code::RUNNING + 0.5);
    let mut step = 0usize;
    loop {
        let running = track.status.le(running_code);
        if !L::any(running) {
            break;
        }
        let c = first_stage(topo, p, y, ws);
        observe_maxima(topo, y, &ws.k1, &c, running, track);

        // Stopping rule on y_n.
        let mut sum = zero;
        for &v in y.iter() {
            sum = sum + v;
        }
        let finite = sum.is_finite();
        let mut at_rest = L::and(c.travel_m.le(zero), c.closing_speed_m_s.le(zero));
        for (j, &s) in topo.support.iter().enumerate() {
            let dv = y[topo.v(s)] - y[topo.v(FIRST_LADING + j)];
            at_rest = L::and(at_rest, dv.abs().le(ctl.rest_speed_m_s));
        }
        for &(a, b) in &topo.links {
            let dv = y[topo.v(a)] - y[topo.v(b)];
            at_rest = L::and(at_rest, dv.abs().le(ctl.rest_speed_m_s));
        }
        track.rest_steps = L::select(at_rest, track.rest_steps + one, zero);
        let settled = ctl.settle_steps.le(track.rest_steps);
        let out_of_time = ctl.max_steps.le(track.steps);
        let mut status = track.status;
        status = L::select(out_of_time, L::splat(code::NOT_SETTLED), status);
        status = L::select(settled, L::splat(code::OK), status);
        status = L::select(finite, status, L::splat(code::UNSTABLE));
        track.status = L::select(running, status, track.status);
        let active = track.status.le(running_code);

        observer.on_step(step, y, &ws.k1, &c, &ws.contact_force_n);
        if !L::any(active) {
            break;
        }
        finish_step(topo, p, ctl.step_s, active, y, ws);
        track.steps = L::select(active, track.steps + one, track.steps);
        step += 1;
    }
    let mut absorbed = mechanical_energy(topo, p, y);
    absorbed = absorbed + y[topo.w_gear()] + y[topo.w_friction()] + y[topo.w_damping()];
    track.energy_residual_j = track.initial_energy_j - absorbed;
    let off_balance = (ctl.energy_tolerance * track.initial_energy_j).le(track.energy_residual_j.abs());
    let bad = L::or(off_balance, L::not(track.energy_residual_j.is_finite()));
    track.status = L::select(bad, L::splat(code::UNSTABLE), track.status);
}

/// Updates the running maxima with the state at a step's start and its `K1` derivatives.
#[inline(always)]
fn observe_maxima<L: Lane>(
    topo: &Topology,
    y: &[L],
    dydt: &[L],
    c: &Coupler<L>,
    running: L::Mask,
    track: &mut Track<L>,
) {
    let keep_max = |m: L, v: L| L::select(running, m.max(v), m);
    let xc = y[topo.x(STRUCK_CAR)];
    for (j, &s) in topo.support.iter().enumerate() {
        let xi = y[topo.x(FIRST_LADING + j)];
        track.max_slip_lading_m[j] = keep_max(track.max_slip_lading_m[j], (xi - xc).abs());
        track.max_slip_on_support_m[j] = keep_max(track.max_slip_on_support_m[j], (xi - y[topo.x(s)]).abs());
    }
    track.max_gear_travel_m = keep_max(track.max_gear_travel_m, c.travel_m);
    track.peak_coupler_force_n = keep_max(track.peak_coupler_force_n, c.force_n.abs());
    for b in 0..topo.n_bodies() {
        track.peak_accel_m_s2[b] = keep_max(track.peak_accel_m_s2[b], dydt[topo.v(b)].abs());
    }
}
