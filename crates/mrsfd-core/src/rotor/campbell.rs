//! The Campbell diagram and the critical speeds of synchronous excitation
//! (docs/theory/multi-dof.md §11).

use super::assembly::Matrices;
use super::modal::{Mode, Whirl};
use super::mode_solver::ModeSolver;
use crate::cancel::Cancel;
use crate::error::{MrsfdError, Result};
use rayon::prelude::*;

/// The lowest modes at each speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Campbell {
    pub speeds_rad_s: Vec<f64>,
    /// `modes[i]`: the modes at `speeds_rad_s[i]`, by increasing frequency.
    pub modes: Vec<Vec<Mode>>,
}

impl Campbell {
    /// The frequency of the k-th forward (or backward) mode at each speed, None where fewer
    /// were found.
    pub fn branch(&self, whirl: Whirl, k: usize) -> Vec<Option<f64>> {
        self.modes
            .iter()
            .map(|modes| nth(modes, whirl, k))
            .collect()
    }
}

/// A speed at which a forward whirl frequency equals the speed: unbalance excites it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalSpeed {
    pub speed_rad_s: f64,
    /// Which forward mode, 0 the lowest.
    pub forward_mode: usize,
}

/// The lowest `count` modes at each of `speeds_rad_s` (ascending, ≥ 0).
pub fn campbell(matrices: &Matrices, speeds_rad_s: &[f64], count: usize) -> Result<Campbell> {
    campbell_with(matrices, speeds_rad_s, count, &Cancel::default())
}

/// `campbell`, the speeds in parallel (each is one dense eigenproblem of the whole model,
/// independent of the others), stopped between two speeds by `cancel`.
pub fn campbell_with(
    matrices: &Matrices,
    speeds_rad_s: &[f64],
    count: usize,
    cancel: &Cancel,
) -> Result<Campbell> {
    campbell_by(&ModeSolver::new(matrices), speeds_rad_s, count, cancel)
}

fn campbell_by(
    solver: &ModeSolver,
    speeds_rad_s: &[f64],
    count: usize,
    cancel: &Cancel,
) -> Result<Campbell> {
    check_speeds(speeds_rad_s)?;
    let modes = speeds_rad_s
        .par_iter()
        .map(|&w| {
            cancel.check(f64::NAN)?;
            solver.damped_modes(w, count)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Campbell {
        speeds_rad_s: speeds_rad_s.to_vec(),
        modes,
    })
}

/// The speeds where a forward frequency ω_d(Ω) crosses Ω, bracketed on the grid
/// `speeds_rad_s` and refined by regula falsi to 1e-10 relative (§11), for the lowest
/// `count` forward modes at the crossing (`forward_mode` their rank there; every oscillating
/// mode counts, an overdamped rigid-body mode on soft bearings too). A mode is followed from
/// one speed to the next by its shape, so the grid should resolve the diagram: a mode whose
/// shape changes by more than half (MAC < ½) between two grid speeds is lost there.
pub fn critical_speeds(
    matrices: &Matrices,
    speeds_rad_s: &[f64],
    count: usize,
) -> Result<Vec<CriticalSpeed>> {
    critical_speeds_with(matrices, speeds_rad_s, count, &Cancel::default())
}

/// `critical_speeds`, stopped by `cancel` between two eigenproblems (`Cancelled`).
pub fn critical_speeds_with(
    matrices: &Matrices,
    speeds_rad_s: &[f64],
    count: usize,
    cancel: &Cancel,
) -> Result<Vec<CriticalSpeed>> {
    critical_speeds_by(&ModeSolver::new(matrices), speeds_rad_s, count, cancel)
}

/// `critical_speeds_with` by the given mode solver (its tests compare the two solvers).
pub fn critical_speeds_by(
    solver: &ModeSolver,
    speeds_rad_s: &[f64],
    count: usize,
    cancel: &Cancel,
) -> Result<Vec<CriticalSpeed>> {
    // The lowest `count` forward modes are among the lowest 2·count of both whirls (each
    // forward mode has its backward twin below it); asked for `count` only, the second
    // forward mode was missing from every diagram and its critical speed never found. Two
    // more for an overdamped pair of rigid-body modes (soft magnetic bearings) that comes in
    // below ζ = 0.99 at speed and takes two places.
    let modes = 2 * count + 2;
    let diagram = campbell_by(solver, speeds_rad_s, modes, cancel)?;
    let at = |w: f64| -> Result<Vec<Mode>> {
        cancel.check(f64::NAN)?;
        solver.damped_modes(w, modes)
    };
    let mut found: Vec<CriticalSpeed> = Vec::new();
    for i in 0..speeds_rad_s.len().saturating_sub(1) {
        let (w0, w1) = (speeds_rad_s[i], speeds_rad_s[i + 1]);
        for a in diagram.modes[i]
            .iter()
            .filter(|m| m.whirl == Whirl::Forward)
        {
            // The same mode at the next speed is the one of the same shape, not the one of
            // the same rank: an overdamped mode entering the diagram shifts every rank, and
            // the rank's "branch" jumped from 655 to 2.5 rad/s between 0 and 100 rad/s on
            // ROSS's rotor_amb_example, a sign change with no crossing (issue 18).
            let Some(b) = follow(a, &diagram.modes[i + 1]) else {
                continue;
            };
            let (g0, g1) = (a.frequency_rad_s - w0, b.frequency_rad_s - w1);
            let crossing = if g0 == 0.0 {
                Some((w0, a.clone()))
            } else if g1 != 0.0 && g0.signum() != g1.signum() {
                crossing(&at, (w0, g0, a.clone()), (w1, g1, b.clone()))?
            } else {
                None
            };
            let Some((w, mode)) = crossing else { continue };
            let rank = forward_rank(&at(w)?, &mode);
            if rank < count
                && !found
                    .iter()
                    .any(|c| c.forward_mode == rank && (c.speed_rad_s - w).abs() <= 1e-8 * w)
            {
                found.push(CriticalSpeed {
                    speed_rad_s: w,
                    forward_mode: rank,
                });
            }
        }
    }
    if let (Some(&w), Some(last)) = (speeds_rad_s.last(), diagram.modes.last()) {
        for (rank, m) in last
            .iter()
            .filter(|m| m.whirl == Whirl::Forward)
            .enumerate()
            .take(count)
        {
            if m.frequency_rad_s == w && !found.iter().any(|c| c.speed_rad_s == w) {
                found.push(CriticalSpeed {
                    speed_rad_s: w,
                    forward_mode: rank,
                });
            }
        }
    }
    found.sort_by(|a, b| a.speed_rad_s.total_cmp(&b.speed_rad_s));
    Ok(found)
}

/// |aᴴ b|² of two unit shapes: 1 for the same shape, 0 for orthogonal ones (a forward mode
/// and its backward twin).
fn mac(a: &Mode, b: &Mode) -> f64 {
    a.shape.dotc(&b.shape).norm_sqr() / (a.shape.norm_squared() * b.shape.norm_squared())
}

/// The forward mode among `modes` of `a`'s shape (the largest MAC, at least ½), if any.
fn follow(a: &Mode, modes: &[Mode]) -> Option<Mode> {
    modes
        .iter()
        .filter(|m| m.whirl == Whirl::Forward)
        .map(|m| (mac(a, m), m))
        .filter(|(c, _)| *c >= 0.5)
        .max_by(|x, y| x.0.total_cmp(&y.0))
        .map(|(_, m)| m.clone())
}

/// The rank of `mode` (by shape) among the forward modes of `modes`.
fn forward_rank(modes: &[Mode], mode: &Mode) -> usize {
    let forward: Vec<&Mode> = modes.iter().filter(|m| m.whirl == Whirl::Forward).collect();
    (0..forward.len())
        .max_by(|&x, &y| mac(mode, forward[x]).total_cmp(&mac(mode, forward[y])))
        .unwrap_or(forward.len())
}

/// The speed in (lo, hi) where the followed mode's gap ω_d − Ω vanishes: regula falsi
/// (Illinois) on the gap, the mode followed by shape from the `lo` side, to 1e-10 relative
/// (§11). None if the mode is lost on the way or the gap does not close (a jump, not a
/// crossing).
fn crossing(
    at: &dyn Fn(f64) -> Result<Vec<Mode>>,
    lo: (f64, f64, Mode),
    hi: (f64, f64, Mode),
) -> Result<Option<(f64, Mode)>> {
    let ((mut a, mut ga, mut ma), (mut b, mut gb, _)) = (lo, hi);
    let mut side = 0i8;
    for _ in 0..200 {
        let w = if side.abs() > 3 {
            0.5 * (a + b) // Illinois stalled: one bisection step
        } else {
            (a * gb - b * ga) / (gb - ga)
        };
        let w = if w > a && w < b { w } else { 0.5 * (a + b) };
        let Some(m) = follow(&ma, &at(w)?) else {
            return Ok(None);
        };
        let g = m.frequency_rad_s - w;
        if g.abs() <= 1e-12 * w || b - a <= 1e-10 * b {
            return Ok((g.abs() <= 1e-6 * w).then_some((w, m)));
        }
        if g.signum() == ga.signum() {
            (a, ga, ma) = (w, g, m);
            side = if side > 0 { side + 1 } else { 1 };
            if side > 1 {
                gb *= 0.5;
            }
        } else {
            (b, gb) = (w, g);
            side = if side < 0 { side - 1 } else { -1 };
            if side < -1 {
                ga *= 0.5;
            }
        }
    }
    Ok(None)
}

fn nth(modes: &[Mode], whirl: Whirl, k: usize) -> Option<f64> {
    modes
        .iter()
        .filter(|m| m.whirl == whirl)
        .nth(k)
        .map(|m| m.frequency_rad_s)
}

fn check_speeds(speeds_rad_s: &[f64]) -> Result<()> {
    for (i, &w) in speeds_rad_s.iter().enumerate() {
        let ascending = i == 0 || w > speeds_rad_s[i - 1];
        if !((0.0..=1e6).contains(&w) && ascending) {
            return Err(MrsfdError::invalid(
                &format!("speeds_rad_s[{i}]"),
                w,
                "finite, 0 to 1e6 rad/s, strictly ascending",
            ));
        }
    }
    Ok(())
}
