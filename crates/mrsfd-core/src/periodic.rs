//! The settled orbit at constant speed and current, by shooting (issue 2, item 6b).
//!
//! The unbalance forcing at constant ω has period P = 2π/ω, so the steady orbit
//! is the fixed point of the one-period map x(t_s − P) ↦ x(t_s). Newton solves
//! it with the map's exact Jacobian, the monodromy matrix from the variational
//! equations (docs/theory/frequency-response.md §2); a few warm-up periods from the
//! static position bring the start inside Newton's basin.

use crate::error::{MrsfdError, Result};
use crate::integrate::Segment;
use crate::segment::{self, Carry, SegmentEquations, SolverStats};
use crate::step_control::StepControl;
use nalgebra::{DMatrix, DVector};

/// A rotor's equations at constant speed and currents, whose settled orbit `settle` finds.
pub trait PeriodicEquations: SegmentEquations {
    /// The rotation speed at t, rad/s (constant over the segment).
    fn speed_at(&self, t: f64) -> f64;

    /// The size of each state component at speed ω, the units the residual is measured in.
    fn state_scale(&self, omega: f64) -> Vec<f64>;

    /// How many leading components the orbit solves for; the others are held (the Jeffcott
    /// rotor's journal on rigid supports).
    fn orbit_unknowns(&self) -> usize {
        self.state_len()
    }
}

/// A settled orbit of any rotor: its state at the start, the monodromy matrix of the
/// one-period map there, and the Newton iterations it took.
#[derive(Debug, Clone, PartialEq)]
pub struct SettledOrbit<S> {
    pub state: S,
    pub monodromy: DMatrix<f64>,
    pub iterations: usize,
}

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

/// A periodic orbit: its state at `t_start`, the monodromy matrix of the one-period map
/// there (Floquet multipliers are its eigenvalues), and the Newton iterations it took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub state: [f64; 6],
    pub monodromy: [[f64; 6]; 6],
    pub iterations: usize,
}

impl Orbit {
    /// The Floquet multipliers (eigenvalues of the monodromy matrix) as (re, im), over the
    /// states that move (the disc's only, on rigid supports).
    pub fn floquet_multipliers(&self, rigid: bool) -> Vec<(f64, f64)> {
        let n = if rigid { 4 } else { 6 };
        let m = DMatrix::<f64>::from_fn(n, n, |i, j| self.monodromy[i][j]);
        m.complex_eigenvalues()
            .iter()
            .map(|c| (c.re, c.im))
            .collect()
    }

    /// Largest |multiplier|: below 1 the orbit attracts its neighbours (stable); NaN if any
    /// multiplier is NaN.
    pub fn spectral_radius(&self, rigid: bool) -> f64 {
        spectral_radius(&self.floquet_multipliers(rigid))
    }
}

/// Largest |μ|; NaN if any multiplier is (then the orbit is not called stable).
pub fn spectral_radius(multipliers: &[(f64, f64)]) -> f64 {
    multipliers
        .iter()
        .map(|(re, im)| re.hypot(*im))
        .fold(0.0, |a, b| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        })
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
    settle(segment, &x_static, t_start, control, shooting, stats)
        .map(|orbit| (orbit.state, orbit.iterations))
}

/// The periodic orbit of the Jeffcott rotor's `segment` reached from `start` (`settle`).
pub fn settled_orbit(
    segment: &Segment,
    start: [f64; 6],
    t_start: f64,
    control: &StepControl,
    shooting: &Shooting,
    stats: &mut SolverStats,
) -> Result<Orbit> {
    let orbit = settle(segment, &start, t_start, control, shooting, stats)?;
    Ok(Orbit {
        state: orbit.state,
        monodromy: std::array::from_fn(|i| std::array::from_fn(|j| orbit.monodromy[(i, j)])),
        iterations: orbit.iterations,
    })
}

/// The periodic orbit of `equations` reached from `start` after `shooting.warm_up_periods`
/// periods of the flow, with its monodromy matrix.
pub fn settle<E: PeriodicEquations>(
    equations: &E,
    start: &E::State,
    t_start: f64,
    control: &StepControl,
    shooting: &Shooting,
    stats: &mut SolverStats,
) -> Result<SettledOrbit<E::State>> {
    let mut carry = Carry {
        step_size: 0.0,
        stats: *stats,
    };
    let mut result = shoot(equations, start, t_start, control, shooting, &mut carry);
    if let Err(MrsfdError::PeriodicOrbit { .. }) = result {
        // Where the map's residual stalls at the integration noise (a very lightly damped
        // orbit, multipliers within 1e-3 of the unit circle), flows 100× tighter are
        // smooth enough; only the orbits that failed pay for them.
        let first = carry.stats;
        result = shoot(
            equations,
            start,
            t_start,
            &finer(control),
            shooting,
            &mut carry,
        )
        .map(|orbit| SettledOrbit {
            iterations: orbit.iterations + shooting.max_iterations,
            ..orbit
        });
        if result.is_err() {
            carry.stats = first;
        }
    }
    *stats = carry.stats;
    result
}

/// The flows' control for an orbit the run's own tolerances cannot settle.
fn finer(control: &StepControl) -> StepControl {
    StepControl {
        rtol: (control.rtol / 100.0).max(1e-14),
        atol_m: control.atol_m / 100.0,
        ..*control
    }
}

fn shoot<E: PeriodicEquations>(
    equations: &E,
    start: &E::State,
    t_start: f64,
    control: &StepControl,
    shooting: &Shooting,
    carry: &mut Carry,
) -> Result<SettledOrbit<E::State>> {
    let omega = equations.speed_at(t_start);
    let period = 2.0 * std::f64::consts::PI / omega.abs();
    let scale = equations.state_scale(omega);
    carry.step_size = period / 50.0;
    let fail = |reason: String| MrsfdError::PeriodicOrbit {
        speed_rad_s: omega,
        reason,
    };

    let active = equations.orbit_unknowns();
    let len = equations.state_len();
    let t_a = t_start - period;
    let warm = shooting.warm_up_periods as f64 * period;
    let mut x = if warm > 0.0 {
        let span = (t_a - warm, t_a);
        segment::integrate(equations, control, span, start, carry, &mut |_| Ok(()))?
    } else {
        start.clone()
    };
    let mut map =
        |x: &E::State| segment::flow_with_monodromy(equations, control, (t_a, t_start), x, carry);
    let norm = |r: &[f64]| {
        r.iter()
            .zip(scale.iter())
            .map(|(a, s)| (a / s).abs())
            .fold(0.0, f64::max)
    };
    // The map is only as smooth as the integration: ask no more than that.
    let tolerance = (100.0 * control.rtol).max(1e-9);
    let residual = |fx: &E::State, x: &E::State| -> Vec<f64> {
        fx.as_ref()
            .iter()
            .zip(x.as_ref())
            .map(|(a, b)| a - b)
            .collect()
    };
    let (fx, mut monodromy) = map(&x)?;
    let mut r = residual(&fx, &x);
    let mut iterations = 0;
    // Newton on x ↦ φ(x) − x, whose Jacobian is Φ − I (docs/theory/frequency-response.md §2).
    let newton_step = |monodromy: &DMatrix<f64>, r: &[f64]| -> Result<Vec<f64>> {
        let jac = DMatrix::<f64>::from_fn(active, active, |i, j| {
            monodromy[(i, j)] - if i == j { 1.0 } else { 0.0 }
        });
        let rhs = -DVector::<f64>::from_column_slice(&r[..active]);
        let reduced = jac
            .lu()
            .solve(&rhs)
            .ok_or_else(|| fail("singular shooting Jacobian (orbit not isolated)".into()))?;
        let mut step = vec![0.0; len];
        step[..active].copy_from_slice(reduced.as_slice());
        Ok(step)
    };
    let moved = |x: &E::State, step: &[f64], lambda: f64| {
        let mut xn = x.clone();
        for (v, s) in xn.as_mut().iter_mut().zip(step) {
            *v += lambda * s;
        }
        xn
    };
    loop {
        if norm(&r) <= tolerance {
            // The residual is small, but a lightly damped orbit (multipliers near the unit
            // circle) amplifies it by 1/(1 − μ) in the state: one last Newton correction,
            // from the Φ at hand, leaves only its square.
            let mut state = x;
            if let Ok(step) = newton_step(&monodromy, &r) {
                if step.iter().all(|v| v.is_finite()) {
                    for (v, s) in state.as_mut().iter_mut().zip(&step) {
                        *v += s;
                    }
                }
            }
            return Ok(SettledOrbit {
                state,
                monodromy,
                iterations,
            });
        }
        if iterations == shooting.max_iterations {
            return Err(fail(format!(
                "residual {:.3e} (scaled) after {} Newton iterations",
                norm(&r),
                shooting.max_iterations
            )));
        }
        iterations += 1;
        let step = newton_step(&monodromy, &r)?;
        // Damped update: halve the Newton step until the residual decreases.
        let mut lambda = 1.0;
        loop {
            let xn = moved(&x, &step, lambda);
            // A full step can leave the clearance (or the journal solve's reach) even when the
            // orbit does not: that trial failed, not the orbit; a shorter step is tried. Other
            // failures (a step budget, a cancel) are the run's and end it.
            let (fxn, mn) = match map(&xn) {
                Ok(flow) => flow,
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
                (x, monodromy, r) = (xn, mn, rn);
                break;
            }
            lambda *= 0.5;
        }
    }
}

impl PeriodicEquations for Segment<'_> {
    fn speed_at(&self, t: f64) -> f64 {
        self.speed.at(t).speed
    }

    fn state_scale(&self, omega: f64) -> Vec<f64> {
        self.dynamics.state_scale(omega).to_vec()
    }

    /// Rigid supports hold the journal: only the disc states are unknown.
    fn orbit_unknowns(&self) -> usize {
        if self.dynamics.is_rigid() {
            4
        } else {
            6
        }
    }
}
