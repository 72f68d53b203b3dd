//! A run-up of a general rotor (docs/theory/multi-dof.md §16.5): from rest in the static
//! position, segments between the speed and current breakpoints, each integrated by diffsol's
//! BDF with the analytic Jacobian; R = max √(y² + z²) of an output station over the window,
//! located between steps on the dense output, as `simulate.rs` does for the Jeffcott rotor.

use super::equations::Equations;
use super::model::{feedback_refused, GeneralRotor};
use crate::cancel::Cancel;
use crate::dynamics::Counters;
use crate::error::{finite, MrsfdError, Result};
use crate::film::FilmQuadrature;
use crate::integrate::{with_time, SolverStats};
use crate::roots::falling_zero;
use crate::schedule::{
    piece_index, speed_at, time_in_range, CurrentPiece, CurrentSchedule, SpeedPiece, SpeedSchedule,
};
use crate::simulate::{merge_close_times, Extremum};
use crate::step_control::{Method, StepControl};
use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::cell::{Cell, RefCell};

type Mat = NalgebraMat<f64>;
type Lu = NalgebraLU<f64>;
/// A Jacobian of the first-order equations and the (t, x) it belongs to.
type JacobianAt = (f64, Vec<f64>, DMatrix<f64>);

/// How the run begins.
#[derive(Debug, Clone, PartialEq)]
pub enum GeneralInitial {
    /// At rest in the static position (§16.4) at the start time.
    Rest,
    /// A given state (p, v_m) at the start time: the n positions, then the velocities of the
    /// coordinates that carry mass (all of them unless some journals are massless).
    State(DVector<f64>),
    /// On the settled orbit at the start: the speed and every current held at their values
    /// then, run period after period from rest until the orbit repeats (§16.7).
    Settled,
}

/// How a `Settled` start settles (§16.7): up to `warm_up_periods` periods of the flow, done
/// when the state's change over one period (scaled by the smallest clearance for positions
/// and clearance × ω for velocities), extrapolated to the fixed point with the observed
/// contraction, is below `tolerance`; else Newton on the period map, done when its step is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// None: 100 × the run's rtol (at least 1e-9), the Jeffcott core's shooting tolerance
    /// (periodic.rs): the period map is only as smooth as the integration.
    pub tolerance: Option<f64>,
    pub warm_up_periods: usize,
    pub max_iterations: usize,
}

impl Default for Settling {
    fn default() -> Self {
        Settling {
            tolerance: None,
            warm_up_periods: 40,
            max_iterations: 12,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct RunUpOptions {
    pub initial: GeneralInitial,
    pub start_time_s: f64,
    pub t_end_s: f64,
    /// Objective window; None: the speed ramp interval, or the whole run.
    pub window_s: Option<(f64, f64)>,
    /// Which of the rotor's outputs R is read at.
    pub output: usize,
    /// BDF only for now; tolerances as the Jeffcott's (atol on displacements, atol ω on
    /// velocities).
    pub control: StepControl,
    pub quadrature: FilmQuadrature,
    pub settling: Settling,
    /// The first step of the first segment, s (None: 10 μs); a run continued from another's
    /// end starts with that run's `last_step_s`.
    pub first_step_s: Option<f64>,
    pub record: bool,
    pub cancel: Cancel,
}

impl Default for RunUpOptions {
    fn default() -> Self {
        RunUpOptions {
            initial: GeneralInitial::Rest,
            start_time_s: 0.0,
            t_end_s: 13.0,
            window_s: None,
            output: 0,
            control: StepControl::default(),
            quadrature: FilmQuadrature::default(),
            settling: Settling::default(),
            first_step_s: None,
            record: false,
            cancel: Cancel::default(),
        }
    }
}

/// Output displacements at every accepted step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GeneralHistory {
    pub t: Vec<f64>,
    pub speed: Vec<f64>,
    /// outputs[k][i] = (y, z) of output k at t[i].
    pub outputs: Vec<Vec<[f64; 2]>>,
    /// positions[i] = p at t[i], every structural coordinate (a reduced model's physical
    /// displacements anywhere are its transform times these).
    pub positions: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunStats {
    pub solver: SolverStats,
    pub rhs_evaluations: u64,
    pub film_force_evaluations: u64,
    pub jacobian_evaluations: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GeneralRun {
    pub window: (f64, f64),
    pub start_time: f64,
    pub initial_state: DVector<f64>,
    pub final_state: DVector<f64>,
    /// R: the maximum radial displacement of the chosen output inside the window.
    pub max_radial_window: Extremum,
    /// Its maximum over the whole run.
    pub max_radial_run: Extremum,
    /// The same two for every output, in the rotor's order.
    pub outputs_max_radial_window: Vec<Extremum>,
    pub outputs_max_radial_run: Vec<Extremum>,
    /// Per damper, the minimum film thickness c − |r_D| over the run.
    pub min_film_thickness: Vec<Extremum>,
    pub history: Option<GeneralHistory>,
    pub stats: RunStats,
    /// The integrator's step size at the end, s.
    pub last_step_s: f64,
}

struct Peak(Extremum);

impl Peak {
    fn new() -> Self {
        Peak(Extremum {
            value: f64::NEG_INFINITY,
            time: f64::NAN,
        })
    }
    fn offer(&mut self, value: f64, time: f64) {
        if value > self.0.value {
            self.0 = Extremum { value, time };
        }
    }
}

/// Radius |(y, z)| and half its squared rate y ẏ + z ż, from (y, z, ẏ, ż).
fn radius_and_rate(s: [f64; 4]) -> (f64, f64) {
    (s[0].hypot(s[1]), s[0] * s[2] + s[1] * s[3])
}

/// Everything fixed over one segment.
struct Segment<'a> {
    eq: &'a Equations,
    speed: SpeedPiece,
    currents: Vec<CurrentPiece>,
    counters: &'a Counters,
    /// Analytic Jacobians formed (one per (t, x) diffsol asks at).
    jacobians: &'a Cell<u64>,
}

impl Segment<'_> {
    /// (p, ṗ) at time t from the state x (the massless journals' velocities solved for).
    fn expand(&self, x: &[f64], t: f64) -> Result<Vec<f64>> {
        let current = |d: usize| self.currents[d].at(t);
        self.eq
            .expand(x, self.speed.at(t), current, self.counters)
            .map_err(|e| with_time(e, t))
    }

    fn rhs(&self, x: &[f64], t: f64, out: &mut [f64], failure: &RefCell<Option<MrsfdError>>) {
        if !x.iter().all(|v| v.is_finite()) {
            out.fill(f64::NAN);
            return;
        }
        let r = self.speed.at(t);
        let current = |d: usize| self.currents[d].at(t);
        if let Err(e) = self.eq.derivative(x, r, current, out, self.counters) {
            out.fill(f64::NAN);
            *failure.borrow_mut() = Some(with_time(e, t));
        }
    }

    fn jacobian_product(
        &self,
        x: &[f64],
        t: f64,
        v: &[f64],
        y: &mut [f64],
        cache: &RefCell<Option<JacobianAt>>,
        failure: &RefCell<Option<MrsfdError>>,
    ) {
        if !x.iter().all(|v| v.is_finite()) {
            y.fill(f64::NAN);
            return;
        }
        let mut cached = cache.borrow_mut();
        let fresh = !matches!(&*cached, Some((tc, xc, _)) if *tc == t && xc.as_slice() == x);
        if fresh {
            let current = |d: usize| self.currents[d].at(t);
            match self
                .eq
                .jacobian(x, self.speed.at(t), current, self.counters)
            {
                Ok(j) => {
                    self.jacobians.set(self.jacobians.get() + 1);
                    *cached = Some((t, x.to_vec(), j));
                }
                Err(e) => {
                    *failure.borrow_mut() = Some(with_time(e, t));
                    y.fill(f64::NAN);
                    return;
                }
            }
        }
        let j = &cached.as_ref().expect("just filled").2;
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
}

fn read(y: &impl Vector<T = f64>, len: usize) -> Vec<f64> {
    (0..len).map(|i| y.get_index(i)).collect()
}

fn solver_error(t: f64, e: impl std::fmt::Display) -> MrsfdError {
    MrsfdError::Solver {
        time_s: t,
        reason: e.to_string(),
    }
}

/// Run the general rotor through `speed` (§16.5). `current` is the schedule of every damper
/// that has none of its own.
pub fn run_up(
    rotor: &GeneralRotor,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &RunUpOptions,
) -> Result<GeneralRun> {
    speed.validate()?;
    current.validate()?;
    if matches!(current, CurrentSchedule::Feedback(_)) {
        return Err(feedback_refused("current"));
    }
    options.control.validate()?;
    options.quadrature.validate()?;
    if options.control.method != Method::Bdf {
        return Err(MrsfdError::invalid(
            "options.method",
            format!("{:?}", options.control.method),
            "\"bdf\" (the general rotor integrates with BDF only for now)",
        ));
    }
    time_in_range("options.start_time_s", options.start_time_s)?;
    time_in_range("options.t_end_s", options.t_end_s)?;
    let start = options.start_time_s;
    if options.t_end_s <= start {
        return Err(MrsfdError::invalid(
            "options.t_end_s",
            options.t_end_s,
            &format!("greater than the start time {start} s"),
        ));
    }
    let eq = Equations::new(rotor, options.quadrature)?
        .with_journal_tolerance(options.control.rtol, options.control.atol_m);
    let n = eq.dof_count();
    let ns = eq.state_len();
    if options.output >= eq.output_count() {
        return Err(MrsfdError::invalid(
            "options.output",
            options.output,
            &format!(
                "an index 0..={} of the rotor's outputs",
                eq.output_count() - 1
            ),
        ));
    }
    let x0: Vec<f64> = match &options.initial {
        GeneralInitial::Rest => eq.at_rest(eq.static_position()),
        GeneralInitial::Settled => settled_state(rotor, speed, current, options)?,
        GeneralInitial::State(x) => {
            if x.len() != ns {
                return Err(MrsfdError::invalid(
                    "options.initial_state",
                    format!("length {}", x.len()),
                    &format!(
                        "a state (p, v_m) of length {ns}: the {n} positions and the velocities \
                         of the {} coordinates that carry mass",
                        ns - n
                    ),
                ));
            }
            for (i, v) in x.iter().enumerate() {
                finite(&format!("options.initial_state[{i}]"), *v)?;
            }
            x.iter().copied().collect()
        }
    };

    let speed_pieces = speed.pieces();
    let current_pieces: Vec<Vec<CurrentPiece>> = rotor
        .dampers
        .iter()
        .map(|d| {
            d.current
                .as_ref()
                .unwrap_or(current)
                .compile(&speed_pieces, d.fluid.coil_time_constant_s)
        })
        .collect();
    let window = options
        .window_s
        .or_else(|| speed.ramp_interval())
        .unwrap_or((start, options.t_end_s));
    if let Some((a, b)) = options.window_s {
        time_in_range("options.window_s[0]", a)?;
        time_in_range("options.window_s[1]", b)?;
    }
    let window = (window.0.max(start), window.1.min(options.t_end_s));
    if window.1 <= window.0 {
        return Err(MrsfdError::invalid(
            "options.window_s",
            format!("[{}, {}]", window.0, window.1),
            &format!(
                "an interval overlapping the run [{start}, {}] s",
                options.t_end_s
            ),
        ));
    }
    let mut times: Vec<f64> = vec![start, options.t_end_s, window.0, window.1];
    times.extend(speed_pieces.iter().map(|p| p.start));
    for pieces in &current_pieces {
        times.extend(pieces.iter().map(|p| p.start));
    }
    times.retain(|&t| t.is_finite() && t >= start && t <= options.t_end_s);
    merge_close_times(&mut times, options.t_end_s);

    let counters = Counters::default();
    let jacobians = Cell::new(0u64);
    let mut stats = RunStats::default();
    let outputs = eq.output_count();
    let mut window_peaks: Vec<Peak> = (0..outputs).map(|_| Peak::new()).collect();
    let mut run_peaks: Vec<Peak> = (0..outputs).map(|_| Peak::new()).collect();
    let mut journal_peaks: Vec<Peak> = rotor.dampers.iter().map(|_| Peak::new()).collect();
    let mut history = options.record.then(|| GeneralHistory {
        outputs: vec![Vec::new(); eq.output_count()],
        ..GeneralHistory::default()
    });
    let record = |h: &mut Option<GeneralHistory>, t: f64, x: &[f64]| {
        if let Some(h) = h {
            h.t.push(t);
            h.speed.push(speed_at(&speed_pieces, t).speed);
            for (k, o) in h.outputs.iter_mut().enumerate() {
                let s = eq.output(k, x);
                o.push([s[0], s[1]]);
            }
            h.positions.push(x[..n].to_vec());
        }
    };
    // Readers of the expanded state (p, ṗ) (`Segment::expand`).
    let out_radius = |k: usize, full: &[f64]| radius_and_rate(eq.output(k, full));
    let segment_at = |mid: f64| Segment {
        eq: &eq,
        speed: speed_pieces[piece_index(&speed_pieces, |p| p.start, mid)],
        currents: current_pieces
            .iter()
            .map(|c| c[piece_index(c, |p| p.start, mid)])
            .collect(),
        counters: &counters,
        jacobians: &jacobians,
    };
    let x0_full = segment_at(0.5 * (times[0] + times[1])).expand(&x0, start)?;
    for (d, term) in eq.dampers.iter().enumerate() {
        let (r, _) = radius_and_rate(eq.journal(d, &x0_full));
        if r >= term.clearance {
            return Err(MrsfdError::Contact {
                time_s: start,
                y_d_m: x0[term.journal.y],
                z_d_m: x0[term.journal.z],
                radius_m: r,
                clearance_m: term.clearance,
            });
        }
        journal_peaks[d].offer(r, start);
    }
    for (k, p) in run_peaks.iter_mut().enumerate() {
        p.offer(out_radius(k, &x0_full).0, start);
    }
    record(&mut history, start, &x0_full);

    let mut x = x0.clone();
    let mut x_full = x0_full;
    let mut h0: f64 = options.first_step_s.unwrap_or(1e-5);
    for k in 0..times.len() - 1 {
        let (a, b) = (times[k], times[k + 1]);
        let mid = 0.5 * (a + b);
        let seg = segment_at(mid);
        let in_window = mid >= window.0 && mid <= window.1;
        if in_window {
            for (k, p) in window_peaks.iter_mut().enumerate() {
                p.offer(out_radius(k, &x_full).0, a);
            }
        }
        options.cancel.check(a)?;
        let omega_ref = seg.speed.at(a).speed.abs().max(1.0);
        let atol: Vec<f64> = (0..ns)
            .map(|i| {
                if i < n {
                    options.control.atol_m
                } else {
                    options.control.atol_m * omega_ref
                }
            })
            .collect();
        let failure = RefCell::new(None);
        let cache: RefCell<Option<JacobianAt>> = RefCell::new(None);
        let rhs = |xs: &[f64], _p: &[f64], t: f64, y: &mut [f64]| seg.rhs(xs, t, y, &failure);
        let jvp = |xs: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
            seg.jacobian_product(xs, t, v, y, &cache, &failure)
        };
        let xa = x.clone();
        let mut problem = OdeBuilder::<Mat>::new()
            .t0(a)
            .h0(h0.min(b - a))
            .rtol(options.control.rtol)
            .atol(atol)
            .rhs_implicit(rhs, jvp)
            .init(move |_p, _t, y| y.copy_from_slice(&xa), ns)
            .build()
            .map_err(|e| solver_error(a, e))?;
        problem.ode_options.max_number_timesteps = usize::MAX;
        let mut solver = problem.bdf::<Lu>().map_err(|e| solver_error(a, e))?;
        solver.set_stop_time(b).map_err(|e| solver_error(a, e))?;
        let (mut t_prev, mut x_prev) = (a, x_full.clone());
        let mut taken = 0u64;
        loop {
            let reason = match solver.step() {
                Ok(reason) => reason,
                Err(e) => {
                    let cause = failure.borrow_mut().take();
                    return Err(match cause {
                        // A trial beyond the ring from a journal close to it: the contact is
                        // where the run last was.
                        Some(MrsfdError::Contact { clearance_m, .. }) => {
                            let near = eq.dampers.iter().enumerate().find(|(d, term)| {
                                radius_and_rate(eq.journal(*d, &x_prev)).0 >= 0.9 * term.clearance
                            });
                            match near {
                                Some((d, _)) => {
                                    let j = eq.journal(d, &x_prev);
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
                    });
                }
            };
            let t = solver.state().t;
            let xb_raw = read(solver.state().y, ns);
            if !xb_raw.iter().all(|v| v.is_finite()) {
                return Err(solver_error(t, "the state became non-finite"));
            }
            let xb = seg.expand(&xb_raw, t)?;
            let state_at = |tq: f64| -> Vec<f64> {
                solver
                    .interpolate(tq)
                    .ok()
                    .and_then(|v| seg.expand(&read(&v, ns), tq).ok())
                    .unwrap_or_else(|| vec![f64::NAN; 2 * n])
            };
            // The output: its end value, and an interior maximum where its rate falls through 0.
            for k in 0..outputs {
                let ((_, pa), (rb, pb)) = (out_radius(k, &x_prev), out_radius(k, &xb));
                let mut candidates = [(rb, t), (f64::NEG_INFINITY, t)];
                if pa > 0.0 && pb < 0.0 {
                    let tm = falling_zero(t_prev, t, pa, pb, |tq| out_radius(k, &state_at(tq)).1);
                    candidates[1] = (out_radius(k, &state_at(tm)).0, tm);
                }
                for (value, time) in candidates {
                    run_peaks[k].offer(value, time);
                    if in_window {
                        window_peaks[k].offer(value, time);
                    }
                }
            }
            // The journals: the farthest point of the step, and contact as an event.
            for (d, term) in eq.dampers.iter().enumerate() {
                let (ja, qa) = radius_and_rate(eq.journal(d, &x_prev));
                let (jb, qb) = radius_and_rate(eq.journal(d, &xb));
                let mut farthest = (jb, t);
                if qa > 0.0 && qb < 0.0 {
                    let jr = |tq: f64| radius_and_rate(eq.journal(d, &state_at(tq)));
                    let tm = falling_zero(t_prev, t, qa, qb, |tq| jr(tq).1);
                    let r = jr(tm).0;
                    if r > farthest.0 {
                        farthest = (r, tm);
                    }
                }
                journal_peaks[d].offer(farthest.0, farthest.1);
                if farthest.0 >= term.clearance {
                    let gap =
                        |tq: f64| term.clearance - radius_and_rate(eq.journal(d, &state_at(tq))).0;
                    let at_start = term.clearance - ja;
                    let tc = if at_start <= 0.0 {
                        t_prev
                    } else {
                        falling_zero(t_prev, farthest.1, at_start, gap(farthest.1), gap)
                    };
                    let j = eq.journal(d, &state_at(tc));
                    return Err(MrsfdError::Contact {
                        time_s: tc,
                        y_d_m: j[0],
                        z_d_m: j[1],
                        radius_m: j[0].hypot(j[1]),
                        clearance_m: term.clearance,
                    });
                }
            }
            record(&mut history, t, &xb);
            options.cancel.check(t)?;
            failure.borrow_mut().take();
            (t_prev, x_prev) = (t, xb);
            taken += 1;
            if matches!(reason, OdeSolverStopReason::TstopReached) {
                break;
            }
            if stats.solver.steps + taken >= options.control.max_steps as u64 {
                return Err(MrsfdError::Solver {
                    time_s: t,
                    reason: format!("max_steps = {} reached", options.control.max_steps),
                });
            }
        }
        let s = solver.get_statistics();
        stats.solver.add(&SolverStats {
            steps: s.number_of_steps as u64,
            rejected_steps: s.number_of_error_test_failures as u64,
            jacobian_evaluations: s.number_of_linear_solver_setups as u64,
            nonlinear_failures: s.number_of_nonlinear_solver_fails as u64,
        });
        h0 = solver.state().h.abs();
        x = read(solver.state().y, ns);
        x_full = x_prev;
    }
    stats.rhs_evaluations = counters.rhs.get();
    stats.film_force_evaluations = counters.film.get();
    stats.jacobian_evaluations = jacobians.get();
    Ok(GeneralRun {
        window,
        start_time: start,
        initial_state: DVector::from_vec(x0),
        final_state: DVector::from_vec(x),
        max_radial_window: window_peaks[options.output].0,
        max_radial_run: run_peaks[options.output].0,
        outputs_max_radial_window: window_peaks.iter().map(|p| p.0).collect(),
        outputs_max_radial_run: run_peaks.iter().map(|p| p.0).collect(),
        min_film_thickness: eq
            .dampers
            .iter()
            .zip(&journal_peaks)
            .map(|(term, p)| Extremum {
                value: term.clearance - p.0.value,
                time: p.0.time,
            })
            .collect(),
        history,
        stats,
        last_step_s: h0,
    })
}

/// The state on the settled orbit at the start (§16.7): the rotor at the start's speed ω₀
/// and currents, from rest, one period P = 2π/ω₀ after another until the state repeats. The
/// change over a period falls by a ratio ρ per period; the distance left to the fixed point is
/// about |Δ| ρ / (1 − ρ), and that is what must fall below the tolerance.
pub(crate) fn settled_state(
    rotor: &GeneralRotor,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &RunUpOptions,
) -> Result<Vec<f64>> {
    let eq = Equations::new(rotor, options.quadrature)?;
    let start = options.start_time_s;
    let pieces = speed.pieces();
    let rotation = speed_at(&pieces, start);
    let omega = rotation.speed;
    if rotation.acceleration != 0.0 || omega.abs() < 1e-3 {
        return Err(MrsfdError::invalid(
            "options.initial",
            "settled",
            &format!(
                "a start at a constant, nonzero speed (at {start} s the speed is {omega} rad/s \
                 and the acceleration {} rad/s²): start earlier, or from rest",
                rotation.acceleration
            ),
        ));
    }
    let period = 2.0 * std::f64::consts::PI / omega.abs();
    // The same rotor with its currents and speed held; the unbalances turned so that the
    // constant speed's angle ω₀ t is the run's angle at the start.
    let mut held = rotor.clone();
    let turn = rotation.angle - omega * start;
    for u in &mut held.unbalances {
        u.phase_rad += turn;
    }
    for d in &mut held.dampers {
        let pieces = d
            .current
            .as_ref()
            .unwrap_or(current)
            .compile(&pieces, d.fluid.coil_time_constant_s);
        d.current = Some(CurrentSchedule::Constant {
            current_a: pieces[piece_index(&pieces, |p| p.start, start)].at(start),
        });
    }
    let constant = SpeedSchedule::Constant { speed_rad_s: omega };
    let n = eq.dof_count();
    let clearance = rotor
        .dampers
        .iter()
        .map(|d| d.damper.clearance_m)
        .fold(f64::INFINITY, f64::min);
    let scale = |i: usize| {
        if i < n {
            clearance
        } else {
            clearance * omega.abs()
        }
    };
    let flow = |x: &DVector<f64>,
                first_step_s: Option<f64>,
                control: StepControl|
     -> Result<(DVector<f64>, f64)> {
        let run = run_up(
            &held,
            &constant,
            current,
            &RunUpOptions {
                initial: GeneralInitial::State(x.clone()),
                t_end_s: start + period,
                window_s: None,
                record: false,
                first_step_s,
                control,
                ..options.clone()
            },
        )?;
        Ok((run.final_state, run.last_step_s))
    };
    let norm = |v: &DVector<f64>| {
        (0..v.len())
            .map(|i| (v[i] / scale(i)).abs())
            .fold(0.0, f64::max)
    };
    let settling = options.settling;
    let tolerance = settling
        .tolerance
        .unwrap_or((100.0 * options.control.rtol).max(1e-9));
    // Periods of the flow: a well damped orbit settles here; the others come near it.
    let mut x = DVector::from_vec(eq.at_rest(eq.static_position()));
    let mut previous_change = f64::NAN;
    let mut settled_periods = 0;
    let mut step = None;
    for _ in 0..settling.warm_up_periods {
        let (fx, h) = flow(&x, step, options.control)?;
        step = Some(h);
        let change = norm(&(&fx - &x));
        x = fx;
        let ratio = (change / previous_change).min(0.999);
        previous_change = change;
        // Two periods in a row: one dip of two beating modes is not a settled orbit.
        if change == 0.0 || (ratio.is_finite() && change * ratio / (1.0 - ratio) <= tolerance) {
            settled_periods += 1;
            if settled_periods == 2 || change == 0.0 {
                return Ok(x.iter().copied().collect());
            }
        } else {
            settled_periods = 0;
        }
    }
    // Newton on φ(x) − x (a lightly damped structure would take thousands of periods), with
    // the monodromy matrix Φ by forward differences, its columns in parallel. Steps of 10⁻⁴ of
    // the scale: above the integration's noise, below the film's nonlinearity (the
    // clearance). The flows 100× tighter than the run's: at the run's tolerances the map's
    // noise stalled Newton at a residual of 10⁻⁵ on an undamped structure (measured; 2
    // iterations to 4·10⁻⁸ with the tighter flows), as the Jeffcott core's shooting found.
    let fine = StepControl {
        rtol: (options.control.rtol / 100.0).max(1e-14),
        atol_m: options.control.atol_m / 100.0,
        ..options.control
    };
    let ns = x.len();
    let (mut fx, h) = flow(&x, step, fine)?;
    step = Some(h);
    let mut residual = &fx - &x;
    for _ in 0..settling.max_iterations {
        let columns: Vec<Result<DVector<f64>>> = (0..ns)
            .into_par_iter()
            .map(|i| {
                let delta = 1e-4 * scale(i);
                let mut xp = x.clone();
                xp[i] += delta;
                let (fp, _) = flow(&xp, step, fine)?;
                Ok((fp - &fx) / delta)
            })
            .collect();
        let mut jacobian = DMatrix::zeros(ns, ns);
        for (i, column) in columns.into_iter().enumerate() {
            jacobian.set_column(i, &column?);
            jacobian[(i, i)] -= 1.0;
        }
        let dx = jacobian
            .lu()
            .solve(&(-&residual))
            .ok_or_else(|| MrsfdError::PeriodicOrbit {
                speed_rad_s: omega,
                reason: "singular shooting Jacobian (a Floquet multiplier at 1)".into(),
            })?;
        // A full step this small is the fixed point (Newton's error is its square).
        if norm(&dx) <= tolerance {
            return Ok((&x + &dx).iter().copied().collect());
        }
        // Damped: halve the step until the residual falls; if it never does, the map is
        // below its own noise or the orbit out of reach, and that is the error, not a start.
        let mut lambda = 1.0;
        loop {
            let trial = &x + &dx * lambda;
            match flow(&trial, step, fine) {
                Ok((f, h)) => {
                    let r = &f - &trial;
                    if norm(&r) < norm(&residual) {
                        (x, fx, residual, step) = (trial, f, r, Some(h));
                        break;
                    }
                }
                // A trial beyond the ring: a shorter step.
                Err(MrsfdError::Contact { .. } | MrsfdError::JournalVelocity { .. }) => {}
                Err(e) => return Err(e),
            }
            lambda *= 0.5;
            if lambda < 1.0 / 64.0 {
                // At the map's noise floor: the state already repeats over a period within
                // the tolerance, which is what the warm-up asks too.
                if norm(&residual) <= tolerance {
                    return Ok(x.iter().copied().collect());
                }
                return Err(MrsfdError::PeriodicOrbit {
                    speed_rad_s: omega,
                    reason: format!(
                        "Newton's step does not lower the residual {:.3e} (scaled) of the \
                         period map",
                        norm(&residual)
                    ),
                });
            }
        }
    }
    Err(MrsfdError::PeriodicOrbit {
        speed_rad_s: omega,
        reason: format!(
            "not settled after {} periods and {} Newton iterations (change over a period, \
             scaled: {:.3e}; tolerance {:.1e})",
            settling.warm_up_periods,
            settling.max_iterations,
            norm(&residual),
            tolerance
        ),
    })
}
