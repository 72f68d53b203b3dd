//! The general rotor's first-order equations (docs/theory/multi-dof.md §16.2, §16.6), their
//! analytic Jacobian (§16.3) and the static state with the cage-spring preload (§16.4).
//!
//! The state is x = (p, v_m): every position, and the velocities of the coordinates that carry
//! mass. A massless journal's velocity w is no state: its two equations are solved for it inside
//! every right-hand side (§16.6), as the Jeffcott core does (`dynamics.rs`). With no massless
//! journal, v_m = ṗ and the state is (p, ṗ).
//!
//! M_mm⁻¹ is applied once, when the equations are set up: the right-hand side is then a few
//! matrix–vector products plus one film force per damper (and the journal Newton per massless
//! journal).

use super::model::{GeneralRotor, RotorUnbalance, Station};
use crate::dynamics::{Counters, JournalTolerance};
use crate::error::{MrsfdError, Result};
use crate::film::{Film, FilmForce, FilmQuadrature};
use crate::schedule::Rotation;
use crate::step_control::StepControl;
use nalgebra::{DMatrix, DVector, DVectorView, Matrix2, Vector2};
use std::cell::RefCell;

/// Columns y and z of M_mm⁻¹: where a unit force at a station accelerates the rotor.
type Columns = (DVector<f64>, DVector<f64>);

/// One damper as the equations see it.
#[derive(Debug, Clone)]
pub(crate) struct DamperTerm {
    pub journal: Station,
    /// None: no film (the journal moves on its cage spring alone).
    pub film: Option<Film>,
    pub clearance: f64,
    /// Columns y and z of M_mm⁻¹ (where a unit film force on the journal accelerates); None
    /// when the journal is massless.
    minv: Option<Columns>,
}

/// A massless journal: its station and the dampers acting on it.
#[derive(Debug, Clone)]
struct MasslessJournal {
    station: Station,
    dampers: Vec<usize>,
}

/// The equations of one general rotor, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Equations {
    n: usize,
    /// The coordinates that carry mass, ascending: v_m[k] is the velocity of massive[k].
    massive: Vec<usize>,
    /// M_mm⁻¹ times the massive rows of K, C, G, H (n_m × n).
    pm_k: DMatrix<f64>,
    pm_c: DMatrix<f64>,
    pm_g: DMatrix<f64>,
    pm_h: Option<DMatrix<f64>>,
    /// M_mm⁻¹ (f_g + f_p)_m: weight and cage-spring preload.
    constant_m: DVector<f64>,
    /// The full K, C, G, H and f_g + f_p, whose journal rows the massless journals solve.
    k: DMatrix<f64>,
    c: DMatrix<f64>,
    g: DMatrix<f64>,
    h: Option<DMatrix<f64>>,
    constant: DVector<f64>,
    pub(crate) dampers: Vec<DamperTerm>,
    journals: Vec<MasslessJournal>,
    /// Each unbalance with its M_mm⁻¹ columns (None at a massless journal).
    unbalances: Vec<(RotorUnbalance, Option<Columns>)>,
    static_position: DVector<f64>,
    outputs: Vec<Station>,
    tolerance: JournalTolerance,
    /// The last journal velocities found: the next Newton starts there.
    guesses: RefCell<Vec<[f64; 2]>>,
}

impl Equations {
    /// Validate `rotor` and set its equations up (the static solve included).
    pub fn new(rotor: &GeneralRotor, quadrature: FilmQuadrature) -> Result<Self> {
        rotor.validate()?;
        let m = &rotor.matrices;
        let n = rotor.dof_count();
        let massless = rotor.massless_coordinates();
        let massive: Vec<usize> = (0..n).filter(|i| !massless.contains(i)).collect();
        let slot = |i: usize| massive.iter().position(|&k| k == i);
        let nm = massive.len();
        let minv = DMatrix::from_fn(nm, nm, |i, j| m.mass[(massive[i], massive[j])])
            .cholesky()
            .expect("validated: M_mm positive definite")
            .inverse();
        let rows = |a: &DMatrix<f64>| DMatrix::from_fn(nm, n, |i, j| a[(massive[i], j)]);
        let column = |i: usize| slot(i).map(|k| minv.column(k).into_owned());
        let gravity = rotor.gravity.clone().unwrap_or_else(|| DVector::zeros(n));
        let (static_position, preload) = static_state(rotor, &gravity)?;
        let constant = gravity + preload;
        let mut dampers = Vec::with_capacity(rotor.dampers.len());
        for d in &rotor.dampers {
            let j = d.journal;
            dampers.push(DamperTerm {
                journal: j,
                film: Film::new(&d.film_model(), quadrature)?,
                clearance: d.damper.clearance_m,
                minv: column(j.y).zip(column(j.z)),
            });
        }
        let journals = rotor
            .massless_journals()
            .into_iter()
            .map(|station| MasslessJournal {
                station,
                dampers: (0..rotor.dampers.len())
                    .filter(|&d| rotor.dampers[d].journal == station)
                    .collect(),
            })
            .collect::<Vec<_>>();
        let unbalances = rotor
            .unbalances
            .iter()
            .map(|u| (*u, column(u.at.y).zip(column(u.at.z))))
            .collect();
        let defaults = StepControl::default();
        let clearance = rotor
            .dampers
            .iter()
            .map(|d| d.damper.clearance_m)
            .fold(f64::INFINITY, f64::min);
        Ok(Equations {
            n,
            pm_k: &minv * rows(&m.stiffness),
            pm_c: &minv * rows(&m.damping),
            pm_g: &minv * rows(&m.gyroscopic),
            pm_h: rotor.rotating_damping.as_ref().map(|h| &minv * rows(h)),
            constant_m: &minv * DVector::from_fn(nm, |i, _| constant[massive[i]]),
            massive,
            k: m.stiffness.clone(),
            c: m.damping.clone(),
            g: m.gyroscopic.clone(),
            h: rotor.rotating_damping.clone(),
            constant,
            dampers,
            guesses: RefCell::new(vec![[0.0; 2]; journals.len()]),
            journals,
            unbalances,
            static_position,
            outputs: rotor.outputs.clone(),
            tolerance: JournalTolerance::matching(defaults.rtol, defaults.atol_m, clearance),
        })
    }

    /// Solve the massless journals to a tenth of the integrator's tolerances, as the Jeffcott
    /// core does (`Rotordynamics::with_journal_tolerance`).
    pub fn with_journal_tolerance(mut self, rtol: f64, atol_m: f64) -> Self {
        let clearance = self
            .dampers
            .iter()
            .map(|d| d.clearance)
            .fold(f64::INFINITY, f64::min);
        self.tolerance = JournalTolerance::matching(rtol, atol_m, clearance);
        self
    }

    /// n, the number of structural coordinates.
    pub fn dof_count(&self) -> usize {
        self.n
    }

    /// The length of the state (p, v_m): n plus the coordinates that carry mass.
    pub fn state_len(&self) -> usize {
        self.n + self.massive.len()
    }

    /// The static position (§16.4): every journal at its damper's centre.
    pub fn static_position(&self) -> &DVector<f64> {
        &self.static_position
    }

    /// The state at rest in position `p`.
    pub fn at_rest(&self, p: &DVector<f64>) -> Vec<f64> {
        p.iter()
            .copied()
            .chain(std::iter::repeat_n(0.0, self.massive.len()))
            .collect()
    }

    /// (y, z, ẏ, ż) of output `k` in the expanded state (p, ṗ) (`expand`).
    pub fn output(&self, k: usize, full: &[f64]) -> [f64; 4] {
        station_of(self.outputs[k], self.n, full)
    }

    pub fn output_count(&self) -> usize {
        self.outputs.len()
    }

    /// (y_D, z_D, ẏ_D, ż_D) of damper `d`'s journal in the expanded state (p, ṗ).
    pub fn journal(&self, d: usize, full: &[f64]) -> [f64; 4] {
        station_of(self.dampers[d].journal, self.n, full)
    }

    /// The velocity of every coordinate (the massless journals' solved for) at state x.
    fn velocities(
        &self,
        x: &[f64],
        rotation: Rotation,
        current: &impl Fn(usize) -> f64,
        counters: &Counters,
    ) -> Result<DVector<f64>> {
        let n = self.n;
        let mut v = DVector::zeros(n);
        for (k, &i) in self.massive.iter().enumerate() {
            v[i] = x[n + k];
        }
        let p = DVectorView::from_slice(&x[..n], n);
        for (j, journal) in self.journals.iter().enumerate() {
            let guess = self.guesses.borrow()[j];
            let w = self.journal_velocity(journal, &p, &v, rotation, current, guess, counters)?;
            self.guesses.borrow_mut()[j] = w;
            v[journal.station.y] = w[0];
            v[journal.station.z] = w[1];
        }
        Ok(v)
    }

    /// The state (p, ṗ) of length 2n from x = (p, v_m).
    pub fn expand(
        &self,
        x: &[f64],
        rotation: Rotation,
        current: impl Fn(usize) -> f64,
        counters: &Counters,
    ) -> Result<Vec<f64>> {
        let v = self.velocities(x, rotation, &current, counters)?;
        Ok(x[..self.n]
            .iter()
            .copied()
            .chain(v.iter().copied())
            .collect())
    }

    /// The generalized force on the rows of `s` that does not depend on its own velocity:
    /// b = f_g + f_p + f_u − (K + ωH) p − (C + ωG) v, with v zero at the massless journals.
    fn journal_load(
        &self,
        s: Station,
        p: &DVectorView<f64>,
        v: &DVector<f64>,
        rotation: Rotation,
    ) -> Vector2<f64> {
        let omega = rotation.speed;
        let mut b = Vector2::new(self.constant[s.y], self.constant[s.z]);
        for (r, row) in [s.y, s.z].into_iter().enumerate() {
            let mut f = 0.0;
            for i in 0..self.n {
                let mut stiffness = self.k[(row, i)];
                if let Some(h) = &self.h {
                    stiffness += omega * h[(row, i)];
                }
                f -= stiffness * p[i];
                if i != s.y && i != s.z {
                    f -= (self.c[(row, i)] + omega * self.g[(row, i)]) * v[i];
                }
            }
            b[r] += f;
        }
        for (u, minv) in &self.unbalances {
            if minv.is_none() && u.at == s {
                let f = unbalance_force(u, rotation);
                b[0] += f[0];
                b[1] += f[1];
            }
        }
        b
    }

    /// The journal's damping block (C + ωG)_JJ.
    fn journal_damping(&self, s: Station, omega: f64) -> Matrix2<f64> {
        let entry = |r: usize, c: usize| self.c[(r, c)] + omega * self.g[(r, c)];
        Matrix2::new(
            entry(s.y, s.y),
            entry(s.y, s.z),
            entry(s.z, s.y),
            entry(s.z, s.z),
        )
    }

    /// The films on a massless journal at velocity w: their summed force and velocity and
    /// position Jacobians.
    fn journal_films(
        &self,
        journal: &MasslessJournal,
        position: [f64; 2],
        w: [f64; 2],
        current: &impl Fn(usize) -> f64,
        counters: &Counters,
    ) -> Result<FilmForce> {
        let mut sum = FilmForce::ZERO;
        for &d in &journal.dampers {
            let Some(film) = &self.dampers[d].film else {
                continue;
            };
            counters.film.set(counters.film.get() + 1);
            let f = film.force(current(d), position, w)?;
            for i in 0..2 {
                sum.force[i] += f.force[i];
                for j in 0..2 {
                    sum.jacobian[i][j] += f.jacobian[i][j];
                    sum.position_jacobian[i][j] += f.position_jacobian[i][j];
                }
            }
        }
        Ok(sum)
    }

    /// w solving (C + ωG)_JJ w − Σ F(w) = b (§16.6): Newton with a backtracking line search
    /// on |residual|, stopped as the Jeffcott journal is (`JournalTolerance`).
    #[allow(clippy::too_many_arguments)]
    fn journal_velocity(
        &self,
        journal: &MasslessJournal,
        p: &DVectorView<f64>,
        v: &DVector<f64>,
        rotation: Rotation,
        current: &impl Fn(usize) -> f64,
        guess: [f64; 2],
        counters: &Counters,
    ) -> Result<[f64; 2]> {
        let s = journal.station;
        let a = self.journal_damping(s, rotation.speed);
        let b = self.journal_load(s, p, v, rotation);
        let position = [p[s.y], p[s.z]];
        let residual = |w: [f64; 2]| -> Result<(Vector2<f64>, FilmForce)> {
            let f = self.journal_films(journal, position, w, current, counters)?;
            let r = a * Vector2::new(w[0], w[1]) - Vector2::new(f.force[0], f.force[1]) - b;
            Ok((r, f))
        };
        let mut w = guess;
        let (mut r, mut f) = residual(w)?;
        let mut iterations = 0;
        for _ in 0..60 {
            iterations += 1;
            counters.newton.set(counters.newton.get() + 1);
            let jac = a - Matrix2::new(
                f.jacobian[0][0],
                f.jacobian[0][1],
                f.jacobian[1][0],
                f.jacobian[1][1],
            );
            let Some(inverse) = jac.try_inverse() else {
                break;
            };
            let d = -(inverse * r);
            // The velocity scale |b| / |J| of the whole Jacobian (films included): with A
            // alone (zero when only the films damp the journal) the floor was infinite.
            let scale = b.amax() / jac.amax().max(f64::MIN_POSITIVE);
            let tol = (self.tolerance.relative * w[0].abs().max(w[1].abs()))
                .max(self.tolerance.per_speed * rotation.speed.abs())
                + 1e-12 * scale
                + 1e-16;
            if d.amax() <= tol {
                return Ok([w[0] + d[0], w[1] + d[1]]);
            }
            // Backtrack until |r| falls (Armijo on ½|r|², whose slope along d is −|r|²).
            let mut step = 1.0;
            loop {
                let trial = [w[0] + step * d[0], w[1] + step * d[1]];
                let (rt, ft) = residual(trial)?;
                if rt.norm() <= (1.0 - 1e-4 * step) * r.norm() || step < 1e-6 {
                    (w, r, f) = (trial, rt, ft);
                    break;
                }
                step *= 0.5;
            }
        }
        Err(MrsfdError::JournalVelocity {
            time_s: f64::NAN,
            iterations,
            residual: r.norm(),
        })
    }

    /// dx/dt (§16.2, §16.6) into `out`, under the rotation (ϑ, ω, ω̇) and with `current(d)`
    /// damper d's coil current.
    pub fn derivative(
        &self,
        x: &[f64],
        rotation: Rotation,
        current: impl Fn(usize) -> f64,
        out: &mut [f64],
        counters: &Counters,
    ) -> Result<()> {
        counters.rhs.set(counters.rhs.get() + 1);
        let n = self.n;
        let v = self.velocities(x, rotation, &current, counters)?;
        let p = DVectorView::from_slice(&x[..n], n);
        out[..n].copy_from_slice(v.as_slice());
        let mut a = DVector::zeros(self.massive.len());
        a.copy_from(&self.constant_m);
        a.gemv(-1.0, &self.pm_k, &p, 1.0);
        a.gemv(-1.0, &self.pm_c, &v, 1.0);
        a.gemv(-rotation.speed, &self.pm_g, &v, 1.0);
        if let Some(h) = &self.pm_h {
            a.gemv(-rotation.speed, h, &p, 1.0);
        }
        for (u, minv) in &self.unbalances {
            if let Some((my, mz)) = minv {
                let f = unbalance_force(u, rotation);
                a.axpy(f[0], my, 1.0);
                a.axpy(f[1], mz, 1.0);
            }
        }
        for (d, term) in self.dampers.iter().enumerate() {
            let (Some(film), Some((my, mz))) = (&term.film, &term.minv) else {
                continue;
            };
            let j = term.journal;
            counters.film.set(counters.film.get() + 1);
            let f = film.force(current(d), [p[j.y], p[j.z]], [v[j.y], v[j.z]])?;
            a.axpy(f.force[0], my, 1.0);
            a.axpy(f.force[1], mz, 1.0);
        }
        out[n..].copy_from_slice(a.as_slice());
        Ok(())
    }

    /// ∂(dx/dt)/∂x (§16.3, §16.6): the linear part, the films' position and velocity
    /// Jacobians at the massive journals, and, through the implicit function theorem, how
    /// each massless journal's velocity follows the state.
    pub fn jacobian(
        &self,
        x: &[f64],
        rotation: Rotation,
        current: impl Fn(usize) -> f64,
        counters: &Counters,
    ) -> Result<DMatrix<f64>> {
        let n = self.n;
        let nm = self.massive.len();
        let omega = rotation.speed;
        let v = self.velocities(x, rotation, &current, counters)?;
        let p = DVectorView::from_slice(&x[..n], n);
        // ∂(M_mm⁻¹ f_m)/∂p and /∂v (v every velocity), films at the massive journals included.
        let mut bp = -&self.pm_k;
        if let Some(h) = &self.pm_h {
            bp -= h * omega;
        }
        let mut bv = -&self.pm_c - &self.pm_g * omega;
        for (d, term) in self.dampers.iter().enumerate() {
            let (Some(film), Some((my, mz))) = (&term.film, &term.minv) else {
                continue;
            };
            let j = term.journal;
            counters.film.set(counters.film.get() + 1);
            let f = film.force(current(d), [p[j.y], p[j.z]], [v[j.y], v[j.z]])?;
            for (c, col) in [j.y, j.z].into_iter().enumerate() {
                for r in 0..nm {
                    bp[(r, col)] +=
                        my[r] * f.position_jacobian[0][c] + mz[r] * f.position_jacobian[1][c];
                    bv[(r, col)] += my[r] * f.jacobian[0][c] + mz[r] * f.jacobian[1][c];
                }
            }
        }
        // dv/dp (n × n) and dv/dv_m (n × n_m): the identity on the massive coordinates, the
        // implicit function theorem on the massless journals: ∂w = −J⁻¹ ∂r, J = A − F_w.
        let mut dv_dp = DMatrix::zeros(n, n);
        let mut dv_dvm = DMatrix::zeros(n, nm);
        for (k, &i) in self.massive.iter().enumerate() {
            dv_dvm[(i, k)] = 1.0;
        }
        for journal in &self.journals {
            let s = journal.station;
            let w = [v[s.y], v[s.z]];
            let f = self.journal_films(journal, [p[s.y], p[s.z]], w, &current, counters)?;
            let jac = self.journal_damping(s, omega)
                - Matrix2::new(
                    f.jacobian[0][0],
                    f.jacobian[0][1],
                    f.jacobian[1][0],
                    f.jacobian[1][1],
                );
            let inverse = jac.try_inverse().ok_or(MrsfdError::JournalVelocity {
                time_s: f64::NAN,
                iterations: 0,
                residual: f64::NAN,
            })?;
            // ∂r/∂p = (K + ωH)_J − F_p at the journal; ∂r/∂v_i = (C + ωG)_J,i off the journal.
            for col in 0..n {
                let mut dr = Vector2::zeros();
                for (r, row) in [s.y, s.z].into_iter().enumerate() {
                    dr[r] =
                        self.k[(row, col)] + self.h.as_ref().map_or(0.0, |h| omega * h[(row, col)]);
                }
                if col == s.y || col == s.z {
                    let c = usize::from(col == s.z);
                    dr[0] -= f.position_jacobian[0][c];
                    dr[1] -= f.position_jacobian[1][c];
                }
                let dw = -(inverse * dr);
                dv_dp[(s.y, col)] = dw[0];
                dv_dp[(s.z, col)] = dw[1];
            }
            for (k, &col) in self.massive.iter().enumerate() {
                let dr = Vector2::new(
                    self.c[(s.y, col)] + omega * self.g[(s.y, col)],
                    self.c[(s.z, col)] + omega * self.g[(s.z, col)],
                );
                let dw = -(inverse * dr);
                dv_dvm[(s.y, k)] = dw[0];
                dv_dvm[(s.z, k)] = dw[1];
            }
        }
        let mut jac = DMatrix::zeros(n + nm, n + nm);
        jac.view_mut((0, 0), (n, n)).copy_from(&dv_dp);
        jac.view_mut((0, n), (n, nm)).copy_from(&dv_dvm);
        if self.journals.is_empty() {
            // v = v_m: no chain through the journals.
            jac.view_mut((n, 0), (nm, n)).copy_from(&bp);
            jac.view_mut((n, n), (nm, nm)).copy_from(&bv);
        } else {
            jac.view_mut((n, 0), (nm, n))
                .copy_from(&(&bp + &bv * &dv_dp));
            jac.view_mut((n, n), (nm, nm)).copy_from(&(&bv * &dv_dvm));
        }
        Ok(jac)
    }
}

fn station_of(s: Station, n: usize, full: &[f64]) -> [f64; 4] {
    [full[s.y], full[s.z], full[n + s.y], full[n + s.z]]
}

/// U(ω² C + ω̇ S, ω² S − ω̇ C), C = cos(ϑ + φ), S = sin(ϑ + φ) (multi-dof.md §7).
fn unbalance_force(u: &RotorUnbalance, rotation: Rotation) -> [f64; 2] {
    let (s, c) = (rotation.angle + u.phase_rad).sin_cos();
    let w2 = rotation.speed * rotation.speed;
    [
        u.magnitude_kg_m * (w2 * c + rotation.acceleration * s),
        u.magnitude_kg_m * (w2 * s - rotation.acceleration * c),
    ]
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
        // Singular to rounding counts as singular: a reduced model keeps a rigid-body motion
        // of the structure only as a near-zero singular value, not an exact one.
        let sv = k_oo.singular_values();
        let held = sv.min() > 1e-10 * sv.max();
        let p_o = held
            .then(|| k_oo.lu().solve(&f_o))
            .flatten()
            .ok_or_else(|| {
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
