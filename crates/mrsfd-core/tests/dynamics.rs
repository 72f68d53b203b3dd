//! Tier 2 for the equations of motion: the journal solve and the reduced-ODE Jacobian.

use mrsfd_core::dynamics::{Counters, Drive, Rotordynamics};
use mrsfd_core::{FilmModel, FilmQuadrature, Model};
use proptest::prelude::*;

fn dynamics(film: FilmModel) -> Rotordynamics {
    let mut m = Model::article();
    m.damper.film_model = film;
    Rotordynamics::new(&m, FilmQuadrature::default()).unwrap()
}

/// Disc within ±600 μm, velocities up to 0.15 m/s, journal within 0.7 c, 0–1 A.
fn rotor_state() -> impl Strategy<Value = ([f64; 6], Drive)> {
    (
        prop::array::uniform6(-1.0..1.0f64),
        0.0..1.0f64,
        150.0..250.0f64,
        0.0..6.3f64,
    )
        .prop_map(|(u, current, speed, angle)| {
            let x = [
                6e-4 * u[0],
                6e-4 * u[1] - 1.9e-4,
                0.15 * u[2],
                0.15 * u[3],
                5e-4 * u[4],
                5e-4 * u[5],
            ];
            (
                x,
                Drive {
                    unbalance_angle: angle,
                    speed,
                    acceleration: 150.0,
                    current,
                },
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The safeguarded Newton converges from a cold start (w = 0) wherever the journal is,
    /// sticking or sliding, and the journal equations of docs/theory/rotor.md §3 hold at its
    /// answer.
    #[test]
    fn journal_velocity_solves_the_journal_equations((x, drive) in rotor_state()) {
        let dyn_ = dynamics(FilmModel::Biviscous);
        let counters = Counters::default();
        let w = dyn_.journal_velocity(&x, &drive, [0.0, 0.0], &counters).unwrap();
        let m = Model::article();
        let (k, kd, bm) = (m.rotor.shaft_stiffness_n_per_m, m.rotor.cage_spring_stiffness_n_per_m, m.material_damping());
        let film = dyn_.film().unwrap();
        let ff = film.force(drive.current, [x[4], x[5]], w).unwrap();
        let f = ff.force;
        let res_y = bm * (w[0] - x[2]) + k * (x[4] - x[0]) + 2.0 * kd * x[4] - drive.speed * bm * (x[1] - x[5]) - 2.0 * f[0];
        let res_z = bm * (w[1] - x[3]) + k * (x[5] - x[1]) + 2.0 * kd * x[5] + drive.speed * bm * (x[0] - x[4])
            - 2.0 * f[1] - m.rotor.disc_mass_kg * m.rotor.gravity_m_per_s2;
        // The residual as a velocity error, J⁻¹ G with J = b_M I − 2 ∂F/∂w. The stop aims at a
        // tenth of the default integrator tolerances (StepControl)
        // where the film Jacobian is as accurate as on run-up states; anywhere, it must stay
        // below them.
        let j = ff.jacobian;
        let (j00, j01, j10, j11) = (bm - 2.0 * j[0][0], -2.0 * j[0][1], -2.0 * j[1][0], bm - 2.0 * j[1][1]);
        let det = j00 * j11 - j01 * j10;
        let dw = [(j11 * res_y - j01 * res_z) / det, (j00 * res_z - j10 * res_y) / det];
        let tol = mrsfd_core::StepControl::default();
        let promised = (tol.rtol * w[0].abs().max(w[1].abs())).max(tol.atol_m * drive.speed);
        prop_assert!(dw[0].hypot(dw[1]) <= promised, "velocity error {dw:?} m/s > {promised:e} (residual ({res_y}, {res_z}) N)");
        prop_assert!(counters.newton.get() < 60);
    }

    /// The analytic Jacobian of the reduced ODE matches central differences of the right-hand side.
    #[test]
    fn reduced_jacobian_matches_finite_differences((x, drive) in rotor_state()) {
        // No film: exact. Biviscous: 2 %, as the film's velocity Jacobian is resolved to
        // about 1 % at the default quadrature (it only steers Newton).
        for (film, tol) in [(FilmModel::Biviscous, 2e-2), (FilmModel::NoFilm, 1e-6)] {
            let dyn_ = dynamics(film);
            let c = Counters::default();
            let j = dyn_.jacobian(&x, &drive, [0.0, 0.0], &c).unwrap();
            let scale = [1e-3, 1e-3, 0.2, 0.2, 1e-3, 1e-3];
            for col in 0..6 {
                let h = 1e-7 * scale[col];
                let (mut xp, mut xm) = (x, x);
                xp[col] += h;
                xm[col] -= h;
                let fp = dyn_.derivative(&xp, &drive, [0.0, 0.0], &c).unwrap().0;
                let fm = dyn_.derivative(&xm, &drive, [0.0, 0.0], &c).unwrap().0;
                for row in 0..6 {
                    let fd = (fp[row] - fm[row]) / (2.0 * h);
                    let col_scale = (0..6).map(|r| j[r][col].abs()).fold(0.0, f64::max);
                    prop_assert!((fd - j[row][col]).abs() <= tol * col_scale + 1e-9,
                        "{film:?} J[{row}][{col}] = {} vs FD {fd}", j[row][col]);
                }
            }
        }
    }
}

/// The journal Newton's stop assumes the film Jacobian it uses is accurate to e_J ≤ 3e-3
/// (`FILM_JACOBIAN_ERROR`) on the states a run-up visits; this pins e_J ≤ 2e-3 against
/// central differences of the discrete force at the default quadrature, over the currents
/// a drop passes (worst measured 1.6e-3 at 0.003 A: the layer past the core border thins as
/// the yield stress falls).
#[test]
fn film_jacobian_is_accurate_on_run_up_states() {
    use mrsfd_core::{simulate, CurrentSchedule, SimulationOptions, SpeedSchedule};
    let model = Model::article();
    let dyn_ = dynamics(FilmModel::Biviscous);
    let film = dyn_.film().unwrap();
    let counters = Counters::default();
    for current in [1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.003, 0.001] {
        let sim = simulate(
            &model,
            &SpeedSchedule::article_run_up(),
            &CurrentSchedule::Constant { current_a: current },
            &SimulationOptions {
                t_end_s: 11.2,
                ..SimulationOptions::default()
            },
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        for (k, x) in sim.history.state.iter().enumerate().step_by(53) {
            let drive = Drive {
                unbalance_angle: 0.0,
                speed: sim.history.speed[k],
                acceleration: 0.0,
                current,
            };
            let w = dyn_
                .journal_velocity(x, &drive, [0.0, 0.0], &counters)
                .unwrap();
            let rd = [x[4], x[5]];
            let f = film.force(current, rd, w).unwrap();
            let h = 1e-6 * w[0].hypot(w[1]);
            let norm = f.jacobian[0][0].abs().max(f.jacobian[1][1].abs());
            for j in 0..2 {
                let (mut wp, mut wm) = (w, w);
                wp[j] += h;
                wm[j] -= h;
                let fp = film.force(current, rd, wp).unwrap().force;
                let fm = film.force(current, rd, wm).unwrap().force;
                for i in 0..2 {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    worst = worst.max((fd - f.jacobian[i][j]).abs() / norm);
                }
            }
        }
        eprintln!("{current} A: film Jacobian relative error {worst:.2e}");
        assert!(
            worst < 2e-3,
            "{current} A: film Jacobian relative error {worst:e}"
        );
    }
}
