//! The biviscous load ratios tabulated over A − 2ε (docs/theory/film.md §6): bit arithmetic and two Clenshaw sums per lookup.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

/// Octaves of d = A − 2ε covered by the table: 2^-110 (the core limit to 1e-26) to
/// 2^41 (past it the Newtonian asymptote holds to 1e-12).
pub(super) const TABLE_MIN_EXPONENT: i32 = -110;
pub(super) const TABLE_MAX_EXPONENT: i32 = 41;
/// Each octave is cut into 2^TABLE_SUB_BITS equal pieces of the mantissa.
pub(super) const TABLE_SUB_BITS: u32 = 5;
/// Chebyshev coefficients per piece and ratio.
pub(super) const TABLE_DEGREE: usize = 7;

/// r₁ and r₂ depend on A alone (for a given ε), so one table serves every angle, film
/// thickness and current. Each 32nd of an octave of d = A − 2ε holds a Chebyshev series
/// in the mantissa: the lookup is bit arithmetic and two Clenshaw sums, no root and no
/// logarithm (the exact cubic root and integrals were 58 % of a run-up at 1 A). Short
/// pieces keep the degree, hence each sum's dependent chain, short: degree 7 holds 1e-12.
#[derive(Debug)]
pub(super) struct LoadTable {
    coefficients: Vec<[[f64; TABLE_DEGREE]; 2]>,
}

impl LoadTable {
    /// A placeholder until the law that needs the table has built it.
    pub(super) fn empty() -> Self {
        LoadTable {
            coefficients: Vec::new(),
        }
    }

    pub(super) fn build(exact: impl Fn(f64) -> (f64, f64)) -> Self {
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
    pub(super) fn lookup(&self, d: f64) -> Option<(f64, f64)> {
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
pub(super) fn shared_table(epsilon: f64, build: impl FnOnce() -> LoadTable) -> Arc<LoadTable> {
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
