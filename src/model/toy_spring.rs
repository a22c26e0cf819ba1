//! A toy element kind, registered only in the crate's unit tests (`#[cfg(test)]` in the
//! `elements!` list): a linear spring that restrains a lading one way, added by the steps of
//! `docs/architecture.md`'s "Adding an element kind" and nothing else, to prove that list
//! complete. Key: `k_n_per_m`. Force on the lading `f = k Δx`, stored energy `k Δx² / 2`.

use super::element::{Attach, Coeffs, Context, Element, Eval, Output, Partials, COEFFS};
use super::lane::Lane;
use super::param::{ParamSpec, Range};

/// The toy spring.
pub struct ToySpring;

impl Element for ToySpring {
    const KIND: &'static str = "toy_spring";
    const ATTACH: Attach = Attach::Directed;
    const PARAMS: &'static [ParamSpec] = &[ParamSpec::required("k_n_per_m", "N/m", 1.0, Range::POSITIVE)];

    fn coefficients(si: &[f64], _: &Context) -> [f64; COEFFS] {
        let mut c = [0.0; COEFFS];
        c[0] = si[0];
        c
    }

    #[inline(always)]
    fn eval<L: Lane>(c: &Coeffs<L>, dx: L, _dv: L) -> Eval<L> {
        let z = L::splat(0.0);
        Eval { force_n: c[0] * dx, elastic_n: c[0] * dx, friction_w: z, damping_w: z }
    }

    #[inline(always)]
    fn energy<L: Lane>(c: &Coeffs<L>, dx: L) -> L {
        L::splat(0.5) * c[0] * dx * dx
    }

    #[inline(always)]
    fn partials<L: Lane>(c: &Coeffs<L>, _dx: L, _dv: L) -> Partials<L> {
        Partials { stiffness_n_per_m: c[0], damping_n_s_per_m: L::splat(0.0) }
    }

    fn outputs(_si: &[f64]) -> &'static [Output] {
        &[Output::PeakForce]
    }
}

#[cfg(test)]
mod tests {
    use crate::study::{gear_fit, parse_study, setup};
    use std::path::Path;

    /// A frictionless lading on the struck car held by the toy spring alone: the struck car's
    /// impulse sets it swinging, and its peak force follows from the largest stretch; the
    /// energy balance closes (the kernel knew nothing of the kind).
    #[test]
    fn a_kind_added_by_the_list_alone_runs_end_to_end() {
        let gear = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/data/mt2_draft_gear.csv");
        let text = format!(
            "[striking_car]\nmass_t = 80.0\nspeed_kmh = 6.0\n[struck_car]\nmass_t = 20.0\n\
             [lading.box]\nmass_t = 10.0\non = \"struck_car\"\nmu = 0.0\n\
             [securement.toy]\nkind = \"toy_spring\"\nbetween = [\"struck_car\", \"box\"]\nrestrains = \"towards_impact\"\nk_n_per_m = 2.0e6\n\
             [draft_gear]\ncurves = \"{gear}\"\n[solver]\nmethod = \"rk4\"\nt_end_s = 0.5\n"
        );
        let st = parse_study(&text, "toy.toml", Path::new("."), &[]).expect("a study with the toy kind");
        assert!(st.params().iter().any(|p| p.name == "securement.toy.k_n_per_m"), "listed as a parameter");
        let s = setup(&st, &gear_fit(&st).unwrap());
        let out = crate::kernel::simulate(&s);
        let cols = out.numeric_columns(&s.topology);
        let peak = cols.iter().find(|(n, _)| n == "peak_force_toy_n").expect("its output column").1;
        let slip = cols.iter().find(|(n, _)| n == "slip_lading_1_m").expect("slip").1;
        assert!(peak > 0.0 && (peak - 2.0e6 * slip).abs() <= 1e-6 * peak, "peak {peak} vs k x {}", 2.0e6 * slip);
        assert!(out.energy_residual_j.abs() <= 1e-3 * out.initial_energy_j, "{out:?}");
    }
}
