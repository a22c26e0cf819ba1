//! One classic fixed-step fourth-order Runge–Kutta step (seed eq. 4.5) on the system of
//! [`crate::model::system`], into preallocated stage buffers.
//!
//! In: the state `y`, the step `h` and a [`Workspace`]. Out: `y` advanced by `h` in the lanes
//! whose mask is set (the others are left bit-for-bit as they were), and the coupler quantities at
//! the start of the step (stage `K1`). The step allocates nothing.

use crate::model::system::{derivatives, Coupler, Params, Topology};
use crate::model::Lane;

/// Stage buffers for [`first_stage`] and [`finish_step`], sized once for a topology.
#[derive(Debug, Clone)]
pub struct Workspace<L> {
    pub k1: Vec<L>,
    pub k2: Vec<L>,
    pub k3: Vec<L>,
    pub k4: Vec<L>,
    pub stage: Vec<L>,
    /// Element forces of the `K1` evaluation, one per element (N).
    pub element_force_n: Vec<L>,
    /// The elastic part of each element force of the `K1` evaluation (N).
    pub element_elastic_n: Vec<L>,
    /// Scratch element forces of the later stages.
    pub scratch_force_n: Vec<L>,
    /// Scratch elastic forces of the later stages.
    pub scratch_elastic_n: Vec<L>,
    /// One value per body, for the rest test's net elastic force.
    pub body_scratch: Vec<L>,
}

impl<L: Lane> Workspace<L> {
    pub fn new(topo: &Topology) -> Self {
        let n = topo.state_len();
        let z = L::splat(0.0);
        Workspace {
            k1: vec![z; n],
            k2: vec![z; n],
            k3: vec![z; n],
            k4: vec![z; n],
            stage: vec![z; n],
            element_force_n: vec![z; topo.n_elements()],
            element_elastic_n: vec![z; topo.n_elements()],
            scratch_force_n: vec![z; topo.n_elements()],
            scratch_elastic_n: vec![z; topo.n_elements()],
            body_scratch: vec![z; topo.n_bodies()],
        }
    }
}

/// A stage's input state: `out[i] = y[i] + a k[i]`.
#[inline(always)]
fn axpy<L: Lane>(out: &mut [L], y: &[L], a: L, k: &[L]) {
    for ((o, &yi), &ki) in out.iter_mut().zip(y).zip(k) {
        *o = yi + a * ki;
    }
}

/// Evaluates `K1 = f(y)` into `ws.k1` (and the element forces into `ws.element_force_n`).
#[inline(always)]
pub fn first_stage<L: Lane>(topo: &Topology, p: &Params<L>, y: &[L], ws: &mut Workspace<L>) -> Coupler<L> {
    derivatives(topo, p, y, &mut ws.k1, &mut ws.element_force_n, &mut ws.element_elastic_n)
}

/// Completes the RK4 step whose `K1` is already in `ws.k1`:
/// `y ← y + h/6 (K1 + 2K2 + 2K3 + K4)` in the lanes where `active` is set.
#[inline(always)]
pub fn finish_step<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    h_s: L,
    active: L::Mask,
    y: &mut [L],
    ws: &mut Workspace<L>,
) {
    let half_h = h_s * L::splat(0.5);
    let sixth_h = h_s / L::splat(6.0);
    axpy(&mut ws.stage, y, half_h, &ws.k1);
    derivatives(topo, p, &ws.stage, &mut ws.k2, &mut ws.scratch_force_n, &mut ws.scratch_elastic_n);
    axpy(&mut ws.stage, y, half_h, &ws.k2);
    derivatives(topo, p, &ws.stage, &mut ws.k3, &mut ws.scratch_force_n, &mut ws.scratch_elastic_n);
    axpy(&mut ws.stage, y, h_s, &ws.k3);
    derivatives(topo, p, &ws.stage, &mut ws.k4, &mut ws.scratch_force_n, &mut ws.scratch_elastic_n);
    let two = L::splat(2.0);
    for (i, yi) in y.iter_mut().enumerate() {
        let incr = ws.k1[i] + two * ws.k2[i] + two * ws.k3[i] + ws.k4[i];
        *yi = L::select(active, *yi + sixth_h * incr, *yi);
    }
}
