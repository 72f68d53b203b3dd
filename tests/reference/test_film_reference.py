"""Checks of the brute-force film-force reference itself (tests/reference/film_reference.py).

These test the oracle, not the Rust code: a closed form that does not come from the MR model
(the classical π-film short damper on a centred circular orbit, docs/theory/film.md §7),
properties stated in docs/theory/film.md §9
(dissipation, rotation invariance, continuity at the core border Z_C), the reductions of the MR
models, and an independent circumferential quadrature.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import film_reference as fr

P = fr.ARTICLE_PARAMS
C = P["c"]
DATA = Path(__file__).resolve().parents[1] / "data" / "film_force_reference.json"


def _rotate(x: float, y: float, angle: float) -> tuple[float, float]:
    ca, sa = math.cos(angle), math.sin(angle)
    return ca * x - sa * y, sa * x + ca * y


# ---- closed form (independent of the MR model, docs/theory/film.md §7) ------------------------


@pytest.mark.parametrize(("eps", "omega"), [(0.2, 100.0), (0.5, 200.0), (0.8, 150.0)])
def test_newtonian_circular_orbit_matches_closed_form(eps, omega):
    e = eps * C
    fy, fz = fr.film_force(P, 0.0, e, 0.0, 0.0, e * omega, "newtonian")
    f_r, f_t = fr.circular_orbit_newtonian(P, e, omega)
    assert fy == pytest.approx(f_r, rel=1e-9, abs=0.0)
    assert fz == pytest.approx(f_t, rel=1e-9, abs=0.0)


def test_centred_newtonian_damping_coefficient():
    # Centred journal: F = −(π η R L³ / (2 c³)) v, the π-film damping coefficient.
    v = 0.01
    fy, fz = fr.film_force(P, 0.0, 0.0, 0.0, v, 0.0, "newtonian")
    expected = -math.pi * P["eta"] * P["R_D"] * P["L_D"] ** 3 / (2.0 * C**3) * v
    assert fy == pytest.approx(expected, rel=1e-12)
    assert abs(fz) < 1e-12 * abs(fy)


# ---- properties (docs/theory/film.md §9) -----------------------------------------------------


def _random_states(seed: int, n: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        r = 0.8 * C * math.sqrt(rng.uniform())
        a = rng.uniform(0.0, 2.0 * math.pi)
        speed = 10.0 ** rng.uniform(-5.0, math.log10(0.5))
        b = rng.uniform(0.0, 2.0 * math.pi)
        yield r * math.cos(a), r * math.sin(a), speed * math.cos(b), speed * math.sin(b)


@pytest.mark.parametrize("state", list(_random_states(1, 4)))
def test_newtonian_force_is_dissipative(state):
    yd, zd, vy, vz = state
    fy, fz = fr.film_force(P, 0.0, yd, zd, vy, vz, "newtonian")
    assert fy * vy + fz * vz < 0.0


@pytest.mark.parametrize(
    ("model", "current"), [("biviscous", 1.0), ("biviscous", 0.05), ("bingham", 0.5)]
)
def test_mr_force_is_dissipative(model, current):
    yd, zd, vy, vz = 0.5 * C, -0.3 * C, -0.02, 0.03
    fy, fz = fr.film_force(P, current, yd, zd, vy, vz, model, **fr.COARSE)
    assert fy * vy + fz * vz < 0.0


@pytest.mark.parametrize("state", list(_random_states(2, 3)))
def test_newtonian_rotation_invariance(state):
    yd, zd, vy, vz = state
    angle = 1.234
    fy, fz = fr.film_force(P, 0.0, yd, zd, vy, vz, "newtonian")
    ry, rz = _rotate(yd, zd, angle)
    rvy, rvz = _rotate(vy, vz, angle)
    gy, gz = fr.film_force(P, 0.0, ry, rz, rvy, rvz, "newtonian")
    ey, ez = _rotate(fy, fz, angle)
    assert math.hypot(gy - ey, gz - ez) <= 1e-10 * math.hypot(fy, fz)


def test_biviscous_rotation_invariance():
    yd, zd, vy, vz = 0.4 * C, 0.1 * C, 0.003, -0.004
    angle = -2.1
    fy, fz = fr.film_force(P, 0.5, yd, zd, vy, vz, "biviscous", **fr.COARSE)
    ry, rz = _rotate(yd, zd, angle)
    rvy, rvz = _rotate(vy, vz, angle)
    gy, gz = fr.film_force(P, 0.5, ry, rz, rvy, rvz, "biviscous", **fr.COARSE)
    ey, ez = _rotate(fy, fz, angle)
    assert math.hypot(gy - ey, gz - ez) <= 1e-8 * math.hypot(fy, fz)


def test_pressure_gradient_continuous_at_core_border():
    # docs/theory/film.md (5.3): at Z_C the core solution (5.1) reaches p'_C and (5.2) starts
    # from it.
    h, hdot = 0.8e-3, -0.02
    tau_y = fr.yield_stress(P, 0.5, h)
    tau_c = fr.knee_stress(P, tau_y)
    z_c = fr.core_border(P, tau_c, h, hdot)
    dp_c = -2.0 * tau_c / h
    core_at_zc = 12.0 * P["eta_C"] * hdot * z_c / h**3
    assert core_at_zc == pytest.approx(dp_c, rel=1e-13)
    just_beyond = fr.dpdz_outer(P, h, hdot, z_c * (1.0 + 1e-9), tau_y, tau_c, P["eta_C"])
    assert just_beyond == pytest.approx(dp_c, rel=1e-6)
    assert just_beyond < dp_c


@pytest.mark.parametrize("model", ["biviscous", "bingham"])
def test_outer_root_satisfies_integrated_reynolds(model):
    h, hdot, z = 0.7e-3, -0.05, 0.013
    tau_y = fr.yield_stress(P, 1.0, h)
    eta_c = P["eta_C"] if model == "biviscous" else math.inf
    tau_c = fr.knee_stress(P, tau_y) if model == "biviscous" else tau_y
    dp = fr.dpdz_outer(P, h, hdot, z, tau_y, tau_c, eta_c)
    lhs = fr.integrated_reynolds_outer(dp, h, tau_y, tau_c, P["eta"], eta_c)
    assert lhs == pytest.approx(12.0 * hdot * z, rel=1e-12)
    assert dp < -2.0 * tau_c / h


def test_axial_identity_against_direct_pressure():
    # ∫ p dZ with p(Z) = −∫_Z^{L/2} p' (docs/theory/film.md §6: p(L/2) = 0) equals −∫ Z p' dZ.
    from scipy.integrate import quad

    yd, zd, vy, vz, current, phi = 0.2 * C, 0.0, 0.01, 0.0, 0.2, 0.3
    h = fr.film_thickness(P, yd, zd, phi)
    hdot = fr.film_thickness_rate(vy, vz, phi)
    tau_y = fr.yield_stress(P, current, h)
    tau_c = fr.knee_stress(P, tau_y)
    z_c = fr.core_border(P, tau_c, h, hdot)
    half = 0.5 * P["L_D"]
    assert 0.0 < z_c < half

    def dpdz(z):
        if z <= z_c:
            return 12.0 * P["eta_C"] * hdot * z / h**3
        return fr.dpdz_outer(P, h, hdot, z, tau_y, tau_c, P["eta_C"])

    def pressure(z):
        pts = [z_c] if z < z_c else None
        return -quad(dpdz, z, half, points=pts, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    direct = quad(pressure, 0.0, half, points=[z_c], epsabs=0.0, epsrel=1e-10, limit=200)[0]
    w = fr.axial_load(P, current, yd, zd, vy, vz, phi, "biviscous")
    assert w == pytest.approx(direct, rel=1e-8)


# ---- reductions ------------------------------------------------------------------------------


@pytest.mark.parametrize("model", ["biviscous", "bingham"])
def test_zero_current_is_newtonian(model):
    args = (0.3 * C, -0.2 * C, 0.01, 0.02)
    assert fr.film_force(P, 0.0, *args, model) == pytest.approx(
        fr.film_force(P, 0.0, *args, "newtonian"), rel=1e-13
    )


def test_biviscous_close_to_bingham():
    # η/η_C = 3.3e-5: the biviscous film differs from the Bingham limit by a small fraction.
    args = (0.0, 0.0, 0.01, 0.0)
    fb = fr.film_force(P, 0.5, *args, "biviscous", **fr.COARSE)[0]
    fg = fr.film_force(P, 0.5, *args, "bingham", **fr.COARSE)[0]
    assert fb == pytest.approx(fg, rel=1e-3)
    assert abs(fb) < abs(fg)


def test_squeezed_arc_only():
    # W = 0 on the cavitated half (ḣ ≥ 0), W > 0 on the squeezed one (docs/theory/film.md §2).
    vy, vz = -0.01, 0.02
    phi_v, _, _ = fr.squeezed_arc(vy, vz)
    for model in fr.MODELS:
        assert fr.axial_load(P, 0.5, 0.0, 0.0, vy, vz, phi_v + math.pi, model) == 0.0
        assert fr.axial_load(P, 0.5, 0.0, 0.0, vy, vz, phi_v + 1.5, model) > 0.0


# ---- independent circumferential quadrature -------------------------------------------------


def _graded_gauss_force(current, yd, zd, vy, vz, model, n):
    """Composite Gauss-Legendre between the arc ends, φ_v and the kink angles, each piece halved
    and graded as t³ toward its ends (where W has a kink or a square-root edge)."""
    phi_v, a, b = fr.squeezed_arc(vy, vz)
    pts = sorted([a, b, phi_v] + fr.kink_angles(P, current, yd, zd, vy, vz, model))
    x, w = np.polynomial.legendre.leggauss(n)
    t, wt = 0.5 * (x + 1.0), 0.5 * w
    fy = fz = 0.0
    for lo, hi in itertools.pairwise(pts):
        mid = 0.5 * (lo + hi)
        for edge in (lo, hi):
            phis = edge + (mid - edge) * t**3
            jac = abs(mid - edge) * 3.0 * t**2
            for phi, weight in zip(phis, wt * jac, strict=True):
                load = fr.axial_load(P, current, yd, zd, vy, vz, phi, model)
                fy -= 2.0 * P["R_D"] * load * math.cos(phi) * weight
                fz -= 2.0 * P["R_D"] * load * math.sin(phi) * weight
    return fy, fz


@pytest.mark.parametrize(
    ("model", "current", "state"),
    [
        ("biviscous", 1.0, (0.0, 0.0, 1e-4 * math.cos(2.27), 1e-4 * math.sin(2.27))),
        ("bingham", 0.2, (0.5 * C, 0.2 * C, 0.0, -0.02)),
    ],
)
def test_quad_matches_graded_gauss(model, current, state):
    fy, fz = fr.film_force(P, current, *state, model)
    gy, gz = _graded_gauss_force(current, *state, model, 60)
    assert math.hypot(fy - gy, fz - gz) <= 1e-11 * math.hypot(fy, fz)


# ---- the stored reference file ---------------------------------------------------------------


def test_reference_file_is_consistent():
    cases = json.loads(DATA.read_text())
    assert len(cases) >= 25
    keys = {"model", "current_a", "yd_m", "zd_m", "vyd_m_s", "vzd_m_s", "fy_n", "fz_n"}
    for case in cases:
        assert keys | {"estimated_rel_error"} <= case.keys()
        assert case["estimated_rel_error"] < 1e-9
        # Every stored force is dissipative.
        assert case["fy_n"] * case["vyd_m_s"] + case["fz_n"] * case["vzd_m_s"] < 0.0
        if "closed_form" in case:
            cf = case["closed_form"]
            assert case["fy_n"] == pytest.approx(cf["fy_n"], rel=1e-9)
            assert case["fz_n"] == pytest.approx(cf["fz_n"], rel=1e-9)
        if case["model"] == "newtonian":  # cheap to recompute
            args = [case[k] for k in ("current_a", "yd_m", "zd_m", "vyd_m_s", "vzd_m_s")]
            fy, fz = fr.film_force(P, *args, "newtonian")
            assert fy == pytest.approx(case["fy_n"], rel=1e-12)
            assert fz == pytest.approx(case["fz_n"], rel=1e-12)
