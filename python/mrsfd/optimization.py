"""The optimal current drop (T, ΔT) that minimizes the peak R (docs/theory/objective.md).

Three methods on the same objective R(T, ΔT) (one simulation per value):

- ``"evolution"``: the article's pattern search on a rectangle (docs/theory/objective.md §3), in
  the core;
- ``"nelder-mead"``: the Nelder–Mead simplex, in the core, inside the same bounds;
- ``"direct"``: SciPy's DIRECT (``scipy.optimize.direct``), a global method over the bounds,
  calling the core one point at a time (needs scipy).

>>> import mrsfd
>>> best = mrsfd.optimize(psi_deg=240.0)            # the article's start (10.7 s, 0.4 s)
>>> print(f"T = {best.T_s:.4f} s, dT = {best.dT_s:.4f} s, R = {best.R_um:.1f} μm")
T = 10.4875 s, dT = 0.6125 s, R = 395.1 μm
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.errors import (
    Interrupted,
    InvalidInputError,
    SolverError,
    _as_float,
    _as_int,
    _as_pair,
    _invalid,
    _of_type,
)
from mrsfd.model import Model
from mrsfd.schedules import CosineRamp, SpeedSchedule
from mrsfd.simulation import SimulationOptions

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["METHODS", "OptimizationResult", "optimize"]

#: The methods ``optimize`` knows.
METHODS = ("evolution", "nelder-mead", "direct")

_UM = 1e6


@dataclass(frozen=True, eq=False)
class OptimizationResult:
    """The optimum of one search, with its iterations and every evaluation (plain data)."""

    #: T, when the current ramp starts, at the optimum.
    T_s: float
    #: ΔT, how long the ramp lasts, at the optimum.
    dT_s: float
    #: R at the optimum (the peak radial displacement in the window), μm.
    R_um: float
    psi_deg: float
    method: str
    #: Objective evaluations (simulations) run; cached repeats are not counted.
    evaluations: int
    #: "converged", "budget", "cancelled" or "max_iterations".
    termination: str
    #: ± uncertainty of (T, ΔT): half the final edges (evolution), the simplex spread
    #: (Nelder–Mead), None when the method gives none (DIRECT).
    uncertainty_s: tuple[float, float] | None
    wall_time_s: float
    #: One row per point of each iteration (evolution: the article's Table 1 in long form).
    iterations: pd.DataFrame
    #: Every evaluation in order: T_s, dT_s, R_um (inf for a failed or out-of-bounds point), status.
    history: pd.DataFrame
    #: The search box ((T_lo, dT_lo), (T_hi, dT_hi)).
    bounds: tuple[tuple[float, float], tuple[float, float]]
    #: True for the run-down (T, ΔT then describe the current rise 0 → 1 A).
    run_down: bool = False
    #: The iteration records as the core gives them (R in m), for JSON.
    raw_iterations: tuple[dict[str, Any], ...] = ()

    def plot_path(self, ax: Axes | None = None) -> Axes:
        """The search path over (T, ΔT): evaluated points coloured by R, optimum marked."""
        from mrsfd.plotting import plot_path

        return plot_path(self, ax=ax)

    def to_json_dict(self) -> dict[str, Any]:
        """The CLI's JSON entry (R in μm; ``iterations`` empty without a hypercube record)."""
        iterations = []
        if self.method == "evolution":
            for it in self.raw_iterations:
                iterations.append(
                    {
                        "centre": _point_um(it["centre"]),
                        "corners": [_point_um(c) for c in it["corners"]],
                        "edge_s": list(it["edge_s"]),
                        "step": it["step"],
                    }
                )
        return {
            "psi_deg": self.psi_deg,
            "method": self.method,
            "run_down": self.run_down,
            "T_s": self.T_s,
            "dT_s": self.dT_s,
            "R_um": self.R_um,
            "evaluations": self.evaluations,
            "termination": self.termination,
            "uncertainty_s": None if self.uncertainty_s is None else list(self.uncertainty_s),
            "wall_time_s": self.wall_time_s,
            "iterations": iterations,
        }


def _point_um(p: Sequence[float]) -> list[float | None]:
    r = p[2] * _UM
    return [p[0], p[1], r if math.isfinite(r) else None]


def optimize(
    model: Model | None = None,
    *,
    psi_deg: float = 240.0,
    method: str = "evolution",
    start: tuple[float, float] = (10.7, 0.4),
    edges: tuple[float, float] = (0.4, 0.4),
    accuracy: float = 0.025,
    run_down: bool = False,
    speed: SpeedSchedule | None = None,
    options: SimulationOptions | None = None,
    max_evaluations: int = 2000,
    bounds: tuple[tuple[float, float], tuple[float, float]] | None = None,
    maxfun: int = 60,
    cancel: _core.CancelToken | None = None,
) -> OptimizationResult:
    """The (T, ΔT) of the linear current ramp that minimizes R for one unbalance phase.

    Parameters
    ----------
    model
        None is the article's rotor.
    psi_deg
        ψ, the unbalance phase.
    method
        ``"evolution"`` (the article's, docs/theory/objective.md §3), ``"nelder-mead"`` or
        ``"direct"`` (SciPy).
    start, edges, accuracy
        Initial estimate, edge lengths and required accuracy (evolution; Nelder–Mead uses
        ``start`` and ``edges`` for its first simplex, ``accuracy`` as its tolerance).
    run_down
        Optimize the current rise 0 → 1 A during the run-down instead of the drop during the
        run-up; ``speed`` None is then ``CosineRamp.article_run_down()``.
    speed
        The speed schedule; None is the article's run-up (or run-down).
    options
        Simulation options (tolerances, quadrature); None is the core's defaults, no histories.
    max_evaluations
        The evaluation budget (evolution, Nelder–Mead).
    bounds
        ((T_lo, dT_lo), (T_hi, dT_hi)); None is T in [t0 − ta, t0 + ta], ΔT in [0, 2 ta].
    maxfun
        DIRECT's evaluation budget.
    cancel
        A ``mrsfd._core.CancelToken`` through which another thread can stop the search.

    Ctrl-C (or the token) stops the search within one integration step and raises
    :class:`mrsfd.Interrupted` whose ``partial`` is the result so far (``termination``
    "cancelled"; its optimum is NaN if no point had finished).
    """
    if method not in METHODS:
        raise InvalidInputError(
            f"method = {method!r} is not allowed (allowed: {', '.join(METHODS)})"
        )
    model = _of_type("model", Model() if model is None else model, Model)
    if speed is None:
        speed = CosineRamp.article_run_down() if run_down else CosineRamp.article_run_up()
    _of_type("speed", speed, SpeedSchedule)
    options = SimulationOptions(record=False) if options is None else options
    _of_type("options", options, SimulationOptions)
    if options.record:
        options = dataclasses.replace(options, record=False)
    if not isinstance(run_down, bool):
        raise _invalid("run_down", run_down, "true or false")
    ramp = (0.0, 1.0) if run_down else (1.0, 0.0)
    psi = _as_float("psi_deg", psi_deg)
    box = None if bounds is None else _box(bounds)
    if method == "direct":
        count = _as_int("maxfun", maxfun)
        if count < 1:
            raise _invalid("maxfun", count, "at least 1")
        return _direct(model, speed, ramp, psi, options, box, count, run_down, cancel)
    call = (
        model.to_dict(),
        speed.to_dict(),
        ramp,
        psi,
        method,
        _as_pair("start", start),
        _as_pair("edges", edges),
        _as_float("accuracy", accuracy),
        options.to_dict(),
        _count("max_evaluations", max_evaluations),
        box,
        cancel,
    )
    try:
        raw = _core.optimize(*call)
    except Interrupted as exc:
        if isinstance(getattr(exc, "partial", None), dict):
            exc.partial = _result(exc.partial, psi, method, run_down)
        raise
    return _result(raw, psi, method, run_down)


def _box(value: object) -> tuple[tuple[float, float], tuple[float, float]]:
    try:
        lower, upper = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise _invalid("bounds", value, "((T_lo, dT_lo), (T_hi, dT_hi))") from None
    return (_as_pair("bounds[0]", lower), _as_pair("bounds[1]", upper))


def _count(field: str, value: object) -> int:
    n = _as_int(field, value)
    if n < 1:
        raise _invalid(field, n, "at least 1")
    return n


def _result(raw: dict[str, Any], psi: float, method: str, run_down: bool) -> OptimizationResult:
    unc = raw["uncertainty_s"]
    return OptimizationResult(
        T_s=float(raw["T_s"]),
        dT_s=float(raw["dT_s"]),
        R_um=float(raw["R_m"]) * _UM,
        psi_deg=psi,
        method=method,
        evaluations=int(raw["evaluations"]),
        termination=str(raw["termination"]),
        uncertainty_s=None if unc is None else (float(unc[0]), float(unc[1])),
        wall_time_s=float(raw["wall_time_s"]),
        iterations=_iterations_frame(method, raw["iterations"]),
        history=_history_frame(raw["history"]),
        bounds=_box(raw["bounds"]),
        run_down=run_down,
        raw_iterations=tuple(raw["iterations"]),
    )


def _history_frame(history: Sequence[Sequence[Any]]) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "evaluation": np.arange(1, len(history) + 1),
            "T_s": [float(h[0]) for h in history],
            "dT_s": [float(h[1]) for h in history],
            "R_um": [float(h[2]) * _UM for h in history],
            "status": [str(h[3]) for h in history],
        }
    )


def _iterations_frame(method: str, iterations: Sequence[dict[str, Any]]) -> pd.DataFrame:
    rows: list[dict[str, Any]] = []
    if method == "evolution":
        for k, it in enumerate(iterations, start=1):
            points = [("centre", it["centre"])]
            points += [(f"corner {j}", c) for j, c in enumerate(it["corners"], start=1)]
            for name, p in points:
                rows.append(
                    {
                        "iteration": k,
                        "point": name,
                        "T_s": p[0],
                        "dT_s": p[1],
                        "R_um": p[2] * _UM,
                        "edge_T_s": it["edge_s"][0],
                        "edge_dT_s": it["edge_s"][1],
                        "step": it["step"],
                    }
                )
        columns = ["iteration", "point", "T_s", "dT_s", "R_um", "edge_T_s", "edge_dT_s", "step"]
    else:
        for k, it in enumerate(iterations, start=1):
            for j, p in enumerate(it.get("simplex", []), start=1):
                rows.append(
                    {
                        "iteration": k,
                        "point": f"vertex {j}",
                        "T_s": p[0],
                        "dT_s": p[1],
                        "R_um": p[2] * _UM,
                        "operation": it.get("operation", ""),
                    }
                )
        columns = ["iteration", "point", "T_s", "dT_s", "R_um", "operation"]
    return pd.DataFrame(rows, columns=columns)


def _default_bounds(speed: SpeedSchedule) -> tuple[tuple[float, float], tuple[float, float]]:
    if isinstance(speed, CosineRamp):
        t0, ta = speed.start_s, speed.duration_s
        return ((t0 - ta, 0.0), (t0 + ta, 2.0 * ta))
    raise InvalidInputError("method 'direct' needs bounds unless the speed is a cosine_ramp")


def _direct(
    model: Model,
    speed: SpeedSchedule,
    ramp: tuple[float, float],
    psi: float,
    options: SimulationOptions,
    bounds: tuple[tuple[float, float], tuple[float, float]] | None,
    maxfun: int,
    run_down: bool,
    cancel: _core.CancelToken | None,
) -> OptimizationResult:
    try:
        from scipy.optimize import Bounds, direct
    except ImportError as exc:
        raise ImportError(
            "method 'direct' needs SciPy: pip install scipy (or the 'test' extra)"
        ) from exc
    box = _default_bounds(speed) if bounds is None else bounds
    model_d, speed_d, opts = model.to_dict(), speed.to_dict(), options.to_dict()
    history: list[list[Any]] = []
    cache: dict[tuple[float, float], float] = {}

    def objective(x: np.ndarray) -> float:
        key = (float(x[0]), float(x[1]))
        if key in cache:
            return cache[key]
        raw = _core.evaluate_batch(
            model_d,
            speed_d,
            ramp,
            np.array([key[0]]),
            np.array([key[1]]),
            np.array([psi]),
            opts,
            False,
            cancel,
        )
        ok = int(raw["status"][0]) == 0
        r = float(raw["max_radial_displacement_m"][0]) if ok else math.inf
        status = "ok" if ok else str(raw["message"][0]) or "failed"
        history.append([key[0], key[1], r, status])
        cache[key] = r * _UM if math.isfinite(r) else 1e12
        return cache[key]

    started = time.perf_counter()
    try:
        found = direct(
            objective,
            Bounds([box[0][0], box[0][1]], [box[1][0], box[1][1]]),
            maxfun=int(maxfun),
            locally_biased=True,
        )
    except KeyboardInterrupt as exc:  # the core's Interrupted, or Ctrl-C between its calls
        error = exc if isinstance(exc, Interrupted) else Interrupted("interrupted")
        error.partial = _direct_result(
            history, "cancelled", time.perf_counter() - started, psi, box, run_down
        )
        raise error from None
    termination = "converged" if found.status in (3, 4, 5) else "budget"
    if not any(math.isfinite(h[2]) for h in history):
        raise SolverError(
            f"no point of the search could be evaluated ({len(history)} tried); the first: "
            f"T = {history[0][0]} s, dT = {history[0][1]} s, {history[0][3]}"
        )
    return _direct_result(history, termination, time.perf_counter() - started, psi, box, run_down)


def _direct_result(
    history: list[list[Any]],
    termination: str,
    wall: float,
    psi: float,
    box: tuple[tuple[float, float], tuple[float, float]],
    run_down: bool,
) -> OptimizationResult:
    finite = [h for h in history if math.isfinite(h[2])]
    best = min(finite, key=lambda h: h[2]) if finite else [math.nan, math.nan, math.nan]
    return OptimizationResult(
        T_s=float(best[0]),
        dT_s=float(best[1]),
        R_um=float(best[2]) * _UM,
        psi_deg=psi,
        method="direct",
        evaluations=len(history),
        termination=termination,
        uncertainty_s=None,
        wall_time_s=wall,
        iterations=_iterations_frame("direct", []),
        history=_history_frame(history),
        bounds=box,
        run_down=run_down,
    )
