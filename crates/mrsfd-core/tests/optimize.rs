//! The optimizer framework and the evolution method (docs/theory/objective.md §3) on objectives
//! whose minimum is known: the move/halve rule by hand, convergence, the cache, budget, cancel,
//! failures, bounds and determinism across thread counts. Nelder–Mead is checked the same way.

use mrsfd_core::optimize::{
    Bounds, Evaluation, EvolutionIteration, EvolutionMethod, EvolutionOptions, EvolutionStep,
    Executor, NelderMead, NelderMeadOperation, NelderMeadOptions, Objective, OptimizationResult,
    Solver, Status, Termination,
};
use mrsfd_core::{MrsfdError, Result};
use proptest::prelude::*;
use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// A closure objective that counts its calls and remembers every point it was called at.
struct Func<G> {
    n: usize,
    g: G,
    calls: AtomicUsize,
    seen: Mutex<Vec<Vec<f64>>>,
}

fn func<G: Fn(&[f64]) -> Result<f64> + Sync>(n: usize, g: G) -> Func<G> {
    Func {
        n,
        g,
        calls: AtomicUsize::new(0),
        seen: Mutex::new(Vec::new()),
    }
}

impl<G: Fn(&[f64]) -> Result<f64> + Sync> Objective for Func<G> {
    fn dimension(&self) -> usize {
        self.n
    }
    fn evaluate(&self, x: &[f64]) -> Result<f64> {
        self.calls.fetch_add(1, Ordering::SeqCst);
        self.seen.lock().unwrap().push(x.to_vec());
        (self.g)(x)
    }
}

fn quadratic(min: &[f64], weights: &[f64], x: &[f64]) -> f64 {
    x.iter()
        .zip(min)
        .zip(weights)
        .map(|((x, m), w)| w * (x - m).powi(2))
        .sum()
}

/// Σ b (x_{i+1} − x_i²)² + (1 − x_i)²; minimum 0 at (1, …, 1).
fn rosenbrock(b: f64, x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| b * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn evolution(start: &[f64], edges: &[f64], accuracy: f64) -> EvolutionMethod {
    EvolutionMethod::new(EvolutionOptions {
        start: start.to_vec(),
        edges: edges.to_vec(),
        accuracy,
    })
    .unwrap()
}

fn best(result: &OptimizationResult<impl Solver>) -> &Evaluation {
    result.best.as_ref().expect("something was evaluated")
}

/// The best point is at least as good as every point evaluated, and the first such.
fn assert_best_is_best<S: Solver>(result: &OptimizationResult<S>) {
    let best = best(result);
    let first_min = result
        .history
        .iter()
        .fold(None::<&Evaluation>, |m, e| match m {
            Some(m) if m.value <= e.value => Some(m),
            _ => Some(e),
        })
        .unwrap();
    assert_eq!(best, first_min);
    assert_eq!(result.history.len(), result.evaluations);
}

fn assert_near(x: &[f64], expected: &[f64], tol: f64) {
    for (i, (a, b)) in x.iter().zip(expected).enumerate() {
        assert!((a - b).abs() <= tol, "x[{i}] = {a}, expected {b} ± {tol}");
    }
}

// ---------------------------------------------------------------------------------------------
// The move/halve rule, by hand.

/// f = (x − 2.25)² + (y + 0.75)² from (0, 0), edges 2, accuracy 0.3. Dyadic numbers keep every
/// value exact, so the ties (iterations 2, 3, 4, 5) are real ties. Worked by hand:
///
/// | it | centre       | f(centre) | edges | best            | step      |
/// |----|--------------|-----------|-------|-----------------|-----------|
/// | 1  | (0, 0)       | 5.625     | 2     | (1, −1) = 1.625 | move c1   |
/// | 2  | (1, −1)      | 1.625     | 2     | (2, 0) = 0.625  | move c3   | ((2,−2) ties centre)
/// | 3  | (2, 0)       | 0.625     | 2     | centre (tie (3,−1)) | halve |
/// | 4  | (2, 0)       | 0.625     | 1     | (2.5,−0.5)=0.125| move c1   |
/// | 5  | (2.5, −0.5)  | 0.125     | 1     | centre (tie (2,−1)) | halve |
/// | 6  | (2.5, −0.5)  | 0.125     | 0.5   | (2.25,−0.75)=0  | move c0   |
/// | 7  | (2.25,−0.75) | 0         | 0.5   | centre          | halve     |
/// | 8  | (2.25,−0.75) | 0         | 0.25  | centre, 0.25 < 0.3 | stop   |
///
/// Fresh evaluations: 5, then 3 for each move (the old centre is a corner), but iteration 3 also
/// re-uses (1, 1) from iteration 1, iteration 5 re-uses (3, −1) and (2, 0), iteration 7 re-uses
/// (2, −1) and (2.5, −0.5); 4 new corners for each halving: 5+3+2+4+2+4+2+4 = 26.
#[test]
fn move_halve_rule_by_hand() {
    let f = func(2, |x| Ok(quadratic(&[2.25, -0.75], &[1.0, 1.0], x)));
    let r = Executor::new(&f, evolution(&[0.0, 0.0], &[2.0, 2.0], 0.3))
        .run()
        .unwrap();

    use EvolutionStep::*;
    let expected: [([f64; 2], f64, f64, EvolutionStep); 8] = [
        ([0.0, 0.0], 5.625, 2.0, Moved { corner: 1 }),
        ([1.0, -1.0], 1.625, 2.0, Moved { corner: 3 }),
        ([2.0, 0.0], 0.625, 2.0, Halved),
        ([2.0, 0.0], 0.625, 1.0, Moved { corner: 1 }),
        ([2.5, -0.5], 0.125, 1.0, Halved),
        ([2.5, -0.5], 0.125, 0.5, Moved { corner: 0 }),
        ([2.25, -0.75], 0.0, 0.5, Halved),
        ([2.25, -0.75], 0.0, 0.25, Converged),
    ];
    assert_eq!(r.iterations.len(), expected.len());
    for (it, (rec, (c, fc, e, step))) in r.iterations.iter().zip(&expected).enumerate() {
        assert_eq!(rec.centre.x, c.to_vec(), "iteration {}", it + 1);
        assert_eq!(rec.centre.value, *fc, "iteration {}", it + 1);
        assert_eq!(rec.edges, vec![*e, *e], "iteration {}", it + 1);
        assert_eq!(rec.step, *step, "iteration {}", it + 1);
    }

    // Iteration 1 in full: corner order (−,−), (+,−), (−,+), (+,+).
    let first = &r.iterations[0];
    let corners: Vec<(Vec<f64>, f64)> = first
        .corners
        .iter()
        .map(|e| (e.x.clone(), e.value))
        .collect();
    assert_eq!(
        corners,
        vec![
            (vec![-1.0, -1.0], 10.625),
            (vec![1.0, -1.0], 1.625),
            (vec![-1.0, 1.0], 13.625),
            (vec![1.0, 1.0], 4.625),
        ]
    );
    // Iteration 2: corner (2, −2) ties the centre at 1.625; the centre would win, (2, 0) is better.
    assert_eq!(r.iterations[1].corners[1].x, vec![2.0, -2.0]);
    assert_eq!(r.iterations[1].corners[1].value, 1.625);

    assert_eq!(r.termination, Termination::Converged);
    assert_eq!(r.evaluations, 26);
    assert_eq!(r.evaluations + r.cache_hits, 5 * 8);
    assert_eq!(f.calls.load(Ordering::SeqCst), 26);
    assert_eq!(best(&r).x, vec![2.25, -0.75]);
    assert_eq!(best(&r).value, 0.0);
    assert_eq!(r.uncertainty, Some(vec![0.125, 0.125]));
    assert_eq!(r.solver.half_edges(), vec![0.125, 0.125]);
}

/// Corners tie at the best value: the first in corner order wins (corner 2 = (−,+) over 3).
#[test]
fn first_corner_in_order_wins_a_tie() {
    let f = func(2, |x| Ok((x[1] - 1.0).powi(2)));
    let r = Executor::new(&f, evolution(&[0.0, 0.0], &[2.0, 2.0], 0.1))
        .max_iterations(1)
        .run()
        .unwrap();
    let it = &r.iterations[0];
    let values: Vec<f64> = it.corners.iter().map(|e| e.value).collect();
    assert_eq!(values, vec![4.0, 4.0, 0.0, 0.0]);
    assert_eq!(it.step, EvolutionStep::Moved { corner: 2 });
    assert_eq!(r.solver.centre(), vec![-1.0, 1.0]);
    assert_eq!(r.termination, Termination::MaxIterations);
}

/// A flat objective: the centre wins every tie, so the edges only halve. "Shorter than the
/// accuracy" is strict: 0.4 → 0.2 → 0.1 → 0.05 → 0.025 (not < 0.025) → 0.0125, stop.
#[test]
fn centre_wins_a_tie_and_shorter_is_strict() {
    let f = func(2, |_| Ok(1.0));
    let r = Executor::new(
        &f,
        EvolutionMethod::new(EvolutionOptions::default()).unwrap(),
    )
    .run()
    .unwrap();
    let edges: Vec<f64> = r.iterations.iter().map(|it| it.edges[0]).collect();
    assert_eq!(edges, vec![0.4, 0.2, 0.1, 0.05, 0.025, 0.0125]);
    assert!(r.iterations.iter().all(|it| it.centre.x == vec![10.7, 0.4]));
    assert_eq!(r.iterations.last().unwrap().step, EvolutionStep::Converged);
    assert_eq!(r.evaluations, 1 + 4 * 6);
    assert_eq!(r.uncertainty, Some(vec![0.00625, 0.00625]));
    // Every value ties: the best point is the first evaluated, the start.
    assert_best_is_best(&r);
    assert_eq!(best(&r).x, vec![10.7, 0.4]);
}

// ---------------------------------------------------------------------------------------------
// Convergence to known minima.

/// Diagonal quadratic Σ wᵢ(xᵢ − aᵢ)²: at the stop the centre beats every corner, which bounds
/// |xᵢ − aᵢ| ≤ h Σw / (2wᵢ) with h half the final edge, well inside the accuracy here.
#[test]
fn shifted_quadratic_2d_converges_within_accuracy() {
    let min = [10.53, 0.61];
    let f = func(2, move |x| Ok(quadratic(&min, &[1.0, 4.0], x)));
    let r = Executor::new(
        &f,
        EvolutionMethod::new(EvolutionOptions::default()).unwrap(),
    )
    .run()
    .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &min, 0.025);
    assert_best_is_best(&r);
    assert!(r
        .iterations
        .last()
        .unwrap()
        .edges
        .iter()
        .all(|&e| e < 0.025));
}

#[test]
fn shifted_quadratic_3d_converges_within_accuracy() {
    let min = [10.53, 0.61, -0.37];
    let f = func(3, move |x| Ok(quadratic(&min, &[1.0, 2.0, 3.0], x)));
    let r = Executor::new(
        &f,
        EvolutionMethod::new(EvolutionOptions::new(vec![10.7, 0.4, 0.0])).unwrap(),
    )
    .run()
    .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &min, 0.025);
    assert_best_is_best(&r);
    assert_eq!(r.iterations[0].corners.len(), 8);
}

/// The Rosenbrock valley (b = 100): the stop is within 0.025 of (1, 1) once the stopping
/// accuracy is fine enough for the valley's conditioning (κ ≈ 2500 at the minimum; see
/// `narrow_valley_stops_short` for the default accuracy).
#[test]
fn rosenbrock_2d_converges() {
    let f = func(2, |x| Ok(rosenbrock(100.0, x)));
    let r = Executor::new(&f, evolution(&[-1.2, 1.0], &[0.4, 0.4], 2e-5))
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[1.0, 1.0], 0.025);
    assert_best_is_best(&r);
}

#[test]
fn rosenbrock_3d_converges() {
    let f = func(3, |x| Ok(rosenbrock(100.0, x)));
    let r = Executor::new(&f, evolution(&[-1.2, 1.0, 1.0], &[0.4; 3], 2e-5))
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[1.0, 1.0, 1.0], 0.025);
    assert_best_is_best(&r);
}

/// The evolution method with default options on Rosenbrock's valley of steepness b, from the
/// classic start (−1.2, 1).
fn evolution_on_rosenbrock(b: f64) -> OptimizationResult<EvolutionMethod> {
    let f = func(2, move |x| Ok(rosenbrock(b, x)));
    Executor::new(
        &f,
        EvolutionMethod::new(EvolutionOptions::new(vec![-1.2, 1.0])).unwrap(),
    )
    .run()
    .unwrap()
}

/// A mild valley (b = 1) converges within the default accuracy from the classic start.
#[test]
fn mild_rosenbrock_converges_with_default_accuracy() {
    let r = evolution_on_rosenbrock(1.0);
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[1.0, 1.0], 0.025);
}

/// Known limitation of the method, pinned: in a narrow curved valley the centre can beat all
/// corners far from the minimum, so ± half the final edge understates the error. With b = 100
/// and accuracy 0.025 the search stops at (0.68125, 0.45625) (golden value of our own, from this
/// test), 0.3 and 0.5 away from (1, 1).
#[test]
fn narrow_valley_stops_short() {
    let r = evolution_on_rosenbrock(100.0);
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[0.68125, 0.45625], 1e-12);
    assert_eq!(r.iterations.len(), 82);
    assert_eq!(r.evaluations, 219);
}

// ---------------------------------------------------------------------------------------------
// The executor: cache, budget, cancel, failures, bounds.

/// A moved cube's corner opposite to the move is the old centre, bit for bit; it and every other
/// repeated point come from the cache, so the objective never sees a point twice.
#[test]
fn cache_reuses_old_points() {
    let f = func(2, |x| Ok(rosenbrock(1.0, x)));
    let r = Executor::new(
        &f,
        EvolutionMethod::new(EvolutionOptions::new(vec![0.0, 0.0])).unwrap(),
    )
    .run()
    .unwrap();
    let its = &r.iterations;
    assert!(
        r.evaluations < 5 * its.len(),
        "{} evaluations",
        r.evaluations
    );
    assert_eq!(r.evaluations + r.cache_hits, 5 * its.len());
    assert_eq!(f.calls.load(Ordering::SeqCst), r.evaluations);

    let seen = f.seen.lock().unwrap();
    let distinct: HashSet<Vec<u64>> = seen
        .iter()
        .map(|x| x.iter().map(|v| v.to_bits()).collect())
        .collect();
    assert_eq!(distinct.len(), seen.len(), "a point was evaluated twice");

    let mut moves = 0;
    for w in its.windows(2) {
        if let EvolutionStep::Moved { corner } = w[0].step {
            moves += 1;
            let opposite = corner ^ 0b11;
            assert_eq!(w[1].corners[opposite].x, w[0].centre.x);
            assert_eq!(w[1].centre.x, w[0].corners[corner].x);
        }
    }
    assert!(moves > 3);
}

/// A budget of 7: 5 for the first cube, then 2 of the second cube's 3 new points; the run stops
/// with the best of those 7.
#[test]
fn budget_stops_with_best_so_far() {
    let f = func(2, |x| Ok(quadratic(&[10.53, 0.61], &[1.0, 1.0], x)));
    let solver = || EvolutionMethod::new(EvolutionOptions::default()).unwrap();
    let r = Executor::new(&f, solver())
        .max_evaluations(7)
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::Budget);
    assert_eq!(r.evaluations, 7);
    assert_eq!(f.calls.load(Ordering::SeqCst), 7);
    assert_eq!(r.iterations.len(), 1);
    assert_best_is_best(&r);

    // The budget stops only when an evaluation beyond it is needed: exactly enough converges.
    let full = Executor::new(&f, solver()).run().unwrap();
    let exact = Executor::new(&f, solver())
        .max_evaluations(full.evaluations)
        .run()
        .unwrap();
    assert_eq!(exact.termination, Termination::Converged);
    assert_eq!(exact.best, full.best);
    let short = Executor::new(&f, solver())
        .max_evaluations(full.evaluations - 1)
        .run()
        .unwrap();
    assert_eq!(short.termination, Termination::Budget);

    // No budget at all: nothing evaluated, no best.
    let none = Executor::new(&f, solver())
        .max_evaluations(0)
        .run()
        .unwrap();
    assert_eq!(
        (none.termination, none.best, none.evaluations),
        (Termination::Budget, None, 0)
    );
}

#[test]
fn cancel_flag_stops_with_best_so_far() {
    let solver = || EvolutionMethod::new(EvolutionOptions::default()).unwrap();
    let quad = |x: &[f64]| quadratic(&[10.53, 0.61], &[1.0, 1.0], x);

    // Set before the run: nothing is evaluated.
    let f = func(2, |x| Ok(quad(x)));
    let flag = Arc::new(AtomicBool::new(true));
    let r = Executor::new(&f, solver()).cancel(flag).run().unwrap();
    assert_eq!(
        (r.termination, r.evaluations, r.best.is_none()),
        (Termination::Cancelled, 0, true)
    );

    // Set by the observer after the second iteration (as a Ctrl-C handler would).
    let f = func(2, |x| Ok(quad(x)));
    let flag = Arc::new(AtomicBool::new(false));
    let seen = Arc::clone(&flag);
    let mut reported = Vec::new();
    let r = Executor::new(&f, solver())
        .cancel(Arc::clone(&flag))
        .observer(|p| {
            reported.push((p.iteration, p.evaluations, p.best.unwrap().value));
            if p.iteration == 2 {
                seen.store(true, Ordering::SeqCst);
            }
        })
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::Cancelled);
    assert_eq!(r.iterations.len(), 2);
    assert_eq!(reported.len(), 2);
    assert_eq!(reported[1].1, r.evaluations);
    assert_eq!(reported[1].2, best(&r).value);
    assert_best_is_best(&r);

    // Set by the 7th objective call, in the middle of the second cube: its remaining points are
    // skipped, the points already evaluated are kept.
    let flag = Arc::new(AtomicBool::new(false));
    let inner = Arc::clone(&flag);
    let count = AtomicUsize::new(0);
    let f = func(2, move |x| {
        if count.fetch_add(1, Ordering::SeqCst) + 1 == 7 {
            inner.store(true, Ordering::SeqCst);
        }
        Ok(quad(x))
    });
    let r = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| Executor::new(&f, solver()).cancel(flag).run().unwrap());
    assert_eq!(r.termination, Termination::Cancelled);
    assert_eq!(r.iterations.len(), 1);
    assert!(
        r.evaluations >= 7 && r.evaluations <= 8,
        "{}",
        r.evaluations
    );
    assert_best_is_best(&r);
}

/// The objective fails at the start point and in a whole region (T > 10.8), and returns NaN at
/// one corner: those points are +∞ with their error kept, and the search still converges.
#[test]
fn failing_objective_is_survived() {
    let min = [10.53, 0.61];
    let f = func(2, move |x| {
        if x == [10.7, 0.4] || x[0] > 10.8 {
            Err(MrsfdError::Solver {
                time_s: 10.0,
                reason: "test failure".into(),
            })
        } else if (x[0] - 10.5).abs() < 1e-9 && (x[1] - 0.2).abs() < 1e-9 {
            Ok(f64::NAN)
        } else {
            Ok(quadratic(&min, &[1.0, 1.0], x))
        }
    });
    let r = Executor::new(
        &f,
        EvolutionMethod::new(EvolutionOptions::default()).unwrap(),
    )
    .run()
    .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &min, 0.025);
    assert_best_is_best(&r);

    let first = &r.iterations[0];
    assert!(matches!(
        first.centre.status,
        Status::Failed(MrsfdError::Solver { .. })
    ));
    assert_eq!(first.centre.value, f64::INFINITY);
    // Corners (−,−) = (10.5, 0.2) returned NaN; (+,·) = 10.9 lie in the failing region.
    assert!(matches!(
        first.corners[0].status,
        Status::Failed(MrsfdError::InvalidInput { .. })
    ));
    assert!(first.corners[1].status.as_str() == "failed" && first.corners[3].value.is_infinite());
    assert_eq!(first.corners[2].status, Status::Ok);
    assert_eq!(first.step, EvolutionStep::Moved { corner: 2 });
}

/// The box [0, 1]² with the minimum (0.05, 0.5) near its edge: the first cube's corners at
/// x = −0.1 are not evaluated (the objective panics if asked), they count as +∞.
#[test]
fn out_of_bounds_corners_are_not_evaluated() {
    let inside = |x: &[f64]| {
        assert!(
            (0.0..=1.0).contains(&x[0]) && (0.0..=1.0).contains(&x[1]),
            "evaluated out of bounds at {x:?}"
        );
    };
    let run = |min: [f64; 2]| {
        let f = func(2, move |x| {
            inside(x);
            Ok(quadratic(&min, &[1.0, 1.0], x))
        });
        let r = Executor::new(
            &f,
            EvolutionMethod::new(EvolutionOptions::new(vec![0.1, 0.3])).unwrap(),
        )
        .bounds(Bounds::new(vec![0.0, 0.0], vec![1.0, 1.0]).unwrap())
        .run()
        .unwrap();
        assert_eq!(f.calls.load(Ordering::SeqCst), r.evaluations);
        r
    };

    let r = run([0.05, 0.5]);
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[0.05, 0.5], 0.025);
    let first = &r.iterations[0];
    assert_eq!(first.corners[0].status, Status::OutOfBounds);
    assert_eq!(first.corners[2].status, Status::OutOfBounds);
    assert_eq!(first.corners[0].value, f64::INFINITY);
    let outside = r
        .iterations
        .iter()
        .flat_map(|it| &it.corners)
        .filter(|e| e.status == Status::OutOfBounds);
    assert!(outside.clone().all(|e| e.x[0] < 0.0));
    assert_eq!(
        r.evaluations + r.cache_hits + outside.count(),
        5 * r.iterations.len()
    );
    assert!(r.history.iter().all(|e| e.status == Status::Ok));

    // Known limitation, pinned: the corners are diagonal moves, so on an active bound the cube
    // cannot slide along it. With the minimum (−1, 0.5) outside, the search stops on x = 0 at
    // y = 0.4, not at the constrained minimum (0, 0.5).
    let r = run([-1.0, 0.5]);
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[0.0, 0.4], 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Determinism.

/// Every bit of an evolution record, in order.
fn fingerprint(its: &[EvolutionIteration]) -> Vec<u64> {
    let mut bits = Vec::new();
    for it in its {
        for e in std::iter::once(&it.centre).chain(&it.corners) {
            bits.extend(e.x.iter().map(|v| v.to_bits()));
            bits.push(e.value.to_bits());
        }
        bits.extend(it.edges.iter().map(|v| v.to_bits()));
        bits.push(match it.step {
            EvolutionStep::Moved { corner } => corner as u64,
            EvolutionStep::Halved => 1000,
            EvolutionStep::Converged => 1001,
        });
    }
    bits
}

fn with_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

/// The same records, bit for bit, with 1 and 2 threads (the objective's cost varies with the
/// point, so with 2 threads the evaluations finish in a different order).
#[test]
fn deterministic_for_1_and_2_threads() {
    let f = func(3, |x| {
        let spin = (x[0].to_bits() % 7) * 20_000;
        let mut acc = 0u64;
        for i in 0..spin {
            acc = acc.wrapping_add(i ^ x[1].to_bits());
        }
        std::hint::black_box(acc);
        Ok(rosenbrock(100.0, x) + (x[2] * 37.0).sin() * 1e-3)
    });
    let run = || {
        Executor::new(
            &f,
            EvolutionMethod::new(EvolutionOptions::new(vec![0.0, 0.0, 0.0])).unwrap(),
        )
        .run()
        .unwrap()
    };
    let one = with_threads(1, run);
    let two = with_threads(2, run);
    assert_eq!(fingerprint(&one.iterations), fingerprint(&two.iterations));
    assert_eq!(one.history, two.history);
    assert_eq!(one.best, two.best);
    assert_eq!(
        (one.evaluations, one.cache_hits),
        (two.evaluations, two.cache_hits)
    );

    let nm = || {
        Executor::new(
            &f,
            NelderMead::new(NelderMeadOptions::new(vec![0.0, 0.0, 0.0])).unwrap(),
        )
        .max_evaluations(300)
        .run()
        .unwrap()
    };
    let (a, b) = (with_threads(1, nm), with_threads(2, nm));
    assert_eq!(a.history, b.history);
    assert_eq!(a.iterations, b.iterations);
}

// ---------------------------------------------------------------------------------------------
// Invalid options are errors at construction or when the run starts; objective failures never are.

#[test]
fn invalid_options_are_reported_with_their_field() {
    let field = |e: MrsfdError| match e {
        MrsfdError::InvalidInput { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    let opts = |start: Vec<f64>, edges: Vec<f64>, accuracy: f64| {
        EvolutionMethod::new(EvolutionOptions {
            start,
            edges,
            accuracy,
        })
        .map(|_| ())
    };
    assert_eq!(
        field(opts(vec![1.0, 2.0], vec![0.4], 0.1).unwrap_err()),
        "optimize.edges"
    );
    assert_eq!(
        field(opts(vec![1.0], vec![-0.4], 0.1).unwrap_err()),
        "optimize.edges[0]"
    );
    assert_eq!(
        field(opts(vec![1.0], vec![0.4], 0.0).unwrap_err()),
        "optimize.accuracy"
    );
    assert_eq!(
        field(opts(vec![f64::NAN], vec![0.4], 0.1).unwrap_err()),
        "optimize.start[0]"
    );
    assert_eq!(
        field(opts(vec![], vec![], 0.1).unwrap_err()),
        "optimize.start"
    );
    assert_eq!(
        field(Bounds::new(vec![1.0], vec![0.0]).unwrap_err()),
        "optimize.bounds[0]"
    );

    // A 3-variable objective with a 2-variable start, or 1-variable bounds.
    let f = func(3, |_| Ok(0.0));
    let solver = || EvolutionMethod::new(EvolutionOptions::default()).unwrap();
    let e = Executor::new(&f, solver()).run().unwrap_err();
    assert_eq!(field(e), "optimize.start");
    let g = func(2, |_| Ok(0.0));
    let e = Executor::new(&g, solver())
        .bounds(Bounds::new(vec![0.0], vec![1.0]).unwrap())
        .run()
        .unwrap_err();
    assert_eq!(field(e), "optimize.bounds");
    assert_eq!(
        f.calls.load(Ordering::SeqCst) + g.calls.load(Ordering::SeqCst),
        0
    );
}

// ---------------------------------------------------------------------------------------------
// Nelder–Mead.

/// f = x² + y² from (1, 1), edges 1: simplex (1,1)=2, (2,1)=5, (1,2)=5; the worst is (1, 2)
/// (stable order), the centroid (1.5, 1), the reflection (2, 0) = 4 lies between the best and
/// the second worst, so it is accepted.
#[test]
fn nelder_mead_first_step_by_hand() {
    let f = func(2, |x| Ok(x[0] * x[0] + x[1] * x[1]));
    let solver = NelderMead::new(NelderMeadOptions {
        start: vec![1.0, 1.0],
        edges: vec![1.0, 1.0],
        accuracy: 1e-3,
        value_tolerance: f64::INFINITY,
    })
    .unwrap();
    let r = Executor::new(&f, solver).max_iterations(1).run().unwrap();
    let it = &r.iterations[0];
    assert_eq!(it.operation, NelderMeadOperation::Reflect);
    let simplex: Vec<(Vec<f64>, f64)> = it.simplex.iter().map(|e| (e.x.clone(), e.value)).collect();
    assert_eq!(
        simplex,
        vec![
            (vec![1.0, 1.0], 2.0),
            (vec![2.0, 0.0], 4.0),
            (vec![2.0, 1.0], 5.0)
        ]
    );
    assert_eq!(r.evaluations, 4);
    assert_eq!(r.termination, Termination::MaxIterations);
}

#[test]
fn nelder_mead_converges_on_quadratic_and_rosenbrock() {
    let min = [10.53, 0.61, -0.37];
    let f = func(3, move |x| Ok(quadratic(&min, &[1.0, 2.0, 3.0], x)));
    let r = Executor::new(
        &f,
        NelderMead::new(NelderMeadOptions::new(vec![10.7, 0.4, 0.0])).unwrap(),
    )
    .max_evaluations(2000)
    .run()
    .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &min, 0.025);
    assert_best_is_best(&r);

    let f = func(2, |x| Ok(rosenbrock(100.0, x)));
    let mut options = NelderMeadOptions::new(vec![-1.2, 1.0]);
    options.accuracy = 1e-4;
    let r = Executor::new(&f, NelderMead::new(options).unwrap())
        .max_evaluations(2000)
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert_near(&best(&r).x, &[1.0, 1.0], 0.025);
    let ops: HashSet<String> = r
        .iterations
        .iter()
        .map(|i| format!("{:?}", i.operation))
        .collect();
    assert!(ops.len() >= 3, "{ops:?}");
}

// ---------------------------------------------------------------------------------------------
// Properties over generated quadratics.

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// From any start within 2 of the minimum of a diagonal quadratic (weights 1–4), the search
    /// converges within the accuracy, the best point beats every evaluated one, and each
    /// iteration's record is consistent with the rule.
    #[test]
    fn evolution_on_random_quadratics(
        a in prop::array::uniform2(-2.0f64..2.0),
        d in prop::array::uniform2(-2.0f64..2.0),
        w in prop::array::uniform2(1.0f64..4.0),
    ) {
        let f = func(2, move |x| Ok(quadratic(&a, &w, x)));
        let start = vec![a[0] + d[0], a[1] + d[1]];
        let r = Executor::new(&f, EvolutionMethod::new(EvolutionOptions::new(start)).unwrap())
            .max_iterations(10_000)
            .run()
            .unwrap();
        prop_assert_eq!(r.termination, Termination::Converged);
        for (xi, ai) in best(&r).x.iter().zip(&a) {
            prop_assert!((xi - ai).abs() <= 0.025);
        }
        assert_best_is_best(&r);
        for w in r.iterations.windows(2) {
            let (it, next) = (&w[0], &w[1]);
            match it.step {
                EvolutionStep::Moved { corner } => {
                    prop_assert!(it.corners[corner].value < it.centre.value);
                    prop_assert_eq!(&next.centre.x, &it.corners[corner].x);
                    prop_assert_eq!(&next.edges, &it.edges);
                }
                EvolutionStep::Halved => {
                    prop_assert!(it.corners.iter().all(|c| c.value >= it.centre.value));
                    prop_assert_eq!(&next.centre.x, &it.centre.x);
                    prop_assert_eq!(next.edges[0], it.edges[0] / 2.0);
                }
                EvolutionStep::Converged => prop_assert!(false, "converged before the end"),
            }
        }
    }
}
