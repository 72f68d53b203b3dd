"""The run-up of a rotor on squeeze film dampers (docs/theory/multi-dof.md §16.5) and its
result: R at the output nodes, the response at any node (q = T p through the reduction's
transform, §15), the films.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mrsfd import _core
from mrsfd.errors import InvalidInputError, _as_float, _as_int, _invalid, _of_type
from mrsfd.general.rotor import RotorModel
from mrsfd.schedules import ConstantCurrent, CosineRamp, CurrentSchedule, SpeedSchedule

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["RotorRunOptions", "RotorRunResult", "simulate_rotor"]

_UM = 1e6
#: From rest in the static position, or on the settled orbit at the start (§16.4, §16.7).
_INITIAL = ("rest", "settled")


@dataclass(frozen=True)
class RotorRunOptions:
    """The options of one run-up of a RotorModel; None is the core's default.

    ``output`` is the node R is read at (one of the model's outputs; None: the largest over
    them); ``unbalance_phase_deg`` turns every unbalance by that angle (ψ of the article);
    ``start_time_s`` None starts at the speed ramp's start (0 for other schedules);
    ``initial`` "settled" (the settled orbit at the start speed and currents, §16.7; the
    default, as the Jeffcott core's) or "rest" (the static position, §16.4: a structure with
    little damping of its own still rings from it long after). The settled start is the
    shooting every rotor shares (docs/theory/frequency-response.md §2): Newton on the period
    map with its exact monodromy, done when the residual is below 100 × ``rtol`` of the
    clearance (at least 1e-9), its flows at the run's ``rtol`` and ``atol_m`` (100× tighter
    if Newton stalls at their noise); ``shooting_iterations`` caps its Newton iterations
    (None: 20, then as many again with the tighter flows). Tighten ``atol_m`` with ``rtol``,
    to about ``rtol`` × the clearance.
    """

    unbalance_phase_deg: float = 0.0
    start_time_s: float | None = None
    t_end_s: float = 13.0
    window_s: tuple[float, float] | None = None
    output: int | None = None
    initial: str = "settled"
    rtol: float | None = None
    atol_m: float | None = None
    max_steps: int | None = None
    arc_points: int | None = None
    edge_points: int | None = None
    shooting_iterations: int | None = None
    #: Where a feedback current law reads its amplitude (docs/theory/schedules.md §6): a disc
    #: law at this output node (None: ``output``, else the first output), a journal law at the
    #: journal of the damper at this node (None: the first damper).
    feedback_node: int | None = None
    feedback_damper_node: int | None = None
    #: Keep the time histories (every coordinate at every step).
    record: bool = True

    def __post_init__(self) -> None:
        for name in ("unbalance_phase_deg", "t_end_s"):
            object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        for name in ("start_time_s", "rtol", "atol_m"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        for name in (
            "output",
            "max_steps",
            "arc_points",
            "edge_points",
            "shooting_iterations",
            "feedback_node",
            "feedback_damper_node",
        ):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _as_int(name, getattr(self, name)))
        if self.window_s is not None:
            try:
                a, b = self.window_s
            except (TypeError, ValueError):
                raise _invalid("window_s", self.window_s, "a pair [start, end] in s") from None
            object.__setattr__(
                self, "window_s", (_as_float("window_s[0]", a), _as_float("window_s[1]", b))
            )
        if self.initial not in _INITIAL:
            raise _invalid("initial", self.initial, " or ".join(f'"{i}"' for i in _INITIAL))
        if not isinstance(self.record, bool):
            raise _invalid("record", self.record, "true or false")

    def replace(self, **changes: Any) -> RotorRunOptions:
        return dataclasses.replace(self, **changes)

    def to_core(self, rotor: RotorModel, speed: SpeedSchedule) -> dict[str, Any]:
        """The options dict of ``_core.general_run_up`` for this rotor and speed."""
        out: dict[str, Any] = {
            "unbalance_phase_deg": self.unbalance_phase_deg,
            "t_end_s": self.t_end_s,
            "initial": self.initial,
            "record": self.record,
            "start_time_s": _start(self.start_time_s, speed),
        }
        for name in (
            "window_s",
            "rtol",
            "atol_m",
            "max_steps",
            "arc_points",
            "edge_points",
            "shooting_iterations",
        ):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        if self.output is not None:
            out["output"] = _output_index(rotor, self.output)
        if self.feedback_node is not None:
            out["feedback_output"] = _output_index(rotor, self.feedback_node, "feedback_node")
        if self.feedback_damper_node is not None:
            nodes = [d.node for d in rotor.dampers]
            if self.feedback_damper_node not in nodes:
                raise _invalid(
                    "feedback_damper_node",
                    self.feedback_damper_node,
                    f"one of the damper nodes {nodes}",
                )
            out["feedback_damper"] = nodes.index(self.feedback_damper_node)
        return out


def _start(start: float | None, speed: SpeedSchedule) -> float:
    if start is not None:
        return start
    return speed.start_s if isinstance(speed, CosineRamp) else 0.0


def _output_index(rotor: RotorModel, node: int, field: str = "output") -> int:
    outputs = list(rotor.outputs)  # type: ignore[arg-type]
    if node not in outputs:
        raise _invalid(field, node, f"one of the output nodes {outputs}")
    return outputs.index(node)


@dataclass(frozen=True, eq=False)
class RotorRunResult:
    """One run-up of a RotorModel: R, per-node maxima, films, statistics, histories."""

    rotor: RotorModel
    speed: SpeedSchedule
    current: CurrentSchedule
    options: RotorRunOptions
    #: The output nodes, and at each the maximum radial displacement in the window and over
    #: the run, m, with their times, s.
    output_nodes: tuple[int, ...]
    max_radial_window_m: tuple[float, ...]
    time_of_max_window_s: tuple[float, ...]
    max_radial_run_m: tuple[float, ...]
    time_of_max_run_s: tuple[float, ...]
    #: Per damper (the model's order): c − |r_D| at its smallest, m, and when.
    min_film_thickness_m: tuple[float, ...]
    time_of_min_film_s: tuple[float, ...]
    window_s: tuple[float, float]
    stats: Mapping[str, float]
    #: Recorded histories (empty without ``record``): times, speeds, p at every step
    #: (steps × reduced coordinates).
    t_s: np.ndarray
    omega_rad_s: np.ndarray
    positions: np.ndarray

    @classmethod
    def from_core(
        cls,
        raw: Mapping[str, Any],
        rotor: RotorModel,
        speed: SpeedSchedule,
        current: CurrentSchedule,
        options: RotorRunOptions,
    ) -> RotorRunResult:
        empty = np.zeros(0)
        return cls(
            rotor=rotor,
            speed=speed,
            current=current,
            options=options,
            output_nodes=tuple(rotor.outputs),  # type: ignore[arg-type]
            max_radial_window_m=tuple(raw["outputs_max_radial_displacement_m"]),
            time_of_max_window_s=tuple(raw["outputs_time_of_max_s"]),
            max_radial_run_m=tuple(raw["outputs_max_radial_displacement_run_m"]),
            time_of_max_run_s=tuple(raw["outputs_time_of_max_run_s"]),
            min_film_thickness_m=tuple(raw["min_film_thickness_m"]),
            time_of_min_film_s=tuple(raw["time_of_min_film_s"]),
            window_s=tuple(raw["window_s"]),  # type: ignore[arg-type]
            stats={
                k: raw[k]
                for k in (
                    "steps",
                    "rejected_steps",
                    "jacobian_evaluations",
                    "rhs_evaluations",
                    "film_force_evaluations",
                    "wall_time_s",
                )
            },
            t_s=raw.get("t_s", empty),
            omega_rad_s=raw.get("omega_rad_s", empty),
            positions=raw.get("positions", np.zeros((0, rotor.transform.shape[1]))),
        )

    # --- R -----------------------------------------------------------------------------------

    @property
    def output_node(self) -> int:
        """The node R is read at: ``options.output``, else the output with the largest."""
        if self.options.output is not None:
            return self.options.output
        return self.output_nodes[int(np.argmax(self.max_radial_window_m))]

    @property
    def max_radial_displacement_m(self) -> float:
        """R: the peak radial displacement in the window at ``output_node``, m."""
        return self.max_radial_window_m[self.output_nodes.index(self.output_node)]

    @property
    def R_um(self) -> float:
        return self.max_radial_displacement_m * _UM

    @property
    def time_of_max_s(self) -> float:
        return self.time_of_max_window_s[self.output_nodes.index(self.output_node)]

    @property
    def R_by_node_um(self) -> dict[int, float]:
        """R at every output node, μm."""
        return {
            n: r * _UM for n, r in zip(self.output_nodes, self.max_radial_window_m, strict=True)
        }

    @property
    def min_film_by_node_m(self) -> dict[int, float]:
        """The minimum film thickness of the damper at each damper node, m."""
        nodes = [d.node for d in self.rotor.dampers]
        return dict(zip(nodes, self.min_film_thickness_m, strict=True))

    # --- the response anywhere ---------------------------------------------------------------

    @property
    def recorded(self) -> bool:
        return len(self.t_s) > 0

    def orbit(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """(y, z) of ``node`` at every recorded step, m: q = T p (§15)."""
        if not self.recorded:
            raise InvalidInputError("this run kept no history (run it with record=True)")
        n = _as_int("node", node)
        if not 0 <= n < self.rotor.node_count:
            raise _invalid("node", node, f"a node 0..={self.rotor.node_count - 1}")
        rows = self.rotor.transform[[4 * n, 4 * n + 1]]
        yz = self.positions @ rows.T
        return yz[:, 0], yz[:, 1]

    def radial(self, node: int) -> np.ndarray:
        """√(y² + z²) of ``node`` at every recorded step, m."""
        y, z = self.orbit(node)
        return np.hypot(y, z)

    def plot_radial(self, nodes: Any = None, ax: Axes | None = None) -> Axes:
        """Radial displacement against time at ``nodes`` (default: the outputs)."""
        from mrsfd.general.plotting import plot_radial

        return plot_radial(self, nodes=nodes, ax=ax)


def simulate_rotor(
    rotor: RotorModel,
    *,
    speed: SpeedSchedule | None = None,
    current: CurrentSchedule | None = None,
    options: RotorRunOptions | None = None,
    cancel: _core.CancelToken | None = None,
) -> RotorRunResult:
    """Run ``rotor`` through ``speed`` (default: the article's run-up) with ``current`` the
    schedule of every damper without its own (default: constant 1 A). Ctrl-C stops it within
    one step (``mrsfd.Interrupted``)."""
    _of_type("rotor", rotor, RotorModel)
    speed = CosineRamp.article_run_up() if speed is None else speed
    current = ConstantCurrent(1.0) if current is None else current
    options = RotorRunOptions() if options is None else options
    _of_type("speed", speed, SpeedSchedule)
    _of_type("current", current, CurrentSchedule)
    _of_type("options", options, RotorRunOptions)
    raw = _core.general_run_up(
        rotor.to_dict(), speed.to_dict(), current.to_dict(), options.to_core(rotor, speed), cancel
    )
    return RotorRunResult.from_core(raw, rotor, speed, current, options)
