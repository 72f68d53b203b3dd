"""Schedule design on a rotor of many DOFs (docs/design.md, docs/rotors.md §4): the families
of ``mrsfd.design`` fixed in advance (``linear``, ``pwl``, ``pchip``, ``speed``: a feedback law
is not run on the general rotor yet), the window or whole-run objective, the worst case over
unbalance phases, and its optimizers (evolution, Nelder–Mead, DIRECT, CMA-ES), each population
times the phases one parallel batch of run-ups from one settled start.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.config import Config
from mrsfd.design.families import make_family
from mrsfd.design.objective import Case, DesignObjective
from mrsfd.design.optimizers import METHODS, minimize
from mrsfd.errors import InvalidInputError, _as_floats, _invalid, _of_type
from mrsfd.general.rotor import RotorModel
from mrsfd.general.run import RotorRunOptions, RotorRunResult, simulate_rotor
from mrsfd.schedules import CosineRamp, CurrentSchedule

__all__ = ["RotorDesignResult", "design_rotor"]

_UM = 1e6


class _RotorObjective(DesignObjective):
    """The design objective with the general rotor's batch in place of the Jeffcott core's."""

    def __init__(
        self,
        family: Any,
        rotor: RotorModel,
        speed: CosineRamp,
        options: dict,
        phases: Sequence[float],
        objective: str,
    ) -> None:
        super().__init__(
            family,
            Config.article().replace(speed=speed),
            objective=objective,
            cases=[Case(psi) for psi in phases],
            run_to_end=objective == "run",
        )
        self._rotor, self._speed = rotor.to_dict(), speed.to_dict()
        # One settled start per phase under the family's initial current, solved once and
        # shared by every population (multi-dof.md §16.7).
        t0 = options["start_time_s"]
        held = {"kind": "constant", "current_a": float(getattr(family, "initial_a", 1.0))}
        self._options = []
        for psi in phases:
            phase = {**options, "unbalance_phase_deg": psi}
            settle = {**phase, "t_end_s": t0 + 1e-3, "window_s": (t0, t0 + 1e-3)}
            state = _core.general_run_up(self._rotor, self._speed, held, settle)["initial_state"]
            phase.pop("initial", None)
            self._options.append({**phase, "initial_state": list(state)})

    def _run_batch(self, schedules: list[CurrentSchedule]) -> pd.DataFrame:
        cases = [(s.to_dict(), 0.0) for s in schedules]
        per_phase = [
            _core.general_run_batch(self._rotor, self._speed, cases, o) for o in self._options
        ]
        rows = []
        for i in range(len(schedules)):  # schedule by schedule, the phases inside
            for out in per_phase:
                o = out[i]
                if "error" in o:
                    rows.append(
                        {
                            "status": 1,
                            "status_name": o["kind"],
                            "R_um": math.nan,
                            "R_run_um": math.nan,
                            "coil_energy_a2s": math.nan,
                            "error": o["error"],
                        }
                    )
                else:
                    rows.append(
                        {
                            "status": 0,
                            "status_name": "ok",
                            "R_um": max(o["outputs_max_radial_displacement_m"]) * _UM,
                            "R_run_um": max(o["outputs_max_radial_displacement_run_m"]) * _UM,
                            "coil_energy_a2s": math.nan,
                            "error": "",
                        }
                    )
        return pd.DataFrame(rows)


@dataclass(frozen=True, eq=False)
class RotorDesignResult:
    """The best schedule of the family, its value (the worst case over the phases, μm) and
    every candidate evaluated."""

    family: str
    method: str
    schedule: CurrentSchedule
    parameters: dict[str, float]
    value_um: float
    evaluations: int
    termination: str
    wall_time_s: float
    history: pd.DataFrame
    #: The best schedule rerun at the first phase, from the same start.
    check: RotorRunResult

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "family": self.family,
            "method": self.method,
            "schedule": self.schedule.to_dict(),
            "parameters": self.parameters,
            "value_um": self.value_um,
            "R_um": self.check.R_um,
            "evaluations": self.evaluations,
            "termination": self.termination,
            "wall_time_s": self.wall_time_s,
        }


def design_rotor(
    rotor: RotorModel,
    family: str = "pwl",
    *,
    speed: CosineRamp,
    knots: int = 3,
    psi_deg: Sequence[float] = (0.0,),
    objective: str = "window",
    method: str = "cma",
    max_evaluations: int = 200,
    max_rate_a_per_s: float | None = None,
    start: Sequence[float] | None = None,
    seed: int = 0,
    options: RotorRunOptions | None = None,
) -> RotorDesignResult:
    """The best schedule of ``family`` for ``rotor`` through ``speed``: the worst case over
    ``psi_deg`` of R over the window (``objective="window"``) or the whole run (``"run"``).
    Every candidate starts at the family's start (the acceleration less its duration, as
    ``mrsfd.design``) on one settled orbit at 1 A per phase."""
    started = time.perf_counter()
    _of_type("rotor", rotor, RotorModel)
    _of_type("speed", speed, CosineRamp)
    if family == "feedback":
        raise _invalid(
            "family",
            family,
            "linear, pwl, pchip or speed (no feedback law on the general rotor yet)",
        )
    if method not in METHODS:
        raise _invalid("method", method, "one of " + ", ".join(METHODS))
    phases = _as_floats("psi_deg", list(np.atleast_1d(psi_deg)))
    if not phases:
        raise InvalidInputError("invalid psi_deg: [] (allowed: at least one phase)")
    options = (
        RotorRunOptions() if options is None else _of_type("options", options, RotorRunOptions)
    )
    fam = make_family(family, speed, knots=knots, max_rate_a_per_s=max_rate_a_per_s)
    run = options.replace(start_time_s=fam.start_time_s, record=False)
    core = run.to_core(rotor, speed)
    goal = _RotorObjective(fam, rotor, speed, core, phases, objective)
    # The family's default start is the article's optimum, placed in its box for the
    # article's run-up: clipped into this one's.
    x0 = np.clip(fam.start(), fam.lower, fam.upper) if start is None else fam.check(start)
    search = minimize(
        method,
        goal,
        x0,
        fam.lower,
        fam.upper,
        names=fam.names,
        max_evaluations=max_evaluations,
        seed=seed,
    )
    schedule = fam.schedule(search.x)
    check = simulate_rotor(
        rotor, speed=speed, current=schedule, options=run.replace(unbalance_phase_deg=phases[0])
    )
    return RotorDesignResult(
        family=fam.name,
        method=method,
        schedule=schedule,
        parameters=fam.parameters(search.x),
        value_um=float(search.value),
        evaluations=search.evaluations,
        termination=search.termination,
        wall_time_s=time.perf_counter() - started,
        history=goal.history(),
        check=check,
    )
