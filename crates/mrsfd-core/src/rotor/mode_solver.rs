//! The lowest modes at a speed, by the dense Schur form for a small model and by
//! shift-invert block Arnoldi for a large one (docs/theory/multi-dof.md §10–§10.1).

use super::assembly::Matrices;
use super::krylov::LowModes;
use super::modal::{dense_modes, Mode};
use crate::error::{finite, Result};

/// The lowest `count` oscillating modes at the speed Ω, from the state-space eigenvalues
/// (§10). Overdamped (real) eigenvalues are left out.
pub fn damped_modes(matrices: &Matrices, speed_rad_s: f64, count: usize) -> Result<Vec<Mode>> {
    ModeSolver::new(matrices).damped_modes(speed_rad_s, count)
}

/// A model of at least this many states (2n) has its lowest modes found by shift-invert
/// block Arnoldi (§10.1); a smaller one by the dense Schur form, which is faster there.
const KRYLOV_STATES: usize = 400;

/// `damped_modes` at many speeds of one model, the work that does not depend on the speed
/// done once (§10.1).
pub struct ModeSolver<'a> {
    matrices: &'a Matrices,
    low: Option<LowModes>,
}

impl<'a> ModeSolver<'a> {
    /// Shift-invert Arnoldi for a model of `KRYLOV_STATES` states or more, the dense Schur
    /// form otherwise and wherever Arnoldi does not settle the modes.
    pub fn new(matrices: &'a Matrices) -> Self {
        if 2 * matrices.dof_count() >= KRYLOV_STATES {
            Self::krylov(matrices)
        } else {
            Self::dense(matrices)
        }
    }

    /// Always the dense Schur form.
    pub fn dense(matrices: &'a Matrices) -> Self {
        ModeSolver {
            matrices,
            low: None,
        }
    }

    /// Shift-invert Arnoldi whatever the size, where K can be inverted.
    pub fn krylov(matrices: &'a Matrices) -> Self {
        ModeSolver {
            matrices,
            low: LowModes::new(matrices),
        }
    }

    /// Whether this solver tries Arnoldi before the dense form.
    pub fn uses_krylov(&self) -> bool {
        self.low.is_some()
    }

    /// The modes by Arnoldi alone: None where it does not settle them (tests).
    pub fn krylov_modes(&self, speed_rad_s: f64, count: usize) -> Option<Vec<Mode>> {
        let low = self.low.as_ref()?;
        low.modes(self.matrices, speed_rad_s, count)
    }

    /// The lowest `count` oscillating modes at `speed_rad_s` (see [`damped_modes`]).
    pub fn damped_modes(&self, speed_rad_s: f64, count: usize) -> Result<Vec<Mode>> {
        finite("speed_rad_s", speed_rad_s)?;
        if let Some(modes) = self.krylov_modes(speed_rad_s, count) {
            return Ok(modes);
        }
        dense_modes(self.matrices, speed_rad_s, count)
    }
}
