//! Batch evaluation of R(T, ΔT, ψ): same answers as single runs, for any thread count,
//! and a failed point is a value that does not take the others with it.

use mrsfd_core::objective::{evaluate_batch, DesignPoint, RampTemplate};
use mrsfd_core::*;

fn points() -> Vec<DesignPoint> {
    let psi = 240f64.to_radians();
    vec![
        DesignPoint {
            start_s: 10.5,
            duration_s: 0.6,
            unbalance_phase_rad: psi,
        },
        DesignPoint {
            start_s: 10.67,
            duration_s: 0.0,
            unbalance_phase_rad: psi,
        },
        DesignPoint {
            start_s: 10.5,
            duration_s: -0.1,
            unbalance_phase_rad: psi,
        },
        DesignPoint {
            start_s: 10.6,
            duration_s: 0.4,
            unbalance_phase_rad: 60f64.to_radians(),
        },
    ]
}

fn batch(threads: usize) -> Vec<Result<objective::Evaluation>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        evaluate_batch(
            &Model::article(),
            &SpeedSchedule::article_run_up(),
            RampTemplate::drop(),
            &points(),
            &SimulationOptions::default(),
            false,
        )
    })
}

#[test]
fn batch_matches_single_runs_and_keeps_failures_as_values() {
    let results = batch(2);
    assert_eq!(results.len(), 4);
    let msg = results[2].as_ref().unwrap_err().to_string();
    assert!(msg.contains("duration_s"), "{msg}");
    for (p, r) in points().iter().zip(&results) {
        if p.duration_s < 0.0 {
            continue;
        }
        let single = simulate(
            &Model::article(),
            &SpeedSchedule::article_run_up(),
            &RampTemplate::drop().schedule(p.start_s, p.duration_s),
            &SimulationOptions {
                unbalance_phase_rad: p.unbalance_phase_rad,
                record: false,
                ..Default::default()
            },
        )
        .unwrap();
        let b = r.as_ref().unwrap().max_radial_window_m;
        assert!(
            (b - single.max_radial_window.value).abs() < 1e-12,
            "{b} vs {}",
            single.max_radial_window.value
        );
    }
}

#[test]
fn batch_is_identical_for_one_and_two_threads() {
    let one: Vec<_> = batch(1)
        .into_iter()
        .map(|r| r.map(|e| e.max_radial_window_m.to_bits()).ok())
        .collect();
    let two: Vec<_> = batch(2)
        .into_iter()
        .map(|r| r.map(|e| e.max_radial_window_m.to_bits()).ok())
        .collect();
    assert_eq!(one, two);
}
