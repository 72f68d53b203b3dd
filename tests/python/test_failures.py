"""Failures deep in a run are located and named (issue 8, findings 4-11): each finding's command,
and what it gives now. A failure names the field, the value and the allowed range; a physical
failure gives the time and the position; nothing is silently wrong."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import mrsfd
import numpy as np
import pytest
from mrsfd.cli import main


def _cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def _config_with(tmp_path, key: str, value: str) -> str:
    text = mrsfd.config.article_toml()
    lines = [
        f"{key} = {value}" if line.split("=")[0].strip() == key else line
        for line in text.splitlines()
    ]
    path = tmp_path / "rotor.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


# 4. A huge unbalance: the film holds the journal (no NaN); the result is flagged.


def test_a_huge_unbalance_is_computed_and_flagged(tmp_path, capsys):
    path = _config_with(tmp_path, "unbalance_eccentricity_m", "0.05")
    code, out, err = _cli(capsys, "simulate", "--config", path, "--t-end", "10.25", "--json")
    assert code == 0, err
    assert "nan" not in out.lower()
    assert err.startswith("mrsfd: warning: the disc moved") and "clearance" in err


def test_a_warning_for_a_disc_far_beyond_the_clearance():
    model = mrsfd.Model()
    model = dataclasses.replace(
        model, rotor=dataclasses.replace(model.rotor, unbalance_eccentricity_m=1.0)
    )
    with pytest.warns(mrsfd.MrsfdWarning, match="times the damper clearance"):
        mrsfd.simulate(model, initial="rest", t_end_s=1.0, window_s=(0.0, 1.0), record=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mrsfd.simulate(t_end_s=10.5, record=False)  # the article's rotor: no warning


def _beyond_stability(film_model: str) -> mrsfd.Model:
    """Strong shaft damping, no external damping: above the critical speed the whirl grows
    (the Jeffcott rotor's internal-damping instability)."""
    model = mrsfd.Model()
    return dataclasses.replace(
        model,
        damper=dataclasses.replace(model.damper, film_model=film_model),
        rotor=dataclasses.replace(
            model.rotor, material_damping_time_s=1e-3, external_damping_n_s_per_m=0.0
        ),
    )


def test_contact_is_an_event_at_a_finite_time_and_position():
    with pytest.raises(mrsfd.ContactError) as info:
        mrsfd.simulate(
            _beyond_stability("none"),
            speed=mrsfd.ConstantSpeed(250.0),
            initial="rest",
            t_end_s=60.0,
            record=False,
        )
    message = str(info.value)
    assert "nan" not in message.lower()
    assert "|r_D| = 1.000000e-3 m" in message  # on the ring, located between steps


def test_a_runaway_is_a_solver_error_that_says_where_and_why():
    model = _beyond_stability("rigid")
    with pytest.raises(mrsfd.SolverError, match="diverged at t = .*grows without bound"):
        mrsfd.simulate(
            model, speed=mrsfd.ConstantSpeed(250.0), initial="rest", t_end_s=400.0, record=False
        )


# 5. ψ is reduced modulo 360° before it becomes an angle.


@pytest.mark.parametrize("psi", ["1e17", "1e15", "1e20", "-80", "640"])
def test_a_huge_or_negative_phase_is_the_same_angle(psi, capsys):
    """Each is 280° plus a whole number of turns (1e15, 1e17 and 1e20 are exact in binary)."""

    def r_um(value: str) -> float:
        code, out, _ = _cli(capsys, "simulate", f"--psi={value}", "--t-end", "11.2", "--json")
        assert code == 0
        return json.loads(out)["max_radial_displacement_um"]

    assert r_um(psi) == r_um("280")


# 6 and 7. A breakpoint long before the run is named; negative numbers after a space are values.


@pytest.mark.parametrize("form", [["--drop-start=-1e9"], ["--drop-start", "-1e9"]])
def test_a_drop_a_billion_seconds_ago_is_named(form, capsys):
    code, _, err = _cli(capsys, "simulate", *form, "--drop-duration", "0.6")
    assert code == 2
    assert "invalid current.start_s: -1000000000 (allowed: -1e7 to 1e7 s)" in err
    assert "expected one argument" not in err


def test_a_drop_long_before_the_run_up_is_named(capsys):
    code, _, err = _cli(capsys, "simulate", "--drop-start", "-1000", "--drop-duration", "0.6")
    assert code == 2
    assert "invalid current.start_s: -1000" in err and "start_time_s" in err


@pytest.mark.parametrize("value", ["-1.5E-3", "-2e+1", "-.5", "-3"])
def test_negative_numbers_in_any_notation_are_values(value):
    args = mrsfd.cli.build_parser().parse_args(["simulate", "--psi", value])
    assert args.psi == float(value)


# 8. A batch names the field of a bad point.


def test_a_batch_names_nan_and_inf_start_times():
    table = mrsfd.evaluate_batch(start_s=[math.nan, math.inf, 10.5], duration_s=[0.6, 0.6, -1.0])
    assert list(table["status"]) == [1, 1, 1]
    assert "points.start_s: NaN" in table["message"][0]
    assert "points.start_s: inf" in table["message"][1]
    assert "points.duration_s: -1" in table["message"][2]


def test_a_batch_names_a_bad_phase_and_keeps_the_others():
    table = mrsfd.evaluate_batch(
        start_s=[10.5, 10.5], duration_s=[0.6, 0.6], unbalance_phase_deg=[math.nan, 240.0]
    )
    assert list(table["status"]) == [1, 0]
    assert "points.psi_deg[0]" in table["message"][0]
    assert table["R_um"][1] == pytest.approx(395.813, abs=1e-3)


# 9. The optimizer's inputs are named; strings are refused, not read character by character.


def test_a_start_outside_the_design_box_is_named(capsys):
    code, _, err = _cli(capsys, "optimize", "--start", "1000,50")
    assert code == 2
    assert "optimize.start: (1000, 50)" in err and "inside the design box" in err


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"start": "10.7,0.4"}, "start"),
        ({"psi_deg": "240"}, "psi_deg"),
        ({"edges": (0.4,)}, "edges"),
        ({"accuracy": None}, "accuracy"),
        ({"method": "direct", "maxfun": 0}, "maxfun"),
    ],
)
def test_optimize_names_a_bad_argument(kwargs, field):
    with pytest.raises(mrsfd.InvalidInputError, match=rf"invalid {field}"):
        mrsfd.optimize(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"start_s": ["10.5"], "duration_s": [0.6]}, "start_s"),
        (
            {"start_s": [10.5, 10.6], "duration_s": [0.6, 0.6], "unbalance_phase_deg": [0, 1, 2]},
            "unbalance_phase_deg",
        ),
        ({"start_s": [10.5], "duration_s": [0.6, 0.7]}, "duration_s"),
        ({"start_s": [[10.5]], "duration_s": [[0.6]]}, "start_s"),
        ({"start_s": [10.5], "duration_s": [True]}, "duration_s"),
    ],
)
def test_evaluate_batch_names_a_bad_argument(kwargs, field):
    with pytest.raises(mrsfd.InvalidInputError, match=rf"invalid {field}"):
        mrsfd.evaluate_batch(**kwargs)


def test_a_search_where_every_point_fails_is_a_solver_error():
    model = mrsfd.Model()
    model = dataclasses.replace(model, damper=dataclasses.replace(model.damper, film_model="none"))
    huge = dataclasses.replace(
        model, rotor=dataclasses.replace(model.rotor, unbalance_eccentricity_m=5e-3)
    )
    with pytest.raises(mrsfd.SolverError, match="no point of the search could be evaluated"):
        mrsfd.optimize(huge, max_evaluations=5)


# 10. Breakpoints within rounding of each other merge.


@pytest.mark.parametrize(("start", "duration"), [("10.200000000000003", "0.5"), ("9.65", "0.55")])
def test_breakpoints_within_rounding_run(start, duration, capsys):
    code, out, err = _cli(
        capsys, "simulate", "--drop-start", start, "--drop-duration", duration, "--json"
    )
    assert code == 0, err


def test_an_arange_grid_runs_without_a_failed_point():
    """The issue's grid: 270 of 6 438 points failed this way. A slice of it, every T."""
    t = np.arange(9.6, 11.0, 0.05)
    dt = np.arange(0.05, 1.2, 0.05)
    tt, dd = (a.ravel() for a in np.meshgrid(t, dt))
    near = np.abs(tt + dd - 10.2) < 1e-9  # T + ΔT = t₀ by rounding only
    assert near.any()
    table = mrsfd.evaluate_batch(start_s=tt[near], duration_s=dd[near])
    assert (table["status"] == 0).all(), table["message"][table["status"] != 0].tolist()


# 11. Flags that do not go together, or are given twice, are refused.


def test_a_rise_without_run_down_is_refused(capsys):
    code, _, err = _cli(capsys, "simulate", "--rise-start", "10.5", "--rise-duration", "0.6")
    assert code == 2 and "--run-down" in err


def test_a_flag_given_twice_is_refused(capsys):
    code, _, err = _cli(capsys, "simulate", "--psi", "90", "--psi", "240")
    assert code == 2 and "--psi given twice" in err
