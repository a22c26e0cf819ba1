//! The worker pools of this process: one per thread count, built lazily and rebuilt after a
//! `fork`.
//!
//! rayon's global pool must not be used from an extension module: a process forked after the
//! pool's threads started (multiprocessing's fork start method) inherits the pool's state but
//! none of its threads, and its first parallel call waits forever. A pool here is keyed by the
//! process id; a child sees another id and builds its own (the parent's, whose threads it does
//! not have, is leaked rather than dropped, so nothing waits on them).

use railimpact::kernel::BatchOptions;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

struct Pools {
    pid: u32,
    pools: Vec<(usize, Arc<rayon::ThreadPool>)>,
}

static POOLS: Mutex<Option<Pools>> = Mutex::new(None);

/// Threads when none are asked for: every core this process may use.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The pool of `threads` workers of this process.
pub fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, railimpact::Error> {
    let pid = std::process::id();
    let mut guard = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if guard.as_ref().is_some_and(|p| p.pid != pid) {
        // Forked: the parent's pools have no threads in this process.
        std::mem::forget(guard.take());
    }
    let pools = guard.get_or_insert_with(|| Pools { pid, pools: Vec::new() });
    if let Some((_, p)) = pools.pools.iter().find(|(t, _)| *t == threads) {
        return Ok(p.clone());
    }
    let built = BatchOptions::with_threads(Some(threads))?;
    let p = built.pool.expect("with_threads(Some) builds a pool");
    pools.pools.push((threads, p.clone()));
    Ok(p)
}

/// Batch options on this process's pool of `threads` workers (`None`: [`default_threads`]),
/// checked by the library's check of `--threads` (`railimpact::analysis::options::check_threads`),
/// with a cancel flag of their own (set on Ctrl-C by [`crate::workflows`]).
pub fn batch(threads: Option<usize>) -> pyo3::PyResult<BatchOptions> {
    railimpact::analysis::options::check_threads(threads).map_err(crate::input_err)?;
    let t = threads.unwrap_or_else(default_threads);
    Ok(BatchOptions {
        pool: Some(pool(t).map_err(crate::to_py)?),
        cancel: Some(Arc::new(AtomicBool::new(false))),
        ..BatchOptions::default()
    })
}
