"""A study: a design on a base configuration, its definition and fingerprint, and the study
file that writes one down.

The definition (design, factors, base configuration as TOML, mrsfd version) is what a result
says about how it was made; its fingerprint (SHA-256 of the definition) decides whether an
existing output holds the same study. A study file is a configuration file with a
``[study]`` table::

    [study]
    design = "grid"                      # or "random", "lhs" (then samples, seed)
    [study.params]
    T = "10.3:11.1:41"                   # as on the command line: START:STOP:N, LO:HI, V1,V2
    dT = "0.1:1.0:46"
    psi = [0, 120, 240]                  # a list; a number is one value
    "rotor.unbalance_eccentricity_m" = 50e-6

    [rotor]                              # optional: the base configuration's sections
    disc_mass_kg = 250.0
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

from mrsfd.config import Config, _from_document, read_toml_text
from mrsfd.errors import ConfigError, InvalidInputError
from mrsfd.sweep.design import DESIGNS, Design

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = ["FORMAT", "Study", "StudyFile", "load_study"]

#: The version of the definition's layout (and of the Parquet dataset's).
FORMAT = 1

_STUDY_KEYS = ("design", "samples", "seed", "params")


@dataclass(frozen=True)
class Study:
    """A design to run; ``definition`` and ``fingerprint`` identify it."""

    design: Design

    @cached_property
    def definition(self) -> dict[str, Any]:
        from mrsfd import __version__

        return {
            "format": FORMAT,
            **self.design.to_dict(),
            "base_config_toml": self.design.base.to_toml(),
            "mrsfd_version": __version__,
        }

    @cached_property
    def fingerprint(self) -> str:
        text = json.dumps(self.definition, sort_keys=True, ensure_ascii=True)
        return hashlib.sha256(text.encode("ascii")).hexdigest()


@dataclass(frozen=True)
class StudyFile:
    """What a study file holds: the parameters (name -> spec, in the file's order), the design
    settings it gives (None where absent) and its base configuration, if it has one."""

    params: dict[str, Any]
    design: str | None
    samples: int | None
    seed: int | None
    config: Config | None


def load_study(path: str | os.PathLike[str]) -> StudyFile:
    """Read a study file; ConfigError naming the file and the key otherwise."""
    source = os.fspath(path)
    text = read_toml_text(path, "study")
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    table = document.pop("study", None)
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: a study file needs a [study] table (with [study.params])")
    for key in table:
        if key not in _STUDY_KEYS:
            raise ConfigError(
                f"{source}: unknown key study.{key} (allowed: {', '.join(_STUDY_KEYS)})"
            )
    params = table.get("params")
    if not isinstance(params, dict) or not params:
        raise ConfigError(f"{source}: [study.params] must name at least one parameter")
    design = table.get("design")
    if design is not None and design not in DESIGNS:
        raise ConfigError(
            f"{source}: invalid study.design: {design!r} (allowed: {', '.join(DESIGNS)})"
        )
    for key in ("samples", "seed"):
        value = table.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise ConfigError(f"{source}: invalid study.{key}: {value!r} (allowed: an integer)")
    try:
        config = _from_document(document, source) if document else None
    except ConfigError:
        raise
    except InvalidInputError as exc:  # the core's message names section.key
        raise ConfigError(f"{source}: {exc}") from None
    return StudyFile(
        params=_flatten(params),
        design=design,
        samples=table.get("samples"),
        seed=table.get("seed"),
        config=config,
    )


def _flatten(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``rotor.x = ...`` inside [study.params] is a nested table in TOML: back to one name."""
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out
