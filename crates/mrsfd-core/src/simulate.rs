//! One run: settled orbit (or rest), segments between schedule breakpoints,
//! and the objective R = max √(y² + z²) over the window, located on the dense
//! output between steps (docs/theory/integration.md §6).

use crate::cancel::Cancel;
use crate::controller::Controller;
use crate::dynamics::{Counters, Rotordynamics};
use crate::error::{finite, MrsfdError, Result};
use crate::film::FilmQuadrature;
use crate::integrate::{Carry, JournalGuess, Segment, SolverStats, StepView};
use crate::model::{FilmModel, Model};
use crate::periodic::{settled_state, Shooting};
use crate::roots::falling_zero;
use crate::schedule::{
    current_square_integral, piece_index, speed_at, time_in_range, CurrentPiece, CurrentSchedule,
    SpeedPiece, SpeedSchedule,
};
use crate::step_control::StepControl;
use std::cell::Cell;

/// How the run begins.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Initial {
    /// On the settled orbit at constant speed and current (shooting); the default.
    Periodic,
    /// At rest in the static position at t = start time, as the article does (from 0 s).
    Rest,
    /// A given state (y, z, ẏ, ż, y_D, z_D) at the start time, e.g. a settled orbit
    /// computed once and shared by many runs that differ only after the start.
    #[serde(skip)]
    State([f64; 6]),
}

impl Initial {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "periodic" => Ok(Initial::Periodic),
            "rest" => Ok(Initial::Rest),
            other => Err(MrsfdError::invalid(
                "options.initial",
                other,
                "\"periodic\" or \"rest\"",
            )),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    pub unbalance_phase_rad: f64,
    pub t_end_s: f64,
    pub initial: Initial,
    /// None: the settled orbit is placed at the first schedule breakpoint (periodic),
    /// or the run starts at 0 s (rest).
    pub start_time_s: Option<f64>,
    /// Objective window; None: the speed ramp interval, or the whole run.
    pub window_s: Option<(f64, f64)>,
    pub control: StepControl,
    pub quadrature: FilmQuadrature,
    pub shooting: Shooting,
    pub record: bool,
    /// Raised by the caller to stop the run at its next step (not part of what it computes).
    pub cancel: Cancel,
}

/// The unbalance phase ψ in radians from degrees, reduced modulo 360° first (exactly: fmod
/// is exact), so that ψ and ψ + k·360° are the same run whatever the size of k.
pub fn unbalance_phase_rad(field: &str, degrees: f64) -> Result<f64> {
    finite(field, degrees)?;
    Ok(degrees.rem_euclid(360.0).to_radians())
}

/// How far before the first change of speed a schedule breakpoint may start the run, s. A
/// longer lead-in (a current drop "a billion seconds ago") is almost surely a typo or a unit
/// slip, and would cost minutes of integration; an explicit `start_time_s` says what is meant.
pub const MAX_LEAD_IN_S: f64 = 100.0;

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            unbalance_phase_rad: 240f64.to_radians(),
            t_end_s: 13.0,
            initial: Initial::Periodic,
            start_time_s: None,
            window_s: None,
            control: StepControl::default(),
            quadrature: FilmQuadrature::default(),
            shooting: Shooting::default(),
            record: true,
            cancel: Cancel::default(),
        }
    }
}

/// A value and when it occurred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    pub value: f64,
    pub time: f64,
}

/// Time history at every accepted step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct History {
    pub t: Vec<f64>,
    /// (y, z, ẏ, ż, y_D, z_D) per sample.
    pub state: Vec<[f64; 6]>,
    pub speed: Vec<f64>,
    pub current: Vec<f64>,
}

/// Work done by one run (shooting included).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunStats {
    pub solver: SolverStats,
    pub rhs_evaluations: u64,
    pub film_force_evaluations: u64,
    pub journal_newton_iterations: u64,
    pub periodic_iterations: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    pub history: History,
    pub window: (f64, f64),
    pub start_time: f64,
    pub initial_state: [f64; 6],
    pub final_state: [f64; 6],
    /// R: maximum radial disc displacement inside the window.
    pub max_radial_window: Extremum,
    /// Maximum radial disc displacement over the whole run.
    pub max_radial_run: Extremum,
    /// Minimum film thickness c − |r_D| over the run.
    pub min_film_thickness: Extremum,
    /// ∫ I² dt of the actual coil current over the run [start, t_end]
    /// (docs/theory/schedules.md §8).
    pub coil_energy_a2s: f64,
    /// (time, level commanded) of each change a feedback law made; empty otherwise.
    pub controller_decisions: Vec<(f64, f64)>,
    pub stats: RunStats,
}

impl SimulationOptions {
    pub fn validate(&self) -> Result<()> {
        finite("options.unbalance_phase_deg", self.unbalance_phase_rad)?;
        time_in_range("options.t_end_s", self.t_end_s)?;
        if let Some(t) = self.start_time_s {
            time_in_range("options.start_time_s", t)?;
        }
        if let Some((a, b)) = self.window_s {
            time_in_range("options.window_s[0]", a)?;
            time_in_range("options.window_s[1]", b)?;
            if b <= a {
                return Err(MrsfdError::invalid(
                    "options.window_s",
                    format!("[{a}, {b}]"),
                    "an interval [a, b] with b > a",
                ));
            }
        }
        self.control.validate()?;
        self.quadrature.validate()
    }
}

/// Tracks maxima of a radius |(p, q)| between steps from the sign of its rate.
struct RadiusPeak {
    best: Extremum,
}

impl RadiusPeak {
    fn new() -> Self {
        RadiusPeak {
            best: Extremum {
                value: f64::NEG_INFINITY,
                time: f64::NAN,
            },
        }
    }

    fn offer(&mut self, value: f64, time: f64) {
        if value > self.best.value {
            self.best = Extremum { value, time };
        }
    }
}

/// What a run is set up with before it integrates anything.
struct Setup {
    dynamics: Rotordynamics,
    speed_pieces: Vec<SpeedPiece>,
    current_pieces: Vec<CurrentPiece>,
    breakpoints: Vec<f64>,
    start: f64,
    window: (f64, f64),
}

fn setup(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
) -> Result<Setup> {
    model.validate()?;
    speed.validate()?;
    current.validate()?;
    options.validate()?;
    if model.damper.film_model == FilmModel::Bingham {
        return Err(MrsfdError::invalid(
            "damper.film_model",
            "bingham",
            "a model that can be integrated (\"biviscous\", \"newtonian\", \"none\", \"rigid\"): \
             the Bingham film force is set-valued when the journal is at rest",
        ));
    }
    let dynamics = Rotordynamics::new(model, options.quadrature)?
        .with_journal_tolerance(options.control.rtol, options.control.atol_m);
    let speed_pieces = speed.pieces();
    let current_pieces = current.compile(&speed_pieces, model.fluid.coil_time_constant_s);
    let mut breakpoints: Vec<f64> = speed_pieces
        .iter()
        .map(|p| p.start)
        .chain(current_pieces.iter().map(|p| p.start))
        .filter(|t| t.is_finite())
        .collect();
    breakpoints.sort_by(f64::total_cmp);

    let start = match (options.start_time_s, options.initial) {
        (Some(t), _) => t,
        (None, Initial::Rest) => 0.0,
        (None, Initial::Periodic | Initial::State(_)) => {
            let first_break = breakpoints.first().copied().unwrap_or(0.0);
            // The field that sets the start, named if the start is refused.
            let (t, field) = match (options.window_s, current) {
                (Some((a, _)), _) if a < first_break => (a, "options.window_s[0]"),
                (_, CurrentSchedule::Table { .. } | CurrentSchedule::Pchip { .. }) => {
                    (first_break, "current.time_s[0]")
                }
                _ => (first_break, "current.start_s"),
            };
            check_lead_in(t, field, &speed_pieces)?;
            t
        }
    };
    if options.t_end_s <= start {
        return Err(MrsfdError::invalid(
            "options.t_end_s",
            options.t_end_s,
            &format!("greater than the start time {start} s"),
        ));
    }
    let window = options
        .window_s
        .or_else(|| speed.ramp_interval())
        .unwrap_or((start, options.t_end_s));
    let window = (window.0.max(start), window.1.min(options.t_end_s));
    if window.1 <= window.0 {
        return Err(MrsfdError::invalid(
            "options.window_s",
            format!("[{}, {}]", window.0, window.1),
            &format!(
                "an interval overlapping the run [{start}, {}] s",
                options.t_end_s
            ),
        ));
    }

    Ok(Setup {
        dynamics,
        speed_pieces,
        current_pieces,
        breakpoints,
        start,
        window,
    })
}

/// The run starts at the first breakpoint; refuse one far ahead of the first change of speed.
fn check_lead_in(start: f64, field: &str, speed_pieces: &[SpeedPiece]) -> Result<()> {
    let Some(first_speed_change) = speed_pieces.iter().map(|p| p.start).find(|t| t.is_finite())
    else {
        return Ok(());
    };
    // Only a start before the speed changes can be this early, so the field is the window's
    // or the current schedule's.
    if start >= first_speed_change - MAX_LEAD_IN_S {
        return Ok(());
    }
    Err(MrsfdError::invalid(
        field,
        start,
        &format!(
            "at most {MAX_LEAD_IN_S} s before the speed starts to change (at {first_speed_change} s), \
             since the run starts at the first breakpoint; to start later on the settled orbit \
             under the current in force then, set the run's start_time_s"
        ),
    ))
}

/// Times closer than the integrator can resolve are one time: diffsol treats a stop within
/// 100 ε (|t| + |h|) of the current time as reached, so a segment that short cannot be
/// integrated. Merging within 1000 ε |t| keeps a 10× margin; the first time of a cluster is
/// kept, and `end` stays the last time.
pub(crate) fn merge_close_times(times: &mut Vec<f64>, end: f64) {
    times.sort_by(f64::total_cmp);
    let resolution = |t: f64| 1e3 * f64::EPSILON * t.abs();
    let mut merged: Vec<f64> = Vec::with_capacity(times.len());
    for &t in times.iter() {
        match merged.last() {
            Some(&last) if t - last <= resolution(t) => {}
            _ => merged.push(t),
        }
    }
    if let Some(last) = merged.last_mut() {
        if end - *last <= resolution(end) {
            *last = end;
        }
    }
    *times = merged;
}

/// New breakpoints of a feedback law into the sorted `times` after index `k`, except those
/// past the end or closer to a time already there than the integrator resolves.
pub(crate) fn insert_times(times: &mut Vec<f64>, k: usize, new: &[f64]) {
    let end = *times.last().expect("a run has an end");
    for &t in new {
        if t >= end || t <= times[k] {
            continue;
        }
        let at = times.partition_point(|&s| s < t);
        let resolution = 1e3 * f64::EPSILON * t.abs();
        let near = |i: usize| times.get(i).is_some_and(|&s| (s - t).abs() <= resolution);
        if !(near(at) || at > 0 && near(at - 1)) {
            times.insert(at, t);
        }
    }
}

impl Setup {
    /// The speed and current pieces in force at t.
    fn pieces_at(&self, t: f64) -> (SpeedPiece, CurrentPiece) {
        let (sp, cp) = (&self.speed_pieces, &self.current_pieces);
        (
            sp[piece_index(sp, |p| p.start, t)],
            cp[piece_index(cp, |p| p.start, t)],
        )
    }

    /// A segment of this run under the given pieces.
    fn segment<'a>(
        &'a self,
        (speed, current): (SpeedPiece, CurrentPiece),
        options: &'a SimulationOptions,
        counters: &'a Counters,
        journal_guess: &'a Cell<JournalGuess>,
    ) -> Segment<'a> {
        Segment {
            dynamics: &self.dynamics,
            speed,
            current,
            // Reduced once here: ϑ + ψ must not lose digits to a huge ψ.
            unbalance_phase: options
                .unbalance_phase_rad
                .rem_euclid(std::f64::consts::TAU),
            counters,
            journal_guess,
            cancel: &options.cancel,
        }
    }
}

/// The state the run starts from (settled orbit, rest, or given), at `setup.start`.
fn start_state(
    setup: &Setup,
    options: &SimulationOptions,
    counters: &Counters,
    guess: &Cell<JournalGuess>,
    stats: &mut RunStats,
) -> Result<[f64; 6]> {
    let Setup {
        dynamics,
        speed_pieces,
        current_pieces,
        start,
        ..
    } = setup;
    let start = *start;
    Ok(match options.initial {
        Initial::Rest => dynamics.static_state(),
        Initial::State(x) => {
            for (i, v) in x.iter().enumerate() {
                finite(&format!("options.initial_state[{i}]"), *v)?;
            }
            x
        }
        Initial::Periodic => {
            // The pieces in force just before the start must be constant.
            let (sp, cp) = (
                speed_pieces[speed_pieces
                    .iter()
                    .rposition(|p| p.start < start)
                    .unwrap_or(0)],
                current_pieces[current_pieces
                    .iter()
                    .rposition(|p| p.start < start)
                    .unwrap_or(0)],
            );
            if !sp.is_constant() || !cp.is_constant() {
                return Err(MrsfdError::invalid(
                    "options.start_time_s",
                    start,
                    "a time before which speed and current are constant (needed for initial = \"periodic\")",
                ));
            }
            let (x, iterations) = settled_state(
                &setup.segment((sp, cp), options, counters, guess),
                dynamics.static_state(),
                start,
                &options.control,
                &options.shooting,
                &mut stats.solver,
            )?;
            stats.periodic_iterations = iterations;
            x
        }
    })
}

/// When a run starts and, for a run from its settled orbit, everything that orbit depends on
/// as a key: runs with equal keys have the same settled state (`batch` solves it once).
pub fn start_and_settled_key(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
) -> Result<(f64, Option<String>)> {
    let setup = setup(model, speed, current, options)?;
    let start = setup.start;
    let key = match options.initial {
        Initial::Periodic => {
            let (sp, cp) = (
                setup.speed_pieces[setup
                    .speed_pieces
                    .iter()
                    .rposition(|p| p.start < start)
                    .unwrap_or(0)],
                setup.current_pieces[setup
                    .current_pieces
                    .iter()
                    .rposition(|p| p.start < start)
                    .unwrap_or(0)],
            );
            // Debug prints every f64 exactly (shortest round trip), so equal keys mean equal
            // inputs of the shooting.
            Some(format!(
                "{:?}",
                (
                    model,
                    sp,
                    cp,
                    start,
                    options
                        .unbalance_phase_rad
                        .rem_euclid(std::f64::consts::TAU),
                    options.control,
                    options.quadrature,
                    options.shooting,
                )
            ))
        }
        Initial::Rest | Initial::State(_) => None,
    };
    Ok((start, key))
}

/// The settled state at the start of the run, without the run: shared by batch points
/// that differ only after the start.
pub fn settled_start(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
) -> Result<[f64; 6]> {
    let setup = setup(model, speed, current, options)?;
    let mut stats = RunStats::default();
    start_state(
        &setup,
        options,
        &Counters::default(),
        &Cell::new(JournalGuess::default()),
        &mut stats,
    )
}

pub fn simulate(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
) -> Result<Simulation> {
    let setup = setup(model, speed, current, options)?;
    let counters = Counters::default();
    let guess = Cell::new(JournalGuess::default());
    let mut stats = RunStats::default();
    let x0 = start_state(&setup, options, &counters, &guess, &mut stats)?;
    // The run's journal solves start afresh, as from a given state: a run then gives the same
    // bits whether its settled orbit was solved here or shared by a batch.
    guess.set(JournalGuess::default());
    let (start, window) = (setup.start, setup.window);
    // Free journals have no film to stop them: a start (a settled orbit, a given state) beyond
    // the ring is a contact at the start.
    if x0[4].hypot(x0[5]) >= model.damper.clearance_m {
        return Err(MrsfdError::Contact {
            time_s: start,
            y_d_m: x0[4],
            z_d_m: x0[5],
            radius_m: x0[4].hypot(x0[5]),
            clearance_m: model.damper.clearance_m,
        });
    }

    let mut times: Vec<f64> = vec![start, options.t_end_s, window.0, window.1];
    times.extend(setup.breakpoints.iter().copied());
    times.retain(|&t| t >= start && t <= options.t_end_s);
    merge_close_times(&mut times, options.t_end_s);

    let clearance = model.damper.clearance_m;
    let mut history = History::default();
    let mut window_peak = RadiusPeak::new();
    let mut run_peak = RadiusPeak::new();
    let mut journal_peak = RadiusPeak::new();
    let radius = |x: &[f64; 6]| x[0].hypot(x[1]);
    let journal_radius = |x: &[f64; 6]| x[4].hypot(x[5]);
    let disc_rate = |x: &[f64; 6]| x[0] * x[2] + x[1] * x[3];
    let record = |h: &mut History, t: f64, x: [f64; 6], cp: &CurrentPiece| {
        h.t.push(t);
        h.state.push(x);
        h.speed.push(speed_at(&setup.speed_pieces, t).speed);
        h.current.push(cp.at(t));
    };
    // The actual current: fixed, or extended by a feedback law as it decides.
    let mut current_pieces = setup.current_pieces.clone();
    let tau = model.fluid.coil_time_constant_s;
    let mut controller = match current {
        CurrentSchedule::Feedback(law) => Some(Controller::new(law, start, tau)),
        _ => None,
    };

    run_peak.offer(radius(&x0), start);
    journal_peak.offer(journal_radius(&x0), start);
    if window.0 <= start {
        window_peak.offer(radius(&x0), start);
    }
    if options.record {
        let cp = current_pieces[piece_index(&current_pieces, |p| p.start, start)];
        record(&mut history, start, x0, &cp);
    }

    let mut x = x0;
    let mut carry = Carry {
        step_size: 1e-5,
        stats: stats.solver,
    };
    let mut k = 0;
    while k + 1 < times.len() {
        let (a, b) = (times[k], times[k + 1]);
        // A sample due at the segment's start reads the state there.
        if let Some(c) = controller.as_mut() {
            while c.due(a).is_some() {
                let value = c.measured().of(&x);
                if c.sample(value, speed_at(&setup.speed_pieces, a).speed) {
                    let new = c.apply(a, &mut current_pieces);
                    insert_times(&mut times, k, &new);
                }
            }
        }
        let b = times[k + 1].min(b);
        let mid = 0.5 * (a + b);
        let pieces = (
            setup.speed_pieces[piece_index(&setup.speed_pieces, |p| p.start, mid)],
            current_pieces[piece_index(&current_pieces, |p| p.start, mid)],
        );
        let seg = setup.segment(pieces, options, &counters, &guess);
        // By the midpoint: a window end merged with a breakpoint may sit a few ulps off.
        let in_window = mid >= window.0 && mid <= window.1;
        if in_window {
            // The state at a segment's start (the window's own start included) is a
            // candidate too: steps offer only their ends and interior maxima.
            window_peak.offer(radius(&x), a);
        }
        let mut x_prev = x;
        let mut decided = false;
        let mut observe = |view: &StepView| -> Result<Option<(f64, [f64; 6])>> {
            // A controller's sample inside the step that changes the command ends the segment
            // there: the step is taken as far as that instant only.
            let mut end = (view.t, None);
            if let Some(c) = controller.as_mut() {
                while let Some(ts) = c.due(view.t) {
                    let xs = (view.state_at)(ts);
                    if c.sample(c.measured().of(&xs), seg.speed.at(ts).speed) {
                        decided = true;
                        end = (ts, Some(xs));
                        break;
                    }
                }
            }
            let view = &StepView {
                t_prev: view.t_prev,
                t: end.0,
                state_at: view.state_at,
                rate_at: view.rate_at,
            };
            let xb = end.1.unwrap_or_else(|| (view.state_at)(view.t));
            let (ra, rb) = (disc_rate(&x_prev), disc_rate(&xb));
            let mut candidates = [(radius(&xb), view.t), (f64::NEG_INFINITY, 0.0)];
            if ra > 0.0 && rb < 0.0 {
                let tm = falling_zero(view.t_prev, view.t, ra, rb, |t| {
                    disc_rate(&(view.state_at)(t))
                });
                candidates[1] = (radius(&(view.state_at)(tm)), tm);
            }
            for (value, time) in candidates {
                run_peak.offer(value, time);
                if in_window {
                    window_peak.offer(value, time);
                }
            }
            // Journal: the rate of |r_D|² from the dense derivative.
            let (da, db) = ((view.rate_at)(view.t_prev), (view.rate_at)(view.t));
            let jr = |x: &[f64; 6], dx: &[f64; 6]| x[4] * dx[4] + x[5] * dx[5];
            let (ja, jb) = (jr(&x_prev, &da), jr(&xb, &db));
            journal_peak.offer(journal_radius(&xb), view.t);
            let mut farthest = (journal_radius(&xb), view.t);
            if ja > 0.0 && jb < 0.0 {
                let tm = falling_zero(view.t_prev, view.t, ja, jb, |t| {
                    jr(&(view.state_at)(t), &(view.rate_at)(t))
                });
                let r = journal_radius(&(view.state_at)(tm));
                journal_peak.offer(r, tm);
                if r > farthest.0 {
                    farthest = (r, tm);
                }
            }
            // Contact is an event: the first time the film thickness c − |r_D| reaches 0.
            if farthest.0 >= clearance {
                let gap = |t: f64| clearance - journal_radius(&(view.state_at)(t));
                let at_start = gap(view.t_prev);
                // A step that starts at the ring has no root to find: the contact is there.
                let (tc, xc) = if at_start <= 0.0 {
                    (view.t_prev, x_prev)
                } else {
                    let tc = falling_zero(view.t_prev, farthest.1, at_start, gap(farthest.1), gap);
                    (tc, (view.state_at)(tc))
                };
                return Err(MrsfdError::Contact {
                    time_s: tc,
                    y_d_m: xc[4],
                    z_d_m: xc[5],
                    radius_m: journal_radius(&xc),
                    clearance_m: clearance,
                });
            }
            if options.record {
                record(&mut history, view.t, xb, &seg.current);
            }
            x_prev = xb;
            Ok(end.1.map(|xs| (view.t, xs)))
        };
        let (reached, xr) =
            seg.integrate_until(&options.control, (a, b), x, &mut carry, &mut observe)?;
        x = xr;
        if decided {
            let c = controller.as_mut().expect("only a controller decides");
            let new = c.apply(reached, &mut current_pieces);
            // The rest of this segment under the new command (none if the decision fell
            // at its end, as the integrator resolves times).
            if b - reached > 1e3 * f64::EPSILON * b.abs() {
                times.insert(k + 1, reached);
            }
            insert_times(&mut times, k + 1, &new);
        }
        k += 1;
    }
    stats.solver = carry.stats;

    stats.rhs_evaluations = counters.rhs.get();
    stats.film_force_evaluations = counters.film.get();
    stats.journal_newton_iterations = counters.newton.get();
    let jp = journal_peak.best;
    Ok(Simulation {
        history,
        window,
        start_time: start,
        initial_state: x0,
        final_state: x,
        max_radial_window: window_peak.best,
        max_radial_run: run_peak.best,
        min_film_thickness: Extremum {
            value: clearance - jp.value,
            time: jp.time,
        },
        coil_energy_a2s: current_square_integral(&current_pieces, start, options.t_end_s),
        controller_decisions: controller.map(|c| c.decisions).unwrap_or_default(),
        stats,
    })
}

/// The first time ≥ `after_s` at which the disc, on its settled orbit under the constant
/// speed and current in force at `after_s`, passes closest to `point` (y, z), and that
/// distance (docs/theory/phase-independent.md §3, step (i): start the acceleration when the
/// disc passes the recorded position). The crossing is located on the dense output, not at a
/// sample.
pub fn passage_time(
    model: &Model,
    speed: &SpeedSchedule,
    current: &CurrentSchedule,
    options: &SimulationOptions,
    point: [f64; 2],
    after_s: f64,
) -> Result<(f64, f64)> {
    finite("point_m[0]", point[0])?;
    finite("point_m[1]", point[1])?;
    finite("after_s", after_s)?;
    let omega = speed_at(&speed.pieces(), after_s).speed;
    let period = 2.0 * std::f64::consts::PI / omega;
    let o = SimulationOptions {
        initial: Initial::Periodic,
        start_time_s: Some(after_s),
        t_end_s: after_s + period,
        window_s: None,
        record: false,
        ..options.clone()
    };
    let setup = setup(model, speed, current, &o)?;
    let counters = Counters::default();
    let guess = Cell::new(JournalGuess::default());
    let mut stats = RunStats::default();
    let x0 = start_state(&setup, &o, &counters, &guess, &mut stats)?;
    let (sp, cp) = setup.pieces_at(after_s + 0.5 * period);
    if !sp.is_constant()
        || !cp.is_constant()
        || setup
            .breakpoints
            .iter()
            .any(|&b| b > after_s && b < after_s + period)
    {
        return Err(MrsfdError::invalid(
            "after_s",
            after_s,
            "a time from which speed and current stay constant for one revolution",
        ));
    }
    let segment = setup.segment((sp, cp), &o, &counters, &guess);
    // g = (r − p)·v: half the rate of the squared distance; a closest pass is where it rises through 0.
    let gap = |x: &[f64; 6]| {
        (
            (x[0] - point[0]).hypot(x[1] - point[1]),
            (x[0] - point[0]) * x[2] + (x[1] - point[1]) * x[3],
        )
    };
    let mut best = (gap(&x0).0, after_s);
    let mut x_prev = x0;
    let mut carry = Carry {
        step_size: period / 100.0,
        stats: stats.solver,
    };
    segment.integrate(
        &o.control,
        (after_s, after_s + period),
        x0,
        &mut carry,
        &mut |view| {
            let xb = (view.state_at)(view.t);
            let (ga, gb) = (gap(&x_prev).1, gap(&xb).1);
            if ga < 0.0 && gb >= 0.0 {
                let t = falling_zero(view.t_prev, view.t, -ga, -gb, |t| {
                    -gap(&(view.state_at)(t)).1
                });
                let d = gap(&(view.state_at)(t)).0;
                if d < best.0 {
                    best = (d, t);
                }
            }
            x_prev = xb;
            Ok(())
        },
    )?;
    Ok((best.1, best.0))
}
