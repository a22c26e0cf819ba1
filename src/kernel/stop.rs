//! The stopping rule, written once for both methods, and the energy check at a case's end.
//!
//! At each step's start, on the running lanes' state `y_n` ([`stop`]):
//! - *unstable*: some state entry is not finite;
//! - *settled* (status ok): the rest criterion ([`rest_test`]) has held long enough: for
//!   `settle_steps` consecutive steps (RK4), or at `y_n` and at the start of every accepted step
//!   over the last `settle_time_s` (adaptive). The criterion: every coupling is at rest by its
//!   kind (`CouplingLaw::at_rest`; an AAR coupler not latched: open and opening, `Δx <= 0` and
//!   `Δv <= 0`, as in the seed; a latched one: its cars moving together, `|ṡ| <=`
//!   [`REST_SPEED_M_S`]), every braked car stands (`|ẋ| <=`
//!   [`REST_SPEED_M_S`]), every element's two bodies move with a relative speed of at most
//!   [`REST_SPEED_M_S`] (a fixed speed, not the friction switching speed), and on every lading
//!   the elastic force of its elements (springs, lashings, blocking) is at most what its contact
//!   can hold at rest (`Element::holding_n`: a friction contact's `μ_s N`, `μN` without a static
//!   coefficient) plus [`REST_FORCE_N`]. Then nothing would move the ladings again:
//!   without elastic force the struck car and its ladings feel only internal friction, which
//!   damps every relative speed; an elastic force that friction holds does not slide the lading
//!   (an undamped spring without friction never settles);
//! - *not settled*: the end of the case's time (`max_steps`, `t_end_s`) was reached first.
//!
//! A settled case whose energy balance misses by more than `energy_tolerance × E₀ +`
//! [`ENERGY_FLOOR_J`] is unstable ([`close_energy`], when the case ends; so a case with no or almost no energy, a
//! coupling at 0 or 1e-4 km/h, is ok when nothing in it goes wrong).

use super::control::Control;
use super::track::{code, Track};
use crate::model::brake;
use crate::model::system::{couplings_at_rest, mechanical_energy, Coupler, Params, Topology};
use crate::model::Lane;

/// Relative speed below which two bodies count as moving together (m/s).
pub const REST_SPEED_M_S: f64 = 1e-3;
/// Elastic force on a lading, beyond what its friction holds, that still counts as at rest (N).
pub const REST_FORCE_N: f64 = 0.1;
/// Energy residual that is always accepted (J), whatever `E₀`: one step across the draft gear's
/// preload jump at contact errs by up to `F v h` (80 kN × 3e-5 m/s × 1e-5 s ≈ 2e-5 J at
/// 1e-4 km/h), which is no instability, and below a millijoule a residual says nothing about the
/// impacts this tool is for (E₀ of 1e4–1e6 J).
pub const ENERGY_FLOOR_J: f64 = 1e-3;

/// The stopping rule on `y_n` in the `running` lanes, given whether the rest criterion has held
/// long enough (`settled`) and whether the case's time is up (`out_of_time`): sets their status
/// (unstable over ok over not settled) and returns the lanes still running.
#[inline(always)]
pub fn stop<L: Lane>(
    track: &mut Track<L>,
    running: L::Mask,
    y: &[L],
    settled: L::Mask,
    out_of_time: L::Mask,
) -> L::Mask {
    let finite = all_finite(y);
    let mut status = track.status;
    status = L::select(out_of_time, L::splat(code::NOT_SETTLED), status);
    status = L::select(settled, L::splat(code::OK), status);
    status = L::select(finite, status, L::splat(code::UNSTABLE));
    track.status = L::select(running, status, track.status);
    track.running()
}

/// Whether every entry of `y` is finite (their sum is).
#[inline(always)]
pub(crate) fn all_finite<L: Lane>(y: &[L]) -> L::Mask {
    let mut sum = L::splat(0.0);
    for &v in y.iter() {
        sum = sum + v;
    }
    sum.is_finite()
}

/// The rest criterion of the module doc on `y` (with its couplings' quantities and the elastic
/// element forces of its evaluation); `body_scratch` holds one value per body.
#[inline(always)]
pub(crate) fn rest_test<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    y: &[L],
    couplers: &[Coupler<L>],
    element_elastic_n: &[L],
    body_scratch: &mut [L],
) -> L::Mask {
    let zero = L::splat(0.0);
    let rest_speed = L::splat(REST_SPEED_M_S);
    let rest_force = L::splat(REST_FORCE_N);
    let mut at_rest = couplings_at_rest(topo, p, y, couplers, rest_speed);
    for (car, &braked) in topo.braked.iter().enumerate() {
        if braked {
            let stands = y[topo.v(car)].abs().le(rest_speed);
            let no_brake = L::not(brake::capacity_n(&p.brakes[car]).gt(zero));
            at_rest = L::and(at_rest, L::or(stands, no_brake));
        }
    }
    body_scratch.fill(zero);
    for (e, &el) in element_elastic_n.iter().enumerate() {
        let slot = &topo.elements[e];
        let dv = y[topo.v(slot.anchor)] - y[topo.v(slot.body)];
        at_rest = L::and(at_rest, dv.abs().le(rest_speed));
        body_scratch[slot.body] = body_scratch[slot.body] + el;
        body_scratch[slot.anchor] = body_scratch[slot.anchor] - el;
    }
    for j in 0..topo.n_ladings() {
        let contact = topo.contact(j);
        let held = topo.elements[contact].kind.holding_n(&p.elements[contact]) + rest_force;
        at_rest = L::and(at_rest, body_scratch[topo.first_lading() + j].abs().le(held));
    }
    at_rest
}

/// The energy residual of the lanes `ended` (their cases just ended), and status unstable
/// where it is over tolerance; the other lanes are left as they are.
#[inline(always)]
pub(crate) fn close_energy<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    ctl: &Control<L>,
    y: &[L],
    track: &mut Track<L>,
    ended: L::Mask,
) {
    let mut absorbed = mechanical_energy(topo, p, y);
    absorbed = absorbed + y[topo.w_gear()] + y[topo.w_friction()] + y[topo.w_damping()] + track.work_break_j;
    if topo.any_deformable() {
        absorbed = absorbed + track.work_plastic_j;
    }
    if topo.any_braked() {
        absorbed = absorbed + y[topo.w_brake()];
    }
    let residual = track.initial_energy_j - absorbed;
    track.energy_residual_j = L::select(ended, residual, track.energy_residual_j);
    let allowed = ctl.energy_tolerance * track.initial_energy_j + L::splat(ENERGY_FLOOR_J);
    let off_balance = allowed.lt_abs(residual);
    let bad = L::and(ended, L::or(off_balance, L::not(residual.is_finite())));
    track.status = L::select(bad, L::splat(code::UNSTABLE), track.status);
}

/// `limit < |v|`, written with the lane's `le`: `!(|v| <= limit)`, which is also true for NaN.
trait LtAbs: Lane {
    fn lt_abs(self, v: Self) -> Self::Mask;
}
impl<L: Lane> LtAbs for L {
    #[inline(always)]
    fn lt_abs(self, v: Self) -> Self::Mask {
        L::not(v.abs().le(self))
    }
}
