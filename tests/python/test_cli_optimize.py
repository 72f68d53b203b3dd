"""`mrsfd optimize` and `mrsfd phase-independent`: JSON keys of the issue, one-line errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

KEYS = {"psi_deg", "T_s", "dT_s", "R_um", "evaluations", "iterations"}
PHASE_KEYS = {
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


def run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONIOENCODING": "utf-8"}
    env.pop("MRSFD_TRACEBACK", None)
    return subprocess.run(
        [sys.executable, "-m", "mrsfd", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )


def test_optimize_json():
    done = run("optimize", "--psi", "240", "--tol", "0.1", "--json")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    data = json.loads(done.stdout)
    assert list(data) == ["results"] and len(data["results"]) == 1
    entry = data["results"][0]
    assert KEYS <= set(entry)
    assert entry["psi_deg"] == 240.0
    first = entry["iterations"][0]
    assert set(first) >= {"centre", "corners", "edge_s"}
    assert first["centre"][:2] == pytest.approx([10.7, 0.4])
    assert len(first["corners"]) == 4 and first["edge_s"] == pytest.approx([0.4, 0.4])
    assert 300 < first["centre"][2] < 600  # μm


def test_optimize_with_start_step_and_readable_table():
    done = run("optimize", "--start", "10.5,0.6", "--step", "0.2", "--tol", "0.1")
    assert done.returncode == 0, done.stderr
    assert "centre" in done.stdout and "corner 4" in done.stdout
    assert "optimum: T = " in done.stdout and "+/-" in done.stdout


def test_phase_independent_json():
    done = run("phase-independent", "--reference-psi", "240", "--check-psi", "90", "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert PHASE_KEYS <= set(data)
    assert data["check_R_um"] == pytest.approx(data["reference_R_um"], rel=0.01)


@pytest.mark.parametrize(
    "args",
    [
        ("optimize", "--bogus"),
        ("optimize", "--method", "annealing"),
        ("optimize", "--start", "10.7"),
        ("optimize", "--psi", "abc"),
        ("optimize", "--tol", "-1"),
        ("phase-independent", "--check-psi", "x"),
    ],
)
def test_bad_flags_give_one_line_and_exit_2(args):
    done = run(*args)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrsfd: error: ")
