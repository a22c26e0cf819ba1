//! The equations of motion of the impact system: seed eqs. 3.1–3.4 and 4.1–4.3, as the
//! first-order system of eqs. 4.6–4.7.
//!
//! In: the state `y` of one case (or one case per lane) and its parameters. Out: `dy/dt`, the
//! coupler force and each element's force. Bodies are numbered striking car = 0, struck car = 1,
//! ladings = 2, 3, … in study-file order. The state vector is
//! `[x_0 … x_{n−1}, v_0 … v_{n−1}, W_gear, W_friction, W_damping]`, the last three being the work
//! absorbed by the draft gears, dissipated by friction and by dampers, integrated alongside the
//! motion so that the energy balance closes to RK4 accuracy.
//!
//! Forces (positive along +x, the striking car's direction of travel):
//! - coupler: `m_L ẍ_L = −F_c`, `m_c ẍ_c = F_c − Σ f` (eqs. 3.1, 3.3, 4.1) with
//!   `F_c = F(Δx, Δv)`, `Δx = (x_L − x_c)/2` (eq. 4.2), `Δv = ẋ_L − ẋ_c` (eq. 4.3);
//! - each element between an anchor `a` and a body `b` (a lading's friction contact with its
//!   support, a link, a lashing, a blocking): its force `f(x_a − x_b, ẋ_a − ẋ_b)` on `b` and `−f`
//!   on `a` (eqs. 3.4, 4.1, 4.4; the laws are in the element files).
//!
//! Pure: no IO, no allocation.

use super::element::{Coeffs, Slot};
use super::gear::{gear_force, GearLaw};
use super::lane::Lane;
use super::shape::Shape;

/// Index of the striking car.
pub const STRIKING_CAR: usize = 0;
/// Index of the struck car.
pub const STRUCK_CAR: usize = 1;
/// Index of the first lading.
pub const FIRST_LADING: usize = 2;

/// The shape of the system, shared by every case of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// For lading `j` (0-based), the body index it stands on (`STRUCK_CAR` or a lading's).
    pub support: Vec<usize>,
    /// The elements. The first `support.len()` are the ladings' friction contacts, lading `j`'s
    /// being element `j` (anchor: its support, body: the lading); links and securement follow.
    pub elements: Vec<Slot>,
}

/// The layout of [`Shape`], callable without importing it (one definition: the trait's).
impl Topology {
    pub fn n_ladings(&self) -> usize {
        Shape::n_ladings(self)
    }
    pub fn n_bodies(&self) -> usize {
        Shape::n_bodies(self)
    }
    pub fn n_elements(&self) -> usize {
        Shape::n_elements(self)
    }
    /// Length of the state vector.
    pub fn state_len(&self) -> usize {
        Shape::state_len(self)
    }
    /// Index of body `b`'s displacement in the state.
    pub fn x(&self, b: usize) -> usize {
        Shape::x(self, b)
    }
    /// Index of body `b`'s velocity in the state.
    pub fn v(&self, b: usize) -> usize {
        Shape::v(self, b)
    }
    /// Index of the work absorbed by the draft gears.
    pub fn w_gear(&self) -> usize {
        Shape::w_gear(self)
    }
    /// Index of the work dissipated by friction.
    pub fn w_friction(&self) -> usize {
        Shape::w_friction(self)
    }
    /// Index of the work dissipated by dampers.
    pub fn w_damping(&self) -> usize {
        Shape::w_damping(self)
    }
}

/// Parameters of one case (or one case per lane), SI units, checked before the step loop; held
/// in the buffers of shape `S` (`Vec`s for a [`Topology`]).
pub struct Params<L: Copy, S: Shape = Topology> {
    /// Mass of each body (kg).
    pub mass_kg: S::Bodies<L>,
    /// `1 / mass` of each body (1/kg).
    pub inv_mass_per_kg: S::Bodies<L>,
    /// Each element's coefficients, in [`Topology::elements`] order.
    pub elements: S::Elements<Coeffs<L>>,
    /// The draft-gear law at this case's loop speed.
    pub gear: GearLaw<L>,
}

impl<L: Copy, S: Shape> Clone for Params<L, S> {
    fn clone(&self) -> Self {
        Params {
            mass_kg: self.mass_kg.clone(),
            inv_mass_per_kg: self.inv_mass_per_kg.clone(),
            elements: self.elements.clone(),
            gear: self.gear,
        }
    }
}

impl<L: Copy + core::fmt::Debug, S: Shape> core::fmt::Debug for Params<L, S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Params")
            .field("mass_kg", &self.mass_kg.as_ref())
            .field("inv_mass_per_kg", &self.inv_mass_per_kg.as_ref())
            .field("elements", &self.elements.as_ref())
            .field("gear", &self.gear)
            .finish()
    }
}

impl<L: Copy + PartialEq, S: Shape> PartialEq for Params<L, S> {
    fn eq(&self, o: &Self) -> bool {
        self.mass_kg.as_ref() == o.mass_kg.as_ref()
            && self.inv_mass_per_kg.as_ref() == o.inv_mass_per_kg.as_ref()
            && self.elements.as_ref() == o.elements.as_ref()
            && self.gear == o.gear
    }
}

/// Coupler quantities of one derivative evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Coupler<L> {
    /// Travel of one draft gear (m), eq. 4.2.
    pub travel_m: L,
    /// Closing speed of the cars (m/s), eq. 4.3.
    pub closing_speed_m_s: L,
    /// Coupler force (N), eq. 3.2.
    pub force_n: L,
}

/// Writes `dy/dt` for state `y`; `element_force_n[e]` and `element_elastic_n[e]` receive element
/// `e`'s force on its body and the elastic part of it. Returns the coupler quantities.
#[inline(always)]
pub fn derivatives<L: Lane, S: Shape>(
    topo: &S,
    p: &Params<L, S>,
    y: &[L],
    dy: &mut [L],
    element_force_n: &mut [L],
    element_elastic_n: &mut [L],
) -> Coupler<L> {
    let nb = topo.n_bodies();
    let zero = L::splat(0.0);
    let (pos, rest) = y.split_at(nb);
    let vel = &rest[..nb];
    let (dpos, drest) = dy.split_at_mut(nb);
    let (force, dwork) = drest.split_at_mut(nb);
    dpos.copy_from_slice(vel);
    force.fill(zero);

    let travel_m = (pos[STRIKING_CAR] - pos[STRUCK_CAR]) * L::splat(0.5);
    let closing_speed_m_s = vel[STRIKING_CAR] - vel[STRUCK_CAR];
    let fc = gear_force(&p.gear, travel_m, closing_speed_m_s);
    force[STRIKING_CAR] = force[STRIKING_CAR] - fc;
    force[STRUCK_CAR] = force[STRUCK_CAR] + fc;
    let gear_power = fc * closing_speed_m_s;

    let mut friction_power = zero;
    let mut damping_power = zero;
    for e in 0..topo.n_elements() {
        let slot = topo.joint(e);
        let (a, b) = (slot.anchor, slot.body);
        let ev = slot.kind.eval(&p.elements[e], pos[a] - pos[b], vel[a] - vel[b]);
        force[b] = force[b] + ev.force_n;
        force[a] = force[a] - ev.force_n;
        friction_power = friction_power + ev.friction_w;
        damping_power = damping_power + ev.damping_w;
        element_force_n[e] = ev.force_n;
        element_elastic_n[e] = ev.elastic_n;
    }
    for (f, &inv_m) in force.iter_mut().zip(p.inv_mass_per_kg.as_ref()) {
        *f = *f * inv_m;
    }
    dwork[0] = gear_power;
    dwork[1] = friction_power;
    dwork[2] = damping_power;
    Coupler { travel_m, closing_speed_m_s, force_n: fc }
}

/// Kinetic energy plus the energy stored in the elements (J).
#[inline(always)]
pub fn mechanical_energy<L: Lane, S: Shape>(topo: &S, p: &Params<L, S>, y: &[L]) -> L {
    let half = L::splat(0.5);
    let mut e = L::splat(0.0);
    for b in 0..topo.n_bodies() {
        let v = y[topo.v(b)];
        e = e + half * p.mass_kg[b] * v * v;
    }
    for k in 0..topo.n_elements() {
        let slot = topo.joint(k);
        e = e + slot.kind.energy(&p.elements[k], y[topo.x(slot.anchor)] - y[topo.x(slot.body)]);
    }
    e
}
