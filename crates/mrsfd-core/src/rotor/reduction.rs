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
        (
            found.shapes.columns(0, modes).into_owned(),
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
