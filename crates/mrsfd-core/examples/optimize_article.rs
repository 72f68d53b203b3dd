//! The article's evolution search for one phase: `cargo run --release --example optimize_article -- 240`.
use mrsfd_core::objective::{RampTemplate, RunUpObjective};
use mrsfd_core::optimize::{Bounds, EvolutionMethod, EvolutionOptions, Executor};
use mrsfd_core::*;
use std::time::Instant;

fn main() {
    let psi: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(240.0);
    let model = Model::article();
    let speed = SpeedSchedule::article_run_up();
    let options = SimulationOptions {
        unbalance_phase_rad: psi.to_radians(),
        ..Default::default()
    };
    let t = Instant::now();
    let objective = RunUpObjective::new(&model, &speed, RampTemplate::drop(), &options).unwrap();
    let solver = EvolutionMethod::new(EvolutionOptions::default()).unwrap();
    let bounds = Bounds::new(
        vec![f64::NEG_INFINITY, 0.0],
        vec![f64::INFINITY, f64::INFINITY],
    )
    .unwrap();
    let result = Executor::new(&objective, solver)
        .bounds(bounds)
        .max_evaluations(400)
        .run()
        .unwrap();
    for (i, it) in result.iterations.iter().enumerate() {
        let c = &it.centre;
        print!(
            "{i:2} centre ({:.4}, {:.4}) {:8.3} |",
            c.x[0],
            c.x[1],
            c.value * 1e6
        );
        for k in &it.corners {
            print!(" ({:.4},{:.4}) {:.3}", k.x[0], k.x[1], k.value * 1e6);
        }
        println!(" | edges {:?} {:?}", it.edges, it.step);
    }
    let best = result.best.unwrap();
    println!(
        "psi {psi}: optimum T = {:.4} s, dT = {:.4} s, R = {:.3} um, ± {:?}; {} evaluations, {:?}; wall {:.2} s",
        best.x[0], best.x[1], best.value * 1e6, result.uncertainty, result.evaluations, result.termination,
        t.elapsed().as_secs_f64()
    );
}
