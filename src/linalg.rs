//! Least squares, a leaf module shared by the gear fit and the regression indices: ordinary
//! (`lstsq`) and non-negative, `min ||A x - b||₂ subject to x >= 0` (`nnls`).
//!
//! The Lawson–Hanson active-set method (Lawson & Hanson, *Solving Least Squares Problems*, 1974,
//! ch. 23). Each inner least-squares problem on the passive set is solved by a column-pivoted QR
//! factorisation from `faer`. The draft-gear fit uses it to keep the Bernstein coefficients of
//! each branch non-decreasing, which makes the fitted force non-decreasing in travel.

use faer::linalg::solvers::SolveLstsq;
use faer::Mat;

/// Result of [`nnls`].
#[derive(Debug, Clone)]
pub struct NnlsSolution {
    /// The minimiser, every entry `>= 0`.
    pub x: Vec<f64>,
    /// `||A x - b||₂` at the minimiser.
    pub residual_norm: f64,
    /// Outer iterations taken.
    pub iterations: usize,
}

/// Solves `min ||A x - b||₂, x >= 0` for a dense `a` (rows = observations).
///
/// `a` is given row-major as `rows` slices of equal length. The tolerance on the dual (gradient)
/// is relative to `||Aᵀ b||∞`.
pub fn nnls(a: &[Vec<f64>], b: &[f64]) -> NnlsSolution {
    let m = a.len();
    let n = a.first().map_or(0, Vec::len);
    assert_eq!(m, b.len(), "nnls: one right-hand side per row");
    let mut x = vec![0.0; n];
    let mut passive = vec![false; n];
    let gradient = |x: &[f64]| -> Vec<f64> {
        let r: Vec<f64> = (0..m).map(|i| b[i] - a[i].iter().zip(x).map(|(aij, xj)| aij * xj).sum::<f64>()).collect();
        (0..n).map(|j| (0..m).map(|i| a[i][j] * r[i]).sum()).collect()
    };
    let scale = gradient(&x).iter().fold(0.0_f64, |s, w| s.max(w.abs())).max(1e-300);
    let tol = 1e-12 * scale;
    let max_outer = 3 * n + 10;
    let mut iterations = 0;
    while iterations < max_outer {
        let w = gradient(&x);
        let candidate = (0..n).filter(|&j| !passive[j] && w[j] > tol).max_by(|&i, &j| w[i].total_cmp(&w[j]));
        let Some(j) = candidate else { break };
        passive[j] = true;
        iterations += 1;
        // Each inner round drops at least one passive index, so n + 1 rounds always suffice in
        // exact arithmetic; the bound stops a NaN in the data from looping forever.
        let mut feasible = false;
        for _ in 0..=n {
            let z = solve_on_passive(a, b, &passive);
            if (0..n).all(|j| !passive[j] || z[j] > 0.0) {
                x = z;
                feasible = true;
                break;
            }
            // Step from x towards z as far as feasibility allows, then drop the bound entries.
            let alpha = (0..n)
                .filter(|&j| passive[j] && z[j] <= 0.0)
                .map(|j| x[j] / (x[j] - z[j]))
                .fold(f64::INFINITY, f64::min);
            for j in 0..n {
                x[j] += alpha * (z[j] - x[j]);
                if passive[j] && x[j] <= 1e-15 * scale.max(1.0) {
                    passive[j] = false;
                    x[j] = 0.0;
                }
            }
        }
        if !feasible {
            break;
        }
    }
    let residual_norm = (0..m)
        .map(|i| {
            let r = b[i] - a[i].iter().zip(&x).map(|(aij, xj)| aij * xj).sum::<f64>();
            r * r
        })
        .sum::<f64>()
        .sqrt();
    NnlsSolution { x, residual_norm, iterations }
}

/// Unconstrained least squares restricted to the passive columns; zero elsewhere.
fn solve_on_passive(a: &[Vec<f64>], b: &[f64], passive: &[bool]) -> Vec<f64> {
    let cols: Vec<usize> = (0..passive.len()).filter(|&j| passive[j]).collect();
    let sub = Mat::<f64>::from_fn(a.len(), cols.len(), |i, k| a[i][cols[k]]);
    let rhs = Mat::<f64>::from_fn(b.len(), 1, |i, _| b[i]);
    let sol = sub.col_piv_qr().solve_lstsq(&rhs);
    let mut z = vec![0.0; passive.len()];
    for (k, &j) in cols.iter().enumerate() {
        z[j] = sol[(k, 0)];
    }
    z
}

/// Ordinary least squares `min ||A x - b||₂` (no sign constraint), via column-pivoted QR.
pub fn lstsq(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = a.first().map_or(0, Vec::len);
    solve_on_passive(a, b, &vec![true; n])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_optimum_inside_the_orthant_is_returned() {
        // y = 1 + 2 t, exactly representable with positive coefficients.
        let t = [0.0, 1.0, 2.0, 3.0];
        let a: Vec<Vec<f64>> = t.iter().map(|&t| vec![1.0, t]).collect();
        let b: Vec<f64> = t.iter().map(|&t| 1.0 + 2.0 * t).collect();
        let s = nnls(&a, &b);
        assert!((s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 2.0).abs() < 1e-12, "{:?}", s.x);
        assert!(s.residual_norm < 1e-10);
    }

    #[test]
    fn bound_is_active_when_the_free_optimum_is_negative() {
        // y = 3 - t: the free slope is -1; with x >= 0 the best is slope 0, intercept = mean(y).
        let t = [0.0, 1.0, 2.0, 3.0];
        let a: Vec<Vec<f64>> = t.iter().map(|&t| vec![1.0, t]).collect();
        let b: Vec<f64> = t.iter().map(|&t| 3.0 - t).collect();
        let s = nnls(&a, &b);
        assert_eq!(s.x[1], 0.0);
        assert!((s.x[0] - 1.5).abs() < 1e-12, "{:?}", s.x);
    }

    #[test]
    fn nan_data_ends_instead_of_looping() {
        let a = vec![vec![1.0, f64::NAN], vec![0.0, 1.0], vec![1.0, 1.0]];
        let b = vec![1.0, -2.0, f64::NAN];
        let s = nnls(&a, &b);
        assert!(s.iterations <= 3 * 2 + 10);
    }
}
