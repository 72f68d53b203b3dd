//! One run: `simulate` and the passage time of the phase-independent procedure.

use crate::convert::{current_from, run_inputs};
use crate::errors::{boundary, to_py};
use crate::interrupt::{interruptible, one_run, CancelToken};
use mrsfd_core::simulate::passage_time as core_passage_time;
use mrsfd_core::simulate::{simulate as core_simulate, unbalance_phase_rad};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

#[pyfunction]
#[pyo3(signature = (model, speed, current, options=None, cancel=None))]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    current: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyAny>>,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let (m, s, o) = run_inputs(model, speed, options, cancel)?;
        let c = current_from(current)?;
        let started = std::time::Instant::now();
        let run = interruptible(py, &o.cancel, || core_simulate(&m, &s, &c, &o))?;
        let sim = one_run(py, run)?;
        let wall = started.elapsed().as_secs_f64();
        let out = PyDict::new(py);
        let h = &sim.history;
        let column = |i: usize| -> Vec<f64> { h.state.iter().map(|x| x[i]).collect() };
        let arr = |v: Vec<f64>| -> Bound<'py, PyArray1<f64>> { v.into_pyarray(py) };
        out.set_item("t_s", arr(h.t.clone()))?;
        for (i, name) in ["y_m", "z_m", "vy_m_s", "vz_m_s", "yd_m", "zd_m"]
            .iter()
            .enumerate()
        {
            out.set_item(*name, arr(column(i)))?;
        }
        out.set_item("omega_rad_s", arr(h.speed.clone()))?;
        out.set_item("current_a", arr(h.current.clone()))?;
        out.set_item(
            "radial_m",
            arr(h.state.iter().map(|x| x[0].hypot(x[1])).collect()),
        )?;
        out.set_item("max_radial_displacement_m", sim.max_radial_window.value)?;
        out.set_item("time_of_max_s", sim.max_radial_window.time)?;
        out.set_item("max_radial_displacement_run_m", sim.max_radial_run.value)?;
        out.set_item("time_of_max_run_s", sim.max_radial_run.time)?;
        out.set_item("min_film_thickness_m", sim.min_film_thickness.value)?;
        out.set_item("time_of_min_film_s", sim.min_film_thickness.time)?;
        out.set_item("coil_energy_a2s", sim.coil_energy_a2s)?;
        out.set_item(
            "controller_decisions",
            PyList::new(py, sim.controller_decisions.iter().map(|&(t, i)| (t, i)))?,
        )?;
        out.set_item("window_s", PyList::new(py, [sim.window.0, sim.window.1])?)?;
        out.set_item("start_time_s", sim.start_time)?;
        out.set_item("initial_state", arr(sim.initial_state.to_vec()))?;
        out.set_item("final_state", arr(sim.final_state.to_vec()))?;
        let st = &sim.stats;
        out.set_item("steps", st.solver.steps)?;
        out.set_item("rejected_steps", st.solver.rejected_steps)?;
        out.set_item("jacobian_evaluations", st.solver.jacobian_evaluations)?;
        out.set_item("rhs_evaluations", st.rhs_evaluations)?;
        out.set_item("film_force_evaluations", st.film_force_evaluations)?;
        out.set_item("journal_newton_iterations", st.journal_newton_iterations)?;
        out.set_item("periodic_iterations", st.periodic_iterations)?;
        out.set_item("wall_time_s", wall)?;
        Ok(out)
    })
}

/// Start of the acceleration for the phase-independent procedure (docs: phase-independent):
/// the first time ≥ `after_s` at which the disc, on its settled orbit at the initial speed,
/// passes `point_m`.
#[pyfunction]
#[pyo3(signature = (model, speed, current, psi_deg, point_m, after_s, options=None, cancel=None))]
#[allow(clippy::too_many_arguments)] // mirrors the Python call
pub(crate) fn passage_time(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    speed: &Bound<'_, PyAny>,
    current: &Bound<'_, PyAny>,
    psi_deg: f64,
    point_m: (f64, f64),
    after_s: f64,
    options: Option<&Bound<'_, PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<(f64, f64)> {
    boundary(|| {
        let (m, s, mut o) = run_inputs(model, speed, options, cancel)?;
        let c = current_from(current)?;
        o.unbalance_phase_rad = unbalance_phase_rad("psi_deg", psi_deg).map_err(to_py)?;
        let run = interruptible(py, &o.cancel, || {
            core_passage_time(&m, &s, &c, &o, [point_m.0, point_m.1], after_s)
        })?;
        one_run(py, run)
    })
}
