//! The lowest modes of a large model by shift-invert block Arnoldi
//! (docs/theory/multi-dof.md §10.1).
//!
//! The dense Schur form of the 2n state matrix costs O(n³) at every speed: some 70 s at
//! 1608 states, and a Campbell diagram or a critical-speed search asks for hundreds of speeds.
//! The lowest modes are the largest eigenvalues 1/λ of A⁻¹, whose product with a vector needs
//! only K⁻¹, the same at every speed; a Krylov space of a hundred vectors finds them.

use super::assembly::Matrices;
use super::modal::{modes_in, oscillates, oscillating_im_share, Mode, CLUSTER};
use nalgebra::{Complex, DMatrix, DVector, Schur};

type C64 = Complex<f64>;

/// Vectors added per step: two, for the forward/backward pairs that are exactly double at
/// standstill (a single start vector sees only one combination of a double eigenvalue).
const BLOCK: usize = 2;
/// A Ritz pair counts as converged when its residual is below this share of its Ritz value.
const TOLERANCE: f64 = 1e-12;
/// The smallest and largest Krylov space tried, in vectors; beyond the largest the dense
/// solver is cheaper or as cheap.
const FIRST_SIZE: usize = 40;
const LARGEST_SIZE: usize = 600;
/// A mode's residual in the model itself, relative, above which the dense solver is used.
const MODE_RESIDUAL: f64 = 1e-11;

/// What does not depend on the speed, computed once per model: with the frequency scale s,
/// the blocks of the scaled operator s A⁻¹ (§10.1).
pub(super) struct LowModes {
    n: usize,
    /// s, rad/s: 1/√tr(K⁻¹M), a lower bound to the lowest undamped frequency, so that the
    /// wanted s/λ are of order one and q and q̇/s of one size.
    scale_rad_s: f64,
    /// (−s K⁻¹ C  −s² K⁻¹ M), n × 2n, and −s K⁻¹ G.
    inv_damping_mass: DMatrix<f64>,
    inv_gyroscopic: DMatrix<f64>,
    norms: Norms,
}

impl LowModes {
    /// None when K cannot be inverted to working accuracy (a free-free rotor): the caller
    /// uses the dense solver.
    pub(super) fn new(matrices: &Matrices) -> Option<Self> {
        let n = matrices.dof_count();
        let k = &matrices.stiffness;
        let inv = k.clone().lu().try_inverse()?;
        // One vector with a component along every DOF checks the inverse at O(n²), where
        // K K⁻¹ − I costs another O(n³) product.
        let b = DVector::from_fn(n, |i, _| 1.0 + 0.5 * (1.3 * i as f64).sin());
        let error = (k * (&inv * &b) - &b).amax() / b.amax();
        if error.is_nan() || error > 1e-6 {
            return None;
        }
        let inv_mass = &inv * &matrices.mass;
        let trace = inv_mass.trace();
        if !(trace > 0.0 && trace.is_finite()) {
            return None;
        }
        let s = 1.0 / trace.sqrt();
        Some(LowModes {
            n,
            scale_rad_s: s,
            inv_damping_mass: {
                let mut b = DMatrix::zeros(n, 2 * n);
                b.columns_mut(0, n)
                    .copy_from(&(&inv * &matrices.damping * (-s)));
                b.columns_mut(n, n).copy_from(&(inv_mass * (-s * s)));
                b
            },
            inv_gyroscopic: &inv * &matrices.gyroscopic * (-s),
            norms: Norms::new(matrices),
        })
    }

    /// The lowest `count` oscillating modes at `speed_rad_s`, as `damped_modes` gives them,
    /// or None where the Krylov space does not settle them within its largest size (the
    /// caller then uses the dense solver).
    pub(super) fn modes(
        &self,
        matrices: &Matrices,
        speed_rad_s: f64,
        count: usize,
    ) -> Option<Vec<Mode>> {
        let n = self.n;
        let states = 2 * n;
        // s A⁻¹ on scaled states (q, q̇/s): (q, u) ↦ (−s K⁻¹(C + ΩG) q − s² K⁻¹M u, q).
        // Two products rather than K⁻¹(C + ΩG) formed at each speed: nothing of the
        // model's size is allocated per speed.
        let apply = |x: &DMatrix<f64>| -> DMatrix<f64> {
            let mut y = DMatrix::zeros(states, x.ncols());
            let q = x.rows(0, n);
            let mut top = y.rows_mut(0, n);
            top.gemm(1.0, &self.inv_damping_mass, x, 0.0);
            top.gemm(speed_rad_s, &self.inv_gyroscopic, &q, 1.0);
            y.rows_mut(n, n).copy_from(&q);
            y
        };
        let largest = (LARGEST_SIZE.min(states.saturating_sub(2 * BLOCK)) / BLOCK) * BLOCK;
        let mut arnoldi = Arnoldi::new(states, largest)?;
        let mut size = FIRST_SIZE.max(6 * count);
        loop {
            let size_now = (size.min(largest) / BLOCK) * BLOCK;
            arnoldi.reserve(size_now);
            while arnoldi.size() < size_now {
                arnoldi.step(&apply)?;
            }
            if let Some(ritz) = arnoldi.settled(self.scale_rad_s, count) {
                return self.shapes(matrices, speed_rad_s, count, &arnoldi, &ritz);
            }
            if size_now >= largest {
                return None;
            }
            size += size / 2;
        }
    }

    /// The modes from the settled Ritz values: each cluster's shapes by inverse iteration on
    /// H_k, checked against the model itself.
    fn shapes(
        &self,
        matrices: &Matrices,
        speed_rad_s: f64,
        count: usize,
        arnoldi: &Arnoldi,
        ritz: &Ritz,
    ) -> Option<Vec<Mode>> {
        let s = self.scale_rad_s;
        let mut lambdas: Vec<(C64, usize)> = (0..ritz.values.len())
            .map(|i| (C64::new(s, 0.0) / ritz.values[i], i))
            .filter(|&(l, _)| oscillates(l))
            .collect();
        lambdas.sort_by(|a, b| a.0.im.total_cmp(&b.0.im));
        let basis = arnoldi.basis();
        let mut modes = Vec::new();
        let mut i = 0;
        while i < lambdas.len() && modes.len() < count {
            let mut j = i + 1;
            while j < lambdas.len()
                && (lambdas[j].0 - lambdas[i].0).norm() <= CLUSTER * lambdas[i].0.norm()
            {
                j += 1;
            }
            let y = ritz.vectors(lambdas[i].1, j - i);
            // The Ritz vectors' q part, (n × k real) · (k × p complex).
            let re = basis.rows(0, self.n) * y.map(|c| c.re);
            let im = basis.rows(0, self.n) * y.map(|c| c.im);
            let q = DMatrix::from_fn(self.n, j - i, |r, c| C64::new(re[(r, c)], im[(r, c)]));
            let v = q.qr().q();
            let cluster: Vec<C64> = lambdas[i..j].iter().map(|x| x.0).collect();
            modes.extend(modes_in(&cluster, &v));
            i = j;
        }
        modes.truncate(count);
        let settled = modes
            .iter()
            .all(|m| residual(matrices, &self.norms, speed_rad_s, m) <= MODE_RESIDUAL);
        settled.then_some(modes)
    }
}

/// The normwise backward error of a mode, ‖(λ²M + λ(C + ΩG) + K) φ‖ over
/// (|λ|²‖M‖ + |λ|‖C + ΩG‖ + ‖K‖) ‖φ‖ (Frobenius norms): the smallest relative change of the
/// matrices that makes (λ, φ) exact. A shape's error at a stiff DOF (a locked damper) costs
/// its stiffness times the error, so the terms' own sizes, not the matrices', would ask
/// for more than any solver gives.
fn residual(matrices: &Matrices, norms: &Norms, speed_rad_s: f64, mode: &Mode) -> f64 {
    let l = mode.eigenvalue;
    let times = |a: &DMatrix<f64>| -> DVector<C64> {
        let re = a * mode.shape.map(|c| c.re);
        let im = a * mode.shape.map(|c| c.im);
        re.zip_map(&im, C64::new)
    };
    let damping = norms.damping(speed_rad_s);
    let size =
        (l.norm_sqr() * norms.mass + l.norm() * damping + norms.stiffness) * mode.shape.norm();
    let r = times(&matrices.mass) * (l * l)
        + (times(&matrices.damping) + times(&matrices.gyroscopic) * C64::new(speed_rad_s, 0.0)) * l
        + times(&matrices.stiffness);
    r.norm() / size
}

/// Frobenius norms of the model's matrices, for `residual` at any speed.
struct Norms {
    mass: f64,
    stiffness: f64,
    /// ‖C‖², ‖G‖² and the inner product ⟨C, G⟩: ‖C + ΩG‖² = ‖C‖² + 2Ω⟨C, G⟩ + Ω²‖G‖².
    damping_sq: f64,
    gyroscopic_sq: f64,
    inner: f64,
}

impl Norms {
    fn new(m: &Matrices) -> Self {
        Norms {
            mass: m.mass.norm(),
            stiffness: m.stiffness.norm(),
            damping_sq: m.damping.norm_squared(),
            gyroscopic_sq: m.gyroscopic.norm_squared(),
            inner: m.damping.dot(&m.gyroscopic),
        }
    }

    fn damping(&self, speed_rad_s: f64) -> f64 {
        let w = speed_rad_s;
        (self.damping_sq + 2.0 * w * self.inner + w * w * self.gyroscopic_sq)
            .max(0.0)
            .sqrt()
    }
}

/// A block Arnoldi factorisation A V_k = V_k H_k + V_{k+b} H_{k+b,k} E_kᵀ, with two passes
/// of block Gram–Schmidt against every earlier vector (the wanted Ritz vectors converge to
/// round-off, which a single pass loses).
struct Arnoldi {
    basis: DMatrix<f64>,
    hessenberg: DMatrix<f64>,
    size: usize,
}

impl Arnoldi {
    fn new(states: usize, largest: usize) -> Option<Self> {
        if largest < 2 * BLOCK {
            return None;
        }
        // Deterministic start vectors with a component along every state.
        let start = DMatrix::from_fn(states, BLOCK, |i, j| {
            let t = (i * (j + 1)) as f64;
            (1.3 * t + 0.7).sin() + 0.5 * (2.1 * t + 0.3 * j as f64 + 0.2).cos()
        });
        let mut basis = DMatrix::zeros(states, BLOCK);
        basis.copy_from(&start.qr().q());
        Some(Arnoldi {
            basis,
            hessenberg: DMatrix::zeros(BLOCK, 0),
            size: 0,
        })
    }

    /// Room for a space of `size` vectors, allocated as the space grows rather than at its
    /// largest size (10 MB per speed at 200 elements, mostly never used).
    fn reserve(&mut self, size: usize) {
        if self.hessenberg.ncols() < size {
            let basis = std::mem::replace(&mut self.basis, DMatrix::zeros(0, 0));
            self.basis = basis.resize_horizontally(size + BLOCK, 0.0);
            let h = std::mem::replace(&mut self.hessenberg, DMatrix::zeros(0, 0));
            self.hessenberg = h.resize(size + BLOCK, size, 0.0);
        }
    }

    fn size(&self) -> usize {
        self.size
    }

    /// The first `size` basis vectors.
    fn basis(&self) -> nalgebra::DMatrixView<'_, f64> {
        self.basis.columns(0, self.size)
    }

    /// Add one block; None on a breakdown (an invariant subspace: the dense solver decides).
    fn step(&mut self, apply: &dyn Fn(&DMatrix<f64>) -> DMatrix<f64>) -> Option<()> {
        let k = self.size;
        let mut w = apply(&self.basis.columns(k, BLOCK).into_owned());
        let before = w.norm();
        let known = self.basis.columns(0, k + BLOCK);
        for _pass in 0..2 {
            let h = known.tr_mul(&w);
            w -= known * &h;
            let mut block = self.hessenberg.view_mut((0, k), (k + BLOCK, BLOCK));
            block += h;
        }
        let qr = w.qr();
        let r = qr.r();
        if (0..BLOCK).any(|i| r[(i, i)].is_nan() || r[(i, i)].abs() <= 1e-13 * before) {
            return None;
        }
        self.basis.columns_mut(k + BLOCK, BLOCK).copy_from(&qr.q());
        self.hessenberg
            .view_mut((k + BLOCK, k), (BLOCK, BLOCK))
            .copy_from(&r);
        self.size = k + BLOCK;
        Some(())
    }

    /// The Ritz values, if every one that could belong to the lowest `count` oscillating
    /// modes is converged (§10.1): walking out from λ = 0 by |λ|, an oscillating eigenvalue
    /// not yet reached has Im λ > 0.141 |λ|, so once 0.141 |λ| passes the `count`-th lowest
    /// Im λ met, nothing further out can be lower. `BLOCK` converged values beyond that
    /// radius are asked for as a margin; values below half that share of |λ| (overdamped,
    /// conjugates) are not walked.
    fn settled(&self, scale_rad_s: f64, count: usize) -> Option<Ritz> {
        let k = self.size;
        let h = self.hessenberg.view((0, 0), (k, k)).into_owned();
        let values = Schur::try_new(h.clone(), f64::EPSILON, 100 * k)?
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        let ritz = Ritz {
            factors: std::cell::RefCell::new(ShiftedHessenberg::new(k)),
            h,
            values,
        };
        let coupling = self.hessenberg.view((k, k - BLOCK), (BLOCK, BLOCK));
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&a, &b| ritz.values[b].norm().total_cmp(&ritz.values[a].norm()));
        let share = oscillating_im_share();
        let mut low: Vec<f64> = Vec::new();
        let mut beyond = 0;
        for &i in &order {
            let theta = ritz.values[i];
            if theta.norm().is_nan() || theta.norm() == 0.0 {
                return None;
            }
            let lambda = C64::new(scale_rad_s, 0.0) / theta;
            if lambda.im < 0.5 * share * lambda.norm() {
                // Overdamped or a conjugate: not wanted, and where stiffness-proportional
                // damping puts a cluster of hundreds of real eigenvalues at −1/β that no
                // Krylov space of this size resolves one by one.
                continue;
            }
            let y = ritz.vectors(i, 1);
            let residual = (0..BLOCK)
                .map(|a| {
                    (0..BLOCK)
                        .map(|b| y[(k - BLOCK + b, 0)] * coupling[(a, b)])
                        .sum::<C64>()
                        .norm_sqr()
                })
                .sum::<f64>()
                .sqrt();
            if residual.is_nan() || residual > TOLERANCE * theta.norm() {
                return None;
            }
            let wanted = (low.len() >= count).then(|| low[count - 1]);
            if wanted.is_some_and(|w| share * lambda.norm() > w) {
                beyond += 1;
                if beyond >= BLOCK {
                    return Some(ritz);
                }
                continue;
            }
            if oscillates(lambda) {
                let at = low.partition_point(|&x| x <= lambda.im);
                low.insert(at, lambda.im);
            }
        }
        None
    }
}

/// The Ritz values θ of H_k, the eigenvalues of its real Schur form.
struct Ritz {
    h: DMatrix<f64>,
    values: Vec<C64>,
    /// Room for the factors of H_k − μI, reused from one Ritz value to the next rather than
    /// allocated for each.
    factors: std::cell::RefCell<ShiftedHessenberg>,
}

impl Ritz {
    /// An orthonormal basis of the `p` Ritz vectors of H_k (in the Krylov coordinates) for
    /// the cluster at `values[i]`: three steps of inverse iteration from a point 10⁻¹⁰ |θ|
    /// from it.
    fn vectors(&self, i: usize, p: usize) -> DMatrix<C64> {
        let k = self.values.len();
        let theta = self.values[i];
        let shift = theta + C64::new(1.0, 1.0) * (1e-10 * theta.norm());
        let mut lu = self.factors.borrow_mut();
        lu.factor(&self.h, shift);
        let mut x = DMatrix::from_fn(k, p, |r, c| {
            let t = (r * (c + 1)) as f64;
            C64::new(
                (1.7 * t + 0.4).sin(),
                (0.9 * t + 0.5 * c as f64 + 0.1).cos(),
            )
        });
        for _ in 0..3 {
            lu.solve(&mut x);
            x = x.qr().q();
        }
        x
    }
}

/// H_k − μI factored by Gaussian elimination with partial pivoting within its `BLOCK`
/// subdiagonals: O(k² b) where a dense complex LU costs O(k³). nalgebra has no banded
/// solver, and the complex Schur form in its place took 57 % of a `rotor show` (perf).
struct ShiftedHessenberg {
    /// U on and above the diagonal, the multipliers below it.
    lu: DMatrix<C64>,
    /// The row swapped with row j at step j.
    pivots: Vec<usize>,
}

impl ShiftedHessenberg {
    fn new(k: usize) -> Self {
        ShiftedHessenberg {
            lu: DMatrix::zeros(k, k),
            pivots: Vec::with_capacity(k),
        }
    }

    /// Factor H − μI in place of the previous factors (H of the size given to `new`).
    fn factor(&mut self, h: &DMatrix<f64>, mu: C64) {
        let k = h.nrows();
        let lu = &mut self.lu;
        lu.zip_apply(h, |a, b| *a = C64::new(b, 0.0));
        for j in 0..k {
            lu[(j, j)] -= mu;
        }
        // A pivot of exactly zero (μ on an eigenvalue) stands in for a tiny one, as
        // LAPACK's inverse iteration does.
        let tiny = (f64::EPSILON * h.norm()).max(f64::MIN_POSITIVE);
        let pivots = &mut self.pivots;
        pivots.clear();
        for j in 0..k {
            let last = (j + BLOCK).min(k - 1);
            let p = (j..=last)
                .max_by(|&a, &b| lu[(a, j)].norm().total_cmp(&lu[(b, j)].norm()))
                .unwrap_or(j);
            // Columns j.. only: the multipliers of earlier steps stay with the rows they
            // were made for, as `solve` applies the swaps and eliminations in turn.
            for c in j..k {
                lu.swap((j, c), (p, c));
            }
            pivots.push(p);
            if lu[(j, j)].norm().is_nan() || lu[(j, j)].norm() <= tiny {
                lu[(j, j)] = C64::new(tiny, 0.0);
            }
            for i in j + 1..=last {
                let f = lu[(i, j)] / lu[(j, j)];
                lu[(i, j)] = f;
                for c in j + 1..k {
                    let u = lu[(j, c)];
                    lu[(i, c)] -= f * u;
                }
            }
        }
    }

    /// x ← (H − μI)⁻¹ x, column by column.
    fn solve(&self, x: &mut DMatrix<C64>) {
        let k = self.lu.nrows();
        for j in 0..k {
            if self.pivots[j] != j {
                x.swap_rows(j, self.pivots[j]);
            }
            for i in j + 1..=(j + BLOCK).min(k - 1) {
                let f = self.lu[(i, j)];
                for c in 0..x.ncols() {
                    let u = x[(j, c)];
                    x[(i, c)] -= f * u;
                }
            }
        }
        for c in 0..x.ncols() {
            for r in (0..k).rev() {
                let mut sum = x[(r, c)];
                for l in r + 1..k {
                    sum -= self.lu[(r, l)] * x[(l, c)];
                }
                x[(r, c)] = sum / self.lu[(r, r)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_banded_solve_inverts_a_shifted_block_hessenberg_matrix() {
        let k = 30;
        let h = DMatrix::from_fn(k, k, |r, c| {
            if r > c + BLOCK {
                0.0
            } else {
                ((r * 7 + c * 3) as f64 * 0.37).sin() + if r == c { 0.1 } else { 0.0 }
            }
        });
        let mu = C64::new(0.3, -0.2);
        let b = DMatrix::from_fn(k, 2, |r, c| C64::new(r as f64 + 1.0, c as f64 - 0.5));
        let mut x = b.clone();
        let mut lu = ShiftedHessenberg::new(k);
        lu.factor(&h, mu);
        lu.solve(&mut x);
        let a = h.map(|v| C64::new(v, 0.0)) - DMatrix::<C64>::identity(k, k) * mu;
        let error = (&a * &x - &b).norm() / b.norm();
        assert!(error < 1e-12, "{error:e}");
    }
}
