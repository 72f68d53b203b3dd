"""The result of one run: plain data (NumPy arrays and numbers), SI units, names carrying them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mrsfd.errors import SolverError

if TYPE_CHECKING:
    import pandas
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from mrsfd.model import Model
    from mrsfd.schedules import CurrentSchedule, SpeedSchedule
    from mrsfd.simulation import SimulationOptions

__all__ = ["SimulationResult"]

# The time histories, in the order of the DataFrame columns.
_ARRAYS = (
    "t_s",
    "y_m",
    "z_m",
    "vy_m_s",
    "vz_m_s",
    "yd_m",
    "zd_m",
    "omega_rad_s",
    "current_a",
    "radial_m",
)
_FLOATS = (
    "max_radial_displacement_m",
    "time_of_max_s",
    "max_radial_displacement_run_m",
    "time_of_max_run_s",
    "min_film_thickness_m",
    "time_of_min_film_s",
    "coil_energy_a2s",
    "start_time_s",
    "wall_time_s",
)
_COUNTS = (
    "steps",
    "rejected_steps",
    "rhs_evaluations",
    "film_force_evaluations",
    "jacobian_evaluations",
    "journal_newton_iterations",
    "periodic_iterations",
)
# The state vectors (y, z, ẏ, ż, y_D, z_D) at the start and at the end of the run.
_STATES = ("initial_state", "final_state")


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One run of ``mrsfd.simulate``.

    The arrays are the time histories at the integrator's output points (empty when the run
    was made with ``record=False``): t, the disc centre (y, z) and its velocity, the journal
    centre (y_D, z_D), ω, I and the radial displacement √(y² + z²) of the disc, measured from the
    bearing centre line (the static sag included, as in the article).

    R, the maximum radial displacement in the objective window, is located between output
    samples by the core, so it can exceed ``radial_m.max()`` slightly.
    """

    t_s: np.ndarray
    #: Disc centre.
    y_m: np.ndarray
    z_m: np.ndarray
    vy_m_s: np.ndarray
    vz_m_s: np.ndarray
    #: Journal centre (the damper's moving part).
    yd_m: np.ndarray
    zd_m: np.ndarray
    omega_rad_s: np.ndarray
    current_a: np.ndarray
    radial_m: np.ndarray

    #: R: the maximum radial displacement of the disc in ``window_s``
    #: (docs/theory/objective.md §1), and when.
    max_radial_displacement_m: float
    time_of_max_s: float
    #: The maximum over the whole run (a later peak cannot hide), and when.
    max_radial_displacement_run_m: float
    time_of_max_run_s: float
    #: The thinnest film anywhere on the damper circumference over the run, and when.
    min_film_thickness_m: float
    time_of_min_film_s: float
    #: ∫ I² dt of the actual coil current over the run, A² s (docs/theory/schedules.md §8);
    #: times the coil's resistance, the energy it dissipates.
    coil_energy_a2s: float
    #: (time s, level A) of every change of command a feedback law made
    #: (docs/theory/schedules.md §6); empty for the other schedules.
    controller_decisions: tuple[tuple[float, float], ...]
    #: The objective window [a, b].
    window_s: tuple[float, float]
    #: When the run started (the settled orbit is placed here with ``initial="periodic"``).
    start_time_s: float
    #: The state (y, z, ẏ, ż, y_D, z_D) in m and m/s at the start and at the end of the run
    #: (the start of the settled orbit with ``initial="periodic"``).
    initial_state: np.ndarray
    final_state: np.ndarray

    #: Solver statistics.
    steps: int
    rejected_steps: int
    rhs_evaluations: int
    film_force_evaluations: int
    jacobian_evaluations: int
    #: Newton iterations of the implicit journal-velocity equation (docs/theory/rotor.md §5).
    journal_newton_iterations: int
    periodic_iterations: int
    wall_time_s: float

    #: What was run.
    model: Model = field(repr=False)
    speed: SpeedSchedule = field(repr=False)
    current: CurrentSchedule = field(repr=False)
    options: SimulationOptions = field(repr=False)

    @classmethod
    def from_core(
        cls,
        raw: dict[str, Any],
        *,
        model: Model,
        speed: SpeedSchedule,
        current: CurrentSchedule,
        options: SimulationOptions,
    ) -> SimulationResult:
        """Wrap the dict returned by ``_core.simulate``; a NaN anywhere is a core bug and fails."""
        values: dict[str, Any] = {}
        for name in (*_ARRAYS, *_STATES):
            array = np.array(raw[name], dtype=float)  # a copy we own
            array.setflags(write=False)
            values[name] = array
        for name in _FLOATS:
            values[name] = float(raw[name])
        for name in _COUNTS:
            values[name] = int(raw[name])
        a, b = raw["window_s"]
        values["window_s"] = (float(a), float(b))
        values["controller_decisions"] = tuple(
            (float(t), float(i)) for t, i in raw["controller_decisions"]
        )
        bad = [n for n in (*_ARRAYS, *_STATES) if np.isnan(values[n]).any()]
        bad += [n for n in (*_FLOATS, "window_s") if np.isnan(values[n]).any()]
        if bad:
            raise SolverError(
                f"the core returned NaN in {', '.join(bad)}; this is a bug, please report it "
                "with the model and schedules"
            )
        return cls(**values, model=model, speed=speed, current=current, options=options)

    # The figures everyone asks for first.

    @property
    def max_radial_displacement(self) -> float:
        """R in m: the maximum radial displacement in the objective window."""
        return self.max_radial_displacement_m

    @property
    def time_of_max(self) -> float:
        """When R occurs, in s."""
        return self.time_of_max_s

    @property
    def recorded(self) -> bool:
        """Whether the time histories were kept (``record=True``)."""
        return self.t_s.size > 0

    def to_dataframe(self) -> pandas.DataFrame:
        """The time histories as a pandas DataFrame, a column per array (SI units in the names)."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe() needs pandas: pip install pandas") from exc
        return pd.DataFrame({name: getattr(self, name) for name in _ARRAYS})

    def summary(self) -> dict[str, Any]:
        """The scalars as a JSON-ready dict, lengths in μm (what `mrsfd simulate --json` prints)."""
        um = 1e6
        return {
            "max_radial_displacement_um": self.max_radial_displacement_m * um,
            "time_of_max_s": self.time_of_max_s,
            "max_radial_displacement_run_um": self.max_radial_displacement_run_m * um,
            "time_of_max_run_s": self.time_of_max_run_s,
            "min_film_thickness_um": self.min_film_thickness_m * um,
            "time_of_min_film_s": self.time_of_min_film_s,
            "coil_energy_a2s": self.coil_energy_a2s,
            "controller_decisions": [list(d) for d in self.controller_decisions],
            "window_s": list(self.window_s),
            "start_time_s": self.start_time_s,
            "t_end_s": self.options.t_end_s,
            "unbalance_phase_deg": self.options.unbalance_phase_deg,
            "initial": self.options.initial.value,
            "speed": self.speed.to_dict(),
            "current": self.current.to_dict(),
            "steps": self.steps,
            "rejected_steps": self.rejected_steps,
            "rhs_evaluations": self.rhs_evaluations,
            "film_force_evaluations": self.film_force_evaluations,
            "jacobian_evaluations": self.jacobian_evaluations,
            "journal_newton_iterations": self.journal_newton_iterations,
            "periodic_iterations": self.periodic_iterations,
            "wall_time_s": self.wall_time_s,
        }

    def __repr__(self) -> str:
        r_um = self.max_radial_displacement_m * 1e6
        run_um = self.max_radial_displacement_run_m * 1e6
        if math.isfinite(r_um):
            peak = f"R={r_um:.3f} μm at {self.time_of_max_s:.4f} s"
        else:  # pragma: no cover - from_core refuses NaN
            peak = "R=?"
        return (
            f"SimulationResult({peak}, run max={run_um:.3f} μm, "
            f"window=[{self.window_s[0]:g}, {self.window_s[1]:g}] s, "
            f"{self.steps} steps, {self.t_s.size} samples)"
        )

    # Plots (matplotlib is imported only when one is drawn).

    def plot_radial(self, ax: Axes | None = None) -> Axes:
        """Radial displacement of the disc against time, in μm, with the window and R marked."""
        from mrsfd import plotting

        return plotting.plot_radial(self, ax=ax)

    def plot_orbit(self, ax: Axes | None = None) -> Axes:
        """The trajectory (z against y) of the disc centre, in μm."""
        from mrsfd import plotting

        return plotting.plot_orbit(self, ax=ax)

    def plot_yz(self, ax: Axes | None = None) -> Axes:
        """y(t) and z(t) of the disc centre, in μm."""
        from mrsfd import plotting

        return plotting.plot_yz(self, ax=ax)

    def plot_schedules(self, fig: Figure | None = None) -> Figure:
        """The speed and current histories, on two axes sharing the time axis."""
        from mrsfd import plotting

        return plotting.plot_schedules(self, fig=fig)
