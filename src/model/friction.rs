//! A lading's contact with what it stands on: Karnopp friction (seed eq. 4.4) and, optionally, the
//! linear spring-damper of seed eqs. 3.3–3.4 in parallel (a cushion, a strap modelled as linear).
//!
//! Keys in the lading's table: `mu` (friction coefficient), `k_n_per_m`, `c_n_s_per_m`.
//! Force on the lading, with `Δx = x_support − x_lading`, `Δv = ẋ_support − ẋ_lading`:
//! `f = μN sat(Δv / v0) + k Δx + c Δv`, `sat` clamping to `[−1, 1]`, `N` the weight of the lading
//! and of everything stacked on it plus any clamping force of top-over lashings. Stored energy
//! `k Δx² / 2`; dissipated power `μN sat(Δv/v0) Δv` (friction) and `c Δv²` (damping), both >= 0.

use super::element::{Attach, Coeffs, Context, Element, Eval, Partials, COEFFS};
use super::lane::Lane;
use super::param::{ParamSpec, Range};
use super::spring_damper::spring_damper_force;

/// The friction contact.
pub struct Friction;

const CAPACITY: usize = 0;
const INV_V0: usize = 1;
const K: usize = 2;
const C: usize = 3;

impl Element for Friction {
    const KIND: &'static str = "friction";
    const ATTACH: Attach = Attach::Contact;
    const PARAMS: &'static [ParamSpec] = &[
        ParamSpec::with_default("mu", "1", 1.0, Range::NON_NEGATIVE, 0.0),
        ParamSpec::with_default("k_n_per_m", "N/m", 1.0, Range::NON_NEGATIVE, 0.0),
        ParamSpec::with_default("c_n_s_per_m", "N s/m", 1.0, Range::NON_NEGATIVE, 0.0),
    ];

    fn coefficients(si: &[f64], ctx: &Context) -> [f64; COEFFS] {
        [si[0] * ctx.normal_force_n, ctx.inv_v0_s_per_m, si[1], si[2], 0.0, 0.0]
    }

    #[inline(always)]
    fn eval<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Eval<L> {
        let ff = friction_force(c[CAPACITY], c[INV_V0], dv);
        let force_n = ff + spring_damper_force(c[K], c[C], dx, dv);
        Eval { force_n, elastic_n: c[K] * dx, friction_w: ff * dv, damping_w: c[C] * dv * dv }
    }

    #[inline(always)]
    fn energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L {
        L::splat(0.5) * c[K] * dx * dx
    }

    /// Inside the switching band `|Δv| <= v0` the friction is a damper of `μN / v0` (the stiff
    /// term of the model, seed eq. 4.4); outside it has no slope.
    #[inline(always)]
    fn partials<L: Lane>(c: &Coeffs<L>, _dx: L, dv: L) -> Partials<L> {
        let z = L::splat(0.0);
        let in_band = (dv * c[INV_V0]).abs().le(L::splat(1.0));
        let band = L::select(in_band, c[CAPACITY] * c[INV_V0], z);
        Partials { stiffness_n_per_m: c[K], damping_n_s_per_m: band + c[C] }
    }
}

/// The friction capacity `μN` of a contact's coefficients (N): what the contact can hold.
#[inline(always)]
pub fn capacity_n<L: Lane>(c: &Coeffs<L>) -> L {
    c[CAPACITY]
}

/// Friction force on the lading (N), seed eq. 4.4.
///
/// `capacity_n` is `μN`; `inv_v0` is `1 / v0` (s/m); `rel_speed` is `v_support − v_lading`.
#[inline(always)]
pub fn friction_force<L: Lane>(capacity_n: L, inv_v0_s_per_m: L, rel_speed_m_s: L) -> L {
    let one = L::splat(1.0);
    capacity_n * (rel_speed_m_s * inv_v0_s_per_m).clamp(-one, one)
}
