//! Standardized regression coefficients (SRC) and their rank version (SRRC), with the R² of each
//! fit: least squares (faer, column-pivoted QR) of the standardized output on the standardized
//! inputs. For a linear model with independent inputs `SRC_i² = S1_i`, and `Σ SRC² = R² = 1`.

use crate::linalg::lstsq;

/// `(coefficients, R²)` of `y` on the columns `x`, everything standardized; `None` when `y` or an
/// input does not vary.
pub fn standardized_fit(x: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, f64)> {
    let standardize = |v: &[f64]| -> Option<Vec<f64>> {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0)).sqrt();
        (sd > 0.0 && sd.is_finite()).then(|| v.iter().map(|a| (a - m) / sd).collect())
    };
    // Least squares needs more rows than inputs (a design with few `ok` blocks may not have them).
    if y.len() <= x.len() {
        return None;
    }
    let ys = standardize(y)?;
    let xs: Vec<Vec<f64>> = x.iter().map(|c| standardize(c)).collect::<Option<_>>()?;
    let rows: Vec<Vec<f64>> = (0..y.len()).map(|r| xs.iter().map(|c| c[r]).collect()).collect();
    let beta = lstsq(&rows, &ys);
    let ss_res: f64 =
        rows.iter().zip(&ys).map(|(r, yv)| (yv - r.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>()).powi(2)).sum();
    let ss_tot: f64 = ys.iter().map(|v| v * v).sum();
    Some((beta, 1.0 - ss_res / ss_tot))
}

/// Ranks `0..n` (ties by order of appearance).
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]).then(a.cmp(&b)));
    let mut r = vec![0.0; v.len()];
    for (pos, &i) in idx.iter().enumerate() {
        r[i] = pos as f64;
    }
    r
}

/// SRC and SRRC of each input with the R² of each fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Regression {
    pub src: Vec<f64>,
    pub r2: f64,
    pub srrc: Vec<f64>,
    pub r2_rank: f64,
}

/// SRC/SRRC of `y` on `x`; `None` when `y` (or an input) does not vary.
pub fn regression(x: &[Vec<f64>], y: &[f64]) -> Option<Regression> {
    let (src, r2) = standardized_fit(x, y)?;
    let xr: Vec<Vec<f64>> = x.iter().map(|c| ranks(c)).collect();
    let (srrc, r2_rank) = standardized_fit(&xr, &ranks(y))?;
    Some(Regression { src, r2, srrc, r2_rank })
}
