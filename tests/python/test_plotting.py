"""Plots: each accepts and returns its Axes or Figure, and renders to a PNG with Agg."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import mrsfd
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from mrsfd import plotting

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.mark.parametrize("name", ["plot_radial", "plot_orbit", "plot_yz"])
def test_axes_plots_compose(short_result, name, tmp_path):
    fig, (left, right) = plt.subplots(1, 2)
    ax = getattr(short_result, name)(ax=right)
    assert ax is right
    assert not left.lines  # drew where it was told
    assert right.lines
    assert "μm" in right.get_ylabel()
    fig.savefig(tmp_path / f"{name}.png")
    assert (tmp_path / f"{name}.png").read_bytes().startswith(PNG)


@pytest.mark.parametrize("name", ["plot_radial", "plot_orbit", "plot_yz"])
def test_axes_plots_make_their_own_axes(short_result, name):
    ax = getattr(short_result, name)()
    assert isinstance(ax, Axes)


def test_radial_plot_is_in_micrometres_and_marks_r(short_result):
    ax = short_result.plot_radial()
    line = ax.lines[0]
    assert max(line.get_ydata()) == pytest.approx(short_result.radial_m.max() * 1e6)
    assert any(
        f"{short_result.max_radial_displacement_m * 1e6:.1f}" in t.get_text()
        for t in ax.get_legend().get_texts()
    )


def test_schedules_plot_uses_the_given_figure(short_result, tmp_path):
    fig = Figure()
    out = short_result.plot_schedules(fig=fig)
    assert out is fig and len(fig.axes) == 2
    assert "rad/s" in fig.axes[0].get_ylabel() and "(A)" in fig.axes[1].get_ylabel()
    fig.savefig(tmp_path / "schedules.png")
    assert (tmp_path / "schedules.png").read_bytes().startswith(PNG)
    assert isinstance(short_result.plot_schedules(), Figure)


def test_overview(short_result, tmp_path):
    fig = plotting.plot_overview(short_result, fig=Figure(figsize=(8, 6)))
    assert len(fig.axes) == 4
    fig.savefig(tmp_path / "overview.png")
    assert (tmp_path / "overview.png").read_bytes().startswith(PNG)


def test_a_result_without_history_cannot_be_plotted(short_options):
    r = mrsfd.simulate(**short_options, record=False)
    with pytest.raises(ValueError, match="record=True"):
        r.plot_radial()
