//! Tier 1: agreement with an independent brute-force film force (root search of
//! docs/theory/film.md (5.2) as written + adaptive quadrature in Z and φ,
//! `tests/reference/film_reference.py`;
//! regenerate `tests/data/film_force_reference.json` with `python tests/reference/film_reference.py`).

use mrsfd_core::{Film, FilmModel, FilmQuadrature, Model};

fn reference_cases() -> Vec<serde_json::Value> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/film_force_reference.json"
    );
    let text = std::fs::read_to_string(path).expect("reference data");
    serde_json::from_str::<Vec<serde_json::Value>>(&text).unwrap()
}

fn relative_error(quadrature: FilmQuadrature) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for case in reference_cases() {
        let mut model = Model::article();
        model.damper.film_model = FilmModel::parse(case["model"].as_str().unwrap()).unwrap();
        let film = Film::new(&model, quadrature).unwrap().unwrap();
        let g = |k: &str| case[k].as_f64().unwrap();
        let f = film
            .force(
                g("current_a"),
                [g("yd_m"), g("zd_m")],
                [g("vyd_m_s"), g("vzd_m_s")],
            )
            .unwrap();
        let (fy, fz) = (g("fy_n"), g("fz_n"));
        let scale = fy.hypot(fz);
        let err = (f.force[0] - fy).hypot(f.force[1] - fz) / scale;
        out.push((
            case["label"].as_str().unwrap_or("?").to_string()
                + " "
                + case["model"].as_str().unwrap(),
            err,
        ));
    }
    out
}

/// Measured worst 8.3e-12 (the reference itself is good to ~1e-12).
#[test]
fn default_quadrature_matches_brute_force_to_1e_10() {
    for (label, err) in relative_error(FilmQuadrature::default()) {
        assert!(err < 1e-10, "{label}: relative error {err:.3e}");
    }
}

#[test]
fn refined_quadrature_matches_brute_force_to_1e_9() {
    let fine = FilmQuadrature {
        arc_points: 96,
        edge_points: 8,
    };
    for (label, err) in relative_error(fine) {
        assert!(err < 1e-9, "{label}: relative error {err:.3e}");
    }
}

/// Diagnostic: `cargo test --release --test film_reference -- --ignored --nocapture`.
#[test]
#[ignore]
fn print_errors_by_quadrature() {
    for (arc, edge) in [
        (40, 8),
        (40, 4),
        (32, 4),
        (24, 4),
        (20, 4),
        (16, 4),
        (24, 2),
        (24, 3),
        (32, 3),
    ] {
        let e = relative_error(FilmQuadrature {
            arc_points: arc,
            edge_points: edge,
        });
        let worst = e.iter().map(|x| x.1).fold(0.0, f64::max);
        let label = &e.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap().0;
        eprintln!("arc {arc} edge {edge}: worst {worst:.2e} at {label}");
    }
}
