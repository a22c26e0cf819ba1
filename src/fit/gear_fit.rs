//! The draft-gear loops fitted as smooth functions of travel and impact speed.
//!
//! In: the tested loops of a curve file ([`GearLoops`]), each a loading and an unloading branch at
//! one impact speed. Out: a [`GearFit`], from which [`GearFit::law`] collapses, once per case, the
//! [`GearLaw`] at that case's impact speed: two degree-8 polynomials in normalised travel that the
//! step loop evaluates in Horner form.
//!
//! The fit, per branch, is a tensor-product Bernstein polynomial
//! `F(ξ, u) = Σ_j Σ_k a_jk B_j^8(ξ) B_k^K(u)` in normalised travel `ξ = x / x_ref(u)` and
//! normalised speed `u = (V − V_min)/(V_max − V_min)`, with `K = min(3, loops − 1)` and `x_ref(u)`,
//! the tested travel, a degree-`K` Bernstein fit to each loop's largest travel. The coefficients
//! are found by least squares weighted by each loop's peak force (so every loop is fitted to the
//! same relative accuracy), under the constraint `a_{j+1,k} >= a_jk >= 0`, solved as a
//! non-negative least-squares problem in the increments (faer QR inside Lawson–Hanson). Because
//! Bernstein polynomials in `u` are non-negative on `[0, 1]`, every curve `F(·, u)` then has
//! non-decreasing Bernstein coefficients in `ξ` and is non-decreasing in travel, at every speed
//! inside the tested range, not just at the tested ones.
//!
//! Outside the tested speeds `u` is clamped to `[0, 1]`: a case faster than the fastest loop uses
//! the fastest loop's shape, a slower case the slowest's; by the seed's rule ([`SpeedRule::Nearest`])
//! unchanged, by the energy-per-stroke law ([`SpeedRule::Energy`], [`super::speed_law`]) stretched
//! in travel and force. A one-loop file is a speed-independent gear: its loop at every speed, and
//! no case of it extrapolated. Points of a loading branch at zero travel are not
//! fitted: at `Δx <= 0` the gear force is zero by the contact rule, and the preload jump of the
//! loading branch happens there.

use super::loops::GearLoops;
use super::speed_law::{SpeedLaw, SpeedRule};
use crate::error::InputError;
use crate::linalg::{lstsq, nnls};
use crate::model::gear::{gear_force, GearLaw, GEAR_COEFFS, GEAR_DEGREE};
use crate::model::gear_surface::{GearSurface, SURFACE_BASIS};

/// Largest degree of the fit in impact speed.
pub const MAX_SPEED_DEGREE: usize = 3;

/// The fitted loops.
#[derive(Debug, Clone, PartialEq)]
pub struct GearFit {
    /// Slowest and fastest tested impact speed (m/s).
    pub speed_min_m_s: f64,
    pub speed_max_m_s: f64,
    /// Degree `K` in normalised speed.
    pub speed_degree: usize,
    /// Bernstein coefficients of the tested travel `x_ref(u)` (m), `K + 1` of them.
    pub travel_ref_m: Vec<f64>,
    /// Loading branch `a_jk` (N), index `j (K + 1) + k`.
    pub load_n: Vec<f64>,
    /// Unloading branch `a_jk` (N), index `j (K + 1) + k`.
    pub unload_n: Vec<f64>,
    /// Largest tabulated travel of any loop (m): where the gear goes solid by default.
    pub largest_travel_m: f64,
    /// How well each tabulated branch is reproduced.
    pub residuals: Vec<BranchResidual>,
    /// The speed law outside the tested speeds (`None` for a one-loop file).
    pub speed_law: Option<SpeedLaw>,
}

/// How a case's law is made from the fit beyond its impact speed: the rule outside the tested
/// speeds, a factor on every force of the loops, and the travel exponent of the energy law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOptions {
    pub rule: SpeedRule,
    /// Factor on the loops' forces (1: the loops as tabulated): the gear's uncertainty in force.
    pub force_scale: f64,
    /// Travel exponent `a` of the energy law; `None`: the fitted one.
    pub travel_exponent: Option<f64>,
}

impl LawOptions {
    /// The seed's rule: the loops as tabulated, the nearest loop outside the tested speeds.
    pub const SEED: LawOptions = LawOptions { rule: SpeedRule::Nearest, force_scale: 1.0, travel_exponent: None };
}

/// Fit residuals of one branch of one loop.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchResidual {
    pub impact_speed_m_s: f64,
    pub branch: &'static str,
    pub points: usize,
    /// Largest `|fit − table|` over the branch's points (N).
    pub max_abs_n: f64,
    /// Root mean square of `fit − table` (N).
    pub rms_n: f64,
    /// The loop's peak force (N): the reference of the relative residual.
    pub loop_peak_force_n: f64,
}

impl BranchResidual {
    /// `max_abs_n / loop_peak_force_n`.
    pub fn max_relative(&self) -> f64 {
        self.max_abs_n / self.loop_peak_force_n
    }
}

/// How far the fitted unloading branch may lie above the loading branch, as a share of the loop's
/// peak force, before [`GearFit::crossing`] counts it as creating energy: room for the fit's
/// rounding where the branches meet (at zero travel), far below any loop that gives energy back.
pub const CROSSING_TOLERANCE: f64 = 1e-3;

/// Points per loop at which [`GearFit::crossing`] evaluates the branches, evenly over the travel
/// where they are polynomials (and a quarter as many where they are straight, beyond it).
const CROSSING_SAMPLES: usize = 1024;

/// Speeds between two neighbouring tested loops at which [`GearFit::crossing`] checks the surface.
const CROSSING_SPEEDS_BETWEEN: usize = 3;

/// Where the fitted loops create energy (see [`GearFit::crossing`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// The tested loops the law is made from: `(i, i)` at loop `i`, `(i, i + 1)` between them.
    pub loops: (usize, usize),
    /// The loop speed of the law (m/s).
    pub speed_m_s: f64,
    /// The travel of one gear (m) and the two branches' forces there (N).
    pub travel_m: f64,
    pub unload_n: f64,
    pub load_n: f64,
    /// The largest travel checked at this speed (m): the solid travel, or beyond it for the
    /// slowest loop under the energy law (a slower case's stretched loop reaches the solid travel
    /// at a larger travel of the tested one).
    pub checked_to_m: f64,
}

/// All Bernstein basis polynomials of degree `n` at `t`.
pub fn bernstein(n: usize, t: f64) -> Vec<f64> {
    (0..=n).map(|j| binomial(n, j) * t.powi(j as i32) * (1.0 - t).powi((n - j) as i32)).collect()
}

fn binomial(n: usize, k: usize) -> f64 {
    if n < BINOMIAL_TABLE && k <= n {
        BINOMIALS[n][k]
    } else {
        binomial_fold(n, k)
    }
}

/// `C(n, k)` as the product `Π (n − i)/(i + 1)` in this order (the table below holds the same
/// values: Rust evaluates `f64` arithmetic in a constant exactly as at run time).
const fn binomial_fold(n: usize, k: usize) -> f64 {
    let mut acc = 1.0;
    let mut i = 0;
    while i < k {
        acc = acc * (n - i) as f64 / (i + 1) as f64;
        i += 1;
    }
    acc
}

/// Rows of the binomial table: up to the gear's degree and the fit's speed degree, with room.
const BINOMIAL_TABLE: usize = 17;
/// `C(n, k)` for `n < BINOMIAL_TABLE`, computed at compile time: the law of every case is
/// converted to monomial form, and the divisions of the fold were most of its set-up time.
const BINOMIALS: [[f64; BINOMIAL_TABLE]; BINOMIAL_TABLE] = {
    let mut t = [[0.0; BINOMIAL_TABLE]; BINOMIAL_TABLE];
    let mut n = 0;
    while n < BINOMIAL_TABLE {
        let mut k = 0;
        while k <= n {
            t[n][k] = binomial_fold(n, k);
            k += 1;
        }
        n += 1;
    }
    t
};

/// Monomial coefficients (ascending) of `Σ c_j B_j^n(t)`.
pub fn bernstein_to_monomial(c: &[f64]) -> Vec<f64> {
    let mut m = vec![0.0; c.len()];
    monomial_into(c, &mut m);
    m
}

/// [`bernstein_to_monomial`] into `m` (of `c`'s length, zeroed), without allocating.
fn monomial_into(c: &[f64], m: &mut [f64]) {
    let n = c.len() - 1;
    for (j, &cj) in c.iter().enumerate() {
        for i in 0..=(n - j) {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            m[j + i] += sign * cj * binomial(n, j) * binomial(n - j, i);
        }
    }
}

/// [`bernstein`] of degree `n <= MAX_SPEED_DEGREE` without allocating: the first `n + 1`.
fn speed_basis(n: usize, t: f64) -> [f64; MAX_SPEED_DEGREE + 1] {
    let mut b = [0.0; MAX_SPEED_DEGREE + 1];
    for (j, bj) in b.iter_mut().enumerate().take(n + 1) {
        *bj = binomial(n, j) * t.powi(j as i32) * (1.0 - t).powi((n - j) as i32);
    }
    b
}

/// Design-matrix entry of increment `i` at normalised travel `xi`: `Σ_{j>=i} B_j(min(ξ, 1))`
/// plus, past `ξ = 1`, the linear continuation `D (ξ − 1)` carried by the last increment.
fn increment_basis(i: usize, xi: f64) -> f64 {
    let inside = xi.clamp(0.0, 1.0);
    let tail: f64 = bernstein(GEAR_DEGREE, inside)[i..].iter().sum();
    let continuation = if i == GEAR_DEGREE { GEAR_DEGREE as f64 * (xi - inside) } else { 0.0 };
    tail + continuation
}

impl GearFit {
    /// Fits the loops; `file` names the curve file in errors.
    pub fn fit(loops: &GearLoops, file: &str) -> Result<GearFit, InputError> {
        let ls = &loops.loops;
        let speed_min_m_s = ls.first().map_or(0.0, |l| l.impact_speed_m_s);
        let speed_max_m_s = ls.last().map_or(0.0, |l| l.impact_speed_m_s);
        let speed_degree = MAX_SPEED_DEGREE.min(ls.len().saturating_sub(1));
        let mut fit = GearFit {
            speed_min_m_s,
            speed_max_m_s,
            speed_degree,
            travel_ref_m: vec![],
            load_n: vec![],
            unload_n: vec![],
            largest_travel_m: ls.iter().map(|l| l.peak_travel_m()).fold(0.0, f64::max),
            residuals: vec![],
            speed_law: SpeedLaw::fit(loops),
        };
        let u: Vec<f64> = ls.iter().map(|l| fit.normalised_speed(l.impact_speed_m_s)).collect();
        let bu: Vec<Vec<f64>> = u.iter().map(|&u| bernstein(speed_degree, u)).collect();
        fit.travel_ref_m = lstsq(&bu, &ls.iter().map(|l| l.peak_travel_m()).collect::<Vec<_>>());
        for i in 0..=100 {
            let x = fit.travel_ref(i as f64 / 100.0);
            if x.is_nan() || x <= 0.0 {
                return Err(InputError::BadTable {
                    file: file.to_string(),
                    reason: format!("the fitted tested travel is not positive between the loops ({x} m)"),
                });
            }
        }
        let kk = speed_degree + 1;
        for branch in ["load", "unload"] {
            let mut rows = Vec::new();
            let mut rhs = Vec::new();
            for (l, lp) in ls.iter().enumerate() {
                let xref = fit.travel_ref(u[l]);
                let weight = 1.0 / lp.peak_force_n();
                let points = if branch == "load" { &lp.load } else { &lp.unload };
                for &(x, f) in points.iter().filter(|p| branch == "unload" || p.0 > 0.0) {
                    let xi = x / xref;
                    let row: Vec<f64> =
                        (0..GEAR_COEFFS * kk).map(|c| weight * increment_basis(c / kk, xi) * bu[l][c % kk]).collect();
                    rows.push(row);
                    rhs.push(weight * f);
                }
            }
            let increments = nnls(&rows, &rhs).x;
            // a_jk = Σ_{i<=j} e_ik: non-negative, non-decreasing in j.
            let mut a = vec![0.0; GEAR_COEFFS * kk];
            for j in 0..GEAR_COEFFS {
                for k in 0..kk {
                    let below = if j == 0 { 0.0 } else { a[(j - 1) * kk + k] };
                    a[j * kk + k] = below + increments[j * kk + k];
                }
            }
            if branch == "load" {
                fit.load_n = a;
            } else {
                fit.unload_n = a;
            }
        }
        fit.residuals = fit.compute_residuals(loops);
        Ok(fit)
    }

    /// `u = (V − V_min)/(V_max − V_min)` clamped to `[0, 1]` (0 with a single loop).
    pub fn normalised_speed(&self, speed_m_s: f64) -> f64 {
        let span = self.speed_max_m_s - self.speed_min_m_s;
        if span > 0.0 {
            ((speed_m_s - self.speed_min_m_s) / span).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    fn travel_ref(&self, u: f64) -> f64 {
        let b = speed_basis(self.speed_degree, u);
        b[..=self.speed_degree].iter().zip(&self.travel_ref_m).map(|(b, x)| b * x).sum()
    }

    /// Bernstein coefficients in `ξ` of one branch at normalised speed `u`.
    fn branch_at(&self, a: &[f64], u: f64) -> [f64; GEAR_COEFFS] {
        let bu = speed_basis(self.speed_degree, u);
        let kk = self.speed_degree + 1;
        std::array::from_fn(|j| (0..kk).map(|k| a[j * kk + k] * bu[k]).sum())
    }

    /// The tested travel `x_ref` at impact speed `speed_m_s` (m).
    pub fn tested_travel_m(&self, speed_m_s: f64) -> f64 {
        self.travel_ref(self.normalised_speed(speed_m_s))
    }

    /// True for a one-loop file: the gear's loop does not depend on speed.
    pub fn speed_independent(&self) -> bool {
        self.speed_law.is_none()
    }

    /// True when a case at loop speed `speed_m_s` lies outside the tested speeds (never for a
    /// speed-independent gear). A relative tolerance of 1e-9 keeps a case at a tested speed inside.
    pub fn extrapolated(&self, speed_m_s: f64) -> bool {
        let tol = 1e-9 * self.speed_max_m_s;
        !self.speed_independent() && (speed_m_s < self.speed_min_m_s - tol || speed_m_s > self.speed_max_m_s + tol)
    }

    /// The law of one case whose loop speed is `speed_m_s`, by the seed's rule ([`LawOptions::SEED`]).
    pub fn law(
        &self,
        speed_m_s: f64,
        solid_travel_m: Option<f64>,
        solid_stiffness_n_per_m: f64,
        switching_speed_m_s: f64,
    ) -> GearLaw<f64> {
        self.law_with(speed_m_s, &LawOptions::SEED, solid_travel_m, solid_stiffness_n_per_m, switching_speed_m_s)
    }

    /// The law of one case whose loop speed is `speed_m_s`: the fitted surface at that speed
    /// inside the tested ones; outside, the nearest tested loop, stretched by the energy law if
    /// `options.rule` says so; every force times `options.force_scale`.
    pub fn law_with(
        &self,
        speed_m_s: f64,
        options: &LawOptions,
        solid_travel_m: Option<f64>,
        solid_stiffness_n_per_m: f64,
        switching_speed_m_s: f64,
    ) -> GearLaw<f64> {
        let mut law = self.tested_law(speed_m_s, solid_travel_m, solid_stiffness_n_per_m, switching_speed_m_s);
        let mut force_factor = options.force_scale;
        if let (SpeedRule::Energy, Some(sl), true) = (options.rule, &self.speed_law, self.extrapolated(speed_m_s)) {
            let edge = speed_m_s.clamp(self.speed_min_m_s, self.speed_max_m_s);
            let a = options.travel_exponent.unwrap_or(sl.travel_exponent);
            let (travel_factor, f) = SpeedLaw::stretch(speed_m_s, edge, a);
            law.inv_travel_ref_per_m /= travel_factor;
            force_factor *= f;
        }
        if force_factor != 1.0 {
            for c in law.load_n.iter_mut().chain(law.unload_n.iter_mut()) {
                *c *= force_factor;
            }
            law.load_end_slope_n *= force_factor;
            law.unload_end_slope_n *= force_factor;
        }
        law
    }

    /// The fitted surface at `speed_m_s`, clamped to the tested speeds.
    fn tested_law(
        &self,
        speed_m_s: f64,
        solid_travel_m: Option<f64>,
        solid_stiffness_n_per_m: f64,
        switching_speed_m_s: f64,
    ) -> GearLaw<f64> {
        let u = self.normalised_speed(speed_m_s);
        let to_array = |c: &[f64; GEAR_COEFFS]| -> [f64; GEAR_COEFFS] {
            let mut m = [0.0; GEAR_COEFFS];
            monomial_into(c, &mut m);
            m
        };
        let load = self.branch_at(&self.load_n, u);
        let unload = self.branch_at(&self.unload_n, u);
        let d = GEAR_DEGREE as f64;
        GearLaw {
            inv_travel_ref_per_m: 1.0 / self.travel_ref(u),
            load_n: to_array(&load),
            unload_n: to_array(&unload),
            load_end_slope_n: d * (load[GEAR_DEGREE] - load[GEAR_DEGREE - 1]),
            unload_end_slope_n: d * (unload[GEAR_DEGREE] - unload[GEAR_DEGREE - 1]),
            solid_travel_m: solid_travel_m.unwrap_or(self.largest_travel_m),
            solid_stiffness_n_per_m,
            inv_switching_speed_s_per_m: 1.0 / switching_speed_m_s,
        }
    }

    /// The fit as a function of loop speed with the law of `options`, for couplings that pick
    /// their loop while a case runs (`crate::model::gear_surface`): per Bernstein basis function
    /// in speed, its branches in monomial form (the conversion is linear, so `Σ_k B_k(u) F_k` is
    /// [`GearFit::law_with`]'s polynomial at `u`, up to rounding). A one-loop file's surface
    /// covers every speed (its loop does not depend on speed).
    pub fn surface(&self, options: &LawOptions) -> GearSurface<f64> {
        let kk = self.speed_degree + 1;
        const { assert!(MAX_SPEED_DEGREE < SURFACE_BASIS) };
        let column = |a: &[f64], k: usize| -> Vec<f64> { (0..GEAR_COEFFS).map(|j| a[j * kk + k]).collect() };
        let to_array = |c: &[f64]| -> [f64; GEAR_COEFFS] {
            let m = bernstein_to_monomial(c);
            std::array::from_fn(|j| m[j])
        };
        let span = self.speed_max_m_s - self.speed_min_m_s;
        let (lo, hi) =
            if self.speed_independent() { (0.0, f64::INFINITY) } else { (self.speed_min_m_s, self.speed_max_m_s) };
        let d = GEAR_DEGREE as f64;
        let energy = options.rule == SpeedRule::Energy && self.speed_law.is_some();
        let mut s = GearSurface {
            degree: self.speed_degree,
            speed_min_m_s: lo,
            speed_max_m_s: hi,
            inv_span_s_per_m: if span > 0.0 { 1.0 / span } else { 0.0 },
            load_n: [[0.0; GEAR_COEFFS]; SURFACE_BASIS],
            unload_n: [[0.0; GEAR_COEFFS]; SURFACE_BASIS],
            load_end_slope_n: [0.0; SURFACE_BASIS],
            unload_end_slope_n: [0.0; SURFACE_BASIS],
            travel_ref_m: [1.0; SURFACE_BASIS],
            energy_law: if energy { 1.0 } else { 0.0 },
            travel_exponent: match &self.speed_law {
                Some(sl) => options.travel_exponent.unwrap_or(sl.travel_exponent),
                None => 0.0,
            },
            force_scale: options.force_scale,
        };
        for k in 0..kk {
            let (load, unload) = (column(&self.load_n, k), column(&self.unload_n, k));
            s.load_n[k] = to_array(&load);
            s.unload_n[k] = to_array(&unload);
            s.load_end_slope_n[k] = d * (load[GEAR_DEGREE] - load[GEAR_DEGREE - 1]);
            s.unload_end_slope_n[k] = d * (unload[GEAR_DEGREE] - unload[GEAR_DEGREE - 1]);
            s.travel_ref_m[k] = self.travel_ref_m[k];
        }
        s
    }

    /// The first place where the loops, as the step loop evaluates them, would create energy:
    /// the unloading branch above the loading branch by more than [`CROSSING_TOLERANCE`] of the
    /// loop's peak force, anywhere on `(0, solid travel]` (`solid_travel_m`, `None`: the largest
    /// tabulated travel), the branches' continuations past their last rows included (the fitted
    /// polynomial up to the tested travel `x_ref`, then the straight line of its end slope; past
    /// the solid travel both branches gain the same solid force). Checked at every tested loop's
    /// speed, densely in travel and at each of the loop's tabulated rows, then at speeds between
    /// neighbouring loops. A force scale, the nearest-loop rule and the energy law's stretch of a
    /// faster case scale travel and force alike and keep the sign of `unload − load` within that
    /// range; the energy law's stretch of a case slower than the slowest loop (down to 1 % of its
    /// speed) shrinks its travel by `0.01^a`, so there the slowest loop is checked up to the solid
    /// travel divided by that factor.
    pub fn crossing(&self, loops: &GearLoops, solid_travel_m: Option<f64>, options: &LawOptions) -> Option<Crossing> {
        let ls = &loops.loops;
        let solid = solid_travel_m.unwrap_or(self.largest_travel_m);
        let slowest_reach = match (&self.speed_law, options.rule) {
            (Some(sl), SpeedRule::Energy) => {
                let a = options.travel_exponent.unwrap_or(sl.travel_exponent);
                solid / SpeedLaw::stretch(0.0, 1.0, a).0
            }
            _ => solid,
        };
        let mut speeds: Vec<(usize, usize, f64)> =
            ls.iter().enumerate().map(|(i, l)| (i, i, l.impact_speed_m_s)).collect();
        for (i, w) in ls.windows(2).enumerate() {
            for k in 1..=CROSSING_SPEEDS_BETWEEN {
                let t = k as f64 / (CROSSING_SPEEDS_BETWEEN + 1) as f64;
                speeds.push((i, i + 1, w[0].impact_speed_m_s + t * (w[1].impact_speed_m_s - w[0].impact_speed_m_s)));
            }
        }
        for (lo, hi, speed) in speeds {
            let reach = if lo == 0 && hi == 0 { slowest_reach } else { solid };
            let law = self.law(speed, Some(reach), 0.0, 1e-3);
            let tol = CROSSING_TOLERANCE * ls[lo].peak_force_n().max(ls[hi].peak_force_n());
            let curved = reach.min(self.tested_travel_m(speed));
            let mut xs: Vec<f64> =
                (1..=CROSSING_SAMPLES).map(|k| curved * k as f64 / CROSSING_SAMPLES as f64).collect();
            xs.push(curved * 1e-6);
            // Beyond the tested travel both branches are straight: their ends decide, the points
            // between say where the crossing starts.
            let straight = CROSSING_SAMPLES / 4;
            xs.extend((1..=straight).map(|k| curved + (reach - curved) * k as f64 / straight as f64));
            if lo == hi {
                xs.extend(ls[lo].load.iter().chain(&ls[lo].unload).map(|p| p.0).filter(|&x| x > 0.0 && x <= reach));
            }
            xs.sort_by(f64::total_cmp);
            let found = xs.into_iter().find_map(|x| {
                let (unload, load) = (gear_force(&law, x, -1.0), gear_force(&law, x, 1.0));
                (unload > load + tol).then_some((x, unload, load))
            });
            if let Some((travel_m, unload_n, load_n)) = found {
                return Some(Crossing {
                    loops: (lo, hi),
                    speed_m_s: speed,
                    travel_m,
                    unload_n,
                    load_n,
                    checked_to_m: reach,
                });
            }
        }
        None
    }

    /// Compares the fitted law, as the step loop evaluates it, with every tabulated point.
    fn compute_residuals(&self, loops: &GearLoops) -> Vec<BranchResidual> {
        let mut out = Vec::new();
        for lp in &loops.loops {
            let law = self.law(lp.impact_speed_m_s, None, 1.0, 1e-3);
            for (branch, points, closing) in [("load", &lp.load, 1.0), ("unload", &lp.unload, -1.0)] {
                let errors: Vec<f64> = points.iter().map(|&(x, f)| gear_force(&law, x, closing) - f).collect();
                out.push(BranchResidual {
                    impact_speed_m_s: lp.impact_speed_m_s,
                    branch,
                    points: points.len(),
                    max_abs_n: errors.iter().fold(0.0, |m, e| m.max(e.abs())),
                    rms_n: (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt(),
                    loop_peak_force_n: lp.peak_force_n(),
                });
            }
        }
        out
    }

    /// The largest relative residual over all branches.
    pub fn worst_relative_residual(&self) -> f64 {
        self.residuals.iter().map(BranchResidual::max_relative).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::{BINOMIALS, BINOMIAL_TABLE};
    use std::hint::black_box;

    /// The compile-time table holds, bit for bit, what the fold gives at run time (so every
    /// law converted with it is the one converted before it existed).
    #[test]
    fn the_binomial_table_is_the_fold_at_run_time() {
        assert_eq!(BINOMIALS.len(), BINOMIAL_TABLE);
        for (n, row) in BINOMIALS.iter().enumerate() {
            for (k, &c) in row.iter().enumerate().take(n + 1) {
                let (n_, k_) = (black_box(n), black_box(k));
                let fold = (0..k_).fold(1.0, |acc, i| acc * (n_ - i) as f64 / (i + 1) as f64);
                assert_eq!(c.to_bits(), fold.to_bits(), "C({n}, {k})");
            }
        }
    }
}
