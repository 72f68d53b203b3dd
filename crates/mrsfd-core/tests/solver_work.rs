//! Pinned solver work (STYLE: pin the cost of a computation in a test, time it only in
//! benchmarks). A change that makes the integrator or the journal solve do more work fails
//! here; when a change legitimately lowers the counts, lower the snapshot with it.
//! Regenerate: `cargo test -p mrsfd-core --test solver_work -- --nocapture` (it prints the
//! counts; the release build's `run_up` example can differ by a few per cent at 0 A, where
//! the last bits of `powi` steer a handful of step rejections; the 0 A count moves by a few
//! per cent under any last-bit change of the film force for that reason, so it is pinned at
//! the top of the range seen: 12.8k–13.8k steps).

use mrsfd_core::*;

struct Snapshot {
    current: CurrentSchedule,
    steps: u64,
    rhs: u64,
    film: u64,
}

#[test]
fn solver_work_stays_within_the_snapshot() {
    let drop = |t: f64, dt: f64| CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: t,
        duration_s: dt,
    };
    let cases = [
        Snapshot {
            current: CurrentSchedule::Constant { current_a: 1.0 },
            steps: 11678,
            rhs: 15286,
            film: 25784,
        },
        Snapshot {
            current: CurrentSchedule::Constant { current_a: 0.0 },
            steps: 13763,
            rhs: 18406,
            film: 35880,
        },
        Snapshot {
            current: drop(10.5, 0.6),
            steps: 9672,
            rhs: 12265,
            film: 20636,
        },
    ];
    for case in cases {
        let sim = simulate(
            &Model::article(),
            &SpeedSchedule::article_run_up(),
            &case.current,
            &SimulationOptions {
                record: false,
                ..Default::default()
            },
        )
        .unwrap();
        // record = false keeps nothing per step: O(1) memory in the run length.
        assert!(sim.history.t.is_empty() && sim.history.state.is_empty());
        let s = sim.stats;
        eprintln!(
            "{:?}: steps {} rhs {} film {}",
            case.current, s.solver.steps, s.rhs_evaluations, s.film_force_evaluations
        );
        // 3 %: room for last-bit differences of libm between machines, not for more work.
        for (what, got, pinned) in [
            ("steps", s.solver.steps, case.steps),
            ("right-hand sides", s.rhs_evaluations, case.rhs),
            ("film forces", s.film_force_evaluations, case.film),
        ] {
            assert!(
                (got as f64) <= 1.03 * pinned as f64,
                "{:?}: {what} {got} > pinned {pinned}",
                case.current
            );
        }
    }
}
