//! Errors of the core. Each says what happened and, where it helps, what to do.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum MrsfdError {
    /// A model, schedule or option field outside its allowed range.
    #[error("invalid {field}: {value} (allowed: {allowed})")]
    InvalidInput {
        field: String,
        value: String,
        allowed: String,
    },

    /// The journal reached the damper ring (h ≤ 0 somewhere on the circumference).
    #[error(
        "journal touches the damper ring{}: journal at \
         (y_D, z_D) = ({y_d_m:.6e}, {z_d_m:.6e}) m, |r_D| = {radius_m:.6e} m, film thickness \
         {:.3e} m of the clearance {clearance_m:.6e} m",
        at_time(*time_s), (clearance_m - radius_m).max(0.0)
    )]
    Contact {
        /// When, in a run; NaN outside one (a film force asked for by itself).
        time_s: f64,
        y_d_m: f64,
        z_d_m: f64,
        radius_m: f64,
        clearance_m: f64,
    },

    /// The journal-velocity equation (docs/theory/rotor.md §3, last two equations; §5) had no
    /// converged solution.
    #[error(
        "journal velocity did not converge{} after {iterations} Newton iterations ({})",
        at_time(*time_s), residual_text(*residual)
    )]
    JournalVelocity {
        /// When, in a run; NaN outside one.
        time_s: f64,
        iterations: usize,
        /// NaN when the journal Jacobian was singular (no Newton step could be taken).
        residual: f64,
    },

    /// The run blew up: the state stopped being finite, or the integrator could not follow it.
    #[error(
        "the run diverged at t = {time_s:.6} s ({what}); last finite state at t = {last_time_s:.6} s: \
         disc (y, z) = ({:.6e}, {:.6e}) m, journal (y_D, z_D) = ({:.6e}, {:.6e}) m; likely cause: {cause}",
        last_state[0], last_state[1], last_state[4], last_state[5]
    )]
    Diverged {
        time_s: f64,
        /// What the integrator saw.
        what: String,
        last_time_s: f64,
        /// (y, z, ẏ, ż, y_D, z_D) at `last_time_s`.
        last_state: [f64; 6],
        cause: String,
    },

    /// The caller raised the cancel flag (Ctrl-C, a sweep shutting down).
    #[error("{}", cancelled_message(*time_s))]
    Cancelled {
        /// Where the run stopped; NaN if it had not started.
        time_s: f64,
    },

    /// The time integrator failed.
    #[error("time integration failed at t = {time_s:.6} s: {reason}. Try a looser tolerance or a larger max_steps.")]
    Solver { time_s: f64, reason: String },

    /// The periodic steady-state solver (shooting) did not converge.
    #[error(
        "periodic orbit at {speed_rad_s} rad/s did not converge: {reason}. Try initial = \"rest\"."
    )]
    PeriodicOrbit { speed_rad_s: f64, reason: String },
}

impl MrsfdError {
    /// An input error of a part, with the part's place in front of its field name
    /// (`dampers[1]` + `fluid.viscosity_pa_s`); other errors unchanged.
    pub fn prefixed(self, prefix: &str) -> Self {
        match self {
            MrsfdError::InvalidInput {
                field,
                value,
                allowed,
            } => MrsfdError::InvalidInput {
                field: format!("{prefix}.{field}"),
                value,
                allowed,
            },
            other => other,
        }
    }

    pub fn invalid(field: &str, value: impl ToString, allowed: &str) -> Self {
        MrsfdError::InvalidInput {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// " at t = … s" for a time in a run; nothing for an error raised outside one (NaN), so that a
/// message never says "t = NaN".
fn at_time(time_s: f64) -> String {
    if time_s.is_finite() {
        format!(" at t = {time_s:.6} s")
    } else {
        String::new()
    }
}

fn residual_text(residual: f64) -> String {
    if residual.is_finite() {
        format!("residual {residual:.3e} N")
    } else if residual.is_nan() {
        "singular journal Jacobian".to_string()
    } else {
        "residual not finite".to_string()
    }
}

fn cancelled_message(time_s: f64) -> String {
    if time_s.is_finite() {
        format!("interrupted at t = {time_s:.6} s")
    } else {
        "interrupted before it started".to_string()
    }
}

pub type Result<T> = std::result::Result<T, MrsfdError>;

/// Check that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(MrsfdError::invalid(field, value, "a finite number > 0"))
    }
}

/// Check that `value` is finite and ≥ 0.
pub fn non_negative(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(MrsfdError::invalid(field, value, "a finite number ≥ 0"))
    }
}

/// Check that `lo ≤ value ≤ hi` (so finite), in `unit`: the range of values a field can
/// take and still describe a machine (docs/theory/rotor.md §2 lists them).
pub fn within(field: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(MrsfdError::invalid(
            field,
            value,
            &format!("{} to {}{unit}", readable(lo), readable(hi)),
        ))
    }
}

/// Plain digits from 10⁻³ to 10⁴, powers of ten outside ("1e7", "1e-12").
fn readable(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Check that `value` is finite.
pub fn finite(field: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(MrsfdError::invalid(field, value, "a finite number"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_outside_a_run_names_no_time() {
        let contact = MrsfdError::Contact {
            time_s: f64::NAN,
            y_d_m: 2e-4,
            z_d_m: 0.0,
            radius_m: 2e-4,
            clearance_m: 1.5e-4,
        };
        let text = contact.to_string();
        assert!(
            text.starts_with("journal touches the damper ring: journal at"),
            "{text}"
        );
        assert!(!text.contains("NaN") && !text.contains("t = "), "{text}");
        let velocity = MrsfdError::JournalVelocity {
            time_s: f64::NAN,
            iterations: 0,
            residual: f64::NAN,
        };
        let text = velocity.to_string();
        assert!(!text.contains("NaN") && !text.contains("t = "), "{text}");
        assert!(text.contains("singular journal Jacobian"), "{text}");
    }

    #[test]
    fn an_error_in_a_run_names_its_time() {
        let contact = MrsfdError::Contact {
            time_s: 10.25,
            y_d_m: 2e-4,
            z_d_m: 0.0,
            radius_m: 2e-4,
            clearance_m: 1.5e-4,
        };
        assert!(contact
            .to_string()
            .starts_with("journal touches the damper ring at t = 10.250000 s: journal at"));
        let velocity = MrsfdError::JournalVelocity {
            time_s: 10.25,
            iterations: 60,
            residual: 3.0,
        };
        assert!(velocity.to_string().contains(
            "did not converge at t = 10.250000 s after 60 Newton iterations (residual 3.000e0 N)"
        ));
    }
}
