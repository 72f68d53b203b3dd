"""The rotor, the damper and the MR fluid (docs/theory/rotor.md §2), and the film force of one
damper (docs/theory/film.md).

The model objects are frozen dataclasses: they are checked once, when built, and never change.
The checks are the core's (``mrsfd._core.validate_model``), so Python and Rust cannot disagree
on what a valid model is. Every field name carries its SI unit and is also the key used in the
configuration file and in the dictionaries exchanged with the core.

The defaults of every field are the article's values, read from the core::

    >>> import mrsfd
    >>> model = mrsfd.Model.article()
    >>> model.rotor.disc_mass_kg
    250.0
    >>> heavier = model.replace(disc_mass_kg=300.0)
    >>> heavier.rotor.disc_mass_kg, heavier == model
    (300.0, False)
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from mrsfd import _core
from mrsfd.errors import InvalidInputError, _as_float, _as_int, _as_pair, _invalid, _of_type

if TYPE_CHECKING:
    from mrsfd.general import RotorModel

__all__ = [
    "Damper",
    "FilmForce",
    "FilmModel",
    "Model",
    "MrFluid",
    "Rotor",
    "film_force",
]

# The article's rotor as the core defines it; the dataclass defaults below are read from it.
_ARTICLE: dict[str, dict[str, Any]] = _core.default_model()


class FilmModel(enum.Enum):
    """How the damper film acts on the journal (``damper.film_model`` in dicts and TOML)."""

    #: Bilinear (biviscous) MR oil with cavitation, docs/theory/film.md §4 (the article's model).
    BIVISCOUS = "biviscous"
    #: Classical Newtonian short damper: viscosity η, no yield stress.
    NEWTONIAN = "newtonian"
    #: The Bingham limit η_C → ∞ (a film force only: set-valued at rest, so not simulated).
    BINGHAM = "bingham"
    #: No film: the journal moves on the cage springs alone (dampers free).
    NONE = "none"
    #: Rigid supports: the journal is held at the damper centre (dampers locked).
    RIGID = "rigid"

    @classmethod
    def parse(cls, value: FilmModel | str, field: str = "damper.film_model") -> FilmModel:
        """A FilmModel from itself or its name as written in the TOML (``"biviscous"``, ...)."""
        if isinstance(value, cls):
            return value
        try:
            return cls(value)
        except ValueError:
            allowed = "one of " + ", ".join(f'"{m.value}"' for m in cls)
            raise _invalid(field, value, allowed) from None


_ARTICLE_FILM_MODEL = FilmModel(_ARTICLE["damper"]["film_model"])


class _Section:
    """Shared behaviour of the three model sections (a flat dataclass of SI fields)."""

    _section: ClassVar[str]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if f.name == "film_model":
                value = FilmModel.parse(value)
            else:
                value = _as_float(f"{self._section}.{f.name}", value)
            object.__setattr__(self, f.name, value)
        # A section is checked inside the article's model; Model checks the combination again.
        _core.validate_model({**_ARTICLE, self._section: self.to_dict()})

    def to_dict(self) -> dict[str, Any]:
        """The section as the core and the TOML spell it (film model as its name)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            out[f.name] = value.value if isinstance(value, FilmModel) else value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Any:
        """The section from a mapping; missing keys take the article's value, unknown keys fail."""
        names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        for key in data:
            if key not in names:
                raise InvalidInputError(
                    f"unknown key {cls._section}.{key} (allowed: {', '.join(names)})"
                )
        return cls(**data)

    def replace(self, **changes: Any) -> Any:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


@dataclass(frozen=True)
class Rotor(_Section):
    """The Jeffcott rotor (docs/theory/rotor.md §1): a rigid disc on a flexible massless shaft."""

    _section: ClassVar[str] = "rotor"

    #: m, the disc mass.
    disc_mass_kg: float = _ARTICLE["rotor"]["disc_mass_kg"]
    #: k, the shaft bending stiffness.
    shaft_stiffness_n_per_m: float = _ARTICLE["rotor"]["shaft_stiffness_n_per_m"]
    #: k_D, the stiffness of each of the two cage springs.
    cage_spring_stiffness_n_per_m: float = _ARTICLE["rotor"]["cage_spring_stiffness_n_per_m"]
    #: b_P, the external (environment) damping of the disc.
    external_damping_n_s_per_m: float = _ARTICLE["rotor"]["external_damping_n_s_per_m"]
    #: η_M, the shaft material damping as a time constant (b_M = η_M k).
    material_damping_time_s: float = _ARTICLE["rotor"]["material_damping_time_s"]
    #: e_T, the eccentricity of the disc centre of gravity.
    unbalance_eccentricity_m: float = _ARTICLE["rotor"]["unbalance_eccentricity_m"]
    #: g, acting in −z.
    gravity_m_per_s2: float = _ARTICLE["rotor"]["gravity_m_per_s2"]


@dataclass(frozen=True)
class Damper(_Section):
    """The geometry of one squeeze film damper (both are identical) and its film model."""

    _section: ClassVar[str] = "damper"

    #: D, the damper gap diameter (R_D = D/2).
    gap_diameter_m: float = _ARTICLE["damper"]["gap_diameter_m"]
    #: L_D, the damper length.
    length_m: float = _ARTICLE["damper"]["length_m"]
    #: c, the width of the damper clearance.
    clearance_m: float = _ARTICLE["damper"]["clearance_m"]
    #: The film model (a FilmModel; its name is accepted and converted).
    film_model: FilmModel = _ARTICLE_FILM_MODEL


@dataclass(frozen=True)
class MrFluid(_Section):
    """The magnetorheological oil and the coil design (docs/theory/rotor.md §2,
    docs/theory/film.md §3–§4)."""

    _section: ClassVar[str] = "fluid"

    #: η, the viscosity outside a magnetic field.
    viscosity_pa_s: float = _ARTICLE["fluid"]["viscosity_pa_s"]
    #: η_C, the viscosity in the core (must exceed η).
    core_viscosity_pa_s: float = _ARTICLE["fluid"]["core_viscosity_pa_s"]
    #: k_y in τ_y = k_y B^(n_y), B in tesla.
    yield_stress_coefficient_pa: float = _ARTICLE["fluid"]["yield_stress_coefficient_pa"]
    #: n_y.
    yield_stress_exponent: float = _ARTICLE["fluid"]["yield_stress_exponent"]
    #: μ_MR.
    relative_permeability: float = _ARTICLE["fluid"]["relative_permeability"]
    #: k_B in B = k_B μ_0 μ_MR I / h.
    damper_design_parameter: float = _ARTICLE["fluid"]["damper_design_parameter"]
    #: τ_coil, the first-order lag of the coil current behind its command
    #: (docs/theory/schedules.md §7); 0 is an ideal coil, as the article's.
    coil_time_constant_s: float = _ARTICLE["fluid"]["coil_time_constant_s"]


_SECTIONS: dict[str, type[_Section]] = {
    "rotor": Rotor,
    "damper": Damper,
    "fluid": MrFluid,
}


@dataclass(frozen=True)
class Model:
    """A rotor on two MR squeeze film dampers: what ``simulate`` and ``critical_speeds`` take.

    ``Model()`` is the article's rotor; change parts with ``replace``.
    """

    rotor: Rotor = dataclasses.field(default_factory=Rotor)
    damper: Damper = dataclasses.field(default_factory=Damper)
    fluid: MrFluid = dataclasses.field(default_factory=MrFluid)

    def __post_init__(self) -> None:
        for name, kind in _SECTIONS.items():
            if not isinstance(getattr(self, name), kind):
                raise TypeError(
                    f"Model.{name} must be a mrsfd.{kind.__name__}, "
                    f"not {type(getattr(self, name)).__name__}"
                )
        _core.validate_model(self.to_dict())

    @classmethod
    def article(cls) -> Model:
        """The rotor of the source article (docs/theory/rotor.md §2)."""
        return cls.from_dict(_core.default_model())

    @staticmethod
    def from_ross(rotor: Any, dampers: Mapping[int, Any], **kwargs: Any) -> RotorModel:
        """A ROSS ``Rotor`` on squeeze film dampers ``{node: Damper or DamperStation}``: the
        ROSS bearings at those nodes are replaced by the dampers (a multi-DOF
        ``mrsfd.general.RotorModel``; see ``RotorModel.from_ross`` for the keywords)."""
        from mrsfd.general import RotorModel

        return RotorModel.from_ross(rotor, dampers, **kwargs)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The nested dict the core takes (the TOML sections [rotor], [damper], [fluid])."""
        return {name: getattr(self, name).to_dict() for name in _SECTIONS}

    @classmethod
    def from_dict(cls, data: Mapping[str, Mapping[str, Any]]) -> Model:
        """The model from a nested dict; missing keys take the article's value, unknown fail."""
        for key in data:
            if key not in _SECTIONS:
                raise InvalidInputError(f"unknown section {key} (allowed: {', '.join(_SECTIONS)})")
        return cls(**{name: kind.from_dict(data.get(name, {})) for name, kind in _SECTIONS.items()})

    def replace(self, **changes: Any) -> Model:
        """A copy with some parts changed, validated again.

        Takes whole sections (``rotor=Rotor(...)``) or single fields by name
        (``disc_mass_kg=300.0``, ``film_model=FilmModel.NEWTONIAN``): the field names are unique
        across the three sections.
        """
        sections = {name: changes.pop(name) for name in list(changes) if name in _SECTIONS}
        per_section: dict[str, dict[str, Any]] = {name: {} for name in _SECTIONS}
        for key, value in changes.items():
            for name, kind in _SECTIONS.items():
                if key in {f.name for f in dataclasses.fields(kind)}:
                    per_section[name][key] = value
                    break
            else:
                raise TypeError(f"Model.replace() got an unknown field {key!r}")
        for name, fields in per_section.items():
            if fields:
                base = sections.get(name, getattr(self, name))
                sections[name] = dataclasses.replace(base, **fields)
        return dataclasses.replace(self, **sections)

    @property
    def material_damping_n_s_per_m(self) -> float:
        """b_M = η_M k (docs/theory/rotor.md §2)."""
        return self.rotor.material_damping_time_s * self.rotor.shaft_stiffness_n_per_m

    @property
    def static_sag_m(self) -> float:
        """The static disc position z = −m g / k with the journal centred
        (docs/theory/rotor.md §4)."""
        r = self.rotor
        return -r.disc_mass_kg * r.gravity_m_per_s2 / r.shaft_stiffness_n_per_m


@dataclass(frozen=True, eq=False)
class FilmForce:
    """The force of one damper on the journal, and its Jacobians in the journal velocity and
    position."""

    #: (F_y, F_z) in N.
    force_n: tuple[float, float]
    #: ∂F/∂(ẏ_D, ż_D), a 2×2 array in N s/m.
    jacobian_n_s_per_m: np.ndarray
    #: ∂F/∂(y_D, z_D), a 2×2 array in N/m.
    position_jacobian_n_per_m: np.ndarray


def film_force(
    model: Model | None = None,
    *,
    current_a: float,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    arc_points: int | None = None,
    edge_points: int | None = None,
) -> FilmForce:
    """The film force of one damper (docs/theory/film.md §9) for a journal at ``position_m`` =
    (y_D, z_D) moving at ``velocity_m_s`` = (ẏ_D, ż_D), with coil current ``current_a``.

    ``arc_points`` and ``edge_points`` set the quadrature over the yielded part of the squeezed
    half-arc and over the all-core strips at its ends, for a journal within 0.1 c of the centre
    (both grow with the eccentricity beyond it); None takes the core's defaults (40 and 8).
    """
    model = Model() if model is None else _of_type("model", model, Model)
    kwargs: dict[str, int] = {}
    for name, points in (("arc_points", arc_points), ("edge_points", edge_points)):
        if points is not None:
            kwargs[name] = _as_int(name, points)
            if kwargs[name] < 0:
                raise _invalid(name, points, "a positive integer")
    out = _core.film_force(
        model.to_dict(),
        _as_float("current_a", current_a),
        _as_pair("position_m", position_m),
        _as_pair("velocity_m_s", velocity_m_s),
        **kwargs,
    )
    fy, fz = out["force_n"]
    return FilmForce(
        force_n=(float(fy), float(fz)),
        jacobian_n_s_per_m=np.asarray(out["jacobian_n_s_per_m"], dtype=float),
        position_jacobian_n_per_m=np.asarray(out["position_jacobian_n_per_m"], dtype=float),
    )
