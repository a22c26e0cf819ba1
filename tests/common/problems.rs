//! Test problems with known answers, shared by the integration tests (through `tests/common`)
//! and the benches (`benches/problems.rs` includes this file by `#[path]`), as diffsol keeps
//! its test problems in one module for both. A problem is a system built by hand (bodies,
//! contacts, a gear law: no study file), its initial state and its answer in closed form, so a
//! test asserts the answer and a bench times the same run knowing it is right.
//!
//! This file uses only the library (no dev-dependency), so that a bench can include it.

#![allow(dead_code)]

use railimpact::kernel::{simulate_with, CaseOutputs, Control, NoObserver, Observer, Setup};
use railimpact::model::coupling::{Coupling, COUPLING_COEFFS};
use railimpact::model::element::{Output, COEFFS};
use railimpact::model::gear::{GearLaw, GEAR_COEFFS};
use railimpact::model::gear_surface::GearSurface;
use railimpact::model::slot::Slot;
use railimpact::model::system::{Params, Topology};
use railimpact::model::Kind;

/// A "gear" that is a linear spring of stiffness `k_gear` per gear in both directions (so the
/// cars see `k_gear / 2`: two gears in series, travel = half the closing), no solid stop.
pub fn linear_gear(k_gear_n_per_m: f64) -> GearLaw<f64> {
    let x_ref = 1.0;
    let mut c = [0.0; GEAR_COEFFS];
    c[1] = k_gear_n_per_m * x_ref;
    GearLaw {
        inv_travel_ref_per_m: 1.0 / x_ref,
        load_n: c,
        unload_n: c,
        load_end_slope_n: k_gear_n_per_m * x_ref,
        unload_end_slope_n: k_gear_n_per_m * x_ref,
        solid_travel_m: 1e9,
        solid_stiffness_n_per_m: 0.0,
        inv_switching_speed_s_per_m: 1e3,
    }
}

/// A gear pushing with a constant force whenever the gap is closed.
pub fn constant_gear(force_n: f64) -> GearLaw<f64> {
    let mut c = [0.0; GEAR_COEFFS];
    c[0] = force_n;
    GearLaw {
        inv_travel_ref_per_m: 1.0,
        load_n: c,
        unload_n: c,
        load_end_slope_n: 0.0,
        unload_end_slope_n: 0.0,
        solid_travel_m: 1e9,
        solid_stiffness_n_per_m: 0.0,
        inv_switching_speed_s_per_m: 1e3,
    }
}

/// A system built by hand: bodies of masses `mass_kg` (striking car, struck car, ladings…),
/// lading `j` standing on body `support[j]` through a friction contact with no friction, spring
/// or damper yet, and the gear `gear`.
pub struct System {
    pub topo: Topology,
    pub p: Params<f64>,
}

pub fn system(mass_kg: &[f64], support: &[usize], gear: GearLaw<f64>) -> System {
    let elements = support
        .iter()
        .enumerate()
        .map(|(j, &s)| Slot {
            kind: Kind::Friction,
            anchor: s,
            body: 2 + j,
            name: format!("contact_{}", j + 1),
            outputs: &[],
        })
        .collect();
    let topo = Topology::two_cars(support.to_vec(), elements);
    let p = Params {
        mass_kg: mass_kg.to_vec(),
        inv_mass_per_kg: mass_kg.iter().map(|m| 1.0 / m).collect(),
        elements: support.iter().map(|_| [0.0, 1e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).collect(),
        couplings: vec![Coupling::buff_only(gear)],
        brakes: vec![[0.0, 1e3]; 2],
        surface: GearSurface::constant(&gear),
    };
    System { topo, p }
}

/// A line of cars of masses `mass_kg` (no ladings), the impact after car `impact`, every
/// coupling with gear `gear` and slack `slack_m`, latching or buff only; the cars of each group
/// coupled bunched (the group's couplings latched when latching).
pub fn line(mass_kg: &[f64], impact: usize, gear: GearLaw<f64>, slack_m: f64, latching: bool) -> System {
    let nc = mass_kg.len();
    let cars = (0..nc).map(|c| format!("car_{}", c + 1)).collect();
    let mut topo = Topology::new(cars, impact, vec![false; nc], vec![], vec![]);
    topo.per_coupling_outputs = true;
    let l = if latching { 1.0 } else { 0.0 };
    let couplings = (0..nc - 1)
        .map(|k| Coupling {
            law: gear,
            slack_m,
            latched: if k == impact { 0.0 } else { l },
            latching: l,
            loaded: if k == impact { 1.0 } else { 0.0 },
            coeffs: [0.0; COUPLING_COEFFS],
        })
        .collect();
    let p = Params {
        mass_kg: mass_kg.to_vec(),
        inv_mass_per_kg: mass_kg.iter().map(|m| 1.0 / m).collect(),
        elements: vec![],
        couplings,
        brakes: vec![[0.0, 1e3]; nc],
        surface: GearSurface::constant(&gear),
    };
    System { topo, p }
}

impl System {
    /// Sets lading `j`'s contact: friction capacity `μN`, spring `k`, damper `c`.
    pub fn contact(&mut self, j: usize, capacity_n: f64, k_n_per_m: f64, c_n_s_per_m: f64) -> &mut Self {
        let v = self.p.elements[j][1];
        self.p.elements[j] = [capacity_n, v, k_n_per_m, c_n_s_per_m, 0.0, 0.0, 0.0, 0.0];
        self
    }
    /// Sets the friction switching speed `v0` of every contact.
    pub fn v0(&mut self, v0_m_s: f64) -> &mut Self {
        for j in 0..self.topo.n_ladings() {
            self.p.elements[j][1] = 1.0 / v0_m_s;
        }
        self
    }
    /// Adds an element of `kind` from `anchor` to `body` with coefficients `c`.
    pub fn element(
        &mut self,
        kind: Kind,
        anchor: usize,
        body: usize,
        name: &str,
        outputs: &'static [Output],
        c: [f64; COEFFS],
    ) -> &mut Self {
        self.topo.elements.push(Slot { kind, anchor, body, name: name.into(), outputs });
        self.p.elements.push(c);
        self
    }
    /// Runs the scalar kernel from `y0`; returns outputs and final state.
    pub fn run(&self, ctl: &Control<f64>, y0: &[f64]) -> (CaseOutputs, Vec<f64>) {
        self.run_with(ctl, y0, &mut NoObserver)
    }
    /// Runs with an observer.
    pub fn run_with<O: Observer<f64>>(&self, ctl: &Control<f64>, y0: &[f64], obs: &mut O) -> (CaseOutputs, Vec<f64>) {
        let s = Setup {
            topology: self.topo.clone().into(),
            params: self.p.clone(),
            control: *ctl,
            y0: y0.to_vec(),
            loop_speed_m_s: 0.0,
            loop_speed_extrapolated: false,
            keep_end: false,
        };
        simulate_with(&s, obs)
    }
    /// A zero initial state of the right length.
    pub fn rest(&self) -> Vec<f64> {
        vec![0.0; self.topo.state_len()]
    }
}

pub fn control(step_s: f64, t_end_s: f64) -> Control<f64> {
    Control { settle_steps: 1000.0, ..Control::rk4(step_s, t_end_s, 0.0, 1e-3) }
}

/// Two cars and no ladings, joined by a linear "gear" of stiffness `k_gear` per gear: the
/// coupler is a spring of `k = k_gear / 2` on the cars' closing, an undamped impact whose peak
/// force is `v sqrt(k m_red)`, peak travel of one gear `v sqrt(m_red / k) / 2`, and whose cars
/// part at the speeds of an elastic collision.
#[derive(Debug, Clone, Copy)]
pub struct SpringCoupling {
    pub striking_mass_kg: f64,
    pub struck_mass_kg: f64,
    pub speed_m_s: f64,
    pub k_gear_n_per_m: f64,
}

impl SpringCoupling {
    /// The instance the tests use: 80 t onto 25 t at 2 m/s, 4e7 N/m per gear (a half period of
    /// about 13 ms).
    pub const STANDARD: SpringCoupling =
        SpringCoupling { striking_mass_kg: 80e3, struck_mass_kg: 25e3, speed_m_s: 2.0, k_gear_n_per_m: 4e7 };

    pub fn system(&self) -> System {
        system(&[self.striking_mass_kg, self.struck_mass_kg], &[], linear_gear(self.k_gear_n_per_m))
    }
    /// The striking car moving at `speed_m_s`, the gap just closed.
    pub fn y0(&self, sys: &System) -> Vec<f64> {
        let mut y0 = sys.rest();
        y0[sys.topo.v(0)] = self.speed_m_s;
        y0
    }
    pub fn reduced_mass_kg(&self) -> f64 {
        let (a, b) = (self.striking_mass_kg, self.struck_mass_kg);
        a * b / (a + b)
    }
    fn coupler_stiffness_n_per_m(&self) -> f64 {
        self.k_gear_n_per_m / 2.0
    }
    pub fn peak_force_n(&self) -> f64 {
        self.speed_m_s * (self.coupler_stiffness_n_per_m() * self.reduced_mass_kg()).sqrt()
    }
    /// Peak travel of one gear (half the closing).
    pub fn peak_travel_m(&self) -> f64 {
        0.5 * self.speed_m_s * (self.reduced_mass_kg() / self.coupler_stiffness_n_per_m()).sqrt()
    }
    /// The struck car's speed once the cars have parted.
    pub fn struck_speed_after_m_s(&self) -> f64 {
        2.0 * self.striking_mass_kg * self.speed_m_s / (self.striking_mass_kg + self.struck_mass_kg)
    }
}

/// A lading sliding on a car pushed by a constant coupler force `F` (a very heavy striking car
/// keeps the gap closed): the car accelerates at `a_c = (F − μ m g)/M`, the sliding lading at
/// `μ g`, so the slip after `T` is `½ (a_c − μ g) T²`, up to the friction's linearisation
/// (seed eq. 4.4), which lets the slip run ahead by at most `v0 T`.
#[derive(Debug, Clone, Copy)]
pub struct ConstantPush {
    pub car_mass_kg: f64,
    pub lading_mass_kg: f64,
    pub mu: f64,
    pub force_n: f64,
    pub switching_speed_m_s: f64,
    pub t_end_s: f64,
}

impl ConstantPush {
    pub const GRAVITY_M_S2: f64 = 9.81;

    /// 100 kN on a 20 t car carrying 10 t at μ = 0.3, for 0.5 s, with switching speed `v0`.
    pub fn standard(switching_speed_m_s: f64) -> ConstantPush {
        ConstantPush {
            car_mass_kg: 20e3,
            lading_mass_kg: 10e3,
            mu: 0.3,
            force_n: 100e3,
            switching_speed_m_s,
            t_end_s: 0.5,
        }
    }
    pub fn system(&self) -> System {
        let mut sys = system(&[1e9, self.car_mass_kg, self.lading_mass_kg], &[1], constant_gear(self.force_n));
        sys.contact(0, self.mu * self.lading_mass_kg * Self::GRAVITY_M_S2, 0.0, 0.0).v0(self.switching_speed_m_s);
        sys
    }
    pub fn y0(&self, sys: &System) -> Vec<f64> {
        let mut y0 = sys.rest();
        y0[sys.topo.x(0)] = 1e-9; // gap just closed at t = 0
        y0[sys.topo.v(0)] = 20.0; // the (very heavy) striking car keeps pushing throughout
        y0
    }
    pub fn control(&self) -> Control<f64> {
        control(1e-5, self.t_end_s)
    }
    /// The lading's acceleration while it slides (m/s²).
    pub fn lading_accel_m_s2(&self) -> f64 {
        self.mu * Self::GRAVITY_M_S2
    }
    /// The slip at `t_end_s` of exact Coulomb friction (m, lading lagging: positive).
    pub fn slip_m(&self) -> f64 {
        let a_car = (self.force_n - self.mu * self.lading_mass_kg * Self::GRAVITY_M_S2) / self.car_mass_kg;
        0.5 * (a_car - self.lading_accel_m_s2()) * self.t_end_s * self.t_end_s
    }
}

/// A struck car moving at `v` and a lading at rest on it, joined by a spring `k` with no
/// friction; the striking car stands behind, so the gap opens and the gear never acts. The
/// lading's position relative to the car obeys `r'' = −ω² r`, `r(0) = 0`, `r'(0) = −v`:
/// `r(t) = −(v/ω) sin ωt`, `ω² = k (1/m_c + 1/m_1)`. Smooth, so RK4 shows its fourth order.
#[derive(Debug, Clone, Copy)]
pub struct Oscillator {
    pub car_mass_kg: f64,
    pub lading_mass_kg: f64,
    pub k_n_per_m: f64,
    pub speed_m_s: f64,
}

impl Oscillator {
    pub const STANDARD: Oscillator =
        Oscillator { car_mass_kg: 20e3, lading_mass_kg: 30e3, k_n_per_m: 1.2e6, speed_m_s: 1.0 };

    pub fn system(&self) -> System {
        let mut sys = system(&[50e3, self.car_mass_kg, self.lading_mass_kg], &[1], linear_gear(1e7));
        sys.contact(0, 0.0, self.k_n_per_m, 0.0);
        sys
    }
    pub fn y0(&self, sys: &System) -> Vec<f64> {
        let mut y0 = sys.rest();
        y0[sys.topo.v(1)] = self.speed_m_s;
        y0
    }
    pub fn omega_rad_s(&self) -> f64 {
        (self.k_n_per_m * (1.0 / self.car_mass_kg + 1.0 / self.lading_mass_kg)).sqrt()
    }
    /// The lading's position relative to the car at `t_s` (m).
    pub fn relative_position_m(&self, t_s: f64) -> f64 {
        -(self.speed_m_s / self.omega_rad_s()) * (self.omega_rad_s() * t_s).sin()
    }
    /// `|r(t_end) − exact|` after a run of `t_end_s` at step `h`.
    pub fn error_m(&self, step_s: f64, t_end_s: f64) -> f64 {
        let sys = self.system();
        let (_, y) = sys.run(&control(step_s, t_end_s), &self.y0(&sys));
        (y[sys.topo.x(2)] - y[sys.topo.x(1)] - self.relative_position_m(t_end_s)).abs()
    }
}
