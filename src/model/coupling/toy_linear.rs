//! A toy coupling kind, registered only in the crate's unit tests (`#[cfg(test)]` in the
//! `couplings!` list): a linear spring in buff and draft, added by the steps of
//! `docs/architecture.md`'s "Adding a coupling kind" and nothing else, to prove that list
//! complete. Key: `toy_stiffness_kn_per_mm`. Force `F = k s` (compressive positive, either way).

use super::{Build, Coupler, Coupling, CouplingLaw, COUPLING_COEFFS};
use crate::model::lane::Lane;
use crate::model::param::{ParamSpec, Range};

/// The toy linear coupling.
pub struct ToyLinear;

impl CouplingLaw for ToyLinear {
    const KIND: &'static str = "toy_linear";
    const PARAMS: &'static [ParamSpec] =
        &[ParamSpec::required("toy_stiffness_kn_per_mm", "kN/mm", 1e6, Range::POSITIVE)];

    fn coupling(si: &[f64], b: &Build) -> Coupling<f64> {
        let mut coeffs = [0.0; COUPLING_COEFFS];
        coeffs[0] = si[0];
        Coupling { law: *b.gear, slack_m: 0.0, latched: 1.0, latching: 0.0, loaded: 1.0, coeffs }
    }

    #[inline(always)]
    fn force<L: Lane>(c: &Coupling<L>, s: L, ds: L, _z: &[L]) -> Coupler<L> {
        let zero = L::splat(0.0);
        let f = c.coeffs[0] * s;
        Coupler {
            travel_m: s,
            closing_speed_m_s: ds,
            force_n: f,
            buff_force_n: f.max(zero),
            draft_travel_m: (-s).max(zero),
            draft_force_n: (-f).max(zero),
        }
    }

    #[inline(always)]
    fn partials<L: Lane>(c: &Coupling<L>, _s: L, _ds: L) -> (L, L) {
        (c.coeffs[0], L::splat(0.0))
    }

    #[inline(always)]
    fn at_rest<L: Lane>(_c: &Coupling<L>, q: &Coupler<L>, _z: &[L], rest_speed_m_s: L) -> L::Mask {
        q.closing_speed_m_s.abs().le(rest_speed_m_s)
    }

    #[inline(always)]
    fn travels<L: Lane>(_c: &Coupling<L>, s_max: L, o_max: impl FnOnce() -> L) -> (L, Option<L>) {
        (s_max, Some(o_max()))
    }

    fn solid_travel_m(_c: &Coupling<f64>) -> f64 {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use crate::study::{gear_fit, parse_study, setup};
    use std::path::Path;

    /// Two cars on the toy spring are two masses on a spring: the largest closing is
    /// `v sqrt(μ/k)` (μ the reduced mass), and momentum is kept (the kernel knew nothing of it).
    #[test]
    fn a_kind_added_by_the_list_alone_is_two_masses_on_a_spring() {
        let gear = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/data/mt2_draft_gear.csv");
        let text = format!(
            "[striking_car]\nmass_t = 60.0\nspeed_kmh = 7.2\n[struck_car]\nmass_t = 40.0\n\
             [coupler]\nkind = \"toy_linear\"\ntoy_stiffness_kn_per_mm = 20.0\n\
             [draft_gear]\ncurves = \"{gear}\"\n[solver]\nmethod = \"rk4\"\nstep_s = 1e-5\nt_end_s = 0.3\n"
        );
        let st = parse_study(&text, "toy.toml", Path::new("."), &[]).expect("a study with the toy kind");
        assert!(st.params().iter().any(|p| p.name == "coupler.toy_stiffness_kn_per_mm"), "listed as a parameter");
        let s = setup(&st, &gear_fit(&st).unwrap());
        let out = crate::kernel::simulate(&s);
        let mu = 60e3 * 40e3 / 100e3;
        let expected = 2.0 * (mu / 2e7_f64).sqrt();
        assert!((out.max_gear_travel_m - expected).abs() <= 1e-6 * expected, "{} vs {expected}", out.max_gear_travel_m);
        assert!(out.energy_residual_j.abs() <= 1e-6 * out.initial_energy_j, "{out:?}");
    }
}
