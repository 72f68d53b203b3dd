//! The general rotor's run-up (docs/theory/multi-dof.md §16): the Jeffcott limit of a
//! vanishing journal mass, the linear limit against the steady unbalance response, the
//! Craig–Bampton convergence of R on a two-disc overhung rotor, and named bad input.
//! The tables print with `-- --nocapture`.

use mrsfd_core::film::FilmQuadrature;
use mrsfd_core::general::*;
use mrsfd_core::response::{frequency_response, Direction, ResponseOptions};
use mrsfd_core::rotor::{
    craig_bampton, unbalance_response, Bearing, Disc, Material, Matrices, RotorLayout,
    ShaftElement, ShaftModel, Unbalance, DOF_PER_NODE,
};
use mrsfd_core::*;
use nalgebra::{DMatrix, DVector};
use std::time::Instant;

fn article_speed() -> SpeedSchedule {
    SpeedSchedule::CosineRamp {
        from_rad_s: 150.0,
        to_rad_s: 250.0,
        start_s: 10.2,
        duration_s: 1.0,
    }
}

/// The article's Jeffcott rotor (rotor.md §3) as a general rotor of four coordinates
/// (y, z, y_D, z_D): the journal carries `journal_mass`; the two identical dampers are two
/// dampers at the one journal, their cage springs 2 k_D in K; b_M's rotating part is H.
fn jeffcott_general(journal_mass: f64, film_model: FilmModel) -> GeneralRotor {
    let model = Model::article();
    let r = &model.rotor;
    let (m, k, kd2, bp) = (
        r.disc_mass_kg,
        r.shaft_stiffness_n_per_m,
        2.0 * r.cage_spring_stiffness_n_per_m,
        r.external_damping_n_s_per_m,
    );
    let bm = model.material_damping();
    let g = r.gravity_m_per_s2;
    let mut mass = DMatrix::zeros(4, 4);
    let mut stiffness = DMatrix::zeros(4, 4);
    let mut damping = DMatrix::zeros(4, 4);
    for (d, j) in [(0, 2), (1, 3)] {
        mass[(d, d)] = m;
        mass[(j, j)] = journal_mass;
        stiffness[(d, d)] = k;
        stiffness[(d, j)] = -k;
        stiffness[(j, d)] = -k;
        stiffness[(j, j)] = k + kd2;
        damping[(d, d)] = bp + bm;
        damping[(d, j)] = -bm;
        damping[(j, d)] = -bm;
        damping[(j, j)] = bm;
    }
    // The ω b_M (z − z_D), −ω b_M (y − y_D) terms of (3.1) on the left-hand side.
    let mut h = DMatrix::zeros(4, 4);
    for (i, j, v) in [
        (0, 1, bm),
        (0, 3, -bm),
        (1, 0, -bm),
        (1, 2, bm),
        (2, 1, -bm),
        (2, 3, bm),
        (3, 0, bm),
        (3, 2, -bm),
    ] {
        h[(i, j)] = v;
    }
    let damper = GeneralDamper {
        journal: Station::new(2, 3),
        damper: Damper {
            film_model,
            ..model.damper.clone()
        },
        fluid: model.fluid.clone(),
        current: None,
    };
    GeneralRotor {
        matrices: Matrices {
            mass,
            stiffness,
            damping,
            gyroscopic: DMatrix::zeros(4, 4),
        },
        rotating_damping: Some(h),
        gravity: Some(DVector::from_vec(vec![0.0, -m * g, 0.0, -journal_mass * g])),
        dampers: vec![damper.clone(), damper],
        unbalances: vec![RotorUnbalance {
            at: Station::new(0, 1),
            magnitude_kg_m: m * r.unbalance_eccentricity_m,
            phase_rad: 240f64.to_radians(),
        }],
        outputs: vec![Station::new(0, 1)],
    }
}

fn jeffcott_core(current: &CurrentSchedule, start: f64, end: f64) -> Simulation {
    simulate(
        &Model::article(),
        &article_speed(),
        current,
        &SimulationOptions {
            initial: Initial::Rest,
            start_time_s: Some(start),
            t_end_s: end,
            record: false,
            ..SimulationOptions::default()
        },
    )
    .unwrap()
}

/// The article's run-up at 1 A from rest at 0 s to 13 s (ψ = 240°): R of the general
/// rotor converges to the Jeffcott core's (massless journal) as the journal mass vanishes,
/// at first order (measured: −0.378, −0.0377, −0.00356 μm at m_j/m = 1e-2, 1e-3, 1e-4).
#[test]
fn jeffcott_limit_of_a_vanishing_journal_mass() {
    let current = CurrentSchedule::Constant { current_a: 1.0 };
    let (start, end) = (0.0, 13.0);
    let t = Instant::now();
    let reference = jeffcott_core(&current, start, end);
    let r_ref = reference.max_radial_window.value;
    println!(
        "Jeffcott core (massless journal): R = {:.4} μm at {:.4} s, {} steps, {:.0} ms",
        r_ref * 1e6,
        reference.max_radial_window.time,
        reference.stats.solver.steps,
        t.elapsed().as_secs_f64() * 1e3
    );
    println!("m_j / m    R (μm)      R − R_core (μm)   min film (μm)  steps   ms");
    let mut errors = Vec::new();
    for ratio in [1e-2, 1e-3, 1e-4] {
        let t = Instant::now();
        let rotor = jeffcott_general(ratio * 250.0, FilmModel::Biviscous);
        let run = run_up(
            &rotor,
            &article_speed(),
            &current,
            &RunUpOptions {
                start_time_s: start,
                t_end_s: end,
                ..RunUpOptions::default()
            },
        )
        .unwrap();
        let r = run.max_radial_window.value;
        println!(
            "{ratio:8.0e}  {:10.4}  {:+15.3e}   {:12.2}  {:6}  {:4.0}",
            r * 1e6,
            (r - r_ref) * 1e6,
            run.min_film_thickness[0].value * 1e6,
            run.stats.solver.steps,
            t.elapsed().as_secs_f64() * 1e3
        );
        // Both dampers sit on the one journal: the same film thickness.
        assert_eq!(run.min_film_thickness[0], run.min_film_thickness[1]);
        errors.push((r - r_ref).abs());
    }
    // First order: each tenth of the journal mass takes a tenth of the error (measured
    // ratios 10.0 and 10.6).
    assert!(
        errors
            .windows(2)
            .all(|w| (8.0..13.0).contains(&(w[0] / w[1]))),
        "the error does not fall like the journal mass: {errors:?}"
    );
    assert!(
        errors[2] < 0.04e-6,
        "m_j = 1e-4 m: |R − R_core| = {:.4} μm",
        errors[2] * 1e6
    );
}

/// With the film off (film_model "none") at constant speed, the orbit after the transient is
/// the steady linear unbalance response of `rotor::unbalance_response` (multi-dof.md §13),
/// (measured: 4.5e-7 at 120 rad/s, 2.9e-6 at 250 rad/s; each held to ten times that): the
/// unbalance, damping and gyroscopic signs of §16 are those of §13.
#[test]
fn linear_limit_is_the_steady_unbalance_response() {
    let mut rotor = jeffcott_general(2.5, FilmModel::NoFilm);
    // Damped enough that the transient dies within the run; no gravity (the response is
    // about the origin); a skew G on the disc to check the ω G sign; H is not in §13.
    rotor.matrices.damping[(0, 0)] += 5000.0;
    rotor.matrices.damping[(1, 1)] += 5000.0;
    rotor.matrices.gyroscopic[(0, 1)] = 20.0;
    rotor.matrices.gyroscopic[(1, 0)] = -20.0;
    rotor.rotating_damping = None;
    rotor.gravity = None;
    let unbalance = rotor.unbalances[0];
    println!("speed (rad/s)  orbit radius (μm)  steady response (μm)  relative error");
    for (speed_rad_s, tolerance) in [(120.0, 5e-6), (250.0, 3e-5)] {
        let run = run_up(
            &rotor,
            &SpeedSchedule::Constant { speed_rad_s },
            &CurrentSchedule::Constant { current_a: 0.0 },
            &RunUpOptions {
                t_end_s: 3.0,
                window_s: Some((2.8, 3.0)),
                ..RunUpOptions::default()
            },
        )
        .unwrap();
        // The four coordinates read as one "node" (y, z, ·, ·) of §13.
        let steady = unbalance_response(
            &rotor.matrices,
            &[Unbalance {
                node: 0,
                magnitude_kg_m: unbalance.magnitude_kg_m,
                phase_rad: unbalance.phase_rad,
            }],
            &[speed_rad_s],
        )
        .unwrap();
        let (y, z) = (steady.amplitudes[(0, 0)], steady.amplitudes[(1, 0)]);
        let i = nalgebra::Complex::new(0.0, 1.0);
        // Major semi-axis |A_f| + |A_b| of the elliptic orbit (§13).
        let major = ((y + i * z) / 2.0).norm() + ((y.conj() + i * z.conj()) / 2.0).norm();
        let r = run.max_radial_window.value;
        let error = (r - major) / major;
        println!(
            "{speed_rad_s:13.1}  {:17.5}  {:20.5}  {error:+.2e}",
            r * 1e6,
            major * 1e6
        );
        assert!(error.abs() < tolerance, "{speed_rad_s} rad/s: {error:e}");
    }
}

/// 1 m of 50 mm steel shaft in 20 elements, a 20 kg disc at node 7 and a 10 kg overhung
/// disc at node 20 (as tests/rotor_reduction.rs), on two SFDs at nodes 0 and 14 whose cage
/// springs (2 MN/m) are the bearings; material damping C = 3e-5 s · K.
fn overhung_structure() -> Matrices {
    let element = ShaftElement {
        length_m: 0.05,
        inner_diameter_m: 0.0,
        outer_diameter_m: 0.05,
        material: Material::steel(),
    };
    let disc = |node: usize, mass_kg: f64| Disc {
        node,
        mass_kg,
        polar_inertia_kg_m2: 0.5 * mass_kg * 0.15f64.powi(2),
        diametral_inertia_kg_m2: 0.25 * mass_kg * 0.15f64.powi(2),
    };
    let shaft = ShaftModel::new(RotorLayout {
        elements: vec![element; 20],
        discs: vec![disc(7, 20.0), disc(20, 10.0)],
        bearings: vec![
            Bearing::isotropic(0, 2e6, 0.0),
            Bearing::isotropic(14, 2e6, 0.0),
        ],
        ..RotorLayout::default()
    })
    .unwrap();
    let mut m = shaft.matrices().clone();
    m.damping = &m.stiffness * 3e-5;
    m
}

/// The overhung rotor on the article's damper and oil at nodes 0 and 14, reduced by
/// Craig–Bampton to the translations of nodes 0, 7, 14, 20 plus `modes` modes (None: the
/// full 84 coordinates). Outputs: disc 7, disc 20.
fn overhung_general(modes: Option<usize>) -> GeneralRotor {
    let full = overhung_structure();
    let n = full.dof_count();
    let mut ez = DVector::zeros(n);
    for node in 0..n / DOF_PER_NODE {
        ez[DOF_PER_NODE * node + 1] = 1.0;
    }
    let gravity_full = &full.mass * ez * (-9.81);
    let nodes = [0usize, 7, 14, 20];
    let (matrices, gravity, at) = match modes {
        Some(k) => {
            let kept: Vec<usize> = nodes
                .iter()
                .flat_map(|&node| [DOF_PER_NODE * node, DOF_PER_NODE * node + 1])
                .collect();
            let r = craig_bampton(&full, &kept, k).unwrap();
            let g = r.transform.transpose() * &gravity_full;
            let at: Vec<Station> = (0..4).map(|i| Station::new(2 * i, 2 * i + 1)).collect();
            (r.matrices, g, at)
        }
        None => (
            full,
            gravity_full,
            nodes.iter().map(|&node| Station::node(node)).collect(),
        ),
    };
    let model = Model::article();
    let damper = |journal: Station| GeneralDamper {
        journal,
        damper: model.damper.clone(),
        fluid: model.fluid.clone(),
        current: None,
    };
    GeneralRotor {
        matrices,
        rotating_damping: None,
        gravity: Some(gravity),
        dampers: vec![damper(at[0]), damper(at[2])],
        unbalances: vec![
            RotorUnbalance {
                at: at[1],
                magnitude_kg_m: 1e-3,
                phase_rad: 0.0,
            },
            RotorUnbalance {
                at: at[3],
                magnitude_kg_m: 5e-4,
                phase_rad: 1.0,
            },
        ],
        outputs: vec![at[1], at[3]],
    }
}

/// R at both discs through a run-up across both free-damper critical speeds (220 and
/// 323 rad/s) at 0 A, against the number of Craig–Bampton modes, and the cost of the
/// 10-mode run-up against the Jeffcott core's (both from rest, 0 to 13 s, default
/// tolerances). The convergence study runs at rtol 1e-10: at the default 1e-8 the full and
/// reduced models differ by a few nm from their step sequences alone (measured: the full
/// model moves 0.0014 μm from rtol 1e-8 to 1e-10, and 0.00002 μm from 1e-9 to 1e-10).
#[test]
fn reduced_run_up_converges_with_the_modes() {
    let speed = SpeedSchedule::CosineRamp {
        from_rad_s: 150.0,
        to_rad_s: 350.0,
        start_s: 10.2,
        duration_s: 1.0,
    };
    let current = CurrentSchedule::Constant { current_a: 0.0 };
    let run = |modes: Option<usize>, control: StepControl| {
        let rotor = overhung_general(modes);
        let options = RunUpOptions {
            start_time_s: 0.0,
            t_end_s: 13.0,
            control,
            ..RunUpOptions::default()
        };
        let t = Instant::now();
        let run = run_up(&rotor, &speed, &current, &options).unwrap();
        (run, t.elapsed().as_secs_f64())
    };
    let fine = StepControl {
        rtol: 1e-10,
        atol_m: 1e-13,
        ..StepControl::default()
    };
    let (full, full_time) = run(None, fine);
    let r_full: Vec<f64> = full
        .outputs_max_radial_window
        .iter()
        .map(|e| e.value)
        .collect();
    println!("rtol 1e-10, atol 1e-13 m:");
    println!(
        "modes  size  R disc 7 (μm)  − R_full   R disc 20 (μm)  − R_full   steps  rejected     ms"
    );
    let mut errors = Vec::new();
    for modes in [4usize, 8, 16] {
        let (r, time) = run(Some(modes), fine);
        let value: Vec<f64> = r
            .outputs_max_radial_window
            .iter()
            .map(|e| e.value)
            .collect();
        println!(
            "{modes:5}  {:4}  {:13.5}  {:+9.5}  {:14.5}  {:+9.5}  {:6}  {:8}  {:5.0}",
            8 + modes,
            value[0] * 1e6,
            (value[0] - r_full[0]) * 1e6,
            value[1] * 1e6,
            (value[1] - r_full[1]) * 1e6,
            r.stats.solver.steps,
            r.stats.solver.rejected_steps,
            time * 1e3
        );
        errors.push([(value[0] - r_full[0]).abs(), (value[1] - r_full[1]).abs()]);
    }
    println!(
        " full    84  {:13.5}  {:>9}  {:14.5}  {:>9}  {:6}  {:8}  {:5.0}",
        r_full[0] * 1e6,
        "",
        r_full[1] * 1e6,
        "",
        full.stats.solver.steps,
        full.stats.solver.rejected_steps,
        full_time * 1e3
    );
    for disc in 0..2 {
        assert!(
            errors[1][disc] < errors[0][disc] && errors[2][disc] < errors[1][disc],
            "output {disc}: the error does not fall with the modes: {errors:?}"
        );
        assert!(
            errors[2][disc] < 0.002e-6,
            "output {disc}: 16 modes {:.5} μm off",
            errors[2][disc] * 1e6
        );
    }

    let (ten, ten_time) = run(Some(10), StepControl::default());
    let t = Instant::now();
    let jeffcott = jeffcott_core(&CurrentSchedule::Constant { current_a: 1.0 }, 0.0, 13.0);
    let jeffcott_time = t.elapsed().as_secs_f64();
    println!(
        "cost of one run-up (default tolerances): 10 modes {:.0} ms ({} steps, {} film forces), \
         Jeffcott core {:.0} ms ({} steps, {} film forces): {:.1}× (budget 5×)",
        ten_time * 1e3,
        ten.stats.solver.steps,
        ten.stats.film_force_evaluations,
        jeffcott_time * 1e3,
        jeffcott.stats.solver.steps,
        jeffcott.stats.film_force_evaluations,
        ten_time / jeffcott_time
    );
}

fn field_of(result: Result<GeneralRun>) -> String {
    match result {
        Err(MrsfdError::InvalidInput { field, .. }) => field,
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn bad_input_is_named() {
    let good = || jeffcott_general(2.5, FilmModel::Biviscous);
    let speed = article_speed();
    let current = CurrentSchedule::Constant { current_a: 1.0 };
    let options = RunUpOptions {
        start_time_s: 10.0,
        t_end_s: 10.01,
        ..RunUpOptions::default()
    };
    type Edit = Box<dyn Fn(&mut GeneralRotor)>;
    let cases: Vec<(&str, Edit)> = vec![
        (
            "dampers[1].journal.y",
            Box::new(|r| r.dampers[1].journal.y = 4),
        ),
        (
            "dampers[0].journal.z",
            Box::new(|r| r.dampers[0].journal.z = 2),
        ),
        (
            "matrices.stiffness",
            Box::new(|r| r.matrices.stiffness = DMatrix::zeros(3, 3)),
        ),
        (
            "matrices.mass[1][1]",
            Box::new(|r| r.matrices.mass[(1, 1)] = f64::NAN),
        ),
        // A journal massless in z only; a massless disc; a mass matrix not positive definite.
        (
            "dampers[0].journal",
            Box::new(|r| r.matrices.mass[(3, 3)] = 0.0),
        ),
        (
            "matrices.mass[0][0]",
            Box::new(|r| r.matrices.mass[(0, 0)] = 0.0),
        ),
        (
            "matrices.mass",
            Box::new(|r| r.matrices.mass[(0, 0)] = -1.0),
        ),
        (
            "matrices.mass[1][0]",
            Box::new(|r| r.matrices.mass[(1, 0)] = 1.0),
        ),
        (
            "rotating_damping",
            Box::new(|r| r.rotating_damping = Some(DMatrix::zeros(4, 5))),
        ),
        ("gravity", Box::new(|r| r.gravity = Some(DVector::zeros(3)))),
        (
            "gravity[2]",
            Box::new(|r| r.gravity.as_mut().unwrap()[2] = f64::INFINITY),
        ),
        ("unbalances[0].at.z", Box::new(|r| r.unbalances[0].at.z = 9)),
        (
            "unbalances[0].magnitude_kg_m",
            Box::new(|r| r.unbalances[0].magnitude_kg_m = -1.0),
        ),
        ("outputs[0].y", Box::new(|r| r.outputs[0].y = 7)),
        ("outputs", Box::new(|r| r.outputs.clear())),
        (
            "dampers[1].damper.clearance_m",
            Box::new(|r| r.dampers[1].damper.clearance_m = f64::NAN),
        ),
        (
            "dampers[0].fluid.viscosity_pa_s",
            Box::new(|r| r.dampers[0].fluid.viscosity_pa_s = 0.0),
        ),
        (
            "dampers[0].damper.film_model",
            Box::new(|r| r.dampers[0].damper.film_model = FilmModel::Bingham),
        ),
        (
            "dampers[1].current.current_a",
            Box::new(|r| {
                r.dampers[1].current = Some(CurrentSchedule::Constant { current_a: -1.0 })
            }),
        ),
        // The disc free once the journals are held: no static position.
        (
            "matrices.stiffness",
            Box::new(|r| {
                for (i, j) in [(0, 0), (0, 2), (2, 0)] {
                    r.matrices.stiffness[(i, j)] = 0.0;
                }
            }),
        ),
    ];
    println!("bad input                              error names");
    for (field, edit) in &cases {
        let mut rotor = good();
        edit(&mut rotor);
        let named = field_of(run_up(&rotor, &speed, &current, &options));
        println!("{field:38} {named}");
        assert_eq!(&named, field);
    }
    let bad_options: Vec<(&str, RunUpOptions)> = vec![
        (
            "options.output",
            RunUpOptions {
                output: 1,
                ..options.clone()
            },
        ),
        (
            "options.t_end_s",
            RunUpOptions {
                t_end_s: 9.0,
                ..options.clone()
            },
        ),
        (
            "options.initial_state",
            RunUpOptions {
                initial: GeneralInitial::State(DVector::zeros(4)),
                ..options.clone()
            },
        ),
        (
            "options.initial_state[5]",
            RunUpOptions {
                initial: GeneralInitial::State(DVector::from_fn(8, |i, _| {
                    if i == 5 {
                        f64::NAN
                    } else {
                        0.0
                    }
                })),
                ..options.clone()
            },
        ),
    ];
    for (field, o) in &bad_options {
        let named = field_of(run_up(&good(), &speed, &current, o));
        println!("{field:38} {named}");
        assert_eq!(&named, field);
    }
}

/// A journal driven into its ring (no film, a large unbalance at the free-damper critical
/// speed) ends the run with a contact error at the ring, not a solver failure.
#[test]
fn journal_at_the_ring_is_a_contact() {
    let mut rotor = jeffcott_general(2.5, FilmModel::NoFilm);
    rotor.unbalances[0].magnitude_kg_m = 0.05;
    let result = run_up(
        &rotor,
        &SpeedSchedule::Constant { speed_rad_s: 169.4 },
        &CurrentSchedule::Constant { current_a: 0.0 },
        &RunUpOptions {
            t_end_s: 5.0,
            ..RunUpOptions::default()
        },
    );
    match result {
        Err(MrsfdError::Contact {
            time_s,
            radius_m,
            clearance_m,
            ..
        }) => {
            println!("contact at {time_s:.5} s, |r_D| = {radius_m:.6e} m");
            assert!(time_s > 0.0 && time_s < 5.0);
            assert!(
                (radius_m - clearance_m).abs() < 1e-9,
                "{radius_m} vs {clearance_m}"
            );
        }
        other => panic!("expected a contact, got {other:?}"),
    }
}

/// The article's Jeffcott rotor through the general model with a massless journal (§16.6)
/// and a settled start (§16.7) gives the core's R (default options: the settled orbit at the
/// first breakpoint, ψ = 240°) within README's 0.001 μm (measured +3.5e-8, +1.5e-4, +1.9e-5,
/// −3.3e-7 μm) at 1 A, 0 A, the sudden switch-off at 10.67 s and the drop (10.5 s, 0.6 s); and
/// its settled state is the core's shooting solution. Both starts are the one shooting
/// (periodic.rs), but the general rotor's sensitivities are under the step control and the
/// Jeffcott's are not, so the two Newton paths end apart within the shooting tolerance (with
/// the general's uncontrolled too, the differences were −3.1e-7, −4.7e-6, +4.1e-6, +5.1e-8 μm).
/// Both are below the run's own error: the core's R at 0 A moves by 1.7e-3 μm from rtol 1e-8
/// to 1e-9 (1121.58675 → 1121.58842 μm).
#[test]
fn jeffcott_rotor_through_the_general_model() {
    let drop = |t: f64, dt: f64| CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: t,
        duration_s: dt,
    };
    let cases = [
        ("1 A", CurrentSchedule::Constant { current_a: 1.0 }),
        ("0 A", CurrentSchedule::Constant { current_a: 0.0 }),
        ("switch-off 10.67 s", drop(10.67, 0.0)),
        ("drop (10.5, 0.6)", drop(10.5, 0.6)),
    ];
    let rotor = jeffcott_general(0.0, FilmModel::Biviscous);
    println!(
        "schedule             R core (μm)   R general (μm)  difference (μm)  ms core  ms general"
    );
    for (name, current) in &cases {
        let t = Instant::now();
        let core = simulate(
            &Model::article(),
            &article_speed(),
            current,
            &SimulationOptions {
                record: false,
                ..SimulationOptions::default()
            },
        )
        .unwrap();
        let core_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let general = run_up(
            &rotor,
            &article_speed(),
            current,
            &RunUpOptions {
                initial: GeneralInitial::Settled,
                start_time_s: core.start_time,
                t_end_s: 13.0,
                ..RunUpOptions::default()
            },
        )
        .unwrap();
        let general_ms = t.elapsed().as_secs_f64() * 1e3;
        let (a, b) = (
            core.max_radial_window.value,
            general.max_radial_window.value,
        );
        println!(
            "{name:20} {:12.5}  {:14.5}  {:+15.2e}  {core_ms:7.0}  {general_ms:9.0}",
            a * 1e6,
            b * 1e6,
            (b - a) * 1e6
        );
        assert!(
            (b - a).abs() < 1e-3 * 1e-6,
            "{name}: {:.2e} μm",
            (b - a) * 1e6
        );
        // The settled start: (y, z, y_D, z_D, ẏ, ż) against the core's (y, z, ẏ, ż, y_D, z_D).
        let x = &general.initial_state;
        let c = core.initial_state;
        let same = [(0, 0), (1, 1), (2, 4), (3, 5), (4, 2), (5, 3)];
        let scale = Model::article().damper.clearance_m;
        for (g, k) in same {
            let speed_scale = if g >= 4 { 150.0 } else { 1.0 };
            assert!(
                (x[g] - c[k]).abs() < 1e-6 * scale * speed_scale,
                "{name}: settled state [{g}] {} against the core's {}",
                x[g],
                c[k]
            );
        }
    }
}

/// A feedback current law (schedules.md §6) on the Jeffcott rotor through the general model
/// takes the core's decisions at the same sample instants and gives its R: the disc law reads
/// the output (the disc), the journal law the damper's journal; with a law on every damper
/// (two controllers on one sensor) the decisions are the same.
#[test]
fn a_feedback_law_on_the_general_rotor_is_the_cores() {
    use mrsfd_core::schedule::{Feedback, Measured};
    let law = |measured: Measured, threshold_m: f64| {
        CurrentSchedule::Feedback(Feedback {
            measured,
            high_a: 1.0,
            low_a: 0.0,
            switch_down_above_m: threshold_m,
            switch_up_below_m: 0.5 * threshold_m,
            ramp_s: 0.3,
            sample_period_s: 1e-3,
            peak_hold_revolutions: 2.0,
        })
    };
    let rotor = jeffcott_general(0.0, FilmModel::Biviscous);
    for (name, current) in [
        ("disc 300 μm", law(Measured::Disc, 300e-6)),
        ("journal 40 μm", law(Measured::Journal, 40e-6)),
    ] {
        let core = simulate(
            &Model::article(),
            &article_speed(),
            &current,
            &SimulationOptions {
                record: false,
                ..SimulationOptions::default()
            },
        )
        .unwrap();
        let options = RunUpOptions {
            initial: GeneralInitial::Settled,
            start_time_s: core.start_time,
            t_end_s: 13.0,
            ..RunUpOptions::default()
        };
        let general = run_up(&rotor, &article_speed(), &current, &options).unwrap();
        let (a, b) = (
            core.max_radial_window.value,
            general.max_radial_window.value,
        );
        println!(
            "{name}: R core {:.5} μm, general {:.5} μm ({:+.2e} μm); decisions {:?} / {:?}",
            a * 1e6,
            b * 1e6,
            (b - a) * 1e6,
            core.controller_decisions,
            general.controller_decisions
        );
        assert!(
            !core.controller_decisions.is_empty(),
            "{name}: the law never fired"
        );
        // Both dampers share the law: each has a controller, and they decide alike.
        for decisions in &general.controller_decisions {
            assert_eq!(decisions.len(), core.controller_decisions.len(), "{name}");
            for ((tg, lg), (tc, lc)) in decisions.iter().zip(&core.controller_decisions) {
                assert!(
                    (tg - tc).abs() < 1e-12,
                    "{name}: decided at {tg} against {tc}"
                );
                assert_eq!(lg, lc);
            }
        }
        assert!(
            (b - a).abs() < 1e-3 * 1e-6,
            "{name}: {:.2e} μm",
            (b - a) * 1e6
        );
    }
    // A sensor that is not there is named.
    let bad = RunUpOptions {
        feedback_damper: 2,
        ..RunUpOptions::default()
    };
    let e = run_up(
        &rotor,
        &article_speed(),
        &law(Measured::Journal, 40e-6),
        &bad,
    )
    .unwrap_err();
    assert!(e.to_string().contains("options.feedback_damper"), "{e}");
}

/// The overhung rotor of `overhung_general` as an FE rotor on damper stations (§17): its
/// bearings at nodes 0 and 14 become the dampers' cage springs.
fn overhung_on_dampers(modes: Option<usize>) -> RotorOnDampers {
    let mut structure = overhung_structure();
    for node in [0usize, 14] {
        for i in [DOF_PER_NODE * node, DOF_PER_NODE * node + 1] {
            structure.stiffness[(i, i)] -= 2e6;
        }
    }
    let model = Model::article();
    let station = |node: usize| DamperStation {
        node,
        cage_spring_stiffness_n_per_m: 2e6,
        damper: model.damper.clone(),
        fluid: model.fluid.clone(),
        current: None,
    };
    RotorOnDampers {
        structure,
        dampers: vec![station(0), station(14)],
        unbalances: vec![
            Unbalance {
                node: 7,
                magnitude_kg_m: 1e-3,
                phase_rad: 0.0,
            },
            Unbalance {
                node: 20,
                magnitude_kg_m: 5e-4,
                phase_rad: 1.0,
            },
        ],
        outputs: vec![7, 20],
        gravity_m_per_s2: 9.81,
        stiffness_proportional_damping_s: 0.0,
        modes,
    }
}

/// RotorOnDampers makes the same general rotor as the hand-built reduction (same R), keeps
/// every mode when asked to (then R is the full model's), reads any node back through T, and
/// names bad stations.
#[test]
fn rotor_on_damper_stations() {
    let speed = SpeedSchedule::CosineRamp {
        from_rad_s: 150.0,
        to_rad_s: 350.0,
        start_s: 10.2,
        duration_s: 1.0,
    };
    let current = CurrentSchedule::Constant { current_a: 0.0 };
    // Tight tolerances: at the default ones two equal models assembled in a different order
    // differ by ~1e-6 relative from their step sequences alone.
    let options = RunUpOptions {
        start_time_s: 10.0,
        t_end_s: 10.6,
        window_s: Some((10.0, 10.6)),
        record: true,
        control: StepControl {
            rtol: 1e-10,
            atol_m: 1e-13,
            ..StepControl::default()
        },
        ..RunUpOptions::default()
    };
    let by_hand = run_up(&overhung_general(Some(10)), &speed, &current, &options).unwrap();
    let assembled = overhung_on_dampers(Some(10)).assemble().unwrap();
    let stations = run_up(&assembled.rotor, &speed, &current, &options).unwrap();
    for k in 0..2 {
        let (a, b) = (
            by_hand.outputs_max_radial_window[k].value,
            stations.outputs_max_radial_window[k].value,
        );
        println!(
            "output {k}: by hand {:.6} μm, stations {:.6} μm",
            a * 1e6,
            b * 1e6
        );
        assert!((a - b).abs() < 1e-6 * a, "output {k}: {a} against {b}");
    }
    // Node 20 is kept: its row pair of T p is its own station; node 10 is not kept.
    let h = stations.history.as_ref().unwrap();
    let t = &assembled.transform;
    let last = h.positions.last().unwrap();
    let p = DVector::from_column_slice(last);
    let q = t * &p;
    let out = h.outputs[1].last().unwrap();
    assert!((q[DOF_PER_NODE * 20] - out[0]).abs() < 1e-15);
    assert!((q[DOF_PER_NODE * 20 + 1] - out[1]).abs() < 1e-15);
    assert!(q[DOF_PER_NODE * 10 + 1].is_finite() && q[DOF_PER_NODE * 10 + 1] != 0.0);

    // All interior modes: the full model's R.
    let full = overhung_on_dampers(None).assemble().unwrap();
    let interior = full.rotor.dof_count() - 8;
    let all = overhung_on_dampers(Some(interior)).assemble().unwrap();
    let fine = RunUpOptions {
        record: false,
        ..options.clone()
    };
    let r_full = run_up(&full.rotor, &speed, &current, &fine).unwrap();
    let r_all = run_up(&all.rotor, &speed, &current, &fine).unwrap();
    for k in 0..2 {
        let (a, b) = (
            r_full.outputs_max_radial_window[k].value,
            r_all.outputs_max_radial_window[k].value,
        );
        println!(
            "output {k}: full {:.6} μm, all {interior} modes {:.6} μm",
            a * 1e6,
            b * 1e6
        );
        assert!((a - b).abs() < 1e-6 * a, "output {k}: {a} against {b}");
    }

    type Edit = Box<dyn Fn(&mut RotorOnDampers)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("dampers[1].node", Box::new(|r| r.dampers[1].node = 21)),
        ("dampers[1].node", Box::new(|r| r.dampers[1].node = 0)),
        (
            "dampers[0].cage_spring_stiffness_n_per_m",
            Box::new(|r| r.dampers[0].cage_spring_stiffness_n_per_m = -1.0),
        ),
        (
            "unbalances[1].node",
            Box::new(|r| r.unbalances[1].node = 99),
        ),
        ("outputs[0]", Box::new(|r| r.outputs[0] = 21)),
        ("outputs", Box::new(|r| r.outputs.clear())),
        ("dampers", Box::new(|r| r.dampers.clear())),
        ("modes", Box::new(|r| r.modes = Some(1000))),
        // One damper and no bearing: the shaft tilts freely about the one journal held.
        ("matrices.stiffness", Box::new(|r| r.dampers.truncate(1))),
        (
            "gravity_m_per_s2",
            Box::new(|r| r.gravity_m_per_s2 = f64::NAN),
        ),
        (
            "dampers[0].damper.clearance_m",
            Box::new(|r| r.dampers[0].damper.clearance_m = 0.0),
        ),
    ];
    for (field, edit) in &cases {
        let mut rotor = overhung_on_dampers(Some(4));
        edit(&mut rotor);
        let named = match rotor.assemble() {
            Err(MrsfdError::InvalidInput { field, .. }) => field,
            other => panic!("{field}: expected an input error, got {other:?}"),
        };
        assert_eq!(&named, field);
    }
}

/// A batch gives each case the R of its own run, settled starts shared or not, and a bad
/// case its own error.
#[test]
fn a_batch_is_its_runs() {
    let rotor = jeffcott_general(0.0, FilmModel::Biviscous);
    let drop = |t: f64, dt: f64| CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: t,
        duration_s: dt,
    };
    let options = RunUpOptions {
        initial: GeneralInitial::Settled,
        start_time_s: 10.2,
        t_end_s: 11.2,
        ..RunUpOptions::default()
    };
    let cases = vec![
        GeneralCase {
            current: drop(10.5, 0.6),
            phase_shift_rad: 0.0,
        },
        GeneralCase {
            current: drop(10.7, 0.2),
            phase_shift_rad: 0.0,
        },
        GeneralCase {
            current: drop(10.5, 0.6),
            phase_shift_rad: 1.0,
        },
        GeneralCase {
            current: CurrentSchedule::Constant { current_a: -1.0 },
            phase_shift_rad: 0.0,
        },
    ];
    let batch = run_up_batch(&rotor, &article_speed(), &cases, &options);
    for (case, result) in cases.iter().zip(&batch).take(3) {
        let mut shifted = rotor.clone();
        shifted.unbalances[0].phase_rad += case.phase_shift_rad;
        let alone = run_up(&shifted, &article_speed(), &case.current, &options).unwrap();
        let r = result.as_ref().unwrap().max_radial_window.value;
        assert!(
            (r - alone.max_radial_window.value).abs() < 1e-12,
            "{r} against {alone:?}"
        );
    }
    match &batch[3] {
        Err(MrsfdError::InvalidInput { field, .. }) => assert!(field.ends_with("current_a")),
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// The general rotor's frequency response (§18) of the Jeffcott rotor equals the core's
/// (shooting with continuation, rotor.md) where the orbit is unique (1 A): its R, its Floquet
/// multipliers and its stability.
#[test]
fn steady_response_is_the_cores_frequency_response() {
    let rotor = jeffcott_general(0.0, FilmModel::Biviscous);
    let speeds = [160.0, 200.0, 240.0];
    let current = CurrentSchedule::Constant { current_a: 1.0 };
    let general = steady_response(&rotor, &speeds, &current, &RunUpOptions::default());
    let response_options = ResponseOptions {
        unbalance_phase_rad: 240f64.to_radians(),
        ..ResponseOptions::default()
    };
    let core = frequency_response(&Model::article(), &[1.0], &speeds, &response_options).unwrap();
    let up = core.iter().find(|b| b.direction == Direction::Up).unwrap();
    println!("speed (rad/s)  general (μm)  core (μm)");
    for (g, c) in general.iter().zip(&up.points) {
        let g = g.as_ref().unwrap();
        let (a, b) = (g.max_radial_m[0], c.max_radial_displacement_m);
        println!("{:13.1}  {:12.5}  {:9.5}", g.speed_rad_s, a * 1e6, b * 1e6);
        assert!(
            (a - b).abs() < 1e-5 * b,
            "{} rad/s: {a} against {b}",
            g.speed_rad_s
        );
        // The same orbit of the same map: the same Floquet multipliers (the general state
        // orders the coordinates differently; the eigenvalues do not see it). By modulus, as
        // the two monodromies come from flows at different tolerances.
        let moduli = |m: &[(f64, f64)]| {
            let mut r: Vec<f64> = m.iter().map(|(re, im)| re.hypot(*im)).collect();
            r.sort_by(|x, y| y.total_cmp(x));
            r
        };
        let (mg, mc) = (
            moduli(g.floquet_multipliers.as_ref().unwrap()),
            moduli(&c.floquet_multipliers),
        );
        println!("   |μ| general {mg:.6?}\n   |μ| core    {mc:.6?}");
        assert_eq!(mg.len(), mc.len());
        for (x, y) in mg.iter().zip(&mc) {
            assert!(
                (x - y).abs() < 1e-5,
                "{} rad/s: |μ| {mg:?} against {mc:?}",
                g.speed_rad_s
            );
        }
        assert_eq!(g.stable(), Some(c.stable));
    }
}

/// A structure with no damping of its own, its dampers near locked at 1 A: the transient
/// hardly decays, so periods alone do not settle; Newton on the period map does (§16.7).
/// The settled state repeats over a period integrated as tightly as Newton's flows (at the
/// default tolerances BDF's numerical damping of the undamped interior modes alone moves the
/// state by ~1e-5 of the scale over a period).
#[test]
fn a_lightly_damped_rotor_settles_by_newton() {
    let mut on_dampers = overhung_on_dampers(Some(6));
    on_dampers.structure.damping.fill(0.0);
    let rotor = on_dampers.assemble().unwrap().rotor;
    let speed = SpeedSchedule::Constant { speed_rad_s: 150.0 };
    let current = CurrentSchedule::Constant { current_a: 1.0 };
    let t = Instant::now();
    let settled = run_up(
        &rotor,
        &speed,
        &current,
        &RunUpOptions {
            initial: GeneralInitial::Settled,
            start_time_s: 10.0,
            t_end_s: 10.0 + 2.0 * std::f64::consts::PI / 150.0,
            control: StepControl {
                rtol: 1e-10,
                atol_m: 1e-13,
                ..StepControl::default()
            },
            ..RunUpOptions::default()
        },
    )
    .unwrap();
    let (x0, x1) = (&settled.initial_state, &settled.final_state);
    let n = rotor.dof_count();
    let c = Model::article().damper.clearance_m;
    let change = (0..x0.len())
        .map(|i| ((x1[i] - x0[i]) / if i < n { c } else { c * 150.0 }).abs())
        .fold(0.0, f64::max);
    println!(
        "settled in {:.0} ms; change over the next period {change:.2e} (scaled); R {:.3} μm",
        t.elapsed().as_secs_f64() * 1e3,
        settled.max_radial_run.value * 1e6
    );
    // Newton stops at a step below 1e-7 (scaled); the change over a period at these
    // tolerances is a few times that (measured 2.7e-7).
    assert!(change < 1e-6, "{change}");
}

/// The analytic Jacobian (§16.3, §16.6: the implicit function theorem at the massless
/// journals, the chain rule of the massive rows) against central differences of the
/// right-hand side, on the Jeffcott rotor (massless journal, H) and on the reduced overhung
/// rotor with a skew G coupling its journals, each at a moving state of a run.
#[test]
fn the_jacobian_is_the_derivative_of_the_right_hand_side() {
    use mrsfd_core::dynamics::Counters;
    use mrsfd_core::schedule::Rotation;
    let mut overhung = overhung_general(Some(6));
    // A gyroscopic coupling between the two journals' translations and a disc.
    for (i, j, v) in [(0, 5, 3.0), (1, 4, -2.0), (2, 3, 1.5)] {
        overhung.matrices.gyroscopic[(i, j)] += v;
        overhung.matrices.gyroscopic[(j, i)] -= v;
    }
    // Ten times the measured difference (2.8e-7 and 3.2e-8): dropping the ω b_M H term of
    // the Jeffcott's Jacobian gives 6.6e-3 in its massive rows, 1.2e-4 in its journal rows.
    let rotors = [
        (
            "Jeffcott, massless journal",
            jeffcott_general(0.0, FilmModel::Biviscous),
            3e-6,
        ),
        ("overhung, 6 modes, skew G", overhung, 3e-7),
    ];
    for (name, rotor, tolerance) in rotors {
        let run = run_up(
            &rotor,
            &article_speed(),
            &CurrentSchedule::Constant { current_a: 0.3 },
            &RunUpOptions {
                start_time_s: 10.0,
                t_end_s: 10.5,
                ..RunUpOptions::default()
            },
        )
        .unwrap();
        let eq = Equations::new(&rotor, FilmQuadrature::default()).unwrap();
        let x: Vec<f64> = run.final_state.iter().copied().collect();
        let rotation = Rotation {
            angle: 1.3,
            speed: 210.0,
            acceleration: 40.0,
        };
        let current = |_: usize| 0.3;
        let counters = Counters::default();
        let jac = eq.jacobian(&x, rotation, current, &counters).unwrap();
        let ns = x.len();
        let mut worst: f64 = 0.0;
        for k in 0..ns {
            let h = 1e-6 * x[k].abs().max(if k < eq.dof_count() { 1e-6 } else { 1e-4 });
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[k] += h;
            xm[k] -= h;
            let (mut fp, mut fm) = (vec![0.0; ns], vec![0.0; ns]);
            eq.derivative(&xp, rotation, current, &mut fp, &counters)
                .unwrap();
            eq.derivative(&xm, rotation, current, &mut fm, &counters)
                .unwrap();
            let column: Vec<f64> = (0..ns).map(|i| (fp[i] - fm[i]) / (2.0 * h)).collect();
            let size = column
                .iter()
                .chain(jac.column(k).iter())
                .fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..ns {
                worst = worst.max((jac[(i, k)] - column[i]).abs() / size.max(1e-300));
            }
        }
        println!("{name}: largest column-relative difference {worst:.2e} over {ns} columns");
        // The film Jacobian is accurate to ~3e-3 at worst (dynamics.rs, FILM_JACOBIAN_ERROR:
        // at a few mA); at 0.3 A and these states it is far better.
        assert!(worst < tolerance, "{name}: {worst:e}");
    }
}

/// Bad input around massless journals (§16.6), each named.
#[test]
fn bad_massless_journals_are_named() {
    let speed = article_speed();
    let current = CurrentSchedule::Constant { current_a: 1.0 };
    let options = RunUpOptions {
        start_time_s: 10.0,
        t_end_s: 10.01,
        ..RunUpOptions::default()
    };
    type Edit = Box<dyn Fn(&mut GeneralRotor)>;
    let cases: Vec<(&str, Edit)> = vec![
        // Half on the massless journal: it would enter no equation.
        (
            "unbalances[0].at",
            Box::new(|r| r.unbalances[0].at = Station::new(2, 1)),
        ),
        // The journal's coordinates swapped: another station sharing them.
        (
            "dampers",
            Box::new(|r| r.dampers[1].journal = Station::new(3, 2)),
        ),
        // No film and no damping of its own: its velocity follows from nothing.
        (
            "matrices.damping[2][2]",
            Box::new(|r| {
                for d in &mut r.dampers {
                    d.damper.film_model = FilmModel::NoFilm;
                }
                for i in 0..4 {
                    for j in [2, 3] {
                        r.matrices.damping[(i, j)] = 0.0;
                        r.matrices.damping[(j, i)] = 0.0;
                    }
                }
            }),
        ),
    ];
    for (field, edit) in &cases {
        let mut rotor = jeffcott_general(0.0, FilmModel::Biviscous);
        edit(&mut rotor);
        let named = field_of(run_up(&rotor, &speed, &current, &options));
        println!("{field:28} {named}");
        assert_eq!(&named, field);
    }
}
