//! The multi-DOF rotor: Timoshenko shaft elements, discs and bearings against closed forms
//! (docs/theory/multi-dof.md §12). Each test prints its table (`-- --nocapture`).

use mrsfd_core::linear::critical_speeds as jeffcott_critical_speeds;
use mrsfd_core::rotor::*;
use mrsfd_core::Model;
use nalgebra::DMatrix;
use std::f64::consts::PI;

fn uniform_shaft(
    length_m: f64,
    diameter_m: f64,
    n: usize,
    material: Material,
) -> Vec<ShaftElement> {
    vec![
        ShaftElement {
            length_m: length_m / n as f64,
            inner_diameter_m: 0.0,
            outer_diameter_m: diameter_m,
            material,
        };
        n
    ]
}

/// Euler–Bernoulli √(EI/(ρA L⁴)).
fn beam_scale(length_m: f64, diameter_m: f64, m: &Material) -> f64 {
    let a = PI * diameter_m.powi(2) / 4.0;
    let i = PI * diameter_m.powi(4) / 64.0;
    (m.youngs_modulus_pa * i / (m.density_kg_per_m3 * a * length_m.powi(4))).sqrt()
}

/// Every other frequency after `skip`: the y- and z-plane twins of an isotropic rotor.
fn bending(freqs: &[f64], skip: usize, count: usize) -> Vec<f64> {
    freqs[skip..]
        .iter()
        .step_by(2)
        .take(count)
        .copied()
        .collect()
}

fn pinned(elements: Vec<ShaftElement>, k: f64) -> RotorLayout {
    let last = elements.len();
    RotorLayout {
        elements,
        bearings: vec![
            Bearing::isotropic(0, k, 0.0),
            Bearing::isotropic(last, k, 0.0),
        ],
        ..RotorLayout::default()
    }
}

/// The smallest root of f in (lo, hi] scanning `steps` intervals, then bisection.
fn first_root(f: impl Fn(f64) -> f64, lo: f64, hi: f64, steps: usize) -> f64 {
    let h = (hi - lo) / steps as f64;
    let (mut a, mut fa) = (lo, f(lo));
    for s in 1..=steps {
        let b = lo + h * s as f64;
        let fb = f(b);
        if fa.signum() != fb.signum() {
            let (mut a, mut b) = (a, b);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if f(m).signum() == f(a).signum() {
                    a = m;
                } else {
                    b = m;
                }
            }
            return 0.5 * (a + b);
        }
        (a, fa) = (b, fb);
    }
    panic!("no root in ({lo}, {hi}]");
}

#[test]
fn element_matrices_are_symmetric_and_hold_rigid_motion() {
    let e = ShaftElement {
        length_m: 0.1,
        inner_diameter_m: 0.02,
        outer_diameter_m: 0.05,
        material: Material::steel(),
    };
    let (k, m, g) = (e.stiffness_matrix(), e.mass_matrix(), e.gyroscopic_matrix());
    assert!((k - k.transpose()).amax() <= 1e-12 * k.amax());
    assert!((m - m.transpose()).amax() <= 1e-12 * m.amax());
    assert!((g + g.transpose()).amax() <= 1e-12 * g.amax());
    // Rigid translation in y, and a rigid tilt about z (y = x θ_z) and about y (z = −x θ_y):
    // no elastic force (docs/theory/multi-dof.md §1, §3).
    let l = e.length_m;
    let rigid = [
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, l, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, -l, 1.0, 0.0],
    ];
    for q in rigid {
        let f = k * nalgebra::SVector::<f64, 8>::from(q);
        assert!(
            f.amax() <= 1e-9 * k.amax(),
            "rigid motion {q:?} loads the element: {f}"
        );
    }
    // The mass matrix carries the element's mass in each translation.
    let y = nalgebra::SVector::<f64, 8>::from([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let mass = (y.transpose() * m * y)[0];
    assert!(
        (mass / e.mass_kg() - 1.0).abs() < 1e-12,
        "{mass} vs {}",
        e.mass_kg()
    );
}

#[test]
fn free_free_slender_shaft_gives_euler_bernoulli_frequencies() {
    // L/D = 100, so shear and rotary inertia lower the third mode by ~0.15 % only.
    let (l, d, steel) = (1.0, 0.010, Material::steel());
    let exact: Vec<f64> = [4.7300408, 7.8532046, 10.9956078]
        .iter()
        .map(|b| b * b * beam_scale(l, d, &steel))
        .collect();
    println!("free-free, L = {l} m, D = {d} m: error against Euler-Bernoulli (%)");
    println!(
        "{:>9} {:>10} {:>10} {:>10}",
        "elements", "mode 1", "mode 2", "mode 3"
    );
    let mut errors = Vec::new();
    for n in [5, 10, 20, 40] {
        let layout = RotorLayout {
            elements: uniform_shaft(l, d, n, steel),
            ..RotorLayout::default()
        };
        let modes = undamped_modes(&layout.assemble().unwrap()).unwrap();
        let f = &modes.frequencies_rad_s;
        // Four rigid-body modes (translation and tilt in two planes) at zero.
        assert!(
            f[..4].iter().all(|&w| w < 1e-3 * exact[0]),
            "rigid modes {:?}",
            &f[..4]
        );
        let e: Vec<f64> = bending(f, 4, 3)
            .iter()
            .zip(&exact)
            .map(|(w, x)| 100.0 * (w / x - 1.0))
            .collect();
        println!("{n:>9} {:>10.4} {:>10.4} {:>10.4}", e[0], e[1], e[2]);
        errors.push(e);
    }
    let (fine, finer) = (&errors[2], &errors[3]);
    for m in 0..3 {
        assert!(finer[m].abs() < 0.5, "mode {}: {:.4} %", m + 1, finer[m]);
        // Converged: 20 → 40 elements moves the frequency by less than 0.01 %.
        assert!(
            (finer[m] - fine[m]).abs() < 0.01,
            "mode {} not converged",
            m + 1
        );
    }
}

/// Exact Timoshenko frequencies of a pinned-pinned uniform shaft spinning at Ω, mode sin(kx):
/// (κGAk² − ρAω²)(EIk² + κGA − ρIω² + 2ρIΩω) − (κGAk)² = 0; ω > 0 forward, ω < 0 backward
/// (docs/theory/multi-dof.md §12). Returns the lowest (forward, backward) frequencies.
fn timoshenko_pinned(e: &ShaftElement, length_m: f64, n: usize, spin: f64) -> (f64, f64) {
    let mat = &e.material;
    let (a, i) = (e.area_m2(), e.second_moment_m4());
    let kga = e.shear_coefficient() * mat.shear_modulus_pa * a;
    let (ei, rho) = (mat.youngs_modulus_pa * i, mat.density_kg_per_m3);
    let k = n as f64 * PI / length_m;
    let det = |w: f64| {
        (kga * k * k - rho * a * w * w)
            * (ei * k * k + kga - rho * i * w * w + 2.0 * rho * i * spin * w)
            - (kga * k).powi(2)
    };
    let eb = k * k * (ei / (rho * a)).sqrt();
    let top = 3.0 * eb + 3.0 * spin;
    let forward = first_root(det, 1e-9, top, 20000);
    let backward = first_root(|w| det(-w), 1e-9, top, 20000);
    (forward, backward)
}

#[test]
fn pinned_pinned_slender_shaft_gives_n_pi_and_the_timoshenko_closed_form() {
    let (l, d, steel) = (1.0, 0.010, Material::steel());
    let scale = beam_scale(l, d, &steel);
    let eb: Vec<f64> = (1..=3).map(|n| (n as f64 * PI).powi(2) * scale).collect();
    let element = uniform_shaft(l, d, 1, steel)[0];
    let timo: Vec<f64> = (1..=3)
        .map(|n| timoshenko_pinned(&element, l, n, 0.0).0)
        .collect();
    println!("pinned-pinned, L = {l} m, D = {d} m, bearings 1e10 N/m: error (%)");
    println!(
        "{:>9} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "elements", "1 vs EB", "2 vs EB", "3 vs EB", "1 vs Tim.", "2 vs Tim.", "3 vs Tim."
    );
    let mut last = Vec::new();
    for n in [5, 10, 20, 40] {
        let layout = pinned(uniform_shaft(l, d, n, steel), 1e10);
        let f = bending(
            &undamped_modes(&layout.assemble().unwrap())
                .unwrap()
                .frequencies_rad_s,
            0,
            3,
        );
        let ve: Vec<f64> = f
            .iter()
            .zip(&eb)
            .map(|(w, x)| 100.0 * (w / x - 1.0))
            .collect();
        let vt: Vec<f64> = f
            .iter()
            .zip(&timo)
            .map(|(w, x)| 100.0 * (w / x - 1.0))
            .collect();
        println!(
            "{n:>9} {:>12.5} {:>12.5} {:>12.5} {:>12.5} {:>12.5} {:>12.5}",
            ve[0], ve[1], ve[2], vt[0], vt[1], vt[2]
        );
        last = vec![ve, vt];
    }
    for (m, (ve, vt)) in last[0].iter().zip(&last[1]).enumerate() {
        assert!(ve.abs() < 0.5, "mode {} vs EB: {ve:.4} %", m + 1);
        assert!(vt.abs() < 0.01, "mode {} vs Timoshenko: {vt:.5} %", m + 1);
    }
}

#[test]
fn thick_spinning_shaft_lies_below_euler_bernoulli_and_on_the_timoshenko_closed_form() {
    // L/D = 5: shear and rotary inertia lower the frequencies by several per cent.
    let (l, d, steel) = (0.5, 0.1, Material::steel());
    let scale = beam_scale(l, d, &steel);
    let element = uniform_shaft(l, d, 1, steel)[0];
    // Elements much shorter than the diameter (Φ ≈ 200) converge as h², not h⁴: 48 of them,
    // and bearings stiff next to the shear stiffness κGA/L_e ≈ 5e10 N/m.
    let layout = pinned(uniform_shaft(l, d, 48, steel), 1e15);
    let model = ShaftModel::new(layout).unwrap();
    println!("thick pinned-pinned shaft L = {l} m, D = {d} m, 48 elements (rad/s)");
    println!(
        "{:>9} {:>5} {:>11} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9}",
        "spin", "mode", "EB", "FE fwd", "exact fwd", "FE bwd", "exact bwd", "fwd %", "bwd %"
    );
    for spin in [0.0, 2000.0, 8000.0] {
        let modes = damped_modes(model.matrices(), spin, 8).unwrap();
        let of = |w: Whirl| -> Vec<f64> {
            modes
                .iter()
                .filter(|m| m.whirl == w)
                .map(|m| m.frequency_rad_s)
                .collect()
        };
        let (fwd, bwd) = (of(Whirl::Forward), of(Whirl::Backward));
        for n in 1..=3 {
            let eb = (n as f64 * PI).powi(2) * scale;
            let (xf, xb) = timoshenko_pinned(&element, l, n, spin);
            let (ef, eb_) = (
                100.0 * (fwd[n - 1] / xf - 1.0),
                100.0 * (bwd[n - 1] / xb - 1.0),
            );
            println!(
                "{spin:>9.0} {n:>5} {eb:>11.2} {:>11.2} {xf:>11.2} {:>11.2} {xb:>11.2} {ef:>9.4} {eb_:>9.4}",
                fwd[n - 1], bwd[n - 1]
            );
            assert!(
                ef.abs() < 0.1 && eb_.abs() < 0.1,
                "mode {n} at {spin} rad/s"
            );
            if spin == 0.0 {
                // Shear and rotary inertia soften the thick shaft: well below Euler–Bernoulli.
                assert!(
                    fwd[n - 1] < 0.97 * eb,
                    "mode {n}: {} vs EB {eb}",
                    fwd[n - 1]
                );
            } else {
                // Gyroscopic stiffening of forward whirl, softening of backward.
                assert!(fwd[n - 1] > bwd[n - 1], "mode {n}: forward below backward");
            }
        }
    }
}

/// A disc at the free end of a (nearly) massless slender cantilever, clamped by removing
/// the root node, and its 2×2 closed form in complex coordinates (docs/theory/multi-dof.md §12).
struct Cantilever {
    model: ShaftModel,
    k11: f64,
    k12: f64,
    k22: f64,
    disc: Disc,
}

fn cantilever() -> Cantilever {
    let (l, d) = (0.6, 0.012);
    let light = Material {
        density_kg_per_m3: 1.0,
        ..Material::steel()
    };
    let elements = uniform_shaft(l, d, 3, light);
    let disc = Disc {
        node: 3,
        mass_kg: 10.0,
        polar_inertia_kg_m2: 0.2,
        diametral_inertia_kg_m2: 0.1,
    };
    let layout = RotorLayout {
        elements,
        discs: vec![disc],
        ..RotorLayout::default()
    };
    let full = layout.assemble().unwrap();
    let clamp = |a: &DMatrix<f64>| a.clone().remove_rows(0, 4).remove_columns(0, 4);
    let model = ShaftModel::from_matrices(
        clamp(&full.mass),
        clamp(&full.stiffness),
        clamp(&full.damping),
        clamp(&full.gyroscopic),
    )
    .unwrap();
    let ei = light.youngs_modulus_pa * PI * d.powi(4) / 64.0;
    Cantilever {
        model,
        k11: 12.0 * ei / l.powi(3),
        k12: -6.0 * ei / l.powi(2),
        k22: 4.0 * ei / l,
        disc,
    }
}

#[test]
fn gyroscopic_splitting_of_an_overhung_disc_matches_its_closed_form() {
    let c = cantilever();
    let (m, ip, id) = (
        c.disc.mass_kg,
        c.disc.polar_inertia_kg_m2,
        c.disc.diametral_inertia_kg_m2,
    );
    // (k11 − mω²)(k22 + I_p Ω ω − I_d ω²) − k12² = 0 for u, ψ ∝ e^{iωt}: ω > 0 forward.
    let roots = |spin: f64| -> (Vec<f64>, Vec<f64>) {
        let det =
            |w: f64| (c.k11 - m * w * w) * (c.k22 + ip * spin * w - id * w * w) - c.k12 * c.k12;
        let top = 10.0 * ((c.k11 / m).sqrt() + (c.k22 / id).sqrt()) + 3.0 * spin;
        let f1 = first_root(det, 1e-9, top, 200000);
        let f2 = first_root(det, f1 * (1.0 + 1e-6), top, 200000);
        let b1 = first_root(|w| det(-w), 1e-9, top, 200000);
        let b2 = first_root(|w| det(-w), b1 * (1.0 + 1e-6), top, 200000);
        (vec![f1, f2], vec![b1, b2])
    };
    println!("disc on a massless cantilever: FE against the closed form (rad/s)");
    println!(
        "{:>7} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>9}",
        "spin",
        "FE b1",
        "exact b1",
        "FE f1",
        "exact f1",
        "FE b2",
        "exact b2",
        "FE f2",
        "exact f2",
        "max %"
    );
    for spin in [0.0, 50.0, 100.0, 200.0, 400.0] {
        let modes = damped_modes(c.model.matrices(), spin, 4).unwrap();
        let of = |w: Whirl| -> Vec<f64> {
            modes
                .iter()
                .filter(|m| m.whirl == w)
                .map(|m| m.frequency_rad_s)
                .collect()
        };
        let (fwd, bwd) = (of(Whirl::Forward), of(Whirl::Backward));
        assert_eq!((fwd.len(), bwd.len()), (2, 2), "at {spin} rad/s: {modes:?}");
        let (xf, xb) = roots(spin);
        let worst = (0..2)
            .flat_map(|i| [fwd[i] / xf[i] - 1.0, bwd[i] / xb[i] - 1.0])
            .fold(0.0f64, |a, e| a.max(100.0 * e.abs()));
        println!(
            "{spin:>7.0} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4} {worst:>9.5}",
            bwd[0], xb[0], fwd[0], xf[0], bwd[1], xb[1], fwd[1], xf[1]
        );
        assert!(worst < 0.5, "at {spin} rad/s: {worst} %");
        if spin > 0.0 {
            assert!(
                fwd[1] > bwd[1] * 1.01,
                "no gyroscopic splitting at {spin} rad/s"
            );
        }
    }
}

#[test]
fn critical_speed_of_an_overhung_disc_matches_its_closed_form() {
    let c = cantilever();
    let (m, ip, id) = (
        c.disc.mass_kg,
        c.disc.polar_inertia_kg_m2,
        c.disc.diametral_inertia_kg_m2,
    );
    // Synchronous forward whirl ω = Ω: (k11 − mΩ²)(k22 + (I_p − I_d)Ω²) = k12², a quadratic in Ω².
    let a = ip - id;
    let (qa, qb, qc) = (-m * a, c.k11 * a - m * c.k22, c.k11 * c.k22 - c.k12 * c.k12);
    let s = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    let exact = s.sqrt();
    let speeds: Vec<f64> = (0..=40).map(|i| 10.0 * i as f64).collect();
    let diagram = campbell(c.model.matrices(), &speeds, 4).unwrap();
    println!("Campbell diagram of the overhung disc (rad/s)");
    println!(
        "{:>7} {:>10} {:>10} {:>10} {:>10}",
        "spin", "b1", "f1", "b2", "f2"
    );
    let (f1, f2) = (
        diagram.branch(Whirl::Forward, 0),
        diagram.branch(Whirl::Forward, 1),
    );
    let (b1, b2) = (
        diagram.branch(Whirl::Backward, 0),
        diagram.branch(Whirl::Backward, 1),
    );
    for i in (0..speeds.len()).step_by(5) {
        let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
        println!(
            "{:>7.0} {:>10.3} {:>10.3} {:>10.3} {:>10.3}",
            speeds[i],
            v(b1[i]),
            v(f1[i]),
            v(b2[i]),
            v(f2[i])
        );
    }
    let found = critical_speeds(c.model.matrices(), &speeds, 4).unwrap();
    println!("critical speeds: {found:?}; closed form {exact:.6} rad/s");
    // I_p > I_d: the second forward branch stays above Ω, so one critical speed.
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].forward_mode, 0);
    let err = found[0].speed_rad_s / exact - 1.0;
    assert!(
        err.abs() < 1e-3,
        "critical speed {} vs {exact}: {err:e}",
        found[0].speed_rad_s
    );
}

#[test]
fn jeffcott_disc_on_a_massless_shaft_gives_the_midspan_stiffness() {
    let (l, d) = (0.6, 0.012);
    let light = Material {
        density_kg_per_m3: 1.0,
        ..Material::steel()
    };
    let disc = Disc {
        node: 1,
        mass_kg: 10.0,
        polar_inertia_kg_m2: 0.2,
        diametral_inertia_kg_m2: 0.1,
    };
    let layout = RotorLayout {
        discs: vec![disc],
        ..pinned(uniform_shaft(l, d, 2, light), 1e10)
    };
    let model = ShaftModel::new(layout).unwrap();
    let ei = light.youngs_modulus_pa * PI * d.powi(4) / 64.0;
    let exact = (48.0 * ei / l.powi(3) / disc.mass_kg).sqrt();
    let fe = undamped_modes(model.matrices()).unwrap().frequencies_rad_s[0];
    // No tilt at midspan: no gyroscopic splitting, a double forward/backward pair at any speed.
    let spinning = damped_modes(model.matrices(), 3.0 * exact, 2).unwrap();
    let speeds: Vec<f64> = (0..=20).map(|i| 0.1 * exact * i as f64).collect();
    let crit = critical_speeds(model.matrices(), &speeds, 2).unwrap();
    println!(
        "Jeffcott: √(48EI/(mL³)) = {exact:.5} rad/s, FE {fe:.5} ({:+.5} %); at Ω = {:.1}: {:?} {:.5}, {:?} {:.5}; critical {:?}",
        100.0 * (fe / exact - 1.0),
        3.0 * exact,
        spinning[0].whirl,
        spinning[0].frequency_rad_s,
        spinning[1].whirl,
        spinning[1].frequency_rad_s,
        crit
    );
    assert!((fe / exact - 1.0).abs() < 5e-3);
    let mut whirls = [spinning[0].whirl, spinning[1].whirl];
    whirls.sort_by_key(|w| *w as u8);
    assert_eq!(whirls, [Whirl::Forward, Whirl::Backward]);
    for m in &spinning {
        assert!((m.frequency_rad_s / fe - 1.0).abs() < 1e-6);
        assert!(
            m.whirl_ratio.abs() > 0.999,
            "not circular: {}",
            m.whirl_ratio
        );
    }
    assert_eq!(crit.len(), 1, "{crit:?}");
    assert!((crit[0].speed_rad_s / fe - 1.0).abs() < 1e-6);
}

#[test]
fn the_article_jeffcott_rotor_as_a_shaft_model_gives_the_linear_critical_speeds() {
    // A massless shaft whose Timoshenko midspan stiffness, 1/(L³/(48EI) + L/(4κGA)), is the
    // article's 13 MN/m; a 250 kg disc at midspan; the cage springs 8 MN/m at both ends
    // (docs/theory/rotor.md §7). The bearings locked (1e13 N/m) or free (8e6 N/m).
    let article = Model::article();
    let target = article.rotor.shaft_stiffness_n_per_m;
    let light = Material {
        density_kg_per_m3: 1e-3,
        ..Material::steel()
    };
    let l = 1.0;
    let midspan = |d: f64| {
        let e = uniform_shaft(l, d, 1, light)[0];
        let ei = light.youngs_modulus_pa * e.second_moment_m4();
        let kga = e.shear_coefficient() * light.shear_modulus_pa * e.area_m2();
        1.0 / (l.powi(3) / (48.0 * ei) + l / (4.0 * kga))
    };
    let d = first_root(|d| midspan(d) - target, 0.01, 0.2, 1000);
    let disc = Disc {
        node: 1,
        mass_kg: article.rotor.disc_mass_kg,
        polar_inertia_kg_m2: 0.0,
        diametral_inertia_kg_m2: 0.0,
    };
    let linear = jeffcott_critical_speeds(&article).unwrap();
    let mut rows = Vec::new();
    for (name, k, expect) in [
        ("locked", 1e13, linear.locked_rad_s),
        (
            "free",
            article.rotor.cage_spring_stiffness_n_per_m,
            linear.free_rad_s,
        ),
    ] {
        let layout = RotorLayout {
            discs: vec![disc],
            ..pinned(uniform_shaft(l, d, 2, light), k)
        };
        let model = ShaftModel::new(layout).unwrap();
        let speeds: Vec<f64> = (0..=30).map(|i| 10.0 * i as f64).collect();
        let crit = critical_speeds(model.matrices(), &speeds, 2).unwrap();
        rows.push((name, expect, crit[0].speed_rad_s));
    }
    println!("article Jeffcott rotor, D = {d:.6} m: critical speeds (rad/s)");
    for (name, expect, fe) in &rows {
        println!(
            "{name:>7}: linear.rs {expect:.5}, shaft model {fe:.5} ({:+.2e})",
            fe / expect - 1.0
        );
        assert!((fe / expect - 1.0).abs() < 1e-4, "{name}");
    }
}

fn err(r: mrsfd_core::Result<ShaftModel>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn bad_input_is_named() {
    let steel = Material::steel();
    let base = || pinned(uniform_shaft(1.0, 0.02, 10, steel), 1e8);
    let mut cases: Vec<(String, &str)> = Vec::new();

    let mut l = base();
    l.bearings[1].node = 12;
    cases.push((
        err(ShaftModel::new(l)),
        "bearings[1].node: 12 (allowed: 0..=10",
    ));

    let mut l = base();
    l.discs.push(Disc {
        node: 11,
        mass_kg: 1.0,
        polar_inertia_kg_m2: 0.0,
        diametral_inertia_kg_m2: 0.0,
    });
    cases.push((
        err(ShaftModel::new(l)),
        "discs[0].node: 11 (allowed: 0..=10",
    ));

    let mut l = base();
    l.unbalances.push(Unbalance {
        node: 40,
        magnitude_kg_m: 1e-4,
        phase_rad: 0.0,
    });
    cases.push((err(ShaftModel::new(l)), "unbalances[0].node: 40"));

    let mut l = base();
    l.elements[2].inner_diameter_m = 0.02;
    cases.push((
        err(ShaftModel::new(l)),
        "elements[2].inner_diameter_m: 0.02",
    ));

    let mut l = base();
    l.elements[4].length_m = -0.1;
    cases.push((err(ShaftModel::new(l)), "elements[4].length_m"));

    let mut l = base();
    l.elements[0].material.shear_modulus_pa = 1e10;
    cases.push((
        err(ShaftModel::new(l)),
        "elements[0].material.shear_modulus_pa",
    ));

    let mut l = base();
    l.bearings[0].k_zz_n_per_m = f64::NAN;
    cases.push((err(ShaftModel::new(l)), "bearings[0].k_zz_n_per_m"));

    // No bearings at all, one bearing (the rotor tilts about it), bearings in y only.
    let mut l = base();
    l.bearings.clear();
    cases.push((err(ShaftModel::new(l)), "the rotor has no support"));
    let mut l = base();
    l.bearings.pop();
    cases.push((err(ShaftModel::new(l)), "the rotor has no support"));
    let mut l = base();
    for b in &mut l.bearings {
        b.k_zz_n_per_m = 0.0;
    }
    cases.push((err(ShaftModel::new(l)), "the rotor has no support"));

    let good = base().assemble().unwrap();
    let from = |f: &dyn Fn(&mut Matrices)| {
        let mut m = good.clone();
        f(&mut m);
        err(ShaftModel::from_matrices(
            m.mass,
            m.stiffness,
            m.damping,
            m.gyroscopic,
        ))
    };
    cases.push((
        from(&|m| m.stiffness[(0, 5)] += 1.0),
        "invalid k: not symmetric",
    ));
    cases.push((from(&|m| m.mass[(3, 2)] += 1.0), "invalid m: not symmetric"));
    cases.push((
        from(&|m| m.gyroscopic[(2, 3)] += 1.0),
        "invalid g: not skew-symmetric",
    ));
    cases.push((
        from(&|m| m.damping = DMatrix::zeros(44, 40)),
        "invalid c: 44×40 (allowed: 44×44",
    ));
    cases.push((
        from(&|m| m.mass = m.mass.clone().remove_row(0).remove_column(0)),
        "invalid m: 43×43",
    ));
    cases.push((
        from(&|m| m.mass[(0, 0)] = -1.0),
        "invalid m: not positive definite",
    ));
    cases.push((
        from(&|m| m.stiffness[(7, 7)] = f64::INFINITY),
        "invalid k[7][7]: inf",
    ));
    cases.push((
        from(&|m| m.stiffness = base_free_stiffness()),
        "invalid k: the rotor has no support",
    ));

    for (message, expected) in &cases {
        println!("{message}");
        assert!(message.contains(expected), "{message:?} lacks {expected:?}");
    }

    // Verbs name their inputs too.
    let model = ShaftModel::new(base()).unwrap();
    let e = campbell(model.matrices(), &[0.0, 10.0, 5.0], 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("speeds_rad_s[2]"), "{e}");
    let e = damped_modes(model.matrices(), f64::NAN, 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("speed_rad_s"), "{e}");
    let mut cross = base();
    cross.bearings[0].k_yz_n_per_m = 1e6;
    let crossed = ShaftModel::new(cross).unwrap();
    let e = undamped_modes(crossed.matrices()).unwrap_err().to_string();
    assert!(e.contains("invalid k: not symmetric"), "{e}");
    assert!(damped_modes(crossed.matrices(), 100.0, 2).is_ok());
}

fn base_free_stiffness() -> DMatrix<f64> {
    RotorLayout {
        elements: uniform_shaft(1.0, 0.02, 10, Material::steel()),
        ..RotorLayout::default()
    }
    .assemble()
    .unwrap()
    .stiffness
}

#[test]
fn unbalance_force_turns_with_the_shaft() {
    // docs/theory/multi-dof.md (7.2): U(ω²C + ω̇S, ω²S − ω̇C) on the node's (y, z).
    let u = Unbalance {
        node: 2,
        magnitude_kg_m: 1e-3,
        phase_rad: PI / 2.0,
    };
    let mut f = nalgebra::DVector::zeros(16);
    u.add_force(0.0, 100.0, 50.0, &mut f);
    let expect = [1e-3 * 50.0, 1e-3 * 100.0f64.powi(2)];
    assert!(
        (f[8] - expect[0]).abs() < 1e-12 && (f[9] - expect[1]).abs() < 1e-9,
        "{f}"
    );
    assert_eq!(f.iter().filter(|v| **v != 0.0).count(), 2);
    u.add_force(-PI / 2.0, 100.0, 0.0, &mut f);
    assert!((f[8] - expect[0] - 10.0).abs() < 1e-9, "{f}");
}
