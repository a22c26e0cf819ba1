//! An end-of-car cushioning unit (`kind = "cushioning"`): the hydraulic unit a North-American car
//! built for fragile lading carries in place of a draft gear (AAR M-921), coupled to a car with
//! a standard draft gear, the remedy the industry uses for lading damage in yard impacts.
//!
//! In: the closing `s`, its rate `ṡ` and the unit's stroke `u` (an internal state, >= 0). Out:
//! the coupler force and `u̇`. The unit and the other car's draft gear are in series through the
//! coupler: the gear travels `g = s − u` (one gear, the study's loops, picked at its closing speed
//! as an AAR coupler's) and the force through both is the gear's, `F = F_g(g, ṡ)`, blended
//! passively ([`crate::model::gear::gear_force_passive`]; its branch is taken from the coupling's
//! rate `ṡ`, not the gear's own `ġ = ṡ − u̇`: an approximation, `docs/couplings.md`). The unit
//! strokes when that force passes what holds it:
//! `F = P + k_r u + k_solid (u − L)⁺ + c_v u̇ + c_q u̇|u̇|`
//! (preload `P`, gas-spring return `k_r`, solid past its travel `L`, a laminar and an orifice
//! term), so `u̇ = 2E / (c_v + √(c_v² + 4 c_q |E|))` with `E = F − P − k_r u − k_solid (u − L)⁺`,
//! and `u̇ = 0` at its stop (`u <= 0`, `E < 0`). Unloaded, the return spring pushes it back out
//! through the same orifices. The unit acts in buff; in draft (latched) the coupler pulls through
//! the gear over the slack, as an AAR coupler's.
//!
//! The work it takes is in the coupling's work `W_gear = ∫ F ṡ dt` with the gear's, so the energy
//! balance needs nothing of its own. The adaptive method does not integrate it (the unit's
//! stroke is a first-order state the Rosenbrock body matrix does not hold): a study with it runs
//! `method = "rk4"`. Pure: no IO, no allocation.

use super::aar::AarCoupler;
use super::{Build, Coupler, Coupling, CouplingLaw, COUPLING_COEFFS};
use crate::model::gear::{gear_force_passive, gear_partials_passive};
use crate::model::gear_surface::GearSurface;
use crate::model::lane::Lane;
use crate::model::param::{index_of, ParamSpec, Range};

/// An end-of-car cushioning unit in series with a draft gear.
pub struct Cushioning;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::with_default("unit_travel_mm", "mm", 1e-3, Range::left_open(0.0, 1000.0), 381.0),
    ParamSpec::with_default("unit_preload_kn", "kN", 1e3, Range::POSITIVE, 445.0),
    ParamSpec::with_default("unit_return_rate_kn_per_mm", "kN/mm", 1e6, Range::NON_NEGATIVE, 0.2),
    ParamSpec::with_default("unit_damping_kn_s_per_m", "kN s/m", 1e3, Range::POSITIVE, 100.0),
    ParamSpec::with_default("unit_orifice_kn_s2_per_m2", "kN s²/m²", 1e3, Range::NON_NEGATIVE, 110.0),
    ParamSpec::with_default("unit_solid_stiffness_kn_per_mm", "kN/mm", 1e6, Range::POSITIVE, 1000.0),
];

/// Coefficients: the unit's parameters in SI, in the order of its table.
const TRAVEL: usize = index_of(PARAMS, "unit_travel_mm");
const PRELOAD: usize = index_of(PARAMS, "unit_preload_kn");
const RETURN: usize = index_of(PARAMS, "unit_return_rate_kn_per_mm");
const LAMINAR: usize = index_of(PARAMS, "unit_damping_kn_s_per_m");
const ORIFICE: usize = index_of(PARAMS, "unit_orifice_kn_s2_per_m2");
const SOLID: usize = index_of(PARAMS, "unit_solid_stiffness_kn_per_mm");

/// The unit's force at stroke `u` and stroke rate `u_rate_m_s` (N): what it resists with.
pub fn unit_force_n(si: &[f64], u_m: f64, u_rate_m_s: f64) -> f64 {
    si[PRELOAD]
        + si[RETURN] * u_m
        + si[SOLID] * (u_m - si[TRAVEL]).max(0.0)
        + si[LAMINAR] * u_rate_m_s
        + si[ORIFICE] * u_rate_m_s * u_rate_m_s.abs()
}

/// The stroke rate `u̇` (m/s) at which the unit at stroke `u` carries `force_n`.
#[inline(always)]
fn stroke_rate<L: Lane>(c: &Coupling<L>, force_n: L, u: L) -> L {
    let (zero, two, four) = (L::splat(0.0), L::splat(2.0), L::splat(4.0));
    let k = &c.coeffs;
    let held = k[PRELOAD] + k[RETURN] * u + k[SOLID] * (u - k[TRAVEL]).max(zero);
    let excess = force_n - held;
    let cv = k[LAMINAR];
    // The lane types have no square root; `powf(0.5)` is one per lane, the same in each.
    let root = (cv * cv + four * k[ORIFICE] * excess.abs()).powf(L::splat(0.5));
    let rate = two * excess / (cv + root);
    L::select(L::and(u.le(zero), zero.gt(excess)), zero, rate)
}

impl CouplingLaw for Cushioning {
    const KIND: &'static str = "cushioning";
    const PARAMS: &'static [ParamSpec] = PARAMS;
    const STATES: usize = 1;
    const STATE_OUTPUTS: &'static [&'static str] = &["max_unit_stroke"];
    const IMPLICIT: bool = false;

    fn coupling(si: &[f64], b: &Build) -> Coupling<f64> {
        let mut c = AarCoupler::coupling(&[], b);
        c.coeffs[..PARAMS.len()].copy_from_slice(&si[..PARAMS.len()]);
        debug_assert!(PARAMS.len() <= COUPLING_COEFFS);
        c
    }

    #[inline(always)]
    fn force<L: Lane>(c: &Coupling<L>, s: L, ds: L, z: &[L]) -> Coupler<L> {
        let (zero, half) = (L::splat(0.0), L::splat(0.5));
        let travel_m = s - z[0];
        let buff_n = gear_force_passive(&c.law, travel_m, ds);
        let latched = c.latched.gt(half);
        let (draft_travel_m, draft_n) = if L::any(latched) {
            let t = -s - c.slack_m;
            let f = gear_force_passive(&c.law, t, -ds);
            (L::select(latched, t, zero), L::select(latched, f, zero))
        } else {
            (zero, zero)
        };
        Coupler { travel_m, closing_speed_m_s: ds, force_n: buff_n - draft_n, buff_force_n: buff_n, draft_travel_m, draft_force_n: draft_n }
    }

    #[inline(always)]
    fn rates<L: Lane>(c: &Coupling<L>, q: &Coupler<L>, z: &[L], dz: &mut [L]) {
        dz[0] = stroke_rate(c, q.buff_force_n, z[0]);
    }

    /// The gear's slopes alone (the unit's are not in them; the adaptive method refuses the kind).
    #[inline(always)]
    fn partials<L: Lane>(c: &Coupling<L>, s: L, ds: L) -> (L, L) {
        gear_partials_passive(&c.law, s, ds)
    }

    #[inline(always)]
    fn start_step<L: Lane>(
        c: &mut Coupling<L>,
        surface: &GearSurface<L>,
        s: L,
        ds: L,
        running: L::Mask,
        extrapolated: &mut L,
    ) -> bool {
        AarCoupler::start_step(c, surface, s, ds, running, extrapolated)
    }

    /// An AAR coupler's rest, and the unit not moving (`|u̇| <=` the rest speed).
    #[inline(always)]
    fn at_rest<L: Lane>(c: &Coupling<L>, q: &Coupler<L>, z: &[L], rest_speed_m_s: L) -> L::Mask {
        let still = stroke_rate(c, q.buff_force_n, z[0]).abs().le(rest_speed_m_s);
        L::and(AarCoupler::at_rest(c, q, z, rest_speed_m_s), still)
    }

    #[inline(always)]
    fn travels<L: Lane>(_c: &Coupling<L>, s_max: L, _o_max: impl FnOnce() -> L) -> (L, Option<L>) {
        (s_max, None)
    }
}
