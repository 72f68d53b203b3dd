//! The implicit objective R(T, ΔT) (SPEC §6) and batch evaluation of many
//! (T, ΔT, ψ) points in parallel. Inside a batch a failure is a value: every
//! point gets a status, and the points that succeeded are never lost.

use crate::error::{MrsfdError, Result};
use crate::model::Model;
use crate::schedule::{CurrentSchedule, SpeedSchedule};
use crate::simulate::{settled_start, simulate, Initial, Simulation, SimulationOptions};
use rayon::prelude::*;
use std::collections::HashMap;

/// The current ramp whose start T and duration ΔT are the design variables:
/// a drop (from 1 A to 0 A for the article's run-up) or a rise (run-down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampTemplate {
    pub from_a: f64,
    pub to_a: f64,
}

impl RampTemplate {
    pub fn drop() -> Self {
        RampTemplate {
            from_a: 1.0,
            to_a: 0.0,
        }
    }

    pub fn rise() -> Self {
        RampTemplate {
            from_a: 0.0,
            to_a: 1.0,
        }
    }

    pub fn schedule(&self, start_s: f64, duration_s: f64) -> CurrentSchedule {
        CurrentSchedule::LinearRamp {
            from_a: self.from_a,
            to_a: self.to_a,
            start_s,
            duration_s,
        }
    }
}

/// One point of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignPoint {
    pub start_s: f64,
    pub duration_s: f64,
    pub unbalance_phase_rad: f64,
}

/// What a batch keeps of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    pub max_radial_window_m: f64,
    pub time_of_max_s: f64,
    pub max_radial_run_m: f64,
    pub min_film_thickness_m: f64,
    pub steps: u64,
    pub film_force_evaluations: u64,
}

impl From<&Simulation> for Evaluation {
    fn from(s: &Simulation) -> Self {
        Evaluation {
            max_radial_window_m: s.max_radial_window.value,
            time_of_max_s: s.max_radial_window.time,
            max_radial_run_m: s.max_radial_run.value,
            min_film_thickness_m: s.min_film_thickness.value,
            steps: s.stats.solver.steps,
            film_force_evaluations: s.stats.film_force_evaluations,
        }
    }
}

/// Evaluate R at every point, in parallel (rayon), in input order.
///
/// R needs only the objective window, so unless `run_to_end` each run stops at the
/// window's end (the article's window is [t₀, t₀ + t_a]: 1 s of the 2.8 s run).
///
/// Points that share ψ and the settled state before the start share one shooting
/// solve: the settled orbit does not depend on T or ΔT as long as the ramp starts
/// after it (measured: the shooting is ~10 % of a run at 1 A).
pub fn evaluate_batch(
    model: &Model,
    speed: &SpeedSchedule,
    ramp: RampTemplate,
    points: &[DesignPoint],
    options: &SimulationOptions,
    run_to_end: bool,
) -> Vec<Result<Evaluation>> {
    let window_end = options
        .window_s
        .map(|w| w.1)
        .or_else(|| speed.ramp_interval().map(|w| w.1));
    let t_end_s = match window_end {
        Some(end) if !run_to_end => options.t_end_s.min(end),
        _ => options.t_end_s,
    };
    let options = SimulationOptions {
        record: false,
        t_end_s,
        ..options.clone()
    };
    let run = |p: &DesignPoint, initial: Initial| -> Result<Simulation> {
        if !(p.duration_s >= 0.0 && p.start_s.is_finite() && p.duration_s.is_finite()) {
            return Err(MrsfdError::invalid(
                "points.duration_s",
                p.duration_s,
                "a finite number ≥ 0",
            ));
        }
        let o = SimulationOptions {
            unbalance_phase_rad: p.unbalance_phase_rad,
            initial,
            ..options.clone()
        };
        simulate(model, speed, &ramp.schedule(p.start_s, p.duration_s), &o)
    };
    // One settled state per phase (and ramps that start after the speed ramp, so the
    // pre-start schedule is the same for all of them).
    let shares_orbit = |p: &DesignPoint| {
        matches!(options.initial, Initial::Periodic)
            && options.start_time_s.is_none()
            && speed.ramp_interval().is_some_and(|(t0, _)| {
                p.start_s > t0 && options.window_s.is_none_or(|(a, _)| a >= t0)
            })
    };
    let mut phases: Vec<u64> = points
        .iter()
        .filter(|p| shares_orbit(p))
        .map(|p| p.unbalance_phase_rad.to_bits())
        .collect();
    phases.sort_unstable();
    phases.dedup();
    let settled: HashMap<u64, [f64; 6]> = phases
        .par_iter()
        .filter_map(|&bits| {
            let probe = points
                .iter()
                .find(|p| p.unbalance_phase_rad.to_bits() == bits && shares_orbit(p))?;
            let o = SimulationOptions {
                unbalance_phase_rad: probe.unbalance_phase_rad,
                ..options.clone()
            };
            let current = ramp.schedule(probe.start_s, probe.duration_s);
            // A failure here is left to the points themselves to report.
            let x = settled_start(model, speed, &current, &o).ok()?;
            Some((bits, x))
        })
        .collect();
    points
        .par_iter()
        .map(|p| {
            let initial = match settled.get(&p.unbalance_phase_rad.to_bits()) {
                Some(x) if shares_orbit(p) => Initial::State(*x),
                _ => options.initial,
            };
            run(p, initial).map(|s| Evaluation::from(&s))
        })
        .collect()
}

/// R(T, ΔT) for one rotor, speed profile, ramp and phase: the objective the optimizers see.
///
/// The settled orbit before the ramp is the same for every (T, ΔT) with T after the start
/// of the speed ramp, so it is solved once here; each run stops at the window's end.
pub struct RunUpObjective<'a> {
    model: &'a Model,
    speed: &'a SpeedSchedule,
    ramp: RampTemplate,
    options: SimulationOptions,
    settled: Option<(f64, [f64; 6])>,
}

impl<'a> RunUpObjective<'a> {
    pub fn new(
        model: &'a Model,
        speed: &'a SpeedSchedule,
        ramp: RampTemplate,
        options: &SimulationOptions,
    ) -> Result<Self> {
        model.validate()?;
        speed.validate()?;
        options.validate()?;
        let window_end = options
            .window_s
            .map(|w| w.1)
            .or_else(|| speed.ramp_interval().map(|w| w.1));
        let options = SimulationOptions {
            record: false,
            t_end_s: window_end.map_or(options.t_end_s, |e| options.t_end_s.min(e)),
            ..options.clone()
        };
        let mut objective = RunUpObjective {
            model,
            speed,
            ramp,
            options,
            settled: None,
        };
        if let (Initial::Periodic, None, Some((t0, t1))) = (
            objective.options.initial,
            objective.options.start_time_s,
            speed.ramp_interval(),
        ) {
            if objective.options.window_s.is_none_or(|(a, _)| a >= t0) {
                let probe = ramp.schedule(0.5 * (t0 + t1), 0.0);
                let x = settled_start(model, speed, &probe, &objective.options)?;
                objective.settled = Some((t0, x));
            }
        }
        Ok(objective)
    }

    /// The full run at (T, ΔT), with what a batch keeps of it.
    pub fn run(&self, start_s: f64, duration_s: f64) -> Result<Simulation> {
        if !(duration_s >= 0.0 && duration_s.is_finite() && start_s.is_finite()) {
            return Err(MrsfdError::invalid(
                "ramp.duration_s",
                duration_s,
                "a finite number ≥ 0",
            ));
        }
        let initial = match self.settled {
            Some((t0, x)) if start_s > t0 => Initial::State(x),
            _ => self.options.initial,
        };
        let o = SimulationOptions {
            initial,
            ..self.options.clone()
        };
        simulate(
            self.model,
            self.speed,
            &self.ramp.schedule(start_s, duration_s),
            &o,
        )
    }
}

impl crate::optimize::Objective for RunUpObjective<'_> {
    fn dimension(&self) -> usize {
        2
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64> {
        Ok(self.run(x[0], x[1])?.max_radial_window.value)
    }
}
