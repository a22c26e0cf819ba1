//! The map from independent standard normal variables to a study's random inputs (the
//! isoprobabilistic transform that subset simulation needs).
//!
//! In: the inputs' distributions, their Spearman rank correlations (a Gaussian copula, as in
//! [`super::design`]) and points `u ∈ R^d` of independent standard normals. Out: the input values
//! `x` in each parameter's file unit. With `L` the Cholesky factor of the normal-score correlation
//! (`ρ = 2 sin(π ρ_s / 6)`, [`super::design::copula_cholesky`]; the identity without
//! correlations), `z = L u` and `x_k = Q_k(Φ(z_k))`, `Q_k` the input's quantile function
//! ([`Dist::quantile`], every distribution including `discrete`). This is the Nataf transform with the
//! copula's normal-score correlation (Lebrun & Dutfoy 2009, Prob. Eng. Mech. 24(3) 312–320). `Φ(z)`
//! is clamped to `[2^-53, 1 − 2^-53]` so that every quantile stays finite: beyond |z| = 8.2 an input
//! stays at its value there. For `z > 0` it is computed as `1 − Φ(−z)`; a probability near 1 is held
//! to about 1e-16 absolute, i.e. an upper-tail probability of 1e-6 to a relative 1e-10.

use super::design::{copula_cholesky, DesignError};
use super::dist::Dist;
use statrs::distribution::{ContinuousCDF, Normal};

/// Probabilities are kept in `[P_MIN, 1 − P_MIN]` before a quantile is taken.
const P_MIN: f64 = 1.1102230246251565e-16; // 2^-53

/// The standard normal space of a set of random inputs.
#[derive(Debug, Clone)]
pub struct NormalSpace {
    dists: Vec<Dist>,
    /// Lower Cholesky factor of the normal-score correlation, row-major; `None`: independent.
    chol: Option<Vec<Vec<f64>>>,
}

impl NormalSpace {
    /// The space of inputs drawn from `dists` with Spearman correlations `(i, j, ρ_s)`.
    pub fn new(dists: Vec<Dist>, correlations: &[(usize, usize, f64)]) -> Result<Self, DesignError> {
        let chol = if correlations.is_empty() { None } else { Some(copula_cholesky(dists.len(), correlations)?) };
        Ok(NormalSpace { dists, chol })
    }

    /// Number of standard normal variables (= random inputs).
    pub fn dims(&self) -> usize {
        self.dists.len()
    }

    /// The correlated normal scores `z = L u`.
    pub fn scores(&self, u: &[f64]) -> Vec<f64> {
        match &self.chol {
            None => u.to_vec(),
            Some(l) => (0..u.len()).map(|i| (0..=i).map(|j| l[i][j] * u[j]).sum()).collect(),
        }
    }

    /// The input values at `u` (file units, in the order of the distributions).
    pub fn to_inputs(&self, u: &[f64]) -> Vec<f64> {
        let phi = Normal::standard();
        self.scores(u)
            .iter()
            .zip(&self.dists)
            .map(|(&z, dist)| {
                let p = if z > 0.0 { 1.0 - phi.cdf(-z) } else { phi.cdf(z) };
                dist.quantile(p.clamp(P_MIN, 1.0 - P_MIN))
            })
            .collect()
    }

    /// Columns of input values for a batch of points (`columns[k][row]`).
    pub fn columns(&self, points: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let rows: Vec<Vec<f64>> = points.iter().map(|u| self.to_inputs(u)).collect();
        (0..self.dims()).map(|k| rows.iter().map(|r| r[k]).collect()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lognormal() -> Dist {
        Dist::LogNormal { mean: 6.0, cov: 0.2 }
    }

    #[test]
    fn each_input_follows_its_quantile_function() {
        let space = NormalSpace::new(vec![lognormal(), Dist::Uniform { min: 2.0, max: 4.0 }], &[]).unwrap();
        let x = space.to_inputs(&[0.0, 0.0]);
        assert!((x[0] - lognormal().quantile(0.5)).abs() < 1e-12 && (x[1] - 3.0).abs() < 1e-12);
        let phi = Normal::standard();
        let x = space.to_inputs(&[4.2649, -1.0]);
        assert!((x[0] - lognormal().quantile(phi.cdf(4.2649))).abs() < 1e-9);
        assert!((x[1] - (2.0 + 2.0 * phi.cdf(-1.0))).abs() < 1e-12);
    }

    #[test]
    fn discrete_inputs_and_far_tails_stay_finite() {
        let discrete = Dist::Discrete { values: vec![20.0, 30.0], weights: vec![0.25, 0.75] };
        let all = vec![
            discrete,
            lognormal(),
            Dist::Normal { mean: 0.0, sd: 1.0 },
            Dist::TruncNormal { mean: 6.0, sd: 1.2, min: 3.0, max: 10.0 },
            Dist::Triangular { min: 0.0, mode: 1.0, max: 2.0 },
            Dist::Beta { alpha: 2.0, beta: 3.0, min: 0.0, max: 1.0 },
            Dist::Weibull { shape: 2.0, scale: 1.0 },
        ];
        let space = NormalSpace::new(all, &[]).unwrap();
        for z in [-40.0, -9.0, -0.7, 0.0, 0.7, 9.0, 40.0] {
            let x = space.to_inputs(&[z; 7]);
            assert!(x.iter().all(|v| v.is_finite()), "z = {z}: {x:?}");
            assert_eq!(x[0], if z < -0.67 { 20.0 } else { 30.0 }, "z = {z}");
        }
    }

    #[test]
    fn the_copula_gives_its_rank_correlation() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let u01 = Dist::Uniform { min: 0.0, max: 1.0 };
        let space = NormalSpace::new(vec![u01.clone(), u01], &[(0, 1, 0.6)]).unwrap();
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(1);
        let n = 20_000;
        let pts: Vec<Vec<f64>> = (0..n).map(|_| (0..2).map(|_| StandardNormal.sample(&mut rng)).collect()).collect();
        let cols = space.columns(&pts);
        // Uniform marginals: Pearson correlation of x is the Spearman correlation.
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (ma, mb) = (mean(&cols[0]), mean(&cols[1]));
        let cov: f64 = cols[0].iter().zip(&cols[1]).map(|(a, b)| (a - ma) * (b - mb)).sum::<f64>() / n as f64;
        let rho_s = cov / (1.0 / 12.0);
        assert!((rho_s - 0.6).abs() < 0.02, "{rho_s}");
        assert!(NormalSpace::new(
            vec![Dist::Uniform { min: 0.0, max: 1.0 }; 3],
            &[(0, 1, 0.99), (1, 2, 0.99), (0, 2, -0.99)]
        )
        .is_err());
    }
}
