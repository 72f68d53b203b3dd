"""Sweeps of the current drop and the unbalance phase on a rotor of many DOFs (docs/rotors.md
§4): R(T, ΔT, ψ) over a grid, random or Latin-hypercube design of ``T``, ``dT``, ``psi`` (the
designs and their syntax are ``mrsfd.sweep``'s, docs/sweeps.md), run in chunks of parallel
run-ups. A point that fails is a row with its status and message; Ctrl-C raises
``mrsfd.Interrupted`` with the finished rows in ``partial``. The rows have the columns that
``mrsfd.plot_landscape`` draws.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import pandas as pd

from mrsfd import _core
from mrsfd.config import Config
from mrsfd.errors import Interrupted, InvalidInputError, _as_int, _of_type
from mrsfd.general.rotor import RotorModel
from mrsfd.general.run import RotorRunOptions
from mrsfd.schedules import CosineRamp, SpeedSchedule
from mrsfd.sweep.design import Design

__all__ = ["sweep_rotor"]

#: The parameters a rotor sweep takes: the drop and the phase, by their sweep names.
_FIELDS = {
    "current.start_s": "T",
    "current.duration_s": "dT",
    "simulation.unbalance_phase_deg": "psi",
}
_UM = 1e6


def sweep_rotor(
    rotor: RotorModel,
    params: Mapping[str, Any],
    *,
    speed: SpeedSchedule | None = None,
    options: RotorRunOptions | None = None,
    design: str = "grid",
    samples: int | None = None,
    seed: int | None = None,
    chunk_size: int = 64,
    cancel: _core.CancelToken | None = None,
) -> pd.DataFrame:
    """One row per point of the design of ``params`` (``T``, ``dT``, ``psi``: the drop 1 → 0 A
    and the unbalance phase; absent ones take T = the ramp's middle, ΔT = 0.4 of it, ψ = 0):
    ``point``, the parameters, ``R_um`` (window, largest over the outputs), ``R_run_um``,
    ``R_<node>_um`` per output node, ``min_film_um``, ``status`` (0 ok, 1 failed), ``error``.
    Every point starts at the earliest T of the design (not after the ramp's start) on the
    settled orbit at 1 A of its phase, one per phase."""
    _of_type("rotor", rotor, RotorModel)
    speed = CosineRamp.article_run_up() if speed is None else speed
    _of_type("speed", speed, SpeedSchedule)
    options = RotorRunOptions() if options is None else options
    _of_type("options", options, RotorRunOptions)
    chunk_size = _as_int("chunk_size", chunk_size)
    if chunk_size < 1:
        raise InvalidInputError(f"invalid chunk_size: {chunk_size} (allowed: ≥ 1)")
    built = Design.build(params, Config.article(), design=design, samples=samples, seed=seed)
    names = []
    for p in built.parameters:
        if p.field not in _FIELDS:
            raise InvalidInputError(
                f"invalid parameter {p.name}: a rotor sweep takes T, dT and psi (the drop and "
                f"the unbalance phase); change the rotor itself for the others"
            )
        names.append(_FIELDS[p.field])
    t0, ta = (speed.start_s, speed.duration_s) if isinstance(speed, CosineRamp) else (0.0, 1.0)
    points = [
        {"T": t0 + 0.5 * ta, "dT": 0.4 * ta, "psi": 0.0, **dict(zip(names, values, strict=True))}
        for values in built.values
    ]
    start = options.start_time_s
    if start is None:
        start = max(0.0, min([t0, *(p["T"] for p in points)]))
    core_options = options.replace(start_time_s=start, record=False).to_core(rotor, speed)
    rotor_d, speed_d = rotor.to_dict(), speed.to_dict()
    outputs = list(rotor.outputs)  # type: ignore[arg-type]
    rows: list[dict[str, Any]] = []
    try:
        for first in range(0, len(points), chunk_size):
            chunk = points[first : first + chunk_size]
            cases = [
                (
                    {
                        "kind": "linear_ramp",
                        "from_a": 1.0,
                        "to_a": 0.0,
                        "start_s": p["T"],
                        "duration_s": p["dT"],
                    },
                    math.radians(p["psi"]),
                )
                for p in chunk
            ]
            out = _core.general_run_batch(rotor_d, speed_d, cases, core_options, cancel)
            rows += [
                _row(first + i, p, o, names, outputs)
                for i, (p, o) in enumerate(zip(chunk, out, strict=True))
            ]
    except Interrupted as exc:
        partial = getattr(exc, "partial", None)
        if isinstance(partial, list):
            done = [o for o in partial if "error" not in o or o.get("kind") != "Interrupted"]
            rows += [
                _row(len(rows) + i, points[len(rows) + i], o, names, outputs)
                for i, o in enumerate(done)
            ]
        exc.partial = pd.DataFrame(rows)
        raise
    return pd.DataFrame(rows)


def _row(
    point: int, p: dict[str, float], out: dict[str, Any], names: list[str], outputs: list[int]
) -> dict[str, Any]:
    row: dict[str, Any] = {"point": point, **{n: p[n] for n in names}}
    if "error" in out:
        row.update({"R_um": math.nan, "R_run_um": math.nan, "min_film_um": math.nan})
        row.update({f"R_{k}_um": math.nan for k in outputs})
        row.update({"status": 1, "error": f"{out['kind']}: {out['error']}"})
        return row
    window = out["outputs_max_radial_displacement_m"]
    row["R_um"] = max(window) * _UM
    row["R_run_um"] = max(out["outputs_max_radial_displacement_run_m"]) * _UM
    row.update({f"R_{k}_um": v * _UM for k, v in zip(outputs, window, strict=True)})
    row["min_film_um"] = min(out["min_film_thickness_m"]) * _UM
    row.update({"status": 0, "error": ""})
    return row
