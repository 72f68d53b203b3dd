//! The step control of a run: the integration method and the error tolerances that choose its
//! steps. Below the integrator (segment.rs) and the rotors' equations, and below the dynamics, whose
//! journal solve sets its stop from the same tolerances.

use crate::error::{positive, MrsfdError, Result};

/// Integration method (all from diffsol).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Variable-order BDF/NDF (stiff).
    Bdf,
    /// ESDIRK 3(4), L-stable (stiff).
    Esdirk34,
    /// TR-BDF2 (stiff, low order).
    TrBdf2,
    /// Tsitouras 5(4), explicit.
    Tsit45,
}

impl Method {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "bdf" => Ok(Method::Bdf),
            "esdirk34" => Ok(Method::Esdirk34),
            "tr_bdf2" => Ok(Method::TrBdf2),
            "tsit45" => Ok(Method::Tsit45),
            other => Err(MrsfdError::invalid(
                "options.method",
                other,
                "one of \"bdf\", \"esdirk34\", \"tr_bdf2\", \"tsit45\"",
            )),
        }
    }
}

/// Error control of the integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    pub method: Method,
    pub rtol: f64,
    /// Absolute tolerance on displacements, m; velocities get atol · ω_ref.
    pub atol_m: f64,
    pub max_steps: usize,
}

impl Default for StepControl {
    fn default() -> Self {
        StepControl {
            method: Method::Bdf,
            rtol: 1e-8,
            atol_m: 1e-11,
            max_steps: 2_000_000,
        }
    }
}

impl StepControl {
    pub fn validate(&self) -> Result<()> {
        positive("options.rtol", self.rtol)?;
        if self.rtol >= 1e-2 || self.rtol < 1e-14 {
            return Err(MrsfdError::invalid(
                "options.rtol",
                self.rtol,
                "1e-14 ≤ rtol < 1e-2",
            ));
        }
        positive("options.atol", self.atol_m)?;
        if self.max_steps == 0 {
            return Err(MrsfdError::invalid("options.max_steps", 0, "at least 1"));
        }
        Ok(())
    }
}
