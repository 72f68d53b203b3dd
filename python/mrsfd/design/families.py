"""Schedule families: a parameter vector x ↔ a current schedule, with its box (docs/design.md §2).

A family is what an optimizer sees of a schedule: ``names``, ``units``, ``lower`` and ``upper``
(the design box), ``schedule(x)`` (the schedule the core runs) and ``start()`` (a default x).
Every x inside the box gives a valid schedule: ordering and the |dI/dt| bound are kept by
construction, not by penalties, so no optimizer ever proposes an impossible current.

- ``linear``: the article's drop, x = (T, ΔT) → ``LinearCurrentRamp.drop``;
- ``pwl``: N free knots after the current leaves its initial value,
  x = (t_dep, Δt_1, I_1, …, Δt_N, I_N) → ``TabulatedCurrent`` (piecewise linear in time);
- ``pchip``: the same x → ``PchipCurrent`` (monotone cubic through the same knots);
- ``speed``: x = (ω_dep, Δω_1, I_1, …) → ``SpeedTableCurrent``, I as a function of the measured
  speed (no clock);
- ``feedback``: x = (switch-down threshold, hysteresis band, ramp time) → ``FeedbackCurrent``,
  a sampled controller on the measured disc or journal amplitude.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mrsfd import schedules
from mrsfd.errors import InvalidInputError, _as_float, _as_int, _invalid
from mrsfd.schedules import CosineRamp, CurrentSchedule, LinearCurrentRamp, SpeedSchedule

__all__ = [
    "FAMILIES",
    "Family",
    "FeedbackFamily",
    "KnotFamily",
    "LinearFamily",
    "SpeedKnotFamily",
    "make_family",
]

#: The family names of ``mrsfd design --family``.
FAMILIES = ("linear", "pwl", "pchip", "speed", "feedback")

#: The article's optimum drop at ψ = 240° (docs/theory/objective.md §3), the default start.
ARTICLE_OPTIMUM = (10.4875, 0.6125)
#: The article's start of the evolution method (docs/theory/objective.md §3).
ARTICLE_START = (10.7, 0.4)

#: The smallest gap between two knots: the core needs strictly increasing knots, and a gap
#: this short is a switch for the rotor (its fastest mode has a period of ~28 ms).
MIN_GAP_S = 1e-3
MIN_GAP_RAD_S = 0.1

#: Most free knots: more is a wiggle the coil cannot follow (issue 11, item 2).
MAX_KNOTS = 20


def _ramp(speed: SpeedSchedule) -> CosineRamp:
    if not isinstance(speed, CosineRamp) or speed.is_run_down:
        kind = speed.kind if not isinstance(speed, CosineRamp) else "run-down cosine_ramp"
        raise InvalidInputError(
            f"the design families place their box on a run-up: speed must be a cosine_ramp "
            f"with to_rad_s > from_rad_s (got a {kind})"
        )
    return speed


@dataclass(frozen=True, eq=False)
class Family:
    """A map from a parameter vector x to a current schedule, and its design box."""

    name: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    #: When every candidate's run starts (the same for all, so that they share one settled
    #: orbit and their coil energies cover the same interval): never after any knot's time.
    start_time_s: float = 0.0

    @property
    def dimension(self) -> int:
        return len(self.names)

    def schedule(self, x: Sequence[float] | np.ndarray) -> CurrentSchedule:
        """The schedule of x (x inside the box; see ``check``)."""
        raise NotImplementedError

    def start(self) -> np.ndarray:
        """The default start of a search."""
        raise NotImplementedError

    def check(self, x: Sequence[float] | np.ndarray, what: str = "start") -> np.ndarray:
        """x as an array inside the box, or an InvalidInputError naming the parameter."""
        try:
            array = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise _invalid(what, x, f"{self.dimension} numbers ({', '.join(self.names)})") from None
        if array.shape != (self.dimension,):
            raise InvalidInputError(
                f"invalid {what}: {array.size} values for the {self.name} family "
                f"(allowed: {self.dimension} numbers, {', '.join(self.names)})"
            )
        for k in range(self.dimension):
            v, lo, hi = array[k], self.lower[k], self.upper[k]
            if not (math.isfinite(v) and lo <= v <= hi):
                raise InvalidInputError(
                    f"invalid {what}: {self.describe(k)} = {float(v)!r} {self.units[k]} is "
                    f"outside the design box (allowed: {lo:g} to {hi:g} {self.units[k]})"
                )
        return array

    def describe(self, k: int) -> str:
        """The name of parameter k as an error message says it."""
        return self.names[k]

    def parameters(self, x: Sequence[float] | np.ndarray) -> dict[str, float]:
        """x as a dict name → value."""
        return {n: float(v) for n, v in zip(self.names, x, strict=True)}

    def from_schedule(self, schedule: CurrentSchedule) -> np.ndarray:
        """The x of a schedule of this family's kind (a start given as a schedule)."""
        raise InvalidInputError(f"the {self.name} family takes a start as numbers only")

    def settings(self) -> dict[str, Any]:
        """The family's settings (for the result's metadata)."""
        return {}


@dataclass(frozen=True, eq=False)
class LinearFamily(Family):
    """The article's drop from ``initial_a`` to 0 A: x = (T, ΔT) (docs/theory/objective.md §4's
    box, T ∈ [t₀ − t_a, t₀ + t_a], ΔT ∈ [0, 2 t_a])."""

    initial_a: float = 1.0

    def schedule(self, x: Sequence[float] | np.ndarray) -> CurrentSchedule:
        return LinearCurrentRamp.drop(float(x[0]), float(x[1]), from_a=self.initial_a)

    def start(self) -> np.ndarray:
        return np.array(ARTICLE_START)

    def from_schedule(self, schedule: CurrentSchedule) -> np.ndarray:
        if isinstance(schedule, LinearCurrentRamp):
            return self.check([schedule.start_s, schedule.duration_s])
        return super().from_schedule(schedule)

    def settings(self) -> dict[str, Any]:
        return {"initial_a": self.initial_a}


@dataclass(frozen=True, eq=False)
class KnotFamily(Family):
    """N free knots in time after the departure from ``initial_a``:
    x = (t_dep, Δt_1, I_1, …, Δt_N, I_N), t_k = t_dep + Δt_1 + … + Δt_k (docs/design.md §2).

    ``kind`` "table" is piecewise linear (``TabulatedCurrent``), "pchip" the monotone cubic
    through the same knots (``PchipCurrent``). The last current is held after the last knot.
    With ``max_rate_a_per_s`` each gap is stretched to at least |I_k − I_{k−1}| / rate (for
    pchip rate/3: the cubic's slope stays within 3× its secant), so the bound holds for any x.
    """

    knots: int = 1
    initial_a: float = 1.0
    max_current_a: float = 1.0
    max_rate_a_per_s: float | None = None
    kind: str = "table"
    #: The smallest gap between knots (s, or rad/s for the speed family).
    min_gap: float = MIN_GAP_S

    def knot_points(self, x: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The knots (abscissae, currents) of x, the departure first: what the schedule holds."""
        x = np.asarray(x, dtype=float)
        gaps = np.maximum(x[1::2], self.min_gap)
        currents = np.concatenate([[self.initial_a], np.clip(x[2::2], 0.0, self.max_current_a)])
        limit = self._rate_limit()
        if limit is not None:
            gaps = np.maximum(gaps, np.abs(np.diff(currents)) / limit)
        return np.concatenate([[x[0]], x[0] + np.cumsum(gaps)]), currents

    def _rate_limit(self) -> float | None:
        if self.max_rate_a_per_s is None or self.kind != "pchip":
            return self.max_rate_a_per_s
        # The monotone cubic's slope stays within 3× the secant of its interval (its knot slopes
        # do, Fritsch–Carlson), so secants of rate/3 bound the cubic (docs/design.md §4).
        return self.max_rate_a_per_s / 3.0

    def schedule(self, x: Sequence[float] | np.ndarray) -> CurrentSchedule:
        t, i = self.knot_points(x)
        if self.kind == "pchip":
            return schedules.PchipCurrent(time_s=t.tolist(), current_a=i.tolist())
        return schedules.TabulatedCurrent(time_s=t.tolist(), current_a=i.tolist())

    def start(self) -> np.ndarray:
        """The article's optimum drop (10.4875 s, 0.6125 s) through N equally spaced knots,
        clipped into the box: the search starts where the article ends."""
        t, dt = ARTICLE_OPTIMUM
        n = self.knots
        x = [t]
        for k in range(1, n + 1):
            x += [dt / n, self.initial_a * (1.0 - k / n)]
        return np.clip(np.array(x), self.lower, self.upper)

    def describe(self, k: int) -> str:
        if k == 0:
            return f"knot 0 ({self.names[0]}, the departure)"
        return f"knot {(k + 1) // 2} ({self.names[k]})"

    def from_knots(self, abscissae: Sequence[float], currents: Sequence[float]) -> np.ndarray:
        """The x of knots (departure first, its current the initial one): out of order, out of
        bounds or a wrong initial current is an error naming the knot."""
        a = np.asarray(abscissae, dtype=float)
        c = np.asarray(currents, dtype=float)
        unit = self.units[0]
        if a.shape != (self.knots + 1,) or c.shape != a.shape:
            raise InvalidInputError(
                f"invalid start: {a.size} knots for the {self.name} family with {self.knots} "
                f"free knots (allowed: {self.knots + 1} knots, the departure first)"
            )
        if c[0] != self.initial_a:
            raise InvalidInputError(
                f"invalid start: knot 0 (the departure) has {float(c[0])!r} A (allowed: the "
                f"initial current {self.initial_a:g} A)"
            )
        for k in range(1, a.size):
            if not a[k] - a[k - 1] >= self.min_gap:
                raise InvalidInputError(
                    f"invalid start: knot {k} at {float(a[k])!r} {unit} is not after knot {k - 1} "
                    f"at {float(a[k - 1])!r} {unit} (allowed: at least {self.min_gap:g} {unit} "
                    "later)"
                )
        x = [a[0]]
        for k in range(1, a.size):
            x += [a[k] - a[k - 1], c[k]]
        return self.check(x)

    def from_schedule(self, schedule: CurrentSchedule) -> np.ndarray:
        expected = "PchipCurrent" if self.kind == "pchip" else "TabulatedCurrent"
        if type(schedule).__name__ != expected:
            raise InvalidInputError(
                f"invalid start: a {type(schedule).__name__} for the {self.name} family "
                f"(allowed: a {expected}, or the parameter vector)"
            )
        return self.from_knots(schedule.time_s, schedule.current_a)  # type: ignore[attr-defined]

    def settings(self) -> dict[str, Any]:
        return {
            "knots": self.knots,
            "initial_a": self.initial_a,
            "max_current_a": self.max_current_a,
            "max_rate_a_per_s": self.max_rate_a_per_s,
        }


@dataclass(frozen=True, eq=False)
class SpeedKnotFamily(KnotFamily):
    """The knots in speed: x = (ω_dep, Δω_1, I_1, …) → ``SpeedTableCurrent``, I(ω) piecewise
    linear in the measured speed, held outside (docs/design.md §2). The box is the run-up's
    speed range. ``max_rate_a_per_s`` is kept at the fastest acceleration of the cosine ramp,
    max ω̇ = π (ω₂ − ω₁) / (2 t_a) with the shortest t_a the design runs, so it holds at any
    speed of every run-up of the design."""

    max_acceleration_rad_s2: float = 1.0

    def _rate_limit(self) -> float | None:
        # |dI/dt| = |dI/dω| ω̇ ≤ rate  ⇐  |ΔI| / Δω ≤ rate / ω̇_max
        if self.max_rate_a_per_s is None:
            return None
        return self.max_rate_a_per_s / self.max_acceleration_rad_s2

    def schedule(self, x: Sequence[float] | np.ndarray) -> CurrentSchedule:
        w, i = self.knot_points(x)
        return schedules.SpeedTableCurrent(speed_rad_s=w.tolist(), current_a=i.tolist())

    def start(self) -> np.ndarray:
        """The article's drop mapped to speed (ω at T and at T + ΔT on the base run-up), N equal
        steps; the design's default start is the quasi-static I*(ω) instead
        (``quasi_static_speed_schedule``)."""
        return np.clip(self._article_start, self.lower, self.upper)

    _article_start: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def from_schedule(self, schedule: CurrentSchedule) -> np.ndarray:
        if type(schedule).__name__ != "SpeedTableCurrent":
            raise InvalidInputError(
                f"invalid start: a {type(schedule).__name__} for the speed family "
                "(allowed: a SpeedTableCurrent, or the parameter vector)"
            )
        return self.from_knots(schedule.speed_rad_s, schedule.current_a)  # type: ignore[attr-defined]


@dataclass(frozen=True, eq=False)
class FeedbackFamily(Family):
    """The closed loop on the measured amplitude (docs/design.md §2): x = (switch-down
    threshold, hysteresis band, ramp time) → ``FeedbackCurrent``. The command falls from
    ``high_a`` to ``low_a`` when the sampled radial displacement reaches the threshold and
    rises back below threshold − band (a band as wide as the threshold: never back)."""

    measured: str = "disc"
    high_a: float = 1.0
    low_a: float = 0.0
    sample_period_s: float = 1e-3
    #: The law compares the peak of its samples over one revolution: the disc's radius swings
    #: within a revolution about its static sag, and a law on each sample chatters.
    peak_hold_revolutions: float = 1.0

    def schedule(self, x: Sequence[float] | np.ndarray) -> CurrentSchedule:
        above_um, band_um, ramp_s = (float(v) for v in x)
        # The core needs the switch-up level strictly below the switch-down one.
        up_um = min(max(above_um - band_um, 0.0), above_um * (1.0 - 1e-9))
        return schedules.FeedbackCurrent(
            measured=self.measured,
            high_a=self.high_a,
            low_a=self.low_a,
            switch_down_above_m=above_um * 1e-6,
            switch_up_below_m=up_um * 1e-6,
            ramp_s=ramp_s,
            sample_period_s=self.sample_period_s,
            peak_hold_revolutions=self.peak_hold_revolutions,
        )

    def start(self) -> np.ndarray:
        # Disc: the settled orbit at 1 A and ω₁ reaches ~200 μm (sag included) and the locked
        # resonance 454 μm, so switch on the way up; journal: it barely moves at 1 A.
        x = [300.0, 100.0, 0.3] if self.measured == "disc" else [20.0, 10.0, 0.3]
        return np.clip(np.array(x), self.lower, self.upper)

    def from_schedule(self, schedule: CurrentSchedule) -> np.ndarray:
        if type(schedule).__name__ != "FeedbackCurrent":
            raise InvalidInputError(
                f"invalid start: a {type(schedule).__name__} for the feedback family "
                "(allowed: a FeedbackCurrent, or the parameter vector)"
            )
        s: Any = schedule
        above = s.switch_down_above_m * 1e6
        below = s.switch_up_below_m * 1e6
        return self.check([above, above - below if below > 0 else above, s.ramp_s])

    def settings(self) -> dict[str, Any]:
        return {
            "measured": self.measured,
            "high_a": self.high_a,
            "low_a": self.low_a,
            "sample_period_s": self.sample_period_s,
            "peak_hold_revolutions": self.peak_hold_revolutions,
        }


def make_family(
    name: str,
    speed: SpeedSchedule,
    *,
    knots: int = 3,
    initial_a: float = 1.0,
    max_current_a: float = 1.0,
    max_rate_a_per_s: float | None = None,
    measured: str = "disc",
    sample_period_s: float = 1e-3,
    shortest_duration_s: float | None = None,
) -> Family:
    """The family ``name`` (one of ``FAMILIES``) with its box placed on the run-up ``speed``.

    ``shortest_duration_s`` is the shortest acceleration time t_a the design runs (a robust set
    over t_a; None: the run-up's), where the speed family's |dI/dt| bound is kept.
    Settings are checked here, each error naming the option and its allowed range.
    """
    if name not in FAMILIES:
        raise _invalid("family", name, "one of " + ", ".join(FAMILIES))
    ramp = _ramp(speed)
    t0, ta = ramp.start_s, ramp.duration_s
    w1, w2 = ramp.from_rad_s, ramp.to_rad_s
    max_i = _as_float("max_current_a", max_current_a)
    if not (math.isfinite(max_i) and max_i > 0):
        raise _invalid("max_current_a", max_current_a, "a positive number of A")
    i0 = _as_float("initial_a", initial_a)
    if not 0 <= i0 <= max_i:
        raise _invalid("initial_a", initial_a, f"0 to max_current_a = {max_i:g} A")
    rate = None
    if max_rate_a_per_s is not None:
        rate = _as_float("max_rate_a_per_s", max_rate_a_per_s)
        if not (math.isfinite(rate) and rate > 0):
            raise _invalid("max_rate_a_per_s", max_rate_a_per_s, "a positive number of A/s")

    if name == "linear":
        if max_rate_a_per_s is not None:
            raise InvalidInputError(
                "max_rate_a_per_s is not an option of the linear family (its ramp has one "
                "slope, ΔT sets it): use the pwl family for a bounded |dI/dt|"
            )
        return LinearFamily(
            name="linear",
            names=("T_s", "dT_s"),
            units=("s", "s"),
            lower=np.array([t0 - ta, 0.0]),
            upper=np.array([t0 + ta, 2.0 * ta]),
            start_time_s=t0 - ta,
            initial_a=i0,
        )
    if name == "feedback":
        if measured not in ("disc", "journal"):
            raise _invalid("measured", measured, '"disc" or "journal"')
        ts = _as_float("sample_period_s", sample_period_s)
        if not 1e-5 <= ts <= 0.05:
            raise _invalid("sample_period_s", sample_period_s, "1e-05 to 0.05 s")
        top = 600.0 if measured == "disc" else 500.0  # μm; the clearance is 1000 μm
        bottom = 150.0 if measured == "disc" else 1.0
        # A bounded |dI/dt| is a slowest full ramp between the levels.
        shortest_ramp = 0.0 if rate is None else i0 / rate
        if shortest_ramp > 2.0 * ta:
            raise _invalid(
                "max_rate_a_per_s", max_rate_a_per_s, f"at least {i0 / (2.0 * ta):g} A/s"
            )
        return FeedbackFamily(
            name="feedback",
            names=("switch_down_above_um", "hysteresis_um", "ramp_s"),
            units=("μm", "μm", "s"),
            lower=np.array([bottom, 1.0, shortest_ramp]),
            upper=np.array([top, top, 2.0 * ta]),
            # The controller runs before the acceleration too: started at t₀, a threshold under
            # the settled amplitude would fire at the run's first samples, a clock in disguise.
            start_time_s=t0 - ta,
            measured=measured,
            high_a=i0,
            low_a=0.0,
            sample_period_s=ts,
        )

    n = _as_int("knots", knots)
    if not 1 <= n <= MAX_KNOTS:
        raise _invalid("knots", knots, f"1 to {MAX_KNOTS} free knots")
    if name == "speed":
        shortest = min(ta, shortest_duration_s or ta)
        names = ["omega_dep_rad_s"]
        units = ["rad/s"]
        lower, upper = [w1], [w2]
        for k in range(1, n + 1):
            names += [f"d_omega_{k}_rad_s", f"I_{k}_a"]
            units += ["rad/s", "A"]
            lower += [MIN_GAP_RAD_S, 0.0]
            upper += [w2 - w1, max_i]

        # ω at T and at T + ΔT of the article's optimum on this run-up (ω of the cosine ramp).
        def omega(t: float) -> float:
            s = min(max((t - t0) / ta, 0.0), 1.0)
            return w1 + (w2 - w1) * (1.0 - math.cos(math.pi * s)) / 2.0

        t, dt = ARTICLE_OPTIMUM
        wa, wb = omega(t), omega(t + dt)
        article = [wa]
        for k in range(1, n + 1):
            article += [max((wb - wa) / n, MIN_GAP_RAD_S), i0 * (1.0 - k / n)]
        return SpeedKnotFamily(
            name="speed",
            names=tuple(names),
            units=tuple(units),
            lower=np.array(lower),
            upper=np.array(upper),
            start_time_s=t0,  # I(ω₁) is the initial current until the acceleration starts
            knots=n,
            initial_a=i0,
            max_current_a=max_i,
            max_rate_a_per_s=rate,
            kind="speed_table",
            min_gap=MIN_GAP_RAD_S,
            max_acceleration_rad_s2=math.pi * (w2 - w1) / (2.0 * shortest),
            _article_start=np.array(article),
        )
    names = ["t_dep_s"]
    units = ["s"]
    lower, upper = [t0 - ta], [t0 + ta]
    for k in range(1, n + 1):
        names += [f"dt_{k}_s", f"I_{k}_a"]
        units += ["s", "A"]
        lower += [MIN_GAP_S, 0.0]
        upper += [2.0 * ta, max_i]
    return KnotFamily(
        name=name,
        names=tuple(names),
        units=tuple(units),
        lower=np.array(lower),
        upper=np.array(upper),
        start_time_s=t0 - ta,
        knots=n,
        initial_a=i0,
        max_current_a=max_i,
        max_rate_a_per_s=rate,
        kind="pchip" if name == "pchip" else "table",
    )
