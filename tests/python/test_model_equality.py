"""Equality of the models that a study compares, saves and reads back: ``ShaftRotor``
(``mrsfd.shaft``, built from elements or from matrices), ``RotorModel`` and ``DamperStation``
(``mrsfd.general``). Equal copies compare equal; a change of any one field makes two models
unequal: each scalar (by one ulp where that is a valid model), each element of a list, each
entry of a matrix, a nested section's field, an optional field set or cleared. ``!=`` says the
opposite of ``==``, and a model never equals an object of another type. (The TOML round trips,
which need equality to hold, are tested in test_rotor_fe.py and test_general_rotor.py.)"""

from __future__ import annotations

import copy
import dataclasses
import enum
from collections.abc import Callable, Iterator
from typing import Any

import mrsfd.shaft as sh
import numpy as np
import pytest
from mrsfd import _core
from mrsfd.errors import InvalidInputError
from mrsfd.general import DamperStation, RotorModel
from mrsfd.model import Damper, FilmModel, MrFluid
from mrsfd.schedules import ConstantCurrent, LinearCurrentRamp, TabulatedCurrent

Path = tuple[Any, ...]


def _elements() -> list[sh.ShaftElement]:
    hollow = sh.Material(7800.0, 2.0e11, poisson_ratio=0.3)
    return [
        sh.ShaftElement(0.15, 0.06),
        sh.ShaftElement(0.2, 0.08, 0.02, hollow),
        sh.ShaftElement(0.15, 0.06),
    ]


def _shaft(cross_coupled: bool = True) -> sh.ShaftRotor:
    k, c = (1e5, 10.0) if cross_coupled else (0.0, 0.0)
    return sh.ShaftRotor(
        elements=_elements(),
        discs=[sh.Disc(1, 100.0, 1.0, 0.6), sh.Disc(2, 40.0, 0.3, 0.2)],
        bearings=[
            sh.Bearing(0, 1e7, 2e7, 100.0, 200.0, k, -k, c, -c),
            sh.Bearing(3, 1e7, 1e7, 100.0, 100.0),
        ],
        unbalances=[sh.Unbalance(1, 5e-3), sh.Unbalance(2, 2e-3, 30.0)],
    )


def _matrix_shaft() -> sh.ShaftRotor:
    """Matrices must be symmetric (K, C) and skew (G): the shaft without cross-coupling."""
    mats = _core.shaft_matrices(_shaft(cross_coupled=False).to_dict())
    return sh.ShaftRotor.from_matrices(
        mats["m"], mats["k"], mats["c"], mats["g"], unbalances=[sh.Unbalance(1, 5e-3, 45.0)]
    )


def _stations() -> list[DamperStation]:
    return [
        DamperStation(0),
        DamperStation(
            3,
            Damper(gap_diameter_m=0.12, film_model="newtonian"),
            MrFluid(viscosity_pa_s=0.2, coil_time_constant_s=0.01),
            cage_spring_stiffness_n_per_m=6e6,
            current=TabulatedCurrent([0.0, 0.5, 1.0], [1.0, 0.4, 0.0]),
        ),
        DamperStation(2, current=LinearCurrentRamp.drop(0.5, 0.6)),
    ]


def _rotor_model() -> RotorModel:
    free = sh.FreeShaftRotor(
        elements=_elements(),
        discs=[sh.Disc(1, 100.0, 1.0, 0.6), sh.Disc(2, 40.0, 0.3, 0.2)],
        unbalances=[sh.Unbalance(1, 5e-3, 15.0)],
    )
    return RotorModel(
        free,
        [DamperStation(0), DamperStation(3, current=ConstantCurrent(0.5))],
        outputs=[1, 2],
        modes=4,
        gravity_m_per_s2=9.0,
        stiffness_proportional_damping_s=1e-5,
    )


# Every model of the tests, built afresh by each call.
BUILDERS: dict[str, Callable[[], Any]] = {
    "ShaftRotor": _shaft,
    "ShaftRotor.from_matrices": _matrix_shaft,
    "DamperStation": lambda: _stations()[0],
    "DamperStation, a table current": lambda: _stations()[1],
    "DamperStation, a ramp current": lambda: _stations()[2],
    "RotorModel": _rotor_model,
}


# --- walking a model's fields ----------------------------------------------------------------


def _leaves(value: Any, path: Path = ()) -> Iterator[tuple[Path, Any]]:
    """Each scalar of a model with its path: a dataclass field's name, a sequence's index
    (sequences are stored as tuples) or a matrix's (row, column)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            yield from _leaves(getattr(value, f.name), (*path, f.name))
    elif isinstance(value, tuple):
        for i, item in enumerate(value):
            yield from _leaves(item, (*path, i))
    elif isinstance(value, np.ndarray):
        for index in np.ndindex(value.shape):
            yield (*path, index), value[index]
    else:
        yield path, value


def _at(value: Any, path: Path) -> Any:
    for step in path:
        if isinstance(value, (tuple, np.ndarray)):
            value = value[step]
        else:
            value = getattr(value, step)
    return value


def _with(value: Any, path: Path, new: Any) -> Any:
    """A copy of ``value`` with the leaf at ``path`` replaced, every level rebuilt through its
    constructor (so validated as a user's model would be)."""
    if not path:
        return new
    step, rest = path[0], path[1:]
    if isinstance(value, np.ndarray):
        array = value.copy()
        array[step] = new
        return array
    if isinstance(value, tuple):
        items = list(value)
        items[step] = _with(value[step], rest, new)
        return tuple(items)
    changes = {step: _with(getattr(value, step), rest, new)}
    if isinstance(value, sh.Material):
        # G and ν are one fact: change either (or E) and let the constructor derive the other.
        if step == "poisson_ratio":
            changes["shear_modulus_pa"] = None
        elif step in ("youngs_modulus_pa", "shear_modulus_pa"):
            changes["poisson_ratio"] = None
    return dataclasses.replace(value, **changes)


# Values for an optional field that is None in a test model.
_FOR_NONE: dict[str, Callable[[], Any]] = {
    "current": lambda: ConstantCurrent(0.5),
    "matrices": lambda: _matrix_shaft().matrices,
}


def _candidates(path: Path, value: Any) -> list[Any]:
    """Other values for one leaf, the smallest changes first."""
    if isinstance(value, enum.Enum):
        return [m for m in type(value) if m is not value]
    if isinstance(value, bool):
        return [not value]
    if isinstance(value, (int, np.integer)):
        return [value + 1, value - 1]
    if isinstance(value, (float, np.floating)):
        return [
            np.nextafter(value, np.inf),
            np.nextafter(value, -np.inf),
            value * 1.01,
            value * 0.99,
            value + 1.0,
        ]
    if value is None:
        name = next(s for s in reversed(path) if isinstance(s, str))
        return [_FOR_NONE[name]()] if name in _FOR_NONE else []
    raise AssertionError(f"a leaf the test does not know how to change: {path} = {value!r}")


def _changed_models(model: Any) -> Iterator[tuple[Path, Any]]:
    """For each leaf, the model with that leaf changed to the first other value that makes a
    valid model; a leaf that no other value makes valid fails the test (every field counts)."""
    for path, value in _leaves(model):
        for new in _candidates(path, value):
            try:
                changed = _with(model, path, new)
            except InvalidInputError:
                continue
            # A constructor can store a value it derives: one ulp of ν gives back the same G
            # and so the same ν. Such a change is no change; try the next value.
            if _at(changed, path) == value:
                continue
            yield path, changed
            break
        else:
            raise AssertionError(f"no valid model differs from the test model in {path} alone")


# --- the tests -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(BUILDERS))
def test_equal_copies_compare_equal(name):
    build = BUILDERS[name]
    a, b = build(), build()
    assert a is not b
    assert a == b and b == a
    assert not (a != b) and not (b != a)
    assert copy.deepcopy(a) == a
    assert a == a  # reflexive, NumPy matrices inside
    # Every leaf rebuilt to itself: equal (the constructors round-trip their own values).
    for path, value in _leaves(a):
        if not isinstance(value, np.ndarray | type(None)):
            assert _with(a, path, value) == a, path


@pytest.mark.parametrize("name", list(BUILDERS))
def test_a_change_of_any_one_field_makes_them_unequal(name):
    base = BUILDERS[name]()
    paths = []
    for path, changed in _changed_models(base):
        paths.append(path)
        assert not (changed == base), path
        assert not (base == changed), path
        assert changed != base and base != changed, path
        # Only that field: putting the old value back gives an equal model.
        assert _with(changed, path, _at(base, path)) == base, path
    leaves = list(_leaves(base))
    assert len(paths) == len(leaves)
    print(f"{name}: {len(paths)} fields, each changed alone")


def test_the_fields_walked_include_every_kind():
    """The walk reaches what the equality must look at: nested sections, list elements,
    matrix entries, enum and optional fields."""
    shaft = {p for p, _ in _leaves(_shaft())}
    assert ("elements", 1, "material", "poisson_ratio") in shaft
    assert ("bearings", 0, "k_yz_n_per_m") in shaft
    assert ("matrices",) in shaft  # None, set to matrices
    matrix = {p for p, _ in _leaves(_matrix_shaft())}
    assert ("matrices", "g", (3, 1)) in matrix
    assert sum(p[:2] == ("matrices", "m") for p in matrix) == 16 * 16
    station = {p for p, _ in _leaves(_stations()[1])}
    assert ("damper", "film_model") in station
    assert ("current", "current_a", 2) in station
    rotor = {p for p, _ in _leaves(_rotor_model())}
    assert ("shaft", "elements", 2, "outer_diameter_m") in rotor
    assert ("dampers", 1, "current", "current_a") in rotor
    assert ("outputs", 1) in rotor and ("modes",) in rotor


def test_one_ulp_in_one_matrix_entry_is_a_different_rotor():
    """Equality of matrices is exact: one entry nudged by one ulp (still symmetric within the
    core's tolerance, so a valid rotor) is unequal, in each of M, K, C and G."""
    base = _matrix_shaft()
    for name in "mkcg":
        a = getattr(base.matrices, name)
        index = np.unravel_index(np.argmax(np.abs(a)), a.shape)
        changed = _with(base, ("matrices", name, index), np.nextafter(a[index], np.inf))
        assert changed != base, name
        assert np.count_nonzero(getattr(changed.matrices, name) != a) == 1


@pytest.mark.parametrize("name", list(BUILDERS))
def test_a_model_never_equals_another_type(name):
    model = BUILDERS[name]()
    others = [None, 0, 1.0, "model", object(), model.to_dict(), [model], (model,)]
    if isinstance(model, RotorModel):
        others += [model.shaft, model.dampers[0]]
    if isinstance(model, DamperStation):
        others += [model.damper, model.fluid]
    for other in others:
        assert not (model == other), repr(other)
        assert model != other, repr(other)
        assert not (other == model), repr(other)
        assert model.__eq__(other) is NotImplemented, repr(other)


def test_shaft_rotors_are_unhashable_and_stations_hash_by_value():
    """ShaftRotor and RotorModel hold matrices and so define no hash; DamperStation is a frozen
    dataclass of hashable fields: equal stations hash alike."""
    for build in (_shaft, _matrix_shaft, _rotor_model):
        with pytest.raises(TypeError):
            hash(build())
    a, b = _stations()[1], _stations()[1]
    assert hash(a) == hash(b)
    assert len({a, b, _stations()[0]}) == 2


def test_a_film_model_given_by_name_is_the_same_station():
    """The film model given as its name or as the enum: the same station (equality compares
    what the constructor stored)."""
    by_name = DamperStation(1, Damper(film_model="bingham"))
    by_enum = DamperStation(1, Damper(film_model=FilmModel.BINGHAM))
    assert by_name == by_enum
    assert by_name != DamperStation(1, Damper(film_model=FilmModel.NEWTONIAN))
