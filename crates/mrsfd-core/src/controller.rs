//! The sampled vibration controller of a feedback current law (docs/theory/schedules.md §6),
//! as a run executes it: it reads the measured amplitude at its sample instants on the dense
//! output, and each change of command becomes new current pieces from that instant on.

use crate::schedule::{lagged, piece_index, CurrentPiece, Feedback, Measured};
use std::collections::VecDeque;

/// The law's state during one run.
#[derive(Debug, Clone)]
pub struct Controller {
    law: Feedback,
    coil_time_constant_s: f64,
    /// Whether the command is (heading for) the low level.
    low: bool,
    /// Index k of the next sample instant k · T_s.
    next_sample: f64,
    /// The commanded current, before the coil lag.
    command: Vec<CurrentPiece>,
    /// (time, measured) of the samples inside the peak hold.
    held: VecDeque<(f64, f64)>,
    /// (time, level commanded) of every change.
    pub decisions: Vec<(f64, f64)>,
}

impl Controller {
    /// The controller at the start of a run, commanding the high level.
    pub fn new(law: &Feedback, start: f64, coil_time_constant_s: f64) -> Self {
        Controller {
            law: law.clone(),
            coil_time_constant_s,
            low: false,
            next_sample: (start / law.sample_period_s).ceil(),
            command: vec![CurrentPiece::flat(f64::NEG_INFINITY, law.high_a)],
            held: VecDeque::new(),
            decisions: Vec::new(),
        }
    }

    /// The next sample instant, if it is not after `t`.
    pub fn due(&self, t: f64) -> Option<f64> {
        let ts = self.next_sample * self.law.sample_period_s;
        (ts <= t).then_some(ts)
    }

    /// What the law reads (the rotor's run reads it at its sensor).
    pub fn measured(&self) -> Measured {
        self.law.measured
    }

    /// Take the sample due now, `value` the measured amplitude, at rotor speed `speed`; true
    /// if the command changes there (hysteresis on the held amplitude).
    pub fn sample(&mut self, value: f64, speed: f64) -> bool {
        let t = self.next_sample * self.law.sample_period_s;
        self.next_sample += 1.0;
        let hold = self.law.peak_hold_revolutions * std::f64::consts::TAU / speed.abs();
        self.held.push_back((t, value));
        while self.held.front().is_some_and(|&(ts, _)| ts < t - hold) {
            self.held.pop_front();
        }
        let amplitude = self
            .held
            .iter()
            .map(|&(_, v)| v)
            .fold(f64::NEG_INFINITY, f64::max);
        let change = if self.low {
            amplitude <= self.law.switch_up_below_m
        } else {
            amplitude >= self.law.switch_down_above_m
        };
        if change {
            self.low = !self.low;
        }
        change
    }

    /// After a change at `t`: the command from `t` on, and the actual current pieces from `t`
    /// on (through the lag, from the actual current at `t`) in place of the old ones. Returns
    /// the new breakpoints after `t` (the end of a ramp).
    pub fn apply(&mut self, t: f64, actual: &mut Vec<CurrentPiece>) -> Vec<f64> {
        let target = if self.low {
            self.law.low_a
        } else {
            self.law.high_a
        };
        let from = self.command[piece_index(&self.command, |p| p.start, t)].at(t);
        let new = self.law.command_from(t, from, target);
        self.decisions.push((t, target));
        let actual_now = actual[piece_index(actual, |p| p.start, t)].at(t);
        self.command.retain(|p| p.start < t);
        self.command.extend(new.iter().copied());
        actual.retain(|p| p.start < t);
        // The lag of the new command alone, started from the actual current at t.
        let mut lead = vec![CurrentPiece::flat(f64::NEG_INFINITY, actual_now)];
        lead.extend(new.iter().copied());
        actual.extend(lagged(&lead, self.coil_time_constant_s).into_iter().skip(1));
        new.iter().skip(1).map(|p| p.start).collect()
    }
}
