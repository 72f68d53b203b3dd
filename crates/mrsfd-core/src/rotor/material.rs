//! The shaft material: density and the two elastic moduli (docs/theory/multi-dof.md §2).

use crate::error::{within, MrsfdError, Result};

/// An isotropic, linear elastic shaft material.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "super::table::MaterialTable")]
pub struct Material {
    pub density_kg_per_m3: f64,
    /// E.
    pub youngs_modulus_pa: f64,
    /// G; Poisson's ratio is ν = E/(2G) − 1.
    pub shear_modulus_pa: f64,
}

impl Material {
    /// From E and Poisson's ratio ν, G = E/(2(1 + ν)).
    pub fn from_poisson(
        density_kg_per_m3: f64,
        youngs_modulus_pa: f64,
        poisson_ratio: f64,
    ) -> Self {
        Material {
            density_kg_per_m3,
            youngs_modulus_pa,
            shear_modulus_pa: youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio)),
        }
    }

    /// ROSS's `steel` (ρ = 7810 kg/m³, E = 211 GPa, G = 81.2 GPa), so that a rotor
    /// described in both tools is the same rotor.
    pub fn steel() -> Self {
        Material {
            density_kg_per_m3: 7810.0,
            youngs_modulus_pa: 211.0e9,
            shear_modulus_pa: 81.2e9,
        }
    }

    /// ν = E/(2G) − 1.
    pub fn poisson_ratio(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * self.shear_modulus_pa) - 1.0
    }

    /// `field` is the prefix of the keys, e.g. "elements[3].material".
    pub fn validate(&self, field: &str) -> Result<()> {
        // Down to 1e-6 kg/m³ so that a test can stand for a massless shaft.
        within(
            &format!("{field}.density_kg_per_m3"),
            self.density_kg_per_m3,
            1e-6,
            1e5,
            "kg/m³",
        )?;
        within(
            &format!("{field}.youngs_modulus_pa"),
            self.youngs_modulus_pa,
            1e3,
            1e13,
            "Pa",
        )?;
        within(
            &format!("{field}.shear_modulus_pa"),
            self.shear_modulus_pa,
            1e3,
            1e13,
            "Pa",
        )?;
        // Thermodynamics bounds ν to (−1, 1/2): G between E/3 and ∞.
        let nu = self.poisson_ratio();
        if !(nu > -1.0 && nu <= 0.5) {
            return Err(MrsfdError::invalid(
                &format!("{field}.shear_modulus_pa"),
                self.shear_modulus_pa,
                &format!(
                    "at least E/3 = {:e} Pa (Poisson's ratio E/(2G) − 1 = {nu:.4} must lie in (−1, 0.5])",
                    self.youngs_modulus_pa / 3.0
                ),
            ));
        }
        Ok(())
    }
}
