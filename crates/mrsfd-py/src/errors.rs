//! Core errors as Python exceptions, in one place, and the panic boundary: no Rust panic
//! crosses into Python; it becomes an `InternalError` that says it is a bug.

use mrsfd_core::error::MrsfdError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

/// The exception classes, in this order.
pub const NAMES: [&str; 6] = [
    "MrsfdError",
    "InvalidInputError",
    "ContactError",
    "SolverError",
    "InternalError",
    "Interrupted",
];
pub const INVALID: usize = 1;
pub const CONTACT: usize = 2;
pub const SOLVER: usize = 3;
pub const INTERNAL: usize = 4;
pub const INTERRUPTED: usize = 5;

/// Built with `type()` because a class with two bases cannot be declared with
/// `create_exception!`.
static EXCEPTIONS: PyOnceLock<[Py<PyType>; 6]> = PyOnceLock::new();

pub fn exceptions<'py>(py: Python<'py>) -> &'py [Py<PyType>; 6] {
    EXCEPTIONS.get_or_init(py, || {
        let make = |name: &str, bases: Bound<'_, PyTuple>, doc: &str| -> Py<PyType> {
            let ns = PyDict::new(py);
            ns.set_item("__module__", "mrsfd._core").unwrap();
            ns.set_item("__doc__", doc).unwrap();
            py.get_type::<PyType>()
                .call1((name, bases, ns))
                .unwrap()
                .cast_into::<PyType>()
                .unwrap()
                .unbind()
        };
        let one = |t: &Bound<'py, PyType>| PyTuple::new(py, [t.clone()]).unwrap();
        let exception = py.get_type::<pyo3::exceptions::PyException>();
        let value_error = py.get_type::<pyo3::exceptions::PyValueError>();
        let keyboard = py.get_type::<pyo3::exceptions::PyKeyboardInterrupt>();
        let base = make("MrsfdError", one(&exception), "Base class of mrsfd errors.");
        let b = base.bind(py).clone();
        let invalid = make(
            "InvalidInputError",
            PyTuple::new(py, [b.clone(), value_error]).unwrap(),
            "A model, schedule or option field is out of range.",
        );
        let contact = make(
            "ContactError",
            one(&b),
            "The journal touched the damper ring (h <= 0).",
        );
        let solver = make(
            "SolverError",
            one(&b),
            "The integrator, the journal solve or the shooting failed, or the state blew up.",
        );
        let internal = make(
            "InternalError",
            one(&b),
            "A bug in mrsfd (a Rust panic caught at the binding); please report it.",
        );
        // Not an MrsfdError: `except Exception` must not swallow Ctrl-C.
        let interrupted = make(
            "Interrupted",
            one(&keyboard),
            "Ctrl-C (or a cancel token) stopped a long call; `partial` holds what was finished.",
        );
        [base, invalid, contact, solver, internal, interrupted]
    })
}

pub fn raise(index: usize, msg: String) -> PyErr {
    Python::attach(|py| PyErr::from_type(exceptions(py)[index].bind(py).clone(), msg))
}

pub fn to_py(e: MrsfdError) -> PyErr {
    let msg = e.to_string();
    match e {
        MrsfdError::InvalidInput { .. } => raise(INVALID, msg),
        MrsfdError::Contact {
            time_s,
            y_d_m,
            z_d_m,
            radius_m,
            clearance_m,
        } => contact_error(msg, time_s, [y_d_m, z_d_m], radius_m, clearance_m),
        MrsfdError::Cancelled { .. } => raise(INTERRUPTED, msg),
        MrsfdError::JournalVelocity { .. }
        | MrsfdError::Diverged { .. }
        | MrsfdError::Solver { .. }
        | MrsfdError::PeriodicOrbit { .. } => raise(SOLVER, msg),
    }
}

/// A `ContactError` carrying where it happened: `time_s` (None outside a run, as for a film
/// force asked for by itself), `position_m` (y_D, z_D), `radius_m` |r_D| and `clearance_m`.
fn contact_error(
    msg: String,
    time_s: f64,
    position_m: [f64; 2],
    radius_m: f64,
    clearance_m: f64,
) -> PyErr {
    Python::attach(|py| {
        let err = PyErr::from_type(exceptions(py)[CONTACT].bind(py).clone(), msg);
        let value = err.value(py);
        let time = time_s.is_finite().then_some(time_s);
        let set = value
            .setattr("time_s", time)
            .and_then(|_| value.setattr("position_m", (position_m[0], position_m[1])))
            .and_then(|_| value.setattr("radius_m", radius_m))
            .and_then(|_| value.setattr("clearance_m", clearance_m));
        match set {
            Ok(()) => err,
            Err(e) => e,
        }
    })
}

pub fn invalid(field: &str, allowed: &str) -> PyErr {
    raise(INVALID, format!("invalid {field}: {allowed}"))
}

/// "<repr of the value> (allowed: <allowed>)", in the core's wording.
pub(crate) fn given(v: &Bound<'_, PyAny>, allowed: &str) -> String {
    let shown = v
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "the value".into());
    format!("{shown} (allowed: {allowed})")
}

/// Boundaries active anywhere in the process: while one is, panics are recorded, not printed.
static ACTIVE: AtomicUsize = AtomicUsize::new(0);
/// The last panic's message and location, for the `InternalError`.
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);
static HOOK: Once = Once::new();

/// A panic inside a boundary (on any thread: rayon workers too) is kept for the error message
/// instead of being printed with a backtrace; elsewhere the previous hook runs as before.
fn install_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if ACTIVE.load(Ordering::SeqCst) > 0 {
                let location = info
                    .location()
                    .map(|l| format!(" at {}:{}", l.file(), l.line()))
                    .unwrap_or_default();
                let message = payload_text(info.payload());
                if let Ok(mut last) = LAST_PANIC.lock() {
                    *last = Some(format!("{message}{location}"));
                }
            } else {
                previous(info);
            }
        }));
    });
}

fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

/// The `InternalError` for a caught panic.
pub fn internal_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let detail = LAST_PANIC
        .lock()
        .ok()
        .and_then(|mut last| last.take())
        .unwrap_or_else(|| payload_text(payload));
    raise(
        INTERNAL,
        format!(
            "internal error in mrsfd {} (a bug, not a problem with your input): {detail}. \
             Please report it with the model, schedules and options that triggered it.",
            env!("CARGO_PKG_VERSION")
        ),
    )
}

struct Active;

impl Active {
    fn enter() -> Self {
        install_hook();
        ACTIVE.fetch_add(1, Ordering::SeqCst);
        Active
    }
}

impl Drop for Active {
    fn drop(&mut self) {
        ACTIVE.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Run the body of a Python-callable function; a panic anywhere inside becomes an
/// `InternalError` instead of a `PanicException` and a backtrace on stderr.
pub fn boundary<T>(body: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    let _active = Active::enter();
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(result) => result,
        Err(payload) => Err(internal_error(payload.as_ref())),
    }
}
