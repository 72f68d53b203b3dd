//! Equations of motion of the Jeffcott rotor on two MR dampers (docs/theory/rotor.md §3, §5).
//!
//! State x = (y, z, ẏ, ż, y_D, z_D). The journal is massless, so its velocity
//! w = (ẏ_D, ż_D) is not a state: the two journal equations are solved for it
//! inside every right-hand side.
//!
//! Those equations read b_M w − 2F(w) = b, with b collecting the known terms.
//! −F is the gradient of a convex dissipation potential (the load per angle grows
//! with the squeeze rate), so the left side is the gradient of a strongly convex
//! function. Newton's direction is then a descent direction of that function and
//! an exact line search along it (the slope d·G is monotone in the step) makes
//! the solve globally convergent, even across the near-jump of the film force
//! between the locked core and the yielded film.

use crate::error::{MrsfdError, Result};
use crate::film::{Film, FilmForce, FilmQuadrature};
use crate::model::{FilmModel, Model};
use crate::step_control::StepControl;
use std::cell::Cell;

/// Inputs of the right-hand side that come from the schedules.
#[derive(Debug, Clone, Copy)]
pub struct Drive {
    /// ϑ + ψ: rotation angle plus unbalance phase.
    pub unbalance_angle: f64,
    pub speed: f64,
    pub acceleration: f64,
    pub current: f64,
}

/// Work counters (Cell: the right-hand side is called through `Fn` closures).
#[derive(Debug, Default)]
pub struct Counters {
    pub rhs: Cell<u64>,
    pub film: Cell<u64>,
    pub newton: Cell<u64>,
}

#[derive(Debug, Clone)]
pub struct Rotordynamics {
    mass: f64,
    shaft_stiffness: f64,
    cage_stiffness_both: f64,
    disc_damping: f64,
    material_damping: f64,
    eccentricity: f64,
    weight: f64,
    support: FilmModel,
    clearance: f64,
    film: Option<Film>,
    /// Where the journal Newton stops (`with_journal_tolerance`).
    journal_tolerance: JournalTolerance,
}

/// Bound on the relative error e_J of the film Jacobian that the journal stop relies on,
/// at the default quadrature (measured worst 1.6e-3 on run-up states, at small currents;
/// pinned in tests/dynamics.rs). Coarser quadratures have larger e_J.
const FILM_JACOBIAN_ERROR: f64 = 3e-3;
/// Largest relative step the journal Newton accepts as converged, whatever the integrator
/// tolerances: past ~1e-5 the quadratic term of Newton's error outgrows e_J |d| (measured:
/// at rtol 1e-4 the error was 3 rtol against the 0.1 rtol aimed at).
const JOURNAL_STEP_CAP: f64 = 1e-5;

/// The journal Newton stops when its step is below max(relative |w|, per_speed ω).
#[derive(Debug, Clone, Copy)]
pub(crate) struct JournalTolerance {
    pub(crate) relative: f64,
    /// m/s per rad/s.
    pub(crate) per_speed: f64,
}

impl JournalTolerance {
    pub(crate) fn matching(rtol: f64, atol_m: f64, clearance: f64) -> Self {
        let k = 0.1 / FILM_JACOBIAN_ERROR;
        JournalTolerance {
            relative: (k * rtol).min(JOURNAL_STEP_CAP),
            // c ω is the velocity scale.
            per_speed: (k * atol_m).min(JOURNAL_STEP_CAP * clearance),
        }
    }
}

/// Rotate by +90°: rot(a) = (−a_z, a_y).
#[inline]
fn rot(a: [f64; 2]) -> [f64; 2] {
    [-a[1], a[0]]
}

impl Rotordynamics {
    pub fn new(model: &Model, quadrature: FilmQuadrature) -> Result<Self> {
        model.validate()?;
        let r = &model.rotor;
        Ok(Rotordynamics {
            mass: r.disc_mass_kg,
            shaft_stiffness: r.shaft_stiffness_n_per_m,
            cage_stiffness_both: 2.0 * r.cage_spring_stiffness_n_per_m,
            disc_damping: r.external_damping_n_s_per_m,
            material_damping: model.material_damping(),
            eccentricity: r.unbalance_eccentricity_m,
            weight: r.disc_mass_kg * r.gravity_m_per_s2,
            support: model.damper.film_model,
            clearance: model.damper.clearance_m,
            film: Film::new(model, quadrature)?,
            journal_tolerance: {
                let d = StepControl::default();
                JournalTolerance::matching(d.rtol, d.atol_m, model.damper.clearance_m)
            },
        })
    }

    /// Solve the journal equations to a tenth of the integrator's tolerances (relative
    /// `rtol`, absolute `atol_m` on displacements, so `atol_m · ω` on velocities): the
    /// accepted w + d lies within e_J |d| of the root, e_J ≤ `FILM_JACOBIAN_ERROR` the
    /// relative error of the film Jacobian, while the step is small (`JOURNAL_STEP_CAP`).
    /// Against a fixed 1e-6 |w|: a quarter fewer film forces, R the same to 1e-4 μm.
    pub fn with_journal_tolerance(mut self, rtol: f64, atol_m: f64) -> Self {
        self.journal_tolerance = JournalTolerance::matching(rtol, atol_m, self.clearance);
        self
    }

    pub fn film(&self) -> Option<&Film> {
        self.film.as_ref()
    }

    /// Length scale of the problem (the damper clearance), for tolerances and norms.
    pub fn length_scale(&self) -> f64 {
        self.clearance
    }

    /// Typical size of each state component at speed ω: c for displacements, c ω for
    /// velocities (scales tolerances and norms).
    pub fn state_scale(&self, omega: f64) -> [f64; 6] {
        let (c, v) = (self.clearance, self.clearance * omega);
        [c, c, v, v, c, c]
    }

    pub fn is_rigid(&self) -> bool {
        self.support == FilmModel::Rigid
    }

    /// Static equilibrium: journal centred by the spring preload, disc sagging m g / k.
    pub fn static_state(&self) -> [f64; 6] {
        [0.0, -self.weight / self.shaft_stiffness, 0.0, 0.0, 0.0, 0.0]
    }

    /// Journal velocity w solving the journal equations (docs/theory/rotor.md §5), starting
    /// from `guess`.
    pub fn journal_velocity(
        &self,
        x: &[f64; 6],
        drive: &Drive,
        guess: [f64; 2],
        counters: &Counters,
    ) -> Result<[f64; 2]> {
        let (r, v, rd) = ([x[0], x[1]], [x[2], x[3]], [x[4], x[5]]);
        let bm = self.material_damping;
        let rel = rot([r[0] - rd[0], r[1] - rd[1]]);
        // b = b_M v − k (r_D − r) − 2 k_D r_D − ω b_M rot(r − r_D) + (0, m g).
        let mut b = [0.0; 2];
        for i in 0..2 {
            b[i] = bm * v[i]
                - self.shaft_stiffness * (rd[i] - r[i])
                - self.cage_stiffness_both * rd[i]
                - drive.speed * bm * rel[i];
        }
        b[1] += self.weight;

        let film = match (&self.film, self.support) {
            (_, FilmModel::Rigid) => return Ok([0.0, 0.0]),
            (None, _) => return Ok([b[0] / bm, b[1] / bm]),
            (Some(f), _) => f,
        };

        let eval = |w: [f64; 2]| -> Result<([f64; 2], FilmForce)> {
            counters.film.set(counters.film.get() + 1);
            let f = film.force(drive.current, rd, w)?;
            let g = [
                bm * w[0] - 2.0 * f.force[0] - b[0],
                bm * w[1] - 2.0 * f.force[1] - b[1],
            ];
            Ok((g, f))
        };

        let scale = b[0].abs().max(b[1].abs()) / bm;
        let mut w = guess;
        let (mut g, mut f) = eval(w)?;
        for iteration in 1..=60 {
            counters.newton.set(counters.newton.get() + 1);
            // Newton direction d = −J⁻¹ G with J = b_M I − 2 ∂F/∂w (symmetric positive definite).
            let j00 = bm - 2.0 * f.jacobian[0][0];
            let j01 = -2.0 * f.jacobian[0][1];
            let j11 = bm - 2.0 * f.jacobian[1][1];
            let det = j00 * j11 - j01 * j01;
            let d = [
                -(j11 * g[0] - j01 * g[1]) / det,
                -(j00 * g[1] - j01 * g[0]) / det,
            ];
            let size = d[0].abs().max(d[1].abs());
            let tol = (self.journal_tolerance.relative * w[0].abs().max(w[1].abs()))
                .max(self.journal_tolerance.per_speed * drive.speed.abs())
                + 1e-12 * scale
                + 1e-16;
            if size <= tol {
                return Ok([w[0] + d[0], w[1] + d[1]]);
            }
            let slope0 = d[0] * g[0] + d[1] * g[1];
            let trial = [w[0] + d[0], w[1] + d[1]];
            let (g1, f1) = eval(trial)?;
            let slope1 = d[0] * g1[0] + d[1] * g1[1];
            // Full step unless it overshoots the minimum along d by much: secant placement
            // of the minimum at s ≥ 0.9. (Measured, 1 A run-up: 83 % of the Newton steps
            // overshoot by ~1e-3 of the slope; refining those cost one film force each.)
            if slope1 <= 0.1 * (-slope0) || slope0 >= 0.0 {
                w = trial;
                g = g1;
                f = f1;
                continue;
            }
            // The potential's minimum along d lies in (0, 1): find where d·G = 0
            // (Illinois regula falsi; the slope is monotone in s).
            let (mut s_lo, mut p_lo, mut s_hi, mut p_hi) = (0.0, slope0, 1.0, slope1);
            let mut side = 0;
            let mut best = (trial, g1, f1);
            for _ in 0..40 {
                let s = (s_lo * p_hi - s_hi * p_lo) / (p_hi - p_lo);
                let ws = [w[0] + s * d[0], w[1] + s * d[1]];
                let (gs, fs) = eval(ws)?;
                let ps = d[0] * gs[0] + d[1] * gs[1];
                best = (ws, gs, fs);
                // Strong Wolfe curvature condition (c₂ = 0.5): enough for a descent step on
                // the convex potential; Newton does the rest (measured, 1 A run-up: 69.7k →
                // 60.7k film forces against stopping at 1e-3).
                if ps.abs() <= 0.5 * (-slope0) || (s_hi - s_lo) <= 1e-9 {
                    break;
                }
                if ps < 0.0 {
                    s_lo = s;
                    p_lo = ps;
                    if side == -1 {
                        p_hi *= 0.5;
                    }
                    side = -1;
                } else {
                    s_hi = s;
                    p_hi = ps;
                    if side == 1 {
                        p_lo *= 0.5;
                    }
                    side = 1;
                }
            }
            w = best.0;
            g = best.1;
            f = best.2;
            if iteration == 60 {
                break;
            }
        }
        Err(MrsfdError::JournalVelocity {
            time_s: f64::NAN,
            iterations: 60,
            residual: g[0].hypot(g[1]),
        })
    }

    /// ∂(dx/dt)/∂x, by the implicit function theorem on the journal equations:
    /// ∂w/∂x = −J⁻¹ ∂G/∂x with J = b_M I − 2 ∂F/∂w; ∂F/∂w and ∂F/∂r_D come with the
    /// film force (one evaluation; differencing ∂F/∂r_D cost two more, 6 % of a run).
    pub fn jacobian(
        &self,
        x: &[f64; 6],
        drive: &Drive,
        guess: [f64; 2],
        counters: &Counters,
    ) -> Result<[[f64; 6]; 6]> {
        let w = self.journal_velocity(x, drive, guess, counters)?;
        let (k, kd2, bm, om) = (
            self.shaft_stiffness,
            self.cage_stiffness_both,
            self.material_damping,
            drive.speed,
        );
        // R = [[0, −1], [1, 0]] (rot), I = identity.
        let rot_m = [[0.0, -1.0], [1.0, 0.0]];
        let eye = [[1.0, 0.0], [0.0, 1.0]];
        // ∂b/∂r, ∂b/∂v, ∂b/∂r_D of b = b_M v − k(r_D − r) − 2k_D r_D − ω b_M rot(r − r_D) + m g e_z.
        let mut db = [[[0.0; 2]; 2]; 3];
        for i in 0..2 {
            for j in 0..2 {
                db[0][i][j] = k * eye[i][j] - om * bm * rot_m[i][j];
                db[1][i][j] = bm * eye[i][j];
                db[2][i][j] = -(k + kd2) * eye[i][j] + om * bm * rot_m[i][j];
            }
        }
        // dw[block][i][j] = ∂w_i/∂(block_j).
        let mut dw = [[[0.0; 2]; 2]; 3];
        match (&self.film, self.support) {
            (_, FilmModel::Rigid) => {}
            (None, _) => {
                for (dwb, dbb) in dw.iter_mut().zip(db.iter()) {
                    for i in 0..2 {
                        for j in 0..2 {
                            dwb[i][j] = dbb[i][j] / bm;
                        }
                    }
                }
            }
            (Some(film), _) => {
                let rd = [x[4], x[5]];
                counters.film.set(counters.film.get() + 1);
                let f = film.force(drive.current, rd, w)?;
                let (fw, fr) = (f.jacobian, f.position_jacobian);
                let j00 = bm - 2.0 * fw[0][0];
                let j01 = -2.0 * fw[0][1];
                let j10 = -2.0 * fw[1][0];
                let j11 = bm - 2.0 * fw[1][1];
                let det = j00 * j11 - j01 * j10;
                let inv = [[j11 / det, -j01 / det], [-j10 / det, j00 / det]];
                // ∂G/∂x_block = −2 F_r δ(block = r_D) − ∂b/∂x_block; ∂w = −J⁻¹ ∂G.
                for (block, dwb) in dw.iter_mut().enumerate() {
                    let mut dg = [[0.0; 2]; 2];
                    for i in 0..2 {
                        for j in 0..2 {
                            dg[i][j] =
                                -db[block][i][j] - if block == 2 { 2.0 * fr[i][j] } else { 0.0 };
                        }
                    }
                    for i in 0..2 {
                        for j in 0..2 {
                            dwb[i][j] = -(inv[i][0] * dg[0][j] + inv[i][1] * dg[1][j]);
                        }
                    }
                }
            }
        }
        let m = self.mass;
        let cd = self.disc_damping + bm;
        let mut jac = [[0.0; 6]; 6];
        for i in 0..2 {
            jac[i][2 + i] = 1.0;
            for j in 0..2 {
                // a = [−(b_P + b_M) v + b_M w − k (r − r_D) + ω b_M rot(r − r_D) + unbalance]/m.
                jac[2 + i][j] = (bm * dw[0][i][j] - k * eye[i][j] + om * bm * rot_m[i][j]) / m;
                jac[2 + i][2 + j] = (bm * dw[1][i][j] - cd * eye[i][j]) / m;
                jac[2 + i][4 + j] = (bm * dw[2][i][j] + k * eye[i][j] - om * bm * rot_m[i][j]) / m;
                jac[4 + i][j] = dw[0][i][j];
                jac[4 + i][2 + j] = dw[1][i][j];
                jac[4 + i][4 + j] = dw[2][i][j];
            }
        }
        Ok(jac)
    }

    /// dx/dt and the journal velocity w for state x (docs/theory/rotor.md §3 disc equations).
    pub fn derivative(
        &self,
        x: &[f64; 6],
        drive: &Drive,
        guess: [f64; 2],
        counters: &Counters,
    ) -> Result<([f64; 6], [f64; 2])> {
        counters.rhs.set(counters.rhs.get() + 1);
        let w = self.journal_velocity(x, drive, guess, counters)?;
        let (r, v, rd) = ([x[0], x[1]], [x[2], x[3]], [x[4], x[5]]);
        let bm = self.material_damping;
        let rel = rot([r[0] - rd[0], r[1] - rd[1]]);
        let (sn, cs) = drive.unbalance_angle.sin_cos();
        let w2 = drive.speed * drive.speed;
        let unbalance = [
            self.mass * self.eccentricity * (w2 * cs + drive.acceleration * sn),
            self.mass * self.eccentricity * (w2 * sn - drive.acceleration * cs),
        ];
        let mut dx = [0.0; 6];
        for i in 0..2 {
            let force = -(self.disc_damping + bm) * v[i] + bm * w[i]
                - self.shaft_stiffness * (r[i] - rd[i])
                + drive.speed * bm * rel[i]
                + unbalance[i];
            dx[i] = v[i];
            dx[2 + i] = force / self.mass;
            dx[4 + i] = w[i];
        }
        dx[3] -= self.weight / self.mass;
        Ok((dx, w))
    }
}
