"""A multi-DOF rotor on MR squeeze film dampers through Python (mrsfd.general; issue 12;
docs/theory/multi-dof.md §15–§17): bad input named, the same rotor described natively and
through ROSS, TOML round trip, the response at any node through the reduction's transform,
the reduction with every mode against the full model, failures inside a batch as values,
Campbell with the dampers free and locked, and the current-drop optimizer.

The test rotor: six 0.15 m, 60 mm steel elements, two 100 kg discs at nodes 2 and 4, the
article's dampers and cage springs at nodes 0 and 6; free critical speed 178 rad/s, locked
237 rad/s (the article's Jeffcott rotor: 170 and 228), run up 150 → 250 rad/s in 1 s.
"""

from __future__ import annotations

import contextlib
import io
import re
import warnings

import mrsfd
import mrsfd.shaft as sh
import numpy as np
import pytest
from mrsfd import _core
from mrsfd.general import (
    DamperStation,
    RotorModel,
    RotorRunOptions,
    RotorRunResult,
    loads_rotor_model,
    optimize_rotor,
    simulate_rotor,
    steady_response_rotor,
)
from mrsfd.schedules import ConstantCurrent, CosineRamp, FeedbackCurrent, LinearCurrentRamp

SPEED = CosineRamp(150.0, 250.0, 0.2, 1.0)
OPTIONS = RotorRunOptions(t_end_s=1.4)


def _shaft(**changes) -> sh.FreeShaftRotor:
    fields = {
        "elements": [sh.ShaftElement(0.15, 0.06) for _ in range(6)],
        "discs": [sh.Disc(2, 100.0, 1.0, 0.6), sh.Disc(4, 100.0, 1.0, 0.6)],
        "unbalances": [sh.Unbalance(2, 5e-3), sh.Unbalance(4, 5e-3, 30.0)],
    }
    return sh.FreeShaftRotor(**{**fields, **changes})


@pytest.fixture(scope="module")
def rotor() -> RotorModel:
    return RotorModel(_shaft(), [DamperStation(0), DamperStation(6)], modes=4)


@pytest.fixture(scope="module")
def at_one_ampere(rotor) -> RotorRunResult:
    return simulate_rotor(rotor, speed=SPEED, current=ConstantCurrent(1.0), options=OPTIONS)


def _rotor_dict(**changes):
    article = _core.default_model()
    station = {
        "node": 0,
        "cage_spring_stiffness_n_per_m": 8e6,
        "damper": article["damper"],
        "fluid": article["fluid"],
    }
    out = {
        "structure": _shaft().to_dict(),
        "dampers": [station, {**station, "node": 6}],
        "outputs": [2, 4],
        "modes": 4,
    }
    return {**out, **changes}


def _station(node, **changes):
    return {**_rotor_dict()["dampers"][0], "node": node, **changes}


def _matrices(**changes):
    m = _core.general_structure(_shaft().to_dict())
    return {"matrices": {**m, **changes}, "unbalances": []}


_N = 28  # 7 nodes × 4
_ASYMMETRIC = _core.general_structure(_shaft().to_dict())["k"].copy()
_ASYMMETRIC[0, 5] += 1e3


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"dampers": [_station(9), _station(6)]}, "invalid dampers[0].node: 9"),
        ({"dampers": [_station(6), _station(6)]}, "invalid dampers[1].node: 6"),
        ({"dampers": [_station(0, bogus=1.0)]}, "dampers[0].bogus"),
        (
            {"dampers": [_station(0, damper={**_station(0)["damper"], "clearance_m": -1.0})]},
            "dampers[0].damper.clearance_m",
        ),
        (
            {"dampers": [_station(0, fluid={**_station(0)["fluid"], "viscosity_pa_s": "x"})]},
            "dampers[0].fluid.viscosity_pa_s",
        ),
        ({"dampers": [_station(0, current={"kind": "bogus"})]}, "dampers[0].current.kind"),
        ({"outputs": [2, 40]}, "outputs[1]"),
        ({"modes": 99}, "invalid modes: 99"),
        ({"structure": _matrices(k=np.zeros((_N - 4, _N - 4)))}, "matrices.k"),
        ({"structure": _matrices(k=_ASYMMETRIC)}, "not symmetric"),
        # A free rotor: no bearings, no dampers; and dampers without cage springs.
        ({"dampers": []}, "structure.k: singular"),
        (
            {
                "dampers": [
                    _station(0, cage_spring_stiffness_n_per_m=0.0),
                    _station(6, cage_spring_stiffness_n_per_m=0.0),
                ]
            },
            "structure.k: singular",
        ),
        ({"bogus": 1}, "bogus"),
    ],
)
def test_bad_rotor_input_is_named(changes, expected):
    with pytest.raises(
        mrsfd.InvalidInputError, match=expected.replace("[", r"\[").replace("]", r"\]")
    ):
        _core.general_validate(_rotor_dict(**changes))


def test_bad_python_input_is_named(rotor):
    with pytest.raises(mrsfd.InvalidInputError, match=r"dampers\[0\]\.node"):
        RotorModel(_shaft(), [DamperStation(7), DamperStation(6)])
    with pytest.raises(mrsfd.InvalidInputError, match="no support"):
        sh.ShaftRotor(elements=_shaft().elements, discs=_shaft().discs)  # needs its bearings
    with pytest.raises(mrsfd.InvalidInputError, match="options.bogus"):
        _core.general_run_up(
            rotor.to_dict(), SPEED.to_dict(), {"kind": "constant", "current_a": 1.0}, {"bogus": 1}
        )
    with pytest.raises(mrsfd.InvalidInputError, match="output"):
        RotorRunOptions(output=3).to_core(rotor, SPEED)  # node 3 is not an output
    with pytest.raises(mrsfd.InvalidInputError, match="initial"):
        RotorRunOptions(initial="periodic")
    options = {**OPTIONS.to_core(rotor, SPEED), "initial": "bogus"}
    with pytest.raises(mrsfd.InvalidInputError, match=r"options.initial: \"bogus\""):
        _core.general_run_up(
            rotor.to_dict(), SPEED.to_dict(), {"kind": "constant", "current_a": 1.0}, options
        )
    with pytest.raises(mrsfd.InvalidInputError, match="unbalance_phase_deg"):
        mrsfd.simulate(rotor, speed=SPEED, unbalance_phase_deg=10.0)  # belongs in options


def test_the_test_rotor_values(rotor, at_one_ampere):
    """Golden values of our own, from the settled start at the ramp (regenerate: print them
    from this test, ``pytest -s``; 452.51 from rest there, the default before §16.7 had Newton)."""
    r = at_one_ampere
    print(f"R(1 A) = {r.R_um:.2f} μm at node {r.output_node}, {r.stats}")
    assert r.R_um == pytest.approx(451.41, abs=0.05)
    assert set(r.R_by_node_um) == {2, 4}
    assert set(r.min_film_by_node_m) == {0, 6}
    assert 0.0 < min(r.min_film_thickness_m) < 1e-3
    assert r.positions.shape == (len(r.t_s), 12)  # 4 kept nodes × (y, z) + 4 modes


def test_orbit_is_the_recorded_coordinate_at_kept_nodes_and_t_p_elsewhere(rotor, at_one_ampere):
    r = at_one_ampere
    raw = _core.general_run_up(
        rotor.to_dict(),
        SPEED.to_dict(),
        {"kind": "constant", "current_a": 1.0},
        OPTIONS.to_core(rotor, SPEED),
    )
    y, z = r.orbit(2)  # an output, kept physical: p holds it as it is
    np.testing.assert_array_equal(np.column_stack([y, z]), raw["outputs_m"][0])
    jy, jz = rotor.damper_coordinates[1]
    np.testing.assert_array_equal(r.orbit(6)[0], r.positions[:, jy])
    np.testing.assert_array_equal(r.orbit(6)[1], r.positions[:, jz])
    t = rotor.transform  # node 3 is interior: q = T p
    y3, z3 = r.orbit(3)
    np.testing.assert_allclose(y3, r.positions @ t[12], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(z3, r.positions @ t[13], rtol=1e-12, atol=1e-18)
    assert np.all(r.radial(3) > 0.0)
    with pytest.raises(mrsfd.InvalidInputError, match="node"):
        r.orbit(7)


def test_every_mode_kept_is_the_full_model():
    """With every interior mode the Craig–Bampton model is the full model (§15): R and the
    response at the interior node agree. (A four-element rotor, discs at nodes 1 and 3,
    dampers at 0 and 4: the full model's stiff, undamped shaft modes make it slow.)"""
    shaft = sh.FreeShaftRotor(
        elements=[sh.ShaftElement(0.225, 0.06) for _ in range(4)],
        discs=[sh.Disc(1, 100.0, 1.0, 0.6), sh.Disc(3, 100.0, 1.0, 0.6)],
        unbalances=[sh.Unbalance(1, 5e-3), sh.Unbalance(3, 5e-3, 30.0)],
    )
    interior = 20 - 8  # 5 nodes × 4, less the kept translations of nodes 0, 1, 3, 4
    runs = {}
    for modes in (None, interior):
        model = RotorModel(shaft, [DamperStation(0), DamperStation(4)], modes=modes)
        runs[modes] = simulate_rotor(
            model,
            speed=SPEED,
            current=LinearCurrentRamp.drop(0.3, 0.2),
            # From rest: the comparison needs no settled start, and the full model's Newton
            # would cost 41 stiff flows per iteration.
            options=RotorRunOptions(t_end_s=0.5, initial="rest"),
        )
    full, reduced = runs[None], runs[interior]
    print(f"R full {full.R_um:.6f} μm, all {interior} modes {reduced.R_um:.6f} μm")
    assert reduced.R_um == pytest.approx(full.R_um, rel=1e-6)
    assert reduced.radial(2).max() == pytest.approx(full.radial(2).max(), rel=1e-6)
    assert runs[None].positions.shape[1] == 20


def test_toml_round_trip_gives_an_equal_model_and_the_same_r(rotor, at_one_ampere, tmp_path):
    with_own = rotor.replace(
        dampers=[DamperStation(0, current=LinearCurrentRamp.drop(0.5, 0.6)), DamperStation(6)]
    )
    for model in (rotor, with_own, rotor.replace(modes=None)):
        back = loads_rotor_model(model.to_toml())
        assert back == model
    path = tmp_path / "rotor.toml"
    rotor.save(path)
    again = mrsfd.general.load_rotor_model(path)
    r = simulate_rotor(again, speed=SPEED, current=ConstantCurrent(1.0), options=OPTIONS)
    assert r.R_um == at_one_ampere.R_um
    bad = rotor.to_toml().replace("[dampers.damper]", "[dampers.damper]\nbogus_m = 1.0", 1)
    with pytest.raises(mrsfd.ConfigError, match=r"dampers\[0\]\.damper\.bogus_m"):
        loads_rotor_model(bad)
    bad = rotor.to_toml().replace("node = 6\n", "node = 60\n")
    with pytest.raises(mrsfd.ConfigError, match=r"dampers\[1\]\.node"):
        loads_rotor_model(bad)
    assert RotorModel.from_dict(rotor.to_dict()) == rotor


def test_batch_failure_is_that_cases_value(rotor, at_one_ampere):
    one = {"kind": "constant", "current_a": 1.0}
    cases = [(one, 0.0), ({"kind": "bogus"}, 0.0), (one, np.pi / 2)]
    opts = OPTIONS.replace(record=False).to_core(rotor, SPEED)
    out = _core.general_run_batch(rotor.to_dict(), SPEED.to_dict(), cases, opts)
    assert len(out) == 3
    assert out[1]["kind"] == "InvalidInputError" and "cases[1].current.kind" in out[1]["error"]
    assert max(out[0]["outputs_max_radial_displacement_m"]) * 1e6 == pytest.approx(
        at_one_ampere.R_um, rel=1e-12
    )
    turned = simulate_rotor(
        rotor,
        speed=SPEED,
        current=ConstantCurrent(1.0),
        options=OPTIONS.replace(record=False, unbalance_phase_deg=90.0),
    )
    assert max(out[2]["outputs_max_radial_displacement_m"]) * 1e6 == pytest.approx(
        turned.R_um, rel=1e-12
    )


def test_locked_dampers_raise_the_journal_modes(rotor):
    speeds = [0.0, 100.0, 200.0]
    free = rotor.campbell(speeds, count=4, dampers="free")
    locked = rotor.campbell(speeds, count=4, dampers="locked")
    for whirl in ("forward", "backward"):
        assert np.all(locked.branch(whirl, 0) > 1.2 * free.branch(whirl, 0))
    (cf, *_), (cl, *_) = (
        rotor.critical_speeds(count=2),
        rotor.critical_speeds(count=2, dampers="locked"),
    )
    print(
        f"first critical speed: free {cf.speed_rad_s:.1f} rad/s, locked {cl.speed_rad_s:.1f} rad/s"
    )
    assert 150.0 < cf.speed_rad_s < 200.0 < cl.speed_rad_s < 250.0  # both inside the run-up
    wn_free, wn_locked = rotor.natural_frequencies(), rotor.natural_frequencies("locked")
    assert wn_locked[0] > wn_free[0]
    response = rotor.unbalance_response([cf.speed_rad_s], dampers="free")
    assert response.amplitudes.shape == (1, 28)
    with pytest.raises(mrsfd.InvalidInputError, match="dampers"):
        rotor.campbell(speeds, dampers="rigid")


def test_simulate_takes_a_rotor_model(rotor, at_one_ampere):
    r = mrsfd.simulate(rotor, speed=SPEED, current=ConstantCurrent(1.0), options=OPTIONS)
    assert isinstance(r, RotorRunResult)
    assert r.R_um == at_one_ampere.R_um
    at_disc_4 = mrsfd.simulate(rotor, speed=SPEED, options=OPTIONS.replace(output=4, record=False))
    assert at_disc_4.output_node == 4
    assert at_disc_4.R_um == pytest.approx(at_one_ampere.R_by_node_um[4], rel=1e-12)


def test_plot_radial_draws_the_chosen_nodes(at_one_ampere):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = at_one_ampere.plot_radial(nodes=[0, 3, 4])
    assert len(ax.lines) == 4  # three nodes and R
    plt.close(ax.figure)


def test_optimizer_improves_on_one_ampere(rotor, at_one_ampere):
    best = optimize_rotor(rotor, speed=SPEED, options=OPTIONS, accuracy=0.05)
    print(
        f"optimum T = {best.T_s:.3f} s, dT = {best.dT_s:.3f} s, R = {best.R_um:.1f} μm "
        f"(1 A: {at_one_ampere.R_um:.1f} μm), {best.evaluations} run-ups, {best.wall_time_s:.1f} s"
    )
    assert best.termination == "converged"
    assert best.R_um < at_one_ampere.R_um - 20.0
    assert len(best.history) == best.evaluations
    # The search starts every candidate at the box's earliest T (t0 − ta = −0.8 s) on one
    # settled orbit.
    check = simulate_rotor(
        rotor,
        speed=SPEED,
        current=LinearCurrentRamp.drop(best.T_s, best.dT_s),
        options=OPTIONS.replace(start_time_s=SPEED.start_s - SPEED.duration_s),
    )
    assert check.R_um == pytest.approx(best.R_um, rel=1e-9)


def _ross():
    """ROSS, which the test extra installs: a failing import fails the test (a skip hid the
    plotly incompatibility in CI)."""
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")  # ROSS prints REFPROP notices on import
        import ross
    return ross


def test_ross_rotor_with_its_bearings_replaced_is_the_native_rotor():
    """ROSS's example rotor (six elements, two discs, bearings at nodes 0 and 6) with MR SFDs
    for its bearings, imported through ROSS's matrices, against the same rotor described in
    mrsfd from ROSS's element data: the same matrices and the same R."""
    rs = _ross()
    ross_rotor = rs.rotor_example()
    unbalances = [sh.Unbalance(2, 1e-3), sh.Unbalance(4, 1e-3, 90.0)]
    imported = mrsfd.Model.from_ross(
        ross_rotor, dampers={0: mrsfd.Damper(), 6: DamperStation(6)}, unbalances=unbalances, modes=4
    )
    elements = [
        sh.ShaftElement(
            e.L,
            e.odl,
            e.idl,
            sh.Material(e.material.rho, e.material.E, shear_modulus_pa=e.material.G_s),
        )
        for e in ross_rotor.shaft_elements
    ]
    discs = [sh.Disc(int(d.n), d.m, d.Ip, d.Id) for d in ross_rotor.disk_elements]
    native = RotorModel(
        sh.FreeShaftRotor(elements=elements, discs=discs, unbalances=unbalances),
        [DamperStation(0), DamperStation(6)],
        modes=4,
    )
    assert imported.outputs == native.outputs == (2, 4)
    # The full structures with the cage springs (the reduced ones differ by the signs and
    # rotations of repeated interior modes).
    for name in "mkcg":
        a, b = imported.linear_rotor().matrices, native.linear_rotor().matrices
        scale = max(np.abs(getattr(b, name)).max(), 1.0)
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12 * scale)
    speed = CosineRamp(60.0, 180.0, 0.0, 0.5)  # through the first critical, 120 rad/s
    options = RotorRunOptions(t_end_s=0.6, record=False)
    r = [
        simulate_rotor(m, speed=speed, current=ConstantCurrent(0.5), options=options)
        for m in (imported, native)
    ]
    print(f"R: ROSS {r[0].R_um:.6f} μm, mrsfd {r[1].R_um:.6f} μm")
    assert r[0].R_um == pytest.approx(r[1].R_um, rel=1e-7)


_REPEATABLE = """
import hashlib, warnings
warnings.filterwarnings("ignore")
import numpy as np, ross as rs, mrsfd, mrsfd.shaft as sh
from mrsfd.general import RotorRunOptions, simulate_rotor
from mrsfd.schedules import ConstantCurrent, CosineRamp

model = mrsfd.Model.from_ross(
    rs.rotor_example(),
    dampers={0: mrsfd.Damper(), 6: mrsfd.Damper()},
    unbalances=[sh.Unbalance(2, 1e-3), sh.Unbalance(4, 1e-3, 90.0)],
)
def digest(a):
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()
modes = model.campbell([0.0, 150.0], count=8)
run = simulate_rotor(
    model,
    speed=CosineRamp(100.0, 140.0, 0.0, 0.05),
    current=ConstantCurrent(0.0),
    options=RotorRunOptions(t_end_s=0.06, record=False),
)
print("T", digest(model.transform), "modes", digest(modes.frequency_rad_s))
print("R", float(run.R_um).hex())
"""


def test_a_ross_rotor_gives_the_same_bits_in_every_process():
    """Issue 18: ROSS sums its matrices over a set ordered by the tags' string hash, which
    changes with the process (PYTHONHASHSEED 0 and 1 give M a last bit apart on rotor_example),
    and the basis of the doubled fixed-interface modes turned with it. Two fresh processes
    with those seeds: the same transform, modes and R (settled start and run-up), bit for bit."""
    import os
    import subprocess
    import sys

    _ross()
    runs = [
        subprocess.Popen(
            [sys.executable, "-c", _REPEATABLE],
            env={**os.environ, "PYTHONHASHSEED": seed},
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        for seed in ("0", "1")
    ]
    outputs = [run.communicate(timeout=300)[0] for run in runs]
    lines = [[line for line in out.splitlines() if line[:2] in ("T ", "R ")] for out in outputs]
    assert len(lines[0]) == 2, outputs[0]
    assert lines[0] == lines[1]


def test_critical_speeds_follow_modes_by_shape_on_rosss_magnetic_bearing_rotor():
    """Issue 18: on ROSS's rotor_amb_example, bearings at 0 rad/s (outside their table, so
    ROSS extrapolates them to 0.02 N/m) leave an overdamped rigid-body pair that enters the
    diagram (ζ < 0.99) at speed and shifted the ranks: the first forward "branch" jumped from
    655 to 2.5 rad/s and a critical speed was reported at 73.89 rad/s, where no mode is. Each
    critical speed found is a speed where one of our forward modes is at the speed; with the
    bearings taken near the crossing it is where ROSS's own forward mode is (run_modal:
    663.9828 at 663.9862 rad/s, 5e-6 relative)."""
    from mrsfd.errors import MrsfdWarning

    rs = _ross()
    amb = rs.rotor_amb_example()
    grid = np.linspace(0.0, 1000.0, 21)
    with pytest.warns(MrsfdWarning, match="outside its table"):
        at_rest = sh.ShaftRotor.from_ross(amb)
    found = at_rest.critical_speeds(grid, count=3)
    print("bearings at 0 rad/s:", found)
    assert [c.forward_mode for c in found] == [1]
    for c in found:
        modes = at_rest.damped_modes(c.speed_rad_s, 8)
        forward = modes.frequency_rad_s[0][np.array(modes.whirl[0]) == "forward"]
        assert np.abs(forward - c.speed_rad_s).min() <= 1e-6 * c.speed_rad_s
    near = sh.ShaftRotor.from_ross(amb, speed_rad_s=664.0).critical_speeds(grid, count=3)
    print("bearings at 664 rad/s:", near)
    assert len(near) == 3
    w = near[-1].speed_rad_s
    ross_modes = amb.run_modal(speed=w, num_modes=16)
    forward = ross_modes.wd[np.array(ross_modes.whirl_direction()) == "Forward"]
    nearest = forward[np.argmin(np.abs(forward - w))]
    print(f"critical {w:.6f} rad/s, ROSS's forward mode there {nearest:.6f} rad/s")
    assert nearest == pytest.approx(w, rel=5e-5)


def test_a_speed_dependent_ross_bearing_outside_its_table_is_warned_of():
    """Issue 18: from_ross takes a bearing whose coefficients depend on speed at one speed
    (0 by default); outside the bearing's table ROSS extrapolates (a compressor's bearing to
    a seventh of its stiffness), so mrsfd warns as ROSS's own analyses do; inside, it does
    not, and the stiffness is ROSS's at that speed."""
    from mrsfd.errors import MrsfdWarning

    rs = _ross()
    example = rs.rotor_example()
    table = dict(frequency=[100.0, 300.0, 500.0], kxx=[1e6, 2e6, 3e6], kyy=[1e6, 2e6, 3e6], cxx=0)
    bearings = [rs.BearingElement(n=n, tag=f"b{n}", **table) for n in (0, 6)]
    rotor = rs.Rotor(example.shaft_elements, example.disk_elements, bearings)
    with pytest.warns(MrsfdWarning) as record:
        sh.ShaftRotor.from_ross(rotor)
    messages = [str(w.message) for w in record if w.category is MrsfdWarning]
    assert len(messages) == 2
    assert re.search(r"b0 at node 0.*speed_rad_s = 0 rad/s.*100 to 500", messages[0])
    assert "b6 at node 6" in messages[1]
    # The damper replaces b0; b6 stays, taken above its table.
    with pytest.warns(MrsfdWarning, match="b6 at node 6.*600") as record:
        mrsfd.Model.from_ross(rotor, dampers={0: mrsfd.Damper()}, speed_rad_s=600.0)
    assert len([w for w in record if w.category is MrsfdWarning]) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error", MrsfdWarning)
        inside = sh.ShaftRotor.from_ross(rotor, speed_rad_s=300.0)
    shaft_only = example.K(0)[0, 0] - example.bearing_elements[0].K(0)[0, 0]
    assert inside.matrices.k[0, 0] - shaft_only == pytest.approx(2e6, rel=1e-9)


@pytest.mark.parametrize(
    ("example", "kind"),
    [("coaxrotor_example", "CoAxialRotor"), ("two_shaft_rotor_example", "MultiRotor")],
)
def test_a_ross_rotor_of_two_shafts_is_refused_by_name_on_both_paths(example, kind):
    """Issue 18: Model.from_ross on ROSS's coaxial and two-shaft examples ended in ROSS's bare
    "ValueError: 18 is not in list" while rebuilding them without the damper nodes' bearings."""
    from mrsfd.errors import InvalidInputError

    rs = _ross()
    import ross.multi_rotor

    rotor = getattr(rs, example, None) or getattr(ross.multi_rotor, example)
    rotor = rotor()
    node = int(rotor.bearing_elements[0].n)
    expected = rf"invalid rotor: 'a ROSS {kind} of \d+ DOFs on \d+ nodes'.*one shaft"
    with pytest.raises(InvalidInputError, match=expected):
        sh.ShaftRotor.from_ross(rotor)
    with pytest.raises(InvalidInputError, match=expected):
        mrsfd.Model.from_ross(rotor, dampers={node: mrsfd.Damper()})


# The named failures of the general rotor (issue 18 item 7). A settled orbit not found: no
# Newton iteration allowed, so the four warm-up periods from rest must settle alone, which a
# structure this lightly damped does not. (Until the shooting with the exact monodromy, rtol
# 1e-12 with the default atol_m stalled Newton at 150 rad/s; it settles now.)
_UNSETTLEABLE = RotorRunOptions(t_end_s=1.4, shooting_iterations=0, record=False)


def test_a_settled_start_during_an_acceleration_is_refused_by_name(rotor):
    with pytest.raises(mrsfd.InvalidInputError, match=r"options\.initial.*start earlier, or"):
        simulate_rotor(
            rotor,
            speed=SPEED,
            current=ConstantCurrent(1.0),
            options=OPTIONS.replace(start_time_s=0.6, record=False),
        )


def test_a_periodic_orbit_that_is_not_found_is_a_named_solver_error(rotor):
    with pytest.raises(mrsfd.SolverError, match=r"periodic orbit at 150 rad/s.*initial"):
        simulate_rotor(rotor, speed=SPEED, current=ConstantCurrent(1.0), options=_UNSETTLEABLE)


def test_a_speed_that_does_not_settle_is_its_row_and_rest_is_followable(rotor):
    """The failing speed's row says why and what to try; the advice, initial = "rest",
    is taken by steady_response_rotor (issue 18 item 4: it was dropped) and gives the last
    period of a run from rest. At 0 A, after 10 s of ringing down, that is the settled orbit
    (measured: 1.1e-6 relative; at 1 A the yield stress holds the journals wherever they
    stop, an orbit of its own)."""
    table = steady_response_rotor(rotor, [150.0, 200.0], options=_UNSETTLEABLE)
    for i, speed in enumerate((150, 200)):  # each speed its own row, with its own reason
        failed = table["status"][i]
        assert failed.startswith(f"SolverError: periodic orbit at {speed} rad/s did not converge")
        assert "after 0 Newton iterations" in failed
        assert 'Try initial = "rest"' in failed
        assert np.isnan(table.R_um[i])
    # With the default budget the same speeds settle, and their orbits say they are stable.
    settles = steady_response_rotor(
        rotor, [150.0, 200.0], options=_UNSETTLEABLE.replace(shooting_iterations=None)
    )
    assert list(settles["status"]) == ["ok", "ok"]
    assert list(settles["stable"]) == [True, True]
    assert (settles["spectral_radius"] < 1.0).all()
    off = ConstantCurrent(0.0)
    options = RotorRunOptions(t_end_s=10.0, record=False)
    settled = steady_response_rotor(rotor, [150.0], off, options=options)
    rest = steady_response_rotor(rotor, [150.0], off, options=options.replace(initial="rest"))
    print(f"R at 150 rad/s: settled {settled.R_um[0]:.6f} μm, from rest {rest.R_um[0]:.6f} μm")
    assert rest["status"][0] == "ok"
    assert rest.R_um[0] != settled.R_um[0]
    assert rest.R_um[0] == pytest.approx(settled.R_um[0], rel=1e-5)


def test_model_from_ross_takes_the_structural_damping():
    """Issue 18 item 6: Model.from_ross had no keyword for β of RotorModel's β K."""
    rs = _ross()
    beta = 2e-5
    kwargs = {"dampers": {0: mrsfd.Damper(), 6: mrsfd.Damper()}, "modes": 4}
    plain = mrsfd.Model.from_ross(rs.rotor_example(), **kwargs)
    damped = mrsfd.Model.from_ross(
        rs.rotor_example(), stiffness_proportional_damping_s=beta, **kwargs
    )
    assert damped.stiffness_proportional_damping_s == beta
    assert damped == plain.replace(stiffness_proportional_damping_s=beta)
    added = damped.linear_rotor().matrices.c - plain.linear_rotor().matrices.c
    k = damped.shaft.matrices.k
    np.testing.assert_allclose(added, beta * k, rtol=0, atol=1e-12 * beta * np.abs(k).max())


def test_a_feedback_law_runs_on_the_general_rotor_at_its_sensor(rotor, at_one_ampere):
    """Issue 19: the general rotor takes a feedback current law (it was refused by name). One
    that never fires is the constant high current, bit for bit. A disc law with its threshold
    between the two discs' peaks at 1 A (451.4 and 446.5 μm): at the first output (node 2, the
    default sensor) it fires and the run differs; at node 4 it never fires. A sensor that is
    not an output, or a damper node that has no damper, is named."""
    quiet = FeedbackCurrent(switch_down_above_m=0.9)
    run = simulate_rotor(rotor, speed=SPEED, current=quiet, options=OPTIONS)
    assert run.R_um == at_one_ampere.R_um
    law = FeedbackCurrent(switch_down_above_m=449e-6, ramp_s=0.1)
    fires = simulate_rotor(rotor, speed=SPEED, current=law, options=OPTIONS)
    silent = simulate_rotor(
        rotor, speed=SPEED, current=law, options=OPTIONS.replace(feedback_node=4)
    )
    print(
        f"R: 1 A {at_one_ampere.R_um:.3f} μm; law at node 2 {fires.R_um:.3f}, 4 {silent.R_um:.3f}"
    )
    assert fires.R_um != at_one_ampere.R_um
    assert silent.R_um == at_one_ampere.R_um
    with pytest.raises(mrsfd.InvalidInputError, match="feedback_node"):
        OPTIONS.replace(feedback_node=3).to_core(rotor, SPEED)
    with pytest.raises(mrsfd.InvalidInputError, match="feedback_damper_node"):
        OPTIONS.replace(feedback_damper_node=2).to_core(rotor, SPEED)


def test_a_lightly_damped_ross_rotor_settles_at_its_critical_speed():
    """Issue 19 item 7: the settled orbit of ROSS's rotor_example on two MR dampers at its first
    free critical speed (1 A: the dampers near locked, the orbit's multipliers within 2e-4 of
    the unit circle). With the sensitivities of the monodromy outside the step control, Newton
    stalled here (residual 2.7e-8 after 20 + 20 iterations); under it the orbit settles and
    its multipliers say it is stable."""
    rs = _ross()
    model = mrsfd.Model.from_ross(
        rs.rotor_example(),
        dampers={0: mrsfd.Damper(), 6: mrsfd.Damper()},
        unbalances=[sh.Unbalance(2, 1e-3), sh.Unbalance(4, 1e-3, 90.0)],
    )
    critical = model.critical_speeds()[0].speed_rad_s
    table = steady_response_rotor(model, [critical], ConstantCurrent(1.0))
    print(table.to_dict("records"))
    assert table.status[0] == "ok", table.status[0]
    assert table.stable[0]
    assert 0.999 < table.spectral_radius[0] < 1.0
    assert table.R_um[0] > 0.0
