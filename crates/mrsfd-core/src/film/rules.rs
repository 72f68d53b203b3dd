//! Quadrature rules over the squeezed arc (docs/theory/film.md §7): Gauss–Legendre after cosine maps, grown with the eccentricity, built once per process.

use super::*;
use gauss_quad::GaussLegendre;
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::{Arc, Mutex, OnceLock};

/// Unit-interval rules (node in [0, 1], weight) for the arc after 0, 1 and 2 cosine
/// maps, and for the all-core strips; and the arc rules laid on the whole half circle
/// θ ∈ [−π/2, π/2] as ((sin θ, cos θ), weight), whose angles never move. (Most calls of a
/// run-up integrate the whole half circle: at 0 A, or with the core everywhere.)
#[derive(Debug)]
pub(super) struct Rules {
    pub(super) arc: [Vec<(f64, f64)>; 3],
    pub(super) edge: Vec<(f64, f64)>,
    pub(super) half_circle: [Vec<((f64, f64), f64)>; 3],
}

/// Eccentricity up to which the base rules serve.
pub(super) const BASE_ECCENTRICITY: f64 = 0.1;
/// The points grow as (pole distance ratio)^GROWTH: the measured need, less than the
/// bound's exponent 1 (random states, fixed rules, 1e-8: 32 points at 0.1 c, 40 at 0.3 c,
/// 48 at 0.5 c, ~70 at 0.75 c, ~100 at 0.85 c).
pub(super) const GROWTH: f64 = 0.7;
/// Levels of rules, each 2^{1/4} times the points of the one before (16× at the top).
pub(super) const RULE_LEVELS: usize = 17;

/// Rules for `quadrature` at ladder `level`, built once per process.
pub(super) fn shared_rules(quadrature: FilmQuadrature, level: usize) -> Arc<Rules> {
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

/// Gauss–Legendre on [0, 1] after `depth` nested maps t ↦ (1 − cos πt)/2.
/// One map turns (θ − a)^{k/2} end behaviour smooth (the Bingham plug edge); two
/// also resolve the ε²-thin layer past the biviscous core border, where u − 1
/// turns from linear to square-root growth (measured: 24 points give 3e-6 with
/// one map and 1e-8 with two on the eccentric reference cases). The maps do not
/// depend on the segment, so they are applied once here.
pub(super) fn unit_rule(n: usize, depth: u32) -> Vec<(f64, f64)> {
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
pub(super) fn on_interval(rule: &[(f64, f64)], a: f64, b: f64, add: &mut impl FnMut(f64, f64)) {
    if b <= a {
        return;
    }
    let length = b - a;
    for &(t, w) in rule {
        add(a + length * t, w * length);
    }
}
