//! Top-over (frictional) lashings over a lading, anchored to the car floor: they restrain nothing
//! directly but press the load down (EN 12195-1's frictional lashing; `kind = "top_over_lashing"`).
//!
//! Keys: `lading = NAME`, `count` (>= 1, whole), `pretension_n` (> 0, per lashing), `angle_deg`
//! (0 < α <= 90, the lashing's angle to the load's top), `efficiency` (0 < η <= 1, default 1).
//!
//! Effect: a clamping force `C = count · 2 · pretension · sin α · η` (each of the two legs of each
//! lashing pulls with its pretension) is added to the normal force of that lading's friction
//! contact and of every friction contact beneath it down to the car floor. It has no force of its
//! own in the motion, stores no energy and dissipates nothing: the friction contacts it loads do.
//! No per-case outputs.

use super::element::{Attach, Coeffs, Context, Element, Eval, COEFFS};
use super::lane::Lane;
use super::param::{index_of, ParamSpec, Range};

/// The top-over lashing.
pub struct TopOverLashing;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::required("count", "1", 1.0, Range { lo: 1.0, lo_open: false, hi: f64::INFINITY, hi_open: true }),
    ParamSpec::required("pretension_n", "N", 1.0, Range::POSITIVE),
    ParamSpec::required("angle_deg", "deg", 1.0, Range::left_open(0.0, 90.0)),
    ParamSpec::with_default("efficiency", "1", 1.0, Range::left_open(0.0, 1.0), 1.0),
];
const COUNT: usize = index_of(PARAMS, "count");
const PRETENSION: usize = index_of(PARAMS, "pretension_n");
const ANGLE: usize = index_of(PARAMS, "angle_deg");
const EFFICIENCY: usize = index_of(PARAMS, "efficiency");

impl Element for TopOverLashing {
    const KIND: &'static str = "top_over_lashing";
    const ATTACH: Attach = Attach::Lading;
    const PARAMS: &'static [ParamSpec] = PARAMS;

    fn check(si: &[f64]) -> Result<(), (&'static str, &'static str)> {
        if si[COUNT].fract() != 0.0 {
            return Err(("count", "must be a whole number of lashings"));
        }
        Ok(())
    }

    fn coefficients(_: &[f64], _: &Context) -> [f64; COEFFS] {
        [0.0; COEFFS]
    }

    #[inline(always)]
    fn eval<L: Lane>(_: &Coeffs<L>, _: L, _: L) -> Eval<L> {
        Eval::zero()
    }

    #[inline(always)]
    fn energy<L: Lane>(_: &Coeffs<L>, _: L) -> L {
        L::splat(0.0)
    }

    fn clamping_force_n(si: &[f64]) -> f64 {
        si[COUNT] * 2.0 * si[PRETENSION] * si[ANGLE].to_radians().sin() * si[EFFICIENCY]
    }
}
