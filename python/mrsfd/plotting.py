"""Figures of a run, after the article's: radial displacement, orbit, y(t) and z(t), schedules.

Every function takes the Axes (or Figure) to draw on and returns it, so figures compose; with
None a new figure is made with pyplot. Displacements are drawn in μm. matplotlib is imported
only here, and only when a figure is drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


# What the figures read of the results: plotting draws them and imports none of their modules,
# which import it (lazily) for their own plot methods.


class SimulationResult(Protocol):
    """What a run's figures read (``mrsfd.SimulationResult``)."""

    t_s: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    omega_rad_s: np.ndarray
    current_a: np.ndarray
    radial_m: np.ndarray
    window_s: tuple[float, float]
    max_radial_displacement_m: float
    time_of_max_s: float
    options: Any

    @property
    def recorded(self) -> bool: ...


class OptimizationResult(Protocol):
    """What the search-path figure reads (``mrsfd.OptimizationResult``)."""

    history: Any
    iterations: Any
    method: str
    T_s: float
    dT_s: float
    R_um: float
    psi_deg: float


class FrequencyResponse(Protocol):
    """What the frequency-response figure reads (``mrsfd.FrequencyResponse``)."""

    curves: Sequence[Any]
    envelope: Any
    critical_speeds: Any
    crossing_speed_rad_s: float | None


__all__ = [
    "frequency_response_axes",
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


def frequency_response_axes(
    response: FrequencyResponse, ax: Axes | None = None, *, mark_speed_rad_s: float | None = None
) -> Axes:
    """R of the settled orbit against speed per current (up solid, down dashed, unstable
    orbits open circles), the lower envelope, the critical and crossing speeds."""
    ax = _new_axes() if ax is None else ax
    currents = sorted({c.current_a for c in response.curves})
    colours = {i: f"C{k}" for k, i in enumerate(currents)}
    folds_labelled = False
    for c in response.curves:
        order = np.argsort(c.speeds_rad_s)
        w, r = c.speeds_rad_s[order], c.max_radial_displacement_um[order]
        up = c.direction == "up"
        ax.plot(
            w,
            r,
            "-" if up else "--",
            color=colours[c.current_a],
            lw=1.0,
            label=f"{c.current_a:g} A" if up else None,
        )
        if c.fold is not None and up:
            # The S through the folds: its unstable middle as a thin dotted line.
            f = c.fold
            middle = np.where(f.stable, np.nan, f.max_radial_displacement_um)
            ax.plot(f.speeds_rad_s, middle, ":", color=colours[c.current_a], lw=1.0)
            if not folds_labelled:
                ax.plot([], [], ":", color="0.3", lw=1.0, label="unstable (through the folds)")
                folds_labelled = True
        unstable = ~c.stable[order]
        if unstable.any():
            ax.plot(w[unstable], r[unstable], "o", mfc="none", color=colours[c.current_a], ms=4)
    env = response.envelope
    ew = np.array(env["speeds_rad_s"], dtype=float)
    er = np.array([np.nan if v is None else v for v in env["max_radial_displacement_um"]])
    ax.plot(ew, er, "-", color="0.8", lw=4.0, zorder=0, label="lower envelope")
    cs = response.critical_speeds
    for w, name in ((cs.free_rad_s, "free"), (cs.locked_rad_s, "locked")):
        ax.axvline(w, color="0.6", lw=0.6, ls="-.")
        ax.annotate(
            name,
            (w, 1.0),
            xycoords=("data", "axes fraction"),
            fontsize=7,
            ha="center",
            va="bottom",
            color="0.4",
        )
    if response.crossing_speed_rad_s is not None:
        w = response.crossing_speed_rad_s
        ax.axvline(w, color="C3", lw=0.8, ls=":")
        ax.plot([], [], ":", color="C3", label=f"crossing {w:.1f} rad/s")
    if mark_speed_rad_s is not None:
        ax.axvline(mark_speed_rad_s, color="C4", lw=0.8)
        ax.plot([], [], "-", color="C4", label=f"drop starts {mark_speed_rad_s:.1f} rad/s")
    ax.plot([], [], "--", color="0.3", lw=1.0, label="down sweep")
    ax.set_xlabel("speed ω (rad/s)")
    ax.set_ylabel("max radial displacement (μm)")
    ax.legend(fontsize=7)
    return ax
