//! Python dicts to mrsfd-core types and back, through the core's serde forms (crate::table):
//! unknown and missing keys are refused by the forms, ranges are left to the core's `validate`
//! (one source of truth).

use crate::errors::{given, invalid, to_py};
use crate::interrupt::{cancel_of, CancelToken};
use crate::table::from_table;
use mrsfd_core::model::Model;
use mrsfd_core::options::OptionsTable;
use mrsfd_core::schedule::{CurrentSchedule, SpeedSchedule};
use mrsfd_core::simulate::SimulationOptions;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pythonize::pythonize;

/// "model" for the top level, else the section's path.
fn named(path: &str) -> String {
    if path.is_empty() {
        "model".into()
    } else {
        path.into()
    }
}

/// A dict section with its path, which checks for unknown and missing keys: the reader of the
/// dicts that have no serde form (the shaft's NumPy matrices, general.rs's parts).
pub(crate) struct Section<'py> {
    pub(crate) dict: Bound<'py, PyDict>,
    pub(crate) path: String,
}

// Some readers serve only general.rs (written on main), which reads its parts with them.
#[allow(dead_code)]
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
    let model: Model = from_table(obj, "", "model")?;
    model.validate().map_err(to_py)?;
    Ok(model)
}

pub fn model_to<'py>(py: Python<'py>, m: &Model) -> PyResult<Bound<'py, PyDict>> {
    Ok(pythonize(py, m)?.cast_into::<PyDict>()?)
}

pub fn speed_from(obj: &Bound<'_, PyAny>) -> PyResult<SpeedSchedule> {
    let schedule: SpeedSchedule = from_table(&kind_first(obj)?, "speed", "speed")?;
    schedule.validate().map_err(to_py)?;
    Ok(schedule)
}

pub fn current_from(obj: &Bound<'_, PyAny>) -> PyResult<CurrentSchedule> {
    let schedule: CurrentSchedule = from_table(&kind_first(obj)?, "current", "current")?;
    schedule.validate().map_err(to_py)?;
    Ok(schedule)
}

/// The core reads a schedule's `kind` first (mrsfd_core::tagged says why); a dict that has it
/// elsewhere is copied with it in front.
fn kind_first<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let Ok(dict) = obj.cast::<PyDict>() else {
        return Ok(obj.clone());
    };
    let first_is_kind = match dict.iter().next() {
        Some((key, _)) => key.eq("kind")?,
        None => true,
    };
    match dict.get_item("kind")? {
        Some(kind) if !first_is_kind => {
            let out = PyDict::new(obj.py());
            out.set_item("kind", kind)?;
            for (key, value) in dict.iter() {
                if !key.eq("kind")? {
                    out.set_item(key, value)?;
                }
            }
            Ok(out.into_any())
        }
        _ => Ok(obj.clone()),
    }
}

pub fn options_from(obj: Option<&Bound<'_, PyAny>>) -> PyResult<SimulationOptions> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(SimulationOptions::default());
    };
    let o = from_table::<OptionsTable>(obj, "options", "options")?
        .options()
        .map_err(to_py)?;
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
