"""The nonlinear frequency response of a rotor on dampers (docs/theory/multi-dof.md §18): the
settled orbit at each constant speed under a held current, its peak radial displacement at
every output node and the thinnest film at every damper.

Each speed is settled from rest on its own (no continuation along the speed, unlike the
Jeffcott rotor's ``mrsfd.frequency_response``), in parallel; a speed that does not settle is
a row with its status, the others are kept.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.errors import Interrupted, _as_floats, _of_type
from mrsfd.general.rotor import RotorModel
from mrsfd.general.run import RotorRunOptions
from mrsfd.schedules import ConstantCurrent, ConstantSpeed, CurrentSchedule

__all__ = ["steady_response_rotor"]

_UM = 1e6


def steady_response_rotor(
    rotor: RotorModel,
    speeds_rad_s: Any,
    current: CurrentSchedule | None = None,
    options: RotorRunOptions | None = None,
    cancel: _core.CancelToken | None = None,
) -> pd.DataFrame:
    """One row per speed: ``speed_rad_s``, ``R_um`` (the largest over the output nodes),
    ``R_<node>_um`` per output node, ``min_film_<node>_um`` per damper node,
    ``spectral_radius`` (the largest |Floquet multiplier| of the settled orbit) and ``stable``
    (it below 1; None from rest), ``status`` ("ok" or the error). ``current`` (default 1 A)
    is held at its value at ``options.start_time_s`` (default 0 s). ``options.initial``
    "settled" (the default) is the settled orbit (§16.7); "rest", the advice of a settling
    that fails, is the last period of a run from rest at the speed up to
    ``options.t_end_s`` (not checked to repeat: give the structure time to ring down).
    Ctrl-C (or ``cancel``) raises ``mrsfd.Interrupted`` whose ``partial`` is the table of the
    speeds that finished."""
    _of_type("rotor", rotor, RotorModel)
    current = ConstantCurrent(1.0) if current is None else current
    _of_type("current", current, CurrentSchedule)
    options = RotorRunOptions() if options is None else options
    _of_type("options", options, RotorRunOptions)
    speeds = _as_floats("speeds_rad_s", list(np.atleast_1d(speeds_rad_s)))
    held = options.replace(start_time_s=options.start_time_s or 0.0, record=False)
    core_options = held.to_core(rotor, ConstantSpeed(speeds[0] if speeds else 1.0))
    try:
        raw = _core.general_steady_response(
            rotor.to_dict(), list(speeds), current.to_dict(), core_options, cancel
        )
    except Interrupted as exc:  # the table of the speeds that finished, as for a sweep
        partial = getattr(exc, "partial", None)
        if isinstance(partial, list):
            done = [p for p in partial if p.get("kind") != "Interrupted"]
            exc.partial = _table(rotor, done)
        raise
    return _table(rotor, raw)


def _table(rotor: RotorModel, raw: list[dict[str, Any]]) -> pd.DataFrame:
    outputs = list(rotor.outputs)  # type: ignore[arg-type]
    dampers = [d.node for d in rotor.dampers]
    rows = []
    for point in raw:
        row: dict[str, Any] = {"speed_rad_s": point["speed_rad_s"]}
        if "error" in point:
            row["R_um"] = math.nan
            row.update({f"R_{k}_um": math.nan for k in outputs})
            row.update({f"min_film_{k}_um": math.nan for k in dampers})
            row["spectral_radius"] = math.nan
            row["stable"] = None
            row["status"] = f"{point['kind']}: {point['error']}"
        else:
            r = point["outputs_max_radial_displacement_m"]
            row["R_um"] = max(r) * _UM
            row.update({f"R_{k}_um": v * _UM for k, v in zip(outputs, r, strict=True)})
            films = point["min_film_thickness_m"]
            row.update({f"min_film_{k}_um": v * _UM for k, v in zip(dampers, films, strict=True)})
            multipliers = point.get("floquet_multipliers")
            # The largest |μ| of the orbit's monodromy (docs/theory/multi-dof.md §18); none for
            # the last period of a run from rest, which is not shown to repeat.
            row["spectral_radius"] = (
                max(math.hypot(re, im) for re, im in multipliers) if multipliers else math.nan
            )
            row["stable"] = point.get("stable")
            row["status"] = "ok"
        rows.append(row)
    return pd.DataFrame(rows)
