"""The frequency response through the API and the CLI: the JSON contract, the envelope, the
crossing speed, interruption and bad input (the physics is in
crates/mrsfd-core/tests/frequency_response.rs)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import mrsfd
import numpy as np
import pytest
from mrsfd import _core

SPEEDS = np.linspace(150.0, 250.0, 21)
CURVE_KEYS = {
    "current_a",
    "direction",
    "speeds_rad_s",
    "max_radial_displacement_um",
    "orbit_half_amplitude_um",
    "max_journal_eccentricity_um",
    "min_film_thickness_um",
    "stable",
}


@pytest.fixture(scope="module")
def response() -> mrsfd.FrequencyResponse:
    return mrsfd.frequency_response(speeds=SPEEDS)


def test_every_current_is_swept_up_and_down(response):
    pairs = [(c.current_a, c.direction) for c in response.curves]
    assert pairs == [(i, d) for i in mrsfd.response.DEFAULT_CURRENTS_A for d in ("up", "down")]
    for c in response.curves:
        expected = SPEEDS if c.direction == "up" else SPEEDS[::-1]
        np.testing.assert_array_equal(c.speeds_rad_s, expected)
        assert c.stop_reason is None and not c.gaps
        # The orbit lies below the bearing centre line by the sag, so R exceeds the orbit's
        # half-amplitude, and the journal stays inside the clearance.
        assert (c.max_radial_displacement_um >= c.orbit_half_amplitude_um).all()
        assert (c.min_film_thickness_um > 0).all()
        assert c.stable.all() and (c.spectral_radius < 1.0).all()


def test_a_settled_orbit_matches_a_simulation_at_that_speed(response):
    """The orbit at 200 rad/s, 0.5 A equals a one-period simulation at constant speed (which
    finds its own settled orbit and measures R on the dense output)."""
    c = response.curve(0.5, "up")
    k = int(np.flatnonzero(c.speeds_rad_s == 200.0)[0])
    run = mrsfd.simulate(
        speed=mrsfd.ConstantSpeed(200.0),
        current=mrsfd.ConstantCurrent(0.5),
        t_end_s=2 * np.pi / 200.0,
        unbalance_phase_deg=0.0,
    )
    assert c.max_radial_displacement_um[k] == pytest.approx(
        run.max_radial_displacement_run_m * 1e6, rel=1e-5
    )


def test_the_envelope_is_the_least_stable_response_and_names_its_current(response):
    env = response.envelope
    assert env["speeds_rad_s"] == SPEEDS.tolist()
    tie = mrsfd.response.ENVELOPE_TIE
    for k, w in enumerate(SPEEDS):
        candidates = [
            (c.max_radial_displacement_um[i], c.current_a)
            for c in response.curves
            for i in np.flatnonzero(c.speeds_rad_s == w)
            if c.stable[i]
        ]
        least = min(r for r, _ in candidates)
        assert env["max_radial_displacement_um"][k] == least
        near = sorted({i for r, i in candidates if r <= least * (1 + tie)})
        assert env["near_best_currents_a"][k] == near
        # The least current that does as well: every other current is worse by more.
        assert env["current_a"][k] == near[0]
        assert all(r > least * (1 + tie) for r, i in candidates if i not in near)
    # Full current is best below the crossing, none above it (the article's reason to drop).
    assert env["current_a"][-1] == 0.0
    assert env["current_a"][0] > 0.0


def test_the_crossing_speed_lies_between_the_critical_speeds_where_the_curves_cross(response):
    w = response.crossing_speed_rad_s
    cs = response.critical_speeds
    assert cs.free_rad_s < w < cs.locked_rad_s
    first, second = (response.curve(i, "up") for i in response.currents_a[:2])
    below, above = SPEEDS[SPEEDS < w].max(), SPEEDS[SPEEDS > w].min()
    k_below = int(np.flatnonzero(SPEEDS == below)[0])
    k_above = int(np.flatnonzero(SPEEDS == above)[0])
    diff = first.max_radial_displacement_um - second.max_radial_displacement_um
    assert diff[k_below] > 0 > diff[k_above]


def test_0_and_1_amp_cross_where_the_article_switches_the_current_off():
    fr = mrsfd.frequency_response(currents=(0.0, 1.0), speeds=np.linspace(185.0, 215.0, 31))
    # Between the critical speeds and near 195 rad/s, where the run-up meets the optimum drop.
    assert 190.0 < fr.crossing_speed_rad_s < 210.0


def test_the_dataframe_has_one_row_per_orbit(response):
    df = response.to_dataframe()
    assert len(df) == sum(len(c.speeds_rad_s) for c in response.curves)
    assert {"current_a", "direction", "speed_rad_s", "max_radial_displacement_um"} <= set(
        df.columns
    )


def test_the_plot_draws_every_curve(response):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = response.plot(mark_speed_rad_s=195.0)
    assert len([line for line in ax.get_lines() if len(line.get_xdata()) == len(SPEEDS)]) >= 10
    assert "ω" in ax.get_xlabel() and "μm" in ax.get_ylabel()
    plt.close("all")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mrsfd", "frequency-response", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_cli_json_keeps_the_contract(tmp_path):
    csv, png = tmp_path / "fr.csv", tmp_path / "fr.png"
    done = _cli(
        "--currents", "0,1", "--speeds", "150:250:11", "--json", "--csv", str(csv),
        "--plot", str(png),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert [(c["current_a"], c["direction"]) for c in out["curves"]] == [
        (0.0, "up"), (0.0, "down"), (1.0, "up"), (1.0, "down"),
    ]  # fmt: skip
    for c in out["curves"]:
        assert CURVE_KEYS <= set(c)
        assert len(c["speeds_rad_s"]) == 11
        for key in CURVE_KEYS - {"current_a", "direction"}:
            assert len(c[key]) == 11, key
    assert {"speeds_rad_s", "max_radial_displacement_um", "current_a"} <= set(out["envelope"])
    assert 169.0 < out["crossing_speed_rad_s"] < 229.0
    api = mrsfd.frequency_response(currents=(0.0, 1.0), speeds=np.linspace(150, 250, 11))
    assert out["crossing_speed_rad_s"] == api.crossing_speed_rad_s
    assert out["curves"][2]["max_radial_displacement_um"] == (
        api.curve(1.0).max_radial_displacement_um.tolist()
    )
    assert csv.stat().st_size > 0 and png.read_bytes()[:4] == b"\x89PNG"


def test_the_cli_human_output_names_the_crossing():
    done = _cli("--currents", "0,1", "--speeds", "150:250:6")
    assert done.returncode == 0, done.stderr
    assert "crossing of 0 A, 1 A" in done.stdout


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("--speeds", "250:150:5"), "--speeds"),
        (("--speeds", "150:250"), "--speeds"),
        (("--currents", "0,-1"), "currents_a[1]"),
        (("--currents", "0,5000"), "currents_a[1]"),
    ],
)
def test_bad_cli_input_names_the_field(args, names):
    done = _cli(*args)
    assert done.returncode == 2
    assert names in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize(
    ("kwargs", "names"),
    [
        ({"speeds": [150.0, 140.0]}, "speeds_rad_s[1]"),
        ({"speeds": [150.0]}, "speeds_rad_s"),
        ({"speeds": [0.0, 10.0]}, "speeds_rad_s[0]"),
        ({"currents": ()}, "currents_a"),
        ({"currents": (float("nan"),)}, "currents_a[0]"),
    ],
)
def test_bad_api_input_names_the_field(kwargs, names):
    with pytest.raises(mrsfd.InvalidInputError, match=names.replace("[", r"\[")):
        mrsfd.frequency_response(**kwargs)


def test_a_raised_token_stops_the_sweep_and_keeps_the_finished_orbits():
    token = _core.CancelToken()
    threading.Timer(0.3, token.cancel).start()
    with pytest.raises(mrsfd.Interrupted) as info:
        mrsfd.frequency_response(speeds=np.linspace(150.0, 250.0, 2001), cancel=token)
    partial = info.value.partial
    assert isinstance(partial, mrsfd.FrequencyResponse)
    finished = sum(len(c.speeds_rad_s) for c in partial.curves)
    assert 0 < finished < 10 * 2001
    assert any(c.stop_reason and "interrupted" in c.stop_reason for c in partial.curves)


def test_a_bent_resonance_is_traced_through_its_folds():
    """Four times the article's unbalance at 0 A: both sweeps jump, and each one's trace
    through the folds finds the same two turning points, the orbits between them unstable."""
    model = mrsfd.Model()
    model = model.replace(rotor=model.rotor.replace(unbalance_eccentricity_m=200e-6))
    fr = mrsfd.frequency_response(model, currents=(0.0,), speeds=np.linspace(176.0, 214.0, 20))
    up, down = fr.curve(0.0, "up"), fr.curve(0.0, "down")
    assert up.jumped.sum() == 1 and down.jumped.sum() == 1
    assert up.speeds_rad_s[up.jumped][0] > down.speeds_rad_s[down.jumped][0] + 10.0
    turns_up = sorted(up.fold.turning_speeds_rad_s())
    turns_down = sorted(down.fold.turning_speeds_rad_s())
    assert len(turns_up) == len(turns_down) == 2
    np.testing.assert_allclose(turns_up, turns_down, atol=0.1)
    assert (~up.fold.stable).any() and up.fold.stable.any()
    # Between the folds the unstable middle orbit lies between the lower orbit (the down
    # sweep's, before it jumps) and the upper one (the up sweep's, before it jumps).
    f = up.fold
    inside = (f.speeds_rad_s > turns_up[0] + 1.0) & (f.speeds_rad_s < turns_up[1] - 1.0)
    middle = inside & ~f.stable
    assert middle.sum() >= 3
    w = f.speeds_rad_s[middle]
    upper = np.interp(w, up.speeds_rad_s, up.max_radial_displacement_um)
    lower = np.interp(w, down.speeds_rad_s[::-1], down.max_radial_displacement_um[::-1])
    assert (lower < f.max_radial_displacement_um[middle]).all()
    assert (f.max_radial_displacement_um[middle] < upper).all()
    out = fr.to_dict()["curves"][0]
    assert out["fold"]["turning_speeds_rad_s"] == up.fold.turning_speeds_rad_s()


@pytest.mark.parametrize("after_s", [0.5, 2.0])
def test_interrupting_a_bent_resonance_keeps_what_was_found(after_s):
    """Cancelled during the sweeps, the fold checks or the traces: always the partial result.
    A call that returns normally must have returned before the token was raised (a machine
    fast enough to finish in ``after_s``), never after: that would be a cancel ignored."""
    model = mrsfd.Model()
    model = model.replace(rotor=model.rotor.replace(unbalance_eccentricity_m=200e-6))
    token = _core.CancelToken()
    raised_at: list[float] = []

    def cancel() -> None:
        raised_at.append(time.perf_counter())
        token.cancel()

    timer = threading.Timer(after_s, cancel)
    timer.start()
    try:
        fr = mrsfd.frequency_response(
            model, currents=(0.0, 0.5), speeds=np.linspace(150.0, 250.0, 51), cancel=token
        )
    except mrsfd.Interrupted as exc:
        assert raised_at, "interrupted without the token raised"
        assert isinstance(exc.partial, mrsfd.FrequencyResponse)
        assert any(c.stop_reason and "interrupted" in c.stop_reason for c in exc.partial.curves)
    else:
        returned_at = time.perf_counter()
        timer.cancel()
        # Raised before the return, only in the moment after the core's last look at it (the
        # Python assembly of the curves) can the call still finish.
        assert not raised_at or returned_at - raised_at[0] < 0.05, "the cancel was ignored"
        assert all(c.stop_reason is None for c in fr.curves)


def test_a_speed_list_beyond_the_limit_is_refused_by_name_before_any_work():
    """Issue 18: 10⁹ speeds were a MemoryError (the CLI's linspace) or hours of silence; the
    limit is refused by name with the limit in the message, at once, in the API and the CLI."""
    from mrsfd.cli import main
    from mrsfd.response import MAX_SPEEDS

    assert MAX_SPEEDS == 100_000
    message = rf"invalid speeds: {MAX_SPEEDS + 1} speeds \(allowed: at most {MAX_SPEEDS};"
    for speeds in (
        np.linspace(150.0, 250.0, MAX_SPEEDS + 1),
        np.full((1, MAX_SPEEDS + 1), 200.0),  # counted whatever the shape
        range(MAX_SPEEDS + 1),
    ):
        with pytest.raises(mrsfd.InvalidInputError, match=message):
            mrsfd.frequency_response(currents=(0.0,), speeds=speeds)
    started = time.perf_counter()
    with pytest.raises(mrsfd.InvalidInputError, match=r"1000000000 speeds \(allowed: at most"):
        mrsfd.frequency_response(currents=(0.0,), speeds=range(10**9))
    for argv in (
        ["frequency-response", "--speeds", "150:250:1000000000", "--currents", "0"],
        ["rotor", "response", "no-such.toml", "--speeds", "180:240:1000000000"],
    ):
        assert main(argv) == 2
    assert time.perf_counter() - started < 5.0  # nothing allocated, nothing run
    from mrsfd.response import MAX_CURRENTS

    with pytest.raises(mrsfd.InvalidInputError, match=r"invalid currents: 1000000000 currents"):
        mrsfd.frequency_response(currents=range(10**9), speeds=[200.0])
    assert MAX_CURRENTS == 1_000
    # At the limit the list is taken (checked by the core entry by entry, not refused here).
    with pytest.raises(mrsfd.InvalidInputError, match=r"speeds_rad_s\[1\]"):
        mrsfd.frequency_response(currents=(0.0,), speeds=[150.0] * MAX_SPEEDS)


def test_the_cli_names_the_speed_limit(capsys):
    from mrsfd.cli import main

    assert main(["frequency-response", "--speeds", "150:250:100001", "--currents", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mrsfd: error: argument --speeds: N = 100001 speeds in '150:250:100001'")
    assert "(allowed: at most 100000;" in err and err.count("\n") == 1
