//! The steady linear response to unbalance at constant speed (docs/theory/multi-dof.md §13).

use super::assembly::{Matrices, DOF_PER_NODE};
use super::unbalance::Unbalance;
use crate::error::{MrsfdError, Result};
use nalgebra::{Complex, DMatrix, DVector};

type C64 = Complex<f64>;

/// The complex amplitudes Q of q = Re(Q e^{iΩt}) at each speed.
#[derive(Debug, Clone, PartialEq)]
pub struct UnbalanceResponse {
    pub speeds_rad_s: Vec<f64>,
    /// One column per speed, one row per DOF (node by node y, z, θ_y, θ_z), m and rad.
    pub amplitudes: DMatrix<C64>,
}

impl UnbalanceResponse {
    /// |Y| and |Z| of a node at each speed, m.
    pub fn node_magnitudes_m(&self, node: usize) -> (Vec<f64>, Vec<f64>) {
        let row = |dof: usize| {
            self.amplitudes
                .row(DOF_PER_NODE * node + dof)
                .iter()
                .map(|a| a.norm())
                .collect()
        };
        (row(0), row(1))
    }
}

/// Checks the unbalances against a rotor of `node_count` nodes (their fields and nodes).
pub fn check_unbalances(unbalances: &[Unbalance], node_count: usize) -> Result<()> {
    for (i, u) in unbalances.iter().enumerate() {
        if u.node >= node_count {
            return Err(MrsfdError::invalid(
                &format!("unbalances[{i}].node"),
                u.node,
                &format!("0..={} (the rotor's nodes)", node_count - 1),
            ));
        }
        u.validate(&format!("unbalances[{i}]"))?;
    }
    Ok(())
}

/// The unbalance force amplitudes F at the speed Ω (13.1): F_y = UΩ²e^{iφ}, F_z = −i F_y, so
/// that Re(F e^{iΩt}) is the rotating force (7.2) at ϑ = Ωt.
pub fn unbalance_forces_into(unbalances: &[Unbalance], speed_rad_s: f64, force: &mut DVector<C64>) {
    force.fill(C64::new(0.0, 0.0));
    for u in unbalances {
        let f = C64::from_polar(u.magnitude_kg_m * speed_rad_s * speed_rad_s, u.phase_rad);
        force[DOF_PER_NODE * u.node] += f;
        force[DOF_PER_NODE * u.node + 1] += f * C64::new(0.0, -1.0);
    }
}

/// Solve (K − Ω²M + iΩ(C + ΩG)) Q = F at one speed into `out` (13.2). The unbalances are
/// taken as checked ([`check_unbalances`]).
pub fn unbalance_response_into(
    matrices: &Matrices,
    unbalances: &[Unbalance],
    speed_rad_s: f64,
    out: &mut DVector<C64>,
) -> Result<()> {
    let n = matrices.dof_count();
    let w = speed_rad_s;
    let dynamic = DMatrix::from_fn(n, n, |i, j| {
        let re = matrices.stiffness[(i, j)] - w * w * matrices.mass[(i, j)];
        let im = w * (matrices.damping[(i, j)] + w * matrices.gyroscopic[(i, j)]);
        C64::new(re, im)
    });
    unbalance_forces_into(unbalances, w, out);
    if !dynamic.lu().solve_mut(out) {
        return Err(MrsfdError::invalid(
            "speeds_rad_s",
            w,
            "a speed off an undamped resonance (the dynamic stiffness is singular there)",
        ));
    }
    Ok(())
}

/// The steady response at each of `speeds_rad_s` (finite, 0 to 1e6 rad/s, any order).
pub fn unbalance_response(
    matrices: &Matrices,
    unbalances: &[Unbalance],
    speeds_rad_s: &[f64],
) -> Result<UnbalanceResponse> {
    check_unbalances(unbalances, matrices.dof_count() / DOF_PER_NODE)?;
    let n = matrices.dof_count();
    let mut amplitudes = DMatrix::zeros(n, speeds_rad_s.len());
    let mut q = DVector::zeros(n);
    for (k, &w) in speeds_rad_s.iter().enumerate() {
        if !(0.0..=1e6).contains(&w) {
            return Err(MrsfdError::invalid(
                &format!("speeds_rad_s[{k}]"),
                w,
                "finite, 0 to 1e6 rad/s",
            ));
        }
        unbalance_response_into(matrices, unbalances, w, &mut q).map_err(|_| {
            MrsfdError::invalid(
                &format!("speeds_rad_s[{k}]"),
                w,
                "a speed off an undamped resonance (the dynamic stiffness is singular there)",
            )
        })?;
        amplitudes.set_column(k, &q);
    }
    Ok(UnbalanceResponse {
        speeds_rad_s: speeds_rad_s.to_vec(),
        amplitudes,
    })
}
