//! The current families beyond the article's linear drop (docs/theory/schedules.md §4–§8),
//! each against an independent form of the same current: the PCHIP against its closed form
//! and against the table it reduces to, I(ω) against the I(t) table through the same points,
//! the coil lag against the closed-form step response, the feedback law against the drop it
//! decides, and ∫ I² dt against its integral by hand.

use mrsfd_core::error::MrsfdError;
use mrsfd_core::schedule::{current_at, current_square_integral, speed_at, Feedback, Measured};
use mrsfd_core::*;

fn options() -> SimulationOptions {
    SimulationOptions {
        record: false,
        t_end_s: 11.2,
        ..SimulationOptions::default()
    }
}

fn r_of(model: &Model, speed: &SpeedSchedule, current: &CurrentSchedule) -> f64 {
    simulate(model, speed, current, &options())
        .unwrap()
        .max_radial_window
        .value
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A linear speed ramp 150 → 250 rad/s over [10.2, 11.2] s: I(ω) through it is piecewise linear
/// in time, with its kinks where ω crosses the knots.
fn linear_run_up() -> SpeedSchedule {
    SpeedSchedule::Table {
        time_s: vec![10.2, 11.2],
        speed_rad_s: vec![150.0, 250.0],
    }
}

#[test]
fn a_pchip_through_collinear_knots_is_the_straight_table() {
    let (t, i) = (vec![10.4, 10.6, 11.0], vec![1.0, 0.75, 0.25]);
    let pchip = CurrentSchedule::Pchip {
        time_s: t.clone(),
        current_a: i.clone(),
    };
    let table = CurrentSchedule::Table {
        time_s: t,
        current_a: i,
    };
    let m = Model::article();
    let speed = SpeedSchedule::article_run_up();
    let (a, b) = (r_of(&m, &speed, &pchip), r_of(&m, &speed, &table));
    assert!(relative(a, b) < 1e-9, "PCHIP {a} vs table {b}");
}

/// SciPy's PchipInterpolator on these knots (SciPy 1.17.1, `repr` of each value): the ends
/// use the three-point rule, the interior slopes the weighted harmonic mean.
#[test]
fn pchip_values_match_scipy() {
    let pchip = CurrentSchedule::Pchip {
        time_s: vec![10.0, 10.3, 10.5, 11.0, 11.6],
        current_a: vec![1.0, 0.9, 0.4, 0.35, 0.0],
    };
    pchip.validate().unwrap();
    let pieces = pchip.pieces();
    let scipy = [
        (9.0, 1.0),
        (10.1, 0.987_848_178_757_269_8),
        (10.4, 0.640_042_106_914_949_3),
        (10.75, 0.371_601_879_499_532_83),
        (11.3, 0.225_986_547_822_654_32),
        (12.0, 0.0),
    ];
    for (t, expected) in scipy {
        let i = current_at(&pieces, t);
        assert!(
            (i - expected).abs() < 1e-12,
            "I({t}) = {i}, SciPy {expected}"
        );
    }
}

#[test]
fn current_of_speed_on_a_linear_run_up_is_the_time_table_through_the_same_points() {
    let speeds = vec![170.0, 195.0, 215.0];
    let currents = vec![1.0, 0.4, 0.0];
    let of_speed = CurrentSchedule::SpeedTable {
        speed_rad_s: speeds.clone(),
        current_a: currents.clone(),
    };
    // ω = 150 + 100 (t − 10.2): the knots are crossed at these times.
    let times: Vec<f64> = speeds.iter().map(|w| 10.2 + (w - 150.0) / 100.0).collect();
    let table = CurrentSchedule::Table {
        time_s: times,
        current_a: currents,
    };
    let m = Model::article();
    let (a, b) = (
        r_of(&m, &linear_run_up(), &of_speed),
        r_of(&m, &linear_run_up(), &table),
    );
    assert!(relative(a, b) < 1e-9, "I(ω) {a} vs I(t) {b}");
}

/// On the article's cosine run-up, and on a slower one, every recorded I equals the table at
/// the recorded ω: the law switches at the same speeds whatever the acceleration time.
#[test]
fn current_of_speed_switches_at_the_same_speeds_under_any_acceleration_time() {
    let speeds = [175.0, 190.0, 205.0, 230.0];
    let currents = [1.0, 0.6, 0.1, 0.0];
    let law = CurrentSchedule::SpeedTable {
        speed_rad_s: speeds.to_vec(),
        current_a: currents.to_vec(),
    };
    let table_at = |w: f64| {
        if w <= speeds[0] {
            return currents[0];
        }
        if w >= speeds[3] {
            return currents[3];
        }
        let j = speeds.iter().rposition(|&s| s <= w).unwrap();
        currents[j]
            + (currents[j + 1] - currents[j]) * (w - speeds[j]) / (speeds[j + 1] - speeds[j])
    };
    for duration_s in [1.0, 1.6] {
        let speed = SpeedSchedule::CosineRamp {
            from_rad_s: 150.0,
            to_rad_s: 250.0,
            start_s: 10.2,
            duration_s,
        };
        let o = SimulationOptions {
            record: true,
            t_end_s: 10.2 + duration_s,
            ..options()
        };
        let s = simulate(&Model::article(), &speed, &law, &o).unwrap();
        assert!(s.history.t.len() > 100);
        for (w, i) in s.history.speed.iter().zip(&s.history.current) {
            assert!(
                (i - table_at(*w)).abs() < 1e-9,
                "t_a = {duration_s}: I = {i} at ω = {w}, table {}",
                table_at(*w)
            );
        }
        // And the drop really happens inside the run.
        assert_eq!(*s.history.current.last().unwrap(), 0.0);
    }
}

#[test]
fn the_coil_lag_follows_the_closed_form_step_and_ramp_responses() {
    let tau = 0.02;
    // A switch 1 → 0 A at 10.5 s: I = e^{−(t − 10.5)/τ} after it.
    let switch = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.5,
        duration_s: 0.0,
    };
    let pieces = switch.compile(&SpeedSchedule::article_run_up().pieces(), tau);
    for t in [10.4, 10.5, 10.51, 10.55, 10.7] {
        let expected = if t < 10.5 {
            1.0
        } else {
            (-(t - 10.5) / tau).exp()
        };
        let i = current_at(&pieces, t);
        assert!((i - expected).abs() < 1e-13, "I({t}) = {i} vs {expected}");
    }
    // A ramp 1 → 0 A over [10.5, 10.6] s, slope −10 A/s: lags the ramp by τ, then decays.
    let ramp = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.5,
        duration_s: 0.1,
    };
    let pieces = ramp.compile(&SpeedSchedule::article_run_up().pieces(), tau);
    let on_ramp = |s: f64| 1.0 - 10.0 * (s - tau) - 10.0 * tau * (-s / tau).exp();
    for s in [0.0, 0.01, 0.05, 0.1] {
        let i = current_at(&pieces, 10.5 + s);
        assert!(
            (i - on_ramp(s)).abs() < 1e-12,
            "ramp at +{s}: {i} vs {}",
            on_ramp(s)
        );
    }
    let at_end = on_ramp(0.1);
    for s in [0.01, 0.1] {
        let i = current_at(&pieces, 10.6 + s);
        let expected = at_end * (-s / tau).exp();
        assert!((i - expected).abs() < 1e-12, "after: {i} vs {expected}");
    }
}

/// I(ω) on the cosine run-up through a lag: against an RK4 integration of τ İ + I = I_cmd(t)
/// with the command taken from the unlagged pieces.
#[test]
fn the_coil_lag_of_a_speed_law_matches_a_direct_integration() {
    let law = CurrentSchedule::SpeedTable {
        speed_rad_s: vec![180.0, 200.0, 220.0],
        current_a: vec![1.0, 0.3, 0.0],
    };
    let speed = SpeedSchedule::article_run_up().pieces();
    let (command, actual) = (law.compile(&speed, 0.0), law.compile(&speed, 0.02));
    let (mut t, mut i, h) = (10.2, 1.0, 1e-5);
    let f = |t: f64, i: f64| (current_at(&command, t) - i) / 0.02;
    while t < 11.2 - 0.5 * h {
        let k1 = f(t, i);
        let k2 = f(t + 0.5 * h, i + 0.5 * h * k1);
        let k3 = f(t + 0.5 * h, i + 0.5 * h * k2);
        let k4 = f(t + h, i + h * k3);
        i += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        t += h;
        let closed = current_at(&actual, t);
        // RK4 across the command's kinks is first order there: 1e-5 s steps leave ~1e-8.
        assert!(
            (closed - i).abs() < 1e-7,
            "t = {t}: closed {closed}, RK4 {i}"
        );
    }
}

/// A coil of time constant τ follows the drop's ramp at a delay τ (docs/theory/schedules.md
/// §7: I = u(t − τ) + aτ e^{−(t−T)/τ}), so its R is that of the drop started τ later, not a
/// bound between the drops at T and T + τ: up to R's time (10.84 s, inside the ramp) the lagged
/// current lies between the two drops', but R(lagged) − R(T + τ) is +4e-6, +9.4e-5, −8.0e-5 μm
/// at τ = 5, 10, 20 ms. An ideal coil (τ = 0) leaves R exactly as it is, and a vanishing τ
/// moves it by R'(T) τ only (no offset from the lag's closed form).
#[test]
fn the_coil_lag_moves_r_and_an_ideal_coil_does_not() {
    let drop = |start_s: f64| CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s,
        duration_s: 0.6,
    };
    let with_lag = |tau: f64| {
        let mut model = Model::article();
        model.fluid.coil_time_constant_s = tau;
        model
    };
    let speed = SpeedSchedule::article_run_up();
    let ideal = r_of(&Model::article(), &speed, &drop(10.5));
    // The article's value for this drop (tests/regression: 395.5 μm at the default tolerance).
    assert!((ideal * 1e6 - 395.5).abs() < 0.5, "{ideal}");
    // τ = 0 is the ideal coil: bitwise the run of the model that leaves the field at its
    // default.
    let zero = r_of(&with_lag(0.0), &speed, &drop(10.5));
    assert_eq!(zero.to_bits(), ideal.to_bits(), "{zero} vs {ideal}");
    // τ = 1 ns through the lag's closed form: R'(T) τ ≈ 1e-7 μm (measured 1.2e-7 μm).
    let tiny = r_of(&with_lag(1e-9), &speed, &drop(10.5));
    assert!(
        (tiny - ideal).abs() < 1e-6 * 1e-6,
        "τ = 1 ns moved R by {:.2e} μm",
        (tiny - ideal) * 1e6
    );
    // 20 ms: the drop 20 ms later (measured: 397.934045 against 397.934125 μm, while the
    // 20 ms moved R by 2.12 μm).
    let tau = 0.02;
    let lagged = r_of(&with_lag(tau), &speed, &drop(10.5));
    let later = r_of(&Model::article(), &speed, &drop(10.5 + tau));
    println!(
        "R: ideal {:.6} μm, τ = {tau} s {:.6} μm, drop {tau} s later {:.6} μm",
        ideal * 1e6,
        lagged * 1e6,
        later * 1e6
    );
    assert!(
        lagged - ideal > 2e-6,
        "a 20 ms lag should raise R as a later drop does: {lagged} vs {ideal}"
    );
    assert!(
        (lagged - later).abs() < 1e-3 * 1e-6,
        "τ = {tau} s: R = {lagged}, the drop {tau} s later {later}"
    );
}

fn feedback(threshold_m: f64) -> Feedback {
    Feedback {
        measured: Measured::Disc,
        high_a: 1.0,
        low_a: 0.0,
        switch_down_above_m: threshold_m,
        switch_up_below_m: 0.0,
        ramp_s: 0.3,
        sample_period_s: 1e-3,
        peak_hold_revolutions: 0.0,
    }
}

#[test]
fn a_feedback_law_that_never_fires_is_the_constant_high_current() {
    let speed = SpeedSchedule::article_run_up();
    let m = Model::article();
    let quiet = CurrentSchedule::Feedback(feedback(0.9));
    let s = simulate(&m, &speed, &quiet, &options()).unwrap();
    assert!(s.controller_decisions.is_empty());
    let constant = r_of(&m, &speed, &CurrentSchedule::Constant { current_a: 1.0 });
    assert_eq!(s.max_radial_window.value, constant);
}

/// The law decides at a sample instant when the sampled disc radius first reaches the
/// threshold; from there it is the ramp it commands, so the run equals the linear drop that
/// starts at that instant (to the integrator's tolerance: the feedback run restarts from the
/// dense output at the decision, the drop from a declared stop).
#[test]
fn a_feedback_law_decides_on_its_samples_and_then_runs_its_ramp() {
    let speed = SpeedSchedule::article_run_up();
    let m = Model::article();
    let law = CurrentSchedule::Feedback(feedback(300e-6));
    let o = SimulationOptions {
        record: true,
        ..options()
    };
    let s = simulate(&m, &speed, &law, &o).unwrap();
    assert_eq!(
        s.controller_decisions.len(),
        1,
        "{:?}",
        s.controller_decisions
    );
    let (t_decision, level) = s.controller_decisions[0];
    assert_eq!(level, 0.0);
    let k = (t_decision / 1e-3).round();
    assert!(
        (t_decision - k * 1e-3).abs() < 1e-12,
        "not a sample instant: {t_decision}"
    );
    // The history holds the decision instant itself, where the disc reached the threshold.
    let idx = s.history.t.iter().position(|&t| t == t_decision).unwrap();
    let radius = s.history.state[idx][0].hypot(s.history.state[idx][1]);
    assert!(radius >= 300e-6, "{radius}");
    let drop = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: t_decision,
        duration_s: 0.3,
    };
    let (a, b) = (s.max_radial_window.value, r_of(&m, &speed, &drop));
    assert!((a - b).abs() < 0.05e-6, "feedback {a} vs drop {b}");
    // Up to the decision the run is the constant 1 A one: its disc is under the threshold at
    // the sample before the decision and at or over it at the decision.
    let radius_at = |t_end_s: f64| {
        let o = SimulationOptions {
            t_end_s,
            ..options()
        };
        let c = CurrentSchedule::Constant { current_a: 1.0 };
        let x = simulate(&m, &speed, &c, &o).unwrap().final_state;
        x[0].hypot(x[1])
    };
    assert!(radius_at(t_decision - 1e-3) < 300e-6);
    assert!(radius_at(t_decision) >= 300e-6 - 1e-9);
}

#[test]
fn hysteresis_switches_back_when_the_vibration_falls() {
    let speed = SpeedSchedule::article_run_up();
    let law = CurrentSchedule::Feedback(Feedback {
        switch_up_below_m: 250e-6,
        ramp_s: 0.0,
        ..feedback(300e-6)
    });
    let o = SimulationOptions {
        t_end_s: 12.0,
        ..options()
    };
    let s = simulate(&Model::article(), &speed, &law, &o).unwrap();
    let levels: Vec<f64> = s.controller_decisions.iter().map(|d| d.1).collect();
    assert!(levels.len() >= 2, "{:?}", s.controller_decisions);
    for pair in levels.windows(2) {
        assert_ne!(pair[0], pair[1], "levels alternate: {levels:?}");
    }
}

#[test]
fn coil_energy_is_the_integral_of_the_current_squared() {
    let drop = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.5,
        duration_s: 0.6,
    };
    let s = simulate(
        &Model::article(),
        &SpeedSchedule::article_run_up(),
        &drop,
        &options(),
    )
    .unwrap();
    // The run starts with the acceleration at 10.2 s: 1 A to the drop, then
    // ∫ (1 − s/ΔT)² ds over ΔT = ΔT/3, then 0 A.
    assert_eq!(s.start_time, 10.2);
    let expected = 0.3 + 0.6 / 3.0;
    assert!(
        (s.coil_energy_a2s - expected).abs() < 1e-12,
        "{}",
        s.coil_energy_a2s
    );
    // Through a lag: the closed form of ∫ e^{−2s/τ} ds = τ/2 for a switch.
    let switch = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.5,
        duration_s: 0.0,
    };
    let pieces = switch.compile(&SpeedSchedule::article_run_up().pieces(), 0.02);
    let e = current_square_integral(&pieces, 10.0, 13.0);
    assert!((e - (0.5 + 0.01)).abs() < 1e-10, "{e}");
}

#[test]
fn knots_out_of_order_or_out_of_range_are_named() {
    let bad = [
        (
            CurrentSchedule::Pchip {
                time_s: vec![10.0, 10.5, 10.4],
                current_a: vec![1.0, 0.5, 0.0],
            },
            "current.time_s[2]",
        ),
        (
            CurrentSchedule::Pchip {
                time_s: vec![10.0, 10.5],
                current_a: vec![1.0, -0.5],
            },
            "current.current_a[1]",
        ),
        (
            CurrentSchedule::SpeedTable {
                speed_rad_s: vec![180.0, 170.0],
                current_a: vec![1.0, 0.0],
            },
            "current.speed_rad_s[1]",
        ),
        (
            CurrentSchedule::SpeedTable {
                speed_rad_s: vec![180.0, 2e5],
                current_a: vec![1.0, 0.0],
            },
            "current.speed_rad_s[1]",
        ),
        (
            CurrentSchedule::Feedback(Feedback {
                switch_up_below_m: 400e-6,
                ..feedback(300e-6)
            }),
            "current.switch_up_below_m",
        ),
        (
            CurrentSchedule::Feedback(Feedback {
                sample_period_s: 0.0,
                ..feedback(300e-6)
            }),
            "current.sample_period_s",
        ),
        (
            CurrentSchedule::Feedback(Feedback {
                peak_hold_revolutions: -1.0,
                ..feedback(300e-6)
            }),
            "current.peak_hold_revolutions",
        ),
    ];
    for (schedule, field) in bad {
        match schedule.validate() {
            Err(MrsfdError::InvalidInput { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{schedule:?}: {other:?}"),
        }
    }
    let mut m = Model::article();
    m.fluid.coil_time_constant_s = -0.01;
    match m.validate() {
        Err(MrsfdError::InvalidInput { field, .. }) => {
            assert_eq!(field, "fluid.coil_time_constant_s")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn speed_law_pieces_cover_the_whole_run_up() {
    let law = CurrentSchedule::SpeedTable {
        speed_rad_s: vec![150.0, 250.0],
        current_a: vec![1.0, 0.0],
    };
    let speed = SpeedSchedule::article_run_up().pieces();
    let pieces = law.compile(&speed, 0.0);
    for t in [9.0, 10.2, 10.5, 10.7, 11.0, 11.2, 12.0] {
        let w = speed_at(&speed, t).speed;
        let expected = 1.0 - (w - 150.0) / 100.0;
        assert!((current_at(&pieces, t) - expected).abs() < 1e-12, "t = {t}");
    }
}

/// The disc's radius swings within each revolution about its static sag, so a narrow band on
/// the instantaneous sample chatters (a decision every half revolution); a one-revolution peak
/// hold compares the amplitude a vibration monitor shows and decides a few times only, first at
/// the same instant (the hold starts empty, so the first crossing is the sample's own).
#[test]
fn a_peak_hold_stops_a_narrow_band_from_chattering() {
    let speed = SpeedSchedule::article_run_up();
    let decisions = |hold: f64| {
        let law = CurrentSchedule::Feedback(Feedback {
            switch_up_below_m: 250e-6,
            ramp_s: 0.0,
            peak_hold_revolutions: hold,
            ..feedback(300e-6)
        });
        let o = SimulationOptions {
            t_end_s: 12.0,
            ..options()
        };
        simulate(&Model::article(), &speed, &law, &o)
            .unwrap()
            .controller_decisions
    };
    let (instant, held) = (decisions(0.0), decisions(1.0));
    assert!(instant.len() > 40, "{}", instant.len());
    assert!(held.len() < 20, "{}", held.len());
    assert_eq!(instant[0].0, held[0].0);
}
