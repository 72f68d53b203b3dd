//! One smooth segment of a run, integrated by diffsol: the integrator every rotor shares.
//!
//! A segment lies between two declared discontinuities of the schedules, so the solver
//! restarts (order 1, fresh history) at every kink or jump instead of discovering it by step
//! rejections. What differs between rotors is only their equations over the segment
//! (`SegmentEquations`): the Jeffcott rotor's six states and the general rotor's (p, v_m)
//! both run through the same loop, the same failure handling and the same sensitivities.

use crate::cancel::Cancel;
use crate::error::{MrsfdError, Result};
use crate::step_control::{Method, StepControl};
use diffsol::ode_solver::OdeSolverStatistics;
use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use nalgebra::DMatrix;
use std::cell::RefCell;

type Mat = NalgebraMat<f64>;
type Lu = NalgebraLU<f64>;

/// A rotor's first-order equations over one segment (its speed and current pieces fixed).
pub trait SegmentEquations {
    /// The integrator's state: an array for the Jeffcott rotor, a vector for a general one.
    type State: Clone + AsRef<[f64]> + AsMut<[f64]>;
    /// What `jacobian` forms once per (t, x) and `apply_jacobian` multiplies by.
    type Jacobian;

    fn state_len(&self) -> usize;

    /// The state whose component i is `value(i)`.
    fn state_from(&self, value: impl Fn(usize) -> f64) -> Self::State;

    /// The integrator's absolute tolerance of each component for a displacement tolerance
    /// `atol_m`, on a segment starting at `t0` (velocities scale with the speed there).
    fn absolute_tolerance(&self, atol_m: f64, t0: f64) -> Vec<f64>;

    /// dx/dt at (t, x) into `out`, from a finite x.
    fn derivative(&self, t: f64, x: &[f64], out: &mut [f64]) -> Result<()>;

    /// The absolute tolerance of each row of the monodromy's sensitivities (rtol the run's),
    /// or None to leave them out of the step control (their steps are then the state's).
    fn sensitivity_tolerance(&self, _atol_m: f64, _t0: f64) -> Option<Vec<f64>> {
        None
    }

    /// ∂(dx/dt)/∂x at (t, x), from a finite x.
    fn jacobian(&self, t: f64, x: &[f64]) -> Result<Self::Jacobian>;

    /// y = J v.
    fn apply_jacobian(jacobian: &Self::Jacobian, v: &[f64], y: &mut [f64]);

    /// Polled at the start and after every accepted step.
    fn cancel(&self) -> &Cancel;

    /// The error for a run that blew up at t after the last accepted (t_prev, x_prev).
    fn diverged(&self, t: f64, what: String, t_prev: f64, x_prev: &Self::State) -> MrsfdError;

    /// The error for a step diffsol gave up on (`error`) after the last accepted
    /// (t_prev, x_prev), from what the right-hand side saw on the failed trials since.
    fn step_failure(
        &self,
        cause: Option<MrsfdError>,
        error: String,
        t_prev: f64,
        x_prev: &Self::State,
    ) -> MrsfdError;
}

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

/// What one segment hands the next: the last step size, and the work so far.
#[derive(Debug, Clone, Copy, Default)]
pub struct Carry {
    pub step_size: f64,
    pub stats: SolverStats,
}

/// What an accepted step shows its observer: the interval and the dense output on it.
pub struct StepView<'s, S> {
    pub t_prev: f64,
    pub t: f64,
    pub state_at: &'s dyn Fn(f64) -> S,
    pub rate_at: &'s dyn Fn(f64) -> S,
}

/// An observer that may end the segment early at a time (t, x) inside the step it sees.
pub type StoppingObserver<'o, S> = dyn FnMut(&StepView<S>) -> Result<Option<(f64, S)>> + 'o;

/// Right-hand side for diffsol: failures are kept aside and signalled with NaN, so the solver
/// retries with a smaller step and reports only persistent ones.
fn rhs<E: SegmentEquations>(
    eq: &E,
    x: &[f64],
    t: f64,
    out: &mut [f64],
    failure: &RefCell<Option<MrsfdError>>,
) {
    // A non-finite trial state comes from an earlier failure: keep that one's message.
    if !x.iter().all(|v| v.is_finite()) {
        out.fill(f64::NAN);
        return;
    }
    if let Err(e) = eq.derivative(t, x, out) {
        out.fill(f64::NAN);
        *failure.borrow_mut() = Some(with_time(e, t));
    }
}

/// A Jacobian and the (t, x) it belongs to.
type JacobianAt<E> = (f64, Vec<f64>, <E as SegmentEquations>::Jacobian);

/// Jacobian–vector product from the analytic Jacobian, formed once per (t, x) and cached:
/// diffsol asks for one column at a time.
fn jacobian_product<E: SegmentEquations>(
    eq: &E,
    (x, t): (&[f64], f64),
    v: &[f64],
    y: &mut [f64],
    cache: &RefCell<Option<JacobianAt<E>>>,
    failure: &RefCell<Option<MrsfdError>>,
) {
    if !x.iter().all(|v| v.is_finite()) {
        y.fill(f64::NAN);
        return;
    }
    let mut cached = cache.borrow_mut();
    let fresh = !matches!(&*cached, Some((tc, xc, _)) if *tc == t && xc.as_slice() == x);
    if fresh {
        match eq.jacobian(t, x) {
            Ok(j) => *cached = Some((t, x.to_vec(), j)),
            Err(e) => {
                *failure.borrow_mut() = Some(with_time(e, t));
                y.fill(f64::NAN);
                return;
            }
        }
    }
    E::apply_jacobian(&cached.as_ref().expect("just formed").2, v, y);
}

fn read<E: SegmentEquations>(eq: &E, y: &impl Vector<T = f64>) -> E::State {
    eq.state_from(|i| y.get_index(i))
}

fn statistics_of(s: &OdeSolverStatistics) -> SolverStats {
    SolverStats {
        steps: s.number_of_steps as u64,
        rejected_steps: s.number_of_error_test_failures as u64,
        jacobian_evaluations: s.number_of_linear_solver_setups as u64,
        nonlinear_failures: s.number_of_nonlinear_solver_fails as u64,
    }
}

fn max_steps_reached(t: f64, control: &StepControl) -> MrsfdError {
    MrsfdError::Solver {
        time_s: t,
        reason: format!("max_steps = {} reached", control.max_steps),
    }
}

/// The flow from (t0, x0) to t1 and its monodromy Φ = ∂x(t1)/∂x0 (column j: the state's
/// response to its component j at t0), from diffsol's BDF with forward sensitivities (the
/// variational equations Φ' = J Φ, solved with the state's own steps and Newton matrices;
/// docs/theory/frequency-response.md §2). Differencing the flow instead differences adaptive
/// step sequences: its error is rtol/δ, ~1 % here.
pub fn flow_with_monodromy<E: SegmentEquations>(
    eq: &E,
    control: &StepControl,
    (t0, t1): (f64, f64),
    x0: &E::State,
    carry: &mut Carry,
) -> Result<(E::State, DMatrix<f64>)> {
    let (h0, stats) = (&mut carry.step_size, &mut carry.stats);
    eq.cancel().check(t0)?;
    let n = eq.state_len();
    let failure = RefCell::new(None);
    let atol = eq.absolute_tolerance(control.atol_m, t0);
    let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| rhs(eq, x, t, y, &failure);
    let cache: RefCell<Option<JacobianAt<E>>> = RefCell::new(None);
    let jvp = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        jacobian_product(eq, (x, t), v, y, &cache, &failure)
    };
    // The parameters are the initial state itself: x(t0) = p, and f does not depend on p.
    let no_parameter_dependence =
        |_x: &[f64], _p: &[f64], _t: f64, _v: &[f64], y: &mut [f64]| y.fill(0.0);
    let mut builder = OdeBuilder::<Mat>::new()
        .t0(t0)
        .h0((*h0).min(t1 - t0))
        .rtol(control.rtol)
        .atol(atol);
    if let Some(sens_atol) = eq.sensitivity_tolerance(control.atol_m, t0) {
        builder = builder.sens_rtol(control.rtol).sens_atol(sens_atol);
    }
    let mut problem = builder
        .p(x0.as_ref().iter().copied())
        .rhs_sens_implicit(rhs, jvp, no_parameter_dependence)
        .init_sens(
            |p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(p),
            |_p: &[f64], _t: f64, v: &[f64], y: &mut [f64]| y.copy_from_slice(v),
            n,
        )
        .build()
        .map_err(|e| solver_error(t0, e))?;
    problem.ode_options.max_number_timesteps = usize::MAX;
    let mut solver = problem.bdf_sens::<Lu>().map_err(|e| solver_error(t0, e))?;
    solver.set_stop_time(t1).map_err(|e| solver_error(t0, e))?;
    let (mut t_prev, mut x_prev, mut taken) = (t0, x0.clone(), 0u64);
    loop {
        match solver.step() {
            Ok(reason) => {
                let t = solver.state().t;
                let x = read(eq, solver.state().y);
                if !x.as_ref().iter().all(|v| v.is_finite()) {
                    let what = "the state became non-finite".to_string();
                    return Err(eq.diverged(t, what, t_prev, &x_prev));
                }
                eq.cancel().check(t)?;
                failure.borrow_mut().take();
                (t_prev, x_prev) = (t, x);
                taken += 1;
                if matches!(reason, OdeSolverStopReason::TstopReached) {
                    break;
                }
                if stats.steps + taken >= control.max_steps as u64 {
                    return Err(max_steps_reached(t, control));
                }
            }
            Err(e) => {
                let cause = failure.borrow_mut().take();
                return Err(eq.step_failure(cause, e.to_string(), t_prev, &x_prev));
            }
        }
    }
    stats.add(&statistics_of(solver.get_statistics()));
    *h0 = solver.state().h.abs();
    // One sensitivity channel (a column of Φ) per parameter, stored one after the other.
    let channels = solver.state().s.clone_as_vec();
    let monodromy = DMatrix::from_column_slice(n, n, &channels);
    Ok((read(eq, solver.state().y), monodromy))
}

/// Integrate from (t0, x0) to t1, calling `observe` after every accepted step.
pub fn integrate<E: SegmentEquations>(
    eq: &E,
    control: &StepControl,
    span: (f64, f64),
    x0: &E::State,
    carry: &mut Carry,
    observe: &mut dyn FnMut(&StepView<E::State>) -> Result<()>,
) -> Result<E::State> {
    let mut go_on = |view: &StepView<E::State>| observe(view).map(|()| None);
    integrate_until(eq, control, span, x0, carry, &mut go_on).map(|(_, x)| x)
}

/// As `integrate`, but `observe` may end the segment early at a time (t, x) inside the step it
/// sees (a controller's decision, read on the dense output); returns where it ended.
pub fn integrate_until<E: SegmentEquations>(
    eq: &E,
    control: &StepControl,
    (t0, t1): (f64, f64),
    x0: &E::State,
    carry: &mut Carry,
    observe: &mut StoppingObserver<E::State>,
) -> Result<(f64, E::State)> {
    let (h0, stats) = (&mut carry.step_size, &mut carry.stats);
    eq.cancel().check(t0)?;
    let n = eq.state_len();
    let failure = RefCell::new(None);
    let atol = eq.absolute_tolerance(control.atol_m, t0);
    let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| rhs(eq, x, t, y, &failure);
    let cache: RefCell<Option<JacobianAt<E>>> = RefCell::new(None);
    let jvp = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        jacobian_product(eq, (x, t), v, y, &cache, &failure)
    };
    let start = x0.clone();
    let mut problem = OdeBuilder::<Mat>::new()
        .t0(t0)
        .h0((*h0).min(t1 - t0))
        .rtol(control.rtol)
        .atol(atol)
        .rhs_implicit(rhs, jvp)
        .init(move |_p, _t, y| y.copy_from_slice(start.as_ref()), n)
        .build()
        .map_err(|e| solver_error(t0, e))?;
    // Our own budget (max_steps over the whole run) is checked in the loop.
    problem.ode_options.max_number_timesteps = usize::MAX;

    macro_rules! run {
        ($solver:expr) => {{
            let mut solver = $solver.map_err(|e| solver_error(t0, e))?;
            solver.set_stop_time(t1).map_err(|e| solver_error(t0, e))?;
            let mut t_prev = t0;
            let mut x_prev = x0.clone();
            let mut taken = 0u64;
            let mut stopped: Option<(f64, E::State)>;
            loop {
                match solver.step() {
                    Ok(reason) => {
                        let t = solver.state().t;
                        let x = read(eq, solver.state().y);
                        if !x.as_ref().iter().all(|v| v.is_finite()) {
                            let what = "the state became non-finite".to_string();
                            return Err(eq.diverged(t, what, t_prev, &x_prev));
                        }
                        let nan = || eq.state_from(|_| f64::NAN);
                        let state_at = |tq: f64| -> E::State {
                            solver
                                .interpolate(tq)
                                .map_or_else(|_| nan(), |v| read(eq, &v))
                        };
                        let rate_at = |tq: f64| -> E::State {
                            solver
                                .interpolate_dy(tq)
                                .map_or_else(|_| nan(), |v| read(eq, &v))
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
                        eq.cancel().check(t)?;
                        // A failed trial before this accepted step explains nothing now.
                        failure.borrow_mut().take();
                        t_prev = t;
                        x_prev = x;
                        taken += 1;
                        if matches!(reason, OdeSolverStopReason::TstopReached) {
                            break;
                        }
                        if stats.steps + taken >= control.max_steps as u64 {
                            return Err(max_steps_reached(t, control));
                        }
                    }
                    Err(e) => {
                        let cause = failure.borrow_mut().take();
                        return Err(eq.step_failure(cause, e.to_string(), t_prev, &x_prev));
                    }
                }
            }
            stats.add(&statistics_of(solver.get_statistics()));
            *h0 = solver.state().h.abs();
            stopped.unwrap_or_else(|| (t1, read(eq, solver.state().y)))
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

pub(crate) fn solver_error(t: f64, e: impl std::fmt::Display) -> MrsfdError {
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
