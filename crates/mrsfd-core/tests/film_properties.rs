//! Tier 2, properties of the film force (docs/theory/film.md §9).

use mrsfd_core::film::{Biviscous, FlowLaw};
use mrsfd_core::{Film, FilmModel, FilmQuadrature, Model};
use proptest::prelude::*;
use std::f64::consts::TAU;

fn film_with(model: FilmModel, core_viscosity: f64) -> Film {
    let mut m = Model::article();
    m.damper.film_model = model;
    m.fluid.core_viscosity_pa_s = core_viscosity;
    Film::new(&m, FilmQuadrature::default()).unwrap().unwrap()
}

fn article_film() -> Film {
    film_with(FilmModel::Biviscous, 3000.0)
}

/// Random journal states: |r| < 0.85 c, speeds from 1e-5 to 0.3 m/s, currents 0–1 A.
fn journal_state() -> impl Strategy<Value = (f64, [f64; 2], [f64; 2])> {
    (
        0.0..1.0f64,
        0.0..0.85f64,
        0.0..6.3f64,
        -5.0..-0.5f64,
        0.0..6.3f64,
    )
        .prop_map(|(i, ecc, pa, lv, va)| {
            let c = 1e-3;
            let speed = 10f64.powf(lv);
            (
                i,
                [ecc * c * pa.cos(), ecc * c * pa.sin()],
                [speed * va.cos(), speed * va.sin()],
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The film only dissipates: F·v < 0 for any non-zero journal velocity.
    #[test]
    fn film_force_opposes_journal_velocity((i, r, v) in journal_state()) {
        let f = article_film().force(i, r, v).unwrap().force;
        prop_assert!(f[0] * v[0] + f[1] * v[1] < 0.0);
    }

    /// Rotating position and velocity together rotates the force with them.
    #[test]
    fn film_force_is_rotation_invariant((i, r, v) in journal_state(), alpha in 0.0..6.3f64) {
        let film = article_film();
        let (s, c) = alpha.sin_cos();
        let rot = |a: [f64; 2]| [c * a[0] - s * a[1], s * a[0] + c * a[1]];
        let f = film.force(i, r, v).unwrap().force;
        let g = film.force(i, rot(r), rot(v)).unwrap().force;
        let fr = rot(f);
        let scale = f[0].hypot(f[1]);
        prop_assert!((g[0] - fr[0]).hypot(g[1] - fr[1]) <= 1e-9 * scale);
    }

    /// The returned Jacobian is ∂F/∂v (central differences), and it is symmetric negative
    /// definite. ∂W/∂q has a thinner layer past the core border than W, so the formula is
    /// checked where the quadrature resolves it (160 points); at the default 40 points it is
    /// within 1 %, which is all the journal Newton iteration needs (it never sets accuracy).
    /// (1e-5: central differences straddle the core border, where F is only C¹ in v.)
    #[test]
    fn film_jacobian_matches_finite_differences((i, r, v) in journal_state()) {
        let mut m = Model::article();
        m.damper.film_model = FilmModel::Biviscous;
        let film = Film::new(&m, FilmQuadrature { arc_points: 160, edge_points: 8 }).unwrap().unwrap();
        let j = film.force(i, r, v).unwrap().jacobian;
        let j_default = article_film().force(i, r, v).unwrap().jacobian;
        let speed = v[0].hypot(v[1]);
        let h = 1e-6 * speed;
        for col in 0..2 {
            let (mut vp, mut vm) = (v, v);
            vp[col] += h;
            vm[col] -= h;
            let fp = film.force(i, r, vp).unwrap().force;
            let fm = film.force(i, r, vm).unwrap().force;
            for row in 0..2 {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                let scale = j[0][0].abs().max(j[1][1].abs());
                prop_assert!((fd - j[row][col]).abs() <= 1e-5 * scale,
                    "J[{row}][{col}] = {} vs FD {fd}", j[row][col]);
                prop_assert!((fd - j_default[row][col]).abs() <= 1e-2 * scale);
            }
        }
        prop_assert!(j[0][0] < 0.0 && j[1][1] < 0.0 && j[0][0] * j[1][1] - j[0][1] * j[1][0] > 0.0);
        prop_assert!((j[0][1] - j[1][0]).abs() <= 1e-12 * j[0][0].abs());
    }

    /// ∂F/∂r from the quadrature (∂W/∂h per angle) matches central differences in the
    /// journal position (on a fine rule, where the differences resolve it); symmetric.
    #[test]
    fn position_jacobian_matches_finite_differences((i, r, v) in journal_state()) {
        let mut m = Model::article();
        m.damper.film_model = FilmModel::Biviscous;
        let film = Film::new(&m, FilmQuadrature { arc_points: 160, edge_points: 16 }).unwrap().unwrap();
        let f = film.force(i, r, v).unwrap();
        let j = f.position_jacobian;
        // Steps along r stay on one rule of the eccentricity ladder (levels change at
        // radii, and a step of 1e-9 c across one is rare enough to skip).
        let h = 1e-9 * 1e-3;
        let scale = j[0][0].abs().max(j[1][1].abs()).max(j[0][1].abs());
        for col in 0..2 {
            let (mut rp, mut rm) = (r, r);
            rp[col] += h;
            rm[col] -= h;
            let fp = film.force(i, rp, v).unwrap().force;
            let fm = film.force(i, rm, v).unwrap().force;
            for row in 0..2 {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                prop_assert!((fd - j[row][col]).abs() <= 1e-4 * scale,
                    "∂F/∂r[{row}][{col}] = {} vs FD {fd}", j[row][col]);
            }
        }
        prop_assert!((j[0][1] - j[1][0]).abs() <= 1e-12 * scale);
    }
}

/// Pressure, its gradient and the flow are continuous at the core border (eq. (3)–(4)):
/// the load ratios r₁, r₂ are continuous at A = 2ε and so is the slope of r₁ A³ (Φ is C¹).
#[test]
fn axial_load_is_continuous_at_the_core_border() {
    let eps = 0.1 / 3000.0;
    let law = Biviscous::new(eps);
    let a = 2.0 * eps;
    for delta in [1e-6, 1e-8] {
        let (lo1, lo2) = law.load_ratios(a * (1.0 - delta));
        let (hi1, hi2) = law.load_ratios(a * (1.0 + delta));
        assert!((hi1 / lo1 - 1.0).abs() < 10.0 * delta, "r1 {lo1} vs {hi1}");
        assert!((hi2 / lo2 - 1.0).abs() < 10.0 * delta, "r2 {lo2} vs {hi2}");
    }
    // And at the film level: the load per angle across q_c = τ_C h² / (3 η_C L).
    let film = article_film();
    let (h, current) = (0.8e-3, 0.7);
    let qc = film.knee_stress(current, h) * h * h / (3.0 * 3000.0 * 0.05);
    let below = film.axial_load(current, h, qc * (1.0 - 1e-9));
    let above = film.axial_load(current, h, qc * (1.0 + 1e-9));
    assert!((above / below - 1.0).abs() < 1e-8, "{below} vs {above}");
}

/// The yielded root u of eq. (2) solves the cubic 2u³ − (3β + A)u² + β = 0 accurately
/// even where it nearly coincides with the core border (u → 1).
#[test]
fn core_border_offset_solves_the_cubic_without_cancellation() {
    let eps = 0.1 / 3000.0;
    let law = Biviscous::new(eps);
    for d in [1e-16, 1e-12, 1e-9, 1e-6, 1e-3, 0.1, 2.9, 3.5, 1e3, 1e8] {
        let v = law.core_border_offset(d);
        // G(v) = v(2ε + (3 + ε)v + 2v²)/(1 + v)² must equal d.
        let g = v * (2.0 * eps + (3.0 + eps) * v + 2.0 * v * v) / ((1.0 + v) * (1.0 + v));
        assert!((g / d - 1.0).abs() < 1e-13, "d = {d}: G(v) = {g}");
    }
}

/// I = 0 is exactly the Newtonian short damper; a small current tends to it.
#[test]
fn zero_current_is_the_newtonian_damper() {
    let newton = film_with(FilmModel::Newtonian, 3000.0);
    let biv = article_film();
    let (r, v) = ([3e-4, -2e-4], [0.01, 0.02]);
    let fnw = newton.force(0.0, r, v).unwrap().force;
    let f0 = biv.force(0.0, r, v).unwrap().force;
    assert_eq!(fnw, f0);
    let mut last = f64::INFINITY;
    for i in [1e-3, 1e-5, 1e-7] {
        let f = biv.force(i, r, v).unwrap().force;
        let rel = (f[0] - fnw[0]).hypot(f[1] - fnw[1]) / fnw[0].hypot(fnw[1]);
        assert!(rel < last, "I = {i}: {rel}");
        last = rel;
    }
    assert!(last < 1e-5, "{last}");
}

/// η_C → ∞ tends to the Bingham film.
#[test]
fn large_core_viscosity_tends_to_bingham() {
    let bingham = film_with(FilmModel::Bingham, 3000.0);
    let (r, v, i) = ([2e-4, 1e-4], [0.005, -0.01], 0.8);
    let fb = bingham.force(i, r, v).unwrap().force;
    let mut last = f64::INFINITY;
    for eta_c in [3e3, 3e5, 3e7] {
        let f = film_with(FilmModel::Biviscous, eta_c)
            .force(i, r, v)
            .unwrap()
            .force;
        let rel = (f[0] - fb[0]).hypot(f[1] - fb[1]) / fb[0].hypot(fb[1]);
        assert!(rel < last, "η_C = {eta_c}: {rel}");
        last = rel;
    }
    assert!(last < 1e-4, "{last}");
}

/// The squeezed region is exactly the half circle facing the velocity: a velocity
/// reversal swaps it for the other half, which for a centred journal just flips F.
#[test]
fn centred_journal_force_is_odd_in_velocity() {
    let film = article_film();
    let v = [0.003, 0.004];
    let f = film.force(0.6, [0.0, 0.0], v).unwrap().force;
    let g = film.force(0.6, [0.0, 0.0], [-v[0], -v[1]]).unwrap().force;
    assert!((f[0] + g[0]).abs() < 1e-12 * f[0].abs() && (f[1] + g[1]).abs() < 1e-12 * f[1].abs());
    // And it is parallel to the velocity.
    assert!((f[0] * v[1] - f[1] * v[0]).abs() < 1e-12 * f[0].hypot(f[1]) * 0.005);
}

#[test]
fn journal_at_the_ring_is_a_contact_error() {
    let film = article_film();
    let err = film.force(1.0, [1e-3, 0.0], [0.01, 0.0]).unwrap_err();
    assert!(err.to_string().contains("touches the damper ring"), "{err}");
}

/// The tabulated load ratios equal the exact ones (root of the cubic + closed-form
/// integrals) across the whole range of A, for the article's oil and the Bingham limit.
#[test]
fn tabulated_load_ratios_match_the_exact_ones() {
    for eps in [0.1 / 3000.0, 0.1 / 300.0, 0.0] {
        let law = Biviscous::new(eps);
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            // Log-uniform d = A − 2ε from 1e-32 to 1e13 (beyond both ends of the table).
            let d = 10f64.powf(-32.0 + 45.0 * (i as f64 + 0.37) / 20_000.0);
            let a = 2.0 * eps + d;
            let (t1, t2) = law.load_ratios(a);
            let (e1, e2) = law.exact_load_ratios(a);
            worst = worst.max((t1 / e1 - 1.0).abs()).max((t2 / e2 - 1.0).abs());
        }
        eprintln!("ε = {eps}: worst relative table error {worst:e}");
        // The exact ratios are themselves good to ~1e-12 (the closed forms lose two digits).
        assert!(worst < 2e-12, "ε = {eps}: worst relative error {worst:e}");
    }
}

/// The default quadrature holds 1e-8 wherever the journal is: against 200 + 32 points on
/// random states (eccentricity 0–0.95 c, 1e-5–0.1 m/s in any direction, 0–1 A). The rules
/// grow with eccentricity (`Film::rules`); a fixed rule lost six digits by 0.85 c.
#[test]
fn default_quadrature_is_accurate_at_any_eccentricity() {
    let model = Model::article();
    let film = Film::new(&model, FilmQuadrature::default())
        .unwrap()
        .unwrap();
    let fine = FilmQuadrature {
        arc_points: 200,
        edge_points: 32,
    };
    let fine = Film::new(&model, fine).unwrap().unwrap();
    let mut seed: u64 = 7;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / (1u64 << 53) as f64
    };
    let mut worst = [0.0f64; 19];
    for _ in 0..4000 {
        let e = 0.95 * uniform();
        let (a, va) = (TAU * uniform(), TAU * uniform());
        let r = [1e-3 * e * a.cos(), 1e-3 * e * a.sin()];
        let speed = 10f64.powf(-5.0 + 4.0 * uniform());
        let v = [speed * va.cos(), speed * va.sin()];
        let current = if uniform() < 0.1 {
            0.0
        } else {
            10f64.powf(-3.0 + 3.0 * uniform())
        };
        let f0 = fine.force(current, r, v).unwrap().force;
        let f = film.force(current, r, v).unwrap().force;
        let bin = (e / 0.05) as usize;
        worst[bin] = worst[bin].max((f[0] - f0[0]).hypot(f[1] - f0[1]) / f0[0].hypot(f0[1]));
    }
    eprintln!(
        "worst relative error per 0.05 c of eccentricity: {:?}",
        worst.map(|e| format!("{e:.1e}"))
    );
    for (bin, err) in worst.iter().enumerate() {
        assert!(
            *err < 1e-8,
            "eccentricity {:.2} c: {err:e}",
            0.05 * bin as f64
        );
    }
}

/// Where the film is core, the quadrature skips the yield test; near the core threshold at
/// high eccentricity the largest A is off the velocity direction, so "core at the centre"
/// does not mean "core everywhere" (skipping on that test alone was 2.5e-2 off at 0.7 c,
/// and not splitting the arc at the off-centre yielded part 2.6e-6; for n_y > 2, taking
/// the centre's dip for the peak 8e-3). Against a direct Simpson sum of the axial load over
/// 640 000 angles (no split, no skip: `Film::axial_load` at each angle; the sum itself moves
/// by 3e-8 between 320 000 and 640 000), for n_y below and above 2.
#[test]
fn force_near_the_core_threshold_matches_a_direct_sum() {
    // n_y < 2 (the article's 1.1): one peak of A, split about it. n_y > 2: ln A can dip at
    // the centre between two peaks, and such arcs are summed unsplit, every angle tested.
    for (exponent, bound) in [(1.1, 2e-8), (2.5, 2e-8), (3.0, 2e-8)] {
        let mut model = Model::article();
        model.fluid.yield_stress_exponent = exponent;
        let worst = worst_against_direct_sum(&model);
        eprintln!("n_y = {exponent}: worst relative difference from the direct sum {worst:.1e}");
        assert!(worst < bound, "n_y = {exponent}: {worst:e}");
    }
}

fn worst_against_direct_sum(model: &Model) -> f64 {
    let film = Film::new(model, FilmQuadrature::default())
        .unwrap()
        .unwrap();
    let (c, radius) = (model.damper.clearance_m, 0.5 * model.damper.gap_diameter_m);
    let direct = |current: f64, r: [f64; 2], v: [f64; 2]| {
        let speed = v[0].hypot(v[1]);
        let (vh, th) = ([v[0] / speed, v[1] / speed], [-v[1] / speed, v[0] / speed]);
        let n_steps = 640_000;
        let dt = std::f64::consts::PI / n_steps as f64;
        let mut f = [0.0; 2];
        for k in 0..=n_steps {
            let theta = -std::f64::consts::FRAC_PI_2 + k as f64 * dt;
            let (s, co) = theta.sin_cos();
            let n = [vh[0] * co + th[0] * s, vh[1] * co + th[1] * s];
            let h = c - r[0] * n[0] - r[1] * n[1];
            let w = film.axial_load(current, h, speed * co);
            // Simpson weights.
            let weight = if k == 0 || k == n_steps {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            } * dt
                / 3.0;
            f[0] += weight * w * n[0];
            f[1] += weight * w * n[1];
        }
        [-2.0 * radius * f[0], -2.0 * radius * f[1]]
    };
    let mut worst: f64 = 0.0;
    for (k, ecc) in [0.3, 0.5, 0.7, 0.85].iter().enumerate() {
        for j in 0..12 {
            // The journal at angles to the velocity (0: along it), speeds spanning the
            // threshold between an all-core and a partly yielded film.
            let angle = 0.5 * j as f64;
            let r = [ecc * c * angle.cos(), ecc * c * angle.sin()];
            let speed = 10f64.powf(-6.0 + 0.4 * j as f64 + 0.1 * k as f64);
            let v = [speed, 0.0];
            let current = 0.5;
            let f0 = direct(current, r, v);
            let f = film.force(current, r, v).unwrap().force;
            let err = (f[0] - f0[0]).hypot(f[1] - f0[1]) / f0[0].hypot(f0[1]);
            worst = worst.max(err);
        }
    }
    worst
}
