"""Plain SciPy baseline of the whole rotor model (docs/theory/rotor.md, film.md, schedules.md).

This is the program a user would write without ``mrsfd``: ``scipy.integrate.solve_ivp`` on the
state x = (y, z, ẏ, ż, y_D, z_D). The journal is massless, so its velocity (ẏ_D, ż_D) is not a
state: inside the right-hand side it is solved from the two first-order journal equations of
docs/theory/rotor.md §3 with ``scipy.optimize.root`` (warm-started from the previous call).

The film force of one damper (docs/theory/film.md) is vectorised but deliberately plain:

* circumferentially, Gauss-Legendre over the squeezed half circle |φ − φ_v| < π/2, split at the
  angles where Z_C = L_D/2 (a kink of W(φ)); each piece is halved and each half graded as t³
  toward its outer end, which absorbs the square-root edges of W(φ);
* axially, W(φ) = ∫₀^{L/2} p dZ = −∫₀^{L/2} Z p' dZ (docs/theory/film.md (6.1)) with
  Gauss-Legendre on the core [0, Z_C] (docs/theory/film.md (5.1)) and on [Z_C, L/2] in u with
  Z = Z_C + (L/2 − Z_C) u², where p' is the root below p'_C (docs/theory/film.md (5.3)) of the
  once-integrated equation (5.2), found by a vectorised Newton iteration started left of the
  root (the left-hand side of (5.2) is increasing and concave there, so the iterates rise
  monotonically to the root).

It is slow and meant as a benchmark baseline and a second opinion, not as the implementation.

CLI (from the repository root)::

    python benchmarks/scipy_baseline.py --span 0.02 --current 1.0
    python benchmarks/scipy_baseline.py --check-film      # baseline film force vs the reference
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, root

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "reference"))

from film_reference import ARTICLE_PARAMS, film_force

#: Rotor data (docs/theory/rotor.md §2), SI units.
ROTOR = {
    "m": 250.0,
    "k": 13e6,
    "k_D": 8e6,
    "b_P": 10.0,
    "b_M": 3e-5 * 13e6,  # b_M = η_M k, η_M = 0.00003 s
    "e_T": 50e-6,
    "g": 9.81,
}

#: Speed schedule (docs/theory/schedules.md §1).
SPEED = {"omega_1": 150.0, "omega_2": 250.0, "t_0": 10.2, "t_a": 1.0}


# --------------------------------------------------------------------------------------------
# Speed and current (docs/theory/schedules.md)
# --------------------------------------------------------------------------------------------


def speed(t: float, s: dict = SPEED) -> tuple[float, float, float]:
    """(ϑ, ω, ω̇) at time t: ω = ω_1 until t_0, then the 1 − cos run-up of
    docs/theory/schedules.md §1 to ω_2 over t_a. ϑ = ∫₀ᵗ ω dt with ϑ(0) = 0, in closed form."""
    w1, w2, t0, ta = s["omega_1"], s["omega_2"], s["t_0"], s["t_a"]
    dw = w2 - w1
    if t <= t0:
        return w1 * t, w1, 0.0
    if t <= t0 + ta:
        x = math.pi * (t - t0) / ta
        theta = w1 * t + 0.5 * dw * ((t - t0) - ta / math.pi * math.sin(x))
        return (
            theta,
            w1 + 0.5 * dw * (1.0 - math.cos(x)),
            0.5 * dw * math.pi / ta * math.sin(x),
        )
    theta_end = w1 * (t0 + ta) + 0.5 * dw * ta
    return theta_end + w2 * (t - t0 - ta), w2, 0.0


def current_schedule(current) -> tuple[Callable[[float], float], list[float]]:
    """I(t) and its kink times from ``current``:

    * a number: constant current in A;
    * a pair (T, ΔT): 1 A, then a linear drop to 0 A starting at T and lasting ΔT
      (docs/theory/schedules.md §3; ΔT = 0 is a sudden switch-off);
    * a callable I(t) (no kinks declared).
    """
    if callable(current):
        return current, []
    if isinstance(current, (tuple, list)):
        t_drop, dt_drop = float(current[0]), float(current[1])

        def drop(t: float) -> float:
            if t < t_drop:
                return 1.0
            if t >= t_drop + dt_drop:
                return 0.0
            return 1.0 - (t - t_drop) / dt_drop

        return drop, [t_drop, t_drop + dt_drop]
    value = float(current)
    return (lambda t: value), []


# --------------------------------------------------------------------------------------------
# Vectorised film force (docs/theory/film.md)
# --------------------------------------------------------------------------------------------


def _yield_and_knee(p: dict, current_a: float, h: np.ndarray, model: str):
    """τ_y = k_y B^(n_y), B = k_B μ_0 μ_MR I / h, and τ_C (= τ_y η_C/(η_C − η), or τ_y for
    Bingham, or 0 for Newtonian)."""
    if model == "newtonian" or current_a == 0.0:
        zero = np.zeros_like(h)
        return zero, zero
    b = p["k_B"] * p["mu_0"] * p["mu_MR"] * abs(current_a) / h
    tau_y = p["k_y"] * b ** p["n_y"]
    if model == "bingham":
        return tau_y, tau_y
    return tau_y, tau_y * p["eta_C"] / (p["eta_C"] - p["eta"])


def _outer_gradient(p, h, hdot, z, tau_y, tau_c, eta_c, max_iter=200):
    """Vectorised root p' < p'_C of  (h³p' + 3h²τ_y + 8τ_C³/p'² − 12τ_yτ_C²/p'²)/η
    − 8τ_C³/(η_C p'²) = 12 ḣ Z   (docs/theory/film.md (5.2) integrated once), by Newton from the
    left."""
    eta = p["eta"]
    inv_eta_c = 0.0 if math.isinf(eta_c) else 1.0 / eta_c
    a3 = (8.0 * tau_c**3 - 12.0 * tau_y * tau_c**2) / eta - 8.0 * tau_c**3 * inv_eta_c
    rhs = 12.0 * hdot * z
    dp_c = -2.0 * tau_c / h
    # (h³p' + 3h²τ_y)/η bounds the left-hand side from above: this start is left of the root.
    x = np.minimum((12.0 * eta * hdot * z - 3.0 * h * h * tau_y) / h**3, dp_c)
    for _ in range(max_iter):
        f = (h**3 * x + 3.0 * h * h * tau_y) / eta + a3 / (x * x) - rhs
        df = h**3 / eta - 2.0 * a3 / x**3
        step = f / df
        x = np.minimum(x - step, dp_c)
        # From the left every exact step is an increase and the convergence is quadratic, so
        # a step below 1e-10 leaves an error far below it. A non-negative step (f ≥ 0) means
        # the round-off floor of (5.2) near the knee (its terms cancel there) has been reached.
        if np.all((step >= 0.0) | (-step <= 1e-10 * np.abs(x))):
            break
    return x


def _kink_angles(p, current_a, yd, zd, vyd, vzd, model, a, b, n_scan=721):
    """Angles in (a, b) where Z_C = L_D/2, i.e. roots of τ_C h² + 3 η_C ḣ L_D (biviscous)."""
    if model != "biviscous" or current_a == 0.0:
        return []

    def q(phi):
        h = p["c"] - yd * np.cos(phi) - zd * np.sin(phi)
        hdot = -vyd * np.cos(phi) - vzd * np.sin(phi)
        _, tau_c = _yield_and_knee(p, current_a, np.asarray(h, dtype=float), model)
        return tau_c * h * h + 3.0 * p["eta_C"] * hdot * p["L_D"]

    grid = np.linspace(a, b, n_scan)
    vals = q(grid)
    idx = np.nonzero(vals[:-1] * vals[1:] < 0.0)[0]
    return [brentq(lambda x: float(q(x)), grid[i], grid[i + 1], xtol=1e-14) for i in idx]


@dataclass
class FilmRule:
    """Quadrature orders of the baseline film force."""

    n_phi: int = 16  # Gauss nodes per graded half-piece of the squeezed arc
    n_z: int = 12  # Gauss nodes on the core and on the outer region


def film_force_vec(
    p: dict,
    current_a: float,
    yd: float,
    zd: float,
    vyd: float,
    vzd: float,
    model: str = "biviscous",
    rule: FilmRule | None = None,
) -> tuple[float, float]:
    """(F_y, F_z) of ONE damper, F = −2 R_D ∫ W(φ) (cos φ, sin φ) dφ (docs/theory/film.md (8.1)),
    by fixed Gauss rules (see the module docstring)."""
    rule = rule or FilmRule()
    if vyd == 0.0 and vzd == 0.0:
        return 0.0, 0.0
    phi_v = math.atan2(vzd, vyd)
    a, b = phi_v - 0.5 * math.pi, phi_v + 0.5 * math.pi
    breaks = [a, *_kink_angles(p, current_a, yd, zd, vyd, vzd, model, a, b), b]

    xg, wg = np.polynomial.legendre.leggauss(rule.n_phi)
    t, wt = 0.5 * (xg + 1.0), 0.5 * wg
    phis, wphi = [], []
    for lo, hi in itertools.pairwise(breaks):
        mid = 0.5 * (lo + hi)
        for edge in (lo, hi):  # φ = edge + (mid − edge) t³
            phis.append(edge + (mid - edge) * t**3)
            wphi.append(wt * abs(mid - edge) * 3.0 * t**2)
    phi = np.concatenate(phis)
    wphi = np.concatenate(wphi)

    h = p["c"] - yd * np.cos(phi) - zd * np.sin(phi)
    hdot = -vyd * np.cos(phi) - vzd * np.sin(phi)
    sq = hdot < 0.0  # cavitation: only ḣ < 0 carries pressure
    phi, wphi, h, hdot = phi[sq], wphi[sq], h[sq], hdot[sq]
    tau_y, tau_c = _yield_and_knee(p, current_a, h, model)
    half = 0.5 * p["L_D"]

    xz, wz = np.polynomial.legendre.leggauss(rule.n_z)
    u, wu = 0.5 * (xz + 1.0), 0.5 * wz  # on [0, 1]

    if model == "newtonian" or current_a == 0.0:
        z = half * u[None, :]
        dp = 12.0 * p["eta"] * hdot[:, None] * z / h[:, None] ** 3
        w = -(z * dp * half * wu[None, :]).sum(axis=1)
    else:
        if model == "bingham":
            eta_c, z_c = math.inf, np.zeros_like(h)
        else:
            eta_c = p["eta_C"]
            # docs/theory/film.md (5.3)
            z_c = np.minimum(-tau_c * h * h / (6.0 * eta_c * hdot), half)
        # Core, docs/theory/film.md (5.1): p' = 12 η_C ḣ Z / h³ on [0, Z_C].
        w = np.zeros_like(h)
        if model == "biviscous":
            z = z_c[:, None] * u[None, :]
            dp = 12.0 * eta_c * hdot[:, None] * z / h[:, None] ** 3
            w -= (z * dp * z_c[:, None] * wu[None, :]).sum(axis=1)
        # Outer region, docs/theory/film.md (5.2), Z = Z_C + (L/2 − Z_C) u².
        span = half - z_c
        out = span > 0.0
        if np.any(out):
            zc_o, sp_o = z_c[out][:, None], span[out][:, None]
            z = zc_o + sp_o * u[None, :] ** 2
            jac = sp_o * 2.0 * u[None, :] * wu[None, :]
            bcast = np.ones_like(z)
            dp = _outer_gradient(
                p,
                h[out][:, None] * bcast,
                hdot[out][:, None] * bcast,
                z,
                tau_y[out][:, None] * bcast,
                tau_c[out][:, None] * bcast,
                eta_c,
            )
            w[out] -= (z * dp * jac).sum(axis=1)
    fy = -2.0 * p["R_D"] * np.sum(w * np.cos(phi) * wphi)
    fz = -2.0 * p["R_D"] * np.sum(w * np.sin(phi) * wphi)
    return float(fy), float(fz)


# --------------------------------------------------------------------------------------------
# Rotor equations (docs/theory/rotor.md §3)
# --------------------------------------------------------------------------------------------


@dataclass
class BaselineResult:
    """Output of :func:`simulate`: times (s), states (6 × n: y, z, ẏ, ż, y_D, z_D in m, m/s),
    the radial displacement √(y² + z²) of the disc centre (m) and the work counters."""

    t: np.ndarray
    x: np.ndarray
    radial: np.ndarray
    n_rhs: int = 0
    n_film: int = 0
    wall_s: float = 0.0
    messages: list[str] = field(default_factory=list)


class RotorRHS:
    """Right-hand side of docs/theory/rotor.md §3 with the journal velocity solved inside."""

    def __init__(self, psi_deg, current, model="biviscous", rule=None, p=ARTICLE_PARAMS):
        self.p = p
        self.psi = math.radians(psi_deg)
        self.current, self.current_kinks = current_schedule(current)
        self.model = model
        self.rule = rule or FilmRule()
        self.v_guess = np.zeros(2)
        self.n_rhs = 0
        self.n_film = 0

    def film(self, current_a, yd, zd, vyd, vzd):
        self.n_film += 1
        return film_force_vec(self.p, current_a, yd, zd, vyd, vzd, self.model, self.rule)

    def journal_velocity(self, t, x, omega):
        """(ẏ_D, ż_D) from the journal equations of docs/theory/rotor.md §3:

        b_M (ẏ_D − ẏ) + k (y_D − y) + 2 k_D y_D − ω b_M (z − z_D) = 2 F_y
        b_M (ż_D − ż) + k (z_D − z) + 2 k_D z_D + ω b_M (y − y_D) = 2 F_z + m g
        """
        r = ROTOR
        y, z, vy, vz, yd, zd = x
        b_m, k, k_d = r["b_M"], r["k"], r["k_D"]
        i_t = self.current(t)
        # Everything but the film force and b_M times the journal velocity.
        sy = -b_m * vy + k * (yd - y) + 2.0 * k_d * yd - omega * b_m * (z - zd)
        sz = -b_m * vz + k * (zd - z) + 2.0 * k_d * zd + omega * b_m * (y - yd) - r["m"] * r["g"]

        def residual(v):
            fy, fz = self.film(i_t, yd, zd, v[0], v[1])
            return [b_m * v[0] + sy - 2.0 * fy, b_m * v[1] + sz - 2.0 * fz]

        sol = root(residual, self.v_guess, method="hybr", options={"xtol": 1e-12})
        # hybr's test is relative in the velocity, which cannot be met when the journal is
        # almost at rest (v ~ 0): then accept a residual at the round-off of the force balance.
        tol = 1e-10 * (abs(sy) + abs(sz) + r["m"] * r["g"])
        if not sol.success and np.max(np.abs(sol.fun)) > tol:
            hint = (
                " The Bingham film keeps a finite (yield) force as the journal velocity tends to"
                " 0, so a journal that should stick has no velocity solving the balance; use"
                " the biviscous model."
                if self.model == "bingham"
                else ""
            )
            raise RuntimeError(
                f"journal velocity solve failed at t = {t}: {sol.message} "
                f"(residual {np.max(np.abs(sol.fun)):.3e} N > {tol:.3e} N).{hint}"
            )
        self.v_guess = sol.x
        return sol.x

    def __call__(self, t, x):
        """ẋ for x = (y, z, ẏ, ż, y_D, z_D): the disc equations of docs/theory/rotor.md §3 and the
        journal velocity."""
        self.n_rhs += 1
        r = ROTOR
        m, k, b_p, b_m, e_t, g = r["m"], r["k"], r["b_P"], r["b_M"], r["e_T"], r["g"]
        theta, omega, omega_dot = speed(t)
        y, z, vy, vz, yd, zd = x
        vyd, vzd = self.journal_velocity(t, x, omega)
        ang = theta + self.psi
        ay = (
            m * e_t * (omega**2 * math.cos(ang) + omega_dot * math.sin(ang))
            - (b_p + b_m) * vy
            + b_m * vyd
            - k * (y - yd)
            - omega * b_m * (z - zd)
        ) / m
        az = (
            m * e_t * (omega**2 * math.sin(ang) - omega_dot * math.cos(ang))
            - m * g
            - (b_p + b_m) * vz
            + b_m * vzd
            - k * (z - zd)
            + omega * b_m * (y - yd)
        ) / m
        return np.array([vy, vz, ay, az, vyd, vzd])


def static_state() -> np.ndarray:
    """Static position (docs/theory/rotor.md §4): y = y_D = z_D = 0, z = −m g / k, at rest."""
    return np.array([0.0, -ROTOR["m"] * ROTOR["g"] / ROTOR["k"], 0.0, 0.0, 0.0, 0.0])


def simulate(
    t_span,
    x0=None,
    psi_deg: float = 0.0,
    current=1.0,
    method: str = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-12,
    model: str = "biviscous",
    rule: FilmRule | None = None,
    max_step: float = np.inf,
) -> BaselineResult:
    """Integrate docs/theory/rotor.md §3 from t_span[0] to t_span[1] with ``solve_ivp``.

    The kinks of the speed (t_0, t_0 + t_a) and current schedules inside t_span are integration
    break points (the integration restarts there). ``current`` is a constant (A), a pair
    (T, ΔT) for the linear drop from 1 A, or a callable I(t).
    """
    x0 = static_state() if x0 is None else np.asarray(x0, dtype=float)
    rhs = RotorRHS(psi_deg, current, model, rule)
    t_start, t_end = float(t_span[0]), float(t_span[1])
    kinks = [SPEED["t_0"], SPEED["t_0"] + SPEED["t_a"], *rhs.current_kinks]
    edges = [t_start, *sorted(tk for tk in set(kinks) if t_start < tk < t_end), t_end]
    ts, xs, messages = [], [], []
    wall = time.perf_counter()
    x = x0
    for a, b in itertools.pairwise(edges):
        sol = solve_ivp(rhs, (a, b), x, method=method, rtol=rtol, atol=atol, max_step=max_step)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on [{a}, {b}]: {sol.message}")
        messages.append(sol.message)
        ts.append(sol.t if not ts else sol.t[1:])
        xs.append(sol.y if not xs else sol.y[:, 1:])
        x = sol.y[:, -1]
    t = np.concatenate(ts)
    states = np.concatenate(xs, axis=1)
    return BaselineResult(
        t=t,
        x=states,
        radial=np.hypot(states[0], states[1]),
        n_rhs=rhs.n_rhs,
        n_film=rhs.n_film,
        wall_s=time.perf_counter() - wall,
        messages=messages,
    )


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------


def _check_film(rule: FilmRule) -> None:
    c = ARTICLE_PARAMS["c"]
    states = [
        (0.0, 0.0, 0.01, 0.0),
        (0.4 * c, 0.0, 0.0, 0.05),
        (0.5 * c, 0.2 * c, 0.0, -0.02),
        (-0.6 * c, 0.3 * c, 0.001, -0.002),
    ]
    for model in ("newtonian", "bingham", "biviscous"):
        for current in (0.05, 1.0):
            for s in states:
                t0 = time.perf_counter()
                fb = film_force_vec(ARTICLE_PARAMS, current, *s, model, rule)
                tb = time.perf_counter() - t0
                fr = film_force(ARTICLE_PARAMS, current, *s, model, 1e-10, 1e-11)
                err = math.hypot(fb[0] - fr[0], fb[1] - fr[1]) / math.hypot(*fr)
                print(
                    f"{model:9s} I={current:4.2f} A state={s}: baseline ({fb[0]: .6e}, "
                    f"{fb[1]: .6e}) N, rel. error {err:.1e}, {1e3 * tb:.1f} ms"
                )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--span", type=float, default=0.02, help="simulated time span in s")
    ap.add_argument("--t0", type=float, default=SPEED["t_0"], help="start time in s")
    ap.add_argument("--current", type=float, default=1.0, help="constant coil current in A")
    ap.add_argument("--drop", type=float, nargs=2, metavar=("T", "DT"), help="linear drop")
    ap.add_argument("--psi", type=float, default=0.0, help="unbalance phase in degrees")
    ap.add_argument("--model", default="biviscous", choices=("newtonian", "bingham", "biviscous"))
    ap.add_argument("--method", default="LSODA")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--atol", type=float, default=1e-12)
    ap.add_argument("--n-phi", type=int, default=FilmRule.n_phi)
    ap.add_argument("--n-z", type=int, default=FilmRule.n_z)
    ap.add_argument("--check-film", action="store_true", help="compare with the reference")
    args = ap.parse_args(argv)
    rule = FilmRule(args.n_phi, args.n_z)
    if args.check_film:
        _check_film(rule)
        return
    current = tuple(args.drop) if args.drop else args.current
    res = simulate(
        (args.t0, args.t0 + args.span),
        static_state(),
        args.psi,
        current=current,
        method=args.method,
        rtol=args.rtol,
        atol=args.atol,
        model=args.model,
        rule=rule,
    )
    print(
        f"span {args.span} s from t = {args.t0} s, current {current}, psi {args.psi} deg, "
        f"{args.model} film, {args.method} rtol={args.rtol:g} atol={args.atol:g}"
    )
    print(f"wall time        {res.wall_s:.2f} s")
    print(f"RHS evaluations  {res.n_rhs}")
    print(f"film evaluations {res.n_film}")
    print(f"steps (output)   {res.t.size - 1}")
    print(f"final radial displacement {1e6 * res.radial[-1]:.3f} um")
    print(f"max radial displacement   {1e6 * res.radial.max():.3f} um")


if __name__ == "__main__":
    main()
