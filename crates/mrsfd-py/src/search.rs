//! The optimizers: the article's searches on R(T, ΔT) and the N-dimensional evolution method on a Python batch function.

use crate::convert::run_inputs;
use crate::errors::{boundary, invalid, raise, to_py, SOLVER};
use crate::interrupt::{interrupted, interruptible, CancelToken};
use mrsfd_core::error::MrsfdError;
use mrsfd_core::objective::{RampTemplate, RunUpObjective};
use mrsfd_core::optimize::{
    Bounds, Evaluation as OptEvaluation, EvolutionMethod, EvolutionOptions, EvolutionStep,
    Executor, NelderMead, NelderMeadOptions, OptimizationResult, Solver, Status as OptStatus,
    Termination,
};
use mrsfd_core::simulate::unbalance_phase_rad;
use mrsfd_core::Cancel;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// An objective whose values come from a Python function of a whole batch of points
/// (`batch_fn(points: (k, n) ndarray) -> (k,) values`, +∞ or NaN for a failed point): the
/// design searches hand each batch to the batch simulator, which runs it in parallel.
pub(crate) struct PythonBatch {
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
pub(crate) fn evolution_minimize<'py>(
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

pub(crate) fn point<'py>(py: Python<'py>, e: &OptEvaluation) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, [e.x[0], e.x[1], e.value])
}

pub(crate) fn points<'py>(py: Python<'py>, es: &[OptEvaluation]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for e in es {
        out.append(point(py, e)?)?;
    }
    Ok(out)
}

/// What every optimizer's result reports, whatever its iteration records.
pub(crate) struct Outcome {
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

pub(crate) fn status_name(e: &OptEvaluation) -> String {
    match &e.status {
        OptStatus::Ok => "ok".into(),
        OptStatus::OutOfBounds => "out of bounds".into(),
        OptStatus::Failed(err) => format!("failed: {err}"),
    }
}

/// R(T, ΔT) for one phase as the optimizers see it.
pub(crate) struct Search<'a> {
    model: &'a mrsfd_core::Model,
    speed: &'a mrsfd_core::SpeedSchedule,
    ramp: RampTemplate,
    options: &'a mrsfd_core::SimulationOptions,
    bounds: Bounds,
    max_evaluations: usize,
}

/// Run `solver` on the search on a worker thread; Ctrl-C raises the options' cancel flag,
/// which ends the search (with its best point so far) and the runs in progress.
pub(crate) fn run_solver<S>(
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
pub(crate) fn optimize_one<'py>(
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
pub(crate) fn optimize<'py>(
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
