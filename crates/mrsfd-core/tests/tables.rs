//! The serde forms of the model, the schedules, the options and the shaft layout: the keys and
//! `kind` names of the configuration (python/mrsfd/data/article.toml, the Python dicts), the
//! optional keys with their defaults, and errors that keep the path of the bad field.

use mrsfd_core::model::{FilmModel, Model};
use mrsfd_core::options::OptionsTable;
use mrsfd_core::rotor::{Material, RotorLayout};
use mrsfd_core::schedule::{CurrentSchedule, Feedback, Measured, SpeedSchedule};
use mrsfd_core::simulate::{Initial, SimulationOptions};
use mrsfd_core::Method;
use serde::de::DeserializeOwned;
use serde_json::{json, Value};

/// The value, or the error's path and message.
fn read<T: DeserializeOwned>(v: Value) -> Result<T, (String, String)> {
    let text = v.to_string();
    let d = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(d).map_err(|e| (e.path().to_string(), e.inner().to_string()))
}

fn refused<T: DeserializeOwned + std::fmt::Debug>(v: Value) -> (String, String) {
    read::<T>(v).expect_err("refused")
}

#[test]
fn the_model_is_written_with_the_configuration_keys_and_read_back() {
    let v = serde_json::to_value(Model::article()).unwrap();
    let keys = |s: &str| -> Vec<String> { v[s].as_object().unwrap().keys().cloned().collect() };
    assert_eq!(v.as_object().unwrap().len(), 3);
    assert!(keys("rotor").contains(&"disc_mass_kg".to_string()));
    assert!(keys("fluid").contains(&"coil_time_constant_s".to_string()));
    assert_eq!(keys("damper").len(), 4);
    assert_eq!(v["damper"]["film_model"], "biviscous");
    assert_eq!(read::<Model>(v.clone()).unwrap(), Model::article());

    let mut free = Model::article();
    free.damper.film_model = FilmModel::NoFilm;
    let w = serde_json::to_value(&free).unwrap();
    assert_eq!(w["damper"]["film_model"], "none");
    assert_eq!(read::<Model>(w).unwrap(), free);

    // The coil time constant is optional (an ideal coil).
    let mut partial = v;
    partial["fluid"]
        .as_object_mut()
        .unwrap()
        .remove("coil_time_constant_s");
    assert_eq!(read::<Model>(partial.clone()).unwrap(), Model::article());

    partial["rotor"]["disc_mass_kg"] = json!("250");
    assert_eq!(refused::<Model>(partial.clone()).0, "rotor.disc_mass_kg");
    partial["rotor"]["disc_mass_kg"] = json!(250.0);
    partial["damper"]["film_model"] = json!("honey");
    let (path, message) = refused::<Model>(partial.clone());
    assert_eq!(path, "damper.film_model");
    assert!(message.contains("`rigid`"), "{message}");
    partial["damper"]["film_model"] = json!("rigid");
    partial["rotr"] = json!({});
    assert!(refused::<Model>(partial).1.contains("unknown field `rotr`"));
}

#[test]
fn schedules_are_tagged_by_kind_with_the_snake_case_names() {
    let feedback = CurrentSchedule::Feedback(Feedback {
        measured: Measured::Journal,
        high_a: 1.0,
        low_a: 0.0,
        switch_down_above_m: 3e-4,
        switch_up_below_m: 1e-4,
        ramp_s: 0.1,
        sample_period_s: 1e-3,
        peak_hold_revolutions: 2.0,
    });
    let currents = [
        (CurrentSchedule::Constant { current_a: 1.0 }, "constant"),
        (
            CurrentSchedule::LinearRamp {
                from_a: 1.0,
                to_a: 0.0,
                start_s: 10.5,
                duration_s: 0.6,
            },
            "linear_ramp",
        ),
        (
            CurrentSchedule::Table {
                time_s: vec![0.0, 1.0],
                current_a: vec![1.0, 0.0],
            },
            "table",
        ),
        (
            CurrentSchedule::Pchip {
                time_s: vec![0.0, 1.0],
                current_a: vec![1.0, 0.0],
            },
            "pchip",
        ),
        (
            CurrentSchedule::SpeedTable {
                speed_rad_s: vec![150.0, 250.0],
                current_a: vec![1.0, 0.0],
            },
            "speed_table",
        ),
        (feedback, "feedback"),
    ];
    for (schedule, kind) in currents {
        let v = serde_json::to_value(&schedule).unwrap();
        assert_eq!(v["kind"], kind);
        assert_eq!(read::<CurrentSchedule>(v).unwrap(), schedule);
    }
    let speeds = [
        (SpeedSchedule::Constant { speed_rad_s: 150.0 }, "constant"),
        (
            SpeedSchedule::CosineRamp {
                from_rad_s: 150.0,
                to_rad_s: 250.0,
                start_s: 10.2,
                duration_s: 1.0,
            },
            "cosine_ramp",
        ),
        (
            SpeedSchedule::Table {
                time_s: vec![0.0, 1.0],
                speed_rad_s: vec![150.0, 250.0],
            },
            "table",
        ),
    ];
    for (schedule, kind) in speeds {
        let v = serde_json::to_value(&schedule).unwrap();
        assert_eq!(v["kind"], kind);
        assert_eq!(read::<SpeedSchedule>(v).unwrap(), schedule);
    }
    // peak_hold_revolutions is optional, 0 by default; the measured radius is named.
    let v = json!({"kind": "feedback", "measured": "disc", "high_a": 1.0, "low_a": 0.0,
        "switch_down_above_m": 3e-4, "switch_up_below_m": 1e-4, "ramp_s": 0.0,
        "sample_period_s": 1e-3});
    let CurrentSchedule::Feedback(f) = read::<CurrentSchedule>(v).unwrap() else {
        panic!("not a feedback law")
    };
    assert_eq!((f.measured, f.peak_hold_revolutions), (Measured::Disc, 0.0));
}

#[test]
fn a_bad_field_of_a_schedule_is_named_by_its_path() {
    let cases = [
        (
            json!({"kind": "constant", "speed_rad_s": "150"}),
            "speed_rad_s",
        ),
        (
            json!({"kind": "table", "time_s": [0.0, "a"], "speed_rad_s": [1.0, 2.0]}),
            "time_s[1]",
        ),
        (json!({"kind": "sine"}), "kind"),
        (json!({"kind": 3}), "kind"),
    ];
    for (v, path) in cases {
        assert_eq!(refused::<SpeedSchedule>(v).0, path);
    }
    let (_, message) = refused::<SpeedSchedule>(json!({"speed_rad_s": 1.0}));
    assert!(message.starts_with("missing field `kind`"), "{message}");
    let (_, message) = refused::<SpeedSchedule>(json!({"kind": "constant", "speed": 1.0}));
    assert!(message.starts_with("unknown field `speed`"), "{message}");
    let (_, message) = refused::<CurrentSchedule>(json!({"kind": "linear_ramp", "from_a": 1.0,
        "start_s": 1.0, "duration_s": 1.0}));
    assert!(message.starts_with("missing field `to_a`"), "{message}");
    // As written (kind first), not as a JSON value's sorted map.
    let text = r#"{"kind": "feedback", "measured": "disc", "high_a": "x"}"#;
    let d = &mut serde_json::Deserializer::from_str(text);
    let e = serde_path_to_error::deserialize::<_, CurrentSchedule>(d).unwrap_err();
    let path = e.path().to_string();
    assert_eq!(path, "high_a");
    // With `kind` after other keys (a JSON value's sorted map) the table still reads; an
    // error before `kind` names its key in the message.
    let sorted = json!({"duration_s": 1.0, "from_rad_s": 1.0, "kind": "cosine_ramp",
        "start_s": 0.0, "to_rad_s": 2.0});
    assert!(read::<SpeedSchedule>(sorted).is_ok());
    let (path, message) =
        refused::<SpeedSchedule>(json!({"duration_s": "1", "kind": "cosine_ramp"}));
    assert_eq!(path, ".");
    assert!(
        message.starts_with("invalid duration_s: invalid type"),
        "{message}"
    );
}

#[test]
fn options_are_optional_keys_over_the_defaults() {
    let o = read::<OptionsTable>(json!({})).unwrap().options().unwrap();
    assert_eq!(o, SimulationOptions::default());
    let t: OptionsTable = read(json!({"unbalance_phase_deg": 600.0, "method": "tr_bdf2",
        "initial": "rest", "window_s": [10.2, 11.2], "atol": 1e-10, "arc_points": 48,
        "record": false}))
    .unwrap();
    let o = t.options().unwrap();
    assert!((o.unbalance_phase_rad - 240f64.to_radians()).abs() < 1e-15);
    assert_eq!(o.control.method, Method::TrBdf2);
    assert_eq!(o.initial, Initial::Rest);
    assert_eq!(o.window_s, Some((10.2, 11.2)));
    assert_eq!((o.control.atol_m, o.quadrature.arc_points), (1e-10, 48));
    assert!(!o.record);
    // A bool is true or false, not a number that happens to be truthy.
    assert_eq!(refused::<OptionsTable>(json!({"record": 1})).0, "record");
    assert_eq!(
        refused::<OptionsTable>(json!({"arc_points": 2.5})).0,
        "arc_points"
    );
    let (path, message) = refused::<OptionsTable>(json!({"method": "euler"}));
    assert_eq!(path, "method");
    assert!(message.contains("`esdirk34`"), "{message}");
}

#[test]
fn a_shaft_layout_takes_defaults_and_a_material_by_g_or_nu() {
    let steel = Material::steel();
    let layout: RotorLayout = read(json!({
        "elements": [
            {"length_m": 0.5, "outer_diameter_m": 0.05},
            {"length_m": 0.5, "outer_diameter_m": 0.05, "inner_diameter_m": 0.01,
             "material": {"density_kg_per_m3": 7800.0, "youngs_modulus_pa": 2.08e11,
                          "poisson_ratio": 0.3}},
        ],
        "discs": [{"node": 1, "mass_kg": 10.0}],
        "bearings": [{"node": 0, "k_yy_n_per_m": 1e8, "k_zz_n_per_m": 1e8}],
        "unbalances": [{"node": 1, "magnitude_kg_m": 1e-3, "phase_deg": 90.0}],
    }))
    .unwrap();
    assert_eq!(layout.elements[0].material, steel);
    assert_eq!(layout.elements[0].inner_diameter_m, 0.0);
    assert!((layout.elements[1].material.shear_modulus_pa - 8e10).abs() < 1.0);
    assert_eq!(layout.discs[0].polar_inertia_kg_m2, 0.0);
    assert_eq!(layout.bearings[0].c_yz_n_s_per_m, 0.0);
    assert!((layout.unbalances[0].phase_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    // Written out (materials by G, phases in degrees) and read back, it is the same layout.
    let v = serde_json::to_value(&layout).unwrap();
    assert_eq!(v["unbalances"][0]["phase_deg"], 90.0);
    assert_eq!(read::<RotorLayout>(v).unwrap(), layout);

    let both = json!({"elements": [{"length_m": 0.5, "outer_diameter_m": 0.05, "material":
        {"density_kg_per_m3": 1.0, "youngs_modulus_pa": 1e9, "shear_modulus_pa": 1e9,
         "poisson_ratio": 0.3}}]});
    let (path, message) = refused::<RotorLayout>(both);
    assert_eq!(path, "elements[0].material");
    assert!(message.starts_with("invalid shear_modulus_pa"), "{message}");
    let far = json!({"unbalances": [{"node": 0, "magnitude_kg_m": 1.0, "phase_deg": 1e5}]});
    assert_eq!(refused::<RotorLayout>(far).0, "unbalances[0].phase_deg");
    let typo = json!({"discs": [{"node": 0, "mass": 1.0}]});
    assert_eq!(refused::<RotorLayout>(typo).0, "discs[0].mass");
}
