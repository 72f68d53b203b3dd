//! Optimizers for an expensive objective (docs/theory/objective.md), shaped like argmin's: a
//! [`Solver`] with `init` / `next_iter` / `terminate`, run by an [`Executor`] that evaluates
//! each batch of independent points in parallel, caches repeated points, counts evaluations,
//! keeps the best point, records every iteration and stops cleanly on a budget or a cancel flag.
//!
//! Nothing here knows about rotors: the objective is any [`Objective`].
//!
//! ```
//! use mrsfd_core::optimize::{EvolutionMethod, EvolutionOptions, Executor, Objective, Termination};
//! use mrsfd_core::Result;
//!
//! struct Bowl;
//! impl Objective for Bowl {
//!     fn dimension(&self) -> usize { 2 }
//!     fn evaluate(&self, x: &[f64]) -> Result<f64> {
//!         Ok((x[0] - 10.5).powi(2) + (x[1] - 0.6).powi(2))
//!     }
//! }
//!
//! let solver = EvolutionMethod::new(EvolutionOptions::default()).unwrap();
//! let result = Executor::new(&Bowl, solver).max_evaluations(500).run().unwrap();
//! assert_eq!(result.termination, Termination::Converged);
//! let best = result.best.unwrap();
//! assert!((best.x[0] - 10.5).abs() < 0.025 && (best.x[1] - 0.6).abs() < 0.025);
//! ```

mod evolution;
mod executor;
mod nelder_mead;

pub use evolution::{EvolutionIteration, EvolutionMethod, EvolutionOptions, EvolutionStep};
pub use executor::{Evaluator, Executor, Observer, OptimizationResult, Progress};
pub use nelder_mead::{NelderMead, NelderMeadIteration, NelderMeadOperation, NelderMeadOptions};

use crate::cancel::Cancel;
use crate::error::{MrsfdError, Result};
use rayon::prelude::*;

/// A function to minimize. One evaluation is one expensive simulation, so the executor calls it
/// from several threads at once (hence `Sync`) and never twice at the same point.
pub trait Objective: Sync {
    /// Number of design variables n.
    fn dimension(&self) -> usize;
    /// The value at `x` (`x.len() == dimension()`). An `Err` is recorded as a failed point and
    /// counts as +∞; it never aborts the search.
    fn evaluate(&self, x: &[f64]) -> Result<f64>;

    /// The values at a batch of new points, in order; `None` for a point left unfinished
    /// because `cancel` was raised. The default runs `evaluate` on each point in parallel; an
    /// objective that evaluates a whole batch better at once (a Python function handing it to
    /// the batch simulator) overrides this.
    fn evaluate_batch(&self, points: &[&[f64]], cancel: &Cancel) -> Vec<Option<Result<f64>>> {
        points
            .par_iter()
            .map(|x| (!cancel.is_cancelled()).then(|| self.evaluate(x)))
            .collect()
    }
}

/// A box `lower ≤ x ≤ upper` (inclusive). Points outside are not evaluated and count as +∞.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Bounds {
    /// Checks lengths and `lower ≤ upper` (infinite limits are allowed, NaN is not).
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        let bounds = Bounds { lower, upper };
        bounds.validate()?;
        Ok(bounds)
    }

    pub(crate) fn validate(&self) -> Result<()> {
        if self.lower.len() != self.upper.len() {
            return Err(MrsfdError::invalid(
                "optimize.bounds",
                format!(
                    "{} lower and {} upper limits",
                    self.lower.len(),
                    self.upper.len()
                ),
                "one lower and one upper limit per variable",
            ));
        }
        for (i, (&lo, &hi)) in self.lower.iter().zip(&self.upper).enumerate() {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(MrsfdError::invalid(
                    &format!("optimize.bounds[{i}]"),
                    format!("[{lo}, {hi}]"),
                    "lower ≤ upper, not NaN",
                ));
            }
        }
        Ok(())
    }

    /// Whether `x` lies in the box (limits included).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.lower.len()
            && x.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .all(|(&xi, (&lo, &hi))| lo <= xi && xi <= hi)
    }
}

/// What happened at one point.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// The objective returned a finite value.
    Ok,
    /// The objective returned an error or a non-finite value; the point counts as +∞.
    Failed(MrsfdError),
    /// Outside the bounds (or a non-finite coordinate): not evaluated, counts as +∞.
    OutOfBounds,
}

impl Status {
    /// Short name for tables and bindings: "ok", "failed", "out of bounds".
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed(_) => "failed",
            Status::OutOfBounds => "out of bounds",
        }
    }
}

/// One point and its value; `value` is +∞ unless `status` is [`Status::Ok`].
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub x: Vec<f64>,
    pub value: f64,
    pub status: Status,
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The solver's own stopping rule was met.
    Converged,
    /// The solver needed an evaluation beyond `max_evaluations`.
    Budget,
    /// The cancel flag was set (e.g. by Ctrl-C).
    Cancelled,
    /// `max_iterations` iterations were done without converging.
    MaxIterations,
}

impl Termination {
    /// Short name for tables and bindings: "converged", "budget", "cancelled", "max_iterations".
    pub fn as_str(self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::Budget => "budget",
            Termination::Cancelled => "cancelled",
            Termination::MaxIterations => "max_iterations",
        }
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a solver step did not complete: the [`Evaluator`] ran out of budget or was cancelled in
/// the middle of it, or the solver met a real error (bad options for this objective).
#[derive(Debug, Clone, PartialEq)]
pub enum Interrupt {
    Budget,
    Cancelled,
    Error(MrsfdError),
}

impl From<MrsfdError> for Interrupt {
    fn from(e: MrsfdError) -> Self {
        Interrupt::Error(e)
    }
}

/// A step's outcome; `?` on an [`Evaluator::evaluate`] call passes interruptions up.
pub type Step<T> = std::result::Result<T, Interrupt>;

/// An iterative minimizer. It asks the [`Evaluator`] for values (each call is one parallel batch)
/// and never calls the objective itself, so the executor alone counts, caches and stops.
pub trait Solver {
    /// What one iteration records (e.g. the evolution method's centre and corners).
    type Record;

    /// Checks the solver against the problem (dimension, bounds) and may evaluate a first batch.
    fn init(&mut self, evaluator: &mut Evaluator<'_>) -> Step<()>;

    /// One iteration: one or more batches of evaluations and the state update.
    fn next_iter(&mut self, evaluator: &mut Evaluator<'_>) -> Step<Self::Record>;

    /// `Some(reason)` once the solver's own stopping rule holds (checked before each iteration).
    fn terminate(&self) -> Option<Termination>;

    /// Per-variable ± uncertainty of the current best point, if the method has one (the
    /// evolution method reports half its final edges, docs/theory/objective.md §3).
    fn uncertainty(&self) -> Option<Vec<f64>> {
        None
    }
}

/// Checks a start point and edge lengths shared by the solvers' options.
pub(crate) fn check_start_edges(start: &[f64], edges: &[f64]) -> Result<()> {
    if start.is_empty() {
        return Err(MrsfdError::invalid(
            "optimize.start",
            "[]",
            "at least one variable",
        ));
    }
    for (i, &s) in start.iter().enumerate() {
        crate::error::finite(&format!("optimize.start[{i}]"), s)?;
    }
    if edges.len() != start.len() {
        return Err(MrsfdError::invalid(
            "optimize.edges",
            format!("{} edges", edges.len()),
            &format!("one edge per variable ({})", start.len()),
        ));
    }
    for (i, &e) in edges.iter().enumerate() {
        crate::error::positive(&format!("optimize.edges[{i}]"), e)?;
    }
    Ok(())
}

/// Checks that the objective has as many variables as the solver's start point.
/// The start has one coordinate per variable and lies inside the bounds (a start outside
/// would make every first point out of bounds: nothing evaluated, nothing learned).
pub(crate) fn check_start(evaluator: &Evaluator<'_>, start: &[f64]) -> Result<()> {
    if let Some(b) = evaluator.bounds() {
        if start.len() == b.lower.len() && !b.contains(start) {
            let point: Vec<String> = start.iter().map(|v| format!("{v}")).collect();
            let ranges: Vec<String> = b
                .lower
                .iter()
                .zip(&b.upper)
                .map(|(lo, hi)| format!("[{lo}, {hi}]"))
                .collect();
            return Err(MrsfdError::invalid(
                "optimize.start",
                format!("({})", point.join(", ")),
                &format!("inside the design box {}", ranges.join(" × ")),
            ));
        }
    }
    if evaluator.dimension() != start.len() {
        return Err(MrsfdError::invalid(
            "optimize.start",
            format!("{} variables", start.len()),
            &format!(
                "one per design variable of the objective ({})",
                evaluator.dimension()
            ),
        ));
    }
    Ok(())
}
