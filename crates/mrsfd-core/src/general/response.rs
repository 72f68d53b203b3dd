//! The nonlinear frequency response of a general rotor (docs/theory/multi-dof.md §18): at each
//! constant speed, the settled orbit under constant currents (§16.7) and its largest radial
//! displacement at every output and smallest film thickness at every damper over one period.

use super::model::GeneralRotor;
use super::run::{run_up, GeneralInitial, RunUpOptions};
use crate::error::{within, Result};
use crate::schedule::{CurrentSchedule, SpeedSchedule};
use crate::simulate::Extremum;
use rayon::prelude::*;

/// The settled orbit at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyOrbit {
    pub speed_rad_s: f64,
    /// Per output, the largest radius over one period, m.
    pub max_radial_m: Vec<f64>,
    /// Per damper, c − |r_D| at its smallest over the period.
    pub min_film_thickness: Vec<Extremum>,
}

/// The settled orbit at every speed of `speeds_rad_s` (in parallel), under `current` (held at
/// its value at `options.start_time_s` for dampers without their own), as the speed's own
/// result: one speed that does not settle does not lose the others.
pub fn steady_response(
    rotor: &GeneralRotor,
    speeds_rad_s: &[f64],
    current: &CurrentSchedule,
    options: &RunUpOptions,
) -> Vec<Result<SteadyOrbit>> {
    speeds_rad_s
        .par_iter()
        .enumerate()
        .map(|(i, &speed_rad_s)| {
            within(
                &format!("speeds_rad_s[{i}]"),
                speed_rad_s,
                1e-3,
                1e6,
                "rad/s",
            )?;
            let speed = SpeedSchedule::Constant { speed_rad_s };
            let period = 2.0 * std::f64::consts::PI / speed_rad_s.abs();
            let start = options.start_time_s;
            let run = run_up(
                rotor,
                &speed,
                current,
                &RunUpOptions {
                    initial: GeneralInitial::Settled,
                    t_end_s: start + period,
                    window_s: None,
                    record: false,
                    ..options.clone()
                },
            )?;
            Ok(SteadyOrbit {
                speed_rad_s,
                max_radial_m: run.outputs_max_radial_run.iter().map(|e| e.value).collect(),
                min_film_thickness: run.min_film_thickness,
            })
        })
        .collect()
}
