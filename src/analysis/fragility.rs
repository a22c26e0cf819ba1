//! Fitted fragility functions of a Monte Carlo run: for every quantity and threshold, the lognormal
//! P(quantity > threshold | impact speed v) = Φ(ln(v/θ)/β) fitted by maximum likelihood to the 0/1
//! outcomes of every case (Baker 2015, Earthquake Spectra 31(1); [`crate::stats::fragility_fit`]).
//!
//! In: the quantities and thresholds of a run and its case table (`impact_speed_kmh`, the outputs,
//! `status`). Cases whose status is not `ok` are left out of the fit, as from the probabilities. Out:
//! one [`FitRow`] per identifiable (quantity, threshold), the `fragility_fit.parquet` table, and
//! for every left-out pair the reason (no exceedances, all of them, outcomes separated by speed).
//! The fits are independent of each other and run in parallel; each is deterministic, so the rows
//! do not depend on the thread count.

use super::pipeline::ok_rows;
use crate::io::{Column, Table};
use crate::stats::fragility_fit::{fit_fragility, FragilityFit};
use rayon::prelude::*;

/// One fitted fragility.
#[derive(Debug, Clone, PartialEq)]
pub struct FitRow {
    pub quantity: String,
    pub threshold: f64,
    pub fit: FragilityFit,
}

/// A (quantity, threshold) whose fragility is not identifiable, with the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Unfitted {
    pub quantity: String,
    pub threshold: f64,
    pub reason: String,
}

/// Fits every `(quantity, thresholds)` pair to the ok cases of `cases` at confidence `level`.
pub fn fit_all(quantities: &[(String, Vec<f64>)], cases: &Table, level: f64) -> (Vec<FitRow>, Vec<Unfitted>) {
    let ok = ok_rows(cases);
    let speeds = cases.f64_column("impact_speed_kmh").unwrap_or_default();
    let pairs: Vec<(&String, f64, Vec<f64>)> = quantities
        .iter()
        .flat_map(|(q, th)| {
            let values = cases.f64_column(q).unwrap_or_default();
            th.iter().map(move |&t| (q, t, values.clone())).collect::<Vec<_>>()
        })
        .collect();
    let results: Vec<_> = pairs
        .par_iter()
        .map(|(q, t, values)| {
            let (v, y): (Vec<f64>, Vec<bool>) =
                speeds.iter().zip(values).zip(&ok).filter(|(_, o)| **o).map(|((s, x), _)| (*s, *x > *t)).unzip();
            (q.to_string(), *t, fit_fragility(&v, &y, level))
        })
        .collect();
    let (mut fits, mut left_out) = (Vec::new(), Vec::new());
    for (quantity, threshold, r) in results {
        match r {
            Ok(fit) => fits.push(FitRow { quantity, threshold, fit }),
            Err(e) => left_out.push(Unfitted { quantity, threshold, reason: e.to_string() }),
        }
    }
    (fits, left_out)
}

/// `fragility_fit.parquet`'s table.
pub fn fit_table(rows: &[FitRow]) -> Table {
    let mut t = Table::default();
    let col = |f: fn(&FragilityFit) -> f64| Column::F64(rows.iter().map(|r| f(&r.fit)).collect());
    t.push("quantity", Column::Str(rows.iter().map(|r| r.quantity.clone()).collect()));
    t.push("threshold", Column::F64(rows.iter().map(|r| r.threshold).collect()));
    t.push("median_kmh", col(|f| f.median_kmh));
    t.push("beta", col(|f| f.beta));
    t.push("median_low", col(|f| f.median_low_kmh));
    t.push("median_high", col(|f| f.median_high_kmh));
    t.push("beta_low", col(|f| f.beta_low));
    t.push("beta_high", col(|f| f.beta_high));
    t.push("n", Column::U64(rows.iter().map(|r| r.fit.n as u64).collect()));
    t.push("n_exceed", Column::U64(rows.iter().map(|r| r.fit.n_exceed as u64).collect()));
    t
}

/// The fitted curve P(v) = Φ(ln(v/θ)/β) and its band at speed `v_kmh`: the band is the envelope of
/// the curves over the rectangle of the two profile intervals, reached at its corners since P is
/// monotone in θ and in β at every v (conservative: the rectangle holds the joint region).
pub fn curve_with_band(fit: &FragilityFit, v_kmh: f64) -> (f64, f64, f64) {
    use statrs::distribution::{ContinuousCDF, Normal};
    let phi = Normal::standard();
    let at = |theta: f64, beta: f64| {
        let (theta, beta) = (theta.clamp(1e-300, 1e300), beta.clamp(1e-12, 1e12));
        phi.cdf((v_kmh / theta).ln() / beta)
    };
    let p = at(fit.median_kmh, fit.beta);
    let corners = [
        at(fit.median_low_kmh, fit.beta_low),
        at(fit.median_low_kmh, fit.beta_high),
        at(fit.median_high_kmh, fit.beta_low),
        at(fit.median_high_kmh, fit.beta_high),
    ];
    let lo = corners.iter().copied().fold(p, f64::min);
    let hi = corners.iter().copied().fold(p, f64::max);
    (p, lo, hi)
}
