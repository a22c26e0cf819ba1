//! Forces between a lading and what it stands on, and between any two linked bodies.
//!
//! In: relative displacement and velocity of the pair, `support − lading`. Out: the force on the
//! lading (the support feels the opposite).
//! - Friction (seed eq. 4.4, Karnopp's local linearisation with switching speed `v0`):
//!   `f = μN · sat(Δv / v0)`, `sat` clamping to `[−1, 1]`, with `N` the weight of the lading and of
//!   everything stacked on it.
//! - Linear spring-damper (seed eqs. 3.3–3.4, the general model: straps, blocking, cushions):
//!   `f = k Δx + c Δv`, relaxed at the initial positions.

use super::lane::Lane;

/// Friction force on the lading (N), seed eq. 4.4.
///
/// `capacity_n` is `μN`; `inv_v0` is `1 / v0` (s/m); `rel_speed` is `v_support − v_lading`.
#[inline(always)]
pub fn friction_force<L: Lane>(capacity_n: L, inv_v0_s_per_m: L, rel_speed_m_s: L) -> L {
    let one = L::splat(1.0);
    capacity_n * (rel_speed_m_s * inv_v0_s_per_m).clamp(-one, one)
}

/// Spring-damper force on the second body of a pair (N), seed eqs. 3.3–3.4.
#[inline(always)]
pub fn spring_damper_force<L: Lane>(k_n_per_m: L, c_n_s_per_m: L, rel_disp_m: L, rel_speed_m_s: L) -> L {
    k_n_per_m * rel_disp_m + c_n_s_per_m * rel_speed_m_s
}
