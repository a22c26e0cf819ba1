//! Estimators of subset simulation: intermediate thresholds, the chain correlation factor γ and the
//! exceedance curve.
//!
//! What flows through: one level's Y values (chain after chain, failed runs = −∞), its chain layout and
//! the chains' level-0 ancestors come in; out go the (1 − p0) sample quantile, the intermediate
//! threshold b_j, γ(y) for any y, the genealogical CoV of P̂, and, from all levels' rows and values, the
//! curve (y, P̂(Y > y), δ(y)).
//!
//! γ follows Au & Beck (2001), Prob. Eng. Mech. 16(4) 263–277, eqs. 27–29: with I = 1{Y > y},
//! R_k = (1/(N − k N_c)) Σ_chains Σ_l I_l I_{l+k} − p² (lag-k covariance over all pairs k apart in a
//! chain), R_0 = p(1 − p), ρ_k = R_k/R_0 and γ = 2 Σ_{k=1}^{N_s−1} (1 − k/N_s) ρ_k, N_s = N/N_c states per
//! chain. The same estimator is in the ERA group's `corr_factor` and OpenTURNS' `computeVarianceGamma`.
//! For chains of unequal length (ties) the divisor is the number of lag-k pairs and N_s the mean chain
//! length. Level 0 (every sample its own chain) has no pairs, so γ = 0 there. Since
//! I_l I_{l+k} = 1{min(Y_l, Y_{l+k}) > y}, the pair minima are sorted once per lag and γ(y) costs a
//! binary search per lag, which makes the per-point δ(y) of the exceedance curve exact and cheap.
//!
//! Genealogical CoV. Au & Beck's δ² = Σ δ_j² drops the correlation between chains whose seeds share
//! ancestry and between levels (seeds of level j+1 are states of level j), so it understates the spread
//! (about 15 % in CoV at P = 1e-6 here, see the tests). Linearising ln P̂ = Σ_j ln p̂_j gives
//! ln P̂ − ln P ≈ Σ_j Σ_{s ∈ level j} (1{Y_s > b_j} − p̂_j)/(N p̂_j); grouping every sample by the level-0
//! sample it descends from (its "Eve" index, as in the particle-filter variance estimators of Chan & Lai
//! 2013, Ann. Statist. 41(6) 2877–2904, and Lee & Whiteley 2018, Biometrika 105(3) 609–625) makes the
//! groups independent apart from the coupling through the adaptive thresholds and the shared λ, so
//! Var(ln P̂) ≈ N/(N − 1) Σ_A T_A², T_A the group sums. It is returned beside Au & Beck's δ.

use super::LevelRow;

/// Midpoint between two neighbouring order statistics a >= c, with the infinities handled.
fn between(a: f64, c: f64) -> f64 {
    if a == c || c == f64::NEG_INFINITY || a == f64::INFINITY {
        c
    } else {
        0.5 * a + 0.5 * c
    }
}

fn sorted_descending(y: &[f64]) -> Vec<f64> {
    let mut s = y.to_vec();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

/// The (1 − p0) sample quantile: midpoint of the N_c-th and (N_c + 1)-th largest Y (N_c = N p0 < N).
pub(super) fn upper_quantile(y: &[f64], n_seeds: usize) -> f64 {
    let s = sorted_descending(y);
    between(s[n_seeds - 1], s[n_seeds])
}

/// Intermediate threshold b_j. Normally the (1 − p0) quantile, so exactly N_c samples lie above it.
/// If the N_c-th and (N_c + 1)-th largest values tie at a (repeated chain states, a saturating Y, failed
/// runs at −∞), b is put just below a (all tied samples above it) or at a (none of them above), whichever
/// leaves the number of samples above b closer to N_c, the first on a draw; b = a needs some sample
/// above a. `None` if neither exists: all samples tie at the maximum and no progress is possible.
pub(super) fn intermediate_threshold(y: &[f64], n_seeds: usize) -> Option<f64> {
    let s = sorted_descending(y);
    let (a, c) = (s[n_seeds - 1], s[n_seeds]);
    if a > c {
        return Some(between(a, c));
    }
    let above = s.partition_point(|&v| v > a);
    let at_or_above = s.partition_point(|&v| v >= a);
    let below = s.get(at_or_above).map(|&v| (between(a, v), at_or_above - n_seeds));
    let at = (above > 0).then_some((a, n_seeds - above));
    match (below, at) {
        (Some((lo, d_lo)), Some((hi, d_hi))) => Some(if d_lo <= d_hi { lo } else { hi }),
        (Some((lo, _)), None) => Some(lo),
        (None, Some((hi, _))) => Some(hi),
        (None, None) => None,
    }
}

/// Accumulates the Eve-group sums T_A of the linearised ln P̂ (see the module doc).
#[derive(Debug, Clone)]
pub(super) struct Genealogy {
    sums: Vec<f64>,
}

impl Genealogy {
    pub(super) fn new(n: usize) -> Self {
        Self { sums: vec![0.0; n] }
    }

    /// Adds one level counted against `b`; `ancestor[c]` is the level-0 ancestor of chain c.
    pub(super) fn add(&mut self, y: &[f64], chain_start: &[usize], ancestor: &[usize], b: f64) {
        let n = self.sums.len() as f64;
        let p = y.iter().filter(|&&v| v > b).count() as f64 / n;
        if p <= 0.0 {
            return;
        }
        for (w, &a) in chain_start.windows(2).zip(ancestor) {
            let inside = y[w[0]..w[1]].iter().filter(|&&v| v > b).count() as f64;
            self.sums[a] += (inside - (w[1] - w[0]) as f64 * p) / (n * p);
        }
    }

    /// sqrt(N/(N − 1) Σ T_A²): the standard deviation of ln P̂, used as a CoV.
    pub(super) fn cov(&self) -> f64 {
        let n = self.sums.len() as f64;
        (n / (n - 1.0) * self.sums.iter().map(|t| t * t).sum::<f64>()).sqrt()
    }
}

/// Sorted pair minima per lag, for γ(y) of one level.
#[derive(Debug, Clone)]
pub(super) struct GammaCurve {
    /// (ascending minima of all lag-k pairs, weight 1 − k/N_s) for k = 1, 2, ...
    lags: Vec<(Vec<f64>, f64)>,
}

impl GammaCurve {
    pub(super) fn new(y: &[f64], chain_start: &[usize]) -> Self {
        let n_chains = chain_start.len() - 1;
        let mean_len = y.len() as f64 / n_chains as f64;
        let max_len = chain_start.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
        let lags = (1..max_len)
            .map(|k| {
                let mut minima: Vec<f64> = chain_start
                    .windows(2)
                    .flat_map(|w| (w[0]..w[1].saturating_sub(k)).map(move |l| (l, l + k)))
                    .map(|(l, m)| y[l].min(y[m]))
                    .collect();
                minima.sort_by(f64::total_cmp);
                (minima, (1.0 - k as f64 / mean_len).max(0.0))
            })
            .filter(|(m, w)| !m.is_empty() && *w > 0.0)
            .collect();
        Self { lags }
    }

    /// γ at threshold y given p = fraction of the level's samples above y (Au & Beck eqs. 27–29).
    pub(super) fn gamma(&self, y: f64, p: f64) -> f64 {
        if !(p > 0.0 && p < 1.0) {
            return 0.0;
        }
        let r0 = p * (1.0 - p);
        let sum: f64 = self
            .lags
            .iter()
            .map(|(minima, w)| {
                let above = minima.len() - minima.partition_point(|&m| m <= y);
                w * (above as f64 / minima.len() as f64 - p * p) / r0
            })
            .sum();
        2.0 * sum
    }
}

/// Exceedance curve from every level. Level j's samples cover y between the threshold of row j − 1
/// (−∞ for level 0) and that of row j: P̂(Y > y) = P̂_j · (fraction of level-j samples above y), P̂_j the
/// product of the earlier rows' p, with δ(y)² = Σ_{i<j} δ_i² + (1 − f)/(f N)·(1 + γ_j(y)). One point per
/// distinct sample value (failed runs excluded), then the row's own (threshold, P̂_{j+1}, δ); the curve
/// ends at (final threshold, P̂, δ).
pub(super) fn tail_points(rows: &[LevelRow], curves: &[(Vec<f64>, GammaCurve)], n: usize) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    let (mut p_start, mut var_before, mut lower) = (1.0_f64, 0.0_f64, f64::NEG_INFINITY);
    for (row, (y, curve)) in rows.iter().zip(curves) {
        let mut sorted = y.clone();
        sorted.sort_by(f64::total_cmp);
        let mut i = 0;
        while i < sorted.len() {
            let v = sorted[i];
            let j = i + sorted[i..].partition_point(|&x| x <= v);
            let f = (sorted.len() - j) as f64 / n as f64;
            if v > lower && v < row.threshold && f > 0.0 {
                let var = var_before + (1.0 - f) / (f * n as f64) * (1.0 + curve.gamma(v, f));
                out.push((v, p_start * f, var.sqrt()));
            }
            i = j;
        }
        p_start *= row.conditional_probability;
        var_before += row.cov * row.cov;
        out.push((row.threshold, p_start, var_before.sqrt()));
        lower = row.threshold;
    }
    out
}
