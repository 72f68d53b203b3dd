"""Brute-force reference for the film force of one MR squeeze film damper (docs/theory/film.md).

This module is an *oracle* for the tests of the fast Rust implementation. It is written to be
independent of it and literal to docs/theory/film.md, not fast:

* the pressure gradient p'(Z) outside the core is found, at every axial point, by a bracketing
  root finder (``brentq``) applied to the once-integrated Reynolds equation (5.2) exactly as
  docs/theory/film.md §5 writes it (no reduction to a cubic, no closed-form axial integral);
* the axial load per unit circumferential length, W(φ) = ∫₀^{L/2} p dZ, uses the identity
  ∫₀^{L/2} p dZ = −∫₀^{L/2} Z p' dZ of docs/theory/film.md (6.1) (it is p(L/2) = 0 plus an
  integration by parts) and adaptive ``quad``, split at the core border Z_C of (5.3);
* the circumferential integrals of the force use adaptive ``quad`` over the exact squeezed arc
  |φ − φ_v| < π/2, split at the angles where Z_C = L_D/2 (where W(φ) has a kink).

Run ``python tests/reference/film_reference.py`` (from the repository root) to regenerate
``tests/data/film_force_reference.json`` (about 50 s).

Accuracy. Each case is evaluated at two tolerance levels (FINE, COARSE); the stored
``estimated_rel_error`` is their difference, floored at 1e-12 for the MR models (1e-14 for a
Newtonian film). During development W(φ) was compared with a 30-digit mpmath evaluation of the
same equations (agreement 1e-15 typically, a few 1e-12 at worst next to a kink angle) and the
circumferential quad with a t³-graded composite Gauss-Legendre rule (agreement ~1e-15), so the
stored forces are good to about 1e-12 relative or better.

Units are SI throughout: metres, m/s, ampere, newton.
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.integrate import IntegrationWarning, quad
from scipy.optimize import brentq

MODELS = ("newtonian", "bingham", "biviscous")

#: Article parameters (docs/theory/rotor.md §2), SI units. R_D = D/2.
ARTICLE_PARAMS: dict[str, float] = {
    "R_D": 0.075,
    "L_D": 0.05,
    "c": 1e-3,
    "eta": 0.1,
    "eta_C": 3000.0,
    "k_y": 20e3,
    "n_y": 1.1,
    "mu_MR": 5.0,
    "k_B": 60.0,
    "mu_0": 4.0 * math.pi * 1e-7,
}

# Tolerances of the default ("fine") evaluation and of the coarser one used to estimate its
# error. The axial integral is kept tighter than the circumferential one so that the outer
# quadrature does not see the inner one's noise.
FINE = {"epsrel_phi": 1e-12, "epsrel_z": 1e-13}
COARSE = {"epsrel_phi": 1e-10, "epsrel_z": 1e-11}

_QUAD_LIMIT = 500


# --------------------------------------------------------------------------------------------
# Local film quantities (docs/theory/film.md §1–§5)
# --------------------------------------------------------------------------------------------


def film_thickness(p: dict, yd: float, zd: float, phi: float) -> float:
    """h = c − y_D cos φ − z_D sin φ (docs/theory/film.md §1)."""
    return p["c"] - yd * math.cos(phi) - zd * math.sin(phi)


def film_thickness_rate(vyd: float, vzd: float, phi: float) -> float:
    """ḣ = −ẏ_D cos φ − ż_D sin φ (docs/theory/film.md §1)."""
    return -vyd * math.cos(phi) - vzd * math.sin(phi)


def yield_stress(p: dict, current_a: float, h: float) -> float:
    """τ_y = k_y B^(n_y) with B = k_B μ_0 μ_MR I / h (docs/theory/film.md §3)."""
    b = p["k_B"] * p["mu_0"] * p["mu_MR"] * current_a / h
    if b == 0.0:
        return 0.0
    return p["k_y"] * abs(b) ** p["n_y"]


def knee_stress(p: dict, tau_y: float) -> float:
    """τ_C = τ_y η_C / (η_C − η): continuity of the biviscous flow curve
    (docs/theory/film.md §4)."""
    return tau_y * p["eta_C"] / (p["eta_C"] - p["eta"])


def core_border(p: dict, tau_c: float, h: float, hdot: float) -> float:
    """Z_C = −τ_C h² / (6 η_C ḣ), docs/theory/film.md (5.3). Only meaningful for ḣ < 0."""
    return -tau_c * h * h / (6.0 * p["eta_C"] * hdot)


def integrated_reynolds_outer(
    dp: float, h: float, tau_y: float, tau_c: float, eta: float, eta_c: float
) -> float:
    """Left-hand side of docs/theory/film.md (5.2) after one integration in Z (no constant, by
    symmetry):

        (h³ p' + 3 h² τ_y + 8 τ_C³/p'² − 12 τ_y τ_C²/p'²)/η − 8 τ_C³/(η_C p'²)

    written term by term as in docs/theory/film.md (5.2). ``eta_c = math.inf`` gives the Bingham
    limit.
    """
    dp2 = dp * dp
    bracket = h**3 * dp + 3.0 * h * h * tau_y + 8.0 * tau_c**3 / dp2 - 12.0 * tau_y * tau_c**2 / dp2
    core_term = 0.0 if math.isinf(eta_c) else 8.0 * tau_c**3 / (eta_c * dp2)
    return bracket / eta - core_term


def dpdz_outer(
    p: dict, h: float, hdot: float, z: float, tau_y: float, tau_c: float, eta_c: float
) -> float:
    """p'(Z) for Z > Z_C: the root below p'_C = −2 τ_C / h (docs/theory/film.md (5.3)) of

        integrated_reynolds_outer(p') = 12 ḣ Z        (docs/theory/film.md (5.2), integrated once)

    found with ``brentq``. On (−∞, p'_C] the left-hand side is increasing and concave, so the
    bracket [lo, p'_C] with a sign change contains exactly one root.
    """
    eta = p["eta"]
    target = 12.0 * hdot * z
    dp_c = -2.0 * tau_c / h

    def f(dp: float) -> float:
        return integrated_reynolds_outer(dp, h, tau_y, tau_c, eta, eta_c) - target

    f_hi = f(dp_c)
    if f_hi <= 0.0:
        # Z is so close to Z_C that the root is p'_C to within round-off.
        return dp_c
    # The left-hand side is ≤ (h³ p' + 3 h² τ_y)/η (the other terms are ≤ 0), so this start is
    # at or left of the root; widen until the sign changes.
    lo = min((12.0 * eta * hdot * z - 3.0 * h * h * tau_y) / h**3, dp_c) - abs(dp_c) - 1.0
    while f(lo) >= 0.0:
        lo = 2.0 * lo
    return brentq(f, lo, dp_c, xtol=1e-300, rtol=4.0 * np.finfo(float).eps, maxiter=500)


# --------------------------------------------------------------------------------------------
# Axial integral W(φ) = ∫₀^{L/2} p dZ = −∫₀^{L/2} Z p' dZ
# --------------------------------------------------------------------------------------------


def _quad(fun, a: float, b: float, epsrel: float, points=None) -> tuple[float, float]:
    with warnings.catch_warnings():
        # Round-off warnings near the requested precision are expected; the error is estimated
        # separately by comparing two tolerance levels.
        warnings.simplefilter("ignore", IntegrationWarning)
        val, err = quad(fun, a, b, epsabs=0.0, epsrel=epsrel, limit=_QUAD_LIMIT, points=points)
    return val, err


def _quad_outer_region(fun, z0: float, z1: float, epsrel: float) -> float:
    """∫_{z0}^{z1} fun(Z) dZ with Z = z0 + (z1 − z0) u², u ∈ [0, 1].

    Just beyond the core border (Z_C, or 0 in the Bingham limit) p' − p'_C grows like
    √(Z − z0), because the left-hand side of (5.2) is nearly flat at p'_C (exactly flat for
    Bingham). The substitution makes the integrand smooth in u, so quad converges quickly.
    """
    span = z1 - z0

    def integrand(u: float) -> float:
        return fun(z0 + span * u * u) * 2.0 * span * u

    return _quad(integrand, 0.0, 1.0, epsrel)[0]


def axial_load(
    p: dict,
    current_a: float,
    yd: float,
    zd: float,
    vyd: float,
    vzd: float,
    phi: float,
    model: str = "biviscous",
    epsrel_z: float = FINE["epsrel_z"],
) -> float:
    """W(φ) = ∫₀^{L/2} p dZ (docs/theory/film.md (6.1)), zero where ḣ ≥ 0 (cavitation).

    newtonian: p' = 12 η ḣ Z / h³ everywhere (τ_y = 0).
    biviscous: (5.1) for Z ≤ Z_C, i.e. p' = 12 η_C ḣ Z / h³; (5.2) beyond Z_C (root finder).
    bingham:   η_C → ∞, τ_C = τ_y, Z_C → 0: (5.2) with η_C = ∞ for all Z > 0.
    With τ_y = 0 (I = 0) both MR models reduce to the Newtonian one (docs/theory/film.md §7).
    """
    if model not in MODELS:
        raise ValueError(f"unknown film model {model!r}; expected one of {MODELS}")
    h = film_thickness(p, yd, zd, phi)
    hdot = film_thickness_rate(vyd, vzd, phi)
    if hdot >= 0.0:
        return 0.0
    half = 0.5 * p["L_D"]
    eta = p["eta"]

    def newtonian_integrand(z: float) -> float:
        return -z * (12.0 * eta * hdot * z / h**3)

    tau_y = 0.0 if model == "newtonian" else yield_stress(p, current_a, h)
    if tau_y == 0.0:
        return _quad(newtonian_integrand, 0.0, half, epsrel_z)[0]

    if model == "bingham":
        tau_c = tau_y

        def bingham_integrand(z: float) -> float:
            return -z * dpdz_outer(p, h, hdot, z, tau_y, tau_c, math.inf)

        return _quad_outer_region(bingham_integrand, 0.0, half, epsrel_z)

    # biviscous
    eta_c = p["eta_C"]
    tau_c = knee_stress(p, tau_y)
    z_c = core_border(p, tau_c, h, hdot)

    def core_integrand(z: float) -> float:
        return -z * (12.0 * eta_c * hdot * z / h**3)  # docs/theory/film.md (5.1) integrated once

    def outer_integrand(z: float) -> float:
        return -z * dpdz_outer(p, h, hdot, z, tau_y, tau_c, eta_c)

    if z_c >= half:
        return _quad(core_integrand, 0.0, half, epsrel_z)[0]
    w_core = _quad(core_integrand, 0.0, z_c, epsrel_z)[0]
    w_outer = _quad_outer_region(outer_integrand, z_c, half, epsrel_z)
    return w_core + w_outer


# --------------------------------------------------------------------------------------------
# Circumferential integral
# --------------------------------------------------------------------------------------------


def squeezed_arc(vyd: float, vzd: float) -> tuple[float, float, float]:
    """(φ_v, start, end) of the squeezed half circle |φ − φ_v| < π/2 (docs/theory/film.md §2)."""
    phi_v = math.atan2(vzd, vyd)
    return phi_v, phi_v - 0.5 * math.pi, phi_v + 0.5 * math.pi


def kink_angles(
    p: dict,
    current_a: float,
    yd: float,
    zd: float,
    vyd: float,
    vzd: float,
    model: str = "biviscous",
    n_scan: int = 20001,
) -> list[float]:
    """Angles of the squeezed arc where Z_C = L_D/2 (biviscous model only).

    There W(φ) has a kink: on the outer side the core fills the whole damper. Z_C > L/2 is
    equivalent to q(φ) = τ_C h² + 3 η_C ḣ L_D > 0 (since ḣ < 0), a smooth function that is
    finite at the arc ends, so the roots of q are scanned on a fine grid and refined by brentq.
    """
    if model != "biviscous" or current_a == 0.0:
        return []
    _, a, b = squeezed_arc(vyd, vzd)

    def q(phi: float) -> float:
        h = film_thickness(p, yd, zd, phi)
        hdot = film_thickness_rate(vyd, vzd, phi)
        tau_c = knee_stress(p, yield_stress(p, current_a, h))
        return tau_c * h * h + 3.0 * p["eta_C"] * hdot * p["L_D"]

    grid = np.linspace(a, b, n_scan)
    vals = [q(x) for x in grid]
    roots = []
    for i in range(n_scan - 1):
        if vals[i] == 0.0:
            roots.append(float(grid[i]))
        elif vals[i] * vals[i + 1] < 0.0:
            roots.append(brentq(q, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15, maxiter=500))
    return roots


def film_force(
    p: dict,
    current_a: float,
    yd: float,
    zd: float,
    vyd: float,
    vzd: float,
    model: str = "biviscous",
    epsrel_phi: float = FINE["epsrel_phi"],
    epsrel_z: float = FINE["epsrel_z"],
) -> tuple[float, float]:
    """(F_y, F_z) of ONE damper on the journal (docs/theory/film.md (9.1)):

        F_y = −2 R_D ∫ W(φ) cos φ dφ,   F_z = −2 R_D ∫ W(φ) sin φ dφ

    over the squeezed arc only (W = 0 where ḣ ≥ 0), with W(φ) = ∫₀^{L/2} p dZ.

    ``p`` holds the docs/theory/rotor.md §2 damper parameters (see ``ARTICLE_PARAMS``),
    ``current_a`` the coil current I in A, (yd, zd) the journal centre in m and (vyd, vzd) its
    velocity in m/s.
    ``model`` is "newtonian", "bingham" or "biviscous".
    """
    if model not in MODELS:
        raise ValueError(f"unknown film model {model!r}; expected one of {MODELS}")
    if vyd == 0.0 and vzd == 0.0:
        return 0.0, 0.0
    phi_v, a, b = squeezed_arc(vyd, vzd)
    cache: dict[float, float] = {}

    def w(phi: float) -> float:
        if phi not in cache:
            cache[phi] = axial_load(p, current_a, yd, zd, vyd, vzd, phi, model, epsrel_z)
        return cache[phi]

    inner = [x for x in kink_angles(p, current_a, yd, zd, vyd, vzd, model) if a < x < b]
    points = sorted(set(inner + [phi_v]))
    iy = _quad(lambda phi: w(phi) * math.cos(phi), a, b, epsrel_phi, points)[0]
    iz = _quad(lambda phi: w(phi) * math.sin(phi), a, b, epsrel_phi, points)[0]
    return -2.0 * p["R_D"] * iy, -2.0 * p["R_D"] * iz


def film_force_with_error(
    p: dict,
    current_a: float,
    yd: float,
    zd: float,
    vyd: float,
    vzd: float,
    model: str = "biviscous",
) -> tuple[float, float, float]:
    """(F_y, F_z, estimated relative error) of the FINE evaluation.

    The estimate is |F_fine − F_coarse| / |F_fine| (pessimistic: it is the error of the coarse
    level), floored by the round-off of the model: 1e-14 for a Newtonian film, 1e-12 when the
    MR equation (5.2) is used. Near the knee p'_C the terms of (5.2) cancel to a fraction η/η_C of
    their size; compared with a 30-digit mpmath evaluation, W(φ) is good to about 1e-15
    relative at most angles and to a few 1e-12 at worst, right next to a kink angle.
    """
    fy, fz = film_force(p, current_a, yd, zd, vyd, vzd, model, **FINE)
    gy, gz = film_force(p, current_a, yd, zd, vyd, vzd, model, **COARSE)
    norm = math.hypot(fy, fz)
    rel = math.hypot(fy - gy, fz - gz) / norm if norm > 0.0 else 0.0
    floor = 1e-14 if model == "newtonian" or current_a == 0.0 else 1e-12
    return fy, fz, max(rel, floor)


# --------------------------------------------------------------------------------------------
# Closed form used to check this code itself (the classical π film, docs/theory/film.md §7)
# --------------------------------------------------------------------------------------------


def circular_orbit_newtonian(p: dict, e: float, omega: float) -> tuple[float, float]:
    """Classical short-bearing π-film forces for a centred circular orbit.

    Journal at (e, 0) moving with (0, e ω): F_radial = F_y and F_tangential = F_z with

        F_r = −(η R L³ ω / c²) · 2 ε² / (1 − ε²)²
        F_t = −(η R L³ ω / c²) · π ε / (2 (1 − ε²)^{3/2}),   ε = e / c.
    """
    eps = e / p["c"]
    scale = p["eta"] * p["R_D"] * p["L_D"] ** 3 * omega / p["c"] ** 2
    f_r = -scale * 2.0 * eps**2 / (1.0 - eps**2) ** 2
    f_t = -scale * math.pi * eps / (2.0 * (1.0 - eps**2) ** 1.5)
    return f_r, f_t


# --------------------------------------------------------------------------------------------
# Reference cases
# --------------------------------------------------------------------------------------------


def _polar(r: float, deg: float) -> tuple[float, float]:
    return r * math.cos(math.radians(deg)), r * math.sin(math.radians(deg))


def reference_cases() -> list[dict]:
    """About 25 cases: (model, I, position, velocity) plus three closed-form circular orbits."""
    c = ARTICLE_PARAMS["c"]
    cases: list[dict] = []

    def add(label, model, current, pos, vel):
        cases.append(
            {
                "label": label,
                "model": model,
                "current_a": current,
                "yd_m": pos[0],
                "zd_m": pos[1],
                "vyd_m_s": vel[0],
                "vzd_m_s": vel[1],
            }
        )

    # Centred journal, v = (0.01, 0): the sample of the report, every model and current.
    for model in ("biviscous", "bingham"):
        for current in (0.0, 0.05, 0.2, 0.5, 1.0):
            add("centred, v=(0.01,0)", model, current, (0.0, 0.0), (0.01, 0.0))
    add("centred, v=(0.01,0)", "newtonian", 0.0, (0.0, 0.0), (0.01, 0.0))
    # Biviscous regimes: core fills the damper / kinks near the arc ends / mostly outer flow.
    add("centred, slow: core everywhere", "biviscous", 1.0, (0.0, 0.0), (1e-5, 0.0))
    add(
        "centred, kinks inside the arc",
        "biviscous",
        1.0,
        (0.0, 0.0),
        _polar(1e-4, 130.0),
    )
    add("eccentric, tangential velocity", "biviscous", 0.2, (0.4 * c, 0.0), (0.0, 0.05))
    add(
        "eccentric 0.8c, misaligned v",
        "biviscous",
        1.0,
        _polar(0.8 * c, 30.0),
        (-0.1, 0.2),
    )
    add("eccentric, fast", "biviscous", 0.5, (0.0, -0.5 * c), _polar(0.5, 200.0))
    add(
        "eccentric, slow misaligned",
        "biviscous",
        1.0,
        (-0.6 * c, 0.3 * c),
        (0.001, -0.002),
    )
    add(
        "eccentric 0.73c, very slow",
        "biviscous",
        0.05,
        (0.2 * c, -0.7 * c),
        (1e-5, 3e-5),
    )
    # Bingham at eccentric positions.
    add("eccentric, misaligned", "bingham", 0.5, (0.5 * c, 0.2 * c), (0.0, -0.02))
    add(
        "eccentric 0.8c, very slow",
        "bingham",
        1.0,
        _polar(0.8 * c, 120.0),
        _polar(1e-5, 45.0),
    )
    # Newtonian at eccentric positions.
    add("eccentric 0.8c, tangential", "newtonian", 0.0, (0.8 * c, 0.0), (0.0, 0.1))
    add("eccentric 0.5c, fast", "newtonian", 0.0, _polar(0.5 * c, 225.0), (0.3, -0.1))
    add("eccentric, very slow", "newtonian", 0.0, (-0.2 * c, 0.6 * c), (1e-5, 0.0))
    # Centred circular orbits, Newtonian: closed form known (see circular_orbit_newtonian).
    for eps, omega in ((0.2, 100.0), (0.5, 200.0), (0.8, 150.0)):
        e = eps * c
        add(
            f"circular orbit eps={eps}, omega={omega}",
            "newtonian",
            0.0,
            (e, 0.0),
            (0.0, e * omega),
        )
        cases[-1]["closed_form"] = {"eps": eps, "omega_rad_s": omega}
    return cases


def generate(path: Path) -> list[dict]:
    """Evaluate every reference case (fine and coarse) and write them as JSON to ``path``."""
    p = ARTICLE_PARAMS
    out = []
    t_start = time.perf_counter()
    for case in reference_cases():
        t0 = time.perf_counter()
        fy, fz, rel = film_force_with_error(
            p,
            case["current_a"],
            case["yd_m"],
            case["zd_m"],
            case["vyd_m_s"],
            case["vzd_m_s"],
            case["model"],
        )
        row = dict(case)
        row.update({"fy_n": fy, "fz_n": fz, "estimated_rel_error": rel})
        if "closed_form" in case:
            e = case["yd_m"]
            f_r, f_t = circular_orbit_newtonian(p, e, case["closed_form"]["omega_rad_s"])
            row["closed_form"] = dict(case["closed_form"], fy_n=f_r, fz_n=f_t)
        out.append(row)
        print(
            f"{case['model']:9s} I={case['current_a']:4.2f} A  {case['label']:40s} "
            f"F=({fy: .12e}, {fz: .12e}) N  rel.err~{rel:.1e}  {time.perf_counter() - t0:5.1f} s",
            flush=True,
        )
    # A plain list of cases, as the tests expect; the parameters are ARTICLE_PARAMS and the
    # tolerances FINE / COARSE of this module.
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"total {time.perf_counter() - t_start:.1f} s")
    return out


if __name__ == "__main__":
    default = Path(__file__).resolve().parents[1] / "data" / "film_force_reference.json"
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else default
    t = time.perf_counter()
    generate(target)
    print(f"wrote {target} in {time.perf_counter() - t:.1f} s")
