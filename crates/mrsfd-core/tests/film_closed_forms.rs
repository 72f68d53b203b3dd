//! Tier 1, closed forms of the film force (docs/theory/film.md §7).

use mrsfd_core::{Film, FilmModel, FilmQuadrature, Model};

fn film(model: FilmModel, arc_points: usize) -> Film {
    let mut m = Model::article();
    m.damper.film_model = model;
    Film::new(
        &m,
        FilmQuadrature {
            arc_points,
            edge_points: 4,
        },
    )
    .unwrap()
    .unwrap()
}

/// π-film short damper on a circular centred orbit: journal at (e, 0) moving (0, eω).
#[test]
fn newtonian_circular_orbit_matches_pi_film_closed_form() {
    let m = Model::article();
    let (mu, r, l, c) = (
        m.fluid.viscosity_pa_s,
        0.075,
        m.damper.length_m,
        m.damper.clearance_m,
    );
    let omega = 200.0;
    for &ecc in &[0.05, 0.3, 0.6, 0.8] {
        let e = ecc * c;
        let f = film(FilmModel::Newtonian, 96)
            .force(0.0, [e, 0.0], [0.0, e * omega])
            .unwrap();
        let k = mu * r * l.powi(3) * omega / (c * c);
        let radial = -k * 2.0 * ecc * ecc / (1.0 - ecc * ecc).powi(2);
        let tangential = -k * std::f64::consts::PI * ecc / (2.0 * (1.0 - ecc * ecc).powf(1.5));
        let rel = ((f.force[0] - radial) / tangential)
            .abs()
            .max(((f.force[1] - tangential) / tangential).abs());
        assert!(
            rel < 1e-6,
            "ε = {ecc}: F = {:?}, expected ({radial}, {tangential}), rel {rel:e}",
            f.force
        );
    }
}
