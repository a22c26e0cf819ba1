//! Tests of the fragility fit on data whose answer is known: synthetic cases drawn from a known
//! lognormal fragility, a two-speed design where the MLE is closed-form, brute-force checks of the
//! maximum and of the profile ends, and data that cannot identify a fragility.

use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, Normal as NormalDistr, Uniform};

const THETA_KMH: f64 = 9.0;
const BETA: f64 = 0.3;

/// n cases: 80 % of speeds from N(6, 1.5²) km/h truncated to [1, 15], 20 % uniform on [3, 14] km/h;
/// outcome drawn from Φ(ln(v/θ)/β) with the given θ, β.
fn synthetic(n: usize, seed: u64, theta_kmh: f64, beta: f64) -> (Vec<f64>, Vec<bool>) {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let (speed, spread, u01) =
        (NormalDistr::new(6.0, 1.5).unwrap(), Uniform::new(3.0, 14.0).unwrap(), Uniform::new(0.0, 1.0).unwrap());
    let std = Normal::standard();
    (0..n)
        .map(|_| {
            let v = if u01.sample(&mut rng) < 0.2 {
                spread.sample(&mut rng)
            } else {
                loop {
                    let v: f64 = speed.sample(&mut rng);
                    if (1.0..=15.0).contains(&v) {
                        break v;
                    }
                }
            };
            (v, u01.sample(&mut rng) < std.cdf((v / theta_kmh).ln() / beta))
        })
        .unzip()
}

fn log_lik(v: &[f64], y: &[bool], theta_kmh: f64, beta: f64) -> f64 {
    v.iter().zip(y).map(|(&v, &e)| tails((v / theta_kmh).ln() / beta)[if e { 0 } else { 1 }]).sum()
}

/// max over β of ℓ(θ, β) by golden-section search in ln β ∈ [ln 0.005, ln 50] (independent of the fit).
fn brute_profile_theta(v: &[f64], y: &[bool], theta_kmh: f64) -> f64 {
    let f = |t: f64| log_lik(v, y, theta_kmh, t.exp());
    let (mut a, mut b) = (0.005f64.ln(), 50f64.ln());
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if f(c) > f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    f(0.5 * (a + b))
}

#[test]
fn recovers_theta_and_beta_within_its_intervals() {
    let (v, y) = synthetic(500, 1, THETA_KMH, BETA);
    let fit = fit_fragility(&v, &y, 0.95).unwrap();
    eprintln!(
        "n=500: θ={:.3} km/h [{:.3}, {:.3}], β={:.3} [{:.3}, {:.3}], {} exceedances",
        fit.median_kmh, fit.median_low_kmh, fit.median_high_kmh, fit.beta, fit.beta_low, fit.beta_high, fit.n_exceed
    );
    assert!(fit.median_low_kmh < THETA_KMH && THETA_KMH < fit.median_high_kmh);
    assert!(fit.beta_low < BETA && BETA < fit.beta_high);
    assert!(fit.median_low_kmh < fit.median_kmh && fit.median_kmh < fit.median_high_kmh);
    assert!(fit.beta_low < fit.beta && fit.beta < fit.beta_high);
    assert!((fit.median_kmh - THETA_KMH).abs() < 1.0 && (fit.beta - BETA).abs() < 0.15);
    assert_eq!((fit.n, fit.n_exceed), (500, y.iter().filter(|&&e| e).count()));
    assert!((fit.log_likelihood - log_lik(&v, &y, fit.median_kmh, fit.beta)).abs() < 1e-9);

    let (v, y) = synthetic(20_000, 2, THETA_KMH, BETA);
    let big = fit_fragility(&v, &y, 0.95).unwrap();
    let (w_theta, w_beta) = (fit.median_high_kmh - fit.median_low_kmh, fit.beta_high - fit.beta_low);
    let (w_theta_big, w_beta_big) = (big.median_high_kmh - big.median_low_kmh, big.beta_high - big.beta_low);
    eprintln!(
        "n=20000: θ={:.4} [{:.4}, {:.4}], β={:.4} [{:.4}, {:.4}]; width ratios θ {:.1}, β {:.1} (√40 = 6.3)",
        big.median_kmh,
        big.median_low_kmh,
        big.median_high_kmh,
        big.beta,
        big.beta_low,
        big.beta_high,
        w_theta / w_theta_big,
        w_beta / w_beta_big
    );
    assert!(big.median_low_kmh < THETA_KMH && THETA_KMH < big.median_high_kmh);
    assert!(big.beta_low < BETA && BETA < big.beta_high);
    assert!(w_theta / w_theta_big > 4.0 && w_beta / w_beta_big > 4.0, "intervals must narrow like 1/√n");
}

/// Over 200 synthetic data sets of 300 cases the 95 % profile intervals cover θ and β 180–199 times
/// (binomial(200, 0.95) has mean 190 and standard deviation 3.1).
#[test]
fn profile_intervals_have_nominal_coverage() {
    let (mut cover_theta, mut cover_beta, mut fitted) = (0, 0, 0);
    for seed in 0..200 {
        let (v, y) = synthetic(300, 100 + seed, THETA_KMH, BETA);
        let Ok(fit) = fit_fragility(&v, &y, 0.95) else { continue };
        fitted += 1;
        cover_theta += usize::from(fit.median_low_kmh <= THETA_KMH && THETA_KMH <= fit.median_high_kmh);
        cover_beta += usize::from(fit.beta_low <= BETA && BETA <= fit.beta_high);
    }
    eprintln!("coverage over {fitted} fits: θ {cover_theta}, β {cover_beta}");
    assert_eq!(fitted, 200);
    assert!((180..200).contains(&cover_theta) && (180..200).contains(&cover_beta));
}

/// Two speeds only: the probit model is saturated, so the MLE reproduces both observed fractions:
/// Φ(ln(5/θ)/β) = 10/50 and Φ(ln(10/θ)/β) = 35/50.
#[test]
fn two_speed_design_has_the_closed_form_mle() {
    let v: Vec<f64> = (0..100).map(|i| if i < 50 { 5.0 } else { 10.0 }).collect();
    let y: Vec<bool> = (0..100).map(|i| if i < 50 { i < 10 } else { i < 85 }).collect();
    let fit = fit_fragility(&v, &y, 0.9).unwrap();
    let std = Normal::standard();
    let (z1, z2) = (std.inverse_cdf(0.2), std.inverse_cdf(0.7));
    let beta = 2f64.ln() / (z2 - z1);
    let theta = (5f64.ln() - beta * z1).exp();
    eprintln!("two speeds: θ={:.10} (exact {theta:.10}), β={:.10} (exact {beta:.10})", fit.median_kmh, fit.beta);
    assert!((fit.median_kmh - theta).abs() < 1e-8 && (fit.beta - beta).abs() < 1e-8);
}

/// The fit is the maximum (no grid point is higher) and each profile end of θ satisfies
/// 2(ℓ̂ − ℓ_p) = χ²₁(0.95) when ℓ_p is recomputed by an independent golden-section search.
#[test]
fn maximum_and_profile_ends_check_by_brute_force() {
    let (v, y) = synthetic(400, 5, THETA_KMH, BETA);
    let fit = fit_fragility(&v, &y, 0.95).unwrap();
    for i in -20..=20 {
        for j in -20..=20 {
            let theta = fit.median_kmh * (0.01 * i as f64).exp();
            let beta = fit.beta * (0.02 * j as f64).exp();
            assert!(log_lik(&v, &y, theta, beta) <= fit.log_likelihood + 1e-9);
        }
    }
    let q = ChiSquared::new(1.0).unwrap().inverse_cdf(0.95);
    assert!((q - Normal::standard().inverse_cdf(0.975).powi(2)).abs() < 1e-8);
    for theta in [fit.median_low_kmh, fit.median_high_kmh] {
        let dev = 2.0 * (fit.log_likelihood - brute_profile_theta(&v, &y, theta));
        eprintln!("θ end {theta:.4} km/h: deviance {dev:.6} (χ² {q:.6})");
        assert!((dev - q).abs() < 1e-5);
    }
    for beta in [fit.beta_low, fit.beta_high] {
        let f = |t: f64| log_lik(&v, &y, t.exp(), beta);
        let (mut a, mut b) = (fit.median_kmh.ln() - 2.0, fit.median_kmh.ln() + 2.0);
        for _ in 0..200 {
            let (c, d) = (b - 0.618 * (b - a), a + 0.618 * (b - a));
            if f(c) > f(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let dev = 2.0 * (fit.log_likelihood - f(0.5 * (a + b)));
        eprintln!("β end {beta:.4}: deviance {dev:.6}");
        assert!((dev - q).abs() < 1e-5);
    }
}

/// Few cases with a weak speed effect: "no speed effect" (β → ∞) is inside the interval, so β is
/// unbounded above; θ → ∞ tends to the no-effect likelihood (3/8 < ½ exceed) and θ → 0 to n ln ½, both
/// within χ²₁(0.95)/2 of the maximum, so θ is unbounded on both sides.
#[test]
fn weak_data_give_unbounded_ends() {
    let v = [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0];
    let y = [false, true, false, false, true, false, true, false];
    let fit = fit_fragility(&v, &y, 0.95).unwrap();
    let p = 3.0 / 8.0;
    let lr = 2.0 * (fit.log_likelihood - (3.0 * f64::ln(p) + 5.0 * f64::ln(1.0 - p)));
    eprintln!(
        "weak: θ={:.2} [{}, {}], β={:.2} [{}, {}], LR={lr:.3}",
        fit.median_kmh, fit.median_low_kmh, fit.median_high_kmh, fit.beta, fit.beta_low, fit.beta_high
    );
    let lr_half = 2.0 * (fit.log_likelihood - 8.0 * 0.5f64.ln());
    assert!(lr < 3.84 && lr_half < 3.84, "LR to no effect {lr}, to P = ½ {lr_half}");
    assert!(fit.beta_high == f64::INFINITY && fit.median_high_kmh == f64::INFINITY && fit.median_low_kmh == 0.0);
    assert!(fit.beta_low > 0.0 && fit.beta_low < fit.beta);
    // more cases with the same pattern bound θ from below: P = ½ everywhere no longer fits
    let v8: Vec<f64> = (0..8).flat_map(|_| v).collect();
    let y8: Vec<bool> = (0..8).flat_map(|_| y).collect();
    let fit8 = fit_fragility(&v8, &y8, 0.95).unwrap();
    eprintln!(
        "weak ×8: θ [{}, {}], β [{}, {}]",
        fit8.median_low_kmh, fit8.median_high_kmh, fit8.beta_low, fit8.beta_high
    );
    assert!(fit8.median_low_kmh > 0.0 && fit8.median_low_kmh < fit8.median_kmh);
}

/// A sharp fragility (β = 0.02) over speeds far into both tails keeps ℓ finite (no ln 0).
#[test]
fn far_tails_stay_finite() {
    let (v, y) = synthetic(3000, 9, 6.0, 0.02);
    let fit = fit_fragility(&v, &y, 0.95).unwrap();
    eprintln!("sharp: θ={:.4} β={:.4} ℓ={:.3}", fit.median_kmh, fit.beta, fit.log_likelihood);
    assert!(fit.log_likelihood.is_finite() && (fit.median_kmh - 6.0).abs() < 0.05 && fit.beta < 0.05);
    assert!((tails(-40.0)[0] - (-804.608_442_013_754_4)).abs() < 1e-6 && tails(40.0)[1] == tails(-40.0)[0]);
    assert!((hazard(-36.0) - 36.027_735_1).abs() < 1e-4 && tails(40.0)[0] == 0.0);
}

#[test]
fn unidentifiable_data_are_reported() {
    let v = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
    let fit = |v: &[f64], y: &[bool]| fit_fragility(v, y, 0.95).unwrap_err();
    let none = fit(&v, &[false; 6]);
    assert_eq!(none, Unidentifiable::NoExceedance { n: 6 });
    assert!(none.to_string().starts_with("no exceedances in 6 cases"));
    assert_eq!(fit(&v, &[true; 6]), Unidentifiable::AllExceed { n: 6 });
    assert!(fit(&v, &[true; 6]).to_string().contains("all 6 cases exceed"));
    let sep = fit(&v, &[false, false, false, true, true, true]);
    assert_eq!(sep, Unidentifiable::Separated { max_not_exceeded_kmh: 5.0, min_exceeded_kmh: 6.0 });
    assert!(sep.to_string().contains("perfectly separated"));
    let tied = fit(&[3.0, 4.0, 5.0, 5.0, 6.0, 7.0], &[false, false, false, true, true, true]);
    assert!(matches!(tied, Unidentifiable::Separated { .. }), "quasi-complete separation at 5 km/h");
    assert_eq!(fit(&v, &[true, true, false, false, false, false]), Unidentifiable::Decreasing);
    assert_eq!(fit(&v, &[true, false, true, false, false, false]), Unidentifiable::Decreasing);
    assert_eq!(fit(&v[..4], &[false, true, false, true]), Unidentifiable::TooFewCases { n: 4, min: MIN_CASES });
    assert_eq!(
        fit(&[5.0; 6], &[false, true, false, true, false, false]),
        Unidentifiable::NoSpeedSpread { speed_kmh: 5.0 }
    );
    assert_eq!(fit(&v, &[true; 5]), Unidentifiable::LengthMismatch { speeds: 6, outcomes: 5 });
    for bad in [0.0, -1.0, f64::INFINITY] {
        assert_eq!(fit(&[5.0, bad], &[true, false]), Unidentifiable::InvalidSpeed { index: 1, speed_kmh: bad });
    }
    assert!(matches!(fit(&[5.0, f64::NAN], &[true, false]), Unidentifiable::InvalidSpeed { index: 1, .. }));
    let y = [false, true, false, true, true, false];
    assert!(matches!(fit_fragility(&v, &y, 1.0).unwrap_err(), Unidentifiable::InvalidLevel { .. }));
    assert!(fit_fragility(&v, &y, 0.95).is_ok());
}

#[test]
fn grouped_counts_give_the_per_case_fit() {
    // Speeds rounded to 0.01 km/h: the fit on counts per speed is the fit on the cases (up to the
    // order of the sums), and rounding the speeds moves θ and β far less than their intervals.
    let (v, y) = synthetic(2000, 7, THETA_KMH, BETA);
    let rounded: Vec<f64> = v.iter().map(|s| (s / 0.01).floor() * 0.01 + 0.005).collect();
    let mut groups: Vec<SpeedGroup> = Vec::new();
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| rounded[a].total_cmp(&rounded[b]));
    for i in order {
        match groups.last_mut() {
            Some(g) if g.speed_kmh == rounded[i] => {
                g.exceeded += y[i] as u64;
                g.not_exceeded += !y[i] as u64;
            }
            _ => groups.push(SpeedGroup { speed_kmh: rounded[i], exceeded: y[i] as u64, not_exceeded: !y[i] as u64 }),
        }
    }
    assert!(groups.len() < v.len(), "some speeds share a bin");
    let per_case = fit_fragility(&rounded, &y, 0.95).unwrap();
    let grouped = fit_grouped(&groups, 0.95).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
    assert!(close(per_case.median_kmh, grouped.median_kmh) && close(per_case.beta, grouped.beta));
    assert!(close(per_case.median_low_kmh, grouped.median_low_kmh) && close(per_case.beta_high, grouped.beta_high));
    assert_eq!((grouped.n, grouped.n_exceed), (per_case.n, per_case.n_exceed));
    let exact = fit_fragility(&v, &y, 0.95).unwrap();
    assert!((exact.median_kmh - grouped.median_kmh).abs() < 0.01 * (exact.median_high_kmh - exact.median_low_kmh));
    assert!((exact.beta - grouped.beta).abs() < 0.01 * (exact.beta_high - exact.beta_low));
    // One case per group is the per-case fit bit for bit.
    let singles: Vec<SpeedGroup> = v
        .iter()
        .zip(&y)
        .map(|(&s, &e)| SpeedGroup { speed_kmh: s, exceeded: e as u64, not_exceeded: !e as u64 })
        .collect();
    assert_eq!(fit_grouped(&singles, 0.95).unwrap(), exact);
    // Empty groups change nothing.
    let mut padded = singles.clone();
    padded.insert(3, SpeedGroup { speed_kmh: 1.0, exceeded: 0, not_exceeded: 0 });
    assert_eq!(fit_grouped(&padded, 0.95).unwrap(), exact);
}
