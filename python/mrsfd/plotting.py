"""Figures of a run, after the article's: radial displacement, orbit, y(t) and z(t), schedules.

Every function takes the Axes (or Figure) to draw on and returns it, so figures compose; with
None a new figure is made with pyplot. Displacements are drawn in μm. matplotlib is imported
only here, and only when a figure is drawn.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from mrsfd.optimization import OptimizationResult
    from mrsfd.results import SimulationResult

__all__ = [
    "plot_orbit",
    "plot_overview",
    "plot_path",
    "plot_radial",
    "plot_schedules",
    "plot_yz",
]

_UM = 1e6


def _require_history(result: SimulationResult) -> None:
    if not result.recorded:
        raise ValueError("this result has no time history: run simulate(..., record=True) to plot")


def _new_axes() -> Axes:
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    return ax


def _new_figure() -> Figure:
    import matplotlib.pyplot as plt

    return plt.figure()


def plot_radial(result: SimulationResult, ax: Axes | None = None) -> Axes:
    """Radial displacement √(y² + z²) of the disc against time, with the window and R marked."""
    _require_history(result)
    ax = _new_axes() if ax is None else ax
    ax.plot(result.t_s, result.radial_m * _UM, lw=0.8, label="radial displacement")
    a, b = result.window_s
    ax.axvspan(a, b, color="0.9", zorder=0, label="objective window")
    r_um = result.max_radial_displacement_m * _UM
    ax.plot([result.time_of_max_s], [r_um], "o", color="C3", label=f"R = {r_um:.1f} μm")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("radial displacement (μm)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_orbit(result: SimulationResult, ax: Axes | None = None) -> Axes:
    """The trajectory of the disc centre (z against y), equal scales."""
    _require_history(result)
    ax = _new_axes() if ax is None else ax
    ax.plot(result.y_m * _UM, result.z_m * _UM, lw=0.5)
    ax.plot([0.0], [0.0], "+", color="k", label="bearing centre line")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("y (μm)")
    ax.set_ylabel("z (μm)")
    ax.set_title("disc centre orbit", fontsize="medium")
    return ax


def plot_yz(result: SimulationResult, ax: Axes | None = None) -> Axes:
    """The disc displacements y(t) and z(t)."""
    _require_history(result)
    ax = _new_axes() if ax is None else ax
    ax.plot(result.t_s, result.y_m * _UM, lw=0.6, label="y")
    ax.plot(result.t_s, result.z_m * _UM, lw=0.6, label="z")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("disc displacement (μm)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_schedules(result: SimulationResult, fig: Figure | None = None) -> Figure:
    """Speed ω(t) and current I(t) on two axes of ``fig`` sharing the time axis."""
    _require_history(result)
    fig = _new_figure() if fig is None else fig
    speed_ax, current_ax = fig.subplots(2, 1, sharex=True)
    _draw_speed(result, speed_ax)
    _draw_current(result, current_ax)
    return fig


def plot_overview(result: SimulationResult, fig: Figure | None = None) -> Figure:
    """Radial displacement, orbit, speed and current on one figure (``mrsfd simulate --plot``)."""
    _require_history(result)
    if fig is None:
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(11.0, 7.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0))
    radial = fig.add_subplot(grid[0, 0])
    orbit = fig.add_subplot(grid[:, 1])
    schedules = grid[1, 0].subgridspec(2, 1, hspace=0.05)
    speed = fig.add_subplot(schedules[0], sharex=radial)
    current = fig.add_subplot(schedules[1], sharex=radial)
    plot_radial(result, ax=radial)
    plot_orbit(result, ax=orbit)
    _draw_speed(result, speed)
    _draw_current(result, current)
    psi = result.options.unbalance_phase_deg
    fig.suptitle(
        f"ψ = {psi:g}°, R = {result.max_radial_displacement_m * _UM:.1f} μm "
        f"at t = {result.time_of_max_s:.3f} s"
    )
    fig.set_layout_engine("constrained")
    return fig


def _draw_speed(result: SimulationResult, ax: Axes) -> None:
    ax.plot(result.t_s, result.omega_rad_s, color="C2", lw=1.0)
    ax.set_ylabel("speed ω (rad/s)")
    ax.label_outer()


def _draw_current(result: SimulationResult, ax: Axes) -> None:
    ax.plot(result.t_s, result.current_a, color="C1", lw=1.0)
    top = float(np.max(result.current_a))
    top = top if top > 0.0 else 1.0  # a constant 0 A still gets a readable axis
    ax.set_ylim(-0.05 * top, 1.1 * top)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("current I (A)")


def plot_path(result: OptimizationResult, ax: Axes | None = None) -> Axes:
    """The search path over (T, ΔT): every evaluated point coloured by R, the centres (or the
    order of evaluation) joined, the optimum marked."""
    ax = _new_axes() if ax is None else ax
    hist = result.history
    finite = hist[np.isfinite(hist["R_um"])]
    points = ax.scatter(
        finite["T_s"], finite["dT_s"], c=finite["R_um"], cmap="viridis", s=28, zorder=2
    )
    ax.figure.colorbar(points, ax=ax, label="R (μm)")
    its = result.iterations
    if result.method == "evolution" and len(its):
        centres = its[its["point"] == "centre"]
        ax.plot(centres["T_s"], centres["dT_s"], "-", color="0.3", lw=1.2, zorder=3)
    else:
        ax.plot(hist["T_s"], hist["dT_s"], "-", color="0.6", lw=0.6, zorder=1)
    ax.plot(
        [result.T_s],
        [result.dT_s],
        "*",
        color="red",
        ms=14,
        zorder=4,
        label=f"optimum R = {result.R_um:.1f} μm",
    )
    ax.set_xlabel("T (s)")
    ax.set_ylabel("ΔT (s)")
    ax.set_title(f"{result.method} search, ψ = {result.psi_deg:g}°")
    ax.legend(loc="best")
    return ax
