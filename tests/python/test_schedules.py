"""Speed and current schedules (docs/theory/schedules.md): constructors, the article's curves,
validation."""

from __future__ import annotations

import math
import pickle

import mrsfd
import numpy as np
import pytest
from mrsfd import _core
from mrsfd.schedules import (
    ConstantCurrent,
    ConstantSpeed,
    CosineRamp,
    LinearCurrentRamp,
    TabulatedCurrent,
    TabulatedSpeed,
    current_from_dict,
    speed_from_dict,
)


def test_article_run_up_and_run_down_spec_section_2():
    up = CosineRamp.article_run_up()
    assert (up.from_rad_s, up.to_rad_s, up.start_s, up.duration_s) == (
        150.0,
        250.0,
        10.2,
        1.0,
    )
    assert not up.is_run_down
    down = CosineRamp.article_run_down()
    assert (down.from_rad_s, down.to_rad_s, down.start_s, down.duration_s) == (
        250.0,
        150.0,
        10.2,
        1.0,
    )
    assert down.is_run_down
    assert down.mirrored() == up


def test_drop_and_rise():
    drop = LinearCurrentRamp.drop(start_s=10.5, duration_s=0.6)
    assert (drop.from_a, drop.to_a, drop.start_s, drop.duration_s) == (
        1.0,
        0.0,
        10.5,
        0.6,
    )
    rise = LinearCurrentRamp.rise(10.5, 0.6, to_a=0.8)
    assert (rise.from_a, rise.to_a) == (0.0, 0.8)
    assert LinearCurrentRamp.drop(10.67, 0.0).duration_s == 0.0  # a sudden switch is allowed


@pytest.mark.parametrize(
    "schedule",
    [
        ConstantSpeed(150.0),
        CosineRamp.article_run_up(),
        TabulatedSpeed([0.0, 1.0, 2.5], [100.0, 150.0, 150.0]),
        ConstantCurrent(1.0),
        LinearCurrentRamp.drop(10.5, 0.6),
        TabulatedCurrent(np.array([0.0, 10.0, 11.0]), np.array([1.0, 1.0, 0.0])),
    ],
)
def test_dict_round_trip_pickle_equality_hash(schedule):
    d = schedule.to_dict()
    back = speed_from_dict(d) if isinstance(schedule, mrsfd.SpeedSchedule) else current_from_dict(d)
    assert back == schedule and hash(back) == hash(schedule)
    assert pickle.loads(pickle.dumps(schedule)) == schedule
    assert d["kind"] in ("constant", "cosine_ramp", "table", "linear_ramp")


def test_tables_accept_arrays_and_store_floats():
    t = TabulatedSpeed(np.arange(3), np.array([100, 150, 200]))
    assert t.time_s == (0.0, 1.0, 2.0)
    assert all(type(v) is float for v in t.speed_rad_s)
    assert t.to_dict() == {
        "kind": "table",
        "time_s": [0.0, 1.0, 2.0],
        "speed_rad_s": [100.0, 150.0, 200.0],
    }


def test_same_parameters_different_kinds_are_not_equal():
    assert ConstantSpeed(1.0) != ConstantCurrent(1.0)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (
            lambda: TabulatedSpeed([0.0, 2.0, 1.0], [1.0, 2.0, 3.0]),
            r"speed\.time_s\[2\]",
        ),
        (
            lambda: TabulatedSpeed([0.0, 1.0, 1.0], [1.0, 2.0, 3.0]),
            r"speed\.time_s\[2\]",
        ),
        (lambda: TabulatedSpeed([0.0, math.nan], [1.0, 2.0]), r"speed\.time_s\[1\]"),
        (
            lambda: TabulatedSpeed([0.0, 1.0], [1.0, math.nan]),
            r"speed\.speed_rad_s\[1\]",
        ),
        (lambda: TabulatedSpeed([0.0, 1.0, 2.0], [1.0, 2.0]), r"speed\."),
        (
            lambda: TabulatedCurrent([0.0, 2.0, 1.0], [1.0, 1.0, 0.0]),
            r"current\.time_s\[2\]",
        ),
        (
            lambda: TabulatedCurrent([0.0, 1.0], [math.nan, 0.0]),
            r"current\.current_a\[0\]",
        ),
        (lambda: ConstantSpeed(math.nan), r"speed\.speed_rad_s"),
        (lambda: CosineRamp(150.0, 250.0, 10.2, math.nan), r"speed\.duration_s"),
        (lambda: CosineRamp(150.0, 250.0, math.inf, 1.0), r"speed\.start_s"),
        (lambda: ConstantCurrent(math.nan), r"current\.current_a"),
        (lambda: LinearCurrentRamp.drop(10.5, -0.1), r"current\.duration_s"),
        (lambda: LinearCurrentRamp.drop(math.nan, 0.6), r"current\.start_s"),
    ],
)
def test_invalid_schedules_name_the_field(make, field):
    with pytest.raises(mrsfd.InvalidInputError, match=field):
        make()


@pytest.mark.parametrize("bad", ["0,1,2", [[0.0, 1.0], [2.0, 3.0]], ["a", "b"], None, 3.0])
def test_tables_must_be_one_dimensional_numbers(bad):
    with pytest.raises(mrsfd.InvalidInputError, match=r"speed\.time_s"):
        TabulatedSpeed(bad, [1.0, 2.0])


def test_fields_must_be_numbers():
    with pytest.raises(mrsfd.InvalidInputError, match=r"speed\.speed_rad_s.*a number"):
        ConstantSpeed("150")  # type: ignore[arg-type]
    with pytest.raises(mrsfd.InvalidInputError, match=r"current\.from_a"):
        LinearCurrentRamp.drop(10.5, 0.6, from_a=True)  # type: ignore[arg-type]


def test_from_dict_errors():
    with pytest.raises(mrsfd.InvalidInputError, match=r"speed\.kind"):
        speed_from_dict({"kind": "sine"})
    with pytest.raises(mrsfd.InvalidInputError, match=r"missing speed\.kind"):
        speed_from_dict({"speed_rad_s": 1.0})
    with pytest.raises(mrsfd.InvalidInputError, match=r"unknown key current\.current"):
        current_from_dict({"kind": "constant", "current": 1.0})
    with pytest.raises(mrsfd.InvalidInputError, match=r"missing current\.to_a"):
        current_from_dict({"kind": "linear_ramp", "from_a": 1.0, "start_s": 1, "duration_s": 1})


def test_replace_validates_again():
    ramp = LinearCurrentRamp.drop(10.5, 0.6)
    assert ramp.replace(start_s=10.4).start_s == 10.4
    with pytest.raises(mrsfd.InvalidInputError):
        ramp.replace(duration_s=math.nan)


@pytest.mark.parametrize(
    ("call", "table", "match"),
    [
        (
            _core.validate_speed,
            {"kind": "constant", "speed_rad_s": "150"},
            r"speed\.speed_rad_s: '150' \(allowed: a number\)",
        ),
        (
            _core.validate_speed,
            {"speed_rad_s": "150", "kind": "constant"},
            r"speed\.speed_rad_s: '150'",
        ),
        (
            _core.validate_speed,
            {"kind": "sine"},
            r'speed\.kind: "sine" \(allowed: one of "constant"',
        ),
        (_core.validate_speed, {"speed_rad_s": 1.0}, r"speed\.kind: missing \(required\)"),
        (
            _core.validate_current,
            {"kind": "table", "time_s": [0.0, "a"], "current_a": [1.0, 0.0]},
            r"current\.time_s\[1\]: 'a' \(allowed: a number\)",
        ),
        (
            _core.validate_current,
            {"kind": "constant", "current": 1.0},
            r"current\.current: unknown key \(allowed: kind, current_a\)",
        ),
        (
            _core.validate_current,
            {"kind": "linear_ramp", "from_a": 1.0, "start_s": 1.0, "duration_s": 1.0},
            r"current\.to_a: missing \(required\)",
        ),
        (
            _core.validate_current,
            {
                "kind": "feedback",
                "measured": "shaft",
                "high_a": 1.0,
                "low_a": 0.0,
                "switch_down_above_m": 3e-4,
                "switch_up_below_m": 1e-4,
                "ramp_s": 0.0,
                "sample_period_s": 1e-3,
            },
            r'current\.measured: "shaft" \(allowed: one of "disc", "journal"\)',
        ),
    ],
)
def test_the_core_names_the_field_of_a_raw_dict(call, table, match):
    """The binding's serde reading (crates/mrsfd-py/src/table.rs) keeps the field's path."""
    with pytest.raises(mrsfd.InvalidInputError, match=match):
        call(table)
