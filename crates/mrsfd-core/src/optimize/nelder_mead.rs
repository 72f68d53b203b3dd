//! Nelder–Mead, plain and deterministic, as a reference against the evolution method
//! (docs/theory/objective.md §5).
//!
//! Standard coefficients (reflection 1, expansion 2, contraction ½, shrink ½) and the tie rules of
//! Lagarias et al. (1998): vertices are kept sorted by value with a stable sort, so a new vertex
//! goes after older vertices of equal value. The initial simplex is `start` and `start + edges[i]`
//! along each axis i. It stops when every vertex is within `accuracy` of the best one in every
//! coordinate and (if set) their values are within `value_tolerance` (SciPy's `xatol`, `fatol`).

use super::{check_start, check_start_edges, Evaluation, Evaluator, Solver, Step, Termination};
use crate::error::{positive, MrsfdError, Result};

const REFLECTION: f64 = 1.0;
const EXPANSION: f64 = 2.0;
const CONTRACTION: f64 = 0.5;
const SHRINK: f64 = 0.5;

/// Options of Nelder–Mead.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadOptions {
    pub start: Vec<f64>,
    /// Initial simplex: `start + edges[i]` along axis i (> 0).
    pub edges: Vec<f64>,
    /// Stop once every vertex is within this of the best one, in every coordinate.
    pub accuracy: f64,
    /// And (if finite) every vertex value is within this of the best value. +∞ disables it.
    pub value_tolerance: f64,
}

impl NelderMeadOptions {
    /// The evolution method's scales (edges 0.4, accuracy 0.025) around any start point.
    pub fn new(start: Vec<f64>) -> Self {
        let edges = vec![0.4; start.len()];
        NelderMeadOptions {
            start,
            edges,
            accuracy: 0.025,
            value_tolerance: f64::INFINITY,
        }
    }
}

impl Default for NelderMeadOptions {
    /// The article's start (T, ΔT) = (10.7 s, 0.4 s), as for the evolution method.
    fn default() -> Self {
        NelderMeadOptions::new(vec![10.7, 0.4])
    }
}

/// What an iteration did to the simplex.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NelderMeadOperation {
    Reflect,
    Expand,
    ContractOutside,
    ContractInside,
    Shrink,
}

/// The simplex after an iteration, best vertex first.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMeadIteration {
    pub operation: NelderMeadOperation,
    pub simplex: Vec<Evaluation>,
}

#[derive(Debug, Clone)]
pub struct NelderMead {
    options: NelderMeadOptions,
    /// n + 1 vertices sorted by value (empty before `init`).
    simplex: Vec<Evaluation>,
}

impl NelderMead {
    /// Validates the options; the objective's dimension is checked when the run starts.
    pub fn new(options: NelderMeadOptions) -> Result<Self> {
        check_start_edges(&options.start, &options.edges)?;
        positive("optimize.accuracy", options.accuracy)?;
        if options.value_tolerance.is_nan() || options.value_tolerance < 0.0 {
            return Err(MrsfdError::invalid(
                "optimize.value_tolerance",
                options.value_tolerance,
                "a number ≥ 0 (+∞ disables it)",
            ));
        }
        Ok(NelderMead {
            options,
            simplex: Vec::new(),
        })
    }

    pub fn options(&self) -> &NelderMeadOptions {
        &self.options
    }

    /// The current simplex, best vertex first.
    pub fn simplex(&self) -> &[Evaluation] {
        &self.simplex
    }

    fn sort(&mut self) {
        self.simplex.sort_by(|a, b| a.value.total_cmp(&b.value));
    }

    /// Per-coordinate largest distance of a vertex from the best one.
    fn spread(&self) -> Vec<f64> {
        let best = &self.simplex[0].x;
        (0..best.len())
            .map(|i| {
                self.simplex
                    .iter()
                    .map(|v| (v.x[i] - best[i]).abs())
                    .fold(0.0, f64::max)
            })
            .collect()
    }
}

/// `a + t (b − a)`.
fn along(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(&a, &b)| a + t * (b - a)).collect()
}

impl Solver for NelderMead {
    type Record = NelderMeadIteration;

    fn init(&mut self, evaluator: &mut Evaluator<'_>) -> Step<()> {
        check_start(evaluator, &self.options.start)?;
        let start = &self.options.start;
        let mut points = vec![start.clone()];
        for (i, &e) in self.options.edges.iter().enumerate() {
            let mut p = start.clone();
            p[i] += e;
            points.push(p);
        }
        self.simplex = evaluator.evaluate(&points)?;
        self.sort();
        Ok(())
    }

    fn next_iter(&mut self, evaluator: &mut Evaluator<'_>) -> Step<NelderMeadIteration> {
        let n = self.simplex.len() - 1;
        let mut centroid = vec![0.0; n];
        for v in &self.simplex[..n] {
            for (c, x) in centroid.iter_mut().zip(&v.x) {
                *c += x / n as f64;
            }
        }
        let f_best = self.simplex[0].value;
        let f_second = self.simplex[n - 1].value;
        let worst = self.simplex[n].clone();
        let mut one = |x: Vec<f64>| -> Step<Evaluation> { Ok(evaluator.evaluate(&[x])?.remove(0)) };

        let reflected = one(along(&centroid, &worst.x, -REFLECTION))?;
        let replacement = if reflected.value < f_best {
            let expanded = one(along(&centroid, &reflected.x, EXPANSION))?;
            if expanded.value < reflected.value {
                Some((expanded, NelderMeadOperation::Expand))
            } else {
                Some((reflected, NelderMeadOperation::Reflect))
            }
        } else if reflected.value < f_second {
            Some((reflected, NelderMeadOperation::Reflect))
        } else if reflected.value < worst.value {
            let contracted = one(along(&centroid, &reflected.x, CONTRACTION))?;
            (contracted.value <= reflected.value)
                .then_some((contracted, NelderMeadOperation::ContractOutside))
        } else {
            let contracted = one(along(&centroid, &worst.x, CONTRACTION))?;
            (contracted.value < worst.value)
                .then_some((contracted, NelderMeadOperation::ContractInside))
        };

        let operation = match replacement {
            Some((vertex, operation)) => {
                self.simplex[n] = vertex;
                operation
            }
            None => {
                let best = self.simplex[0].x.clone();
                let points: Vec<Vec<f64>> = self.simplex[1..]
                    .iter()
                    .map(|v| along(&best, &v.x, SHRINK))
                    .collect();
                let shrunk = evaluator.evaluate(&points)?;
                self.simplex.truncate(1);
                self.simplex.extend(shrunk);
                NelderMeadOperation::Shrink
            }
        };
        self.sort();
        Ok(NelderMeadIteration {
            operation,
            simplex: self.simplex.clone(),
        })
    }

    fn terminate(&self) -> Option<Termination> {
        if self.simplex.is_empty() {
            return None;
        }
        let small = self.spread().iter().all(|&d| d <= self.options.accuracy);
        let f_best = self.simplex[0].value;
        let flat = self.simplex.iter().all(|v| {
            // Two failed vertices (+∞ each) do not differ.
            v.value == f_best || v.value - f_best <= self.options.value_tolerance
        });
        (small && flat).then_some(Termination::Converged)
    }

    fn uncertainty(&self) -> Option<Vec<f64>> {
        (!self.simplex.is_empty()).then(|| self.spread())
    }
}
