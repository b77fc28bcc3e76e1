//! Long work (a run, a sweep) on a worker thread while the calling thread waits with the GIL
//! released: other Python threads run meanwhile. Every 50 ms the caller takes the GIL back
//! to check for Ctrl-C (which asks the solvers to stop, through
//! [`Progress::cancelled`], and raises `KeyboardInterrupt` once they have) and to tell the
//! progress callback, if any, how far the work has got. The worker never touches Python.

use crate::errors::InternalError;
use emsopt_core::progress::Progress;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::sync::Mutex;
use std::time::Duration;

/// How often the waiting thread looks at signals and progress.
const POLL: Duration = Duration::from_millis(50);

/// The worker's stack: the CLI's main thread has 8 MiB; the solvers need far less.
const STACK_BYTES: usize = 64 << 20;

/// What the worker reports and the waiter reads.
#[derive(Default)]
pub struct Watch {
    stop: AtomicBool,
    done: AtomicU64,
    total: AtomicU64,
    what: Mutex<String>,
}

impl Progress for Watch {
    fn start(&self, what: &str, total: u64) {
        if let Ok(mut w) = self.what.lock() {
            what.clone_into(&mut w);
        }
        self.total.store(total, Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
    }

    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }

    fn cancelled(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

impl Watch {
    fn snapshot(&self) -> (String, u64, u64) {
        let what = self.what.lock().map(|w| w.clone()).unwrap_or_default();
        (
            what,
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

/// Runs `work` on a worker thread with the GIL released; `progress`, when given, is called
/// as `progress(what: str, done: int, total: int)` (total 0: not known) on the calling
/// thread whenever the work moved on. Ctrl-C, or an exception from `progress`, stops the
/// work and is raised once it has stopped.
pub fn detached<T: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Watch) -> T + Send,
) -> PyResult<T> {
    let watch = Watch::default();
    let (tx, mut rx) = channel::<()>();
    std::thread::scope(|s| {
        let w = &watch;
        let worker = std::thread::Builder::new()
            .name("emsopt".into())
            .stack_size(STACK_BYTES)
            .spawn_scoped(s, move || {
                let out = catch_unwind(AssertUnwindSafe(|| work(w)));
                let _ = tx.send(());
                out
            })
            .map_err(|e| InternalError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut raised: Option<PyErr> = None;
        let mut shown: Option<(String, u64, u64)> = None;
        loop {
            // The receiver is Send, not Sync: it goes into the GIL-free wait and comes back.
            let (finished, back) = py.detach(move || {
                let timed_out = matches!(rx.recv_timeout(POLL), Err(RecvTimeoutError::Timeout));
                (!timed_out, rx)
            });
            rx = back;
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    raised = Some(e);
                }
            }
            if raised.is_none() {
                if let Some(cb) = progress {
                    let now = watch.snapshot();
                    if !now.0.is_empty() && shown.as_ref() != Some(&now) {
                        if let Err(e) = cb.call1(now.clone()) {
                            raised = Some(e);
                        }
                        shown = Some(now);
                    }
                }
            }
            if raised.is_some() {
                watch.stop.store(true, Ordering::Relaxed);
            }
            if finished {
                break;
            }
        }
        let out = worker.join();
        if let Some(e) = raised {
            return Err(e);
        }
        match out {
            Ok(Ok(t)) => Ok(t),
            Ok(Err(p)) | Err(p) => {
                let what = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                Err(InternalError::new_err(format!(
                    "internal error (please report): {what}"
                )))
            }
        }
    })
}
