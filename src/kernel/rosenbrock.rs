//! One step of the adaptive method: the linearly implicit (Rosenbrock) 2(3) pair of Shampine &
//! Reichelt (1997), *The MATLAB ODE Suite*, SIAM J. Sci. Comput. 18(1):1–22 (MATLAB's `ode23s`),
//! a W-formula after Steihaug & Wolfbrandt (1979), Math. Comp. 33:521–534: second order for any
//! matrix `J` in `W = I − h d J`, L-stable, with a third-order error estimate and a quadratic
//! continuous extension.
//!
//! With `d = 1/(2 + √2)`, `e32 = 6 + √2`, `F0 = f(y)` (already in the workspace):
//! `k1 = W⁻¹ F0`, `F1 = f(y + h k1/2)`, `k2 = W⁻¹ (F1 − k1) + k1`, `y₊ = y + h k2`,
//! `F2 = f(y₊)`, `k3 = W⁻¹ (F2 − e32 (k2 − F1) − 2 (k1 − F0))`, error `h/6 (k1 − 2 k2 + k3)`;
//! dense output `y(t + s h) = y + h/(1 − 2d) ((k1 − 2d k2) s + (k2 − k1) s²)`.
//!
//! `J` is the exact Jacobian of the motion (from [`crate::model::jacobian`]: the friction and
//! gear bands are the stiff part, treated implicitly); the rows of the three work integrals are
//! left at zero, which the W-property allows. `W` then reduces to one symmetric positive definite
//! matrix over the bodies, `S = M + h d C + (h d)² K` (`C`, `K`: the damping and stiffness
//! Laplacians), factored once per step ([`super::ldl`]) and used for all three solves. Every
//! lane has its own `h`. Nothing here allocates.

#![allow(clippy::needless_range_loop)] // the stage loops index several buffers in step

use super::ldl::{factor, solve};
use crate::model::jacobian::{force_slopes, slope_bodies};
use crate::model::system::{derivatives, Coupler, Params, Topology};
use crate::model::Lane;

/// `d = 1 / (2 + √2)`.
pub const D: f64 = 0.292_893_218_813_452_5;
/// `e32 = 6 + √2`.
pub const E32: f64 = 7.414_213_562_373_095;

/// Buffers of one step, sized once for a topology.
#[derive(Debug, Clone)]
pub struct RosenbrockWorkspace<L> {
    /// `F0 = f(y)` of the step's start.
    pub f0: Vec<L>,
    pub f1: Vec<L>,
    pub f2: Vec<L>,
    pub k1: Vec<L>,
    pub k2: Vec<L>,
    pub k3: Vec<L>,
    /// Stage state, then the proposed `y₊`.
    pub y_new: Vec<L>,
    /// Right-hand side of a solve, then its solution.
    pub rhs: Vec<L>,
    /// Element forces of the `F0` evaluation (N).
    pub element_force_n: Vec<L>,
    /// Their elastic parts (N).
    pub element_elastic_n: Vec<L>,
    pub scratch_force_n: Vec<L>,
    pub scratch_elastic_n: Vec<L>,
    /// One value per body (the rest test's net elastic force; the solve's body vector).
    pub body_scratch: Vec<L>,
    /// Force slopes of the elements and the couplings (N/m, N s/m).
    pub slope_k: Vec<L>,
    pub slope_c: Vec<L>,
    /// Each car's brake damping to the track (N s/m).
    pub brake_c: Vec<L>,
    /// The body matrix `S` and its factors (row-major, bodies in the topology's solve order,
    /// only the profile `solve_first[i] ..= i` of each row used), and `1/D`.
    pub matrix: Vec<L>,
    pub inv_d: Vec<L>,
    /// The solve's body vector in solve order.
    pub ordered: Vec<L>,
    /// Each coupling's quantities of the `F0` evaluation, and scratch ones of the later stages.
    pub couplers: Vec<Coupler<L>>,
    pub scratch_couplers: Vec<Coupler<L>>,
    /// Position of each body in the solve order.
    position: Vec<usize>,
}

impl<L: Lane> RosenbrockWorkspace<L> {
    pub fn new(topo: &Topology) -> Self {
        let (n, nb, ne) = (topo.state_len(), topo.n_bodies(), topo.n_elements());
        let z = L::splat(0.0);
        RosenbrockWorkspace {
            f0: vec![z; n],
            f1: vec![z; n],
            f2: vec![z; n],
            k1: vec![z; n],
            k2: vec![z; n],
            k3: vec![z; n],
            y_new: vec![z; n],
            rhs: vec![z; n],
            element_force_n: vec![z; ne],
            element_elastic_n: vec![z; ne],
            scratch_force_n: vec![z; ne],
            scratch_elastic_n: vec![z; ne],
            body_scratch: vec![z; nb],
            slope_k: vec![z; ne + topo.n_couplings()],
            slope_c: vec![z; ne + topo.n_couplings()],
            brake_c: vec![z; topo.n_cars()],
            matrix: vec![z; nb * nb],
            inv_d: vec![z; nb],
            ordered: vec![z; nb],
            couplers: vec![Coupler::zero(); topo.n_couplings()],
            scratch_couplers: vec![Coupler::zero(); topo.n_couplings()],
            position: {
                let mut pos = vec![0; nb];
                for (i, &b) in topo.solve_order.iter().enumerate() {
                    pos[b] = i;
                }
                pos
            },
        }
    }
}

/// Evaluates `F0 = f(y)` into `ws.f0` (and the element forces of `y`).
#[inline(always)]
pub fn first_stage<L: Lane>(topo: &Topology, p: &Params<L>, y: &[L], ws: &mut RosenbrockWorkspace<L>) -> Coupler<L> {
    derivatives(topo, p, y, &mut ws.f0, &mut ws.element_force_n, &mut ws.element_elastic_n, &mut ws.couplers)
}

/// Builds and factors `S = M + h d C + (h d)² K` for the slopes at `y`, in the topology's solve
/// order: each car followed by its ladings, so that `S` is banded (a chain of cars with ladings
/// on them) and the factorisation costs time linear in the number of bodies. (The seed's line,
/// ladings on the struck car, keeps its order, so its bits.)
#[inline(always)]
fn build_matrix<L: Lane>(topo: &Topology, p: &Params<L>, y: &[L], hd: L, ws: &mut RosenbrockWorkspace<L>) {
    let nb = topo.n_bodies();
    force_slopes(topo, p, y, &mut ws.slope_k, &mut ws.slope_c, &mut ws.brake_c);
    let z = L::splat(0.0);
    for i in 0..nb {
        for j in topo.solve_first[i]..=i {
            ws.matrix[i * nb + j] = z;
        }
    }
    for b in 0..nb {
        let pb = ws.position[b];
        ws.matrix[pb * nb + pb] = p.mass_kg[b];
    }
    for i in 0..ws.slope_k.len() {
        let (a, b) = slope_bodies(topo, i);
        let (pa, pb) = (ws.position[a], ws.position[b]);
        let g = hd * ws.slope_c[i] + hd * hd * ws.slope_k[i];
        let (lo, hi) = if pa > pb { (pa, pb) } else { (pb, pa) };
        ws.matrix[lo * nb + hi] = ws.matrix[lo * nb + hi] - g;
        ws.matrix[pa * nb + pa] = ws.matrix[pa * nb + pa] + g;
        ws.matrix[pb * nb + pb] = ws.matrix[pb * nb + pb] + g;
    }
    for (c, &braked) in topo.braked.iter().enumerate() {
        if braked {
            let pc = ws.position[c];
            ws.matrix[pc * nb + pc] = ws.matrix[pc * nb + pc] + hd * ws.brake_c[c];
        }
    }
    factor(nb, &topo.solve_first, &topo.solve_last, &mut ws.matrix, &mut ws.inv_d);
}

/// Solves `W k = ws.rhs` into `out`: `S k_v = M r_v + h d K r_x`, `k_x = r_x + h d k_v`,
/// `k_w = r_w`.
#[inline(always)]
fn solve_w<L: Lane>(topo: &Topology, p: &Params<L>, hd: L, ws: &mut RosenbrockWorkspace<L>, out: Out) {
    let nb = topo.n_bodies();
    for b in 0..nb {
        ws.body_scratch[b] = p.mass_kg[b] * ws.rhs[topo.v(b)];
    }
    for i in 0..ws.slope_k.len() {
        let (a, b) = slope_bodies(topo, i);
        let df = hd * ws.slope_k[i] * (ws.rhs[topo.x(a)] - ws.rhs[topo.x(b)]);
        ws.body_scratch[b] = ws.body_scratch[b] + df;
        ws.body_scratch[a] = ws.body_scratch[a] - df;
    }
    for (i, &b) in topo.solve_order.iter().enumerate() {
        ws.ordered[i] = ws.body_scratch[b];
    }
    solve(nb, &topo.solve_first, &topo.solve_last, &ws.matrix, &ws.inv_d, &mut ws.ordered);
    let k = match out {
        Out::K1 => &mut ws.k1,
        Out::K2 => &mut ws.k2,
        Out::K3 => &mut ws.k3,
    };
    for b in 0..nb {
        let kv = ws.ordered[ws.position[b]];
        k[topo.v(b)] = kv;
        k[topo.x(b)] = ws.rhs[topo.x(b)] + hd * kv;
    }
    k[2 * nb..].copy_from_slice(&ws.rhs[2 * nb..]);
}

#[derive(Clone, Copy)]
enum Out {
    K1,
    K2,
    K3,
}

/// One trial step of size `h_s` (per lane) from `y`, whose `F0` is in `ws.f0`: the proposal in
/// `ws.y_new`, the stages in `ws.k1`, `ws.k2` (for the dense output), and the error estimate
/// `h/6 (k1 − 2 k2 + k3)` in `ws.k3`. `y` is not changed.
#[inline(always)]
pub fn trial_step<L: Lane>(topo: &Topology, p: &Params<L>, h_s: L, y: &[L], ws: &mut RosenbrockWorkspace<L>) {
    let hd = h_s * L::splat(D);
    let half_h = h_s * L::splat(0.5);
    let n = y.len();
    build_matrix(topo, p, y, hd, ws);
    ws.rhs.copy_from_slice(&ws.f0);
    solve_w(topo, p, hd, ws, Out::K1);
    for i in 0..n {
        ws.y_new[i] = y[i] + half_h * ws.k1[i];
    }
    derivatives(
        topo,
        p,
        &ws.y_new,
        &mut ws.f1,
        &mut ws.scratch_force_n,
        &mut ws.scratch_elastic_n,
        &mut ws.scratch_couplers,
    );
    for i in 0..n {
        ws.rhs[i] = ws.f1[i] - ws.k1[i];
    }
    solve_w(topo, p, hd, ws, Out::K2);
    for i in 0..n {
        ws.k2[i] = ws.k2[i] + ws.k1[i];
        ws.y_new[i] = y[i] + h_s * ws.k2[i];
    }
    derivatives(
        topo,
        p,
        &ws.y_new,
        &mut ws.f2,
        &mut ws.scratch_force_n,
        &mut ws.scratch_elastic_n,
        &mut ws.scratch_couplers,
    );
    let (e32, two) = (L::splat(E32), L::splat(2.0));
    for i in 0..n {
        ws.rhs[i] = ws.f2[i] - e32 * (ws.k2[i] - ws.f1[i]) - two * (ws.k1[i] - ws.f0[i]);
    }
    solve_w(topo, p, hd, ws, Out::K3);
    let sixth_h = h_s / L::splat(6.0);
    for i in 0..n {
        ws.k3[i] = sixth_h * (ws.k1[i] - two * ws.k2[i] + ws.k3[i]);
    }
}

/// After a trial step, in the lanes of `accept`: the step's last stage `F2 = f(y₊)`, with its
/// element forces and couplers, becomes `F0` of the accepted state, so the next step needs no
/// evaluation of its own (the same function of the same state and parameters: the same bits;
/// the loop evaluates again where the parameters change, at a latch, a loop pick, a break or a
/// refilled lane). Must run before anything else uses the scratch buffers.
#[inline(always)]
pub fn keep_last_stage<L: Lane>(accept: L::Mask, ws: &mut RosenbrockWorkspace<L>) {
    for (f0, &f2) in ws.f0.iter_mut().zip(&ws.f2) {
        *f0 = L::select(accept, f2, *f0);
    }
    for (f, &g) in ws.element_force_n.iter_mut().zip(&ws.scratch_force_n) {
        *f = L::select(accept, g, *f);
    }
    for (f, &g) in ws.element_elastic_n.iter_mut().zip(&ws.scratch_elastic_n) {
        *f = L::select(accept, g, *f);
    }
    for (c, g) in ws.couplers.iter_mut().zip(&ws.scratch_couplers) {
        *c = Coupler::select(accept, g, c);
    }
}

/// Coefficients `(a, b)` of the dense output of state entry `i` over the step just tried:
/// `y_i(t + s h) = y_i + a s + b s²`.
#[inline(always)]
pub fn dense_coefficients<L: Lane>(h_s: L, ws: &RosenbrockWorkspace<L>, i: usize) -> (L, L) {
    let c = h_s * L::splat(1.0 / (1.0 - 2.0 * D));
    (c * (ws.k1[i] - L::splat(2.0 * D) * ws.k2[i]), c * (ws.k2[i] - ws.k1[i]))
}
