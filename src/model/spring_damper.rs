//! A linear spring-damper between two bodies (`[link.NAME]`, the neighbour terms of seed eq. 3.4),
//! and the one-sided spring-damper that lashings and blocking are written over.
//!
//! Link keys: `between = [A, B]`, `k_n_per_m`, `c_n_s_per_m`. Force on B, relaxed at the initial
//! positions, with `Δx = x_A − x_B`, `Δv = ẋ_A − ẋ_B`: `f = k Δx + c Δv` (seed eqs. 3.3–3.4);
//! stored energy `k Δx² / 2`, dissipated power `c Δv²`.
//!
//! The one-sided law ([`one_sided`]) acts on a displacement `d` measured in the restrained
//! direction: with the elastic part `e = k d + e0`, the force is `P = max(0, e + c ḋ)` while
//! `e > 0`, else 0; stored energy `e² / (2k)` while `e > 0`; dissipated power `(P − e) ḋ`, which is
//! `c ḋ² >= 0` where the damper acts and `−e ḋ > 0` where the clamp holds `P` at zero (that
//! happens only with `ḋ < −e/c < 0`).

use super::element::{Attach, Coeffs, Context, Element, Eval, Output, Partials, COEFFS};
use super::lane::Lane;
use super::param::{ParamSpec, Range};

/// The linear spring-damper link.
pub struct SpringDamper;

impl Element for SpringDamper {
    const KIND: &'static str = "spring_damper";
    const ATTACH: Attach = Attach::Pair;
    const PARAMS: &'static [ParamSpec] = &[
        ParamSpec::with_default("k_n_per_m", "N/m", 1.0, Range::NON_NEGATIVE, 0.0),
        ParamSpec::with_default("c_n_s_per_m", "N s/m", 1.0, Range::NON_NEGATIVE, 0.0),
    ];

    fn coefficients(si: &[f64], _: &Context) -> [f64; COEFFS] {
        [si[0], si[1], 0.0, 0.0, 0.0, 0.0]
    }

    #[inline(always)]
    fn eval<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Eval<L> {
        let z = L::splat(0.0);
        Eval { force_n: spring_damper_force(c[0], c[1], dx, dv), elastic_n: c[0] * dx, friction_w: z, damping_w: c[1] * dv * dv }
    }

    #[inline(always)]
    fn energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L {
        L::splat(0.5) * c[0] * dx * dx
    }

    #[inline(always)]
    fn partials<L: Lane>(c: &Coeffs<L>, _dx: L, _dv: L) -> Partials<L> {
        Partials { stiffness_n_per_m: c[0], damping_n_s_per_m: c[1] }
    }
}

/// Spring-damper force on the second body of a pair (N), seed eqs. 3.3–3.4.
#[inline(always)]
pub fn spring_damper_force<L: Lane>(k_n_per_m: L, c_n_s_per_m: L, rel_disp_m: L, rel_speed_m_s: L) -> L {
    k_n_per_m * rel_disp_m + c_n_s_per_m * rel_speed_m_s
}

/// Coefficient layout of a one-sided element (lashing, blocking).
pub mod layout {
    /// +1: restrains the lading moving towards the impact (−x relative to the anchor); −1: away.
    pub const SIGN: usize = 0;
    pub const K: usize = 1;
    pub const C: usize = 2;
    /// `e0`, the elastic force at `d = 0` (N): pretension, or `−k · slack` / `−k · gap`.
    pub const E0: usize = 3;
    /// Force at which it breaks (N); infinite when it does not.
    pub const BREAKING: usize = 4;
    /// 1 while intact, 0 once broken.
    pub const LIVE: usize = 5;
}

/// Coefficients of a one-sided element from its stiffness, damping, elastic offset and breaking
/// load (SI), for the direction `ctx.sign`.
pub fn one_sided_coefficients(k: f64, c: f64, e0_n: f64, breaking_n: f64, ctx: &Context) -> [f64; COEFFS] {
    [ctx.sign, k, c, e0_n, breaking_n, 1.0]
}

/// The one-sided law of the module doc, for `dx = x_anchor − x_lading`: `d = sign · dx`, the
/// force on the lading `sign · P`, scaled by the element's `LIVE` flag.
#[inline(always)]
pub fn one_sided<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Eval<L> {
    use layout::*;
    let z = L::splat(0.0);
    let (d, rate) = (c[SIGN] * dx, c[SIGN] * dv);
    let e = c[K] * d + c[E0];
    let engaged = e.gt(z);
    let p = L::select(engaged, (e + c[C] * rate).max(z), z) * c[LIVE];
    let elastic = L::select(engaged, e, z) * c[LIVE];
    Eval { force_n: c[SIGN] * p, elastic_n: c[SIGN] * elastic, friction_w: z, damping_w: (p - elastic) * rate }
}

/// Slopes of a one-sided element's force on the lading: `k` and `c` where the damped force acts
/// (`e > 0` and `e + c ḋ > 0`), none elsewhere (`d = sign · dx`, so the sign squares away).
#[inline(always)]
pub fn one_sided_partials<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Partials<L> {
    use layout::*;
    let z = L::splat(0.0);
    let (d, rate) = (c[SIGN] * dx, c[SIGN] * dv);
    let e = c[K] * d + c[E0];
    let acts = L::and(e.gt(z), (e + c[C] * rate).gt(z));
    Partials {
        stiffness_n_per_m: L::select(acts, c[K], z) * c[LIVE],
        damping_n_s_per_m: L::select(acts, c[C], z) * c[LIVE],
    }
}

/// Energy stored in a one-sided element (J).
#[inline(always)]
pub fn one_sided_energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L {
    use layout::*;
    let z = L::splat(0.0);
    let e = c[K] * (c[SIGN] * dx) + c[E0];
    L::select(e.gt(z), e * e / (L::splat(2.0) * c[K]), z) * c[LIVE]
}

/// The outputs of a one-sided element: its peak force, and whether it broke if it can.
pub fn one_sided_outputs(breaking_n: f64) -> &'static [Output] {
    if breaking_n.is_finite() {
        &[Output::PeakForce, Output::Broken]
    } else {
        &[Output::PeakForce]
    }
}
