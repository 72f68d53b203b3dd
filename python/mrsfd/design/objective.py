"""The design objective: one value per candidate, from the core's batch (docs/design.md §3).

For a candidate x and each case c of the robust set (an unbalance phase ψ, an acceleration time
t_a, an unbalance size e_T),

    J_c(x) = R_c(x) + W E_c(x),      J(x) = max_c J_c(x),

with R_c the peak radial displacement of the disc over the objective window (``"window"``, the
article's) or over the whole run to t_end (``"run"``: a worse settled vibration at ω₂ after the
window cannot hide), E_c = ∫ I² dt of the actual coil current over the run and W the energy
weight in μm per A² s. A whole population times all cases is one ``run_batch`` call, in
parallel in the core; a failed run (contact, solver) makes J = +∞ and is kept with its message.

Every candidate evaluated is a row of ``history``: its parameters, R over the window and over the
run, E and J per case, the worst case and the value; nothing computed is lost, Ctrl-C included.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from mrsfd.batch import run_batch
from mrsfd.config import Config
from mrsfd.design.families import Family
from mrsfd.errors import Interrupted, InvalidInputError, _as_float, _as_floats, _invalid
from mrsfd.schedules import CosineRamp, CurrentSchedule

__all__ = [
    "OBJECTIVES",
    "ROBUST_KEYS",
    "Case",
    "DesignObjective",
    "DesignProgress",
    "coil_model",
    "parse_robust",
    "robust_cases",
]

#: The objectives of ``mrsfd design --objective``.
OBJECTIVES = ("window", "run")

#: The case parameters of a robust set: the ``robust`` dict's keys, and the CLI's names.
ROBUST_KEYS = {"psi_deg": "psi", "t_a_s": "t_a", "e_T_m": "e_T"}

_UM = 1e6


def parse_robust(text: str) -> tuple[str, tuple[float, ...]]:
    """``NAME=VALUES`` of ``mrsfd design --robust``: ``psi`` (deg), ``t_a`` (s) or ``e_T`` (μm),
    VALUES a comma list or START:STOP:N. Returns the ``robust`` key (``psi_deg``, ``t_a_s``,
    ``e_T_m``) and the values in SI (e_T in m).

    The values follow ``mrsfd.robust.parse_robust_spec``'s rules; e_T is read by that parser
    too (as a phase list, then renamed), so the two commands accept the same VALUES.
    """
    from mrsfd.robust import parse_robust_spec

    name, sep, values = text.partition("=")
    if sep and name.strip() in ("e_T", "rotor.unbalance_eccentricity_um"):
        borrowed = f"psi={values}"
        try:
            _, numbers = parse_robust_spec(borrowed)
        except InvalidInputError as exc:  # the message quotes the text it was given
            raise InvalidInputError(str(exc).replace(repr(borrowed), repr(text))) from None
        if not all(v > 0 for v in numbers):
            raise InvalidInputError(f"bad value in {text!r} (allowed: e_T > 0 μm)")
        return "e_T_m", tuple(v * 1e-6 for v in numbers)
    try:
        key, numbers = parse_robust_spec(text)
    except InvalidInputError as exc:
        message = str(exc)
        if message.startswith("unknown name"):  # add the name only this command knows
            message = message.replace("speed.duration_s)", "speed.duration_s, e_T (in μm))")
        raise InvalidInputError(message) from None
    return key, numbers


@dataclass(frozen=True)
class Case:
    """One case of the robust set; None keeps the base configuration's value."""

    psi_deg: float
    t_a_s: float | None = None
    e_T_m: float | None = None

    def label(self) -> str:
        parts = [f"psi={self.psi_deg:g}"]
        if self.t_a_s is not None:
            parts.append(f"t_a={self.t_a_s:g}")
        if self.e_T_m is not None:
            parts.append(f"e_T={self.e_T_m * _UM:g}")
        return ",".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return {
            "psi_deg": self.psi_deg,
            "t_a_s": self.t_a_s,
            "e_T_um": None if self.e_T_m is None else self.e_T_m * _UM,
        }


def robust_cases(robust: Mapping[str, Sequence[float]] | None, config: Config) -> list[Case]:
    """The cases of a robust set (every combination of its values), or the base case alone."""
    if robust is None:
        return [Case(config.options.unbalance_phase_deg)]
    if not isinstance(robust, Mapping):
        raise _invalid("robust", robust, "a dict with keys psi_deg, t_a_s, e_T_m")
    for key in robust:
        if key not in ROBUST_KEYS:
            raise InvalidInputError(
                f"unknown key robust[{key!r}] (allowed: {', '.join(ROBUST_KEYS)})"
            )
    values: dict[str, tuple[float, ...]] = {}
    for key, given in robust.items():
        numbers = _as_floats(f"robust[{key!r}]", given)
        if not numbers:
            raise InvalidInputError(f"robust[{key!r}] is empty: give at least one value")
        if len(set(numbers)) != len(numbers):
            raise _invalid(f"robust[{key!r}]", given, "distinct values")
        values[key] = numbers
    if "t_a_s" in values and not isinstance(config.speed, CosineRamp):
        raise InvalidInputError(
            f"robust t_a sets the duration of a cosine_ramp speed, but the speed is a "
            f"{config.speed.kind}"
        )
    phases = values.get("psi_deg", (config.options.unbalance_phase_deg,))
    times: tuple[float | None, ...] = values.get("t_a_s", (None,))
    sizes: tuple[float | None, ...] = values.get("e_T_m", (None,))
    return [Case(p, t, e) for p in phases for t in times for e in sizes]


def coil_model(config: Config, coil_time_constant_s: float | None) -> Config:
    """The configuration with the coil's time constant τ_coil set (None: the configuration's).

    τ_coil is the core's ``fluid.coil_time_constant_s``, a first-order lag of the actual current
    behind the commanded one (docs/design.md §4)."""
    if coil_time_constant_s is None:
        return config
    tau = _as_float("coil_time_constant_s", coil_time_constant_s)
    if not (math.isfinite(tau) and tau >= 0):
        raise _invalid("coil_time_constant_s", coil_time_constant_s, "0 or a positive number of s")
    return config.replace(model=config.model.replace(coil_time_constant_s=tau))


@dataclass(frozen=True)
class DesignProgress:
    """A batch of candidates finished: the counts so far and the best value (μm)."""

    evaluations: int
    runs: int
    best_value: float


class DesignObjective:
    """J(x) over a batch of candidates (k × n, one row each), with a history of every one.

    ``run_to_end`` None runs to t_end only when the value needs it (objective ``"run"`` or an
    energy weight); otherwise each run stops at its window's end, which is all R needs, and the
    history's ``R_run_um`` is then the peak up to there.
    """

    def __init__(
        self,
        family: Family,
        config: Config,
        *,
        objective: str = "window",
        energy_weight: float = 0.0,
        cases: Sequence[Case] | None = None,
        run_to_end: bool | None = None,
        on_progress: Callable[[DesignProgress], None] | None = None,
    ) -> None:
        if objective not in OBJECTIVES:
            raise _invalid("objective", objective, "one of " + ", ".join(OBJECTIVES))
        weight = _as_float("energy_weight", energy_weight)
        if not (math.isfinite(weight) and weight >= 0):
            raise _invalid("energy_weight", energy_weight, "0 or a positive number of μm/(A² s)")
        self.family = family
        self.objective = objective
        self.energy_weight = weight
        self.cases = list(cases) if cases is not None else robust_cases(None, config)
        if not self.cases:
            raise InvalidInputError("the robust set has no case")
        self.run_to_end = (
            objective == "run" or weight > 0 if run_to_end is None else bool(run_to_end)
        )
        options = dataclasses.replace(
            config.options, record=False, start_time_s=family.start_time_s
        )
        self.base = config.replace(options=options)
        self._case_configs = [self._case_config(c) for c in self.cases]
        self._rows: list[dict[str, Any]] = []
        self._cache: dict[bytes, float] = {}
        self.on_progress = on_progress
        self.runs = 0
        self.batches = 0
        self.started = time.perf_counter()

    # --- the configurations --------------------------------------------------------------------

    def _case_config(self, case: Case) -> Config:
        config = self.base
        options = dataclasses.replace(config.options, unbalance_phase_deg=case.psi_deg)
        config = config.replace(options=options)
        if case.t_a_s is not None:
            config = config.replace(speed=config.speed.replace(duration_s=case.t_a_s))
        if case.e_T_m is not None:
            config = config.replace(model=config.model.replace(unbalance_eccentricity_m=case.e_T_m))
        return config

    def configs(self, schedule: CurrentSchedule) -> list[Config]:
        """One configuration per case, running ``schedule``."""
        return [c.replace(current=schedule) for c in self._case_configs]

    # --- evaluation ----------------------------------------------------------------------------

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """J at each row of ``points`` (a k × n array, or one point); +∞ outside the box."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        values = np.full(len(points), math.inf)
        todo: list[int] = []
        schedules: list[CurrentSchedule] = []
        for i, x in enumerate(points):
            key = x.tobytes()
            if key in self._cache:
                values[i] = self._cache[key]
            elif self._inside(x):
                todo.append(i)
                schedules.append(self.family.schedule(x))
            else:  # as the core's executor: not run, +∞ (docs/theory/objective.md §4)
                self._cache[key] = math.inf
        if not todo:
            return values
        self.batches += 1
        try:
            table = self._run_batch(schedules)
        except Interrupted as exc:
            partial = getattr(exc, "partial", None)
            if isinstance(partial, pd.DataFrame):  # keep the candidates whose runs all ended
                self._record(points, todo, schedules, partial, complete_only=True)
            raise
        for i, value in zip(todo, self._record(points, todo, schedules, table), strict=True):
            values[i] = value
        if self.on_progress is not None:
            best = self.best()
            self.on_progress(
                DesignProgress(
                    evaluations=self.evaluations,
                    runs=self.runs,
                    best_value=math.inf if best is None else best["value"],
                )
            )
        return values

    def _run_batch(self, schedules: list[CurrentSchedule]) -> pd.DataFrame:
        """Every schedule on every case, one table row per run in that order (the columns of
        ``run_batch``: status, status_name, R_um, R_run_um, coil_energy_a2s, error). Another
        rotor model overrides this (``mrsfd.general.design``)."""
        configs = [c for s in schedules for c in self.configs(s)]
        return run_batch(configs, run_to_end=self.run_to_end)

    def _inside(self, x: np.ndarray) -> bool:
        f = self.family
        return bool(np.all(np.isfinite(x)) and np.all(x >= f.lower) and np.all(x <= f.upper))

    def _record(
        self,
        points: np.ndarray,
        todo: list[int],
        schedules: list[CurrentSchedule],
        table: pd.DataFrame,
        complete_only: bool = False,
    ) -> list[float]:
        n = len(self.cases)
        out = []
        for j, i in enumerate(todo):
            rows = table.iloc[j * n : (j + 1) * n]
            if complete_only and (rows["status"] == 4).any():
                continue
            self.runs += n
            row, value = self._row(points[i], schedules[j], rows)
            self._rows.append(row)
            self._cache[points[i].tobytes()] = value
            out.append(value)
        return out

    def _row(
        self, x: np.ndarray, schedule: CurrentSchedule, rows: pd.DataFrame
    ) -> tuple[dict[str, Any], float]:
        row: dict[str, Any] = {"evaluation": len(self._rows) + 1, "batch": self.batches}
        row.update(self.family.parameters(x))
        worst_r = worst_run = worst_j = -math.inf
        errors: list[str] = []
        for case, (_, r) in zip(self.cases, rows.iterrows(), strict=True):
            label = case.label()
            ok = int(r["status"]) == 0
            r_win = float(r["R_um"]) if ok else math.inf
            r_run = float(r["R_run_um"]) if ok else math.inf
            energy = float(r["coil_energy_a2s"]) if ok else math.nan
            peak = r_win if self.objective == "window" else r_run
            j = peak + self.energy_weight * energy if self.energy_weight > 0 else peak
            if not ok:
                j = math.inf
                errors.append(f"{label}: {r['status_name']}: {r['error']}")
            row[f"R_um[{label}]"] = r_win
            row[f"R_run_um[{label}]"] = r_run
            row[f"coil_energy_a2s[{label}]"] = energy
            row[f"J_um[{label}]"] = j
            worst_r, worst_run = max(worst_r, r_win), max(worst_run, r_run)
            worst_j = max(worst_j, j)
        row["worst_case_R_um"] = worst_r
        row["worst_case_R_run_um"] = worst_run
        row["value"] = worst_j
        row["status"] = "ok" if not errors else "failed"
        row["error"] = "; ".join(errors)
        return row, worst_j

    # --- what was computed ---------------------------------------------------------------------

    @property
    def evaluations(self) -> int:
        """Candidates evaluated (each ``len(cases)`` runs); repeats and out-of-box points free."""
        return len(self._rows)

    def history(self) -> pd.DataFrame:
        """Every candidate evaluated, in order (the columns of ``_row``)."""
        table = pd.DataFrame(self._rows)
        table.attrs["cases"] = [c.to_dict() for c in self.cases]
        table.attrs["run_to_end"] = self.run_to_end
        return table

    def best(self) -> dict[str, Any] | None:
        """The history row with the least value (the first of ties), or None."""
        finite = [r for r in self._rows if math.isfinite(r["value"])]
        return min(finite, key=lambda r: r["value"]) if finite else None

    def settings(self) -> dict[str, Any]:
        return {
            "objective": self.objective,
            "energy_weight_um_per_a2s": self.energy_weight,
            "cases": [c.to_dict() for c in self.cases],
            "run_to_end": self.run_to_end,
            "start_time_s": self.base.options.start_time_s,
        }
