//! Craig–Bampton reduction (docs/theory/multi-dof.md §15) of a two-disc overhung rotor of 20
//! shaft elements: with every interior mode kept it is the full model; with fewer, each
//! frequency is an upper bound that falls as modes are added (a Rayleigh–Ritz projection on
//! nested subspaces). The tests print the convergence table (`-- --nocapture`).

use mrsfd_core::error::MrsfdError;
use mrsfd_core::rotor::*;

/// 1 m of 50 mm steel shaft in 20 elements on bearings at nodes 0 and 14, a 20 kg disc at
/// node 7 and a 10 kg overhung disc at node 20.
fn two_disc_rotor() -> ShaftModel {
    let element = ShaftElement {
        length_m: 0.05,
        inner_diameter_m: 0.0,
        outer_diameter_m: 0.05,
        material: Material::steel(),
    };
    let disc = |node: usize, mass_kg: f64| Disc {
        node,
        mass_kg,
        polar_inertia_kg_m2: 0.5 * mass_kg * 0.15f64.powi(2),
        diametral_inertia_kg_m2: 0.25 * mass_kg * 0.15f64.powi(2),
    };
    ShaftModel::new(RotorLayout {
        elements: vec![element; 20],
        discs: vec![disc(7, 20.0), disc(20, 10.0)],
        bearings: vec![
            Bearing::isotropic(0, 2e7, 800.0),
            Bearing::isotropic(14, 2e7, 800.0),
        ],
        ..RotorLayout::default()
    })
    .unwrap()
}

/// The translations (y, z) of the bearing and disc nodes: what the dampers act on and what R
/// is read at.
fn kept() -> Vec<usize> {
    [0usize, 7, 14, 20]
        .iter()
        .flat_map(|&node| [DOF_PER_NODE * node, DOF_PER_NODE * node + 1])
        .collect()
}

#[test]
fn every_mode_kept_is_the_full_model() {
    let full = two_disc_rotor();
    let m = full.matrices();
    let interior = m.dof_count() - kept().len();
    let reduced = craig_bampton(m, &kept(), interior).unwrap();
    let (a, b) = (
        undamped_modes(m).unwrap().frequencies_rad_s,
        undamped_modes(&reduced.matrices).unwrap().frequencies_rad_s,
    );
    for k in 0..12 {
        assert!(
            (a[k] - b[k]).abs() <= 1e-8 * a[k],
            "mode {k}: full {} reduced {}",
            a[k],
            b[k]
        );
    }
    // And with the gyroscopic and damping terms, at speed.
    let (fa, fb) = (
        damped_modes(m, 500.0, 6).unwrap(),
        damped_modes(&reduced.matrices, 500.0, 6).unwrap(),
    );
    for (x, y) in fa.iter().zip(&fb) {
        assert!((x.eigenvalue - y.eigenvalue).norm() <= 1e-7 * x.eigenvalue.norm());
    }
}

#[test]
fn frequencies_converge_from_above_as_modes_are_added() {
    let full = two_disc_rotor();
    let m = full.matrices();
    let exact = undamped_modes(m).unwrap().frequencies_rad_s;
    println!("modes  size   error of the first 6 undamped frequencies (relative)");
    let mut previous: Option<Vec<f64>> = None;
    let mut at_16 = f64::NAN;
    for modes in [0usize, 2, 4, 8, 16, 32] {
        let r = craig_bampton(m, &kept(), modes).unwrap();
        let f = undamped_modes(&r.matrices).unwrap().frequencies_rad_s;
        let errors: Vec<f64> = (0..6).map(|k| (f[k] - exact[k]) / exact[k]).collect();
        println!(
            "{modes:5}  {:4}   {}",
            r.matrices.dof_count(),
            errors
                .iter()
                .map(|e| format!("{e:9.2e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        for (k, e) in errors.iter().enumerate() {
            assert!(*e >= -1e-10, "mode {k} below the full model: {e}");
        }
        if let Some(p) = &previous {
            for k in 0..6 {
                assert!(
                    f[k] <= p[k] * (1.0 + 1e-10),
                    "mode {k} rose with more modes"
                );
            }
        }
        if modes == 16 {
            at_16 = errors.iter().cloned().fold(0.0, f64::max);
        }
        previous = Some(f[..6].to_vec());
    }
    assert!(at_16 < 1e-4, "16 modes: {at_16}");
}

#[test]
fn bad_reductions_are_named() {
    let full = two_disc_rotor();
    let m = full.matrices();
    let n = m.dof_count();
    let cases = [
        (vec![0usize, n], 4usize, "reduction.kept[1]"),
        (vec![3usize, 3], 4, "reduction.kept[1]"),
        (kept(), n, "reduction.modes"),
    ];
    for (dofs, modes, field) in cases {
        match craig_bampton(m, &dofs, modes) {
            Err(MrsfdError::InvalidInput { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{dofs:?}, {modes}: {other:?}"),
        }
    }
}

/// The basis of a doubled fixed-interface mode is a function of the structure, not of the
/// round-off in it (issue 18): ROSS's matrices came out a last bit apart from one process to
/// the next (a disc's tilt inertia summed in another order), and the eigensolver's basis of
/// each y/z pair of the isotropic shaft turned with it, so T did too.
#[test]
fn repeated_modes_have_a_basis_that_round_off_does_not_turn() {
    let full = two_disc_rotor();
    let m = full.matrices();
    let mut nudged = m.clone();
    for node in [7usize, 20] {
        for dof in [2usize, 3] {
            let i = DOF_PER_NODE * node + dof;
            nudged.mass[(i, i)] *= 1.0 + 2.0 * f64::EPSILON;
        }
    }
    let (a, b) = (
        craig_bampton(m, &kept(), 10).unwrap(),
        craig_bampton(&nudged, &kept(), 10).unwrap(),
    );
    let f = &a.interior_frequencies_rad_s;
    assert!(
        (f[1] - f[0]).abs() <= 1e-12 * f[0],
        "the first interior mode is doubled: {f:?}"
    );
    let moved = (&a.transform - &b.transform).amax();
    println!("|ΔT| for a last-bit change of four inertias: {moved:e}");
    assert!(moved <= 1e-9 * a.transform.amax(), "|ΔT| = {moved:e}");
    // Still mass-normalised and fixed-interface: Φᵀ M_ii Φ = I on the modal block.
    let nb = kept().len();
    let modal = a.matrices.mass.view((nb, nb), (10, 10)).into_owned();
    let eye = nalgebra::DMatrix::<f64>::identity(10, 10);
    assert!((modal - eye).amax() <= 1e-10);
}
