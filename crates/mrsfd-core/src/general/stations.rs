//! A finite-element rotor with squeeze film dampers at chosen nodes, made into a general rotor
//! (docs/theory/multi-dof.md §17): the cage springs added to K at the damper nodes, the weight
//! as M times the gravity field, and, if asked, a Craig–Bampton reduction that keeps the
//! translations of the damper, unbalance and output nodes physical (§15).

use super::model::{GeneralDamper, GeneralRotor, RotorUnbalance, Station};
use crate::error::{within, MrsfdError, Result};
use crate::model::{Damper, MrFluid};
use crate::rotor::{craig_bampton, Matrices, Unbalance, DOF_PER_NODE};
use crate::schedule::CurrentSchedule;
use nalgebra::{DMatrix, DVector};

/// A squeeze film damper at a node, in parallel with its cage spring (both between the
/// journal, the node, and the housing).
#[derive(Debug, Clone, PartialEq)]
pub struct DamperStation {
    pub node: usize,
    pub cage_spring_stiffness_n_per_m: f64,
    pub damper: Damper,
    pub fluid: MrFluid,
    /// None: the run's shared schedule.
    pub current: Option<CurrentSchedule>,
}

/// The structure (M, C, K, G of the shaft, discs and other bearings, node by node), its
/// dampers, unbalances, output nodes, gravity and the reduction.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorOnDampers {
    pub structure: Matrices,
    pub dampers: Vec<DamperStation>,
    pub unbalances: Vec<Unbalance>,
    /// Nodes whose orbits are outputs; R is read at one of them.
    pub outputs: Vec<usize>,
    /// g along −z (0: none).
    pub gravity_m_per_s2: f64,
    /// β of the shaft's structural damping β K (stiffness-proportional: modal damping ratio
    /// β ω / 2 at each natural frequency ω), added to the structure's C; 0: none.
    pub stiffness_proportional_damping_s: f64,
    /// Fixed-interface modes kept by Craig–Bampton; None: the full model.
    pub modes: Option<usize>,
}

/// The general rotor and how to read the full model from it: q = T p.
#[derive(Debug, Clone, PartialEq)]
pub struct AssembledRotor {
    pub rotor: GeneralRotor,
    /// T, (4 × nodes) × n; the identity for the full model.
    pub transform: DMatrix<f64>,
    /// Interior (fixed-interface) frequencies of the modes kept, rad/s; empty when full.
    pub interior_frequencies_rad_s: Vec<f64>,
}

impl RotorOnDampers {
    pub fn node_count(&self) -> usize {
        self.structure.dof_count() / DOF_PER_NODE
    }

    fn check_node(&self, field: &str, node: usize) -> Result<()> {
        let nodes = self.node_count();
        if node >= nodes {
            return Err(MrsfdError::invalid(
                field,
                node,
                &format!("a node 0..={} (the rotor has {nodes} nodes)", nodes - 1),
            ));
        }
        Ok(())
    }

    /// Check the stations (the matrices are checked by the general rotor they make).
    pub fn validate(&self) -> Result<()> {
        let n = self.structure.dof_count();
        if n == 0 || !n.is_multiple_of(DOF_PER_NODE) {
            return Err(MrsfdError::invalid(
                "structure.mass",
                format!("{n}×{n}"),
                "4 DOFs (y, z, θ_y, θ_z) per node",
            ));
        }
        if self.dampers.is_empty() {
            return Err(MrsfdError::invalid(
                "dampers",
                "[]",
                "at least one damper station",
            ));
        }
        for (i, d) in self.dampers.iter().enumerate() {
            let field = format!("dampers[{i}]");
            self.check_node(&format!("{field}.node"), d.node)?;
            if let Some(j) = self.dampers[..i].iter().position(|e| e.node == d.node) {
                return Err(MrsfdError::invalid(
                    &format!("{field}.node"),
                    d.node,
                    &format!("a node without a damper (dampers[{j}] is there)"),
                ));
            }
            within(
                &format!("{field}.cage_spring_stiffness_n_per_m"),
                d.cage_spring_stiffness_n_per_m,
                0.0,
                1e12,
                "N/m",
            )?;
        }
        for (i, u) in self.unbalances.iter().enumerate() {
            let field = format!("unbalances[{i}]");
            self.check_node(&format!("{field}.node"), u.node)?;
            u.validate(&field)?;
        }
        if self.outputs.is_empty() {
            return Err(MrsfdError::invalid(
                "outputs",
                "[]",
                "at least one node to read the response at",
            ));
        }
        for (i, &node) in self.outputs.iter().enumerate() {
            self.check_node(&format!("outputs[{i}]"), node)?;
        }
        within("gravity_m_per_s2", self.gravity_m_per_s2, 0.0, 1e3, "m/s²")?;
        within(
            "stiffness_proportional_damping_s",
            self.stiffness_proportional_damping_s,
            0.0,
            1.0,
            "s",
        )?;
        if let Some(modes) = self.modes {
            let kept = self.kept_dofs().len();
            if modes > n - kept {
                return Err(MrsfdError::invalid(
                    "modes",
                    modes,
                    &format!(
                        "0..={} (the interior DOFs left after keeping {kept})",
                        n - kept
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The (y, z) DOFs of the damper, unbalance and output nodes, ascending.
    fn kept_dofs(&self) -> Vec<usize> {
        let mut nodes: Vec<usize> = self
            .dampers
            .iter()
            .map(|d| d.node)
            .chain(self.unbalances.iter().map(|u| u.node))
            .chain(self.outputs.iter().copied())
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
            .iter()
            .flat_map(|&node| [DOF_PER_NODE * node, DOF_PER_NODE * node + 1])
            .collect()
    }

    /// The structure with its structural damping β K and the cage springs at the damper
    /// nodes (the dampers free: no film).
    pub fn free_structure(&self) -> Matrices {
        let mut m = self.structure.clone();
        if self.stiffness_proportional_damping_s > 0.0 {
            m.damping += &m.stiffness * self.stiffness_proportional_damping_s;
        }
        for d in &self.dampers {
            let s = crate::general::Station::node(d.node);
            m.stiffness[(s.y, s.y)] += d.cage_spring_stiffness_n_per_m;
            m.stiffness[(s.z, s.z)] += d.cage_spring_stiffness_n_per_m;
        }
        m
    }

    /// The general rotor (§17), reduced if `modes` is set.
    pub fn assemble(&self) -> Result<AssembledRotor> {
        self.validate()?;
        let full = self.free_structure();
        let n = full.dof_count();
        let mut field = DVector::zeros(n);
        for node in 0..self.node_count() {
            field[DOF_PER_NODE * node + 1] = -self.gravity_m_per_s2;
        }
        let weight = &full.mass * field;
        let (matrices, gravity, transform, frequencies, at): (
            _,
            _,
            _,
            _,
            Box<dyn Fn(usize) -> Station>,
        ) = match self.modes {
            None => (
                full,
                weight,
                DMatrix::identity(n, n),
                Vec::new(),
                Box::new(Station::node),
            ),
            Some(modes) => {
                let kept = self.kept_dofs();
                let r = craig_bampton(&full, &kept, modes)?;
                let gravity = r.transform.transpose() * &weight;
                let kept_copy = r.kept.clone();
                let index = move |dof: usize| {
                    kept_copy
                        .iter()
                        .position(|&k| k == dof)
                        .expect("every station's DOFs are kept")
                };
                (
                    r.matrices,
                    gravity,
                    r.transform,
                    r.interior_frequencies_rad_s,
                    Box::new(move |node| {
                        let s = Station::node(node);
                        Station::new(index(s.y), index(s.z))
                    }),
                )
            }
        };
        let rotor = GeneralRotor {
            matrices,
            rotating_damping: None,
            gravity: (self.gravity_m_per_s2 > 0.0).then_some(gravity),
            dampers: self
                .dampers
                .iter()
                .map(|d| GeneralDamper {
                    journal: at(d.node),
                    damper: d.damper.clone(),
                    fluid: d.fluid.clone(),
                    current: d.current.clone(),
                })
                .collect(),
            unbalances: self
                .unbalances
                .iter()
                .map(|u| RotorUnbalance {
                    at: at(u.node),
                    magnitude_kg_m: u.magnitude_kg_m,
                    phase_rad: u.phase_rad,
                })
                .collect(),
            outputs: self.outputs.iter().map(|&node| at(node)).collect(),
        };
        // Its equations once: a structure not held with the journals fixed is named now.
        super::Equations::new(&rotor, crate::film::FilmQuadrature::default())?;
        Ok(AssembledRotor {
            rotor,
            transform,
            interior_frequencies_rad_s: frequencies,
        })
    }
}
