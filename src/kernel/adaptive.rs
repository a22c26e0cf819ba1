//! The adaptive step loop: every lane with its own step size and its own time, advanced by the
//! Rosenbrock 2(3) pair of [`super::rosenbrock`] under a local error test, until all have ended.
//!
//! Each pass, on every running lane's accepted state `y_n` at its time `t_n`:
//! 1. *breaking* ([`super::breaking`]);
//! 2. the *stopping rule* ([`super::stop`]) with times for step counts: settled (ok) once the
//!    rest criterion holds at `y_n` and has held at the start of every accepted step over the
//!    last `settle_time_s`; not settled at `t_end_s`; unstable on a non-finite state, or when
//!    the step collapses below [`MIN_STEP_S`] (the error test cannot be met: the case says so);
//! 3. a trial step of the lane's `h` (no further than `t_end`). Its error estimate, scaled by
//!    `tolerance_m` for positions and `tolerance_m / VELOCITY_TIME_S` for velocities, is taken in
//!    the max norm; the step is accepted where it is <= 1 (and the proposal finite). A rejected
//!    lane keeps its state and retries with a smaller `h`; an ended lane is masked. The new `h`
//!    is `h · clamp(0.9 err^(−1/3), 0.2, 5)` (no growth after a rejection), at most
//!    [`MOVING_MAX_STEP_S`]; a step from a start where the rest criterion holds is at most
//!    `max_step_s` (a quarter of the settle time, at most [`MAX_STEP_S`]), so that the rest is
//!    seen at four step starts at least. While the case moves the error test alone sets the step:
//!    the 2.5 ms cap on every step, as before, spent most of a case's steps in the smooth
//!    sliding and unloading phases (the gondola study: 278 steps per case, 171 without it at
//!    half the tolerance, with smaller slip errors; `docs/adaptive.md`).
//!
//! The maxima are not missed between accepted steps: every slip and the gear travel are linear
//! in the state, so over a step they follow the quadratic dense output exactly, whose extreme
//! in the step is found in closed form; where the travel peaks inside a step, the forces and
//! accelerations are evaluated there too (the coupler force peaks at the turning point).
//!
//! Written once over [`Lane`]: per-lane `h`, `t` and accept masks, no lane-dependent control
//! flow, so the lanes give the scalar path's bits. No `pow`: the cube root of the controller is
//! eight Newton steps from the same start in every lane. Nothing in the loop allocates.

use super::breaking::{break_elements, deform_elements};
use super::control::Control;
pub use super::control::{max_step_s, DEFAULT_TOLERANCE_M, MAX_STEP_S, MOVING_MAX_STEP_S};
use super::feed::Feed;
use super::observer::Observer;
use super::rosenbrock::{dense_coefficients, first_stage, keep_last_stage, trial_step, RosenbrockWorkspace};
use super::stop::{all_finite, close_energy, rest_test, stop};
use super::track::{code, keep_max, observe_extremes, towards_impact, Track};
use crate::model::system::{derivatives, start_step, Params, Topology};
use crate::model::Lane;

/// First trial step of every case (s).
pub const INITIAL_STEP_S: f64 = 1e-5;
/// A step that has to fall below this (s) to meet the error test makes the case unstable.
pub const MIN_STEP_S: f64 = 1e-10;
/// A trial step may carry a lashing this fraction past its breaking load, no further.
pub const BREAK_OVERSHOOT: f64 = 1e-5;
/// Step below which an overshoot of the breaking load is accepted (s): a damped one-sided element
/// engaging jumps to `c ḋ` at once, which no step resolves, and halving towards [`MIN_STEP_S`]
/// would end the case as unstable. Above it, a smooth crossing of a breaking load rising at up to
/// `1e-5 × B / 1e-9 s` (6e8 N/s for a 60 kN fastening) is still found within the margin.
pub const BREAK_MIN_STEP_S: f64 = 1e-9;
/// Velocities are held to `tolerance_m / VELOCITY_TIME_S` (s): the velocity error that would
/// move a body by `tolerance_m` in one second, about the length of a case. Measured on the paper
/// cases (README): the slip error follows the velocity tolerance, not the position tolerance;
/// with 1e-2 s a case could chatter at rest and end `not_settled`.
pub const VELOCITY_TIME_S: f64 = 1.0;

/// `r^(1/3)` for `r` in `[0.005, 100]`: Newton's iteration `q ← (2q + r/q²)/3` from the tangent
/// `(r + 2)/3` above the root (decreasing to it), eight steps.
#[inline(always)]
fn cube_root<L: Lane>(r: L) -> L {
    let (two, third) = (L::splat(2.0), L::splat(1.0 / 3.0));
    let mut q = (r + two) * third;
    for _ in 0..8 {
        q = (two * q + r / (q * q)) * third;
    }
    q
}

/// Step factor for the error ratio `err` (an accepted step has `err <= 1`).
#[inline(always)]
fn step_factor<L: Lane>(err: L) -> L {
    let (lo, hi) = (L::splat(0.2), L::splat(5.0));
    let r = err.clamp(L::splat((0.9f64 / 5.0).powi(3)), L::splat((0.9f64 / 0.2).powi(3)));
    (L::splat(0.9) / cube_root(r)).clamp(lo, hi)
}

/// Runs every lane from `y` until all have ended (see the module doc). `p` as in
/// [`super::rk4::run`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn run<L: Lane, O: Observer<L>, F: Feed<L>>(
    topo: &Topology,
    p: &mut Params<L>,
    ctl: &mut Control<L>,
    y: &mut [L],
    ws: &mut RosenbrockWorkspace<L>,
    track: &mut Track<L>,
    observer: &mut O,
    feed: &mut F,
) {
    let zero = L::splat(0.0);
    let one = L::splat(1.0);
    let any_breakable = topo.any_breakable();
    let any_deformable = topo.any_deformable();
    let mut inv_tol_x = one / ctl.tolerance_m;
    let mut inv_tol_v = L::splat(VELOCITY_TIME_S) / ctl.tolerance_m;
    let min_step = L::splat(MIN_STEP_S);
    let mut h = L::splat(INITIAL_STEP_S).min(ctl.max_step_s);
    let mut pass = 0usize;
    // Whether `ws.f0` (with its element forces and couplers) already holds `f(y)` in every lane:
    // an accepted step's last stage `F2 = f(y₊)` is the next step's `F0` (first same as last).
    let mut f0_of_y = false;
    loop {
        let running = track.running();
        if !L::any(running) {
            break;
        }
        if !f0_of_y {
            first_stage(topo, p, y, ws);
        }
        if any_deformable {
            deform_elements(topo, p, y, running, track);
        }
        let relaw = start_step(topo, p, y, running, &mut track.loop_extrapolated);
        let broke = any_breakable && break_elements(topo, p, y, &ws.element_force_n, running, track);
        if relaw || broke {
            first_stage(topo, p, y, ws);
        }
        f0_of_y = true;
        let c = ws.couplers[topo.impact];
        observe_extremes(topo, y, &ws.f0, &ws.element_force_n, &ws.couplers, running, track);

        let at_rest = rest_test(topo, p, y, &ws.couplers, &ws.element_elastic_n, &mut ws.body_scratch);
        let settled = L::and(at_rest, ctl.settle_time_s.le(track.rest_time_s));
        let out_of_time = ctl.t_end_s.le(track.time_s);
        let active = stop(track, running, y, settled, out_of_time);

        observer.at_time(track.time_s);
        observer.on_step(pass, y, &ws.f0, &c, &ws.element_force_n);
        if L::any(active) {
            // From a start at rest at most `max_step_s` (module doc).
            let moving_max_step = L::splat(MOVING_MAX_STEP_S).max(ctl.max_step_s);
            let cap = L::select(at_rest, ctl.max_step_s, moving_max_step);
            let h_try = h.min(cap).min(ctl.t_end_s - track.time_s);
            trial_step(topo, p, h_try, y, ws);
            let mut err = zero;
            for b in 0..topo.n_bodies() {
                err = err.max(ws.k3[topo.x(b)].abs() * inv_tol_x);
                err = err.max(ws.k3[topo.v(b)].abs() * inv_tol_v);
            }
            let proposal_finite = L::and(all_finite(&ws.y_new), all_finite(&ws.k3));
            let mut accept = L::and(active, L::and(proposal_finite, err.le(one)));
            let mut overshoot = one.gt(one);
            if any_breakable {
                let resolvable = h_try.gt(L::splat(BREAK_MIN_STEP_S));
                overshoot = L::and(L::and(active, resolvable), break_overshoot(topo, p, ws));
                accept = L::and(accept, L::not(overshoot));
            }

            keep_last_stage(accept, ws);
            observe_step(topo, p, y, h_try, ws, accept, track);
            for (yi, &yn) in y.iter_mut().zip(&ws.y_new) {
                *yi = L::select(accept, yn, *yi);
            }
            track.time_s = L::select(accept, track.time_s + h_try, track.time_s);
            let rest_time = L::select(at_rest, track.rest_time_s + h_try, zero);
            track.rest_time_s = L::select(accept, rest_time, track.rest_time_s);
            track.steps = L::select(accept, track.steps + one, track.steps);
            let rejected = L::and(active, L::not(accept));
            track.rejected = L::select(rejected, track.rejected + one, track.rejected);

            let mut factor = step_factor(err);
            factor = L::select(accept, factor, factor.min(one));
            factor = L::select(proposal_finite, factor, L::splat(0.2));
            factor = L::select(overshoot, factor.min(L::splat(0.5)), factor);
            h = L::select(active, (h_try * factor).min(moving_max_step), h);
            let collapsed = L::and(active, L::not(min_step.le(h)));
            track.status = L::select(collapsed, L::splat(code::UNSTABLE), track.status);
            track.collapsed = L::select(collapsed, one, track.collapsed);
        }
        pass += 1;
        let ended = L::and(running, L::not(track.running()));
        if L::any(ended) {
            close_energy(topo, p, ctl, y, track, ended);
            let refilled = feed.refill(ended, pass, p, ctl, y, track);
            if L::any(refilled) {
                f0_of_y = false;
                inv_tol_x = one / ctl.tolerance_m;
                inv_tol_v = L::splat(VELOCITY_TIME_S) / ctl.tolerance_m;
                h = L::select(refilled, L::splat(INITIAL_STEP_S).min(ctl.max_step_s), h);
            }
        }
    }
}

/// Lanes whose trial step carries an intact breakable element past `(1 + BREAK_OVERSHOOT)` times
/// its breaking load. There the step is rejected and at least halved until
/// the load is crossed within that margin, so the break happens at a step start close to the
/// breaking load, as with RK4's short steps, instead of late.
#[inline(always)]
fn break_overshoot<L: Lane>(topo: &Topology, p: &Params<L>, ws: &RosenbrockWorkspace<L>) -> L::Mask {
    let one = L::splat(1.0);
    let inv_margin = L::splat(1.0 / (1.0 + BREAK_OVERSHOOT));
    let mut over = one.gt(one);
    for (e, slot) in topo.elements.iter().enumerate() {
        if !slot.kind.can_break() {
            continue;
        }
        let (a, b) = (slot.anchor, slot.body);
        let dx = ws.y_new[topo.x(a)] - ws.y_new[topo.x(b)];
        let dv = ws.y_new[topo.v(a)] - ws.y_new[topo.v(b)];
        let f = slot.kind.eval(&p.elements[e], dx, dv).force_n;
        over = L::or(over, slot.kind.breaks(&p.elements[e], f.abs() * inv_margin));
    }
    over
}

/// The extreme over `s ∈ [0, 1]` of `v + a s + b s²` at its vertex, or at an end of the step
/// where the vertex lies outside (the ends themselves are seen at the steps' starts).
#[inline(always)]
fn vertex<L: Lane>(v: L, a: L, b: L) -> (L, L) {
    let s = (-a / (L::splat(2.0) * b)).clamp(L::splat(0.0), L::splat(1.0));
    (v + s * (a + b * s), s)
}

/// The extreme inside the step of `x_i − x_j` (see [`vertex`]), and where it lies.
#[inline(always)]
fn relative_extreme<L: Lane>(
    topo: &Topology,
    y: &[L],
    h_s: L,
    ws: &RosenbrockWorkspace<L>,
    i: usize,
    j: usize,
) -> (L, L) {
    let (ai, bi) = dense_coefficients(h_s, ws, topo.x(i));
    let (aj, bj) = dense_coefficients(h_s, ws, topo.x(j));
    vertex(y[topo.x(i)] - y[topo.x(j)], ai - aj, bi - bj)
}

/// Updates the extremes inside an accepted step from its dense output (module doc). Plain
/// functions, no closures: everything here must inline into the ISA's entry point.
#[inline(always)]
fn observe_step<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    y: &[L],
    h_s: L,
    ws: &mut RosenbrockWorkspace<L>,
    accept: L::Mask,
    track: &mut Track<L>,
) {
    let first = topo.first_lading();
    for (j, &s) in topo.support.iter().enumerate() {
        let car = topo.lading_car[j];
        let r = relative_extreme(topo, y, h_s, ws, first + j, car).0;
        let towards = towards_impact(topo, car, r);
        track.max_slip_lading_m[j] = keep_max(accept, track.max_slip_lading_m[j], r.abs());
        track.max_towards_impact_m[j] = keep_max(accept, track.max_towards_impact_m[j], towards);
        track.max_away_from_impact_m[j] = keep_max(accept, track.max_away_from_impact_m[j], -towards);
        // A lading on its car (the lower of a stack) slips on its support as on its car.
        let on_support = if s == car { r } else { relative_extreme(topo, y, h_s, ws, first + j, s).0 };
        track.max_slip_on_support_m[j] = keep_max(accept, track.max_slip_on_support_m[j], on_support.abs());
    }
    let mut s_peak = L::splat(0.0);
    for k in 0..topo.n_couplings() {
        let (closing, at) = relative_extreme(topo, y, h_s, ws, k, k + 1);
        let opening = || relative_extreme(topo, y, h_s, ws, k + 1, k).0;
        let (travel, draft) = topo.couplings[k].travels(&p.couplings[k], closing, opening);
        track.max_gear_travel_m = keep_max(accept, track.max_gear_travel_m, travel);
        track.max_coupling_travel_m[k] = keep_max(accept, track.max_coupling_travel_m[k], travel);
        if k == topo.impact {
            s_peak = at;
        }
        if let Some(draft) = draft {
            track.max_gear_travel_m = keep_max(accept, track.max_gear_travel_m, draft);
            track.max_coupling_travel_m[k] = keep_max(accept, track.max_coupling_travel_m[k], draft);
        }
    }
    // Forces and accelerations where the impact coupling's travel peaks inside the step.
    let zero = L::splat(0.0);
    let interior = L::and(accept, L::and(s_peak.gt(zero), L::splat(1.0).gt(s_peak)));
    if !L::any(interior) {
        return;
    }
    for (i, &yi) in y.iter().enumerate() {
        let (a, b) = dense_coefficients(h_s, ws, i);
        ws.rhs[i] = yi + s_peak * (a + b * s_peak);
    }
    let rhs = &ws.rhs;
    derivatives(topo, p, rhs, &mut ws.f1, &mut ws.scratch_force_n, &mut ws.scratch_elastic_n, &mut ws.scratch_couplers);
    for (k, c) in ws.scratch_couplers.iter().enumerate() {
        track.peak_coupler_force_n = keep_max(interior, track.peak_coupler_force_n, c.buff_force_n.abs());
        track.peak_buff_force_n[k] = keep_max(interior, track.peak_buff_force_n[k], c.buff_force_n);
        track.peak_draft_force_n[k] = keep_max(interior, track.peak_draft_force_n[k], c.draft_force_n);
    }
    for b in 0..topo.n_bodies() {
        track.peak_accel_m_s2[b] = keep_max(interior, track.peak_accel_m_s2[b], ws.f1[topo.v(b)].abs());
    }
    for (e, f) in ws.scratch_force_n.iter().enumerate() {
        track.peak_element_force_n[e] = keep_max(interior, track.peak_element_force_n[e], f.abs());
    }
}
