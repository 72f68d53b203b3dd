"""TOML configuration: a model, a speed and a current schedule, and the options of a run.

Sections ``[rotor]``, ``[damper]``, ``[fluid]`` use the field names of the model (SI units in
the names), ``[speed]`` and ``[current]`` the schedule dicts (``kind = ...``), ``[simulation]``
the options of ``simulate``. A missing key or section takes the article's value
(``mrsfd/data/article.toml``, printed by ``mrsfd config show``); an unknown key, a wrong type or
an invalid value raises ConfigError naming the file, the ``section.key`` and what is allowed.

    >>> import mrsfd
    >>> config = mrsfd.load_config(mrsfd.config.ARTICLE_PATH)
    >>> config == mrsfd.Config.article()
    True
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from mrsfd import _core
from mrsfd.errors import ConfigError, InvalidInputError
from mrsfd.model import _ARTICLE, Model
from mrsfd.results import SimulationResult
from mrsfd.schedules import (
    MAX_TABLE_KNOTS,
    ConstantCurrent,
    CosineRamp,
    CurrentSchedule,
    SpeedSchedule,
    check_knots,
    current_from_dict,
    speed_from_dict,
)
from mrsfd.simulation import SimulationOptions, run

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = ["ARTICLE_PATH", "Config", "article_toml", "load_config", "loads_config"]

#: The article's configuration, shipped with the package.
ARTICLE_PATH = Path(str(resources.files("mrsfd") / "data" / "article.toml"))

_MODEL_SECTIONS = ("rotor", "damper", "fluid")
_SECTIONS = (*_MODEL_SECTIONS, "speed", "current", "simulation")


@dataclass(frozen=True)
class Config:
    """What a configuration file describes: everything ``simulate`` needs."""

    model: Model = dataclasses.field(default_factory=Model)
    speed: SpeedSchedule = dataclasses.field(default_factory=CosineRamp.article_run_up)
    current: CurrentSchedule = dataclasses.field(default_factory=lambda: ConstantCurrent(1.0))
    options: SimulationOptions = dataclasses.field(default_factory=SimulationOptions)

    @classmethod
    def article(cls) -> Config:
        """The article's rotor, run-up and constant 1 A (the defaults of every field)."""
        return cls()

    def replace(self, **changes: Any) -> Config:
        """A copy with some of model, speed, current, options changed."""
        return dataclasses.replace(self, **changes)

    def simulate(self, **overrides: Any) -> SimulationResult:
        """Run this configuration; keyword arguments override options (``t_end_s=11.5``, ...)."""
        options = dataclasses.replace(self.options, **overrides) if overrides else self.options
        return run(self.model, self.speed, self.current, options)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The sections as nested dicts (the TOML document)."""
        return {
            **self.model.to_dict(),
            "speed": self.speed.to_dict(),
            "current": self.current.to_dict(),
            "simulation": self.options.to_dict(),
        }

    def to_toml(self) -> str:
        """The configuration as TOML text that ``loads_config`` reads back to an equal Config."""
        lines: list[str] = []
        for section, table in self.to_dict().items():
            if lines:
                lines.append("")
            lines.append(f"[{section}]")
            lines.extend(f"{key} = {_toml_value(value)}" for key, value in table.items())
        return "\n".join(lines) + "\n"

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write ``to_toml()`` to ``path``."""
        Path(path).write_text(self.to_toml(), encoding="utf-8")


def article_toml() -> str:
    """The text of ``mrsfd/data/article.toml`` (what ``mrsfd config show`` prints)."""
    return ARTICLE_PATH.read_text(encoding="utf-8")


#: The largest configuration read, in bytes of text. Two tables of MAX_TABLE_KNOTS knots
#: written with every digit (``repr``) take about 8 MB; the article's file takes 5 kB. The
#: size is checked before parsing: TOML parsing costs ~0.45 s a MB here (a 64 MB file took
#: 90 s), so the limit keeps it under ten seconds.
MAX_CONFIG_BYTES = 16 * 2**20


def _too_large(source: str, what: str = "configuration") -> ConfigError:
    return ConfigError(
        f"{source}: too large for a {what} (allowed: at most {MAX_CONFIG_BYTES} bytes "
        f"= {MAX_CONFIG_BYTES >> 20} MiB, and tables of at most {MAX_TABLE_KNOTS} knots)"
    )


def load_config(path: str | os.PathLike[str]) -> Config:
    """Read and validate a TOML configuration file."""
    return loads_config(read_toml_text(path, "configuration"), source=os.fspath(path))


def read_toml_text(path: str | os.PathLike[str], what: str) -> str:
    """The text of a TOML file of ours (a configuration, a study, a rotor), at most
    ``MAX_CONFIG_BYTES`` long: a ConfigError naming the file otherwise, before it is parsed."""
    try:
        with open(path, "rb") as file:  # one byte past the limit tells, whatever the file is
            data = file.read(MAX_CONFIG_BYTES + 1)
        if len(data) > MAX_CONFIG_BYTES:
            raise _too_large(os.fspath(path), what)
        return data.decode("utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {os.fspath(path)}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{os.fspath(path)}: not UTF-8 text ({exc.reason})") from None


def loads_config(text: str, *, source: str = "<string>") -> Config:
    """Validate TOML text as a configuration; ``source`` names it in error messages."""
    if len(text) > MAX_CONFIG_BYTES // 4 and len(text.encode("utf-8")) > MAX_CONFIG_BYTES:
        raise _too_large(source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    try:
        return _from_document(document, source)
    except ConfigError:
        raise
    except InvalidInputError as exc:  # the core's (or a schedule's) message names section.key
        raise ConfigError(f"{source}: {exc}") from None


def _from_document(document: Mapping[str, Any], source: str) -> Config:
    for name, table in document.items():
        if name not in _SECTIONS:
            what = f"section [{name}]" if isinstance(table, dict) else f"key {name}"
            raise ConfigError(
                f"{source}: unknown {what} (allowed sections: {', '.join(_SECTIONS)})"
            )
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: {name} must be a section [{name}], not a value")

    model_data: dict[str, dict[str, Any]] = {}
    for section in _MODEL_SECTIONS:
        table = document.get(section, {})
        for key, value in table.items():
            _check_model_key(source, section, key, value)
        model_data[section] = table
    model = Model.from_dict(model_data)

    config = Config(model=model)
    if "speed" in document:
        config = config.replace(speed=speed_from_dict(_check_schedule(source, "speed", document)))
    if "current" in document:
        current = current_from_dict(_check_schedule(source, "current", document))
        config = config.replace(current=current)
    if "simulation" in document:
        try:
            options = SimulationOptions.from_dict(document["simulation"])
        except InvalidInputError as exc:
            raise ConfigError(f"{source}: {_in_simulation_section(str(exc))}") from None
        config = config.replace(options=options)
    return config


def _in_simulation_section(message: str) -> str:
    """The core names an option options.x; the file has simulation.x."""
    match = re.match(r"invalid ([\w.\[\]]+): (.*)", message)
    if not match:
        return message
    field = match.group(1).split(".")[-1]
    return f"invalid simulation.{field}: {match.group(2)}"


def _check_model_key(source: str, section: str, key: str, value: Any) -> None:
    """Unknown key or wrong type in a model section; the value's range is the core's to check."""
    article = _ARTICLE[section]
    if key not in article:
        raise ConfigError(f"{source}: unknown key {section}.{key} (allowed: {', '.join(article)})")
    if isinstance(article[key], str):
        if not isinstance(value, str):
            raise ConfigError(
                f"{source}: invalid {section}.{key}: {_show(value)} is a {_toml_type(value)} "
                f"(allowed: a string, see the comments of `mrsfd config show`)"
            )
    elif isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(
            f"{source}: invalid {section}.{key}: {_show(value)} is a {_toml_type(value)} "
            f"(allowed: {_allowed_range(section, key)})"
        )


def _allowed_range(section: str, key: str) -> str:
    """What the core allows for a model field, in its words: ask it about a NaN."""
    probe = {name: dict(table) for name, table in _ARTICLE.items()}
    probe[section][key] = math.nan
    try:
        _core.validate_model(probe)
    except InvalidInputError as exc:
        message = str(exc)
        if "(allowed: " in message and message.endswith(")"):
            return message[message.index("(allowed: ") + len("(allowed: ") : -1]
    return "a number"


def _check_schedule(source: str, section: str, document: Mapping[str, Any]) -> dict[str, Any]:
    """Types of a [speed] or [current] table: kind (and a feedback law's measured quantity) a
    string, numbers, arrays of numbers."""
    table = dict(document[section])
    for key, value in table.items():
        if key == "measured" and section == "current":
            if not isinstance(value, str):
                raise ConfigError(
                    f"{source}: invalid current.measured: {_show(value)} is a "
                    f'{_toml_type(value)} (allowed: "disc" or "journal")'
                )
        elif key == "kind":
            if not isinstance(value, str):
                raise ConfigError(
                    f"{source}: invalid {section}.kind: {_show(value)} is a {_toml_type(value)} "
                    '(allowed: a string such as "constant")'
                )
        elif isinstance(value, list):
            try:
                check_knots(f"{section}.{key}", len(value))
            except InvalidInputError as exc:
                raise ConfigError(f"{source}: {exc}") from None
            for i, item in enumerate(value):
                if isinstance(item, bool) or not isinstance(item, (int, float)):
                    raise ConfigError(
                        f"{source}: invalid {section}.{key}[{i}]: {_show(item)} is a "
                        f"{_toml_type(item)} (allowed: a number)"
                    )
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(
                f"{source}: invalid {section}.{key}: {_show(value)} is a {_toml_type(value)} "
                "(allowed: a number, or an array of numbers for a table)"
            )
    return table


def _toml_type(value: Any) -> str:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "array"
    if isinstance(value, dict):
        return "table"
    return "date/time"


def _show(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _toml_value(value: Any) -> str:
    """One TOML value (the few kinds a configuration holds)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):  # validated models and schedules have none
            raise ValueError(f"cannot write {value!r} to a configuration")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to a configuration")
