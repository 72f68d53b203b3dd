//! Many run-ups of one general rotor that differ in their current schedule and unbalance
//! phase, in parallel (rayon): the evaluations of an optimizer's population, a sweep or a
//! robust design. A failure is a value: every case gets its own result.

use super::model::GeneralRotor;
use super::run::{run_up, GeneralRun, RunUpOptions};
use crate::error::Result;
use crate::schedule::{CurrentSchedule, SpeedSchedule};
use rayon::prelude::*;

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
    cases
        .par_iter()
        .map(|case| {
            options.cancel.check(options.start_time_s)?;
            let mut shifted = rotor.clone();
            for u in &mut shifted.unbalances {
                u.phase_rad += case.phase_shift_rad;
            }
            run_up(&shifted, speed, &case.current, options)
        })
        .collect()
}
