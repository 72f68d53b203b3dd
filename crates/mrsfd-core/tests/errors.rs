//! Bad input and failed runs: a clear error naming the field, never a panic or a NaN.

use mrsfd_core::*;

fn err_of(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
) -> String {
    simulate(model, speed, current, options)
        .unwrap_err()
        .to_string()
}

fn article_err(edit: impl Fn(&mut Model)) -> String {
    let mut m = Model::article();
    edit(&mut m);
    m.validate().unwrap_err().to_string()
}

type Edit = Box<dyn Fn(&mut Model)>;

#[test]
fn invalid_model_fields_are_named_with_their_range() {
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|m| m.rotor.disc_mass_kg = -250.0),
            "rotor.disc_mass_kg",
        ),
        (
            Box::new(|m| m.rotor.shaft_stiffness_n_per_m = 0.0),
            "rotor.shaft_stiffness_n_per_m",
        ),
        (
            Box::new(|m| m.damper.clearance_m = f64::NAN),
            "damper.clearance_m",
        ),
        (
            Box::new(|m| m.fluid.viscosity_pa_s = -0.1),
            "fluid.viscosity_pa_s",
        ),
        (
            Box::new(|m| m.fluid.core_viscosity_pa_s = 0.1),
            "fluid.core_viscosity_pa_s",
        ),
        (
            Box::new(|m| m.rotor.unbalance_eccentricity_m = f64::INFINITY),
            "rotor.unbalance_eccentricity_m",
        ),
    ];
    for (edit, field) in cases {
        let msg = article_err(edit);
        assert!(msg.contains(field) && msg.contains("allowed"), "{msg}");
    }
    let msg = article_err(|m| m.fluid.core_viscosity_pa_s = 0.05);
    assert!(msg.contains("greater than fluid.viscosity_pa_s"), "{msg}");
}

#[test]
fn invalid_schedules_are_named() {
    let table = SpeedSchedule::Table {
        time_s: vec![0.0, 2.0, 1.0],
        speed_rad_s: vec![150.0, 200.0, 250.0],
    };
    let msg = table.validate().unwrap_err().to_string();
    assert!(
        msg.contains("speed.time_s[2]") && msg.contains("strictly greater"),
        "{msg}"
    );
    let nan = CurrentSchedule::Table {
        time_s: vec![0.0, 1.0],
        current_a: vec![1.0, f64::NAN],
    };
    assert!(nan
        .validate()
        .unwrap_err()
        .to_string()
        .contains("current.current_a[1]"));
    let neg = CurrentSchedule::Constant { current_a: -1.0 };
    assert!(neg
        .validate()
        .unwrap_err()
        .to_string()
        .contains("current.current_a"));
    let ramp = SpeedSchedule::CosineRamp {
        from_rad_s: 150.0,
        to_rad_s: 250.0,
        start_s: 10.2,
        duration_s: 0.0,
    };
    assert!(ramp
        .validate()
        .unwrap_err()
        .to_string()
        .contains("speed.duration_s"));
}

#[test]
fn invalid_options_are_named() {
    let (m, s, c) = (
        Model::article(),
        SpeedSchedule::article_run_up(),
        CurrentSchedule::Constant { current_a: 1.0 },
    );
    let mut o = SimulationOptions::default();
    o.control.rtol = 0.5;
    assert!(err_of(&m, &s, &c, &o).contains("options.rtol"));
    let o = SimulationOptions {
        t_end_s: 5.0,
        ..SimulationOptions::default()
    };
    assert!(err_of(&m, &s, &c, &o).contains("options.t_end_s"));
    let o = SimulationOptions {
        window_s: Some((11.0, 10.5)),
        ..SimulationOptions::default()
    };
    assert!(err_of(&m, &s, &c, &o).contains("options.window_s"));
    let mut o = SimulationOptions::default();
    o.quadrature.arc_points = 2;
    assert!(err_of(&m, &s, &c, &o).contains("options.arc_points"));
    // A drop before the settled orbit starts leaves no steady state to shoot for.
    let early = CurrentSchedule::LinearRamp {
        from_a: 1.0,
        to_a: 0.0,
        start_s: 10.0,
        duration_s: 0.5,
    };
    let o = SimulationOptions {
        start_time_s: Some(10.2),
        ..SimulationOptions::default()
    };
    assert!(err_of(&m, &s, &early, &o).contains("options.start_time_s"));
    let mut b = Model::article();
    b.damper.film_model = FilmModel::Bingham;
    assert!(err_of(&b, &s, &c, &SimulationOptions::default()).contains("damper.film_model"));
}

/// A journal driven into the damper ring stops the run with the time and the position.
#[test]
fn journal_touching_the_ring_is_reported_with_time_and_position() {
    let mut m = Model::article();
    m.rotor.unbalance_eccentricity_m = 3e-3;
    let o = SimulationOptions {
        record: false,
        ..SimulationOptions::default()
    };
    let msg = err_of(
        &m,
        &SpeedSchedule::article_run_up(),
        &CurrentSchedule::Constant { current_a: 0.0 },
        &o,
    );
    assert!(
        msg.contains("touches the damper ring at t = ") && msg.contains("(y_D, z_D)"),
        "{msg}"
    );
}

/// The step budget ends a run with a solver error, not a hang.
#[test]
fn step_budget_is_a_solver_error() {
    let mut o = SimulationOptions {
        record: false,
        ..SimulationOptions::default()
    };
    o.control.max_steps = 200;
    let msg = err_of(
        &Model::article(),
        &SpeedSchedule::article_run_up(),
        &CurrentSchedule::Constant { current_a: 0.0 },
        &o,
    );
    assert!(msg.contains("max_steps"), "{msg}");
}
