"""Speed and current schedules (docs/theory/schedules.md): what the rotor speed ω(t) and the
coil current I(t) do.

Each schedule is a frozen dataclass checked by the core when built (``_core.validate_speed``,
``_core.validate_current``), with ``to_dict()`` giving the dict the core and the TOML use
(``kind = "cosine_ramp"``, ...). The core declares every kink and jump of a schedule as a stop
time of the integrator.

    >>> import mrsfd
    >>> mrsfd.CosineRamp.article_run_up()
    CosineRamp(from_rad_s=150.0, to_rad_s=250.0, start_s=10.2, duration_s=1.0)
    >>> mrsfd.LinearCurrentRamp.drop(start_s=10.5, duration_s=0.6)
    LinearCurrentRamp(from_a=1.0, to_a=0.0, start_s=10.5, duration_s=0.6)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from mrsfd import _core
from mrsfd.errors import InvalidInputError, _as_float, _as_floats, _invalid

__all__ = [
    "ConstantCurrent",
    "ConstantSpeed",
    "CosineRamp",
    "CurrentSchedule",
    "FeedbackCurrent",
    "LinearCurrentRamp",
    "PchipCurrent",
    "SpeedSchedule",
    "SpeedTableCurrent",
    "TabulatedCurrent",
    "TabulatedSpeed",
    "current_from_dict",
    "speed_from_dict",
]

# docs/theory/rotor.md §2: ω_1, ω_2, t_0, t_a.
_ARTICLE_SLOW_RAD_S = 150.0
_ARTICLE_FAST_RAD_S = 250.0
_ARTICLE_START_S = 10.2
_ARTICLE_DURATION_S = 1.0


#: The most knots a speed or current table may have. A real table is far smaller: the
#: article's run-up sampled every millisecond is 13 000 knots, a measured speed log at 10 kHz
#: over 10 s is 100 000. Beyond that a table is a mistake (a 4-million-knot speed table took
#: 90 s to read from its 64 MB file, then ran with no bound, every knot a piece of the
#: schedule), and it is refused by name rather than computed for hours.
MAX_TABLE_KNOTS = 100_000


def check_knots(field: str, count: int) -> None:
    """An InvalidInputError naming ``field`` if a table has more than MAX_TABLE_KNOTS knots."""
    if count > MAX_TABLE_KNOTS:
        raise InvalidInputError(
            f"invalid {field}: {count} knots (allowed: at most {MAX_TABLE_KNOTS} knots)"
        )


class _Schedule:
    """Shared behaviour: coerce the fields to floats, let the core validate, convert to a dict."""

    kind: ClassVar[str]
    _prefix: ClassVar[str]  # "speed" or "current", the section of the TOML and of error messages
    _tables: ClassVar[tuple[str, ...]] = ()  # the fields that are arrays
    _names: ClassVar[tuple[str, ...]] = ()  # the fields that are names (strings)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            field = f"{self._prefix}.{f.name}"
            value = getattr(self, f.name)
            if f.name in self._tables:
                value = _as_floats(field, value)
                check_knots(field, len(value))
            elif f.name in self._names:
                if not isinstance(value, str):
                    raise _invalid(field, value, "a name (a string)")
            else:
                value = _as_float(field, value)
            object.__setattr__(self, f.name, value)
        self._validate()

    def _validate(self) -> None:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """The dict the core and the TOML take (tables as lists)."""
        out: dict[str, Any] = {"kind": self.kind}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            out[f.name] = list(value) if f.name in self._tables else value
        return out

    def replace(self, **changes: Any) -> Any:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


class SpeedSchedule(_Schedule):
    """The rotor speed ω(t) in rad/s. Subclasses: ConstantSpeed, CosineRamp, TabulatedSpeed."""

    _prefix = "speed"

    def _validate(self) -> None:
        _core.validate_speed(self.to_dict())


class CurrentSchedule(_Schedule):
    """The coil current I(t) in A: ConstantCurrent, LinearCurrentRamp, TabulatedCurrent,
    PchipCurrent, SpeedTableCurrent (I(ω)), FeedbackCurrent (a sampled controller)."""

    _prefix = "current"

    def _validate(self) -> None:
        _core.validate_current(self.to_dict())


@dataclass(frozen=True)
class ConstantSpeed(SpeedSchedule):
    """ω(t) = speed_rad_s."""

    kind: ClassVar[str] = "constant"
    speed_rad_s: float


@dataclass(frozen=True)
class CosineRamp(SpeedSchedule):
    """The article's 1 − cos acceleration (docs/theory/schedules.md §1), or its mirror when
    to_rad_s < from_rad_s.

    ω = ω_1 until t_0, then ω_1 + (ω_2 − ω_1)(1 − cos(π (t − t_0)/t_a))/2 for t_a, then ω_2.
    """

    kind: ClassVar[str] = "cosine_ramp"
    #: ω_1, the speed before the ramp.
    from_rad_s: float
    #: ω_2, the speed after the ramp.
    to_rad_s: float
    #: t_0, when the ramp starts.
    start_s: float
    #: t_a, how long it lasts.
    duration_s: float

    @classmethod
    def article_run_up(cls) -> CosineRamp:
        """150 → 250 rad/s from 10.2 s over 1.0 s (docs/theory/schedules.md §1)."""
        return cls(
            _ARTICLE_SLOW_RAD_S,
            _ARTICLE_FAST_RAD_S,
            _ARTICLE_START_S,
            _ARTICLE_DURATION_S,
        )

    @classmethod
    def article_run_down(cls) -> CosineRamp:
        """The mirror deceleration 250 → 150 rad/s, same t_0 and t_a
        (docs/theory/schedules.md §2)."""
        return cls.article_run_up().mirrored()

    def mirrored(self) -> CosineRamp:
        """The same curve run the other way (a run-up becomes a run-down and back)."""
        return dataclasses.replace(self, from_rad_s=self.to_rad_s, to_rad_s=self.from_rad_s)

    @property
    def is_run_down(self) -> bool:
        return self.to_rad_s < self.from_rad_s


@dataclass(frozen=True)
class TabulatedSpeed(SpeedSchedule):
    """A piecewise-linear speed through (time_s[i], speed_rad_s[i]); times strictly increasing.

    Before the first and after the last time the speed is held constant.
    """

    kind: ClassVar[str] = "table"
    _tables = ("time_s", "speed_rad_s")
    time_s: Sequence[float]
    speed_rad_s: Sequence[float]


@dataclass(frozen=True)
class ConstantCurrent(CurrentSchedule):
    """I(t) = current_a."""

    kind: ClassVar[str] = "constant"
    current_a: float


@dataclass(frozen=True)
class LinearCurrentRamp(CurrentSchedule):
    """I = from_a until start_s, linear to to_a over duration_s, then to_a
    (docs/theory/schedules.md §3).

    duration_s = 0 is a sudden switch at start_s.
    """

    kind: ClassVar[str] = "linear_ramp"
    from_a: float
    to_a: float
    #: T, when the ramp starts.
    start_s: float
    #: ΔT, how long it lasts.
    duration_s: float

    @classmethod
    def drop(cls, start_s: float, duration_s: float, from_a: float = 1.0) -> LinearCurrentRamp:
        """The article's control of a run-up: from ``from_a`` down to 0 A, from T over ΔT."""
        return cls(from_a=from_a, to_a=0.0, start_s=start_s, duration_s=duration_s)

    @classmethod
    def rise(cls, start_s: float, duration_s: float, to_a: float = 1.0) -> LinearCurrentRamp:
        """The mirror control for a run-down: from 0 A up to ``to_a``, starting at T over ΔT."""
        return cls(from_a=0.0, to_a=to_a, start_s=start_s, duration_s=duration_s)


@dataclass(frozen=True)
class TabulatedCurrent(CurrentSchedule):
    """A piecewise-linear current through (time_s[i], current_a[i]); times strictly increasing."""

    kind: ClassVar[str] = "table"
    _tables = ("time_s", "current_a")
    time_s: Sequence[float]
    current_a: Sequence[float]


@dataclass(frozen=True)
class PchipCurrent(CurrentSchedule):
    """A smooth monotone current through (time_s[i], current_a[i]): the piecewise-cubic
    Hermite interpolant of SciPy's ``PchipInterpolator`` (no overshoot between knots, so it
    stays within 0 ≤ I ≤ max of the knots), constant outside (docs/theory/schedules.md §4)."""

    kind: ClassVar[str] = "pchip"
    _tables = ("time_s", "current_a")
    time_s: Sequence[float]
    current_a: Sequence[float]


@dataclass(frozen=True)
class SpeedTableCurrent(CurrentSchedule):
    """The current as a function of the measured speed, I(ω): piecewise linear through
    (speed_rad_s[i], current_a[i]), constant outside; speeds strictly increasing
    (docs/theory/schedules.md §5). A controller that measures speed runs it with no clock and
    no knowledge of when the acceleration began."""

    kind: ClassVar[str] = "speed_table"
    _tables = ("speed_rad_s", "current_a")
    speed_rad_s: Sequence[float]
    current_a: Sequence[float]


@dataclass(frozen=True)
class FeedbackCurrent(CurrentSchedule):
    """A sampled controller on the measured vibration (docs/theory/schedules.md §6).

    Every ``sample_period_s`` (at k · T_s) it reads the radial displacement of the disc (or
    of the journal, ``measured="journal"``). It starts at ``high_a``; a sample at or above
    ``switch_down_above_m`` commands ``low_a``, a later one at or below ``switch_up_below_m``
    (less than the first: the hysteresis band; 0 never) commands ``high_a`` again; with
    ``peak_hold_revolutions`` > 0 it compares the peak of its samples over that many revolutions
    instead of each sample. Each change of command is a ramp taking ``ramp_s`` for the full
    step between the levels (0: a switch).
    """

    kind: ClassVar[str] = "feedback"
    _names = ("measured",)
    switch_down_above_m: float
    switch_up_below_m: float = 0.0
    high_a: float = 1.0
    low_a: float = 0.0
    ramp_s: float = 0.0
    sample_period_s: float = 1e-3
    measured: str = "disc"
    #: The amplitude compared: the peak of the samples over this many revolutions (0: each
    #: sample alone). The disc's radius swings within a revolution around its static sag, so
    #: a law on the instantaneous sample chatters; a one-revolution hold is what a vibration
    #: monitor shows.
    peak_hold_revolutions: float = 0.0


_SPEEDS: dict[str, type[SpeedSchedule]] = {
    k.kind: k for k in (ConstantSpeed, CosineRamp, TabulatedSpeed)
}
_CURRENTS: dict[str, type[CurrentSchedule]] = {
    k.kind: k
    for k in (
        ConstantCurrent,
        LinearCurrentRamp,
        TabulatedCurrent,
        PchipCurrent,
        SpeedTableCurrent,
        FeedbackCurrent,
    )
}


def speed_from_dict(data: Mapping[str, Any]) -> SpeedSchedule:
    """A speed schedule from its dict (``{"kind": "cosine_ramp", ...}``); unknown keys fail."""
    return _from_dict("speed", _SPEEDS, data)  # type: ignore[return-value]


def current_from_dict(data: Mapping[str, Any]) -> CurrentSchedule:
    """A current schedule from its dict (``{"kind": "linear_ramp", ...}``); unknown keys fail."""
    return _from_dict("current", _CURRENTS, data)  # type: ignore[return-value]


def _from_dict(prefix: str, kinds: Mapping[str, type[_Schedule]], data: Mapping[str, Any]) -> Any:
    allowed_kinds = "one of " + ", ".join(f'"{k}"' for k in kinds)
    if "kind" not in data:
        raise InvalidInputError(f"missing {prefix}.kind (allowed: {allowed_kinds})")
    kind = data["kind"]
    if not isinstance(kind, str) or kind not in kinds:
        raise _invalid(f"{prefix}.kind", kind, allowed_kinds)
    cls = kinds[kind]
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    fields = {k: v for k, v in data.items() if k != "kind"}
    for key in fields:
        if key not in names:
            allowed = ", ".join(["kind", *names])
            raise InvalidInputError(
                f'unknown key {prefix}.{key} for kind "{kind}" (allowed: {allowed})'
            )
    required = [
        f.name
        for f in dataclasses.fields(cls)  # type: ignore[arg-type]
        if f.default is dataclasses.MISSING
    ]
    missing = [n for n in required if n not in fields]
    if missing:
        raise InvalidInputError(
            f'missing {prefix}.{missing[0]} (required for kind "{kind}": {", ".join(required)})'
        )
    return cls(**fields)
