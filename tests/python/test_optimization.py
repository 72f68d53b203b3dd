"""The optimization of the current drop (docs/theory/objective.md): the article's evolution
method on its rotor."""

from __future__ import annotations

import math

import mrsfd
import numpy as np
import pytest


@pytest.fixture(scope="module")
def evolution() -> mrsfd.OptimizationResult:
    """ψ = 240° from the article's start (10.7 s, 0.4 s), edges 0.4 s, accuracy 0.025 s."""
    return mrsfd.optimize(psi_deg=240.0)


def test_the_search_from_the_articles_start_converges(evolution):
    assert evolution.termination == "converged"
    assert evolution.method == "evolution"
    assert evolution.psi_deg == 240.0
    # docs/validation.md §10: the optimum lies near T ≈ 10.5 s, ΔT ≈ 0.6 s
    assert evolution.T_s == pytest.approx(10.5, abs=0.05)
    assert evolution.dT_s == pytest.approx(0.6, abs=0.05)
    # the final edges are below the accuracy; the uncertainty is half of them
    last = evolution.iterations[
        evolution.iterations["iteration"] == evolution.iterations["iteration"].max()
    ]
    assert last["edge_T_s"].iloc[0] < 0.025
    assert evolution.uncertainty_s == pytest.approx(
        (last["edge_T_s"].iloc[0] / 2, last["edge_dT_s"].iloc[0] / 2)
    )


def test_the_optimum_is_at_least_as_good_as_every_evaluated_point(evolution):
    history = evolution.history
    assert len(history) == evolution.evaluations
    assert (history["status"] == "ok").all()
    assert evolution.R_um <= history["R_um"].min() + 1e-9
    best = history.loc[history["R_um"].idxmin()]
    assert (best["T_s"], best["dT_s"]) == pytest.approx((evolution.T_s, evolution.dT_s))


def test_about_forty_percent_below_the_sudden_switch_off(evolution):
    sudden = mrsfd.simulate(
        current=mrsfd.LinearCurrentRamp.drop(10.67, 0.0), unbalance_phase_deg=240.0, record=False
    )
    reduction = 1.0 - evolution.R_um / (sudden.max_radial_displacement * 1e6)
    assert 0.35 <= reduction <= 0.45


def test_the_iterations_follow_the_move_halve_rule(evolution):
    table = evolution.iterations
    assert list(table.columns) == [
        "iteration",
        "point",
        "T_s",
        "dT_s",
        "R_um",
        "edge_T_s",
        "edge_dT_s",
        "step",
    ]
    groups = [g.reset_index(drop=True) for _, g in table.groupby("iteration", sort=True)]
    assert all(
        list(g["point"]) == ["centre"] + [f"corner {j}" for j in range(1, 5)] for g in groups
    )
    for current, following in zip(groups[:-1], groups[1:], strict=True):
        centre = current.iloc[0]
        # the corners are the centre ± half an edge
        half = np.array([centre["edge_T_s"], centre["edge_dT_s"]]) / 2
        offsets = current[["T_s", "dT_s"]].to_numpy()[1:] - centre[["T_s", "dT_s"]].to_numpy(float)
        assert np.allclose(np.abs(offsets), half)
        best = current.loc[current["R_um"].idxmin()]
        nxt = following.iloc[0]
        # the next centre is the best of the five points
        assert (nxt["T_s"], nxt["dT_s"]) == pytest.approx((best["T_s"], best["dT_s"]))
        if best["point"] == "centre":
            assert centre["step"] == "halved"
            assert nxt["edge_T_s"] == pytest.approx(centre["edge_T_s"] / 2)
            assert nxt["edge_dT_s"] == pytest.approx(centre["edge_dT_s"] / 2)
        else:
            assert centre["step"] == "moved"
            assert nxt["edge_T_s"] == pytest.approx(centre["edge_T_s"])
            assert nxt["edge_dT_s"] == pytest.approx(centre["edge_dT_s"])
    final = groups[-1]
    assert final.iloc[0]["step"] == "converged"
    assert final["R_um"].idxmin() == 0 or final["R_um"].min() == final["R_um"].iloc[0]


def test_the_json_entry_has_the_cli_shape(evolution):
    data = evolution.to_json_dict()
    assert {"psi_deg", "T_s", "dT_s", "R_um", "evaluations", "iterations"} <= set(data)
    first = data["iterations"][0]
    assert first["centre"][:2] == pytest.approx([10.7, 0.4])
    assert len(first["corners"]) == 4 and all(len(c) == 3 for c in first["corners"])
    assert first["edge_s"] == pytest.approx([0.4, 0.4])
    assert math.isclose(data["R_um"], evolution.R_um)


def test_plot_path_renders_to_png(evolution, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    assert evolution.plot_path(ax=ax) is ax
    fig.savefig(tmp_path / "path.png", format="png")
    assert (tmp_path / "path.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_unknown_method_is_refused():
    with pytest.raises(mrsfd.InvalidInputError, match="method"):
        mrsfd.optimize(method="simulated-annealing")


def test_direct_with_a_small_budget_stays_in_the_box():
    pytest.importorskip("scipy")
    result = mrsfd.optimize(method="direct", maxfun=12)
    assert result.method == "direct"
    assert 1 <= result.evaluations <= 30  # SciPy may overshoot maxfun by a few
    assert 9.2 <= result.T_s <= 11.2 and 0.0 <= result.dT_s <= 2.0
    assert result.R_um == pytest.approx(result.history["R_um"].min())
    assert result.iterations.empty and result.to_json_dict()["iterations"] == []


def test_the_module_docstring_example_runs():
    import doctest

    import mrsfd.optimization

    failures, tried = doctest.testmod(mrsfd.optimization, optionflags=doctest.ELLIPSIS)
    assert tried > 0 and failures == 0
