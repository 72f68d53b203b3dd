//! Tiers 1 and 4 for the rotor: linear critical speeds, the speed profile, Lewis's
//! run-up asymptote, and the article's published values
//! (docs/validation.md §1, §2, §5).

use mrsfd_core::linear::critical_speeds;
use mrsfd_core::schedule::speed_at;
use mrsfd_core::*;

fn run(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
) -> Simulation {
    simulate(model, speed, current, options).unwrap()
}

fn options() -> SimulationOptions {
    SimulationOptions {
        record: false,
        ..SimulationOptions::default()
    }
}

/// docs/theory/rotor.md §7: 169.4 rad/s with the dampers free, 228.0 rad/s with them locked.
#[test]
fn linear_critical_speeds_match_the_article() {
    let c = critical_speeds(&Model::article()).unwrap();
    assert!((c.free_rad_s - 169.4).abs() < 0.05, "{}", c.free_rad_s);
    assert!((c.locked_rad_s - 228.0).abs() < 0.05, "{}", c.locked_rad_s);
}

/// docs/theory/schedules.md §1: the rotor passes 195 rad/s at 10.67 s; the angle integrates
/// the speed.
#[test]
fn run_up_profile_passes_195_rad_s_at_10_67_s() {
    let pieces = SpeedSchedule::article_run_up().pieces();
    let (mut lo, mut hi) = (10.2, 11.2);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if speed_at(&pieces, mid).speed < 195.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!((lo - 10.67).abs() < 0.005, "195 rad/s at {lo} s");
    // ϑ(t₂) − ϑ(t₁) = ∫ω dt (Simpson, fine) across the ramp and its ends.
    let (t1, t2) = (10.0, 11.5);
    let n = 3000;
    let h = (t2 - t1) / n as f64;
    let mut integral = 0.0;
    for i in 0..=n {
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        integral += w * speed_at(&pieces, t1 + i as f64 * h).speed;
    }
    integral *= h / 3.0;
    let dtheta = speed_at(&pieces, t2).angle - speed_at(&pieces, t1).angle;
    assert!((dtheta - integral).abs() < 1e-9 * integral);
    let down = SpeedSchedule::article_run_down().pieces();
    assert!(
        (speed_at(&down, 10.2 + 0.47).speed - (400.0 - speed_at(&pieces, 10.67).speed)).abs()
            < 1e-9
    );
}

/// Lewis (1932): an undamped rotor accelerated at α through ω_n peaks at
/// 1.4672 e / √η with η = α/ω_n² (rigid supports: the film switched off).
#[test]
fn undamped_run_up_peaks_at_the_lewis_asymptote() {
    let mut model = Model::article();
    model.damper.film_model = FilmModel::Rigid;
    model.rotor.gravity_m_per_s2 = 0.0;
    model.rotor.external_damping_n_s_per_m = 0.0;
    model.rotor.material_damping_time_s = 1e-12;
    let wn = critical_speeds(&model).unwrap().locked_rad_s;
    let e = model.rotor.unbalance_eccentricity_m;
    for eta in [1e-3, 2.5e-4] {
        let alpha = eta * wn * wn;
        let (w_a, w_b) = (0.6 * wn, 1.4 * wn);
        let speed = SpeedSchedule::Table {
            time_s: vec![1.0, 1.0 + (w_b - w_a) / alpha],
            speed_rad_s: vec![w_a, w_b],
        };
        let sim = run(
            &model,
            &speed,
            &CurrentSchedule::Constant { current_a: 0.0 },
            &options(),
        );
        let lewis = 1.4672 * e / eta.sqrt();
        let ratio = sim.max_radial_window.value / lewis;
        assert!(
            (ratio - 1.0).abs() < 0.03,
            "η = {eta}: peak {} m, Lewis {lewis} m",
            sim.max_radial_window.value
        );
    }
}

/// docs/validation.md §1: ψ = 240°, constant 1 A: 453 μm (article), 454 μm (independent
/// implementation).
#[test]
fn article_constant_one_amp_peaks_at_453_um() {
    let sim = run(
        &Model::article(),
        &SpeedSchedule::article_run_up(),
        &CurrentSchedule::Constant { current_a: 1.0 },
        &options(),
    );
    let r = sim.max_radial_window.value * 1e6;
    assert!((r / 453.0 - 1.0).abs() < 0.01, "R = {r} um");
}

/// docs/validation.md §1: constant 0 A gives about 1120 μm in an independent implementation
/// of the same equations
/// (the article's 864 μm is not reproduced by the model that reproduces its other results).
#[test]
fn article_constant_zero_amp_peaks_near_1120_um() {
    let sim = run(
        &Model::article(),
        &SpeedSchedule::article_run_up(),
        &CurrentSchedule::Constant { current_a: 0.0 },
        &options(),
    );
    let r = sim.max_radial_window.value * 1e6;
    assert!((r / 1120.0 - 1.0).abs() < 0.01, "R = {r} um");
}

/// docs/validation.md §1: the optimized linear drop (T ≈ 10.5 s, ΔT ≈ 0.6 s) is about 40 %
/// below the sudden switch-off at 10.67 s.
#[test]
fn linear_drop_is_about_40_percent_below_sudden_switch_off() {
    let drop = |t: f64, dt: f64| CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: t,
        duration_s: dt,
    };
    let speed = SpeedSchedule::article_run_up();
    let sudden = run(&Model::article(), &speed, &drop(10.67, 0.0), &options())
        .max_radial_window
        .value;
    let linear = run(&Model::article(), &speed, &drop(10.5, 0.6), &options())
        .max_radial_window
        .value;
    let reduction = 1.0 - linear / sudden;
    assert!(
        (0.35..0.45).contains(&reduction),
        "sudden {sudden}, linear {linear}, reduction {reduction}"
    );
}

/// The settled orbit is found through the free-damper resonance (169.4 rad/s) with a small
/// unbalance at 0 A, where the one-period map contracts slowly: 165 and 170 rad/s failed with
/// "periodic orbit ... did not converge" (residual stalled at the integration noise).
#[test]
fn settled_orbit_through_the_free_damper_resonance() {
    let mut model = Model::article();
    model.rotor.unbalance_eccentricity_m = 0.5e-6;
    for speed in [160.0, 165.0, 169.4, 170.0, 175.0] {
        // One period from the settled state comes back to it.
        let o = SimulationOptions {
            record: false,
            t_end_s: std::f64::consts::TAU / speed,
            ..SimulationOptions::default()
        };
        let run = simulate(
            &model,
            &SpeedSchedule::Constant { speed_rad_s: speed },
            &CurrentSchedule::Constant { current_a: 0.0 },
            &o,
        )
        .unwrap_or_else(|e| panic!("{speed} rad/s: {e}"));
        // The shooting accepts a residual of 100 rtol in units of c (1e-9 m here).
        for i in [0, 1, 4, 5] {
            let miss = (run.final_state[i] - run.initial_state[i]).abs();
            assert!(miss < 2e-9, "{speed} rad/s, state {i}: {miss:e} m");
        }
    }
}

/// Small orbits are linear: at a small unbalance the settled orbit of the nonlinear model is the
/// synchronous response of the linear Jeffcott rotor on springs 2k_D in parallel with the two
/// film dampers, each c_lin = π η R_D L_D³ / (2 c³) (the centred π film, docs/theory/film.md
/// §7; η_C in place of η at 1 A while the core fills the gap). In complex form, r = y + i z
/// about the static position: synchronous whirl sees no shaft material damping, and
///   R_D (k + 2k_D + 2iω c_lin) = k R,   (k − mω² + iω b_P) R − k R_D = m e_T ω².
#[test]
fn small_orbits_match_the_linear_rotor_on_the_film_dampers() {
    use std::f64::consts::{PI, TAU};
    for (current, eccentricity, viscosity) in [(0.0, 0.5e-6, 0.1), (1.0, 0.02e-6, 3000.0)] {
        let mut model = Model::article();
        model.rotor.unbalance_eccentricity_m = eccentricity;
        let (m, k, kd, bp) = (250.0, 13e6, 8e6, 10.0);
        let (rd, l, c): (f64, f64, f64) = (0.075, 0.05, 1e-3);
        let c_lin = PI * viscosity * rd * l.powi(3) / (2.0 * c.powi(3));
        let mut worst: f64 = 0.0;
        for speed in [150.0, 160.0, 169.4, 180.0, 200.0, 228.0, 250.0] {
            let w: f64 = speed;
            // |R| from the complex equations, by hand: a + ib = (k + 2k_D) + 2iωc_lin.
            let (a, b) = (k + 2.0 * kd, 2.0 * w * c_lin);
            let (den_re, den_im) = {
                // k − mω² + iωb_P − k²/(a + ib)
                let s = a * a + b * b;
                (k - m * w * w - k * k * a / s, w * bp + k * k * b / s)
            };
            let linear = m * eccentricity * w * w / den_re.hypot(den_im);
            let options = SimulationOptions {
                t_end_s: TAU / w,
                ..SimulationOptions::default()
            };
            let run = simulate(
                &model,
                &SpeedSchedule::Constant { speed_rad_s: w },
                &CurrentSchedule::Constant { current_a: current },
                &options,
            )
            .unwrap();
            // The orbit's centre from its extent (samples are uneven in time), and its radius.
            let states = &run.history.state;
            let extent = |i: usize| {
                let lo = states.iter().map(|x| x[i]).fold(f64::INFINITY, f64::min);
                let hi = states
                    .iter()
                    .map(|x| x[i])
                    .fold(f64::NEG_INFINITY, f64::max);
                (0.5 * (lo + hi), 0.5 * (hi - lo))
            };
            let ((yc, hy), (zc, hz)) = (extent(0), extent(1));
            let half = 0.5 * (hy + hz);
            // The centre sits ~1 μm sideways of the static sag: the shaft's rotating damping
            // acts on the static deflection (ω b_M m g / k), an offset of its own.
            let offset = yc.hypot(zc - model.static_disc_sag());
            let error = (half - linear).abs() / linear;
            println!(
                "{current} A, {w} rad/s: orbit radius {half:.6e} m, linear {linear:.6e} m, \
                 relative difference {error:.2e}, centre offset {offset:.2e} m"
            );
            worst = worst.max(error);
        }
        assert!(
            worst < 0.01,
            "{current} A: worst relative difference {worst:e}"
        );
    }
}
