//! Many runs at once: the (T, ΔT, ψ) objective batch and the batch of whole configurations.

use crate::convert::{current_from, model_from, options_from, run_inputs, speed_from};
use crate::errors::{boundary, invalid, to_py};
use crate::interrupt::{cancel_of, interrupted, interruptible, CancelToken};
use mrsfd_core::batch::{
    simulate_batch as core_simulate_batch, status_of as core_status_of, Run as BatchRun,
};
use mrsfd_core::error::MrsfdError;
use mrsfd_core::objective::{evaluate_batch as core_evaluate_batch, DesignPoint, RampTemplate};
use mrsfd_core::simulate::unbalance_phase_rad;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

#[pyfunction]
#[pyo3(signature = (model, speed, ramp, start_s, duration_s, psi_deg, options=None, run_to_end=false, cancel=None))]
#[allow(clippy::too_many_arguments)] // mirrors the Python call: one argument per array
pub(crate) fn evaluate_batch<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    ramp: (f64, f64),
    start_s: numpy::PyReadonlyArray1<'py, f64>,
    duration_s: numpy::PyReadonlyArray1<'py, f64>,
    psi_deg: numpy::PyReadonlyArray1<'py, f64>,
    options: Option<&Bound<'py, PyAny>>,
    run_to_end: bool,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let (m, s, o) = run_inputs(model, speed, options, cancel)?;
        let (t, dt, psi) = (
            start_s.as_slice()?,
            duration_s.as_slice()?,
            psi_deg.as_slice()?,
        );
        if t.len() != dt.len() || t.len() != psi.len() {
            return Err(invalid(
                "points",
                &format!(
                    "start_s, duration_s and psi_deg must have one length (got {}, {}, {})",
                    t.len(),
                    dt.len(),
                    psi.len()
                ),
            ));
        }
        let ramp = RampTemplate {
            from_a: ramp.0,
            to_a: ramp.1,
        };
        for (name, v) in [("ramp[0]", ramp.from_a), ("ramp[1]", ramp.to_a)] {
            mrsfd_core::error::non_negative(name, v).map_err(to_py)?;
        }
        // A bad ψ is that point's failure, like a bad T or ΔT; the others go to the core.
        let mut results: Vec<Option<Result<_, MrsfdError>>> = vec![None; t.len()];
        let mut points = Vec::with_capacity(t.len());
        for i in 0..t.len() {
            match unbalance_phase_rad(&format!("points.psi_deg[{i}]"), psi[i]) {
                Ok(phase) => points.push(DesignPoint {
                    start_s: t[i],
                    duration_s: dt[i],
                    unbalance_phase_rad: phase,
                }),
                Err(e) => results[i] = Some(Err(e)),
            }
        }
        let started = std::time::Instant::now();
        let run = interruptible(py, &o.cancel, || {
            core_evaluate_batch(&m, &s, ramp, &points, &o, run_to_end)
        })?;
        let mut computed = run.value.into_iter();
        let results: Vec<_> = results
            .into_iter()
            .map(|r| r.unwrap_or_else(|| computed.next().expect("one result per point")))
            .collect();
        let wall = started.elapsed().as_secs_f64();
        let n = results.len();
        let (mut r, mut tm, mut rr, mut hf) = (
            vec![f64::NAN; n],
            vec![f64::NAN; n],
            vec![f64::NAN; n],
            vec![f64::NAN; n],
        );
        let (mut steps, mut status) = (vec![0u64; n], vec![0i64; n]);
        let messages = PyList::empty(py);
        for (i, res) in results.iter().enumerate() {
            match res {
                Ok(e) => {
                    r[i] = e.max_radial_window_m;
                    tm[i] = e.time_of_max_s;
                    rr[i] = e.max_radial_run_m;
                    hf[i] = e.min_film_thickness_m;
                    steps[i] = e.steps;
                    messages.append("")?;
                }
                Err(e) => {
                    status[i] = core_status_of(e);
                    messages.append(e.to_string())?;
                }
            }
        }
        let cancelled = status.iter().filter(|&&s| s == 4).count();
        let out = PyDict::new(py);
        out.set_item("max_radial_displacement_m", r.into_pyarray(py))?;
        out.set_item("time_of_max_s", tm.into_pyarray(py))?;
        out.set_item("max_radial_displacement_run_m", rr.into_pyarray(py))?;
        out.set_item("min_film_thickness_m", hf.into_pyarray(py))?;
        out.set_item("steps", steps.into_pyarray(py))?;
        out.set_item("status", status.into_pyarray(py))?;
        out.set_item("message", messages)?;
        out.set_item("wall_time_s", wall)?;
        finish(py, out, n, cancelled, run.signal)
    })
}

/// Runs that differ in anything: `points` is a list of (model, speed, current, options)
/// dicts. A point whose dicts do not convert is that point's failure (status 1), like one
/// the core refuses; the others run, in parallel in the core.
#[pyfunction]
#[pyo3(signature = (points, run_to_end=true, cancel=None))]
pub(crate) fn simulate_batch<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyList>,
    run_to_end: bool,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let cancel = cancel_of(cancel);
        let n = points.len();
        let mut refused: Vec<Option<String>> = vec![None; n];
        let mut runs = Vec::with_capacity(n);
        for (i, item) in points.iter().enumerate() {
            let converted = (|| -> PyResult<BatchRun> {
                let (m, s, c, o): (
                    Bound<'py, PyAny>,
                    Bound<'py, PyAny>,
                    Bound<'py, PyAny>,
                    Bound<'py, PyAny>,
                ) = item.extract()?;
                Ok(BatchRun {
                    model: model_from(&m)?,
                    speed: speed_from(&s)?,
                    current: current_from(&c)?,
                    options: options_from(Some(&o))?,
                })
            })();
            match converted {
                Ok(run) => runs.push(run),
                Err(e) => refused[i] = Some(e.value(py).str()?.to_string()),
            }
        }
        let started = std::time::Instant::now();
        let run = interruptible(py, &cancel, || {
            core_simulate_batch(&runs, run_to_end, &cancel)
        })?;
        let wall = started.elapsed().as_secs_f64();
        let mut computed = run.value.into_iter();
        let column = || vec![f64::NAN; n];
        let (mut r, mut tr, mut rr, mut trr, mut hf, mut thf, mut w, mut energy) = (
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
        );
        let (mut steps, mut rejected, mut rhs, mut film) =
            (vec![0u64; n], vec![0u64; n], vec![0u64; n], vec![0u64; n]);
        let mut status = vec![0i64; n];
        let messages = PyList::empty(py);
        for i in 0..n {
            let result = match &refused[i] {
                Some(message) => {
                    status[i] = 1;
                    messages.append(message)?;
                    continue;
                }
                None => computed.next().expect("one result per converted point"),
            };
            match result {
                Ok(e) => {
                    (r[i], tr[i]) = (e.max_radial_window.value, e.max_radial_window.time);
                    (rr[i], trr[i]) = (e.max_radial_run.value, e.max_radial_run.time);
                    (hf[i], thf[i]) = (e.min_film_thickness.value, e.min_film_thickness.time);
                    w[i] = e.wall_time_s;
                    energy[i] = e.coil_energy_a2s;
                    steps[i] = e.stats.solver.steps;
                    rejected[i] = e.stats.solver.rejected_steps;
                    rhs[i] = e.stats.rhs_evaluations;
                    film[i] = e.stats.film_force_evaluations;
                    messages.append("")?;
                }
                Err(e) => {
                    status[i] = core_status_of(&e);
                    messages.append(e.to_string())?;
                }
            }
        }
        let cancelled = status.iter().filter(|&&s| s == 4).count();
        let out = PyDict::new(py);
        out.set_item("max_radial_displacement_m", r.into_pyarray(py))?;
        out.set_item("time_of_max_s", tr.into_pyarray(py))?;
        out.set_item("max_radial_displacement_run_m", rr.into_pyarray(py))?;
        out.set_item("time_of_max_run_s", trr.into_pyarray(py))?;
        out.set_item("min_film_thickness_m", hf.into_pyarray(py))?;
        out.set_item("time_of_min_film_s", thf.into_pyarray(py))?;
        out.set_item("coil_energy_a2s", energy.into_pyarray(py))?;
        out.set_item("steps", steps.into_pyarray(py))?;
        out.set_item("rejected_steps", rejected.into_pyarray(py))?;
        out.set_item("rhs_evaluations", rhs.into_pyarray(py))?;
        out.set_item("film_force_evaluations", film.into_pyarray(py))?;
        out.set_item("run_wall_time_s", w.into_pyarray(py))?;
        out.set_item("status", status.into_pyarray(py))?;
        out.set_item("message", messages)?;
        out.set_item("wall_time_s", wall)?;
        finish(py, out, n, cancelled, run.signal)
    })
}

/// A batch's table, or `Interrupted` carrying it when points were cancelled or a signal came.
fn finish<'py>(
    py: Python<'py>,
    out: Bound<'py, PyDict>,
    n: usize,
    cancelled: usize,
    signal: Option<PyErr>,
) -> PyResult<Bound<'py, PyDict>> {
    if cancelled > 0 || signal.is_some() {
        let message = format!(
            "interrupted: {} of {n} points finished, {cancelled} cancelled (status 4)",
            n - cancelled
        );
        return Err(interrupted(py, signal, message, Some(out.into_any())));
    }
    Ok(out)
}
