//! Tier 3, convergence: halving the tolerance and doubling the film quadrature must not
//! move R by 0.05 μm (the objective surface near the optimum is a few μm flat,
//! docs/theory/integration.md §8);
//! and integration from rest, run long enough, converges to the shooting orbit.

use mrsfd_core::*;

/// R with the step tolerance `rtol` and `refine` times the default film quadrature.
fn r_um(current: &CurrentSchedule, rtol: f64, refine: usize) -> f64 {
    let mut o = SimulationOptions {
        record: false,
        ..SimulationOptions::default()
    };
    o.control.rtol = rtol;
    o.control.atol_m = rtol * 1e-3;
    o.quadrature.arc_points *= refine;
    o.quadrature.edge_points *= refine;
    simulate(
        &Model::article(),
        &SpeedSchedule::article_run_up(),
        current,
        &o,
    )
    .unwrap()
    .max_radial_window
    .value
        * 1e6
}

fn assert_converged(current: CurrentSchedule) {
    let rtol = SimulationOptions::default().control.rtol;
    let r0 = r_um(&current, rtol, 1);
    let r_tol = r_um(&current, rtol / 2.0, 1);
    let r_quad = r_um(&current, rtol, 2);
    let r_fine = r_um(&current, rtol / 10.0, 2);
    eprintln!(
        "{current:?}: R = {r0:.4} um; moves: half tolerance {:+.1e}, double quadrature {:+.1e}, \
         both with tolerance / 10 {:+.1e} um",
        r_tol - r0,
        r_quad - r0,
        r_fine - r0
    );
    for (what, r) in [
        ("half tolerance", r_tol),
        ("double quadrature", r_quad),
        ("both, tolerance / 10", r_fine),
    ] {
        assert!(
            (r - r0).abs() < 0.05,
            "{current:?}: R = {r0} um, {what}: {r} um"
        );
    }
}

#[test]
fn r_is_converged_at_constant_one_amp() {
    assert_converged(CurrentSchedule::Constant { current_a: 1.0 });
}

#[test]
fn r_is_converged_at_constant_zero_amp() {
    assert_converged(CurrentSchedule::Constant { current_a: 0.0 });
}

#[test]
fn r_is_converged_for_a_linear_drop() {
    assert_converged(CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.5,
        duration_s: 0.6,
    });
}

#[test]
fn r_is_converged_for_a_sudden_switch_off() {
    assert_converged(CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.67,
        duration_s: 0.0,
    });
}

/// Starting at rest and settling at constant speed converges to the shooting orbit;
/// the article's 10.2 s of settling leaves a residue of the start transient.
#[test]
fn integration_from_rest_converges_to_the_settled_orbit() {
    for current in [0.0, 1.0] {
        let schedule = CurrentSchedule::Constant { current_a: current };
        let speed = SpeedSchedule::Constant { speed_rad_s: 150.0 };
        let settle = |initial: Initial, t_end: f64| {
            let o = SimulationOptions {
                initial,
                start_time_s: Some(0.0),
                t_end_s: t_end,
                window_s: Some((t_end - 0.2, t_end)),
                record: false,
                ..SimulationOptions::default()
            };
            simulate(&Model::article(), &speed, &schedule, &o).unwrap()
        };
        let periodic = settle(Initial::Periodic, 40.0);
        let rest = settle(Initial::Rest, 40.0);
        let article = settle(Initial::Rest, 10.2);
        let gap = |a: &Simulation| {
            (0..4)
                .map(|i| {
                    (a.final_state[i] - periodic.final_state[i]).abs()
                        / if i < 2 { 1.0 } else { 150.0 }
                })
                .fold(0.0, f64::max)
        };
        eprintln!(
            "I = {current} A: rest 40 s vs periodic {:.3e} m; rest 10.2 s vs periodic (at 10.2 s) R {:.4} vs {:.4} um",
            gap(&rest),
            article.max_radial_window.value * 1e6,
            periodic.max_radial_window.value * 1e6
        );
        assert!(gap(&rest) < 1e-9, "I = {current}: {}", gap(&rest));
        let r_diff = (rest.max_radial_window.value - periodic.max_radial_window.value).abs();
        assert!(r_diff < 1e-9, "{r_diff}");
    }
}
