//! Time integration of one smooth segment with diffsol.
//!
//! A segment lies between two declared discontinuities of the schedules, so the
//! solver restarts (order 1, fresh history) at every kink or jump instead of
//! discovering it by step rejections.

use crate::cancel::Cancel;
use crate::dynamics::{Counters, Drive, Rotordynamics};
use crate::error::{MrsfdError, Result};
use crate::schedule::{CurrentPiece, SpeedPiece};
use crate::segment::{self, SegmentEquations};
// The integrator's inputs and outputs: at this path too, for its users.
pub use crate::segment::{with_time, Carry, SolverStats};
pub use crate::step_control::{Method, StepControl};
use std::cell::Cell;

/// A disc this many clearances off centre when a step fails has run away: the failure is
/// reported as a divergence with its likely cause, not as a bare integrator message.
const RUNAWAY_CLEARANCES: f64 = 100.0;

/// A journal this far out (a fraction of the clearance) when trials hit the ring is at it.
const NEAR_RING: f64 = 0.9;

/// Warm start of the journal solve: the last journal velocities at two distinct times,
/// extrapolated linearly to the time of the next call. The whirl turns w by a few per
/// cent per step, so the previous value alone leaves a residual that the first Newton step
/// overshoots (measured at 1 A: ~170 N, a line search in a third of the solves).
#[derive(Debug, Clone, Copy, Default)]
pub struct JournalGuess {
    last: Option<(f64, [f64; 2])>,
    before: Option<(f64, [f64; 2])>,
}

impl JournalGuess {
    /// The guess at time t.
    pub fn at(&self, t: f64) -> [f64; 2] {
        match (self.last, self.before) {
            (Some((ta, wa)), Some((tb, wb))) if t != ta => {
                // Before both known times is a new start (a shooting flow), not a retry; and
                // at most a few steps ahead: a long step after a short one is no trend.
                if t < ta.min(tb) {
                    return wa;
                }
                let ratio = ((t - ta) / (ta - tb)).min(4.0);
                [
                    wa[0] + ratio * (wa[0] - wb[0]),
                    wa[1] + ratio * (wa[1] - wb[1]),
                ]
            }
            (Some((_, wa)), _) => wa,
            (None, _) => [0.0, 0.0],
        }
    }

    /// Remember the solution at time t (Newton iterates at one time replace each other).
    pub fn record(&mut self, t: f64, w: [f64; 2]) {
        match self.last {
            Some((ta, _)) if ta == t => {}
            previous => self.before = previous,
        }
        self.last = Some((t, w));
    }
}

/// Where an observer ends a segment early: the time and the state there.
pub type Stop = (f64, [f64; 6]);

/// What an accepted step of the Jeffcott rotor shows its observer.
pub type StepView<'s> = segment::StepView<'s, [f64; 6]>;

/// Everything fixed over one segment.
pub struct Segment<'a> {
    pub dynamics: &'a Rotordynamics,
    pub speed: SpeedPiece,
    pub current: CurrentPiece,
    pub unbalance_phase: f64,
    pub counters: &'a Counters,
    /// Warm start of the next journal solve.
    pub journal_guess: &'a Cell<JournalGuess>,
    /// Polled after every accepted step.
    pub cancel: &'a Cancel,
}

impl Segment<'_> {
    fn drive(&self, t: f64) -> Drive {
        let r = self.speed.at(t);
        Drive {
            unbalance_angle: r.angle + self.unbalance_phase,
            speed: r.speed,
            acceleration: r.acceleration,
            current: self.current.at(t),
        }
    }

    /// The flow from (t0, x0) to t1 and its monodromy Φ = ∂x(t1)/∂x0 (`segment::flow_with_monodromy`).
    pub fn flow_with_monodromy(
        &self,
        control: &StepControl,
        span: (f64, f64),
        x0: [f64; 6],
        carry: &mut Carry,
    ) -> Result<([f64; 6], [[f64; 6]; 6])> {
        let (x1, phi) = segment::flow_with_monodromy(self, control, span, &x0, carry)?;
        Ok((
            x1,
            std::array::from_fn(|i| std::array::from_fn(|j| phi[(i, j)])),
        ))
    }

    /// Integrate from (t0, x0) to t1, calling `observe` after every accepted step.
    pub fn integrate(
        &self,
        control: &StepControl,
        span: (f64, f64),
        x0: [f64; 6],
        carry: &mut Carry,
        observe: &mut dyn FnMut(&StepView) -> Result<()>,
    ) -> Result<[f64; 6]> {
        segment::integrate(self, control, span, &x0, carry, observe)
    }

    /// As `integrate`, but `observe` may end the segment early at a time (t, x) inside the step
    /// it sees (a controller's decision, read on the dense output); returns where it ended.
    pub fn integrate_until(
        &self,
        control: &StepControl,
        span: (f64, f64),
        x0: [f64; 6],
        carry: &mut Carry,
        observe: &mut dyn FnMut(&StepView) -> Result<Option<Stop>>,
    ) -> Result<(f64, [f64; 6])> {
        segment::integrate_until(self, control, span, &x0, carry, observe)
    }
}

impl SegmentEquations for Segment<'_> {
    type State = [f64; 6];
    type Jacobian = [[f64; 6]; 6];

    fn state_len(&self) -> usize {
        6
    }

    fn state_from(&self, value: impl Fn(usize) -> f64) -> [f64; 6] {
        std::array::from_fn(value)
    }

    fn absolute_tolerance(&self, atol_m: f64, t0: f64) -> Vec<f64> {
        let omega_ref = self.speed.at(t0).speed.max(1.0);
        let length_scale = self.dynamics.length_scale();
        let scales = self.dynamics.state_scale(omega_ref);
        scales.iter().map(|s| atol_m * s / length_scale).collect()
    }

    fn derivative(&self, t: f64, x: &[f64], out: &mut [f64]) -> Result<()> {
        let xs: [f64; 6] = x.try_into().expect("state of length 6");
        let mut guess = self.journal_guess.get();
        let (dx, w) = self
            .dynamics
            .derivative(&xs, &self.drive(t), guess.at(t), self.counters)?;
        out.copy_from_slice(&dx);
        guess.record(t, w);
        self.journal_guess.set(guess);
        Ok(())
    }

    /// The analytic Jacobian of the reduced ODE (dynamics.rs).
    fn jacobian(&self, t: f64, x: &[f64]) -> Result<[[f64; 6]; 6]> {
        let xs: [f64; 6] = x.try_into().expect("state of length 6");
        self.dynamics.jacobian(
            &xs,
            &self.drive(t),
            self.journal_guess.get().at(t),
            self.counters,
        )
    }

    fn apply_jacobian(j: &[[f64; 6]; 6], v: &[f64], y: &mut [f64]) {
        for (yi, row) in y.iter_mut().zip(j.iter()) {
            *yi = row.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
        }
    }

    fn cancel(&self) -> &Cancel {
        self.cancel
    }

    /// The error for a run that blew up after the last accepted (t_prev, x_prev).
    fn diverged(&self, t: f64, what: String, t_prev: f64, x_prev: &[f64; 6]) -> MrsfdError {
        let c = self.dynamics.length_scale();
        let eccentricity = x_prev[4].hypot(x_prev[5]) / c;
        let disc = x_prev[0].hypot(x_prev[1]) / c;
        let cause = if eccentricity > NEAR_RING {
            format!(
                "the journal was at {:.1} % of the clearance, where the film force grows as 1/h³ \
                 (a load too large for this damper: check the unbalance and the clearance)",
                100.0 * eccentricity
            )
        } else if disc > RUNAWAY_CLEARANCES {
            format!(
                "the disc had moved {disc:.3e} clearances off centre: the response grows without \
                 bound (check the stiffness, damping and unbalance values)"
            )
        } else {
            "a step the integrator could not resolve: try a smaller rtol".to_string()
        };
        MrsfdError::Diverged {
            time_s: t,
            what,
            last_time_s: t_prev,
            last_state: *x_prev,
            cause,
        }
    }

    /// The error for a step that diffsol gave up on after the last accepted (t_prev, x_prev),
    /// from what the right-hand side saw on the failed trials since (`cause`).
    fn step_failure(
        &self,
        cause: Option<MrsfdError>,
        e: String,
        t_prev: f64,
        x_prev: &[f64; 6],
    ) -> MrsfdError {
        let c = self.dynamics.length_scale();
        let near_ring = x_prev[4].hypot(x_prev[5]) >= NEAR_RING * c;
        match cause {
            // Trials beyond the ring from a journal at it: the film closed along the way, and
            // the contact is where the run last was (with its film thickness), not the trial.
            Some(MrsfdError::Contact { clearance_m, .. }) if near_ring => MrsfdError::Contact {
                time_s: t_prev,
                y_d_m: x_prev[4],
                z_d_m: x_prev[5],
                radius_m: x_prev[4].hypot(x_prev[5]),
                clearance_m,
            },
            // Trials thrown beyond the ring, or to a state whose film force overflows: the
            // run could not be followed from there, whatever a trial saw.
            Some(MrsfdError::Contact { .. }) | Some(MrsfdError::InvalidInput { .. }) => {
                self.diverged(t_prev, e, t_prev, x_prev)
            }
            Some(other) => other,
            // A disc far beyond any physical reach: the integrator lost a runaway, say so.
            None if x_prev[0].hypot(x_prev[1]) > RUNAWAY_CLEARANCES * c => {
                self.diverged(t_prev, e, t_prev, x_prev)
            }
            None => segment::solver_error(t_prev, e),
        }
    }
}
