//! The rotor, damper and MR fluid data of SPEC §2, validated once when built.
//!
//! Field names carry their SI unit; the same names are the configuration keys
//! (`[rotor] disc_mass_kg = 250.0`), so an error can name the field a user wrote.

use crate::error::{finite, non_negative, positive, MrsfdError, Result};

/// Vacuum permeability μ_0 (H/m).
pub const VACUUM_PERMEABILITY: f64 = 4.0e-7 * std::f64::consts::PI;

/// The Jeffcott rotor (SPEC §2).
#[derive(Debug, Clone, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilmModel {
    /// Bilinear (biviscous) MR oil with cavitation, SPEC §4.
    Biviscous,
    /// Classical Newtonian short damper (viscosity η, no yield stress).
    Newtonian,
    /// Bingham limit η_C → ∞ (film force only; set-valued at rest, so not simulated).
    Bingham,
    /// No film: the journal moves on the cage springs alone (dampers free).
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
#[derive(Debug, Clone, PartialEq)]
pub struct Damper {
    /// D, the damper gap diameter (R_D = D/2).
    pub gap_diameter_m: f64,
    pub length_m: f64,
    pub clearance_m: f64,
    pub film_model: FilmModel,
}

/// The magnetorheological oil and the coil design (SPEC §2, §4).
#[derive(Debug, Clone, PartialEq)]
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
}

#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub rotor: Rotor,
    pub damper: Damper,
    pub fluid: MrFluid,
}

impl Model {
    /// The rotor of the source article (SPEC §2).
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
            },
        }
    }

    /// Validate every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let r = &self.rotor;
        positive("rotor.disc_mass_kg", r.disc_mass_kg)?;
        positive("rotor.shaft_stiffness_n_per_m", r.shaft_stiffness_n_per_m)?;
        positive(
            "rotor.cage_spring_stiffness_n_per_m",
            r.cage_spring_stiffness_n_per_m,
        )?;
        non_negative(
            "rotor.external_damping_n_s_per_m",
            r.external_damping_n_s_per_m,
        )?;
        // b_M > 0 keeps the journal equation solvable when the film carries no load.
        positive("rotor.material_damping_time_s", r.material_damping_time_s)?;
        non_negative("rotor.unbalance_eccentricity_m", r.unbalance_eccentricity_m)?;
        finite("rotor.gravity_m_per_s2", r.gravity_m_per_s2)?;

        let d = &self.damper;
        positive("damper.gap_diameter_m", d.gap_diameter_m)?;
        positive("damper.length_m", d.length_m)?;
        positive("damper.clearance_m", d.clearance_m)?;
        if d.clearance_m >= 0.5 * d.gap_diameter_m {
            return Err(MrsfdError::invalid(
                "damper.clearance_m",
                d.clearance_m,
                "less than half the gap diameter",
            ));
        }

        let f = &self.fluid;
        positive("fluid.viscosity_pa_s", f.viscosity_pa_s)?;
        positive("fluid.core_viscosity_pa_s", f.core_viscosity_pa_s)?;
        if f.core_viscosity_pa_s <= f.viscosity_pa_s {
            return Err(MrsfdError::invalid(
                "fluid.core_viscosity_pa_s",
                f.core_viscosity_pa_s,
                &format!("greater than fluid.viscosity_pa_s = {}", f.viscosity_pa_s),
            ));
        }
        non_negative(
            "fluid.yield_stress_coefficient_pa",
            f.yield_stress_coefficient_pa,
        )?;
        positive("fluid.yield_stress_exponent", f.yield_stress_exponent)?;
        positive("fluid.relative_permeability", f.relative_permeability)?;
        non_negative("fluid.damper_design_parameter", f.damper_design_parameter)?;
        Ok(())
    }

    /// b_M = η_M k.
    pub fn material_damping(&self) -> f64 {
        self.rotor.material_damping_time_s * self.rotor.shaft_stiffness_n_per_m
    }

    /// Static disc sag with the journal centred by the spring preload (SPEC §3).
    pub fn static_disc_sag(&self) -> f64 {
        -self.rotor.disc_mass_kg * self.rotor.gravity_m_per_s2 / self.rotor.shaft_stiffness_n_per_m
    }
}
