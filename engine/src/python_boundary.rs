//! What every binding that runs the engine goes through: a panic (which
//! validation is meant to make impossible) becomes an `EngineError` (one of
//! Totter's errors and a `RuntimeError`) instead of a `PanicException`, which
//! `except Exception` would not catch, and a
//! long batch stops when Python's signal handlers raise (Ctrl-C, or the
//! SIGTERM handler of the command line), without changing any result.

use crate::interrupt::{self, Interrupted};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::GILOnceCell;
use pyo3::types::{PyDict, PyType};
use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

/// How often a waiting call lets Python's signal handlers run.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Batches of at most this many updates run without a watcher: they end
/// within about a tenth of a second anyway, and skip a thread's start-up.
pub(crate) const WATCHED_UPDATES: usize = 20_000;

/// `totter._engine.EngineError`, made once: a class defined in Rust cannot
/// have a Python base, so it is made by `type()` from Totter's family
/// (`totter.errors.TotterError`) and `RuntimeError`.
static ENGINE_ERROR: GILOnceCell<Py<PyType>> = GILOnceCell::new();

/// The `EngineError` class (made on first use, by the module's start).
pub(crate) fn engine_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    ENGINE_ERROR
        .get_or_try_init(py, || {
            let family = py.import("totter.errors")?.getattr("TotterError")?;
            let bases = (family, py.get_type::<PyRuntimeError>());
            let body = PyDict::new(py);
            body.set_item("__module__", "totter._engine")?;
            body.set_item(
                "__doc__",
                "An internal error of the native engine (a bug: please report it with the input).",
            )?;
            let made = py
                .get_type::<PyType>()
                .call1(("EngineError", bases, body))?;
            Ok(made.downcast_into::<PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// An `EngineError` saying `message`.
fn engine_error(py: Python<'_>, message: String) -> PyErr {
    match engine_error_type(py) {
        Ok(t) => PyErr::from_type(t.clone(), message),
        Err(e) => e,
    }
}

/// The `EngineError` for a panic's payload.
fn panic_error(py: Python<'_>, payload: Box<dyn Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    engine_error(py, format!("internal engine error: {what}"))
}

/// Runs `work` with the GIL released and any panic caught.
pub(crate) fn guarded<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.allow_threads(|| catch_unwind(AssertUnwindSafe(work)))
        .map_err(|payload| panic_error(py, payload))
}

/// Runs `work` (a batch of about `updates` game updates) with the GIL
/// released and panics caught, stopping it when a Python signal handler
/// raises: the batch runs on a thread of its own while this one wakes every
/// [`SIGNAL_POLL`] to run the handlers (they run only on the main thread),
/// and sets the batch's interrupt request when one raises. The handler's
/// exception is then returned.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    updates: usize,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    if updates <= WATCHED_UPDATES {
        return guarded(py, work);
    }
    let request = Arc::new(AtomicBool::new(false));
    let done = (Mutex::new(false), Condvar::new());
    let (outcome, raised) = std::thread::scope(|scope| {
        let batch = {
            let (request, done) = (Arc::clone(&request), &done);
            scope.spawn(move || {
                let out = catch_unwind(AssertUnwindSafe(|| interrupt::with_request(request, work)));
                *done.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
                done.1.notify_all();
                out
            })
        };
        let mut raised = None;
        loop {
            let finished = py.allow_threads(|| {
                let guard = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (guard, _) = done
                    .1
                    .wait_timeout_while(guard, SIGNAL_POLL, |finished| !*finished)
                    .unwrap_or_else(|e| e.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    request.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
        }
        let outcome = py.allow_threads(|| batch.join());
        (outcome, raised)
    });
    match (outcome, raised) {
        (_, Some(err)) => Err(err),
        (Ok(Ok(value)), None) => Ok(value),
        (Ok(Err(payload)) | Err(payload), None) if payload.is::<Interrupted>() => Err(
            engine_error(py, "the engine's batch was interrupted".into()),
        ),
        (Ok(Err(payload)) | Err(payload), None) => Err(panic_error(py, payload)),
    }
}
