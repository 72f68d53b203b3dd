//! The executor: runs a [`Solver`] and owns everything around the objective calls.
//!
//! Determinism: a batch is evaluated in parallel (rayon), but results are gathered, cached and
//! compared in the batch's own order, so records are bit-identical for any thread count.
//!
//! Why not argmin's `Executor` with `bulk_cost` (measured, not taste): argmin stops on a budget
//! or Ctrl-C between iterations only, while a design search here must lose nothing computed:
//! a budget cuts a batch after the points that fit (kept in the history and the best), and the
//! cancel flag stops the runs in progress within one integration step (docs/reliability.md §1),
//! not after the batch (a population × 18 robust cases is a few hundred runs). The evolution
//! method's exact lattice cache (the article's search at ψ = 240° asks 40 points in 8 iterations
//! and runs 30 simulations, `mrsfd optimize --json`) and its iteration records (the article's
//! tables) would have to be rebuilt around argmin too. The design searches outside the article
//! (Nelder–Mead, DIRECT, CMA-ES of `mrsfd design`) use SciPy and `cma` themselves.

use super::{Bounds, Evaluation, Interrupt, Objective, Solver, Status, Step, Termination};
use crate::cancel::Cancel;
use crate::error::{MrsfdError, Result};
use std::collections::HashMap;

/// Cache key: the coordinates' bit patterns (−0 folded onto +0). Exact on purpose: the solvers
/// generate repeated points bit-identically (the evolution method on an integer lattice), and an
/// absolute rounding grid would merge distinct points of variables with a small scale.
type Key = Vec<u64>;

fn key(x: &[f64]) -> Key {
    x.iter().map(|&v| (v + 0.0).to_bits()).collect()
}

/// The solvers' only access to the objective: parallel, cached, counted, budgeted batches.
pub struct Evaluator<'a> {
    objective: &'a dyn Objective,
    bounds: Option<&'a Bounds>,
    cancel: &'a Cancel,
    max_evaluations: Option<usize>,
    cache: HashMap<Key, usize>,
    history: Vec<Evaluation>,
    best: Option<usize>,
    cache_hits: usize,
}

impl<'a> Evaluator<'a> {
    /// Number of design variables of the objective.
    pub fn dimension(&self) -> usize {
        self.objective.dimension()
    }

    pub fn bounds(&self) -> Option<&Bounds> {
        self.bounds
    }

    /// Objective calls so far (cache hits and out-of-bounds points are not evaluations).
    pub fn evaluations(&self) -> usize {
        self.history.len()
    }

    /// The best evaluated point so far (the first one wins a tie).
    pub fn best(&self) -> Option<&Evaluation> {
        self.best.map(|i| &self.history[i])
    }

    fn cancelled(&self) -> bool {
        self.cancel.is_cancelled()
    }

    /// Values at `points`, in their order. New points are evaluated in parallel; a point seen
    /// before comes from the cache. If the budget cannot cover every new point, the first ones
    /// (in batch order) that fit are still evaluated, kept in the history and the best, and the
    /// step is interrupted with [`Interrupt::Budget`]. The cancel flag is checked before the batch
    /// and before each point starts, so Ctrl-C does not wait for the whole batch.
    pub fn evaluate(&mut self, points: &[Vec<f64>]) -> Step<Vec<Evaluation>> {
        if self.cancelled() {
            return Err(Interrupt::Cancelled);
        }
        let n = self.dimension();
        if let Some(p) = points.iter().find(|p| p.len() != n) {
            return Err(Interrupt::Error(MrsfdError::invalid(
                "optimize.point",
                format!("{} coordinates", p.len()),
                &format!("one per design variable ({n})"),
            )));
        }

        // Which points need the objective, in batch order, each once.
        enum Source {
            OutOfBounds,
            Cached(usize),
            Pending(usize),
        }
        let mut pending: Vec<usize> = Vec::new();
        let mut pending_keys: HashMap<Key, usize> = HashMap::new();
        let mut sources = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            let inside =
                p.iter().all(|v| v.is_finite()) && self.bounds.is_none_or(|b| b.contains(p));
            if !inside {
                sources.push(Source::OutOfBounds);
                continue;
            }
            let k = key(p);
            if let Some(&h) = self.cache.get(&k) {
                self.cache_hits += 1;
                sources.push(Source::Cached(h));
            } else if let Some(&j) = pending_keys.get(&k) {
                self.cache_hits += 1;
                sources.push(Source::Pending(j));
            } else {
                pending_keys.insert(k, pending.len());
                sources.push(Source::Pending(pending.len()));
                pending.push(i);
            }
        }

        let remaining = self
            .max_evaluations
            .map_or(usize::MAX, |m| m.saturating_sub(self.history.len()));
        let over_budget = pending.len() > remaining;
        let todo = &pending[..pending.len().min(remaining)];

        let objective = self.objective;
        let cancel = self.cancel;
        let xs: Vec<&[f64]> = todo.iter().map(|&i| points[i].as_slice()).collect();
        let values: Vec<Option<Evaluation>> = objective
            .evaluate_batch(&xs, cancel)
            .into_iter()
            .zip(&xs)
            .map(|(v, x)| {
                // A run stopped by the flag is not a failed point: it was never finished.
                let e = evaluation(v?, x);
                match e.status {
                    Status::Failed(MrsfdError::Cancelled { .. }) => None,
                    _ => Some(e),
                }
            })
            .collect();

        // Reduce in batch order: history, cache and best do not depend on the thread count.
        let mut interrupted = over_budget.then_some(Interrupt::Budget);
        let mut fresh = Vec::with_capacity(values.len());
        for (&i, v) in todo.iter().zip(values) {
            match v {
                Some(e) => {
                    let h = self.history.len();
                    if self.best.is_none_or(|b| e.value < self.history[b].value) {
                        self.best = Some(h);
                    }
                    self.cache.insert(key(&points[i]), h);
                    self.history.push(e);
                    fresh.push(Some(h));
                }
                None => {
                    interrupted = Some(Interrupt::Cancelled);
                    fresh.push(None);
                }
            }
        }
        if let Some(stop) = interrupted {
            return Err(stop);
        }

        Ok(points
            .iter()
            .zip(sources)
            .map(|(p, s)| match s {
                Source::OutOfBounds => Evaluation {
                    x: p.clone(),
                    value: f64::INFINITY,
                    status: Status::OutOfBounds,
                },
                Source::Cached(h) => self.history[h].clone(),
                Source::Pending(j) => {
                    self.history[fresh[j].expect("every pending point was evaluated")].clone()
                }
            })
            .collect())
    }
}

/// One objective value; an error or a non-finite value becomes a failed point worth +∞.
fn evaluation(value: Result<f64>, x: &[f64]) -> Evaluation {
    let (value, status) = match value {
        Ok(v) if v.is_finite() => (v, Status::Ok),
        Ok(v) => (
            f64::INFINITY,
            Status::Failed(MrsfdError::invalid("objective value", v, "a finite number")),
        ),
        Err(e) => (f64::INFINITY, Status::Failed(e)),
    };
    Evaluation {
        x: x.to_vec(),
        value,
        status,
    }
}

/// What the observer sees after each completed iteration (e.g. to drive a progress bar).
pub struct Progress<'r, R> {
    /// Completed iterations, counting this one.
    pub iteration: usize,
    /// Objective calls so far.
    pub evaluations: usize,
    pub best: Option<&'r Evaluation>,
    pub record: &'r R,
}

/// Called on the executor's own thread between iterations (so it may touch non-`Send` state).
pub type Observer<'a, R> = Box<dyn FnMut(&Progress<'_, R>) + 'a>;

/// Everything a run produced. `best` is `None` only if nothing was evaluated.
#[derive(Debug, Clone)]
pub struct OptimizationResult<S: Solver> {
    /// The best evaluated point (the first one wins a tie).
    pub best: Option<Evaluation>,
    /// The solver's ± uncertainty per variable (evolution method: half the final edges).
    pub uncertainty: Option<Vec<f64>>,
    /// Objective calls (not counting cache hits or out-of-bounds points).
    pub evaluations: usize,
    /// Points served from the cache.
    pub cache_hits: usize,
    /// One record per completed iteration.
    pub iterations: Vec<S::Record>,
    /// Every objective call, in order (length `evaluations`), including those of an iteration
    /// interrupted by the budget or the cancel flag.
    pub history: Vec<Evaluation>,
    pub termination: Termination,
    /// The solver's final state.
    pub solver: S,
}

/// Runs a solver on an objective: `Executor::new(&objective, solver).max_evaluations(100).run()`.
pub struct Executor<'a, S: Solver> {
    objective: &'a dyn Objective,
    solver: S,
    bounds: Option<Bounds>,
    max_evaluations: Option<usize>,
    max_iterations: Option<usize>,
    cancel: Cancel,
    observer: Option<Observer<'a, S::Record>>,
}

impl<'a, S: Solver> Executor<'a, S> {
    /// No bounds, budget or iteration limit until set.
    pub fn new(objective: &'a dyn Objective, solver: S) -> Self {
        Executor {
            objective,
            solver,
            bounds: None,
            max_evaluations: None,
            max_iterations: None,
            cancel: Cancel::default(),
            observer: None,
        }
    }

    pub fn bounds(mut self, bounds: Bounds) -> Self {
        self.bounds = Some(bounds);
        self
    }

    /// At most this many objective calls (cache hits are free).
    pub fn max_evaluations(mut self, n: usize) -> Self {
        self.max_evaluations = Some(n);
        self
    }

    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// A flag that stops the run (set it from a Ctrl-C handler or the observer). Give the
    /// objective's runs the same flag and an evaluation in progress stops too.
    pub fn cancel(mut self, flag: impl Into<Cancel>) -> Self {
        self.cancel = flag.into();
        self
    }

    pub fn observer(mut self, f: impl FnMut(&Progress<'_, S::Record>) + 'a) -> Self {
        self.observer = Some(Box::new(f));
        self
    }

    /// Runs to convergence, the budget, the iteration limit or cancellation, and returns the
    /// best point so far in every case. `Err` only for invalid options (bounds or start of the
    /// wrong dimension); failed objective calls are values, not errors.
    pub fn run(self) -> Result<OptimizationResult<S>> {
        let Executor {
            objective,
            mut solver,
            bounds,
            max_evaluations,
            max_iterations,
            cancel,
            mut observer,
        } = self;
        if let Some(b) = &bounds {
            b.validate()?;
            if b.lower.len() != objective.dimension() {
                return Err(MrsfdError::invalid(
                    "optimize.bounds",
                    format!("{} variables", b.lower.len()),
                    &format!(
                        "one per design variable of the objective ({})",
                        objective.dimension()
                    ),
                ));
            }
        }
        let mut evaluator = Evaluator {
            objective,
            bounds: bounds.as_ref(),
            cancel: &cancel,
            max_evaluations,
            cache: HashMap::new(),
            history: Vec::new(),
            best: None,
            cache_hits: 0,
        };

        let mut iterations = Vec::new();
        let termination = match solver.init(&mut evaluator) {
            Err(Interrupt::Error(e)) => return Err(e),
            Err(Interrupt::Budget) => Termination::Budget,
            Err(Interrupt::Cancelled) => Termination::Cancelled,
            Ok(()) => loop {
                if let Some(t) = solver.terminate() {
                    break t;
                }
                if evaluator.cancelled() {
                    break Termination::Cancelled;
                }
                if max_iterations.is_some_and(|m| iterations.len() >= m) {
                    break Termination::MaxIterations;
                }
                match solver.next_iter(&mut evaluator) {
                    Ok(record) => {
                        iterations.push(record);
                        if let Some(f) = observer.as_mut() {
                            f(&Progress {
                                iteration: iterations.len(),
                                evaluations: evaluator.evaluations(),
                                best: evaluator.best(),
                                record: iterations.last().expect("just pushed"),
                            });
                        }
                    }
                    Err(Interrupt::Budget) => break Termination::Budget,
                    Err(Interrupt::Cancelled) => break Termination::Cancelled,
                    Err(Interrupt::Error(e)) => return Err(e),
                }
            },
        };

        let best = evaluator.best().cloned();
        let cache_hits = evaluator.cache_hits;
        let history = evaluator.history;
        Ok(OptimizationResult {
            best,
            uncertainty: solver.uncertainty(),
            evaluations: history.len(),
            cache_hits,
            iterations,
            history,
            termination,
            solver,
        })
    }
}
