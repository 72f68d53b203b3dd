//! Tier 2, fuzzing (issue 8): any value in any field of the model, the schedules and the
//! options is accepted or refused by name, never a panic; any journal state gives a finite film
//! force or a named error, never a NaN; any plausible rotor runs to finite numbers or a named
//! failure. `make test` runs the default case counts; a longer run multiplies them:
//! `MRSFD_FUZZ_SCALE=50 cargo test --release -p mrsfd-core --test fuzz`.

use mrsfd_core::linear::critical_speeds;
use mrsfd_core::schedule::{current_in_range, piece_index, speed_at};
use mrsfd_core::*;
use proptest::prelude::*;

/// Any f64 at all: NaN, ±inf, ±0, subnormals, huge, and ordinary numbers.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE / 2.0),
        Just(f64::MAX),
        -1e6..1e6f64,
        any::<f64>(),
    ]
}

const FIELDS: usize = 17;

/// `default` cases, times `MRSFD_FUZZ_SCALE` (1 unless set).
fn cases(default: u32) -> u32 {
    let scale = std::env::var("MRSFD_FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(1);
    default * scale.max(1)
}

fn set_field(m: &mut Model, i: usize, v: f64) -> &'static str {
    let (r, d, f) = (&mut m.rotor, &mut m.damper, &mut m.fluid);
    let (slot, name) = match i {
        0 => (&mut r.disc_mass_kg, "rotor.disc_mass_kg"),
        1 => (
            &mut r.shaft_stiffness_n_per_m,
            "rotor.shaft_stiffness_n_per_m",
        ),
        2 => (
            &mut r.cage_spring_stiffness_n_per_m,
            "rotor.cage_spring_stiffness_n_per_m",
        ),
        3 => (
            &mut r.external_damping_n_s_per_m,
            "rotor.external_damping_n_s_per_m",
        ),
        4 => (
            &mut r.material_damping_time_s,
            "rotor.material_damping_time_s",
        ),
        5 => (
            &mut r.unbalance_eccentricity_m,
            "rotor.unbalance_eccentricity_m",
        ),
        6 => (&mut r.gravity_m_per_s2, "rotor.gravity_m_per_s2"),
        7 => (&mut d.gap_diameter_m, "damper.gap_diameter_m"),
        8 => (&mut d.length_m, "damper.length_m"),
        9 => (&mut d.clearance_m, "damper.clearance_m"),
        10 => (&mut f.viscosity_pa_s, "fluid.viscosity_pa_s"),
        11 => (&mut f.core_viscosity_pa_s, "fluid.core_viscosity_pa_s"),
        12 => (
            &mut f.yield_stress_coefficient_pa,
            "fluid.yield_stress_coefficient_pa",
        ),
        13 => (&mut f.yield_stress_exponent, "fluid.yield_stress_exponent"),
        14 => (&mut f.relative_permeability, "fluid.relative_permeability"),
        15 => (
            &mut f.damper_design_parameter,
            "fluid.damper_design_parameter",
        ),
        _ => (&mut f.coil_time_constant_s, "fluid.coil_time_constant_s"),
    };
    *slot = v;
    name
}

fn film_models() -> impl Strategy<Value = FilmModel> {
    prop_oneof![
        Just(FilmModel::Biviscous),
        Just(FilmModel::Newtonian),
        Just(FilmModel::Bingham),
        Just(FilmModel::NoFilm),
        Just(FilmModel::Rigid),
    ]
}

/// The field values, in `set_field`'s order.
fn field_values(m: &Model) -> [f64; FIELDS] {
    let (r, d, f) = (&m.rotor, &m.damper, &m.fluid);
    [
        r.disc_mass_kg,
        r.shaft_stiffness_n_per_m,
        r.cage_spring_stiffness_n_per_m,
        r.external_damping_n_s_per_m,
        r.material_damping_time_s,
        r.unbalance_eccentricity_m,
        r.gravity_m_per_s2,
        d.gap_diameter_m,
        d.length_m,
        d.clearance_m,
        f.viscosity_pa_s,
        f.core_viscosity_pa_s,
        f.yield_stress_coefficient_pa,
        f.yield_stress_exponent,
        f.relative_permeability,
        f.damper_design_parameter,
        f.coil_time_constant_s,
    ]
}

/// A plausible value in the wrong field: some field's article value times 10^[−1, 1] (a unit
/// slip or a swapped key), which trips the checks between two fields as `any_value` seldom does.
fn another_fields_value() -> impl Strategy<Value = f64> {
    (0..FIELDS, -1.0..1.0f64).prop_map(|(k, e)| field_values(&Model::article())[k] * 10f64.powf(e))
}

/// The one other field that may be named when `name` is set out of line with it, and whether
/// their check fails: a check between two fields names the second (η_C > η names the core
/// viscosity, c < D/2 the clearance), so setting η or D can be refused by that partner, and
/// no field can be refused by any other.
fn partner(name: &str, m: &Model) -> Option<(&'static str, bool)> {
    let (f, d) = (&m.fluid, &m.damper);
    match name {
        "fluid.viscosity_pa_s" => Some((
            "fluid.core_viscosity_pa_s",
            f.core_viscosity_pa_s <= f.viscosity_pa_s,
        )),
        "damper.gap_diameter_m" => Some((
            "damper.clearance_m",
            d.clearance_m >= 0.5 * d.gap_diameter_m,
        )),
        _ => None,
    }
}

/// Every field of the article's model scaled by 10^[−0.5, 0.5], any film model, and (half the
/// time) one field set to any value.
fn models() -> impl Strategy<Value = Model> {
    (
        proptest::collection::vec(-0.5..0.5f64, FIELDS),
        film_models(),
        0..FIELDS,
        any_value(),
        any::<bool>(),
    )
        .prop_map(|(scales, film, field, value, wild)| {
            let article = field_values(&Model::article());
            let mut m = Model::article();
            for (i, e) in scales.iter().enumerate() {
                set_field(&mut m, i, article[i] * 10f64.powf(*e));
            }
            m.damper.film_model = film;
            if wild {
                set_field(&mut m, field, value);
            }
            m
        })
}

proptest! {
    // The film force property rejects invalid models, models without a film and currents out
    // of range (about three cases in four): room for that many rejections at any scale.
    #![proptest_config(ProptestConfig {
        cases: cases(400),
        max_global_rejects: 10 * cases(400),
        ..ProptestConfig::default()
    })]

    /// One field set to anything: accepted, or refused naming that very field (or, for η and
    /// D, their partner in a check between two fields, and only when that check fails).
    #[test]
    fn any_model_field_is_accepted_or_named(
        field in 0..FIELDS,
        value in prop_oneof![any_value(), another_fields_value()],
    ) {
        let mut m = Model::article();
        let name = set_field(&mut m, field, value);
        match m.validate() {
            Ok(()) => {
                let c = critical_speeds(&m).unwrap();
                prop_assert!(c.free_rad_s.is_finite() && c.locked_rad_s.is_finite());
            }
            Err(MrsfdError::InvalidInput { field: named, .. }) => {
                if named != name {
                    prop_assert_eq!(
                        partner(name, &m),
                        Some((named.as_str(), true)),
                        "{} named for {} = {}",
                        named,
                        name,
                        value
                    );
                }
            }
            Err(e) => prop_assert!(false, "not an input error: {e}"),
        }
    }

    /// η set around η_C, or D around 2c (within their own ranges: η ≤ 1e4 Pa s): accepted
    /// while their check holds, else refused naming the partner (η_C, c).
    #[test]
    fn a_field_against_its_partner_names_the_partner(which in 0..2usize, e in -1.0..0.5f64) {
        let mut m = Model::article();
        let (field, partner_value) = if which == 0 {
            (10, m.fluid.core_viscosity_pa_s)
        } else {
            (7, 2.0 * m.damper.clearance_m)
        };
        let value = partner_value * 10f64.powf(e);
        let name = set_field(&mut m, field, value);
        let (partner_name, fails) = partner(name, &m).unwrap();
        match m.validate() {
            Ok(()) => prop_assert!(!fails, "{name} = {value} accepted"),
            Err(MrsfdError::InvalidInput { field: named, .. }) => {
                prop_assert!(fails, "{name} = {value} refused as {named}");
                prop_assert_eq!(named.as_str(), partner_name);
            }
            Err(e) => prop_assert!(false, "not an input error: {e}"),
        }
    }

    /// A film force at any journal state of any valid model: finite, or a named error.
    #[test]
    fn the_film_force_is_finite_or_named(
        model in models(),
        current in prop_oneof![0.0..2.0f64, 0.0..1e3f64, any_value()],
        position in (any_value(), any_value(), 0.0..1.2f64, 0.0..6.3f64),
        velocity in (any_value(), any_value(), -6.0..1.0f64, 0.0..6.3f64),
        wild_state in any::<bool>(),
    ) {
        prop_assume!(model.validate().is_ok());
        // A valid model always builds its film; only "none" and "rigid" have none.
        let film = Film::new(&model, FilmQuadrature::default()).expect("a valid model's film");
        let filmless = matches!(model.damper.film_model, FilmModel::NoFilm | FilmModel::Rigid);
        prop_assert_eq!(film.is_none(), filmless, "{:?}", model.damper.film_model);
        prop_assume!(!filmless);
        let film = film.unwrap();
        let c = model.damper.clearance_m;
        let (p, v) = if wild_state {
            ([position.0, position.1], [velocity.0, velocity.1])
        } else {
            let speed = 10f64.powf(velocity.2) * c;
            (
                [position.2 * c * position.3.cos(), position.2 * c * position.3.sin()],
                [speed * velocity.3.cos(), speed * velocity.3.sin()],
            )
        };
        // The callers check the current (a schedule, the binding).
        prop_assume!(current_in_range("current", current).is_ok());
        match film.force(current, p, v) {
            Ok(f) => {
                prop_assert!(f.force.iter().all(|x| x.is_finite()), "{:?} at {p:?}, {v:?}", f.force);
                prop_assert!(f.jacobian.iter().flatten().all(|x| x.is_finite()));
                prop_assert!(f.position_jacobian.iter().flatten().all(|x| x.is_finite()));
                prop_assert!(f.force[0] * v[0] + f.force[1] * v[1] <= 1e-9 * f.force[0].hypot(f.force[1]) * v[0].hypot(v[1]));
            }
            Err(MrsfdError::Contact { .. }) => prop_assert!(p[0].hypot(p[1]) >= c),
            // Non-finite inputs, or so extreme that the force overflows.
            Err(MrsfdError::InvalidInput { .. }) => {
                prop_assert!(wild_state || !p.iter().chain(&v).all(|x| x.is_finite()), "{p:?} {v:?}");
            }
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    /// Any schedule fields: refused by name, or pieces that give finite speeds and currents ≥ 0
    /// at any time.
    #[test]
    fn any_schedule_is_refused_or_evaluates_finitely(
        values in proptest::collection::vec(any_value(), 4),
        times in proptest::collection::vec(prop_oneof![-20.0..20.0f64, any_value()], 0..5),
        // Runs evaluate schedules only at times inside their validated range.
        at in proptest::collection::vec(prop_oneof![-50.0..50.0f64, -1e7..1e7f64], 6),
        kind in 0..3usize,
    ) {
        let speed = match kind {
            0 => SpeedSchedule::Constant { speed_rad_s: values[0] },
            1 => SpeedSchedule::CosineRamp { from_rad_s: values[0], to_rad_s: values[1], start_s: values[2], duration_s: values[3] },
            _ => SpeedSchedule::Table { time_s: times.clone(), speed_rad_s: times.iter().map(|t| 150.0 + t.abs().min(100.0)).collect() },
        };
        let current = match kind {
            0 => CurrentSchedule::Constant { current_a: values[0] },
            1 => CurrentSchedule::LinearRamp { from_a: values[0], to_a: values[1], start_s: values[2], duration_s: values[3] },
            _ => CurrentSchedule::Table { time_s: times.clone(), current_a: values.iter().take(times.len()).cloned().collect() },
        };
        match speed.validate() {
            Ok(()) => {
                let pieces = speed.pieces();
                for &t in at.iter().filter(|t| t.is_finite()) {
                    let r = speed_at(&pieces, t);
                    prop_assert!(r.speed.is_finite() && r.angle.is_finite() && r.acceleration.is_finite(), "{speed:?} at {t}");
                }
            }
            Err(e) => prop_assert!(matches!(e, MrsfdError::InvalidInput { ref field, .. } if field.starts_with("speed.")), "{e}"),
        }
        match current.validate() {
            Ok(()) => {
                let pieces = current.pieces();
                for &t in at.iter().filter(|t| t.is_finite()) {
                    let i = pieces[piece_index(&pieces, |p| p.start, t)].at(t);
                    prop_assert!(i.is_finite() && i >= 0.0, "{current:?} at {t}: {i}");
                }
            }
            Err(e) => prop_assert!(matches!(e, MrsfdError::InvalidInput { ref field, .. } if field.starts_with("current.")), "{e}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(24)))]

    /// A short run of a plausible rotor (every field within half a decade of the article's,
    /// any film model, any current, any phase): finite numbers, or a named failure.
    #[test]
    fn a_plausible_rotor_runs_to_finite_numbers_or_a_named_failure(
        model in models(),
        current in 0.0..2.0f64,
        phase in prop_oneof![0.0..6.3f64, -1e12..1e12f64],
        span in 0.01..0.1f64,
    ) {
        let options = SimulationOptions {
            record: false,
            unbalance_phase_rad: phase,
            start_time_s: Some(10.2),
            t_end_s: 10.2 + span,
            window_s: Some((10.2, 10.2 + span)),
            control: StepControl { max_steps: 50_000, ..StepControl::default() },
            ..SimulationOptions::default()
        };
        match simulate(&model, &SpeedSchedule::article_run_up(), &CurrentSchedule::Constant { current_a: current }, &options) {
            Ok(run) => {
                prop_assert!(run.max_radial_window.value.is_finite() && run.max_radial_window.time.is_finite());
                prop_assert!(run.min_film_thickness.value.is_finite());
                prop_assert!(run.final_state.iter().all(|x| x.is_finite()));
            }
            Err(MrsfdError::Cancelled { .. }) => prop_assert!(false, "nobody cancelled"),
            // Only a model that is itself invalid may be refused as input (or the Bingham
            // film, whose force is set-valued at rest: it cannot be integrated).
            Err(MrsfdError::InvalidInput { .. }) => prop_assert!(
                model.validate().is_err() || model.damper.film_model == FilmModel::Bingham
            ),
            // A failure in a run says when, and never with a NaN.
            Err(e @ (MrsfdError::Contact { time_s, .. }
            | MrsfdError::Diverged { time_s, .. }
            | MrsfdError::Solver { time_s, .. }
            | MrsfdError::JournalVelocity { time_s, .. })) => {
                prop_assert!(time_s.is_finite(), "{e}");
                prop_assert!(!e.to_string().contains("NaN"), "{e}");
            }
            Err(e) => prop_assert!(!e.to_string().contains("NaN"), "{e}"),
        }
    }
}
