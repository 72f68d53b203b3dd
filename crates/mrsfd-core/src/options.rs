//! The options of a run as the configuration and the Python layer spell them: every key
//! optional (absent: the default of [`SimulationOptions`]), units in the key names (the phase
//! in degrees), the step control and the film quadrature flattened into one table.

use crate::error::Result;
use crate::simulate::{unbalance_phase_rad, Initial, SimulationOptions};
use crate::step_control::Method;
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

/// `[simulation]` in the TOML, `options` of `mrsfd._core.simulate`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptionsTable {
    pub unbalance_phase_deg: Option<f64>,
    pub t_end_s: Option<f64>,
    pub initial: Option<Initial>,
    pub start_time_s: Option<f64>,
    pub window_s: Option<(f64, f64)>,
    pub rtol: Option<f64>,
    /// On displacements, m.
    pub atol: Option<f64>,
    pub method: Option<Method>,
    pub arc_points: Option<usize>,
    pub edge_points: Option<usize>,
    #[serde(default, deserialize_with = "strict_bool")]
    pub record: Option<bool>,
    pub max_steps: Option<usize>,
}

impl OptionsTable {
    /// The defaults with the given keys replaced (the ranges are `SimulationOptions::validate`'s).
    pub fn options(&self) -> Result<SimulationOptions> {
        let mut o = SimulationOptions::default();
        if let Some(deg) = self.unbalance_phase_deg {
            o.unbalance_phase_rad = unbalance_phase_rad("options.unbalance_phase_deg", deg)?;
        }
        o.t_end_s = self.t_end_s.unwrap_or(o.t_end_s);
        o.initial = self.initial.unwrap_or(o.initial);
        o.start_time_s = self.start_time_s;
        o.window_s = self.window_s;
        o.control.rtol = self.rtol.unwrap_or(o.control.rtol);
        o.control.atol_m = self.atol.unwrap_or(o.control.atol_m);
        o.control.method = self.method.unwrap_or(o.control.method);
        o.control.max_steps = self.max_steps.unwrap_or(o.control.max_steps);
        o.quadrature.arc_points = self.arc_points.unwrap_or(o.quadrature.arc_points);
        o.quadrature.edge_points = self.edge_points.unwrap_or(o.quadrature.edge_points);
        o.record = self.record.unwrap_or(o.record);
        Ok(o)
    }
}

/// true or false only: a format may read any value as a bool by its truth (pythonize does,
/// so "no" would be true).
fn strict_bool<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<bool>, D::Error> {
    struct Strict;
    impl Visitor<'_> for Strict {
        type Value = Option<bool>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("true or false")
        }
        fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<Self::Value, E> {
            Ok(Some(v))
        }
        fn visit_unit<E: de::Error>(self) -> std::result::Result<Self::Value, E> {
            Ok(None)
        }
        fn visit_none<E: de::Error>(self) -> std::result::Result<Self::Value, E> {
            Ok(None)
        }
    }
    d.deserialize_any(Strict)
}
