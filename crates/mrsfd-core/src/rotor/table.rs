//! The rotor layout as a configuration table spells it (docs/theory/multi-dof.md §8): keys
//! with their units, defaults for what a table may leave out, and the two conversions a
//! table needs beyond field names (a material by G or by ν; an unbalance phase in degrees).

use super::assembly::RotorLayout;
use super::bearing::Bearing;
use super::disc::Disc;
use super::element::ShaftElement;
use super::material::Material;
use super::unbalance::Unbalance;
use crate::error::{within, MrsfdError};
use serde::Deserialize;

/// `elements`, `discs`, `bearings`, `unbalances` (each absent: none) and the `material` of the
/// elements that name none (absent: [`Material::steel`]).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutTable {
    #[serde(default)]
    pub elements: Vec<ElementTable>,
    #[serde(default)]
    pub discs: Vec<Disc>,
    #[serde(default)]
    pub bearings: Vec<Bearing>,
    #[serde(default)]
    pub unbalances: Vec<Unbalance>,
    pub material: Option<Material>,
}

/// A [`ShaftElement`] whose material may be the layout's.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementTable {
    pub length_m: f64,
    pub outer_diameter_m: f64,
    #[serde(default)]
    pub inner_diameter_m: f64,
    pub material: Option<Material>,
}

impl From<LayoutTable> for RotorLayout {
    fn from(t: LayoutTable) -> Self {
        let default = t.material.unwrap_or_else(Material::steel);
        RotorLayout {
            elements: t
                .elements
                .iter()
                .map(|e| ShaftElement {
                    length_m: e.length_m,
                    inner_diameter_m: e.inner_diameter_m,
                    outer_diameter_m: e.outer_diameter_m,
                    material: e.material.unwrap_or(default),
                })
                .collect(),
            discs: t.discs,
            bearings: t.bearings,
            unbalances: t.unbalances,
        }
    }
}

/// ρ, E and either G or ν (not both).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialTable {
    pub density_kg_per_m3: f64,
    pub youngs_modulus_pa: f64,
    pub shear_modulus_pa: Option<f64>,
    pub poisson_ratio: Option<f64>,
}

impl TryFrom<MaterialTable> for Material {
    type Error = MrsfdError;

    /// The error's field is relative to the material's table.
    fn try_from(t: MaterialTable) -> Result<Self, MrsfdError> {
        let (rho, e) = (t.density_kg_per_m3, t.youngs_modulus_pa);
        match (t.shear_modulus_pa, t.poisson_ratio) {
            (Some(g), None) => Ok(Material {
                density_kg_per_m3: rho,
                youngs_modulus_pa: e,
                shear_modulus_pa: g,
            }),
            (None, Some(nu)) if nu > -1.0 && nu <= 0.5 => Ok(Material::from_poisson(rho, e, nu)),
            (None, Some(nu)) => Err(MrsfdError::invalid(
                "poisson_ratio",
                nu,
                "more than -1, at most 0.5",
            )),
            _ => Err(MrsfdError::invalid(
                "shear_modulus_pa",
                "given with poisson_ratio or neither",
                "exactly one of shear_modulus_pa and poisson_ratio",
            )),
        }
    }
}

/// An angle held in radians, written in degrees (`phase_deg`); beyond ±1e4° it is a slip.
pub mod degrees {
    use super::*;
    use serde::{Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(rad: &f64, s: S) -> Result<S::Ok, S::Error> {
        rad.to_degrees().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        let deg = f64::deserialize(d)?;
        within("", deg, -1e4, 1e4, "deg").map_err(serde::de::Error::custom)?;
        Ok(deg.to_radians())
    }
}
