//! Latching and loop picking, at the start of each step: a coupling in mode `latching` that has
//! closed to contact latches (from then on it carries draft), and a coupling whose gears begin to
//! load picks its loop at its closing speed (`super::coupling`, `super::gear_surface`).
//!
//! In: the state at a step's start and the lanes still running. Out: each coupling's `latched`,
//! `loaded` and law updated in [`Params`], and the lanes where a loop speed lies outside the
//! tested loops. Pure: no IO, no allocation.

use super::gear::GearLaw;
use super::lane::Lane;
use super::system::{Params, Topology};

/// At the start of a step on `y`, in the `running` lanes: latches every coupling in mode
/// `latching` that is closed to contact (`s > 0`), and picks the loop of every coupling whose
/// gears begin to load (`s > 0`, or latched and `−s > slack`) at its closing speed `|ṡ|`,
/// setting `extrapolated` where that speed lies outside the tested loops. Returns whether a law
/// changed in some lane (the step's first evaluation must then be done again).
#[inline(always)]
pub fn update_couplings<L: Lane>(
    topo: &Topology,
    p: &mut Params<L>,
    y: &[L],
    running: L::Mask,
    extrapolated: &mut L,
) -> bool {
    let (zero, half, one) = (L::splat(0.0), L::splat(0.5), L::splat(1.0));
    let mut changed = false;
    for k in 0..topo.n_couplings() {
        let s = y[topo.x(k)] - y[topo.x(k + 1)];
        // Field by field in place: a copy of the coupling (its law is some thirty lane vectors)
        // on every step start cost ~5 % of the adaptive loop.
        let c = &mut p.couplings[k];
        let latch = L::and(running, L::and(c.latching.gt(half), L::and(half.gt(c.latched), s.gt(zero))));
        if L::any(latch) {
            c.latched = L::select(latch, one, c.latched);
        }
        let draft = L::and(c.latched.gt(half), (-s - c.slack_m).gt(zero));
        let onset = L::and(running, L::and(half.gt(c.loaded), L::or(s.gt(zero), draft)));
        if L::any(onset) {
            // A floor keeps the energy law finite at a coupling that closes at rest (m/s).
            let speed = (y[topo.v(k)] - y[topo.v(k + 1)]).abs().max(L::splat(1e-6));
            let law = p.surface.law_at(speed, &c.law);
            c.law = select_law(onset, &law, &c.law);
            c.loaded = L::select(onset, one, c.loaded);
            *extrapolated = L::select(L::and(onset, p.surface.outside(speed)), one, *extrapolated);
            changed = true;
        }
    }
    changed
}

/// `a` in the lanes of `mask`, `b` elsewhere, field by field.
#[inline(always)]
fn select_law<L: Lane>(mask: L::Mask, a: &GearLaw<L>, b: &GearLaw<L>) -> GearLaw<L> {
    let s = |x: L, y: L| L::select(mask, x, y);
    GearLaw {
        inv_travel_ref_per_m: s(a.inv_travel_ref_per_m, b.inv_travel_ref_per_m),
        load_n: std::array::from_fn(|j| s(a.load_n[j], b.load_n[j])),
        unload_n: std::array::from_fn(|j| s(a.unload_n[j], b.unload_n[j])),
        load_end_slope_n: s(a.load_end_slope_n, b.load_end_slope_n),
        unload_end_slope_n: s(a.unload_end_slope_n, b.unload_end_slope_n),
        solid_travel_m: s(a.solid_travel_m, b.solid_travel_m),
        solid_stiffness_n_per_m: s(a.solid_stiffness_n_per_m, b.solid_stiffness_n_per_m),
        inv_switching_speed_s_per_m: s(a.inv_switching_speed_s_per_m, b.inv_switching_speed_s_per_m),
    }
}
