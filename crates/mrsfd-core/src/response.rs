//! The nonlinear frequency response: the settled synchronous orbit against constant speed,
//! by continuation in speed (docs/theory/frequency-response.md).
//!
//! Each branch (one current, one sweep direction) starts from the static position at its
//! first speed and then takes the previous orbit as the next Newton guess. Where that
//! guess finds no orbit, or only an unstable one, the branch has passed a fold: the flow
//! from the previous orbit settles on the orbit that coexists there (a jump), as a slow
//! sweep on a test rig would.

use crate::dynamics::Rotordynamics;
use crate::error::{MrsfdError, Result};
use crate::fold::{trace_through_folds, Extent};
use crate::integrate::SolverStats;
use crate::model::{FilmModel, Model};
use crate::periodic::{settled_orbit, Orbit, Shooting};
use crate::response_point::{measure, with_segment};
use crate::schedule::{current_in_range, speed_in_range};
use rayon::prelude::*;

// A point and the options are the fold trace's too, Floquet's radius the periodic orbit's: at
// this path as well, where the response's users look for them.
pub use crate::periodic::spectral_radius;
pub use crate::response_point::{ResponseOptions, ResponsePoint};

/// Which way a branch sweeps the speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// Why a branch ended before its last speed.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// The journal would touch the damper ring.
    Contact { speed_rad_s: f64, message: String },
    /// The caller's cancel flag was raised.
    Cancelled { speed_rad_s: f64 },
}

impl Stop {
    pub fn speed_rad_s(&self) -> f64 {
        match self {
            Stop::Contact { speed_rad_s, .. } | Stop::Cancelled { speed_rad_s } => *speed_rad_s,
        }
    }

    pub fn message(&self) -> String {
        match self {
            Stop::Contact {
                speed_rad_s,
                message,
            } => format!("the branch stops at {speed_rad_s} rad/s: {message}"),
            Stop::Cancelled { speed_rad_s } => {
                format!("the branch was interrupted at {speed_rad_s} rad/s")
            }
        }
    }
}

/// A speed of the sweep at which no settled synchronous orbit was found (the response there
/// may not be periodic with the rotation); the branch goes on from the last orbit it found.
#[derive(Debug, Clone, PartialEq)]
pub struct Gap {
    pub speed_rad_s: f64,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub current_a: f64,
    pub direction: Direction,
    /// In sweep order.
    pub points: Vec<ResponsePoint>,
    pub gaps: Vec<Gap>,
    pub stop: Option<Stop>,
    /// Where the sweep jumped: the curve traced through the folds from the two orbits before
    /// the first jump, unstable middle branch included (empty without a jump).
    pub fold: Vec<ResponsePoint>,
    /// Why the fold trace ended early, if it did.
    pub fold_stop: Option<String>,
    pub stats: SolverStats,
}

/// Both sweeps for every current, branches in parallel (one per current and direction).
/// `speeds_rad_s` must increase; the down sweep takes it in reverse.
pub fn frequency_response(
    model: &Model,
    currents_a: &[f64],
    speeds_rad_s: &[f64],
    options: &ResponseOptions,
) -> Result<Vec<Branch>> {
    check_inputs(model, currents_a, speeds_rad_s, options)?;
    let jobs: Vec<(f64, Direction)> = currents_a
        .iter()
        .flat_map(|&i| [(i, Direction::Up), (i, Direction::Down)])
        .collect();
    jobs.par_iter()
        .map(|&(current, direction)| branch(model, current, speeds_rad_s, direction, options))
        .collect()
}

fn check_inputs(
    model: &Model,
    currents_a: &[f64],
    speeds_rad_s: &[f64],
    options: &ResponseOptions,
) -> Result<()> {
    model.validate()?;
    options.control.validate()?;
    if model.damper.film_model == FilmModel::Bingham {
        return Err(MrsfdError::invalid(
            "damper.film_model",
            "bingham",
            "a model that can be integrated (\"biviscous\", \"newtonian\", \"none\", \"rigid\")",
        ));
    }
    if currents_a.is_empty() {
        return Err(MrsfdError::invalid(
            "currents_a",
            "[]",
            "at least one current",
        ));
    }
    for (i, c) in currents_a.iter().enumerate() {
        current_in_range(&format!("currents_a[{i}]"), *c)?;
    }
    if speeds_rad_s.len() < 2 {
        return Err(MrsfdError::invalid(
            "speeds_rad_s",
            speeds_rad_s.len(),
            "at least 2 speeds",
        ));
    }
    for (i, w) in speeds_rad_s.iter().enumerate() {
        // The entry's name is formatted only for the error: once per speed it was 0.3 s
        // for ten million speeds, three times over (the response, then each branch).
        if speed_in_range("speeds_rad_s", *w).is_err() {
            speed_in_range(&format!("speeds_rad_s[{i}]"), *w)?;
        }
        if i > 0 && *w <= speeds_rad_s[i - 1] {
            return Err(MrsfdError::invalid(
                &format!("speeds_rad_s[{i}]"),
                w,
                &format!(
                    "more than speeds_rad_s[{}] = {} (increasing)",
                    i - 1,
                    speeds_rad_s[i - 1]
                ),
            ));
        }
    }
    if options.samples_per_step < 2 {
        return Err(MrsfdError::invalid(
            "samples_per_step",
            options.samples_per_step,
            "at least 2",
        ));
    }
    Ok(())
}

/// One branch: continuation in speed at constant current.
pub fn branch(
    model: &Model,
    current_a: f64,
    speeds_rad_s: &[f64],
    direction: Direction,
    options: &ResponseOptions,
) -> Result<Branch> {
    check_inputs(model, &[current_a], speeds_rad_s, options)?;
    let dynamics = Rotordynamics::new(model, options.quadrature)?
        .with_journal_tolerance(options.control.rtol, options.control.atol_m);
    let speeds: Vec<f64> = match direction {
        Direction::Up => speeds_rad_s.to_vec(),
        Direction::Down => speeds_rad_s.iter().rev().copied().collect(),
    };
    let mut out = Branch {
        current_a,
        direction,
        points: Vec::with_capacity(speeds.len()),
        gaps: Vec::new(),
        stop: None,
        fold: Vec::new(),
        fold_stop: None,
        stats: SolverStats::default(),
    };
    let mut previous: Option<(f64, [f64; 6])> = None;
    for &speed in &speeds {
        match orbit_at(
            &dynamics,
            current_a,
            speed,
            previous,
            options,
            &mut out.stats,
        ) {
            Ok(mut point) => {
                if !point.jumped && point.newton_iterations > CLEAN_NEWTON_ITERATIONS {
                    match crossed_a_fold(
                        &dynamics,
                        current_a,
                        &out.points,
                        speed,
                        options,
                        &mut out.stats,
                    ) {
                        Ok(crossed) => point.jumped = crossed,
                        // Interrupted while checking: the orbits so far are kept.
                        Err(MrsfdError::Cancelled { .. }) => {
                            out.stop = Some(Stop::Cancelled { speed_rad_s: speed });
                            break;
                        }
                        Err(e) => return Err(e),
                    }
                }
                previous = Some((speed, point.state));
                out.points.push(point);
            }
            Err(e @ MrsfdError::InvalidInput { .. }) => return Err(e),
            Err(MrsfdError::Cancelled { .. }) => {
                out.stop = Some(Stop::Cancelled { speed_rad_s: speed });
                break;
            }
            Err(e @ MrsfdError::Contact { .. }) => {
                let message = match e {
                    // Measured on a settled orbit (free journals): the orbit, not an instant.
                    MrsfdError::Contact {
                        radius_m,
                        clearance_m,
                        ..
                    } if radius_m > clearance_m => format!(
                        "the settled orbit would leave the clearance: max |r_D| = {radius_m:.6e} m \
                         > c = {clearance_m:.6e} m (the journal would touch the damper ring)"
                    ),
                    other => other.to_string(),
                };
                out.stop = Some(Stop::Contact {
                    speed_rad_s: speed,
                    message,
                });
                break;
            }
            Err(e) => {
                let reason = match e {
                    MrsfdError::PeriodicOrbit { reason, .. } => reason,
                    other => other.to_string(),
                };
                out.gaps.push(Gap {
                    speed_rad_s: speed,
                    message: format!(
                        "no settled synchronous orbit at {speed} rad/s, neither from the \
                         previous orbit nor after {} periods of the flow: {reason}",
                        options.transient_periods
                    ),
                });
            }
        }
    }
    if options.trace_folds && out.stop.is_none() {
        trace_first_fold(&dynamics, &mut out, speeds_rad_s, options)?;
    }
    Ok(out)
}

/// Newton from a good guess takes up to this many iterations (quadratic convergence to the
/// tolerance from one grid step away); more means it started far from the orbit it found,
/// which may lie on another branch.
const CLEAN_NEWTON_ITERATIONS: usize = 4;

/// Whether continuation to `speed` left the branch it followed: Newton can converge from the
/// previous orbit to an orbit of another branch across a fold. A short pseudo-arclength trace
/// from the last two orbits decides: it turns before `speed` only if a fold lies between.
fn crossed_a_fold(
    dynamics: &Rotordynamics,
    current_a: f64,
    points: &[ResponsePoint],
    speed: f64,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<bool> {
    let [.., a, b] = points else {
        return Ok(false);
    };
    let range = (
        a.speed_rad_s.min(speed) - (b.speed_rad_s - a.speed_rad_s).abs(),
        a.speed_rad_s.max(speed) + (b.speed_rad_s - a.speed_rad_s).abs(),
    );
    let probe = trace_through_folds(
        dynamics,
        current_a,
        (a, b),
        range,
        Extent::ProbeTo(speed),
        options,
        stats,
    );
    match probe {
        Ok((_, turns)) => Ok(turns > 0),
        Err(e @ (MrsfdError::Cancelled { .. } | MrsfdError::InvalidInput { .. })) => Err(e),
        // A trace that cannot get there proves nothing: keep the continued orbit.
        Err(_) => Ok(false),
    }
}

/// The fold trace of a branch that jumped after at least two continued orbits.
fn trace_first_fold(
    dynamics: &Rotordynamics,
    out: &mut Branch,
    speeds_rad_s: &[f64],
    options: &ResponseOptions,
) -> Result<()> {
    let p = &out.points;
    let Some(k) = (2..p.len()).find(|&k| p[k].jumped && !p[k - 1].jumped && !p[k - 2].jumped)
    else {
        return Ok(());
    };
    let range = (speeds_rad_s[0], speeds_rad_s[speeds_rad_s.len() - 1]);
    let (a, b) = (p[k - 2].clone(), p[k - 1].clone());
    match trace_through_folds(
        dynamics,
        out.current_a,
        (&a, &b),
        range,
        Extent::ThroughBothFolds,
        options,
        &mut out.stats,
    ) {
        Ok((points, _)) => out.fold = points,
        // Interrupted while tracing: the sweep's orbits are kept, the trace is not.
        Err(MrsfdError::Cancelled { .. }) => {
            let speed_rad_s = out.points.last().map_or(f64::NAN, |p| p.speed_rad_s);
            out.stop = Some(Stop::Cancelled { speed_rad_s });
        }
        Err(e @ MrsfdError::InvalidInput { .. }) => return Err(e),
        Err(e) => out.fold_stop = Some(format!("the fold trace stopped: {e}")),
    }
    Ok(())
}

/// Halvings of a speed step that continuation tries before it decides the branch has
/// folded away (a step of 1/16 of the grid's).
const STEP_HALVINGS: usize = 4;

/// The settled orbit at `speed`: by continuation from the previous orbit (halving the speed
/// step where Newton does not get there stably), or from the static position for a branch's
/// first point; by the flow from there where that finds no stable orbit (a jump).
fn orbit_at(
    dynamics: &Rotordynamics,
    current_a: f64,
    speed: f64,
    previous: Option<(f64, [f64; 6])>,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<ResponsePoint> {
    let rigid = dynamics.is_rigid();
    let stable = |orbit: &Orbit| orbit.spectral_radius(rigid) < 1.0;
    let continued = match previous {
        Some((from, x)) => continued_orbit(
            dynamics,
            current_a,
            (from, x),
            speed,
            STEP_HALVINGS,
            options,
            stats,
        ),
        None => shoot_at(
            dynamics,
            current_a,
            speed,
            dynamics.static_state(),
            options.shooting.warm_up_periods,
            options,
            stats,
        ),
    };
    // Past a fold (no orbit nearby) or onto an unstable orbit: the flow from the previous
    // orbit settles where a slow sweep would go.
    let after_transient = |stats: &mut SolverStats| {
        let start = previous.map_or_else(|| dynamics.static_state(), |(_, x)| x);
        let periods = options.transient_periods;
        shoot_at(dynamics, current_a, speed, start, periods, options, stats)
    };
    let (orbit, jumped) = match continued {
        Ok(orbit) if stable(&orbit) => (orbit, false),
        // No stable orbit to go to (the flow runs away, or finds this one): keep it.
        Ok(orbit) => match after_transient(stats) {
            Ok(settled) if stable(&settled) => (settled, true),
            Err(e @ MrsfdError::Cancelled { .. }) => return Err(e),
            _ => (orbit, false),
        },
        Err(MrsfdError::PeriodicOrbit { .. }) => (after_transient(stats)?, previous.is_some()),
        Err(e) => return Err(e),
    };
    with_segment(dynamics, current_a, speed, options, |segment| {
        measure(segment, &orbit, speed, jumped, options, stats)
    })
}

/// Newton at `to` from the orbit at `from`; where it fails or lands on an unstable orbit,
/// the step is halved (at most `halvings` times) through the orbit midway.
fn continued_orbit(
    dynamics: &Rotordynamics,
    current_a: f64,
    (from, x): (f64, [f64; 6]),
    to: f64,
    halvings: usize,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<Orbit> {
    let rigid = dynamics.is_rigid();
    let direct = shoot_at(dynamics, current_a, to, x, 0, options, stats);
    match &direct {
        Ok(orbit) if orbit.spectral_radius(rigid) < 1.0 => return direct,
        // A first flow from a distant guess can fail where the orbit does not.
        Err(
            MrsfdError::PeriodicOrbit { .. }
            | MrsfdError::Contact { .. }
            | MrsfdError::JournalVelocity { .. }
            | MrsfdError::Diverged { .. },
        )
        | Ok(_)
            if halvings > 0 => {}
        _ => return direct,
    }
    let mid = 0.5 * (from + to);
    let halved = continued_orbit(
        dynamics,
        current_a,
        (from, x),
        mid,
        halvings - 1,
        options,
        stats,
    )
    .and_then(|m| {
        continued_orbit(
            dynamics,
            current_a,
            (mid, m.state),
            to,
            halvings - 1,
            options,
            stats,
        )
    });
    match (halved, direct) {
        (Ok(orbit), _) if orbit.spectral_radius(rigid) < 1.0 => Ok(orbit),
        (Err(e @ MrsfdError::Cancelled { .. }), _) => Err(e),
        // The halved steps did no better: the direct result stands.
        (_, Ok(orbit)) => Ok(orbit),
        (halved, Err(direct)) => halved.or(Err(direct)),
    }
}

/// The settled orbit at constant `speed` and `current_a` from `start` after `warm_up_periods`.
fn shoot_at(
    dynamics: &Rotordynamics,
    current_a: f64,
    speed: f64,
    start: [f64; 6],
    warm_up_periods: usize,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<Orbit> {
    let shooting = Shooting {
        warm_up_periods,
        ..options.shooting
    };
    with_segment(dynamics, current_a, speed, options, |segment| {
        settled_orbit(segment, start, 0.0, &options.control, &shooting, stats)
    })
}
