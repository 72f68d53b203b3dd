//! The settled orbit at constant speed and current, by shooting (issue 2, item 6b).
//!
//! The unbalance forcing at constant ω has period P = 2π/ω, so the steady orbit
//! is the fixed point of the one-period map x(t_s − P) ↦ x(t_s). Newton solves
//! it with a finite-difference Jacobian of the map; a few warm-up periods from the
//! static position bring the start inside Newton's basin.

use crate::error::{MrsfdError, Result};
use crate::integrate::{Carry, Segment, SolverStats, StepControl};
use nalgebra::{DMatrix, DVector};

/// Shooting settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shooting {
    pub warm_up_periods: usize,
    pub max_iterations: usize,
}

impl Default for Shooting {
    fn default() -> Self {
        Shooting {
            warm_up_periods: 4,
            max_iterations: 20,
        }
    }
}

/// State at `t_start` on the periodic orbit of `segment` (constant speed and current),
/// and the number of Newton iterations used.
pub fn settled_state(
    segment: &Segment,
    x_static: [f64; 6],
    t_start: f64,
    control: &StepControl,
    shooting: &Shooting,
    stats: &mut SolverStats,
) -> Result<([f64; 6], usize)> {
    let mut carry = Carry {
        step_size: 0.0,
        stats: *stats,
    };
    let mut result = shoot(segment, x_static, t_start, control, shooting, &mut carry);
    if let Err(MrsfdError::PeriodicOrbit { .. }) = result {
        // Near a lightly damped resonance the one-period map contracts slowly and Newton's
        // residual stalls at the integration noise (measured: 1e-6 scaled at 165 rad/s, 0 A,
        // e_T = 0.5 μm, against a 1e-6 acceptance). Flows 100× tighter are smooth enough;
        // only the orbits that failed pay for them.
        let fine = StepControl {
            rtol: (control.rtol / 100.0).max(1e-14),
            atol_m: control.atol_m / 100.0,
            ..*control
        };
        let first = carry.stats;
        result = shoot(segment, x_static, t_start, &fine, shooting, &mut carry)
            .map(|(x, iterations)| (x, iterations + shooting.max_iterations));
        if result.is_err() {
            carry.stats = first;
        }
    }
    *stats = carry.stats;
    result
}

fn shoot(
    segment: &Segment,
    x_static: [f64; 6],
    t_start: f64,
    control: &StepControl,
    shooting: &Shooting,
    carry: &mut Carry,
) -> Result<([f64; 6], usize)> {
    let omega = segment.speed.at(t_start).speed;
    let period = 2.0 * std::f64::consts::PI / omega;
    let scale = segment.dynamics.state_scale(omega);
    carry.step_size = period / 50.0;
    let mut flow = |x: [f64; 6], t0: f64, t1: f64| -> Result<[f64; 6]> {
        segment.integrate(control, (t0, t1), x, carry, &mut |_| Ok(()))
    };
    let fail = |reason: String| MrsfdError::PeriodicOrbit {
        speed_rad_s: omega,
        reason,
    };

    // Rigid supports hold the journal: only the disc states are unknown.
    let active = if segment.dynamics.is_rigid() { 4 } else { 6 };
    let t_a = t_start - period;
    let warm = shooting.warm_up_periods as f64 * period;
    let mut x = if warm > 0.0 {
        flow(x_static, t_a - warm, t_a)?
    } else {
        x_static
    };
    let norm = |r: &[f64; 6]| {
        r.iter()
            .zip(scale.iter())
            .map(|(a, s)| (a / s).abs())
            .fold(0.0, f64::max)
    };
    // The map is only as smooth as the integration: ask no more than that.
    let tolerance = (100.0 * control.rtol).max(1e-9);
    let residual = |fx: &[f64; 6], x: &[f64; 6]| {
        let mut r = [0.0; 6];
        for i in 0..6 {
            r[i] = fx[i] - x[i];
        }
        r
    };
    let mut fx = flow(x, t_a, t_start)?;
    let mut r = residual(&fx, &x);
    for iteration in 1..=shooting.max_iterations {
        if norm(&r) <= tolerance {
            return Ok((fx, iteration - 1));
        }
        let mut jac = DMatrix::<f64>::zeros(active, active);
        for j in 0..active {
            let delta = 1e-6 * scale[j];
            let mut xp = x;
            xp[j] += delta;
            let fp = flow(xp, t_a, t_start)?;
            for i in 0..active {
                jac[(i, j)] = (fp[i] - fx[i]) / delta - if i == j { 1.0 } else { 0.0 };
            }
        }
        let rhs = -DVector::<f64>::from_column_slice(&r[..active]);
        let reduced = jac
            .lu()
            .solve(&rhs)
            .ok_or_else(|| fail("singular shooting Jacobian (orbit not isolated)".into()))?;
        let mut step = [0.0; 6];
        step[..active].copy_from_slice(reduced.as_slice());
        // Damped update: halve the Newton step until the residual decreases.
        let mut lambda = 1.0;
        loop {
            let mut xn = x;
            for i in 0..6 {
                xn[i] += lambda * step[i];
            }
            // A full step can leave the clearance (or the journal solve's reach) even when the
            // orbit does not: that trial failed, not the orbit; a shorter step is tried. Other
            // failures (a step budget, a cancel) are the run's and end it.
            let fxn = match flow(xn, t_a, t_start) {
                Ok(fxn) => fxn,
                Err(
                    e @ (MrsfdError::Contact { .. }
                    | MrsfdError::JournalVelocity { .. }
                    | MrsfdError::Diverged { .. }),
                ) => {
                    if lambda < 1.0 / 64.0 {
                        return Err(fail(format!("every shortened Newton step failed: {e}")));
                    }
                    lambda *= 0.5;
                    continue;
                }
                Err(e) => return Err(e),
            };
            let rn = residual(&fxn, &xn);
            if norm(&rn) < norm(&r) || lambda < 1.0 / 64.0 {
                x = xn;
                fx = fxn;
                r = rn;
                break;
            }
            lambda *= 0.5;
        }
    }
    if norm(&r) <= tolerance {
        return Ok((fx, shooting.max_iterations));
    }
    Err(fail(format!(
        "residual {:.3e} (scaled) after {} Newton iterations",
        norm(&r),
        shooting.max_iterations
    )))
}
