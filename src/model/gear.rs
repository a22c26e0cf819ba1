//! Draft-gear force: the hysteretic law of seed eq. 3.2 with the travel of eq. 4.2.
//!
//! In: the travel of one gear (two equal gears in series, `Δx = (x_L − x_c)/2`, seed eq. 4.2) and
//! the closing speed of the cars (`Δv = ẋ_L − ẋ_c`, eq. 4.3). Out: the force in the coupler line.
//! The law of one case is a [`GearLaw`]: two polynomials in normalised travel `ξ = Δx / x_ref`
//! (loading and unloading branch, already collapsed from the speed-dependent fit in
//! [`crate::fit`] at the case's impact speed), evaluated as polynomials (Estrin's scheme) with no table search.
//!
//! Piecewise behaviour, all written as branch-free selects:
//! - `Δx <= 0`: gap open, no force;
//! - `0 < ξ <= 1`: the fitted branch polynomial, inside the tested loop;
//! - `ξ > 1` (beyond this speed's tested travel `x_ref`): the branch continues linearly with its
//!   end slope, so force and its slope are continuous;
//! - `Δx > solid_travel`: the gear is solid, `solid_stiffness · (Δx − solid_travel)` is added;
//! - branch choice (seed eq. 3.2, loading for `Δv > 0`, unloading for `Δv < 0`) is regularised
//!   like the friction of seed eq. 4.4: for `|Δv| <= v_g` the force blends linearly from the
//!   unloading to the loading branch, `F = F_u + (F_l − F_u)(1 + Δv/v_g)/2`, which removes the
//!   chattering of a sign switch at the turning point; for `|Δv| > v_g` it is eq. 3.2 exactly.

use super::lane::Lane;

/// Degree of the branch polynomials in normalised travel.
pub const GEAR_DEGREE: usize = 8;
/// Number of coefficients of a branch polynomial.
pub const GEAR_COEFFS: usize = GEAR_DEGREE + 1;

/// The draft-gear law of one case (or one lane per case).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearLaw<L> {
    /// `1 / x_ref`, the reciprocal of the tested travel at this speed (1/m).
    pub inv_travel_ref_per_m: L,
    /// Loading branch: monomial coefficients in `ξ`, ascending powers (N).
    pub load_n: [L; GEAR_COEFFS],
    /// Unloading branch: monomial coefficients in `ξ`, ascending powers (N).
    pub unload_n: [L; GEAR_COEFFS],
    /// `dF/dξ` of the loading branch at `ξ = 1` (N).
    pub load_end_slope_n: L,
    /// `dF/dξ` of the unloading branch at `ξ = 1` (N).
    pub unload_end_slope_n: L,
    /// Travel of one gear at which it goes solid (m).
    pub solid_travel_m: L,
    /// Stiffness added past `solid_travel_m` (N/m).
    pub solid_stiffness_n_per_m: L,
    /// `1 / v_g`, the branch switching speed's reciprocal (s/m).
    pub inv_switching_speed_s_per_m: L,
}

impl<L: Copy> GearLaw<L> {
    /// The law with every value mapped by `f`.
    pub fn map<M: Copy>(&self, f: impl Fn(L) -> M) -> GearLaw<M> {
        GearLaw {
            inv_travel_ref_per_m: f(self.inv_travel_ref_per_m),
            load_n: self.load_n.map(&f),
            unload_n: self.unload_n.map(&f),
            load_end_slope_n: f(self.load_end_slope_n),
            unload_end_slope_n: f(self.unload_end_slope_n),
            solid_travel_m: f(self.solid_travel_m),
            solid_stiffness_n_per_m: f(self.solid_stiffness_n_per_m),
            inv_switching_speed_s_per_m: f(self.inv_switching_speed_s_per_m),
        }
    }

    /// Each value, in one fixed order, paired with `o`'s: the law's one field list for packing,
    /// selecting and mapping lanes (with [`GearLaw::map`]).
    pub fn pairs<M: Copy>(&mut self, o: &GearLaw<M>, f: &mut impl FnMut(&mut L, M)) {
        f(&mut self.inv_travel_ref_per_m, o.inv_travel_ref_per_m);
        for (v, &x) in self.load_n.iter_mut().zip(&o.load_n).chain(self.unload_n.iter_mut().zip(&o.unload_n)) {
            f(v, x);
        }
        f(&mut self.load_end_slope_n, o.load_end_slope_n);
        f(&mut self.unload_end_slope_n, o.unload_end_slope_n);
        f(&mut self.solid_travel_m, o.solid_travel_m);
        f(&mut self.solid_stiffness_n_per_m, o.solid_stiffness_n_per_m);
        f(&mut self.inv_switching_speed_s_per_m, o.inv_switching_speed_s_per_m);
    }
}

impl<L: Lane> GearLaw<L> {
    /// `self` in the lanes of `mask`, `other` elsewhere, value by value.
    #[inline(always)]
    pub fn select(&self, mask: L::Mask, other: &GearLaw<L>) -> GearLaw<L> {
        let mut out = *other;
        out.pairs(self, &mut |o, a| *o = L::select(mask, a, *o));
        out
    }
}

/// `Σ c_j ξ^j` for the degree-8 branch polynomial, by Estrin's scheme: the same value as
/// Horner's rule up to rounding, but a dependency chain of about 7 operations instead of 16,
/// which matters because the gear force sits on the critical path of every RK4 stage.
#[inline(always)]
pub fn poly<L: Lane>(c: &[L; GEAR_COEFFS], x: L) -> L {
    const { assert!(GEAR_DEGREE == 8, "poly is written out for degree 8") };
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let p01 = c[0] + c[1] * x;
    let p23 = c[2] + c[3] * x;
    let p45 = c[4] + c[5] * x;
    let p67 = c[6] + c[7] * x;
    let p03 = p01 + p23 * x2;
    let p47 = p45 + p67 * x2;
    (p03 + p47 * x4) + c[8] * x8
}

/// Coupler force (N, compressive positive) for one gear's travel and the cars' closing speed.
#[inline(always)]
pub fn gear_force<L: Lane>(law: &GearLaw<L>, travel_m: L, closing_speed_m_s: L) -> L {
    let one = L::splat(1.0);
    let half = L::splat(0.5);
    let s = (closing_speed_m_s * law.inv_switching_speed_s_per_m).clamp(-one, one);
    blended_force(law, travel_m, half + half * s)
}

/// [`gear_force`] with a passive blend, for the gears of a latched coupling: the force blends
/// from the unloading to the loading branch over `0 <= Δv <= v_g`, `F = F_u + (F_l − F_u)
/// sat⁺(Δv/v_g)`, so its friction part `(F_l − F_u) sat⁺` never does work on the cars' parting
/// (its power is >= 0, like Karnopp friction's, seed eq. 4.4). The seed's symmetric blend holds
/// half the friction force at `Δv = 0` and keeps pushing the cars apart until they part at `v_g`:
/// energy the gear never stored, which a latched pair, ringing through its slack, gets back at
/// every stroke (`docs/model-cars.md`, "Why a latched pair rang").
#[inline(always)]
pub fn gear_force_passive<L: Lane>(law: &GearLaw<L>, travel_m: L, closing_speed_m_s: L) -> L {
    let w = (closing_speed_m_s * law.inv_switching_speed_s_per_m).clamp(L::splat(0.0), L::splat(1.0));
    blended_force(law, travel_m, w)
}

/// The gear force with branch weight `w` (0: unloading, 1: loading).
#[inline(always)]
fn blended_force<L: Lane>(law: &GearLaw<L>, travel_m: L, w: L) -> L {
    let zero = L::splat(0.0);
    let one = L::splat(1.0);
    let xi = travel_m * law.inv_travel_ref_per_m;
    let xi_in = xi.clamp(zero, one);
    let beyond = xi - xi_in;
    let load = poly(&law.load_n, xi_in) + law.load_end_slope_n * beyond;
    let unload = poly(&law.unload_n, xi_in) + law.unload_end_slope_n * beyond;
    let solid = law.solid_stiffness_n_per_m * (travel_m - law.solid_travel_m).max(zero);
    let force = unload + (load - unload) * w + solid;
    L::select(travel_m.gt(zero), force, zero)
}

/// `dF/dξ` of a branch polynomial (N), by Horner's rule on the derivative's coefficients.
#[inline(always)]
fn poly_slope<L: Lane>(c: &[L; GEAR_COEFFS], x: L) -> L {
    let mut acc = L::splat(GEAR_DEGREE as f64) * c[GEAR_DEGREE];
    for j in (1..GEAR_DEGREE).rev() {
        acc = acc * x + L::splat(j as f64) * c[j];
    }
    acc
}

/// The slopes of [`gear_force`]: `∂F/∂Δx` (N/m, per metre of one gear's travel) and `∂F/∂Δv`
/// (N s/m). Inside the blend band `|Δv| < v_g` the hysteresis acts as a damper of
/// `(F_load − F_unload) / (2 v_g)`, the model's stiffest term when the gear locks at its turning
/// point; for the adaptive method's Jacobian (`kernel::rosenbrock`).
#[inline(always)]
pub fn gear_partials<L: Lane>(law: &GearLaw<L>, travel_m: L, closing_speed_m_s: L) -> (L, L) {
    let one = L::splat(1.0);
    let half = L::splat(0.5);
    let s = closing_speed_m_s * law.inv_switching_speed_s_per_m;
    let in_band = s.abs().le(one);
    let w = half + half * s.clamp(-one, one);
    blended_partials(law, travel_m, w, in_band, half * law.inv_switching_speed_s_per_m)
}

/// The slopes of [`gear_force_passive`]: its band `0 <= Δv <= v_g` is a damper of
/// `(F_load − F_unload) / v_g`.
#[inline(always)]
pub fn gear_partials_passive<L: Lane>(law: &GearLaw<L>, travel_m: L, closing_speed_m_s: L) -> (L, L) {
    let (zero, one) = (L::splat(0.0), L::splat(1.0));
    let s = closing_speed_m_s * law.inv_switching_speed_s_per_m;
    let in_band = L::and(zero.le(s), s.le(one));
    blended_partials(law, travel_m, s.clamp(zero, one), in_band, law.inv_switching_speed_s_per_m)
}

/// The slopes with branch weight `w`, and, where `in_band`, the blend's damping
/// `(F_load − F_unload) dw/dΔv` (`dw_dv`, s/m).
#[inline(always)]
fn blended_partials<L: Lane>(law: &GearLaw<L>, travel_m: L, w: L, in_band: L::Mask, dw_dv: L) -> (L, L) {
    let zero = L::splat(0.0);
    let one = L::splat(1.0);
    let xi = travel_m * law.inv_travel_ref_per_m;
    let inside = xi.le(one);
    let xi_in = xi.clamp(zero, one);
    let beyond = xi - xi_in;
    let load = poly(&law.load_n, xi_in) + law.load_end_slope_n * beyond;
    let unload = poly(&law.unload_n, xi_in) + law.unload_end_slope_n * beyond;
    let load_slope = L::select(inside, poly_slope(&law.load_n, xi_in), law.load_end_slope_n);
    let unload_slope = L::select(inside, poly_slope(&law.unload_n, xi_in), law.unload_end_slope_n);
    let solid = L::select(law.solid_travel_m.le(travel_m), law.solid_stiffness_n_per_m, zero);
    let stiffness = (unload_slope + (load_slope - unload_slope) * w) * law.inv_travel_ref_per_m + solid;
    let damping = L::select(in_band, (load - unload) * dw_dv, zero);
    let open = travel_m.gt(zero);
    (L::select(open, stiffness, zero), L::select(open, damping, zero))
}
