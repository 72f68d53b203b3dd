//! The general rotor's data (docs/theory/multi-dof.md §16.1): the linear structure, where
//! its dampers, unbalances and outputs are, and gravity. Checked by `validate`, once, before
//! a run computes anything.

use crate::error::{finite, within, MrsfdError, Result};
use crate::model::{Damper, FilmModel, Model, MrFluid};
use crate::rotor::Matrices;
use crate::schedule::CurrentSchedule;
use nalgebra::{Cholesky, DMatrix, DVector};

/// A translation pair of the structure: the coordinate indices of its y and of its z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Station {
    pub y: usize,
    pub z: usize,
}

impl Station {
    pub fn new(y: usize, z: usize) -> Self {
        Station { y, z }
    }

    /// (y, z) of node `node` in the FE order (y, z, θ_y, θ_z) per node (multi-dof.md §1).
    pub fn node(node: usize) -> Self {
        Station {
            y: crate::rotor::DOF_PER_NODE * node,
            z: crate::rotor::DOF_PER_NODE * node + 1,
        }
    }

    fn validate(&self, field: &str, n: usize) -> Result<()> {
        for (name, i) in [("y", self.y), ("z", self.z)] {
            if i >= n {
                return Err(MrsfdError::invalid(
                    &format!("{field}.{name}"),
                    i,
                    &format!("a coordinate index 0..={} (the structure has {n})", n - 1),
                ));
            }
        }
        if self.y == self.z {
            return Err(MrsfdError::invalid(
                &format!("{field}.z"),
                self.z,
                "a coordinate other than its y",
            ));
        }
        Ok(())
    }
}

/// One squeeze film damper between a journal of the structure and the housing. Its cage
/// spring is not here: it is a linear bearing at the journal, part of K.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralDamper {
    pub journal: Station,
    pub damper: Damper,
    pub fluid: MrFluid,
    /// This damper's coil current; None: the run's shared schedule.
    pub current: Option<CurrentSchedule>,
}

impl GeneralDamper {
    /// The core's one-damper `Model` for `Film::new`; its rotor part is unused.
    pub(crate) fn film_model(&self) -> Model {
        Model {
            rotor: Model::article().rotor,
            damper: self.damper.clone(),
            fluid: self.fluid.clone(),
        }
    }
}

/// A mass unbalance U = m e (kg m) loading `at` with U(ω² C + ω̇ S, ω² S − ω̇ C),
/// C = cos(ϑ + φ), S = sin(ϑ + φ) (multi-dof.md §7, rotor.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorUnbalance {
    pub at: Station,
    pub magnitude_kg_m: f64,
    /// φ.
    pub phase_rad: f64,
}

/// M p̈ + (C + ω G) ṗ + (K + ω H) p = f_u(t) + f_g + f_p + Σ_d E_d F_d (§16.2).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralRotor {
    /// M (symmetric; positive definite but on the massless journals, whose rows and columns
    /// are zero), C, K (cage springs included), G.
    pub matrices: Matrices,
    /// H: the circulatory stiffness per unit speed of rotating (internal) damping, the
    /// ω b_M J terms of the Jeffcott rotor (rotor.md §3); None: zero.
    pub rotating_damping: Option<DMatrix<f64>>,
    /// f_g, the constant weight on each coordinate; None: no gravity.
    pub gravity: Option<DVector<f64>>,
    pub dampers: Vec<GeneralDamper>,
    pub unbalances: Vec<RotorUnbalance>,
    /// Where displacements are read; R is taken at `RunUpOptions::output` of these.
    pub outputs: Vec<Station>,
}

impl GeneralRotor {
    pub fn dof_count(&self) -> usize {
        self.matrices.mass.nrows()
    }

    /// The coordinates whose rows and columns of M are zero (massless journals, §16.6).
    pub fn massless_coordinates(&self) -> Vec<usize> {
        let m = &self.matrices.mass;
        (0..m.nrows())
            .filter(|&i| (0..m.ncols()).all(|j| m[(i, j)] == 0.0 && m[(j, i)] == 0.0))
            .collect()
    }

    /// The distinct massless journal stations, in the order of their first damper.
    pub fn massless_journals(&self) -> Vec<Station> {
        let massless = self.massless_coordinates();
        let mut out: Vec<Station> = Vec::new();
        for d in &self.dampers {
            if massless.contains(&d.journal.y) && !out.contains(&d.journal) {
                out.push(d.journal);
            }
        }
        out
    }

    /// Check every item; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let m = &self.matrices;
        let n = m.mass.nrows();
        if n == 0 || m.mass.ncols() != n {
            return Err(MrsfdError::invalid(
                "matrices.mass",
                format!("{}×{}", n, m.mass.ncols()),
                "a square n×n matrix, n ≥ 1",
            ));
        }
        let mut all = vec![
            ("matrices.mass", &m.mass),
            ("matrices.stiffness", &m.stiffness),
            ("matrices.damping", &m.damping),
            ("matrices.gyroscopic", &m.gyroscopic),
        ];
        if let Some(h) = &self.rotating_damping {
            all.push(("rotating_damping", h));
        }
        for (name, a) in all {
            if a.shape() != (n, n) {
                return Err(MrsfdError::invalid(
                    name,
                    format!("{}×{}", a.nrows(), a.ncols()),
                    &format!("{n}×{n}, the size of the mass matrix"),
                ));
            }
            for i in 0..n {
                for j in 0..n {
                    finite(&format!("{name}[{i}][{j}]"), a[(i, j)])?;
                }
            }
        }
        let scale = m.mass.amax();
        for i in 0..n {
            for j in 0..i {
                if (m.mass[(i, j)] - m.mass[(j, i)]).abs() > 1e-9 * scale {
                    return Err(MrsfdError::invalid(
                        &format!("matrices.mass[{i}][{j}]"),
                        m.mass[(i, j)],
                        &format!("equal to matrices.mass[{j}][{i}] = {}", m.mass[(j, i)]),
                    ));
                }
            }
        }
        let massless = self.massless_coordinates();
        for (i, d) in self.dampers.iter().enumerate() {
            let (y, z) = (
                massless.contains(&d.journal.y),
                massless.contains(&d.journal.z),
            );
            if d.journal.y < n && d.journal.z < n && y != z {
                return Err(MrsfdError::invalid(
                    &format!("dampers[{i}].journal"),
                    format!("y {} mass, z {}", has(!y), has(!z)),
                    "a journal whose y and z both carry mass or are both massless",
                ));
            }
        }
        for &i in &massless {
            let at_journal = self
                .dampers
                .iter()
                .any(|d| d.journal.y == i || d.journal.z == i);
            if !at_journal {
                return Err(MrsfdError::invalid(
                    &format!("matrices.mass[{i}][{i}]"),
                    0.0,
                    "a positive mass: only a damper's journal may be massless (its velocity \
                     then follows from its equations, multi-dof.md §16.6)",
                ));
            }
        }
        let massive: Vec<usize> = (0..n).filter(|i| !massless.contains(i)).collect();
        let m_mm = DMatrix::from_fn(massive.len(), massive.len(), |i, j| {
            m.mass[(massive[i], massive[j])]
        });
        if massive.is_empty() || Cholesky::new(m_mm).is_none() {
            return Err(MrsfdError::invalid(
                "matrices.mass",
                "not positive definite",
                "a symmetric mass matrix, positive definite on every coordinate but the \
                 massless journals (whose rows and columns are zero)",
            ));
        }
        // Massless journals are disjoint stations (two dampers on one journal share it).
        let journals = self.massless_journals();
        for (a, ja) in journals.iter().enumerate() {
            for jb in &journals[a + 1..] {
                if [ja.y, ja.z].iter().any(|i| [jb.y, jb.z].contains(i)) {
                    return Err(MrsfdError::invalid(
                        "dampers",
                        format!(
                            "massless journals ({}, {}) and ({}, {})",
                            ja.y, ja.z, jb.y, jb.z
                        ),
                        "massless journal stations that are identical or share no coordinate",
                    ));
                }
            }
            // Its velocity must follow from its equations: a film, or damping of its own.
            let has_film = self
                .dampers
                .iter()
                .any(|d| d.journal == *ja && d.damper.film_model != FilmModel::NoFilm);
            let c = &m.damping;
            let det = c[(ja.y, ja.y)] * c[(ja.z, ja.z)] - c[(ja.y, ja.z)] * c[(ja.z, ja.y)];
            if !has_film && det.abs() <= 1e-12 * c.amax().powi(2) {
                return Err(MrsfdError::invalid(
                    &format!("matrices.damping[{}][{}]", ja.y, ja.y),
                    c[(ja.y, ja.y)],
                    "a regular damping block at a massless journal with no film (its velocity \
                     follows from its equations only through damping)",
                ));
            }
        }
        // Two massless journals coupled through their velocities would need one joint solve.
        for (a, ja) in journals.iter().enumerate() {
            for jb in &journals[a + 1..] {
                for (name, mat) in [("damping", &m.damping), ("gyroscopic", &m.gyroscopic)] {
                    for r in [ja.y, ja.z] {
                        for c in [jb.y, jb.z] {
                            if mat[(r, c)] != 0.0 || mat[(c, r)] != 0.0 {
                                return Err(MrsfdError::invalid(
                                    &format!("matrices.{name}[{r}][{c}]"),
                                    mat[(r, c)],
                                    "0: two massless journals may not be coupled through \
                                     their velocities",
                                ));
                            }
                        }
                    }
                }
            }
        }
        if let Some(g) = &self.gravity {
            if g.len() != n {
                return Err(MrsfdError::invalid(
                    "gravity",
                    format!("length {}", g.len()),
                    &format!("a vector of length {n}"),
                ));
            }
            for (i, v) in g.iter().enumerate() {
                finite(&format!("gravity[{i}]"), *v)?;
            }
        }
        for (i, d) in self.dampers.iter().enumerate() {
            let field = format!("dampers[{i}]");
            d.journal.validate(&format!("{field}.journal"), n)?;
            d.film_model().validate().map_err(|e| e.prefixed(&field))?;
            match d.damper.film_model {
                FilmModel::Bingham => {
                    return Err(MrsfdError::invalid(
                        &format!("{field}.damper.film_model"),
                        "bingham",
                        "\"biviscous\", \"newtonian\" or \"none\": the Bingham film force is \
                         set-valued when the journal is at rest",
                    ))
                }
                FilmModel::Rigid => {
                    return Err(MrsfdError::invalid(
                        &format!("{field}.damper.film_model"),
                        "rigid",
                        "\"biviscous\", \"newtonian\" or \"none\": a locked damper is a stiff \
                         bearing in K here",
                    ))
                }
                _ => {}
            }
            if let Some(c) = &d.current {
                c.validate().map_err(|e| e.prefixed(&field))?;
            }
        }
        for (i, u) in self.unbalances.iter().enumerate() {
            let field = format!("unbalances[{i}]");
            u.at.validate(&format!("{field}.at"), n)?;
            // Loads on massive coordinates accelerate them; on a massless journal they enter
            // its equations, as a whole station.
            let (y, z) = (massless.contains(&u.at.y), massless.contains(&u.at.z));
            if (y || z) && !journals.contains(&u.at) {
                return Err(MrsfdError::invalid(
                    &format!("{field}.at"),
                    format!("({}, {})", u.at.y, u.at.z),
                    "a station whose coordinates both carry mass, or a massless journal's own \
                     station (y, z)",
                ));
            }
            within(
                &format!("{field}.magnitude_kg_m"),
                u.magnitude_kg_m,
                0.0,
                1e3,
                "kg m",
            )?;
            within(&format!("{field}.phase_rad"), u.phase_rad, -1e3, 1e3, "rad")?;
        }
        if self.outputs.is_empty() {
            return Err(MrsfdError::invalid(
                "outputs",
                "[]",
                "at least one station to read the response at",
            ));
        }
        for (i, o) in self.outputs.iter().enumerate() {
            o.validate(&format!("outputs[{i}]"), n)?;
        }
        Ok(())
    }
}

fn has(mass: bool) -> &'static str {
    if mass {
        "has"
    } else {
        "has no"
    }
}
