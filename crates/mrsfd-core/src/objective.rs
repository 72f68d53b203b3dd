//! The implicit objective R(T, ΔT) (docs/theory/objective.md §1, §2) and batch evaluation of many
//! (T, ΔT, ψ) points in parallel. Inside a batch a failure is a value: every
//! point gets a status, and the points that succeeded are never lost.

use crate::error::Result;
use crate::model::Model;
use crate::schedule::{duration_in_range, time_in_range, CurrentSchedule, SpeedSchedule};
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

/// Evaluate R at every point, in parallel (rayon), in input order. Raising `options.cancel`
/// stops the runs in progress and those not started: they are `Err(Cancelled)`, the finished
/// ones are kept.
///
/// R needs only the objective window, so unless `run_to_end` each run stops at the
/// window's end (the article's window is [t₀, t₀ + t_a]: 1 s of the 2.8 s run).
/// Points with the same ψ share one [`RunUpObjective`], hence one settled-orbit solve.
pub fn evaluate_batch(
    model: &Model,
    speed: &SpeedSchedule,
    ramp: RampTemplate,
    points: &[DesignPoint],
    options: &SimulationOptions,
    run_to_end: bool,
) -> Vec<Result<Evaluation>> {
    let mut phases: Vec<u64> = points
        .iter()
        .map(|p| p.unbalance_phase_rad.to_bits())
        .collect();
    phases.sort_unstable();
    phases.dedup();
    let objectives: HashMap<u64, Result<RunUpObjective>> = phases
        .par_iter()
        .map(|&bits| {
            let o = SimulationOptions {
                unbalance_phase_rad: f64::from_bits(bits),
                ..options.clone()
            };
            (
                bits,
                RunUpObjective::new(model, speed, ramp, &o, run_to_end),
            )
        })
        .collect();
    points
        .par_iter()
        .map(|p| {
            // Once cancelled, the points not yet started are cancelled too, at no cost.
            options.cancel.check(f64::NAN)?;
            match &objectives[&p.unbalance_phase_rad.to_bits()] {
                Ok(objective) => objective
                    .run(p.start_s, p.duration_s)
                    .map(|s| Evaluation::from(&s)),
                Err(e) => Err(e.clone()),
            }
        })
        .collect()
}

/// R(T, ΔT) for one rotor, speed profile, ramp and phase: the objective the optimizers see.
///
/// The settled orbit before the ramp is the same for every (T, ΔT) with T after the start
/// of the speed ramp, so it is solved once here; unless `run_to_end`, each run stops at the
/// window's end, which is all R needs.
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
        run_to_end: bool,
    ) -> Result<Self> {
        model.validate()?;
        speed.validate()?;
        options.validate()?;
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
                // Any ramp that starts after t0 has the same settled state at t0;
                // a failure here is left to the runs themselves to report.
                let probe = ramp.schedule(0.5 * (t0 + t1), 0.0);
                if let Ok(x) = settled_start(model, speed, &probe, &objective.options) {
                    objective.settled = Some((t0, x));
                }
            }
        }
        Ok(objective)
    }

    /// The run at (T, ΔT).
    pub fn run(&self, start_s: f64, duration_s: f64) -> Result<Simulation> {
        time_in_range("points.start_s", start_s)?;
        duration_in_range("points.duration_s", duration_s)?;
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
