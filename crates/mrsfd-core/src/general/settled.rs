//! The settled start of a general rotor (docs/theory/multi-dof.md §16.7): the rotor at the
//! start's speed with every current held, by the shooting every rotor shares (periodic.rs).

use super::equations::Equations;
use super::model::GeneralRotor;
use super::options::RunUpOptions;
use super::segment::Segment;
use crate::dynamics::Counters;
use crate::error::{MrsfdError, Result};
use crate::periodic::{self, SettledOrbit};
use crate::schedule::{piece_index, CurrentPiece, CurrentSchedule, SpeedSchedule};
use crate::segment::SolverStats;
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
    let counters = Counters::default();
    let jacobians = Cell::new(0u64);
    let held = Segment {
        eq: &eq,
        speed: piece,
        currents,
        counters: &counters,
        jacobians: &jacobians,
        cancel: &options.cancel,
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
