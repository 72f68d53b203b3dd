//! Time integration of one smooth segment with diffsol.
//!
//! A segment lies between two declared discontinuities of the schedules, so the
//! solver restarts (order 1, fresh history) at every kink or jump instead of
//! discovering it by step rejections.

use crate::cancel::Cancel;
use crate::dynamics::{Counters, Drive, Rotordynamics};
use crate::error::{MrsfdError, Result};
use crate::schedule::{CurrentPiece, SpeedPiece};
// The step control is the integrator's input: at this path too, for its users.
pub use crate::step_control::{Method, StepControl};
use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use std::cell::{Cell, RefCell};

type Mat = NalgebraMat<f64>;
type Lu = NalgebraLU<f64>;

/// Solver work over one or more segments.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    pub steps: u64,
    pub rejected_steps: u64,
    pub jacobian_evaluations: u64,
    pub nonlinear_failures: u64,
}

impl SolverStats {
    pub fn add(&mut self, other: &SolverStats) {
        self.steps += other.steps;
        self.rejected_steps += other.rejected_steps;
        self.jacobian_evaluations += other.jacobian_evaluations;
        self.nonlinear_failures += other.nonlinear_failures;
    }
}

/// A disc this many clearances off centre when a step fails has run away: the failure is
/// reported as a divergence with its likely cause, not as a bare integrator message.
const RUNAWAY_CLEARANCES: f64 = 100.0;

/// A journal this far out (a fraction of the clearance) when trials hit the ring is at it.
const NEAR_RING: f64 = 0.9;

/// A Jacobian of the reduced ODE and the (t, x) it belongs to.
type JacobianAt = (f64, [f64; 6], [[f64; 6]; 6]);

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

/// What one segment hands the next: the last step size, and the work so far.
#[derive(Debug, Clone, Copy, Default)]
pub struct Carry {
    pub step_size: f64,
    pub stats: SolverStats,
}

/// Where an observer ends a segment early: the time and the state there.
pub type Stop = (f64, [f64; 6]);

/// What an accepted step shows its observer: the interval and the dense output on it.
pub struct StepView<'s> {
    pub t_prev: f64,
    pub t: f64,
    pub state_at: &'s dyn Fn(f64) -> [f64; 6],
    pub rate_at: &'s dyn Fn(f64) -> [f64; 6],
}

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

    /// Right-hand side for diffsol: failures are kept aside and signalled with NaN,
    /// so the solver retries with a smaller step and reports only persistent ones.
    fn rhs(&self, x: &[f64], t: f64, out: &mut [f64], failure: &RefCell<Option<MrsfdError>>) {
        let xs: [f64; 6] = x.try_into().expect("state of length 6");
        // A non-finite trial state comes from an earlier failure: keep that one's message.
        if !xs.iter().all(|v| v.is_finite()) {
            out.fill(f64::NAN);
            return;
        }
        let mut guess = self.journal_guess.get();
        match self
            .dynamics
            .derivative(&xs, &self.drive(t), guess.at(t), self.counters)
        {
            Ok((dx, w)) => {
                out.copy_from_slice(&dx);
                guess.record(t, w);
                self.journal_guess.set(guess);
            }
            Err(e) => {
                out.fill(f64::NAN);
                *failure.borrow_mut() = Some(with_time(e, t));
            }
        }
    }

    /// Jacobian–vector product from the analytic Jacobian of the reduced ODE, computed once
    /// per (t, x) and cached: diffsol asks for one column at a time.
    fn jacobian_product(
        &self,
        x: &[f64],
        t: f64,
        v: &[f64],
        y: &mut [f64],
        cache: &RefCell<Option<JacobianAt>>,
        failure: &RefCell<Option<MrsfdError>>,
    ) {
        let xs: [f64; 6] = x.try_into().expect("state of length 6");
        if !xs.iter().all(|v| v.is_finite()) {
            y.fill(f64::NAN);
            return;
        }
        let mut cached = cache.borrow_mut();
        let fresh = !matches!(&*cached, Some((tc, xc, _)) if *tc == t && *xc == xs);
        if fresh {
            match self.dynamics.jacobian(
                &xs,
                &self.drive(t),
                self.journal_guess.get().at(t),
                self.counters,
            ) {
                Ok(j) => *cached = Some((t, xs, j)),
                Err(e) => {
                    *failure.borrow_mut() = Some(with_time(e, t));
                    y.fill(f64::NAN);
                    return;
                }
            }
        }
        let j = &cached.as_ref().unwrap().2;
        for (yi, row) in y.iter_mut().zip(j.iter()) {
            *yi = row.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
        }
    }

    /// The flow from (t0, x0) to t1 and its monodromy Φ = ∂x(t1)/∂x0, from diffsol's BDF with
    /// forward sensitivities (the variational equations Φ' = J Φ, solved with the state's own
    /// steps and Newton matrices; docs/theory/frequency-response.md §2). Differencing the
    /// flow instead differences adaptive step sequences: its error is rtol/δ, ~1 % here.
    pub fn flow_with_monodromy(
        &self,
        control: &StepControl,
        (t0, t1): (f64, f64),
        x0: [f64; 6],
        carry: &mut Carry,
    ) -> Result<([f64; 6], [[f64; 6]; 6])> {
        let (h0, stats) = (&mut carry.step_size, &mut carry.stats);
        self.cancel.check(t0)?;
        let failure = RefCell::new(None);
        let omega_ref = self.speed.at(t0).speed.max(1.0);
        let length_scale = self.dynamics.length_scale();
        let scales = self.dynamics.state_scale(omega_ref);
        let atol: Vec<f64> = scales
            .iter()
            .map(|s| control.atol_m * s / length_scale)
            .collect();
        let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| self.rhs(x, t, y, &failure);
        let cache: RefCell<Option<JacobianAt>> = RefCell::new(None);
        let jvp = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
            self.jacobian_product(x, t, v, y, &cache, &failure)
        };
        // The parameters are the initial state itself: x(t0) = p, and f does not depend on p.
        let no_parameter_dependence =
            |_x: &[f64], _p: &[f64], _t: f64, _v: &[f64], y: &mut [f64]| y.fill(0.0);
        let problem = OdeBuilder::<Mat>::new()
            .t0(t0)
            .h0((*h0).min(t1 - t0))
            .rtol(control.rtol)
            .atol(atol)
            .p(x0)
            .rhs_sens_implicit(rhs, jvp, no_parameter_dependence)
            .init_sens(
                |p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(p),
                |_p: &[f64], _t: f64, v: &[f64], y: &mut [f64]| y.copy_from_slice(v),
                6,
            )
            .build()
            .map_err(|e| solver_error(t0, e));
        let mut problem = problem?;
        problem.ode_options.max_number_timesteps = usize::MAX;
        let mut solver = problem.bdf_sens::<Lu>().map_err(|e| solver_error(t0, e))?;
        solver.set_stop_time(t1).map_err(|e| solver_error(t0, e))?;
        let (mut t_prev, mut x_prev, mut taken) = (t0, x0, 0u64);
        loop {
            match solver.step() {
                Ok(reason) => {
                    let t = solver.state().t;
                    let x = read_state(solver.state().y);
                    if !x.iter().all(|v| v.is_finite()) {
                        let what = "the state became non-finite".to_string();
                        return Err(self.diverged(t, what, t_prev, x_prev));
                    }
                    self.cancel.check(t)?;
                    failure.borrow_mut().take();
                    (t_prev, x_prev) = (t, x);
                    taken += 1;
                    if matches!(reason, OdeSolverStopReason::TstopReached) {
                        break;
                    }
                    if stats.steps + taken >= control.max_steps as u64 {
                        return Err(MrsfdError::Solver {
                            time_s: t,
                            reason: format!("max_steps = {} reached", control.max_steps),
                        });
                    }
                }
                Err(e) => {
                    let cause = failure.borrow_mut().take();
                    return Err(self.step_failure(cause, e, t_prev, x_prev));
                }
            }
        }
        let s = solver.get_statistics();
        stats.add(&SolverStats {
            steps: s.number_of_steps as u64,
            rejected_steps: s.number_of_error_test_failures as u64,
            jacobian_evaluations: s.number_of_linear_solver_setups as u64,
            nonlinear_failures: s.number_of_nonlinear_solver_fails as u64,
        });
        *h0 = solver.state().h.abs();
        let mut monodromy = [[0.0; 6]; 6];
        // One sensitivity channel (a column of Φ) per parameter, stored one after the other.
        let channels = solver.state().s.clone_as_vec();
        for (j, column) in channels.chunks_exact(6).enumerate() {
            for (row, value) in monodromy.iter_mut().zip(column) {
                row[j] = *value;
            }
        }
        Ok((read_state(solver.state().y), monodromy))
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
        let mut go_on = |view: &StepView| observe(view).map(|()| None);
        self.integrate_until(control, span, x0, carry, &mut go_on)
            .map(|(_, x)| x)
    }

    /// As `integrate`, but `observe` may end the segment early at a time (t, x) inside the step
    /// it sees (a controller's decision, read on the dense output); returns where it ended.
    pub fn integrate_until(
        &self,
        control: &StepControl,
        (t0, t1): (f64, f64),
        x0: [f64; 6],
        carry: &mut Carry,
        observe: &mut dyn FnMut(&StepView) -> Result<Option<Stop>>,
    ) -> Result<(f64, [f64; 6])> {
        let (h0, stats) = (&mut carry.step_size, &mut carry.stats);
        self.cancel.check(t0)?;
        let failure = RefCell::new(None);
        let omega_ref = self.speed.at(t0).speed.max(1.0);
        let length_scale = self.dynamics.length_scale();
        let scales = self.dynamics.state_scale(omega_ref);
        let atol: Vec<f64> = scales
            .iter()
            .map(|s| control.atol_m * s / length_scale)
            .collect();
        let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| self.rhs(x, t, y, &failure);
        let cache: RefCell<Option<JacobianAt>> = RefCell::new(None);
        let jvp = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
            self.jacobian_product(x, t, v, y, &cache, &failure)
        };
        let mut problem = OdeBuilder::<Mat>::new()
            .t0(t0)
            .h0((*h0).min(t1 - t0))
            .rtol(control.rtol)
            .atol(atol)
            .rhs_implicit(rhs, jvp)
            .init(move |_p, _t, y| y.copy_from_slice(&x0), 6)
            .build()
            .map_err(|e| solver_error(t0, e))?;
        // Our own budget (max_steps over the whole run) is checked in the loop.
        problem.ode_options.max_number_timesteps = usize::MAX;

        macro_rules! run {
            ($solver:expr) => {{
                let mut solver = $solver.map_err(|e| solver_error(t0, e))?;
                solver.set_stop_time(t1).map_err(|e| solver_error(t0, e))?;
                let mut t_prev = t0;
                let mut x_prev = x0;
                let mut taken = 0usize;
                let mut stopped: Option<Stop>;
                loop {
                    match solver.step() {
                        Ok(reason) => {
                            let t = solver.state().t;
                            let x = read_state(solver.state().y);
                            if !x.iter().all(|v| v.is_finite()) {
                                let what = "the state became non-finite".to_string();
                                return Err(self.diverged(t, what, t_prev, x_prev));
                            }
                            let state_at = |tq: f64| -> [f64; 6] {
                                solver
                                    .interpolate(tq)
                                    .map_or([f64::NAN; 6], |v| read_state(&v))
                            };
                            let rate_at = |tq: f64| -> [f64; 6] {
                                solver
                                    .interpolate_dy(tq)
                                    .map_or([f64::NAN; 6], |v| read_state(&v))
                            };
                            stopped = observe(&StepView {
                                t_prev,
                                t,
                                state_at: &state_at,
                                rate_at: &rate_at,
                            })?;
                            if stopped.is_some() {
                                break;
                            }
                            self.cancel.check(t)?;
                            // A failed trial before this accepted step explains nothing now.
                            failure.borrow_mut().take();
                            t_prev = t;
                            x_prev = x;
                            taken += 1;
                            if matches!(reason, OdeSolverStopReason::TstopReached) {
                                break;
                            }
                            if stats.steps + taken as u64 >= control.max_steps as u64 {
                                return Err(MrsfdError::Solver {
                                    time_s: t,
                                    reason: format!("max_steps = {} reached", control.max_steps),
                                });
                            }
                        }
                        Err(e) => {
                            let cause = failure.borrow_mut().take();
                            return Err(self.step_failure(cause, e, t_prev, x_prev));
                        }
                    }
                }
                let s = solver.get_statistics();
                stats.add(&SolverStats {
                    steps: s.number_of_steps as u64,
                    rejected_steps: s.number_of_error_test_failures as u64,
                    jacobian_evaluations: s.number_of_linear_solver_setups as u64,
                    nonlinear_failures: s.number_of_nonlinear_solver_fails as u64,
                });
                *h0 = solver.state().h.abs();
                stopped.unwrap_or_else(|| (t1, read_state(solver.state().y)))
            }};
        }

        let x1 = match control.method {
            Method::Bdf => run!(problem.bdf::<Lu>()),
            Method::Esdirk34 => run!(problem.esdirk34::<Lu>()),
            Method::TrBdf2 => run!(problem.tr_bdf2::<Lu>()),
            Method::Tsit45 => run!(problem.tsit45()),
        };
        Ok(x1)
    }

    /// The error for a run that blew up after the last accepted (t_prev, x_prev).
    fn diverged(&self, t: f64, what: String, t_prev: f64, x_prev: [f64; 6]) -> MrsfdError {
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
            last_state: x_prev,
            cause,
        }
    }

    /// The error for a step that diffsol gave up on after the last accepted (t_prev, x_prev),
    /// from what the right-hand side saw on the failed trials since (`cause`).
    fn step_failure(
        &self,
        cause: Option<MrsfdError>,
        e: impl std::fmt::Display,
        t_prev: f64,
        x_prev: [f64; 6],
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
                self.diverged(t_prev, e.to_string(), t_prev, x_prev)
            }
            Some(other) => other,
            // A disc far beyond any physical reach: the integrator lost a runaway, say so.
            None if x_prev[0].hypot(x_prev[1]) > RUNAWAY_CLEARANCES * c => {
                self.diverged(t_prev, e.to_string(), t_prev, x_prev)
            }
            None => solver_error(t_prev, e),
        }
    }
}

fn read_state(y: &impl Vector<T = f64>) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (i, o) in out.iter_mut().enumerate() {
        *o = y.get_index(i);
    }
    out
}

fn solver_error(t: f64, e: impl std::fmt::Display) -> MrsfdError {
    MrsfdError::Solver {
        time_s: t,
        reason: e.to_string(),
    }
}

/// Attach the time to errors raised inside the right-hand side.
pub fn with_time(e: MrsfdError, t: f64) -> MrsfdError {
    match e {
        MrsfdError::Contact {
            y_d_m,
            z_d_m,
            radius_m,
            clearance_m,
            ..
        } => MrsfdError::Contact {
            time_s: t,
            y_d_m,
            z_d_m,
            radius_m,
            clearance_m,
        },
        MrsfdError::JournalVelocity {
            iterations,
            residual,
            ..
        } => MrsfdError::JournalVelocity {
            time_s: t,
            iterations,
            residual,
        },
        other => other,
    }
}
