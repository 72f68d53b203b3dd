//! The Timoshenko beam element of a rotating shaft, lateral motion in two planes
//! (docs/theory/multi-dof.md §1–§5; Nelson 1980, Friswell et al. 2010 §5.4).
//!
//! Element DOFs, node by node: (y₁, z₁, θ_y1, θ_z1, y₂, z₂, θ_y2, θ_z2), with
//! θ_z = ∂y/∂x and θ_y = −∂z/∂x (§1).

use super::material::Material;
use crate::error::{within, MrsfdError, Result};
use nalgebra::{Matrix4, SMatrix};
use std::f64::consts::PI;

/// An 8×8 element matrix.
pub type ElementMatrix = SMatrix<f64, 8, 8>;

/// A uniform hollow (or solid, inner diameter 0) circular shaft segment between two nodes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ShaftElement {
    pub length_m: f64,
    pub inner_diameter_m: f64,
    pub outer_diameter_m: f64,
    pub material: Material,
}

/// The xy plane (bending in y) holds (y₁, θ_z1, y₂, θ_z2) with θ_z = +∂y/∂x.
const XY_PLANE: ([usize; 4], [f64; 4]) = ([0, 3, 4, 7], [1.0, 1.0, 1.0, 1.0]);
/// The xz plane holds (z₁, θ_y1, z₂, θ_y2); θ_y = −∂z/∂x flips the rotation columns (§1).
const XZ_PLANE: ([usize; 4], [f64; 4]) = ([1, 2, 5, 6], [1.0, -1.0, 1.0, -1.0]);

impl ShaftElement {
    /// `field` is the prefix of the keys, e.g. "elements[3]".
    pub fn validate(&self, field: &str) -> Result<()> {
        within(&format!("{field}.length_m"), self.length_m, 1e-6, 1e3, "m")?;
        within(
            &format!("{field}.outer_diameter_m"),
            self.outer_diameter_m,
            1e-6,
            1e2,
            "m",
        )?;
        within(
            &format!("{field}.inner_diameter_m"),
            self.inner_diameter_m,
            0.0,
            1e2,
            "m",
        )?;
        if self.inner_diameter_m >= self.outer_diameter_m {
            return Err(MrsfdError::invalid(
                &format!("{field}.inner_diameter_m"),
                self.inner_diameter_m,
                &format!(
                    "0 to less than {field}.outer_diameter_m = {} m",
                    self.outer_diameter_m
                ),
            ));
        }
        self.material.validate(&format!("{field}.material"))
    }

    /// A = π(D² − d²)/4.
    pub fn area_m2(&self) -> f64 {
        let (d, o) = (self.inner_diameter_m, self.outer_diameter_m);
        PI * (o * o - d * d) / 4.0
    }

    /// I = π(D⁴ − d⁴)/64, about a diameter; the polar moment of area is 2I.
    pub fn second_moment_m4(&self) -> f64 {
        let (d, o) = (self.inner_diameter_m, self.outer_diameter_m);
        PI * (o.powi(4) - d.powi(4)) / 64.0
    }

    pub fn mass_kg(&self) -> f64 {
        self.material.density_kg_per_m3 * self.area_m2() * self.length_m
    }

    /// Cowper's (1966) κ of a hollow circular section (§2), as ROSS's default.
    pub fn shear_coefficient(&self) -> f64 {
        let nu = self.material.poisson_ratio();
        let r2 = (self.inner_diameter_m / self.outer_diameter_m).powi(2);
        let s = (1.0 + r2).powi(2);
        6.0 * (1.0 + nu) * s / ((7.0 + 6.0 * nu) * s + (20.0 + 12.0 * nu) * r2)
    }

    /// Φ = 12EI/(κGAL²), the ratio of shear to bending flexibility (§2); 0 is Euler–Bernoulli.
    pub fn shear_parameter(&self) -> f64 {
        let m = &self.material;
        12.0 * m.youngs_modulus_pa * self.second_moment_m4()
            / (self.shear_coefficient()
                * m.shear_modulus_pa
                * self.area_m2()
                * self.length_m.powi(2))
    }

    /// K, bending with shear (§3).
    pub fn stiffness_matrix(&self) -> ElementMatrix {
        let (l, phi) = (self.length_m, self.shear_parameter());
        let f =
            self.material.youngs_modulus_pa * self.second_moment_m4() / (l.powi(3) * (1.0 + phi));
        let (a, b, c) = (12.0, 6.0 * l, l * l);
        let plane = f * Matrix4::new(
            a,
            b,
            -a,
            b, //
            b,
            (4.0 + phi) * c,
            -b,
            (2.0 - phi) * c, //
            -a,
            -b,
            a,
            -b, //
            b,
            (2.0 - phi) * c,
            -b,
            (4.0 + phi) * c,
        );
        in_both_planes(&plane)
    }

    /// M, translational plus rotary inertia (§4).
    pub fn mass_matrix(&self) -> ElementMatrix {
        let phi = self.shear_parameter();
        in_both_planes(&(self.translational_inertia(phi) + self.rotary_inertia(phi)))
    }

    /// G, the gyroscopic matrix: the equations carry +Ω G q̇ (§5). Skew-symmetric.
    pub fn gyroscopic_matrix(&self) -> ElementMatrix {
        // The polar inertia per length is ρ·2I, twice the diametral one in `rotary_inertia`.
        let polar = 2.0 * self.rotary_inertia(self.shear_parameter());
        let (iy, sy) = XY_PLANE;
        let (iz, sz) = XZ_PLANE;
        let mut g = ElementMatrix::zeros();
        for a in 0..4 {
            for b in 0..4 {
                let v = polar[(a, b)] * sy[a] * sz[b];
                g[(iy[a], iz[b])] = v;
                g[(iz[b], iy[a])] = -v;
            }
        }
        g
    }

    /// One plane's translational inertia ρA ∫NᵀN dx with the Timoshenko shape functions (§4).
    fn translational_inertia(&self, phi: f64) -> Matrix4<f64> {
        let l = self.length_m;
        let p2 = phi * phi;
        let m1 = 13.0 / 35.0 + 7.0 * phi / 10.0 + p2 / 3.0;
        let m2 = (11.0 / 210.0 + 11.0 * phi / 120.0 + p2 / 24.0) * l;
        let m3 = 9.0 / 70.0 + 3.0 * phi / 10.0 + p2 / 6.0;
        let m4 = (13.0 / 420.0 + 3.0 * phi / 40.0 + p2 / 24.0) * l;
        let m5 = (1.0 / 105.0 + phi / 60.0 + p2 / 120.0) * l * l;
        let m6 = (1.0 / 140.0 + phi / 60.0 + p2 / 120.0) * l * l;
        let f = self.material.density_kg_per_m3 * self.area_m2() * l / (1.0 + phi).powi(2);
        f * Matrix4::new(
            m1, m2, m3, -m4, //
            m2, m5, m4, -m6, //
            m3, m4, m1, -m2, //
            -m4, -m6, -m2, m5,
        )
    }

    /// One plane's rotary inertia ρI ∫ΨᵀΨ dx, Ψ the rotation shape functions (§4).
    fn rotary_inertia(&self, phi: f64) -> Matrix4<f64> {
        let l = self.length_m;
        let m7 = 6.0 / 5.0;
        let m8 = (1.0 / 10.0 - phi / 2.0) * l;
        let m9 = (2.0 / 15.0 + phi / 6.0 + phi * phi / 3.0) * l * l;
        let m10 = (-1.0 / 30.0 - phi / 6.0 + phi * phi / 6.0) * l * l;
        let f =
            self.material.density_kg_per_m3 * self.second_moment_m4() / (l * (1.0 + phi).powi(2));
        f * Matrix4::new(
            m7, m8, -m7, m8, //
            m8, m9, -m8, m10, //
            -m7, -m8, m7, -m8, //
            m8, m10, -m8, m9,
        )
    }
}

/// The same planar matrix in the xy and the xz plane, with the sign of θ_y (§1).
fn in_both_planes(plane: &Matrix4<f64>) -> ElementMatrix {
    let mut e = ElementMatrix::zeros();
    for (idx, sign) in [XY_PLANE, XZ_PLANE] {
        for a in 0..4 {
            for b in 0..4 {
                e[(idx[a], idx[b])] = sign[a] * sign[b] * plane[(a, b)];
            }
        }
    }
    e
}
