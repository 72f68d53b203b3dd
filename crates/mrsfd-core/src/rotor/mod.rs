//! A rotor of many degrees of freedom: Timoshenko shaft elements, rigid discs, linear
//! bearings and unbalances, assembled into M, K, C, G; its natural frequencies, complex
//! modes, Campbell diagram and critical speeds (docs/theory/multi-dof.md).
//!
//! Units are SI; the shaft axis is x, the lateral motion (y, z), the spin about +x.

pub mod assembly;
pub mod bearing;
pub mod campbell;
pub mod disc;
pub mod element;
mod krylov;
pub mod material;
pub mod modal;
pub mod mode_solver;
pub mod reduction;
pub mod response;
pub mod table;
pub mod unbalance;

pub use assembly::{check_support, Matrices, RotorLayout, ShaftModel, DOF_PER_NODE};
pub use bearing::Bearing;
pub use campbell::{
    campbell, campbell_with, critical_speeds, critical_speeds_by, critical_speeds_with, Campbell,
    CriticalSpeed,
};
pub use disc::Disc;
pub use element::ShaftElement;
pub use material::Material;
pub use modal::{undamped_modes, Mode, UndampedModes, Whirl};
pub use mode_solver::{damped_modes, ModeSolver};
pub use reduction::{craig_bampton, Reduction};
pub use response::{unbalance_response, UnbalanceResponse};
pub use table::LayoutTable;
pub use unbalance::Unbalance;
