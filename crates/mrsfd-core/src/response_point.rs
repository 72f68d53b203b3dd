//! One point of the frequency response, as both continuations find it: in speed
//! (response.rs) and through the folds (fold.rs). The options of the response, the segment at
//! one speed and current, and the settled orbit measured on one period of it
//! (docs/theory/frequency-response.md §5).

use crate::cancel::Cancel;
use crate::dynamics::{Counters, Rotordynamics};
use crate::error::{MrsfdError, Result};
use crate::film::FilmQuadrature;
use crate::integrate::{Carry, JournalGuess, Segment, SolverStats};
use crate::periodic::{spectral_radius, Orbit, Shooting};
use crate::schedule::{CurrentSchedule, SpeedSchedule};
use crate::step_control::StepControl;
use std::cell::Cell;
use std::f64::consts::TAU;

#[derive(Debug, Clone, PartialEq)]
pub struct ResponseOptions {
    pub control: StepControl,
    pub quadrature: FilmQuadrature,
    pub shooting: Shooting,
    /// ψ: only places the orbit in time (the rotor is isotropic), kept for the states.
    pub unbalance_phase_rad: f64,
    /// Periods of the flow from the previous orbit when continuation fails (a jump).
    pub transient_periods: usize,
    /// Samples per accepted step of the dense output when measuring an orbit.
    pub samples_per_step: usize,
    /// Trace each jump's folds by pseudo-arclength continuation (`Branch::fold`).
    pub trace_folds: bool,
    pub cancel: Cancel,
}

impl Default for ResponseOptions {
    fn default() -> Self {
        ResponseOptions {
            control: StepControl::default(),
            quadrature: FilmQuadrature::default(),
            shooting: Shooting::default(),
            unbalance_phase_rad: 0.0,
            transient_periods: 200,
            samples_per_step: 16,
            trace_folds: true,
            cancel: Cancel::default(),
        }
    }
}

/// One settled orbit of a branch and what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponsePoint {
    pub speed_rad_s: f64,
    /// Maximum |r| of the disc over the orbit, static sag included (as R is defined).
    pub max_radial_displacement_m: f64,
    /// Largest distance of the disc from the orbit's centre (the middle of its extents).
    pub orbit_half_amplitude_m: f64,
    pub orbit_centre_m: [f64; 2],
    pub max_journal_eccentricity_m: f64,
    /// c − max |r_D|: the thinnest film over the orbit.
    pub min_film_thickness_m: f64,
    /// Eigenvalues of the monodromy matrix, (re, im).
    pub floquet_multipliers: Vec<(f64, f64)>,
    pub stable: bool,
    /// The orbit was reached by the flow from the previous one, not by continuation.
    pub jumped: bool,
    pub newton_iterations: usize,
    /// State (y, z, ẏ, ż, y_D, z_D) at t = 0 on the orbit.
    pub state: [f64; 6],
}

/// Runs `f` on the segment of constant speed and current.
pub(crate) fn with_segment<T>(
    dynamics: &Rotordynamics,
    current_a: f64,
    speed: f64,
    options: &ResponseOptions,
    f: impl FnOnce(&Segment) -> T,
) -> T {
    let counters = Counters::default();
    let journal_guess = Cell::new(JournalGuess::default());
    let segment = Segment {
        dynamics,
        speed: SpeedSchedule::Constant { speed_rad_s: speed }.pieces()[0],
        current: CurrentSchedule::Constant { current_a }.pieces()[0],
        unbalance_phase: options.unbalance_phase_rad.rem_euclid(TAU),
        counters: &counters,
        journal_guess: &journal_guess,
        cancel: &options.cancel,
    };
    f(&segment)
}

/// Integrate one period of the orbit and measure it on the dense output.
pub(crate) fn measure(
    segment: &Segment,
    orbit: &Orbit,
    speed: f64,
    jumped: bool,
    options: &ResponseOptions,
    stats: &mut SolverStats,
) -> Result<ResponsePoint> {
    let period = TAU / speed;
    let mut carry = Carry {
        step_size: period / 50.0,
        stats: *stats,
    };
    let n = options.samples_per_step;
    let mut disc: Vec<[f64; 2]> = vec![[orbit.state[0], orbit.state[1]]];
    // The journal's farthest point: (|r_D|, t, y_D, z_D).
    let mut journal = (
        orbit.state[4].hypot(orbit.state[5]),
        0.0,
        orbit.state[4],
        orbit.state[5],
    );
    segment.integrate(
        &options.control,
        (0.0, period),
        orbit.state,
        &mut carry,
        &mut |view| {
            for k in 1..=n {
                let t = view.t_prev + (view.t - view.t_prev) * k as f64 / n as f64;
                let x = (view.state_at)(t);
                disc.push([x[0], x[1]]);
                let e = x[4].hypot(x[5]);
                if e > journal.0 {
                    journal = (e, t, x[4], x[5]);
                }
            }
            Ok(())
        },
    )?;
    *stats = carry.stats;
    // The film models stop a run at the ring themselves; the free journal ("none") does not.
    let clearance = segment.dynamics.length_scale();
    let journal_max = journal.0;
    if journal_max >= clearance {
        return Err(MrsfdError::Contact {
            time_s: journal.1,
            y_d_m: journal.2,
            z_d_m: journal.3,
            radius_m: journal_max,
            clearance_m: clearance,
        });
    }
    let extent = |i: usize| {
        let lo = disc.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min);
        let hi = disc.iter().map(|p| p[i]).fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    };
    let centre = [extent(0), extent(1)];
    let half = disc
        .iter()
        .map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1]))
        .fold(0.0, f64::max);
    let max_radial = disc.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
    let rigid = segment.dynamics.is_rigid();
    let multipliers = orbit.floquet_multipliers(rigid);
    let radius = spectral_radius(&multipliers);
    Ok(ResponsePoint {
        speed_rad_s: speed,
        max_radial_displacement_m: max_radial,
        orbit_half_amplitude_m: half,
        orbit_centre_m: centre,
        max_journal_eccentricity_m: journal_max,
        min_film_thickness_m: clearance - journal_max,
        floquet_multipliers: multipliers,
        stable: radius < 1.0,
        jumped,
        newton_iterations: orbit.iterations,
        state: orbit.state,
    })
}
