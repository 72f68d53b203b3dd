//! Natural frequencies at standstill and the complex modes at a speed
//! (docs/theory/multi-dof.md §9–§10).

use super::assembly::{well_pivoted, Matrices, DOF_PER_NODE};
use crate::error::{MrsfdError, Result};
use nalgebra::{Cholesky, Complex, DMatrix, DVector, Schur, SymmetricEigen};

type C64 = Complex<f64>;

/// The undamped modes at standstill: K φ = ω² M φ (§9).
#[derive(Debug, Clone, PartialEq)]
pub struct UndampedModes {
    /// ω, ascending, rad/s; rigid-body modes of a free rotor come out as (about) 0.
    pub frequencies_rad_s: Vec<f64>,
    /// φ, one column per frequency, normalised to φᵀ M φ = 1.
    pub shapes: DMatrix<f64>,
}

/// Which way a mode's orbit turns relative to the spin (§10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Whirl {
    /// With the spin: from +y towards +z.
    Forward,
    Backward,
    /// A straight-line orbit (anisotropic supports at standstill).
    Planar,
}

/// One oscillating mode of M q̈ + (C + Ω G) q̇ + K q = 0, q = Re(shape e^{λt}) (§10).
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// λ = σ + i ω_d, with ω_d > 0.
    pub eigenvalue: C64,
    /// ω_d = Im λ, the damped natural frequency.
    pub frequency_rad_s: f64,
    /// ζ = −σ/|λ|; negative for an unstable mode.
    pub damping_ratio: f64,
    pub whirl: Whirl,
    /// +1 circular forward, −1 circular backward, 0 planar (§10).
    pub whirl_ratio: f64,
    /// Unit-norm complex amplitudes of q.
    pub shape: DVector<C64>,
}

/// The undamped frequencies and shapes; K may be singular (free-free), but must be symmetric.
pub fn undamped_modes(matrices: &Matrices) -> Result<UndampedModes> {
    let k = &matrices.stiffness;
    let asym = (k - k.transpose()).amax();
    if asym > 1e-9 * k.amax() {
        return Err(MrsfdError::invalid(
            "k",
            format!("not symmetric (|k − kᵀ| up to {asym:e}, cross-coupled bearings)"),
            "a symmetric stiffness for undamped modes; use rotor::damped_modes instead",
        ));
    }
    let m = &matrices.mass;
    mass_factor(m)?;
    // Solve the inverse problem M φ = μ (K + σM) φ, μ = 1/(ω² + σ): the low modes become
    // the large eigenvalues, resolved to round-off of their own size however stiff the
    // bearings (§9). σ = 0 for a supported rotor; a small shift otherwise (free-free).
    let sigma = if Cholesky::new(k.clone()).is_some_and(|ch| well_pivoted(&ch, k)) {
        0.0
    } else {
        1e-8 * k.amax() / m.amax()
    };
    let shifted = k + m * sigma;
    let l = Cholesky::new(shifted.clone())
        .filter(|ch| well_pivoted(ch, &shifted))
        .ok_or_else(|| {
            MrsfdError::invalid(
                "k",
                "not positive semi-definite (K + σM has no Cholesky factor)",
                "a positive semi-definite stiffness matrix",
            )
        })?
        .l();
    let x = solve_lower(&l, m)?;
    let b = solve_lower(&l, &x.transpose())?;
    let b = (&b + b.transpose()) * 0.5;
    let n = b.nrows();
    let eig = SymmetricEigen::try_new(b, f64::EPSILON, 1000 * n.max(1)).ok_or_else(|| {
        MrsfdError::invalid(
            "k",
            "the symmetric eigenvalue iteration did not converge",
            "finite, reasonably scaled matrices",
        )
    })?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let lt = l.transpose();
    let mut shapes = DMatrix::zeros(n, n);
    let mut frequencies_rad_s = Vec::with_capacity(n);
    for (col, &i) in order.iter().enumerate() {
        let mu = eig.eigenvalues[i];
        let phi = lt
            .solve_upper_triangular(&eig.eigenvectors.column(i).into_owned())
            .ok_or_else(singular_mass)?;
        // vᵀv = 1 gives φᵀ(K + σM)φ = 1 and φᵀMφ = μ.
        shapes.set_column(col, &(phi / mu.sqrt()));
        frequencies_rad_s.push((1.0 / mu - sigma).max(0.0).sqrt());
    }
    Ok(UndampedModes {
        frequencies_rad_s,
        shapes,
    })
}

/// The lowest `count` oscillating modes at the speed Ω from the dense Schur form of the
/// state matrix (§10); overdamped (real) eigenvalues are left out. `damped_modes` chooses
/// between this and Arnoldi (§10.1).
pub(super) fn dense_modes(
    matrices: &Matrices,
    speed_rad_s: f64,
    count: usize,
) -> Result<Vec<Mode>> {
    let lambdas = oscillating_eigenvalues(matrices, speed_rad_s)?;
    let mut modes = Vec::new();
    let mut i = 0;
    while i < lambdas.len() && modes.len() < count {
        // A cluster: eigenvalues equal to round-off, e.g. the forward/backward pair of an
        // isotropic rotor at standstill or a mode without tilt (§10).
        let mut j = i + 1;
        while j < lambdas.len() && (lambdas[j] - lambdas[i]).norm() <= CLUSTER * lambdas[i].norm() {
            j += 1;
        }
        modes.extend(cluster_modes(matrices, speed_rad_s, &lambdas[i..j])?);
        i = j;
    }
    modes.truncate(count);
    Ok(modes)
}

/// Eigenvalues of [0 I; −M⁻¹K  −M⁻¹(C + ΩG)] that oscillate (damping ratio below 0.99), by
/// increasing Im λ.
fn oscillating_eigenvalues(matrices: &Matrices, speed_rad_s: f64) -> Result<Vec<C64>> {
    let n = matrices.dof_count();
    let chol = mass_factor(&matrices.mass)?;
    let mk = chol.solve(&matrices.stiffness);
    let mc = chol.solve(&(&matrices.damping + &matrices.gyroscopic * speed_rad_s));
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-mk));
    a.view_mut((n, n), (n, n)).copy_from(&(-mc));
    // Balancing: translations and tilts differ by orders of magnitude, stiff bearings by more;
    // the unbalanced Schur form would lose the low modes in round-off (§10).
    balance(&mut a);
    let schur = Schur::try_new(a, f64::EPSILON, 200 * 2 * n).ok_or_else(|| {
        MrsfdError::invalid(
            "speed_rad_s",
            format!("{speed_rad_s}: the eigenvalue (Schur) iteration did not converge"),
            "finite, reasonably scaled matrices",
        )
    })?;
    // Oscillating: a damping ratio below 0.99 (Im λ > 0.141 |λ|; at 0.99 a free vibration
    // falls by e⁻⁴⁴ per cycle). The overdamped pairs of stiffness-proportional damping
    // (|λ| ~ 5·10⁴ s⁻¹ on a 20-element shaft) are real at standstill but get an Im λ of a few
    // rad/s from Ω G: kept, they were the "lowest modes" of every Campbell diagram at speed
    // and hid the critical speeds.
    let mut lambdas: Vec<C64> = schur
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|&l| oscillates(l))
        .collect();
    lambdas.sort_by(|a, b| a.im.total_cmp(&b.im));
    Ok(lambdas)
}

/// Im λ > √(1 − 0.99²) |λ|: a damping ratio below 0.99.
pub(super) fn oscillates(lambda: C64) -> bool {
    lambda.im > oscillating_im_share() * lambda.norm()
}

/// The least share Im λ / |λ| of an oscillating mode, √(1 − 0.99²) ≈ 0.141.
pub(super) fn oscillating_im_share() -> f64 {
    (1.0 - 0.99f64 * 0.99).sqrt()
}

/// Eigenvalues within this relative distance of each other form a cluster (§10).
pub(super) const CLUSTER: f64 = 1e-6;

/// Shapes for a cluster of (nearly) equal eigenvalues by inverse iteration on the dynamic
/// stiffness D(λ) = λ²M + λ(C + ΩG) + K, then forward/backward split within the cluster.
fn cluster_modes(matrices: &Matrices, speed_rad_s: f64, lambdas: &[C64]) -> Result<Vec<Mode>> {
    let n = matrices.dof_count();
    let p = lambdas.len();
    let mu = lambdas[0] + C64::new(1.0, 1.0) * (1e-9 * lambdas[0].norm());
    let cplx = |a: &DMatrix<f64>| a.map(|v| C64::new(v, 0.0));
    let dynamic = cplx(&matrices.mass) * (mu * mu)
        + cplx(&(&matrices.damping + &matrices.gyroscopic * speed_rad_s)) * mu
        + cplx(&matrices.stiffness);
    let lu = dynamic.lu();
    // Deterministic start vectors with a component along every DOF.
    let mut v = DMatrix::from_fn(n, p, |i, j| {
        let t = (i * (j + 1)) as f64;
        C64::new(
            (1.3 * t + 0.7).sin(),
            (2.1 * t + 0.3 * j as f64 + 0.2).cos(),
        )
    });
    for _ in 0..3 {
        let w = lu.solve(&v).ok_or_else(|| {
            MrsfdError::invalid(
                "speed_rad_s",
                format!("{speed_rad_s}: the dynamic stiffness at λ = {mu} is exactly singular"),
                "a speed a hair away",
            )
        })?;
        v = w.qr().q();
    }
    Ok(modes_in(lambdas, &v))
}

/// The modes of a cluster `lambdas` from an orthonormal basis `v` (n × p) of their shapes:
/// split by whirl within the cluster (§10).
pub(super) fn modes_in(lambdas: &[C64], v: &DMatrix<C64>) -> Vec<Mode> {
    let p = lambdas.len();
    let (s, t) = whirl_forms(v, false);
    let (s, t) = if t.trace().re < 1e-12 {
        // No translation in these modes: judge the whirl by the tilts.
        whirl_forms(v, true)
    } else {
        (s, t)
    };
    let coeffs = split_whirl(&s, &t, p);
    let mut shapes: Vec<(f64, DVector<C64>)> = coeffs
        .into_iter()
        .map(|(r, c)| {
            let x = v * c;
            let norm = x.norm();
            (r, x / C64::new(norm, 0.0))
        })
        .collect();
    shapes.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Backward before forward: a split pair has its backward branch below (§10).
    lambdas
        .iter()
        .zip(shapes)
        .map(|(&lambda, (r, shape))| Mode {
            eigenvalue: lambda,
            frequency_rad_s: lambda.im,
            damping_ratio: -lambda.re / lambda.norm(),
            whirl: if r > 1e-6 {
                Whirl::Forward
            } else if r < -1e-6 {
                Whirl::Backward
            } else {
                Whirl::Planar
            },
            whirl_ratio: r,
            shape,
        })
        .collect()
}

/// The whirl form W = Σ 2 Im(Y Z̄) and the orbit size T = Σ |Y|² + |Z|² over the nodes,
/// restricted to span(v) (§10). With `tilts`, (Y, Z) = (θ_z, −θ_y), the slopes.
fn whirl_forms(v: &DMatrix<C64>, tilts: bool) -> (DMatrix<C64>, DMatrix<C64>) {
    let n = v.nrows();
    let mut s = DMatrix::<C64>::zeros(n, n);
    let mut t = DMatrix::<C64>::zeros(n, n);
    let i = C64::new(0.0, 1.0);
    for node in 0..n / DOF_PER_NODE {
        let at = DOF_PER_NODE * node;
        let (y, z, sz) = if tilts {
            (at + 3, at + 2, -1.0)
        } else {
            (at, at + 1, 1.0)
        };
        s[(y, z)] += i * sz;
        s[(z, y)] -= i * sz;
        t[(y, y)] += C64::new(1.0, 0.0);
        t[(z, z)] += C64::new(1.0, 0.0);
    }
    let vh = v.adjoint();
    (&vh * s * v, &vh * t * v)
}

/// Combinations c of the cluster's shapes that whirl purely one way: W c = r T c, r the
/// whirl ratio, by ascending r.
fn split_whirl(s: &DMatrix<C64>, t: &DMatrix<C64>, p: usize) -> Vec<(f64, DVector<C64>)> {
    if p == 1 {
        let r = s[(0, 0)].re / t[(0, 0)].re.max(f64::MIN_POSITIVE);
        return vec![(r, DVector::from_element(1, C64::new(1.0, 0.0)))];
    }
    let Some(chol) = Cholesky::new(t.clone()) else {
        // Degenerate orbit size: keep the shapes as they are.
        return (0..p)
            .map(|j| {
                let c = DVector::from_fn(p, |i, _| C64::new(if i == j { 1.0 } else { 0.0 }, 0.0));
                (0.0, c)
            })
            .collect();
    };
    let l = chol.l();
    let li = l
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::identity(p, p));
    let h = &li * s * li.adjoint();
    let h = (&h + h.adjoint()) * C64::new(0.5, 0.0);
    let eig = SymmetricEigen::new(h);
    let lhi = li.adjoint();
    (0..p)
        .map(|j| (eig.eigenvalues[j], &lhi * eig.eigenvectors.column(j)))
        .collect()
}

fn mass_factor(mass: &DMatrix<f64>) -> Result<Cholesky<f64, nalgebra::Dyn>> {
    Cholesky::new(mass.clone()).ok_or_else(singular_mass)
}

fn singular_mass() -> MrsfdError {
    MrsfdError::invalid(
        "m",
        "not positive definite",
        "a symmetric positive definite mass matrix (every DOF carries mass or inertia)",
    )
}

fn solve_lower(l: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    l.solve_lower_triangular(b).ok_or_else(singular_mass)
}

/// Parlett–Reinsch balancing by powers of 2: a diagonal similarity that evens out the row
/// and column norms, leaving the eigenvalues as they are and exact in floating point.
fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for _sweep in 0..100 {
        let mut done = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| a[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut f, mut cc) = (1.0, c);
            while cc < r / 2.0 {
                f *= 2.0;
                cc *= 4.0;
            }
            while cc > r * 2.0 {
                f /= 2.0;
                cc /= 4.0;
            }
            // cc = c f², so the scaled norms are c f and r / f.
            if c * f + r / f < 0.95 * (c + r) {
                done = false;
                a.row_mut(i).scale_mut(1.0 / f);
                a.column_mut(i).scale_mut(f);
            }
        }
        if done {
            break;
        }
    }
}
