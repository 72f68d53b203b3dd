"""The result of a schedule design: the best schedule, its figures and the comparison with the
article's optimum on the same footing (docs/design.md §7)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from mrsfd.config import Config
from mrsfd.schedules import CurrentSchedule

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["DesignResult", "ScheduleReport"]


@dataclass(frozen=True, eq=False)
class ScheduleReport:
    """One schedule evaluated on the design's footing (same objective, cases, coil), each run
    to t_end so that R over the whole run is R_run indeed."""

    schedule: CurrentSchedule
    #: At the nominal case (the configuration's ψ, t_a, e_T): peak over the window and the run.
    R_um: float
    R_run_um: float
    #: ∫ I² dt of the actual current over the nominal run.
    coil_energy_a2s: float
    #: The largest window and whole-run peaks over the robust set (the nominal case without one).
    worst_case_R_um: float
    worst_case_R_run_um: float
    #: The design objective J (docs/design.md §3) over the robust set.
    value: float
    #: One row per case: R_um, R_run_um, coil_energy_a2s, J_um, status, error.
    cases: pd.DataFrame = field(repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return _plain(
            {
                "schedule": self.schedule.to_dict(),
                "R_um": self.R_um,
                "R_run_um": self.R_run_um,
                "worst_case_R_um": self.worst_case_R_um,
                "worst_case_R_run_um": self.worst_case_R_run_um,
                "coil_energy_a2s": self.coil_energy_a2s,
                "value": self.value,
                "cases": self.cases.to_dict(orient="records"),
            }
        )


@dataclass(frozen=True, eq=False)
class DesignResult:
    """What ``mrsfd.design.design`` found (plain data; R in μm)."""

    family: str
    method: str
    #: The best schedule (a CurrentSchedule the core runs) and its parameters.
    schedule: CurrentSchedule
    parameters: dict[str, float]
    #: The best schedule on the design's footing.
    best: ScheduleReport
    #: The article's optimum drop (10.4875 s, 0.6125 s), or the linear drop optimized by the
    #: same method (``article_how``), on the same footing.
    article: ScheduleReport
    article_how: str
    #: The quasi-static I*(ω) start of the speed family, on the same footing (None otherwise).
    quasi_static: ScheduleReport | None
    #: Candidates evaluated (each one run per case) and the runs, the reports' included.
    evaluations: int
    runs: int
    #: "converged", "budget" or "cancelled".
    termination: str
    wall_time_s: float
    #: Every candidate evaluated (docs/design.md §3: parameters, R, E and J per case, value).
    history: pd.DataFrame = field(repr=False)
    #: The configuration that runs the best schedule at the nominal case
    #: (``mrsfd simulate --config``).
    config: Config = field(repr=False)
    #: The family's settings, the objective's, the search's.
    settings: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def R_um(self) -> float:
        return self.best.R_um

    @property
    def R_run_um(self) -> float:
        return self.best.R_run_um

    @property
    def worst_case_R_um(self) -> float:
        return self.best.worst_case_R_um

    @property
    def coil_energy_a2s(self) -> float:
        return self.best.coil_energy_a2s

    @property
    def value(self) -> float:
        return self.best.value

    def to_toml(self) -> str:
        """A full configuration whose [current] is the designed schedule."""
        return self.config.to_toml()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write ``to_toml()`` atomically: a temporary file created exclusively beside ``path``
        (never through a planted link), then a rename (``mrsfd.outputs.write_atomically``)."""
        from mrsfd.outputs import write_atomically

        text = self.to_toml()
        write_atomically(path, lambda name: Path(name).write_text(text, encoding="utf-8"))

    def plot(self, path: str | os.PathLike[str] | None = None) -> Figure:
        """The best schedule and its response beside the article's optimum (nominal case);
        written to ``path`` if given."""
        from mrsfd.design.figures import plot_design

        fig = plot_design(self)
        if path is not None:
            fig.savefig(os.fspath(path), dpi=120)
        return fig

    def to_json_dict(self) -> dict[str, Any]:
        """The ``mrsfd design --json`` object (R in μm; NaN and ∞ as null)."""
        article = self.article.to_json_dict()
        article["how"] = self.article_how
        article["R_um_improvement"] = self.article.R_um - self.best.R_um
        article["worst_case_R_um_improvement"] = (
            self.article.worst_case_R_um - self.best.worst_case_R_um
        )
        quasi = None
        if self.quasi_static is not None:
            quasi = self.quasi_static.to_json_dict()
            quasi["R_um_above_optimized"] = self.quasi_static.R_um - self.best.R_um
            quasi["value_above_optimized"] = self.quasi_static.value - self.best.value
        return _plain(
            {
                "family": self.family,
                "method": self.method,
                "R_um": self.best.R_um,
                "R_run_um": self.best.R_run_um,
                "worst_case_R_um": self.best.worst_case_R_um,
                "worst_case_R_run_um": self.best.worst_case_R_run_um,
                "coil_energy_a2s": self.best.coil_energy_a2s,
                "value": self.best.value,
                "evaluations": self.evaluations,
                "runs": self.runs,
                "termination": self.termination,
                "wall_time_s": self.wall_time_s,
                "schedule": self.schedule.to_dict(),
                "parameters": self.parameters,
                "cases": self.best.cases.to_dict(orient="records"),
                "article": article,
                "quasi_static": quasi,
                "settings": self.settings,
            }
        )


def _plain(value: Any) -> Any:
    """JSON-ready: NumPy scalars to Python, NaN and ∞ to None."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
