"""Optimizers over a box, all driven through one batch interface (docs/design.md §5).

``minimize(method, batch_fn, start, lower, upper)`` calls ``batch_fn(points)`` with a k × n array
of candidates and takes back their k values: a population method hands over a whole population
(one parallel ``run_batch`` in the design), a sequential one a single point. Every method works
in the unit cube u = (x − lower) / (upper − lower), so one step size or tolerance means the same
for a time in s and a current in A, and returns the same ``SearchResult``.

- ``"evolution"``: the article's hypercube method (docs/theory/objective.md §3) in n dimensions,
  run by the core (``_core.evolution_minimize``: the centre and the 2ⁿ corners per iteration as
  one batch, halving about the centre); edges 0.2 and accuracy 0.0125 of the box, which for the
  article's box [9.2, 11.2] × [0, 2] s are its 0.4 s and 0.025 s;
- ``"nelder-mead"``: SciPy's ``minimize(method="Nelder-Mead")`` (adaptive coefficients for
  n > 2), the first simplex the start plus 0.2 of the box along each axis; a point outside the
  box is +∞ without a run, as in the core's executor (SciPy's ``bounds`` would clip it onto a
  face, where the simplex collapses and loses a dimension);
- ``"direct"``: ``scipy.optimize.direct`` (locally biased) over the box; it takes no start, so
  the start is evaluated first and counts;
- ``"cma"``: CMA-ES of the ``cma`` package, ask/tell, one population per batch, the box by its
  ``bounds`` option, σ₀ = 0.2 of the box.

No gradient method: R is a maximum over time, kinked wherever the time of the peak jumps from
one oscillation to another, and J adds a maximum over the cases; a finite-difference gradient
there is noise or a subgradient, and the forward sensitivities of the core would give the
derivative of one branch only.

The best point of the history is returned (never worse than the start, which every method
evaluates); Ctrl-C raises :class:`mrsfd.Interrupted` whose ``partial`` is the result so far.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from mrsfd.errors import Interrupted, InvalidInputError, _as_int, _invalid

__all__ = ["METHODS", "SearchResult", "evaluations_to_reach", "minimize"]

#: The methods ``minimize`` knows (``mrsfd design --method``).
METHODS = ("evolution", "nelder-mead", "direct", "cma")

#: 2ⁿ corners per iteration: n = 8 is 257 simulations per iteration and per case.
MAX_EVOLUTION_DIMENSION = 7

#: The value a method that needs finite numbers (DIRECT, CMA-ES) sees for a failed point.
FAILED_VALUE = 1e12

#: Step sizes as fractions of the box (the article's 0.4 s edges and 0.025 s accuracy on its
#: 2 s box, docs/theory/objective.md §3-4).
EDGE = 0.2
ACCURACY = 0.0125

BatchFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class SearchResult:
    """The best point of one search and everything it evaluated."""

    method: str
    x: np.ndarray
    value: float
    #: Values computed (points of the box; repeats and points outside it are free).
    evaluations: int
    #: "converged", "budget" or "cancelled".
    termination: str
    wall_time_s: float
    #: One row per evaluation: ``evaluation``, ``batch``, the parameters, ``value``.
    history: pd.DataFrame = field(repr=False)


def evaluations_to_reach(history: pd.DataFrame, target: float) -> int | None:
    """The number of evaluations after which the best value is ≤ ``target`` (None: never):
    the measure by which docs/design.md §5 compares the methods."""
    hit = np.flatnonzero(history["value"].to_numpy() <= target)
    return None if hit.size == 0 else int(history["evaluation"].iloc[hit[0]])


class _Budget(Exception):
    """The evaluation budget is spent (raised inside SciPy's loops, caught below)."""


class _Counted:
    """``batch_fn`` in the unit cube: maps u → x, counts, keeps the history and the best."""

    def __init__(
        self,
        fn: BatchFn,
        lower: np.ndarray,
        upper: np.ndarray,
        names: Sequence[str],
        budget: int,
        enforce: bool,
    ) -> None:
        self.fn, self.lower, self.width = fn, lower, upper - lower
        self.names, self.budget, self.enforce = list(names), budget, enforce
        self.rows: list[dict[str, float]] = []
        self.seen: dict[bytes, float] = {}
        self.batches = 0

    def x(self, u: np.ndarray) -> np.ndarray:
        return self.lower + np.asarray(u, dtype=float) * self.width

    def __call__(self, u: np.ndarray) -> np.ndarray:
        u = np.atleast_2d(np.asarray(u, dtype=float))
        if self.enforce and len(self.seen) >= self.budget:
            raise _Budget
        xs = self.x(u)
        values = np.asarray(self.fn(xs), dtype=float).reshape(len(xs))
        self.batches += 1
        for x, v in zip(xs, values, strict=True):
            key = x.tobytes()
            inside = bool(np.all(x >= self.lower) and np.all(x <= self.lower + self.width))
            if key in self.seen or not inside:
                continue
            self.seen[key] = float(v)
            row = {"evaluation": len(self.rows) + 1, "batch": self.batches}
            row.update({n: float(c) for n, c in zip(self.names, x, strict=True)})
            row["value"] = float(v)
            self.rows.append(row)
        return values

    def scalar(self, u: np.ndarray) -> float:
        return float(self(np.asarray(u)[None, :])[0])

    def result(self, method: str, termination: str, started: float) -> SearchResult:
        columns = ["evaluation", "batch", *self.names, "value"]
        history = pd.DataFrame(self.rows, columns=columns)
        # astype: with no row yet (Ctrl-C before the first batch) the column is of objects.
        finite = history[np.isfinite(history["value"].astype(float))]
        if len(finite):
            best = finite.loc[finite["value"].idxmin()]
            x, value = best[self.names].to_numpy(dtype=float), float(best["value"])
        else:
            x, value = np.full(len(self.names), math.nan), math.inf
        return SearchResult(
            method=method,
            x=x,
            value=value,
            evaluations=len(self.rows),
            termination=termination,
            wall_time_s=time.perf_counter() - started,
            history=history,
        )


def minimize(
    method: str,
    batch_fn: BatchFn,
    start: Sequence[float] | np.ndarray,
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    *,
    names: Sequence[str] | None = None,
    max_evaluations: int = 200,
    seed: int = 0,
    popsize: int | None = None,
) -> SearchResult:
    """Minimize ``batch_fn`` over the box [lower, upper] from ``start`` with ``method``.

    ``max_evaluations`` bounds the values computed (a population that crosses it is finished);
    ``seed`` makes CMA-ES repeatable; ``popsize`` is CMA-ES's population (None: 4 + ⌊3 ln n⌋).
    """
    if method not in METHODS:
        raise _invalid("method", method, "one of " + ", ".join(METHODS))
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    x0 = np.asarray(start, dtype=float)
    n = lo.size
    if not (lo.shape == hi.shape == x0.shape == (n,)) or n == 0:
        raise InvalidInputError(
            f"invalid box: start, lower and upper must be equally long, got {x0.size}, "
            f"{lo.size}, {hi.size}"
        )
    if not np.all(hi > lo):
        k = int(np.flatnonzero(~(hi > lo))[0])
        raise InvalidInputError(f"invalid box: upper[{k}] = {hi[k]} is not above lower = {lo[k]}")
    if not np.all((x0 >= lo) & (x0 <= hi)):
        k = int(np.flatnonzero(~((x0 >= lo) & (x0 <= hi)))[0])
        raise InvalidInputError(
            f"invalid start: parameter {k} = {x0[k]} is outside the box [{lo[k]}, {hi[k]}]"
        )
    budget = _as_int("max_evaluations", max_evaluations)
    if budget < 1:
        raise _invalid("max_evaluations", max_evaluations, "at least 1")
    if method == "evolution" and n > MAX_EVOLUTION_DIMENSION:
        raise InvalidInputError(
            f"method evolution evaluates the centre and 2^n corners per iteration: with "
            f"n = {n} parameters that is {2**n + 1} simulations per iteration and case "
            f"(allowed: n <= {MAX_EVOLUTION_DIMENSION}; use cma or nelder-mead, or fewer knots)"
        )
    names = [f"x{k}" for k in range(n)] if names is None else list(names)
    counted = _Counted(batch_fn, lo, hi, names, budget, enforce=method != "evolution")
    u0 = (x0 - lo) / (hi - lo)
    started = time.perf_counter()
    runner = {
        "evolution": _evolution,
        "nelder-mead": _nelder_mead,
        "direct": _direct,
        "cma": _cma,
    }[method]
    try:
        termination = runner(counted, u0, budget, seed=seed, popsize=popsize)
    except _Budget:
        termination = "budget"
    except KeyboardInterrupt as exc:  # the core's Interrupted, or Ctrl-C in Python
        error = exc if isinstance(exc, Interrupted) else Interrupted("interrupted")
        error.partial = counted.result(method, "cancelled", started)
        raise error from None
    return counted.result(method, termination, started)


def _evolution(f: _Counted, u0: np.ndarray, budget: int, **_: object) -> str:
    from mrsfd import _core

    n = u0.size
    raw = _core.evolution_minimize(
        lambda points: f(np.asarray(points, dtype=float)),
        u0,
        np.full(n, EDGE),
        ACCURACY,
        np.zeros(n),
        np.ones(n),
        budget,
    )
    return str(raw["termination"])


def _nelder_mead(f: _Counted, u0: np.ndarray, budget: int, **_: object) -> str:
    from scipy.optimize import minimize as scipy_minimize

    n = u0.size
    simplex = [u0]
    for k in range(n):
        v = u0.copy()
        v[k] += EDGE if u0[k] + EDGE <= 1.0 else -EDGE  # stay in the box
        simplex.append(v)
    found = scipy_minimize(
        f.scalar,
        u0,
        method="Nelder-Mead",
        options={
            "initial_simplex": np.array(simplex),
            "xatol": ACCURACY,
            "fatol": math.inf,  # stop on the simplex size alone, as the core's
            "maxfev": budget,
            "adaptive": n > 2,
        },
    )
    return "converged" if found.status == 0 else "budget"


def _direct(f: _Counted, u0: np.ndarray, budget: int, **_: object) -> str:
    from scipy.optimize import Bounds, direct

    f(u0[None, :])  # DIRECT takes no start: the start counts as the first evaluation

    def value(u: np.ndarray) -> float:
        v = f.scalar(u)
        return v if math.isfinite(v) else FAILED_VALUE

    found = direct(
        value,
        Bounds(np.zeros(u0.size), np.ones(u0.size)),
        maxfun=max(budget - 1, 1),
        locally_biased=True,
    )
    return "converged" if found.status in (3, 4, 5) else "budget"


def _cma(
    f: _Counted, u0: np.ndarray, budget: int, *, seed: int, popsize: int | None, **_: object
) -> str:
    try:
        import cma
    except ImportError as exc:
        raise ImportError("method cma needs the cma package: pip install cma") from exc
    options = {
        "bounds": [0.0, 1.0],
        "seed": seed + 1,  # cma reads 0 as "seed from the clock"
        "maxfevals": budget,
        "verbose": -9,
        "tolx": ACCURACY * 1e-2,
    }
    if popsize is not None:
        options["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(list(u0), EDGE, options)
    first = True
    while not es.stop():
        population = es.ask()
        batch = np.array(population)
        if first:  # the mean is never evaluated by CMA-ES: the start rides the first batch
            values = f(np.vstack([u0, batch]))[1:]
            first = False
        else:
            values = f(batch)
        es.tell(population, [v if math.isfinite(v) else FAILED_VALUE for v in values])
        if len(f.seen) >= budget:
            return "budget"
    return "converged"
