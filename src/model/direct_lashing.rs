//! A direct (tie-down) lashing from an anchor (the struck car or another lading) to a lading:
//! tension only, with slack or pretension, damping, and a breaking load (`kind = "direct_lashing"`).
//!
//! Keys: `between = [ANCHOR, LADING]`, `restrains`, `k_n_per_m` (> 0, the longitudinal stiffness
//! of the lashing set), `slack_m` (>= 0, default 0), `pretension_n` (>= 0, default 0; not together
//! with slack), `c_n_s_per_m` (>= 0, default 0), `breaking_load_n` (> 0, optional).
//!
//! With `d` the lading's displacement from the anchor in the restrained direction and
//! `e = pretension + k (d − slack)`, the tension is `T = max(0, e + c ḋ)` while `e > 0`, else 0,
//! pulling the lading so as to reduce `d` (the one-sided law of [`super::spring_damper`]). Stored
//! energy `e² / (2k)` while `e > 0`. A lashing whose tension reaches its breaking load breaks at
//! that step: it carries no force for the rest of the case, and the energy it held is counted as
//! lost in the break (`work_lashing_break_j`). Outputs: `peak_force_<NAME>_n`, and `broken_<NAME>`
//! (0/1) when a breaking load is given; a broken lashing is a result, not a failure.

use super::element::{Attach, Coeffs, Context, Element, Eval, Output, Partials, COEFFS};
use super::lane::Lane;
use super::param::{index_of, ParamSpec, Range};
use super::spring_damper::{layout, one_sided, one_sided_coefficients, one_sided_energy, one_sided_partials, one_sided_outputs};

/// The direct lashing.
pub struct DirectLashing;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::required("k_n_per_m", "N/m", 1.0, Range::POSITIVE),
    ParamSpec::with_default("slack_m", "m", 1.0, Range::NON_NEGATIVE, 0.0),
    ParamSpec::with_default("pretension_n", "N", 1.0, Range::NON_NEGATIVE, 0.0),
    ParamSpec::with_default("c_n_s_per_m", "N s/m", 1.0, Range::NON_NEGATIVE, 0.0),
    ParamSpec::optional("breaking_load_n", "N", 1.0, Range::POSITIVE),
];
const K: usize = index_of(PARAMS, "k_n_per_m");
const SLACK: usize = index_of(PARAMS, "slack_m");
const PRETENSION: usize = index_of(PARAMS, "pretension_n");
const C: usize = index_of(PARAMS, "c_n_s_per_m");
const BREAKING: usize = index_of(PARAMS, "breaking_load_n");

impl Element for DirectLashing {
    const KIND: &'static str = "direct_lashing";
    const ATTACH: Attach = Attach::Directed;
    const PARAMS: &'static [ParamSpec] = PARAMS;

    fn check(si: &[f64]) -> Result<(), (&'static str, &'static str)> {
        if si[SLACK] > 0.0 && si[PRETENSION] > 0.0 {
            return Err(("pretension_n", "cannot be combined with slack_m > 0: a slack lashing carries no pretension"));
        }
        Ok(())
    }

    fn coefficients(si: &[f64], ctx: &Context) -> [f64; COEFFS] {
        one_sided_coefficients(si[K], si[C], si[PRETENSION] - si[K] * si[SLACK], si[BREAKING], ctx)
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

    /// Breaks where the intact lashing's tension reaches the breaking load.
    #[inline(always)]
    fn breaks<L: Lane>(c: &Coeffs<L>, force_n: L) -> L::Mask {
        L::and(c[layout::BREAKING].le(force_n.abs()), c[layout::LIVE].gt(L::splat(0.5)))
    }

    #[inline(always)]
    fn broken<L: Lane>(c: &Coeffs<L>) -> Coeffs<L> {
        let mut b = *c;
        b[layout::LIVE] = L::splat(0.0);
        b
    }

    fn can_break() -> bool {
        true
    }

    fn outputs(si: &[f64]) -> &'static [Output] {
        one_sided_outputs(si[BREAKING])
    }
}
