//! Long calls run on a worker thread while the calling thread waits without the GIL and
//! checks for Ctrl-C between waits; on KeyboardInterrupt the worker is told to stop (it
//! polls a flag every step) and the interrupt is raised once it has. Short calls run on
//! the calling thread without the GIL (`run_released`).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;
use railcrash_core::Error;

use crate::errors;

const POLL: Duration = Duration::from_millis(50);

/// A call expected to take less than this (s) runs on the calling thread (without the
/// GIL): a worker thread's start and hand-back cost about 0.15 ms a call (measured: half
/// of a single-absorber run through a compiled handle), and Ctrl-C waits at most this long.
const SHORT: f64 = 0.05;

/// `work` without the GIL, interruptible by Ctrl-C: on the calling thread if it is
/// expected (s) to be short, else on a worker (`run_detached`).
pub fn run_released<T: Send>(
    py: Python<'_>,
    expected_seconds: f64,
    work: impl FnOnce(&AtomicBool) -> Result<T, Error> + Send,
) -> PyResult<T> {
    if expected_seconds >= SHORT {
        return run_detached(py, work);
    }
    let cancel = AtomicBool::new(false);
    settle(
        py,
        py.detach(|| catch_unwind(AssertUnwindSafe(|| work(&cancel)))),
    )
}

/// What a call's work came to, as Python sees it: its value, its error, or its panic.
fn settle<T>(py: Python<'_>, outcome: std::thread::Result<Result<T, Error>>) -> PyResult<T> {
    match outcome {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(errors::to_py(py, e)),
        Err(payload) => Err(errors::panic_to_py(py, payload)),
    }
}

pub fn run_detached<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<T, Error> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let outcome = std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel();
        let cancel_ref = &cancel;
        scope.spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(|| work(cancel_ref)));
            let _ = tx.send(r);
        });
        let mut interrupt: Option<PyErr> = None;
        let mut rx = Some(rx);
        loop {
            // The receiver is not Sync: move it into the GIL-free wait and back out.
            let (got, back) = match rx.take() {
                Some(r) => py.detach(move || (r.recv_timeout(POLL), r)),
                None => unreachable!("receiver always returned"),
            };
            rx = Some(back);
            match got {
                Ok(r) => return (r, interrupt),
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    return (
                        Err(Box::new("worker thread ended without a result")
                            as Box<dyn std::any::Any + Send>),
                        interrupt,
                    )
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if interrupt.is_none() {
                        if let Err(e) = py.check_signals() {
                            cancel.store(true, Ordering::Relaxed);
                            interrupt = Some(e);
                        }
                    }
                }
            }
        }
    });
    match outcome {
        (_, Some(interrupt)) => Err(interrupt),
        (outcome, None) => settle(py, outcome),
    }
}
