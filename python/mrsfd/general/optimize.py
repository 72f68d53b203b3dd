"""The current drop (T, ΔT) that minimizes R of a rotor on squeeze film dampers: the
article's evolution method (docs/theory/objective.md §3, run by the core's
``_core.evolution_minimize``) on R(T, ΔT), each iteration's points run up in parallel by
``_core.general_run_batch``. A failed run-up (contact, solver) is +∞ with its message kept.
"""

from __future__ import annotations

import math
import time
from typing import Any

from mrsfd import _core
from mrsfd.errors import Interrupted, SolverError, _as_float, _as_pair, _invalid, _of_type
from mrsfd.general.rotor import RotorModel
from mrsfd.general.run import RotorRunOptions, _output_index
from mrsfd.optimization import OptimizationResult, _box, _count, _history_frame, _iterations_frame
from mrsfd.schedules import CosineRamp, SpeedSchedule

__all__ = ["optimize_rotor"]

_UM = 1e6


def optimize_rotor(
    rotor: RotorModel,
    *,
    speed: SpeedSchedule | None = None,
    psi_deg: float = 0.0,
    start: tuple[float, float] | None = None,
    edges: tuple[float, float] | None = None,
    accuracy: float = 0.025,
    bounds: tuple[tuple[float, float], tuple[float, float]] | None = None,
    run_down: bool = False,
    options: RotorRunOptions | None = None,
    max_evaluations: int = 2000,
    cancel: _core.CancelToken | None = None,
) -> OptimizationResult:
    """The (T, ΔT) of the linear current drop 1 → 0 A (the rise 0 → 1 A with ``run_down``)
    that minimizes R, the peak radial displacement in the window at ``options.output`` (None:
    the largest over the output nodes), for the unbalances turned by ``psi_deg``.

    For a cosine speed ramp (t_0, t_a) the defaults are the article's, scaled: start
    (t_0 + t_a/2, 0.4 t_a), edges (0.4 t_a, 0.4 t_a), bounds T in [t_0 − t_a, t_0 + t_a],
    ΔT in [0, 2 t_a]. Unless ``options.start_time_s`` is set, every candidate starts at the
    box's earliest T (not before 0 s) on one settled orbit under the ramp's first current,
    solved once. Ctrl-C raises ``mrsfd.Interrupted`` with the result so far in
    ``partial``.
    """
    _of_type("rotor", rotor, RotorModel)
    if speed is None:
        speed = CosineRamp.article_run_down() if run_down else CosineRamp.article_run_up()
    _of_type("speed", speed, SpeedSchedule)
    options = (
        RotorRunOptions() if options is None else _of_type("options", options, RotorRunOptions)
    )
    psi = _as_float("psi_deg", psi_deg)
    options = options.replace(record=False, unbalance_phase_deg=psi)
    if isinstance(speed, CosineRamp):
        t0, ta = speed.start_s, speed.duration_s
        start = (t0 + 0.5 * ta, 0.4 * ta) if start is None else start
        edges = (0.4 * ta, 0.4 * ta) if edges is None else edges
        bounds = ((t0 - ta, 0.0), (t0 + ta, 2.0 * ta)) if bounds is None else bounds
    elif start is None or edges is None or bounds is None:
        raise SolverError("give start, edges and bounds unless the speed is a cosine_ramp")
    start, edges, box = _as_pair("start", start), _as_pair("edges", edges), _box(bounds)
    budget = _count("max_evaluations", max_evaluations)
    ramp = (0.0, 1.0) if run_down else (1.0, 0.0)
    rotor_d, speed_d = rotor.to_dict(), speed.to_dict()
    opts = options.to_core(rotor, speed)
    if options.start_time_s is None:
        # Every candidate starts at the earliest T of the box, on one settled orbit under the
        # ramp's first current, solved once (multi-dof.md §16.7): the same start for all, and
        # one settling instead of one per population.
        opts["start_time_s"] = min(box[0][0], opts["start_time_s"])
    elif box[0][0] < opts["start_time_s"]:
        # A drop before the given start would not be under the shared start's current.
        t_start = opts["start_time_s"]
        if box[1][0] <= t_start:
            raise _invalid(
                "bounds", bounds, f"T reaching beyond options.start_time_s = {t_start} s"
            )
        box = ((t_start, box[0][1]), box[1])
        start = (max(start[0], t_start), start[1])
    if opts.get("initial") == "settled":
        held = {"kind": "constant", "current_a": ramp[0]}
        t0 = opts["start_time_s"]
        settle = {**opts, "t_end_s": t0 + 1e-3, "window_s": (t0, t0 + 1e-3), "record": False}
        opts = {
            **{k: v for k, v in opts.items() if k != "initial"},
            "initial_state": list(
                _core.general_run_up(rotor_d, speed_d, held, settle, cancel)["initial_state"]
            ),
        }
    chosen = None if options.output is None else _output_index(rotor, options.output)
    history: list[list[Any]] = []

    def batch(points: Any) -> list[float]:
        cases = [
            (
                {
                    "kind": "linear_ramp",
                    "from_a": ramp[0],
                    "to_a": ramp[1],
                    "start_s": float(p[0]),
                    "duration_s": float(p[1]),
                },
                0.0,
            )
            for p in points
        ]
        values = []
        for p, out in zip(
            points, _core.general_run_batch(rotor_d, speed_d, cases, opts, cancel), strict=True
        ):
            if "error" in out:
                r, status = math.inf, f"{out['kind']}: {out['error']}"
            else:
                window = out["outputs_max_radial_displacement_m"]
                r, status = (max(window) if chosen is None else window[chosen]), "ok"
            history.append([float(p[0]), float(p[1]), r, status])
            values.append(r * _UM)
        return values

    started = time.perf_counter()

    def result(raw: dict[str, Any]) -> OptimizationResult:
        x = raw.get("x")
        unc = raw.get("uncertainty")
        return OptimizationResult(
            T_s=math.nan if x is None else float(x[0]),
            dT_s=math.nan if x is None else float(x[1]),
            R_um=float(raw.get("value", math.inf)),
            psi_deg=psi,
            method="evolution",
            evaluations=len(history),
            termination=str(raw.get("termination", "cancelled")),
            uncertainty_s=None if unc is None else (float(unc[0]), float(unc[1])),
            wall_time_s=time.perf_counter() - started,
            iterations=_iterations_frame("evolution", []),
            history=_history_frame(history),
            bounds=box,
            run_down=run_down,
        )

    try:
        raw = _core.evolution_minimize(
            batch,
            list(start),
            list(edges),
            _as_float("accuracy", accuracy),
            [box[0][0], box[0][1]],
            [box[1][0], box[1][1]],
            budget,
        )
    except Interrupted as exc:
        partial = getattr(exc, "partial", None)
        exc.partial = result(
            {**partial, "termination": "cancelled"} if isinstance(partial, dict) else {}
        )
        raise
    if not any(math.isfinite(h[2]) for h in history):
        raise SolverError(
            f"no point of the search could be run up ({len(history)} tried); the first: "
            f"T = {history[0][0]} s, dT = {history[0][1]} s, {history[0][3]}"
        )
    return result(raw)
