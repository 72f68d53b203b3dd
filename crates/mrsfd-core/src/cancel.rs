//! Cancellation of long work: a flag the caller raises (a Ctrl-C watchdog, a sweep that shuts
//! down) and the integrator polls after every accepted step, so a run, a batch or a search ends
//! within one step of it. Polling is one relaxed atomic load: nothing measurable per step.

use crate::error::{MrsfdError, Result};
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A shared cancel flag. `Cancel::default()` can never be raised (no allocation, no check cost).
#[derive(Clone, Default)]
pub struct Cancel(Option<Arc<AtomicBool>>);

impl Cancel {
    /// A flag that can be raised, not raised yet.
    pub fn new() -> Self {
        Cancel(Some(Arc::new(AtomicBool::new(false))))
    }

    /// Raise the flag: every run that shares it stops at its next step.
    pub fn cancel(&self) {
        if let Some(flag) = &self.0 {
            flag.store(true, Ordering::SeqCst);
        }
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Cancelled)` at `time_s` once the flag is raised.
    pub fn check(&self, time_s: f64) -> Result<()> {
        if self.is_cancelled() {
            Err(MrsfdError::Cancelled { time_s })
        } else {
            Ok(())
        }
    }
}

impl From<Arc<AtomicBool>> for Cancel {
    fn from(flag: Arc<AtomicBool>) -> Self {
        Cancel(Some(flag))
    }
}

impl fmt::Debug for Cancel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            None => write!(f, "Cancel(never)"),
            Some(_) => write!(f, "Cancel(cancelled: {})", self.is_cancelled()),
        }
    }
}

/// Options that differ only in their cancel flag describe the same run.
impl PartialEq for Cancel {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_flag_is_seen_by_every_clone() {
        let a = Cancel::new();
        let b = a.clone();
        assert!(b.check(1.0).is_ok());
        a.cancel();
        assert_eq!(b.check(2.5), Err(MrsfdError::Cancelled { time_s: 2.5 }));
        let never = Cancel::default();
        never.cancel();
        assert!(!never.is_cancelled());
    }
}
