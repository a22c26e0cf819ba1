//! Progress of a long command on standard error: a bar on a terminal; under a scheduler or any
//! other non-terminal (Slurm, Kubernetes, a pipe), a plain line every few seconds with the cases
//! done, the rate and the time left, which a log file keeps readable. Nothing with `--quiet`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between two plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(5);

pub enum Progress {
    Bar(ProgressBar),
    Lines { total: u64, done: AtomicU64, started: Instant, last: Mutex<Instant> },
    Quiet,
}

impl Progress {
    /// Progress of `total` cases.
    pub fn new(total: usize, quiet: bool) -> Progress {
        if quiet {
            return Progress::Quiet;
        }
        if std::io::stderr().is_terminal() {
            let b = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {elapsed} (eta {eta})").expect("template"),
            );
            return Progress::Bar(b);
        }
        let now = Instant::now();
        Progress::Lines { total: total as u64, done: AtomicU64::new(0), started: now, last: Mutex::new(now) }
    }

    /// Progress of a count not known in advance (model runs of a rare-event run): a spinner on a
    /// terminal, plain lines without a time left otherwise.
    pub fn open_ended(quiet: bool) -> Progress {
        if quiet {
            return Progress::Quiet;
        }
        if std::io::stderr().is_terminal() {
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            b.set_style(ProgressStyle::with_template("{spinner} {pos} model runs  {elapsed}").expect("template"));
            return Progress::Bar(b);
        }
        let now = Instant::now();
        Progress::Lines { total: 0, done: AtomicU64::new(0), started: now, last: Mutex::new(now) }
    }

    /// `k` more cases are done (called from worker threads).
    pub fn inc(&self, k: usize) {
        match self {
            Progress::Bar(b) => b.inc(k as u64),
            Progress::Lines { total, done, started, last } => {
                let done = done.fetch_add(k as u64, Ordering::Relaxed) + k as u64;
                let Ok(mut last) = last.lock() else { return };
                if last.elapsed() < LINE_EVERY {
                    return;
                }
                *last = Instant::now();
                let secs = started.elapsed().as_secs_f64();
                let rate = done as f64 / secs.max(1e-9);
                if *total == 0 {
                    eprintln!("progress: {done} model runs, {rate:.1} runs/s");
                    return;
                }
                let left = total.saturating_sub(done) as f64 / rate.max(1e-9);
                eprintln!(
                    "progress: {done}/{total} cases ({:.1} %), {rate:.1} cases/s, about {left:.0} s left",
                    100.0 * done as f64 / (*total).max(1) as f64
                );
            }
            Progress::Quiet => {}
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}
