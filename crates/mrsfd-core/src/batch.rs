//! Many runs that differ in anything (model, schedules, options), in parallel (rayon), for
//! parameter studies (docs/theory/objective.md §2). Runs whose settled orbits are the same
//! (they differ only after the start) share one shooting solve. Inside a batch a failure is a
//! value: every run gets its own result, and the runs that succeeded are never lost.

use crate::cancel::Cancel;
use crate::error::{MrsfdError, Result};
use crate::model::Model;
use crate::schedule::{CurrentSchedule, SpeedSchedule};
use crate::simulate::{
    settled_start, simulate, start_and_settled_key, Extremum, Initial, RunStats, SimulationOptions,
};
use rayon::prelude::*;
use std::collections::HashMap;
use std::time::Instant;

/// One run of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub model: Model,
    pub speed: SpeedSchedule,
    pub current: CurrentSchedule,
    pub options: SimulationOptions,
}

/// What a batch keeps of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// R: the maximum radial displacement of the disc inside the window.
    pub max_radial_window: Extremum,
    /// The maximum over the whole run (a peak after the window shows here).
    pub max_radial_run: Extremum,
    pub min_film_thickness: Extremum,
    /// ∫ I² dt of the actual coil current over the run as simulated.
    pub coil_energy_a2s: f64,
    pub window: (f64, f64),
    pub start_time_s: f64,
    pub end_time_s: f64,
    pub stats: RunStats,
    /// This run's own integration, s (its share of a settled orbit not included).
    pub wall_time_s: f64,
}

/// Every run, in input order. Unless `run_to_end`, each run stops at the end of its
/// objective window (all R needs; the run's maximum is then the maximum up to there).
/// Raising `cancel` stops the runs in progress and those not started (`Err(Cancelled)`).
pub fn simulate_batch(runs: &[Run], run_to_end: bool, cancel: &Cancel) -> Vec<Result<RunSummary>> {
    // Each run's own options, its start, and the key of its settled orbit.
    let prepared: Vec<Result<(SimulationOptions, f64, Option<String>)>> = runs
        .par_iter()
        .map(|run| {
            let mut o = SimulationOptions {
                record: false,
                cancel: cancel.clone(),
                ..run.options.clone()
            };
            if !run_to_end {
                let window_end = o
                    .window_s
                    .map(|w| w.1)
                    .or_else(|| run.speed.ramp_interval().map(|w| w.1));
                if let Some(end) = window_end {
                    o.t_end_s = o.t_end_s.min(end);
                }
            }
            let (start, key) = start_and_settled_key(&run.model, &run.speed, &run.current, &o)?;
            Ok((o, start, key))
        })
        .collect();

    // One shooting solve per distinct settled orbit.
    let mut first_with_key: HashMap<&str, usize> = HashMap::new();
    for (i, p) in prepared.iter().enumerate() {
        if let Ok((_, _, Some(key))) = p {
            first_with_key.entry(key.as_str()).or_insert(i);
        }
    }
    let unique: Vec<(&str, usize)> = first_with_key.into_iter().collect();
    let settled: HashMap<&str, Result<[f64; 6]>> = unique
        .par_iter()
        .map(|&(key, i)| {
            let run = &runs[i];
            let o = &prepared[i]
                .as_ref()
                .expect("keys come from prepared runs")
                .0;
            (key, settled_start(&run.model, &run.speed, &run.current, o))
        })
        .collect();

    runs.par_iter()
        .zip(prepared.par_iter())
        .map(|(run, p)| {
            // Once cancelled, the runs not yet started are cancelled too, at no cost.
            cancel.check(f64::NAN)?;
            let (o, start, key) = p.as_ref().map_err(Clone::clone)?;
            let mut o = o.clone();
            if let Some(key) = key {
                let x = settled[key.as_str()].as_ref().map_err(Clone::clone)?;
                o.initial = Initial::State(*x);
                o.start_time_s = Some(*start);
            }
            let started = Instant::now();
            let s = simulate(&run.model, &run.speed, &run.current, &o)?;
            Ok(RunSummary {
                max_radial_window: s.max_radial_window,
                max_radial_run: s.max_radial_run,
                min_film_thickness: s.min_film_thickness,
                coil_energy_a2s: s.coil_energy_a2s,
                window: s.window,
                start_time_s: s.start_time,
                end_time_s: o.t_end_s,
                stats: s.stats,
                wall_time_s: started.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// The status code of a run's error in a batch table (0 is success; the same codes in
/// `evaluate_batch` and `simulate_batch`).
pub fn status_of(e: &MrsfdError) -> i64 {
    match e {
        MrsfdError::InvalidInput { .. } => 1,
        MrsfdError::Contact { .. } => 2,
        MrsfdError::Cancelled { .. } => 4,
        _ => 3,
    }
}
