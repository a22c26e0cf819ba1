//! Input distributions: parsed from an inline table of a study file
//! (`{ dist = "normal", mean = 6.0, sd = 1.0 }`), checked, and sampled by their quantile function
//! (inverse CDF, statrs), so that plain random sampling, Latin hypercube and the Gaussian copula
//! all turn a uniform `u` in (0, 1) into a value the same way.

use statrs::distribution::{Beta, Continuous, ContinuousCDF, Normal};
use statrs::function::gamma::gamma;
use toml::{Table, Value};

/// A distribution of one scalar parameter (in the parameter's file unit).
#[derive(Debug, Clone, PartialEq)]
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

/// Why a distribution table is bad: the sub-key (e.g. `sd`) and the reason.
pub type DistError = (String, String);

fn num(t: &Table, key: &str) -> Result<f64, DistError> {
    match t.get(key) {
        None => Err((key.into(), "missing".into())),
        Some(Value::Integer(i)) => Ok(*i as f64),
        Some(Value::Float(x)) if x.is_finite() => Ok(*x),
        Some(v) => Err((key.into(), format!("= {v}: must be a finite number"))),
    }
}

fn positive(t: &Table, key: &str) -> Result<f64, DistError> {
    let v = num(t, key)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err((key.into(), format!("= {v}: must be > 0")))
    }
}

fn numbers(t: &Table, key: &str) -> Result<Vec<f64>, DistError> {
    let arr = match t.get(key) {
        Some(Value::Array(a)) if !a.is_empty() => a,
        Some(v) => return Err((key.into(), format!("= {v}: must be a non-empty array of numbers"))),
        None => return Err((key.into(), "missing".into())),
    };
    arr.iter()
        .map(|v| match v {
            Value::Integer(i) => Ok(*i as f64),
            Value::Float(x) if x.is_finite() => Ok(*x),
            _ => Err((key.into(), format!("= {}: must be an array of finite numbers", Value::Array(arr.clone())))),
        })
        .collect()
}

impl Dist {
    /// Parses `{ dist = "...", ... }`; unknown keys are errors.
    pub fn parse(t: &Table) -> Result<Dist, DistError> {
        let kind = match t.get("dist") {
            Some(Value::String(s)) => s.as_str(),
            Some(v) => return Err(("dist".into(), format!("= {v}: must be a string"))),
            None => return Err(("dist".into(), "missing".into())),
        };
        let known: &[&str] = match kind {
            "normal" => &["mean", "sd"],
            "truncnormal" => &["mean", "sd", "min", "max"],
            "lognormal" => &["mean", "cov"],
            "uniform" => &["min", "max"],
            "triangular" => &["min", "mode", "max"],
            "beta" => &["alpha", "beta", "min", "max"],
            "weibull" => &["shape", "scale"],
            "discrete" => &["values", "weights"],
            other => {
                return Err((
                    "dist".into(),
                    format!(
                        "= \"{other}\": unknown; one of normal, truncnormal, lognormal, uniform, triangular, beta, weibull, discrete"
                    ),
                ))
            }
        };
        if let Some(k) = t.keys().find(|k| *k != "dist" && !known.contains(&k.as_str())) {
            return Err((k.clone(), format!("unknown key for dist = \"{kind}\" (known: {})", known.join(", "))));
        }
        let ordered = |lo: f64, hi: f64| -> Result<(), DistError> {
            if lo < hi {
                Ok(())
            } else {
                Err(("min".into(), format!("= {lo}: must be < max = {hi}")))
            }
        };
        let d = match kind {
            "normal" => Dist::Normal { mean: num(t, "mean")?, sd: positive(t, "sd")? },
            "truncnormal" => {
                let (mean, sd, min, max) = (num(t, "mean")?, positive(t, "sd")?, num(t, "min")?, num(t, "max")?);
                ordered(min, max)?;
                // Far in the upper tail both CDF values round to (nearly) 1 and the quantiles and
                // the mean are lost (the mean came out NaN, reported as a NaN the file never had).
                let n = Normal::standard();
                let (a, b) = (n.cdf((min - mean) / sd), n.cdf((max - mean) / sd));
                if b - a <= 1e-10 * b {
                    return Err((
                        "mean".into(),
                        format!(
                            "= {mean}: [min, max] = [{min}, {max}] lies too far in the tail of normal(mean {mean}, sd {sd}) (or is too narrow) to be sampled accurately; move the mean towards the interval or use uniform"
                        ),
                    ));
                }
                Dist::TruncNormal { mean, sd, min, max }
            }
            "lognormal" => Dist::LogNormal { mean: positive(t, "mean")?, cov: positive(t, "cov")? },
            "uniform" => {
                let (min, max) = (num(t, "min")?, num(t, "max")?);
                ordered(min, max)?;
                Dist::Uniform { min, max }
            }
            "triangular" => {
                let (min, mode, max) = (num(t, "min")?, num(t, "mode")?, num(t, "max")?);
                ordered(min, max)?;
                if !(min <= mode && mode <= max) {
                    return Err(("mode".into(), format!("= {mode}: must lie in [min, max] = [{min}, {max}]")));
                }
                Dist::Triangular { min, mode, max }
            }
            "beta" => {
                let (alpha, beta, min, max) =
                    (positive(t, "alpha")?, positive(t, "beta")?, num(t, "min")?, num(t, "max")?);
                ordered(min, max)?;
                Dist::Beta { alpha, beta, min, max }
            }
            "weibull" => {
                let (shape, scale) = (positive(t, "shape")?, positive(t, "scale")?);
                let m = scale * gamma(1.0 + 1.0 / shape);
                if !m.is_finite() {
                    return Err((
                        "shape".into(),
                        format!("= {shape}: too small, the mean scale·Γ(1 + 1/shape) overflows"),
                    ));
                }
                Dist::Weibull { shape, scale }
            }
            _ => {
                let (values, weights) = (numbers(t, "values")?, numbers(t, "weights")?);
                if values.len() != weights.len() {
                    return Err((
                        "weights".into(),
                        format!("has {} entries, values has {}", weights.len(), values.len()),
                    ));
                }
                if let Some(w) = weights.iter().find(|w| **w < 0.0) {
                    return Err(("weights".into(), format!("contains {w}: weights must be >= 0")));
                }
                let sum: f64 = weights.iter().sum();
                if (sum - 1.0).abs() > 1e-9 {
                    return Err(("weights".into(), format!("sum to {sum}, must sum to 1")));
                }
                Dist::Discrete { values, weights }
            }
        };
        Ok(d)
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
