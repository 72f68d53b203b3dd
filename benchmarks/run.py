"""End-to-end benchmarks of mrsfd, with the plain SciPy baseline run beside it.

    python benchmarks/run.py            # the table (about a minute)
    python benchmarks/run.py --quick    # fewer repeats, shorter SciPy span

Every mrsfd figure is the best of a few repeats on one core (the batch rows say how many
threads). The SciPy ``solve_ivp`` baseline (benchmarks/scipy_baseline.py, the same model written
plainly) is far too slow for a whole run-up, so it runs a short span from the same settled state
and its time is extrapolated per simulated second; the table says so.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import mrsfd
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def best_of(repeats: int, fn):
    best, out = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def run_case(name, repeats, **kwargs):
    wall, result = best_of(repeats, lambda: mrsfd.simulate(record=False, **kwargs))
    s = result.summary()
    span = s["t_end_s"] - s["start_time_s"]
    return {
        "case": name,
        "wall_s": wall,
        "simulated_s": span,
        "steps": s["steps"],
        "rhs": s["rhs_evaluations"],
        "film": s["film_force_evaluations"],
        "R_um": s["max_radial_displacement_um"],
    }


def python_in_subprocess(code: str, threads: int) -> dict:
    """Run `code` in a fresh interpreter with `threads` rayon threads; it prints one JSON line."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def batch_in_subprocess(threads: int, points: int) -> dict:
    code = (
        "import json, time, numpy as np, mrsfd\n"
        f"T = np.linspace(10.4, 10.8, {points}); dT = np.full({points}, 0.5)\n"
        "psi = np.resize([0, 60, 120, 180, 240, 300], T.size).astype(float)\n"
        "t = time.perf_counter()\n"
        "table = mrsfd.evaluate_batch(start_s=T, duration_s=dT, unbalance_phase_deg=psi)\n"
        "print(json.dumps({'wall_s': time.perf_counter() - t, 'ok': int((table.status == 0).sum()),"
        " 'steps': int(table.steps.sum())}))\n"
    )
    return python_in_subprocess(code, threads)


def landscape_in_subprocess(threads: int, t_end_s: float, shape: tuple[int, int]) -> dict:
    """The issue-10 landscape through mrsfd.sweep's local engine (T, dT over the article's
    box at psi 240), each run to t_end_s."""
    n_t, n_dt = shape
    code = (
        "import json, time, mrsfd\n"
        f"config = mrsfd.Config.article().replace(options=__import__('dataclasses').replace("
        f"mrsfd.Config.article().options, t_end_s={t_end_s}))\n"
        "t = time.perf_counter()\n"
        f"table = mrsfd.sweep({{'T': '10.3:11.1:{n_t}', 'dT': '0.1:1.0:{n_dt}', 'psi': 240}},"
        " config=config)\n"
        "print(json.dumps({'wall_s': time.perf_counter() - t, 'points': len(table),"
        " 'ok': int((table.status == 0).sum())}))\n"
    )
    return python_in_subprocess(code, threads)


def search_in_subprocess(threads: int, phases: list[float]) -> dict:
    """The article's evolution search for each phase (mrsfd.optimize_phases)."""
    code = (
        "import json, time, mrsfd\n"
        "t = time.perf_counter()\n"
        f"sweep = mrsfd.optimize_phases({phases!r}, max_workers={threads})\n"
        "wall = time.perf_counter() - t\n"
        "print(json.dumps({'wall_s': wall,"
        " 'evaluations': sum(r.evaluations for r in sweep.results),"
        " 'R_um': [r.R_um for r in sweep.results]}))\n"
    )
    return python_in_subprocess(code, threads)


def points_of_one_phase(threads: int, repeats: int, points: int) -> dict:
    """Per-point cost of R when one settled orbit serves many points, as in a search."""
    code = (
        "import json, time, numpy as np, mrsfd\n"
        f"T = np.linspace(10.4, 10.6, {points}); dT = np.linspace(0.5, 0.7, {points})\n"
        f"psi = np.full({points}, 240.0); best = float('inf')\n"
        f"for _ in range({repeats}):\n"
        "    t = time.perf_counter()\n"
        "    table = mrsfd.evaluate_batch(start_s=T, duration_s=dT, unbalance_phase_deg=psi)\n"
        "    best = min(best, time.perf_counter() - t)\n"
        "print(json.dumps({'wall_s': best, 'steps': int(table.steps.sum())}))\n"
    )
    return python_in_subprocess(code, threads)


def general_points_of_one_phase(threads: int, repeats: int, points: int, speed: str) -> dict:
    """Per-point cost of R for the example's two-disc overhung rotor (examples/overhung_rotor.py,
    20 elements reduced to 10 modes), window only, the points sharing one settled start: the
    cost of a batch of `points` less that of one point (which pays the settled start). `speed`:
    "article" (the Jeffcott objective's run-up, 150 -> 250 rad/s) or "example" (150 -> 450)."""
    ramp = "mrsfd.CosineRamp.article_run_up()" if speed == "article" else "RUN_UP"
    code = (
        "import json, sys, time, numpy as np, mrsfd\n"
        f"sys.path.insert(0, {str(HERE.parent / 'examples')!r})\n"
        "from overhung_rotor import overhung_rotor, RUN_UP, drop\n"
        "from mrsfd import _core\n"
        "rotor = overhung_rotor(modes=10)\n"
        f"r, s = rotor.to_dict(), {ramp}.to_dict()\n"
        "o = {'initial': 'settled', 'start_time_s': 10.2, 't_end_s': 11.2, 'record': False}\n"
        f"T = np.linspace(10.4, 10.6, {points}); dT = np.linspace(0.5, 0.7, {points})\n"
        "cases = [(drop(a, b).to_dict(), 0.0) for a, b in zip(T, dT)]\n"
        "def best(cases):\n"
        "    b = float('inf')\n"
        f"    for _ in range({repeats}):\n"
        "        t = time.perf_counter(); out = _core.general_run_batch(r, s, cases, o)\n"
        "        b = min(b, time.perf_counter() - t)\n"
        "    assert all('error' not in x for x in out), out\n"
        "    return b, out\n"
        "many, out = best(cases); one, _ = best(cases[:1])\n"
        "steps = sum(x['steps'] for x in out)\n"
        "print(json.dumps({'wall_s': many - one, 'points': len(cases) - 1, 'settle_s': one,"
        " 'steps': steps, 'size': len(out[0]['final_state'])}))\n"
    )
    return python_in_subprocess(code, threads)


def general_orbit_in_subprocess(threads: int, repeats: int) -> dict:
    """One settled orbit with its Floquet multipliers of the example's overhung rotor
    (steady_response_rotor at one speed, 0 A and 1 A): the shooting every rotor shares."""
    code = (
        "import json, sys, time, mrsfd\n"
        f"sys.path.insert(0, {str(HERE.parent / 'examples')!r})\n"
        "from overhung_rotor import overhung_rotor\n"
        "from mrsfd.general import steady_response_rotor\n"
        "rotor = overhung_rotor(modes=10)\n"
        "out = {}\n"
        "for amps in (0.0, 1.0):\n"
        "    best = float('inf')\n"
        f"    for _ in range({repeats}):\n"
        "        t = time.perf_counter()\n"
        "        table = steady_response_rotor(rotor, [300.0], mrsfd.ConstantCurrent(amps))\n"
        "        best = min(best, time.perf_counter() - t)\n"
        "    assert table.status[0] == 'ok', table.status[0]\n"
        "    out[str(amps)] = {'wall_s': best, 'radius': float(table.spectral_radius[0])}\n"
        "print(json.dumps(out))\n"
    )
    return python_in_subprocess(code, threads)


def scipy_case(span: float, current: float) -> dict:
    import scipy_baseline

    # Start from mrsfd's settled orbit at t0, so both integrate the same trajectory.
    settled = mrsfd.simulate(
        current=mrsfd.ConstantCurrent(current), t_end_s=10.2 + 1e-3, record=False
    )
    x0 = np.asarray(settled.initial_state)
    t0 = settled.start_time_s
    start = time.perf_counter()
    base = scipy_baseline.simulate((t0, t0 + span), x0=x0, psi_deg=240.0, current=current)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "span_s": span, "rhs": base.n_rhs, "film": base.n_film}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--scipy-span", type=float, default=None, help="simulated s for SciPy")
    args = ap.parse_args(argv)
    repeats = 2 if args.quick else 5
    span = args.scipy_span or (0.01 if args.quick else 0.03)

    rows = [
        run_case(
            "objective R(10.5, 0.6), psi 240, window only",
            repeats,
            current=mrsfd.LinearCurrentRamp.drop(10.5, 0.6),
            t_end_s=11.2,
        ),
        run_case(
            "run-up to 13 s, drop (10.5, 0.6)",
            repeats,
            current=mrsfd.LinearCurrentRamp.drop(10.5, 0.6),
        ),
        run_case("run-up to 13 s, constant 1 A", repeats, current=mrsfd.ConstantCurrent(1.0)),
        run_case("run-up to 13 s, constant 0 A", repeats, current=mrsfd.ConstantCurrent(0.0)),
    ]
    baseline = {c: scipy_case(span, c) for c in (1.0, 0.0)}

    print(f"mrsfd on {os.cpu_count()} cores (mrsfd rows: one core)")
    header = (
        f"{'case':48s} {'wall':>9s} {'steps':>7s} {'rhs':>7s} {'film':>8s}"
        f" {'R um':>9s} {'vs SciPy':>9s}"
    )
    print(header)
    print("-" * len(header))
    for row in rows:
        current = 0.0 if "0 A" in row["case"] else 1.0
        b = baseline[current]
        scipy_per_s = b["wall_s"] / b["span_s"]
        ratio = scipy_per_s * row["simulated_s"] / row["wall_s"]
        print(
            f"{row['case']:48s} {row['wall_s'] * 1e3:7.1f}ms {row['steps']:7d} {row['rhs']:7d}"
            f" {row['film']:8d} {row['R_um']:9.3f} {ratio:8.0f}x"
        )
    for current, b in baseline.items():
        label = f"SciPy solve_ivp LSODA, {current:g} A, {b['span_s']:g} s span"
        print(
            f"{label:48s}"
            f" {b['wall_s'] * 1e3:7.0f}ms {'':7s} {b['rhs']:7d} {b['film']:8d}"
            f"   -> {b['wall_s'] / b['span_s']:.1f} s per simulated s (extrapolated)"
        )
    same_phase = points_of_one_phase(1, repeats, 12)
    print(
        f"objective in a search (12 points of psi 240 on one settled orbit, one core): "
        f"{same_phase['wall_s'] / 12 * 1e3:.1f} ms per point, "
        f"{same_phase['steps'] / 12:.0f} steps per point"
    )
    jeffcott_point = same_phase["wall_s"] / 12
    for speed, what in (("article", "150 -> 250 rad/s"), ("example", "150 -> 450 rad/s")):
        general = general_points_of_one_phase(1, repeats, 12, speed)
        general_point = general["wall_s"] / general["points"]
        print(
            f"objective of the two-disc overhung rotor (examples/overhung_rotor.py, 10 modes, "
            f"state of {general['size']}), run-up {what}, window only, on one settled start, "
            f"one core: {general_point * 1e3:.1f} ms per point, "
            f"{general['steps'] / (general['points'] + 1):.0f} steps "
            f"({general_point / jeffcott_point:.1f}x the Jeffcott objective above; budget 5x); "
            f"its settled start {general['settle_s'] * 1e3:.0f} ms once"
        )
    orbit = general_orbit_in_subprocess(1, repeats)
    print(
        "settled orbit of the overhung rotor at 300 rad/s with its Floquet multipliers, one "
        "core: "
        + ", ".join(
            f"{a} A {o['wall_s'] * 1e3:.0f} ms (max |mu| {o['radius']:.4f})"
            for a, o in orbit.items()
        )
    )
    one_search = search_in_subprocess(1, [240.0])
    print(
        f"evolution search, psi 240 from (10.7, 0.4): {one_search['wall_s']:.2f} s "
        f"({one_search['evaluations']} evaluations, R = {one_search['R_um'][0]:.3f} um)"
    )
    six = search_in_subprocess(2, [0.0, 60.0, 120.0, 180.0, 240.0, 300.0])
    print(
        f"six-phase sweep (0..300 deg), 2 threads: {six['wall_s']:.2f} s "
        f"({six['evaluations']} evaluations)"
    )
    points = 12 if args.quick else 24
    one = batch_in_subprocess(1, points)
    two = batch_in_subprocess(2, points)
    print(
        f"batch of {points} (T, dT, psi) points: 1 thread {one['wall_s']:.2f} s "
        f"({points / one['wall_s']:.1f} points/s), 2 threads {two['wall_s']:.2f} s "
        f"({points / two['wall_s']:.1f} points/s), speed-up {one['wall_s'] / two['wall_s']:.2f}"
    )
    shape = (11, 12) if args.quick else (41, 46)
    for t_end_s, what in ((13.0, "each run to 13 s"), (11.2, "window only, to 11.2 s")):
        land = landscape_in_subprocess(2, t_end_s, shape)
        print(
            f"landscape {shape[0]} x {shape[1]} (T, dT) at psi 240, local engine, 2 threads, "
            f"{what}: {land['wall_s']:.1f} s ({land['points'] / land['wall_s']:.1f} points/s, "
            f"{land['ok']} of {land['points']} ok)"
        )
    print(
        "Ratios compare wall time for the same simulated span; the SciPy time is extrapolated "
        "from its short span (it starts from the same settled state)."
    )


if __name__ == "__main__":
    main()
