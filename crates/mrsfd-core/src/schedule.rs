//! Speed and current schedules (docs/theory/schedules.md).
//!
//! Each schedule compiles to smooth pieces. Piece starts are the kinks and jumps
//! the integrator must stop at; within one integration segment the schedule is
//! evaluated with the formula of that segment's piece, so a jump at the end of a
//! segment is never seen early (one-sided limits, as diffrax's `jump_ts`).

use crate::error::{finite, positive, within, MrsfdError, Result};
use std::f64::consts::PI;

/// Rotor speed ω(t), rad/s.
#[derive(Debug, Clone, PartialEq)]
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

/// Coil current I(t), A.
#[derive(Debug, Clone, PartialEq)]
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
            CurrentSchedule::Table { time_s, current_a } => {
                validate_table("current", time_s, "current_a", current_a)?;
                for &i in current_a {
                    current_in_range("current.current_a", i)?;
                }
                Ok(())
            }
        }
    }

    pub fn pieces(&self) -> Vec<CurrentPiece> {
        let flat = |start: f64, value: f64| CurrentPiece {
            start,
            ta: 0.0,
            value,
            slope: 0.0,
        };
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
                    out.push(CurrentPiece {
                        start: *start_s,
                        ta: *start_s,
                        value: *from_a,
                        slope: (to_a - from_a) / duration_s,
                    });
                    out.push(flat(start_s + duration_s, *to_a));
                } else {
                    out.push(flat(*start_s, *to_a));
                }
                out
            }
            CurrentSchedule::Table { time_s, current_a } => {
                let mut out = vec![flat(f64::NEG_INFINITY, current_a[0])];
                for i in 0..time_s.len() - 1 {
                    out.push(CurrentPiece {
                        start: time_s[i],
                        ta: time_s[i],
                        value: current_a[i],
                        slope: (current_a[i + 1] - current_a[i]) / (time_s[i + 1] - time_s[i]),
                    });
                }
                out.push(flat(*time_s.last().unwrap(), *current_a.last().unwrap()));
                out
            }
        }
    }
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
}

/// I = value + slope (t − ta) on one piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentPiece {
    pub start: f64,
    ta: f64,
    value: f64,
    slope: f64,
}

impl CurrentPiece {
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        if self.slope == 0.0 {
            self.value
        } else {
            (self.value + self.slope * (t - self.ta)).max(0.0)
        }
    }

    pub fn is_constant(&self) -> bool {
        self.slope == 0.0
    }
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
