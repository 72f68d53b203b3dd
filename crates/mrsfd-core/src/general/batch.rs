//! Many run-ups of one general rotor that differ in their current schedule and unbalance
//! phase, in parallel (rayon): the evaluations of an optimizer's population, a sweep or a
//! robust design. A failure is a value: every case gets its own result. Cases that start alike
//! (the same phase and the same currents at the start) share one settled start (§16.7).

use super::model::GeneralRotor;
use super::run::{run_up, GeneralInitial, GeneralRun, RunUpOptions};
use super::settled::settled_state;
use crate::error::Result;
use crate::schedule::{piece_index, CurrentSchedule, SpeedSchedule};
use rayon::prelude::*;
use std::collections::HashMap;

/// One case of a batch: the shared schedule of the dampers that have none of their own, and
/// an angle added to the phase of every unbalance (ψ of the article, per case).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralCase {
    pub current: CurrentSchedule,
    pub phase_shift_rad: f64,
}

/// Every case, in input order; raising `options.cancel` stops the runs in progress and those
/// not started (`Err(Cancelled)`).
pub fn run_up_batch(
    rotor: &GeneralRotor,
    speed: &SpeedSchedule,
    cases: &[GeneralCase],
    options: &RunUpOptions,
) -> Vec<Result<GeneralRun>> {
    let shifted = |case: &GeneralCase| {
        let mut r = rotor.clone();
        for u in &mut r.unbalances {
            u.phase_rad += case.phase_shift_rad;
        }
        r
    };
    // The settled starts, one per distinct (phase, currents at the start).
    let mut starts: HashMap<Vec<u64>, Option<Result<Vec<f64>>>> = HashMap::new();
    // Only cases whose schedules are valid get a key (compiling an invalid one could panic);
    // the others fail in their own run with their own error.
    let settled = options.initial == GeneralInitial::Settled && speed.validate().is_ok();
    let keys: Vec<Option<Vec<u64>>> = cases
        .iter()
        .map(|case| {
            let valid = case.current.validate().is_ok()
                && rotor
                    .dampers
                    .iter()
                    .all(|d| d.current.as_ref().is_none_or(|c| c.validate().is_ok()));
            (settled && valid).then(|| start_key(rotor, speed, case, options.start_time_s))
        })
        .collect();
    for key in keys.iter().flatten() {
        starts.entry(key.clone()).or_insert(None);
    }
    let first: HashMap<&Vec<u64>, usize> = keys
        .iter()
        .enumerate()
        .filter_map(|(i, k)| k.as_ref().map(|k| (k, i)))
        .rev()
        .collect();
    let solved: Vec<(Vec<u64>, Result<Vec<f64>>)> = first
        .par_iter()
        .map(|(key, &i)| {
            let case = &cases[i];
            (
                (*key).clone(),
                settled_state(&shifted(case), speed, &case.current, options),
            )
        })
        .collect();
    for (key, state) in solved {
        starts.insert(key, Some(state));
    }
    cases
        .par_iter()
        .zip(keys.par_iter())
        .map(|(case, key)| {
            options.cancel.check(options.start_time_s)?;
            let mut run_options = options.clone();
            if let Some(key) = key {
                let state = starts[key].as_ref().expect("solved above").clone()?;
                run_options.initial = GeneralInitial::State(state.into());
            }
            run_up(&shifted(case), speed, &case.current, &run_options)
        })
        .collect()
}

/// What a settled start depends on besides the rotor: the phase shift and every damper's
/// current at the start (bit patterns, so that equal starts are equal keys).
fn start_key(
    rotor: &GeneralRotor,
    speed: &SpeedSchedule,
    case: &GeneralCase,
    start: f64,
) -> Vec<u64> {
    let pieces = speed.pieces();
    let mut key = vec![case.phase_shift_rad.to_bits()];
    for d in &rotor.dampers {
        let c = d
            .current
            .as_ref()
            .unwrap_or(&case.current)
            .compile(&pieces, d.fluid.coil_time_constant_s);
        key.push(c[piece_index(&c, |p| p.start, start)].at(start).to_bits());
    }
    key
}
