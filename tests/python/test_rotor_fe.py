"""The multi-DOF rotor from Python (mrsfd.shaft): TOML round trip, named errors, a Jeffcott
rotor against its closed form (docs/theory/multi-dof.md §12–§13)."""

from __future__ import annotations

import doctest
import math

import mrsfd
import mrsfd.shaft as sh
import numpy as np
import pytest

STEEL = sh.Material()


def example(**changes) -> sh.ShaftRotor:
    rotor = sh.ShaftRotor(
        elements=[sh.ShaftElement(0.25, 0.05) for _ in range(4)]
        + [sh.ShaftElement(0.2, 0.06, 0.02, sh.Material(7800.0, 2.0e11, poisson_ratio=0.3))],
        discs=[sh.Disc(2, 32.6, 0.33, 0.18), sh.Disc(5, 10.0, 0.1, 0.06)],
        bearings=[
            sh.Bearing(0, 1e6, 8e5, 100.0, 80.0, c_zy_n_s_per_m=-5.0),
            sh.Bearing(4, 1e6, 8e5),
        ],
        unbalances=[sh.Unbalance(2, 1e-3, 30.0), sh.Unbalance(5, 2e-4)],
    )
    return rotor.replace(**changes) if changes else rotor


def test_docstring_examples():
    failures, tried = doctest.testmod(sh, optionflags=doctest.ELLIPSIS)
    assert tried > 0 and failures == 0


def test_toml_round_trip(tmp_path):
    rotor = example()
    path = tmp_path / "rotor.toml"
    rotor.save(path)
    text = path.read_text()
    assert "[[shaft.elements]]" in text and "[[bearings]]" in text
    back = sh.load_shaft_rotor(path)
    assert back == rotor
    assert sh.ShaftRotor.from_dict(rotor.to_dict()) == rotor
    # One shared material is written once, as [shaft.material].
    same = example(elements=[sh.ShaftElement(0.25, 0.05) for _ in range(5)])
    assert same.to_toml().count("density_kg_per_m3") == 1
    assert sh.loads_shaft_rotor(same.to_toml()) == same
    np.testing.assert_array_equal(back.natural_frequencies(), rotor.natural_frequencies())


def test_material_from_poisson_ratio():
    m = sh.Material(7800.0, 2.0e11, poisson_ratio=0.3)
    assert math.isclose(m.shear_modulus_pa, 2.0e11 / 2.6)
    assert m == sh.Material(7800.0, 2.0e11, shear_modulus_pa=2.0e11 / 2.6)


BASE = """
[shaft.material]
density_kg_per_m3 = 7810.0
youngs_modulus_pa = 211e9
shear_modulus_pa = 81.2e9

[[shaft.elements]]
length_m = 0.5
outer_diameter_m = 0.05

[[shaft.elements]]
length_m = 0.5
outer_diameter_m = 0.05

[[bearings]]
node = 0
k_yy_n_per_m = 1e6
k_zz_n_per_m = 1e6

[[bearings]]
node = 2
k_yy_n_per_m = 1e6
k_zz_n_per_m = 1e6
"""


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        ("[[discs]]\nnode = 3\nmass_kg = 1.0\n", "invalid discs[0].node: 3 (allowed: 0..=2"),
        ("[[discs]]\nnode = 1\nmass_kg = -1.0\n", "invalid discs[0].mass_kg: -1 (allowed: 0 to"),
        ("[[discs]]\nnode = 1\nmass_kg = true\n", "invalid discs[0].mass_kg: True"),
        ("[[discs]]\nnode = 1.5\nmass_kg = 1\n", "invalid discs[0].node: 1.5"),
        ("[[discs]]\nnode = 1\n", "invalid discs[0].mass_kg: missing"),
        ("[[discs]]\nnode = 1\nmass_kg = 1\nweight = 2\n", "unknown key discs[0].weight (allowed"),
        (
            "[[bearings]]\nnode = 1\nk_yy_n_per_m = 1e16\nk_zz_n_per_m = 0\n",
            "invalid bearings[2].k_yy_n_per_m: 10000000000000000 (allowed: 0 to 1e15 N/m)",
        ),
        (
            "[[unbalances]]\nnode = 7\nmagnitude_kg_m = 1e-3\n",
            "invalid unbalances[0].node: 7 (allowed: 0..=2",
        ),
        ("[rotor]\nx = 1\n", "unknown key rotor (allowed: shaft, discs, bearings, unbalances)"),
    ],
)
def test_bad_toml_names_the_item(edit, expected):
    with pytest.raises(mrsfd.ConfigError) as info:
        sh.loads_shaft_rotor(BASE + edit, source="rotor.toml")
    print(info.value)
    assert str(info.value).startswith("rotor.toml: ")
    assert expected in str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("length_m = 0.5\nouter", "length_m = -0.5\nouter", "shaft.elements[0].length_m: -0.5"),
        (
            "outer_diameter_m = 0.05\n\n[[bearings]]",
            "outer_diameter_m = 0.05\ninner_diameter_m = 0.06\n\n[[bearings]]",
            "invalid shaft.elements[1].inner_diameter_m: 0.06 (allowed: 0 to less than",
        ),
        ("shear_modulus_pa = 81.2e9", "shear_modulus_pa = 1e10", "shaft.material.shear_modulus_pa"),
        ("density_kg_per_m3 = 7810.0", "density = 1", "unknown key shaft.material.density"),
        ("node = 2\n", "node = 0\n", "the rotor has no support"),
    ],
)
def test_bad_shaft_values_name_the_item(old, new, expected):
    assert old in BASE
    with pytest.raises(mrsfd.ConfigError) as info:
        sh.loads_shaft_rotor(BASE.replace(old, new, 1))
    print(info.value)
    assert expected in str(info.value)


def test_bad_matrices_are_named():
    good = sh._core.shaft_matrices(example().to_dict())
    m, k, c, g = (good[n] for n in "mkcg")
    rotor = sh.ShaftRotor.from_matrices(m, k, c, g, unbalances=example().unbalances)
    np.testing.assert_allclose(rotor.natural_frequencies(), example().natural_frequencies())
    bad_k = k.copy()
    bad_k[0, 5] += 1.0
    cases = [
        ((m, bad_k, c, g), "invalid matrices.k: not symmetric"),
        ((m[:-4, :-4], k, c, g), "invalid matrices.k: 24×24 (allowed: 20×20"),
        ((m, k, c, g + np.eye(len(g))), "invalid matrices.g: not skew-symmetric"),
        ((m, k, np.zeros((24, 23)), g), "invalid matrices.c: 24×23"),
    ]
    for args, expected in cases:
        with pytest.raises(mrsfd.InvalidInputError, match=expected.replace("(", r"\(")):
            sh.ShaftRotor.from_matrices(*args)
    with pytest.raises(mrsfd.InvalidInputError, match=r"unbalances\[0\].node: 6"):
        sh.ShaftRotor.from_matrices(m, k, c, g, unbalances=[sh.Unbalance(6, 1e-3)])


def test_jeffcott_rotor_natural_frequency_and_unbalance_response():
    """A 10 kg disc at midspan of a massless 0.6 m, 12 mm shaft on spring supports, a damper at
    the disc: ω_n = √(k/m) and |Y| = UΩ²/|k − mΩ² + iΩc| with k the shaft's Timoshenko
    midspan stiffness in series with the two supports (§13)."""
    light = sh.Material(1e-6, STEEL.youngs_modulus_pa, STEEL.shear_modulus_pa)
    length, d, m, c, kb, u = 0.6, 0.012, 10.0, 20.0, 2e5, 1e-4
    rotor = sh.ShaftRotor(
        elements=[sh.ShaftElement(length / 2, d, material=light)] * 2,
        discs=[sh.Disc(1, m, 0.05, 0.03)],
        bearings=[sh.Bearing(0, kb, kb), sh.Bearing(1, 0, 0, c, c), sh.Bearing(2, kb, kb)],
        unbalances=[sh.Unbalance(1, u, 60.0)],
    )
    e, g = light.youngs_modulus_pa, light.shear_modulus_pa
    nu = e / (2 * g) - 1
    kappa = 6 * (1 + nu) / (7 + 6 * nu)  # Cowper, solid section (§2)
    area, inertia = math.pi * d**2 / 4, math.pi * d**4 / 64
    shaft = 1 / (length**3 / (48 * e * inertia) + length / (4 * kappa * g * area))
    k = 1 / (1 / shaft + 1 / (2 * kb))
    wn = math.sqrt(k / m)
    undamped = rotor.replace(bearings=[rotor.bearings[0], rotor.bearings[2]])
    assert undamped.natural_frequencies()[0] == pytest.approx(wn, rel=1e-6)
    assert undamped.critical_speeds(np.linspace(0, 2 * wn, 41), count=2)[0].speed_rad_s == (
        pytest.approx(wn, rel=1e-6)
    )
    speeds = wn * np.array([0.3, 0.9, 1.0, 1.1, 2.5])
    response = rotor.unbalance_response(speeds)
    exact = u * speeds**2 * np.exp(1j * math.radians(60)) / (k - m * speeds**2 + 1j * speeds * c)
    y, z = response.node(1)
    print(f"\nJeffcott, ω_n = {wn:.4f} rad/s")
    for w, a, b in zip(speeds, np.abs(exact), np.abs(y), strict=True):
        print(f"{w:>10.3f} rad/s: closed form {a:.6e} m, mrsfd {b:.6e} m")
    np.testing.assert_allclose(y, exact, rtol=1e-6)
    np.testing.assert_allclose(z, -1j * y, rtol=1e-9)  # a forward circle
    np.testing.assert_allclose(response.major_axis_m(1), np.abs(y), rtol=1e-9)
    assert response.amplitudes.shape == (len(speeds), 12)


def test_campbell_and_speeds_validation():
    rotor = example()
    diagram = rotor.campbell([0.0, 200.0, 400.0], count=6)
    assert diagram.frequency_rad_s.shape == (3, 6)
    fwd = diagram.branch("forward", 0)
    assert np.all(np.isfinite(fwd))
    with pytest.raises(mrsfd.InvalidInputError, match=r"speeds_rad_s\[2\]"):
        rotor.campbell([0.0, 200.0, 100.0])
    with pytest.raises(mrsfd.InvalidInputError, match=r"speeds_rad_s\[1\]"):
        rotor.unbalance_response([10.0, -1.0])
    with pytest.raises(mrsfd.InvalidTypeError, match=r"discs\[0\]"):
        sh.ShaftRotor(elements=rotor.elements, discs=[{"node": 1}], bearings=rotor.bearings)


def _cowper_hollow(nu: float, ratio: float) -> float:
    """Cowper (1966), a hollow circle, m = d_i/d_o."""
    m2 = ratio**2
    s = (1 + m2) ** 2
    return 6 * (1 + nu) * s / ((7 + 6 * nu) * s + (20 + 12 * nu) * m2)


_HOLLOW = [(nu, ratio) for nu in (0.0, 0.3, 0.49) for ratio in (0.0, 0.3, 0.6, 0.9)]


def _one_element(length, outer, inner, nu):
    material = sh.Material(7810.0, 2.11e11, poisson_ratio=nu)
    rotor = sh.FreeShaftRotor(elements=[sh.ShaftElement(length, outer, inner, material)])
    return material, mrsfd._core.general_structure(rotor.to_dict())


@pytest.mark.parametrize(("nu", "ratio"), _HOLLOW)
def test_shear_factor_of_a_hollow_section_is_cowpers(nu, ratio):
    """Issue 18: κ read back from the element's stiffness, K_yy = 12EI/(L³(1 + Φ)) with
    Φ = 12EI/(κGAL²) (docs/theory/multi-dof.md §2–§3), against Cowper's hollow-circle formula
    written here; a short thick element, so that Φ (about 1) carries κ to round-off."""
    length, outer = 0.05, 0.1
    inner = ratio * outer
    material, matrices = _one_element(length, outer, inner, nu)
    area = math.pi * (outer**2 - inner**2) / 4
    ei = material.youngs_modulus_pa * math.pi * (outer**4 - inner**4) / 64
    phi = 12 * ei / (length**3 * matrices["k"][0, 0]) - 1
    kappa = 12 * ei / (phi * material.shear_modulus_pa * area * length**2)
    assert kappa == pytest.approx(_cowper_hollow(nu, ratio), rel=1e-12)


@pytest.mark.parametrize(("nu", "ratio"), [(0.3, 0.6), (0.49, 0.9), (0.0, 0.3)])
def test_hollow_element_matrices_are_rosss(nu, ratio):
    """A hollow Timoshenko element against ROSS's (shear, rotary inertia, gyroscopic; its
    default Cowper κ): M, K, G of the lateral DOFs, ROSS's (x, y, α, β) being our
    (y, z, θ_y, θ_z) (docs/theory/multi-dof.md §14)."""
    try:
        import ross as rs
    except Exception as exc:  # pragma: no cover - ROSS is an optional extra
        pytest.skip(f"ross is not importable: {exc}")
    length, outer = 0.05, 0.1
    _, ours = _one_element(length, outer, ratio * outer, nu)
    steel = rs.Material(name=f"hollow_{nu}", rho=7810.0, E=2.11e11, Poisson=nu)
    element = rs.ShaftElement(L=length, idl=ratio * outer, odl=outer, material=steel)
    per_node = element.K().shape[0] // 2
    lateral = [0, 1, 3, 4] if per_node == 6 else [0, 1, 2, 3]
    keep = lateral + [per_node + d for d in lateral]
    for name, theirs in (("m", element.M()), ("k", element.K()), ("g", element.G())):
        theirs = np.asarray(theirs)[np.ix_(keep, keep)]
        scale = np.abs(theirs).max()
        np.testing.assert_allclose(ours[name], theirs, rtol=0, atol=1e-12 * scale, err_msg=name)
