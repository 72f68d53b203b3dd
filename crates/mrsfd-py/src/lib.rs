//! `mrsfd._core`: converts Python dicts and NumPy arrays to mrsfd-core types and maps core
//! errors to Python exceptions. No numerics here. Every function runs inside the panic
//! boundary (`errors::boundary`); the long ones on a worker thread that Ctrl-C can stop
//! (`interrupt::interruptible`).

// mimalloc keeps freed memory for the next allocation; glibc's allocator handed the
// megabytes of each eigenproblem back to the kernel and faulted them in again at the next,
// a third of a 200-element `rotor show` in the kernel (docs/theory/multi-dof.md §10.1).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod batch;
mod convert;
mod errors;
mod general;
mod interrupt;
mod response;
mod rotor;
mod run;
mod search;
mod table;

use convert::{current_from, model_from, model_to, options_from, speed_from};
use errors::{boundary, exceptions, invalid, to_py, NAMES};
use interrupt::{interruptible, CancelToken};
use mrsfd_core::linear::critical_speeds as core_critical_speeds;
use mrsfd_core::{Cancel, Film, FilmQuadrature};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

#[pyfunction]
fn default_model(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    boundary(|| model_to(py, &mrsfd_core::Model::article()))
}

#[pyfunction]
fn validate_model(model: &Bound<'_, PyAny>) -> PyResult<()> {
    boundary(|| model_from(model).map(|_| ()))
}

#[pyfunction]
fn validate_speed(speed: &Bound<'_, PyAny>) -> PyResult<()> {
    boundary(|| speed_from(speed).map(|_| ()))
}

#[pyfunction]
fn validate_current(current: &Bound<'_, PyAny>) -> PyResult<()> {
    boundary(|| current_from(current).map(|_| ()))
}

#[pyfunction]
#[pyo3(signature = (options=None))]
fn validate_options(options: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    boundary(|| options_from(options).map(|_| ()))
}

#[pyfunction]
fn critical_speeds<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let c = core_critical_speeds(&model_from(model)?).map_err(to_py)?;
        let out = PyDict::new(py);
        out.set_item("free_rad_s", c.free_rad_s)?;
        out.set_item("locked_rad_s", c.locked_rad_s)?;
        Ok(out)
    })
}

#[pyfunction]
#[pyo3(signature = (model, current_a, position_m, velocity_m_s, arc_points=None, edge_points=None))]
fn film_force<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    current_a: f64,
    position_m: (f64, f64),
    velocity_m_s: (f64, f64),
    arc_points: Option<usize>,
    edge_points: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let m = model_from(model)?;
        mrsfd_core::schedule::current_in_range("current_a", current_a).map_err(to_py)?;
        // The film force checks the state too, but names it "journal state": name the argument.
        for (field, value) in [
            ("position_m[0]", position_m.0),
            ("position_m[1]", position_m.1),
            ("velocity_m_s[0]", velocity_m_s.0),
            ("velocity_m_s[1]", velocity_m_s.1),
        ] {
            mrsfd_core::error::finite(field, value).map_err(to_py)?;
        }
        let base = FilmQuadrature::default();
        let quadrature = FilmQuadrature {
            arc_points: arc_points.unwrap_or(base.arc_points),
            edge_points: edge_points.unwrap_or(base.edge_points),
        };
        let film = Film::new(&m, quadrature)
            .map_err(to_py)?
            .ok_or_else(|| invalid("damper.film_model", "has no film (\"none\" or \"rigid\")"))?;
        let f = film
            .force(
                current_a,
                [position_m.0, position_m.1],
                [velocity_m_s.0, velocity_m_s.1],
            )
            .map_err(to_py)?;
        let out = PyDict::new(py);
        out.set_item("force_n", (f.force[0], f.force[1]))?;
        let jac = PyArray2::from_vec2(py, &[f.jacobian[0].to_vec(), f.jacobian[1].to_vec()])?;
        out.set_item("jacobian_n_s_per_m", jac)?;
        let p = &f.position_jacobian;
        let position_jac = PyArray2::from_vec2(py, &[p[0].to_vec(), p[1].to_vec()])?;
        out.set_item("position_jacobian_n_per_m", position_jac)?;
        Ok(out)
    })
}

/// For the tests of the panic boundary only: panic on this thread ("here"), on the worker
/// thread of a long call ("worker") or in a rayon thread under it ("rayon").
#[pyfunction]
fn _panic_for_test(py: Python<'_>, place: &str) -> PyResult<()> {
    boundary(|| match place {
        "here" => panic!("test panic on the calling thread"),
        "worker" => interruptible(py, &Cancel::default(), || -> () {
            panic!("test panic on the worker thread")
        })
        .map(|_| ()),
        "rayon" => interruptible(py, &Cancel::default(), || {
            use rayon::prelude::*;
            (0..4).into_par_iter().for_each(|i| {
                if i == 3 {
                    panic!("test panic in a rayon thread")
                }
            })
        })
        .map(|_| ()),
        other => Err(invalid(
            "place",
            &format!("{other:?} (allowed: here, worker, rayon)"),
        )),
    })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    for (name, ty) in NAMES.iter().zip(exceptions(py).iter()) {
        m.add(*name, ty.bind(py))?;
    }
    // Load NumPy's C API now, with imports that can fail (a Ctrl-C during them raises
    // KeyboardInterrupt from this import): loaded lazily by rust-numpy inside the first call
    // that returns an array, the same interrupted import would be a panic.
    py.import("numpy")?;
    if let Err(e) = py.import("numpy._core.multiarray") {
        if !e.is_instance_of::<pyo3::exceptions::PyModuleNotFoundError>(py) {
            return Err(e);
        }
        py.import("numpy.core.multiarray")?; // NumPy 1
    }
    PyArray1::<f64>::zeros(py, 0, false);
    m.add_class::<CancelToken>()?;
    m.add_function(wrap_pyfunction!(default_model, m)?)?;
    m.add_function(wrap_pyfunction!(validate_model, m)?)?;
    m.add_function(wrap_pyfunction!(validate_speed, m)?)?;
    m.add_function(wrap_pyfunction!(validate_current, m)?)?;
    m.add_function(wrap_pyfunction!(validate_options, m)?)?;
    m.add_function(wrap_pyfunction!(critical_speeds, m)?)?;
    m.add_function(wrap_pyfunction!(film_force, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(batch::evaluate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(search::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(run::passage_time, m)?)?;
    m.add_function(wrap_pyfunction!(response::frequency_response, m)?)?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(search::evolution_minimize, m)?)?;
    rotor::register(m)?;
    general::register(m)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
