//! A lading's contact with what it stands on: Karnopp friction (seed eq. 4.4), optionally with a
//! static coefficient above the kinetic one, and, optionally, the linear spring-damper of seed
//! eqs. 3.3–3.4 in parallel (a cushion, a strap modelled as linear).
//!
//! Keys in the lading's table: `mu` (the kinetic friction coefficient), `mu_static` (optional,
//! at least `mu`; absent: equal to `mu`; a sampled case drawing `mu` above it takes it equal to
//! `mu`), `stribeck_speed_m_s` (> 0, default
//! [`DEFAULT_STRIBECK_SPEED_M_S`]), `k_n_per_m`, `c_n_s_per_m`.
//!
//! Force on the lading, with `Δx = x_support − x_lading`, `Δv = ẋ_support − ẋ_lading`:
//! `f = N μ(Δv) sat(Δv / v0) + k Δx + c Δv`, `sat` clamping to `[−1, 1]`, `N` the weight of the
//! lading and of everything stacked on it plus any clamping force of top-over lashings. The
//! coefficient is `μ(Δv) = μ + (μ_s − μ) g(Δv)` with `g = 1` inside the sticking band
//! `|Δv| <= v0` and `g = 1 / (1 + ((|Δv| − v0)/v_s)²)` beyond it: a lading sticks (moves with
//! its support within `v0`) until the force on it reaches `μ_s N`, then slides, and the friction
//! falls towards `μ N` over the Stribeck speed `v_s` (a Lorentzian Stribeck curve on the
//! regularised Karnopp law: Armstrong-Hélouvry, Dupont & Canudas de Wit, *Automatica* 30(7),
//! 1994; Andersson, Söderberg & Björklund, *Tribology International* 40, 2007). The law is
//! memoryless and continuous in `Δv`; with `μ_s = μ` it is seed eq. 4.4 operation for operation.
//! Stored energy `k Δx² / 2`; dissipated power `N μ(Δv) sat(Δv/v0) Δv` (friction) and `c Δv²`
//! (damping), both >= 0.

use super::element::{Attach, Coeffs, Context, Element, Eval, Partials, COEFFS};
use super::lane::Lane;
use super::param::{index_of, ParamSpec, Range};
use super::spring_damper::spring_damper_force;

/// The friction contact.
pub struct Friction;

/// The Stribeck speed when `stribeck_speed_m_s` is not given (m/s): assumed, in the middle (on a
/// log scale) of the 1e-4 to 1e-1 m/s reported for dry and boundary-lubricated contacts
/// (`docs/restraints.md`).
pub const DEFAULT_STRIBECK_SPEED_M_S: f64 = 0.01;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::with_default("mu", "1", 1.0, Range::NON_NEGATIVE, 0.0),
    ParamSpec::with_default("k_n_per_m", "N/m", 1.0, Range::NON_NEGATIVE, 0.0),
    ParamSpec::with_default("c_n_s_per_m", "N s/m", 1.0, Range::NON_NEGATIVE, 0.0),
    ParamSpec::optional("mu_static", "1", 1.0, Range::NON_NEGATIVE),
    ParamSpec::with_default("stribeck_speed_m_s", "m/s", 1.0, Range::POSITIVE, DEFAULT_STRIBECK_SPEED_M_S),
];
const MU: usize = index_of(PARAMS, "mu");
const MU_STATIC: usize = index_of(PARAMS, "mu_static");
const STRIBECK: usize = index_of(PARAMS, "stribeck_speed_m_s");

// Coefficients.
const CAPACITY: usize = 0;
const INV_V0: usize = 1;
const K: usize = 2;
const C: usize = 3;
/// `(μ_s − μ) N` (N): the static friction above the kinetic.
const EXTRA: usize = 4;
/// `1 / v_s` (s/m).
const INV_VS: usize = 5;
/// `v0` (m/s).
const V0: usize = 6;

impl Element for Friction {
    const KIND: &'static str = "friction";
    const ATTACH: Attach = Attach::Contact;
    const PARAMS: &'static [ParamSpec] = PARAMS;

    fn check(si: &[f64]) -> Result<(), (&'static str, &'static str)> {
        if si[MU_STATIC].is_finite() && si[MU_STATIC] < si[MU] {
            return Err(("mu_static", "must be >= mu (the kinetic coefficient): static friction is never below it"));
        }
        Ok(())
    }

    fn coefficients(si: &[f64], ctx: &Context) -> [f64; COEFFS] {
        // A sampled case whose kinetic coefficient exceeds the static one has no static excess
        // (the study's nominal values are checked: `check`).
        let extra = if si[MU_STATIC].is_finite() { (si[MU_STATIC] - si[MU]).max(0.0) * ctx.normal_force_n } else { 0.0 };
        let v0 = if ctx.inv_v0_s_per_m > 0.0 { 1.0 / ctx.inv_v0_s_per_m } else { 0.0 };
        let mut c = [0.0; COEFFS];
        c[CAPACITY] = si[MU] * ctx.normal_force_n;
        c[INV_V0] = ctx.inv_v0_s_per_m;
        c[K] = si[index_of(PARAMS, "k_n_per_m")];
        c[C] = si[index_of(PARAMS, "c_n_s_per_m")];
        c[EXTRA] = extra;
        c[INV_VS] = 1.0 / si[STRIBECK];
        c[V0] = v0;
        c
    }

    #[inline(always)]
    fn eval<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Eval<L> {
        let ff = friction_force(coefficient_n(c, dv), c[INV_V0], dv);
        let force_n = ff + spring_damper_force(c[K], c[C], dx, dv);
        Eval { force_n, elastic_n: c[K] * dx, friction_w: ff * dv, damping_w: c[C] * dv * dv }
    }

    #[inline(always)]
    fn energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L {
        L::splat(0.5) * c[K] * dx * dx
    }

    #[inline(always)]
    fn holding_n<L: Lane>(c: &Coeffs<L>) -> L {
        holding_n(c)
    }

    /// Inside the switching band `|Δv| <= v0` the friction is a damper of `μ_s N / v0` (the stiff
    /// term of the model, seed eq. 4.4); outside it the slope of the Stribeck fall is left out
    /// (it is negative, and an implicit method's matrix keeps its definiteness without it).
    #[inline(always)]
    fn partials<L: Lane>(c: &Coeffs<L>, _dx: L, dv: L) -> Partials<L> {
        let z = L::splat(0.0);
        let in_band = (dv * c[INV_V0]).abs().le(L::splat(1.0));
        let band = L::select(in_band, holding_n(c) * c[INV_V0], z);
        Partials { stiffness_n_per_m: c[K], damping_n_s_per_m: band + c[C] }
    }
}

/// `N μ(Δv)` (N), the module doc's coefficient times the normal force: `μN` exactly when no
/// static coefficient is given (`EXTRA = 0`).
#[inline(always)]
fn coefficient_n<L: Lane>(c: &Coeffs<L>, dv: L) -> L {
    let z = L::splat(0.0);
    let u = (dv.abs() - c[V0]).max(z) * c[INV_VS];
    c[CAPACITY] + c[EXTRA] / (L::splat(1.0) + u * u)
}

/// What the contact holds a lading with at rest (N): `μ_s N` (`μN` without a static coefficient).
#[inline(always)]
fn holding_n<L: Lane>(c: &Coeffs<L>) -> L {
    c[CAPACITY] + c[EXTRA]
}

/// Friction force on the lading (N), seed eq. 4.4.
///
/// `capacity_n` is `μN`; `inv_v0` is `1 / v0` (s/m); `rel_speed` is `v_support − v_lading`.
#[inline(always)]
pub fn friction_force<L: Lane>(capacity_n: L, inv_v0_s_per_m: L, rel_speed_m_s: L) -> L {
    let one = L::splat(1.0);
    capacity_n * (rel_speed_m_s * inv_v0_s_per_m).clamp(-one, one)
}
