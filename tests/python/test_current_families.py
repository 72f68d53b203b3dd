"""The current families of docs/theory/schedules.md §4–§8 through the Python API and the TOML:
what the core runs is what the classes say (SciPy's PCHIP, the I(ω) table), a designed
schedule survives a configuration file, and bad fields are named."""

from __future__ import annotations

import mrsfd
import numpy as np
import pytest
from mrsfd.schedules import FeedbackCurrent, PchipCurrent, SpeedTableCurrent
from scipy.interpolate import PchipInterpolator


def _run(current, **model):
    config = mrsfd.Config.article()
    if model:
        config = config.replace(model=config.model.replace(**model))
    return config.replace(current=current).simulate(t_end_s=11.2)


def test_the_recorded_current_of_a_pchip_is_scipys():
    t, i = [10.3, 10.5, 10.9, 11.1], [1.0, 0.8, 0.2, 0.0]
    run = _run(PchipCurrent(time_s=t, current_a=i))
    inside = (run.t_s >= t[0]) & (run.t_s <= t[-1])
    assert inside.sum() > 50
    expected = PchipInterpolator(t, i)(run.t_s[inside])
    np.testing.assert_allclose(run.current_a[inside], expected, atol=1e-12)


def test_the_recorded_current_of_a_speed_law_is_its_table_at_the_recorded_speed():
    w, i = [180.0, 200.0, 215.0], [1.0, 0.3, 0.0]
    run = _run(SpeedTableCurrent(speed_rad_s=w, current_a=i))
    np.testing.assert_allclose(run.current_a, np.interp(run.omega_rad_s, w, i), atol=1e-12)


def test_a_lagging_coil_is_a_model_field_and_changes_the_current_not_the_command():
    drop = mrsfd.LinearCurrentRamp.drop(10.5, 0.0)
    ideal, lagged = _run(drop), _run(drop, coil_time_constant_s=0.02)
    after = lagged.t_s > 10.5
    np.testing.assert_allclose(
        lagged.current_a[after], np.exp(-(lagged.t_s[after] - 10.5) / 0.02), atol=1e-12
    )
    assert np.all(ideal.current_a[ideal.t_s > 10.5] == 0.0)
    assert lagged.coil_energy_a2s == pytest.approx(ideal.coil_energy_a2s + 0.01, abs=1e-9)


def test_a_feedback_law_runs_from_a_configuration_file(tmp_path):
    # The journal's largest excursion under 1 A, from the thinnest film: switch at 80 % of it.
    steady = _run(mrsfd.ConstantCurrent(1.0))
    journal_max = mrsfd.Model.article().damper.clearance_m - steady.min_film_thickness_m
    law = FeedbackCurrent(switch_down_above_m=0.8 * journal_max, ramp_s=0.3, measured="journal")
    config = mrsfd.Config.article().replace(current=law)
    path = tmp_path / "feedback.toml"
    config.save(path)
    loaded = mrsfd.load_config(path)
    assert loaded.current == law
    run = loaded.simulate(t_end_s=11.2)
    assert len(run.controller_decisions) == 1
    t, level = run.controller_decisions[0]
    assert level == 0.0 and abs(t / 1e-3 - round(t / 1e-3)) < 1e-9


@pytest.mark.parametrize(
    ("current", "field"),
    [
        (lambda: PchipCurrent(time_s=[10.0, 9.0], current_a=[1.0, 0.0]), "current.time_s[1]"),
        (
            lambda: SpeedTableCurrent(speed_rad_s=[180.0, 200.0], current_a=[1.0, -1.0]),
            "current.current_a[1]",
        ),
        (lambda: FeedbackCurrent(switch_down_above_m=300e-6, measured="shaft"), "current.measured"),
        (
            lambda: FeedbackCurrent(switch_down_above_m=300e-6, switch_up_below_m=400e-6),
            "current.switch_up_below_m",
        ),
    ],
)
def test_bad_fields_of_the_families_are_named(current, field):
    with pytest.raises(mrsfd.InvalidInputError, match=field.replace("[", r"\[")):
        current()


def test_a_negative_coil_time_constant_is_named():
    with pytest.raises(mrsfd.InvalidInputError, match="fluid.coil_time_constant_s"):
        mrsfd.Model.article().replace(coil_time_constant_s=-1.0)
