//! Tier 1, the schedules evaluated directly (docs/theory/schedules.md): the drop and the rise
//! at chosen times, the sudden switch (ΔT = 0), tables, and the tabulated speed with its
//! rotation angle, each against the closed form written out here.

use mrsfd_core::schedule::{piece_index, speed_at, CurrentPiece};
use mrsfd_core::{CurrentSchedule, SpeedSchedule};
use std::f64::consts::PI;

/// I(t) as a run sees it: the piece in force at t (one-sided at a breakpoint: the later one).
fn current(schedule: &CurrentSchedule, t: f64) -> f64 {
    let pieces: Vec<CurrentPiece> = schedule.pieces();
    pieces[piece_index(&pieces, |p| p.start, t)].at(t)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn a_linear_drop_and_rise_take_their_values_at_chosen_times() {
    let drop = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.5,
        duration_s: 0.6,
    };
    for (t, expected) in [
        (0.0, 1.0),
        (10.49, 1.0),
        (10.5, 1.0),
        (10.65, 0.75),
        (10.8, 0.5),
        (11.1, 0.0),
        (13.0, 0.0),
    ] {
        assert!(
            close(current(&drop, t), expected),
            "drop at {t}: {}",
            current(&drop, t)
        );
    }
    let rise = CurrentSchedule::LinearRamp {
        from_a: 0.0,
        to_a: 1.0,
        start_s: 10.4,
        duration_s: 0.4,
    };
    for (t, expected) in [
        (10.0, 0.0),
        (10.5, 0.25),
        (10.7, 0.75),
        (10.8, 1.0),
        (12.0, 1.0),
    ] {
        assert!(
            close(current(&rise, t), expected),
            "rise at {t}: {}",
            current(&rise, t)
        );
    }
}

#[test]
fn a_sudden_switch_is_a_jump_at_its_time() {
    let switch = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.67,
        duration_s: 0.0,
    };
    assert_eq!(current(&switch, 10.669_999), 1.0);
    assert_eq!(current(&switch, 10.67), 0.0); // the later piece at the breakpoint
    assert_eq!(current(&switch, 11.0), 0.0);
    assert_eq!(switch.pieces().len(), 2, "one jump, no ramp piece");
}

#[test]
fn a_current_table_is_piecewise_linear_and_constant_outside() {
    let table = CurrentSchedule::Table {
        time_s: vec![10.0, 10.5, 11.0],
        current_a: vec![1.0, 0.2, 0.6],
    };
    for (t, expected) in [
        (9.0, 1.0),
        (10.25, 0.6),
        (10.5, 0.2),
        (10.75, 0.4),
        (11.0, 0.6),
        (12.0, 0.6),
    ] {
        assert!(
            close(current(&table, t), expected),
            "table at {t}: {}",
            current(&table, t)
        );
    }
}

#[test]
fn the_cosine_run_up_has_its_speed_acceleration_and_angle() {
    let (w1, w2, t0, ta) = (150.0, 250.0, 10.2, 1.0);
    let pieces = SpeedSchedule::article_run_up().pieces();
    for t in [9.0, 10.2, 10.45, 10.7, 11.0, 11.2, 12.5] {
        let r = speed_at(&pieces, t);
        let (speed, acceleration, angle) = if t <= t0 {
            (w1, 0.0, w1 * t)
        } else if t < t0 + ta {
            let x = PI * (t - t0) / ta;
            (
                w1 + (w2 - w1) * (1.0 - x.cos()) / 2.0,
                (w2 - w1) * PI / (2.0 * ta) * x.sin(),
                w1 * t + (w2 - w1) / 2.0 * ((t - t0) - ta / PI * x.sin()),
            )
        } else {
            (
                w2,
                0.0,
                w1 * (t0 + ta) + (w2 - w1) / 2.0 * ta + w2 * (t - t0 - ta),
            )
        };
        assert!(close(r.speed, speed) && close(r.angle, angle), "{t}: {r:?}");
        assert!((r.acceleration - acceleration).abs() < 1e-9, "{t}: {r:?}");
    }
}

#[test]
fn a_speed_table_interpolates_and_integrates_its_angle() {
    let table = SpeedSchedule::Table {
        time_s: vec![1.0, 2.0, 4.0],
        speed_rad_s: vec![100.0, 200.0, 100.0],
    };
    let pieces = table.pieces();
    // ω and ϑ = ∫ω dt (ϑ = ω₀ t before the table), the trapezoids written out.
    for (t, speed, angle) in [
        (0.5, 100.0, 50.0),
        (1.5, 150.0, 100.0 + 0.5 * (100.0 + 150.0) * 0.5),
        (2.0, 200.0, 100.0 + 150.0),
        (3.0, 150.0, 250.0 + 0.5 * (200.0 + 150.0)),
        (5.0, 100.0, 250.0 + 300.0 + 100.0),
    ] {
        let r = speed_at(&pieces, t);
        assert!(
            close(r.speed, speed) && close(r.angle, angle),
            "{t}: {r:?} vs {speed}, {angle}"
        );
    }
    assert!(close(speed_at(&pieces, 1.5).acceleration, 100.0));
    assert!(close(speed_at(&pieces, 3.0).acceleration, -50.0));
}
