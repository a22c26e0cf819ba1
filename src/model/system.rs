//! The equations of motion of a line of cars with ladings: seed eqs. 3.1–3.4 and 4.1–4.3,
//! generalised from two cars to a line, as the first-order system of eqs. 4.6–4.7.
//!
//! In: the state `y` of one case (or one case per lane) and its parameters. Out: `dy/dt`, each
//! coupling's quantities and each element's force. Bodies are numbered: the cars in line order
//! along +x (`0 … n_cars − 1`; the striking group first, moving +x into the rest), then the
//! ladings `n_cars, n_cars + 1, …` in study-file order. The seed's two-car line is car 0 (the
//! striking car) and car 1 (the struck car), ladings from 2. The state vector is
//! `[x_0 … x_{n−1}, v_0 … v_{n−1}, W_gear, W_friction, W_damping, W_brake, z_0 …]`: the four
//! works being the work absorbed by the couplings, dissipated by friction, by dampers and by the
//! brakes, integrated alongside the motion so that the energy balance closes to the method's
//! accuracy, and `z` the couplings' internal states (a cushioning unit's stroke), coupling by
//! coupling.
//!
//! Forces (positive along +x):
//! - each coupling `k` between cars `k` and `k + 1`, of its kind ([`super::coupling`]): `F_k(s, ṡ, z)` with
//!   `s = x_k − x_{k+1}`, `−F_k` on car `k` and `+F_k` on car `k + 1` (eqs. 3.1, 3.3, 4.1 with the
//!   travel of eq. 4.2 and the closing speed of eq. 4.3);
//! - each element between an anchor `a` and a body `b` (a lading's friction contact with its
//!   support, a link, a lashing, a blocking): its force `f(x_a − x_b, ẋ_a − ẋ_b)` on `b` and `−f`
//!   on `a` (eqs. 3.4, 4.1, 4.4; the laws are in the element files);
//! - each braked car's brake force against the track ([`super::brake`]).
//!
//! Pure: no IO, no allocation.

use super::brake;
pub use super::coupling::Coupler;
use super::coupling::{Coupling, CouplingKind};
use super::element::Coeffs;
use super::gear_surface::GearSurface;
use super::lane::Lane;
use super::slot::Slot;

/// The shape of the system, shared by every case of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// For lading `j` (0-based), the body index it stands on (a car's or a lading's).
    pub support: Vec<usize>,
    /// The elements. The first `support.len()` are the ladings' friction contacts, lading `j`'s
    /// being element `j` (anchor: its support, body: the lading); links and securement follow.
    pub elements: Vec<Slot>,
    /// The cars' names in line order along +x (`striking_car`, `struck_car` for the seed's line).
    pub cars: Vec<String>,
    /// The impact coupling: between car `impact` (the front of the striking group) and
    /// `impact + 1` (the first struck car).
    pub impact: usize,
    /// Each coupling's kind, in line order (all `aar` unless [`Topology::with_couplings`]).
    pub couplings: Vec<CouplingKind>,
    /// Where each coupling's internal states start in the state vector.
    pub state_offset: Vec<usize>,
    /// Whether each car has brakes.
    pub braked: Vec<bool>,
    /// Whether the outputs name every coupling and the brakes' work (a line given car by car,
    /// latching couplers or brakes); the seed's line keeps its columns.
    pub per_coupling_outputs: bool,
    /// For lading `j`, the car it ultimately stands on.
    pub lading_car: Vec<usize>,
    /// The order in which the adaptive method's body matrix is factored (each car followed by
    /// the ladings on it), for each position in it the first position its row reaches, and the
    /// last position whose row reaches it.
    pub solve_order: Vec<usize>,
    pub solve_first: Vec<usize>,
    pub solve_last: Vec<usize>,
}

/// The state layout `[x_0 … x_{n−1}, v_0 … v_{n−1}, W_gear, W_friction, W_damping, W_brake, z …]`.
impl Topology {
    /// A line of `cars` (names, along +x) with the impact after car `impact`, brakes where
    /// `braked`, ladings on `support` and `elements`.
    pub fn new(cars: Vec<String>, impact: usize, braked: Vec<bool>, support: Vec<usize>, elements: Vec<Slot>) -> Self {
        let nc = cars.len();
        assert!(nc >= 2 && impact + 1 < nc && braked.len() == nc, "a line of at least two cars");
        let lading_car: Vec<usize> = (0..support.len())
            .map(|j| {
                let mut b = support[j];
                while b >= nc {
                    b = support[b - nc];
                }
                b
            })
            .collect();
        let mut solve_order = Vec::new();
        for c in 0..nc {
            solve_order.push(c);
            solve_order.extend((0..support.len()).filter(|&j| lading_car[j] == c).map(|j| nc + j));
        }
        let mut position = vec![0; solve_order.len()];
        for (i, &b) in solve_order.iter().enumerate() {
            position[b] = i;
        }
        let mut solve_first: Vec<usize> = (0..solve_order.len()).collect();
        let pairs = elements.iter().map(|e| (e.anchor, e.body)).chain((0..nc - 1).map(|k| (k, k + 1)));
        for (a, b) in pairs {
            let (pa, pb) = (position[a], position[b]);
            let (lo, hi) = if pa < pb { (pa, pb) } else { (pb, pa) };
            solve_first[hi] = solve_first[hi].min(lo);
        }
        let mut solve_last: Vec<usize> = (0..solve_order.len()).collect();
        for (i, &f) in solve_first.iter().enumerate() {
            for last in &mut solve_last[f..i] {
                *last = (*last).max(i);
            }
        }
        let per_coupling_outputs = nc > 2 || braked.iter().any(|&b| b);
        let n_bodies = nc + support.len();
        Topology {
            support,
            elements,
            cars,
            impact,
            couplings: vec![CouplingKind::Aar; nc - 1],
            state_offset: vec![2 * n_bodies + 4; nc - 1],
            braked,
            per_coupling_outputs,
            lading_car,
            solve_order,
            solve_first,
            solve_last,
        }
    }

    /// The topology with coupling `k` of kind `kinds[k]` (one per coupling, in line order).
    pub fn with_couplings(mut self, kinds: Vec<CouplingKind>) -> Self {
        assert_eq!(kinds.len(), self.n_couplings(), "one kind per coupling");
        let mut at = self.first_state();
        self.state_offset = kinds
            .iter()
            .map(|k| {
                let here = at;
                at += k.states();
                here
            })
            .collect();
        self.couplings = kinds;
        self
    }

    /// The internal states of coupling `k` in `y`.
    #[inline(always)]
    pub fn states_of<'a, L>(&self, k: usize, y: &'a [L]) -> &'a [L] {
        let at = self.state_offset[k];
        &y[at..at + self.couplings[k].states()]
    }

    /// The number of internal states of every coupling.
    #[inline(always)]
    pub fn n_states(&self) -> usize {
        self.couplings.iter().map(|k| k.states()).sum()
    }

    /// Whether the adaptive method can integrate every coupling.
    pub fn implicit(&self) -> bool {
        self.couplings.iter().all(|k| k.implicit())
    }

    /// The seed's line: a striking car (0) into one struck car (1), no brakes.
    pub fn two_cars(support: Vec<usize>, elements: Vec<Slot>) -> Self {
        Topology::new(vec!["striking_car".into(), "struck_car".into()], 0, vec![false; 2], support, elements)
    }

    #[inline(always)]
    pub fn n_cars(&self) -> usize {
        self.cars.len()
    }
    #[inline(always)]
    pub fn n_couplings(&self) -> usize {
        self.cars.len() - 1
    }
    /// The index of the first lading's body (= the number of cars).
    #[inline(always)]
    pub fn first_lading(&self) -> usize {
        self.cars.len()
    }
    /// +1 for a car of the struck group (its impacted end faces −x), −1 for the striking group.
    #[inline(always)]
    pub fn side(&self, car: usize) -> f64 {
        if car > self.impact {
            1.0
        } else {
            -1.0
        }
    }
    /// Name of body `b` in column names: the car's name, or `lading_<i>` (from 1).
    pub fn body_name(&self, b: usize) -> String {
        match self.cars.get(b) {
            Some(name) => name.clone(),
            None => format!("lading_{}", b - self.cars.len() + 1),
        }
    }
    /// Couplings in output order, counted from the impact end: the impact coupling (1), the
    /// struck group's away from it, then the striking group's away from it.
    pub fn coupling_order(&self) -> Vec<usize> {
        let mut v: Vec<usize> = (self.impact..self.n_couplings()).collect();
        v.extend((0..self.impact).rev());
        v
    }
    /// Whether some car has brakes.
    #[inline(always)]
    pub fn any_braked(&self) -> bool {
        self.braked.iter().any(|&b| b)
    }
    /// The element that is lading `j`'s contact with its support (the first `n_ladings`
    /// elements are the contacts, in lading order).
    #[inline(always)]
    pub fn contact(&self, j: usize) -> usize {
        j
    }
    #[inline(always)]
    pub fn n_ladings(&self) -> usize {
        self.support.len()
    }
    #[inline(always)]
    pub fn n_bodies(&self) -> usize {
        self.n_cars() + self.n_ladings()
    }
    #[inline(always)]
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }
    /// Length of the state vector.
    #[inline(always)]
    pub fn state_len(&self) -> usize {
        self.first_state() + self.n_states()
    }
    /// Index of the couplings' first internal state (after the four works).
    #[inline(always)]
    pub fn first_state(&self) -> usize {
        2 * self.n_bodies() + 4
    }
    /// Index of body `b`'s displacement in the state.
    #[inline(always)]
    pub fn x(&self, b: usize) -> usize {
        b
    }
    /// Index of body `b`'s velocity in the state.
    #[inline(always)]
    pub fn v(&self, b: usize) -> usize {
        self.n_bodies() + b
    }
    /// Index of the work absorbed by the draft gears.
    #[inline(always)]
    pub fn w_gear(&self) -> usize {
        2 * self.n_bodies()
    }
    /// Index of the work dissipated by friction.
    #[inline(always)]
    pub fn w_friction(&self) -> usize {
        2 * self.n_bodies() + 1
    }
    /// Index of the work dissipated by dampers.
    #[inline(always)]
    pub fn w_damping(&self) -> usize {
        2 * self.n_bodies() + 2
    }
    /// Index of the work dissipated by the brakes.
    #[inline(always)]
    pub fn w_brake(&self) -> usize {
        2 * self.n_bodies() + 3
    }
    /// Whether some element can break (so the step loops check them).
    #[inline(always)]
    pub fn any_breakable(&self) -> bool {
        self.elements.iter().any(|slot| slot.kind.can_break())
    }
    /// Whether some element can deform permanently (a lashing with a yield load, a blocking with
    /// a crushing strength), so the step loops take its plastic flow.
    #[inline(always)]
    pub fn any_deformable(&self) -> bool {
        self.elements.iter().any(|slot| slot.deforms())
    }
}

/// Parameters of one case (or one case per lane), SI units, checked before the step loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Params<L: Copy> {
    /// Mass of each body (kg).
    pub mass_kg: Vec<L>,
    /// `1 / mass` of each body (1/kg).
    pub inv_mass_per_kg: Vec<L>,
    /// Each element's coefficients, in [`Topology::elements`] order.
    pub elements: Vec<Coeffs<L>>,
    /// Each coupling's law, slack, state and coefficients, in line order.
    pub couplings: Vec<Coupling<L>>,
    /// Each car's brake coefficients (read only for braked cars).
    pub brakes: Vec<[L; brake::COEFFS]>,
    /// The loops as a function of loop speed, for couplings that pick theirs while running.
    pub surface: GearSurface<L>,
}

/// Writes `dy/dt` for state `y`; `element_force_n[e]` and `element_elastic_n[e]` receive element
/// `e`'s force on its body and the elastic part of it, `couplers[k]` coupling `k`'s quantities.
/// Returns the impact coupling's.
#[inline(always)]
pub fn derivatives<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    y: &[L],
    dy: &mut [L],
    element_force_n: &mut [L],
    element_elastic_n: &mut [L],
    couplers: &mut [Coupler<L>],
) -> Coupler<L> {
    let nb = topo.n_bodies();
    let zero = L::splat(0.0);
    let (pos, rest) = y.split_at(nb);
    let vel = &rest[..nb];
    let (dpos, drest) = dy.split_at_mut(nb);
    let (force, dwork) = drest.split_at_mut(nb);
    dpos.copy_from_slice(vel);
    force.fill(zero);

    let mut gear_power = zero;
    for k in 0..topo.n_couplings() {
        let kind = topo.couplings[k];
        let z = topo.states_of(k, y);
        let c = kind.force(&p.couplings[k], pos[k] - pos[k + 1], vel[k] - vel[k + 1], z);
        if kind.states() > 0 {
            // `dwork` starts at the works, `w_gear()`, in the state.
            let at = topo.state_offset[k] - topo.w_gear();
            kind.rates(&p.couplings[k], &c, z, &mut dwork[at..at + kind.states()]);
        }
        force[k] = force[k] - c.force_n;
        force[k + 1] = force[k + 1] + c.force_n;
        let power = c.force_n * c.closing_speed_m_s;
        // The first term is assigned, not added to 0, so that the seed's line keeps its bits.
        gear_power = if k == 0 { power } else { gear_power + power };
        couplers[k] = c;
    }

    let mut friction_power = zero;
    let mut damping_power = zero;
    for (e, slot) in topo.elements.iter().enumerate() {
        let (a, b) = (slot.anchor, slot.body);
        let ev = slot.kind.eval(&p.elements[e], pos[a] - pos[b], vel[a] - vel[b]);
        force[b] = force[b] + ev.force_n;
        force[a] = force[a] - ev.force_n;
        friction_power = friction_power + ev.friction_w;
        damping_power = damping_power + ev.damping_w;
        element_force_n[e] = ev.force_n;
        element_elastic_n[e] = ev.elastic_n;
    }
    let mut brake_power = zero;
    for (c, &braked) in topo.braked.iter().enumerate() {
        if braked {
            let (f, w) = brake::brake(&p.brakes[c], vel[c]);
            force[c] = force[c] + f;
            brake_power = brake_power + w;
        }
    }
    for (f, &inv_m) in force.iter_mut().zip(&p.inv_mass_per_kg) {
        *f = *f * inv_m;
    }
    dwork[0] = gear_power;
    dwork[1] = friction_power;
    dwork[2] = damping_power;
    dwork[3] = brake_power;
    couplers[topo.impact]
}

/// Kinetic energy plus the energy stored in the elements (J).
#[inline(always)]
pub fn mechanical_energy<L: Lane>(topo: &Topology, p: &Params<L>, y: &[L]) -> L {
    let half = L::splat(0.5);
    let mut e = L::splat(0.0);
    for b in 0..topo.n_bodies() {
        let v = y[topo.v(b)];
        e = e + half * p.mass_kg[b] * v * v;
    }
    for (k, slot) in topo.elements.iter().enumerate() {
        e = e + slot.kind.energy(&p.elements[k], y[topo.x(slot.anchor)] - y[topo.x(slot.body)]);
    }
    e
}

/// At the start of a step on `y`, in the `running` lanes: each coupling's discrete state by its
/// kind (latching, loop picking; `extrapolated` set where a loop speed lies outside the tested
/// loops). Returns whether a law changed in some lane (the step's first evaluation must then be
/// done again).
#[inline(always)]
pub fn start_step<L: Lane>(
    topo: &Topology,
    p: &mut Params<L>,
    y: &[L],
    running: L::Mask,
    extrapolated: &mut L,
) -> bool {
    let mut changed = false;
    for k in 0..topo.n_couplings() {
        let s = y[topo.x(k)] - y[topo.x(k + 1)];
        let ds = y[topo.v(k)] - y[topo.v(k + 1)];
        changed |= topo.couplings[k].start_step(&mut p.couplings[k], &p.surface, s, ds, running, extrapolated);
    }
    changed
}

/// Whether every coupling is at rest by its kind, given its quantities `couplers` of `y`.
#[inline(always)]
pub fn couplings_at_rest<L: Lane>(
    topo: &Topology,
    p: &Params<L>,
    y: &[L],
    couplers: &[Coupler<L>],
    rest_speed_m_s: L,
) -> L::Mask {
    let zero = L::splat(0.0);
    let mut at_rest = zero.le(zero);
    for (k, q) in couplers.iter().enumerate() {
        let z = topo.states_of(k, y);
        at_rest = L::and(at_rest, topo.couplings[k].at_rest(&p.couplings[k], q, z, rest_speed_m_s));
    }
    at_rest
}
