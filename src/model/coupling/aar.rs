//! The AAR coupler (`kind = "aar"`, the default): two draft gears in series (seed eq. 4.2) and
//! the coupler's free slack, in buff and, once latched, in draft. The seed's coupling.
//!
//! In: the closing `s = x_k − x_{k+1}` of the coupling between car `k` and car `k + 1` (positive
//! in buff; 0 at the buff contact, where the impact coupling starts) and its rate `ṡ`. Out: the
//! coupler force (compressive positive; car `k` feels `−F`, car `k + 1` feels `+F`).
//! - buff, `s > 0`: the gear law of seed eqs. 3.2, 4.2, 4.3 at travel `s/2` per gear, closing
//!   speed `ṡ` ([`crate::model::gear::gear_force`], the seed's coupler);
//! - slack, `−slack < s <= 0`: no force;
//! - draft, `s < −slack`, only once the coupling is latched: the yokes compress the same gears,
//!   travel `(−s − slack)/2` per gear, force `−F((−s − slack)/2, −ṡ)` from the same loops, loading
//!   while that travel grows and unloading while it shrinks, with the same blend band.
//!
//! A latched coupling's gears, in buff and in draft, blend their branches passively
//! ([`crate::model::gear::gear_force_passive`]: the friction part of the force does no work on the cars'
//! parting); the seed's symmetric blend, kept for a coupling not (yet) latched, would return, at
//! every stroke of a pair that rings through its slack, a parting speed of the switching speed
//! `v_g` that the gear never stored (`docs/model-cars.md`).
//!
//! A coupling's state is per case (per lane): `latched` (set when it has once closed to contact,
//! `s > 0`, in mode `latching`; from the start for cars coupled before the impact) and `loaded`
//! (its loop picked). A coupling picks its loop once, when its gears first load: at its closing
//! speed `|ṡ|` at that step's start, through `GearSurface::law_at` ([`crate::model::gear_surface`]) (the impact coupling's loop
//! is the impact speed's, picked before the run as the seed has it). Its step start ([`CouplingLaw::start_step`]) latches and
//! picks the loop. Its own keys: none (`slack_mm` and `mode` are the coupler's). Pure: no IO, no
//! allocation.


use super::{Build, Coupler, Coupling, CouplingLaw, COUPLING_COEFFS};
use crate::model::gear::{gear_force, gear_force_passive, gear_partials, gear_partials_passive};
use crate::model::gear_surface::GearSurface;
use crate::model::lane::Lane;
use crate::model::param::ParamSpec;

/// The AAR coupler with two draft gears and slack.
pub struct AarCoupler;

impl CouplingLaw for AarCoupler {
    const KIND: &'static str = "aar";
    const PARAMS: &'static [ParamSpec] = &[];

    fn coupling(_si: &[f64], b: &Build) -> Coupling<f64> {
        let latching = if b.latching { 1.0 } else { 0.0 };
        Coupling {
            law: *b.gear,
            slack_m: b.slack_m,
            // Cars coupled before the impact are coupled: latched in mode `latching`.
            latched: if b.impact { 0.0 } else { latching },
            latching,
            loaded: if b.impact { 1.0 } else { 0.0 },
            coeffs: [0.0; COUPLING_COEFFS],
        }
    }

    #[inline(always)]
    fn force<L: Lane>(c: &Coupling<L>, s: L, ds: L, _z: &[L]) -> Coupler<L> {
        coupling_force(c, s, ds)
    }

    #[inline(always)]
    fn partials<L: Lane>(c: &Coupling<L>, s: L, ds: L) -> (L, L) {
        coupling_partials(c, s, ds)
    }

    /// Latches in mode `latching` once closed to contact (`s > 0`), and picks the loop once its
    /// gears begin to load (`s > 0`, or latched and `−s > slack`) at its closing speed `|ṡ|`.
    #[inline(always)]
    fn start_step<L: Lane>(
        c: &mut Coupling<L>,
        surface: &GearSurface<L>,
        s: L,
        ds: L,
        running: L::Mask,
        extrapolated: &mut L,
    ) -> bool {
        let (zero, half, one) = (L::splat(0.0), L::splat(0.5), L::splat(1.0));
        // Field by field in place: a copy of the coupling (its law is some thirty lane vectors)
        // on every step start cost ~5 % of the adaptive loop.
        let latch = L::and(running, L::and(c.latching.gt(half), L::and(half.gt(c.latched), s.gt(zero))));
        if L::any(latch) {
            c.latched = L::select(latch, one, c.latched);
        }
        let draft = L::and(c.latched.gt(half), (-s - c.slack_m).gt(zero));
        let onset = L::and(running, L::and(half.gt(c.loaded), L::or(s.gt(zero), draft)));
        if !L::any(onset) {
            return false;
        }
        // A floor keeps the energy law finite at a coupling that closes at rest (m/s).
        let speed = ds.abs().max(L::splat(1e-6));
        let law = surface.law_at(speed, &c.law);
        c.law = law.select(onset, &c.law);
        c.loaded = L::select(onset, one, c.loaded);
        *extrapolated = L::select(L::and(onset, surface.outside(speed)), one, *extrapolated);
        true
    }

    /// Not latched: open and opening (`s <= 0`, `ṡ <= 0`), as in the seed; latched: the cars
    /// moving together.
    #[inline(always)]
    fn at_rest<L: Lane>(c: &Coupling<L>, q: &Coupler<L>, _z: &[L], rest_speed_m_s: L) -> L::Mask {
        let zero = L::splat(0.0);
        let open = L::and(q.travel_m.le(zero), q.closing_speed_m_s.le(zero));
        let latched = c.latched.gt(L::splat(0.5));
        if L::any(latched) {
            let together = q.closing_speed_m_s.abs().le(rest_speed_m_s);
            L::or(L::and(latched, together), L::and(L::not(latched), open))
        } else {
            open
        }
    }

    #[inline(always)]
    fn travels<L: Lane>(c: &Coupling<L>, s_max: L, o_max: impl FnOnce() -> L) -> (L, Option<L>) {
        let half = L::splat(0.5);
        let latched = c.latched.gt(half);
        let draft = L::any(latched).then(|| L::select(latched, (o_max() - c.slack_m) * half, L::splat(0.0)));
        (s_max * half, draft)
    }
}
/// The coupler quantities of one coupling at closing `closing_m` (`s`) and rate `closing_speed_m_s`.
#[inline(always)]
pub(super) fn coupling_force<L: Lane>(c: &Coupling<L>, closing_m: L, closing_speed_m_s: L) -> Coupler<L> {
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
pub(super) fn coupling_partials<L: Lane>(c: &Coupling<L>, closing_m: L, closing_speed_m_s: L) -> (L, L) {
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
