"""Configurations and tables nobody could mean are refused by name and limit, quickly (issue 18:
a 64 MB TOML with a 4-million-knot speed table parsed for 90 s and then ran with no bound)."""

from __future__ import annotations

import time

import mrsfd
import numpy as np
import pytest
from mrsfd.config import MAX_CONFIG_BYTES
from mrsfd.schedules import MAX_TABLE_KNOTS


def test_a_file_beyond_the_size_limit_is_refused_before_parsing(tmp_path):
    path = tmp_path / "huge.toml"
    with open(path, "wb") as file:  # sparse: 64 MiB of zeros that were never written
        file.truncate(64 * 2**20)
    started = time.perf_counter()
    with pytest.raises(mrsfd.ConfigError) as info:
        mrsfd.load_config(path)
    elapsed = time.perf_counter() - started
    message = str(info.value)
    assert message.startswith(f"{path}: too large for a configuration"), message
    assert f"at most {MAX_CONFIG_BYTES} bytes" in message and "16 MiB" in message, message
    assert elapsed < 1.0, elapsed  # reading 16 MiB, not parsing 64 (which is not TOML at all)


def test_a_file_at_the_size_limit_is_parsed(tmp_path):
    """The limit is on the size, not an effect of the contents: a comment padded to exactly the
    limit loads as the article; one byte more is refused."""
    path = tmp_path / "padded.toml"
    header = "# padding\n"
    path.write_text(header + "#" * (MAX_CONFIG_BYTES - len(header) - 1) + "\n", encoding="utf-8")
    assert path.stat().st_size == MAX_CONFIG_BYTES
    assert mrsfd.load_config(path) == mrsfd.Config.article()
    with open(path, "ab") as file:
        file.write(b"\n")
    with pytest.raises(mrsfd.ConfigError, match="too large for a configuration"):
        mrsfd.load_config(path)


def test_text_beyond_the_size_limit_is_refused_before_parsing():
    text = "[speed]\n" + "x" * MAX_CONFIG_BYTES  # not TOML: parsing would say so instead
    with pytest.raises(mrsfd.ConfigError, match=r"^<string>: too large for a configuration"):
        mrsfd.loads_config(text)


@pytest.mark.parametrize(
    ("section", "table", "key"),
    [
        ("speed", 'kind = "table"\ntime_s = {knots}\nspeed_rad_s = [150.0, 250.0]', "time_s"),
        ("current", 'kind = "table"\ntime_s = [10.0, 11.0]\ncurrent_a = {knots}', "current_a"),
        (
            "current",
            'kind = "speed_table"\nspeed_rad_s = {knots}\ncurrent_a = [1.0, 0.0]',
            "speed_rad_s",
        ),
    ],
)
def test_a_table_beyond_the_knot_limit_names_its_key_and_the_limit(section, table, key):
    knots = "[" + ",".join("1" for _ in range(MAX_TABLE_KNOTS + 1)) + "]"  # 200 kB, short to parse
    text = f"[{section}]\n" + table.format(knots=knots) + "\n"
    with pytest.raises(mrsfd.ConfigError) as info:
        mrsfd.loads_config(text, source="big.toml")
    assert str(info.value) == (
        f"big.toml: invalid {section}.{key}: {MAX_TABLE_KNOTS + 1} knots "
        f"(allowed: at most {MAX_TABLE_KNOTS} knots)"
    )


@pytest.mark.parametrize(
    ("schedule", "fields", "field"),
    [
        (mrsfd.TabulatedSpeed, ("time_s", "speed_rad_s"), "speed.time_s"),
        (mrsfd.TabulatedCurrent, ("time_s", "current_a"), "current.time_s"),
        (mrsfd.PchipCurrent, ("time_s", "current_a"), "current.time_s"),
        (mrsfd.SpeedTableCurrent, ("speed_rad_s", "current_a"), "current.speed_rad_s"),
    ],
)
def test_the_api_refuses_a_table_beyond_the_knot_limit_and_takes_one_at_it(schedule, fields, field):
    x, y = fields
    n = MAX_TABLE_KNOTS
    grid = np.linspace(150.0, 250.0, n) if x == "speed_rad_s" else np.linspace(10.0, 11.0, n)
    values = np.linspace(150.0, 250.0, n) if y == "speed_rad_s" else np.linspace(1.0, 0.0, n)
    table = schedule(**{x: grid, y: values})  # exactly at the limit: accepted
    assert len(getattr(table, x)) == n
    longer = np.append(grid, grid[-1] + 1.0)
    with pytest.raises(mrsfd.InvalidInputError) as info:
        schedule(**{x: longer, y: np.append(values, values[-1])})
    assert str(info.value) == f"invalid {field}: {n + 1} knots (allowed: at most {n} knots)"


def test_a_study_file_beyond_the_size_limit_is_refused_before_parsing(tmp_path):
    """A sweep's study file (``mrsfd sweep STUDY.toml``) is read through the same limit as a
    configuration (it was read whole and parsed, however large)."""
    from mrsfd.sweep.study import load_study

    path = tmp_path / "study.toml"
    with open(path, "wb") as file:
        file.truncate(64 * 2**20)
    started = time.perf_counter()
    with pytest.raises(mrsfd.ConfigError, match=r"too large for a study \(allowed: at most"):
        load_study(path)
    assert time.perf_counter() - started < 1.0


@pytest.mark.parametrize("loader", ["shaft", "rotor model"])
def test_a_rotor_file_beyond_the_size_limit_is_refused_before_parsing(tmp_path, loader):
    from mrsfd.general import load_rotor_model
    from mrsfd.shaft import load_shaft_rotor

    path = tmp_path / "rotor.toml"
    with open(path, "wb") as file:
        file.truncate(64 * 2**20)
    load = load_shaft_rotor if loader == "shaft" else load_rotor_model
    started = time.perf_counter()
    with pytest.raises(mrsfd.ConfigError, match=r"too large for a rotor \(allowed: at most"):
        load(path)
    assert time.perf_counter() - started < 1.0
    with pytest.raises(mrsfd.ConfigError, match=r"cannot read rotor .*missing.toml"):
        load(tmp_path / "missing.toml")
