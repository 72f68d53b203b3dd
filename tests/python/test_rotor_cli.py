"""The general rotor from the command line (``mrsfd rotor``), its frequency response, its
phase-independent procedure, its sweeps and schedule design, and the two-disc overhung example
(examples/overhung_rotor.py, docs/rotors.md §6)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import mrsfd
import mrsfd.general
import mrsfd.shaft as sh
import numpy as np
import pytest
from mrsfd.cli import main
from mrsfd.general import (
    DamperStation,
    RotorModel,
    RotorRunOptions,
    design_rotor,
    phase_independent_rotor,
    simulate_rotor,
    steady_response_rotor,
    sweep_rotor,
)
from mrsfd.schedules import ConstantCurrent, ConstantSpeed, CosineRamp, LinearCurrentRamp

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def small() -> RotorModel:
    """Six elements, two 100 kg discs, the article's dampers at both ends, 4 modes."""
    shaft = sh.FreeShaftRotor(
        elements=[sh.ShaftElement(0.15, 0.06) for _ in range(6)],
        discs=[sh.Disc(2, 100.0, 1.0, 0.6), sh.Disc(4, 100.0, 1.0, 0.6)],
        unbalances=[sh.Unbalance(2, 5e-3), sh.Unbalance(4, 5e-3, 30.0)],
    )
    return RotorModel(shaft, [DamperStation(0), DamperStation(6)], modes=4)


@pytest.fixture(scope="module")
def small_toml(small, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rotor") / "small.toml"
    small.save(path)
    return path


def _json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_show_gives_the_models_critical_speeds(capsys, small, small_toml):
    out = _json(capsys, ["rotor", "show", str(small_toml), "--json"])
    assert out["nodes"] == 7 and out["dampers"] == [0, 6] and out["outputs"] == [2, 4]
    assert out["coordinates"] == 12  # 4 kept nodes × (y, z) + 4 modes
    free = [c.speed_rad_s for c in small.critical_speeds(count=3)]
    assert out["critical_speeds_free_rad_s"] == pytest.approx(free, rel=1e-12)
    assert min(out["critical_speeds_locked_rad_s"]) > min(free)


def test_simulate_is_simulate_rotor(capsys, small, small_toml):
    argv = ["rotor", "simulate", str(small_toml), "--speed", "150,250,0.2,1", "--t-end", "1.4"]
    out = _json(capsys, [*argv, "--drop-start", "0.5", "--drop-duration", "0.4", "--json"])
    direct = simulate_rotor(
        small,
        speed=CosineRamp(150.0, 250.0, 0.2, 1.0),
        current=LinearCurrentRamp.drop(0.5, 0.4),
        options=RotorRunOptions(t_end_s=1.4, record=False),
    )
    assert out["R_um"] == pytest.approx(direct.R_um, rel=1e-12)
    assert set(out["R_by_node_um"]) == {"2", "4"}
    assert set(out["min_film_by_node_um"]) == {"0", "6"}


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--drop-start", "0.5"], "--drop-start and --drop-duration go together"),
        (["--speed", "150,250,0.2"], "FROM,TO,START,DURATION"),
        (["--psi", "nan"], "finite number"),
    ],
)
def test_bad_flags_are_usage_errors(capsys, small_toml, argv, message):
    assert main(["rotor", "simulate", str(small_toml), *argv]) == 2
    assert message in capsys.readouterr().err


def test_a_bad_rotor_file_is_named(capsys, small, tmp_path):
    """A damper at a node the shaft does not have: the file and the field are named."""
    bad = tmp_path / "bad.toml"
    text = small.to_toml().replace("node = 6\n", "node = 99\n")
    assert "node = 99" in text
    bad.write_text(text, encoding="utf-8")
    assert main(["rotor", "show", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "dampers[1].node" in err


def test_steady_response_is_the_settled_run(small):
    """At a constant speed, the response's peak is the peak of a settled run over a period
    (the wrapper's plumbing: the core's response is checked against the Jeffcott core's
    shooting in general_rotor.rs), and the maximum over the outputs is R."""
    speeds = [180.0, 240.0]
    table = steady_response_rotor(small, speeds, ConstantCurrent(1.0))
    assert list(table.status) == ["ok", "ok"]
    for speed, row in zip(speeds, table.itertuples(), strict=True):
        run = simulate_rotor(
            small,
            speed=ConstantSpeed(speed),
            current=ConstantCurrent(1.0),
            options=RotorRunOptions(start_time_s=0.0, t_end_s=2 * math.pi / speed, record=False),
        )
        peak = max(run.max_radial_run_m) * 1e6
        assert row.R_um == pytest.approx(peak, rel=1e-9)
        assert row.R_um == pytest.approx(max(row.R_2_um, row.R_4_um))


def test_response_command_prints_the_table(capsys, small_toml):
    out = _json(capsys, ["rotor", "response", str(small_toml), "--speeds", "180:240:2", "--json"])
    assert [r["speed_rad_s"] for r in out["rows"]] == [180.0, 240.0]
    assert all(r["status"] == "ok" for r in out["rows"])


def test_the_overhung_example_runs_and_its_drop_beats_the_constants(tmp_path):
    """The example's short search: its drop already beats constant 1 A and 0 A; its rotor
    passes both free critical speeds and the first locked one."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        import overhung_rotor
    finally:
        sys.path.pop(0)
    out = overhung_rotor.main(["--quick", "--json", str(tmp_path / "out.json")])
    free, locked = out["critical_speeds_free_rad_s"], out["critical_speeds_locked_rad_s"]
    ramp = overhung_rotor.RUN_UP
    assert ramp.from_rad_s < free[0] < free[1] < locked[0] < ramp.to_rad_s
    rows = out["schedules"]
    best = next(v for k, v in rows.items() if k.startswith("optimized"))
    assert best["R_um"] < rows["constant 1 A"]["R_um"]
    assert best["R_um"] < rows["constant 0 A"]["R_um"]
    assert best["R_um"] == pytest.approx(out["optimized"]["R_um"], rel=1e-9)
    assert json.loads((tmp_path / "out.json").read_text())["optimized"]["T_s"] > 0.0


def test_phase_independent_triggers_give_the_reference_peak(small):
    """Triggered on the node's position and the speed, another phase's run is the reference
    run shifted in time (same R within 0.01 μm); the same drop at the same time is not."""
    result = phase_independent_rotor(
        small,
        speed=CosineRamp(150.0, 250.0, 0.2, 1.0),
        reference_psi_deg=0.0,
        check_psi_deg=120.0,
        options=RotorRunOptions(t_end_s=1.4),
        accuracy=0.05,
    )
    print(result.to_json_dict())
    assert result.passage_miss_um < 0.01
    assert abs(result.check_R_um - result.reference_R_um) < 0.01
    assert abs(result.untriggered_R_um - result.reference_R_um) > 0.5
    assert result.check_start_time_s != pytest.approx(0.2)


def test_sweep_rows_are_their_runs(capsys, small, small_toml, tmp_path):
    """Each row of a rotor sweep is the run of its point (started, as the sweep does, at the
    design's earliest T on the settled orbit of its phase); the command writes the same rows;
    a parameter a rotor sweep does not take is named."""
    speed = CosineRamp(150.0, 250.0, 0.2, 1.0)
    options = RotorRunOptions(t_end_s=1.4)
    rows = sweep_rotor(
        small, {"T": "0.3:0.5:2", "dT": "0.6", "psi": "0,120"}, speed=speed, options=options
    )
    assert list(rows.status) == [0, 0, 0, 0]
    assert list(rows.columns[:4]) == ["point", "T", "dT", "psi"]
    last = rows.iloc[-1]
    run = simulate_rotor(
        small,
        speed=speed,
        current=LinearCurrentRamp.drop(float(last["T"]), 0.6),
        options=options.replace(start_time_s=0.2, unbalance_phase_deg=120.0, record=False),
    )
    assert last["R_um"] == pytest.approx(run.R_um, rel=1e-9)
    out = tmp_path / "rows.csv"
    argv = ["rotor", "sweep", str(small_toml), "--speed", "150,250,0.2,1", "--t-end", "1.4"]
    argv += ["--param", "T=0.3:0.5:2", "--param", "dT=0.6", "--param", "psi=0,120"]
    done = _json(capsys, [*argv, "--out", str(out), "--json"])
    assert done["points"] == 4 and done["ok"] == 4
    assert done["best"][0]["R_um"] == pytest.approx(rows.R_um.min(), rel=1e-12)
    assert out.read_text().count("\n") == 5
    with pytest.raises(mrsfd.InvalidInputError, match="T, dT and psi"):
        sweep_rotor(small, {"damper.clearance_m": "1e-3"}, speed=speed, options=options)


def test_design_on_the_rotor_is_the_worst_phase_of_its_runs(small):
    """The design objective on the general rotor: the best candidate's value is the worst of
    its phases' R (each a run from the shared settled start), and strictly better than a start
    away from the optimum; a feedback family is refused by name."""
    speed = CosineRamp(150.0, 250.0, 0.2, 1.0)
    options = RotorRunOptions(t_end_s=1.4)
    result = design_rotor(
        small,
        "linear",
        speed=speed,
        psi_deg=(0.0, 120.0),
        method="cma",
        max_evaluations=16,
        options=options,
        start=[1.0, 0.1],  # a late switch-off: measured 451.4 μm, the search's best 371.5 μm
    )
    history = result.history
    first = history.iloc[0]["value"]
    assert [history.iloc[0]["T_s"], history.iloc[0]["dT_s"]] == pytest.approx([1.0, 0.1])
    assert result.value_um < first - 10.0
    assert result.value_um == pytest.approx(history["value"].min())
    best = history.loc[history["value"].idxmin()]
    worst = max(best["R_um[psi=0]"], best["R_um[psi=120]"])
    assert result.value_um == pytest.approx(worst, rel=1e-12)
    assert result.check.R_um == pytest.approx(best["R_um[psi=0]"], rel=1e-9)
    with pytest.raises(mrsfd.InvalidInputError, match="family"):
        design_rotor(small, "feedback", speed=speed)


def test_structural_damping_is_beta_k_of_the_structure(small):
    """stiffness_proportional_damping_s adds β K of the structure (not of the cage springs) to
    C, and survives TOML."""
    damped = small.replace(stiffness_proportional_damping_s=2e-5)
    k0 = small.linear_rotor().matrices.k
    c0, c1 = small.linear_rotor().matrices.c, damped.linear_rotor().matrices.c
    cage = np.zeros_like(k0)
    for d in small.dampers:
        for i in (4 * d.node, 4 * d.node + 1):
            cage[i, i] = d.cage_spring_stiffness_n_per_m
    assert np.allclose(c1 - c0, 2e-5 * (k0 - cage), rtol=1e-12, atol=1e-9)
    assert mrsfd.general.loads_rotor_model(damped.to_toml()) == damped
    # Light damping barely moves the critical speeds; its overdamped high modes are no modes
    # (modal.rs: a damping ratio below 0.99), so they do not hide them.
    for state in ("free", "locked"):
        bare = [c.speed_rad_s for c in small.critical_speeds(count=2, dampers=state)]
        with_damping = [c.speed_rad_s for c in damped.critical_speeds(count=2, dampers=state)]
        assert len(with_damping) == len(bare) >= 1
        assert with_damping == pytest.approx(bare, rel=1e-3)
    with pytest.raises(mrsfd.InvalidInputError, match="stiffness_proportional_damping_s"):
        small.replace(stiffness_proportional_damping_s=-1.0)
