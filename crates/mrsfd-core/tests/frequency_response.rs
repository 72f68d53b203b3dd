//! The nonlinear frequency response and the settled-orbit Newton behind it
//! (docs/theory/frequency-response.md; docs/validation.md §7).

use mrsfd_core::dynamics::{Counters, Rotordynamics};
use mrsfd_core::integrate::{Carry, JournalGuess, Segment, StepControl};
use mrsfd_core::periodic::{settled_orbit, Shooting};
use mrsfd_core::response::{branch, frequency_response, Direction, ResponseOptions, Stop};
use mrsfd_core::*;
use std::cell::Cell;
use std::f64::consts::{PI, TAU};

fn model_with_unbalance(eccentricity_m: f64) -> Model {
    let mut model = Model::article();
    model.rotor.unbalance_eccentricity_m = eccentricity_m;
    model
}

/// Runs `f` on the segment of constant speed and current of `model`.
fn on_segment<T>(model: &Model, speed: f64, current: f64, f: impl FnOnce(&Segment) -> T) -> T {
    let dynamics = Rotordynamics::new(model, FilmQuadrature::default()).unwrap();
    let (counters, guess, cancel) = (
        Counters::default(),
        Cell::new(JournalGuess::default()),
        Cancel::default(),
    );
    let segment = Segment {
        dynamics: &dynamics,
        speed: SpeedSchedule::Constant { speed_rad_s: speed }.pieces()[0],
        current: CurrentSchedule::Constant { current_a: current }.pieces()[0],
        unbalance_phase: 0.0,
        counters: &counters,
        journal_guess: &guess,
        cancel: &cancel,
    };
    f(&segment)
}

/// The monodromy matrix from the variational equations equals central differences of the
/// flow taken at a tolerance 1000× tighter. What is left (1e-4 to 1e-3 in scaled entries,
/// not shrinking with rtol) is the film Jacobian's own quadrature error, whose bound (3e-3 of
/// the film terms, `FILM_JACOBIAN_ERROR`, pinned in tests/dynamics.rs) bounds it here too;
/// differences of the flow at the run's tolerance are off by ~1e-2.
#[test]
fn monodromy_matches_central_differences_of_the_flow() {
    for (current, speed) in [(0.0, 169.0), (0.5, 200.0), (1.0, 228.0)] {
        let model = Model::article();
        on_segment(&model, speed, current, |segment| {
            let period = TAU / speed;
            let control = StepControl::default();
            let mut carry = Carry::default();
            // A point on (near) the orbit, where the film is as nonlinear as it gets.
            let orbit = settled_orbit(
                segment,
                segment.dynamics.static_state(),
                0.0,
                &control,
                &Shooting::default(),
                &mut Default::default(),
            )
            .unwrap();
            let x0 = orbit.state;
            let (_, phi) = segment
                .flow_with_monodromy(&control, (0.0, period), x0, &mut carry)
                .unwrap();
            let fine = StepControl {
                rtol: 1e-11,
                atol_m: 1e-14,
                ..control
            };
            let scale = segment.dynamics.state_scale(speed);
            let mut worst: f64 = 0.0;
            for j in 0..6 {
                let delta = 1e-5 * scale[j];
                let flow = |sign: f64| {
                    let mut x = x0;
                    x[j] += sign * delta;
                    let mut carry = Carry::default();
                    segment
                        .integrate(&fine, (0.0, period), x, &mut carry, &mut |_| Ok(()))
                        .unwrap()
                };
                let (plus, minus) = (flow(1.0), flow(-1.0));
                for i in 0..6 {
                    // Each entry in the units of the state scales: ∂(x_i/s_i)/∂(x_j/s_j).
                    let fd = (plus[i] - minus[i]) / (2.0 * delta) * scale[j] / scale[i];
                    let exact = phi[i][j] * scale[j] / scale[i];
                    worst = worst.max((fd - exact).abs());
                }
            }
            println!("{current} A, {speed} rad/s: worst scaled entry difference {worst:.2e}");
            assert!(worst < 3e-3, "{current} A, {speed} rad/s: {worst:e}");
        });
    }
}

/// Where the finite-difference Newton stalled (issue 9: 0 A, e_T = 0.5 μm at 160, 169.4 and
/// 175 rad/s; e_T = 50 μm at 160 rad/s), the Newton on the exact monodromy converges from
/// the warm-up in a few iterations, without the 100× tighter retry.
#[test]
fn shooting_converges_through_the_resonances() {
    for (eccentricity, speed) in [
        (0.5e-6, 160.0),
        (0.5e-6, 169.4),
        (0.5e-6, 175.0),
        (50e-6, 160.0),
    ] {
        let model = model_with_unbalance(eccentricity);
        let orbit = on_segment(&model, speed, 0.0, |segment| {
            settled_orbit(
                segment,
                segment.dynamics.static_state(),
                0.0,
                &StepControl::default(),
                &Shooting::default(),
                &mut Default::default(),
            )
        })
        .unwrap();
        println!(
            "e_T = {eccentricity:e} m, {speed} rad/s: {} Newton iterations",
            orbit.iterations
        );
        assert!(orbit.iterations <= 6, "{} iterations", orbit.iterations);
    }
}

/// The synchronous response of the linear Jeffcott rotor on springs k_D in parallel with a
/// linear damper c per support (docs/theory/frequency-response.md §4): the disc's radius.
fn linear_radius(model: &Model, c_lin: f64, w: f64) -> f64 {
    let r = &model.rotor;
    let (m, k, kd, bp) = (
        r.disc_mass_kg,
        r.shaft_stiffness_n_per_m,
        r.cage_spring_stiffness_n_per_m,
        r.external_damping_n_s_per_m,
    );
    // Disc: (k − mω² + iωb_P) R − k R_D = m e ω²; journal: (k + 2k_D + 2iωc) R_D = k R.
    let (a, b) = (k + 2.0 * kd, 2.0 * w * c_lin);
    let s = a * a + b * b;
    let (re, im) = (k - m * w * w - k * k * a / s, w * bp + k * k * b / s);
    m * r.unbalance_eccentricity_m * w * w / re.hypot(im)
}

/// c_lin = π η R_D L_D³ / (2 c³), the Newtonian short damper's linear damping
/// (docs/theory/film.md §6), with the viscosity the film has in the small-orbit limit.
fn linear_damping(model: &Model, viscosity: f64) -> f64 {
    let d = &model.damper;
    PI * viscosity * (d.gap_diameter_m / 2.0) * d.length_m.powi(3) / (2.0 * d.clearance_m.powi(3))
}

/// Where the closed form peaks, by golden section on [lo, hi].
fn linear_peak(model: &Model, c_lin: f64, (mut lo, mut hi): (f64, f64)) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if linear_radius(model, c_lin, a) > linear_radius(model, c_lin, b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    0.5 * (lo + hi)
}

/// The vertex of the parabola through the largest sample and its two neighbours.
fn sampled_peak(speeds: &[f64], values: &[f64]) -> f64 {
    let i = (1..values.len() - 1)
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap();
    let (x0, x1, x2) = (speeds[i - 1], speeds[i], speeds[i + 1]);
    let (y0, y1, y2) = (values[i - 1], values[i], values[i + 1]);
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    -b / (2.0 * a)
}

/// Small orbits are centred and the film is a linear damper: the half-amplitude follows the
/// closed form within 1 % from 150 to 250 rad/s, and the peak sits where the linear analysis
/// puts it. At 1 A the core must fill the gap (journal speed below τ_C h²/(3 η_C L_D)), so
/// the unbalance is 25× smaller, and the resonance near 228 rad/s is ~0.05 rad/s wide: its
/// peak is sampled every 0.002 rad/s.
#[test]
fn small_orbits_follow_the_linear_rotor_on_linear_dampers() {
    for (current, eccentricity, peak_window, peak_step) in
        [(0.0, 0.5e-6, 3.0f64, 0.05f64), (1.0, 0.02e-6, 0.1, 0.002)]
    {
        let model = model_with_unbalance(eccentricity);
        let viscosity = if current == 0.0 {
            model.fluid.viscosity_pa_s
        } else {
            model.fluid.core_viscosity_pa_s
        };
        let c_lin = linear_damping(&model, viscosity);
        let speeds: Vec<f64> = (0..=100).map(|i| 150.0 + i as f64).collect();
        let up = branch(
            &model,
            current,
            &speeds,
            Direction::Up,
            &ResponseOptions::default(),
        )
        .unwrap();
        assert_eq!(up.points.len(), speeds.len(), "{:?}", up.stop);
        let mut worst: f64 = 0.0;
        for p in &up.points {
            let linear = linear_radius(&model, c_lin, p.speed_rad_s);
            worst = worst.max((p.orbit_half_amplitude_m - linear).abs() / linear);
            assert!(p.stable, "{current} A, {} rad/s", p.speed_rad_s);
        }
        println!("{current} A: worst relative difference {worst:.2e} over 150–250 rad/s");
        assert!(worst < 0.01, "{current} A: {worst:e}");

        // The peak: the closed form's maximum against the sampled response's.
        let free_or_locked = {
            let c = mrsfd_core::linear::critical_speeds(&model).unwrap();
            if current == 0.0 {
                c.free_rad_s
            } else {
                c.locked_rad_s
            }
        };
        let expected = linear_peak(&model, c_lin, (free_or_locked - 5.0, free_or_locked + 5.0));
        let n = (2.0 * peak_window / peak_step).round() as usize;
        let fine: Vec<f64> = (0..=n)
            .map(|i| expected - peak_window + i as f64 * peak_step)
            .collect();
        let near = branch(
            &model,
            current,
            &fine,
            Direction::Up,
            &ResponseOptions::default(),
        )
        .unwrap();
        let half: Vec<f64> = near
            .points
            .iter()
            .map(|p| p.orbit_half_amplitude_m)
            .collect();
        let found = sampled_peak(&fine, &half);
        // The half-power bandwidth of the linear peak sets the scale of "where it sits".
        let peak = linear_radius(&model, c_lin, expected);
        let edge = |mut inside: f64, mut outside: f64| {
            for _ in 0..100 {
                let mid = 0.5 * (inside + outside);
                if linear_radius(&model, c_lin, mid) > peak / 2f64.sqrt() {
                    inside = mid;
                } else {
                    outside = mid;
                }
            }
            inside
        };
        let bandwidth = edge(expected, expected + 50.0) - edge(expected, expected - 50.0);
        println!(
            "{current} A: peak at {found:.4} rad/s, linear analysis {expected:.4} rad/s \
             (undamped {free_or_locked:.4}), half-power bandwidth {bandwidth:.4} rad/s"
        );
        assert!(
            (found - expected).abs() < 0.01 * bandwidth,
            "{current} A: {found} vs {expected}"
        );
    }
}

/// The article's unbalance: every current's response is single-valued, and both sweeps find
/// the same orbits (to the Newton tolerance, 1e-6 of the clearance in the state).
#[test]
fn up_and_down_sweeps_agree_where_the_response_is_single_valued() {
    let model = Model::article();
    let speeds: Vec<f64> = (0..=50).map(|i| 150.0 + 2.0 * i as f64).collect();
    let branches = frequency_response(
        &model,
        &[0.0, 0.5, 1.0],
        &speeds,
        &ResponseOptions::default(),
    )
    .unwrap();
    for pair in branches.chunks(2) {
        let (up, down) = (&pair[0], &pair[1]);
        assert_eq!(
            (up.direction, down.direction),
            (Direction::Up, Direction::Down)
        );
        assert_eq!(up.points.len(), speeds.len());
        assert_eq!(down.points.len(), speeds.len());
        let mut worst: f64 = 0.0;
        for (u, d) in up.points.iter().zip(down.points.iter().rev()) {
            assert_eq!(u.speed_rad_s, d.speed_rad_s);
            assert!(!u.jumped && !d.jumped);
            worst = worst.max((u.max_radial_displacement_m - d.max_radial_displacement_m).abs());
        }
        println!(
            "{} A: largest up/down difference {worst:.2e} m",
            up.current_a
        );
        assert!(worst < 1e-8, "{} A: {worst:e} m", up.current_a);
    }
}

/// Four times the article's unbalance at 0 A: the nonlinear film bends the resonance, the up
/// sweep jumps down past it at a higher speed than the down sweep jumps up, and between the
/// two jumps two stable orbits coexist; outside that band both sweeps agree. Each sweep's
/// fold trace turns first at the fold it meets (the up sweep's at the upper fold, 204.88
/// rad/s, a speed maximum; the down sweep's at the lower, 184.68 rad/s, a speed minimum) and
/// the jump lands one grid step past it in the sweep's direction, onto the other sweep's
/// orbit: down from 4787 to 815 μm at 206 rad/s, up from 1508 to 2903 μm at 184 rad/s.
#[test]
fn a_large_unbalance_shows_the_jump_and_coexisting_orbits() {
    let model = model_with_unbalance(200e-6);
    let speeds: Vec<f64> = (0..=50).map(|i| 150.0 + 2.0 * i as f64).collect();
    let options = ResponseOptions::default();
    let up = branch(&model, 0.0, &speeds, Direction::Up, &options).unwrap();
    let down = branch(&model, 0.0, &speeds, Direction::Down, &options).unwrap();
    let first_jump = |b: &response::Branch| {
        b.points
            .iter()
            .find(|p| p.jumped)
            .map(|p| p.speed_rad_s)
            .unwrap()
    };
    let (jump_up, jump_down) = (first_jump(&up), first_jump(&down));
    println!("jumps: up sweep at {jump_up} rad/s, down sweep at {jump_down} rad/s");
    assert!(jump_up > jump_down + 10.0, "{jump_up} vs {jump_down}");
    let at = |b: &response::Branch, w: f64| {
        b.points
            .iter()
            .find(|p| p.speed_rad_s == w)
            .map(|p| (p.max_radial_displacement_m, p.stable))
    };
    let mut coexisting = 0;
    for &w in &speeds {
        let (Some((u, u_stable)), Some((d, d_stable))) = (at(&up, w), at(&down, w)) else {
            continue;
        };
        if w < jump_down - 2.0 || w > jump_up + 2.0 {
            assert!((u - d).abs() < 1e-8, "{w} rad/s: {u} vs {d}");
        } else if u_stable && d_stable && (u - d).abs() > 0.1 * u.max(d) {
            coexisting += 1;
        }
    }
    assert!(
        coexisting >= 3,
        "{coexisting} speeds with two stable orbits"
    );

    // Pseudo-arclength through the folds: each sweep's trace turns twice, at a saddle-node
    // fold (a multiplier through +1), so the orbit is unstable exactly between the turns, and
    // each sweep jumped within one grid step past its fold.
    let mut folds = Vec::new();
    for (sweep, jump, other) in [(&up, jump_up, &down), (&down, jump_down, &up)] {
        let fold = &sweep.fold;
        assert!(sweep.fold_stop.is_none(), "{:?}", sweep.fold_stop);
        let turns: Vec<usize> = (1..fold.len() - 1)
            .filter(|&k| {
                let (before, after) = (
                    fold[k].speed_rad_s - fold[k - 1].speed_rad_s,
                    fold[k + 1].speed_rad_s - fold[k].speed_rad_s,
                );
                before * after < 0.0
            })
            .collect();
        assert_eq!(
            turns.len(),
            2,
            "{:?} sweep: turns at {turns:?}",
            sweep.direction
        );
        let switches: Vec<usize> = (1..fold.len())
            .filter(|&k| fold[k].stable != fold[k - 1].stable)
            .collect();
        assert_eq!(
            switches.len(),
            2,
            "{:?} sweep: switches at {switches:?}",
            sweep.direction
        );
        for (&turn, &switch) in turns.iter().zip(&switches) {
            // The stability changes on one side or the other of the sampled turning point.
            assert!(
                switch == turn || switch == turn + 1,
                "turn {turn}, switch {switch}"
            );
        }
        let first_fold = fold[turns[0]].speed_rad_s;
        println!(
            "{:?} sweep: folds at {:.3} and {:.3} rad/s, jumped at {jump} rad/s",
            sweep.direction, first_fold, fold[turns[1]].speed_rad_s
        );
        // The first turn is the fold the sweep meets: a speed maximum (the upper fold) for
        // the up sweep, a minimum (the lower fold) for the down sweep; the second the other.
        let going = up_or_down(sweep.direction);
        let first_step = fold[turns[0]].speed_rad_s - fold[turns[0] - 1].speed_rad_s;
        assert!(
            first_step * going > 0.0,
            "{:?} sweep: its trace turns first against its direction",
            sweep.direction
        );
        assert!(
            (fold[turns[1]].speed_rad_s - first_fold) * going < 0.0,
            "{:?} sweep: folds {first_fold}, {}",
            sweep.direction,
            fold[turns[1]].speed_rad_s
        );
        // Within one grid step (2 rad/s) past the fold in the sweep's direction: the up sweep
        // lands above the upper fold, the down sweep below the lower one.
        let past = (jump - first_fold) * going;
        assert!(
            past > 0.0 && past <= 2.0,
            "{:?} sweep: fold {first_fold}, jump {jump}",
            sweep.direction
        );
        // Down onto the small orbits for the up sweep, up onto the large ones for the down
        // sweep: the orbit it lands on is the other sweep's at that speed.
        let k = sweep.points.iter().position(|p| p.jumped).unwrap();
        let (before, landed) = (
            sweep.points[k - 1].max_radial_displacement_m,
            sweep.points[k].max_radial_displacement_m,
        );
        let (theirs, _) = at(other, jump).unwrap();
        println!(
            "{:?} sweep: R {:.3} → {:.3} μm at the jump, the {:?} sweep's {:.3} μm",
            sweep.direction,
            before * 1e6,
            landed * 1e6,
            other.direction,
            theirs * 1e6
        );
        assert!(
            (landed - before) * going < 0.0,
            "{:?} sweep: R {before} → {landed} at the jump",
            sweep.direction
        );
        assert!(
            (landed - theirs).abs() < 1e-8,
            "{:?} sweep at {jump} rad/s: {landed} vs the other sweep's {theirs}",
            sweep.direction
        );
        assert!(fold.iter().any(|p| !p.stable));
        folds.push((first_fold, fold[turns[1]].speed_rad_s));
    }
    // Both traces find the same two folds (the turns are sampled: measured 0.002 and 0.010
    // rad/s apart).
    let ((upper, lower), (lower_again, upper_again)) = (folds[0], folds[1]);
    assert!(
        (upper - upper_again).abs() < 0.1 && (lower - lower_again).abs() < 0.1,
        "{folds:?}"
    );
}

/// +1 for a sweep up in speed, −1 for one down.
fn up_or_down(direction: Direction) -> f64 {
    match direction {
        Direction::Up => 1.0,
        Direction::Down => -1.0,
    }
}

/// On rigid supports the shaft's rotating damping b_M destabilises the synchronous orbit
/// above ω_n (1 + b_P/b_M) (the classical internal-damping threshold): the Floquet
/// multipliers leave the unit circle there and nowhere else.
#[test]
fn floquet_multipliers_find_the_internal_damping_threshold() {
    let mut model = Model::article();
    model.damper.film_model = FilmModel::Rigid;
    let r = &model.rotor;
    let bm = r.material_damping_time_s * r.shaft_stiffness_n_per_m;
    let threshold = (r.shaft_stiffness_n_per_m / r.disc_mass_kg).sqrt()
        * (1.0 + r.external_damping_n_s_per_m / bm);
    let speeds: Vec<f64> = (0..=40).map(|i| 200.0 + i as f64).collect();
    let up = branch(
        &model,
        0.0,
        &speeds,
        Direction::Up,
        &ResponseOptions::default(),
    )
    .unwrap();
    for p in &up.points {
        let radius = p
            .floquet_multipliers
            .iter()
            .map(|(re, im)| re.hypot(*im))
            .fold(0.0, f64::max);
        assert_eq!(
            p.stable,
            p.speed_rad_s < threshold,
            "{} rad/s (threshold {threshold:.3}): spectral radius {radius}",
            p.speed_rad_s
        );
        // Four multipliers: the journal is held, only the disc moves.
        assert_eq!(p.floquet_multipliers.len(), 4);
    }
}

/// A branch that drives the journal into the ring stops there with the contact message and
/// keeps the points before it.
#[test]
fn a_branch_stops_cleanly_where_the_journal_would_touch_the_ring() {
    // Free journals (no film) and the article's unbalance: the journal reaches the ring on
    // the way into the free resonance at 169 rad/s.
    let mut model = Model::article();
    model.damper.film_model = FilmModel::NoFilm;
    let speeds: Vec<f64> = (0..=20).map(|i| 150.0 + 5.0 * i as f64).collect();
    let up = branch(
        &model,
        0.0,
        &speeds,
        Direction::Up,
        &ResponseOptions::default(),
    )
    .unwrap();
    let Some(Stop::Contact { speed_rad_s, .. }) = &up.stop else {
        panic!("no contact: {:?}", up.stop);
    };
    println!("{}", up.stop.as_ref().unwrap().message());
    assert!(up.points.len() >= 3 && up.points.len() < speeds.len());
    assert!(up.points.iter().all(|p| p.speed_rad_s < *speed_rad_s));
    assert!(up.stop.as_ref().unwrap().message().contains("damper ring"));
}

#[test]
fn bad_sweeps_name_the_field() {
    let model = Model::article();
    let options = ResponseOptions::default();
    let err = |currents: &[f64], speeds: &[f64]| {
        frequency_response(&model, currents, speeds, &options)
            .unwrap_err()
            .to_string()
    };
    assert!(err(&[], &[150.0, 160.0]).contains("currents_a"));
    assert!(err(&[-1.0], &[150.0, 160.0]).contains("currents_a[0]"));
    assert!(err(&[0.0], &[150.0]).contains("speeds_rad_s"));
    assert!(err(&[0.0], &[150.0, 150.0]).contains("speeds_rad_s[1]"));
    assert!(err(&[0.0], &[150.0, f64::NAN]).contains("speeds_rad_s[1]"));
}

/// Newton can converge from the last orbit of a branch straight onto another branch across a
/// fold (0.5 A, e_T = 200 μm, the down sweep from 192 to 190 rad/s lands on the upper orbit):
/// the short arclength probe flags it as the jump it is, and both sweeps' traces find the
/// same folds.
#[test]
fn a_jump_that_newton_makes_by_itself_is_flagged() {
    let model = model_with_unbalance(200e-6);
    let speeds: Vec<f64> = (0..=6).map(|i| 186.0 + 2.0 * i as f64).collect();
    let options = ResponseOptions::default();
    let folds = |b: &response::Branch| -> Vec<f64> {
        let f = &b.fold;
        let mut turns: Vec<f64> = (1..f.len() - 1)
            .filter(|&k| {
                (f[k].speed_rad_s - f[k - 1].speed_rad_s)
                    * (f[k + 1].speed_rad_s - f[k].speed_rad_s)
                    < 0.0
            })
            .map(|k| f[k].speed_rad_s)
            .collect();
        turns.sort_by(f64::total_cmp);
        turns
    };
    let (up, down) = (
        branch(&model, 0.5, &speeds, Direction::Up, &options).unwrap(),
        branch(&model, 0.5, &speeds, Direction::Down, &options).unwrap(),
    );
    let jumps = |b: &response::Branch| -> Vec<f64> {
        b.points
            .iter()
            .filter(|p| p.jumped)
            .map(|p| p.speed_rad_s)
            .collect()
    };
    println!(
        "0.5 A: up jumps {:?}, folds {:?}; down jumps {:?}, folds {:?}",
        jumps(&up),
        folds(&up),
        jumps(&down),
        folds(&down)
    );
    assert_eq!(jumps(&down).len(), 1);
    let (lower, upper) = (folds(&up), folds(&down));
    assert_eq!((lower.len(), upper.len()), (2, 2));
    for (a, b) in lower.iter().zip(&upper) {
        assert!((a - b).abs() < 0.05, "{a} vs {b}");
    }
    // The down sweep jumped on the first grid speed below the lower fold.
    assert!(jumps(&down)[0] < lower[0] && jumps(&down)[0] > lower[0] - 2.0);
}
