"""Phase sweeps and the phase-independent control (docs/theory/objective.md §7,
docs/theory/phase-independent.md)."""

from __future__ import annotations

import math

import mrsfd
import pytest
from mrsfd.phase import ramp_speed, ramp_time


def test_the_ramp_formula_and_its_inverse():
    speed = mrsfd.CosineRamp.article_run_up()
    # docs/theory/schedules.md §1: the rotor passes 195 rad/s at 10.67 s
    assert ramp_speed(speed, 10.67) == pytest.approx(195.0, abs=0.5)
    for t in (10.25, 10.5, 10.9):
        assert ramp_time(speed, ramp_speed(speed, t)) == pytest.approx(t, abs=1e-12)
    down = mrsfd.CosineRamp.article_run_down()
    assert ramp_time(down, ramp_speed(down, 10.6)) == pytest.approx(10.6, abs=1e-12)


@pytest.fixture(scope="module")
def demo() -> mrsfd.PhaseIndependentResult:
    return mrsfd.phase_independent(reference_psi_deg=240.0, check_psi_deg=90.0)


def test_the_checked_phase_reaches_the_reference_peak(demo):
    assert demo.reference_psi_deg == 240.0 and demo.check_psi_deg == 90.0
    assert demo.check_R_um == pytest.approx(demo.reference_R_um, rel=0.01)
    assert demo.relative_difference < 1e-4  # in fact ~1e-7


def test_the_reference_quantities(demo):
    speed = mrsfd.CosineRamp.article_run_up()
    y, z = demo.reference.initial_state[:2]
    assert (demo.reference_y_um, demo.reference_z_um) == pytest.approx((y * 1e6, z * 1e6))
    assert demo.reference.start_time_s == pytest.approx(speed.start_s)
    assert demo.trigger_speed_rad_s == pytest.approx(ramp_speed(speed, demo.reference_T_s))
    # ψ = 90° is 150° behind ψ = 240°: its disc passes the reference point (240 − 90)°/ω_1 later
    assert demo.check_start_time_s == pytest.approx(10.2 + math.radians(150.0) / 150.0, abs=1e-6)
    assert demo.passage_miss_um < 0.01
    # the checked disc is at the reference position when its acceleration starts
    assert demo.check_ramp_start_s - demo.check_start_time_s == pytest.approx(
        demo.reference_T_s - speed.start_s, abs=1e-9
    )
    assert set(demo.to_json_dict()) >= {
        "reference_psi_deg",
        "reference_y_um",
        "reference_z_um",
        "trigger_speed_rad_s",
        "dT_s",
        "reference_R_um",
        "check_psi_deg",
        "check_start_time_s",
        "check_R_um",
    }


def test_a_phase_sweep_runs_in_parallel_and_picks_the_best():
    sweep = mrsfd.optimize_phases((240.0, 60.0), accuracy=0.1)
    assert list(sweep.table.columns) == [
        "psi_deg",
        "T_s",
        "dT_s",
        "R_um",
        "evaluations",
        "wall_time_s",
    ]
    assert list(sweep.table["psi_deg"]) == [240.0, 60.0]
    assert sweep.best.R_um == sweep.table["R_um"].min()
    # a thread does not change a result
    alone = mrsfd.optimize(psi_deg=60.0, accuracy=0.1)
    assert (alone.T_s, alone.dT_s, alone.R_um) == (
        sweep.results[1].T_s,
        sweep.results[1].dT_s,
        sweep.results[1].R_um,
    )


def test_an_empty_sweep_is_refused():
    with pytest.raises(mrsfd.InvalidInputError):
        mrsfd.optimize_phases(())


def test_without_a_reference_the_best_phase_of_the_sweep_is_used():
    """The whole procedure of docs/theory/phase-independent.md §2 (a six-phase sweep, about
    15–20 s)."""
    result = mrsfd.phase_independent(check_psi_deg=90.0)
    assert result.sweep is not None and len(result.sweep.results) == 6
    assert result.reference_psi_deg == result.sweep.best.psi_deg
    assert result.reference_R_um == pytest.approx(result.sweep.best.R_um, rel=1e-6)
    assert result.check_R_um == pytest.approx(result.reference_R_um, rel=0.01)
