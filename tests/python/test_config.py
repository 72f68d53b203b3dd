"""TOML configuration: the shipped article.toml, round trips, and errors naming section.key."""

from __future__ import annotations

import re
from pathlib import Path

import mrsfd
import pytest
from mrsfd import _core
from mrsfd.config import ARTICLE_PATH, Config, article_toml, load_config, loads_config

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]


def test_article_toml_is_the_article():
    """article.toml (docs/theory/rotor.md §2, docs/theory/schedules.md §1) holds exactly the
    core's default model and the article's run."""
    config = load_config(ARTICLE_PATH)
    assert config == Config.article()
    assert config.model.to_dict() == _core.default_model()
    assert config.speed == mrsfd.CosineRamp.article_run_up()
    assert config.current == mrsfd.ConstantCurrent(1.0)
    assert config.options.unbalance_phase_deg == 240.0
    assert config.options.t_end_s == 13.0
    assert config.options.initial is mrsfd.Initial.PERIODIC


def test_article_toml_is_commented_with_symbols_and_docs_references():
    text = article_toml()
    for needle in ("eta_C", "k_D", "omega_1", "t_0", "psi"):
        assert needle in text
    # The comments cite the documentation pages (what `mrsfd config show` prints), which exist.
    pages = set(re.findall(r"docs/[\w/-]+\.md", text))
    for page in ("rotor", "film", "schedules", "integration"):
        assert f"docs/theory/{page}.md" in pages
    root = Path(__file__).resolve().parents[2]
    for page in pages:
        assert (root / page).is_file(), page


def test_round_trip_of_a_custom_configuration(tmp_path):
    config = Config(
        model=mrsfd.Model().replace(disc_mass_kg=321.5, film_model=mrsfd.FilmModel.NEWTONIAN),
        speed=mrsfd.TabulatedSpeed([0.0, 1.0, 2.0], [150.0, 200.0, 250.0]),
        current=mrsfd.LinearCurrentRamp.drop(10.5, 0.6),
        options=mrsfd.SimulationOptions(
            unbalance_phase_deg=60.0,
            t_end_s=12.0,
            initial="rest",  # type: ignore[arg-type]
            window_s=(10.2, 12.0),
            rtol=1e-9,
            method="bdf",  # type: ignore[arg-type]
            arc_points=32,
            record=False,
        ),
    )
    path = tmp_path / "custom.toml"
    config.save(path)
    assert load_config(path) == config
    # Our hand-written TOML is TOML.
    assert tomllib.loads(path.read_text())["rotor"]["disc_mass_kg"] == 321.5


def test_missing_keys_and_sections_take_the_article_values():
    config = loads_config("[rotor]\ndisc_mass_kg = 300\n")
    assert config == Config.article().replace(model=mrsfd.Model().replace(disc_mass_kg=300.0))
    assert loads_config("") == Config.article()


def _error(text: str) -> str:
    with pytest.raises(mrsfd.ConfigError) as info:
        loads_config(text, source="my.toml")
    message = str(info.value)
    assert message.startswith("my.toml: ")
    assert "\n" not in message
    return message


def test_unknown_key_names_the_key_and_lists_the_allowed():
    message = _error("[rotor]\ndisc_mas_kg = 250.0\n")
    assert "rotor.disc_mas_kg" in message and "disc_mass_kg" in message


def test_unknown_section():
    assert "[rotors]" in _error("[rotors]\ndisc_mass_kg = 250.0\n")
    assert "stray" in _error("stray = 1\n")


def test_negative_mass_names_the_field_and_range():
    message = _error("[rotor]\ndisc_mass_kg = -250.0\n")
    assert "rotor.disc_mass_kg" in message and "-250" in message and "0.001 to 1e7 kg" in message


def test_core_viscosity_not_above_viscosity():
    message = _error("[fluid]\nviscosity_pa_s = 0.1\ncore_viscosity_pa_s = 0.1\n")
    assert "fluid.core_viscosity_pa_s" in message and "fluid.viscosity_pa_s" in message


def test_wrong_type_names_the_field_and_the_range():
    message = _error('[rotor]\ndisc_mass_kg = "250"\n')
    assert "rotor.disc_mass_kg" in message and "string" in message and "0.001 to 1e7 kg" in message
    assert "damper.film_model" in _error("[damper]\nfilm_model = 1\n")
    assert "damper.film_model" in _error('[damper]\nfilm_model = "honey"\n')
    assert "rotor.gravity_m_per_s2" in _error("[rotor]\ngravity_m_per_s2 = true\n")
    assert "rotor" in _error("rotor = 1\n")


def test_schedule_errors():
    assert "speed.kind" in _error('[speed]\nkind = "sine"\n')
    message = _error('[speed]\nkind = "table"\ntime_s = [0.0, 2.0, 1.0]\nspeed_rad_s = [1, 2, 3]\n')
    assert "speed.time_s[2]" in message
    assert "current.duration_s" in _error(
        '[current]\nkind = "linear_ramp"\nfrom_a = 1.0\nto_a = 0.0\nstart_s = 10.5\n'
        "duration_s = -1.0\n"
    )
    assert "current.current" in _error('[current]\nkind = "constant"\ncurrent = 1.0\n')
    assert "current.current_a" in _error('[current]\nkind = "constant"\ncurrent_a = "1 A"\n')
    assert "speed.time_s[1]" in _error(
        '[speed]\nkind = "table"\ntime_s = [0.0, "x"]\nspeed_rad_s = [1, 2]\n'
    )


def test_simulation_option_errors():
    assert "simulation.arc_points" in _error("[simulation]\narc_points = 24.5\n")
    assert "simulation.method" in _error('[simulation]\nmethod = "euler"\n')
    assert "simulation.initial" in _error('[simulation]\ninitial = "warm"\n')
    assert "simulation.rtol" in _error("[simulation]\nrtol = -1e-6\n")
    assert "simulation.t_end_s" in _error('[simulation]\nt_end_s = "13"\n')
    assert "simulation.window_s" in _error("[simulation]\nwindow_s = [1.0]\n")
    assert "simulation.record" in _error("[simulation]\nrecord = 1\n")
    assert "simulation.t_end" in _error("[simulation]\nt_end = 13.0\n")


def test_syntax_errors_and_missing_files(tmp_path):
    assert "not valid TOML" in _error("[rotor\n")
    with pytest.raises(mrsfd.ConfigError, match="cannot read"):
        load_config(tmp_path / "absent.toml")


def test_config_error_is_a_value_error_and_an_mrsfd_error():
    assert issubclass(mrsfd.ConfigError, ValueError)
    assert issubclass(mrsfd.ConfigError, mrsfd.MrsfdError)
    assert issubclass(mrsfd.ConfigError, mrsfd.InvalidInputError)


def test_config_simulate_applies_overrides(short_options, short_result):
    result = Config.article().simulate(**short_options)
    assert result.max_radial_displacement_m == pytest.approx(short_result.max_radial_displacement_m)
    assert result.options.t_end_s == short_options["t_end_s"]
