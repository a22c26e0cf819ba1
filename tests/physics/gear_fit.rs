//! The fitted draft-gear interpolant against its tabulated loops: the 2 % bound, monotonicity in
//! travel at every speed, continuity past the tested travel, and behaviour outside the tested
//! speeds. Run on the shipped MT-2 reconstruction and on a synthetic family of a different shape.

use railimpact::fit::loops::Branch;
use railimpact::fit::{GearFit, GearLoops};
use railimpact::model::gear::gear_force;
use railimpact::study::curves::{parse_curves, read_curves, KMH};
use std::path::Path;

fn mt2() -> GearLoops {
    read_curves(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/data/mt2_draft_gear.csv")).expect("curves")
}

/// Loops of another shape: preload 50 kN, loading `F = 50 + 900 ξ^1.5 + 200 ξ^6` kN scaled with
/// speed, unloading `0.25 F_m ξ^3`, at 4, 5.5, 7 and 9 km/h.
fn synthetic() -> GearLoops {
    let mut csv = String::from("impact_speed_kmh,branch,travel_mm,force_kn\n");
    for (v, xm, scale) in [(4.0, 25.0, 0.8), (5.5, 40.0, 1.0), (7.0, 55.0, 1.25), (9.0, 80.0, 1.7)] {
        let fm: f64 = scale * 1150.0;
        for i in 0..=15 {
            let xi = i as f64 / 15.0;
            let f = if i == 0 { 0.0 } else { scale * (50.0 + 900.0 * xi.powf(1.5) + 200.0 * xi.powi(6)) };
            csv.push_str(&format!("{v},load,{},{f}\n", xi * xm));
        }
        for i in 0..=15 {
            let xi = i as f64 / 15.0;
            csv.push_str(&format!("{v},unload,{},{}\n", xi * xm, 0.25 * fm * xi.powi(3)));
        }
    }
    parse_curves(&csv, "synthetic.csv").expect("synthetic curves")
}

fn check_reproduces_table(loops: &GearLoops) {
    let fit = GearFit::fit(loops, "test").expect("fit");
    assert_eq!(fit.residuals.len(), 2 * loops.loops.len());
    for r in &fit.residuals {
        assert!(
            r.max_relative() < 0.02,
            "{} km/h {}: {:.3} % of peak",
            r.impact_speed_m_s / KMH,
            r.branch,
            100.0 * r.max_relative()
        );
    }
    // Independently of the fit's own report: evaluate the law at each tabulated point.
    for lp in &loops.loops {
        let law = fit.law(lp.impact_speed_m_s, None, 1e9, 1e-3);
        for (pts, closing) in [(&lp.load, 1.0), (&lp.unload, -1.0)] {
            for &(x, f) in pts.iter() {
                let err = (gear_force(&law, x, closing) - f).abs();
                assert!(
                    err <= 0.02 * lp.peak_force_n(),
                    "{} km/h, {} mm: error {err} N",
                    lp.impact_speed_m_s / KMH,
                    x * 1e3
                );
            }
        }
    }
}

#[test]
fn fit_reproduces_every_tabulated_point_within_two_percent_of_peak() {
    check_reproduces_table(&mt2());
    check_reproduces_table(&synthetic());
}

fn check_monotone(loops: &GearLoops) {
    let fit = GearFit::fit(loops, "test").expect("fit");
    let (v0, v1) = (fit.speed_min_m_s, fit.speed_max_m_s);
    for s in 0..=40 {
        // From below the slowest to above the fastest tested speed.
        let v = v0 - 0.2 * (v1 - v0) + 1.4 * (v1 - v0) * s as f64 / 40.0;
        let law = fit.law(v, None, 1e9, 1e-3);
        let x_max = 1.2 * fit.largest_travel_m;
        let peak = loops.loops.iter().map(|l| l.peak_force_n()).fold(0.0, f64::max);
        for closing in [1.0, -1.0] {
            let mut last = 0.0;
            for i in 1..=2000 {
                let f = gear_force(&law, x_max * i as f64 / 2000.0, closing);
                assert!(f >= last - 1e-9 * peak, "{} km/h, closing {closing}: {f} after {last} at step {i}", v / KMH);
                last = f;
            }
        }
    }
}

#[test]
fn fitted_force_is_non_decreasing_in_travel_at_every_speed() {
    check_monotone(&mt2());
    check_monotone(&synthetic());
}

#[test]
fn outside_the_tested_speeds_the_nearest_loop_is_used() {
    let fit = GearFit::fit(&mt2(), "test").expect("fit");
    let law = |kmh: f64| fit.law(kmh * KMH, None, 1e9, 1e-3);
    assert_eq!(law(3.0), law(5.0));
    assert_eq!(law(4.99), law(5.0));
    assert_eq!(law(9.5), law(8.0));
    // Inside, the law does change with speed, continuously.
    assert_ne!(law(6.5), law(6.0));
    let (a, b) = (gear_force(&law(6.5), 0.04, 1.0), gear_force(&law(6.5 + 1e-6), 0.04, 1.0));
    assert!((a - b).abs() < 1e-3 * a);
}

#[test]
fn past_the_tested_travel_force_is_continuous_then_the_gear_goes_solid() {
    let loops = mt2();
    let fit = GearFit::fit(&loops, "test").expect("fit");
    let v = 5.0 * KMH;
    let law = fit.law(v, None, 1e9, 1e-3);
    let x_ref = fit.tested_travel_m(v);
    assert!((x_ref - 0.032).abs() < 1e-9, "5 km/h loop tested to 32 mm: {x_ref}");
    let (below, above) = (gear_force(&law, x_ref - 1e-9, 1.0), gear_force(&law, x_ref + 1e-9, 1.0));
    assert!((above - below).abs() < 1.0, "jump at the tested travel: {below} -> {above}");
    // Between the tested travel and the solid travel the slope is the loop's end slope …
    let slope = |x: f64| (gear_force(&law, x + 1e-6, 1.0) - gear_force(&law, x - 1e-6, 1.0)) / 2e-6;
    let end_slope = law.load_end_slope_n * law.inv_travel_ref_per_m;
    assert!((slope(0.05) - end_slope).abs() < 1e-6 * end_slope);
    // … and past the solid travel (largest tabulated travel, 76 mm) the solid stiffness adds.
    assert!((fit.largest_travel_m - 0.076).abs() < 1e-12);
    assert!((slope(0.08) - end_slope - 1e9).abs() < 1e-6 * 1e9);
    // The gap open means no force, whatever the speed.
    assert_eq!(gear_force(&law, 0.0, 1.0), 0.0);
    assert_eq!(gear_force(&law, -0.01, -1.0), 0.0);
}

#[test]
fn branch_choice_follows_the_sign_of_the_closing_speed() {
    // Seed eq. 3.2: loading for Δv > 0, unloading for Δv < 0 (outside the switching band).
    let loops = mt2();
    let fit = GearFit::fit(&loops, "test").expect("fit");
    let law = fit.law(6.0 * KMH, None, 1e9, 1e-3);
    let (load, unload) = (gear_force(&law, 0.03, 0.5), gear_force(&law, 0.03, -0.5));
    assert!(load > 2.0 * unload, "load {load} unload {unload}");
    let mid = gear_force(&law, 0.03, 0.0);
    assert!((mid - 0.5 * (load + unload)).abs() < 1e-6 * load, "blend at Δv = 0");
}

/// Loops generated from the energy-per-stroke law itself: one shape in normalised travel
/// (loading `50 + 900 ξ² + 300 ξ⁶` kN, unloading `250 ξ³` kN at 5 km/h), tested travel
/// `40 (V/5)^a` mm and forces times `(V/5)^(2 − a)`, with `a = 1.3`.
fn energy_family_loop(kmh: f64) -> (f64, Branch, Branch) {
    const A: f64 = 1.3;
    let (xm_mm, scale) = (40.0 * (kmh / 5.0).powf(A), (kmh / 5.0).powf(2.0 - A));
    let pts = |g: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=20).map(|i| i as f64 / 20.0).map(|xi| (xi * xm_mm, scale * g(xi))).collect()
    };
    let load = pts(&|xi| if xi == 0.0 { 0.0 } else { 50.0 + 900.0 * xi * xi + 300.0 * xi.powi(6) });
    (kmh, load, pts(&|xi| 250.0 * xi.powi(3)))
}

fn energy_family(speeds_kmh: &[f64]) -> GearLoops {
    let mut csv = String::from("impact_speed_kmh,branch,travel_mm,force_kn\n");
    for &v in speeds_kmh {
        let (_, load, unload) = energy_family_loop(v);
        for (branch, pts) in [("load", load), ("unload", unload)] {
            for (x, f) in pts {
                csv.push_str(&format!("{v},{branch},{x},{f}\n"));
            }
        }
    }
    parse_curves(&csv, "energy_family.csv").expect("energy family")
}

#[test]
fn energy_law_recovers_the_family_it_generated() {
    use railimpact::fit::{LawOptions, SpeedRule};
    let fit = GearFit::fit(&energy_family(&[4.0, 5.0, 6.0, 7.0]), "test").expect("fit");
    let sl = fit.speed_law.as_ref().expect("four loops: a speed law");
    assert!((sl.travel_exponent - 1.3).abs() < 1e-9, "a = {}", sl.travel_exponent);
    assert!(sl.travel_exponent_se < 1e-9, "exact power law: se {}", sl.travel_exponent_se);
    // The loading work is ∝ V² up to the trapezoid rule's error on 20 points.
    assert!((sl.work_exponent_fitted - 2.0).abs() < 1e-3, "n = {}", sl.work_exponent_fitted);
    let energy = LawOptions { rule: SpeedRule::Energy, ..LawOptions::SEED };
    // Far outside the tested speeds, above and below: the generated loop, to the fit's residual
    // at the nearest tested loop (the shape is a polynomial the fit holds; the force scale in
    // speed is not, so the tested loops carry a small residual).
    let worst = fit.worst_relative_residual();
    assert!(worst < 2e-3, "residual {worst}");
    for kmh in [2.0, 9.7, 12.9] {
        let law = fit.law_with(kmh * KMH, &energy, Some(1.0), 0.0, 1e-3);
        let nearest = fit.law(kmh * KMH, Some(1.0), 0.0, 1e-3);
        let (_, load, unload) = energy_family_loop(kmh);
        let peak = load.last().expect("points").1 * 1e3;
        for (pts, closing) in [(&load, 1.0), (&unload, -1.0)] {
            for &(x_mm, f_kn) in pts.iter().skip(1) {
                let (x, f) = (x_mm * 1e-3, f_kn * 1e3);
                let err = (gear_force(&law, x, closing) - f).abs();
                assert!(err <= 1.5 * worst * peak + 1e-6, "{kmh} km/h, {x_mm} mm: error {err} N of {peak}");
                if kmh > 9.0 && closing > 0.0 && x_mm > 20.0 {
                    // The nearest-loop rule misses it by far more (7 km/h's loop, unstretched).
                    assert!((gear_force(&nearest, x, closing) - f).abs() > 20.0 * err.max(1e-3 * peak));
                }
            }
        }
    }
    // Inside the tested speeds both rules give the same law: the fitted surface.
    for kmh in [4.0, 5.5, 7.0] {
        assert_eq!(fit.law_with(kmh * KMH, &energy, None, 1e9, 1e-3), fit.law(kmh * KMH, None, 1e9, 1e-3));
    }
}

#[test]
fn one_loop_is_a_speed_independent_gear() {
    use railimpact::fit::{LawOptions, SpeedRule};
    let fit = GearFit::fit(&energy_family(&[6.0]), "test").expect("fit");
    assert!(fit.speed_independent() && fit.speed_law.is_none());
    let energy = LawOptions { rule: SpeedRule::Energy, ..LawOptions::SEED };
    let at = fit.law(6.0 * KMH, None, 1e9, 1e-3);
    for kmh in [0.0, 1.0, 6.0, 12.9, 40.0] {
        assert!(!fit.extrapolated(kmh * KMH), "{kmh} km/h flagged");
        assert_eq!(fit.law(kmh * KMH, None, 1e9, 1e-3), at);
        assert_eq!(fit.law_with(kmh * KMH, &energy, None, 1e9, 1e-3), at);
    }
    // A multi-loop file does flag a case outside its loops, and not one at a tested speed.
    let fit = GearFit::fit(&mt2(), "test").expect("fit");
    assert!(fit.extrapolated(8.01 * KMH) && fit.extrapolated(4.99 * KMH));
    assert!(!fit.extrapolated(8.0 * KMH) && !fit.extrapolated(5.0 * KMH) && !fit.extrapolated(6.5 * KMH));
}

#[test]
fn force_scale_scales_every_force() {
    use railimpact::fit::LawOptions;
    let fit = GearFit::fit(&mt2(), "test").expect("fit");
    let scaled = LawOptions { force_scale: 1.25, ..LawOptions::SEED };
    for kmh in [3.0, 6.5, 12.9] {
        let (a, b) = (fit.law(kmh * KMH, None, 0.0, 1e-3), fit.law_with(kmh * KMH, &scaled, None, 0.0, 1e-3));
        for x in [0.001, 0.02, 0.05, 0.1] {
            for v in [1.0, -1.0, 0.0] {
                let (fa, fb) = (gear_force(&a, x, v), gear_force(&b, x, v));
                assert!((fb - 1.25 * fa).abs() <= 1e-12 * fb.abs().max(1.0), "{kmh} km/h {x} m {v}: {fa} {fb}");
            }
        }
    }
}

/// The surface a coupling picks its loop from while a case runs (`GearSurface::law_at`) gives the
/// law the impact coupling gets before the run (`GearFit::law_with`), up to rounding (the
/// monomial conversion is applied per speed basis function there, to the blended branch here),
/// inside and outside the tested speeds, by both speed rules, with a force scale: compared as
/// forces along both branches, to 1e-9 of the loop's peak.
#[test]
fn a_couplings_surface_gives_the_impact_couplings_law() {
    use railimpact::fit::{LawOptions, SpeedRule};
    for (loops, name) in [(mt2(), "MT-2"), (energy_family(&[4.0, 5.0, 6.0, 7.0]), "energy family")] {
        let fit = GearFit::fit(&loops, "test").expect("fit");
        for options in [
            LawOptions::SEED,
            LawOptions { rule: SpeedRule::Energy, ..LawOptions::SEED },
            LawOptions { rule: SpeedRule::Energy, force_scale: 0.8, travel_exponent: Some(1.1) },
        ] {
            let surface = fit.surface(&options);
            for kmh in [2.0, 4.0, 5.0, 5.7, 6.5, 7.0, 8.0, 9.3, 12.9] {
                let want = fit.law_with(kmh * KMH, &options, Some(0.09), 5e8, 1e-3);
                let got = surface.law_at(kmh * KMH, &want);
                let peak = gear_force(&want, 1.0 / want.inv_travel_ref_per_m, 1.0).abs();
                for i in 0..=40 {
                    let x = i as f64 / 40.0 * 1.2 / want.inv_travel_ref_per_m;
                    for v in [1.0, -1.0] {
                        let (a, b) = (gear_force(&want, x, v), gear_force(&got, x, v));
                        assert!((a - b).abs() <= 1e-9 * peak, "{name} {options:?} {kmh} km/h, {x} m, {v}: {a} vs {b}");
                    }
                }
            }
        }
    }
}

/// `gears` on a line given car by car (issue 29): each case of its leave-one-out and of the rail
/// impact test's speeds runs at its loop's speed, as the study set to that speed does, and not at
/// the study's own speed (6.4 km/h here): the faster impact takes more travel and force.
#[test]
fn gears_runs_a_line_given_car_by_car_at_the_loops_speeds() {
    use railimpact::analysis::gears::{leave_one_out, test_speed_impacts, Figures, TEST_SPEEDS_KMH};
    use railimpact::fit::SpeedRule;
    use railimpact::kernel::simulate;
    use railimpact::study::{gear_fit, load_study, setup, Study};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/rail_impact_test_flat_car.toml");
    // The MT-2 loops (5-8 km/h), so that a loop may be left out.
    let study = load_study(&path, &["draft_gear.curves=\"data/mt2_draft_gear.csv\"".into()]).expect("valid");
    assert_eq!(study.n_cars(), 3, "a line given car by car");
    let own_kmh = study.striking_speed_m_s() / KMH;
    // The study itself at `kmh`, with `loops`, `rule` and that speed's loop.
    let at = |s: &Study, loops: &GearLoops, rule: SpeedRule, kmh: f64| {
        let mut s = s.clone();
        s.draft_gear.loops = loops.clone();
        s.draft_gear.law.rule = rule;
        s.set_impact_speed_m_s(kmh * KMH);
        s.draft_gear.loop_speed_m_s = Some(kmh * KMH);
        let o = simulate(&setup(&s, &gear_fit(&s).expect("fit")));
        Figures { travel_m: o.max_gear_travel_m, force_n: o.peak_coupler_force_n, slip_m: o.slip_lading_m[0] }
    };
    let loops = study.draft_gear.loops.clone();
    let impacts = test_speed_impacts(&study, &[("mt2".into(), loops.clone())]).expect("runs");
    assert_eq!(impacts.len(), 2 * TEST_SPEEDS_KMH.len());
    for r in &impacts {
        assert_eq!(r.figures, at(&study, &loops, r.rule, r.speed_kmh), "{} km/h by {:?}", r.speed_kmh, r.rule);
        assert_ne!(r.figures, at(&study, &loops, r.rule, own_kmh), "{} km/h ran at the study's own speed", r.speed_kmh);
    }
    let (slow, fast) = (&impacts[0].figures, &impacts[impacts.len() - 1].figures);
    assert!(fast.travel_m > slow.travel_m && fast.force_n > slow.force_n, "12.9 km/h {fast:?} vs 9.7 km/h {slow:?}");
    let rows = leave_one_out(&study).expect("runs");
    assert_eq!(rows.len(), 2 * loops.loops.len());
    for r in &rows {
        assert_eq!(r.reference, at(&study, &loops, SpeedRule::Nearest, r.left_out_kmh), "{} km/h", r.left_out_kmh);
    }
    assert!(rows.windows(2).any(|w| w[0].reference != w[1].reference), "every loop's case ran at one speed");
}
