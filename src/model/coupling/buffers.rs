//! Side buffers and a screw coupling (`kind = "buffers"`), the coupling of wagons in Europe and
//! most of the world, for which the UIC loading guidelines are written.
//!
//! In: the closing `s` and its rate `ṡ` (positive in buff). Out: the coupler force.
//! - buff: two buffer pairs side by side, each pair two equal buffers in series (one per car
//!   end), so each buffer strokes `x = s/2` and the coupling pushes with `2 F_b(x, ṡ)`. One
//!   buffer's characteristic is its category's: a loading curve `F_l(ξ) = F_0 + (F_1 − F_0) ξ^n`
//!   in `ξ = x / L` over the stroke `L`, with `F_1` set by the energy `W` the buffer takes over
//!   its stroke (`W = L (F_0 + (F_1 − F_0)/(n + 1))`), unloading at `(1 − a) F_l` where `a` is the
//!   fraction of the loading work a cycle dissipates, solid past `L`. The branches blend
//!   passively over `0 <= ṡ <= v_g` (the draft gears' switching speed;
//!   [`crate::model::gear::gear_force_passive`]), so a cycle to full stroke and back dissipates
//!   `4 a W` and no energy is created.
//! - draft: the screw coupling, a spring of stiffness `k_s` (its draw gear's) that is taut for
//!   `s < s_t`: `T = k_s (s_t − s)`. Tightened with a pretension `P > 0`, the couplings within a
//!   group start at the closing `s_0` where the buffers' unloading force balances it
//!   (`2 F_b,u(s_0/2) = P`) and `s_t = s_0 + P/k_s`: the coupling carries draft from the start
//!   and no buff beyond the buffers'. Without pretension it is loose by the coupler's slack:
//!   `s_t = −slack`.
//! - The impact coupling's screw coupling is not connected (wagons are coupled by hand after
//!   they meet): it carries buff only. The couplings within a group are connected.
//!
//! Its keys and their sources are in `docs/couplings.md` (stroke 105/150 mm: EN 15551's scope;
//! the category energies are a secondary source's, the rest ASSUMED). Pure: no IO, no allocation.

use super::{Build, Coupler, Coupling, CouplingLaw, COUPLING_COEFFS};
use crate::model::gear::{gear_force_passive, gear_partials_passive, GearLaw, GEAR_COEFFS};
use crate::model::lane::Lane;
use crate::model::param::{index_of, ParamSpec, Range};

/// Side buffers and a screw coupling.
pub struct SideBuffers;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::with_default("buffer_stroke_mm", "mm", 1e-3, Range::left_open(0.0, 500.0), 105.0),
    ParamSpec::with_default("buffer_energy_kj", "kJ", 1e3, Range::POSITIVE, 30.0),
    ParamSpec::with_default("buffer_preload_kn", "kN", 1e3, Range::NON_NEGATIVE, 20.0),
    ParamSpec::with_default("buffer_exponent", "1", 1.0, Range::closed(1.0, 8.0), 3.0),
    ParamSpec::with_default("buffer_absorption", "1", 1.0, Range { lo: 0.0, lo_open: false, hi: 1.0, hi_open: true }, 0.5),
    ParamSpec::with_default("buffer_solid_stiffness_kn_per_mm", "kN/mm", 1e6, Range::POSITIVE, 1000.0),
    ParamSpec::with_default("screw_stiffness_kn_per_mm", "kN/mm", 1e6, Range::POSITIVE, 8.0),
    ParamSpec::with_default("screw_pretension_kn", "kN", 1e3, Range::NON_NEGATIVE, 0.0),
];
const STROKE: usize = index_of(PARAMS, "buffer_stroke_mm");
const ENERGY: usize = index_of(PARAMS, "buffer_energy_kj");
const PRELOAD: usize = index_of(PARAMS, "buffer_preload_kn");
const EXPONENT: usize = index_of(PARAMS, "buffer_exponent");
const ABSORPTION: usize = index_of(PARAMS, "buffer_absorption");
const SOLID: usize = index_of(PARAMS, "buffer_solid_stiffness_kn_per_mm");
const SCREW_K: usize = index_of(PARAMS, "screw_stiffness_kn_per_mm");
const PRETENSION: usize = index_of(PARAMS, "screw_pretension_kn");

/// Coefficients: the screw's stiffness (N/m), the closing below which it is taut (m), the
/// closing the coupled cars start at (m).
const K_S: usize = 0;
const S_TAUT: usize = 1;
const S_0: usize = 2;

/// The coupling's buff law, two buffer pairs in parallel, from the SI parameter values
/// (`inv_switching_speed_s_per_m` is the draft gears' `1/v_g`).
pub fn buffer_law(si: &[f64], inv_switching_speed_s_per_m: f64) -> GearLaw<f64> {
    let (l, w, f0, n) = (si[STROKE], si[ENERGY], si[PRELOAD], si[EXPONENT] as usize);
    let rise = (n as f64 + 1.0) * (w / l - f0);
    let keep = 1.0 - si[ABSORPTION];
    let mut load_n = [0.0; GEAR_COEFFS];
    load_n[0] = 2.0 * f0;
    load_n[n] += 2.0 * rise;
    GearLaw {
        inv_travel_ref_per_m: 1.0 / l,
        load_n,
        unload_n: load_n.map(|c| keep * c),
        load_end_slope_n: 2.0 * n as f64 * rise,
        unload_end_slope_n: keep * 2.0 * n as f64 * rise,
        solid_travel_m: l,
        solid_stiffness_n_per_m: 2.0 * si[SOLID],
        inv_switching_speed_s_per_m,
    }
}

/// The closing at which the buffers' unloading force (at rest) is `force_n` (m), by bisection
/// over the stroke; 0 where even a touch exceeds it.
fn closing_at_rest_force(law: &GearLaw<f64>, force_n: f64) -> f64 {
    let at = |s: f64| gear_force_passive(law, 0.5 * s, 0.0);
    let (mut lo, mut hi) = (0.0, 2.0 / law.inv_travel_ref_per_m);
    if force_n <= 0.0 || at(1e-12) >= force_n {
        return 0.0;
    }
    while at(hi) < force_n {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if at(mid) < force_n {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl CouplingLaw for SideBuffers {
    const KIND: &'static str = "buffers";
    const PARAMS: &'static [ParamSpec] = PARAMS;

    fn check(si: &[f64]) -> Result<(), (&'static str, &'static str)> {
        if si[EXPONENT].fract() != 0.0 {
            return Err(("buffer_exponent", "must be a whole number from 1 to 8"));
        }
        if si[ENERGY] <= si[PRELOAD] * si[STROKE] {
            return Err(("buffer_energy_kj", "must exceed buffer_preload_kn × buffer_stroke_mm: the loading curve would fall"));
        }
        Ok(())
    }

    fn check_slack(si: &[f64], slack_m: f64) -> Option<(&'static str, &'static str)> {
        (si[PRETENSION] > 0.0 && slack_m > 0.0).then_some((
            "screw_pretension_kn",
            "a tightened screw coupling has no slack: give the coupling slack_mm = 0, or no pretension",
        ))
    }

    fn coupling(si: &[f64], b: &Build) -> Coupling<f64> {
        let law = buffer_law(si, b.gear.inv_switching_speed_s_per_m);
        let (k_s, p) = (si[SCREW_K], si[PRETENSION]);
        let s_0 = closing_at_rest_force(&law, p);
        let s_taut = if p > 0.0 { s_0 + p / k_s } else { -b.slack_m };
        let mut coeffs = [0.0; COUPLING_COEFFS];
        coeffs[K_S] = k_s;
        coeffs[S_TAUT] = s_taut;
        coeffs[S_0] = if b.impact { 0.0 } else { s_0 };
        Coupling {
            law,
            slack_m: b.slack_m,
            // The impact coupling's screw coupling is not connected; the others are.
            latched: if b.impact { 0.0 } else { 1.0 },
            latching: 0.0,
            loaded: 1.0,
            coeffs,
        }
    }

    fn coupled_closing_m(c: &Coupling<f64>) -> f64 {
        c.coeffs[S_0]
    }

    #[inline(always)]
    fn force<L: Lane>(c: &Coupling<L>, s: L, ds: L, _z: &[L]) -> Coupler<L> {
        let (zero, half) = (L::splat(0.0), L::splat(0.5));
        let travel_m = s * half;
        let buff_n = gear_force_passive(&c.law, travel_m, ds);
        let connected = c.latched.gt(half);
        let stretch = L::select(connected, (c.coeffs[S_TAUT] - s).max(zero), zero);
        let draft_n = c.coeffs[K_S] * stretch;
        Coupler {
            travel_m,
            closing_speed_m_s: ds,
            force_n: buff_n - draft_n,
            buff_force_n: buff_n,
            // The screw's stretch is no gear's travel: `max_gear_travel` and `gear_solid` are the
            // buffers'.
            draft_travel_m: zero,
            draft_force_n: draft_n,
        }
    }

    #[inline(always)]
    fn partials<L: Lane>(c: &Coupling<L>, s: L, ds: L) -> (L, L) {
        let (zero, half) = (L::splat(0.0), L::splat(0.5));
        let (kb, cb) = gear_partials_passive(&c.law, s * half, ds);
        let taut = L::and(c.latched.gt(half), c.coeffs[S_TAUT].gt(s));
        (kb * half + L::select(taut, c.coeffs[K_S], zero), cb)
    }

    #[inline(always)]
    fn at_rest<L: Lane>(c: &Coupling<L>, q: &Coupler<L>, _z: &[L], rest_speed_m_s: L) -> L::Mask {
        let zero = L::splat(0.0);
        let open = L::and(q.travel_m.le(zero), q.closing_speed_m_s.le(zero));
        let connected = c.latched.gt(L::splat(0.5));
        let together = q.closing_speed_m_s.abs().le(rest_speed_m_s);
        L::or(L::and(connected, together), L::and(L::not(connected), open))
    }

    #[inline(always)]
    fn travels<L: Lane>(_c: &Coupling<L>, s_max: L, _o_max: impl FnOnce() -> L) -> (L, Option<L>) {
        (s_max * L::splat(0.5), None)
    }
}
