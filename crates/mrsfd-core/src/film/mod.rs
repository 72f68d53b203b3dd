//! Film force of one MR squeeze film damper (docs/theory/film.md): short damper, cavitated,
//! biviscous oil whose knee stress follows the local magnetic field.
//!
//! The axial problem is solved in closed form (docs/theory/film.md §6; the equation
//! numbers are that page's). Write ζ = Z/κ with
//! κ = τ_C h² / (12 η q), q = −ḣ > 0, and u = −p' h / (2 τ_C) (u = 1 on the core
//! border, eq. (5.3)). Then eq. (5.1) is u = ζ/(2ε) and eq. (5.2), integrated once,
//! becomes ζ = g(u) = 2u − 3β + β/u² with ε = η/η_C, β = 1 − ε. The load per unit
//! arc, W = ∫₀^{L/2} p dZ = −∫ Z p' dZ, is then a function of the single number
//! A = L/(2κ) = 6 η q L / (τ_C h²):
//!
//!   W    = η q L³/(2h³) · r₁(A),  r₁ = 6Φ/A³,  Φ(A)  = ∫₀^A ζ u dζ
//!   ∂W/∂q = η L³/(2h³) · r₂(A),   r₂ = 6Φ₂/A³, Φ₂(A) = ∫₀^A ζ² u'(ζ) dζ
//!
//! r₁ = r₂ = 1 is the Newtonian damper, r₁ = r₂ = 1/ε the all-core damper.
//! Across the core border (A = 2ε) Φ is C¹ but the root u − 1 grows like √(A − 2ε),
//! so the arc is split there and the yielded part is mapped by a cosine
//! substitution that makes the integrand smooth at both ends.

mod circumference;
mod flow_law;
mod load_table;
mod rules;

pub use circumference::Film;
pub use flow_law::{Bingham, Biviscous, FlowLaw, FlowLawKind, Newtonian};

use crate::error::{MrsfdError, Result};

/// Force of one damper on the journal and its Jacobians with respect to the journal
/// velocity, `jacobian[i][j] = ∂F_i/∂v_j` (symmetric, negative semi-definite), and
/// position, `position_jacobian[i][j] = ∂F_i/∂r_j` (symmetric).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilmForce {
    pub force: [f64; 2],
    pub jacobian: [[f64; 2]; 2],
    pub position_jacobian: [[f64; 2]; 2],
}

impl FilmForce {
    pub const ZERO: FilmForce = FilmForce {
        force: [0.0; 2],
        jacobian: [[0.0; 2]; 2],
        position_jacobian: [[0.0; 2]; 2],
    };
}

/// Numbers of quadrature points over the squeezed half circle, for a journal within
/// 0.1 c of the centre; further out both grow with the eccentricity (`Film::rules`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FilmQuadrature {
    /// Gauss–Legendre points over the yielded (or whole) arc, after the cosine map.
    pub arc_points: usize,
    /// Gauss–Legendre points over each all-core strip at the ends of the arc.
    pub edge_points: usize,
}

impl Default for FilmQuadrature {
    fn default() -> Self {
        // Against 200 + 32 points on random journal states: ≤ 5e-9 out to 0.95 c
        // (tests/film_properties.rs). 32 arc points would hold 2e-8, but their film Jacobian
        // is 5e-3 off at small currents (40: 2e-3), which the journal Newton pays for in
        // iterations.
        FilmQuadrature {
            arc_points: 40,
            edge_points: 8,
        }
    }
}

impl FilmQuadrature {
    pub fn validate(&self) -> Result<()> {
        if !(4..=400).contains(&self.arc_points) {
            return Err(MrsfdError::invalid(
                "options.arc_points",
                self.arc_points,
                "an integer from 4 to 400",
            ));
        }
        if !(1..=64).contains(&self.edge_points) {
            return Err(MrsfdError::invalid(
                "options.edge_points",
                self.edge_points,
                "an integer from 1 to 64",
            ));
        }
        Ok(())
    }
}
