"""The phase-independent procedure on a rotor of many DOFs (docs/theory/phase-independent.md
§2, docs/rotors.md §4): the reference phase's optimum drop (T, ΔT) is turned into triggers on
measured quantities — the acceleration starts when the chosen node passes the position it had
at the reference's start, the current drop when the speed reaches the reference's ω(T) — and
checked on another unbalance phase.

The settled orbit at constant speed is a function of the unbalance angle: every unbalance
turned by the same ψ, the node passes each point of its orbit once per revolution, and a run
started there is the reference run shifted in time. The passage is found on a recorded period
of the checked phase's settled orbit, refined between steps on the straight chord.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrsfd.errors import InvalidInputError, _as_float, _as_int, _of_type
from mrsfd.general.optimize import optimize_rotor
from mrsfd.general.rotor import RotorModel
from mrsfd.general.run import RotorRunOptions, RotorRunResult, simulate_rotor
from mrsfd.optimization import OptimizationResult
from mrsfd.phase import ramp_speed, ramp_time
from mrsfd.schedules import ConstantCurrent, ConstantSpeed, CosineRamp, LinearCurrentRamp

__all__ = ["RotorPhaseIndependentResult", "phase_independent_rotor"]


@dataclass(frozen=True, eq=False)
class RotorPhaseIndependentResult:
    """The reference quantities and both peaks (R at the model's outputs, μm)."""

    node: int
    reference_psi_deg: float
    reference_T_s: float
    dT_s: float
    #: The node's position at the start of the reference acceleration, μm.
    reference_y_um: float
    reference_z_um: float
    #: ω(T) of the reference: the check's drop starts when its speed reaches it.
    trigger_speed_rad_s: float
    reference_R_um: float
    check_psi_deg: float
    #: When the checked phase's node passes the reference position: its acceleration starts.
    check_start_time_s: float
    check_ramp_start_s: float
    check_R_um: float
    #: The same drop at the same time, untriggered, on the checked phase (what the triggers
    #: save).
    untriggered_R_um: float
    #: How close the checked orbit comes to the reference position, μm.
    passage_miss_um: float
    optimum: OptimizationResult
    reference: RotorRunResult
    check: RotorRunResult

    @property
    def relative_difference(self) -> float:
        return abs(self.check_R_um - self.reference_R_um) / self.reference_R_um

    def to_json_dict(self) -> dict[str, Any]:
        return {
            name: getattr(self, name)
            for name in (
                "node",
                "reference_psi_deg",
                "reference_T_s",
                "dT_s",
                "reference_y_um",
                "reference_z_um",
                "trigger_speed_rad_s",
                "reference_R_um",
                "check_psi_deg",
                "check_start_time_s",
                "check_ramp_start_s",
                "check_R_um",
                "untriggered_R_um",
                "passage_miss_um",
            )
        }


def phase_independent_rotor(
    rotor: RotorModel,
    *,
    speed: CosineRamp,
    reference_psi_deg: float = 0.0,
    check_psi_deg: float = 90.0,
    node: int | None = None,
    options: RotorRunOptions | None = None,
    **optimize_kwargs: Any,
) -> RotorPhaseIndependentResult:
    """Optimize the drop for ``reference_psi_deg`` (T kept within the acceleration, where a
    speed can trigger it), record the triggers at ``node`` (default: the first output) and run
    ``check_psi_deg`` on them. ``optimize_kwargs`` go to ``optimize_rotor``."""
    _of_type("rotor", rotor, RotorModel)
    _of_type("speed", speed, CosineRamp)
    options = (
        RotorRunOptions() if options is None else _of_type("options", options, RotorRunOptions)
    )
    psi_ref = _as_float("reference_psi_deg", reference_psi_deg)
    psi_check = _as_float("check_psi_deg", check_psi_deg)
    node = rotor.outputs[0] if node is None else _as_int("node", node)  # type: ignore[index]
    if node not in rotor.outputs:  # type: ignore[operator]
        raise InvalidInputError(f"invalid node: {node} (allowed: an output node {rotor.outputs})")
    t0, ta = speed.start_s, speed.duration_s
    optimize_kwargs.setdefault("bounds", ((t0, 0.0), (t0 + ta, 2.0 * ta)))
    best = optimize_rotor(
        rotor,
        speed=speed,
        psi_deg=psi_ref,
        options=options.replace(start_time_s=t0, record=False),
        **optimize_kwargs,
    )
    if not t0 <= best.T_s <= t0 + ta:
        raise InvalidInputError(
            f"the reference optimum starts the drop at T = {best.T_s:.4f} s, outside the "
            f"acceleration [{t0}, {t0 + ta}] s: no speed can trigger it (bounds with T in it)"
        )
    run = options.replace(start_time_s=t0, record=True)
    reference = simulate_rotor(
        rotor,
        speed=speed,
        current=LinearCurrentRamp.drop(best.T_s, best.dT_s),
        options=run.replace(unbalance_phase_deg=psi_ref),
    )
    y_ref, z_ref = (float(v[0]) for v in reference.orbit(node))
    trigger = ramp_speed(speed, best.T_s)
    t_start, miss = _passage(rotor, speed.from_rad_s, psi_check, (y_ref, z_ref), t0, node, run)
    shifted = CosineRamp(speed.from_rad_s, speed.to_rad_s, t_start, ta)
    ramp_start = ramp_time(shifted, trigger)
    t_end = options.t_end_s + (t_start - t0)
    check = simulate_rotor(
        rotor,
        speed=shifted,
        current=LinearCurrentRamp.drop(ramp_start, best.dT_s),
        options=run.replace(unbalance_phase_deg=psi_check, t_end_s=t_end, record=False),
    )
    untriggered = simulate_rotor(
        rotor,
        speed=speed,
        current=LinearCurrentRamp.drop(best.T_s, best.dT_s),
        options=run.replace(unbalance_phase_deg=psi_check, record=False),
    )
    return RotorPhaseIndependentResult(
        node=node,
        reference_psi_deg=psi_ref,
        reference_T_s=best.T_s,
        dT_s=best.dT_s,
        reference_y_um=y_ref * 1e6,
        reference_z_um=z_ref * 1e6,
        trigger_speed_rad_s=trigger,
        reference_R_um=reference.R_um,
        check_psi_deg=psi_check,
        check_start_time_s=t_start,
        check_ramp_start_s=ramp_start,
        check_R_um=check.R_um,
        untriggered_R_um=untriggered.R_um,
        passage_miss_um=miss * 1e6,
        optimum=best,
        reference=reference,
        check=check,
    )


def _passage(
    rotor: RotorModel,
    omega: float,
    psi_deg: float,
    target: tuple[float, float],
    after_s: float,
    node: int,
    options: RotorRunOptions,
) -> tuple[float, float]:
    """The first time at or after ``after_s`` (within one period) at which ``node`` passes
    nearest ``target`` on the settled orbit at ``omega`` and 1 A, and the miss distance, m."""
    period = 2.0 * math.pi / omega
    orbit = simulate_rotor(
        rotor,
        speed=ConstantSpeed(omega),
        current=ConstantCurrent(1.0),
        options=options.replace(
            unbalance_phase_deg=psi_deg, start_time_s=after_s, t_end_s=after_s + period
        ),
    )
    t = orbit.t_s
    y, z = orbit.orbit(node)
    points = np.column_stack([y, z])
    best = (math.inf, after_s)
    for i in range(len(t) - 1):
        a, b = points[i], points[i + 1]
        chord = b - a
        length2 = float(chord @ chord)
        s = 0.0 if length2 == 0.0 else min(max(float((target - a) @ chord) / length2, 0.0), 1.0)
        miss = float(np.hypot(*(a + s * chord - target)))
        if miss < best[0]:
            best = (miss, float(t[i] + s * (t[i + 1] - t[i])))
    return best[1], best[0]
