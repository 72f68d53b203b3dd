"""Landscapes of a sweep: R over two swept parameters (by default T and ΔT) as a heat map with
contours and the optimum marked, one panel per value of the other swept parameters, or the
worst case over some of them; an optimizer's path (``mrsfd optimize --json``) drawn on top.

matplotlib is imported only when a landscape is drawn.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from mrsfd.errors import InvalidInputError
from mrsfd.sweep.params import ALIASES, canonical, label

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["landscape_table", "plot_landscape"]

#: More panels than this are more than one figure can show.
MAX_PANELS = 24


def landscape_table(
    rows: pd.DataFrame, *, x: str = "T", y: str = "dT", worst_case: str | Sequence[str] = ()
) -> tuple[pd.DataFrame, str, str, list[str], list[str]]:
    """R (μm, NaN where the run failed) per (panel, x, y): the table, the x and y columns, the
    panel columns and the worst-case columns. The worst case over a parameter is the largest
    R over its values, and failed if any of them failed (a schedule must work for all)."""
    if len(rows) == 0:
        points = rows.attrs.get("points")
        of = f"0 of {points} points computed" if points else "no point computed"
        raise InvalidInputError(
            f"the study holds no rows yet ({of}): run the sweep (again) to compute them"
        )
    columns = _parameter_columns(rows)
    xc, yc = _column(x, columns), _column(y, columns)
    if xc == yc:
        raise InvalidInputError(f"x and y are the same parameter ({xc})")
    names = [worst_case] if isinstance(worst_case, str) else list(worst_case)
    worst = [_column(n, columns) for n in names]
    for w in worst:
        if w in (xc, yc):
            raise InvalidInputError(f"the worst case over {w} cannot be over x or y as well")
    panels = [c for c in columns if c not in (xc, yc, *worst) and rows[c].nunique() > 1]
    frame = rows[[*panels, *worst, xc, yc]].copy()
    frame["R_um"] = rows["R_um"].where(rows["status"] == 0)
    keys = [*panels, xc, yc]
    frame["failed"] = frame["R_um"].isna()
    table = frame.groupby(keys, sort=True).agg(R_um=("R_um", "max"), failed=("failed", "any"))
    table["R_um"] = table["R_um"].where(~table["failed"])
    return table.drop(columns="failed").reset_index(), xc, yc, panels, worst


def plot_landscape(
    rows: pd.DataFrame | str | os.PathLike[str],
    *,
    x: str = "T",
    y: str = "dT",
    worst_case: str | Sequence[str] = (),
    path: Any = None,
    fig: Figure | None = None,
) -> Figure:
    """Draw R(x, y) of a sweep (its rows, or the path of its output) on ``fig`` (None: a new
    Figure) and return the figure.

    One panel per combination of the other swept parameters, or the worst case over those
    named in ``worst_case`` (``"psi"``: the largest R over the phases). Every panel shares one
    colour scale; a failed run is grey. ``path`` is the JSON of ``mrsfd optimize --json`` (a
    file, or the parsed object): each result's path over (T, ΔT) and optimum is drawn on the
    panel of its phase (on every panel when the panels are not phases).
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    if not isinstance(rows, pd.DataFrame):
        from mrsfd.sweep.store import read_sweep

        rows = read_sweep(rows)
    table, xc, yc, panels, worst = landscape_table(rows, x=x, y=y, worst_case=worst_case)
    if len(table) == 0:
        raise InvalidInputError("the sweep has no rows to draw")
    groups = list(table.groupby(panels, sort=True)) if panels else [((), table)]
    if len(groups) > MAX_PANELS:
        raise InvalidInputError(
            f"{len(groups)} panels (one per value of {', '.join(panels)}): too many; take the "
            f"worst case over some (--worst-case NAME) or sweep fewer values"
        )
    paths = _paths(path, xc, yc) if path is not None else []
    # Parameters swept at one value only are named in every title (ψ = 240 deg).
    fixed = {
        c: rows[c].iloc[0]
        for c in _parameter_columns(rows)
        if c not in (xc, yc, *worst, *panels) and rows[c].nunique() == 1
    }
    ncols = min(len(groups), 3)
    nrows = math.ceil(len(groups) / ncols)
    if fig is None:
        fig = Figure(figsize=(5.0 * ncols + 1.2, 4.2 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    finite = table["R_um"].to_numpy()
    finite = finite[np.isfinite(finite)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    import matplotlib as mpl

    cmap = mpl.colormaps["viridis"].with_extremes(bad="0.75")
    # Colours resolve the valley: the scale ends at the 95th percentile (the rest saturates).
    if finite.size:
        vmax = max(vmin, float(np.quantile(finite, 0.95)))
    mappable = None
    for k, (key, group) in enumerate(groups):
        ax = axes.flat[k]
        values = dict(zip(panels, key if isinstance(key, tuple) else (key,), strict=True))
        mappable = _panel(ax, group, xc, yc, cmap, vmin, vmax) or mappable
        for p in paths:
            if _same_panel(p, values):
                _draw_path(ax, p)
        shown = {**fixed, **values}
        title = ", ".join(_panel_value(c, v) for c, v in shown.items())
        if worst:
            over = ", ".join(_short(w) for w in worst)
            title = (title + "; " if title else "") + f"worst case over {over}"
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(label(xc))
        ax.set_ylabel(label(yc))
        handles, _ = ax.get_legend_handles_labels()
        if group["R_um"].isna().any():
            handles.append(Patch(color="0.75", label="failed run"))
        ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
    for ax in axes.flat[len(groups) :]:
        ax.set_visible(False)
    if mappable is not None:
        fig.colorbar(
            mappable,
            ax=axes.ravel().tolist(),
            label="R, max radial displacement in the window (μm)",
            extend="max" if finite.size and vmax < finite.max() else "neither",
        )
    return fig


def _panel_value(column: str, value: Any) -> str:
    if isinstance(value, (int, float, np.integer, np.floating)):
        unit = label(column)[len(_short(column)) :].strip(" ()")
        return f"{_short(column)} = {value:g}" + (f" {unit}" if unit else "")
    return f"{column} = {value}"


def _short(name: str) -> str:
    text = label(name)
    return text[: text.rfind(" (")] if " (" in text else text


def _panel(
    ax: Axes, group: pd.DataFrame, xc: str, yc: str, cmap: Any, vmin: float, vmax: float
) -> Any:
    """One heat map with contours and the optimum; the mappable for the colour bar."""
    xs = np.sort(group[xc].unique())
    ys = np.sort(group[yc].unique())
    mappable = None
    if len(xs) * len(ys) == len(group):  # a full grid
        z = group.pivot(index=yc, columns=xc, values="R_um").loc[ys, xs].to_numpy()
        mappable = ax.pcolormesh(
            xs, ys, np.ma.masked_invalid(z), shading="nearest", cmap=cmap, vmin=vmin, vmax=vmax
        )
        levels = _levels(z)
        if len(xs) > 1 and len(ys) > 1 and len(levels):
            lines = ax.contour(xs, ys, z, levels=levels, colors="white", linewidths=0.6)
            ax.clabel(lines, fmt="%.4g", fontsize=7)
    else:  # scattered points (a random or Latin-hypercube design)
        ok = group[np.isfinite(group["R_um"])]
        if len(ok) >= 3:
            mappable = ax.tricontourf(
                ok[xc], ok[yc], ok["R_um"], levels=14, cmap=cmap, vmin=vmin, vmax=vmax
            )
            levels = _levels(ok["R_um"].to_numpy())
            ax.tricontour(ok[xc], ok[yc], ok["R_um"], levels=levels, colors="white", linewidths=0.6)
        bad = group[~np.isfinite(group["R_um"])]
        ax.scatter(ok[xc], ok[yc], s=4, color="k", alpha=0.4, lw=0)
        if len(bad):
            ax.scatter(bad[xc], bad[yc], s=10, color="0.75", marker="x")
    finite = group[np.isfinite(group["R_um"])]
    if len(finite):
        best = finite.loc[finite["R_um"].idxmin()]
        ax.plot(
            [best[xc]],
            [best[yc]],
            "*",
            color="red",
            markeredgecolor="white",
            ms=15,
            zorder=5,
            label=f"lowest R = {best['R_um']:.1f} μm\n"
            f"({_short(xc)} = {best[xc]:.4g}, {_short(yc)} = {best[yc]:.4g})",
        )
    return mappable


def _levels(z: np.ndarray) -> np.ndarray:
    """Contour levels at the deciles of R, rounded: a landscape's valley holds most of its
    points, so even levels over the range would all lie on its steep side."""
    finite = z[np.isfinite(z)]
    if finite.size < 4 or finite.min() == finite.max():
        return np.array([])
    deciles = np.quantile(finite, np.linspace(0.1, 0.9, 9))
    return np.unique([float(f"{v:.3g}") for v in deciles])


def _parameter_columns(rows: pd.DataFrame) -> list[str]:
    study = rows.attrs.get("study")
    if isinstance(study, Mapping) and "params" in study:
        return [p["name"] for p in study["params"] if p["name"] in rows.columns]
    columns = list(rows.columns)
    if "R_um" not in columns:
        raise InvalidInputError("these rows are not a sweep's (no R_um column)")
    return [c for c in columns[: columns.index("R_um")] if c != "point"]


def _column(name: str, columns: Sequence[str]) -> str:
    for c in columns:
        if c == name or canonical(c) == canonical(name):
            return c
    raise InvalidInputError(
        f"the sweep has no parameter {name} (its parameters: {', '.join(columns) or 'none'})"
    )


def _paths(path: Any, xc: str, yc: str) -> list[dict[str, Any]]:
    """The optimizer results of ``mrsfd optimize --json`` (file or object): each with its
    points over (T, ΔT) and, if it has one, its phase."""
    if (canonical(xc), canonical(yc)) != (ALIASES["T"], ALIASES["dT"]):
        raise InvalidInputError("an optimizer's path is over (T, dT): draw it with x=T, y=dT")
    if hasattr(path, "to_json_dict"):
        data: Any = {"results": [path.to_json_dict()]}
    elif isinstance(path, (str, os.PathLike)):
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except OSError as exc:
            raise InvalidInputError(f"cannot read {os.fspath(path)}: {exc.strerror}") from None
        except ValueError as exc:
            raise InvalidInputError(f"{os.fspath(path)}: not JSON ({exc})") from None
    else:
        data = path
    results = data.get("results", [data]) if isinstance(data, Mapping) else None
    out = []
    for r in results or []:
        if not isinstance(r, Mapping) or "T_s" not in r or "dT_s" not in r:
            raise InvalidInputError(
                "the optimizer JSON has no T_s, dT_s (expected 'mrsfd optimize --json' output)"
            )
        points = [it["centre"][:2] for it in r.get("iterations") or [] if "centre" in it]
        points.append([r["T_s"], r["dT_s"]])
        out.append(
            {
                "points": np.asarray(points, dtype=float),
                "psi_deg": r.get("psi_deg"),
                "method": r.get("method", "optimizer"),
            }
        )
    return out


def _same_panel(path: dict[str, Any], panel: Mapping[str, Any]) -> bool:
    psi = path["psi_deg"]
    for column, value in panel.items():
        if canonical(column) == ALIASES["psi"] and psi is not None:
            return bool(np.isclose(float(value), float(psi)))
    return True


def _draw_path(ax: Axes, path: dict[str, Any]) -> None:
    p = path["points"]
    method = path["method"]
    ax.plot(p[:, 0], p[:, 1], "-o", color="orange", lw=1.2, ms=3, zorder=4, label=f"{method} path")
    ax.plot(
        p[-1:, 0],
        p[-1:, 1],
        "D",
        color="orange",
        markeredgecolor="k",
        ms=7,
        zorder=6,
        label=f"{method} optimum",
    )
