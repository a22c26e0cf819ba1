//! The sensitivity estimators against analytic answers: the Ishigami function's Sobol' indices, a
//! linear model where SRC² equals S1, an input without effect, bootstrap intervals that narrow
//! with N, and reproducibility of the seeded bootstrap.

use railimpact::sampling::saltelli::saltelli_uniforms;
use railimpact::stats::regression::regression;
use railimpact::stats::sobol::{sobol_indices, SobolIndex};
use std::f64::consts::PI;

/// Runs `f` on a Saltelli design of `n` blocks over `d` uniform inputs mapped by `map`.
fn indices(n: usize, d: usize, seed: u64, map: impl Fn(f64) -> f64, f: impl Fn(&[f64]) -> f64) -> Vec<SobolIndex> {
    let rows = saltelli_uniforms(seed, n, d);
    let y: Vec<f64> = rows.iter().map(|u| f(&u.iter().map(|&v| map(v)).collect::<Vec<_>>())).collect();
    let at = |k: usize| (0..n).map(|j| y[j * (d + 2) + k]).collect::<Vec<f64>>();
    let fab: Vec<Vec<f64>> = (0..d).map(|i| at(2 + i)).collect();
    sobol_indices(&at(0), &at(1), &fab, 200, 0.95, seed + 1).expect("varies")
}

fn ishigami(x: &[f64]) -> f64 {
    let (a, b) = (7.0, 0.1);
    x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
}

#[test]
fn ishigami_indices_match_the_analytic_values() {
    // a = 7, b = 0.1, x_i ~ U(−π, π): S1 = 0.314, 0.442, 0.000; ST = 0.558, 0.442, 0.244.
    // At N = 65536 blocks (327 680 runs) the estimators' standard errors are about 0.006 (seen
    // over seeds: at N = 16384 they are 0.012 and one seed in four misses by 0.03); tolerance
    // 0.025, about 4 standard errors, and the analytic value inside the 95 % bootstrap interval.
    let s = indices(65536, 3, 1, |u| -PI + 2.0 * PI * u, ishigami);
    let (s1, st) = ([0.3139, 0.4424, 0.0], [0.5576, 0.4424, 0.2437]);
    for i in 0..3 {
        assert!((s[i].s1 - s1[i]).abs() < 0.025, "S1[{i}] = {} vs {}", s[i].s1, s1[i]);
        assert!((s[i].st - st[i]).abs() < 0.025, "ST[{i}] = {} vs {}", s[i].st, st[i]);
        assert!(s[i].s1_low <= s1[i] + 0.005 && s1[i] - 0.005 <= s[i].s1_high, "S1[{i}] interval {:?}", s[i]);
        assert!(s[i].st_low <= st[i] + 0.005 && st[i] - 0.005 <= s[i].st_high, "ST[{i}] interval {:?}", s[i]);
    }
}

#[test]
#[allow(clippy::needless_range_loop)]
fn linear_model_src_squared_equals_s1_and_a_null_input_has_no_index() {
    // y = 3 x0 + 1 x1 + 0 x2, x_i ~ U(0, 1): S1 = 9/10, 1/10, 0 = SRC².
    let n = 8192;
    let f = |x: &[f64]| 3.0 * x[0] + x[1] + 0.0 * x[2];
    let s = indices(n, 3, 5, |u| u, f);
    let rows = saltelli_uniforms(5, n, 3);
    let ab: Vec<&Vec<f64>> = rows.iter().enumerate().filter(|(r, _)| r % 5 < 2).map(|(_, u)| u).collect();
    let x: Vec<Vec<f64>> = (0..3).map(|i| ab.iter().map(|u| u[i]).collect()).collect();
    let y: Vec<f64> = ab.iter().map(|u| f(u)).collect();
    let reg = regression(&x, &y).unwrap();
    assert!((reg.r2 - 1.0).abs() < 1e-12, "R² {}", reg.r2);
    for i in 0..3 {
        let src2 = reg.src[i] * reg.src[i];
        assert!((src2 - s[i].s1).abs() < 0.02, "input {i}: SRC² {src2} vs S1 {}", s[i].s1);
    }
    assert!((reg.src[0].powi(2) - 0.9).abs() < 0.01 && (reg.src[1].powi(2) - 0.1).abs() < 0.01);
    assert!(reg.src[2].abs() < 0.02 && reg.srrc[2].abs() < 0.02);
    assert!(s[2].s1.abs() < 0.02 && s[2].st.abs() < 1e-12, "null input: {:?}", s[2]);
}

#[test]
fn bootstrap_intervals_narrow_as_n_grows_and_repeat_with_the_seed() {
    let width = |n: usize| {
        let s = indices(n, 3, 9, |u| -PI + 2.0 * PI * u, ishigami);
        s.iter().map(|x| x.st_high - x.st_low + x.s1_high - x.s1_low).sum::<f64>()
    };
    let (w_small, w_large) = (width(512), width(8192));
    // Widths scale like N^-1/2: 16 times the runs, about a quarter of the width.
    assert!(w_large < 0.5 * w_small, "widths {w_small} -> {w_large}");
    let a = indices(1024, 3, 4, |u| u, |x| x[0] * x[1] + x[2]);
    let b = indices(1024, 3, 4, |u| u, |x| x[0] * x[1] + x[2]);
    assert_eq!(a, b);
}

#[test]
fn a_constant_output_has_no_indices() {
    let n = 64;
    let z = vec![1.5; n];
    assert!(sobol_indices(&z, &z, std::slice::from_ref(&z), 10, 0.95, 1).is_none());
    assert!(regression(&[vec![0.0, 1.0, 2.0]], &[2.0, 2.0, 2.0]).is_none());
}

/// Issue 27: an output that moves in one block of 50 has zero variance in about a third of the
/// bootstrap resamples (those that miss the block); the others cannot bound the interval, which
/// is then NaN ("no estimate"), never the percentiles of the resamples that happened to hold it.
#[test]
fn an_interval_the_bootstrap_cannot_bound_is_no_estimate() {
    let n = 50;
    let fa = vec![0.0; n];
    let mut fb = vec![0.0; n];
    fb[7] = 1.0;
    let fab = vec![fa.clone(), fb.clone()];
    let s = sobol_indices(&fa, &fb, &fab, 1000, 0.95, 11).expect("the output varies");
    for ix in &s {
        assert!(ix.s1.is_finite() && ix.st.is_finite(), "{ix:?}");
        for end in [ix.s1_low, ix.s1_high, ix.st_low, ix.st_high] {
            assert!(end.is_nan(), "an interval from a bootstrap that mostly missed the block: {ix:?}");
        }
    }
    // With the block in every resample's reach (it moves in 40 of the 50 blocks) the intervals stand.
    let fb: Vec<f64> = (0..n).map(|j| (j % 5 != 0) as u8 as f64 * j as f64).collect();
    let fab = vec![fb.clone(), fa.clone()];
    let s = sobol_indices(&fa, &fb, &fab, 1000, 0.95, 11).unwrap();
    assert!(s.iter().all(|ix| ix.s1_low.is_finite() && ix.st_high.is_finite()), "{s:?}");
}

/// Issue 27's audit: the share of bootstrap resamples in which one input's total index exceeds
/// another's tells a lead from a tie: `y = 3 x1 + x2` puts x1 ahead in every resample, `y = x1 + x2`
/// (equal indices) in neither nearly all nor nearly none.
#[test]
fn the_bootstrap_tells_a_lead_from_a_tie() {
    use railimpact::stats::sobol::sobol_with_replicates;
    let (n, d) = (2000, 2);
    let rows = saltelli_uniforms(5, n, d);
    let share = |f: &dyn Fn(&[f64]) -> f64| {
        let y: Vec<f64> = rows.iter().map(|u| f(u)).collect();
        let at = |k: usize| (0..n).map(|j| y[j * (d + 2) + k]).collect::<Vec<f64>>();
        let fab: Vec<Vec<f64>> = (0..d).map(|i| at(2 + i)).collect();
        sobol_with_replicates(&at(0), &at(1), &fab, 500, 0.95, 3).unwrap().1.st_ahead_share(0, 1)
    };
    assert_eq!(share(&|x| 3.0 * x[0] + x[1]), 1.0);
    let tie = share(&|x| x[0] + x[1]);
    assert!(tie > 0.025 && tie < 0.975, "share {tie}");
}
