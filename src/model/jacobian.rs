//! The slopes of every force of the system: what an implicit integrator needs for its Jacobian.
//!
//! In: the state `y` of one case (or one per lane) and its parameters. Out: for each element and
//! for the draft gear, `k = ∂f/∂Δx` (N/m) and `c = ∂f/∂Δv` (N s/m) of its force on its body, with
//! `Δx = x_anchor − x_body`, `Δv = ẋ_anchor − ẋ_body` (the conventions of [`super::system`]). The
//! force Jacobians of the equations of motion follow from these as weighted graph Laplacians:
//! `∂F/∂x = −Σ k (e_a − e_b)(e_a − e_b)ᵀ`, `∂F/∂ẋ = −Σ c (e_a − e_b)(e_a − e_b)ᵀ`.
//!
//! The stiff terms of the model are two of these slopes: the friction band (`μN/v0` while
//! `|Δv| <= v0`, seed eq. 4.4) and the draft gear's blend band (`(F_load − F_unload)/(2 v_g)`
//! while `|Δv| <= v_g`, seed eq. 3.2 regularised). Pure: no IO, no allocation.

use super::gear::gear_partials;
use super::lane::Lane;
use super::system::{Params, Topology, STRIKING_CAR, STRUCK_CAR};

/// Anchor and body of slope `i`: element `i` for `i < n_elements`, the draft gear (anchor the
/// striking car, body the struck car) for `i == n_elements`.
#[inline(always)]
pub fn slope_bodies(topo: &Topology, i: usize) -> (usize, usize) {
    match topo.elements.get(i) {
        Some(slot) => (slot.anchor, slot.body),
        None => (STRIKING_CAR, STRUCK_CAR),
    }
}

/// Writes the slopes of every element and, last, of the coupler into `stiffness` and `damping`
/// (each `n_elements + 1` long). The coupler's stiffness is per metre of `x_L − x_c`, half the
/// slope per metre of one gear's travel (eq. 4.2).
#[inline(always)]
pub fn force_slopes<L: Lane>(topo: &Topology, p: &Params<L>, y: &[L], stiffness: &mut [L], damping: &mut [L]) {
    let nb = topo.n_bodies();
    let (pos, vel) = (&y[..nb], &y[nb..2 * nb]);
    for (e, slot) in topo.elements.iter().enumerate() {
        let (a, b) = (slot.anchor, slot.body);
        let s = slot.kind.partials(&p.elements[e], pos[a] - pos[b], vel[a] - vel[b]);
        stiffness[e] = s.stiffness_n_per_m;
        damping[e] = s.damping_n_s_per_m;
    }
    let half = L::splat(0.5);
    let travel_m = (pos[STRIKING_CAR] - pos[STRUCK_CAR]) * half;
    let closing_m_s = vel[STRIKING_CAR] - vel[STRUCK_CAR];
    let (k, c) = gear_partials(&p.gear, travel_m, closing_m_s);
    let g = topo.n_elements();
    stiffness[g] = k * half;
    damping[g] = c;
}
