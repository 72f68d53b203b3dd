//! The nonlinear frequency response by continuation in speed.

use crate::convert::{model_from, options_from};
use crate::errors::{boundary, to_py};
use crate::interrupt::{cancel_of, interrupted, interruptible, CancelToken};
use mrsfd_core::error::MrsfdError;
use mrsfd_core::response::{
    frequency_response as core_frequency_response, spectral_radius, Branch, ResponseOptions,
    ResponsePoint, Stop,
};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Both sweeps of the frequency response for every current: one dict per branch (current,
/// direction), with arrays over its points in sweep order. Interrupted, the finished
/// points of every branch come with the exception (`partial`).
#[pyfunction]
#[pyo3(signature = (model, currents_a, speeds_rad_s, options=None, transient_periods=None, cancel=None))]
pub(crate) fn frequency_response<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    currents_a: Vec<f64>,
    speeds_rad_s: Vec<f64>,
    options: Option<&Bound<'py, PyAny>>,
    transient_periods: Option<usize>,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyList>> {
    boundary(|| {
        let m = model_from(model)?;
        let o = options_from(options)?;
        let defaults = ResponseOptions::default();
        let ro = ResponseOptions {
            control: o.control,
            quadrature: o.quadrature,
            shooting: o.shooting,
            unbalance_phase_rad: o.unbalance_phase_rad,
            transient_periods: transient_periods.unwrap_or(defaults.transient_periods),
            cancel: cancel_of(cancel),
            ..defaults
        };
        let run = interruptible(py, &ro.cancel, || {
            core_frequency_response(&m, &currents_a, &speeds_rad_s, &ro)
        })?;
        let branches = match run.value {
            Err(e) if run.signal.is_some() || matches!(e, MrsfdError::Cancelled { .. }) => {
                return Err(interrupted(py, run.signal, e.to_string(), None));
            }
            other => other.map_err(to_py)?,
        };
        let out = PyList::empty(py);
        for b in &branches {
            out.append(branch_to(py, b)?)?;
        }
        let cancelled = branches
            .iter()
            .any(|b| matches!(b.stop, Some(Stop::Cancelled { .. })));
        if run.signal.is_some() || cancelled {
            let message = format!(
                "interrupted: {} of {} orbits computed",
                branches.iter().map(|b| b.points.len()).sum::<usize>(),
                branches.len() * speeds_rad_s.len()
            );
            return Err(interrupted(py, run.signal, message, Some(out.into_any())));
        }
        Ok(out)
    })
}

pub(crate) fn branch_to<'py>(py: Python<'py>, b: &Branch) -> PyResult<Bound<'py, PyDict>> {
    let out = points_to(py, &b.points)?;
    out.set_item("current_a", b.current_a)?;
    out.set_item("direction", b.direction.name())?;
    let gaps = PyList::empty(py);
    for g in &b.gaps {
        gaps.append((g.speed_rad_s, g.message.clone()))?;
    }
    out.set_item("gaps", gaps)?;
    match &b.stop {
        Some(stop) => {
            out.set_item("stop_speed_rad_s", stop.speed_rad_s())?;
            out.set_item("stop_reason", stop.message())?;
        }
        None => {
            out.set_item("stop_speed_rad_s", py.None())?;
            out.set_item("stop_reason", py.None())?;
        }
    }
    out.set_item("fold", points_to(py, &b.fold)?)?;
    out.set_item("fold_stop", b.fold_stop.clone())?;
    out.set_item("steps", b.stats.steps)?;
    Ok(out)
}

/// Arrays over the orbits of a sweep or of a fold trace.
pub(crate) fn points_to<'py>(
    py: Python<'py>,
    points: &[ResponsePoint],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let column = |f: &dyn Fn(&ResponsePoint) -> f64| -> Bound<'py, PyArray1<f64>> {
        points.iter().map(f).collect::<Vec<_>>().into_pyarray(py)
    };
    out.set_item("speeds_rad_s", column(&|p| p.speed_rad_s))?;
    out.set_item(
        "max_radial_displacement_m",
        column(&|p| p.max_radial_displacement_m),
    )?;
    out.set_item(
        "orbit_half_amplitude_m",
        column(&|p| p.orbit_half_amplitude_m),
    )?;
    out.set_item("orbit_centre_y_m", column(&|p| p.orbit_centre_m[0]))?;
    out.set_item("orbit_centre_z_m", column(&|p| p.orbit_centre_m[1]))?;
    out.set_item(
        "max_journal_eccentricity_m",
        column(&|p| p.max_journal_eccentricity_m),
    )?;
    out.set_item("min_film_thickness_m", column(&|p| p.min_film_thickness_m))?;
    let radius = |p: &ResponsePoint| spectral_radius(&p.floquet_multipliers);
    out.set_item("spectral_radius", column(&radius))?;
    let flags =
        |f: &dyn Fn(&ResponsePoint) -> bool| -> Vec<bool> { points.iter().map(f).collect() };
    out.set_item("stable", PyList::new(py, flags(&|p| p.stable))?)?;
    out.set_item("jumped", PyList::new(py, flags(&|p| p.jumped))?)?;
    let multipliers: Vec<Vec<(f64, f64)>> = points
        .iter()
        .map(|p| p.floquet_multipliers.clone())
        .collect();
    out.set_item("floquet_multipliers", multipliers)?;
    let iterations: Vec<usize> = points.iter().map(|p| p.newton_iterations).collect();
    out.set_item("newton_iterations", iterations)?;
    let states: Vec<Vec<f64>> = points.iter().map(|p| p.state.to_vec()).collect();
    out.set_item("states", states)?;
    Ok(out)
}
