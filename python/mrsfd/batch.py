"""Many evaluations of the objective R(T, ΔT, ψ) at once (docs/theory/objective.md §2), in
parallel in the core.

Inside a batch a failure is a value: every point gets a ``status`` (0 ok, 1 invalid input,
2 journal contact, 3 solver failure, 4 cancelled) and a ``message``; the points that succeeded
are kept. Ctrl-C stops the batch within one integration step and raises
:class:`mrsfd.Interrupted`, whose ``partial`` is the table with the finished points (and the
others marked ``cancelled``).
The result is a plain pandas DataFrame, ready for Parquet or a Dask sweep::

    >>> import mrsfd
    >>> table = mrsfd.evaluate_batch(start_s=[10.5, 10.67], duration_s=[0.6, 0.0])
    >>> [round(r) for r in table["R_um"]]
    [396, 657]
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.errors import (
    Interrupted,
    InvalidInputError,
    _as_float,
    _as_floats,
    _invalid,
    _of_type,
)
from mrsfd.model import Model
from mrsfd.schedules import CosineRamp, SpeedSchedule
from mrsfd.simulation import SimulationOptions

if TYPE_CHECKING:
    from mrsfd.config import Config

STATUS = {0: "ok", 1: "invalid input", 2: "contact", 3: "solver failure", 4: "cancelled"}


def evaluate_batch(
    model: Model | None = None,
    *,
    start_s: Sequence[float] | np.ndarray,
    duration_s: Sequence[float] | np.ndarray,
    unbalance_phase_deg: float | Sequence[float] | np.ndarray = 240.0,
    speed: SpeedSchedule | None = None,
    from_a: float = 1.0,
    to_a: float = 0.0,
    options: SimulationOptions | None = None,
    run_to_end: bool = False,
    cancel: _core.CancelToken | None = None,
) -> pd.DataFrame:
    """R for each point (T = ``start_s``, ΔT = ``duration_s``, ψ) of a linear current ramp
    from ``from_a`` to ``to_a`` (default the article's drop 1 A → 0 A; ``from_a=0, to_a=1``
    is the run-down rise).

    The core evaluates the points in parallel with the GIL released; points with the same ψ
    share one settled-orbit solve. Unless ``run_to_end``, each run stops at the end of the
    objective window, which is all R needs (``R_run_um`` is then the maximum up to there).
    ``cancel`` (a ``mrsfd._core.CancelToken``) lets another thread stop the batch.
    """
    model = _of_type("model", Model() if model is None else model, Model)
    speed = _of_type(
        "speed", CosineRamp.article_run_up() if speed is None else speed, SpeedSchedule
    )
    options = _of_type(
        "options",
        SimulationOptions(record=False) if options is None else options,
        SimulationOptions,
    )
    t = _numbers("start_s", start_s)
    dt = _numbers("duration_s", duration_s)
    if dt.shape != t.shape:
        raise _count_mismatch("duration_s", dt.size, f"one per start_s ({t.size})")
    if np.ndim(unbalance_phase_deg) == 0:
        psi = np.full(t.shape, _as_float("unbalance_phase_deg", unbalance_phase_deg))
    else:
        psi = _numbers("unbalance_phase_deg", unbalance_phase_deg)
    if psi.shape != t.shape:
        raise _count_mismatch(
            "unbalance_phase_deg", psi.size, f"one number, or one per start_s ({t.size})"
        )
    if not isinstance(run_to_end, bool):
        raise _invalid("run_to_end", run_to_end, "true or false")
    try:
        raw = _core.evaluate_batch(
            model.to_dict(),
            speed.to_dict(),
            (_as_float("from_a", from_a), _as_float("to_a", to_a)),
            t,
            dt,
            psi,
            options.to_dict(),
            run_to_end,
            cancel,
        )
    except Interrupted as exc:
        if isinstance(getattr(exc, "partial", None), dict):
            exc.partial = _table(exc.partial, t, dt, psi)
        raise
    return _table(raw, t, dt, psi)


def _count_mismatch(field: str, count: int, allowed: str) -> InvalidInputError:
    return InvalidInputError(f"invalid {field}: {count} values (allowed: {allowed})")


def _numbers(field: str, values: object) -> np.ndarray:
    """A float array of a one-dimensional sequence of numbers (strings, booleans and nesting
    refused by ``_as_floats``)."""
    if np.ndim(values) == 0 and not isinstance(values, (str, bytes)):
        values = [values]  # one point
    return np.asarray(_as_floats(field, values), dtype=float)


def _table(raw: dict, t: np.ndarray, dt: np.ndarray, psi: np.ndarray) -> pd.DataFrame:
    table = pd.DataFrame(
        {
            "T_s": t,
            "dT_s": dt,
            "psi_deg": psi,
            "R_um": raw["max_radial_displacement_m"] * 1e6,
            "time_of_max_s": raw["time_of_max_s"],
            "R_run_um": raw["max_radial_displacement_run_m"] * 1e6,
            "min_film_thickness_um": raw["min_film_thickness_m"] * 1e6,
            "steps": raw["steps"],
            "status": raw["status"],
            "message": raw["message"],
        }
    )
    table.attrs["wall_time_s"] = raw["wall_time_s"]
    return table


def run_batch(
    points: Sequence[Config],
    *,
    run_to_end: bool = True,
    cancel: _core.CancelToken | None = None,
) -> pd.DataFrame:
    """One row per configuration: runs that may differ in any model, schedule or option field
    (a parameter study's points), in parallel in the core with the GIL released. Points whose
    settled orbits are the same (they differ only after the start) share one shooting solve;
    a point's row does not depend on the other points of the batch.

    Each run goes to its ``t_end_s`` (unless ``run_to_end=False``: to the end of its
    objective window), so ``R_run_um``, the maximum over the whole run, shows a peak after
    the window that ``R_um`` (the window's) cannot. A point that fails is a row with its
    ``status`` (0 ok, 1 invalid input, 2 journal contact, 3 solver failure, 4 cancelled),
    ``status_name`` and ``error``; the others complete. Ctrl-C (or ``cancel``) raises
    :class:`mrsfd.Interrupted` whose ``partial`` is the table so far.

    >>> import mrsfd
    >>> base = mrsfd.Config.article()
    >>> late = base.replace(current=mrsfd.LinearCurrentRamp.drop(11.5, 0.0))
    >>> table = mrsfd.batch.run_batch([base, late])
    >>> [round(r) for r in table["R_um"]], bool(table["R_run_um"][1] > table["R_um"][1])
    ([454, 454], True)
    """
    from mrsfd.config import Config

    if isinstance(points, Config):
        raise _invalid("points", "a Config", "a sequence of mrsfd.Config")
    configs = [_of_type(f"points[{i}]", p, Config) for i, p in enumerate(points)]
    if not isinstance(run_to_end, bool):
        raise _invalid("run_to_end", run_to_end, "true or false")
    dicts = [
        (c.model.to_dict(), c.speed.to_dict(), c.current.to_dict(), c.options.to_dict())
        for c in configs
    ]
    try:
        raw = _core.simulate_batch(dicts, run_to_end, cancel)
    except Interrupted as exc:
        if isinstance(getattr(exc, "partial", None), dict):
            exc.partial = _run_table(exc.partial)
        raise
    return _run_table(raw)


#: The columns of ``run_batch``, in order.
RUN_COLUMNS = (
    "R_um",
    "time_of_max_s",
    "R_run_um",
    "time_of_max_run_s",
    "min_film_thickness_um",
    "time_of_min_film_s",
    "coil_energy_a2s",
    "steps",
    "rejected_steps",
    "rhs_evaluations",
    "film_force_evaluations",
    "run_wall_time_s",
    "status",
    "status_name",
    "error",
)


def _run_table(raw: dict) -> pd.DataFrame:
    um = 1e6
    status = np.asarray(raw["status"], dtype=np.int64)
    table = pd.DataFrame(
        {
            "R_um": raw["max_radial_displacement_m"] * um,
            "time_of_max_s": raw["time_of_max_s"],
            "R_run_um": raw["max_radial_displacement_run_m"] * um,
            "time_of_max_run_s": raw["time_of_max_run_s"],
            "min_film_thickness_um": raw["min_film_thickness_m"] * um,
            "time_of_min_film_s": raw["time_of_min_film_s"],
            "coil_energy_a2s": raw["coil_energy_a2s"],
            "steps": raw["steps"],
            "rejected_steps": raw["rejected_steps"],
            "rhs_evaluations": raw["rhs_evaluations"],
            "film_force_evaluations": raw["film_force_evaluations"],
            "run_wall_time_s": raw["run_wall_time_s"],
            "status": status,
            "status_name": [STATUS[int(s)] for s in status],
            "error": list(raw["message"]),
        },
        columns=list(RUN_COLUMNS),
    )
    table.attrs["wall_time_s"] = raw["wall_time_s"]
    return table
