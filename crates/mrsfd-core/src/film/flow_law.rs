//! The flow laws of the oil in the slot, reduced to the load ratios (r₁, r₂) of A (docs/theory/film.md §4–§6): Newtonian, biviscous (the article's MR oil), Bingham.

use super::load_table::*;
use std::sync::Arc;

/// A flow law of the oil in the thin slot, reduced to the load ratios (r₁, r₂) of A.
pub trait FlowLaw {
    /// (r₁, r₂) at A = 6 η q L / (τ_C h²).
    fn load_ratios(&self, a: f64) -> (f64, f64);
    /// A at which the core just fills the damper (Z_C = L/2); None if there is no core border.
    fn core_border(&self) -> Option<f64>;
    /// True if the load stays finite as q → 0⁺ (a yield stress without a core flow).
    fn jumps_at_arc_ends(&self) -> bool;
}

/// τ_y = 0: p' = 12 η ḣ Z / h³.
#[derive(Debug, Clone, Copy)]
pub struct Newtonian;

impl FlowLaw for Newtonian {
    fn load_ratios(&self, _a: f64) -> (f64, f64) {
        (1.0, 1.0)
    }
    fn core_border(&self) -> Option<f64> {
        None
    }
    fn jumps_at_arc_ends(&self) -> bool {
        false
    }
}

/// Terms of the Taylor series of the yielded integrals about the core border.
pub(super) const SERIES_TERMS: usize = 40;
/// Below this offset v = u − 1 the series is used (0.35^40 < 1e-18); above it the closed
/// forms, whose cancellation then costs at most two digits.
pub(super) const SERIES_LIMIT: f64 = 0.35;

/// The bilinear oil of docs/theory/film.md §4, ε = η/η_C.
#[derive(Debug, Clone)]
pub struct Biviscous {
    pub epsilon: f64,
    /// Coefficients of ∫₀^v (1+s) g g' ds and ∫₀^v g² ds in powers v^{k+1}.
    series: [[f64; SERIES_TERMS]; 2],
    /// (r₁, r₂) tabulated over d = A − 2ε, shared by clones.
    table: Arc<LoadTable>,
}

/// η_C → ∞ (ε = 0): a rigid plug below the yield stress.
#[derive(Debug, Clone)]
pub struct Bingham {
    inner: Biviscous,
}

impl Biviscous {
    pub fn new(epsilon: f64) -> Self {
        const N: usize = SERIES_TERMS;
        let eps = epsilon;
        let mul = |a: &[f64; N], b: &[f64; N]| {
            let mut c = [0.0; N];
            for i in 0..N {
                for j in 0..N - i {
                    c[i + j] += a[i] * b[j];
                }
            }
            c
        };
        // (1 + v)^{-2}, (1 + v)^{-3} and the polynomials of g and g' (written in v).
        let mut inv2 = [0.0; N];
        let mut inv3 = [0.0; N];
        for k in 0..N {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            inv2[k] = sign * (k + 1) as f64;
            inv3[k] = sign * ((k + 1) * (k + 2)) as f64 / 2.0;
        }
        let mut num_g = [0.0; N];
        num_g[1] = 2.0 * eps;
        num_g[2] = 3.0 + eps;
        num_g[3] = 2.0;
        let mut g = mul(&num_g, &inv2);
        g[0] += 2.0 * eps;
        let mut num_dg = [0.0; N];
        num_dg[0] = 2.0 * eps;
        num_dg[1] = 6.0;
        num_dg[2] = 6.0;
        num_dg[3] = 2.0;
        let dg = mul(&num_dg, &inv3);
        let mut one_plus = [0.0; N];
        one_plus[0] = 1.0;
        one_plus[1] = 1.0;
        let f1 = mul(&one_plus, &mul(&g, &dg));
        let f2 = mul(&g, &g);
        let mut series = [[0.0; N]; 2];
        for k in 0..N {
            series[0][k] = f1[k] / (k + 1) as f64;
            series[1][k] = f2[k] / (k + 1) as f64;
        }
        let mut law = Biviscous {
            epsilon,
            series,
            table: Arc::new(LoadTable::empty()),
        };
        let exact = law.clone();
        law.table = shared_table(epsilon, || {
            LoadTable::build(|d| exact.exact_load_ratios(2.0 * epsilon + d))
        });
        law
    }

    /// v = u_L − 1 ≥ 0 solving g(1 + v) − 2ε = d, i.e. the cubic
    /// F(v) = 2v³ + (3 + ε − d)v² + 2(ε − d)v − d = 0, written about the core
    /// border so that the near-double root at small flow costs no digits.
    /// Newton from an upper bound converges monotonically (F is convex there).
    pub fn core_border_offset(&self, d: f64) -> f64 {
        let eps = self.epsilon;
        if d <= 0.0 {
            return 0.0;
        }
        // G(v) > 2v − 1 gives the bound (d + 1)/2; dropping 2v³ from F gives a
        // quadratic whose root is also an upper bound (valid for d < 3).
        let mut v = 0.5 * (d + 1.0);
        if d < 3.0 {
            let a = 3.0 + eps - d;
            let b = 2.0 * (eps - d);
            let disc = (b * b + 4.0 * a * d).sqrt();
            let vq = if b >= 0.0 {
                2.0 * d / (b + disc)
            } else {
                (disc - b) / (2.0 * a)
            };
            v = v.min(vq);
        }
        for _ in 0..60 {
            let f = ((2.0 * v + (3.0 + eps - d)) * v + 2.0 * (eps - d)) * v - d;
            if f <= 0.0 {
                break;
            }
            let df = (6.0 * v + 2.0 * (3.0 + eps - d)) * v + 2.0 * (eps - d);
            let step = f / df;
            v -= step;
            if step <= 1e-16 * v {
                break;
            }
        }
        v
    }

    /// ∫₁^{1+v} u g g' du and ∫₁^{1+v} g² du (the yielded parts of Φ and Φ₂).
    fn yielded_integrals(&self, v: f64) -> (f64, f64) {
        let eps = self.epsilon;
        let beta = 1.0 - eps;
        if v <= SERIES_LIMIT {
            // Written in v so that no term cancels near the core border.
            let (mut i1, mut i2) = (0.0, 0.0);
            for k in (0..SERIES_TERMS).rev() {
                i1 = i1 * v + self.series[0][k];
                i2 = i2 * v + self.series[1][k];
            }
            (i1 * v, i2 * v)
        } else {
            let u = 1.0 + v;
            let ln_u = v.ln_1p();
            let b2 = beta * beta;
            let p = |u: f64, ln_u: f64| {
                (4.0 / 3.0) * u * u * u - 3.0 * beta * u * u - 2.0 * beta * ln_u - 6.0 * b2 / u
                    + (2.0 / 3.0) * b2 / (u * u * u)
            };
            let q = |u: f64, ln_u: f64| {
                (4.0 / 3.0) * u * u * u + 9.0 * b2 * u - b2 / (3.0 * u * u * u) - 6.0 * beta * u * u
                    + 4.0 * beta * ln_u
                    + 6.0 * b2 / u
            };
            (p(u, ln_u) - p(1.0, 0.0), q(u, ln_u) - q(1.0, 0.0))
        }
    }
}

impl Biviscous {
    /// (r₁, r₂) from the root of the cubic and the integrals, without the table.
    pub fn exact_load_ratios(&self, a: f64) -> (f64, f64) {
        let eps = self.epsilon;
        let a_core = 2.0 * eps;
        if a <= a_core {
            let r = 1.0 / eps;
            return (r, r);
        }
        if a > 1e12 {
            // Newtonian asymptote, r₁ = 1 + 9β/(2A) + O(A⁻²).
            return (1.0 + 4.5 * (1.0 - eps) / a, 1.0);
        }
        let v = self.core_border_offset(a - a_core);
        let (i1, i2) = self.yielded_integrals(v);
        let core = (4.0 / 3.0) * eps * eps;
        let a3 = a * a * a;
        (6.0 * (core + i1) / a3, 6.0 * (core + i2) / a3)
    }
}

impl FlowLaw for Biviscous {
    #[inline]
    fn load_ratios(&self, a: f64) -> (f64, f64) {
        let d = a - 2.0 * self.epsilon;
        if d > 0.0 {
            if let Some(r) = self.table.lookup(d) {
                return r;
            }
        }
        self.exact_load_ratios(a)
    }
    fn core_border(&self) -> Option<f64> {
        Some(2.0 * self.epsilon)
    }
    fn jumps_at_arc_ends(&self) -> bool {
        false
    }
}

impl Bingham {
    pub fn new() -> Self {
        Bingham {
            inner: Biviscous::new(0.0),
        }
    }
}

impl Default for Bingham {
    fn default() -> Self {
        Self::new()
    }
}

impl FlowLaw for Bingham {
    fn load_ratios(&self, a: f64) -> (f64, f64) {
        if a <= 0.0 {
            return (f64::INFINITY, f64::INFINITY);
        }
        self.inner.load_ratios(a)
    }
    fn core_border(&self) -> Option<f64> {
        None
    }
    fn jumps_at_arc_ends(&self) -> bool {
        true
    }
}

/// The flow law chosen by the model (static dispatch inside the quadrature loop).
#[derive(Debug, Clone)]
pub enum FlowLawKind {
    Newtonian(Newtonian),
    Biviscous(Biviscous),
    Bingham(Bingham),
}
