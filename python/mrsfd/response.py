"""The nonlinear frequency response: the settled synchronous orbit against constant speed for
a list of constant currents, swept up and down (docs/theory/frequency-response.md).

>>> import numpy as np, mrsfd
>>> fr = mrsfd.frequency_response(currents=(0.0, 1.0), speeds=np.linspace(150, 250, 11))
>>> [(c.current_a, c.direction) for c in fr.curves][:2]
[(0.0, 'up'), (0.0, 'down')]
>>> round(fr.crossing_speed_rad_s)  # where 0 A and 1 A cross, rad/s
201
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mrsfd import _core
from mrsfd.errors import Interrupted, InvalidInputError, _as_floats, _as_int, _invalid, _of_type
from mrsfd.linear import CriticalSpeeds, critical_speeds
from mrsfd.model import Model
from mrsfd.simulation import SimulationOptions

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes

__all__ = [
    "DEFAULT_CURRENTS_A",
    "MAX_CURRENTS",
    "MAX_SPEEDS",
    "FoldTrace",
    "FrequencyResponse",
    "ResponseCurve",
    "frequency_response",
]

#: The currents of the default response, A.
DEFAULT_CURRENTS_A: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)

#: The most speeds a response takes. Each speed is a settled orbit per current and direction,
#: about 17 ms of CPU per speed and current (up and down) on the article's rotor: 100 000
#: speeds of the five default currents are over two hours; 10⁹ was a MemoryError (issue 18).
MAX_SPEEDS = 100_000
#: The most currents a response takes: each is a curve of settled orbits at every speed (a
#: thousand curves is more than a figure or a schedule design reads; range(10⁹) was hours).
MAX_CURRENTS = 1_000


def default_speeds(n: int = 101) -> np.ndarray:
    """The article's speed range, 150 to 250 rad/s, in ``n`` equal steps."""
    return np.linspace(150.0, 250.0, n)


def _measures(raw: dict[str, Any]) -> dict[str, np.ndarray]:
    """The per-orbit arrays of the core's dict for one sweep or fold trace, in μm."""
    um = 1e6
    return {
        "speeds_rad_s": np.asarray(raw["speeds_rad_s"], dtype=float),
        "max_radial_displacement_um": np.asarray(raw["max_radial_displacement_m"]) * um,
        "orbit_half_amplitude_um": np.asarray(raw["orbit_half_amplitude_m"]) * um,
        "max_journal_eccentricity_um": np.asarray(raw["max_journal_eccentricity_m"]) * um,
        "min_film_thickness_um": np.asarray(raw["min_film_thickness_m"]) * um,
        "stable": np.asarray(raw["stable"], dtype=bool),
        "spectral_radius": np.asarray(raw["spectral_radius"], dtype=float),
    }


@dataclass(frozen=True)
class FoldTrace:
    """A sweep's curve traced through its folds by pseudo-arclength continuation, from the
    two orbits before its first jump: the unstable middle branch between the two turning
    points included (docs/theory/frequency-response.md §3). Arrays in trace order."""

    speeds_rad_s: np.ndarray
    max_radial_displacement_um: np.ndarray
    orbit_half_amplitude_um: np.ndarray
    max_journal_eccentricity_um: np.ndarray
    min_film_thickness_um: np.ndarray
    stable: np.ndarray
    spectral_radius: np.ndarray

    @classmethod
    def _from_core(cls, raw: dict[str, Any]) -> FoldTrace:
        return cls(**_measures(raw))

    def turning_speeds_rad_s(self) -> list[float]:
        """The speeds where the trace turns back: the folds."""
        w = self.speeds_rad_s
        d = np.diff(w)
        return [float(w[k]) for k in range(1, len(w) - 1) if d[k - 1] * d[k] < 0]

    def to_dict(self) -> dict[str, Any]:
        return {
            "speeds_rad_s": self.speeds_rad_s.tolist(),
            "max_radial_displacement_um": self.max_radial_displacement_um.tolist(),
            "orbit_half_amplitude_um": self.orbit_half_amplitude_um.tolist(),
            "max_journal_eccentricity_um": self.max_journal_eccentricity_um.tolist(),
            "min_film_thickness_um": self.min_film_thickness_um.tolist(),
            "stable": self.stable.tolist(),
            "spectral_radius": self.spectral_radius.tolist(),
            "turning_speeds_rad_s": self.turning_speeds_rad_s(),
        }


@dataclass(frozen=True)
class ResponseCurve:
    """One branch: a constant current swept in one direction. Arrays are in sweep order
    (increasing speed for ``"up"``, decreasing for ``"down"``)."""

    current_a: float
    #: ``"up"`` or ``"down"``.
    direction: str
    speeds_rad_s: np.ndarray
    #: Maximum |r| of the disc over the orbit, static sag included (as R is defined), μm.
    max_radial_displacement_um: np.ndarray
    #: Largest distance of the disc from its orbit's centre, μm.
    orbit_half_amplitude_um: np.ndarray
    max_journal_eccentricity_um: np.ndarray
    #: c − max |r_D| over the orbit, μm.
    min_film_thickness_um: np.ndarray
    #: All Floquet multipliers inside the unit circle.
    stable: np.ndarray
    #: Largest |Floquet multiplier|.
    spectral_radius: np.ndarray
    #: Reached by the flow from the previous orbit (a jump), not by continuation.
    jumped: np.ndarray
    #: Eigenvalues of the monodromy matrix at each point.
    floquet_multipliers: list[np.ndarray] = field(repr=False)
    #: Speeds with no settled synchronous orbit, and why: (speed, message).
    gaps: list[tuple[float, str]] = field(default_factory=list)
    #: Why the branch ended early (the journal reached the ring), or None.
    stop_reason: str | None = None
    stop_speed_rad_s: float | None = None
    #: Where the sweep jumped: the curve through its folds (None without a jump).
    fold: FoldTrace | None = None
    #: Why the fold trace ended early, if it did.
    fold_stop: str | None = None

    @classmethod
    def _from_core(cls, raw: dict[str, Any]) -> ResponseCurve:
        return cls(
            current_a=float(raw["current_a"]),
            direction=str(raw["direction"]),
            **_measures(raw),
            jumped=np.asarray(raw["jumped"], dtype=bool),
            floquet_multipliers=[
                np.array([complex(re, im) for re, im in point])
                for point in raw["floquet_multipliers"]
            ],
            gaps=[(float(w), str(m)) for w, m in raw["gaps"]],
            stop_reason=raw["stop_reason"],
            stop_speed_rad_s=raw["stop_speed_rad_s"],
            fold=FoldTrace._from_core(raw["fold"]) if len(raw["fold"]["speeds_rad_s"]) else None,
            fold_stop=raw["fold_stop"],
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the keys of ``mrsfd frequency-response --json``."""
        return {
            "current_a": self.current_a,
            "direction": self.direction,
            "speeds_rad_s": self.speeds_rad_s.tolist(),
            "max_radial_displacement_um": self.max_radial_displacement_um.tolist(),
            "orbit_half_amplitude_um": self.orbit_half_amplitude_um.tolist(),
            "max_journal_eccentricity_um": self.max_journal_eccentricity_um.tolist(),
            "min_film_thickness_um": self.min_film_thickness_um.tolist(),
            "stable": self.stable.tolist(),
            "spectral_radius": self.spectral_radius.tolist(),
            "jumped": self.jumped.tolist(),
            "gaps": [{"speed_rad_s": w, "message": m} for w, m in self.gaps],
            "stop_reason": self.stop_reason,
            "stop_speed_rad_s": self.stop_speed_rad_s,
            "fold": None if self.fold is None else self.fold.to_dict(),
            "fold_stop": self.fold_stop,
        }


@dataclass(frozen=True)
class FrequencyResponse:
    """Both sweeps for every current, their lower envelope and the crossing speed."""

    curves: list[ResponseCurve]
    #: The lower envelope over the currents (stable orbits of either sweep) at each speed:
    #: ``speeds_rad_s``, ``max_radial_displacement_um`` and ``current_a``, the current that
    #: attains it (the quasi-static best current I*(ω): the smallest current within 0.1 % of
    #: the least R, ``near_best_currents_a`` lists them all); None where no orbit was found.
    envelope: dict[str, list[Any]]
    #: Where the up-sweep curves of the first two currents cross between the two critical
    #: speeds (None: they do not, or fewer than two currents).
    crossing_speed_rad_s: float | None
    critical_speeds: CriticalSpeeds
    currents_a: tuple[float, ...]
    wall_time_s: float

    def curve(self, current_a: float, direction: str = "up") -> ResponseCurve:
        """The branch of one current and direction."""
        for c in self.curves:
            if c.current_a == current_a and c.direction == direction:
                return c
        raise KeyError(f"no curve for {current_a} A, {direction!r}")

    def crossing_of(self, first_a: float, second_a: float) -> float | None:
        """Where the up sweeps of two currents cross between the critical speeds (None: they
        do not); ``crossing_speed_rad_s`` is this for the first two currents."""
        for i in (first_a, second_a):
            if i not in self.currents_a:
                raise KeyError(f"no curve for {i} A (currents: {list(self.currents_a)})")
        return crossing_speed(self.curves, (first_a, second_a), self.critical_speeds)

    @property
    def low_high_crossing_rad_s(self) -> float | None:
        """Where the lowest and the highest current cross: the article's low and high
        damping, whose crossing is where the damping should change."""
        lo, hi = min(self.currents_a), max(self.currents_a)
        return None if lo == hi else self.crossing_of(lo, hi)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``curves``, ``envelope``, ``crossing_speed_rad_s`` and the context."""
        lo, hi = min(self.currents_a), max(self.currents_a)
        return {
            "curves": [c.to_dict() for c in self.curves],
            "envelope": self.envelope,
            "crossing_speed_rad_s": self.crossing_speed_rad_s,
            "low_high_crossing": {
                "currents_a": [lo, hi],
                "speed_rad_s": self.low_high_crossing_rad_s,
            },
            "critical_speeds_rad_s": self.critical_speeds.to_dict(),
            "currents_a": list(self.currents_a),
            "wall_time_s": self.wall_time_s,
        }

    def to_dataframe(self) -> pd.DataFrame:
        """One row per orbit: current, direction, speed and the measures (μm), stability."""
        import pandas as pd

        columns = (
            "max_radial_displacement_um",
            "orbit_half_amplitude_um",
            "max_journal_eccentricity_um",
            "min_film_thickness_um",
            "spectral_radius",
            "stable",
            "jumped",
        )
        frames = [
            pd.DataFrame(
                {
                    "current_a": c.current_a,
                    "direction": c.direction,
                    "speed_rad_s": c.speeds_rad_s,
                    **{name: getattr(c, name) for name in columns},
                }
            )
            for c in self.curves
        ]
        return pd.concat(frames, ignore_index=True)

    def plot(self, ax: Axes | None = None, *, mark_speed_rad_s: float | None = None) -> Axes:
        """R of the settled orbit against speed: up sweeps solid, down sweeps dashed, unstable
        orbits as open circles, the envelope dotted, the crossing and critical speeds marked;
        ``mark_speed_rad_s`` adds one more marked speed (e.g. where a drop starts)."""
        from mrsfd.plotting import frequency_response_axes

        return frequency_response_axes(self, ax, mark_speed_rad_s=mark_speed_rad_s)


def frequency_response(
    model: Model | None = None,
    currents: Sequence[float] = DEFAULT_CURRENTS_A,
    speeds: Sequence[float] | np.ndarray | None = None,
    *,
    rtol: float | None = None,
    atol: float | None = None,
    arc_points: int | None = None,
    edge_points: int | None = None,
    transient_periods: int | None = None,
    cancel: _core.CancelToken | None = None,
) -> FrequencyResponse:
    """The settled synchronous response at constant speeds for each constant current
    (docs/theory/frequency-response.md).

    Each current is swept up and down, taking the previous orbit as the next Newton guess;
    where that finds no stable orbit the flow from the previous one settles on the orbit a
    slow sweep would reach (a jump), so coexisting branches show as differing sweeps.

    Parameters
    ----------
    model
        The rotor and dampers; None is the article's.
    currents
        The constant currents, A (default 0, 0.25, 0.5, 0.75, 1). The first two define
        ``crossing_speed_rad_s``.
    speeds
        Increasing speeds, rad/s; None is 150 to 250 rad/s in 1 rad/s steps.
    rtol, atol, arc_points, edge_points
        Integrator tolerances and film quadrature; None is the core's default.
    transient_periods
        Periods of the flow tried where continuation finds no stable orbit (default 200).
    cancel
        A ``mrsfd._core.CancelToken`` another thread may raise to stop the sweep.

    Raises
    ------
    InvalidInputError
        A current or speed outside its range, or speeds not increasing (the message names
        the entry).
    Interrupted
        Ctrl-C or the token; ``partial`` is a ``FrequencyResponse`` of the orbits finished
        (its envelope over the speeds they reached).
    """
    model = Model() if model is None else model
    _of_type("model", model, Model)
    _check_count("speeds", speeds, MAX_SPEEDS)
    _check_count("currents", currents, MAX_CURRENTS)
    # Types and shapes here, by the argument's name; each entry's range is the core's to check
    # (its messages name the entry: currents_a[i], speeds_rad_s[i]).
    currents_a = _sequence("currents", currents, "a sequence of constant currents in A")
    grid = (
        default_speeds()
        if speeds is None
        else np.asarray(_sequence("speeds", speeds, "a sequence of increasing speeds in rad/s"))
    )
    if transient_periods is not None:
        periods = transient_periods
        try:
            transient_periods = _as_int("transient_periods", periods)
        except InvalidInputError:
            transient_periods = -1
        if transient_periods < 0:
            raise _invalid("transient_periods", periods, "an integer ≥ 0, or None")
    if cancel is not None and not isinstance(cancel, _core.CancelToken):
        raise _invalid("cancel", cancel, "a mrsfd._core.CancelToken, or None")
    options = SimulationOptions(
        rtol=rtol, atol=atol, arc_points=arc_points, edge_points=edge_points
    )
    critical = critical_speeds(model)
    started = time.perf_counter()
    try:
        raw = _core.frequency_response(
            model.to_dict(),
            list(currents_a),
            grid.tolist(),
            options.to_dict(),
            transient_periods,
            cancel,
        )
    except Interrupted as e:
        if getattr(e, "partial", None) is not None:
            # The envelope of the speeds reached: of all N it was N entries, nearly all empty,
            # to build after Ctrl-C (a second for a million speeds).
            reached = np.concatenate(
                [np.asarray(r["speeds_rad_s"], dtype=float) for r in e.partial]
            )
            e.partial = _assemble(
                e.partial, currents_a, grid[np.isin(grid, reached)], critical, started
            )
        raise
    return _assemble(raw, currents_a, grid, critical, started)


def _check_count(argument: str, values: object, limit: int) -> None:
    """More than ``limit`` speeds or currents refused by name, before any conversion or work."""
    size = getattr(values, "size", None)  # an array's entries, whatever its shape
    try:
        count = int(size) if isinstance(size, (int, np.integer)) else len(values)  # type: ignore[arg-type]
    except TypeError:  # no length: the conversion names what it takes
        return
    if count > limit:
        raise InvalidInputError(
            f"invalid {argument}: {count} {argument} (allowed: at most {limit}; each speed is "
            "a settled orbit per current and direction)"
        )


def _sequence(argument: str, values: object, allowed: str) -> tuple[float, ...]:
    """A one-dimensional sequence of numbers, or an InvalidInputError naming ``argument`` and
    what it takes (``currents="abc"`` was a bare ValueError naming neither)."""
    try:
        return _as_floats(argument, values)
    except InvalidInputError:
        raise _invalid(argument, values, allowed) from None


def _assemble(
    raw: list[dict[str, Any]],
    currents_a: tuple[float, ...],
    grid: np.ndarray,
    critical: CriticalSpeeds,
    started: float,
) -> FrequencyResponse:
    curves = [ResponseCurve._from_core(r) for r in raw]
    return FrequencyResponse(
        curves=curves,
        envelope=lower_envelope(curves, grid),
        crossing_speed_rad_s=crossing_speed(curves, currents_a, critical),
        critical_speeds=critical,
        currents_a=currents_a,
        wall_time_s=time.perf_counter() - started,
    )


#: Currents whose R is within this fraction of the least are equally good at a speed: at
#: the article's unbalance 0.5–1 A give the same orbits to 0.1 % below ~185 rad/s (the core
#: fills the gap whatever the current), and a strict minimum would pick among them by noise.
ENVELOPE_TIE = 1e-3


def lower_envelope(curves: Sequence[ResponseCurve], speeds: np.ndarray) -> dict[str, list[Any]]:
    """At each speed the least R over the stable orbits of all curves; the currents within
    ``ENVELOPE_TIE`` of it (``near_best_currents_a``) and the smallest of them
    (``current_a``: I*(ω), the least coil power that does as well)."""
    # Only the speeds that have a stable orbit take work: a search of every curve at each
    # speed cost 30 μs a speed, 3 s after Ctrl-C of a 100 000-speed response.
    grid = np.asarray(speeds, dtype=float)
    n = len(grid)
    best_r: list[float | None] = [None] * n
    best_i: list[float | None] = [None] * n
    near: list[list[float]] = [[] for _ in range(n)]
    at: dict[float, list[tuple[float, float]]] = {}
    for c in curves:
        for w, r, stable in zip(
            c.speeds_rad_s.tolist(), c.max_radial_displacement_um.tolist(), c.stable, strict=True
        ):
            if stable:
                at.setdefault(w, []).append((float(r), c.current_a))
    order = np.argsort(grid, kind="stable")
    ordered = grid[order]
    for w, candidates in at.items():
        lo, hi = np.searchsorted(ordered, w, "left"), np.searchsorted(ordered, w, "right")
        if lo == hi:
            continue
        least = min(r for r, _ in candidates)
        tied = sorted({i for r, i in candidates if r <= least * (1.0 + ENVELOPE_TIE)})
        for k in order[lo:hi].tolist():
            best_r[k], best_i[k], near[k] = least, tied[0], list(tied)
    return {
        "speeds_rad_s": grid.tolist(),
        "max_radial_displacement_um": best_r,
        "current_a": best_i,
        "near_best_currents_a": near,
    }


def crossing_speed(
    curves: Sequence[ResponseCurve], currents_a: Sequence[float], critical: CriticalSpeeds
) -> float | None:
    """Where the up sweeps of the first two currents cross between the critical speeds: the
    first sign change of their difference, interpolated linearly."""
    if len(currents_a) < 2:
        return None
    first, second = (
        next(c for c in curves if c.current_a == i and c.direction == "up") for i in currents_a[:2]
    )
    if min(len(first.speeds_rad_s), len(second.speeds_rad_s)) < 2:  # an interrupted sweep
        return None
    speeds = np.intersect1d(first.speeds_rad_s, second.speeds_rad_s)
    lo, hi = sorted((critical.free_rad_s, critical.locked_rad_s))
    speeds = speeds[(speeds >= lo) & (speeds <= hi)]

    def at(c: ResponseCurve, w: np.ndarray) -> np.ndarray:
        order = np.argsort(c.speeds_rad_s)
        return np.interp(w, c.speeds_rad_s[order], c.max_radial_displacement_um[order])

    diff = at(first, speeds) - at(second, speeds)
    for k in range(len(speeds) - 1):
        if diff[k] == 0.0:
            return float(speeds[k])
        if math.copysign(1.0, diff[k]) != math.copysign(1.0, diff[k + 1]):
            w0, w1 = speeds[k], speeds[k + 1]
            return float(w0 + (w1 - w0) * diff[k] / (diff[k] - diff[k + 1]))
    return None
