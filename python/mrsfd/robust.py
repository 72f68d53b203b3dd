"""The robust schedule: one current drop (T, ΔT) for every case (docs/theory/objective.md §9).

The unbalance phase ψ is unknown in practice, and the acceleration time t_a may vary, so the
robust schedule minimizes the worst case over a set of cases c (each a ψ, and a t_a if given),

    W(T, ΔT) = max_c R_c(T, ΔT),

and reports, for each case, R of the robust schedule there against that case's own optimum.

The core's optimizers (``_core.optimize``) minimize one phase's R and take no Python objective,
so the searches on W run here, every value from the core:

- ``"evolution"``: the core's evolution method (docs/theory/objective.md §3,
  ``_core.evolution_minimize``) on W, one ``evaluate_batch`` call per iteration for its new
  points and every case (per t_a: the speed is one per call);
- ``"nelder-mead"``: ``scipy.optimize.minimize(method="Nelder-Mead")`` with the core's first
  simplex (the start, and the start plus each edge along its axis), ``xatol = accuracy`` and no
  value tolerance (docs/theory/objective.md §5); a point outside the box is +∞ without a run, as
  in the core (SciPy's ``bounds`` would clip it instead);
- ``"direct"``: ``scipy.optimize.direct`` (locally biased) over the box, as ``mrsfd.optimize``.

W is a max of smooth functions, kinked where two cases tie: the evolution method and DIRECT
only compare values, Nelder–Mead may stall on a kink.

Each case's own optimum is searched (``mrsfd.optimize``, in the core) from several starts, so
that a local optimum is not reported as the optimum: the evolution method from ``start``, from
the box centre and the centres of its quadrants and from the robust schedule, Nelder–Mead from
``start`` and DIRECT over the box; the best is reported with the search that found it. Every
own optimum found is a candidate robust schedule: if one has a smaller W, the robust search
starts again from it (docs/theory/objective.md §9).

>>> import mrsfd
>>> robust = mrsfd.optimize_robust(psi_deg=(240.0, 300.0), check_own_optima=False)
>>> print(f"T = {robust.T_s:.4f} s, dT = {robust.dT_s:.4f} s, W = {robust.worst_case_R_um:.1f} μm")
T = 10.4688 s, dT = 0.6313 s, W = 396.2 μm
>>> robust.cases[["psi_deg", "R_um", "own_optimum_R_um"]].round(1).to_numpy().tolist()
[[240.0, 396.2, 395.1], [300.0, 395.7, 394.7]]
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.batch import evaluate_batch
from mrsfd.errors import (
    Interrupted,
    InvalidInputError,
    SolverError,
    _as_float,
    _as_floats,
    _as_pair,
    _invalid,
    _of_type,
)
from mrsfd.model import Model
from mrsfd.optimization import METHODS, _box, _count, optimize
from mrsfd.phase import ARTICLE_PHASES_DEG
from mrsfd.schedules import CosineRamp, SpeedSchedule
from mrsfd.simulation import SimulationOptions

__all__ = ["ROBUST_NAMES", "RobustEvent", "RobustResult", "optimize_robust", "parse_robust_spec"]

#: The names a ``--robust NAME=VALUES`` spec may sweep, and the argument each one sets.
ROBUST_NAMES = {"psi": "psi_deg", "t_a": "t_a_s", "speed.duration_s": "t_a_s"}

# Rounds of "own optima from the robust schedule, then restart from a better candidate" before
# giving up on a consistent report (one round has always sufficed; see §9 of the page).
_MAX_ROUNDS = 4

# The value DIRECT sees for a failed point (it needs a finite number), as in mrsfd.optimize.
_FAILED_UM = 1e12

Box = tuple[tuple[float, float], tuple[float, float]]


def parse_robust_spec(text: str) -> tuple[str, tuple[float, ...]]:
    """``NAME=VALUES`` of the CLI's ``--robust``: VALUES a comma list (``0,60,120``) or
    ``START:STOP:N`` (N equally spaced values, both ends included). Returns the argument name
    (``psi_deg`` or ``t_a_s``) and the values; an InvalidInputError names what is wrong."""
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep:
        raise InvalidInputError(f"{text!r} is not NAME=VALUES (e.g. psi=0,60,120 or t_a=0.8:1.2:3)")
    if name not in ROBUST_NAMES:
        raise InvalidInputError(
            f"unknown name {name!r} in {text!r} (allowed: {', '.join(ROBUST_NAMES)})"
        )
    values = values.strip()
    if ":" in values:
        parts = values.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise InvalidInputError(
                f"bad range {values!r} in {text!r} (allowed: START:STOP:N, N an integer)"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or n < 1 or (n == 1 and lo != hi):
            raise InvalidInputError(
                f"bad range {values!r} in {text!r} (allowed: finite START and STOP, N >= 1; "
                "N = 1 needs START = STOP)"
            )
        if n > 1 and not lo < hi:
            raise InvalidInputError(f"bad range {values!r} in {text!r} (allowed: START < STOP)")
        numbers = tuple(float(v) for v in np.linspace(lo, hi, n))
    else:
        parts = [p.strip() for p in values.split(",") if p.strip()]
        if not parts:
            raise InvalidInputError(f"empty list in {text!r}: give at least one value")
        try:
            numbers = tuple(float(p) for p in parts)
        except ValueError:
            raise InvalidInputError(
                f"bad value in {text!r} (allowed: numbers, comma-separated, or START:STOP:N)"
            ) from None
        if not all(math.isfinite(v) for v in numbers):
            raise InvalidInputError(f"bad value in {text!r} (allowed: finite numbers)")
        if len(set(numbers)) != len(numbers):
            raise InvalidInputError(f"repeated value in {text!r} (allowed: distinct values)")
    return ROBUST_NAMES[name], numbers


@dataclass(frozen=True)
class RobustEvent:
    """Progress of ``optimize_robust``: a search finished. ``total`` may grow (restarts)."""

    #: "robust" (a search on the worst case) or "own" (one case's own optimum).
    kind: str
    #: What finished, e.g. "psi = 240 deg: evolution from box centre".
    label: str
    done: int
    total: int


@dataclass(frozen=True, eq=False)
class RobustResult:
    """The robust schedule, each case's R there and each case's own optimum (plain data)."""

    #: T and ΔT of the robust schedule.
    T_s: float
    dT_s: float
    #: W = the largest R over the cases at (T, ΔT), μm.
    worst_case_R_um: float
    #: The method asked for, and the search that gave the schedule (the first search, or a
    #: restart from a candidate, see ``searches``).
    method: str
    found_by: str
    #: "converged", "budget", "max_iterations" (of that search) or "cancelled".
    termination: str
    #: ± of (T, ΔT) from that search (None for DIRECT).
    uncertainty_s: tuple[float, float] | None
    #: Worst-case values computed by the robust searches (each one R per case), and the runs
    #: (simulations) behind every worst-case value, the candidates' too; a point shared by two
    #: searches runs once.
    evaluations: int
    runs: int
    wall_time_s: float
    bounds: Box
    #: One row per case: its parameters (``psi_deg``, ``t_a_s`` when swept), ``R_um`` of the
    #: robust schedule, ``own_optimum_R_um``, ``own_optimum_T_s``, ``own_optimum_dT_s``,
    #: ``own_optimum_method``, ``own_optimum_start``, ``worse_by_um``, ``worse_by_percent`` and
    #: ``worst`` (the case that sets W).
    cases: pd.DataFrame
    #: Every search on W: method, start, result, evaluations, termination, wall time.
    searches: pd.DataFrame
    #: Every search of a case's own optimum (the check from several starts).
    own_searches: pd.DataFrame
    #: W at every own optimum found (candidate robust schedules), with where it came from.
    candidates: pd.DataFrame
    #: Every worst-case evaluation of the robust searches: search, T_s, dT_s, worst_case_R_um,
    #: status (R per case in the ``R_um[...]`` columns).
    history: pd.DataFrame
    #: The t_a values, or None when t_a was not swept.
    t_a_s: tuple[float, ...] | None
    check_own_optima: bool
    #: The report is consistent: no case's R at the schedule is below its own optimum and no
    #: candidate has a smaller W (False only if ``_MAX_ROUNDS`` rounds did not settle it).
    settled: bool
    run_down: bool = False

    def to_json_dict(self) -> dict[str, Any]:
        """The CLI's ``--json`` object (R in μm; NaN and ∞ as null)."""
        return _plain(
            {
                "T_s": self.T_s,
                "dT_s": self.dT_s,
                "worst_case_R_um": self.worst_case_R_um,
                "cases": self.cases.to_dict(orient="records"),
                "method": self.method,
                "found_by": self.found_by,
                "termination": self.termination,
                "uncertainty_s": None if self.uncertainty_s is None else list(self.uncertainty_s),
                "evaluations": self.evaluations,
                "runs": self.runs,
                "own_evaluations": int(self.own_searches["evaluations"].sum())
                if len(self.own_searches)
                else 0,
                "wall_time_s": self.wall_time_s,
                "bounds": [list(self.bounds[0]), list(self.bounds[1])],
                "run_down": self.run_down,
                "check_own_optima": self.check_own_optima,
                "settled": self.settled,
                "searches": self.searches.to_dict(orient="records"),
                "own_searches": self.own_searches.to_dict(orient="records"),
                "candidates": self.candidates.to_dict(orient="records"),
            }
        )


def _plain(value: Any) -> Any:
    """JSON-ready: NumPy scalars to Python, NaN and ∞ to None."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def optimize_robust(
    model: Model | None = None,
    *,
    psi_deg: Sequence[float] = ARTICLE_PHASES_DEG,
    t_a_s: Sequence[float] | None = None,
    method: str = "evolution",
    start: tuple[float, float] = (10.7, 0.4),
    edges: tuple[float, float] = (0.4, 0.4),
    accuracy: float = 0.025,
    check_own_optima: bool = True,
    check_starts: Mapping[str, tuple[float, float]] | None = None,
    run_down: bool = False,
    speed: SpeedSchedule | None = None,
    options: SimulationOptions | None = None,
    max_evaluations: int = 2000,
    bounds: Box | None = None,
    maxfun: int = 60,
    max_workers: int = 2,
    on_event: Callable[[RobustEvent], None] | None = None,
    cancel: _core.CancelToken | None = None,
) -> RobustResult:
    """The (T, ΔT) of the linear current ramp that minimizes the worst case of R over the cases:
    every ψ of ``psi_deg`` and, if given, every acceleration time of ``t_a_s`` (the
    ``duration_s`` of the cosine speed ramp).

    Parameters
    ----------
    model
        None is the article's rotor.
    psi_deg
        The unbalance phases (default the article's six, 0°, 60°, …, 300°).
    t_a_s
        Acceleration times t_a; None keeps the speed's own. Needs a ``CosineRamp`` speed.
    method
        ``"evolution"`` (the article's rules, docs/theory/objective.md §3, re-implemented in
        Python because the core's optimizers take no Python objective), ``"nelder-mead"``
        (SciPy's, with the core's first simplex and box handling) or ``"direct"`` (SciPy).
    start, edges, accuracy
        As in ``mrsfd.optimize``: initial estimate (inside the box), edge lengths (evolution
        hypercube; Nelder–Mead first simplex) and required accuracy. Used for the own optima too.
    check_own_optima
        True: each case's own optimum is searched from several starts (the evolution method from
        ``start``, from ``check_starts`` and from the robust schedule; Nelder–Mead from ``start``;
        DIRECT over the box), the robust search restarts from any own optimum with a smaller
        worst case, and the report is made consistent (docs/theory/objective.md §9). False: one
        search per case, ``method`` from ``start``, and the robust search as it ends.
    check_starts
        Named extra starts of the evolution method for the own optima; None is the box centre
        and the centres of its four quadrants.
    run_down, speed, options, max_evaluations, maxfun
        As in ``mrsfd.optimize`` (``max_evaluations`` counts worst-case values here).
    bounds
        The design box ((T_lo, dT_lo), (T_hi, dT_hi)) of every search; None is the smallest box
        holding each case's default box T ∈ [t0 − t_a, t0 + t_a], ΔT ∈ [0, 2 t_a].
    max_workers
        Threads for the own-optimum searches (each search is parallel in the core too).
    on_event
        Called with a ``RobustEvent`` after each search (from worker threads too).
    cancel
        A ``mrsfd._core.CancelToken`` through which another thread can stop the work.

    Ctrl-C (or the token) raises :class:`mrsfd.Interrupted`; its ``partial`` is the result so far
    (``termination`` "cancelled", NaN where a case's own optimum had not finished), or None
    when the first robust search had not finished.
    """
    if method not in METHODS:
        raise InvalidInputError(
            f"method = {method!r} is not allowed (allowed: {', '.join(METHODS)})"
        )
    model = _of_type("model", Model() if model is None else model, Model)
    if not isinstance(run_down, bool):
        raise _invalid("run_down", run_down, "true or false")
    if not isinstance(check_own_optima, bool):
        raise _invalid("check_own_optima", check_own_optima, "true or false")
    if speed is None:
        speed = CosineRamp.article_run_down() if run_down else CosineRamp.article_run_up()
    _of_type("speed", speed, SpeedSchedule)
    options = SimulationOptions(record=False) if options is None else options
    _of_type("options", options, SimulationOptions)
    if options.record:
        options = dataclasses.replace(options, record=False)
    cases = _cases(psi_deg, t_a_s, speed)
    box = _design_box(bounds, cases, options)
    begin = _as_pair("start", start)
    edges = _as_pair("edges", edges)
    accuracy = _as_float("accuracy", accuracy)
    if not (edges[0] > 0 and edges[1] > 0):
        raise _invalid("optimize.edges", edges, "positive edge lengths")
    if not accuracy > 0:
        raise _invalid("optimize.accuracy", accuracy, "a positive number")
    _inside("optimize.start", begin, box)
    starts = _check_starts(check_starts, box)
    settings = _Settings(
        model=model,
        cases=cases,
        ramp=(0.0, 1.0) if run_down else (1.0, 0.0),
        run_down=run_down,
        options=options,
        box=box,
        edges=edges,
        accuracy=accuracy,
        max_evaluations=_count("max_evaluations", max_evaluations),
        maxfun=_count("maxfun", maxfun),
        workers=_count("max_workers", max_workers),
        token=_core.CancelToken() if cancel is None else cancel,
        on_event=on_event,
    )
    study = _Study(settings, method, begin, starts, check_own_optima)
    try:
        return study.run()
    except KeyboardInterrupt:
        settings.token.cancel()
        error = Interrupted(f"interrupted: {study.describe_progress()}")
        error.partial = study.result("cancelled") if study.searches else None
        raise error from None


# ---- the cases and the box ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Case:
    psi_deg: float
    t_a_s: float | None
    speed: SpeedSchedule

    def label(self) -> str:
        t_a = "" if self.t_a_s is None else f", t_a = {self.t_a_s:g} s"
        return f"psi = {self.psi_deg:g} deg{t_a}"


def _cases(
    psi_deg: Sequence[float], t_a_s: Sequence[float] | None, speed: SpeedSchedule
) -> list[_Case]:
    phases = _values("psi_deg", psi_deg)
    if t_a_s is None:
        return [_Case(p, None, speed) for p in phases]
    times = _values("t_a_s", t_a_s)
    if not isinstance(speed, CosineRamp):
        raise InvalidInputError(
            f"t_a_s sets the duration of a cosine_ramp speed, but the speed is a {speed.kind}"
        )
    speeds = {t: speed.replace(duration_s=t) for t in times}  # validated by the core
    return [_Case(p, t, speeds[t]) for p in phases for t in times]


def _values(field: str, values: object) -> tuple[float, ...]:
    out = _as_floats(field, values)
    if not out:
        raise InvalidInputError(f"{field} is empty: give at least one value")
    if len(set(out)) != len(out):
        raise _invalid(field, values, "distinct values")
    return out


def _design_box(bounds: object, cases: list[_Case], options: SimulationOptions) -> Box:
    if bounds is not None:
        (t_lo, dt_lo), (t_hi, dt_hi) = _box(bounds)
        return ((t_lo, max(dt_lo, 0.0)), (t_hi, dt_hi))
    boxes = []
    for case in cases:
        if options.window_s is not None:
            w0, w1 = options.window_s
        elif isinstance(case.speed, CosineRamp):
            w0, w1 = case.speed.start_s, case.speed.start_s + case.speed.duration_s
        else:
            raise InvalidInputError(
                "the robust schedule needs bounds unless the speed is a cosine_ramp or "
                "options.window_s is set"
            )
        # The core's default box (python/mrsfd/optimization.py, crates/mrsfd-py): one window
        # length before the window to its end, ΔT up to two window lengths.
        boxes.append(((w0 - (w1 - w0), 0.0), (w1, 2.0 * (w1 - w0))))
    return (
        (min(b[0][0] for b in boxes), min(b[0][1] for b in boxes)),
        (max(b[1][0] for b in boxes), max(b[1][1] for b in boxes)),
    )


def _contains(box: Box, p: tuple[float, float]) -> bool:
    (t_lo, dt_lo), (t_hi, dt_hi) = box
    return (
        math.isfinite(p[0])
        and math.isfinite(p[1])
        and t_lo <= p[0] <= t_hi
        and dt_lo <= p[1] <= dt_hi
    )


def _inside(field: str, p: tuple[float, float], box: Box) -> None:
    if not _contains(box, p):
        (t_lo, dt_lo), (t_hi, dt_hi) = box
        raise _invalid(field, p, f"inside the design box [{t_lo}, {t_hi}] × [{dt_lo}, {dt_hi}]")


def _check_starts(
    starts: Mapping[str, tuple[float, float]] | None, box: Box
) -> dict[str, tuple[float, float]]:
    if starts is None:
        (t_lo, dt_lo), (t_hi, dt_hi) = box

        def at(u: float, v: float) -> tuple[float, float]:
            return (t_lo + u * (t_hi - t_lo), dt_lo + v * (dt_hi - dt_lo))

        return {
            "box centre": at(0.5, 0.5),
            "quadrant T- dT-": at(0.25, 0.25),
            "quadrant T+ dT-": at(0.75, 0.25),
            "quadrant T- dT+": at(0.25, 0.75),
            "quadrant T+ dT+": at(0.75, 0.75),
        }
    if not isinstance(starts, Mapping):
        raise _invalid("check_starts", starts, "a mapping of names to (T, dT) pairs")
    out = {}
    for name, p in starts.items():
        out[str(name)] = _as_pair(f"check_starts[{name!r}]", p)
        _inside(f"check_starts[{name!r}]", out[str(name)], box)
    return out


@dataclass(frozen=True)
class _Settings:
    model: Model
    cases: list[_Case]
    ramp: tuple[float, float]
    run_down: bool
    options: SimulationOptions
    box: Box
    edges: tuple[float, float]
    accuracy: float
    max_evaluations: int
    maxfun: int
    workers: int
    token: _core.CancelToken
    on_event: Callable[[RobustEvent], None] | None


# ---- the worst-case objective ------------------------------------------------------------------


@dataclass(frozen=True)
class _Value:
    #: W in μm (+∞ if any case failed).
    worst_um: float
    #: R of each case in μm (+∞ for a failed case).
    r_um: tuple[float, ...]
    status: str


class _WorstCase:
    """W(T, ΔT) = max over the cases of R; every value computed once. The cases of a speed
    (one t_a) go to one ``evaluate_batch`` call per set of points, where points of the same ψ
    share their settled orbit and run in parallel in the core."""

    def __init__(self, settings: _Settings) -> None:
        self.s = settings
        self.values: dict[tuple[float, float], _Value] = {}
        self.runs = 0
        groups: dict[int, tuple[SpeedSchedule, list[int]]] = {}
        for i, case in enumerate(settings.cases):
            groups.setdefault(id(case.speed), (case.speed, []))[1].append(i)
        self.groups = list(groups.values())

    def evaluate(self, points: Sequence[tuple[float, float]]) -> list[_Value]:
        new = [p for p in dict.fromkeys(points) if p not in self.values]
        if new:
            n = len(self.s.cases)
            r = np.full((len(new), n), math.inf)
            why: list[list[str]] = [[""] * n for _ in new]
            t = np.array([p[0] for p in new])
            dt = np.array([p[1] for p in new])
            for speed, index in self.groups:
                psi = np.array([self.s.cases[i].psi_deg for i in index])
                table = evaluate_batch(
                    self.s.model,
                    start_s=np.repeat(t, len(index)),
                    duration_s=np.repeat(dt, len(index)),
                    unbalance_phase_deg=np.tile(psi, len(new)),
                    speed=speed,
                    from_a=self.s.ramp[0],
                    to_a=self.s.ramp[1],
                    options=self.s.options,
                    cancel=self.s.token,
                )
                ok = table["status"].to_numpy().reshape(len(new), len(index)) == 0
                values = table["R_um"].to_numpy().reshape(len(new), len(index))
                messages = np.array(table["message"], dtype=object).reshape(len(new), -1)
                for j, i in enumerate(index):
                    r[:, i] = np.where(ok[:, j], values[:, j], math.inf)
                    for k in np.flatnonzero(~ok[:, j]):
                        why[k][i] = f"{self.s.cases[i].label()}: {messages[k, j] or 'failed'}"
            self.runs += len(new) * n
            for k, p in enumerate(new):
                failed = [w for w in why[k] if w]
                worst = math.inf if failed else float(r[k].max())
                self.values[p] = _Value(
                    worst, tuple(float(v) for v in r[k]), failed[0] if failed else "ok"
                )
        return [self.values[p] for p in points]


class _Stop(Exception):
    """A search ended before its own rule: "budget" or "cancelled"."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class _Evaluator:
    """One search's access to W, with the core executor's rules (crates/mrsfd-core/src/optimize/
    executor.rs): points outside the box are +∞ and not evaluated; a point seen before is not
    counted again; the first point of the smallest value is the best; when the budget cannot
    cover a batch, the points that fit are evaluated and kept, then the search stops."""

    def __init__(self, objective: _WorstCase, budget: int | None) -> None:
        self.objective = objective
        self.budget = budget
        self.seen: dict[tuple[float, float], int] = {}
        self.history: list[tuple[float, float, _Value]] = []
        self.best: int | None = None

    def evaluate(self, points: Sequence[tuple[float, float]]) -> list[float]:
        if self.objective.s.token.cancelled:
            raise _Stop("cancelled")
        keys = [(p[0] + 0.0, p[1] + 0.0) for p in points]  # −0 folded onto +0, as the core
        inside = [_contains(self.objective.s.box, k) for k in keys]
        pending = list(
            dict.fromkeys(
                k for k, ok in zip(keys, inside, strict=True) if ok and k not in self.seen
            )
        )
        remaining = len(pending) if self.budget is None else self.budget - len(self.history)
        todo = pending[: max(remaining, 0)]
        for p, v in zip(todo, self.objective.evaluate(todo), strict=True):
            self.seen[p] = len(self.history)
            if self.best is None or v.worst_um < self.history[self.best][2].worst_um:
                self.best = len(self.history)
            self.history.append((p[0], p[1], v))
        if len(todo) < len(pending):
            raise _Stop("budget")
        return [
            self.history[self.seen[k]][2].worst_um if ok else math.inf
            for k, ok in zip(keys, inside, strict=True)
        ]


# ---- the three methods on W ---------------------------------------------------------------------


class _Evolution:
    """docs/theory/objective.md §3, run by the core's own method (``_core.evolution_minimize``:
    crates/mrsfd-core/src/optimize/evolution.rs and its executor, the same lattice, corner
    order, ties, cache and box as ``mrsfd.optimize``), every value of W from Python."""

    def __init__(
        self, start: tuple[float, float], edges: tuple[float, float], accuracy: float, box: Box
    ) -> None:
        self.start, self.edges, self.accuracy, self.box = start, edges, accuracy, box
        #: ± half the final edges, once the search has ended (docs/theory/objective.md §3).
        self.uncertainty: tuple[float, float] | None = None

    def half_edges(self) -> tuple[float, float] | None:
        return self.uncertainty

    def run(self, ev: _Evaluator) -> str:
        (t_lo, dt_lo), (t_hi, dt_hi) = self.box

        def batch(points: np.ndarray) -> list[float]:
            return ev.evaluate([(float(p[0]), float(p[1])) for p in points])

        try:
            raw = _core.evolution_minimize(
                batch,
                list(self.start),
                list(self.edges),
                self.accuracy,
                [t_lo, dt_lo],
                [t_hi, dt_hi],
                None,  # the budget is the evaluator's: it counts what W cost
            )
        except _Stop as stop:
            partial = getattr(stop, "partial", None)
            if isinstance(partial, dict) and partial.get("uncertainty") is not None:
                self.uncertainty = tuple(partial["uncertainty"])  # type: ignore[assignment]
            raise
        if raw.get("uncertainty") is not None:
            self.uncertainty = tuple(raw["uncertainty"])  # type: ignore[assignment]
        return str(raw["termination"])


def _nelder_mead(
    ev: _Evaluator, start: tuple[float, float], edges: tuple[float, float], accuracy: float
) -> tuple[str, tuple[float, float]]:
    from scipy.optimize import minimize

    simplex = np.array([start, (start[0] + edges[0], start[1]), (start[0], start[1] + edges[1])])
    with np.errstate(invalid="ignore"):  # ∞ − ∞ between two out-of-box vertices
        found = minimize(
            lambda x: ev.evaluate([(float(x[0]), float(x[1]))])[0],
            np.array(start),
            method="Nelder-Mead",
            options={
                "initial_simplex": simplex,
                "xatol": accuracy,
                "fatol": math.inf,
                "maxfev": ev.budget,
            },
        )
    vertices = found.final_simplex[0]
    spread = np.max(np.abs(vertices - vertices[0]), axis=0)
    termination = {0: "converged", 1: "budget"}.get(int(found.status), "max_iterations")
    return termination, (float(spread[0]), float(spread[1]))


def _direct(ev: _Evaluator, box: Box, maxfun: int) -> str:
    from scipy.optimize import Bounds, direct

    def objective(x: np.ndarray) -> float:
        value = ev.evaluate([(float(x[0]), float(x[1]))])[0]
        return value if math.isfinite(value) else _FAILED_UM

    found = direct(
        objective,
        Bounds([box[0][0], box[0][1]], [box[1][0], box[1][1]]),
        maxfun=maxfun,
        locally_biased=True,
    )
    return "converged" if found.status in (3, 4, 5) else "budget"


@dataclass(frozen=True)
class _Search:
    """One search on W (or, for ``_OwnSearch``, on one case's R)."""

    method: str
    start_label: str
    start: tuple[float, float] | None
    T_s: float
    dT_s: float
    value_um: float
    evaluations: int
    termination: str
    uncertainty_s: tuple[float, float] | None
    wall_time_s: float
    history: tuple[tuple[float, float, _Value], ...] = ()

    def describe(self) -> str:
        where = "over the box" if self.start is None else f"from {self.start_label}"
        return f"{self.method} {where}"


def _search_worst_case(
    objective: _WorstCase, method: str, start: tuple[float, float] | None, label: str
) -> _Search:
    s = objective.s
    ev = _Evaluator(objective, s.max_evaluations)
    evolution = None
    uncertainty: tuple[float, float] | None = None
    began = time.perf_counter()
    try:
        if method == "evolution":
            assert start is not None
            evolution = _Evolution(start, s.edges, s.accuracy, s.box)
            termination = evolution.run(ev)
        elif method == "nelder-mead":
            assert start is not None
            termination, uncertainty = _nelder_mead(ev, start, s.edges, s.accuracy)
        else:
            termination = _direct(ev, s.box, s.maxfun)
    except ImportError as exc:
        raise ImportError(
            f"method {method!r} needs SciPy: pip install scipy (or the 'test' extra)"
        ) from exc
    except _Stop as stop:
        termination = stop.reason
    if evolution is not None:
        uncertainty = evolution.half_edges()
    if termination == "cancelled":
        raise KeyboardInterrupt  # the caller builds the partial result
    if ev.best is None or not math.isfinite(ev.history[ev.best][2].worst_um):
        first = ev.history[0] if ev.history else None
        detail = (
            ""
            if first is None
            else (f"; the first: T = {first[0]} s, dT = {first[1]} s, {first[2].status}")
        )
        raise SolverError(
            f"no point of the robust search could be evaluated ({len(ev.history)} tried){detail}"
        )
    best = ev.history[ev.best]
    return _Search(
        method=method,
        start_label=label,
        start=start,
        T_s=best[0],
        dT_s=best[1],
        value_um=best[2].worst_um,
        evaluations=len(ev.history),
        termination=termination,
        uncertainty_s=uncertainty,
        wall_time_s=time.perf_counter() - began,
        history=tuple(ev.history),
    )


# ---- the study: robust searches, own optima, candidates -----------------------------------------


@dataclass(frozen=True)
class _OwnJob:
    case: int
    method: str
    label: str
    start: tuple[float, float] | None


class _Study:
    def __init__(
        self,
        settings: _Settings,
        method: str,
        start: tuple[float, float],
        starts: dict[str, tuple[float, float]],
        check: bool,
    ) -> None:
        self.s = settings
        self.method = method
        self.start = start
        self.starts = starts
        self.check = check
        self.objective = _WorstCase(settings)
        self.candidate_ev = _Evaluator(self.objective, None)
        self.searches: list[_Search] = []
        self.own: list[list[_Search]] = [[] for _ in settings.cases]
        self.candidates: dict[tuple[float, float], str] = {}
        self.settled = not check
        self.began = time.perf_counter()
        self.lock = threading.Lock()
        self.done = 0
        self.total = 1 + len(settings.cases) * (len(starts) + 4 if check else 1)

    # progress

    def event(self, kind: str, label: str) -> None:
        with self.lock:  # own searches finish on worker threads
            self.done += 1
            self.total = max(self.total, self.done)
            event = RobustEvent(kind, label, self.done, self.total)
        if self.s.on_event is not None:
            self.s.on_event(event)

    def describe_progress(self) -> str:
        own = sum(len(o) for o in self.own)
        if not self.searches:
            return "the robust search had not finished"
        return f"the robust search finished, {own} own-optimum searches finished"

    # the work

    def robust(self) -> _Search:
        """The best search on W so far (the first wins a tie)."""
        return min(self.searches, key=lambda r: r.value_um)

    def search(self, method: str, start: tuple[float, float] | None, label: str) -> None:
        found = _search_worst_case(self.objective, method, start, label)
        self.searches.append(found)
        self.event("robust", found.describe())

    def run(self) -> RobustResult:
        self.search(self.method, None if self.method == "direct" else self.start, "start")
        cases = range(len(self.s.cases))
        if not self.check:
            if self.method == "direct":
                self.own_searches([_OwnJob(c, "direct", "box", None) for c in cases])
            else:
                self.own_searches([_OwnJob(c, self.method, "start", self.start) for c in cases])
            return self.result(self.robust().termination)
        jobs = []
        for c in cases:
            jobs.append(_OwnJob(c, "evolution", "start", self.start))
            jobs += [_OwnJob(c, "evolution", name, p) for name, p in self.starts.items()]
            jobs.append(_OwnJob(c, "evolution", "robust schedule", self.point()))
            jobs.append(_OwnJob(c, "nelder-mead", "start", self.start))
            jobs.append(_OwnJob(c, "direct", "box", None))
        for _ in range(_MAX_ROUNDS):
            self.own_searches(jobs)
            self.restart_from_candidates()
            # A case whose R at the schedule beats its own optimum had only a local one:
            # search it again from the schedule, which can only go lower.
            at = self.objective.values[self.point()].r_um
            jobs = [
                _OwnJob(c, "evolution", "robust schedule", self.point())
                for c in cases
                if at[c] < self.own_best(c).value_um
            ]
            if not jobs:
                self.settled = True
                break
            self.total += len(jobs)
        return self.result(self.robust().termination)

    def point(self) -> tuple[float, float]:
        r = self.robust()
        return (r.T_s, r.dT_s)

    def own_best(self, c: int) -> _Search:
        return min(self.own[c], key=lambda r: r.value_um)

    def restart_from_candidates(self) -> None:
        """W at every own optimum not yet tried; the robust search restarts from the best
        candidate when it beats the schedule (DIRECT has no start: the evolution method)."""
        for c, found in enumerate(self.own):
            for r in found:
                label = f"own optimum of {self.s.cases[c].label()} ({r.describe()})"
                self.candidates.setdefault((r.T_s, r.dT_s), label)
        points = list(self.candidates)
        values = self.candidate_ev.evaluate(points)
        k = int(np.argmin(values))
        if values[k] < self.robust().value_um:
            method = self.method if self.method != "direct" else "evolution"
            self.total += 1
            self.search(method, points[k], self.candidates[points[k]])

    def own_searches(self, jobs: list[_OwnJob]) -> None:
        s = self.s
        kwargs = {
            "edges": s.edges,
            "accuracy": s.accuracy,
            "run_down": s.run_down,
            "options": s.options,
            "max_evaluations": s.max_evaluations,
            "bounds": s.box,
            "maxfun": s.maxfun,
            "cancel": s.token,
        }

        def one(job: _OwnJob) -> None:
            case = s.cases[job.case]
            kw = dict(kwargs)
            if job.start is not None:
                kw["start"] = job.start
            r = optimize(s.model, psi_deg=case.psi_deg, method=job.method, speed=case.speed, **kw)
            found = _Search(
                method=job.method,
                start_label=job.label,
                start=job.start,
                T_s=r.T_s,
                dT_s=r.dT_s,
                value_um=r.R_um,
                evaluations=r.evaluations,
                termination=r.termination,
                uncertainty_s=r.uncertainty_s,
                wall_time_s=r.wall_time_s,
            )
            self.own[job.case].append(found)
            self.event("own", f"{case.label()}: {found.describe()}")

        pool = ThreadPoolExecutor(max_workers=s.workers)
        try:
            futures = [pool.submit(one, job) for job in jobs]
            # Short waits: the kernel may hand SIGINT to a worker thread (see mrsfd.phase).
            while True:
                pending = wait(futures, timeout=0.05, return_when=FIRST_EXCEPTION).not_done
                failed = [f.exception() for f in futures if f.done() and f.exception()]
                if failed:
                    raise failed[0]
                if not pending:
                    break
        except BaseException:
            s.token.cancel()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        finally:
            pool.shutdown(wait=True)
        # In the order of the jobs, whichever thread finished first (earlier rounds first).
        order = {(j.method, j.label, j.start): i for i, j in enumerate(jobs)}
        for found in self.own:
            found.sort(key=lambda r: order.get((r.method, r.start_label, r.start), -1))

    # the report

    def result(self, termination: str) -> RobustResult:
        robust = self.robust()
        at = self.objective.values[(robust.T_s, robust.dT_s)].r_um
        swept = self.s.cases[0].t_a_s is not None
        worst = int(np.argmax(at))
        rows = []
        for c, case in enumerate(self.s.cases):
            row: dict[str, Any] = {"psi_deg": case.psi_deg}
            if swept:
                row["t_a_s"] = case.t_a_s
            own = self.own_best(c) if self.own[c] else None
            r_own = math.nan if own is None else own.value_um
            row.update(
                {
                    "R_um": at[c],
                    "own_optimum_R_um": r_own,
                    "own_optimum_T_s": math.nan if own is None else own.T_s,
                    "own_optimum_dT_s": math.nan if own is None else own.dT_s,
                    "own_optimum_method": None if own is None else own.method,
                    "own_optimum_start": None if own is None else own.start_label,
                    "worse_by_um": at[c] - r_own,
                    "worse_by_percent": 100.0 * (at[c] - r_own) / r_own,
                    "worst": c == worst,
                }
            )
            rows.append(row)
        return RobustResult(
            T_s=robust.T_s,
            dT_s=robust.dT_s,
            worst_case_R_um=robust.value_um,
            method=self.method,
            found_by=robust.describe(),
            termination=termination,
            uncertainty_s=robust.uncertainty_s,
            evaluations=sum(r.evaluations for r in self.searches),
            runs=self.objective.runs,
            wall_time_s=time.perf_counter() - self.began,
            bounds=self.s.box,
            cases=pd.DataFrame(rows),
            searches=self._search_table(),
            own_searches=self._own_table(),
            candidates=pd.DataFrame(
                [
                    {"T_s": p[0], "dT_s": p[1], "worst_case_R_um": v.worst_um, "source": source}
                    for p, source in self.candidates.items()
                    for v in [self.objective.values[p]]
                ],
                columns=["T_s", "dT_s", "worst_case_R_um", "source"],
            ),
            history=self._history(),
            t_a_s=tuple(dict.fromkeys(c.t_a_s for c in self.s.cases)) if swept else None,  # type: ignore[arg-type]
            check_own_optima=self.check,
            settled=self.settled,
            run_down=self.s.run_down,
        )

    def _search_table(self) -> pd.DataFrame:
        return pd.DataFrame(
            [
                {
                    "method": r.method,
                    "start": r.start_label,
                    "start_T_s": math.nan if r.start is None else r.start[0],
                    "start_dT_s": math.nan if r.start is None else r.start[1],
                    "T_s": r.T_s,
                    "dT_s": r.dT_s,
                    "worst_case_R_um": r.value_um,
                    "evaluations": r.evaluations,
                    "termination": r.termination,
                    "wall_time_s": r.wall_time_s,
                }
                for r in self.searches
            ]
        )

    def _own_table(self) -> pd.DataFrame:
        swept = self.s.cases[0].t_a_s is not None
        rows = []
        for c, found in enumerate(self.own):
            for r in found:
                row: dict[str, Any] = {"psi_deg": self.s.cases[c].psi_deg}
                if swept:
                    row["t_a_s"] = self.s.cases[c].t_a_s
                row.update(
                    {
                        "method": r.method,
                        "start": r.start_label,
                        "start_T_s": math.nan if r.start is None else r.start[0],
                        "start_dT_s": math.nan if r.start is None else r.start[1],
                        "T_s": r.T_s,
                        "dT_s": r.dT_s,
                        "R_um": r.value_um,
                        "evaluations": r.evaluations,
                        "termination": r.termination,
                        "wall_time_s": r.wall_time_s,
                    }
                )
                rows.append(row)
        return pd.DataFrame(rows)

    def _history(self) -> pd.DataFrame:
        rows = []
        for k, r in enumerate(self.searches):
            for t, dt, v in r.history:
                row: dict[str, Any] = {
                    "search": k,
                    "T_s": t,
                    "dT_s": dt,
                    "worst_case_R_um": v.worst_um,
                    "status": v.status,
                }
                for case, value in zip(self.s.cases, v.r_um, strict=True):
                    row[f"R_um[{case.label()}]"] = value
                rows.append(row)
        return pd.DataFrame(rows)
