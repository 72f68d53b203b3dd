//! Film force of one MR squeeze film damper (docs/theory/film.md): short damper, cavitated,
//! biviscous oil whose knee stress follows the local magnetic field.
//!
//! The axial problem is solved in closed form (docs/theory/film.md §6; the equation
//! numbers are that page's). Write ζ = Z/κ with
//! κ = τ_C h² / (12 η q), q = −ḣ > 0, and u = −p' h / (2 τ_C) (u = 1 on the core
//! border, eq. (5.3)). Then eq. (5.1) is u = ζ/(2ε) and eq. (5.2), integrated once,
//! becomes ζ = g(u) = 2u − 3β + β/u² with ε = η/η_C, β = 1 − ε. The load per unit
//! arc, W = ∫₀^{L/2} p dZ = −∫ Z p' dZ, is then a function of the single number
//! A = L/(2κ) = 6 η q L / (τ_C h²):
//!
//!   W    = η q L³/(2h³) · r₁(A),  r₁ = 6Φ/A³,  Φ(A)  = ∫₀^A ζ u dζ
//!   ∂W/∂q = η L³/(2h³) · r₂(A),   r₂ = 6Φ₂/A³, Φ₂(A) = ∫₀^A ζ² u'(ζ) dζ
//!
//! r₁ = r₂ = 1 is the Newtonian damper, r₁ = r₂ = 1/ε the all-core damper.
//! Across the core border (A = 2ε) Φ is C¹ but the root u − 1 grows like √(A − 2ε),
//! so the arc is split there and the yielded part is mapped by a cosine
//! substitution that makes the integrand smooth at both ends.

use crate::error::{MrsfdError, Result};
use crate::model::{FilmModel, Model, VACUUM_PERMEABILITY};
use crate::roots::falling_zero;
use gauss_quad::GaussLegendre;
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::{Arc, Mutex, OnceLock};

/// Force of one damper on the journal and its Jacobians with respect to the journal
/// velocity, `jacobian[i][j] = ∂F_i/∂v_j` (symmetric, negative semi-definite), and
/// position, `position_jacobian[i][j] = ∂F_i/∂r_j` (symmetric).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilmForce {
    pub force: [f64; 2],
    pub jacobian: [[f64; 2]; 2],
    pub position_jacobian: [[f64; 2]; 2],
}

impl FilmForce {
    pub const ZERO: FilmForce = FilmForce {
        force: [0.0; 2],
        jacobian: [[0.0; 2]; 2],
        position_jacobian: [[0.0; 2]; 2],
    };
}

/// Numbers of quadrature points over the squeezed half circle, for a journal within
/// 0.1 c of the centre; further out both grow with the eccentricity (`Film::rules`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FilmQuadrature {
    /// Gauss–Legendre points over the yielded (or whole) arc, after the cosine map.
    pub arc_points: usize,
    /// Gauss–Legendre points over each all-core strip at the ends of the arc.
    pub edge_points: usize,
}

impl Default for FilmQuadrature {
    fn default() -> Self {
        // Against 200 + 32 points on random journal states: ≤ 5e-9 out to 0.95 c
        // (tests/film_properties.rs). 32 arc points would hold 2e-8, but their film Jacobian
        // is 5e-3 off at small currents (40: 2e-3), which the journal Newton pays for in
        // iterations.
        FilmQuadrature {
            arc_points: 40,
            edge_points: 8,
        }
    }
}

impl FilmQuadrature {
    pub fn validate(&self) -> Result<()> {
        if !(4..=400).contains(&self.arc_points) {
            return Err(MrsfdError::invalid(
                "options.arc_points",
                self.arc_points,
                "an integer from 4 to 400",
            ));
        }
        if !(1..=64).contains(&self.edge_points) {
            return Err(MrsfdError::invalid(
                "options.edge_points",
                self.edge_points,
                "an integer from 1 to 64",
            ));
        }
        Ok(())
    }
}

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
const SERIES_TERMS: usize = 40;
/// Below this offset v = u − 1 the series is used (0.35^40 < 1e-18); above it the closed
/// forms, whose cancellation then costs at most two digits.
const SERIES_LIMIT: f64 = 0.35;

/// The bilinear oil of docs/theory/film.md §4, ε = η/η_C.
#[derive(Debug, Clone)]
pub struct Biviscous {
    pub epsilon: f64,
    /// Coefficients of ∫₀^v (1+s) g g' ds and ∫₀^v g² ds in powers v^{k+1}.
    series: [[f64; SERIES_TERMS]; 2],
    /// (r₁, r₂) tabulated over d = A − 2ε, shared by clones.
    table: Arc<LoadTable>,
}

/// Octaves of d = A − 2ε covered by the table: 2^-110 (the core limit to 1e-26) to
/// 2^41 (past it the Newtonian asymptote holds to 1e-12).
const TABLE_MIN_EXPONENT: i32 = -110;
const TABLE_MAX_EXPONENT: i32 = 41;
/// Each octave is cut into 2^TABLE_SUB_BITS equal pieces of the mantissa.
const TABLE_SUB_BITS: u32 = 5;
/// Chebyshev coefficients per piece and ratio.
const TABLE_DEGREE: usize = 7;

/// r₁ and r₂ depend on A alone (for a given ε), so one table serves every angle, film
/// thickness and current. Each 32nd of an octave of d = A − 2ε holds a Chebyshev series
/// in the mantissa: the lookup is bit arithmetic and two Clenshaw sums, no root and no
/// logarithm (the exact cubic root and integrals were 58 % of a run-up at 1 A). Short
/// pieces keep the degree, hence each sum's dependent chain, short: degree 7 holds 1e-12.
#[derive(Debug)]
struct LoadTable {
    coefficients: Vec<[[f64; TABLE_DEGREE]; 2]>,
}

impl LoadTable {
    fn build(exact: impl Fn(f64) -> (f64, f64)) -> Self {
        let n = TABLE_DEGREE;
        let pieces = 1usize << TABLE_SUB_BITS;
        let coefficients = (TABLE_MIN_EXPONENT..TABLE_MAX_EXPONENT)
            .flat_map(|e| (0..pieces).map(move |k| (e, k)))
            .map(|(e, k)| {
                let scale = 2f64.powi(e);
                let width = 1.0 / pieces as f64;
                let centre = 1.0 + (k as f64 + 0.5) * width;
                let mut values = [[0.0; TABLE_DEGREE]; 2];
                for (j, (v1, v2)) in {
                    let [a, b] = &mut values;
                    a.iter_mut().zip(b.iter_mut())
                }
                .enumerate()
                {
                    let t = (PI * (j as f64 + 0.5) / n as f64).cos();
                    (*v1, *v2) = exact(scale * (centre + 0.5 * width * t));
                }
                let mut c = [[0.0; TABLE_DEGREE]; 2];
                for (cr, vr) in c.iter_mut().zip(values.iter()) {
                    for (k, ck) in cr.iter_mut().enumerate() {
                        let sum: f64 = (0..n)
                            .map(|j| vr[j] * (PI * k as f64 * (j as f64 + 0.5) / n as f64).cos())
                            .sum();
                        *ck = sum * if k == 0 { 1.0 } else { 2.0 } / n as f64;
                    }
                }
                c
            })
            .collect();
        LoadTable { coefficients }
    }

    /// (r₁, r₂) at d, or None outside the tabulated octaves.
    #[inline]
    fn lookup(&self, d: f64) -> Option<(f64, f64)> {
        const MANTISSA: u64 = 0x000f_ffff_ffff_ffff;
        let bits = d.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i32 - 1023;
        if !(TABLE_MIN_EXPONENT..TABLE_MAX_EXPONENT).contains(&exponent) {
            return None;
        }
        // The top TABLE_SUB_BITS of the mantissa pick the piece; the rest, read as a
        // mantissa of [1, 2), is the position inside it.
        let piece = ((bits & MANTISSA) >> (52 - TABLE_SUB_BITS)) as usize;
        let inside = f64::from_bits(((bits << TABLE_SUB_BITS) & MANTISSA) | 0x3ff0_0000_0000_0000);
        let t = 2.0 * inside - 3.0;
        let index = (((exponent - TABLE_MIN_EXPONENT) as usize) << TABLE_SUB_BITS) | piece;
        let c = &self.coefficients[index];
        let clenshaw = |c: &[f64; TABLE_DEGREE]| {
            let (mut b1, mut b2) = (0.0, 0.0);
            for &ck in c[1..].iter().rev() {
                let b0 = 2.0 * t * b1 - b2 + ck;
                b2 = b1;
                b1 = b0;
            }
            t * b1 - b2 + c[0]
        };
        Some((clenshaw(&c[0]), clenshaw(&c[1])))
    }
}

/// The table for ε, built once per process: it depends on ε alone (34k exact ratios;
/// built per run, the earlier 20-degree octave table was ~10 % of an objective).
fn shared_table(epsilon: f64, build: impl FnOnce() -> LoadTable) -> Arc<LoadTable> {
    // A sweep over many oils must not grow this without bound.
    const KEEP: usize = 64;
    static TABLES: OnceLock<Mutex<HashMap<u64, Arc<LoadTable>>>> = OnceLock::new();
    let tables = TABLES.get_or_init(Default::default);
    let key = epsilon.to_bits();
    if let Some(table) = tables.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return table.clone();
    }
    // Built outside the lock: two threads may both build it, with the same result.
    let table = Arc::new(build());
    let mut guard = tables.lock().unwrap_or_else(|e| e.into_inner());
    if guard.len() >= KEEP {
        guard.clear();
    }
    guard.entry(key).or_insert(table).clone()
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
            table: Arc::new(LoadTable {
                coefficients: Vec::new(),
            }),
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

/// One damper's film, ready to evaluate (geometry, oil and quadrature rules).
#[derive(Debug, Clone)]
pub struct Film {
    radius: f64,
    length: f64,
    clearance: f64,
    viscosity: f64,
    core_viscosity: f64,
    /// k_y (k_B μ_0 μ_MR)^{n_y}: τ_y = this · (I/h)^{n_y}.
    yield_scale: f64,
    yield_exponent: f64,
    law: FlowLawKind,
    quadrature: FilmQuadrature,
    /// The rules of each level of the eccentricity ladder, fetched on first use.
    rules: [OnceLock<Arc<Rules>>; RULE_LEVELS],
}

/// Unit-interval rules (node in [0, 1], weight) for the arc after 0, 1 and 2 cosine
/// maps, and for the all-core strips; and the arc rules laid on the whole half circle
/// θ ∈ [−π/2, π/2] as ((sin θ, cos θ), weight), whose angles never move. (Most calls of a
/// run-up integrate the whole half circle: at 0 A, or with the core everywhere.)
#[derive(Debug)]
struct Rules {
    arc: [Vec<(f64, f64)>; 3],
    edge: Vec<(f64, f64)>,
    half_circle: [Vec<((f64, f64), f64)>; 3],
}

/// Eccentricity up to which the base rules serve.
const BASE_ECCENTRICITY: f64 = 0.1;
/// The points grow as (pole distance ratio)^GROWTH: the measured need, less than the
/// bound's exponent 1 (random states, fixed rules, 1e-8: 32 points at 0.1 c, 40 at 0.3 c,
/// 48 at 0.5 c, ~70 at 0.75 c, ~100 at 0.85 c).
const GROWTH: f64 = 0.7;
/// Levels of rules, each 2^{1/4} times the points of the one before (16× at the top).
const RULE_LEVELS: usize = 17;

/// Rules for `quadrature` at ladder `level`, built once per process.
fn shared_rules(quadrature: FilmQuadrature, level: usize) -> Arc<Rules> {
    // Up to ~0.8 MB each at the top level: a bounded few.
    const KEEP: usize = 64;
    type Key = (usize, usize, usize);
    static RULES: OnceLock<Mutex<HashMap<Key, Arc<Rules>>>> = OnceLock::new();
    let rules = RULES.get_or_init(Default::default);
    let key = (quadrature.arc_points, quadrature.edge_points, level);
    if let Some(r) = rules.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return r.clone();
    }
    let grow = |n: usize| ((n as f64) * 2f64.powf(level as f64 / 4.0)).round() as usize;
    let (arc, edge) = (grow(quadrature.arc_points), grow(quadrature.edge_points));
    let rules_on_arc = [0, 1, 2].map(|depth| unit_rule(arc, depth));
    let half_circle = rules_on_arc.clone().map(|rule| {
        rule.iter()
            .map(|&(t, w)| ((PI * t - FRAC_PI_2).sin_cos(), PI * w))
            .collect()
    });
    let built = Arc::new(Rules {
        arc: rules_on_arc,
        edge: unit_rule(edge, 0),
        half_circle,
    });
    let mut guard = rules.lock().unwrap_or_else(|e| e.into_inner());
    if guard.len() >= KEEP {
        guard.clear();
    }
    guard.entry(key).or_insert(built).clone()
}

/// Which side of the velocity direction the arc end lies on.
#[derive(Clone, Copy)]
enum ArcEnd {
    Trailing,
    Leading,
}

impl Film {
    /// The film of `model`'s damper. Returns None for models without a film (no film, rigid).
    pub fn new(model: &Model, quadrature: FilmQuadrature) -> Result<Option<Self>> {
        quadrature.validate()?;
        let f = &model.fluid;
        let eps = f.viscosity_pa_s / f.core_viscosity_pa_s;
        let law = match model.damper.film_model {
            FilmModel::Biviscous => FlowLawKind::Biviscous(Biviscous::new(eps)),
            FilmModel::Newtonian => FlowLawKind::Newtonian(Newtonian),
            FilmModel::Bingham => FlowLawKind::Bingham(Bingham::new()),
            FilmModel::NoFilm | FilmModel::Rigid => return Ok(None),
        };
        let field = f.damper_design_parameter * VACUUM_PERMEABILITY * f.relative_permeability;
        Ok(Some(Film {
            radius: 0.5 * model.damper.gap_diameter_m,
            length: model.damper.length_m,
            clearance: model.damper.clearance_m,
            viscosity: f.viscosity_pa_s,
            core_viscosity: f.core_viscosity_pa_s,
            yield_scale: f.yield_stress_coefficient_pa * field.powf(f.yield_stress_exponent),
            yield_exponent: f.yield_stress_exponent,
            law,
            quadrature,
            rules: Default::default(),
        }))
    }

    pub fn quadrature(&self) -> FilmQuadrature {
        self.quadrature
    }

    /// The rules for a journal at `eccentricity` = |r|/c. The film's 1/h³ has poles at
    /// ± i arccosh(c/|r|) from the thinnest film, and a Gauss rule's error falls like
    /// exp(−2 n × pole distance / interval): so past 0.1 c the points grow as
    /// (arccosh(10) / arccosh(c/|r|))^GROWTH, in steps of 2^{1/4}. (Measured on random
    /// states: a fixed rule lost six digits between 0.1 c and 0.85 c; the ladder keeps them.)
    fn rules(&self, eccentricity: f64) -> &Rules {
        let level = if eccentricity <= BASE_ECCENTRICITY {
            0
        } else {
            let ratio = (1.0 / BASE_ECCENTRICITY).acosh() / (1.0 / eccentricity).acosh();
            ((4.0 * GROWTH * ratio.log2()).ceil() as usize).min(RULE_LEVELS - 1)
        };
        self.rules[level].get_or_init(|| shared_rules(self.quadrature, level))
    }

    pub fn clearance(&self) -> f64 {
        self.clearance
    }

    /// Knee shear stress τ_C at film thickness h and current I (docs/theory/film.md §4).
    pub fn knee_stress(&self, current: f64, h: f64) -> f64 {
        let tau_y = self.yield_scale * (current.abs() / h).powf(self.yield_exponent);
        match &self.law {
            FlowLawKind::Biviscous(b) => tau_y / (1.0 - b.epsilon),
            _ => tau_y,
        }
    }

    /// Axial load W = ∫₀^{L/2} p dZ at one angle, for film thickness h and squeeze rate q = −ḣ.
    pub fn axial_load(&self, current: f64, h: f64, q: f64) -> f64 {
        if q <= 0.0 {
            return 0.0;
        }
        let base = self.viscosity * self.length.powi(3) / (2.0 * h * h * h);
        let tau_c = self.knee_stress(current, h);
        let a = 6.0 * self.viscosity * q * self.length / (tau_c * h * h);
        let r1 = match &self.law {
            FlowLawKind::Newtonian(l) => l.load_ratios(a).0,
            FlowLawKind::Biviscous(l) if tau_c > 0.0 => l.load_ratios(a).0,
            FlowLawKind::Biviscous(_) => 1.0,
            FlowLawKind::Bingham(l) if tau_c > 0.0 => {
                if a.is_finite() {
                    l.load_ratios(a).0
                } else {
                    1.0
                }
            }
            FlowLawKind::Bingham(_) => 1.0,
        };
        base * q * r1
    }

    /// Force of one damper on the journal at `position` (y_D, z_D) moving at `velocity`.
    pub fn force(&self, current: f64, position: [f64; 2], velocity: [f64; 2]) -> Result<FilmForce> {
        if !position.iter().chain(&velocity).all(|v| v.is_finite()) {
            return Err(MrsfdError::invalid(
                "journal state",
                format!("position {position:?} m, velocity {velocity:?} m/s"),
                "finite numbers",
            ));
        }
        let radius = position[0].hypot(position[1]);
        if radius >= self.clearance {
            return Err(MrsfdError::Contact {
                time_s: f64::NAN,
                y_d_m: position[0],
                z_d_m: position[1],
                radius_m: radius,
                clearance_m: self.clearance,
            });
        }
        let tau_c0 = self.knee_stress(current, 1.0);
        let f = match &self.law {
            FlowLawKind::Biviscous(_) | FlowLawKind::Bingham(_) if tau_c0 == 0.0 => {
                self.arc_force(&Newtonian, 0.0, position, velocity)
            }
            FlowLawKind::Newtonian(l) => self.arc_force(l, 0.0, position, velocity),
            FlowLawKind::Biviscous(l) => self.arc_force(l, tau_c0, position, velocity),
            FlowLawKind::Bingham(l) => self.arc_force(l, tau_c0, position, velocity),
        }?;
        // A state so extreme that the force overflows (a run blowing up, a wild input) is an
        // error the caller can act on (the integrator shortens its step), never a NaN.
        let finite = f.force.iter().all(|v| v.is_finite())
            && f.jacobian.iter().flatten().all(|v| v.is_finite())
            && f.position_jacobian.iter().flatten().all(|v| v.is_finite());
        if !finite {
            return Err(MrsfdError::invalid(
                "journal state",
                format!("position {position:?} m, velocity {velocity:?} m/s, current {current} A"),
                "a state whose film force is finite",
            ));
        }
        Ok(f)
    }

    /// Linearization at zero journal velocity, used only to start the journal solve:
    /// the mean of the two half-circle operators, −R η_eff L³/2 ∫₀^{2π} n nᵀ/h³ dφ.
    fn rest_jacobian(&self, eta_eff: f64, position: [f64; 2]) -> [[f64; 2]; 2] {
        const N: usize = 32;
        let mut j = [[0.0; 2]; 2];
        let scale = -self.radius * eta_eff * self.length.powi(3) * 0.5;
        for k in 0..N {
            let phi = 2.0 * PI * (k as f64) / (N as f64);
            let (s, c) = phi.sin_cos();
            let h = self.clearance - position[0] * c - position[1] * s;
            let w = scale * (2.0 * PI / N as f64) / (h * h * h);
            j[0][0] += w * c * c;
            j[0][1] += w * c * s;
            j[1][1] += w * s * s;
        }
        j[1][0] = j[0][1];
        j
    }

    fn arc_force<L: FlowLaw>(
        &self,
        law: &L,
        tau_c0: f64,
        position: [f64; 2],
        velocity: [f64; 2],
    ) -> Result<FilmForce> {
        let speed = velocity[0].hypot(velocity[1]);
        if speed == 0.0 {
            if law.jumps_at_arc_ends() {
                return Err(MrsfdError::invalid(
                    "journal velocity",
                    0.0,
                    "non-zero for the Bingham film (its force is set-valued at rest)",
                ));
            }
            let eta_eff = if law.core_border().is_some() {
                self.core_viscosity
            } else {
                self.viscosity
            };
            return Ok(FilmForce {
                force: [0.0; 2],
                jacobian: self.rest_jacobian(eta_eff, position),
                position_jacobian: [[0.0; 2]; 2],
            });
        }
        let vhat = [velocity[0] / speed, velocity[1] / speed];
        let that = [-vhat[1], vhat[0]];
        let r_along = position[0] * vhat[0] + position[1] * vhat[1];
        let r_across = position[0] * that[0] + position[1] * that[1];

        // A(θ) = a0 cos θ h^{n_y − 2} with θ measured from the velocity direction.
        let a0 = if tau_c0 > 0.0 {
            6.0 * self.viscosity * speed * self.length / tau_c0
        } else {
            f64::INFINITY
        };
        let h_at = |theta: f64| {
            let (s, c) = theta.sin_cos();
            self.clearance - r_along * c - r_across * s
        };

        // Split the arc where the core border reaches the end plane.
        let (mut sigma_trailing, mut sigma_leading) = (0.0, 0.0);
        let mut whole_arc_core = false;
        let m = self.yield_exponent - 2.0;
        let eccentricity = position[0].hypot(position[1]) / self.clearance;
        // With the core at the centre but not certain everywhere, and no single peak of A
        // to split about, the half circle is summed unsplit with every angle tested.
        let mut unsplit = false;
        if let Some(a_border) = law.core_border() {
            // The yielded part of the arc lies about the largest A: the centre θ = 0 unless
            // the journal sits off the velocity direction and the film is near its core
            // threshold there (then A peaks towards the thinner film).
            let mut peak = 0.0;
            let mut a_peak = a0 * h_at(0.0).powf(m);
            if a_peak <= a_border {
                let h_extreme = self.clearance * (1.0 - eccentricity.copysign(-m));
                if a0 * h_extreme.powf(m) > a_border {
                    if m < 0.0 {
                        // One peak on the arc for n_y < 2 (scanned: m from −1.9 to −0.5,
                        // eccentricity to 0.99). For n_y > 2 ln A can dip at the centre
                        // between two peaks.
                        peak = self.largest_load_parameter_angle(r_along, r_across, eccentricity);
                        a_peak = a0 * peak.cos() * h_at(peak).powf(m);
                    } else {
                        unsplit = true;
                    }
                }
            }
            if unsplit {
                // Summed unsplit below.
            } else if a_peak <= a_border {
                whole_arc_core = true;
            } else {
                sigma_trailing = self.core_border_angle(
                    a0,
                    a_border,
                    r_along,
                    r_across,
                    ArcEnd::Trailing,
                    FRAC_PI_2 + peak,
                );
                sigma_leading = self.core_border_angle(
                    a0,
                    a_border,
                    r_along,
                    r_across,
                    ArcEnd::Leading,
                    FRAC_PI_2 - peak,
                );
            }
        }

        // Inside the core the ratios are constant: those points need neither the knee
        // stress (a pow) nor the table. The end strips are certain core while ln A =
        // ln sin σ + m ln h + const rises from the arc end (σ = 0), which holds while
        // cot σ > |m| ε/(1 − ε) with ε = |r|/c and m = n_y − 2; past that the strip points
        // are tested like the rest. (Skipping on one angle's test alone was 2.5e-2 off at
        // 0.7 c: tests/film_properties.rs.)
        let core_ratios = law
            .core_border()
            .map(|a_border| law.load_ratios(0.5 * a_border));
        let strip_is_core = |sigma: f64| {
            sigma < FRAC_PI_2 && sigma.tan() * m.abs() * eccentricity < 1.0 - eccentricity
        };
        let half_eta_l3 = 0.5 * self.viscosity * self.length.powi(3);
        let mut acc = Accumulator::default();
        // One angle, given as (sin θ, cos θ), with its weight and whether it is certain core;
        // one division and one power per angle.
        let mut add = |(s, c): (f64, f64), weight: f64, in_core: bool| {
            let n = [vhat[0] * c + that[0] * s, vhat[1] * c + that[1] * s];
            let h = self.clearance - position[0] * n[0] - position[1] * n[1];
            let q = speed * c;
            let inv_h = 1.0 / h;
            // W = η L³ q r₁(A) / (2 h³), A = a0 cos θ h^{n_y − 2}.
            let base = half_eta_l3 * inv_h * inv_h * inv_h;
            let (r1, r2) = match core_ratios {
                Some(ratios) if in_core => ratios,
                _ if tau_c0 > 0.0 => law.load_ratios(a0 * c * h.powf(m)),
                _ => (1.0, 1.0),
            };
            // ∂W/∂h at fixed q: base ∝ h⁻³, A ∝ h^{n_y − 2}, and A r₁'(A) = r₂ − r₁
            // (from ∂W/∂q = base r₂).
            let load = base * q * r1;
            let load_per_h = (-3.0 * load + base * q * (r2 - r1) * m) * inv_h;
            acc.add(n, weight * load, weight * base * r2, weight * load_per_h);
        };

        let theta_lo = -FRAC_PI_2 + sigma_trailing;
        let theta_hi = FRAC_PI_2 - sigma_leading;
        let rules = self.rules(eccentricity);
        if whole_arc_core || unsplit || law.core_border().is_none() {
            // Smooth, or (Bingham) a square-root edge: one map at most.
            let depth = usize::from(law.jumps_at_arc_ends());
            for &(trig, w) in &rules.half_circle[depth] {
                add(trig, w, whole_arc_core);
            }
        } else {
            on_interval(&rules.arc[2], theta_lo, theta_hi, &mut |t, w| {
                add(t.sin_cos(), w, false)
            });
            let trailing_core = strip_is_core(sigma_trailing);
            on_interval(&rules.edge, -FRAC_PI_2, theta_lo, &mut |t, w| {
                add(t.sin_cos(), w, trailing_core)
            });
            let leading_core = strip_is_core(sigma_leading);
            on_interval(&rules.edge, theta_hi, FRAC_PI_2, &mut |t, w| {
                add(t.sin_cos(), w, leading_core)
            });
        }

        let scale = -2.0 * self.radius;
        // ∂h/∂r = −n, so ∂F/∂r = −scale Σ w ∂W/∂h n nᵀ (the arc turns with v only).
        let mut out = FilmForce {
            force: [scale * acc.fy, scale * acc.fz],
            jacobian: [
                [scale * acc.jyy, scale * acc.jyz],
                [scale * acc.jyz, scale * acc.jzz],
            ],
            position_jacobian: [
                [-scale * acc.pyy, -scale * acc.pyz],
                [-scale * acc.pyz, -scale * acc.pzz],
            ],
        };
        if law.jumps_at_arc_ends() {
            // The arc turns with the velocity and the load is finite at its ends:
            // ∂/∂v of the moving limits adds −2R (W₊ + W₋) t tᵀ / |v|.
            let plug =
                |h: f64| tau_c0 * h.powf(-self.yield_exponent) * self.length.powi(2) / (4.0 * h);
            let w_ends = plug(self.clearance - r_across) + plug(self.clearance + r_across);
            let k = scale * w_ends / speed;
            out.jacobian[0][0] += k * that[0] * that[0];
            out.jacobian[0][1] += k * that[0] * that[1];
            out.jacobian[1][0] += k * that[0] * that[1];
            out.jacobian[1][1] += k * that[1] * that[1];
        }
        Ok(out)
    }

    /// The angle of the largest load parameter A(θ) ∝ cos θ h(θ)^{n_y − 2} on the arc (one
    /// peak, n_y < 2): the root of d ln A/dθ = −tan θ + m h'/h. As |m h'/h| ≤ |m| ε/(1 − ε),
    /// the root lies within atan(|m| ε/(1 − ε)) of the centre.
    fn largest_load_parameter_angle(&self, r_along: f64, r_across: f64, eccentricity: f64) -> f64 {
        let m = self.yield_exponent - 2.0;
        let slope = |theta: f64| {
            let (s, c) = theta.sin_cos();
            let h = self.clearance - r_along * c - r_across * s;
            let dh = r_along * s - r_across * c;
            -s / c + m * dh / h
        };
        let reach = (m.abs() * eccentricity / (1.0 - eccentricity)).atan();
        let (a, b) = if slope(0.0) > 0.0 {
            (0.0, reach)
        } else {
            (-reach, 0.0)
        };
        let (fa, fb) = (slope(a), slope(b));
        if fa <= 0.0 {
            return a;
        }
        if fb >= 0.0 {
            return b;
        }
        falling_zero(a, b, fa, fb, slope)
    }

    /// Distance σ from an arc end to where A(θ) = a_border, by safeguarded Newton
    /// on ln A − ln a_border, which is close to linear in ln σ near the end.
    fn core_border_angle(
        &self,
        a0: f64,
        a_border: f64,
        r_along: f64,
        r_across: f64,
        end: ArcEnd,
        bracket_end: f64,
    ) -> f64 {
        let sign = match end {
            ArcEnd::Trailing => -1.0,
            ArcEnd::Leading => 1.0,
        };
        let m = self.yield_exponent - 2.0;
        // θ = sign (π/2 − σ): cos θ = sin σ, sin θ = sign cos σ.
        let f_df = |sigma: f64| {
            let (s, c) = sigma.sin_cos();
            let h = self.clearance - r_along * s - r_across * sign * c;
            let dh = -r_along * c + r_across * sign * s;
            let f = s.ln() + m * h.ln() + (a0 / a_border).ln();
            let df = c / s + m * dh / h;
            (f, df)
        };
        let (mut lo, mut hi) = (0.0_f64, bracket_end);
        let h_end = self.clearance - r_across * sign;
        let mut sigma = ((a_border / a0) * h_end.powf(-m))
            .min(1.0)
            .asin()
            .clamp(1e-300, 0.5 * bracket_end);
        for _ in 0..100 {
            let (f, df) = f_df(sigma);
            if f == 0.0 {
                return sigma;
            }
            if f > 0.0 {
                hi = sigma;
            } else {
                lo = sigma;
            }
            // A Newton step onto a bracket end is kept: the end may be the root itself
            // (f rounds to 0 there), and bisecting towards it would never stop.
            let mut next = sigma - f / df;
            if !(next >= lo && next <= hi && next.is_finite()) {
                next = 0.5 * (lo + hi);
            }
            // f carries the rounding of three logarithms (~1e-15): 1e-13 is its floor.
            if (next - sigma).abs() <= 1e-13 * sigma + 1e-300 || hi - lo <= 1e-13 * hi {
                return next;
            }
            sigma = next;
        }
        sigma
    }
}

#[derive(Default)]
struct Accumulator {
    fy: f64,
    fz: f64,
    jyy: f64,
    jyz: f64,
    jzz: f64,
    pyy: f64,
    pyz: f64,
    pzz: f64,
}

impl Accumulator {
    /// One point: its load W, ∂W/∂q and ∂W/∂h (quadrature weight included).
    #[inline]
    fn add(&mut self, n: [f64; 2], load: f64, load_rate: f64, load_per_h: f64) {
        self.fy += load * n[0];
        self.fz += load * n[1];
        self.jyy += load_rate * n[0] * n[0];
        self.jyz += load_rate * n[0] * n[1];
        self.jzz += load_rate * n[1] * n[1];
        self.pyy += load_per_h * n[0] * n[0];
        self.pyz += load_per_h * n[0] * n[1];
        self.pzz += load_per_h * n[1] * n[1];
    }
}

/// Gauss–Legendre on [0, 1] after `depth` nested maps t ↦ (1 − cos πt)/2.
/// One map turns (θ − a)^{k/2} end behaviour smooth (the Bingham plug edge); two
/// also resolve the ε²-thin layer past the biviscous core border, where u − 1
/// turns from linear to square-root growth (measured: 24 points give 3e-6 with
/// one map and 1e-8 with two on the eccentric reference cases). The maps do not
/// depend on the segment, so they are applied once here.
fn unit_rule(n: usize, depth: u32) -> Vec<(f64, f64)> {
    GaussLegendre::new(n.try_into().unwrap())
        .iter()
        .map(|(x, w)| {
            let mut t = 0.5 * (x + 1.0);
            let mut jac = 0.5 * w;
            for _ in 0..depth {
                let (s, c) = (PI * t).sin_cos();
                jac *= 0.5 * PI * s;
                t = 0.5 * (1.0 - c);
            }
            (t, jac)
        })
        .collect()
}

/// A unit-interval rule on [a, b].
#[inline]
fn on_interval(rule: &[(f64, f64)], a: f64, b: f64, add: &mut impl FnMut(f64, f64)) {
    if b <= a {
        return;
    }
    let length = b - a;
    for &(t, w) in rule {
        add(a + length * t, w * length);
    }
}
