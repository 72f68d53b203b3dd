//! Craig–Bampton reduction of the linear structure (docs/theory/multi-dof.md §15): the DOFs
//! the nonlinear parts act on (dampers) and those the results are read at (discs) stay
//! physical; the rest is represented by its static response to them and the lowest
//! fixed-interface modes, so a run-up integrates a few tens of coordinates, not hundreds.

use super::assembly::Matrices;
use super::modal::undamped_modes;
use crate::error::{MrsfdError, Result};
use nalgebra::DMatrix;

/// A reduced structure: q ≈ T p, p = (the kept physical DOFs, then the modal coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    /// The kept DOFs of the full q, in increasing order: p[k] = q[kept[k]] for k < kept.len().
    pub kept: Vec<usize>,
    /// T, n × (kept + modes).
    pub transform: DMatrix<f64>,
    /// Tᵀ M T, Tᵀ K T, Tᵀ C T, Tᵀ G T.
    pub matrices: Matrices,
    /// The fixed-interface frequencies of the modes kept, rad/s.
    pub interior_frequencies_rad_s: Vec<f64>,
}

/// Reduce `full` to the DOFs `kept` plus `modes` fixed-interface modes (§15). `modes` equal
/// to the number of interior DOFs keeps every mode: T is then square and invertible, and the
/// reduced model has the full model's eigenvalues.
pub fn craig_bampton(full: &Matrices, kept: &[usize], modes: usize) -> Result<Reduction> {
    let n = full.dof_count();
    let mut kept = kept.to_vec();
    kept.sort_unstable();
    for (k, &dof) in kept.iter().enumerate() {
        if dof >= n {
            return Err(MrsfdError::invalid(
                &format!("reduction.kept[{k}]"),
                dof,
                &format!("a DOF index 0..={}", n - 1),
            ));
        }
        if k > 0 && kept[k - 1] == dof {
            return Err(MrsfdError::invalid(
                &format!("reduction.kept[{k}]"),
                dof,
                "each DOF once",
            ));
        }
    }
    let interior: Vec<usize> = (0..n).filter(|i| kept.binary_search(i).is_err()).collect();
    let ni = interior.len();
    if modes > ni {
        return Err(MrsfdError::invalid(
            "reduction.modes",
            modes,
            &format!("at most the {ni} interior DOFs"),
        ));
    }
    let pick = |a: &DMatrix<f64>, rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |i, j| a[(rows[i], cols[j])])
    };
    let (k, m) = (&full.stiffness, &full.mass);
    // Static constraint modes Ψ = −K_ii⁻¹ K_ib: the interior's response to a unit motion of
    // each kept DOF with the others held (§15). LU, since cross-coupled bearings make K
    // non-symmetric.
    let psi = if ni == 0 {
        DMatrix::zeros(0, kept.len())
    } else {
        let k_ii = pick(k, &interior, &interior);
        let k_ib = pick(k, &interior, &kept);
        -k_ii.lu().solve(&k_ib).ok_or_else(|| {
            MrsfdError::invalid(
                "reduction.kept",
                format!("{kept:?}"),
                "DOFs whose fixing leaves the interior supported (K_ii regular)",
            )
        })?
    };
    // Fixed-interface modes of the interior, mass-normalized; their basis is that of the
    // symmetric part of K_ii (the cross-coupling stays in the reduced K through T).
    let (phi, frequencies) = if modes == 0 {
        (DMatrix::zeros(ni, 0), Vec::new())
    } else {
        let k_ii = pick(k, &interior, &interior);
        let interior_matrices = Matrices {
            mass: pick(m, &interior, &interior),
            stiffness: (&k_ii + k_ii.transpose()) * 0.5,
            damping: DMatrix::zeros(ni, ni),
            gyroscopic: DMatrix::zeros(ni, ni),
        };
        let found = undamped_modes(&interior_matrices)?;
        let mut shapes = found.shapes;
        canonical_repeated_modes(
            &mut shapes,
            &found.frequencies_rad_s,
            modes,
            &interior_matrices.mass,
        );
        (
            shapes.columns(0, modes).into_owned(),
            found.frequencies_rad_s[..modes].to_vec(),
        )
    };
    let nb = kept.len();
    let mut t = DMatrix::zeros(n, nb + modes);
    for (c, &dof) in kept.iter().enumerate() {
        t[(dof, c)] = 1.0;
    }
    for (r, &dof) in interior.iter().enumerate() {
        for c in 0..nb {
            t[(dof, c)] = psi[(r, c)];
        }
        for c in 0..modes {
            t[(dof, nb + c)] = phi[(r, c)];
        }
    }
    let project = |a: &DMatrix<f64>| t.transpose() * a * &t;
    let mut reduced = Matrices {
        mass: project(&full.mass),
        stiffness: project(&full.stiffness),
        damping: project(&full.damping),
        gyroscopic: project(&full.gyroscopic),
    };
    // Round-off of the products is the only asymmetry of Tᵀ M T; keep M exactly symmetric
    // for the Cholesky factor downstream.
    reduced.mass = (&reduced.mass + reduced.mass.transpose()) * 0.5;
    Ok(Reduction {
        kept,
        transform: t,
        matrices: reduced,
        interior_frequencies_rad_s: frequencies,
    })
}

/// Relative spread of frequencies taken as one repeated mode (an isotropic shaft's y and z
/// twins split at round-off, 1e-15 to 1e-12).
const REPEATED: f64 = 1e-8;

/// The basis of each repeated mode among the first `modes` (and the rest of its cluster),
/// made a function of the eigenspace alone: the eigensolver returns any M-orthonormal basis
/// of a doubled mode, and which one turned with round-off of the input (issue 18: Σ|T| of
/// ROSS's example 163.72 in one process, 159.33 in the next). Rows are pivoted on the
/// projector Φ Φᵀ (the same for every M-orthonormal basis Φ of the space), the space is
/// written as Φ A⁻¹, unit on those rows, and M-orthonormalised in pivot order.
fn canonical_repeated_modes(
    shapes: &mut DMatrix<f64>,
    frequencies: &[f64],
    modes: usize,
    mass: &DMatrix<f64>,
) {
    let mut i = 0;
    while i < modes {
        let mut j = i + 1;
        while j < frequencies.len()
            && frequencies[j] - frequencies[i] <= REPEATED * frequencies[j].max(f64::MIN_POSITIVE)
        {
            j += 1;
        }
        if j - i > 1 {
            let basis = shapes.columns(i, j - i).into_owned();
            if let Some(fixed) = canonical_basis(&basis, mass) {
                shapes.columns_mut(i, j - i).copy_from(&fixed);
            }
        }
        i = j;
    }
}

/// See `canonical_repeated_modes`; None if the pivot block is singular (not expected of a
/// basis).
fn canonical_basis(phi: &DMatrix<f64>, mass: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let (n, p) = phi.shape();
    // Pivoted Cholesky of Φ Φᵀ through Φ's rows: the residual of row r after the pivots
    // chosen is |(I − projection) Φ[r,:]|², basis-independent. Near-ties (an isotropic
    // shaft's y and z rows) go to the lowest index, so round-off cannot swap them.
    let mut residual = phi.clone();
    let mut pivots = Vec::with_capacity(p);
    for _ in 0..p {
        let norms: Vec<f64> = (0..n).map(|r| residual.row(r).norm_squared()).collect();
        let top = norms.iter().copied().fold(0.0, f64::max);
        if top <= 0.0 {
            return None;
        }
        let r = (0..n).find(|&r| norms[r] >= (1.0 - 1e-6) * top)?;
        pivots.push(r);
        let u = residual.row(r).transpose() / norms[r].sqrt();
        residual -= &residual * &u * u.transpose();
    }
    let a = DMatrix::from_fn(p, p, |r, c| phi[(pivots[r], c)]);
    let mut b = phi * a.try_inverse()?;
    // Modified Gram–Schmidt in the M inner product, twice for round-off.
    for c in 0..p {
        for _ in 0..2 {
            for d in 0..c {
                let prev = b.column(d).into_owned();
                let along = (b.column(c).transpose() * mass * &prev)[(0, 0)];
                let col = b.column(c) - prev * along;
                b.set_column(c, &col);
            }
        }
        let norm = (b.column(c).transpose() * mass * b.column(c))[(0, 0)].sqrt();
        if norm.is_nan() || norm <= 0.0 {
            return None;
        }
        let col = b.column(c) / norm;
        b.set_column(c, &col);
    }
    Some(b)
}
