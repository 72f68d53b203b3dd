//! A general rotor's equations over one segment (docs/theory/multi-dof.md §16.5): its speed and
//! current pieces fixed, as the integrator every rotor shares (segment.rs) sees them.

use super::equations::Equations;
use crate::cancel::Cancel;
use crate::dynamics::Counters;
use crate::error::{MrsfdError, Result};
use crate::periodic::PeriodicEquations;
use crate::schedule::{CurrentPiece, SpeedPiece};
use crate::segment::{solver_error, with_time, SegmentEquations};
use nalgebra::DMatrix;
use std::cell::Cell;

/// Everything fixed over one segment.
pub(super) struct Segment<'a> {
    pub(super) eq: &'a Equations,
    pub(super) speed: SpeedPiece,
    pub(super) currents: Vec<CurrentPiece>,
    pub(super) counters: &'a Counters,
    /// Analytic Jacobians formed (one per (t, x) diffsol asks at).
    pub(super) jacobians: &'a Cell<u64>,
    pub(super) cancel: &'a Cancel,
}

impl Segment<'_> {
    /// The smallest clearance: the scale of positions in the shooting residual.
    fn clearance(&self) -> f64 {
        self.eq
            .dampers
            .iter()
            .map(|d| d.clearance)
            .fold(f64::INFINITY, f64::min)
    }

    /// (p, ṗ) at time t from the state x (the massless journals' velocities solved for).
    pub(super) fn expand(&self, x: &[f64], t: f64) -> Result<Vec<f64>> {
        let current = |d: usize| self.currents[d].at(t);
        self.eq
            .expand(x, self.speed.at(t), current, self.counters)
            .map_err(|e| with_time(e, t))
    }
}

impl SegmentEquations for Segment<'_> {
    type State = Vec<f64>;
    type Jacobian = DMatrix<f64>;

    fn state_len(&self) -> usize {
        self.eq.state_len()
    }

    fn state_from(&self, value: impl Fn(usize) -> f64) -> Vec<f64> {
        (0..self.eq.state_len()).map(value).collect()
    }

    /// atol on displacements, atol ω on velocities, as the Jeffcott rotor's.
    fn absolute_tolerance(&self, atol_m: f64, t0: f64) -> Vec<f64> {
        let n = self.eq.dof_count();
        let omega_ref = self.speed.at(t0).speed.abs().max(1.0);
        (0..self.eq.state_len())
            .map(|i| if i < n { atol_m } else { atol_m * omega_ref })
            .collect()
    }

    /// The sensitivities under the step control, each row's tolerance the state's over the
    /// clearance: the structure's undamped interior modes, which the state barely excites,
    /// grow in the sensitivities under BDF's high orders otherwise. Measured: on the
    /// six-element rotor of tests/python/test_general_rotor.py at 0 A, 150 rad/s, |μ| 152 at
    /// rtol 1e-8 against 0.951 at 1e-10 (0.950928 at both under the control); on ROSS's
    /// rotor_example on two MR dampers at its free critical speed, 1 A, Newton with such a
    /// monodromy stalled at 2.7e-8 after 20 + 20 iterations (3.2 s to settle under the control).
    fn sensitivity_tolerance(&self, atol_m: f64, t0: f64) -> Option<Vec<f64>> {
        let atol = self.absolute_tolerance(atol_m, t0);
        Some(atol.iter().map(|a| a / self.clearance()).collect())
    }
    fn derivative(&self, t: f64, x: &[f64], out: &mut [f64]) -> Result<()> {
        let current = |d: usize| self.currents[d].at(t);
        self.eq
            .derivative(x, self.speed.at(t), current, out, self.counters)
    }

    fn jacobian(&self, t: f64, x: &[f64]) -> Result<DMatrix<f64>> {
        let current = |d: usize| self.currents[d].at(t);
        let j = self
            .eq
            .jacobian(x, self.speed.at(t), current, self.counters)?;
        self.jacobians.set(self.jacobians.get() + 1);
        Ok(j)
    }

    fn apply_jacobian(j: &DMatrix<f64>, v: &[f64], y: &mut [f64]) {
        // y = Σ_k v_k J[:, k]: diffsol asks for one unit column at a time.
        y.fill(0.0);
        for (k, &vk) in v.iter().enumerate() {
            if vk != 0.0 {
                for (yi, jik) in y.iter_mut().zip(j.column(k).iter()) {
                    *yi += jik * vk;
                }
            }
        }
    }

    fn cancel(&self) -> &Cancel {
        self.cancel
    }

    fn diverged(&self, t: f64, what: String, _t_prev: f64, _x_prev: &Vec<f64>) -> MrsfdError {
        solver_error(t, what)
    }

    fn step_failure(
        &self,
        cause: Option<MrsfdError>,
        e: String,
        t_prev: f64,
        x_prev: &Vec<f64>,
    ) -> MrsfdError {
        match cause {
            // A trial beyond the ring from a journal close to it: the contact is where the run
            // last was.
            Some(MrsfdError::Contact { clearance_m, .. }) => {
                let at = |term: &super::equations::DamperTerm| {
                    [x_prev[term.journal.y], x_prev[term.journal.z]]
                };
                let near = self.eq.dampers.iter().find(|term| {
                    let j = at(term);
                    j[0].hypot(j[1]) >= 0.9 * term.clearance
                });
                match near {
                    Some(term) => {
                        let j = at(term);
                        MrsfdError::Contact {
                            time_s: t_prev,
                            y_d_m: j[0],
                            z_d_m: j[1],
                            radius_m: j[0].hypot(j[1]),
                            clearance_m,
                        }
                    }
                    None => solver_error(t_prev, e),
                }
            }
            Some(other) => other,
            None => solver_error(t_prev, e),
        }
    }
}

impl PeriodicEquations for Segment<'_> {
    fn speed_at(&self, t: f64) -> f64 {
        self.speed.at(t).speed
    }

    /// The clearance for positions, clearance × ω for velocities.
    fn state_scale(&self, omega: f64) -> Vec<f64> {
        let n = self.eq.dof_count();
        (0..self.state_len())
            .map(|i| {
                if i < n {
                    self.clearance()
                } else {
                    self.clearance() * omega.abs()
                }
            })
            .collect()
    }
}
