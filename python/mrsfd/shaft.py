"""A rotor of many degrees of freedom: Timoshenko shaft elements, rigid discs, linear bearings
and unbalances (docs/theory/multi-dof.md), or matrices assembled elsewhere (a ROSS rotor).

The items are frozen dataclasses with SI units in their field names, which are also the keys of
the TOML file and of the dicts the core reads; the core validates them (one source of truth)::

    >>> import mrsfd.shaft as sh
    >>> rotor = sh.ShaftRotor(
    ...     elements=[sh.ShaftElement(0.25, 0.05) for _ in range(6)],
    ...     discs=[sh.Disc(2, 32.6, 0.33, 0.18), sh.Disc(4, 32.6, 0.33, 0.18)],
    ...     bearings=[sh.Bearing(0, 1e6, 8e5), sh.Bearing(6, 1e6, 8e5)],
    ... )
    >>> [round(float(w), 1) for w in rotor.natural_frequencies()[:2]]
    [91.8, 96.3]

The name is ``shaft`` and the class ``ShaftRotor`` because ``mrsfd.Rotor`` is the Jeffcott
rotor of the article (``mrsfd.model``).
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mrsfd import _core
from mrsfd.errors import (
    ConfigError,
    InvalidInputError,
    MrsfdWarning,
    _as_float,
    _as_int,
    _invalid,
    _of_type,
)

try:  # Python ≥ 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "Bearing",
    "Campbell",
    "CriticalSpeed",
    "Disc",
    "FreeShaftRotor",
    "Material",
    "ShaftElement",
    "ShaftMatrices",
    "ShaftRotor",
    "Unbalance",
    "UnbalanceResponse",
    "load_shaft_rotor",
    "loads_shaft_rotor",
]

#: ROSS's ``steel``, so that a rotor described in both tools is the same rotor.
_STEEL = {"density_kg_per_m3": 7810.0, "youngs_modulus_pa": 211e9, "shear_modulus_pa": 81.2e9}


def _floats(obj: Any, prefix: str, skip: Iterable[str] = ()) -> None:
    """Every field of a dataclass as a float (ints and NumPy scalars too; no bools, no strings)."""
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        value = getattr(obj, f.name)
        if value is not None:
            object.__setattr__(obj, f.name, _as_float(f"{prefix}.{f.name}", value))


def _flat(obj: Any, skip: Iterable[str] = ()) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.name not in skip}


@dataclass(frozen=True)
class Material:
    """Density, Young's modulus and either the shear modulus or Poisson's ratio (§2).

    The default is ROSS's steel. Given Poisson's ratio, G = E/(2(1 + ν)); ``poisson_ratio`` is
    then always E/(2G) − 1.
    """

    density_kg_per_m3: float = _STEEL["density_kg_per_m3"]
    youngs_modulus_pa: float = _STEEL["youngs_modulus_pa"]
    shear_modulus_pa: float | None = None
    poisson_ratio: float | None = None

    def __post_init__(self) -> None:
        _floats(self, "material")
        e, g, nu = self.youngs_modulus_pa, self.shear_modulus_pa, self.poisson_ratio
        if g is None and nu is None:
            if e != _STEEL["youngs_modulus_pa"]:
                raise _invalid("material.shear_modulus_pa", None, "give it or poisson_ratio")
            g = _STEEL["shear_modulus_pa"]
        elif g is None:
            if not -1.0 < nu <= 0.5:  # type: ignore[operator]
                raise _invalid("material.poisson_ratio", nu, "more than -1, at most 0.5")
            g = e / (2.0 * (1.0 + nu))  # type: ignore[operator]
        elif nu is not None and not math.isclose(e / (2.0 * g) - 1.0, nu, rel_tol=1e-9):
            raise _invalid("material.poisson_ratio", nu, f"E/(2G) − 1 = {e / (2 * g) - 1}")
        object.__setattr__(self, "shear_modulus_pa", g)
        object.__setattr__(self, "poisson_ratio", e / (2.0 * g) - 1.0)
        # Checked by the core on a one-element probe shaft; the error names material.<key>.
        probe = {
            "material": self.to_dict(),
            "elements": [{"length_m": 0.1, "outer_diameter_m": 0.01}],
            "bearings": [_pin(0), _pin(1)],
        }
        try:
            _core.shaft_matrices(probe)
        except InvalidInputError as exc:
            message = str(exc).replace("elements[0].material.", "material.")
            raise InvalidInputError(message) from None

    def to_dict(self) -> dict[str, float]:
        return _flat(self, skip=("poisson_ratio",))


def _pin(node: int) -> dict[str, float]:
    return {"node": node, "k_yy_n_per_m": 1e8, "k_zz_n_per_m": 1e8}


@dataclass(frozen=True)
class ShaftElement:
    """A uniform tube between two nodes: element i joins node i to node i + 1 (§2–§5)."""

    length_m: float
    outer_diameter_m: float
    inner_diameter_m: float = 0.0
    material: Material = dataclasses.field(default_factory=Material)

    def __post_init__(self) -> None:
        _floats(self, "element", skip=("material",))
        _of_type("element.material", self.material, Material)

    def to_dict(self) -> dict[str, Any]:
        return {**_flat(self, skip=("material",)), "material": self.material.to_dict()}


@dataclass(frozen=True)
class Disc:
    """A rigid disc at a node: mass, polar and diametral inertia (§6)."""

    node: int
    mass_kg: float
    polar_inertia_kg_m2: float = 0.0
    diametral_inertia_kg_m2: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "node", _as_int("disc.node", self.node))
        _floats(self, "disc", skip=("node",))

    def to_dict(self) -> dict[str, Any]:
        return _flat(self)


@dataclass(frozen=True)
class Bearing:
    """A linear bearing at a node: force −K_b r − C_b ṙ on its (y, z) (§7)."""

    node: int
    k_yy_n_per_m: float
    k_zz_n_per_m: float
    c_yy_n_s_per_m: float = 0.0
    c_zz_n_s_per_m: float = 0.0
    k_yz_n_per_m: float = 0.0
    k_zy_n_per_m: float = 0.0
    c_yz_n_s_per_m: float = 0.0
    c_zy_n_s_per_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "node", _as_int("bearing.node", self.node))
        _floats(self, "bearing", skip=("node",))

    def to_dict(self) -> dict[str, Any]:
        return _flat(self)


@dataclass(frozen=True)
class Unbalance:
    """An unbalance m e at a node, at ``phase_deg`` from +y towards +z at ϑ = 0 (§7)."""

    node: int
    magnitude_kg_m: float
    phase_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "node", _as_int("unbalance.node", self.node))
        _floats(self, "unbalance", skip=("node",))

    def to_dict(self) -> dict[str, Any]:
        return _flat(self)


@dataclass(frozen=True, eq=False)
class ShaftMatrices:
    """M, K, C, G of a rotor, node by node (y, z, θ_y, θ_z) (§1, §8); read-only copies."""

    m: np.ndarray
    k: np.ndarray
    c: np.ndarray
    g: np.ndarray

    def __post_init__(self) -> None:
        for name in ("m", "k", "c", "g"):
            try:
                a = np.array(getattr(self, name), dtype=np.float64, order="C")
            except (TypeError, ValueError):
                raise _invalid(f"matrices.{name}", getattr(self, name), "a float array") from None
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ShaftMatrices):
            return NotImplemented
        return all(np.array_equal(getattr(self, n), getattr(other, n)) for n in "mkcg")

    __hash__ = None  # type: ignore[assignment]

    def to_dict(self) -> dict[str, np.ndarray]:
        return {"m": self.m, "k": self.k, "c": self.c, "g": self.g}


@dataclass(frozen=True)
class CriticalSpeed:
    """A speed where the ``forward_mode``-th forward frequency equals the speed (§11)."""

    speed_rad_s: float
    forward_mode: int


@dataclass(frozen=True, eq=False)
class Campbell:
    """The lowest modes at each speed: (speeds × modes) arrays, NaN where fewer were found."""

    speeds_rad_s: np.ndarray
    frequency_rad_s: np.ndarray
    damping_ratio: np.ndarray
    whirl_ratio: np.ndarray
    #: "forward", "backward", "planar" ("" where no mode).
    whirl: tuple[tuple[str, ...], ...]

    def branch(self, whirl: str, k: int) -> np.ndarray:
        """The frequency of the k-th ``whirl`` mode at each speed (NaN where missing)."""
        out = np.full(len(self.speeds_rad_s), np.nan)
        for i, row in enumerate(self.whirl):
            hits = [j for j, w in enumerate(row) if w == whirl]
            if k < len(hits):
                out[i] = self.frequency_rad_s[i, hits[k]]
        return out


@dataclass(frozen=True, eq=False)
class UnbalanceResponse:
    """Complex amplitudes Q of q = Re(Q e^{iΩt}) (§13): one row per speed, one column per DOF."""

    speeds_rad_s: np.ndarray
    amplitudes: np.ndarray

    def node(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """(Y, Z) of a node at each speed, complex, m."""
        return self.amplitudes[:, 4 * node], self.amplitudes[:, 4 * node + 1]

    def magnitude_m(self, node: int, direction: str = "y") -> np.ndarray:
        """|Y| or |Z| of a node at each speed, m."""
        y, z = self.node(node)
        if direction not in ("y", "z"):
            raise _invalid("direction", direction, '"y" or "z"')
        return np.abs(y if direction == "y" else z)

    def major_axis_m(self, node: int) -> np.ndarray:
        """The orbit's major semi-axis |A_f| + |A_b|, y + iz = A_f e^{iΩt} + A_b e^{−iΩt}."""
        y, z = self.node(node)
        return np.abs(y + 1j * z) / 2 + np.abs(np.conj(y) + 1j * np.conj(z)) / 2


def _items(field: str, values: Any, kind: type) -> tuple[Any, ...]:
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        raise _invalid(field, values, f"a sequence of mrsfd.shaft.{kind.__name__}")
    return tuple(_of_type(f"{field}[{i}]", v, kind) for i, v in enumerate(values))


@dataclass(frozen=True, eq=False)
class ShaftRotor:
    """Shaft elements, discs, bearings and unbalances, or matrices (``from_matrices``).

    Validated by the core when built (the support too: the bearings must hold every rigid-body
    motion); the verbs compute.
    """

    elements: Sequence[ShaftElement] = ()
    discs: Sequence[Disc] = ()
    bearings: Sequence[Bearing] = ()
    unbalances: Sequence[Unbalance] = ()
    matrices: ShaftMatrices | None = None

    def __post_init__(self) -> None:
        for name, kind in (
            ("elements", ShaftElement),
            ("discs", Disc),
            ("bearings", Bearing),
            ("unbalances", Unbalance),
        ):
            object.__setattr__(self, name, _items(name, getattr(self, name), kind))
        if self.matrices is not None:
            _of_type("matrices", self.matrices, ShaftMatrices)
        self._validate()

    def _validate(self) -> None:
        _core.shaft_matrices(self.to_dict())

    def __eq__(self, other: object) -> bool:
        return fields_equal(self, other, ShaftRotor)

    __hash__ = None  # type: ignore[assignment]

    # --- building ------------------------------------------------------------------------

    @classmethod
    def from_matrices(
        cls, m: Any, k: Any, c: Any, g: Any, unbalances: Sequence[Unbalance] = ()
    ) -> ShaftRotor:
        """Matrices assembled elsewhere, DOFs node by node (y, z, θ_y, θ_z) (§8)."""
        return cls(unbalances=unbalances, matrices=ShaftMatrices(m, k, c, g))

    @classmethod
    def from_ross(
        cls, rotor: Any, unbalances: Sequence[Unbalance] = (), speed_rad_s: float = 0.0
    ) -> ShaftRotor:
        """A ROSS ``Rotor``'s assembled matrices and node numbering (docs/theory/multi-dof.md
        §14). Bearing coefficients that depend on speed are taken at ``speed_rad_s``; outside
        a bearing's table (where ROSS extrapolates) an MrsfdWarning says so."""
        matrices = _ross_matrices(rotor, _as_float("speed_rad_s", speed_rad_s))
        return cls.from_matrices(*matrices, unbalances=unbalances)

    def replace(self, **changes: Any) -> ShaftRotor:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The rotor as the core reads it (and, without matrices, as the TOML spells it)."""
        out: dict[str, Any] = {"unbalances": [u.to_dict() for u in self.unbalances]}
        if self.matrices is not None:
            out["matrices"] = self.matrices.to_dict()
            return out
        out["elements"] = [e.to_dict() for e in self.elements]
        out["discs"] = [d.to_dict() for d in self.discs]
        out["bearings"] = [b.to_dict() for b in self.bearings]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ShaftRotor:
        """From the dict of ``to_dict`` (elements carry their ``material`` table)."""
        d = dict(data)
        if "matrices" in d:
            return cls.from_matrices(
                **d.pop("matrices"), unbalances=[Unbalance(**u) for u in d.pop("unbalances", [])]
            )
        elements = [
            ShaftElement(**{**e, "material": Material(**e.get("material", {}))})
            for e in d.get("elements", [])
        ]
        return cls(
            elements=elements,
            discs=[Disc(**x) for x in d.get("discs", [])],
            bearings=[Bearing(**x) for x in d.get("bearings", [])],
            unbalances=[Unbalance(**x) for x in d.get("unbalances", [])],
        )

    def to_toml(self) -> str:
        """TOML that ``loads_shaft_rotor`` reads back to an equal rotor (not for matrices)."""
        if self.matrices is not None:
            raise _invalid("matrices", "given", "a rotor of elements (matrices are not TOML)")
        lines: list[str] = []
        materials = {e.material for e in self.elements}
        shared = materials.pop() if len(materials) == 1 else None
        if shared is not None:
            lines += ["[shaft.material]", *_pairs(shared.to_dict()), ""]
        for e in self.elements:
            lines += ["[[shaft.elements]]", *_pairs(_flat(e, skip=("material",)))]
            if shared is None:
                lines += ["[shaft.elements.material]", *_pairs(e.material.to_dict())]
            lines.append("")
        for section, items in (
            ("discs", self.discs),
            ("bearings", self.bearings),
            ("unbalances", self.unbalances),
        ):
            for item in items:
                lines += [f"[[{section}]]", *_pairs(item.to_dict()), ""]
        return "\n".join(lines)

    def save(self, path: str | os.PathLike[str]) -> None:
        Path(path).write_text(self.to_toml(), encoding="utf-8")

    @property
    def node_count(self) -> int:
        if self.matrices is not None:
            return self.matrices.m.shape[0] // 4
        return len(self.elements) + 1

    # --- verbs -----------------------------------------------------------------------------

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies at standstill, ascending, rad/s (§9)."""
        return np.asarray(_core.shaft_natural_frequencies(self.to_dict()))

    def campbell(self, speeds_rad_s: Any, count: int = 12) -> Campbell:
        """The lowest ``count`` damped modes at each speed (ascending, rad/s) (§10–§11)."""
        speeds = _speeds(speeds_rad_s)
        out = _core.shaft_campbell(self.to_dict(), list(speeds), _as_int("count", count))
        return Campbell(
            speeds_rad_s=speeds,
            frequency_rad_s=out["frequency_rad_s"],
            damping_ratio=out["damping_ratio"],
            whirl_ratio=out["whirl_ratio"],
            whirl=tuple(tuple(row) for row in out["whirl"]),
        )

    def damped_modes(self, speed_rad_s: float, count: int = 12) -> Campbell:
        """The modes at one speed: a one-row Campbell diagram."""
        return self.campbell([_as_float("speed_rad_s", speed_rad_s)], count)

    def critical_speeds(
        self, speeds_rad_s: Any | None = None, count: int = 6
    ) -> tuple[CriticalSpeed, ...]:
        """Where the lowest ``count`` forward frequencies cross the speed, found on the grid
        ``speeds_rad_s`` (default: 400 speeds up to 3× the ``count``-th natural frequency)
        and refined by bisection (§11)."""
        if speeds_rad_s is None:
            wn = self.natural_frequencies()
            top = 3.0 * wn[min(2 * count, len(wn)) - 1]
            speeds_rad_s = np.linspace(0.0, top, 400)
        out = _core.shaft_critical_speeds(
            self.to_dict(), list(_speeds(speeds_rad_s)), _as_int("count", count)
        )
        return tuple(
            CriticalSpeed(float(w), int(k))
            for w, k in zip(out["speed_rad_s"], out["forward_mode"], strict=True)
        )

    def unbalance_response(self, speeds_rad_s: Any) -> UnbalanceResponse:
        """The steady response to the unbalances at each speed, rad/s (§13)."""
        speeds = _speeds(speeds_rad_s)
        amplitudes = _core.shaft_unbalance_response(self.to_dict(), list(speeds))
        return UnbalanceResponse(speeds_rad_s=speeds, amplitudes=amplitudes)


@dataclass(frozen=True, eq=False)
class FreeShaftRotor(ShaftRotor):
    """A ``ShaftRotor`` that its own bearings need not hold: the structure of a rotor whose
    support is its squeeze film dampers' cage springs (``mrsfd.general.RotorModel`` checks the
    support with them added), or a free-free shaft. Each item is checked as in a ShaftRotor;
    the linear verbs of a ShaftRotor still need the support."""

    def _validate(self) -> None:
        _core.general_structure(self.to_dict())


def _ross_matrices(rotor: Any, speed_rad_s: float) -> tuple[np.ndarray, ...]:
    """ROSS's lateral DOFs in our order and sign (§14): per node ROSS has (x, y, z, α, β, θ)
    (ROSS 2; (x, y, α, β) in ROSS 1) with the shaft along its z; its (x, y, α, β) are our
    (y, z, θ_y, θ_z) as they stand. The axial and torsional DOFs must be uncoupled."""
    per_node, nodes = _check_ross_layout(rotor)
    lateral = (0, 1, 3, 4) if per_node == 6 else (0, 1, 2, 3)
    keep = [per_node * n + d for n in range(nodes) for d in lateral]
    rest = [i for i in range(per_node * nodes) if i not in set(keep)]
    _warn_extrapolated_bearings(rotor, speed_rad_s)
    full = _ross_assembled(rotor, speed_rad_s)
    for name, a in full.items():
        coupling = np.abs(a[np.ix_(keep, rest)]).max(initial=0.0)
        if coupling > 1e-9 * np.abs(a).max(initial=0.0):
            raise _invalid(
                f"rotor.{name.upper()}",
                f"lateral–axial/torsional coupling {coupling:e}",
                "a rotor whose lateral motion is uncoupled from its axial and torsional motion",
            )
    return tuple(a[np.ix_(keep, keep)] for a in full.values())


def _check_ross_layout(rotor: Any) -> tuple[int, int]:
    """(DOFs per node, nodes) of a ROSS rotor of one shaft whose DOFs are its nodes';
    a CoAxialRotor, a MultiRotor or link nodes (n_link) are refused by name."""
    try:
        per_node, nodes, ndof = int(rotor.number_dof), len(rotor.nodes), int(rotor.ndof)
    except (AttributeError, TypeError):
        raise _invalid("rotor", type(rotor).__name__, "a ross.Rotor") from None
    several = {"CoAxialRotor", "MultiRotor"} & {k.__name__ for k in type(rotor).__mro__}
    if several or ndof != per_node * nodes or per_node not in (4, 6):
        raise _invalid(
            "rotor",
            f"a ROSS {type(rotor).__name__} of {ndof} DOFs on {nodes} nodes",
            f"one shaft of {per_node} DOFs per node, no extra (n_link) nodes "
            "(not a CoAxialRotor or MultiRotor)",
        )
    return per_node, nodes


def _ross_assembled(rotor: Any, speed_rad_s: float) -> dict[str, np.ndarray]:
    """ROSS's M, K, C, G summed element by element in the order of ``rotor.elements``.

    ROSS sums its base matrices over ``set(rotor.elements)``, whose order follows the hash of
    the tags, a string hash that changes from one process to the next: a disc's node came out
    0.18271712823858263 in one process and …60 in the next, enough to turn the basis of the
    doubled fixed-interface modes and a settled orbit's Newton (issue 18). Summed here in one
    order, the same rotor gives the same bits in every process; a rotor whose elements do not
    have ROSS 2's ``dof_global_index`` is taken as ROSS assembles it.
    """
    own = {
        "m": lambda: rotor.M(speed_rad_s),
        "k": lambda: rotor.K(speed_rad_s),
        "c": lambda: rotor.C(speed_rad_s),
        "g": rotor.G,
    }
    bearings = list(rotor.bearing_elements)
    if not all(isinstance(getattr(e, "dof_global_index", None), Mapping) for e in rotor.elements):
        return {name: np.asarray(f(), dtype=float) for name, f in own.items()}
    n = int(rotor.ndof)
    out = {name: np.zeros((n, n)) for name in "mkcg"}
    for elm in rotor.elements:
        if any(elm is b for b in bearings):
            continue
        at = np.ix_(*[list(elm.dof_global_index.values())] * 2)
        for name, matrix in (("m", elm.M), ("k", elm.K), ("c", elm.C), ("g", elm.G)):
            out[name][at] += matrix()
    for elm in bearings:
        at = np.ix_(*[list(elm.dof_global_index.values())] * 2)
        for name, matrix in (("m", elm.M), ("k", elm.K), ("c", elm.C)):
            out[name][at] += matrix(speed_rad_s)
    for name, f in own.items():
        theirs = np.asarray(f(), dtype=float)
        if not np.allclose(out[name], theirs, rtol=0.0, atol=1e-12 * np.abs(theirs).max()):
            return {name: np.asarray(f(), dtype=float) for name, f in own.items()}
    return out


def _warn_extrapolated_bearings(rotor: Any, speed_rad_s: float) -> None:
    """ROSS's warning of ``_check_frequency_array``: a bearing whose coefficients depend on
    speed is taken at ``speed_rad_s``, which lies outside its table (ROSS's spline then
    extrapolates: a compressor's bearing came out at a seventh of its stiffness at 0 rad/s)."""
    for b in rotor.bearing_elements:
        frequency = getattr(b, "frequency", None)
        table = np.atleast_1d(np.asarray([] if frequency is None else frequency, dtype=float))
        if table.size > 1 and not table.min() <= speed_rad_s <= table.max():
            warnings.warn(
                f"ROSS bearing {getattr(b, 'tag', '?')} at node {int(b.n)}: its coefficients "
                f"depend on speed and are taken at speed_rad_s = {speed_rad_s:g} rad/s, outside "
                f"its table ({table.min():g} to {table.max():g} rad/s; ROSS extrapolates); "
                "give speed_rad_s inside the table, the speed the study runs at",
                MrsfdWarning,
                stacklevel=4,
            )


def fields_equal(a: Any, b: object, kind: type) -> Any:
    """Dataclass equality field by field (NumPy-holding fields compare by their own ``==``),
    or NotImplemented when ``b`` is not a ``kind``."""
    if not isinstance(b, kind):
        return NotImplemented
    return all(getattr(a, f.name) == getattr(b, f.name) for f in dataclasses.fields(a))


def _speeds(values: Any) -> np.ndarray:
    from mrsfd.errors import _as_floats

    if np.ndim(values) == 0:
        values = [values]
    return np.array(_as_floats("speeds_rad_s", values))


def _pairs(table: Mapping[str, Any]) -> list[str]:
    return [f"{k} = {int(v) if k == 'node' else repr(float(v))}" for k, v in table.items()]


# --- TOML ----------------------------------------------------------------------------------

_TOP = ("shaft", "discs", "bearings", "unbalances")
_KINDS: dict[str, type] = {"discs": Disc, "bearings": Bearing, "unbalances": Unbalance}
_MATERIAL_KEYS = ("density_kg_per_m3", "youngs_modulus_pa", "shear_modulus_pa", "poisson_ratio")


def load_shaft_rotor(path: str | os.PathLike[str]) -> ShaftRotor:
    """Read a rotor from a TOML file (``[shaft.material]``, ``[[shaft.elements]]``,
    ``[[discs]]``, ``[[bearings]]``, ``[[unbalances]]``; units in the key names)."""
    from mrsfd.config import read_toml_text  # (here: config needs nothing of this module)

    text = read_toml_text(path, "rotor")  # the configuration's size limit, before parsing
    return loads_shaft_rotor(text, source=os.fspath(path))


def loads_shaft_rotor(text: str, *, source: str = "<string>") -> ShaftRotor:
    """A rotor from TOML text; a bad key or value raises ConfigError naming
    ``section[index].key`` and what is allowed."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    try:
        return _from_document(doc)
    except InvalidInputError as exc:
        raise ConfigError(f"{source}: {_toml_names(str(exc))}") from None


def _from_document(doc: Mapping[str, Any], rotor_kind: type[ShaftRotor] = ShaftRotor) -> ShaftRotor:
    for key in doc:
        if key not in _TOP:
            raise _unknown(key, _TOP)
    shaft = doc.get("shaft", {})
    if not isinstance(shaft, dict):
        raise _invalid("shaft", shaft, "a table [shaft]")
    for key in shaft:
        if key not in ("material", "elements"):
            raise _unknown(f"shaft.{key}", ("material", "elements"))
    shared = _material(shaft.get("material", {}), "shaft.material")
    elements = []
    for i, e in enumerate(_tables(shaft, "elements", "shaft.elements")):
        keys = ("length_m", "outer_diameter_m", "inner_diameter_m", "material")
        _check(e, f"shaft.elements[{i}]", keys)
        own = e.pop("material", None)
        material = shared if own is None else _material(own, f"shaft.elements[{i}].material")
        elements.append(ShaftElement(**e, material=material))
    items: dict[str, list[Any]] = {}
    for section, kind in _KINDS.items():
        keys = tuple(f.name for f in dataclasses.fields(kind))
        items[section] = []
        for i, t in enumerate(_tables(doc, section, section)):
            _check(t, f"{section}[{i}]", keys)
            items[section].append(kind(**t))
    # The core names the items as "elements[2]..."; the file calls them shaft.elements[2].
    return rotor_kind(elements=elements, **items)


def _tables(parent: Mapping[str, Any], key: str, path: str) -> list[dict[str, Any]]:
    value = parent.get(key, [])
    if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
        raise _invalid(path, value, f"an array of tables [[{path}]]")
    return [dict(t) for t in value]


def _check(table: Mapping[str, Any], path: str, keys: Sequence[str]) -> None:
    for key, value in table.items():
        if key not in keys:
            raise _unknown(f"{path}.{key}", keys)
        if key == "material":
            continue
        if key == "node":
            _as_int(f"{path}.node", value)
        else:
            _as_float(f"{path}.{key}", value)
    # Missing required keys: the dataclass would say "missing argument" without the path.
    for f in dataclasses.fields(_KIND_OF.get(path.split("[")[0], ShaftElement)):
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if required and f.name not in table:
            raise InvalidInputError(f"invalid {path}.{f.name}: missing (required)")


_KIND_OF: dict[str, type] = {**_KINDS, "shaft.elements": ShaftElement}


def _material(table: Any, path: str) -> Material:
    if not isinstance(table, dict):
        raise _invalid(path, table, f"a table [{path}]")
    _check_plain(table, path, _MATERIAL_KEYS)
    try:
        return Material(**table)
    except InvalidInputError as exc:
        message = re.sub(r"invalid material\.", f"invalid {path}.", str(exc))
        raise InvalidInputError(message) from None


def _check_plain(table: Mapping[str, Any], path: str, keys: Sequence[str]) -> None:
    for key, value in table.items():
        if key not in keys:
            raise _unknown(f"{path}.{key}", keys)
        _as_float(f"{path}.{key}", value)


def _unknown(field: str, allowed: Sequence[str]) -> InvalidInputError:
    return InvalidInputError(f"unknown key {field} (allowed: {', '.join(allowed)})")


def _toml_names(message: str) -> str:
    return re.sub(r"\belements\[", "shaft.elements[", message).replace("shaft.shaft.", "shaft.")
