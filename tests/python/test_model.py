"""The model objects: the article's data (docs/theory/rotor.md §2), validation by the core,
value semantics."""

from __future__ import annotations

import copy
import math
import pickle

import mrsfd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from mrsfd import _core
from mrsfd.model import Damper, FilmModel, Model, MrFluid, Rotor


def test_article_values_are_spec_section_2():
    m = Model.article()
    assert m.rotor.disc_mass_kg == 250.0
    assert m.rotor.shaft_stiffness_n_per_m == 13.0e6
    assert m.rotor.cage_spring_stiffness_n_per_m == 8.0e6
    assert m.rotor.external_damping_n_s_per_m == 10.0
    assert m.rotor.material_damping_time_s == 3.0e-5
    assert m.rotor.unbalance_eccentricity_m == 50.0e-6
    assert m.rotor.gravity_m_per_s2 == 9.81
    assert (m.damper.gap_diameter_m, m.damper.length_m, m.damper.clearance_m) == (
        0.150,
        0.050,
        1.0e-3,
    )
    assert m.damper.film_model is FilmModel.BIVISCOUS
    f = m.fluid
    assert (f.viscosity_pa_s, f.core_viscosity_pa_s) == (0.1, 3000.0)
    assert (f.yield_stress_coefficient_pa, f.yield_stress_exponent) == (20.0e3, 1.1)
    assert (f.relative_permeability, f.damper_design_parameter) == (5.0, 60.0)
    # b_M = η_M k = 390 N s/m (docs/theory/rotor.md §2); static sag −m g / k (§4).
    assert m.material_damping_n_s_per_m == pytest.approx(390.0)
    assert m.static_sag_m == pytest.approx(-250.0 * 9.81 / 13.0e6)


def test_defaults_are_the_article_and_match_the_core():
    assert Model() == Model.article()
    assert Model().to_dict() == _core.default_model()


def test_value_semantics_equality_hash_pickle_copy():
    a, b = Model.article(), Model()
    assert a == b and hash(a) == hash(b)
    assert a is not b
    assert pickle.loads(pickle.dumps(a)) == a
    assert copy.deepcopy(a) == a
    assert a != a.replace(disc_mass_kg=251.0)
    assert {a, b, a.replace(disc_mass_kg=251.0)} == {a, a.replace(disc_mass_kg=251.0)}


def test_frozen():
    m = Model()
    with pytest.raises(AttributeError):
        m.rotor.disc_mass_kg = 1.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        m.rotor = Rotor()  # type: ignore[misc]


def test_replace_by_field_and_by_section():
    m = Model()
    heavier = m.replace(disc_mass_kg=300.0, film_model=FilmModel.NEWTONIAN)
    assert heavier.rotor.disc_mass_kg == 300.0
    assert heavier.damper.film_model is FilmModel.NEWTONIAN
    assert heavier.fluid == m.fluid
    assert m.rotor.disc_mass_kg == 250.0  # the original is untouched
    stiff = m.replace(rotor=Rotor(shaft_stiffness_n_per_m=2e7), clearance_m=5e-4)
    assert stiff.rotor.shaft_stiffness_n_per_m == 2e7
    assert stiff.damper.clearance_m == 5e-4
    assert m.rotor.replace(disc_mass_kg=1.0).disc_mass_kg == 1.0
    with pytest.raises(TypeError, match="no_such_field"):
        m.replace(no_such_field=1.0)
    with pytest.raises(mrsfd.InvalidInputError, match=r"rotor\.disc_mass_kg"):
        m.replace(disc_mass_kg=-1.0)


def test_dict_round_trip_and_partial_dicts():
    m = Model().replace(disc_mass_kg=123.0, film_model=FilmModel.RIGID)
    d = m.to_dict()
    assert d["damper"]["film_model"] == "rigid"  # names in dicts, types in Python
    assert Model.from_dict(d) == m
    partial = Model.from_dict({"rotor": {"disc_mass_kg": 123.0}})
    assert partial == Model().replace(disc_mass_kg=123.0)


@pytest.mark.parametrize(
    ("section", "field", "value"),
    [
        (Rotor, "disc_mass_kg", -1.0),
        (Rotor, "disc_mass_kg", 0.0),
        (Rotor, "shaft_stiffness_n_per_m", 0.0),
        (Rotor, "cage_spring_stiffness_n_per_m", -8e6),
        (Rotor, "external_damping_n_s_per_m", -1.0),
        (Rotor, "material_damping_time_s", 0.0),
        (Rotor, "unbalance_eccentricity_m", math.inf),
        (Rotor, "gravity_m_per_s2", math.nan),
        (Damper, "gap_diameter_m", 0.0),
        (Damper, "length_m", -0.05),
        (Damper, "clearance_m", 0.0),
        (Damper, "clearance_m", 0.2),  # ≥ half the gap diameter
        (MrFluid, "viscosity_pa_s", 0.0),
        (MrFluid, "core_viscosity_pa_s", math.nan),
        (MrFluid, "core_viscosity_pa_s", 0.1),  # η_C ≤ η
        (MrFluid, "yield_stress_exponent", -1.0),
        (MrFluid, "relative_permeability", 0.0),
    ],
)
def test_invalid_values_name_the_field_and_the_allowed_range(section, field, value):
    name = f"{section._section}.{field}"
    with pytest.raises(mrsfd.InvalidInputError, match=rf"invalid {name}: .*\(allowed: .+\)"):
        section(**{field: value})
    # The same through the model and through a dict.
    with pytest.raises(mrsfd.InvalidInputError, match=name):
        Model.from_dict({section._section: {field: value}})


def test_core_viscosity_must_exceed_viscosity():
    with pytest.raises(mrsfd.InvalidInputError) as info:
        MrFluid(viscosity_pa_s=5.0, core_viscosity_pa_s=5.0)
    assert "fluid.core_viscosity_pa_s" in str(info.value)
    assert "fluid.viscosity_pa_s" in str(info.value)  # the allowed range says relative to what
    MrFluid(viscosity_pa_s=5.0, core_viscosity_pa_s=5.5)  # just above is fine


def test_errors_are_value_errors_and_mrsfd_errors():
    with pytest.raises(ValueError):
        Rotor(disc_mass_kg=-1.0)
    with pytest.raises(mrsfd.MrsfdError):
        Rotor(disc_mass_kg=-1.0)


@pytest.mark.parametrize("value", ["250", True, None, [250.0], 1 + 2j])
def test_wrong_types_are_refused_naming_the_field(value):
    with pytest.raises(mrsfd.InvalidInputError, match=r"rotor\.disc_mass_kg.*a number"):
        Rotor(disc_mass_kg=value)


def test_numbers_are_normalized_to_float():
    import numpy as np

    r = Rotor(disc_mass_kg=np.float32(250), shaft_stiffness_n_per_m=13_000_000)
    assert type(r.disc_mass_kg) is float and type(r.shaft_stiffness_n_per_m) is float
    assert r == Rotor()


def test_film_model_is_an_enum_and_names_are_parsed():
    assert isinstance(FilmModel.NEWTONIAN, FilmModel)
    assert {m.value for m in FilmModel} == {
        "biviscous",
        "newtonian",
        "bingham",
        "none",
        "rigid",
    }
    assert Damper(film_model="newtonian").film_model is FilmModel.NEWTONIAN  # type: ignore[arg-type]
    with pytest.raises(mrsfd.InvalidInputError, match=r"damper\.film_model.*biviscous"):
        Damper(film_model="honey")  # type: ignore[arg-type]


def test_unknown_keys_and_sections_are_refused():
    with pytest.raises(mrsfd.InvalidInputError, match=r"rotor\.disc_mas_kg"):
        Model.from_dict({"rotor": {"disc_mas_kg": 250.0}})
    with pytest.raises(mrsfd.InvalidInputError, match="rotr"):
        Model.from_dict({"rotr": {}})


def test_model_parts_must_have_their_types():
    with pytest.raises(TypeError, match="Rotor"):
        Model(rotor=Damper())  # type: ignore[arg-type]


@given(st.floats(min_value=1e-3, max_value=1e6, allow_nan=False))
def test_any_positive_mass_is_valid_and_round_trips(mass):
    m = Model().replace(disc_mass_kg=mass)
    assert Model.from_dict(m.to_dict()) == m
    assert pickle.loads(pickle.dumps(m)) == m


@given(st.one_of(st.floats(max_value=0.0), st.just(math.nan), st.just(math.inf)))
def test_any_non_positive_or_non_finite_stiffness_is_refused(value):
    with pytest.raises(mrsfd.InvalidInputError, match=r"rotor\.shaft_stiffness_n_per_m"):
        Rotor(shaft_stiffness_n_per_m=value)
