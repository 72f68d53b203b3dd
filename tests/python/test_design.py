"""Schedule design (docs/design.md, issue 11): the families, the objective, the optimizers, the
API and the `mrsfd design` command. Budgets are tiny: every simulation costs 15-40 ms."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys

import mrsfd
import numpy as np
import pytest
from mrsfd.batch import run_batch
from mrsfd.design import (
    evaluate_schedule,
    evaluations_to_reach,
    make_family,
    minimize,
    parse_robust,
)
from mrsfd.design.objective import Case, DesignObjective
from mrsfd.design.quasi_static import reduce_knots

RUN_UP = mrsfd.CosineRamp.article_run_up()
METHODS = ("evolution", "nelder-mead", "direct", "cma")


# ---- optimizers on test functions, through the batch interface -------------------------------

LOWER = np.array([0.0, -1.0])
UPPER = np.array([4.0, 3.0])
CENTRE = np.array([1.3, 0.7])


def quadratic(points: np.ndarray) -> np.ndarray:
    points = np.atleast_2d(points)
    return np.sum(((points - CENTRE) / (UPPER - LOWER)) ** 2, axis=1) * 100.0


@pytest.mark.parametrize("method", METHODS)
def test_each_optimizer_finds_the_minimum_of_a_shifted_quadratic(method):
    batches: list[int] = []

    def fn(points: np.ndarray) -> np.ndarray:
        batches.append(len(points))
        return quadratic(points)

    found = minimize(method, fn, [3.5, 2.5], LOWER, UPPER, max_evaluations=400, seed=1)
    assert found.value < 0.05, found
    assert np.allclose(found.x, CENTRE, atol=0.05 * 4.0)
    # The history is complete and its best is the result.
    assert len(found.history) == found.evaluations <= 400 + 20
    assert found.value == found.history["value"].min()
    assert found.history["evaluation"].tolist() == list(range(1, found.evaluations + 1))
    if method in ("cma", "evolution"):  # population methods hand over whole batches
        assert max(batches) > 1


# The simplex methods stop on the simplex size (docs/theory/objective.md §5), which in
# Rosenbrock's curved valley comes before the minimum: only the global ones are held to it.
@pytest.mark.parametrize("method", ["direct", "cma"])
def test_global_optimizers_on_rosenbrock_in_a_box(method):
    def rosenbrock(points: np.ndarray) -> np.ndarray:
        x, y = np.atleast_2d(points).T
        return (1 - x) ** 2 + 100 * (y - x**2) ** 2

    found = minimize(method, rosenbrock, [-1.5, 2.0], [-2.0, -1.0], [2.0, 3.0], max_evaluations=600)
    assert found.value < 0.05, found
    assert np.allclose(found.x, [1.0, 1.0], atol=0.25)


def test_a_budget_is_kept_and_the_best_is_never_worse_than_the_start():
    found = minimize("nelder-mead", quadratic, [3.5, 2.5], LOWER, UPPER, max_evaluations=7)
    assert found.termination == "budget"
    assert found.evaluations == 7
    start_value = float(quadratic(np.array([3.5, 2.5]))[0])
    assert found.value <= start_value
    assert evaluations_to_reach(found.history, start_value) == 1
    assert evaluations_to_reach(found.history, -1.0) is None


def test_evolution_refuses_more_than_seven_parameters_and_says_why():
    n = 8
    with pytest.raises(mrsfd.InvalidInputError, match=r"2\^n corners.*n = 8.*257"):
        minimize("evolution", quadratic, np.zeros(n), -np.ones(n), np.ones(n))


def test_ctrl_c_ends_a_search_with_the_evaluations_so_far():
    calls = []

    def fn(points: np.ndarray) -> np.ndarray:
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return quadratic(points)

    with pytest.raises(mrsfd.Interrupted) as caught:
        minimize("nelder-mead", fn, [3.5, 2.5], LOWER, UPPER, max_evaluations=50)
    partial = caught.value.partial
    assert partial.termination == "cancelled" and partial.evaluations == 3
    assert math.isfinite(partial.value)


def test_unknown_method_and_bad_box_are_named():
    with pytest.raises(mrsfd.InvalidInputError, match="method.*allowed: one of evolution"):
        minimize("newton", quadratic, [1, 1], LOWER, UPPER)
    with pytest.raises(mrsfd.InvalidInputError, match=r"start: parameter 1 = 9.0 is outside"):
        minimize("direct", quadratic, [1, 9], LOWER, UPPER)


# ---- families ----------------------------------------------------------------------------------


def test_pwl_parameters_map_to_knots_and_back():
    family = make_family("pwl", RUN_UP, knots=5)
    assert family.dimension == 11  # `--knots 5` has 11 parameters with the departure time
    x = np.array([10.3, 0.1, 0.8, 0.2, 0.8, 0.05, 0.3, 0.4, 0.0, 0.1, 0.2])
    t, i = family.knot_points(x)
    assert t == pytest.approx([10.3, 10.4, 10.6, 10.65, 11.05, 11.15])
    assert i.tolist() == [1.0, 0.8, 0.8, 0.3, 0.0, 0.2]
    schedule = family.schedule(x)
    assert isinstance(schedule, mrsfd.TabulatedCurrent)
    assert family.from_schedule(schedule) == pytest.approx(x)
    assert family.check(x) is not None


def test_pwl_family_runs_exactly_as_the_equivalent_table_and_the_linear_drop():
    pwl = make_family("pwl", RUN_UP, knots=2)
    x = np.array([10.4875, 0.3, 0.45, 0.3125, 0.1])
    t, i = pwl.knot_points(x)
    one = make_family("pwl", RUN_UP, knots=1)
    base = mrsfd.Config.article().replace(
        options=mrsfd.SimulationOptions(record=False, start_time_s=pwl.start_time_s)
    )
    runs = [
        pwl.schedule(x),
        mrsfd.TabulatedCurrent(time_s=list(t), current_a=list(i)),
        one.schedule([10.4875, 0.6125, 0.0]),
        make_family("linear", RUN_UP).schedule([10.4875, 0.6125]),
    ]
    table = run_batch([base.replace(current=s) for s in runs], run_to_end=False)
    assert (table["status"] == 0).all()
    r = table["R_um"].to_numpy()
    # The family's knots are the table's: the same breakpoints, the same bits.
    assert runs[0] == runs[1] and r[0] == r[1]
    # The same current with the same breakpoints: the same R to 1e-9 (an extra knot on the
    # line would restart the integrator there and move R by ~1e-8 relative).
    assert r[2] == pytest.approx(r[3], rel=1e-9)


def test_pchip_through_collinear_knots_is_the_table_through_them():
    pchip = make_family("pchip", RUN_UP, knots=3)
    x = pchip.start()  # the article's optimum through three equal steps: collinear knots
    schedule = pchip.schedule(x)
    assert schedule.kind == "pchip"
    t, i = pchip.knot_points(x)
    table_schedule = mrsfd.TabulatedCurrent(time_s=list(t), current_a=list(i))
    base = mrsfd.Config.article().replace(
        options=mrsfd.SimulationOptions(record=False, start_time_s=pchip.start_time_s)
    )
    table = run_batch(
        [base.replace(current=schedule), base.replace(current=table_schedule)],
        run_to_end=False,
    )
    assert (table["status"] == 0).all()
    assert table["R_um"][0] == pytest.approx(table["R_um"][1], rel=1e-9)


def test_a_rate_bound_stretches_the_gaps_by_construction():
    family = make_family("pwl", RUN_UP, knots=3, max_rate_a_per_s=2.0)
    t, i = family.knot_points([10.3, 0.001, 0.0, 0.001, 1.0, 0.5, 0.8])
    slopes = np.abs(np.diff(i)) / np.diff(t)
    assert np.all(slopes <= 2.0 + 1e-12)
    assert np.diff(t) == pytest.approx([0.5, 0.5, 0.5])  # the last: as given, 0.5 > 0.1


def test_speed_family_box_is_the_run_up_range_and_its_rate_bound_uses_the_peak_acceleration():
    family = make_family("speed", RUN_UP, knots=2, max_rate_a_per_s=5.0)
    assert family.names[0] == "omega_dep_rad_s"
    assert family.lower[0] == 150.0 and family.upper[0] == 250.0
    w, i = family.knot_points([190.0, 0.1, 0.5, 0.1, 0.0])
    peak = math.pi * 100.0 / 2.0  # max dω/dt of the article's cosine ramp, rad/s²
    assert np.all(np.abs(np.diff(i)) / np.diff(w) * peak <= 5.0 + 1e-9)


def test_feedback_family_maps_thresholds_in_micrometres():
    family = make_family("feedback", RUN_UP, sample_period_s=2e-3)
    s = family.schedule([320.0, 500.0, 0.2])  # a band wider than the threshold: never back
    assert s.switch_down_above_m == pytest.approx(320e-6)
    assert s.switch_up_below_m == 0.0
    assert s.sample_period_s == 2e-3 and s.ramp_s == 0.2
    assert family.from_schedule(family.schedule([320.0, 100.0, 0.2])) == pytest.approx(
        [320.0, 100.0, 0.2]
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"name": "spline"}, r"invalid family: 'spline' \(allowed: one of linear, pwl"),
        ({"name": "pwl", "knots": 0}, r"invalid knots: 0 \(allowed: 1 to 20 free knots\)"),
        ({"name": "pwl", "knots": 21}, r"invalid knots: 21"),
        ({"name": "pwl", "knots": 2.0}, r"invalid knots: 2.0 \(allowed: an integer\)"),
        ({"name": "pwl", "max_rate_a_per_s": -1.0}, r"max_rate_a_per_s: -1.0 \(allowed: a pos"),
        ({"name": "pwl", "max_current_a": 0.0}, r"max_current_a: 0.0"),
        ({"name": "linear", "max_rate_a_per_s": 1.0}, r"not an option of the linear family"),
        ({"name": "feedback", "measured": "shaft"}, r"measured: 'shaft' \(allowed: \"disc\""),
        ({"name": "feedback", "sample_period_s": 1.0}, r"sample_period_s: 1.0 \(allowed: 1e-05"),
    ],
)
def test_bad_family_settings_are_named(kwargs, match):
    name = kwargs.pop("name")
    with pytest.raises(mrsfd.InvalidInputError, match=match):
        make_family(name, RUN_UP, **kwargs)


def test_a_run_down_is_refused_by_the_families():
    with pytest.raises(mrsfd.InvalidInputError, match="run-up"):
        make_family("pwl", mrsfd.CosineRamp.article_run_down())


def test_knots_out_of_order_or_out_of_bounds_name_the_knot():
    family = make_family("pwl", RUN_UP, knots=3)
    with pytest.raises(mrsfd.InvalidInputError, match=r"knot 2 at 10.5 s is not after knot 1"):
        family.from_knots([10.3, 10.6, 10.5, 10.9], [1.0, 0.5, 0.4, 0.0])
    with pytest.raises(mrsfd.InvalidInputError, match=r"knot 3 \(I_3_a\) = 1.5 A is outside"):
        family.from_knots([10.3, 10.6, 10.7, 10.9], [1.0, 0.5, 0.4, 1.5])
    with pytest.raises(mrsfd.InvalidInputError, match=r"knot 0 \(t_dep_s, the departure\)"):
        family.check([8.0, 0.1, 0.5, 0.1, 0.5, 0.1, 0.0])
    with pytest.raises(mrsfd.InvalidInputError, match=r"knot 0 \(the departure\) has 0.5 A"):
        family.from_knots([10.3, 10.6, 10.7, 10.9], [0.5, 0.5, 0.4, 0.0])
    with pytest.raises(mrsfd.InvalidInputError, match=r"3 values for the pwl family"):
        family.check([10.3, 0.1, 0.5])


def test_design_refuses_a_bad_start_before_any_run():
    with pytest.raises(mrsfd.InvalidInputError, match=r"knot 1 \(dt_1_s\) = 0.0 s is outside"):
        mrsfd.design.design("pwl", knots=1, method="nelder-mead", start=[10.4, 0.0, 0.0])


# ---- the objective -----------------------------------------------------------------------------


def test_parse_robust_names_and_units():
    assert parse_robust("psi=0,120,240") == ("psi_deg", (0.0, 120.0, 240.0))
    assert parse_robust("t_a=0.8:1.2:3") == ("t_a_s", (0.8, 1.0, 1.2))
    key, values = parse_robust("e_T=40,60")
    assert key == "e_T_m" and values == pytest.approx((40e-6, 60e-6))
    with pytest.raises(mrsfd.InvalidInputError, match=r"bad range '1:2' in 'e_T=1:2'"):
        parse_robust("e_T=1:2")
    with pytest.raises(mrsfd.InvalidInputError, match=r"unknown name 'zeta'.*e_T"):
        parse_robust("zeta=1")
    with pytest.raises(mrsfd.InvalidInputError, match=r"e_T > 0"):
        parse_robust("e_T=0,50")


def test_the_whole_run_objective_sees_a_late_peak_the_window_misses():
    # docs/theory/objective.md §1: a switch-off at 11.5 s, after the window [10.2, 11.2] s,
    # leaves R = 453.7 μm (the locked resonance) but excites 488 μm after the window.
    late = mrsfd.LinearCurrentRamp.drop(11.5, 0.0)
    window = evaluate_schedule(late, objective="window")
    run = evaluate_schedule(late, objective="run")
    assert window.value == pytest.approx(window.R_um) == pytest.approx(453.7, abs=0.5)
    assert run.value == pytest.approx(run.R_run_um)
    assert run.value > window.value + 20.0


def test_the_robust_worst_case_is_no_less_than_each_case():
    family = make_family("linear", RUN_UP)
    cases = [Case(0.0), Case(120.0, t_a_s=0.9), Case(240.0, e_T_m=40e-6)]
    goal = DesignObjective(family, mrsfd.Config.article(), cases=cases, energy_weight=1.0)
    values = goal(np.array([[10.4875, 0.6125], [10.6, 0.3], [20.0, 0.1]]))
    assert values[2] == math.inf  # outside the box: not run
    history = goal.history()
    assert len(history) == 2 and goal.runs == 6  # one batch of 2 candidates x 3 cases
    labels = [c.label() for c in cases]
    assert labels == ["psi=0", "psi=120,t_a=0.9", "psi=240,e_T=40"]
    for k, row in history.iterrows():
        per_case = [row[f"J_um[{lab}]"] for lab in labels]
        assert values[k] == row["value"] == max(per_case)
        assert all(row["worst_case_R_um"] >= row[f"R_um[{lab}]"] for lab in labels)
        # the penalty: J = R + W ∫I² dt with W = 1 μm/(A² s)
        lab = labels[0]
        assert row[f"J_um[{lab}]"] == pytest.approx(
            row[f"R_run_um[{lab}]"] + row[f"coil_energy_a2s[{lab}]"]
        )
    assert goal(np.array([[10.4875, 0.6125]]))[0] == values[0]  # a repeat is not run again
    assert goal.runs == 6
    # Each case is the run mrsfd.simulate gives with that case's phase, run-up and unbalance,
    # from the family's start (9.2 s) to t_end: the t_a and e_T cases are not the nominal run.
    article = mrsfd.Model.article()
    by_hand = {
        labels[0]: (article, RUN_UP, 0.0),
        labels[1]: (article, RUN_UP.replace(duration_s=0.9), 120.0),
        labels[2]: (article.replace(unbalance_eccentricity_m=40e-6), RUN_UP, 240.0),
    }
    for k, x in enumerate([(10.4875, 0.6125), (10.6, 0.3)]):
        row = history.iloc[k]
        for lab, (model, speed, psi) in by_hand.items():
            alone = mrsfd.simulate(
                model,
                speed=speed,
                current=mrsfd.LinearCurrentRamp.drop(*x),
                unbalance_phase_deg=psi,
                start_time_s=family.start_time_s,
                record=False,
            )
            window, whole = alone.max_radial_displacement_m, alone.max_radial_displacement_run_m
            assert row[f"R_um[{lab}]"] == pytest.approx(window * 1e6, rel=1e-9)
            assert row[f"R_run_um[{lab}]"] == pytest.approx(whole * 1e6, rel=1e-9)
            assert row[f"coil_energy_a2s[{lab}]"] == pytest.approx(alone.coil_energy_a2s, rel=1e-9)
    # The cases differ (a case silently run as the nominal one would give equal R).
    r = [history.iloc[0][f"R_um[{lab}]"] for lab in labels]
    assert len({round(v, 6) for v in r}) == 3


def test_coil_energy_of_the_drop():
    drop = mrsfd.LinearCurrentRamp.drop(10.5, 0.6)
    # 1 A from 9.2 s to 10.5 s, then (1 - s)² over 0.6 s: 1.3 + 0.2 (by hand, below)
    table = run_batch(
        [
            mrsfd.Config.article().replace(
                current=drop,
                options=mrsfd.SimulationOptions(record=False, start_time_s=9.2),
            )
        ]
    )
    assert table["status"][0] == 0
    # the core's, of the actual current (τ_coil = 0)
    assert table["coil_energy_a2s"][0] == pytest.approx(1.5, rel=1e-6)


# ---- the quasi-static start --------------------------------------------------------------------


def test_knot_reduction_keeps_the_switch_of_the_envelope():
    w = np.arange(150.0, 251.0, 4.0)
    i = np.where(w < 200.0, 1.0, 0.0)
    i[:2] = 0.25
    speeds, currents = reduce_knots(w, i, knots=3, initial_a=1.0)
    assert speeds[0] == 150.0 and currents[0] == 1.0
    assert (198.0, 1.0) in zip(speeds, currents, strict=True)
    assert (202.0, 0.0) in zip(speeds, currents, strict=True)
    full_w, full_i = reduce_knots(w, i, knots=None, initial_a=1.0)
    assert np.all(np.diff(full_w) > 0) and full_i[-1] == 0.0


# ---- the API and the command line --------------------------------------------------------------


def test_design_api_on_the_article_problem_improves_on_a_start_away_from_the_optimum():
    # A late, slow drop 33 μm above the article's optimum (measured 428.28 μm; 394.65 after 6
    # candidates): a search that returned its start would fail the strict improvement.
    start = [10.7, 0.8, 0.2]
    result = mrsfd.design.design(
        "pwl", knots=1, method="nelder-mead", max_evaluations=6, objective="window", start=start
    )
    first = result.history.iloc[0]
    assert [first[n] for n in ("t_dep_s", "dt_1_s", "I_1_a")] == start
    assert result.value < first["value"] - 5.0
    assert result.value == result.history["value"].min()
    assert list(result.parameters.values()) != pytest.approx(start)
    assert result.worst_case_R_um == pytest.approx(result.R_um)  # no robust set: one case
    assert result.evaluations == len(result.history) <= 6
    assert isinstance(result.schedule, mrsfd.TabulatedCurrent)
    data = result.to_json_dict()
    json.dumps(data)  # plain JSON
    assert data["schedule"]["kind"] == "table"


def run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONIOENCODING": "utf-8"}
    env.pop("MRSFD_TRACEBACK", None)
    return subprocess.run(
        [sys.executable, "-m", "mrsfd", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
    )


DESIGN_KEYS = {
    "family",
    "R_um",
    "R_run_um",
    "worst_case_R_um",
    "evaluations",
    "wall_time_s",
    "schedule",
    "article",
}


# Each search starts away from its optimum, so a result equal to the start would fail: the pwl
# start is the article's drop, not the best of the lagged coil over ψ = 180°, 240° (measured:
# worst case 399.75 → 396.89 μm in 10 candidates); the speed family's is the quasi-static
# I*(ω) (444.1 → 394.8 μm in 8).
@pytest.mark.parametrize(
    ("family", "args", "tau", "start_report"),
    [
        (
            "pwl",
            ["--knots", "1", "--robust", "psi=180,240", "--max-evaluations", "10"],
            0.05,
            "article",
        ),
        ("speed", ["--knots", "1", "--max-evaluations", "8"], 0.02, "quasi_static"),
    ],
)
def test_cli_json_keys_save_and_simulate_give_the_same_r(tmp_path, family, args, tau, start_report):
    saved = tmp_path / "designed.toml"
    plot = tmp_path / "designed.png"
    done = run(
        "design",
        "--family",
        family,
        *args,
        "--method",
        "nelder-mead",
        "--coil-time-constant",
        str(tau),
        "--json",
        "--save",
        str(saved),
        "--plot",
        str(plot),
    )
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert DESIGN_KEYS <= set(data)
    assert data["family"] == family and data["evaluations"] <= int(args[-1])
    knots = "time_s" if family == "pwl" else "speed_rad_s"
    assert set(data["schedule"]) == {"kind", knots, "current_a"}
    assert data["worst_case_R_um"] >= max(c["R_um"] for c in data["cases"]) - 1e-9
    assert {"R_um", "worst_case_R_um", "schedule"} <= set(data["article"])
    assert data["settings"]["coil_time_constant_s"] == tau
    assert plot.stat().st_size > 10_000
    # The search moved: the result is not its start, and strictly better than it on the same
    # footing (the start's report: the article's drop for pwl, the quasi-static law for speed).
    start = data["settings"]["search"]["start"]
    assert list(data["parameters"].values()) != pytest.approx(start, abs=1e-6)
    if family == "pwl":
        assert start == pytest.approx([10.4875, 0.6125, 0.0])
    assert data["worst_case_R_um"] < data[start_report]["worst_case_R_um"] - 1.0

    config = mrsfd.load_config(saved)
    assert config.current.to_dict() == data["schedule"]
    assert config.model.fluid.coil_time_constant_s == tau
    again = run("simulate", "--config", str(saved), "--json")
    assert again.returncode == 0, again.stderr
    summary = json.loads(again.stdout)
    assert summary["max_radial_displacement_um"] == pytest.approx(data["R_um"], rel=1e-9)
    assert summary["max_radial_displacement_run_um"] == pytest.approx(data["R_run_um"], rel=1e-9)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--knots", "0"], "--knots: invalid positive integer value"),
        (["--robust", "e_T=abc"], "bad value in 'e_T=abc'"),
        (["--robust", "psi=0", "--robust", "psi=60"], "--robust psi given twice"),
        (["--family", "linear", "--knots", "2"], "--knots is not an option of the linear"),
        (["--energy-weight", "-1"], "invalid energy_weight: -1.0"),
    ],
)
def test_cli_usage_errors_are_one_line(args, message):
    done = run("design", "--method", "nelder-mead", *args)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("mrsfd: error: ") and message in done.stderr
    assert done.stderr.count("\n") == 1


def test_ctrl_c_in_the_batch_ends_the_design_with_the_best_so_far(monkeypatch):
    from mrsfd.design import objective as objective_module

    real = objective_module.run_batch
    calls = []

    def interrupted_on_the_third(configs, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise mrsfd.Interrupted("interrupted")
        return real(configs, **kwargs)

    monkeypatch.setattr(objective_module, "run_batch", interrupted_on_the_third)
    with pytest.raises(mrsfd.Interrupted) as caught:
        mrsfd.design.design("linear", method="nelder-mead", max_evaluations=20)
    partial = caught.value.partial
    assert partial.termination == "cancelled"
    assert partial.evaluations == len(partial.history) == 2
    assert partial.value == partial.history["value"].min()


def test_the_speed_family_switches_at_the_same_speeds_whatever_t_a():
    family = make_family("speed", RUN_UP, knots=1)
    schedule = family.schedule([195.0, 5.0, 0.0])  # 1 A until 195 rad/s, 0 A from 200 rad/s
    for t_a in (0.8, 1.2):
        config = mrsfd.Config.article().replace(
            speed=RUN_UP.replace(duration_s=t_a), current=schedule
        )
        run = config.simulate(t_end_s=10.2 + t_a, record=True)
        full = run.omega_rad_s < 195.0 - 1e-9
        off = run.omega_rad_s > 200.0 + 1e-9
        assert np.allclose(run.current_a[full], 1.0) and np.allclose(run.current_a[off], 0.0)


def test_a_rate_bound_holds_for_the_pchip_cubic_not_only_its_secants():
    from scipy.interpolate import PchipInterpolator

    family = make_family("pchip", RUN_UP, knots=3, max_rate_a_per_s=2.0)
    # Knots that a secant bound alone lets the cubic overshoot in slope (measured 2.64 A/s).
    x = [10.3, 0.001, 0.9, 0.001, 0.1, 0.001, 0.0]
    t, i = family.knot_points(x)
    fine = np.linspace(t[0], t[-1], 20001)
    slope = np.abs(np.gradient(PchipInterpolator(t, i)(fine), fine))
    assert slope.max() <= 2.0 + 1e-6


def test_the_speed_familys_rate_bound_holds_on_the_shortest_run_up_of_a_robust_set():
    robust = {"t_a_s": [0.8, 1.2]}
    config = mrsfd.Config.article()
    result = mrsfd.design.design(
        "speed",
        knots=1,
        method="nelder-mead",
        max_evaluations=3,
        max_rate_a_per_s=5.0,
        robust=robust,
        start=[190.0, 0.1, 0.0],
    )
    w = np.asarray(result.schedule.speed_rad_s)
    i = np.asarray(result.schedule.current_a)
    fastest = math.pi * 100.0 / (2.0 * 0.8)  # max dω/dt of the 0.8 s run-up
    assert np.all(np.abs(np.diff(i)) / np.diff(w) * fastest <= 5.0 + 1e-9)
    assert config.speed.duration_s == 1.0


def test_a_feedback_design_is_valid_everywhere_in_its_box_and_keeps_the_rate_bound():
    family = make_family("feedback", RUN_UP, max_rate_a_per_s=4.0)
    assert family.lower[2] == pytest.approx(0.25)  # 1 A at 4 A/s
    for corner in (family.lower, family.upper, (family.lower + family.upper) / 2):
        s = family.schedule(corner)
        assert s.switch_up_below_m < s.switch_down_above_m
    with pytest.raises(mrsfd.InvalidInputError, match="max_rate_a_per_s"):
        make_family("feedback", RUN_UP, max_rate_a_per_s=0.1)


def test_a_speed_law_runs_a_run_down_at_its_own_speeds():
    law = mrsfd.SpeedTableCurrent(speed_rad_s=[170.0, 190.0], current_a=[1.0, 0.0])
    down = mrsfd.Config.article().replace(speed=RUN_UP.mirrored(), current=law)
    run = down.simulate(record=True)
    np.testing.assert_allclose(
        run.current_a, np.interp(run.omega_rad_s, [170.0, 190.0], [1.0, 0.0]), atol=1e-12
    )
    assert run.current_a[0] == 0.0 and run.current_a[-1] == 1.0


# ---- promises of docs/design.md ------------------------------------------------------------------


def test_evolution_on_the_linear_family_is_the_articles_optimum_as_mrsfd_optimize():
    """docs/design.md §5: the evolution method on the linear family ends on the article's
    optimum (10.4875 s, 0.6125 s), R = 395.109 μm, in 30 evaluations, as mrsfd.optimize
    (docs/theory/objective.md §3): the same candidates in the same order."""
    result = mrsfd.design.design("linear", method="evolution")
    reference = mrsfd.optimize()
    assert (reference.T_s, reference.dT_s) == pytest.approx((10.4875, 0.6125), abs=1e-12)
    assert (result.parameters["T_s"], result.parameters["dT_s"]) == pytest.approx(
        (reference.T_s, reference.dT_s), abs=1e-12
    )
    assert result.evaluations == reference.evaluations == 30
    assert result.termination == reference.termination == "converged"
    np.testing.assert_allclose(
        result.history[["T_s", "dT_s"]].to_numpy(),
        reference.history[["T_s", "dT_s"]].to_numpy(),
        atol=1e-12,
    )
    # The design's runs start a second earlier (9.2 s) on the same settled orbit: 1e-9.
    assert result.R_um == pytest.approx(reference.R_um, rel=1e-9)
    assert round(result.R_um, 3) == 395.109
    assert result.article.R_um == pytest.approx(result.R_um, rel=1e-9)  # the same drop


def test_the_quasi_static_start_of_the_speed_family_end_to_end(monkeypatch):
    """docs/design.md §6 on the article's rotor: I*(ω) over 26 speeds is 1 A at 198 rad/s,
    0 A from 202 rad/s and 0.25-0.75 A below; reduced to three knots it is the speed family's
    first candidate, reported on the same footing, R = 629 μm, far above the article's drop."""
    import mrsfd.response

    responses = []
    real = mrsfd.response.frequency_response

    def recorded(*args, **kwargs):
        responses.append(real(*args, **kwargs))
        return responses[-1]

    monkeypatch.setattr(mrsfd.response, "frequency_response", recorded)
    result = mrsfd.design.design("speed", knots=3, method="nelder-mead", max_evaluations=1)
    assert len(responses) == 1
    envelope = responses[0].envelope
    w = np.array(envelope["speeds_rad_s"])
    i = np.array(envelope["current_a"], dtype=float)
    assert w.tolist() == pytest.approx(np.linspace(150.0, 250.0, 26).tolist())
    assert i[w == 198.0].tolist() == [1.0]
    assert np.all(i[w >= 202.0] == 0.0)
    assert np.all((i[w < 198.0] >= 0.25) & (i[w < 198.0] <= 0.75))

    speeds, currents = reduce_knots(w, i, knots=3, initial_a=1.0)
    quasi = result.quasi_static
    assert quasi is not None
    assert quasi.schedule == mrsfd.SpeedTableCurrent(
        speed_rad_s=speeds.tolist(), current_a=currents.tolist()
    )
    family = make_family("speed", RUN_UP, knots=3)
    assert result.settings["search"]["start"] == pytest.approx(
        family.from_knots(speeds, currents).tolist()
    )
    first = result.history.iloc[0]
    assert first["value"] == pytest.approx(quasi.value, rel=1e-9)
    assert quasi.R_um == pytest.approx(629.0, abs=0.5)
    alone = mrsfd.simulate(current=quasi.schedule, start_time_s=family.start_time_s, record=False)
    assert quasi.R_um == pytest.approx(alone.max_radial_displacement_m * 1e6, rel=1e-9)
    assert quasi.R_um > result.article.R_um + 200.0


def test_cli_objective_run_takes_the_peak_after_the_window(tmp_path):
    """--objective run (docs/design.md §3): with a window that ends before the peak, the value
    is R over the whole run, not over the window (the window objective's value)."""
    config = tmp_path / "short_window.toml"
    article = mrsfd.Config.article()
    short = dataclasses.replace(article.options, window_s=(10.2, 10.6))
    config.write_text(article.replace(options=short).to_toml())
    values = {}
    for objective in ("window", "run"):
        done = run(
            "design",
            "--family",
            "linear",
            "--method",
            "nelder-mead",
            "--max-evaluations",
            "1",
            "--objective",
            objective,
            "--config",
            str(config),
            "--json",
        )
        assert done.returncode == 0, done.stderr
        data = json.loads(done.stdout)
        assert data["settings"]["objective"]["objective"] == objective
        assert data["settings"]["objective"]["run_to_end"] == (objective == "run")
        values[objective] = data
    window, whole = values["window"], values["run"]
    # The same candidate (the start, 10.7 s and 0.4 s) and its runs to t_end for the report:
    # measured R 272.23 μm over [10.2, 10.6] s, 409.02 μm over the run.
    assert window["parameters"] == whole["parameters"]
    assert window["R_run_um"] == pytest.approx(whole["R_run_um"], rel=1e-12)
    assert window["R_run_um"] > window["R_um"] + 20.0  # the peak comes after 10.6 s
    assert window["value"] == pytest.approx(window["R_um"], rel=1e-12)
    assert whole["value"] == pytest.approx(whole["R_run_um"], rel=1e-12)
