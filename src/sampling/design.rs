//! Sampling designs over a study's random inputs, reproducible case by case.
//!
//! Case `i`'s inputs depend only on `(seed, i)`: each case draws from its own ChaCha20 stream
//! (`seed` as key, the case id as stream number), so any thread count, batch size or shard gives
//! the same values. Three designs:
//! - plain random sampling: `u_k` uniform in (0, 1) from the case's stream, `x_k = Q_k(u_k)`;
//! - Latin hypercube (`[sampling] method = "latin_hypercube"`): `u_ik = (π_k(i) + v_ik)/N` with
//!   `π_k` a random permutation of `0..N` drawn from stream `2^63 + k` of the same key, and `v_ik`
//!   uniform from the case's stream; every one of the `N` equal-probability strata of every input
//!   holds exactly one case;
//! - Gaussian copula (`[[sampling.correlation]]`, Spearman ρ_s): the Pearson correlation of the
//!   normal scores is `ρ = 2 sin(π ρ_s / 6)`, which gives exactly rank correlation ρ_s; with `L`
//!   its Cholesky factor (faer), `z = L ε` with `ε` standard normal (rand_distr) from the case's
//!   stream, `u = Φ(z)`, `x_k = Q_k(u_k)`.
//!
//! `Q_k` is the input's quantile function ([`Dist::quantile`]).

use super::dist::Dist;
use faer::{Mat, Side};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rand_distr::StandardNormal;
use statrs::distribution::{ContinuousCDF, Normal};

pub use crate::error::DesignError;

/// What makes a design, less its seed and size: the inputs and their laws, Latin hypercube or
/// not, the rank correlations. A run file keeps it, so that the inputs of any of its cases can be
/// drawn again from the seed the file states, and checked against the cases it holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DesignSpec {
    pub names: Vec<String>,
    pub dists: Vec<Dist>,
    pub latin_hypercube: bool,
    /// Spearman rank correlations `(i, j, ρ_s)`.
    pub correlations: Vec<(usize, usize, f64)>,
}

impl DesignSpec {
    /// The design of this spec for `n` cases with `seed`.
    pub fn design(&self, seed: u64, n: usize) -> Result<Design, DesignError> {
        Design::new(self.names.clone(), self.dists.clone(), self.latin_hypercube, &self.correlations, seed, n)
    }
}

/// A design: how to draw the random inputs of case `i`.
#[derive(Debug, Clone)]
pub struct Design {
    pub names: Vec<String>,
    dists: Vec<Dist>,
    seed: u64,
    correlations: Vec<(usize, usize, f64)>,
    /// Per input, a permutation of `0..n` (Latin hypercube only).
    lhs: Option<Vec<Vec<u32>>>,
    /// Lower Cholesky factor of the normal-score correlation (copula only), row-major.
    chol: Option<Vec<Vec<f64>>>,
    n: usize,
}

/// The largest uniform number [`Design`] draws, `1 − 2⁻⁵³` (the largest `f64` below 1): the
/// largest value an input with an unbounded upper tail can take is its quantile there.
pub const U_MAX: f64 = 1.0 - f64::EPSILON / 2.0;

/// One uniform number in (0, 1) from `rng`.
pub fn uniform_open(rng: &mut ChaCha20Rng) -> f64 {
    // (k + 1/2) / 2^53 for a 53-bit k: inside (0, 1), so every quantile is finite. For the
    // largest k, 2^53 − 1/2 rounds to 2^53 and the product to exactly 1: clamped to U_MAX (the
    // only value this changes).
    (((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)).min(U_MAX)
}

/// The lower Cholesky factor `L` (row-major, zeros above the diagonal) of the normal-score
/// correlation of `d` inputs with Spearman rank correlations `(i, j, ρ_s)`: `ρ = 2 sin(π ρ_s / 6)`.
pub fn copula_cholesky(d: usize, correlations: &[(usize, usize, f64)]) -> Result<Vec<Vec<f64>>, DesignError> {
    let mut r = Mat::<f64>::identity(d, d);
    for &(i, j, rho_s) in correlations {
        let rho = 2.0 * (std::f64::consts::PI * rho_s / 6.0).sin();
        r[(i, j)] = rho;
        r[(j, i)] = rho;
    }
    let llt = r.llt(Side::Lower).map_err(|_| DesignError::NotPositiveDefinite)?;
    let l = llt.L();
    Ok((0..d).map(|i| (0..d).map(|j| if j <= i { l[(i, j)] } else { 0.0 }).collect()).collect())
}

impl Design {
    /// The design of inputs `names` drawn from `dists` for `n` cases with `seed`: Latin
    /// hypercube if `latin_hypercube`, else random, with Spearman rank correlations
    /// `correlations` `(i, j, ρ_s)` between inputs `i` and `j` through a Gaussian copula.
    pub fn new(
        names: Vec<String>,
        dists: Vec<Dist>,
        latin_hypercube: bool,
        correlations: &[(usize, usize, f64)],
        seed: u64,
        n: usize,
    ) -> Result<Design, DesignError> {
        let d = names.len();
        if latin_hypercube && !correlations.is_empty() {
            return Err(DesignError::LatinWithCorrelation);
        }
        let lhs = latin_hypercube.then(|| {
            (0..d)
                .map(|k| {
                    let mut rng = ChaCha20Rng::seed_from_u64(seed);
                    rng.set_stream((1u64 << 63) | k as u64);
                    let mut p: Vec<u32> = (0..n as u32).collect();
                    for i in (1..n).rev() {
                        let j = rng.random_range(0..=i);
                        p.swap(i, j);
                    }
                    p
                })
                .collect()
        });
        let chol = if correlations.is_empty() { None } else { Some(copula_cholesky(d, correlations)?) };
        Ok(Design { names, dists, seed, correlations: correlations.to_vec(), lhs, chol, n })
    }

    /// What makes this design, less its seed and size.
    pub fn spec(&self) -> DesignSpec {
        DesignSpec {
            names: self.names.clone(),
            dists: self.dists.clone(),
            latin_hypercube: self.lhs.is_some(),
            correlations: self.correlations.clone(),
        }
    }

    /// The seed the inputs are drawn with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of random inputs.
    pub fn dims(&self) -> usize {
        self.names.len()
    }

    /// The random inputs of case `case_id` (file units, in [`Design::names`] order).
    pub fn sample(&self, case_id: u64) -> Vec<f64> {
        let mut rng = ChaCha20Rng::seed_from_u64(self.seed);
        rng.set_stream(case_id);
        let d = self.dims();
        let u: Vec<f64> = match (&self.lhs, &self.chol) {
            (Some(perms), _) => {
                perms.iter().map(|p| (p[case_id as usize] as f64 + uniform_open(&mut rng)) / self.n as f64).collect()
            }
            (None, Some(l)) => {
                let eps: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
                let phi = Normal::standard();
                (0..d)
                    .map(|i| {
                        let z: f64 = (0..=i).map(|j| l[i][j] * eps[j]).sum();
                        phi.cdf(z).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON)
                    })
                    .collect()
            }
            (None, None) => (0..d).map(|_| uniform_open(&mut rng)).collect(),
        };
        u.iter().zip(&self.dists).map(|(&u, dist)| dist.quantile(u)).collect()
    }

    /// Columns of inputs for the cases `ids` (`columns[k][row]`).
    pub fn columns(&self, ids: &[u64]) -> Vec<Vec<f64>> {
        let rows: Vec<Vec<f64>> = ids.iter().map(|&i| self.sample(i)).collect();
        (0..self.dims()).map(|k| rows.iter().map(|r| r[k]).collect()).collect()
    }
}
