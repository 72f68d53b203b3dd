//! The article's evolution method (docs/theory/objective.md §3): a pattern search on a hypercube.
//!
//! Each iteration evaluates the centre and the 2ⁿ corners (centre ± half an edge in each
//! variable). A best corner becomes the next centre with the same edges; a best centre halves
//! the edges about itself. The search stops when the centre is best and every edge is shorter
//! than the accuracy (strictly: `edge < accuracy` for all variables, the "shorter than" of
//! docs/theory/objective.md §3); the optimum is then reported ± half the final edges.
//!
//! Ties: the centre wins a tie with any corner; among corners the first in corner order wins.
//! Corner order: corner `j` (0 ≤ j < 2ⁿ) takes `+½ edge` in variable `i` if bit `i` of `j` is
//! set, `−½ edge` otherwise (variable 0 is the lowest bit). For two variables (T, ΔT):
//! (−,−), (+,−), (−,+), (+,+).
//!
//! Points live on an integer lattice: coordinate i is `start[i] + k[i]·h[i]` with `h` the current
//! half edge (`edges[i]·2^−(halvings+1)`). Halving doubles `k` and halves `h`, which are exact in
//! floating point, so a moved cube re-visits the old centre and corners bit-for-bit and the
//! executor's cache finds them.

use super::{check_start, check_start_edges, Evaluation, Evaluator, Solver, Step, Termination};
use crate::error::{positive, MrsfdError, Result};

/// Options of the evolution method (docs/theory/objective.md §3).
#[derive(Debug, Clone, PartialEq)]
pub struct EvolutionOptions {
    /// Initial centre, one value per variable.
    pub start: Vec<f64>,
    /// Initial edge lengths, one per variable (> 0).
    pub edges: Vec<f64>,
    /// Required accuracy: stop once the centre is best and every edge is shorter than this.
    pub accuracy: f64,
}

impl EvolutionOptions {
    /// The article's edges (0.4) and accuracy (0.025) around any start point.
    pub fn new(start: Vec<f64>) -> Self {
        let edges = vec![0.4; start.len()];
        EvolutionOptions {
            start,
            edges,
            accuracy: 0.025,
        }
    }
}

impl Default for EvolutionOptions {
    /// The article's run-up search: (T, ΔT) = (10.7 s, 0.4 s), edges 0.4 s, accuracy 0.025 s.
    fn default() -> Self {
        EvolutionOptions::new(vec![10.7, 0.4])
    }
}

/// What an iteration decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvolutionStep {
    /// Corner `corner` (in corner order) was best: it is the next centre, same edges.
    Moved { corner: usize },
    /// The centre was best and the edges were not yet short enough: edges halved.
    Halved,
    /// The centre was best and every edge was shorter than the accuracy: stop.
    Converged,
}

/// One iteration as the article tabulates it.
#[derive(Debug, Clone, PartialEq)]
pub struct EvolutionIteration {
    pub centre: Evaluation,
    /// The 2ⁿ corners in corner order (see the module documentation).
    pub corners: Vec<Evaluation>,
    /// Edge lengths of this iteration's hypercube.
    pub edges: Vec<f64>,
    pub step: EvolutionStep,
}

/// Largest number of variables: 2ⁿ corners per iteration must stay a sane batch.
const MAX_DIMENSION: usize = 16;

/// The solver's state: the centre's lattice offsets and how often the edges were halved.
#[derive(Debug, Clone)]
pub struct EvolutionMethod {
    options: EvolutionOptions,
    centre: Vec<i64>,
    halvings: i32,
    converged: bool,
}

impl EvolutionMethod {
    /// Validates the options; the objective's dimension is checked when the run starts.
    pub fn new(options: EvolutionOptions) -> Result<Self> {
        check_start_edges(&options.start, &options.edges)?;
        positive("optimize.accuracy", options.accuracy)?;
        if options.start.len() > MAX_DIMENSION {
            return Err(MrsfdError::invalid(
                "optimize.start",
                format!("{} variables", options.start.len()),
                &format!("at most {MAX_DIMENSION} variables (2ⁿ corners per iteration)"),
            ));
        }
        Ok(EvolutionMethod {
            centre: vec![0; options.start.len()],
            halvings: 0,
            converged: false,
            options,
        })
    }

    pub fn options(&self) -> &EvolutionOptions {
        &self.options
    }

    /// Edge lengths of the current hypercube.
    pub fn edges(&self) -> Vec<f64> {
        let scale = 0.5f64.powi(self.halvings);
        self.options.edges.iter().map(|e| e * scale).collect()
    }

    /// Half the current edges: the ± the article reports with the optimum.
    pub fn half_edges(&self) -> Vec<f64> {
        let scale = 0.5f64.powi(self.halvings + 1);
        self.options.edges.iter().map(|e| e * scale).collect()
    }

    /// The current centre.
    pub fn centre(&self) -> Vec<f64> {
        self.point(&self.centre)
    }

    fn point(&self, k: &[i64]) -> Vec<f64> {
        let h = self.half_edges();
        self.options
            .start
            .iter()
            .zip(k)
            .zip(h)
            .map(|((&s, &k), h)| s + k as f64 * h)
            .collect()
    }

    /// Lattice offsets of corner `j` (see the corner order in the module documentation).
    fn corner(&self, j: usize) -> Vec<i64> {
        self.centre
            .iter()
            .enumerate()
            .map(|(i, &k)| if (j >> i) & 1 == 1 { k + 1 } else { k - 1 })
            .collect()
    }
}

/// Lattice offsets stay exact in f64 below this.
const MAX_OFFSET: i64 = 1 << 52;

impl Solver for EvolutionMethod {
    type Record = EvolutionIteration;

    fn init(&mut self, evaluator: &mut Evaluator<'_>) -> Step<()> {
        check_start(evaluator, &self.options.start)?;
        Ok(())
    }

    fn next_iter(&mut self, evaluator: &mut Evaluator<'_>) -> Step<EvolutionIteration> {
        let n = self.centre.len();
        let corners: Vec<Vec<i64>> = (0..1usize << n).map(|j| self.corner(j)).collect();
        let mut points = Vec::with_capacity(corners.len() + 1);
        points.push(self.centre());
        points.extend(corners.iter().map(|k| self.point(k)));
        let mut values = evaluator.evaluate(&points)?;

        // Strict `<`: the centre wins ties, then the first corner in corner order.
        let mut best = 0;
        for (i, e) in values.iter().enumerate().skip(1) {
            if e.value < values[best].value {
                best = i;
            }
        }
        let edges = self.edges();
        let step = if best > 0 {
            self.centre = corners[best - 1].clone();
            EvolutionStep::Moved { corner: best - 1 }
        } else if edges.iter().all(|&e| e < self.options.accuracy) {
            self.converged = true;
            EvolutionStep::Converged
        } else {
            if self.centre.iter().any(|k| k.abs() >= MAX_OFFSET / 2) {
                return Err(MrsfdError::invalid(
                    "optimize.accuracy",
                    self.options.accuracy,
                    "not so small against the edges and the distance travelled that the \
                     hypercube lattice overflows; use a larger accuracy",
                )
                .into());
            }
            self.halvings += 1;
            self.centre.iter_mut().for_each(|k| *k *= 2);
            EvolutionStep::Halved
        };

        let centre = values.remove(0);
        Ok(EvolutionIteration {
            centre,
            corners: values,
            edges,
            step,
        })
    }

    fn terminate(&self) -> Option<Termination> {
        self.converged.then_some(Termination::Converged)
    }

    fn uncertainty(&self) -> Option<Vec<f64>> {
        Some(self.half_edges())
    }
}
