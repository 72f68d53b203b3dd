//! A general rotor: a linear structure of any size (M, C, K, G, the FE model of
//! docs/theory/multi-dof.md, full or reduced by Craig–Bampton) on squeeze film dampers at
//! any of its translations, each with its own geometry, oil and current schedule, integrated
//! through a run-up (docs/theory/multi-dof.md §16).
//!
//! A journal carries the mass the structural model gives it (its velocity a state) or none
//! (rows and columns of M zero: its velocity solved from its equations inside every right-hand
//! side, as the Jeffcott core's, §16.6); the state is (p, v_m), v_m the velocities of the
//! coordinates that carry mass.
//!
//! - `model.rs`: the rotor (structure, stations, dampers, unbalances, gravity), validated.
//! - `equations.rs`: the first-order equations, their analytic Jacobian, the static state.
//! - `options.rs`: the run-up's options.
//! - `segment.rs`: the equations over one segment, as the shared integrator sees them.
//! - `run.rs`: the run-up (segments between breakpoints, BDF, R on the dense output).
//! - `settled.rs`: the settled start (the shooting every rotor shares, periodic.rs).
//! - `batch.rs`: many run-ups (schedules, phases) in parallel.
//! - `response.rs`: the nonlinear frequency response (settled orbits at constant speeds).
//! - `stations.rs`: an FE rotor with dampers at nodes made into a general rotor (reduced or not).

pub mod batch;
pub mod equations;
pub mod model;
mod options;
pub mod response;
pub mod run;
mod segment;
mod settled;
pub mod stations;

pub use batch::{run_up_batch, GeneralCase};
pub use equations::Equations;
pub use model::{GeneralDamper, GeneralRotor, RotorUnbalance, Station};
pub use response::{steady_response, steady_response_from, SteadyOrbit};
pub use run::{run_up, GeneralHistory, GeneralInitial, GeneralRun, RunStats, RunUpOptions};
pub use stations::{AssembledRotor, DamperStation, RotorOnDampers};
