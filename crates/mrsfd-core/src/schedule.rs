//! Speed and current schedules (docs/theory/schedules.md).
//!
//! Each schedule compiles to smooth pieces. Piece starts are the kinks and jumps
//! the integrator must stop at; within one integration segment the schedule is
//! evaluated with the formula of that segment's piece, so a jump at the end of a
//! segment is never seen early (one-sided limits, as diffrax's `jump_ts`).

use crate::error::{finite, positive, within, MrsfdError, Result};
use crate::tagged::{self, Tagged};
use serde::{Deserialize, Deserializer, Serialize};
use std::f64::consts::PI;

/// Rotor speed ω(t), rad/s. As a table: `{kind = "cosine_ramp", from_rad_s = 150.0, ...}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SpeedSchedule {
    Constant {
        speed_rad_s: f64,
    },
    /// ω = ω_a + (ω_b − ω_a)(1 − cos(π (t − t_0)/t_a))/2 on [t_0, t_0 + t_a] (run-up or run-down).
    CosineRamp {
        from_rad_s: f64,
        to_rad_s: f64,
        start_s: f64,
        duration_s: f64,
    },
    /// Piecewise linear through the points, constant outside them.
    Table {
        time_s: Vec<f64>,
        speed_rad_s: Vec<f64>,
    },
}

/// Coil current I(t), A. As a table: `{kind = "linear_ramp", from_a = 1.0, ...}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CurrentSchedule {
    Constant {
        current_a: f64,
    },
    /// Linear from `from_a` to `to_a` over [start, start + duration]; duration 0 is a switch.
    LinearRamp {
        from_a: f64,
        to_a: f64,
        start_s: f64,
        duration_s: f64,
    },
    /// Piecewise linear through the points, constant outside them.
    Table {
        time_s: Vec<f64>,
        current_a: Vec<f64>,
    },
    /// Monotone piecewise-cubic Hermite (PCHIP) through the points, constant outside them
    /// (docs/theory/schedules.md §4).
    Pchip {
        time_s: Vec<f64>,
        current_a: Vec<f64>,
    },
    /// I(ω): piecewise linear in the measured speed, constant outside the table
    /// (docs/theory/schedules.md §5). Needs no clock.
    SpeedTable {
        speed_rad_s: Vec<f64>,
        current_a: Vec<f64>,
    },
    /// A sampled controller on the measured vibration (docs/theory/schedules.md §6).
    Feedback(Feedback),
}

/// What the vibration controller measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measured {
    /// |r| of the disc centre, the quantity R takes its peak of.
    Disc,
    /// |r_D| of the journal, the film's eccentricity.
    Journal,
}

impl Measured {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "disc" => Ok(Measured::Disc),
            "journal" => Ok(Measured::Journal),
            other => Err(MrsfdError::invalid(
                "current.measured",
                other,
                "\"disc\" or \"journal\"",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Measured::Disc => "disc",
            Measured::Journal => "journal",
        }
    }

    /// The measured radial displacement in the state (y, z, ẏ, ż, y_D, z_D).
    pub fn of(self, x: &[f64; 6]) -> f64 {
        match self {
            Measured::Disc => x[0].hypot(x[1]),
            Measured::Journal => x[4].hypot(x[5]),
        }
    }
}

/// Hysteresis switching of the current by the sampled vibration amplitude
/// (docs/theory/schedules.md §6): the controller starts at `high_a`, commands `low_a` once the
/// amplitude (the peak of the samples over the last `peak_hold_revolutions`) reaches
/// `switch_down_above_m` and `high_a` again once it falls to `switch_up_below_m`; each change of
/// command is a ramp at |high − low| / `ramp_s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Feedback {
    pub measured: Measured,
    pub high_a: f64,
    pub low_a: f64,
    pub switch_down_above_m: f64,
    /// 0: never back to `high_a`.
    pub switch_up_below_m: f64,
    /// Time of a full change between the two levels; 0 is a switch.
    pub ramp_s: f64,
    /// The controller samples at k · `sample_period_s`.
    pub sample_period_s: f64,
    /// The amplitude the law compares: the largest sample over the last this many revolutions
    /// (a peak hold, as a vibration monitor shows it); 0 is the instantaneous sample.
    #[serde(default)]
    pub peak_hold_revolutions: f64,
}

// The tables are read through externally tagged mirrors (crate::tagged says why).

#[derive(Deserialize)]
#[serde(
    remote = "SpeedSchedule",
    rename_all = "snake_case",
    deny_unknown_fields
)]
enum SpeedScheduleTable {
    Constant {
        speed_rad_s: f64,
    },
    CosineRamp {
        from_rad_s: f64,
        to_rad_s: f64,
        start_s: f64,
        duration_s: f64,
    },
    Table {
        time_s: Vec<f64>,
        speed_rad_s: Vec<f64>,
    },
}

#[derive(Deserialize)]
#[serde(
    remote = "CurrentSchedule",
    rename_all = "snake_case",
    deny_unknown_fields
)]
enum CurrentScheduleTable {
    Constant {
        current_a: f64,
    },
    LinearRamp {
        from_a: f64,
        to_a: f64,
        start_s: f64,
        duration_s: f64,
    },
    Table {
        time_s: Vec<f64>,
        current_a: Vec<f64>,
    },
    Pchip {
        time_s: Vec<f64>,
        current_a: Vec<f64>,
    },
    SpeedTable {
        speed_rad_s: Vec<f64>,
        current_a: Vec<f64>,
    },
    Feedback(Feedback),
}

impl<'de> Tagged<'de> for SpeedSchedule {
    const WHAT: &'static str = "a speed schedule";
    fn externally<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        SpeedScheduleTable::deserialize(d)
    }
}

impl<'de> Deserialize<'de> for SpeedSchedule {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        tagged::deserialize(d)
    }
}

impl<'de> Tagged<'de> for CurrentSchedule {
    const WHAT: &'static str = "a current schedule";
    fn externally<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        CurrentScheduleTable::deserialize(d)
    }
}

impl<'de> Deserialize<'de> for CurrentSchedule {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        tagged::deserialize(d)
    }
}

impl SpeedSchedule {
    /// The article's run-up: 150 → 250 rad/s from 10.2 s over 1.0 s.
    pub fn article_run_up() -> Self {
        SpeedSchedule::CosineRamp {
            from_rad_s: 150.0,
            to_rad_s: 250.0,
            start_s: 10.2,
            duration_s: 1.0,
        }
    }

    /// The mirror run-down: 250 → 150 rad/s on the same interval.
    pub fn article_run_down() -> Self {
        SpeedSchedule::CosineRamp {
            from_rad_s: 250.0,
            to_rad_s: 150.0,
            start_s: 10.2,
            duration_s: 1.0,
        }
    }

    pub fn validate(&self) -> Result<()> {
        match self {
            SpeedSchedule::Constant { speed_rad_s } => {
                speed_in_range("speed.speed_rad_s", *speed_rad_s)
            }
            SpeedSchedule::CosineRamp {
                from_rad_s,
                to_rad_s,
                start_s,
                duration_s,
            } => {
                speed_in_range("speed.from_rad_s", *from_rad_s)?;
                speed_in_range("speed.to_rad_s", *to_rad_s)?;
                time_in_range("speed.start_s", *start_s)?;
                positive("speed.duration_s", *duration_s)?;
                duration_in_range("speed.duration_s", *duration_s)
            }
            SpeedSchedule::Table {
                time_s,
                speed_rad_s,
            } => {
                validate_table("speed", time_s, "speed_rad_s", speed_rad_s)?;
                for &w in speed_rad_s {
                    speed_in_range("speed.speed_rad_s", w)?;
                }
                Ok(())
            }
        }
    }

    /// The interval over which the speed changes, if it does (the default objective window).
    pub fn ramp_interval(&self) -> Option<(f64, f64)> {
        match self {
            SpeedSchedule::Constant { .. } => None,
            SpeedSchedule::CosineRamp {
                start_s,
                duration_s,
                ..
            } => Some((*start_s, start_s + duration_s)),
            SpeedSchedule::Table { time_s, .. } => Some((time_s[0], *time_s.last().unwrap())),
        }
    }

    /// Compile into pieces; ϑ(0) = 0 on the first piece.
    pub fn pieces(&self) -> Vec<SpeedPiece> {
        match self {
            SpeedSchedule::Constant { speed_rad_s } => vec![SpeedPiece::constant(
                f64::NEG_INFINITY,
                0.0,
                0.0,
                *speed_rad_s,
            )],
            SpeedSchedule::CosineRamp {
                from_rad_s,
                to_rad_s,
                start_s,
                duration_s,
            } => {
                let (w1, w2, t0, ta) = (*from_rad_s, *to_rad_s, *start_s, *duration_s);
                let end = t0 + ta;
                vec![
                    SpeedPiece::constant(f64::NEG_INFINITY, 0.0, 0.0, w1),
                    SpeedPiece {
                        start: t0,
                        kind: SpeedPieceKind::Cosine {
                            t0,
                            ta,
                            w1,
                            dw: w2 - w1,
                            angle0: w1 * t0,
                        },
                    },
                    SpeedPiece::constant(end, end, w1 * end + 0.5 * (w2 - w1) * ta, w2),
                ]
            }
            SpeedSchedule::Table {
                time_s,
                speed_rad_s,
            } => {
                let mut out = vec![SpeedPiece::constant(
                    f64::NEG_INFINITY,
                    0.0,
                    0.0,
                    speed_rad_s[0],
                )];
                let mut angle = speed_rad_s[0] * time_s[0];
                for i in 0..time_s.len() - 1 {
                    let (ta, tb) = (time_s[i], time_s[i + 1]);
                    let (wa, wb) = (speed_rad_s[i], speed_rad_s[i + 1]);
                    out.push(SpeedPiece {
                        start: ta,
                        kind: SpeedPieceKind::Linear {
                            ta,
                            wa,
                            slope: (wb - wa) / (tb - ta),
                            angle0: angle,
                        },
                    });
                    angle += 0.5 * (wa + wb) * (tb - ta);
                }
                let last = *time_s.last().unwrap();
                out.push(SpeedPiece::constant(
                    last,
                    last,
                    angle,
                    *speed_rad_s.last().unwrap(),
                ));
                out
            }
        }
    }
}

impl CurrentSchedule {
    pub fn validate(&self) -> Result<()> {
        match self {
            CurrentSchedule::Constant { current_a } => {
                current_in_range("current.current_a", *current_a)
            }
            CurrentSchedule::LinearRamp {
                from_a,
                to_a,
                start_s,
                duration_s,
            } => {
                current_in_range("current.from_a", *from_a)?;
                current_in_range("current.to_a", *to_a)?;
                time_in_range("current.start_s", *start_s)?;
                duration_in_range("current.duration_s", *duration_s)
            }
            CurrentSchedule::Table { time_s, current_a }
            | CurrentSchedule::Pchip { time_s, current_a } => {
                validate_table("current", time_s, "current_a", current_a)?;
                for (k, &i) in current_a.iter().enumerate() {
                    current_in_range(&format!("current.current_a[{k}]"), i)?;
                }
                Ok(())
            }
            CurrentSchedule::SpeedTable {
                speed_rad_s,
                current_a,
            } => {
                validate_knots("current.speed_rad_s", speed_rad_s, current_a, |f, w| {
                    speed_in_range(f, w)
                })?;
                for (k, &i) in current_a.iter().enumerate() {
                    current_in_range(&format!("current.current_a[{k}]"), i)?;
                }
                Ok(())
            }
            CurrentSchedule::Feedback(f) => f.validate(),
        }
    }

    /// The schedule as a run sees it (docs/theory/schedules.md §5, §7): I(ω) through the run's
    /// speed pieces, then the coil's first-order lag of time constant τ (0: the current is the
    /// command). A feedback law gives its pieces up to its first decision (the high level);
    /// the run adds the others as it decides.
    pub fn compile(&self, speed: &[SpeedPiece], coil_time_constant_s: f64) -> Vec<CurrentPiece> {
        let command = match self {
            CurrentSchedule::SpeedTable {
                speed_rad_s,
                current_a,
            } => of_speed(speed_rad_s, current_a, speed),
            _ => self.pieces(),
        };
        lagged(&command, coil_time_constant_s)
    }

    pub fn pieces(&self) -> Vec<CurrentPiece> {
        let flat = CurrentPiece::flat;
        match self {
            CurrentSchedule::Constant { current_a } => vec![flat(f64::NEG_INFINITY, *current_a)],
            CurrentSchedule::LinearRamp {
                from_a,
                to_a,
                start_s,
                duration_s,
            } => {
                let mut out = vec![flat(f64::NEG_INFINITY, *from_a)];
                if *duration_s > 0.0 {
                    out.push(CurrentPiece::linear(
                        *start_s,
                        *from_a,
                        (to_a - from_a) / duration_s,
                    ));
                    out.push(flat(start_s + duration_s, *to_a));
                } else {
                    out.push(flat(*start_s, *to_a));
                }
                out
            }
            CurrentSchedule::Table { time_s, current_a } => {
                let mut out = vec![flat(f64::NEG_INFINITY, current_a[0])];
                for i in 0..time_s.len() - 1 {
                    out.push(CurrentPiece::linear(
                        time_s[i],
                        current_a[i],
                        (current_a[i + 1] - current_a[i]) / (time_s[i + 1] - time_s[i]),
                    ));
                }
                out.push(flat(*time_s.last().unwrap(), *current_a.last().unwrap()));
                out
            }
            CurrentSchedule::Pchip { time_s, current_a } => {
                let slopes = pchip_slopes(time_s, current_a);
                let mut out = vec![flat(f64::NEG_INFINITY, current_a[0])];
                for k in 0..time_s.len() - 1 {
                    // docs/theory/schedules.md §4: the Hermite cubic of values and slopes.
                    let h = time_s[k + 1] - time_s[k];
                    let delta = (current_a[k + 1] - current_a[k]) / h;
                    let (d0, d1) = (slopes[k], slopes[k + 1]);
                    out.push(CurrentPiece {
                        poly: [
                            current_a[k],
                            d0,
                            (3.0 * delta - 2.0 * d0 - d1) / h,
                            (d0 + d1 - 2.0 * delta) / (h * h),
                        ],
                        ..CurrentPiece::flat(time_s[k], 0.0)
                    });
                }
                out.push(flat(*time_s.last().unwrap(), *current_a.last().unwrap()));
                out
            }
            // Without a speed schedule I(ω) stays at its first knot: runs use `compile`.
            CurrentSchedule::SpeedTable { current_a, .. } => {
                vec![flat(f64::NEG_INFINITY, current_a[0])]
            }
            CurrentSchedule::Feedback(f) => vec![flat(f64::NEG_INFINITY, f.high_a)],
        }
    }
}

impl Feedback {
    pub fn validate(&self) -> Result<()> {
        current_in_range("current.high_a", self.high_a)?;
        current_in_range("current.low_a", self.low_a)?;
        within(
            "current.switch_down_above_m",
            self.switch_down_above_m,
            1e-9,
            1.0,
            "m",
        )?;
        within(
            "current.switch_up_below_m",
            self.switch_up_below_m,
            0.0,
            self.switch_down_above_m,
            "m",
        )?;
        if self.switch_up_below_m >= self.switch_down_above_m {
            return Err(MrsfdError::invalid(
                "current.switch_up_below_m",
                self.switch_up_below_m,
                &format!(
                    "less than current.switch_down_above_m = {} (the hysteresis band)",
                    self.switch_down_above_m
                ),
            ));
        }
        duration_in_range("current.ramp_s", self.ramp_s)?;
        within(
            "current.sample_period_s",
            self.sample_period_s,
            1e-6,
            10.0,
            "s",
        )?;
        within(
            "current.peak_hold_revolutions",
            self.peak_hold_revolutions,
            0.0,
            100.0,
            "revolutions",
        )
    }

    /// The command after a decision at `t` to go to `target` from the command `from`: a ramp
    /// at the law's rate, then the target held.
    pub fn command_from(&self, t: f64, from: f64, target: f64) -> Vec<CurrentPiece> {
        let span = (self.high_a - self.low_a).abs();
        if self.ramp_s == 0.0 || span == 0.0 || from == target {
            return vec![CurrentPiece::flat(t, target)];
        }
        let rate = span / self.ramp_s;
        let duration = (target - from).abs() / rate;
        vec![
            CurrentPiece::linear(t, from, (target - from) / duration),
            CurrentPiece::flat(t + duration, target),
        ]
    }
}

/// Slopes of the monotone cubic at the knots (Fritsch–Carlson with the three-point ends, as
/// SciPy's `PchipInterpolator`; docs/theory/schedules.md §4).
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![delta[0]; 2];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        let (a, b) = (delta[k - 1], delta[k]);
        if a * b > 0.0 {
            // Weighted harmonic mean: no overshoot, so the cubic stays within its knots.
            let (w1, w2) = (2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]);
            d[k] = (w1 + w2) / (w1 / a + w2 / b);
        }
    }
    let end = |h0: f64, h1: f64, m0: f64, m1: f64| {
        let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
        if d.signum() != m0.signum() || m0 == 0.0 {
            0.0
        } else if m0.signum() != m1.signum() && d.abs() > 3.0 * m0.abs() {
            3.0 * m0
        } else {
            d
        }
    };
    d[0] = end(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// I(ω(t)) as pieces in time (docs/theory/schedules.md §5): a new piece wherever the speed
/// crosses a knot or a speed piece begins, so every kink of I(t) is a stop of the integrator.
fn of_speed(speeds: &[f64], currents: &[f64], speed: &[SpeedPiece]) -> Vec<CurrentPiece> {
    let ends: Vec<f64> = speed
        .iter()
        .skip(1)
        .map(|p| p.start)
        .chain([f64::INFINITY])
        .collect();
    let mut starts: Vec<f64> = speed.iter().map(|p| p.start).collect();
    for (p, &end) in speed.iter().zip(&ends) {
        for &w in speeds {
            if let Some(t) = p.crossing(w) {
                if t > p.start && t < end {
                    starts.push(t);
                }
            }
        }
    }
    starts.sort_by(f64::total_cmp);
    starts.dedup();
    let n = speeds.len();
    let mut out = Vec::with_capacity(starts.len());
    for (k, &a) in starts.iter().enumerate() {
        let b = starts.get(k + 1).copied().unwrap_or(f64::INFINITY);
        let probe = match (a.is_finite(), b.is_finite()) {
            (true, true) => 0.5 * (a + b),
            (true, false) => a + 1.0,
            (false, true) => b - 1.0,
            (false, false) => 0.0,
        };
        let p = speed[piece_index(speed, |p| p.start, probe)];
        let w = p.at(probe).speed;
        let j = speeds.partition_point(|&s| s <= w);
        if j == 0 || j == n {
            let i = if j == 0 { currents[0] } else { currents[n - 1] };
            out.push(CurrentPiece::flat(a, i));
            continue;
        }
        let (wj, ij) = (speeds[j - 1], currents[j - 1]);
        let m = (currents[j] - ij) / (speeds[j] - wj);
        out.push(p.seen_through(a, ij - m * wj, m));
    }
    out
}

/// The coil's first-order lag τ İ + I = I_cmd applied piece by piece in closed form
/// (docs/theory/schedules.md §7); the first piece is the settled (constant) current.
pub fn lagged(command: &[CurrentPiece], tau: f64) -> Vec<CurrentPiece> {
    if tau == 0.0 {
        return command.to_vec();
    }
    let mut out: Vec<CurrentPiece> = Vec::with_capacity(command.len());
    for p in command {
        let next = match out.last() {
            None => *p,
            Some(prev) => p.lagged_from(prev.at(p.start), tau),
        };
        out.push(next);
    }
    out
}

/// ∫ I² dt over [a, b] on the pieces (docs/theory/schedules.md §8): 8-point Gauss–Legendre on
/// chunks short against the coil's time constant and the speed ramp.
pub fn current_square_integral(pieces: &[CurrentPiece], a: f64, b: f64) -> f64 {
    const NODES: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const WEIGHTS: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let mut total = 0.0;
    for (k, p) in pieces.iter().enumerate() {
        let end = pieces.get(k + 1).map_or(f64::INFINITY, |q| q.start);
        let (lo, hi) = (p.start.max(a), end.min(b));
        if hi <= lo {
            continue;
        }
        let mut chunk = hi - lo;
        if p.transient != 0.0 {
            chunk = chunk.min(0.5 / p.decay_rate);
        }
        if p.kappa != 0.0 {
            chunk = chunk.min(std::f64::consts::PI / (8.0 * p.kappa));
        }
        let n = ((hi - lo) / chunk).ceil().clamp(1.0, 1e5) as usize;
        let h = (hi - lo) / n as f64;
        for c in 0..n {
            let mid = lo + (c as f64 + 0.5) * h;
            for (x, w) in NODES.iter().zip(WEIGHTS) {
                let (i1, i2) = (p.at(mid - 0.5 * h * x), p.at(mid + 0.5 * h * x));
                total += 0.5 * h * w * (i1 * i1 + i2 * i2);
            }
        }
    }
    total
}

/// Speeds up to 1e5 rad/s (about a million rpm); currents up to 1 kA; times within 10⁷ s
/// (four months) of t = 0, where a time step of 1 μs is still 10⁷ ulps of t.
pub fn speed_in_range(field: &str, value: f64) -> Result<()> {
    within(field, value, 1e-3, 1e5, "rad/s")
}

pub fn current_in_range(field: &str, value: f64) -> Result<()> {
    within(field, value, 0.0, 1e3, "A")
}

pub fn time_in_range(field: &str, value: f64) -> Result<()> {
    within(field, value, -1e7, 1e7, "s")
}

pub fn duration_in_range(field: &str, value: f64) -> Result<()> {
    within(field, value, 0.0, 1e7, "s")
}

fn validate_table(section: &str, time: &[f64], value_name: &str, values: &[f64]) -> Result<()> {
    if time.len() < 2 {
        return Err(MrsfdError::invalid(
            &format!("{section}.time_s"),
            format!("{} points", time.len()),
            "at least 2 points",
        ));
    }
    if time.len() != values.len() {
        return Err(MrsfdError::invalid(
            &format!("{section}.{value_name}"),
            format!("{} values for {} times", values.len(), time.len()),
            "one value per time",
        ));
    }
    for (i, &t) in time.iter().enumerate() {
        time_in_range(&format!("{section}.time_s[{i}]"), t)?;
        finite(&format!("{section}.{value_name}[{i}]"), values[i])?;
        if i > 0 && t <= time[i - 1] {
            return Err(MrsfdError::invalid(
                &format!("{section}.time_s[{i}]"),
                t,
                &format!("strictly greater than time_s[{}] = {}", i - 1, time[i - 1]),
            ));
        }
    }
    Ok(())
}

/// Knots of a table in something other than time (the speeds of I(ω)): at least two,
/// each checked by `check`, strictly increasing, one value each.
fn validate_knots(
    field: &str,
    knots: &[f64],
    values: &[f64],
    check: impl Fn(&str, f64) -> Result<()>,
) -> Result<()> {
    if knots.len() < 2 {
        return Err(MrsfdError::invalid(
            field,
            format!("{} points", knots.len()),
            "at least 2 points",
        ));
    }
    if knots.len() != values.len() {
        return Err(MrsfdError::invalid(
            "current.current_a",
            format!("{} values for {} knots", values.len(), knots.len()),
            "one value per knot",
        ));
    }
    for (i, &k) in knots.iter().enumerate() {
        check(&format!("{field}[{i}]"), k)?;
        finite(&format!("current.current_a[{i}]"), values[i])?;
        if i > 0 && k <= knots[i - 1] {
            return Err(MrsfdError::invalid(
                &format!("{field}[{i}]"),
                k,
                &format!(
                    "strictly greater than {field}[{}] = {}",
                    i - 1,
                    knots[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// ω, ω̇ and the rotation angle ϑ on one smooth piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPiece {
    pub start: f64,
    kind: SpeedPieceKind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum SpeedPieceKind {
    Constant {
        ta: f64,
        angle0: f64,
        w: f64,
    },
    Linear {
        ta: f64,
        wa: f64,
        slope: f64,
        angle0: f64,
    },
    Cosine {
        t0: f64,
        ta: f64,
        w1: f64,
        dw: f64,
        angle0: f64,
    },
}

/// (ϑ, ω, ω̇) at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    pub angle: f64,
    pub speed: f64,
    pub acceleration: f64,
}

impl SpeedPiece {
    fn constant(start: f64, ta: f64, angle0: f64, w: f64) -> Self {
        SpeedPiece {
            start,
            kind: SpeedPieceKind::Constant { ta, angle0, w },
        }
    }

    #[inline]
    pub fn at(&self, t: f64) -> Rotation {
        match self.kind {
            SpeedPieceKind::Constant { ta, angle0, w } => Rotation {
                angle: angle0 + w * (t - ta),
                speed: w,
                acceleration: 0.0,
            },
            SpeedPieceKind::Linear {
                ta,
                wa,
                slope,
                angle0,
            } => {
                let s = t - ta;
                Rotation {
                    angle: angle0 + s * (wa + 0.5 * slope * s),
                    speed: wa + slope * s,
                    acceleration: slope,
                }
            }
            // docs/theory/schedules.md §1: ω = ω₁ + Δω (1 − cos(π s/t_a))/2; ϑ integrates it
            // exactly.
            SpeedPieceKind::Cosine {
                t0,
                ta,
                w1,
                dw,
                angle0,
            } => {
                let s = t - t0;
                let (sn, cs) = (PI * s / ta).sin_cos();
                Rotation {
                    angle: angle0 + w1 * s + 0.5 * dw * (s - ta / PI * sn),
                    speed: w1 + 0.5 * dw * (1.0 - cs),
                    acceleration: 0.5 * dw * PI / ta * sn,
                }
            }
        }
    }

    pub fn is_constant(&self) -> bool {
        matches!(self.kind, SpeedPieceKind::Constant { .. })
    }

    /// The time on this piece's formula at which ω = `w` (the first, on a cosine ramp), if
    /// the formula reaches it; the caller keeps it only inside the piece.
    fn crossing(&self, w: f64) -> Option<f64> {
        match self.kind {
            SpeedPieceKind::Constant { .. } => None,
            SpeedPieceKind::Linear { ta, wa, slope, .. } => {
                (slope != 0.0).then(|| ta + (w - wa) / slope)
            }
            SpeedPieceKind::Cosine { t0, ta, w1, dw, .. } => {
                let c = 1.0 - 2.0 * (w - w1) / dw;
                (dw != 0.0 && (-1.0..=1.0).contains(&c)).then(|| t0 + ta / PI * c.acos())
            }
        }
    }

    /// I = c + m ω(t) on this piece, as a current piece starting at `start`
    /// (docs/theory/schedules.md §5).
    fn seen_through(&self, start: f64, c: f64, m: f64) -> CurrentPiece {
        match self.kind {
            SpeedPieceKind::Constant { w, .. } => CurrentPiece::flat(start, c + m * w),
            SpeedPieceKind::Linear { ta, wa, slope, .. } => CurrentPiece {
                origin: ta,
                poly: [c + m * wa, m * slope, 0.0, 0.0],
                ..CurrentPiece::flat(start, 0.0)
            },
            SpeedPieceKind::Cosine { t0, ta, w1, dw, .. } => CurrentPiece {
                poly: [c + m * (w1 + 0.5 * dw), 0.0, 0.0, 0.0],
                wave: [-0.5 * m * dw, 0.0],
                kappa: PI / ta,
                wave_origin: t0,
                ..CurrentPiece::flat(start, 0.0)
            },
        }
    }
}

/// The current on one piece (docs/theory/schedules.md §7): a cubic in s = t − origin, the
/// coil lag's transient A e^{−s/τ}, and, for I(ω) on a cosine run-up, a cos κ(t − t_w) +
/// b sin κ(t − t_w). Each part is zero unless the schedule needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentPiece {
    pub start: f64,
    origin: f64,
    poly: [f64; 4],
    transient: f64,
    decay_rate: f64,
    wave: [f64; 2],
    kappa: f64,
    wave_origin: f64,
}

impl CurrentPiece {
    pub fn flat(start: f64, value: f64) -> Self {
        CurrentPiece {
            start,
            origin: if start.is_finite() { start } else { 0.0 },
            poly: [value, 0.0, 0.0, 0.0],
            transient: 0.0,
            decay_rate: 0.0,
            wave: [0.0, 0.0],
            kappa: 0.0,
            wave_origin: 0.0,
        }
    }

    /// value + slope (t − start).
    pub fn linear(start: f64, value: f64, slope: f64) -> Self {
        CurrentPiece {
            poly: [value, slope, 0.0, 0.0],
            ..CurrentPiece::flat(start, 0.0)
        }
    }

    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if self.is_constant() {
            return self.poly[0];
        }
        let s = t - self.origin;
        let [c0, c1, c2, c3] = self.poly;
        let mut i = c0 + s * (c1 + s * (c2 + s * c3));
        if self.transient != 0.0 {
            i += self.transient * (-s * self.decay_rate).exp();
        }
        if self.kappa != 0.0 {
            let (sn, cs) = (self.kappa * (t - self.wave_origin)).sin_cos();
            i += self.wave[0] * cs + self.wave[1] * sn;
        }
        // Rounding must not make a ramp to 0 A negative.
        i.max(0.0)
    }

    pub fn is_constant(&self) -> bool {
        self.poly[1..].iter().all(|&c| c == 0.0) && self.transient == 0.0 && self.wave == [0.0, 0.0]
    }

    /// This piece as a command seen through the coil lag τ, from the actual current `from`
    /// at its start (docs/theory/schedules.md §7): the particular solution of τ İ + I = u,
    /// Σ (−τ d/dt)ʲ u for the cubic and a phase-shifted wave, plus the transient that meets
    /// `from`.
    fn lagged_from(&self, from: f64, tau: f64) -> CurrentPiece {
        let t0 = self.start;
        // The cubic re-expanded about the piece start.
        let u = shift(self.poly, t0 - self.origin);
        let poly = [
            u[0] - tau * u[1] + 2.0 * tau * tau * u[2] - 6.0 * tau.powi(3) * u[3],
            u[1] - 2.0 * tau * u[2] + 6.0 * tau * tau * u[3],
            u[2] - 3.0 * tau * u[3],
            u[3],
        ];
        let tk = tau * self.kappa;
        let [a, b] = self.wave;
        let wave = [
            (a - tk * b) / (1.0 + tk * tk),
            (b + tk * a) / (1.0 + tk * tk),
        ];
        let mut piece = CurrentPiece {
            start: t0,
            origin: t0,
            poly,
            transient: 0.0,
            decay_rate: 1.0 / tau,
            wave,
            kappa: self.kappa,
            wave_origin: self.wave_origin,
        };
        // The particular solution at the start, before the transient is added.
        let mut at_start = poly[0];
        if self.kappa != 0.0 {
            let (sn, cs) = (self.kappa * (t0 - self.wave_origin)).sin_cos();
            at_start += wave[0] * cs + wave[1] * sn;
        }
        piece.transient = from - at_start;
        piece
    }
}

/// The cubic c(s) re-expanded as c(s + d) in powers of s.
fn shift([c0, c1, c2, c3]: [f64; 4], d: f64) -> [f64; 4] {
    [
        c0 + d * (c1 + d * (c2 + d * c3)),
        c1 + d * (2.0 * c2 + 3.0 * d * c3),
        c2 + 3.0 * d * c3,
        c3,
    ]
}

/// Index of the piece whose interval contains `t` (pieces sorted by start).
pub fn piece_index<P>(pieces: &[P], start: impl Fn(&P) -> f64, t: f64) -> usize {
    pieces.iter().rposition(|p| start(p) <= t).unwrap_or(0)
}

/// Evaluate a whole schedule at t (right-continuous), for output and tests.
pub fn speed_at(pieces: &[SpeedPiece], t: f64) -> Rotation {
    pieces[piece_index(pieces, |p| p.start, t)].at(t)
}

pub fn current_at(pieces: &[CurrentPiece], t: f64) -> f64 {
    pieces[piece_index(pieces, |p| p.start, t)].at(t)
}
