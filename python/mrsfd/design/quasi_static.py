"""The quasi-static best current I*(ω) from the frequency response (docs/design.md §6).

At each constant speed the lower envelope of the settled responses names the current with the
least settled amplitude (``FrequencyResponse.envelope``, docs/theory/frequency-response.md §5).
Run slowly enough, the best schedule would follow it; ``quasi_static_speed_schedule`` turns it
into an I(ω) table, reduced to N knots, as the start of the ``speed`` family. How far the
optimized schedule lands from it measures what the transient of a finite acceleration adds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mrsfd.config import Config
from mrsfd.errors import InvalidInputError, _as_int, _invalid
from mrsfd.schedules import CurrentSchedule, SpeedTableCurrent

__all__ = ["QUASI_STATIC_CURRENTS_A", "quasi_static_knots", "quasi_static_speed_schedule"]

#: The constant currents of the envelope (the frequency response's default).
QUASI_STATIC_CURRENTS_A = (0.0, 0.25, 0.5, 0.75, 1.0)


def quasi_static_knots(
    config: Config | None = None,
    *,
    currents: Sequence[float] = QUASI_STATIC_CURRENTS_A,
    speeds: Sequence[float] | np.ndarray | None = None,
    knots: int | None = None,
    initial_a: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The knots (speeds in rad/s, currents in A) of I*(ω): the departure at the first speed
    with ``initial_a`` (the current of the settled orbit before the run-up), then I*(ω) at the
    speeds of the grid (None: 26 speeds over the run-up's range, 4 rad/s apart), reduced to
    ``knots`` free knots: the grid speeds whose polyline fits I*(ω) best in least squares,
    found exactly by dynamic programming over the grid (None: every speed where I* changes)."""
    from mrsfd.response import frequency_response

    config = Config.article() if config is None else config
    if speeds is None:
        lo = getattr(config.speed, "from_rad_s", 150.0)
        hi = getattr(config.speed, "to_rad_s", 250.0)
        speeds = np.linspace(min(lo, hi), max(lo, hi), 26)
    o = config.options
    response = frequency_response(
        config.model,
        currents,
        speeds,
        rtol=o.rtol,
        atol=o.atol,
        arc_points=o.arc_points,
        edge_points=o.edge_points,
    )
    env = response.envelope
    pairs = zip(env["speeds_rad_s"], env["current_a"], strict=True)
    points = [(w, i) for w, i in pairs if i is not None]
    if len(points) < 2:
        raise InvalidInputError(
            "the frequency response has fewer than two speeds with a settled stable orbit: "
            "no quasi-static current to start from"
        )
    w = np.array([p[0] for p in points])
    i = np.array([p[1] for p in points])
    return reduce_knots(w, i, knots=knots, initial_a=initial_a)


def reduce_knots(
    w: np.ndarray, i: np.ndarray, *, knots: int | None, initial_a: float
) -> tuple[np.ndarray, np.ndarray]:
    """(departure, N knots) approximating the polyline (w, i) after the departure at
    (w[0], initial_a): the N grid points whose polyline, the last current held after it, has
    the least squared error over the grid (dynamic programming over the grid, exact). None
    keeps every point where the current changes, and the last."""
    rest_w, rest_i = np.asarray(w[1:], dtype=float), np.asarray(i[1:], dtype=float)
    m = len(rest_w)
    if knots is None:
        changes = [k for k in range(m - 1) if rest_i[k] != rest_i[k + 1]]
        chosen = sorted({*changes, *(k + 1 for k in changes), m - 1})
    else:
        n = _as_int("knots", knots)
        if not 1 <= n <= m:
            raise _invalid("knots", knots, f"1 to {m} (the speeds after the first)")
        chosen = _least_squares_knots(float(w[0]), float(initial_a), rest_w, rest_i, n)
    return (
        np.concatenate([[float(w[0])], rest_w[chosen]]),
        np.concatenate([[float(initial_a)], rest_i[chosen]]),
    )


def _least_squares_knots(w0: float, i0: float, w: np.ndarray, i: np.ndarray, n: int) -> list[int]:
    """The n indices of (w, i) that, after (w0, i0), give the least squared error."""
    xs = np.concatenate([[w0], w])  # node 0 is the departure, node k the grid point k − 1
    ys = np.concatenate([[i0], i])
    m = len(xs)

    def segment(a: int, b: int) -> float:  # the grid points strictly between nodes a and b
        if b - a < 2:
            return 0.0
        inner = slice(a + 1, b)
        line = np.interp(xs[inner], [xs[a], xs[b]], [ys[a], ys[b]])
        return float(np.sum((line - ys[inner]) ** 2))

    def tail(b: int) -> float:  # the last current held after node b
        return float(np.sum((ys[b + 1 :] - ys[b]) ** 2))

    cost = np.full((n + 1, m), np.inf)
    parent = np.zeros((n + 1, m), dtype=int)
    cost[0, 0] = 0.0
    for level in range(1, n + 1):
        for b in range(level, m):
            options = [cost[level - 1, a] + segment(a, b) for a in range(level - 1, b)]
            k = int(np.argmin(options))
            cost[level, b], parent[level, b] = options[k], k + level - 1
    totals = [cost[n, b] + tail(b) for b in range(m)]
    node = int(np.argmin(totals))
    path = []
    for level in range(n, 0, -1):
        path.append(node - 1)
        node = parent[level, node]
    return sorted(path)


def quasi_static_speed_schedule(
    config: Config | None = None,
    *,
    currents: Sequence[float] = QUASI_STATIC_CURRENTS_A,
    speeds: Sequence[float] | np.ndarray | None = None,
    knots: int | None = None,
    initial_a: float = 1.0,
) -> CurrentSchedule:
    """I*(ω) as a ``SpeedTableCurrent`` (see ``quasi_static_knots``)."""
    w, i = quasi_static_knots(
        config, currents=currents, speeds=speeds, knots=knots, initial_a=initial_a
    )
    return SpeedTableCurrent(speed_rad_s=w.tolist(), current_a=i.tolist())
