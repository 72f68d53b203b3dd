//! The steady unbalance response of the multi-DOF rotor against the Jeffcott closed form
//! (docs/theory/multi-dof.md §13). Prints its table (`-- --nocapture`).

use mrsfd_core::rotor::*;
use nalgebra::Complex;
use std::f64::consts::PI;

/// A disc at midspan of a massless two-element shaft on bearings `k_b` (isotropic) at the ends
/// and a damper `c` (N s/m) at the disc; returns the model and the Jeffcott stiffness k
/// (the shaft's Timoshenko midspan stiffness in series with the two bearings).
fn jeffcott(k_b: f64, c: f64, phase_rad: f64) -> (ShaftModel, f64, f64) {
    let light = Material {
        density_kg_per_m3: 1e-6,
        ..Material::steel()
    };
    let (l, d, m) = (0.6, 0.012, 10.0);
    let element = ShaftElement {
        length_m: l / 2.0,
        inner_diameter_m: 0.0,
        outer_diameter_m: d,
        material: light,
    };
    let ei = light.youngs_modulus_pa * element.second_moment_m4();
    let kga = element.shear_coefficient() * light.shear_modulus_pa * element.area_m2();
    let shaft = 1.0 / (l.powi(3) / (48.0 * ei) + l / (4.0 * kga));
    let k = 1.0 / (1.0 / shaft + 1.0 / (2.0 * k_b));
    let layout = RotorLayout {
        elements: vec![element; 2],
        discs: vec![Disc {
            node: 1,
            mass_kg: m,
            polar_inertia_kg_m2: 0.05,
            diametral_inertia_kg_m2: 0.03,
        }],
        bearings: vec![
            Bearing::isotropic(0, k_b, 0.0),
            Bearing::isotropic(1, 0.0, c),
            Bearing::isotropic(2, k_b, 0.0),
        ],
        unbalances: vec![Unbalance {
            node: 1,
            magnitude_kg_m: 1e-4,
            phase_rad,
        }],
    };
    (ShaftModel::new(layout).unwrap(), k, m)
}

#[test]
fn jeffcott_unbalance_response_matches_the_closed_form() {
    let phase = PI / 3.0;
    for (name, k_b) in [("rigid", 1e13), ("springs", 2e5)] {
        let (model, k, m) = jeffcott(k_b, 20.0, phase);
        let wn = (k / m).sqrt();
        let speeds: Vec<f64> = [0.2, 0.7, 0.95, 1.0, 1.05, 1.5, 3.0]
            .iter()
            .map(|r| r * wn)
            .collect();
        let unbalances = &model.layout().unwrap().unbalances;
        let r = unbalance_response(model.matrices(), unbalances, &speeds).unwrap();
        println!("Jeffcott on {name} supports, k = {k:.6e} N/m, ω_n = {wn:.4} rad/s");
        println!(
            "{:>10} {:>14} {:>14} {:>10} {:>10}",
            "Ω (rad/s)", "|Y| closed", "|Y| FE", "rel. err", "Z/(−iY)−1"
        );
        for (j, &w) in speeds.iter().enumerate() {
            // (13.3): Y = UΩ²e^{iφ}/(k − mΩ² + iΩc), Z = −iY (a forward circle).
            let exact =
                Complex::from_polar(1e-4 * w * w, phase) / Complex::new(k - m * w * w, w * 20.0);
            let (y, z) = (r.amplitudes[(4, j)], r.amplitudes[(5, j)]);
            let err = ((y - exact) / exact).norm();
            let circ = (z / (y * Complex::new(0.0, -1.0)) - 1.0).norm();
            println!(
                "{w:>10.3} {:>14.6e} {:>14.6e} {err:>10.2e} {circ:>10.2e}",
                exact.norm(),
                y.norm()
            );
            assert!(err < 1e-6, "{name} at {w}: {y} vs {exact}");
            assert!(circ < 1e-9, "{name} at {w}: not a forward circle");
            // No tilt at midspan by symmetry: the gyroscopic terms do not enter.
            assert!(r.amplitudes[(6, j)].norm() < 1e-9 * y.norm());
        }
        let (ys, zs) = r.node_magnitudes_m(1);
        assert_eq!(ys.len(), speeds.len());
        assert!((ys[3] / zs[3] - 1.0).abs() < 1e-9);
    }
}

#[test]
fn bad_unbalances_and_speeds_are_named() {
    let (model, _, _) = jeffcott(1e8, 0.0, 0.0);
    let u = |node: usize, magnitude_kg_m: f64| Unbalance {
        node,
        magnitude_kg_m,
        phase_rad: 0.0,
    };
    let e = unbalance_response(model.matrices(), &[u(3, 1e-4)], &[10.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("unbalances[0].node: 3 (allowed: 0..=2"), "{e}");
    let e = unbalance_response(model.matrices(), &[u(1, 1e-4), u(1, -1.0)], &[10.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("unbalances[1].magnitude_kg_m"), "{e}");
    let e = unbalance_response(model.matrices(), &[u(1, 1e-4)], &[10.0, f64::NAN])
        .unwrap_err()
        .to_string();
    assert!(e.contains("speeds_rad_s[1]"), "{e}");
    // Undamped and exactly at resonance is singular only by luck of round-off; away from it
    // the undamped response is finite.
    let r = unbalance_response(model.matrices(), &[u(1, 1e-4)], &[0.0, 50.0]).unwrap();
    assert_eq!(r.amplitudes[(4, 0)].norm(), 0.0);
}
