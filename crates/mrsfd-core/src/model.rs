//! The rotor, damper and MR fluid data of docs/theory/rotor.md §2, validated once when built.
//!
//! Field names carry their SI unit; the same names are the configuration keys
//! (`[rotor] disc_mass_kg = 250.0`), so an error can name the field a user wrote.

use crate::error::{within, MrsfdError, Result};
use serde::{Deserialize, Serialize};

/// Vacuum permeability μ_0 (H/m).
pub const VACUUM_PERMEABILITY: f64 = 4.0e-7 * std::f64::consts::PI;

/// The Jeffcott rotor (docs/theory/rotor.md §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    pub disc_mass_kg: f64,
    pub shaft_stiffness_n_per_m: f64,
    pub cage_spring_stiffness_n_per_m: f64,
    pub external_damping_n_s_per_m: f64,
    /// η_M: shaft material damping as a time constant, b_M = η_M k.
    pub material_damping_time_s: f64,
    pub unbalance_eccentricity_m: f64,
    pub gravity_m_per_s2: f64,
}

/// How the damper film acts on the journal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilmModel {
    /// Bilinear (biviscous) MR oil with cavitation, docs/theory/film.md §4.
    Biviscous,
    /// Classical Newtonian short damper (viscosity η, no yield stress).
    Newtonian,
    /// Bingham limit η_C → ∞ (film force only; set-valued at rest, so not simulated).
    Bingham,
    /// No film: the journal moves on the cage springs alone (dampers free).
    #[serde(rename = "none")]
    NoFilm,
    /// Rigid supports: the journal is held at the damper centre (dampers locked).
    Rigid,
}

impl FilmModel {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "biviscous" => Ok(FilmModel::Biviscous),
            "newtonian" => Ok(FilmModel::Newtonian),
            "bingham" => Ok(FilmModel::Bingham),
            "none" => Ok(FilmModel::NoFilm),
            "rigid" => Ok(FilmModel::Rigid),
            other => Err(MrsfdError::invalid(
                "damper.film_model",
                other,
                "one of \"biviscous\", \"newtonian\", \"bingham\", \"none\", \"rigid\"",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            FilmModel::Biviscous => "biviscous",
            FilmModel::Newtonian => "newtonian",
            FilmModel::Bingham => "bingham",
            FilmModel::NoFilm => "none",
            FilmModel::Rigid => "rigid",
        }
    }
}

/// Geometry of one squeeze film damper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damper {
    /// D, the damper gap diameter (R_D = D/2).
    pub gap_diameter_m: f64,
    pub length_m: f64,
    pub clearance_m: f64,
    pub film_model: FilmModel,
}

/// The magnetorheological oil and the coil design (docs/theory/rotor.md §2,
/// docs/theory/film.md §3–§4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MrFluid {
    /// η, outside a magnetic field.
    pub viscosity_pa_s: f64,
    /// η_C, in the core (below the knee shear stress).
    pub core_viscosity_pa_s: f64,
    /// k_y in τ_y = k_y B^(n_y), B in tesla.
    pub yield_stress_coefficient_pa: f64,
    /// n_y.
    pub yield_stress_exponent: f64,
    /// μ_MR.
    pub relative_permeability: f64,
    /// k_B in B = k_B μ_0 μ_MR I / h.
    pub damper_design_parameter: f64,
    /// τ_coil, the first-order lag of the coil current behind its command
    /// (docs/theory/schedules.md §7); 0 is an ideal coil, as the article's.
    #[serde(default)]
    pub coil_time_constant_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    pub rotor: Rotor,
    pub damper: Damper,
    pub fluid: MrFluid,
}

impl Model {
    /// The rotor of the source article (docs/theory/rotor.md §2).
    pub fn article() -> Self {
        Model {
            rotor: Rotor {
                disc_mass_kg: 250.0,
                shaft_stiffness_n_per_m: 13.0e6,
                cage_spring_stiffness_n_per_m: 8.0e6,
                external_damping_n_s_per_m: 10.0,
                material_damping_time_s: 3.0e-5,
                unbalance_eccentricity_m: 50.0e-6,
                gravity_m_per_s2: 9.81,
            },
            damper: Damper {
                gap_diameter_m: 0.150,
                length_m: 0.050,
                clearance_m: 1.0e-3,
                film_model: FilmModel::Biviscous,
            },
            fluid: MrFluid {
                viscosity_pa_s: 0.1,
                core_viscosity_pa_s: 3000.0,
                yield_stress_coefficient_pa: 20.0e3,
                yield_stress_exponent: 1.1,
                relative_permeability: 5.0,
                damper_design_parameter: 60.0,
                coil_time_constant_s: 0.0,
            },
        }
    }

    /// Validate every field; the error names the first bad one and its allowed range. The
    /// ranges hold every rotor this model can describe, with decades to spare (a 1 g disc to a
    /// 10 000 t one, 0.1 μm to metres of clearance); beyond them a value is a typo or a unit
    /// slip, and the film formulas (h⁻³, B^n_y) would overflow.
    pub fn validate(&self) -> Result<()> {
        let r = &self.rotor;
        within("rotor.disc_mass_kg", r.disc_mass_kg, 1e-3, 1e7, "kg")?;
        within(
            "rotor.shaft_stiffness_n_per_m",
            r.shaft_stiffness_n_per_m,
            1.0,
            1e12,
            "N/m",
        )?;
        within(
            "rotor.cage_spring_stiffness_n_per_m",
            r.cage_spring_stiffness_n_per_m,
            1.0,
            1e12,
            "N/m",
        )?;
        within(
            "rotor.external_damping_n_s_per_m",
            r.external_damping_n_s_per_m,
            0.0,
            1e9,
            "N s/m",
        )?;
        // b_M > 0 keeps the journal equation solvable when the film carries no load.
        within(
            "rotor.material_damping_time_s",
            r.material_damping_time_s,
            1e-12,
            1.0,
            "s",
        )?;
        within(
            "rotor.unbalance_eccentricity_m",
            r.unbalance_eccentricity_m,
            0.0,
            1.0,
            "m",
        )?;
        within(
            "rotor.gravity_m_per_s2",
            r.gravity_m_per_s2,
            -1e3,
            1e3,
            "m/s²",
        )?;

        let d = &self.damper;
        within("damper.gap_diameter_m", d.gap_diameter_m, 1e-4, 10.0, "m")?;
        within("damper.length_m", d.length_m, 1e-5, 10.0, "m")?;
        within("damper.clearance_m", d.clearance_m, 1e-7, 1.0, "m")?;
        if d.clearance_m >= 0.5 * d.gap_diameter_m {
            return Err(MrsfdError::invalid(
                "damper.clearance_m",
                d.clearance_m,
                "less than half the gap diameter",
            ));
        }

        let f = &self.fluid;
        within("fluid.viscosity_pa_s", f.viscosity_pa_s, 1e-6, 1e4, "Pa s")?;
        within(
            "fluid.core_viscosity_pa_s",
            f.core_viscosity_pa_s,
            1e-6,
            1e9,
            "Pa s",
        )?;
        if f.core_viscosity_pa_s <= f.viscosity_pa_s {
            return Err(MrsfdError::invalid(
                "fluid.core_viscosity_pa_s",
                f.core_viscosity_pa_s,
                &format!("greater than fluid.viscosity_pa_s = {}", f.viscosity_pa_s),
            ));
        }
        within(
            "fluid.yield_stress_coefficient_pa",
            f.yield_stress_coefficient_pa,
            0.0,
            1e8,
            "Pa",
        )?;
        within(
            "fluid.yield_stress_exponent",
            f.yield_stress_exponent,
            0.1,
            4.0,
            "",
        )?;
        within(
            "fluid.relative_permeability",
            f.relative_permeability,
            1e-2,
            1e4,
            "",
        )?;
        within(
            "fluid.damper_design_parameter",
            f.damper_design_parameter,
            0.0,
            1e4,
            "",
        )?;
        within(
            "fluid.coil_time_constant_s",
            f.coil_time_constant_s,
            0.0,
            10.0,
            "s",
        )?;
        Ok(())
    }

    /// b_M = η_M k.
    pub fn material_damping(&self) -> f64 {
        self.rotor.material_damping_time_s * self.rotor.shaft_stiffness_n_per_m
    }

    /// Static disc sag with the journal centred by the spring preload (docs/theory/rotor.md §4).
    pub fn static_disc_sag(&self) -> f64 {
        -self.rotor.disc_mass_kg * self.rotor.gravity_m_per_s2 / self.rotor.shaft_stiffness_n_per_m
    }
}
