"""Many evaluations of the objective R(T, ΔT, ψ) at once (SPEC §6), in parallel in the core.

Inside a batch a failure is a value: every point gets a ``status`` (0 ok, 1 invalid input,
2 journal contact, 3 solver failure) and a ``message``; the points that succeeded are kept.
The result is a plain pandas DataFrame, ready for Parquet or a Dask sweep::

    >>> import mrsfd
    >>> table = mrsfd.evaluate_batch(start_s=[10.5, 10.67], duration_s=[0.6, 0.0])
    >>> [round(r) for r in table["R_um"]]
    [396, 657]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.model import Model
from mrsfd.schedules import CosineRamp, SpeedSchedule
from mrsfd.simulation import SimulationOptions

STATUS = {0: "ok", 1: "invalid input", 2: "contact", 3: "solver failure"}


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
) -> pd.DataFrame:
    """R for each point (T = ``start_s``, ΔT = ``duration_s``, ψ) of a linear current ramp
    from ``from_a`` to ``to_a`` (default the article's drop 1 A → 0 A; ``from_a=0, to_a=1``
    is the run-down rise).

    The core evaluates the points in parallel with the GIL released; points with the same ψ
    share one settled-orbit solve. Unless ``run_to_end``, each run stops at the end of the
    objective window, which is all R needs (``R_run_um`` is then the maximum up to there).
    """
    model = Model() if model is None else model
    speed = CosineRamp.article_run_up() if speed is None else speed
    options = SimulationOptions(record=False) if options is None else options
    t = np.ascontiguousarray(start_s, dtype=float).ravel()
    dt = np.ascontiguousarray(duration_s, dtype=float).ravel()
    psi = np.ascontiguousarray(np.broadcast_to(unbalance_phase_deg, t.shape), dtype=float)
    raw = _core.evaluate_batch(
        model.to_dict(),
        speed.to_dict(),
        (float(from_a), float(to_a)),
        t,
        dt,
        psi,
        options.to_dict(),
        run_to_end,
    )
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
