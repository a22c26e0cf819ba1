//! The bounds of the workflows' options, each written once. The options structs
//! ([`crate::analysis::mc::McOptions`], [`crate::analysis::rare::RareOptions`],
//! [`crate::analysis::sensitivity::SensOptions`],
//! [`crate::analysis::rail_test::sampled::SampledOptions`]) check themselves with these in their
//! `check`, which their `run` calls first; the command line and the Python package call the same
//! `check` before they open an output folder, and [`check_threads`] before they build a worker
//! pool (a thread count is not an option of a run but of its pool).
//!
//! In: the values as given. Out: `Ok`, or one [`InputError::BadArgument`] naming the command
//! line's option and the value (`--level 1: must lie in (0, 1)`), exit code 2 on the command
//! line; the Python package names its keywords instead (`railimpact/__init__.py`, `_keywords`).
//! The limits themselves (most threads, the bootstrap's range) are in [`crate::limits`].

use crate::error::InputError;
use crate::kernel::BatchOptions;
use crate::limits::{BOOTSTRAP_MAX, BOOTSTRAP_MIN, MAX_THREADS};

fn bad(arg: String, reason: impl Into<String>) -> InputError {
    InputError::BadArgument { arg, reason: reason.into() }
}

/// `--threads`: at least 1, at most [`MAX_THREADS`]; `None` (every core) is always fine.
pub fn check_threads(threads: Option<usize>) -> Result<(), InputError> {
    match threads {
        Some(0) => Err(bad("--threads 0".into(), "must be >= 1")),
        Some(t) if t > MAX_THREADS => Err(bad(format!("--threads {t}"), format!("must be <= {MAX_THREADS}"))),
        _ => Ok(()),
    }
}

/// The batch options of `--threads` (`None`: rayon's global pool, every core), the count checked
/// first by [`check_threads`].
pub fn batch_with_threads(threads: Option<usize>) -> crate::Result<BatchOptions> {
    check_threads(threads)?;
    Ok(BatchOptions::with_threads(threads)?)
}

/// `--level`: a confidence level, in the open interval (0, 1).
pub fn check_level(level: f64) -> Result<(), InputError> {
    if level > 0.0 && level < 1.0 {
        Ok(())
    } else {
        Err(bad(format!("--level {level}"), "must lie in (0, 1)"))
    }
}

/// `--samples`: at least one.
pub fn check_samples(samples: usize) -> Result<(), InputError> {
    if samples == 0 {
        return Err(bad("--samples 0".into(), "must be >= 1"));
    }
    Ok(())
}

/// What a shard must be, in the words of its refusal.
const SHARD_RULE: &str = "must be K/M with 1 <= K <= M";

/// `--shard K/M`: shard K of M, 1 <= K <= M (`None`: the whole run).
pub fn check_shard(shard: Option<(usize, usize)>) -> Result<(), InputError> {
    match shard {
        Some((k, m)) if !(k >= 1 && k <= m) => Err(bad(format!("--shard {k}/{m}"), SHARD_RULE)),
        _ => Ok(()),
    }
}

/// `--shard K/M` as text: the shard, checked by [`check_shard`]; text that is not two whole
/// numbers around a slash is refused in the same words.
pub fn parse_shard(text: &str) -> Result<(usize, usize), InputError> {
    let parsed = text
        .split_once('/')
        .and_then(|(k, m)| Some((k.trim().parse::<usize>().ok()?, m.trim().parse::<usize>().ok()?)));
    match parsed {
        Some(shard) if check_shard(Some(shard)).is_ok() => Ok(shard),
        _ => Err(bad(format!("--shard {text}"), SHARD_RULE)),
    }
}

/// `--target-cov`: a coefficient of variation, finite and > 0 (`None`: a fixed sample size).
pub fn check_target_cov(target_cov: Option<f64>) -> Result<(), InputError> {
    match target_cov {
        Some(c) if !(c > 0.0 && c.is_finite()) => Err(bad(format!("--target-cov {c}"), "must be > 0")),
        _ => Ok(()),
    }
}

/// `--bootstrap`: between [`BOOTSTRAP_MIN`] and [`BOOTSTRAP_MAX`] resamples.
pub fn check_bootstrap(bootstrap: usize) -> Result<(), InputError> {
    if !(BOOTSTRAP_MIN..=BOOTSTRAP_MAX).contains(&bootstrap) {
        return Err(bad(
            format!("--bootstrap {bootstrap}"),
            format!("must be between {BOOTSTRAP_MIN} and {BOOTSTRAP_MAX}"),
        ));
    }
    Ok(())
}

/// What a `--threshold` must be, in the words of its refusal.
const THRESHOLD_RULE: &str = "must be NAME=VALUE with a finite number";

/// The `--threshold NAME=VALUE` thresholds added to a run: each value finite. (Whether NAME is
/// an output of the study is [`crate::analysis::mc::quantities`]'s to say.)
pub fn check_thresholds(extra: &[(String, f64)]) -> Result<(), InputError> {
    match extra.iter().find(|(_, v)| !v.is_finite()) {
        Some((name, v)) => Err(bad(format!("--threshold {name}={v}"), THRESHOLD_RULE)),
        None => Ok(()),
    }
}

/// `--threshold NAME=VALUE` as text, each checked by [`check_thresholds`]; text that is not a
/// name, `=` and a number is refused in the same words.
pub fn parse_thresholds(args: &[String]) -> Result<Vec<(String, f64)>, InputError> {
    let mut extra = Vec::with_capacity(args.len());
    for t in args {
        let parsed = t.split_once('=').and_then(|(n, v)| Some((n.trim().to_string(), v.trim().parse::<f64>().ok()?)));
        match parsed {
            Some(p) if check_thresholds(std::slice::from_ref(&p)).is_ok() => extra.push(p),
            _ => return Err(bad(format!("--threshold {t}"), THRESHOLD_RULE)),
        }
    }
    Ok(extra)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds() {
        assert!(check_threads(None).is_ok() && check_threads(Some(1)).is_ok());
        assert!(check_threads(Some(MAX_THREADS)).is_ok());
        assert_eq!(check_threads(Some(0)).unwrap_err().to_string(), "--threads 0: must be >= 1");
        assert!(check_threads(Some(MAX_THREADS + 1)).is_err());
        assert!(check_level(0.95).is_ok());
        for l in [0.0, 1.0, -0.5, f64::NAN, f64::INFINITY] {
            assert!(check_level(l).is_err(), "{l}");
        }
        assert_eq!(check_level(1.0).unwrap_err().to_string(), "--level 1: must lie in (0, 1)");
        assert!(check_samples(0).is_err() && check_samples(1).is_ok());
        assert!(check_bootstrap(BOOTSTRAP_MIN).is_ok() && check_bootstrap(BOOTSTRAP_MAX).is_ok());
        assert!(check_bootstrap(BOOTSTRAP_MIN - 1).is_err() && check_bootstrap(BOOTSTRAP_MAX + 1).is_err());
        assert!(check_target_cov(None).is_ok() && check_target_cov(Some(0.1)).is_ok());
        for c in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(check_target_cov(Some(c)).is_err(), "{c}");
        }
    }

    #[test]
    fn shards() {
        assert_eq!(parse_shard("2/8"), Ok((2, 8)));
        assert_eq!(parse_shard(" 1 / 1 "), Ok((1, 1)));
        for text in ["x", "0/2", "1/0", "1", "3/2", "-1/2"] {
            let e = parse_shard(text).unwrap_err().to_string();
            assert_eq!(e, format!("--shard {text}: must be K/M with 1 <= K <= M"));
        }
        assert!(check_shard(None).is_ok() && check_shard(Some((3, 3))).is_ok());
        assert_eq!(check_shard(Some((3, 2))).unwrap_err(), parse_shard("3/2").unwrap_err());
    }

    #[test]
    fn thresholds() {
        let given = ["slip_lading_1_m=0.25".to_string(), " peak_coupler_force_n = 2e6".to_string()];
        let parsed = parse_thresholds(&given).unwrap();
        assert_eq!(parsed, vec![("slip_lading_1_m".into(), 0.25), ("peak_coupler_force_n".into(), 2e6)]);
        for t in ["x", "x=far", "x=inf", "x=NaN"] {
            let e = parse_thresholds(&[t.to_string()]).unwrap_err().to_string();
            assert_eq!(e, format!("--threshold {t}: must be NAME=VALUE with a finite number"));
        }
        assert!(check_thresholds(&[("x".into(), f64::NAN)]).is_err());
    }
}
