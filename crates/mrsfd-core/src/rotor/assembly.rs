//! The rotor's global matrices M, K, C, G from its shaft elements, discs and bearings, or
//! imported, validated once (docs/theory/multi-dof.md §8).

use super::bearing::Bearing;
use super::disc::Disc;
use super::element::ShaftElement;
use super::unbalance::Unbalance;
use crate::error::{MrsfdError, Result};
use nalgebra::{Cholesky, DMatrix};

/// Degrees of freedom per node: (y, z, θ_y, θ_z) (§1).
pub const DOF_PER_NODE: usize = 4;

/// What sits where along the shaft. Element i joins node i to node i + 1, so the nodes are
/// 0..=elements.len(); discs, bearings and unbalances name the node they sit at.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "super::table::LayoutTable")]
pub struct RotorLayout {
    pub elements: Vec<ShaftElement>,
    pub discs: Vec<Disc>,
    pub bearings: Vec<Bearing>,
    pub unbalances: Vec<Unbalance>,
}

impl RotorLayout {
    pub fn node_count(&self) -> usize {
        self.elements.len() + 1
    }

    /// Axial position of each node from node 0, m.
    pub fn node_positions_m(&self) -> Vec<f64> {
        std::iter::once(0.0)
            .chain(self.elements.iter().scan(0.0, |x, e| {
                *x += e.length_m;
                Some(*x)
            }))
            .collect()
    }

    /// Every item's own fields and the node it names; not the support (see [`ShaftModel::new`]).
    pub fn validate(&self) -> Result<()> {
        if self.elements.is_empty() {
            return Err(MrsfdError::invalid(
                "elements",
                "none",
                "at least one shaft element",
            ));
        }
        for (i, e) in self.elements.iter().enumerate() {
            e.validate(&format!("elements[{i}]"))?;
        }
        let last = self.elements.len();
        let node = |field: String, n: usize| -> Result<()> {
            if n <= last {
                Ok(())
            } else {
                Err(MrsfdError::invalid(
                    &field,
                    n,
                    &format!("0..={last} (the nodes of {last} shaft elements)"),
                ))
            }
        };
        for (i, d) in self.discs.iter().enumerate() {
            node(format!("discs[{i}].node"), d.node)?;
            d.validate(&format!("discs[{i}]"))?;
        }
        for (i, b) in self.bearings.iter().enumerate() {
            node(format!("bearings[{i}].node"), b.node)?;
            b.validate(&format!("bearings[{i}]"))?;
        }
        for (i, u) in self.unbalances.iter().enumerate() {
            node(format!("unbalances[{i}].node"), u.node)?;
            u.validate(&format!("unbalances[{i}]"))?;
        }
        Ok(())
    }

    /// Validate, then add up the element, disc and bearing matrices (§8). A rotor without
    /// support is allowed here (a free-free shaft has natural frequencies too).
    pub fn assemble(&self) -> Result<Matrices> {
        self.validate()?;
        let n = DOF_PER_NODE * self.node_count();
        let mut m = Matrices::zeros(n);
        for (i, e) in self.elements.iter().enumerate() {
            let at = DOF_PER_NODE * i;
            let rows = at..at + 2 * DOF_PER_NODE;
            let add = |global: &mut DMatrix<f64>, local: &super::element::ElementMatrix| {
                let mut block = global.view_range_mut(rows.clone(), rows.clone());
                block += local;
            };
            add(&mut m.mass, &e.mass_matrix());
            add(&mut m.stiffness, &e.stiffness_matrix());
            add(&mut m.gyroscopic, &e.gyroscopic_matrix());
        }
        for d in &self.discs {
            let at = DOF_PER_NODE * d.node;
            let mut mass = m.mass.view_range_mut(at..at + 4, at..at + 4);
            mass += d.mass_matrix();
            let mut gyro = m.gyroscopic.view_range_mut(at..at + 4, at..at + 4);
            gyro += d.gyroscopic_matrix();
        }
        for b in &self.bearings {
            let at = DOF_PER_NODE * b.node;
            let mut k = m.stiffness.view_range_mut(at..at + 2, at..at + 2);
            k += b.stiffness_matrix();
            let mut c = m.damping.view_range_mut(at..at + 2, at..at + 2);
            c += b.damping_matrix();
        }
        Ok(m)
    }
}

/// The linear structure M q̈ + (C + Ω G) q̇ + K q = f (§8), q node by node (y, z, θ_y, θ_z).
#[derive(Debug, Clone, PartialEq)]
pub struct Matrices {
    /// M, symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// K (symmetric unless a bearing has k_yz ≠ k_zy).
    pub stiffness: DMatrix<f64>,
    /// C.
    pub damping: DMatrix<f64>,
    /// G, skew-symmetric; it enters multiplied by the speed Ω.
    pub gyroscopic: DMatrix<f64>,
}

impl Matrices {
    fn zeros(n: usize) -> Self {
        Matrices {
            mass: DMatrix::zeros(n, n),
            stiffness: DMatrix::zeros(n, n),
            damping: DMatrix::zeros(n, n),
            gyroscopic: DMatrix::zeros(n, n),
        }
    }

    pub fn dof_count(&self) -> usize {
        self.mass.nrows()
    }

    /// Matrices from elsewhere, node by node (y, z, θ_y, θ_z), not necessarily supported (a
    /// structure held by dampers added later). Checked: square and the same size, a whole
    /// number of nodes, finite, M and K symmetric and G skew-symmetric within 1e-9 of their
    /// largest entry, M positive definite (§8).
    pub fn checked(
        mass: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        damping: DMatrix<f64>,
        gyroscopic: DMatrix<f64>,
    ) -> Result<Self> {
        let n = mass.nrows();
        if mass.ncols() != n || n == 0 || !n.is_multiple_of(DOF_PER_NODE) {
            return Err(MrsfdError::invalid(
                "m",
                format!("{}×{}", n, mass.ncols()),
                "square, n×n with n a positive multiple of 4 (y, z, θ_y, θ_z per node)",
            ));
        }
        let all = [
            ("m", &mass),
            ("k", &stiffness),
            ("c", &damping),
            ("g", &gyroscopic),
        ];
        for (name, a) in all {
            if a.shape() != (n, n) {
                return Err(MrsfdError::invalid(
                    name,
                    format!("{}×{}", a.nrows(), a.ncols()),
                    &format!("{n}×{n}, the size of m"),
                ));
            }
            if let Some((i, j)) = first_non_finite(a) {
                return Err(MrsfdError::invalid(
                    &format!("{name}[{i}][{j}]"),
                    a[(i, j)],
                    "a finite number",
                ));
            }
        }
        check_symmetry("m", &mass, 1.0)?;
        check_symmetry("k", &stiffness, 1.0)?;
        check_symmetry("g", &gyroscopic, -1.0)?;
        if Cholesky::new(mass.clone()).is_none() {
            return Err(MrsfdError::invalid(
                "m",
                "not positive definite",
                "a symmetric positive definite mass matrix (every DOF carries mass or inertia)",
            ));
        }
        Ok(Matrices {
            mass,
            stiffness,
            damping,
            gyroscopic,
        })
    }
}

/// A validated, supported rotor: its matrices and where its unbalances are.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaftModel {
    /// None for imported matrices.
    layout: Option<RotorLayout>,
    matrices: Matrices,
}

impl ShaftModel {
    /// Validate the layout and assemble it; the rotor must be held against every rigid-body
    /// motion by its bearings (§8).
    pub fn new(layout: RotorLayout) -> Result<Self> {
        let matrices = layout.assemble()?;
        check_support("bearings", &matrices.stiffness)?;
        Ok(ShaftModel {
            layout: Some(layout),
            matrices,
        })
    }

    /// Matrices from elsewhere (a ROSS rotor), in this order of DOFs: node by node
    /// (y, z, θ_y, θ_z). Checked as [`Matrices::checked`] does, and K holding every rigid-body
    /// motion (§8).
    pub fn from_matrices(
        mass: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        damping: DMatrix<f64>,
        gyroscopic: DMatrix<f64>,
    ) -> Result<Self> {
        let matrices = Matrices::checked(mass, stiffness, damping, gyroscopic)?;
        check_support("k", &matrices.stiffness)?;
        Ok(ShaftModel {
            layout: None,
            matrices,
        })
    }

    pub fn matrices(&self) -> &Matrices {
        &self.matrices
    }

    /// The elements, discs, bearings and unbalances it was built from; None if imported.
    pub fn layout(&self) -> Option<&RotorLayout> {
        self.layout.as_ref()
    }

    pub fn node_count(&self) -> usize {
        self.matrices.dof_count() / DOF_PER_NODE
    }
}

fn first_non_finite(a: &DMatrix<f64>) -> Option<(usize, usize)> {
    (0..a.nrows())
        .flat_map(|i| (0..a.ncols()).map(move |j| (i, j)))
        .find(|&(i, j)| !a[(i, j)].is_finite())
}

/// a = sign·aᵀ within 1e-9 of the largest |a_ij|.
fn check_symmetry(name: &str, a: &DMatrix<f64>, sign: f64) -> Result<()> {
    let scale = a.amax();
    let n = a.nrows();
    for i in 0..n {
        for j in i..n {
            let gap = (a[(i, j)] - sign * a[(j, i)]).abs();
            if gap > 1e-9 * scale {
                let (what, op) = if sign > 0.0 {
                    ("symmetric", "−")
                } else {
                    ("skew-symmetric", "+")
                };
                return Err(MrsfdError::invalid(
                    name,
                    format!(
                        "not {what}: |{name}[{i}][{j}] {op} {name}[{j}][{i}]| = {gap:e} of max |{name}| = {scale:e}"
                    ),
                    &format!("{what} within 1e-9 relative"),
                ));
            }
        }
    }
    Ok(())
}

/// A supported rotor has a positive definite (symmetric part of) K. A Cholesky pivot below
/// 1e-10 of its diagonal entry is round-off standing in for a zero: a free rigid-body mode.
pub fn check_support(field: &str, k: &DMatrix<f64>) -> Result<()> {
    let sym = (k + k.transpose()) * 0.5;
    let held = Cholesky::new(sym.clone()).is_some_and(|ch| well_pivoted(&ch, &sym));
    if held {
        Ok(())
    } else {
        Err(MrsfdError::invalid(
            field,
            "the rotor has no support: the stiffness matrix is singular, a rigid-body motion \
             (translation or tilt) costs no force",
            "bearings at two nodes or more, with stiffness in both y and z",
        ))
    }
}

/// Every Cholesky pivot above 1e-10 of its diagonal entry: smaller ones are round-off
/// standing in for zero (docs/theory/multi-dof.md §8).
pub(crate) fn well_pivoted(ch: &Cholesky<f64, nalgebra::Dyn>, a: &DMatrix<f64>) -> bool {
    let l = ch.l_dirty();
    (0..a.nrows()).all(|j| l[(j, j)].powi(2) > 1e-10 * a[(j, j)])
}
