//! Long calls run on a worker thread while the calling thread waits without the GIL and
//! checks for Ctrl-C between waits; on KeyboardInterrupt the worker is told to stop (it
//! polls a flag between samples) and the interrupt is raised once it has.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;
use railcrash_core::Error;

use crate::errors;

const POLL: Duration = Duration::from_millis(50);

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
        (Ok(Ok(v)), None) => Ok(v),
        (Ok(Err(e)), None) => Err(errors::to_py(py, e)),
        (Err(payload), None) => Err(errors::panic_to_py(py, payload)),
    }
}
