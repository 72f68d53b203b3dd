"""Figures of a rotor's run-up (``RotorRunResult``), in the style of ``mrsfd.plotting``: each
takes the Axes to draw on and returns it; displacements in μm; matplotlib imported only here,
only when a figure is drawn."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from mrsfd.errors import _as_int

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from mrsfd.general.run import RotorRunResult

__all__ = ["plot_radial"]

_UM = 1e6


def plot_radial(result: RotorRunResult, nodes: Any = None, ax: Axes | None = None) -> Axes:
    """Radial displacement √(y² + z²) against time at ``nodes`` (default: the outputs), with
    the objective window and R marked."""
    if not result.recorded:
        raise ValueError("this result has no time history: run it with record=True to plot")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    if nodes is None:
        nodes = result.output_nodes
    elif isinstance(nodes, int):
        nodes = [nodes]
    for node in nodes:
        n = _as_int("nodes", node)
        ax.plot(result.t_s, result.radial(n) * _UM, lw=0.8, label=f"node {n}")
    a, b = result.window_s
    ax.axvspan(a, b, color="0.9", zorder=0, label="objective window")
    r_um = result.R_um
    ax.plot(
        [result.time_of_max_s],
        [r_um],
        "o",
        color="C3",
        label=f"R = {r_um:.1f} μm (node {result.output_node})",
    )
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("radial displacement (μm)")
    ax.legend(loc="best", fontsize="small")
    return ax
