//! `run`, `rare` and `sensitivity` as the command line runs them (`src/commands.rs`): the same
//! options, the same checks (each options struct's `check`, the library's one place for their
//! bounds, `railimpact::analysis::options`) and the same folders. Each returns the folder it wrote; the Python side reads its
//! tables back. The kernel runs with the lock released and on this process's pool
//! ([`crate::pool`]); the whole workflow is installed in that pool, so nothing of it touches
//! rayon's global pool. The workflow runs on a thread of its own while this thread, holding the
//! interpreter's lock only to look, checks for signals every [`POLL`]: on Ctrl-C it sets the
//! batch's cancel flag, the library starts no further chunk of cases and returns
//! `Error::Cancelled` before it writes anything (a Monte Carlo run keeps its checkpoint of the
//! chunks that finished, so the same call resumes it), and KeyboardInterrupt is raised once the
//! workflow's thread has ended.

use crate::{input_err, to_py, PyStudy};
use pyo3::prelude::*;
use railimpact::analysis::mc::{self, checkpoint};
use railimpact::analysis::{rare as rare_mod, sensitivity as sens};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::mpsc::RecvTimeoutError;
use std::time::Duration;

/// How often the waiting thread checks for signals.
const POLL: Duration = Duration::from_millis(50);

/// Runs `f` inside the pool of `batch` on a thread of its own, the lock released, while this
/// thread checks for signals; a Ctrl-C cancels it (see the module's text), a panic becomes a
/// RuntimeError.
pub(crate) fn released<T: Send>(
    py: Python<'_>,
    batch: &railimpact::kernel::BatchOptions,
    f: impl FnOnce() -> railimpact::Result<T> + Send,
) -> PyResult<T> {
    let pool = batch.pool.clone().expect("a pool of this process");
    let cancel = batch.cancel.clone().expect("a cancel flag of its own");
    let (ran, interrupt) = std::thread::scope(|scope| {
        // The worker sends its result the moment it has one, so the wait below ends then, not at
        // the next poll (a short evaluation would otherwise wait up to POLL for nothing).
        let (done, mut result) = std::sync::mpsc::channel();
        scope.spawn(move || {
            let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| pool.install(f)));
            let _ = done.send(ran);
        });
        let mut interrupt = None;
        let ran = loop {
            // The receiver is moved into the wait and back (it is Send, not Sync).
            let (got, back) = py.detach(move || (result.recv_timeout(POLL), result));
            result = back;
            match got {
                Ok(ran) => break ran,
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break Err(Box::new("the worker ended without a result") as _),
            }
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
        };
        (ran, interrupt)
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    match ran {
        Ok(r) => r.map_err(to_py),
        Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err("railimpact: internal error (a bug): a panic")),
    }
}

/// `railimpact run`: Monte Carlo over the study's random inputs into `out`.
#[pyfunction]
#[pyo3(signature = (study, out, samples, seed=1, level=0.95, thresholds=Vec::new(), threads=None, shard=None, target_cov=None))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    study: &PyStudy,
    out: PathBuf,
    samples: usize,
    seed: u64,
    level: f64,
    thresholds: Vec<(String, f64)>,
    threads: Option<usize>,
    shard: Option<(usize, usize)>,
    target_cov: Option<f64>,
) -> PyResult<PathBuf> {
    let batch = crate::pool::batch(threads)?;
    let mut opts = mc::McOptions {
        samples,
        seed,
        shard,
        target_cov,
        level,
        extra_thresholds: thresholds,
        batch: batch.clone(),
        checkpoint: None,
    };
    opts.check(&study.study).map_err(input_err)?;
    let tx = railimpact::io::OutputDir::begin(&out).map_err(to_py)?;
    let ck = checkpoint::folder_for(&out).map_err(to_py)?;
    opts.checkpoint = Some(ck.clone());
    let s = &study.study;
    released(py, &batch, || {
        let result = mc::run(s, &opts, &|_| {})?;
        mc::write_run(tx, &result)?;
        checkpoint::remove(&ck)
    })?;
    py.check_signals()?;
    Ok(out)
}

// The default of `rare`'s max_undecided_share, written as a literal so that the signature Python
// sees (and mypy's stubtest checks) shows it.
const _: () = assert!(rare_mod::MAX_UNDECIDED_SHARE == 0.01);

/// `railimpact rare`: subset simulation of `P(quantity > threshold)` into `out`.
#[pyfunction]
#[pyo3(signature = (study, out, quantity, threshold, seed=1, per_level=2000, p0=0.1, level=0.95, max_levels=20, threads=None, max_undecided_share=0.01))]
#[allow(clippy::too_many_arguments)]
pub fn rare(
    py: Python<'_>,
    study: &PyStudy,
    out: PathBuf,
    quantity: String,
    threshold: f64,
    seed: u64,
    per_level: usize,
    p0: f64,
    level: f64,
    max_levels: usize,
    threads: Option<usize>,
    max_undecided_share: f64,
) -> PyResult<PathBuf> {
    let batch = crate::pool::batch(threads)?;
    let opts = rare_mod::RareOptions {
        quantity: quantity.clone(),
        threshold,
        seed,
        per_level,
        p0,
        level,
        max_levels,
        max_undecided_share,
        batch: batch.clone(),
        rail_test: None,
    };
    opts.check(&study.study).map_err(input_err)?;
    let tx = railimpact::io::OutputDir::begin(&out).map_err(to_py)?;
    let mut command = format!(
        "railimpact rare {} --quantity {quantity} --threshold {threshold} --seed {seed} --per-level {per_level} --p0 {p0} --level {level} --max-levels {max_levels}",
        study.study.file
    );
    if max_undecided_share != rare_mod::MAX_UNDECIDED_SHARE {
        command.push_str(&format!(" --max-undecided-share {max_undecided_share}"));
    }
    for s in &study.overrides {
        command.push_str(&format!(" --set '{s}'"));
    }
    command.push_str(&format!(" --out {}", out.display()));
    let s = &study.study;
    released(py, &batch, || {
        let result = rare_mod::run(s, &opts, &|_| {})?;
        rare_mod::write_rare(tx, &result, &command)
    })?;
    py.check_signals()?;
    Ok(out)
}

/// `railimpact sensitivity`: Sobol' indices by Saltelli's scheme into `out`.
#[pyfunction]
#[pyo3(signature = (study, out, samples, seed=1, bootstrap=1000, level=0.95, thresholds=Vec::new(), threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sensitivity(
    py: Python<'_>,
    study: &PyStudy,
    out: PathBuf,
    samples: usize,
    seed: u64,
    bootstrap: usize,
    level: f64,
    thresholds: Vec<(String, f64)>,
    threads: Option<usize>,
) -> PyResult<PathBuf> {
    let batch = crate::pool::batch(threads)?;
    let opts =
        sens::SensOptions { samples, seed, bootstrap, level, extra_thresholds: thresholds, batch: batch.clone() };
    opts.check(&study.study).map_err(input_err)?;
    let tx = railimpact::io::OutputDir::begin(&out).map_err(to_py)?;
    let s = &study.study;
    released(py, &batch, || {
        let result = sens::run(s, &opts, &|_| {})?;
        sens::write_report(tx, &result)
    })?;
    py.check_signals()?;
    Ok(out)
}
