//! Criterion benchmarks of the kernels: `cargo bench -p mrsfd-core`.
//! End-to-end figures and the SciPy comparison are in benchmarks/run.py.

use criterion::{criterion_group, criterion_main, Criterion};
use mrsfd_core::dynamics::{Counters, Drive, Rotordynamics};
use mrsfd_core::*;
use std::hint::black_box;

fn film_force(c: &mut Criterion) {
    let film = Film::new(&Model::article(), FilmQuadrature::default())
        .unwrap()
        .unwrap();
    // A journal state from the article's run-up near the peak (ψ = 240°, 1 A).
    let (r, v) = ([2.1e-5, -4.9e-5], [4.0e-3, 1.2e-3]);
    for current in [0.0, 0.3, 1.0] {
        c.bench_function(&format!("film_force/{current}A"), |b| {
            b.iter(|| {
                film.force(black_box(current), black_box(r), black_box(v))
                    .unwrap()
            })
        });
    }
}

fn right_hand_side(c: &mut Criterion) {
    let dynamics = Rotordynamics::new(&Model::article(), FilmQuadrature::default()).unwrap();
    let x = [1.0e-4, -2.9e-4, 2.0e-2, 1.5e-2, 2.1e-5, -4.9e-5];
    for current in [0.0, 1.0] {
        let drive = Drive {
            unbalance_angle: 1.0,
            speed: 200.0,
            acceleration: 150.0,
            current,
        };
        let counters = Counters::default();
        let w = dynamics
            .journal_velocity(&x, &drive, [0.0, 0.0], &counters)
            .unwrap();
        c.bench_function(&format!("rhs_warm/{current}A"), |b| {
            b.iter(|| {
                dynamics
                    .derivative(black_box(&x), &drive, w, &counters)
                    .unwrap()
            })
        });
    }
}

fn objective(c: &mut Criterion) {
    let mut group = c.benchmark_group("objective");
    group.sample_size(10);
    let options = SimulationOptions {
        record: false,
        ..SimulationOptions::default()
    };
    group.bench_function("R(10.5, 0.6), psi 240", |b| {
        b.iter(|| {
            simulate(
                &Model::article(),
                &SpeedSchedule::article_run_up(),
                &CurrentSchedule::LinearRamp {
                    from_a: 1.0,
                    to_a: 0.0,
                    start_s: 10.5,
                    duration_s: 0.6,
                },
                &options,
            )
            .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, film_force, right_hand_side, objective);
criterion_main!(benches);
