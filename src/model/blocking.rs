//! Blocking, bracing or a bulkhead between a lading and what holds it (the struck car or another
//! lading): compression only, after a gap closes (`kind = "blocking"`).
//!
//! Keys: `between = [ANCHOR, LADING]`, `restrains`, `gap_m` (>= 0), `k_n_per_m` (> 0),
//! `c_n_s_per_m` (>= 0, default 0). With `d` the lading's displacement from the anchor in the
//! restrained direction, the force is `P = max(0, k (d − gap) + c ḋ)` while `d > gap`, else 0,
//! pushing the lading so as to reduce `d` (the one-sided law of [`super::spring_damper`] with
//! `e = k (d − gap)`). Stored energy `k (d − gap)² / 2` while `d > gap`. Output:
//! `peak_force_<NAME>_n`.

use super::element::{Attach, Coeffs, Context, Element, Eval, Output, Partials, COEFFS};
use super::lane::Lane;
use super::param::{index_of, ParamSpec, Range};
use super::spring_damper::{one_sided, one_sided_coefficients, one_sided_energy, one_sided_partials};

/// The blocking.
pub struct Blocking;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::required("gap_m", "m", 1.0, Range::NON_NEGATIVE),
    ParamSpec::required("k_n_per_m", "N/m", 1.0, Range::POSITIVE),
    ParamSpec::with_default("c_n_s_per_m", "N s/m", 1.0, Range::NON_NEGATIVE, 0.0),
];
const GAP: usize = index_of(PARAMS, "gap_m");
const K: usize = index_of(PARAMS, "k_n_per_m");
const C: usize = index_of(PARAMS, "c_n_s_per_m");

impl Element for Blocking {
    const KIND: &'static str = "blocking";
    const ATTACH: Attach = Attach::Directed;
    const PARAMS: &'static [ParamSpec] = PARAMS;

    fn coefficients(si: &[f64], ctx: &Context) -> [f64; COEFFS] {
        one_sided_coefficients(si[K], si[C], -si[K] * si[GAP], f64::INFINITY, ctx)
    }

    #[inline(always)]
    fn eval<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Eval<L> {
        one_sided(c, dx, dv)
    }

    #[inline(always)]
    fn energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L {
        one_sided_energy(c, dx)
    }

    #[inline(always)]
    fn partials<L: Lane>(c: &Coeffs<L>, dx: L, dv: L) -> Partials<L> {
        one_sided_partials(c, dx, dv)
    }

    fn outputs(_: &[f64]) -> &'static [Output] {
        &[Output::PeakForce]
    }
}
