"""The mrsfd command: the exact flags of the issue, its JSON, its files, its one-line errors."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import mrsfd
import pytest
from mrsfd.cli import main

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

JSON_KEYS = {
    "max_radial_displacement_um",
    "time_of_max_s",
    "min_film_thickness_um",
    "steps",
    "wall_time_s",
}


def run(*args: str, script: bool = False) -> subprocess.CompletedProcess[str]:
    """The command in a fresh process: ``python -m mrsfd`` or the installed ``mrsfd`` script."""
    if script:
        exe = shutil.which("mrsfd", path=str(Path(sys.executable).parent)) or shutil.which("mrsfd")
        assert exe, "the mrsfd console script is not installed ([project.scripts] in pyproject)"
        command = [exe, *args]
    else:
        command = [sys.executable, "-m", "mrsfd", *args]
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONIOENCODING": "utf-8"}
    env.pop("MRSFD_TRACEBACK", None)
    return subprocess.run(
        command, check=False, capture_output=True, text=True, env=env, timeout=120
    )


def assert_one_line_error(proc: subprocess.CompletedProcess[str], code: int) -> str:
    assert proc.returncode == code, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("mrsfd: error: ")
    assert "Traceback" not in proc.stderr
    return lines[0]


# simulate


def test_simulate_json_keys_in_a_subprocess():
    """The article's case (docs/validation.md §1) through ``python -m mrsfd``: one JSON object
    on stdout."""
    proc = run("simulate", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert JSON_KEYS <= set(data)
    assert data["max_radial_displacement_um"] == pytest.approx(453.0, rel=0.01)
    assert data["unbalance_phase_deg"] == 240.0
    assert data["window_s"] == pytest.approx([10.2, 11.2])
    assert data["current"] == {"kind": "constant", "current_a": 1.0}


def test_the_console_script():
    names = {ep.name for ep in metadata.entry_points(group="console_scripts")}
    assert "mrsfd" in names, "pyproject must declare [project.scripts] mrsfd = 'mrsfd.cli:main'"
    proc = run("critical-speeds", "--json", script=True)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["free_rad_s"] == pytest.approx(169.4, abs=0.05)
    assert data["locked_rad_s"] == pytest.approx(228.0, abs=0.05)
    bad = run("simulate", "--current", "-1", script=True)
    assert_one_line_error(bad, 2)


def test_human_summary_starts_with_r_in_micrometres(capsys):
    assert main(["simulate", "--t-end", "10.5"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("R = ") and "m at t = " in first
    assert "μm" in first or "um" in first


def test_drop_flags_build_a_linear_drop_from_current(capsys):
    code = main(
        [
            "simulate",
            "--json",
            "--current",
            "0.8",
            "--drop-start",
            "10.3",
            "--drop-duration",
            "0.1",
            "--psi",
            "60",
            "--t-end",
            "10.6",
        ]
    )
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["current"] == {
        "kind": "linear_ramp",
        "from_a": 0.8,
        "to_a": 0.0,
        "start_s": 10.3,
        "duration_s": 0.1,
    }
    assert data["unbalance_phase_deg"] == 60.0
    assert data["speed"]["to_rad_s"] == 250.0


def test_constant_current_flag(capsys):
    assert main(["simulate", "--json", "--current", "0", "--t-end", "10.4"]) == 0
    assert json.loads(capsys.readouterr().out)["current"] == {
        "kind": "constant",
        "current_a": 0.0,
    }


def test_run_down_with_and_without_rise(capsys):
    assert main(["simulate", "--json", "--run-down", "--t-end", "10.5"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["speed"] == {
        "kind": "cosine_ramp",
        "from_rad_s": 250.0,
        "to_rad_s": 150.0,
        "start_s": 10.2,
        "duration_s": 1.0,
    }
    assert data["current"] == {"kind": "constant", "current_a": 1.0}
    assert data["start_time_s"] == pytest.approx(10.2)  # the settled orbit at 250 rad/s
    argv = [
        "simulate",
        "--json",
        "--run-down",
        "--rise-start",
        "10.3",
        "--rise-duration",
        "0.2",
    ]
    assert main([*argv, "--t-end", "10.5"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["current"] == {
        "kind": "linear_ramp",
        "from_a": 0.0,
        "to_a": 1.0,
        "start_s": 10.3,
        "duration_s": 0.2,
    }


def test_csv_and_plot_files(tmp_path, capsys):
    csv, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "--t-end", "10.5", "--csv", str(csv), "--plot", str(png)]) == 0
    header = csv.read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "radial_m" in header and "omega_rad_s" in header
    assert len(csv.read_text().splitlines()) > 10
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_config_file(tmp_path, capsys):
    path = tmp_path / "heavy.toml"
    path.write_text("[rotor]\ndisc_mass_kg = 1000.0\n[simulation]\nt_end_s = 10.4\n")
    assert main(["critical-speeds", "--config", str(path), "--json"]) == 0
    speeds = json.loads(capsys.readouterr().out)
    assert speeds["locked_rad_s"] == pytest.approx(228.035 / 2.0, rel=1e-4)
    assert main(["simulate", "--config", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["t_end_s"] == 10.4


def test_critical_speeds_human(capsys):
    assert main(["critical-speeds"]) == 0
    out = capsys.readouterr().out
    assert "169.4" in out and "228.0" in out


def test_config_show_prints_the_article_toml(capsys):
    assert main(["config", "show"]) == 0
    text = capsys.readouterr().out
    assert text == mrsfd.config.article_toml()
    assert mrsfd.loads_config(text) == mrsfd.Config.article()
    assert tomllib.loads(text)["rotor"]["disc_mass_kg"] == 250.0


# errors: one line on stderr, exit 2 for usage and input, 1 for failed runs


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--drop-start", "10.5"], "--drop-duration"),
        (["simulate", "--rise-duration", "0.5"], "--rise-start"),
        (
            [
                "simulate",
                "--drop-start",
                "10.5",
                "--drop-duration",
                "1",
                "--rise-start",
                "10",
                "--rise-duration",
                "1",
            ],
            "cannot be combined",
        ),
        (["simulate", "--psi", "nan"], "--psi"),
        (["simulate", "--psi", "abc"], "--psi"),
        (["simulate", "--current", "-1"], "current.current_a"),
        (
            ["simulate", "--drop-start", "10.5", "--drop-duration", "-1"],
            "current.duration_s",
        ),
        (["simulate", "--no-such-flag"], "--no-such-flag"),
        (["simulate", "--config", "/nonexistent/mrsfd.toml"], "cannot read"),
        ([], "COMMAND"),
        (["config"], "ACTION"),
    ],
)
def test_usage_and_input_errors_exit_2_with_one_line(argv, needle, capsys):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mrsfd: error: ")
    assert needle in lines[0]


def test_bad_config_in_a_subprocess(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[fluid]\nviscosity_pa_s = 0.1\ncore_viscosity_pa_s = 0.05\n")
    line = assert_one_line_error(run("simulate", "--config", str(path), "--json"), 2)
    assert "fluid.core_viscosity_pa_s" in line and str(path) in line
    path.write_text("[rotor]\nmass = 250\n")
    line = assert_one_line_error(run("critical-speeds", "--config", str(path)), 2)
    assert "rotor.mass" in line


def test_run_down_needs_a_cosine_ramp(tmp_path):
    path = tmp_path / "table.toml"
    path.write_text('[speed]\nkind = "constant"\nspeed_rad_s = 150.0\n')
    line = assert_one_line_error(run("simulate", "--config", str(path), "--run-down"), 2)
    assert "--run-down" in line


def test_a_failed_run_exits_1_with_one_line(tmp_path):
    """Contact (docs/theory/film.md §1: h ≤ 0): a huge unbalance on soft free dampers drives the
    journal out."""
    path = tmp_path / "contact.toml"
    path.write_text(
        '[rotor]\nunbalance_eccentricity_m = 0.01\n[damper]\nfilm_model = "none"\n'
        '[speed]\nkind = "constant"\nspeed_rad_s = 169.0\n[simulation]\nt_end_s = 2.0\n'
        'initial = "rest"\n'
    )
    line = assert_one_line_error(run("simulate", "--config", str(path)), 1)
    assert "t =" in line


def test_unwritable_output_exits_1(tmp_path, capsys):
    target = tmp_path / "missing-dir" / "run.csv"
    assert main(["simulate", "--t-end", "10.4", "--csv", str(target)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("mrsfd: error: ") and len(err.splitlines()) == 1


def test_help_exits_0(capsys):
    assert main(["simulate", "--help"]) == 0
    out = capsys.readouterr().out
    for flag in (
        "--config",
        "--psi",
        "--current",
        "--drop-start",
        "--drop-duration",
        "--run-down",
        "--rise-start",
        "--rise-duration",
        "--t-end",
        "--json",
        "--csv",
        "--plot",
    ):
        assert flag in out
