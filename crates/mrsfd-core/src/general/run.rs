//! A run-up of a general rotor (docs/theory/multi-dof.md §16.5): from rest in the static
//! position, segments between the speed and current breakpoints, each integrated by diffsol's
//! BDF with the analytic Jacobian; R = max √(y² + z²) of an output station over the window,
//! located between steps on the dense output, as `simulate.rs` does for the Jeffcott rotor.

use super::equations::Equations;
use super::model::GeneralRotor;
pub use super::options::{GeneralInitial, RunUpOptions};
use super::segment::Segment;
use crate::controller::Controller;
use crate::dynamics::Counters;
use crate::error::{finite, MrsfdError, Result};
use crate::roots::falling_zero;
use crate::schedule::{
    piece_index, speed_at, time_in_range, CurrentPiece, CurrentSchedule, Measured, SpeedSchedule,
};
use crate::segment::{self, Carry, SolverStats, StepView};
use crate::simulate::{insert_times, merge_close_times, Extremum};
use crate::step_control::Method;
use nalgebra::DVector;
use std::cell::Cell;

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
    /// Per damper, the (time, level) of every change its feedback law commanded.
    pub controller_decisions: Vec<Vec<(f64, f64)>>,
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
        GeneralInitial::Settled => super::settled::settled_state(rotor, speed, current, options)?,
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
    let mut current_pieces: Vec<Vec<CurrentPiece>> = rotor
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
    let segment_at = |mid: f64, current_pieces: &[Vec<CurrentPiece>]| Segment {
        eq: &eq,
        speed: speed_pieces[piece_index(&speed_pieces, |p| p.start, mid)],
        currents: current_pieces
            .iter()
            .map(|c| c[piece_index(c, |p| p.start, mid)])
            .collect(),
        counters: &counters,
        jacobians: &jacobians,
        cancel: &options.cancel,
    };
    // A feedback law (the shared schedule or a damper's own) runs a controller for each damper
    // on it (docs/theory/schedules.md §6): every one reads the same sensor, and each lags its
    // command through its own coil.
    let mut controllers: Vec<Option<Controller>> = rotor
        .dampers
        .iter()
        .map(|d| match d.current.as_ref().unwrap_or(current) {
            CurrentSchedule::Feedback(law) => {
                Some(Controller::new(law, start, d.fluid.coil_time_constant_s))
            }
            _ => None,
        })
        .collect();
    let sensor_output = options.feedback_output.unwrap_or(options.output);
    if sensor_output >= eq.output_count() {
        return Err(MrsfdError::invalid(
            "options.feedback_output",
            sensor_output,
            &format!(
                "an index 0..={} of the rotor's outputs",
                eq.output_count() - 1
            ),
        ));
    }
    if options.feedback_damper >= eq.dampers.len() {
        return Err(MrsfdError::invalid(
            "options.feedback_damper",
            options.feedback_damper,
            &format!(
                "an index 0..={} of the rotor's dampers",
                eq.dampers.len() - 1
            ),
        ));
    }
    // What a law reads in the expanded state: the disc law |r| at the sensor output, the
    // journal law |r_D| at the sensor damper's journal.
    let sensed = |measured: Measured, full: &[f64]| match measured {
        Measured::Disc => radius_and_rate(eq.output(sensor_output, full)).0,
        Measured::Journal => radius_and_rate(eq.journal(options.feedback_damper, full)).0,
    };
    let x0_full = segment_at(0.5 * (times[0] + times[1]), &current_pieces).expand(&x0, start)?;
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
    let mut k = 0;
    while k + 1 < times.len() {
        let a = times[k];
        // Samples due at the segment's start read the state there.
        for (d, c) in controllers.iter_mut().enumerate() {
            let Some(c) = c else { continue };
            while c.due(a).is_some() {
                let value = sensed(c.measured(), &x_full);
                if c.sample(value, speed_at(&speed_pieces, a).speed) {
                    let new = c.apply(a, &mut current_pieces[d]);
                    insert_times(&mut times, k, &new);
                }
            }
        }
        let b = times[k + 1];
        let mid = 0.5 * (a + b);
        let seg = segment_at(mid, &current_pieces);
        let in_window = mid >= window.0 && mid <= window.1;
        if in_window {
            for (k, p) in window_peaks.iter_mut().enumerate() {
                p.offer(out_radius(k, &x_full).0, a);
            }
        }
        let mut carry = Carry {
            step_size: h0,
            stats: stats.solver,
        };
        let mut x_prev = x_full.clone();
        let mut decided = vec![false; controllers.len()];
        let mut observe = |view: &StepView<Vec<f64>>| -> Result<Option<(f64, Vec<f64>)>> {
            let (t_prev, seg) = (view.t_prev, &seg);
            // The controllers' samples inside the step, in time order: one that changes a
            // command ends the step (and the segment) there.
            let mut stop: Option<(f64, Vec<f64>)> = None;
            while stop.is_none() {
                let next = controllers
                    .iter()
                    .flatten()
                    .filter_map(|c| c.due(view.t))
                    .fold(f64::INFINITY, f64::min);
                if !next.is_finite() {
                    break;
                }
                let raw = (view.state_at)(next);
                let full = seg.expand(&raw, next)?;
                for (d, c) in controllers.iter_mut().enumerate() {
                    let Some(c) = c else { continue };
                    while c.due(next).is_some() {
                        if c.sample(sensed(c.measured(), &full), seg.speed.at(next).speed) {
                            decided[d] = true;
                        }
                    }
                }
                if decided.iter().any(|&d| d) {
                    stop = Some((next, raw));
                }
            }
            let t = stop.as_ref().map_or(view.t, |s| s.0);
            let xb = match &stop {
                Some((ts, raw)) => seg.expand(raw, *ts)?,
                None => seg.expand(&(view.state_at)(t), t)?,
            };
            let state_at = |tq: f64| -> Vec<f64> {
                seg.expand(&(view.state_at)(tq), tq)
                    .unwrap_or_else(|_| vec![f64::NAN; 2 * n])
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
            x_prev = xb;
            Ok(stop)
        };
        let (reached, xr) =
            segment::integrate_until(&seg, &options.control, (a, b), &x, &mut carry, &mut observe)?;
        x = xr;
        x_full = x_prev;
        (h0, stats.solver) = (carry.step_size, carry.stats);
        if decided.iter().any(|&d| d) {
            // The rest of this segment under the new commands (none if the decision fell at
            // its end, as the integrator resolves times).
            if b - reached > 1e3 * f64::EPSILON * b.abs() {
                times.insert(k + 1, reached);
            }
            for (d, c) in controllers.iter_mut().enumerate() {
                if let (true, Some(c)) = (decided[d], c) {
                    let new = c.apply(reached, &mut current_pieces[d]);
                    insert_times(&mut times, k + 1, &new);
                }
            }
        }
        k += 1;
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
        controller_decisions: controllers
            .into_iter()
            .map(|c| c.map(|c| c.decisions).unwrap_or_default())
            .collect(),
    })
}
