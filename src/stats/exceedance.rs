//! `P(output > threshold)` estimated from cases, with exact (Clopper–Pearson) binomial intervals.
//!
//! Cases whose status is not `ok` are never dropped silently: they are counted in `n_failed`,
//! and the probability is estimated over the `n − n_failed` cases that ran to completion (whose
//! outputs mean something), `probability = exceed_count / (n − n_failed)`. A reader who wants the
//! conservative view counts every failed case as an exceedance: `(exceed_count + n_failed) / n`.

use statrs::distribution::{Beta, ContinuousCDF};

/// The exact two-sided binomial interval for `k` successes in `n` trials at `level` (e.g. 0.95):
/// `[B(α/2; k, n−k+1), B(1−α/2; k+1, n−k)]` with `B` the Beta quantile; `[0, 1]` when `n = 0`.
pub fn clopper_pearson(k: u64, n: u64, level: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let alpha = 1.0 - level;
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 { 0.0 } else { Beta::new(kf, nf - kf + 1.0).expect("shape > 0").inverse_cdf(alpha / 2.0) };
    let hi = if k == n { 1.0 } else { Beta::new(kf + 1.0, nf - kf).expect("shape > 0").inverse_cdf(1.0 - alpha / 2.0) };
    (lo, hi)
}

/// One row of `exceedance.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct ExceedanceRow {
    pub quantity: String,
    pub threshold: f64,
    pub n: u64,
    pub n_failed: u64,
    pub exceed_count: u64,
    pub probability: f64,
    pub ci_low: f64,
    pub ci_high: f64,
}

/// One row of `fragility.parquet`: exceedance among the cases whose impact speed lies in
/// `[speed_low_kmh, speed_high_kmh)` (the last bin closed).
#[derive(Debug, Clone, PartialEq)]
pub struct FragilityRow {
    pub quantity: String,
    pub threshold: f64,
    pub speed_low_kmh: f64,
    pub speed_high_kmh: f64,
    pub exceedance: ExceedanceRow,
}

impl ExceedanceRow {
    /// The row of `n` cases, `n_failed` of them not ok and `exceed_count` ok ones above
    /// `threshold`: the estimate over the ok cases and its Clopper–Pearson interval at `level`.
    pub fn from_counts(quantity: &str, threshold: f64, n: u64, n_failed: u64, exceed_count: u64, level: f64) -> Self {
        let n_ok = n - n_failed;
        let probability = if n_ok > 0 { exceed_count as f64 / n_ok as f64 } else { f64::NAN };
        let (ci_low, ci_high) = clopper_pearson(exceed_count, n_ok, level);
        ExceedanceRow {
            quantity: quantity.to_string(),
            threshold,
            n,
            n_failed,
            exceed_count,
            probability,
            ci_low,
            ci_high,
        }
    }
}

fn row(quantity: &str, threshold: f64, values: &[f64], ok: &[bool], level: f64) -> ExceedanceRow {
    let n = values.len() as u64;
    let n_failed = ok.iter().filter(|o| !**o).count() as u64;
    let exceed_count = values.iter().zip(ok).filter(|(v, o)| **o && **v > threshold).count() as u64;
    ExceedanceRow::from_counts(quantity, threshold, n, n_failed, exceed_count, level)
}

/// Exceedance rows of one quantity at each threshold.
pub fn exceedance_rows(
    quantity: &str,
    thresholds: &[f64],
    values: &[f64],
    ok: &[bool],
    level: f64,
) -> Vec<ExceedanceRow> {
    thresholds.iter().map(|&t| row(quantity, t, values, ok, level)).collect()
}

/// Fragility rows of one quantity: for each threshold and each speed bin (edges in km/h).
pub fn fragility_rows(
    quantity: &str,
    thresholds: &[f64],
    values: &[f64],
    ok: &[bool],
    speeds_kmh: &[f64],
    edges_kmh: &[f64],
    level: f64,
) -> Vec<FragilityRow> {
    let mut out = Vec::new();
    let last = edges_kmh.len().saturating_sub(2);
    for &t in thresholds {
        for (b, w) in edges_kmh.windows(2).enumerate() {
            let inside = |v: f64| v >= w[0] && (v < w[1] || (b == last && v <= w[1]));
            let (vals, oks): (Vec<f64>, Vec<bool>) =
                values.iter().zip(ok).zip(speeds_kmh).filter(|(_, s)| inside(**s)).map(|((v, o), _)| (*v, *o)).unzip();
            out.push(FragilityRow {
                quantity: quantity.to_string(),
                threshold: t,
                speed_low_kmh: w[0],
                speed_high_kmh: w[1],
                exceedance: row(quantity, t, &vals, &oks, level),
            });
        }
    }
    out
}

/// One point of an empirical survival function: `P(Y > y) = k / n_ok` with its Clopper–Pearson
/// interval (`k` ok cases above `y`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurvivalPoint {
    pub value: f64,
    pub exceed_count: u64,
    pub probability: f64,
    pub ci_low: f64,
    pub ci_high: f64,
}

/// The empirical survival function of `n` ok cases from streamed counts: `grid` holds values `y`
/// with the number of ok cases above each, and `top` the largest ok values themselves (in any
/// order). Every distinct value of `top` gets its exact point (each value above it is in `top`
/// too), so the tail is drawn case by case; the grid spans the body. Sorted by value, each point
/// with its Clopper–Pearson interval at `level`. Empty when `n` is 0.
pub fn survival_from_counts(n: u64, grid: &[(f64, u64)], top: &[f64], level: f64) -> Vec<SurvivalPoint> {
    if n == 0 {
        return Vec::new();
    }
    let mut top: Vec<f64> = top.to_vec();
    top.sort_by(f64::total_cmp);
    let mut steps: Vec<(f64, u64)> = grid.to_vec();
    for (i, &x) in top.iter().enumerate() {
        if top.get(i + 1) != Some(&x) {
            steps.push((x, (top.len() - 1 - i) as u64));
        }
    }
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    steps.dedup_by(|a, b| a.0 == b.0);
    steps
        .into_iter()
        .map(|(value, k)| {
            let (ci_low, ci_high) = clopper_pearson(k, n, level);
            SurvivalPoint { value, exceed_count: k, probability: k as f64 / n as f64, ci_low, ci_high }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_matches_known_values() {
        // k = 0: upper bound 1 − (α/2)^(1/n); n = 10, 95 %: 0.30850.
        let (lo, hi) = clopper_pearson(0, 10, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025f64.powf(0.1))).abs() < 1e-10, "{hi}");
        // k = n is the mirror image.
        let (lo, hi) = clopper_pearson(10, 10, 0.95);
        assert!((lo - 0.025f64.powf(0.1)).abs() < 1e-10 && hi == 1.0);
        // k = 5, n = 10: the textbook interval [0.18709, 0.81291].
        let (lo, hi) = clopper_pearson(5, 10, 0.95);
        assert!((lo - 0.187086).abs() < 1e-5 && (hi - 0.812914).abs() < 1e-5, "{lo} {hi}");
    }

    #[test]
    fn survival_from_counts_matches_every_case() {
        // 0.1 ×1, 0.2 ×2, 0.3, 0.5 ×2, 0.9: the two largest values kept, a grid at 0.15 and 0.4.
        let v = [0.5, 0.1, 0.2, 0.9, 0.2, 0.3, 0.5];
        let n = v.len() as u64;
        let above = |y: f64| v.iter().filter(|x| **x > y).count() as u64;
        let grid = [(0.15, above(0.15)), (0.4, above(0.4))];
        let c = survival_from_counts(n, &grid, &[0.9, 0.5, 0.5], 0.95);
        let got: Vec<(f64, u64)> = c.iter().map(|p| (p.value, p.exceed_count)).collect();
        assert_eq!(got, [(0.15, 6), (0.4, 3), (0.5, 1), (0.9, 0)]);
        for p in &c {
            assert_eq!(p.exceed_count, above(p.value), "exact at {}", p.value);
        }
        assert!(survival_from_counts(0, &grid, &[], 0.95).is_empty());
    }

    #[test]
    fn failed_cases_are_counted_not_dropped() {
        let v = [0.1, 0.5, 0.9, f64::NAN];
        let ok = [true, true, true, false];
        let r = &exceedance_rows("slip_lading_1_m", &[0.4], &v, &ok, 0.95)[0];
        assert_eq!((r.n, r.n_failed, r.exceed_count), (4, 1, 2));
        assert!((r.probability - 2.0 / 3.0).abs() < 1e-15);
    }
}
