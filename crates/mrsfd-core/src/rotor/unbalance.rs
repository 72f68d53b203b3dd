//! A mass unbalance at a node (docs/theory/multi-dof.md §7).

use crate::error::{within, Result};
use nalgebra::DVector;

/// An unbalance U = m e (kg m) at `node`, pointing at the angle ϑ + φ from +y towards +z,
/// ϑ the rotation angle of the shaft.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unbalance {
    pub node: usize,
    pub magnitude_kg_m: f64,
    /// φ; `phase_deg` in a table (default 0).
    #[serde(rename = "phase_deg", default, with = "super::table::degrees")]
    pub phase_rad: f64,
}

impl Unbalance {
    /// `field` is the prefix of the keys, e.g. "unbalances[0]"; the node is checked by the assembly.
    pub fn validate(&self, field: &str) -> Result<()> {
        within(
            &format!("{field}.magnitude_kg_m"),
            self.magnitude_kg_m,
            0.0,
            1e3,
            "kg m",
        )?;
        within(
            &format!("{field}.phase_rad"),
            self.phase_rad,
            -1e3,
            1e3,
            "rad",
        )
    }

    /// Adds U(ω² C + ω̇ S, ω² S − ω̇ C) to the node's (y, z) rows of `force`, with
    /// C = cos(ϑ + φ), S = sin(ϑ + φ): the unbalance force of docs/theory/rotor.md §3 (§7).
    pub fn add_force(
        &self,
        angle_rad: f64,
        speed_rad_s: f64,
        acceleration_rad_s2: f64,
        force: &mut DVector<f64>,
    ) {
        let (s, c) = (angle_rad + self.phase_rad).sin_cos();
        let w2 = speed_rad_s * speed_rad_s;
        let u = self.magnitude_kg_m;
        force[4 * self.node] += u * (w2 * c + acceleration_rad_s2 * s);
        force[4 * self.node + 1] += u * (w2 * s - acceleration_rad_s2 * c);
    }
}
