//! mrsfd-core: a Jeffcott rotor on two magnetorheological squeeze film dampers
//! passing its critical speed (see docs/index.md). Pure Rust, no Python.

pub mod batch;
pub mod cancel;
pub mod controller;
pub mod dynamics;
pub mod error;
pub mod film;
pub mod fold;
pub mod general;
pub mod integrate;
pub mod linear;
pub mod model;
pub mod objective;
pub mod optimize;
pub mod options;
pub mod periodic;
pub mod response;
mod response_point;
mod roots;
pub mod rotor;
pub mod schedule;
pub mod segment;
pub mod simulate;
mod step_control;
pub mod tagged;

pub use cancel::Cancel;
pub use error::{MrsfdError, Result};
pub use film::{Film, FilmForce, FilmQuadrature};
pub use model::{Damper, FilmModel, Model, MrFluid, Rotor};
pub use schedule::{CurrentSchedule, SpeedSchedule};
pub use simulate::{simulate, Initial, Simulation, SimulationOptions};
pub use step_control::{Method, StepControl};
