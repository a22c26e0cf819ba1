//! Input distributions, typed: checked ([`Dist::validate`]) and sampled by their quantile
//! function (inverse CDF, statrs), so that plain random sampling, Latin hypercube and the Gaussian
//! copula all turn a uniform `u` in (0, 1) into a value the same way. How a study file writes one
//! is the study layer's business (`study::dist_table`).

use statrs::distribution::{Beta, Continuous, ContinuousCDF, Normal};
use statrs::function::gamma::gamma;

/// A distribution of one scalar parameter (in the parameter's file unit).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Dist {
    Normal { mean: f64, sd: f64 },
    TruncNormal { mean: f64, sd: f64, min: f64, max: f64 },
    LogNormal { mean: f64, cov: f64 },
    Uniform { min: f64, max: f64 },
    Triangular { min: f64, mode: f64, max: f64 },
    Beta { alpha: f64, beta: f64, min: f64, max: f64 },
    Weibull { shape: f64, scale: f64 },
    Discrete { values: Vec<f64>, weights: Vec<f64> },
}

/// The values a distribution can produce: `[lo, hi]`, `lo` excluded when `lo_open`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    pub lo: f64,
    pub lo_open: bool,
    pub hi: f64,
}

/// Why the numbers of a distribution do not make one: the parameter at fault (`sd`, `weights`)
/// and the reason.
pub type DistError = (&'static str, String);

fn positive(name: &'static str, v: f64) -> Result<(), DistError> {
    if v > 0.0 {
        Ok(())
    } else {
        Err((name, format!("= {v}: must be > 0")))
    }
}

fn ordered(min: f64, max: f64) -> Result<(), DistError> {
    if min < max {
        Ok(())
    } else {
        Err(("min", format!("= {min}: must be < max = {max}")))
    }
}

impl Dist {
    /// Checks that the numbers make a distribution its quantile function can sample accurately,
    /// parameter by parameter in the order the variant lists them. The parameters are taken to be
    /// finite (the reader of a study file checks that).
    pub fn validate(&self) -> Result<(), DistError> {
        match *self {
            Dist::Normal { sd, .. } => positive("sd", sd),
            Dist::TruncNormal { mean, sd, min, max } => {
                positive("sd", sd)?;
                ordered(min, max)?;
                // Far in the upper tail both CDF values round to (nearly) 1 and the quantiles and
                // the mean are lost (the mean came out NaN, reported as a NaN the file never had).
                let n = Normal::standard();
                let (a, b) = (n.cdf((min - mean) / sd), n.cdf((max - mean) / sd));
                if b - a <= 1e-10 * b {
                    return Err((
                        "mean",
                        format!(
                            "= {mean}: [min, max] = [{min}, {max}] lies too far in the tail of normal(mean {mean}, sd {sd}) (or is too narrow) to be sampled accurately; move the mean towards the interval or use uniform"
                        ),
                    ));
                }
                Ok(())
            }
            Dist::LogNormal { mean, cov } => {
                positive("mean", mean)?;
                positive("cov", cov)
            }
            Dist::Uniform { min, max } => ordered(min, max),
            Dist::Triangular { min, mode, max } => {
                ordered(min, max)?;
                if !(min <= mode && mode <= max) {
                    return Err(("mode", format!("= {mode}: must lie in [min, max] = [{min}, {max}]")));
                }
                Ok(())
            }
            Dist::Beta { alpha, beta, min, max } => {
                positive("alpha", alpha)?;
                positive("beta", beta)?;
                ordered(min, max)
            }
            Dist::Weibull { shape, scale } => {
                positive("shape", shape)?;
                positive("scale", scale)?;
                if !(scale * gamma(1.0 + 1.0 / shape)).is_finite() {
                    return Err(("shape", format!("= {shape}: too small, the mean scale·Γ(1 + 1/shape) overflows")));
                }
                Ok(())
            }
            Dist::Discrete { ref values, ref weights } => {
                if values.is_empty() {
                    return Err(("values", "must hold at least one value".into()));
                }
                if values.len() != weights.len() {
                    return Err(("weights", format!("has {} entries, values has {}", weights.len(), values.len())));
                }
                if let Some(w) = weights.iter().find(|w| **w < 0.0) {
                    return Err(("weights", format!("contains {w}: weights must be >= 0")));
                }
                let sum: f64 = weights.iter().sum();
                if (sum - 1.0).abs() > 1e-9 {
                    return Err(("weights", format!("sum to {sum}, must sum to 1")));
                }
                Ok(())
            }
        }
    }

    /// The value at probability `u` in (0, 1): the quantile function.
    pub fn quantile(&self, u: f64) -> f64 {
        let std_normal = || Normal::standard();
        match self {
            Dist::Normal { mean, sd } => mean + sd * std_normal().inverse_cdf(u),
            Dist::TruncNormal { mean, sd, min, max } => {
                let n = std_normal();
                let (a, b) = (n.cdf((min - mean) / sd), n.cdf((max - mean) / sd));
                (mean + sd * n.inverse_cdf(a + u * (b - a))).clamp(*min, *max)
            }
            Dist::LogNormal { mean, cov } => {
                let s2 = (1.0 + cov * cov).ln();
                (mean.ln() - 0.5 * s2 + s2.sqrt() * std_normal().inverse_cdf(u)).exp()
            }
            Dist::Uniform { min, max } => min + u * (max - min),
            Dist::Triangular { min, mode, max } => {
                let (a, c, b) = (*min, *mode, *max);
                if u < (c - a) / (b - a) {
                    a + (u * (b - a) * (c - a)).sqrt()
                } else {
                    b - ((1.0 - u) * (b - a) * (b - c)).sqrt()
                }
            }
            Dist::Beta { alpha, beta, min, max } => {
                min + (max - min) * Beta::new(*alpha, *beta).expect("checked > 0").inverse_cdf(u)
            }
            Dist::Weibull { shape, scale } => scale * (-(1.0 - u).ln()).powf(1.0 / shape),
            Dist::Discrete { values, weights } => {
                let mut acc = 0.0;
                for (v, w) in values.iter().zip(weights) {
                    acc += w;
                    if u < acc {
                        return *v;
                    }
                }
                *values.last().expect("non-empty")
            }
        }
    }

    /// The mean: the study's nominal value of a random parameter.
    pub fn mean(&self) -> f64 {
        match self {
            Dist::Normal { mean, .. } | Dist::LogNormal { mean, .. } => *mean,
            Dist::TruncNormal { mean, sd, min, max } => {
                let n = Normal::standard();
                let (a, b) = ((min - mean) / sd, (max - mean) / sd);
                mean + sd * (n.pdf(a) - n.pdf(b)) / (n.cdf(b) - n.cdf(a))
            }
            Dist::Uniform { min, max } => 0.5 * (min + max),
            Dist::Triangular { min, mode, max } => (min + mode + max) / 3.0,
            Dist::Beta { alpha, beta, min, max } => min + (max - min) * alpha / (alpha + beta),
            Dist::Weibull { shape, scale } => scale * gamma(1.0 + 1.0 / shape),
            Dist::Discrete { values, weights } => values.iter().zip(weights).map(|(v, w)| v * w).sum(),
        }
    }

    /// Where its values lie.
    pub fn support(&self) -> Support {
        let closed = |lo: f64, hi: f64| Support { lo, lo_open: false, hi };
        match self {
            Dist::Normal { .. } => closed(f64::NEG_INFINITY, f64::INFINITY),
            Dist::LogNormal { .. } | Dist::Weibull { .. } => Support { lo: 0.0, lo_open: true, hi: f64::INFINITY },
            Dist::TruncNormal { min, max, .. }
            | Dist::Uniform { min, max }
            | Dist::Triangular { min, max, .. }
            | Dist::Beta { min, max, .. } => closed(*min, *max),
            Dist::Discrete { values, .. } => closed(
                values.iter().copied().fold(f64::INFINITY, f64::min),
                values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
        }
    }

    /// A short description for reports, e.g. `lognormal(mean 0.4, cov 0.2)`.
    pub fn describe(&self) -> String {
        match self {
            Dist::Normal { mean, sd } => format!("normal(mean {mean}, sd {sd})"),
            Dist::TruncNormal { mean, sd, min, max } => {
                format!("truncnormal(mean {mean}, sd {sd}, [{min}, {max}])")
            }
            Dist::LogNormal { mean, cov } => format!("lognormal(mean {mean}, cov {cov})"),
            Dist::Uniform { min, max } => format!("uniform[{min}, {max}]"),
            Dist::Triangular { min, mode, max } => format!("triangular({min}, {mode}, {max})"),
            Dist::Beta { alpha, beta, min, max } => format!("beta({alpha}, {beta}) on [{min}, {max}]"),
            Dist::Weibull { shape, scale } => format!("weibull(shape {shape}, scale {scale})"),
            Dist::Discrete { values, weights } => {
                format!("discrete(values {values:?}, weights {weights:?})")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Dist;

    #[test]
    fn validate_names_the_parameter_at_fault() {
        let fault = |d: Dist| d.validate().err().map(|(p, _)| p);
        assert_eq!(fault(Dist::Normal { mean: 1.0, sd: 0.5 }), None);
        assert_eq!(fault(Dist::Normal { mean: 1.0, sd: 0.0 }), Some("sd"));
        assert_eq!(fault(Dist::TruncNormal { mean: 0.0, sd: 1.0, min: 50.0, max: 60.0 }), Some("mean"));
        assert_eq!(fault(Dist::Uniform { min: 2.0, max: 2.0 }), Some("min"));
        assert_eq!(fault(Dist::Triangular { min: 0.0, mode: 3.0, max: 2.0 }), Some("mode"));
        assert_eq!(fault(Dist::Weibull { shape: 1e-3, scale: 1.0 }), Some("shape"));
        assert_eq!(fault(Dist::Discrete { values: vec![], weights: vec![] }), Some("values"));
        assert_eq!(fault(Dist::Discrete { values: vec![1.0, 2.0], weights: vec![0.5, 0.6] }), Some("weights"));
    }
}
