//! Python dicts to mrsfd-core types and back: every field checked by name, unknown and
//! missing keys refused, ranges left to the core's `validate` (one source of truth).

use crate::errors::{invalid, to_py};
use crate::interrupt::{cancel_of, CancelToken};
use mrsfd_core::integrate::Method;
use mrsfd_core::model::{Damper, FilmModel, Model, MrFluid, Rotor};
use mrsfd_core::schedule::{CurrentSchedule, Feedback, Measured, SpeedSchedule};
use mrsfd_core::simulate::{unbalance_phase_rad, Initial, SimulationOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// "model" for the top level, else the section's path.
fn named(path: &str) -> String {
    if path.is_empty() {
        "model".into()
    } else {
        path.into()
    }
}

/// "<repr of the value> (allowed: <allowed>)", in the core's wording.
pub(crate) fn given(v: &Bound<'_, PyAny>, allowed: &str) -> String {
    let shown = v
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "the value".into());
    format!("{shown} (allowed: {allowed})")
}

/// A dict section with its path, which checks for unknown and missing keys.
pub(crate) struct Section<'py> {
    pub(crate) dict: Bound<'py, PyDict>,
    pub(crate) path: String,
}

impl<'py> Section<'py> {
    pub(crate) fn new(obj: &Bound<'py, PyAny>, path: &str) -> PyResult<Self> {
        let dict = obj
            .cast::<PyDict>()
            .map_err(|_| invalid(&named(path), &given(obj, "a table (dict)")))?
            .clone();
        Ok(Section {
            dict,
            path: path.to_string(),
        })
    }

    pub(crate) fn field(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    pub(crate) fn check_keys(&self, allowed: &[&str]) -> PyResult<()> {
        for key in self.dict.keys() {
            let k: String = key
                .extract()
                .map_err(|_| invalid(&named(&self.path), &given(&key, "string keys")))?;
            if !allowed.contains(&k.as_str()) {
                return Err(invalid(
                    &self.field(&k),
                    &format!("unknown key (allowed: {})", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    pub(crate) fn get_opt(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.dict.get_item(key)? {
            Some(v) if !v.is_none() => Ok(Some(v)),
            _ => Ok(None),
        }
    }

    pub(crate) fn get(&self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.get_opt(key)?
            .ok_or_else(|| invalid(&self.field(key), "missing (required)"))
    }

    pub(crate) fn number(&self, key: &str, v: &Bound<'py, PyAny>) -> PyResult<f64> {
        v.extract::<f64>()
            .map_err(|_| invalid(&self.field(key), &given(v, "a number")))
    }

    pub(crate) fn f64(&self, key: &str) -> PyResult<f64> {
        self.number(key, &self.get(key)?)
    }

    pub(crate) fn f64_opt(&self, key: &str) -> PyResult<Option<f64>> {
        self.get_opt(key)?.map(|v| self.number(key, &v)).transpose()
    }

    pub(crate) fn string(&self, key: &str) -> PyResult<String> {
        let v = self.get(key)?;
        v.extract::<String>()
            .map_err(|_| invalid(&self.field(key), &given(&v, "a string")))
    }

    pub(crate) fn vec(&self, key: &str) -> PyResult<Vec<f64>> {
        let v = self.get(key)?;
        v.extract::<Vec<f64>>()
            .map_err(|_| invalid(&self.field(key), &given(&v, "a list of numbers")))
    }

    pub(crate) fn sub(&self, key: &str) -> PyResult<Section<'py>> {
        Section::new(&self.get(key)?, &self.field(key))
    }
}

pub fn model_from(obj: &Bound<'_, PyAny>) -> PyResult<Model> {
    let top = Section::new(obj, "")?;
    top.check_keys(&["rotor", "damper", "fluid"])?;
    let r = top.sub("rotor")?;
    r.check_keys(&[
        "disc_mass_kg",
        "shaft_stiffness_n_per_m",
        "cage_spring_stiffness_n_per_m",
        "external_damping_n_s_per_m",
        "material_damping_time_s",
        "unbalance_eccentricity_m",
        "gravity_m_per_s2",
    ])?;
    let d = top.sub("damper")?;
    d.check_keys(&["gap_diameter_m", "length_m", "clearance_m", "film_model"])?;
    let f = top.sub("fluid")?;
    f.check_keys(&[
        "viscosity_pa_s",
        "core_viscosity_pa_s",
        "yield_stress_coefficient_pa",
        "yield_stress_exponent",
        "relative_permeability",
        "damper_design_parameter",
        "coil_time_constant_s",
    ])?;
    let model = Model {
        rotor: Rotor {
            disc_mass_kg: r.f64("disc_mass_kg")?,
            shaft_stiffness_n_per_m: r.f64("shaft_stiffness_n_per_m")?,
            cage_spring_stiffness_n_per_m: r.f64("cage_spring_stiffness_n_per_m")?,
            external_damping_n_s_per_m: r.f64("external_damping_n_s_per_m")?,
            material_damping_time_s: r.f64("material_damping_time_s")?,
            unbalance_eccentricity_m: r.f64("unbalance_eccentricity_m")?,
            gravity_m_per_s2: r.f64("gravity_m_per_s2")?,
        },
        damper: Damper {
            gap_diameter_m: d.f64("gap_diameter_m")?,
            length_m: d.f64("length_m")?,
            clearance_m: d.f64("clearance_m")?,
            film_model: FilmModel::parse(&d.string("film_model")?).map_err(to_py)?,
        },
        fluid: MrFluid {
            viscosity_pa_s: f.f64("viscosity_pa_s")?,
            core_viscosity_pa_s: f.f64("core_viscosity_pa_s")?,
            yield_stress_coefficient_pa: f.f64("yield_stress_coefficient_pa")?,
            yield_stress_exponent: f.f64("yield_stress_exponent")?,
            relative_permeability: f.f64("relative_permeability")?,
            damper_design_parameter: f.f64("damper_design_parameter")?,
            coil_time_constant_s: f.f64_opt("coil_time_constant_s")?.unwrap_or(0.0),
        },
    };
    model.validate().map_err(to_py)?;
    Ok(model)
}

pub fn model_to<'py>(py: Python<'py>, m: &Model) -> PyResult<Bound<'py, PyDict>> {
    let rotor = PyDict::new(py);
    rotor.set_item("disc_mass_kg", m.rotor.disc_mass_kg)?;
    rotor.set_item("shaft_stiffness_n_per_m", m.rotor.shaft_stiffness_n_per_m)?;
    rotor.set_item(
        "cage_spring_stiffness_n_per_m",
        m.rotor.cage_spring_stiffness_n_per_m,
    )?;
    rotor.set_item(
        "external_damping_n_s_per_m",
        m.rotor.external_damping_n_s_per_m,
    )?;
    rotor.set_item("material_damping_time_s", m.rotor.material_damping_time_s)?;
    rotor.set_item("unbalance_eccentricity_m", m.rotor.unbalance_eccentricity_m)?;
    rotor.set_item("gravity_m_per_s2", m.rotor.gravity_m_per_s2)?;
    let damper = PyDict::new(py);
    damper.set_item("gap_diameter_m", m.damper.gap_diameter_m)?;
    damper.set_item("length_m", m.damper.length_m)?;
    damper.set_item("clearance_m", m.damper.clearance_m)?;
    damper.set_item("film_model", m.damper.film_model.name())?;
    let fluid = PyDict::new(py);
    fluid.set_item("viscosity_pa_s", m.fluid.viscosity_pa_s)?;
    fluid.set_item("core_viscosity_pa_s", m.fluid.core_viscosity_pa_s)?;
    fluid.set_item(
        "yield_stress_coefficient_pa",
        m.fluid.yield_stress_coefficient_pa,
    )?;
    fluid.set_item("yield_stress_exponent", m.fluid.yield_stress_exponent)?;
    fluid.set_item("relative_permeability", m.fluid.relative_permeability)?;
    fluid.set_item("damper_design_parameter", m.fluid.damper_design_parameter)?;
    fluid.set_item("coil_time_constant_s", m.fluid.coil_time_constant_s)?;
    let out = PyDict::new(py);
    out.set_item("rotor", rotor)?;
    out.set_item("damper", damper)?;
    out.set_item("fluid", fluid)?;
    Ok(out)
}

pub fn speed_from(obj: &Bound<'_, PyAny>) -> PyResult<SpeedSchedule> {
    let s = Section::new(obj, "speed")?;
    let kind = s.string("kind")?;
    let schedule = match kind.as_str() {
        "constant" => {
            s.check_keys(&["kind", "speed_rad_s"])?;
            SpeedSchedule::Constant {
                speed_rad_s: s.f64("speed_rad_s")?,
            }
        }
        "cosine_ramp" => {
            s.check_keys(&["kind", "from_rad_s", "to_rad_s", "start_s", "duration_s"])?;
            SpeedSchedule::CosineRamp {
                from_rad_s: s.f64("from_rad_s")?,
                to_rad_s: s.f64("to_rad_s")?,
                start_s: s.f64("start_s")?,
                duration_s: s.f64("duration_s")?,
            }
        }
        "table" => {
            s.check_keys(&["kind", "time_s", "speed_rad_s"])?;
            SpeedSchedule::Table {
                time_s: s.vec("time_s")?,
                speed_rad_s: s.vec("speed_rad_s")?,
            }
        }
        _ => {
            return Err(invalid(
                "speed.kind",
                &format!("{kind:?} (allowed: \"constant\", \"cosine_ramp\", \"table\")"),
            ))
        }
    };
    schedule.validate().map_err(to_py)?;
    Ok(schedule)
}

pub fn current_from(obj: &Bound<'_, PyAny>) -> PyResult<CurrentSchedule> {
    let s = Section::new(obj, "current")?;
    let kind = s.string("kind")?;
    let schedule = match kind.as_str() {
        "constant" => {
            s.check_keys(&["kind", "current_a"])?;
            CurrentSchedule::Constant {
                current_a: s.f64("current_a")?,
            }
        }
        "linear_ramp" => {
            s.check_keys(&["kind", "from_a", "to_a", "start_s", "duration_s"])?;
            CurrentSchedule::LinearRamp {
                from_a: s.f64("from_a")?,
                to_a: s.f64("to_a")?,
                start_s: s.f64("start_s")?,
                duration_s: s.f64("duration_s")?,
            }
        }
        "table" => {
            s.check_keys(&["kind", "time_s", "current_a"])?;
            CurrentSchedule::Table {
                time_s: s.vec("time_s")?,
                current_a: s.vec("current_a")?,
            }
        }
        "pchip" => {
            s.check_keys(&["kind", "time_s", "current_a"])?;
            CurrentSchedule::Pchip {
                time_s: s.vec("time_s")?,
                current_a: s.vec("current_a")?,
            }
        }
        "speed_table" => {
            s.check_keys(&["kind", "speed_rad_s", "current_a"])?;
            CurrentSchedule::SpeedTable {
                speed_rad_s: s.vec("speed_rad_s")?,
                current_a: s.vec("current_a")?,
            }
        }
        "feedback" => {
            s.check_keys(&[
                "kind",
                "measured",
                "high_a",
                "low_a",
                "switch_down_above_m",
                "switch_up_below_m",
                "ramp_s",
                "sample_period_s",
                "peak_hold_revolutions",
            ])?;
            CurrentSchedule::Feedback(Feedback {
                measured: Measured::parse(&s.string("measured")?).map_err(to_py)?,
                high_a: s.f64("high_a")?,
                low_a: s.f64("low_a")?,
                switch_down_above_m: s.f64("switch_down_above_m")?,
                switch_up_below_m: s.f64("switch_up_below_m")?,
                ramp_s: s.f64("ramp_s")?,
                sample_period_s: s.f64("sample_period_s")?,
                peak_hold_revolutions: s.f64_opt("peak_hold_revolutions")?.unwrap_or(0.0),
            })
        }
        _ => {
            return Err(invalid(
                "current.kind",
                &format!(
                    "{kind:?} (allowed: \"constant\", \"linear_ramp\", \"table\", \"pchip\", \
                     \"speed_table\", \"feedback\")"
                ),
            ))
        }
    };
    schedule.validate().map_err(to_py)?;
    Ok(schedule)
}

pub fn options_from(obj: Option<&Bound<'_, PyAny>>) -> PyResult<SimulationOptions> {
    let mut o = SimulationOptions::default();
    let Some(obj) = obj else { return Ok(o) };
    if obj.is_none() {
        return Ok(o);
    }
    let s = Section::new(obj, "options")?;
    s.check_keys(&[
        "unbalance_phase_deg",
        "t_end_s",
        "initial",
        "start_time_s",
        "window_s",
        "rtol",
        "atol",
        "method",
        "arc_points",
        "edge_points",
        "record",
        "max_steps",
    ])?;
    if let Some(v) = s.f64_opt("unbalance_phase_deg")? {
        o.unbalance_phase_rad =
            unbalance_phase_rad("options.unbalance_phase_deg", v).map_err(to_py)?;
    }
    if let Some(v) = s.f64_opt("t_end_s")? {
        o.t_end_s = v;
    }
    if s.get_opt("initial")?.is_some() {
        o.initial = Initial::parse(&s.string("initial")?).map_err(to_py)?;
    }
    o.start_time_s = s.f64_opt("start_time_s")?;
    if let Some(v) = s.get_opt("window_s")? {
        let w: Vec<f64> = v
            .extract()
            .map_err(|_| invalid("options.window_s", "expected [start, end] in s"))?;
        if w.len() != 2 {
            return Err(invalid("options.window_s", "expected [start, end] in s"));
        }
        o.window_s = Some((w[0], w[1]));
    }
    if let Some(v) = s.f64_opt("rtol")? {
        o.control.rtol = v;
    }
    if let Some(v) = s.f64_opt("atol")? {
        o.control.atol_m = v;
    }
    if s.get_opt("method")?.is_some() {
        o.control.method = Method::parse(&s.string("method")?).map_err(to_py)?;
    }
    let count = |key: &str| -> PyResult<Option<usize>> {
        s.get_opt(key)?
            .map(|v| {
                v.extract::<usize>()
                    .map_err(|_| invalid(&format!("options.{key}"), "expected a positive integer"))
            })
            .transpose()
    };
    if let Some(v) = count("arc_points")? {
        o.quadrature.arc_points = v;
    }
    if let Some(v) = count("edge_points")? {
        o.quadrature.edge_points = v;
    }
    if let Some(v) = count("max_steps")? {
        o.control.max_steps = v;
    }
    if let Some(v) = s.get_opt("record")? {
        o.record = v
            .extract()
            .map_err(|_| invalid("options.record", "expected true or false"))?;
    }
    o.validate().map_err(to_py)?;
    Ok(o)
}

/// The model, speed and options of a call, with the call's cancel flag.
pub fn run_inputs(
    model: &Bound<'_, PyAny>,
    speed: &Bound<'_, PyAny>,
    options: Option<&Bound<'_, PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<(
    mrsfd_core::Model,
    mrsfd_core::SpeedSchedule,
    mrsfd_core::SimulationOptions,
)> {
    let (m, s, mut o) = (
        model_from(model)?,
        speed_from(speed)?,
        options_from(options)?,
    );
    o.cancel = cancel_of(cancel);
    Ok((m, s, o))
}
