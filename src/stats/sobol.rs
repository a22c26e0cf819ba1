//! Sobol' indices from a Saltelli design: first-order by the Saltelli (2010) estimator,
//! total by Jansen's (1999), with seeded percentile-bootstrap intervals.
//!
//! With `f_A`, `f_B`, `f_AB⁽ⁱ⁾` the model outputs on the design's rows and `V` the variance of
//! `f_A ∪ f_B`:
//! - `S1_i = (1/N) Σ_j (f_B,j − f̄) (f_AB⁽ⁱ⁾,j − f_A,j) / V` (Saltelli et al. 2010, table 2 (b),
//!   with `f_B` centred on the sample mean `f̄`, which leaves the expectation unchanged and
//!   removes the estimator's sensitivity to a large output mean);
//! - `ST_i = (1/2N) Σ_j (f_A,j − f_AB⁽ⁱ⁾,j)² / V` (Jansen 1999; Saltelli et al. 2010, table 2 (f)).
//!
//! The bootstrap resamples the `N` blocks `j` with replacement `B` times (ChaCha20, seeded) and
//! takes the `(1 ± L)/2` percentiles. An output with zero variance has no indices: `None`. A
//! resample whose output has zero variance has no indices either and is left out; when such
//! resamples are a share `(1 − L)/2` or more of the `B` (an output that varies in a handful of
//! blocks), the percentiles of the others no longer bound those of the whole bootstrap and the
//! interval is no estimate: NaN at both ends (likewise with no resample at all).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Indices of one input with their intervals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SobolIndex {
    pub s1: f64,
    pub s1_low: f64,
    pub s1_high: f64,
    pub st: f64,
    pub st_low: f64,
    pub st_high: f64,
}

fn estimate(fa: &[f64], fb: &[f64], fab: &[Vec<f64>], rows: &[usize]) -> Option<Vec<(f64, f64)>> {
    let n = rows.len() as f64;
    let all = rows.iter().flat_map(|&j| [fa[j], fb[j]]);
    let mean = all.clone().sum::<f64>() / (2.0 * n);
    let var = all.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (2.0 * n - 1.0);
    if var.is_nan() || var <= 0.0 || !var.is_finite() {
        return None;
    }
    Some(
        fab.iter()
            .map(|fi| {
                // f_B centred on the sample mean: the same expectation (E f_AB⁽ⁱ⁾ = E f_A), much less
                // variance when the output's mean is large against its spread.
                let s1 = rows.iter().map(|&j| (fb[j] - mean) * (fi[j] - fa[j])).sum::<f64>() / n / var;
                let st = rows.iter().map(|&j| (fa[j] - fi[j]).powi(2)).sum::<f64>() / (2.0 * n) / var;
                (s1, st)
            })
            .collect(),
    )
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Sobol' indices of each input for one output; `None` when the output does not vary. Intervals
/// the bootstrap cannot bound are NaN (module doc).
pub fn sobol_indices(
    fa: &[f64],
    fb: &[f64],
    fab: &[Vec<f64>],
    bootstrap: usize,
    level: f64,
    seed: u64,
) -> Option<Vec<SobolIndex>> {
    sobol_with_replicates(fa, fb, fab, bootstrap, level, seed).map(|(ix, _)| ix)
}

/// The bootstrap resamples' indices, `(S1, ST)` per input for each resample that has them, out of
/// `bootstrap` drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Replicates {
    reps: Vec<Vec<(f64, f64)>>,
    bootstrap: usize,
}

impl Replicates {
    /// The share of all the resamples drawn in which input `a`'s total index exceeds input `b`'s
    /// (a resample without indices counts against it): how well the data tell `a` ahead of `b`.
    /// At `(1 + L)/2` or more, the one-sided percentile bound of `ST_a − ST_b` at that level
    /// lies above 0.
    pub fn st_ahead_share(&self, a: usize, b: usize) -> f64 {
        if self.bootstrap == 0 {
            return 0.0;
        }
        self.reps.iter().filter(|r| r[a].1 > r[b].1).count() as f64 / self.bootstrap as f64
    }
}

/// [`sobol_indices`] with its bootstrap resamples' indices (the same numbers).
pub fn sobol_with_replicates(
    fa: &[f64],
    fb: &[f64],
    fab: &[Vec<f64>],
    bootstrap: usize,
    level: f64,
    seed: u64,
) -> Option<(Vec<SobolIndex>, Replicates)> {
    let n = fa.len();
    let all: Vec<usize> = (0..n).collect();
    let point = estimate(fa, fb, fab, &all)?;
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut reps: Vec<Vec<(f64, f64)>> = Vec::with_capacity(bootstrap);
    let mut rows = vec![0usize; n];
    for _ in 0..bootstrap {
        for r in rows.iter_mut() {
            *r = (rng.next_u64() % n as u64) as usize;
        }
        if let Some(e) = estimate(fa, fb, fab, &rows) {
            reps.push(e);
        }
    }
    let (qlo, qhi) = ((1.0 - level) / 2.0, (1.0 + level) / 2.0);
    // The left-out resamples could lie anywhere: with a share `qlo` or more of them the interval's
    // ends are not bounded by the kept ones.
    let dropped = bootstrap - reps.len();
    let bounded = bootstrap > 0 && (dropped as f64) < qlo * bootstrap as f64;
    let indices = point
        .iter()
        .enumerate()
        .map(|(i, &(s1, st))| {
            let mut a: Vec<f64> = reps.iter().map(|r| r[i].0).collect();
            let mut b: Vec<f64> = reps.iter().map(|r| r[i].1).collect();
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            let band = |v: &[f64]| {
                if bounded && !v.is_empty() {
                    (percentile(v, qlo), percentile(v, qhi))
                } else {
                    (f64::NAN, f64::NAN)
                }
            };
            let ((s1_low, s1_high), (st_low, st_high)) = (band(&a), band(&b));
            SobolIndex { s1, s1_low, s1_high, st, st_low, st_high }
        })
        .collect();
    Some((indices, Replicates { reps, bootstrap }))
}
