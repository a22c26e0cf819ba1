//! The slopes of every force of the system: what an implicit integrator needs for its Jacobian.
//!
//! In: the state `y` of one case (or one per lane) and its parameters. Out: for each element and
//! for each coupling, `k = ∂f/∂Δx` (N/m) and `c = ∂f/∂Δv` (N s/m) of its force on its body, with
//! `Δx = x_anchor − x_body`, `Δv = ẋ_anchor − ẋ_body` (the conventions of [`super::system`]). The
//! force Jacobians of the equations of motion follow from these as weighted graph Laplacians:
//! `∂F/∂x = −Σ k (e_a − e_b)(e_a − e_b)ᵀ`, `∂F/∂ẋ = −Σ c (e_a − e_b)(e_a − e_b)ᵀ`.
//!
//! A braked car adds `∂f/∂ẋ` of its brake, a damper to the track, to the diagonal.
//!
//! The stiff terms of the model are two of these slopes: the friction band (`μN/v0` while
//! `|Δv| <= v0`, seed eq. 4.4) and the draft gear's blend band (`(F_load − F_unload)/(2 v_g)`
//! while `|Δv| <= v_g`, seed eq. 3.2 regularised). Pure: no IO, no allocation.

use super::brake::brake_damping;
use super::lane::Lane;
use super::system::{Params, Topology};

/// Anchor and body of slope `i`: element `i` for `i < n_elements`, coupling `k = i − n_elements`
/// (anchor car `k`, body car `k + 1`) after them.
#[inline(always)]
pub fn slope_bodies(topo: &Topology, i: usize) -> (usize, usize) {
    match topo.elements.get(i) {
        Some(slot) => (slot.anchor, slot.body),
        None => {
            let k = i - topo.elements.len();
            (k, k + 1)
        }
    }
}

/// Writes the slopes of every element and, after them, of every coupling into `stiffness` and
/// `damping` (each `n_elements + n_couplings` long), and each car's brake damping to the track
/// into `brake_n_s_per_m` (0 for a car without brakes). A coupling's stiffness is per metre of
/// `x_k − x_{k+1}` (for the AAR coupler half the slope per metre of one gear's travel, eq. 4.2).
#[inline(always)]
pub fn force_slopes<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    y: &[L],
    stiffness: &mut [L],
    damping: &mut [L],
    brake_n_s_per_m: &mut [L],
) {
    let nb = topo.n_bodies();
    let (pos, vel) = (&y[..nb], &y[nb..2 * nb]);
    for (e, slot) in topo.elements.iter().enumerate() {
        let (a, b) = (slot.anchor, slot.body);
        let s = slot.kind.partials(&p.elements[e], pos[a] - pos[b], vel[a] - vel[b]);
        stiffness[e] = s.stiffness_n_per_m;
        damping[e] = s.damping_n_s_per_m;
    }
    let g = topo.n_elements();
    for k in 0..topo.n_couplings() {
        let (kk, cc) = topo.couplings[k].partials(&p.couplings[k], pos[k] - pos[k + 1], vel[k] - vel[k + 1]);
        stiffness[g + k] = kk;
        damping[g + k] = cc;
    }
    for (c, out) in brake_n_s_per_m.iter_mut().enumerate() {
        *out = if topo.braked[c] { brake_damping(&p.brakes[c], vel[c]) } else { L::splat(0.0) };
    }
}
