"""The robust schedule (docs/theory/objective.md §9): the worst case over the cases, each case's
own optimum checked from several starts, the CLI's ``--robust`` and its JSON."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import mrsfd
import numpy as np
import pytest
from mrsfd import _core
from mrsfd.robust import parse_robust_spec

# Coarser than the article's 0.025 s and a smaller DIRECT budget than its 60, so that the module
# runs in well under a minute; the properties tested do not depend on either.
ACCURACY = 0.2
MAXFUN = 20

#: The keys of ``mrsfd optimize --robust ... --json`` (docs/reference/cli.md).
TOP_KEYS = {
    "T_s",
    "dT_s",
    "worst_case_R_um",
    "cases",
    "method",
    "found_by",
    "termination",
    "uncertainty_s",
    "evaluations",
    "runs",
    "own_evaluations",
    "wall_time_s",
    "bounds",
    "run_down",
    "check_own_optima",
    "settled",
    "searches",
    "own_searches",
    "candidates",
}
CASE_KEYS = {
    "psi_deg",
    "R_um",
    "own_optimum_R_um",
    "own_optimum_T_s",
    "own_optimum_dT_s",
    "own_optimum_method",
    "own_optimum_start",
    "worse_by_um",
    "worse_by_percent",
    "worst",
}


@pytest.fixture(scope="module")
def phases() -> mrsfd.RobustResult:
    """Two phases, the full check of the own optima."""
    return mrsfd.optimize_robust(psi_deg=(0.0, 240.0), accuracy=ACCURACY, maxfun=MAXFUN)


@pytest.fixture(scope="module")
def with_t_a() -> mrsfd.RobustResult:
    """One phase over two acceleration times (the check of the own optima runs in
    ``test_cli_json_keys``)."""
    return mrsfd.optimize_robust(
        psi_deg=(240.0,), t_a_s=(0.9, 1.1), accuracy=ACCURACY, check_own_optima=False
    )


def _speed(row) -> mrsfd.CosineRamp:
    speed = mrsfd.CosineRamp.article_run_up()
    t_a = getattr(row, "t_a_s", None)
    return speed if t_a is None or np.isnan(t_a) else speed.replace(duration_s=float(t_a))


@pytest.mark.parametrize("name", ["phases", "with_t_a"])
def test_worst_case_is_the_max_over_the_cases_of_simulate(name, request):
    robust = request.getfixturevalue(name)
    drop = mrsfd.LinearCurrentRamp.drop(start_s=robust.T_s, duration_s=robust.dT_s)
    again = []
    for row in robust.cases.itertuples(index=False):
        run = mrsfd.simulate(speed=_speed(row), current=drop, unbalance_phase_deg=row.psi_deg)
        again.append(run.max_radial_displacement * 1e6)
        assert row.R_um == pytest.approx(again[-1], rel=1e-9, abs=0.0)
    assert robust.worst_case_R_um == pytest.approx(max(again), rel=1e-9, abs=0.0)
    assert robust.worst_case_R_um == robust.cases["R_um"].max()
    assert robust.cases["worst"].sum() == 1
    assert robust.cases.loc[robust.cases["worst"], "R_um"].item() == robust.worst_case_R_um


def test_no_case_beats_its_own_optimum_found_from_several_starts(phases):
    assert phases.settled
    cases, own = phases.cases, phases.own_searches
    assert (cases["R_um"] >= cases["own_optimum_R_um"]).all()
    assert (cases["worse_by_um"] == cases["R_um"] - cases["own_optimum_R_um"]).all()
    for row in cases.itertuples(index=False):
        mine = own[own["psi_deg"] == row.psi_deg]
        # the evolution method from at least five places, and the other two methods
        assert set(mine["method"]) == {"evolution", "nelder-mead", "direct"}
        assert mine.loc[mine["method"] == "evolution", "start"].nunique() >= 5
        assert "robust schedule" in set(mine["start"])
        # the reported own optimum is the best of every start tried, and says which it was
        best = mine.loc[mine["R_um"].idxmin()]
        assert row.own_optimum_R_um == mine["R_um"].min()
        assert (row.own_optimum_T_s, row.own_optimum_dT_s) == (best["T_s"], best["dT_s"])
        assert (row.own_optimum_method, row.own_optimum_start) == (best["method"], best["start"])


def test_a_single_case_is_mrsfd_optimize():
    """The Python evolution method is the core's, rule for rule: the same points in the same
    order, the same optimum, evaluations and ±."""
    robust = mrsfd.optimize_robust(psi_deg=(240.0,), check_own_optima=False)
    core = mrsfd.optimize(psi_deg=240.0)
    assert (robust.T_s, robust.dT_s, robust.worst_case_R_um) == (core.T_s, core.dT_s, core.R_um)
    assert robust.evaluations == core.evaluations
    assert robust.uncertainty_s == core.uncertainty_s
    assert robust.termination == core.termination == "converged"
    ours = robust.history[["T_s", "dT_s", "worst_case_R_um"]].to_numpy()
    assert np.array_equal(ours, core.history[["T_s", "dT_s", "R_um"]].to_numpy())
    assert robust.cases["own_optimum_R_um"].item() == core.R_um


@pytest.mark.parametrize(
    "kwargs",
    [
        {"start": (9.3, 0.1), "accuracy": 0.1},  # corners outside the box: +∞, not run
        {"max_evaluations": 7},  # the budget ends the search within an iteration
    ],
)
def test_the_evolution_rules_match_the_core_at_the_box_and_the_budget(kwargs):
    robust = mrsfd.optimize_robust(psi_deg=(240.0,), check_own_optima=False, **kwargs)
    core = mrsfd.optimize(psi_deg=240.0, **kwargs)
    assert (robust.T_s, robust.dT_s, robust.worst_case_R_um) == (core.T_s, core.dT_s, core.R_um)
    assert robust.evaluations == core.evaluations
    assert robust.termination == core.termination
    ours = robust.history[["T_s", "dT_s"]].to_numpy()
    assert np.array_equal(ours, core.history[["T_s", "dT_s"]].to_numpy())


def _worst_case_at(t_s: float, dt_s: float, psi: list[float]) -> float:
    table = mrsfd.evaluate_batch(
        start_s=[t_s] * len(psi), duration_s=[dt_s] * len(psi), unbalance_phase_deg=psi
    )
    assert (table["status"] == 0).all()
    return float(table["R_um"].max())


def test_the_robust_schedule_is_no_worse_than_any_candidate_and_no_better_than_any_case(phases):
    psi = list(phases.cases["psi_deg"])
    own = phases.cases["own_optimum_R_um"]
    # a case's own optimum is a lower bound of R there, so of W
    assert phases.worst_case_R_um >= own.max() >= own.min()
    # W at every schedule the study computed, recomputed here, is no better than the robust one
    schedules = {(r.T_s, r.dT_s) for r in phases.own_searches.itertuples(index=False)}
    schedules |= {(r.T_s, r.dT_s) for r in phases.searches.itertuples(index=False)}
    assert len(schedules) >= 6
    for t_s, dt_s in sorted(schedules):
        assert phases.worst_case_R_um <= _worst_case_at(t_s, dt_s, psi), (t_s, dt_s)
    for row in phases.candidates.itertuples(index=False):
        assert row.worst_case_R_um == _worst_case_at(row.T_s, row.dT_s, psi)


@pytest.mark.parametrize("method", ["nelder-mead", "direct"])
def test_the_other_methods_minimize_the_worst_case(method):
    robust = mrsfd.optimize_robust(
        psi_deg=(0.0, 240.0), method=method, maxfun=20, check_own_optima=False
    )
    history = robust.history
    assert robust.method == method and len(history) == robust.evaluations > 3
    # the optimum is the best point evaluated, and each value is the max over the cases
    assert robust.worst_case_R_um == history["worst_case_R_um"].min()
    per_case = history[[c for c in history if c.startswith("R_um[")]].to_numpy()
    assert np.array_equal(per_case.max(axis=1), history["worst_case_R_um"].to_numpy())
    assert robust.worst_case_R_um < history["worst_case_R_um"].iloc[0]
    if method == "direct":
        assert robust.uncertainty_s is None
    else:  # SciPy's simplex from the core's: the start, then one edge along each axis
        start = history[["T_s", "dT_s"]].to_numpy()[:3]
        assert np.allclose(start, [[10.7, 0.4], [11.1, 0.4], [10.7, 0.8]], rtol=0, atol=1e-15)


def test_a_cancel_token_stops_it_with_the_result_so_far():
    token = _core.CancelToken()
    events = []

    def on_event(event):
        events.append(event)
        if event.kind == "own":  # the robust search is done, the first own optimum too
            token.cancel()

    with pytest.raises(mrsfd.Interrupted) as info:
        mrsfd.optimize_robust(
            psi_deg=(0.0, 240.0), accuracy=ACCURACY, cancel=token, on_event=on_event
        )
    partial = info.value.partial
    assert isinstance(partial, mrsfd.RobustResult) and partial.termination == "cancelled"
    assert events[0].kind == "robust" and partial.worst_case_R_um == partial.cases["R_um"].max()
    assert 1 <= len(partial.own_searches) < 18


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("psi=0,60,120", ("psi_deg", (0.0, 60.0, 120.0))),
        ("psi=0:300:6", ("psi_deg", (0.0, 60.0, 120.0, 180.0, 240.0, 300.0))),
        ("t_a=0.8:1.2:3", ("t_a_s", (0.8, 1.0, 1.2))),
        ("speed.duration_s=1", ("t_a_s", (1.0,))),
    ],
)
def test_specs(spec, expected):
    name, values = parse_robust_spec(spec)
    assert name == expected[0] and values == pytest.approx(expected[1], abs=1e-15)


def test_the_api_refuses_bad_cases():
    with pytest.raises(mrsfd.InvalidInputError, match="psi_deg is empty"):
        mrsfd.optimize_robust(psi_deg=())
    with pytest.raises(mrsfd.InvalidInputError, match="cosine_ramp"):
        mrsfd.optimize_robust(t_a_s=(1.0,), speed=mrsfd.ConstantSpeed(200.0))
    with pytest.raises(mrsfd.InvalidInputError, match="design box"):
        mrsfd.optimize_robust(start=(12.0, 0.4))


# ---- the command line -----------------------------------------------------------------------


def run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONIOENCODING": "utf-8"}
    env.pop("MRSFD_TRACEBACK", None)
    return subprocess.run(
        [sys.executable, "-m", "mrsfd", *args], capture_output=True, text=True, env=env, timeout=120
    )


def test_cli_json_keys():
    done = run(
        "optimize",
        "--robust",
        "psi=240",
        "--robust",
        "t_a=0.9:1.1:2",
        "--tol",
        "0.4",
        "--maxfun",
        "5",
        "--json",
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    data = json.loads(done.stdout)
    assert set(data) == TOP_KEYS
    assert [(c["psi_deg"], c["t_a_s"]) for c in data["cases"]] == [(240.0, 0.9), (240.0, 1.1)]
    for case in data["cases"]:
        assert set(case) == CASE_KEYS | {"t_a_s"}
        assert case["R_um"] >= case["own_optimum_R_um"]
    assert data["worst_case_R_um"] == max(c["R_um"] for c in data["cases"])


def test_the_api_json_without_t_a_has_the_same_keys(phases):
    data = phases.to_json_dict()
    assert set(data) == TOP_KEYS
    assert all(set(case) == CASE_KEYS for case in data["cases"])
    json.dumps(data, allow_nan=False)


def test_cli_table():
    done = run("optimize", "--robust", "psi=240", "--tol", "0.4", "--maxfun", "5")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("robust schedule over 1 case, method evolution: T = ")
    assert lines[1].startswith("worst-case R = ") and lines[2].startswith("found by ")
    assert lines[4].split()[:2] == ["psi", "(deg)"]
    assert [line.split()[0] for line in lines[5:]] == ["240"]


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--robust", "phase=0,60"], "'phase'"),
        (["--robust", "psi="], "psi="),
        (["--robust", "t_a=1.2:0.8:3"], "1.2:0.8:3"),
        (["--robust", "t_a=0.8:1.2"], "0.8:1.2"),
        (["--robust", "t_a=0.8:1.2:0"], "0.8:1.2:0"),
        (["--robust", "psi=0,x"], "psi=0,x"),
        (["--robust", "psi"], "'psi'"),
        (["--robust", "psi=0", "--robust", "psi=60"], "--robust psi"),
        (["--robust", "psi=0", "--psi", "60"], "--psi"),
    ],
)
def test_cli_bad_specs_give_one_line_naming_them_and_exit_2(args, named):
    done = run("optimize", *args)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrsfd: error: "), done.stderr
    assert named in lines[0]


def test_cli_ctrl_c_is_one_line_and_exit_130(sigint_child):
    process = sigint_child(
        [sys.executable, "-m", "mrsfd", "optimize", "--robust", "psi=0,60,120,180,240,300"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(2.0)  # inside the robust search (about 5 s) by then
    assert process.poll() is None
    sent = time.perf_counter()
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=30)
    assert process.returncode == 130, err
    assert time.perf_counter() - sent < 1.0
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrsfd: interrupted"), err
