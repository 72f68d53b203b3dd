"""A two-disc overhung rotor on two MR squeeze film dampers, run up through both of its
critical speeds, and the current drop that keeps it smallest (docs/rotors.md §6).

    python examples/overhung_rotor.py                 # the study, its table and figures
    python examples/overhung_rotor.py --quick         # a short search (for the tests)
    python examples/overhung_rotor.py --json out.json # the figures as JSON too

The rotor: 1 m of 50 mm steel shaft in 20 Timoshenko elements, a 20 kg disc at node 7
between the dampers and a 10 kg disc overhung at node 20; the article's MR damper and oil at
nodes 0 and 14, each with a 2 MN/m cage spring; unbalances 1e-3 kg m at disc 7 and 5e-4 kg m
at disc 20 (1 rad ahead), the steel's damping 2e-5 s × K. Craig–Bampton keeps the damper and
disc translations and 10 modes.
It accelerates from 150 to 350 rad/s in 1 s (cosine ramp from 10.2 s), crossing the two
free-damper critical speeds. Schedules compared: constant 1 A, constant 0 A, the sudden
switch-off at the best time, and the linear drop (T, ΔT) found by the article's evolution
method on R (the larger of the two discs' peaks in the ramp).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mrsfd  # noqa: E402
import numpy as np  # noqa: E402
from mrsfd.general import (  # noqa: E402
    DamperStation,
    RotorModel,
    RotorRunOptions,
    optimize_rotor,
    simulate_rotor,
)
from mrsfd.shaft import Disc, FreeShaftRotor, Material, ShaftElement, Unbalance  # noqa: E402

IMAGES = Path(__file__).resolve().parents[1] / "docs" / "img"


def overhung_rotor(modes: int | None = 10) -> RotorModel:
    """The example's rotor (module docstring)."""
    steel = Material()
    element = ShaftElement(
        length_m=0.05, inner_diameter_m=0.0, outer_diameter_m=0.05, material=steel
    )

    def disc(node: int, mass_kg: float) -> Disc:
        return Disc(
            node=node,
            mass_kg=mass_kg,
            polar_inertia_kg_m2=0.5 * mass_kg * 0.15**2,
            diametral_inertia_kg_m2=0.25 * mass_kg * 0.15**2,
        )

    shaft = FreeShaftRotor(
        elements=[element] * 20,
        discs=[disc(7, 20.0), disc(20, 10.0)],
        unbalances=[
            Unbalance(node=7, magnitude_kg_m=1e-3, phase_deg=0.0),
            Unbalance(node=20, magnitude_kg_m=5e-4, phase_deg=math.degrees(1.0)),
        ],
    )
    article = mrsfd.Model.article()
    dampers = [
        DamperStation(
            node=node,
            damper=article.damper,
            fluid=article.fluid,
            cage_spring_stiffness_n_per_m=2e6,
        )
        for node in (0, 14)
    ]
    # Steel's own damping as β K: a damping ratio of 1 % at 1000 rad/s (multi-dof.md §17).
    return RotorModel(
        shaft=shaft, dampers=dampers, modes=modes, stiffness_proportional_damping_s=2e-5
    )


RUN_UP = mrsfd.CosineRamp(from_rad_s=150.0, to_rad_s=450.0, start_s=10.2, duration_s=1.0)


def drop(t_s: float, dt_s: float) -> mrsfd.LinearCurrentRamp:
    return mrsfd.LinearCurrentRamp.drop(t_s, dt_s)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short search, no figures")
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    parser.add_argument("--images", type=Path, default=IMAGES, help="where the PNGs go")
    args = parser.parse_args(argv)

    rotor = overhung_rotor()
    free = [c.speed_rad_s for c in rotor.critical_speeds(dampers="free", count=2)]
    locked = [c.speed_rad_s for c in rotor.critical_speeds(dampers="locked", count=2)]
    # Every run starts where the search starts its candidates (the earliest T of its box, on
    # the settled orbit at 1 A), so that the table's R of the optimum is the search's.
    start = RUN_UP.start_s - RUN_UP.duration_s
    options = RotorRunOptions(start_time_s=start, t_end_s=11.6, record=not args.quick)

    started = time.perf_counter()
    search = optimize_rotor(
        rotor,
        speed=RUN_UP,
        options=options,
        max_evaluations=12 if args.quick else 300,
    )
    search_s = time.perf_counter() - started
    t_best, dt_best = search.T_s, search.dT_s

    # The sudden switch-off: the best time on a grid through the ramp (ΔT = 0).
    grid = np.linspace(10.2, 11.2, 6 if args.quick else 21)
    sudden = [
        simulate_rotor(
            rotor, speed=RUN_UP, current=drop(t, 0.0), options=options.replace(record=False)
        ).R_um
        for t in grid
    ]
    t_sudden = float(grid[int(np.argmin(sudden))])

    schedules = {
        "constant 1 A": mrsfd.ConstantCurrent(1.0),
        "constant 0 A": mrsfd.ConstantCurrent(0.0),
        f"sudden switch-off at {t_sudden:.2f} s": drop(t_sudden, 0.0),
        f"optimized drop T = {t_best:.3f} s, ΔT = {dt_best:.3f} s": drop(t_best, dt_best),
    }
    runs = {
        name: simulate_rotor(rotor, speed=RUN_UP, current=current, options=options)
        for name, current in schedules.items()
    }
    table = {
        name: {
            "R_um": run.R_um,
            "R_by_node_um": {str(k): v for k, v in run.R_by_node_um.items()},
            "min_film_um": [1e6 * h for h in run.min_film_thickness_m],
        }
        for name, run in runs.items()
    }
    out = {
        "critical_speeds_free_rad_s": free,
        "critical_speeds_locked_rad_s": locked,
        "optimized": {
            "T_s": t_best,
            "dT_s": dt_best,
            "R_um": search.R_um,
            "evaluations": search.evaluations,
            "wall_time_s": search_s,
        },
        "sudden_switch_off_s": t_sudden,
        "schedules": table,
    }
    print(f"critical speeds, dampers free:   {', '.join(f'{w:.1f}' for w in free)} rad/s")
    print(f"critical speeds, dampers locked: {', '.join(f'{w:.1f}' for w in locked)} rad/s")
    print(f"search: {search.evaluations} run-ups in {search_s:.1f} s")
    print(f"{'schedule':52} {'R (μm)':>9} {'disc 7':>9} {'disc 20':>9} {'min film (μm)':>14}")
    for name, row in table.items():
        by_node = row["R_by_node_um"]
        print(
            f"{name:52} {row['R_um']:9.2f} {by_node['7']:9.2f} {by_node['20']:9.2f} "
            f"{min(row['min_film_um']):14.1f}"
        )
    if args.json:
        args.json.write_text(json.dumps(out, indent=2), encoding="utf-8")
    if not args.quick:
        figures(rotor, runs, args.images)
    return out


def figures(rotor: RotorModel, runs: dict, images: Path) -> None:
    images.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, run in runs.items():
        for ax, node in zip(axes, (7, 20), strict=True):
            ax.plot(run.t_s, 1e6 * run.radial(node), lw=0.6, label=name)
    for ax, node in zip(axes, (7, 20), strict=True):
        ax.set_ylabel(f"disc at node {node}: radial (μm)")
        ax.set_xlim(9.6, 11.6)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(images / "overhung_run_up.png", dpi=120)
    plt.close(fig)

    speeds = np.linspace(0.0, 500.0, 101)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for dampers, style in (("free", "-"), ("locked", "--")):
        c = rotor.campbell(speeds, count=6, dampers=dampers)
        for k in range(c.frequency_rad_s.shape[1]):
            ax.plot(
                speeds,
                c.frequency_rad_s[:, k],
                style,
                lw=0.8,
                color="C0" if dampers == "free" else "C3",
            )
        ax.plot(
            [], [], style, color="C0" if dampers == "free" else "C3", label=f"dampers {dampers}"
        )
    ax.plot(speeds, speeds, "k:", lw=0.8, label="1× speed")
    ax.axvspan(RUN_UP.from_rad_s, RUN_UP.to_rad_s, color="0.9", label="run-up")
    ax.set_ylim(0.0, 1000.0)
    ax.set_xlabel("speed (rad/s)")
    ax.set_ylabel("damped natural frequency (rad/s)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(images / "overhung_campbell.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1:])
