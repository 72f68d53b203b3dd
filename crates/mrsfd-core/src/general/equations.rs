//! The general rotor's first-order equations, x = (p, ṗ) (docs/theory/multi-dof.md §16.2),
//! their analytic Jacobian (§16.3) and the static state with the cage-spring preload (§16.4).
//!
//! M⁻¹ is applied once, when the equations are set up: the right-hand side is then a few
//! matrix–vector products plus one film force per damper.

use super::model::{GeneralRotor, RotorUnbalance, Station};
use crate::dynamics::Counters;
use crate::error::{MrsfdError, Result};
use crate::film::{Film, FilmQuadrature};
use crate::schedule::Rotation;
use nalgebra::{DMatrix, DVector, DVectorView, DVectorViewMut};

/// One damper as the equations see it.
#[derive(Debug, Clone)]
pub(crate) struct DamperTerm {
    pub journal: Station,
    /// None: no film (the journal moves on its cage spring alone).
    pub film: Option<Film>,
    pub clearance: f64,
    /// Columns y and z of M⁻¹: where a unit film force on the journal accelerates.
    minv_y: DVector<f64>,
    minv_z: DVector<f64>,
}

/// The equations of one general rotor, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Equations {
    n: usize,
    minv_k: DMatrix<f64>,
    minv_c: DMatrix<f64>,
    minv_g: DMatrix<f64>,
    minv_h: Option<DMatrix<f64>>,
    /// M⁻¹ (f_g + f_p): weight and cage-spring preload.
    constant: DVector<f64>,
    pub(crate) dampers: Vec<DamperTerm>,
    unbalances: Vec<(RotorUnbalance, DVector<f64>, DVector<f64>)>,
    static_position: DVector<f64>,
    outputs: Vec<Station>,
}

impl Equations {
    /// Validate `rotor` and set its equations up (the static solve included).
    pub fn new(rotor: &GeneralRotor, quadrature: FilmQuadrature) -> Result<Self> {
        rotor.validate()?;
        let m = &rotor.matrices;
        let n = rotor.dof_count();
        let minv = m
            .mass
            .clone()
            .cholesky()
            .expect("validated: M positive definite")
            .inverse();
        let gravity = rotor.gravity.clone().unwrap_or_else(|| DVector::zeros(n));
        let (static_position, preload) = static_state(rotor, &gravity)?;
        let mut dampers = Vec::with_capacity(rotor.dampers.len());
        for d in &rotor.dampers {
            dampers.push(DamperTerm {
                journal: d.journal,
                film: Film::new(&d.film_model(), quadrature)?,
                clearance: d.damper.clearance_m,
                minv_y: minv.column(d.journal.y).into_owned(),
                minv_z: minv.column(d.journal.z).into_owned(),
            });
        }
        let unbalances = rotor
            .unbalances
            .iter()
            .map(|u| {
                (
                    *u,
                    minv.column(u.at.y).into_owned(),
                    minv.column(u.at.z).into_owned(),
                )
            })
            .collect();
        Ok(Equations {
            n,
            minv_k: &minv * &m.stiffness,
            minv_c: &minv * &m.damping,
            minv_g: &minv * &m.gyroscopic,
            minv_h: rotor.rotating_damping.as_ref().map(|h| &minv * h),
            constant: &minv * (gravity + preload),
            dampers,
            unbalances,
            static_position,
            outputs: rotor.outputs.clone(),
        })
    }

    /// n, the number of structural coordinates (the state has 2n).
    pub fn dof_count(&self) -> usize {
        self.n
    }

    /// The static position (§16.4): every journal at its damper's centre.
    pub fn static_position(&self) -> &DVector<f64> {
        &self.static_position
    }

    /// (y, z, ẏ, ż) of output `k` in state x.
    pub fn output(&self, k: usize, x: &[f64]) -> [f64; 4] {
        let s = self.outputs[k];
        [x[s.y], x[s.z], x[self.n + s.y], x[self.n + s.z]]
    }

    pub fn output_count(&self) -> usize {
        self.outputs.len()
    }

    /// (y_D, z_D, ẏ_D, ż_D) of damper `d`'s journal in state x.
    pub fn journal(&self, d: usize, x: &[f64]) -> [f64; 4] {
        let s = self.dampers[d].journal;
        [x[s.y], x[s.z], x[self.n + s.y], x[self.n + s.z]]
    }

    /// dx/dt (§16.2) into `out`, under the rotation (ϑ, ω, ω̇) and with `current(d)` damper
    /// d's coil current.
    pub fn derivative(
        &self,
        x: &[f64],
        rotation: Rotation,
        current: impl Fn(usize) -> f64,
        out: &mut [f64],
        counters: &Counters,
    ) -> Result<()> {
        counters.rhs.set(counters.rhs.get() + 1);
        let Rotation {
            angle,
            speed,
            acceleration,
        } = rotation;
        let n = self.n;
        let p = DVectorView::from_slice(&x[..n], n);
        let v = DVectorView::from_slice(&x[n..], n);
        out[..n].copy_from_slice(&x[n..]);
        let mut a = DVectorViewMut::from_slice(&mut out[n..], n);
        a.copy_from(&self.constant);
        a.gemv(-1.0, &self.minv_k, &p, 1.0);
        a.gemv(-1.0, &self.minv_c, &v, 1.0);
        a.gemv(-speed, &self.minv_g, &v, 1.0);
        if let Some(h) = &self.minv_h {
            a.gemv(-speed, h, &p, 1.0);
        }
        let w2 = speed * speed;
        for (u, my, mz) in &self.unbalances {
            let (s, c) = (angle + u.phase_rad).sin_cos();
            let fy = u.magnitude_kg_m * (w2 * c + acceleration * s);
            let fz = u.magnitude_kg_m * (w2 * s - acceleration * c);
            a.axpy(fy, my, 1.0);
            a.axpy(fz, mz, 1.0);
        }
        for (d, term) in self.dampers.iter().enumerate() {
            let Some(film) = &term.film else { continue };
            let j = term.journal;
            counters.film.set(counters.film.get() + 1);
            let f = film.force(current(d), [x[j.y], x[j.z]], [x[n + j.y], x[n + j.z]])?;
            a.axpy(f.force[0], &term.minv_y, 1.0);
            a.axpy(f.force[1], &term.minv_z, 1.0);
        }
        Ok(())
    }

    /// ∂(dx/dt)/∂x (§16.3), 2n × 2n: the linear part and, at each journal, the film's
    /// position and velocity Jacobians.
    pub fn jacobian(
        &self,
        x: &[f64],
        speed: f64,
        current: impl Fn(usize) -> f64,
        counters: &Counters,
    ) -> Result<DMatrix<f64>> {
        let n = self.n;
        let mut jac = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            jac[(i, n + i)] = 1.0;
        }
        {
            let mut dp = jac.view_mut((n, 0), (n, n));
            dp -= &self.minv_k;
            if let Some(h) = &self.minv_h {
                dp -= h * speed;
            }
        }
        {
            let mut dv = jac.view_mut((n, n), (n, n));
            dv -= &self.minv_c;
            dv -= &self.minv_g * speed;
        }
        for (d, term) in self.dampers.iter().enumerate() {
            let Some(film) = &term.film else { continue };
            let j = term.journal;
            counters.film.set(counters.film.get() + 1);
            let f = film.force(current(d), [x[j.y], x[j.z]], [x[n + j.y], x[n + j.z]])?;
            let cols = [j.y, j.z];
            for (c, &col) in cols.iter().enumerate() {
                for r in 0..n {
                    let (my, mz) = (term.minv_y[r], term.minv_z[r]);
                    jac[(n + r, col)] +=
                        my * f.position_jacobian[0][c] + mz * f.position_jacobian[1][c];
                    jac[(n + r, n + col)] += my * f.jacobian[0][c] + mz * f.jacobian[1][c];
                }
            }
        }
        Ok(jac)
    }
}

/// The static position and the cage-spring preload (§16.4): with every journal held at its
/// damper's centre, the rest of the structure settles under its weight,
/// K_OO p_O = f_O; the preload is the force the springs must add at the journals to hold
/// them there, f_p,J = K_JO p_O − f_J.
fn static_state(
    rotor: &GeneralRotor,
    gravity: &DVector<f64>,
) -> Result<(DVector<f64>, DVector<f64>)> {
    let n = rotor.dof_count();
    let k = &rotor.matrices.stiffness;
    let mut journal = vec![false; n];
    for d in &rotor.dampers {
        journal[d.journal.y] = true;
        journal[d.journal.z] = true;
    }
    let others: Vec<usize> = (0..n).filter(|&i| !journal[i]).collect();
    let mut position = DVector::zeros(n);
    if !others.is_empty() {
        let k_oo = DMatrix::from_fn(others.len(), others.len(), |i, j| k[(others[i], others[j])]);
        let f_o = DVector::from_fn(others.len(), |i, _| gravity[others[i]]);
        let p_o = k_oo.lu().solve(&f_o).ok_or_else(|| {
            MrsfdError::invalid(
                "matrices.stiffness",
                "singular with the journals held",
                "a structure held against every rigid-body motion when its damper journals \
                 are fixed (K regular on the other coordinates)",
            )
        })?;
        for (i, &o) in others.iter().enumerate() {
            position[o] = p_o[i];
        }
    }
    let mut preload = k * &position - gravity;
    for (i, is_journal) in journal.iter().enumerate() {
        if !is_journal {
            preload[i] = 0.0;
        }
    }
    Ok((position, preload))
}
