"""The design figure: the best schedule and its response beside the article's optimum
(docs/design.md §7). A function from a ``DesignResult`` to a matplotlib ``Figure``."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mrsfd.schedules import CosineRamp

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from mrsfd.design.result import DesignResult
    from mrsfd.results import SimulationResult

__all__ = ["plot_design"]


def _commanded(schedule: object, t: np.ndarray) -> np.ndarray | None:
    """The commanded current of a clock schedule at times t (None for the other kinds, whose
    command depends on the run)."""
    data = schedule.to_dict()  # type: ignore[attr-defined]
    kind = data["kind"]
    if kind == "constant":
        return np.full_like(t, data["current_a"])
    if kind == "linear_ramp":
        knots = [data["start_s"], data["start_s"] + data["duration_s"]]
        if data["duration_s"] == 0.0:
            return np.where(t < knots[0], data["from_a"], data["to_a"])
        return np.interp(t, knots, [data["from_a"], data["to_a"]])
    if kind == "table":
        return np.interp(t, data["time_s"], data["current_a"])
    return None


def plot_design(result: DesignResult, fig: Figure | None = None) -> Figure:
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
        commanded = _commanded(schedule, run.t_s)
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
