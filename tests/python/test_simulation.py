"""simulate and its result: shapes, units, consistency, the published figure
(docs/validation.md §1)."""

from __future__ import annotations

import json
import math
import pickle

import mrsfd
import numpy as np
import pytest

ARRAYS = (
    "t_s",
    "y_m",
    "z_m",
    "vy_m_s",
    "vz_m_s",
    "yd_m",
    "zd_m",
    "omega_rad_s",
    "current_a",
    "radial_m",
)


def test_result_arrays_have_one_length_and_are_finite(short_result):
    r = short_result
    n = r.t_s.size
    assert n > 10
    for name in ARRAYS:
        array = getattr(r, name)
        assert isinstance(array, np.ndarray) and array.dtype == np.float64
        assert array.shape == (n,), name
        assert np.isfinite(array).all(), name
    assert (np.diff(r.t_s) > 0).all()


def test_result_units_and_consistency(short_result, short_options):
    r = short_result
    # The run starts on the settled orbit at t_0 = 10.2 s and ends at t_end.
    assert r.start_time_s == pytest.approx(10.2)
    assert r.t_s[0] == pytest.approx(10.2) and r.t_s[-1] == pytest.approx(short_options["t_end_s"])
    assert r.window_s == pytest.approx(short_options["window_s"])
    np.testing.assert_allclose(r.radial_m, np.hypot(r.y_m, r.z_m), rtol=1e-12)
    # Metres, not micrometres: the article's orbit is a few hundred μm (docs/validation.md §1).
    assert 1e-5 < r.radial_m.max() < 1e-3
    # ω follows the 1 − cos ramp (docs/theory/schedules.md §1); the current is the default
    # constant 1 A.
    t = r.t_s
    expected = 150.0 + 100.0 * (1.0 - np.cos(np.pi * np.clip(t - 10.2, 0.0, 1.0))) / 2.0
    np.testing.assert_allclose(r.omega_rad_s, expected, rtol=1e-9)
    np.testing.assert_array_equal(r.current_a, 1.0)
    # R is located between samples: not below any sample in the window.
    a, b = r.window_s
    inside = (t >= a) & (t <= b)
    assert r.max_radial_displacement_m >= r.radial_m[inside].max() - 1e-12
    assert r.max_radial_displacement_m <= r.radial_m[inside].max() * 1.01
    assert a <= r.time_of_max_s <= b
    assert r.max_radial_displacement_run_m >= r.max_radial_displacement_m - 1e-12
    assert r.max_radial_displacement == r.max_radial_displacement_m
    assert r.time_of_max == r.time_of_max_s
    # The film is thinner than the clearance wherever the journal moved, never negative.
    assert 0.0 < r.min_film_thickness_m <= 1.0e-3
    journal = np.hypot(r.yd_m, r.zd_m)
    assert r.min_film_thickness_m <= 1.0e-3 - journal.max() + 1e-9


def test_solver_statistics(short_result):
    r = short_result
    assert r.steps > 0 and r.rhs_evaluations >= r.steps
    assert r.film_force_evaluations > 0
    assert r.rejected_steps >= 0 and r.jacobian_evaluations >= 0
    assert r.periodic_iterations >= 1  # the default start is the settled orbit
    assert r.wall_time_s > 0.0


def test_result_keeps_what_was_run(short_result, short_options):
    r = short_result
    assert r.model == mrsfd.Model.article()
    assert r.speed == mrsfd.CosineRamp.article_run_up()
    assert r.current == mrsfd.ConstantCurrent(1.0)
    assert r.options.t_end_s == short_options["t_end_s"]
    assert r.options.unbalance_phase_deg == 240.0


def test_dataframe(short_result):
    df = short_result.to_dataframe()
    assert list(df.columns) == list(ARRAYS)
    assert len(df) == short_result.t_s.size
    np.testing.assert_array_equal(df["radial_m"].to_numpy(), short_result.radial_m)


def test_summary_is_json_with_units_in_the_keys(short_result):
    s = short_result.summary()
    json.dumps(s)
    assert s["max_radial_displacement_um"] == pytest.approx(
        short_result.max_radial_displacement_m * 1e6
    )
    for key in (
        "time_of_max_s",
        "min_film_thickness_um",
        "steps",
        "wall_time_s",
        "window_s",
    ):
        assert key in s


def test_result_pickles(short_result):
    back = pickle.loads(pickle.dumps(short_result))
    np.testing.assert_array_equal(back.radial_m, short_result.radial_m)
    assert back.max_radial_displacement_m == short_result.max_radial_displacement_m
    assert back.model == short_result.model and back.options == short_result.options


def test_result_arrays_are_read_only(short_result):
    with pytest.raises(ValueError):
        short_result.radial_m[0] = 0.0


def test_record_false_keeps_the_scalars(short_result, short_options):
    r = mrsfd.simulate(**short_options, record=False)
    assert r.t_s.size == 0 and r.radial_m.size == 0 and not r.recorded
    assert r.max_radial_displacement_m == pytest.approx(
        short_result.max_radial_displacement_m, rel=1e-9
    )


def test_constant_speed_run():
    r = mrsfd.simulate(
        speed=mrsfd.ConstantSpeed(150.0),
        current=mrsfd.ConstantCurrent(0.0),
        t_end_s=0.1,
    )
    assert np.isfinite(r.max_radial_displacement_m) and r.max_radial_displacement_m > 0.0
    np.testing.assert_allclose(r.omega_rad_s, 150.0)


def test_options_reach_the_core(short_options):
    a = mrsfd.simulate(**short_options, unbalance_phase_deg=0.0)
    b = mrsfd.simulate(**short_options, unbalance_phase_deg=120.0)
    assert a.max_radial_displacement_m != b.max_radial_displacement_m
    assert a.options.unbalance_phase_deg == 0.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"rtol": -1e-6}, "rtol"),
        ({"atol": 0.0}, "atol"),
        ({"method": "euler"}, "method"),
        ({"initial": "warm"}, "initial"),
        ({"unbalance_phase_deg": math.nan}, "unbalance_phase_deg"),
        ({"t_end_s": math.inf}, "t_end_s"),
        ({"arc_points": 2.5}, "arc_points"),
        ({"window_s": (1.0,)}, "window_s"),
        ({"record": "yes"}, "record"),
    ],
)
def test_invalid_options_are_refused_before_running(kwargs, field):
    with pytest.raises(mrsfd.InvalidInputError, match=field):
        mrsfd.simulate(**kwargs)


def test_the_core_checks_run_dependent_options():
    # t_end before the start of the run: only the core knows when the run starts.
    with pytest.raises(mrsfd.InvalidInputError):
        mrsfd.simulate(t_end_s=5.0)


def test_enums_and_names_are_both_accepted(short_options):
    opts = mrsfd.SimulationOptions(initial="rest", method=mrsfd.Method.BDF)  # type: ignore[arg-type]
    assert opts.initial is mrsfd.Initial.REST and opts.method is mrsfd.Method.BDF
    assert opts.to_dict()["initial"] == "rest" and opts.to_dict()["method"] == "bdf"
    assert "rtol" not in opts.to_dict()  # None is the core's default: not sent


def test_arguments_must_have_their_types():
    with pytest.raises(TypeError, match="speed"):
        mrsfd.simulate(speed={"kind": "constant", "speed_rad_s": 150.0})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="current"):
        mrsfd.simulate(current=mrsfd.ConstantSpeed(1.0))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="model"):
        mrsfd.simulate(mrsfd.Model().to_dict())  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        mrsfd.simulate(mrsfd.Model(), mrsfd.CosineRamp.article_run_up())  # type: ignore[misc]


def test_article_constant_current_peak_spec_section_8(article_result):
    """docs/validation.md §1: ψ = 240°, constant 1 A, run-up: R = 453 μm (the article), within
    1 %."""
    assert article_result.max_radial_displacement_m * 1e6 == pytest.approx(453.0, rel=0.01)
    assert article_result.window_s == pytest.approx((10.2, 11.2))


def test_critical_speeds_spec_section_3():
    """docs/theory/rotor.md §7: 169.4 rad/s with the dampers free, 228.0 rad/s locked."""
    speeds = mrsfd.critical_speeds()
    assert speeds.free_rad_s == pytest.approx(169.4, abs=0.05)
    assert speeds.locked_rad_s == pytest.approx(228.0, abs=0.05)
    assert speeds == mrsfd.critical_speeds(mrsfd.Model.article())
    heavier = mrsfd.critical_speeds(mrsfd.Model().replace(disc_mass_kg=1000.0))
    assert heavier.locked_rad_s == pytest.approx(speeds.locked_rad_s / 2.0)


def test_film_force_wrapper():
    """docs/theory/film.md §9: the force opposes the journal velocity; the Jacobian matches
    differences."""
    position, velocity = (2e-4, -1e-4), (0.02, 0.01)
    f = mrsfd.film_force(current_a=0.5, position_m=position, velocity_m_s=velocity)
    assert isinstance(f.force_n, tuple) and len(f.force_n) == 2
    assert all(type(v) is float for v in f.force_n)
    assert f.jacobian_n_s_per_m.shape == (2, 2)
    assert f.force_n[0] * velocity[0] + f.force_n[1] * velocity[1] < 0.0
    fine = {"arc_points": 96, "edge_points": 16}
    refined = mrsfd.film_force(current_a=0.5, position_m=position, velocity_m_s=velocity, **fine)
    np.testing.assert_allclose(refined.force_n, f.force_n, rtol=1e-5)
    # On a fine quadrature the Jacobian is the derivative of the force. (On the default one it
    # is within a few per cent of it: see the report of the Python layer.)
    h = 1e-7
    for j in range(2):
        dv = list(velocity)
        dv[j] += h
        plus = mrsfd.film_force(current_a=0.5, position_m=position, velocity_m_s=tuple(dv), **fine)
        dv[j] -= 2 * h
        minus = mrsfd.film_force(current_a=0.5, position_m=position, velocity_m_s=tuple(dv), **fine)
        column = (np.array(plus.force_n) - np.array(minus.force_n)) / (2 * h)
        np.testing.assert_allclose(refined.jacobian_n_s_per_m[:, j], column, rtol=1e-5)
        np.testing.assert_allclose(f.jacobian_n_s_per_m[:, j], column, rtol=0.1)
    # And the position Jacobian is the derivative in (y_D, z_D).
    assert f.position_jacobian_n_per_m.shape == (2, 2)
    h = 1e-10
    for j in range(2):
        dr = list(position)
        dr[j] += h
        plus = mrsfd.film_force(current_a=0.5, position_m=tuple(dr), velocity_m_s=velocity, **fine)
        dr[j] -= 2 * h
        minus = mrsfd.film_force(current_a=0.5, position_m=tuple(dr), velocity_m_s=velocity, **fine)
        column = (np.array(plus.force_n) - np.array(minus.force_n)) / (2 * h)
        scale = np.abs(refined.position_jacobian_n_per_m).max()
        np.testing.assert_allclose(
            refined.position_jacobian_n_per_m[:, j], column, rtol=0, atol=1e-5 * scale
        )
    with pytest.raises(mrsfd.InvalidInputError, match="position_m"):
        mrsfd.film_force(current_a=0.5, position_m=(1.0,), velocity_m_s=velocity)
    with pytest.raises(mrsfd.InvalidInputError, match="arc_points"):
        mrsfd.film_force(current_a=0.5, position_m=position, velocity_m_s=velocity, arc_points=2.5)


def test_film_force_newtonian_limit():
    """docs/theory/film.md §7: with I = 0 the film is the Newtonian short damper, whatever the
    film model."""
    position, velocity = (3e-4, 1e-4), (-0.01, 0.03)
    mr = mrsfd.film_force(current_a=0.0, position_m=position, velocity_m_s=velocity)
    newtonian = mrsfd.film_force(
        mrsfd.Model().replace(film_model=mrsfd.FilmModel.NEWTONIAN),
        current_a=0.0,
        position_m=position,
        velocity_m_s=velocity,
    )
    np.testing.assert_allclose(mr.force_n, newtonian.force_n, rtol=1e-9)
