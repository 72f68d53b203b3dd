//! `mrsfd._core`: converts Python dicts and NumPy arrays to mrsfd-core types and maps core
//! errors to Python exceptions. No numerics here. Every function runs inside the panic
//! boundary (`errors::boundary`); the long ones on a worker thread that Ctrl-C can stop
//! (`interrupt::interruptible`).

mod convert;
mod errors;
mod interrupt;
mod rotor;

use convert::{current_from, model_from, model_to, options_from, speed_from};
use errors::{boundary, exceptions, invalid, raise, to_py, NAMES, SOLVER};
use interrupt::{cancel_of, interrupted, interruptible, one_run, CancelToken};
use mrsfd_core::batch::{
    simulate_batch as core_simulate_batch, status_of as core_status_of, Run as BatchRun,
};
use mrsfd_core::error::MrsfdError;
use mrsfd_core::linear::critical_speeds as core_critical_speeds;
use mrsfd_core::objective::{
    evaluate_batch as core_evaluate_batch, DesignPoint, RampTemplate, RunUpObjective,
};
use mrsfd_core::optimize::{
    Bounds, Evaluation as OptEvaluation, EvolutionMethod, EvolutionOptions, EvolutionStep,
    Executor, NelderMead, NelderMeadOptions, OptimizationResult, Solver, Status as OptStatus,
    Termination,
};
use mrsfd_core::response::{
    frequency_response as core_frequency_response, spectral_radius, Branch, ResponseOptions,
    ResponsePoint, Stop,
};
use mrsfd_core::simulate::passage_time as core_passage_time;
use mrsfd_core::simulate::{simulate as core_simulate, unbalance_phase_rad};
use mrsfd_core::{Cancel, Film, FilmQuadrature};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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
        // The position and velocity are checked by the film force itself.
        mrsfd_core::schedule::current_in_range("current_a", current_a).map_err(to_py)?;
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

#[pyfunction]
#[pyo3(signature = (model, speed, current, options=None, cancel=None))]
fn simulate<'py>(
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

/// The model, speed and options of a call, with the call's cancel flag.
fn run_inputs(
    model: &Bound<'_, PyAny>,
    speed: &Bound<'_, PyAny>,
    options: Option<&Bound<'_, PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<(
    mrsfd_core::Model,
    mrsfd_core::SpeedSchedule,
    mrsfd_core::SimulationOptions,
)> {
    let (m, s, mut o) = (
        model_from(model)?,
        speed_from(speed)?,
        options_from(options)?,
    );
    o.cancel = cancel_of(cancel);
    Ok((m, s, o))
}

#[pyfunction]
#[pyo3(signature = (model, speed, ramp, start_s, duration_s, psi_deg, options=None, run_to_end=false, cancel=None))]
#[allow(clippy::too_many_arguments)] // mirrors the Python call: one argument per array
fn evaluate_batch<'py>(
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
        if cancelled > 0 || run.signal.is_some() {
            let message = format!(
                "interrupted: {} of {n} points finished, {cancelled} cancelled (status 4)",
                n - cancelled
            );
            return Err(interrupted(py, run.signal, message, Some(out.into_any())));
        }
        Ok(out)
    })
}

/// Runs that differ in anything: `points` is a list of (model, speed, current, options)
/// dicts. A point whose dicts do not convert is that point's failure (status 1), like one
/// the core refuses; the others run, in parallel in the core.
#[pyfunction]
#[pyo3(signature = (points, run_to_end=true, cancel=None))]
fn simulate_batch<'py>(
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
        if cancelled > 0 || run.signal.is_some() {
            let message = format!(
                "interrupted: {} of {n} points finished, {cancelled} cancelled (status 4)",
                n - cancelled
            );
            return Err(interrupted(py, run.signal, message, Some(out.into_any())));
        }
        Ok(out)
    })
}

/// An objective whose values come from a Python function of a whole batch of points
/// (`batch_fn(points: (k, n) ndarray) -> (k,) values`, +∞ or NaN for a failed point): the
/// design searches hand each batch to the batch simulator, which runs it in parallel.
struct PythonBatch {
    function: Py<PyAny>,
    dimension: usize,
    /// The exception the function raised (Ctrl-C's `Interrupted`, or a bug): it ends the search.
    raised: std::sync::Mutex<Option<PyErr>>,
}

impl mrsfd_core::optimize::Objective for PythonBatch {
    fn dimension(&self) -> usize {
        self.dimension
    }

    fn evaluate(&self, x: &[f64]) -> mrsfd_core::Result<f64> {
        self.evaluate_batch(&[x], &Cancel::new())
            .pop()
            .flatten()
            .unwrap_or(Err(MrsfdError::Cancelled { time_s: f64::NAN }))
    }

    fn evaluate_batch(
        &self,
        points: &[&[f64]],
        _cancel: &Cancel,
    ) -> Vec<Option<mrsfd_core::Result<f64>>> {
        if points.is_empty() {
            return Vec::new();
        }
        let values = Python::attach(|py| -> PyResult<Vec<f64>> {
            let rows: Vec<Vec<f64>> = points.iter().map(|x| x.to_vec()).collect();
            let array = PyArray2::from_vec2(py, &rows)?;
            let out = self.function.bind(py).call1((array,))?;
            let values: Vec<f64> = out.extract()?;
            if values.len() != points.len() {
                return Err(invalid(
                    "batch_fn",
                    &format!("{} values for {} points", values.len(), points.len()),
                ));
            }
            Ok(values)
        });
        match values {
            Ok(v) => v
                .into_iter()
                .map(|value| {
                    Some(if value.is_nan() {
                        Ok(f64::INFINITY)
                    } else {
                        Ok(value)
                    })
                })
                .collect(),
            Err(e) => {
                *self.raised.lock().expect("not poisoned") = Some(e);
                vec![None; points.len()]
            }
        }
    }
}

/// The article's evolution method (docs/theory/objective.md §3) in n variables on a Python
/// batch function: one call per iteration's centre and 2ⁿ corners. Returns the best point,
/// its value, the evaluations and why it stopped; an exception of `batch_fn` is raised again
/// with the result so far in its `partial`.
#[pyfunction]
#[pyo3(signature = (batch_fn, start, edges, accuracy, lower, upper, max_evaluations=None))]
#[allow(clippy::too_many_arguments)]
fn evolution_minimize<'py>(
    py: Python<'py>,
    batch_fn: Py<PyAny>,
    start: Vec<f64>,
    edges: Vec<f64>,
    accuracy: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    max_evaluations: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let solver = EvolutionMethod::new(EvolutionOptions {
            start: start.clone(),
            edges,
            accuracy,
        })
        .map_err(to_py)?;
        let objective = PythonBatch {
            function: batch_fn,
            dimension: start.len(),
            raised: std::sync::Mutex::new(None),
        };
        let bounds = Bounds::new(lower, upper).map_err(to_py)?;
        let mut executor = Executor::new(&objective, solver).bounds(bounds);
        if let Some(n) = max_evaluations {
            executor = executor.max_evaluations(n);
        }
        let r = executor.run().map_err(to_py)?;
        let out = PyDict::new(py);
        match &r.best {
            Some(b) => {
                out.set_item("x", b.x.clone())?;
                out.set_item("value", b.value)?;
            }
            None => {
                out.set_item("x", py.None())?;
                out.set_item("value", f64::INFINITY)?;
            }
        }
        out.set_item("uncertainty", r.uncertainty.clone())?;
        out.set_item("evaluations", r.evaluations)?;
        out.set_item("cache_hits", r.cache_hits)?;
        out.set_item("iterations", r.iterations.len())?;
        out.set_item("termination", r.termination.as_str())?;
        if let Some(e) = objective.raised.lock().expect("not poisoned").take() {
            let _ = e.value(py).setattr("partial", &out);
            return Err(e);
        }
        Ok(out)
    })
}

fn point<'py>(py: Python<'py>, e: &OptEvaluation) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, [e.x[0], e.x[1], e.value])
}

fn points<'py>(py: Python<'py>, es: &[OptEvaluation]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for e in es {
        out.append(point(py, e)?)?;
    }
    Ok(out)
}

/// What every optimizer's result reports, whatever its iteration records.
struct Outcome {
    best: Option<OptEvaluation>,
    uncertainty: Option<Vec<f64>>,
    evaluations: usize,
    cache_hits: usize,
    termination: Termination,
    history: Vec<OptEvaluation>,
}

impl<S: Solver> From<OptimizationResult<S>> for Outcome {
    fn from(r: OptimizationResult<S>) -> Self {
        Outcome {
            best: r.best,
            uncertainty: r.uncertainty,
            evaluations: r.evaluations,
            cache_hits: r.cache_hits,
            termination: r.termination,
            history: r.history,
        }
    }
}

fn status_name(e: &OptEvaluation) -> String {
    match &e.status {
        OptStatus::Ok => "ok".into(),
        OptStatus::OutOfBounds => "out of bounds".into(),
        OptStatus::Failed(err) => format!("failed: {err}"),
    }
}

/// R(T, ΔT) for one phase as the optimizers see it.
struct Search<'a> {
    model: &'a mrsfd_core::Model,
    speed: &'a mrsfd_core::SpeedSchedule,
    ramp: RampTemplate,
    options: &'a mrsfd_core::SimulationOptions,
    bounds: Bounds,
    max_evaluations: usize,
}

/// Run `solver` on the search on a worker thread; Ctrl-C raises the options' cancel flag,
/// which ends the search (with its best point so far) and the runs in progress.
fn run_solver<S>(
    py: Python<'_>,
    search: &Search<'_>,
    solver: S,
) -> PyResult<(OptimizationResult<S>, Option<PyErr>)>
where
    S: Solver + Send,
    S::Record: Send,
{
    let o = search.options;
    let run = interruptible(py, &o.cancel, || {
        let objective = RunUpObjective::new(search.model, search.speed, search.ramp, o, false)?;
        Executor::new(&objective, solver)
            .bounds(search.bounds.clone())
            .max_evaluations(search.max_evaluations)
            .cancel(o.cancel.clone())
            .run()
    })?;
    Ok((run.value.map_err(to_py)?, run.signal))
}

/// Run one optimizer on R(T, ΔT) for one phase; returns the plain-data record.
fn optimize_one<'py>(
    py: Python<'py>,
    search: &Search<'_>,
    method: &str,
    start: [f64; 2],
    edges: [f64; 2],
    accuracy: f64,
) -> PyResult<(Bound<'py, PyDict>, Option<PyErr>)> {
    let out = PyDict::new(py);
    let iterations = PyList::empty(py);
    let started = std::time::Instant::now();
    let (outcome, signal) = match method {
        "evolution" => {
            let solver = EvolutionMethod::new(EvolutionOptions {
                start: start.to_vec(),
                edges: edges.to_vec(),
                accuracy,
            })
            .map_err(to_py)?;
            let (r, signal) = run_solver(py, search, solver)?;
            for it in &r.iterations {
                let d = PyDict::new(py);
                d.set_item("centre", point(py, &it.centre)?)?;
                d.set_item("corners", points(py, &it.corners)?)?;
                d.set_item("edge_s", it.edges.clone())?;
                d.set_item(
                    "step",
                    match it.step {
                        EvolutionStep::Moved { .. } => "moved",
                        EvolutionStep::Halved => "halved",
                        EvolutionStep::Converged => "converged",
                    },
                )?;
                iterations.append(d)?;
            }
            (Outcome::from(r), signal)
        }
        "nelder-mead" => {
            let solver = NelderMead::new(NelderMeadOptions {
                start: start.to_vec(),
                edges: edges.to_vec(),
                accuracy,
                value_tolerance: f64::INFINITY,
            })
            .map_err(to_py)?;
            let (r, signal) = run_solver(py, search, solver)?;
            for it in &r.iterations {
                let d = PyDict::new(py);
                d.set_item("operation", format!("{:?}", it.operation).to_lowercase())?;
                d.set_item("simplex", points(py, &it.simplex)?)?;
                iterations.append(d)?;
            }
            (Outcome::from(r), signal)
        }
        other => {
            return Err(invalid(
                "optimize.method",
                &format!("{other:?} (allowed: \"evolution\", \"nelder-mead\")"),
            ))
        }
    };
    let Outcome {
        best,
        uncertainty,
        evaluations,
        cache_hits,
        termination,
        history,
    } = outcome;
    let cancelled = termination == Termination::Cancelled;
    match &best {
        Some(b) if b.value.is_finite() => {}
        // Interrupted before anything finished: the partial result has no optimum yet.
        _ if cancelled => {}
        Some(b) => {
            return Err(raise(
                SOLVER,
                format!(
                    "no point of the search could be evaluated ({evaluations} tried); the first: \
                     T = {} s, dT = {} s, {}",
                    b.x[0],
                    b.x[1],
                    status_name(b)
                ),
            ))
        }
        None => return Err(raise(SOLVER, "the search evaluated no point".into())),
    }
    // No finished point (or only failed ones) before an interruption: no optimum, NaN.
    let (x, value) = match &best {
        Some(b) if b.value.is_finite() => ([b.x[0], b.x[1]], b.value),
        _ => ([f64::NAN; 2], f64::NAN),
    };
    out.set_item("T_s", x[0])?;
    out.set_item("dT_s", x[1])?;
    out.set_item("R_m", value)?;
    out.set_item(
        "best_status",
        best.as_ref().map_or("none".into(), status_name),
    )?;
    out.set_item("uncertainty_s", uncertainty)?;
    out.set_item("evaluations", evaluations)?;
    out.set_item("cache_hits", cache_hits)?;
    out.set_item("termination", termination.to_string())?;
    out.set_item("iterations", iterations)?;
    let hist = PyList::empty(py);
    for e in &history {
        let row = point(py, e)?;
        row.append(status_name(e))?;
        hist.append(row)?;
    }
    out.set_item("history", hist)?;
    out.set_item("wall_time_s", started.elapsed().as_secs_f64())?;
    Ok((out, signal))
}

#[pyfunction]
#[pyo3(signature = (model, speed, ramp, psi_deg, method="evolution", start=(10.7, 0.4), edges=(0.4, 0.4), accuracy=0.025, options=None, max_evaluations=2000, bounds=None, cancel=None))]
#[allow(clippy::too_many_arguments)] // mirrors the keyword arguments of mrsfd.optimize
fn optimize<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    ramp: (f64, f64),
    psi_deg: f64,
    method: &str,
    start: (f64, f64),
    edges: (f64, f64),
    accuracy: f64,
    options: Option<&Bound<'py, PyAny>>,
    max_evaluations: usize,
    bounds: Option<((f64, f64), (f64, f64))>,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let (m, s, mut o) = run_inputs(model, speed, options, cancel)?;
        if max_evaluations == 0 {
            return Err(invalid("max_evaluations", "0 (allowed: at least 1)"));
        }
        // Default design box: the ramp starts within one window length before the window and
        // lasts at most two window lengths (an earlier start means integrating from there).
        let (w0, w1) = o
            .window_s
            .or_else(|| s.ramp_interval())
            .unwrap_or((o.start_time_s.unwrap_or(0.0), o.t_end_s));
        let ((t_lo, dt_lo), (t_hi, dt_hi)) =
            bounds.unwrap_or(((w0 - (w1 - w0), 0.0), (w1, 2.0 * (w1 - w0))));
        let bounds = Bounds::new(vec![t_lo, dt_lo.max(0.0)], vec![t_hi, dt_hi]).map_err(to_py)?;
        o.unbalance_phase_rad = unbalance_phase_rad("psi_deg", psi_deg).map_err(to_py)?;
        let search = Search {
            model: &m,
            speed: &s,
            ramp: RampTemplate {
                from_a: ramp.0,
                to_a: ramp.1,
            },
            options: &o,
            bounds,
            max_evaluations,
        };
        let (out, signal) = optimize_one(
            py,
            &search,
            method,
            [start.0, start.1],
            [edges.0, edges.1],
            accuracy,
        )?;
        out.set_item("bounds", ((t_lo, dt_lo.max(0.0)), (t_hi, dt_hi)))?;
        out.set_item("psi_deg", psi_deg)?;
        let cancelled = out
            .get_item("termination")?
            .is_some_and(|t| t.extract::<String>().is_ok_and(|t| t == "cancelled"));
        if cancelled || signal.is_some() {
            let evaluations: usize = out
                .get_item("evaluations")?
                .map_or(Ok(0), |v| v.extract())?;
            let message =
                format!("interrupted: the search stopped after {evaluations} evaluations");
            return Err(interrupted(py, signal, message, Some(out.into_any())));
        }
        Ok(out)
    })
}

/// Start of the acceleration for the phase-independent procedure (docs: phase-independent):
/// the first time ≥ `after_s` at which the disc, on its settled orbit at the initial speed,
/// passes `point_m`.
#[pyfunction]
#[pyo3(signature = (model, speed, current, psi_deg, point_m, after_s, options=None, cancel=None))]
#[allow(clippy::too_many_arguments)] // mirrors the Python call
fn passage_time(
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

/// Both sweeps of the frequency response for every current: one dict per branch (current,
/// direction), with arrays over its points in sweep order. Interrupted, the finished
/// points of every branch come with the exception (`partial`).
#[pyfunction]
#[pyo3(signature = (model, currents_a, speeds_rad_s, options=None, transient_periods=None, cancel=None))]
fn frequency_response<'py>(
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

fn branch_to<'py>(py: Python<'py>, b: &Branch) -> PyResult<Bound<'py, PyDict>> {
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
fn points_to<'py>(py: Python<'py>, points: &[ResponsePoint]) -> PyResult<Bound<'py, PyDict>> {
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
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(passage_time, m)?)?;
    m.add_function(wrap_pyfunction!(frequency_response, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(evolution_minimize, m)?)?;
    rotor::register(m)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
