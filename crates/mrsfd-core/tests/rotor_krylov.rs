//! The lowest modes of a large model by shift-invert block Arnoldi against the dense Schur
//! form (docs/theory/multi-dof.md §10.1): the same eigenvalues, whirls and shapes at every
//! speed, the same critical speeds. `-- --nocapture` prints the differences.

use mrsfd_core::cancel::Cancel;
use mrsfd_core::rotor::*;

/// An overhung two-disc rotor of `elements` shaft elements on two bearings, one of them
/// anisotropic, cross-coupled and damped (a fluid-film bearing), and the steel's own
/// damping β K: double modes at standstill, split ones at speed, an unsymmetric K.
fn overhung(elements: usize, cross_coupled: bool) -> Matrices {
    let steel = Material::steel();
    let layout = RotorLayout {
        elements: vec![
            ShaftElement {
                length_m: 1.0 / elements as f64,
                inner_diameter_m: 0.0,
                outer_diameter_m: 0.05,
                material: steel,
            };
            elements
        ],
        discs: vec![
            Disc::uniform(2 * elements / 5, 7810.0, 0.04, 0.0, 0.3),
            Disc::uniform(elements, 7810.0, 0.03, 0.0, 0.25),
        ],
        bearings: vec![
            Bearing::isotropic(0, 2e7, 0.0),
            Bearing {
                node: 4 * elements / 5,
                k_yy_n_per_m: 3e7,
                k_zz_n_per_m: 2e7,
                k_yz_n_per_m: if cross_coupled { 4e6 } else { 0.0 },
                k_zy_n_per_m: if cross_coupled { -4e6 } else { 0.0 },
                c_yy_n_s_per_m: 2e3,
                c_zz_n_s_per_m: 1.5e3,
                ..Bearing::default()
            },
        ],
        ..RotorLayout::default()
    };
    let m = ShaftModel::new(layout).unwrap().matrices().clone();
    let damping = &m.damping + &m.stiffness.symmetric_part() * 2e-5;
    Matrices { damping, ..m }
}

/// The largest relative difference of the eigenvalues and 1 − MAC of the shapes, and
/// whether every whirl agrees.
fn compare(a: &[Mode], b: &[Mode]) -> (f64, f64, bool) {
    assert_eq!(a.len(), b.len());
    let mut eig: f64 = 0.0;
    let mut shape: f64 = 0.0;
    let mut whirls = true;
    for (x, y) in a.iter().zip(b) {
        eig = eig.max((x.eigenvalue - y.eigenvalue).norm() / y.eigenvalue.norm());
        let mac =
            x.shape.dotc(&y.shape).norm_sqr() / (x.shape.norm_squared() * y.shape.norm_squared());
        shape = shape.max(1.0 - mac);
        whirls &= x.whirl == y.whirl;
    }
    (eig, shape, whirls)
}

#[test]
fn arnoldi_gives_the_dense_modes_at_standstill_and_at_speed() {
    for (elements, cross) in [(40, false), (40, true), (12, true)] {
        let model = overhung(elements, cross);
        let krylov = ModeSolver::krylov(&model);
        let dense = ModeSolver::dense(&model);
        assert!(krylov.uses_krylov());
        for speed in [0.0, 150.0, 800.0, 3000.0] {
            let a = krylov
                .krylov_modes(speed, 8)
                .unwrap_or_else(|| panic!("{elements} elements at {speed} rad/s: not settled"));
            let b = dense.damped_modes(speed, 8).unwrap();
            let (eig, shape, whirls) = compare(&a, &b);
            println!(
                "{elements} elements{}, {speed} rad/s: eigenvalues {eig:.1e}, 1 − MAC {shape:.1e}",
                if cross { " cross-coupled" } else { "" }
            );
            // Measured 6.4e-11 and 6.7e-16. Of the eigenvalue difference the dense form has
            // the larger share: a Newton step on xᵀD(λ)x moves its eigenvalues by up to
            // 6e-11, Arnoldi's by up to 7e-13 (the 40-element rotor at standstill).
            assert!(eig <= 5e-10, "eigenvalues differ by {eig:e}");
            assert!(shape <= 1e-14, "shapes differ: 1 − MAC = {shape:e}");
            assert!(whirls, "whirls differ at {speed} rad/s");
        }
    }
}

#[test]
fn arnoldi_gives_the_dense_critical_speeds() {
    let model = overhung(40, true);
    let speeds: Vec<f64> = (0..200).map(|i| 20.0 * i as f64).collect();
    let by =
        |solver: &ModeSolver| critical_speeds_by(solver, &speeds, 3, &Cancel::default()).unwrap();
    let a = by(&ModeSolver::krylov(&model));
    let b = by(&ModeSolver::dense(&model));
    println!("{:?}", a.iter().map(|c| c.speed_rad_s).collect::<Vec<_>>());
    assert_eq!(a.len(), b.len());
    assert!(a.len() >= 3, "{a:?}");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.forward_mode, y.forward_mode);
        let d = (x.speed_rad_s - y.speed_rad_s).abs() / y.speed_rad_s;
        println!("{} rad/s: {d:.1e}", y.speed_rad_s);
        assert!(
            d <= 1e-9,
            "{} against {}: {d:e}",
            x.speed_rad_s,
            y.speed_rad_s
        );
    }
}

#[test]
fn a_free_free_shaft_falls_back_to_the_dense_form() {
    // K is singular: no shift-invert at 0.
    let layout = RotorLayout {
        elements: vec![
            ShaftElement {
                length_m: 0.01,
                inner_diameter_m: 0.0,
                outer_diameter_m: 0.05,
                material: Material::steel(),
            };
            60
        ],
        ..RotorLayout::default()
    };
    let m = layout.assemble().unwrap();
    let solver = ModeSolver::new(&m);
    assert!(2 * m.dof_count() >= 400 && !solver.uses_krylov());
    let modes = solver.damped_modes(100.0, 4).unwrap();
    assert_eq!(modes, ModeSolver::dense(&m).damped_modes(100.0, 4).unwrap());
}
