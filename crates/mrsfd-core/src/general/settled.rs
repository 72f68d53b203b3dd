//! The settled start of a general rotor (docs/theory/multi-dof.md §16.7): the rotor at the
//! start's speed with every current held, by the shooting every rotor shares (periodic.rs).

use super::equations::Equations;
use super::model::GeneralRotor;
use super::options::RunUpOptions;
use super::segment::Segment;
use crate::cancel::Cancel;
use crate::dynamics::Counters;
use crate::error::{MrsfdError, Result};
use crate::periodic::{self, PeriodicEquations, SettledOrbit};
use crate::schedule::{piece_index, CurrentPiece, CurrentSchedule, SpeedSchedule};
use crate::segment::{SegmentEquations, SolverStats};
use nalgebra::DMatrix;
use std::cell::Cell;

/// The state on the settled orbit at the start (§16.7): the rotor at the start's speed ω₀
/// with every current held at its value then, by the shooting every rotor shares
/// (periodic.rs: a few periods of the flow from rest, then Newton on the period map with its
/// monodromy from the variational equations).
pub(crate) fn settled_state(
    rotor: &GeneralRotor,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &RunUpOptions,
) -> Result<Vec<f64>> {
    settled_orbit(rotor, speed, current, options).map(|orbit| orbit.state)
}

/// The settled orbit at the start (`settled_state`) with its monodromy matrix (its Floquet
/// multipliers are the eigenvalues).
pub(crate) fn settled_orbit(
    rotor: &GeneralRotor,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &RunUpOptions,
) -> Result<SettledOrbit<Vec<f64>>> {
    let eq = Equations::new(rotor, options.quadrature)?
        .with_journal_tolerance(options.control.rtol, options.control.atol_m);
    let start = options.start_time_s;
    let pieces = speed.pieces();
    // The speed in force just before the start (a run-up starts where its ramp does).
    let piece = pieces[pieces.iter().rposition(|p| p.start < start).unwrap_or(0)];
    let rotation = piece.at(start);
    let omega = rotation.speed;
    if !piece.is_constant() || omega.abs() < 1e-3 {
        return Err(MrsfdError::invalid(
            "options.initial",
            "settled",
            &format!(
                "a start at a constant, nonzero speed (at {start} s the speed is {omega} rad/s \
                 and the acceleration {} rad/s²): start earlier, or from rest",
                rotation.acceleration
            ),
        ));
    }
    let currents: Vec<CurrentPiece> = rotor
        .dampers
        .iter()
        .map(|d| {
            let pieces = d
                .current
                .as_ref()
                .unwrap_or(current)
                .compile(&pieces, d.fluid.coil_time_constant_s);
            CurrentPiece::flat(
                start,
                pieces[piece_index(&pieces, |p| p.start, start)].at(start),
            )
        })
        .collect();
    let clearance = rotor
        .dampers
        .iter()
        .map(|d| d.damper.clearance_m)
        .fold(f64::INFINITY, f64::min);
    let counters = Counters::default();
    let jacobians = Cell::new(0u64);
    let held = Held {
        segment: Segment {
            eq: &eq,
            speed: piece,
            currents,
            counters: &counters,
            jacobians: &jacobians,
            cancel: &options.cancel,
        },
        clearance,
    };
    let rest = eq.at_rest(eq.static_position());
    let mut stats = SolverStats::default();
    periodic::settle(
        &held,
        &rest,
        start,
        &options.control,
        &options.shooting,
        &mut stats,
    )
}

/// A segment at constant speed and currents, as the shooting sees it.
struct Held<'a> {
    segment: Segment<'a>,
    /// The smallest clearance: the scale of positions in the residual.
    clearance: f64,
}

impl SegmentEquations for Held<'_> {
    type State = Vec<f64>;
    type Jacobian = DMatrix<f64>;

    fn state_len(&self) -> usize {
        self.segment.state_len()
    }
    fn state_from(&self, value: impl Fn(usize) -> f64) -> Vec<f64> {
        self.segment.state_from(value)
    }
    fn absolute_tolerance(&self, atol_m: f64, t0: f64) -> Vec<f64> {
        self.segment.absolute_tolerance(atol_m, t0)
    }
    /// The sensitivities under the step control, each row's tolerance the state's over the
    /// clearance: the structure's undamped interior modes, which the state barely excites,
    /// grow in the sensitivities under BDF's high orders otherwise. Measured: on the
    /// six-element rotor of tests/python/test_general_rotor.py at 0 A, 150 rad/s, |μ| 152 at
    /// rtol 1e-8 against 0.951 at 1e-10 (0.950928 at both under the control); on ROSS's
    /// rotor_example on two MR dampers at its free critical speed, 1 A, Newton with such a
    /// monodromy stalled at 2.7e-8 after 20 + 20 iterations (3.2 s to settle under the control).
    fn sensitivity_tolerance(&self, atol_m: f64, t0: f64) -> Option<Vec<f64>> {
        let atol = self.segment.absolute_tolerance(atol_m, t0);
        Some(atol.iter().map(|a| a / self.clearance).collect())
    }
    fn derivative(&self, t: f64, x: &[f64], out: &mut [f64]) -> Result<()> {
        self.segment.derivative(t, x, out)
    }
    fn jacobian(&self, t: f64, x: &[f64]) -> Result<DMatrix<f64>> {
        self.segment.jacobian(t, x)
    }
    fn apply_jacobian(j: &DMatrix<f64>, v: &[f64], y: &mut [f64]) {
        Segment::apply_jacobian(j, v, y)
    }
    fn cancel(&self) -> &Cancel {
        self.segment.cancel
    }
    fn diverged(&self, t: f64, what: String, t_prev: f64, x_prev: &Vec<f64>) -> MrsfdError {
        self.segment.diverged(t, what, t_prev, x_prev)
    }
    fn step_failure(
        &self,
        cause: Option<MrsfdError>,
        e: String,
        t_prev: f64,
        x_prev: &Vec<f64>,
    ) -> MrsfdError {
        self.segment.step_failure(cause, e, t_prev, x_prev)
    }
}

impl PeriodicEquations for Held<'_> {
    fn speed_at(&self, t: f64) -> f64 {
        self.segment.speed.at(t).speed
    }

    /// The clearance for positions, clearance × ω for velocities.
    fn state_scale(&self, omega: f64) -> Vec<f64> {
        let n = self.segment.eq.dof_count();
        (0..self.state_len())
            .map(|i| {
                if i < n {
                    self.clearance
                } else {
                    self.clearance * omega.abs()
                }
            })
            .collect()
    }
}
