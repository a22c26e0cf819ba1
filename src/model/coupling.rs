//! A coupling between two neighbouring cars of the line: two draft gears in series (seed eq. 4.2)
//! and the coupler's free slack, in buff and, once latched, in draft.
//!
//! In: the closing `s = x_k − x_{k+1}` of the coupling between car `k` and car `k + 1` (positive
//! in buff; 0 at the buff contact, where the impact coupling starts) and its rate `ṡ`. Out: the
//! coupler force (compressive positive; car `k` feels `−F`, car `k + 1` feels `+F`).
//! - buff, `s > 0`: the gear law of seed eqs. 3.2, 4.2, 4.3 at travel `s/2` per gear, closing
//!   speed `ṡ` ([`super::gear::gear_force`], the seed's coupler);
//! - slack, `−slack < s <= 0`: no force;
//! - draft, `s < −slack`, only once the coupling is latched: the yokes compress the same gears,
//!   travel `(−s − slack)/2` per gear, force `−F((−s − slack)/2, −ṡ)` from the same loops, loading
//!   while that travel grows and unloading while it shrinks, with the same blend band.
//!
//! A latched coupling's gears, in buff and in draft, blend their branches passively
//! ([`super::gear::gear_force_passive`]: the friction part of the force does no work on the cars'
//! parting); the seed's symmetric blend, kept for a coupling not (yet) latched, would return, at
//! every stroke of a pair that rings through its slack, a parting speed of the switching speed
//! `v_g` that the gear never stored (`docs/model-cars.md`).
//!
//! A coupling's state is per case (per lane): `latched` (set when it has once closed to contact,
//! `s > 0`, in mode `latching`; from the start for cars coupled before the impact) and `loaded`
//! (its loop picked). A coupling picks its loop once, when its gears first load: at its closing
//! speed `|ṡ|` at that step's start, through `GearSurface::law_at` ([`super::gear_surface`]) (the impact coupling's loop
//! is the impact speed's, picked before the run as the seed has it). The kernel calls
//! [`update_couplings`] at the start of each step. Pure: no IO, no allocation.

use super::gear::{gear_force, gear_force_passive, gear_partials, gear_partials_passive, GearLaw};
use super::lane::Lane;

/// The coupling parameters and state of one case (or one lane per case).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling<L> {
    /// The draft-gear law at this coupling's loop speed.
    pub law: GearLaw<L>,
    /// Free slack of the coupler (m), >= 0.
    pub slack_m: L,
    /// 1 once latched (carries draft), else 0.
    pub latched: L,
    /// 1 in mode `latching` (latches on first contact), 0 in mode `buff_only`.
    pub latching: L,
    /// 1 once the loop is picked, else 0.
    pub loaded: L,
}

impl<L: Lane> Coupling<L> {
    /// The seed's coupling: buff only, its loop `law` picked, no slack.
    pub fn buff_only(law: GearLaw<L>) -> Self {
        let (z, one) = (L::splat(0.0), L::splat(1.0));
        Coupling { law, slack_m: z, latched: z, latching: z, loaded: one }
    }
}

/// Coupler quantities of one coupling in one derivative evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Coupler<L> {
    /// Buff travel of one draft gear, `s/2` (m), eq. 4.2.
    pub travel_m: L,
    /// Closing speed of the cars, `ṡ` (m/s), eq. 4.3.
    pub closing_speed_m_s: L,
    /// Coupler force (N, compressive positive), eq. 3.2 in buff, minus the draft force.
    pub force_n: L,
    /// The buff part of it (N, >= 0).
    pub buff_force_n: L,
    /// Draft travel of one gear, `(−s − slack)/2`, where latched (m; 0 where not).
    pub draft_travel_m: L,
    /// The draft force (N, >= 0; the coupler pulls with it).
    pub draft_force_n: L,
}

impl<L: Lane> Coupler<L> {
    /// No travel, no force.
    #[inline(always)]
    pub fn zero() -> Self {
        let z = L::splat(0.0);
        Coupler { travel_m: z, closing_speed_m_s: z, force_n: z, buff_force_n: z, draft_travel_m: z, draft_force_n: z }
    }

    /// `a` in the lanes of `mask`, `b` elsewhere, field by field.
    #[inline(always)]
    pub fn select(mask: L::Mask, a: &Self, b: &Self) -> Self {
        let s = |x: L, y: L| L::select(mask, x, y);
        Coupler {
            travel_m: s(a.travel_m, b.travel_m),
            closing_speed_m_s: s(a.closing_speed_m_s, b.closing_speed_m_s),
            force_n: s(a.force_n, b.force_n),
            buff_force_n: s(a.buff_force_n, b.buff_force_n),
            draft_travel_m: s(a.draft_travel_m, b.draft_travel_m),
            draft_force_n: s(a.draft_force_n, b.draft_force_n),
        }
    }
}

/// The coupler quantities of one coupling at closing `closing_m` (`s`) and rate `closing_speed_m_s`.
#[inline(always)]
pub fn coupling_force<L: Lane>(c: &Coupling<L>, closing_m: L, closing_speed_m_s: L) -> Coupler<L> {
    let zero = L::splat(0.0);
    let half = L::splat(0.5);
    let travel_m = closing_m * half;
    let seed_n = gear_force(&c.law, travel_m, closing_speed_m_s);
    let latched = c.latched.gt(half);
    // Draft is evaluated only where some lane is latched: a buff-only line pays nothing for it,
    // and its force is exactly the seed's.
    let (buff_n, draft_travel_m, draft_n) = if L::any(latched) {
        let buff_n = L::select(latched, gear_force_passive(&c.law, travel_m, closing_speed_m_s), seed_n);
        let t = (-closing_m - c.slack_m) * half;
        let draft_n = gear_force_passive(&c.law, t, -closing_speed_m_s);
        (buff_n, L::select(latched, t, zero), L::select(latched, draft_n, zero))
    } else {
        (seed_n, zero, zero)
    };
    Coupler {
        travel_m,
        closing_speed_m_s,
        force_n: if L::any(latched) { buff_n - draft_n } else { buff_n },
        buff_force_n: buff_n,
        draft_travel_m,
        draft_force_n: draft_n,
    }
}

/// The slopes of [`coupling_force`]'s force: `∂F/∂s` (N/m, per metre of closing) and `∂F/∂ṡ`
/// (N s/m), for the adaptive method's Jacobian.
#[inline(always)]
pub fn coupling_partials<L: Lane>(c: &Coupling<L>, closing_m: L, closing_speed_m_s: L) -> (L, L) {
    let half = L::splat(0.5);
    let (kb, cb) = gear_partials(&c.law, closing_m * half, closing_speed_m_s);
    let latched = c.latched.gt(half);
    if L::any(latched) {
        let (kp, cp) = gear_partials_passive(&c.law, closing_m * half, closing_speed_m_s);
        let (kb, cb) = (L::select(latched, kp, kb), L::select(latched, cp, cb));
        // d/ds of −F((−s − slack)/2, −ṡ) is +k_d/2; d/dṡ is +c_d.
        let t = (-closing_m - c.slack_m) * half;
        let (kd, cd) = gear_partials_passive(&c.law, t, -closing_speed_m_s);
        let zero = L::splat(0.0);
        ((kb + L::select(latched, kd, zero)) * half, cb + L::select(latched, cd, zero))
    } else {
        (kb * half, cb)
    }
}
