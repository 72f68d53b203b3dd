"""A rotor of many degrees of freedom on squeeze film dampers at chosen nodes
(docs/theory/multi-dof.md §16–§17): the structure (a ``ShaftRotor``: shaft elements, discs,
other bearings, unbalances, or matrices from ROSS) and, at each damper node, an MR (or
Newtonian) squeeze film damper in parallel with its cage spring.

The model is checked by the core when built; the linear verbs (Campbell diagram, critical
speeds, unbalance response) take the dampers "free" (cage springs, no film) or "locked" (the
journals held), the run-up is ``mrsfd.simulate`` (``mrsfd.general.simulate_rotor``).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mrsfd import _core
from mrsfd.errors import ConfigError, InvalidInputError, _as_float, _as_int, _invalid, _of_type
from mrsfd.model import Damper, Model, MrFluid
from mrsfd.schedules import CurrentSchedule, current_from_dict
from mrsfd.shaft import (
    Campbell,
    CriticalSpeed,
    FreeShaftRotor,
    ShaftRotor,
    Unbalance,
    UnbalanceResponse,
    _check_ross_layout,
    _from_document,
    _ross_matrices,
    _toml_names,
    fields_equal,
)

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "DamperStation",
    "RotorModel",
    "load_rotor_model",
    "loads_rotor_model",
]

#: The article's cage spring of one damper (docs/theory/rotor.md §2).
_ARTICLE_CAGE_N_PER_M = Model.article().rotor.cage_spring_stiffness_n_per_m

#: "locked": each journal held by a spring this many times the largest stiffness entry, a pin
#: to about 1e-6 of the frequencies, with the node layout (y, z, θ_y, θ_z) kept for the modal
#: solver's whirl classification.
_LOCK_FACTOR = 1e6

_DAMPERS_STATES = ("free", "locked")


@dataclass(frozen=True)
class DamperStation:
    """A squeeze film damper at a node, in parallel with its cage spring (both between the
    journal, the node, and the housing); ``current`` None: the run's shared schedule."""

    node: int
    damper: Damper = dataclasses.field(default_factory=Damper)
    fluid: MrFluid = dataclasses.field(default_factory=MrFluid)
    cage_spring_stiffness_n_per_m: float = _ARTICLE_CAGE_N_PER_M
    current: CurrentSchedule | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "node", _as_int("damper_station.node", self.node))
        _of_type("damper_station.damper", self.damper, Damper)
        _of_type("damper_station.fluid", self.fluid, MrFluid)
        k = _as_float(
            "damper_station.cage_spring_stiffness_n_per_m", self.cage_spring_stiffness_n_per_m
        )
        object.__setattr__(self, "cage_spring_stiffness_n_per_m", k)
        if self.current is not None:
            _of_type("damper_station.current", self.current, CurrentSchedule)

    def to_dict(self) -> dict[str, Any]:
        return {
            "node": self.node,
            "cage_spring_stiffness_n_per_m": self.cage_spring_stiffness_n_per_m,
            "damper": self.damper.to_dict(),
            "fluid": self.fluid.to_dict(),
            "current": None if self.current is None else self.current.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], path: str = "dampers[0]") -> DamperStation:
        """From the dict of ``to_dict``; missing damper and fluid keys take the article's."""
        allowed = tuple(f.name for f in dataclasses.fields(cls))
        for key in data:
            if key not in allowed:
                raise InvalidInputError(f"unknown key {path}.{key} (allowed: {', '.join(allowed)})")
        if "node" not in data:
            raise InvalidInputError(f"invalid {path}.node: missing (required)")
        d = dict(data)
        parts: dict[str, Any] = {}
        for key, kind in (("damper", Damper), ("fluid", MrFluid)):
            if key in d:
                table = d.pop(key)
                if not isinstance(table, Mapping):
                    raise _invalid(f"{path}.{key}", table, f"a table [{path}.{key}]")
                try:
                    parts[key] = kind.from_dict(table)
                except InvalidInputError as exc:
                    raise InvalidInputError(_renamed(str(exc), key, path)) from None
        current = d.pop("current", None)
        if current is not None:
            try:
                parts["current"] = current_from_dict(current)
            except InvalidInputError as exc:
                raise InvalidInputError(_renamed(str(exc), "current", path)) from None
        try:
            return cls(**d, **parts)
        except InvalidInputError as exc:
            raise InvalidInputError(
                _renamed(str(exc), "damper_station", path, keep=False)
            ) from None


def _renamed(message: str, part: str, path: str, keep: bool = True) -> str:
    """ "invalid damper.x" → "invalid dampers[1].damper.x" (keep) or "dampers[1].x"."""
    to = f"{path}.{part}" if keep else path
    return re.sub(rf"^(invalid|unknown key|missing) {re.escape(part)}\b", rf"\1 {to}", message)


def _stations(values: Any) -> tuple[DamperStation, ...]:
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        raise _invalid("dampers", values, "a sequence of mrsfd.general.DamperStation")
    return tuple(_of_type(f"dampers[{i}]", v, DamperStation) for i, v in enumerate(values))


@dataclass(frozen=True, eq=False)
class RotorModel:
    """A ``ShaftRotor`` on squeeze film dampers at chosen nodes (multi-dof.md §17).

    The shaft's own bearings stay (a damper node normally has none: build the shaft as a
    ``FreeShaftRotor``, which its bearings need not hold); each damper adds its cage spring and
    its film. ``outputs`` are the nodes whose response is read (default: the disc nodes, else
    the unbalance nodes); ``modes`` the fixed-interface modes Craig–Bampton keeps besides the
    damper, unbalance and output translations (§15; None: the full model). The default 10
    cost up to 0.7 % of R near a resonance against the full model on ROSS's rotor_example on
    two MR dampers (issue 18): raise ``modes`` where that matters.
    """

    shaft: ShaftRotor
    dampers: Sequence[DamperStation]
    outputs: Sequence[int] | None = None
    modes: int | None = 10
    gravity_m_per_s2: float = 9.81
    #: β of the shaft's structural damping β K (stiffness-proportional: a damping ratio β ω / 2
    #: at each natural frequency ω), s; 0: none (multi-dof.md §17).
    stiffness_proportional_damping_s: float = 0.0

    def __post_init__(self) -> None:
        _of_type("shaft", self.shaft, ShaftRotor)
        object.__setattr__(self, "dampers", _stations(self.dampers))
        outputs = self.outputs
        if outputs is None:
            outputs = [d.node for d in self.shaft.discs] or sorted(
                {u.node for u in self.shaft.unbalances}
            )
            if not outputs:
                raise _invalid(
                    "outputs", None, "the nodes to read (the shaft has no disc or unbalance)"
                )
        if isinstance(outputs, (str, bytes)) or not isinstance(outputs, Iterable):
            raise _invalid("outputs", outputs, "a sequence of node numbers")
        outputs = tuple(_as_int(f"outputs[{i}]", n) for i, n in enumerate(outputs))
        object.__setattr__(self, "outputs", outputs)
        if self.modes is not None:
            object.__setattr__(self, "modes", _as_int("modes", self.modes))
        for name in ("gravity_m_per_s2", "stiffness_proportional_damping_s"):
            object.__setattr__(self, name, _as_float(name, getattr(self, name)))
        _core.general_validate(self.to_dict())

    def __eq__(self, other: object) -> bool:
        return fields_equal(self, other, RotorModel)

    __hash__ = None  # type: ignore[assignment]

    def replace(self, **changes: Any) -> RotorModel:
        return dataclasses.replace(self, **changes)

    # --- dicts, TOML, ROSS --------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The rotor dict of the core (``_core.general_*``)."""
        return {
            "structure": self.shaft.to_dict(),
            "dampers": [d.to_dict() for d in self.dampers],
            "outputs": list(self.outputs),  # type: ignore[arg-type]
            "gravity_m_per_s2": self.gravity_m_per_s2,
            "stiffness_proportional_damping_s": self.stiffness_proportional_damping_s,
            "modes": self.modes,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RotorModel:
        allowed = (
            "structure",
            "dampers",
            "outputs",
            "gravity_m_per_s2",
            "stiffness_proportional_damping_s",
            "modes",
        )
        for key in data:
            if key not in allowed:
                raise InvalidInputError(f"unknown key {key} (allowed: {', '.join(allowed)})")
        tables = data.get("dampers", [])
        if not isinstance(tables, Sequence) or not all(isinstance(t, Mapping) for t in tables):
            raise _invalid("dampers", tables, "a list of damper tables")
        return cls(
            shaft=FreeShaftRotor.from_dict(data.get("structure", {})),
            dampers=[DamperStation.from_dict(t, f"dampers[{i}]") for i, t in enumerate(tables)],
            outputs=data.get("outputs"),
            modes=data.get("modes", 10),
            gravity_m_per_s2=data.get("gravity_m_per_s2", 9.81),
            stiffness_proportional_damping_s=data.get("stiffness_proportional_damping_s", 0.0),
        )

    def to_toml(self) -> str:
        """The ShaftRotor's TOML with the top-level ``outputs``, ``modes`` (``"full"`` for
        None), ``gravity_m_per_s2`` and one ``[[dampers]]`` table per station; read back by
        ``loads_rotor_model`` to an equal model (not for matrices)."""
        head = [
            f"outputs = {_toml_value(list(self.outputs))}",  # type: ignore[arg-type]
            f"modes = {_toml_value('full' if self.modes is None else self.modes)}",
            f"gravity_m_per_s2 = {_toml_value(self.gravity_m_per_s2)}",
            "stiffness_proportional_damping_s = "
            f"{_toml_value(self.stiffness_proportional_damping_s)}",
            "",
        ]
        lines = [*head, self.shaft.to_toml(), ""]
        for d in self.dampers:
            lines += [
                "[[dampers]]",
                f"node = {d.node}",
                f"cage_spring_stiffness_n_per_m = {_toml_value(d.cage_spring_stiffness_n_per_m)}",
                "[dampers.damper]",
                *(f"{k} = {_toml_value(v)}" for k, v in d.damper.to_dict().items()),
                "[dampers.fluid]",
                *(f"{k} = {_toml_value(v)}" for k, v in d.fluid.to_dict().items()),
            ]
            if d.current is not None:
                lines += [
                    "[dampers.current]",
                    *(f"{k} = {_toml_value(v)}" for k, v in d.current.to_dict().items()),
                ]
            lines.append("")
        return "\n".join(lines)

    def save(self, path: str | os.PathLike[str]) -> None:
        Path(path).write_text(self.to_toml(), encoding="utf-8")

    @classmethod
    def from_ross(
        cls,
        rotor: Any,
        dampers: Mapping[int, Damper | DamperStation],
        *,
        unbalances: Sequence[Unbalance] = (),
        outputs: Sequence[int] | None = None,
        modes: int | None = 10,
        gravity_m_per_s2: float = 9.81,
        speed_rad_s: float = 0.0,
        stiffness_proportional_damping_s: float = 0.0,
    ) -> RotorModel:
        """A ROSS ``Rotor`` on squeeze film dampers: its bearing elements at the damper nodes
        are removed (the dampers replace them), the rest taken through its assembled matrices
        and node numbering (multi-dof.md §14). ``dampers`` maps a node to a Damper (with the
        article's fluid and cage spring) or a whole DamperStation (its node must match).
        ``stiffness_proportional_damping_s`` is β of the structural damping β K (see the
        class); ROSS's speed-dependent bearings are taken at ``speed_rad_s``."""
        import ross  # the optional extra: pip install .[ross]

        if not isinstance(dampers, Mapping) or not dampers:
            raise _invalid("dampers", dampers, "a non-empty {node: Damper or DamperStation}")
        stations = []
        for node, d in dampers.items():
            n = _as_int("dampers.node", node)
            if isinstance(d, Damper):
                d = DamperStation(n, damper=d)
            _of_type(f"dampers[{n}]", d, DamperStation)
            if d.node != n:
                raise _invalid(f"dampers[{n}].node", d.node, f"{n}, its key")
            stations.append(d)
        # Before ROSS rebuilds it: a CoAxialRotor or MultiRotor ended in ROSS's bare
        # "ValueError: 18 is not in list" there.
        _check_ross_layout(rotor)
        nodes = {d.node for d in stations}
        kept = [b for b in rotor.bearing_elements if int(b.n) not in nodes]
        rebuilt = ross.Rotor(
            rotor.shaft_elements,
            disk_elements=rotor.disk_elements,
            bearing_elements=kept,
            point_mass_elements=getattr(rotor, "point_mass_elements", None) or None,
        )
        m, k, c, g = _ross_matrices(rebuilt, _as_float("speed_rad_s", speed_rad_s))
        shaft = FreeShaftRotor.from_matrices(m, k, c, g, unbalances=unbalances)
        if outputs is None:
            outputs = [int(d.n) for d in rotor.disk_elements] or None
        return cls(
            shaft,
            stations,
            outputs=outputs,
            modes=modes,
            gravity_m_per_s2=gravity_m_per_s2,
            stiffness_proportional_damping_s=stiffness_proportional_damping_s,
        )

    # --- assembly -----------------------------------------------------------------------------

    @functools.cached_property
    def _assembly(self) -> dict[str, Any]:
        return _core.general_assemble(self.to_dict())

    @property
    def node_count(self) -> int:
        return int(self._assembly["node_count"])

    @property
    def transform(self) -> np.ndarray:
        """T of q = T p: the full coordinates (4 per node) from the reduced ones (§15)."""
        return self._assembly["transform"]

    @property
    def reduced_matrices(self) -> dict[str, np.ndarray]:
        """M, K, C, G of the coordinates p the run-up integrates."""
        return {name: self._assembly[name] for name in ("m", "k", "c", "g")}

    @property
    def interior_frequencies_rad_s(self) -> np.ndarray:
        """The fixed-interface frequencies of the modes kept (empty for the full model)."""
        return self._assembly["interior_frequencies_rad_s"]

    @property
    def damper_coordinates(self) -> tuple[tuple[int, int], ...]:
        """(y, z) indices in p of each damper's journal."""
        return tuple(tuple(s) for s in self._assembly["dampers"])  # type: ignore[misc]

    def linear_rotor(self, dampers: str = "free") -> ShaftRotor:
        """The structure as a linear ShaftRotor: the dampers "free" (cage springs, no film)
        or "locked" (the journals held)."""
        if dampers not in _DAMPERS_STATES:
            raise _invalid("dampers", dampers, '"free" or "locked"')
        free = self._assembly["free"]
        k = np.array(free["k"])
        if dampers == "locked":
            pin = _LOCK_FACTOR * np.abs(k).max()
            for d in self.dampers:
                k[4 * d.node, 4 * d.node] += pin
                k[4 * d.node + 1, 4 * d.node + 1] += pin
        return ShaftRotor.from_matrices(
            free["m"], k, free["c"], free["g"], unbalances=self.shaft.unbalances
        )

    # --- linear verbs -------------------------------------------------------------------------

    def natural_frequencies(self, dampers: str = "free") -> np.ndarray:
        """Undamped natural frequencies at standstill, ascending, rad/s (§9)."""
        return self.linear_rotor(dampers).natural_frequencies()

    def campbell(self, speeds_rad_s: Any, count: int = 12, dampers: str = "free") -> Campbell:
        """The lowest ``count`` damped modes at each speed (§10–§11)."""
        return self.linear_rotor(dampers).campbell(speeds_rad_s, count)

    def critical_speeds(
        self, speeds_rad_s: Any | None = None, count: int = 6, dampers: str = "free"
    ) -> tuple[CriticalSpeed, ...]:
        """Where the lowest ``count`` forward frequencies cross the speed (§11)."""
        return self.linear_rotor(dampers).critical_speeds(speeds_rad_s, count)

    def unbalance_response(self, speeds_rad_s: Any, dampers: str = "free") -> UnbalanceResponse:
        """The steady linear response to the unbalances at each speed (§13)."""
        return self.linear_rotor(dampers).unbalance_response(speeds_rad_s)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise _invalid("value", value, "a finite number (TOML)")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise _invalid("value", value, "a number, string or list (TOML)")


# --- TOML ----------------------------------------------------------------------------------

_OWN_TOP = ("dampers", "outputs", "modes", "gravity_m_per_s2", "stiffness_proportional_damping_s")
_SHAFT_TOP = ("shaft", "discs", "bearings", "unbalances")


def load_rotor_model(path: str | os.PathLike[str]) -> RotorModel:
    """Read a rotor on dampers from a TOML file (see ``RotorModel.to_toml``)."""
    from mrsfd.config import read_toml_text  # (here: config needs nothing of this module)

    text = read_toml_text(path, "rotor")  # the configuration's size limit, before parsing
    return loads_rotor_model(text, source=os.fspath(path))


def loads_rotor_model(text: str, *, source: str = "<string>") -> RotorModel:
    """A rotor on dampers from TOML text: the shaft's tables (``[shaft.material]``,
    ``[[shaft.elements]]``, ``[[discs]]``, ``[[bearings]]``, ``[[unbalances]]``), one
    ``[[dampers]]`` table per station (``node``, ``cage_spring_stiffness_n_per_m``,
    ``[dampers.damper]``, ``[dampers.fluid]``, optional ``[dampers.current]``) and the
    top-level ``outputs``, ``modes`` (an integer or ``"full"``), ``gravity_m_per_s2``. A bad
    key or value raises ConfigError naming it."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    try:
        return _from_toml(doc)
    except InvalidInputError as exc:
        raise ConfigError(f"{source}: {_toml_names(str(exc))}") from None


def _from_toml(doc: Mapping[str, Any]) -> RotorModel:
    allowed = (*_OWN_TOP, *_SHAFT_TOP)
    for key in doc:
        if key not in allowed:
            raise InvalidInputError(f"unknown key {key} (allowed: {', '.join(allowed)})")
    own = {key: doc[key] for key in _OWN_TOP if key in doc}
    shaft = _from_document({k: v for k, v in doc.items() if k in _SHAFT_TOP}, FreeShaftRotor)
    tables = own.get("dampers", [])
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise _invalid("dampers", tables, "an array of tables [[dampers]]")
    modes = own.get("modes", 10)
    if modes == "full":
        modes = None
    elif isinstance(modes, str):
        raise _invalid("modes", modes, 'an integer ≥ 0 or "full"')
    return RotorModel(
        shaft=shaft,
        dampers=[DamperStation.from_dict(t, f"dampers[{i}]") for i, t in enumerate(tables)],
        outputs=own.get("outputs"),
        modes=modes,
        gravity_m_per_s2=own.get("gravity_m_per_s2", 9.81),
        stiffness_proportional_damping_s=own.get("stiffness_proportional_damping_s", 0.0),
    )
