//! A linear bearing between a node and the ground (docs/theory/multi-dof.md §7).

use crate::error::{within, Result};
use nalgebra::Matrix2;

/// Stiffness and damping on a node's (y, z): the force on the shaft is −K_b r − C_b ṙ.
/// The cross terms (k_yz, k_zy, c_yz, c_zy) default to 0; a fluid-film bearing's
/// k_yz ≠ k_zy makes the global K non-symmetric.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bearing {
    pub node: usize,
    pub k_yy_n_per_m: f64,
    #[serde(default)]
    pub k_yz_n_per_m: f64,
    #[serde(default)]
    pub k_zy_n_per_m: f64,
    pub k_zz_n_per_m: f64,
    #[serde(default)]
    pub c_yy_n_s_per_m: f64,
    #[serde(default)]
    pub c_yz_n_s_per_m: f64,
    #[serde(default)]
    pub c_zy_n_s_per_m: f64,
    #[serde(default)]
    pub c_zz_n_s_per_m: f64,
}

impl Bearing {
    /// The same stiffness and damping in y and z, no cross terms.
    pub fn isotropic(node: usize, stiffness_n_per_m: f64, damping_n_s_per_m: f64) -> Self {
        Bearing {
            node,
            k_yy_n_per_m: stiffness_n_per_m,
            k_zz_n_per_m: stiffness_n_per_m,
            c_yy_n_s_per_m: damping_n_s_per_m,
            c_zz_n_s_per_m: damping_n_s_per_m,
            ..Bearing::default()
        }
    }

    /// `field` is the prefix of the keys, e.g. "bearings[1]"; the node is checked by the assembly.
    pub fn validate(&self, field: &str) -> Result<()> {
        // Up to 1e15 N/m so that a test can pin a node; cross terms take either sign.
        let direct = [
            ("k_yy_n_per_m", self.k_yy_n_per_m, "N/m"),
            ("k_zz_n_per_m", self.k_zz_n_per_m, "N/m"),
            ("c_yy_n_s_per_m", self.c_yy_n_s_per_m, "N s/m"),
            ("c_zz_n_s_per_m", self.c_zz_n_s_per_m, "N s/m"),
        ];
        for (name, value, unit) in direct {
            within(&format!("{field}.{name}"), value, 0.0, 1e15, unit)?;
        }
        let cross = [
            ("k_yz_n_per_m", self.k_yz_n_per_m, "N/m"),
            ("k_zy_n_per_m", self.k_zy_n_per_m, "N/m"),
            ("c_yz_n_s_per_m", self.c_yz_n_s_per_m, "N s/m"),
            ("c_zy_n_s_per_m", self.c_zy_n_s_per_m, "N s/m"),
        ];
        for (name, value, unit) in cross {
            within(&format!("{field}.{name}"), value, -1e15, 1e15, unit)?;
        }
        Ok(())
    }

    pub fn stiffness_matrix(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.k_yy_n_per_m,
            self.k_yz_n_per_m,
            self.k_zy_n_per_m,
            self.k_zz_n_per_m,
        )
    }

    pub fn damping_matrix(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.c_yy_n_s_per_m,
            self.c_yz_n_s_per_m,
            self.c_zy_n_s_per_m,
            self.c_zz_n_s_per_m,
        )
    }
}
