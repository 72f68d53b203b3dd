//! Ctrl-C for long calls. The core runs on a worker thread while the calling thread, with the
//! GIL released, checks Python's signals every `POLL`; a signal raises the run's cancel flag,
//! which the integrator polls after every step, so the call ends within one step of it and
//! raises `Interrupted` (a `KeyboardInterrupt`) with what was finished in `partial`.
//!
//! Why a worker thread: Python runs signal handlers only on its main thread, between
//! bytecodes; a main thread busy in Rust would see Ctrl-C only when the run ends.

use crate::errors::{exceptions, internal_error, to_py, INTERRUPTED};
use mrsfd_core::{Cancel, MrsfdError};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

/// How often the waiting thread looks for a signal: 50 GIL round trips a second, nothing
/// against a run, and well inside the 0.5 s a user waits for Ctrl-C to act.
const POLL: Duration = Duration::from_millis(20);

/// A cancel flag that Python code can raise, shared by the calls it is passed to (the phase
/// sweep gives one to all its threads and raises it on Ctrl-C). It is one cancellation: once
/// raised (by `cancel()`, or by a Ctrl-C during a call that holds it) it stays raised, and
/// every later call given it stops at once; take a new token for new work.
#[pyclass(module = "mrsfd._core", name = "CancelToken", frozen)]
pub struct CancelToken {
    pub inner: Cancel,
}

#[pymethods]
impl CancelToken {
    #[new]
    fn new() -> Self {
        CancelToken {
            inner: Cancel::new(),
        }
    }

    /// Stop every call that holds this token at its next integration step.
    fn cancel(&self) {
        self.inner.cancel();
    }

    #[getter]
    fn cancelled(&self) -> bool {
        self.inner.is_cancelled()
    }
}

/// The token's flag, or a fresh one for this call alone.
pub fn cancel_of(token: Option<PyRef<'_, CancelToken>>) -> Cancel {
    token.map_or_else(Cancel::new, |t| t.inner.clone())
}

/// How a call ended: the work's value, and the exception a signal handler raised, if one did.
pub struct Finished<T> {
    pub value: T,
    pub signal: Option<PyErr>,
}

/// Run `work` on a worker thread; raise `cancel` when a signal handler raises. A panic in the
/// worker (or in a rayon thread under it) comes back as an `InternalError`.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &Cancel,
    work: impl FnOnce() -> T + Send,
) -> PyResult<Finished<T>> {
    let mut signal: Option<PyErr> = None;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, wait) = channel();
            scope.spawn(move || {
                let _ = done.send(catch_unwind(AssertUnwindSafe(work)));
            });
            loop {
                match wait.recv_timeout(POLL) {
                    Ok(outcome) => return outcome,
                    Err(RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                signal = Some(e);
                                cancel.cancel();
                            }
                        }
                    }
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(Box::new("the worker thread ended without a result")
                            as Box<dyn std::any::Any + Send>)
                    }
                }
            }
        })
    });
    match outcome {
        Ok(value) => Ok(Finished { value, signal }),
        Err(payload) => Err(internal_error(payload.as_ref())),
    }
}

/// After a signal, how long `interruptible_owned` waits for the work to see the cancel flag.
const GRACE: Duration = Duration::from_millis(100);

/// `interruptible` for work that owns its data and may sit in one step that cannot look at
/// the cancel flag for long (one dense eigenproblem of a 200-element shaft takes a minute):
/// after a signal it waits at most `GRACE`, then returns `value: None` and leaves the worker
/// to end on its own at its next check, its result dropped.
pub fn interruptible_owned<T: Send + 'static>(
    py: Python<'_>,
    cancel: &Cancel,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<Finished<Option<T>>> {
    let (done, wait) = channel();
    std::thread::spawn(move || {
        let _ = done.send(catch_unwind(AssertUnwindSafe(work)));
    });
    let (outcome, signal) = py.detach(move || {
        let mut signal: Option<PyErr> = None;
        let mut deadline = None;
        loop {
            match wait.recv_timeout(POLL) {
                Ok(outcome) => return (Some(outcome), signal),
                Err(RecvTimeoutError::Timeout) => {
                    if signal.is_none() {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            signal = Some(e);
                            cancel.cancel();
                            deadline = Some(std::time::Instant::now() + GRACE);
                        }
                    }
                    if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
                        return (None, signal);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let lost = Box::new("the worker thread ended without a result");
                    return (Some(Err(lost as Box<dyn std::any::Any + Send>)), signal);
                }
            }
        }
    });
    match outcome {
        Some(Ok(value)) => Ok(Finished {
            value: Some(value),
            signal,
        }),
        Some(Err(payload)) => Err(internal_error(payload.as_ref())),
        None => Ok(Finished {
            value: None,
            signal,
        }),
    }
}

/// The exception for an interrupted call: `Interrupted(message)` with `partial` set, when the
/// signal handler raised `KeyboardInterrupt` (the default) or the token was raised; whatever
/// else a custom handler raised is passed on as it is.
pub fn interrupted(
    py: Python<'_>,
    signal: Option<PyErr>,
    message: String,
    partial: Option<Bound<'_, PyAny>>,
) -> PyErr {
    if let Some(e) = &signal {
        if !e.is_instance_of::<PyKeyboardInterrupt>(py) {
            return signal.unwrap();
        }
    }
    let err = PyErr::from_type(exceptions(py)[INTERRUPTED].bind(py).clone(), message);
    let value = err.value(py);
    let _ = value.setattr("partial", partial.map_or_else(|| py.None(), |p| p.unbind()));
    err
}

/// The value of a single run (a simulation, a passage time), or `Interrupted` if it was
/// cancelled or a signal came, even one that arrived as the run ended: it is never lost.
pub fn one_run<T>(py: Python<'_>, run: Finished<mrsfd_core::Result<T>>) -> PyResult<T> {
    match run.value {
        Err(e) if run.signal.is_some() || matches!(e, MrsfdError::Cancelled { .. }) => {
            Err(interrupted(py, run.signal, e.to_string(), None))
        }
        Ok(_) if run.signal.is_some() => {
            Err(interrupted(py, run.signal, "interrupted".into(), None))
        }
        other => other.map_err(to_py),
    }
}
