//! Linear critical speeds of docs/theory/rotor.md §7.

use crate::error::Result;
use crate::model::Model;

/// Critical speeds of the undamped linear rotor, rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalSpeeds {
    /// Dampers free: shaft in series with both cage springs, √(k_eq/m), k_eq = k·2k_D/(k + 2k_D).
    pub free_rad_s: f64,
    /// Dampers locked (journal held): √(k/m).
    pub locked_rad_s: f64,
}

pub fn critical_speeds(model: &Model) -> Result<CriticalSpeeds> {
    model.validate()?;
    let r = &model.rotor;
    let k = r.shaft_stiffness_n_per_m;
    let kd2 = 2.0 * r.cage_spring_stiffness_n_per_m;
    Ok(CriticalSpeeds {
        free_rad_s: (k * kd2 / (k + kd2) / r.disc_mass_kg).sqrt(),
        locked_rad_s: (k / r.disc_mass_kg).sqrt(),
    })
}
