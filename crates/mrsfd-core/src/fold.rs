//! A branch traced through its folds by pseudo-arclength continuation
//! (docs/theory/frequency-response.md §3).
//!
//! Where a sweep jumps, the orbit it followed has met an unstable orbit at a fold and gone.
//! Continuing in the arclength of the curve (x, ω) instead of in ω goes round the fold, along
//! the unstable middle branch, round the second fold and onto the branch the jump landed on:
//! the whole S of the bent resonance.

use crate::dynamics::Rotordynamics;
use crate::error::{MrsfdError, Result};
use crate::integrate::{Carry, SolverStats};
use crate::periodic::Orbit;
use crate::response_point::{measure, with_segment, ResponseOptions, ResponsePoint};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::TAU;

/// Points a fold trace may take at most.
const MAX_POINTS: usize = 400;
/// Corrector iterations before the arclength step is halved.
const MAX_CORRECTOR_ITERATIONS: usize = 8;
/// Cosine of the largest turn of the tangent accepted in one step.
const MIN_TANGENT_COSINE: f64 = 0.9;
/// Smallest arclength step, as a fraction of the first one.
const MIN_STEP_FRACTION: f64 = 1.0 / 64.0;

/// How far a fold trace goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Extent {
    /// Round both folds of the S and past the start's speed again.
    ThroughBothFolds,
    /// Only until the first turn, or past this speed without one.
    ProbeTo(f64),
}

/// The curve through the folds, starting from two neighbouring orbits `a`, `b` of a sweep
/// (b the later one, the first point of the trace), within `speed_range`, as far as
/// `extent` says. Every point is measured as a sweep's point (stability included). Returns
/// the points and the number of turns (folds) passed.
pub fn trace_through_folds(
    dynamics: &Rotordynamics,
    current_a: f64,
    (a, b): (&ResponsePoint, &ResponsePoint),
    speed_range: (f64, f64),
    extent: Extent,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<(Vec<ResponsePoint>, usize)> {
    let scaling = Scaling {
        active: if dynamics.is_rigid() { 4 } else { 6 },
        state_unit: dynamics.state_scale(b.speed_rad_s),
        speed_unit: (b.speed_rad_s - a.speed_rad_s).abs(),
    };
    let active = scaling.active;
    let (ua, ub) = (
        scaling.scaled(&a.state, a.speed_rad_s),
        scaling.scaled(&b.state, b.speed_rad_s),
    );
    let first_step = (&ub - &ua).norm();
    let mut tangent = (&ub - &ua) / first_step;
    let mut u = ub;
    let mut step = first_step;
    let mut points = vec![b.clone()];
    let mut turns = 0;
    let start_speed = b.speed_rad_s;
    let sweeps_up = b.speed_rad_s > a.speed_rad_s;
    let mut steps = 0;
    while steps < MAX_POINTS {
        steps += 1;
        let predicted = &u + &tangent * step;
        match correct(
            dynamics, current_a, &predicted, &tangent, &scaling, options, stats,
        ) {
            Ok((next, orbit)) => {
                let secant = &next - &u;
                let new_tangent = &secant / secant.norm();
                // A step that turns the curve by more than ~25° may have cut across to another
                // branch (the corrector converges to whatever is near): take it shorter.
                if new_tangent.dot(&tangent) < MIN_TANGENT_COSINE
                    && step > MIN_STEP_FRACTION * first_step
                {
                    step *= 0.5;
                    continue;
                }
                if new_tangent[active] * tangent[active] < 0.0 {
                    turns += 1;
                }
                tangent = new_tangent;
                u = next;
                let (_, w) = scaling.unscaled(&u);
                if w < speed_range.0 || w > speed_range.1 {
                    break;
                }
                // A probe only counts turns: measuring its orbits would be a flow each, unused.
                if extent == Extent::ThroughBothFolds {
                    let point = with_segment(dynamics, current_a, w, options, |segment| {
                        measure(segment, &orbit, w, false, options, stats)
                    })?;
                    points.push(point);
                }
                let past_start = if sweeps_up {
                    w > start_speed
                } else {
                    w < start_speed
                };
                let done = match extent {
                    Extent::ThroughBothFolds => turns >= 2 && past_start,
                    Extent::ProbeTo(target) => {
                        turns >= 1 || if sweeps_up { w >= target } else { w <= target }
                    }
                };
                if done {
                    break;
                }
                step = (step * 1.5).min(2.0 * first_step);
            }
            Err(e @ MrsfdError::Cancelled { .. }) => return Err(e),
            Err(_) if step > MIN_STEP_FRACTION * first_step => step *= 0.5,
            Err(e) => return Err(e),
        }
    }
    Ok((points, turns))
}

/// Unknowns u = (x, ω) scaled so that one state scale in x and one sweep step in ω weigh
/// alike in the arclength.
struct Scaling {
    active: usize,
    state_unit: [f64; 6],
    speed_unit: f64,
}

impl Scaling {
    fn scaled(&self, x: &[f64; 6], w: f64) -> DVector<f64> {
        let mut u = DVector::zeros(self.active + 1);
        for i in 0..self.active {
            u[i] = x[i] / self.state_unit[i];
        }
        u[self.active] = w / self.speed_unit;
        u
    }

    fn unscaled(&self, u: &DVector<f64>) -> ([f64; 6], f64) {
        let mut x = [0.0; 6];
        for i in 0..self.active {
            x[i] = u[i] * self.state_unit[i];
        }
        (x, u[self.active] * self.speed_unit)
    }
}

/// Newton on the bordered system G(x, ω) = φ(x; ω) − x = 0, τ · (u − u_p) = 0 from the
/// predicted u_p: the monodromy gives ∂G/∂x, a difference of two flows ∂G/∂ω.
fn correct(
    dynamics: &Rotordynamics,
    current_a: f64,
    predicted: &DVector<f64>,
    tangent: &DVector<f64>,
    scaling: &Scaling,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<(DVector<f64>, Orbit)> {
    let n = predicted.len();
    let active = n - 1;
    let tolerance = (100.0 * options.control.rtol).max(1e-9);
    let mut u = predicted.clone();
    for iteration in 0..MAX_CORRECTOR_ITERATIONS {
        let (x, w) = scaling.unscaled(&u);
        let (fx, monodromy) = flow(dynamics, current_a, w, x, options, stats, true)?;
        // The speed derivative by central differences of two plain flows (one integrator, so
        // alike step sequences): at 1e-4 ω the flow's noise (rtol/δ ~ 1e-4) and the
        // truncation (δ² ~ 1e-8) are both far below what a corrector needs.
        let dw = 1e-4 * w;
        let (ahead, _) = flow(dynamics, current_a, w + dw, x, options, stats, false)?;
        let (behind, _) = flow(dynamics, current_a, w - dw, x, options, stats, false)?;
        let scale = scaling.scaled(&[1.0; 6], 1.0);
        let mut residual = DVector::zeros(n);
        let mut jac = DMatrix::zeros(n, n);
        for i in 0..active {
            // Rows and columns in the scaled unknowns.
            residual[i] = (fx[i] - x[i]) * scale[i];
            for j in 0..active {
                let identity = if i == j { 1.0 } else { 0.0 };
                jac[(i, j)] = (monodromy[i][j] - identity) * scale[i] / scale[j];
            }
            jac[(i, active)] = (ahead[i] - behind[i]) / (2.0 * dw) * scale[i] / scale[active];
        }
        residual[active] = tangent.dot(&(&u - predicted));
        for j in 0..n {
            jac[(active, j)] = tangent[j];
        }
        let converged = residual.rows(0, active).amax() <= tolerance;
        if converged && iteration > 0 {
            let orbit = Orbit {
                state: x,
                monodromy,
                iterations: iteration,
            };
            return Ok((u, orbit));
        }
        let delta = jac
            .lu()
            .solve(&(-&residual))
            .ok_or_else(|| MrsfdError::PeriodicOrbit {
                speed_rad_s: w,
                reason: "singular bordered Jacobian in the fold trace".into(),
            })?;
        u += delta;
    }
    let (_, w) = scaling.unscaled(&u);
    Err(MrsfdError::PeriodicOrbit {
        speed_rad_s: w,
        reason: format!(
            "the arclength corrector did not converge in {MAX_CORRECTOR_ITERATIONS} iterations"
        ),
    })
}

/// One period of the flow at speed `w` from x at −P, with the monodromy if asked.
fn flow(
    dynamics: &Rotordynamics,
    current_a: f64,
    w: f64,
    x: [f64; 6],
    options: &ResponseOptions,
    stats: &mut SolverStats,
    with_monodromy: bool,
) -> Result<([f64; 6], [[f64; 6]; 6])> {
    let period = TAU / w;
    with_segment(dynamics, current_a, w, options, |segment| {
        let mut carry = Carry {
            step_size: period / 50.0,
            stats: *stats,
        };
        let out = if with_monodromy {
            segment.flow_with_monodromy(&options.control, (-period, 0.0), x, &mut carry)
        } else {
            segment
                .integrate(&options.control, (-period, 0.0), x, &mut carry, &mut |_| {
                    Ok(())
                })
                .map(|fx| (fx, [[0.0; 6]; 6]))
        };
        *stats = carry.stats;
        out
    })
}
