//! The Campbell diagram and the critical speeds of synchronous excitation
//! (docs/theory/multi-dof.md §11).

use super::assembly::Matrices;
use super::modal::{damped_modes, Mode, Whirl};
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
    check_speeds(speeds_rad_s)?;
    let modes = speeds_rad_s
        .par_iter()
        .map(|&w| {
            cancel.check(f64::NAN)?;
            damped_modes(matrices, w, count)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Campbell {
        speeds_rad_s: speeds_rad_s.to_vec(),
        modes,
    })
}

/// The speeds where the k-th forward frequency ω_k(Ω) crosses Ω, bracketed on the grid
/// `speeds_rad_s` and refined by bisection to 1e-10 relative (§11). Modes are tracked by
/// their rank among the forward modes; a crossing between two grid speeds where the ranks
/// swap can be missed, so the grid should resolve the diagram.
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
    // The lowest `count` forward modes are among the lowest 2·count of both whirls (each
    // forward mode has its backward twin below it); asked for `count` only, the second
    // forward mode was missing from every diagram and its critical speed never found.
    let modes = 2 * count;
    let diagram = campbell_with(matrices, speeds_rad_s, modes, cancel)?;
    let gap = |k: usize, w: f64| -> Result<Option<f64>> {
        cancel.check(f64::NAN)?;
        Ok(nth(&damped_modes(matrices, w, modes)?, Whirl::Forward, k).map(|f| f - w))
    };
    let mut found = Vec::new();
    for k in 0..count {
        let branch = diagram.branch(Whirl::Forward, k);
        for i in 0..speeds_rad_s.len().saturating_sub(1) {
            let (Some(f0), Some(f1)) = (branch[i], branch[i + 1]) else {
                continue;
            };
            let (mut lo, mut hi) = (speeds_rad_s[i], speeds_rad_s[i + 1]);
            let (g_lo, g_hi) = (f0 - lo, f1 - hi);
            if g_lo == 0.0 {
                found.push(CriticalSpeed {
                    speed_rad_s: lo,
                    forward_mode: k,
                });
                continue;
            }
            if g_lo.signum() == g_hi.signum() || g_hi == 0.0 {
                continue;
            }
            while hi - lo > 1e-10 * hi {
                let mid = 0.5 * (lo + hi);
                match gap(k, mid)? {
                    Some(g) if g.signum() == g_lo.signum() => lo = mid,
                    Some(_) => hi = mid,
                    None => break,
                }
            }
            found.push(CriticalSpeed {
                speed_rad_s: 0.5 * (lo + hi),
                forward_mode: k,
            });
        }
        if let (Some(&w), Some(Some(f))) = (speeds_rad_s.last(), branch.last()) {
            if *f == w {
                found.push(CriticalSpeed {
                    speed_rad_s: w,
                    forward_mode: k,
                });
            }
        }
    }
    found.sort_by(|a, b| a.speed_rad_s.total_cmp(&b.speed_rad_s));
    Ok(found)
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
