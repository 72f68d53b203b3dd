//! mrsfd-core: a Jeffcott rotor on two magnetorheological squeeze film dampers
//! passing its critical speed (see SPEC.md). Pure Rust, no Python.

pub mod dynamics;
pub mod error;
pub mod film;
pub mod model;
pub mod schedule;

pub use error::{MrsfdError, Result};
pub use film::{Film, FilmForce, FilmQuadrature};
pub use model::{Damper, FilmModel, Model, MrFluid, Rotor};
pub use schedule::{CurrentSchedule, SpeedSchedule};
