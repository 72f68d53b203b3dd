"""The design figure: the best schedule and its response beside the article's optimum
(docs/design.md §7). A function from a design result (``DesignResult``) to a matplotlib
``Figure``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from mrsfd.schedules import CosineRamp, CurrentSchedule

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mrsfd.config import Config
    from mrsfd.results import SimulationResult

__all__ = ["plot_design"]


def _commanded(config: Config, schedule: CurrentSchedule, t: np.ndarray) -> np.ndarray | None:
    """The commanded current at times t: the same run through an ideal coil (None when the
    coil is ideal, so command and current are one curve, and for a feedback law, whose
    decisions depend on the lagged response)."""
    if config.model.fluid.coil_time_constant_s == 0.0 or schedule.kind == "feedback":
        return None
    ideal = config.replace(
        current=schedule, model=config.model.replace(coil_time_constant_s=0.0)
    ).simulate(record=True)
    return np.interp(t, ideal.t_s, ideal.current_a)


class _Design(Protocol):
    """What the figure reads of a ``DesignResult``."""

    family: str
    method: str
    schedule: CurrentSchedule
    best: Any
    article: Any
    article_how: str
    config: Config


def plot_design(result: _Design, fig: Figure | None = None) -> Figure:
    """Two columns (the designed schedule, the article's optimum drop), two rows (the coil
    current against time, commanded and actual; the radial displacement of the disc with the
    objective window and R marked), the nominal case, shared axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 6.5), layout="constrained") if fig is None else fig
    axes = fig.subplots(2, 2, sharex=True, sharey="row")
    runs = [
        (f"designed ({result.family}, {result.method})", result.schedule, result.best),
        (f"article's optimum ({result.article_how})", result.article.schedule, result.article),
    ]
    for column, (title, schedule, report) in enumerate(runs):
        run: SimulationResult = result.config.replace(current=schedule).simulate(record=True)
        top, bottom = axes[0][column], axes[1][column]
        commanded = _commanded(result.config, schedule, run.t_s)
        if commanded is not None:
            top.plot(run.t_s, commanded, "--", color="0.5", lw=1.0, label="commanded")
        top.plot(run.t_s, run.current_a, color="C0", lw=1.3, label="actual")
        top.set_title(title)
        top.set_ylabel("current I (A)")
        top.legend(loc="upper right", fontsize="small")
        bottom.plot(run.t_s, run.radial_m * 1e6, color="C1", lw=0.8)
        a, b = run.window_s
        bottom.axvspan(a, b, color="0.9", zorder=0, label="objective window")
        bottom.plot(
            [run.time_of_max_s],
            [run.max_radial_displacement_m * 1e6],
            "v",
            color="C3",
            label=f"R = {report.R_um:.1f} μm, run {report.R_run_um:.1f} μm",
        )
        bottom.set_xlabel("time t (s)")
        bottom.set_ylabel("radial displacement (μm)")
        bottom.legend(loc="upper right", fontsize="small")
    speed = result.config.speed
    if isinstance(speed, CosineRamp):
        for ax in axes[1]:
            ax.set_xlim(result.config.options.start_time_s or speed.start_s, ax.get_xlim()[1])
    return fig
