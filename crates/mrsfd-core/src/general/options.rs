//! The options of a general rotor's run-up (docs/theory/multi-dof.md §16.5, §16.7): how it
//! begins, its span and window, the output R is read at, the feedback sensor, the integrator's
//! step control and the settled start's shooting.

use crate::cancel::Cancel;
use crate::film::FilmQuadrature;
use crate::periodic::Shooting;
use crate::step_control::StepControl;
use nalgebra::DVector;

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

#[derive(Debug, Clone, PartialEq)]
pub struct RunUpOptions {
    pub initial: GeneralInitial,
    pub start_time_s: f64,
    pub t_end_s: f64,
    /// Objective window; None: the speed ramp interval, or the whole run.
    pub window_s: Option<(f64, f64)>,
    /// Which of the rotor's outputs R is read at.
    pub output: usize,
    /// The output a feedback law on the disc reads (None: `output`).
    pub feedback_output: Option<usize>,
    /// The damper whose journal a feedback law on the journal reads.
    pub feedback_damper: usize,
    /// BDF only for now; tolerances as the Jeffcott's (atol on displacements, atol ω on
    /// velocities).
    pub control: StepControl,
    pub quadrature: FilmQuadrature,
    /// How a `Settled` start is shot for (periodic.rs).
    pub shooting: Shooting,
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
            feedback_output: None,
            feedback_damper: 0,
            control: StepControl::default(),
            quadrature: FilmQuadrature::default(),
            shooting: Shooting::default(),
            first_step_s: None,
            record: false,
            cancel: Cancel::default(),
        }
    }
}
