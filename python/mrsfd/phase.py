"""Every unbalance phase, and a control that does not depend on it (docs/theory/objective.md §7,
docs/theory/phase-independent.md).

``optimize_phases`` runs the optimization for several ψ in parallel (the core releases the GIL).
``phase_independent`` is the article's procedure: record, for the reference phase, the disc
position (y, z) at the start of the acceleration, the speed at which the current ramp starts,
and ΔT; for another phase start the acceleration when the disc passes that (y, z) on its
settled orbit, start the current ramp when ω reaches that speed, keep ΔT. Both peaks agree.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

import pandas as pd

from mrsfd import _core
from mrsfd.errors import Interrupted, InvalidInputError, _as_float, _as_int, _invalid
from mrsfd.model import Model
from mrsfd.optimization import OptimizationResult, optimize
from mrsfd.results import SimulationResult
from mrsfd.schedules import ConstantCurrent, ConstantSpeed, CosineRamp, LinearCurrentRamp
from mrsfd.simulation import simulate

__all__ = [
    "PhaseIndependentResult",
    "PhaseSweep",
    "optimize_phases",
    "phase_independent",
    "ramp_speed",
    "ramp_time",
]

#: The article's phases (docs/theory/objective.md §7).
ARTICLE_PHASES_DEG = (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)


@dataclass(frozen=True, eq=False)
class PhaseSweep:
    """The optimum for each ψ."""

    results: tuple[OptimizationResult, ...]

    @property
    def table(self) -> pd.DataFrame:
        """psi_deg, T_s, dT_s, R_um, evaluations, wall_time_s (one row per ψ)."""
        return pd.DataFrame(
            [
                {
                    "psi_deg": r.psi_deg,
                    "T_s": r.T_s,
                    "dT_s": r.dT_s,
                    "R_um": r.R_um,
                    "evaluations": r.evaluations,
                    "wall_time_s": r.wall_time_s,
                }
                for r in self.results
            ]
        )

    @property
    def best(self) -> OptimizationResult:
        """The phase whose optimum R is smallest (the reference case of
        docs/theory/phase-independent.md §2)."""
        return min(self.results, key=lambda r: r.R_um)


def optimize_phases(
    psi_deg: Sequence[float] = ARTICLE_PHASES_DEG,
    *,
    max_workers: int = 2,
    on_done: Callable[[OptimizationResult], None] | None = None,
    **kwargs: Any,
) -> PhaseSweep:
    """``optimize`` for each ψ, in parallel threads; keyword arguments go to ``optimize``.

    ``on_done`` is called (from the worker thread) with each result as it finishes.
    """
    if isinstance(psi_deg, (str, bytes)):
        raise _invalid("psi_deg", psi_deg, "a sequence of numbers")
    phases = [_as_float(f"psi_deg[{i}]", p) for i, p in enumerate(psi_deg)]
    if not phases:
        raise InvalidInputError("psi_deg is empty: give at least one phase")
    workers = _as_int("max_workers", max_workers)
    if workers < 1:
        raise _invalid("max_workers", workers, "at least 1")
    # One token for every thread: Ctrl-C reaches only this (the main) thread, which raises it.
    token = _core.CancelToken()
    finished: dict[int, OptimizationResult] = {}

    def one(i: int, psi: float) -> OptimizationResult:
        result = optimize(psi_deg=psi, cancel=token, **kwargs)
        finished[i] = result
        if on_done is not None:
            on_done(result)
        return result

    pool = ThreadPoolExecutor(max_workers=workers)
    try:
        futures = [pool.submit(one, i, psi) for i, psi in enumerate(phases)]
        # Wait in short slices: the kernel may hand SIGINT to a worker thread, and a main
        # thread blocked without a timeout would then never run the Python handler.
        while True:
            pending = wait(futures, timeout=0.05, return_when=FIRST_EXCEPTION).not_done
            failed = [f.exception() for f in futures if f.done() and f.exception()]
            if failed:  # the first failure ends the sweep (the others are cancelled below)
                raise failed[0]
            if not pending:
                return PhaseSweep(tuple(f.result() for f in futures))
    except KeyboardInterrupt:
        token.cancel()
        pool.shutdown(wait=True, cancel_futures=True)
        done = PhaseSweep(tuple(finished[i] for i in sorted(finished)))
        error = Interrupted(f"interrupted: {len(done.results)} of {len(phases)} phases finished")
        error.partial = done
        raise error from None
    except BaseException:
        token.cancel()  # one phase failed: the others need not run to the end
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        pool.shutdown(wait=True)


def ramp_speed(speed: CosineRamp, t_s: float) -> float:
    """ω(t) of the 1 − cos ramp (docs/theory/schedules.md §1)."""
    x = min(max((t_s - speed.start_s) / speed.duration_s, 0.0), 1.0)
    return speed.from_rad_s + (speed.to_rad_s - speed.from_rad_s) * (1 - math.cos(math.pi * x)) / 2


def ramp_time(speed: CosineRamp, omega_rad_s: float) -> float:
    """The time at which the 1 − cos ramp reaches ω (the inverse of ``ramp_speed``)."""
    fraction = (omega_rad_s - speed.from_rad_s) / (speed.to_rad_s - speed.from_rad_s)
    fraction = min(max(fraction, 0.0), 1.0)
    return speed.start_s + speed.duration_s * math.acos(1.0 - 2.0 * fraction) / math.pi


@dataclass(frozen=True, eq=False)
class PhaseIndependentResult:
    """The reference quantities (docs/theory/phase-independent.md §2) and both peaks."""

    reference_psi_deg: float
    #: The disc position at the start of the reference acceleration, μm.
    reference_y_um: float
    reference_z_um: float
    #: ω at which the reference current ramp starts.
    trigger_speed_rad_s: float
    dT_s: float
    reference_R_um: float
    check_psi_deg: float
    #: t0': when the checked phase's disc passes (y_ref, z_ref), i.e. its acceleration starts.
    check_start_time_s: float
    check_R_um: float
    #: The start of the checked phase's current ramp (when ω reaches the trigger speed).
    check_ramp_start_s: float
    reference_T_s: float
    #: The passage's miss distance (how close the orbit comes to (y_ref, z_ref)), μm.
    passage_miss_um: float
    reference: SimulationResult
    check: SimulationResult
    #: The phase sweep that picked the reference (None when the reference was given).
    sweep: PhaseSweep | None = None

    @property
    def relative_difference(self) -> float:
        return abs(self.check_R_um - self.reference_R_um) / self.reference_R_um

    def to_json_dict(self) -> dict[str, Any]:
        out = {
            "reference_psi_deg": self.reference_psi_deg,
            "reference_y_um": self.reference_y_um,
            "reference_z_um": self.reference_z_um,
            "trigger_speed_rad_s": self.trigger_speed_rad_s,
            "dT_s": self.dT_s,
            "reference_R_um": self.reference_R_um,
            "check_psi_deg": self.check_psi_deg,
            "check_start_time_s": self.check_start_time_s,
            "check_R_um": self.check_R_um,
            "reference_T_s": self.reference_T_s,
            "check_ramp_start_s": self.check_ramp_start_s,
            "passage_miss_um": self.passage_miss_um,
            "relative_difference": self.relative_difference,
        }
        if self.sweep is not None:
            out["sweep"] = self.sweep.table.to_dict(orient="records")
        return out


def phase_independent(
    model: Model | None = None,
    *,
    reference_psi_deg: float | None = None,
    check_psi_deg: float = 90.0,
    speed: CosineRamp | None = None,
    run_down: bool = False,
    sweep_psi_deg: Sequence[float] = ARTICLE_PHASES_DEG,
    **kwargs: Any,
) -> PhaseIndependentResult:
    """The phase-independent procedure of docs/theory/phase-independent.md §2, demonstrated on
    ``check_psi_deg``.

    Without ``reference_psi_deg`` the phases ``sweep_psi_deg`` are optimized and the one with
    the smallest optimum R is the reference; otherwise only the reference phase is optimized.
    Further keyword arguments go to ``optimize``.
    """
    model = Model() if model is None else model
    if speed is None:
        speed = CosineRamp.article_run_down() if run_down else CosineRamp.article_run_up()
    if not isinstance(speed, CosineRamp):
        raise InvalidInputError(
            f"the phase-independent procedure needs a cosine_ramp speed, not {speed.kind}"
        )
    sweep = None
    if reference_psi_deg is None:
        sweep = optimize_phases(
            sweep_psi_deg, model=model, speed=speed, run_down=run_down, **kwargs
        )
        best = sweep.best
    else:
        best = optimize(model, psi_deg=reference_psi_deg, speed=speed, run_down=run_down, **kwargs)
    from_a, to_a = (0.0, 1.0) if run_down else (1.0, 0.0)
    t0, ta = speed.start_s, speed.duration_s
    if best.T_s < t0:
        # the current would change before the acceleration: the disc is then not on its
        # settled orbit at t0, and no speed can trigger the ramp
        # (docs/theory/phase-independent.md §4: T >= t0)
        raise InvalidInputError(
            f"the reference optimum (psi = {best.psi_deg:g} deg) starts the current ramp at "
            f"T = {best.T_s:.4f} s, before the acceleration at t0 = {t0:g} s: the "
            "phase-independent triggers need T >= t0 (use the evolution method or bounds "
            "with T >= t0)"
        )
    reference = simulate(
        model,
        speed=speed,
        current=LinearCurrentRamp(from_a=from_a, to_a=to_a, start_s=best.T_s, duration_s=best.dT_s),
        unbalance_phase_deg=best.psi_deg,
        window_s=(t0, t0 + ta),
    )
    y_ref, z_ref = (float(v) for v in reference.initial_state[:2])
    trigger = ramp_speed(speed, best.T_s)
    # (i) the acceleration starts when the disc passes (y_ref, z_ref) on its settled orbit
    t0_check, miss = _core.passage_time(
        model.to_dict(),
        ConstantSpeed(speed.from_rad_s).to_dict(),
        ConstantCurrent(from_a).to_dict(),
        float(check_psi_deg),
        (y_ref, z_ref),
        float(t0),
    )
    shifted = CosineRamp(
        from_rad_s=speed.from_rad_s, to_rad_s=speed.to_rad_s, start_s=t0_check, duration_s=ta
    )
    # (ii) the current ramp starts when ω reaches the trigger speed; a ramp that starts after
    # the acceleration has no speed to trigger on, and keeps its offset in time
    if t0 < best.T_s < t0 + ta:
        ramp_start = ramp_time(shifted, trigger)
    else:
        ramp_start = best.T_s + (t0_check - t0)
    check = simulate(
        model,
        speed=shifted,
        current=LinearCurrentRamp(
            from_a=from_a, to_a=to_a, start_s=ramp_start, duration_s=best.dT_s
        ),
        unbalance_phase_deg=float(check_psi_deg),
        window_s=(t0_check, t0_check + ta),
        start_time_s=t0,
        t_end_s=max(13.0, t0_check + ta + 1.0),
    )
    return PhaseIndependentResult(
        reference_psi_deg=best.psi_deg,
        reference_y_um=y_ref * 1e6,
        reference_z_um=z_ref * 1e6,
        trigger_speed_rad_s=trigger,
        dT_s=best.dT_s,
        reference_R_um=reference.max_radial_displacement * 1e6,
        check_psi_deg=float(check_psi_deg),
        check_start_time_s=float(t0_check),
        check_R_um=check.max_radial_displacement * 1e6,
        check_ramp_start_s=ramp_start,
        reference_T_s=best.T_s,
        passage_miss_um=float(miss) * 1e6,
        reference=reference,
        check=check,
        sweep=sweep,
    )
