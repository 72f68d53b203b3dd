//! A rigid disc at a node (docs/theory/multi-dof.md §6).

use crate::error::{within, Result};
use nalgebra::Matrix4;

/// A rigid disc whose centre of mass sits on the shaft axis at `node`; its unbalance, if
/// any, is an [`Unbalance`](super::unbalance::Unbalance) at the same node.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disc {
    pub node: usize,
    pub mass_kg: f64,
    /// I_p, about the shaft axis.
    #[serde(default)]
    pub polar_inertia_kg_m2: f64,
    /// I_d, about a diameter through the centre of mass.
    #[serde(default)]
    pub diametral_inertia_kg_m2: f64,
}

impl Disc {
    /// A uniform solid or annular disc of `width_m` from its density and diameters.
    pub fn uniform(
        node: usize,
        density_kg_per_m3: f64,
        width_m: f64,
        inner_diameter_m: f64,
        outer_diameter_m: f64,
    ) -> Self {
        let (ri, ro) = (inner_diameter_m / 2.0, outer_diameter_m / 2.0);
        let mass_kg = density_kg_per_m3 * std::f64::consts::PI * (ro * ro - ri * ri) * width_m;
        let polar = mass_kg * (ro * ro + ri * ri) / 2.0;
        Disc {
            node,
            mass_kg,
            polar_inertia_kg_m2: polar,
            diametral_inertia_kg_m2: polar / 2.0 + mass_kg * width_m * width_m / 12.0,
        }
    }

    /// `field` is the prefix of the keys, e.g. "discs[0]"; the node is checked by the assembly.
    pub fn validate(&self, field: &str) -> Result<()> {
        within(&format!("{field}.mass_kg"), self.mass_kg, 0.0, 1e7, "kg")?;
        within(
            &format!("{field}.polar_inertia_kg_m2"),
            self.polar_inertia_kg_m2,
            0.0,
            1e7,
            "kg m²",
        )?;
        within(
            &format!("{field}.diametral_inertia_kg_m2"),
            self.diametral_inertia_kg_m2,
            0.0,
            1e7,
            "kg m²",
        )
    }

    /// diag(m, m, I_d, I_d) on the node's (y, z, θ_y, θ_z).
    pub fn mass_matrix(&self) -> Matrix4<f64> {
        let (m, id) = (self.mass_kg, self.diametral_inertia_kg_m2);
        Matrix4::from_diagonal(&nalgebra::Vector4::new(m, m, id, id))
    }

    /// The spin's gyroscopic moments I_d θ̈_y + Ω I_p θ̇_z and I_d θ̈_z − Ω I_p θ̇_y (§6).
    pub fn gyroscopic_matrix(&self) -> Matrix4<f64> {
        let mut g = Matrix4::zeros();
        g[(2, 3)] = self.polar_inertia_kg_m2;
        g[(3, 2)] = -self.polar_inertia_kg_m2;
        g
    }
}
