//! The nonlinear frequency response of a general rotor (docs/theory/multi-dof.md §18): at each
//! constant speed, the settled orbit under constant currents (§16.7) and its largest radial
//! displacement at every output and smallest film thickness at every damper over one period.

use super::model::GeneralRotor;
use super::run::{run_up, GeneralInitial, RunUpOptions};
use super::settled::settled_orbit;
use crate::error::{within, Result};
use crate::periodic::spectral_radius;
use crate::schedule::{piece_index, CurrentSchedule, SpeedSchedule};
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
    /// Eigenvalues (re, im) of the settled orbit's monodromy matrix; None for the last period
    /// of a run from rest, which is not shown to repeat.
    pub floquet_multipliers: Option<Vec<(f64, f64)>>,
}

impl SteadyOrbit {
    /// Every multiplier inside the unit circle: the orbit attracts its neighbours. None
    /// without multipliers.
    pub fn stable(&self) -> Option<bool> {
        self.floquet_multipliers
            .as_ref()
            .map(|m| spectral_radius(m) < 1.0)
    }
}

/// The settled orbit at every speed of `speeds_rad_s` (in parallel), under `current` (held at
/// its value at `options.start_time_s` for dampers without their own), with its Floquet
/// multipliers, as the speed's own result: one speed that does not settle does not lose the
/// others.
/// (`options.initial` is not read: see `steady_response_from`.)
pub fn steady_response(
    rotor: &GeneralRotor,
    speeds_rad_s: &[f64],
    current: &CurrentSchedule,
    options: &RunUpOptions,
) -> Vec<Result<SteadyOrbit>> {
    steady_response_from(rotor, speeds_rad_s, current, options, false)
}

/// `steady_response`, or with `from_rest` the last period of a run from rest at each speed
/// up to `options.t_end_s` (the currents held at their values at the start; not checked to
/// repeat): the way round a settling that fails, whose error says "Try initial = rest".
pub fn steady_response_from(
    rotor: &GeneralRotor,
    speeds_rad_s: &[f64],
    current: &CurrentSchedule,
    options: &RunUpOptions,
    from_rest: bool,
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
            // "rest": the flow from rest at the speed until one period before t_end_s, then
            // that last period (no check that it repeats: the way round a settling that
            // Newton cannot finish). Otherwise the settled orbit's period (§16.7).
            let (initial, start, held) = match from_rest {
                true if options.t_end_s - period > start => {
                    // Every current held at its value at the start, as the settled start does.
                    let mut held = rotor.clone();
                    for d in &mut held.dampers {
                        let pieces = d
                            .current
                            .as_ref()
                            .unwrap_or(current)
                            .compile(&speed.pieces(), d.fluid.coil_time_constant_s);
                        d.current = Some(CurrentSchedule::Constant {
                            current_a: pieces[piece_index(&pieces, |p| p.start, start)].at(start),
                        });
                    }
                    let ring = run_up(
                        &held,
                        &speed,
                        current,
                        &RunUpOptions {
                            initial: GeneralInitial::Rest,
                            t_end_s: options.t_end_s - period,
                            window_s: None,
                            record: false,
                            ..options.clone()
                        },
                    )?;
                    (
                        GeneralInitial::State(ring.final_state),
                        options.t_end_s - period,
                        Some(held),
                    )
                }
                true => (GeneralInitial::Rest, start, None),
                false => (GeneralInitial::Settled, start, None),
            };
            // The settled orbit with its monodromy: its multipliers say whether it is stable.
            let (initial, multipliers) = match initial {
                GeneralInitial::Settled => {
                    let orbit = settled_orbit(
                        rotor,
                        &speed,
                        current,
                        &RunUpOptions {
                            start_time_s: start,
                            ..options.clone()
                        },
                    )?;
                    let multipliers = orbit
                        .monodromy
                        .complex_eigenvalues()
                        .iter()
                        .map(|c| (c.re, c.im))
                        .collect::<Vec<_>>();
                    (GeneralInitial::State(orbit.state.into()), Some(multipliers))
                }
                other => (other, None),
            };
            let run = run_up(
                held.as_ref().unwrap_or(rotor),
                &speed,
                current,
                &RunUpOptions {
                    initial,
                    start_time_s: start,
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
                floquet_multipliers: multipliers,
            })
        })
        .collect()
}
