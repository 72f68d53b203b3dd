"""The schedule-design study of docs/design.md §8: every family at ψ = 240° and robust over the
six phases (and over t_a = 0.8–1.2 s), each with an ideal coil and with τ_coil = 20 ms, and the
optimizers compared on one problem by the simulations they need to come within 0.5 μm of the
best any finds.

    python benchmarks/design_study.py [--out benchmarks/results/design_study] [--quick]

Writes ``table.csv`` (a row per design), ``optimizers.csv``, ``study.json`` (everything, with
the schedules), ``extras.json`` (the quasi-static start, the whole-run objective), ``direct.csv``
(the knot families by DIRECT), ``energy_weight.txt`` and ``schedules.png`` (the best schedules
at ψ = 240°, ideal coil, beside the article's optimum; docs/img/design_schedules.png).
Budgets are fixed here so that the figures can be reproduced; the wall times are this
machine's.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mrsfd  # noqa: E402
import pandas as pd  # noqa: E402
from mrsfd.design import design, evaluate_schedule, evaluations_to_reach  # noqa: E402
from mrsfd.phase import ARTICLE_PHASES_DEG  # noqa: E402

SIX = {"psi_deg": list(ARTICLE_PHASES_DEG)}
SIX_TA = {"psi_deg": list(ARTICLE_PHASES_DEG), "t_a_s": [0.8, 1.0, 1.2]}

# (family, knots, method, budget of candidates): the article's method for its own two
# variables, CMA-ES for the knot families, Nelder–Mead for the three feedback settings.
FAMILIES = [
    ("linear", 0, "evolution", 200),
    ("pwl", 3, "cma", 400),
    ("pchip", 3, "cma", 400),
    ("speed", 3, "cma", 400),
    ("feedback", 0, "nelder-mead", 150),
]


def one(family, knots, method, budget, tau, robust, label):
    started = time.perf_counter()
    kwargs = {"knots": knots} if knots else {}
    r = design(
        family,
        method=method,
        max_evaluations=budget,
        coil_time_constant_s=tau,
        robust=robust,
        seed=1,
        **kwargs,
    )
    # Every design on the same footing: ψ = 240° alone, and the worst case over the six phases.
    six = evaluate_schedule(r.schedule, robust=SIX, coil_time_constant_s=tau)
    row = {
        "design": label,
        "family": family,
        "knots": knots,
        "parameters": len(r.parameters),
        "method": method,
        "coil_time_constant_s": tau,
        "R_um": six.R_um,
        "R_run_um": six.R_run_um,
        "worst_six_phases_um": six.worst_case_R_um,
        "worst_robust_set_um": r.worst_case_R_um,
        "coil_energy_a2s": six.coil_energy_a2s,
        "evaluations": r.evaluations,
        "runs": r.runs,
        "wall_time_s": time.perf_counter() - started,
        "article_R_um": r.article.R_um,
        "article_worst_robust_set_um": r.article.worst_case_R_um,
    }
    print(
        f"{label:>10} {family:>8} tau={tau:<5} R={row['R_um']:.3f} run={row['R_run_um']:.3f} "
        f"six={row['worst_six_phases_um']:.3f} set={row['worst_robust_set_um']:.3f} "
        f"n={r.evaluations} {row['wall_time_s']:.1f}s",
        flush=True,
    )
    return row, r.schedule.to_dict()


def optimizer_comparison(budget):
    rows, histories = [], {}
    for method in ("evolution", "nelder-mead", "direct", "cma"):
        started = time.perf_counter()
        r = design("pwl", knots=2, method=method, max_evaluations=budget, seed=1)
        histories[method] = r.history
        rows.append(
            {
                "method": method,
                "best_um": r.best.value,
                "evaluations": r.evaluations,
                "wall_time_s": time.perf_counter() - started,
            }
        )
        print(f"optimizer {method}: {r.best.value:.3f} μm in {r.evaluations}", flush=True)
    best = min(row["best_um"] for row in rows)
    for row in rows:
        row["evaluations_to_within_0.5_um"] = evaluations_to_reach(
            histories[row["method"]], best + 0.5
        )
    return rows


def extras(scale):
    """Item 6 of the issue and the objective over the whole run: the quasi-static I*(ω) start
    against the optimized speed law, and the pwl design through the 20 ms coil again with the
    peak over the whole run as its objective (the window's optimum has a later, larger peak)."""
    rows = []
    r = design("speed", knots=3, method="cma", max_evaluations=max(20, int(400 * scale)), seed=1)
    rows.append(
        {
            "what": "speed law: quasi-static start vs optimized",
            "quasi_static_R_um": r.quasi_static.R_um,
            "optimized_R_um": r.R_um,
            "quasi_static_schedule": r.quasi_static.schedule.to_dict(),
            "optimized_schedule": r.schedule.to_dict(),
        }
    )
    print(f"quasi-static {r.quasi_static.R_um:.3f} μm, optimized {r.R_um:.3f} μm", flush=True)
    for objective in ("window", "run"):
        r = design(
            "pwl",
            knots=3,
            method="cma",
            objective=objective,
            coil_time_constant_s=0.02,
            max_evaluations=max(20, int(400 * scale)),
            seed=1,
        )
        rows.append(
            {
                "what": f"pwl, 20 ms coil, objective {objective}",
                "R_um": r.R_um,
                "R_run_um": r.R_run_um,
                "evaluations": r.evaluations,
                "schedule": r.schedule.to_dict(),
            }
        )
        print(f"objective {objective}: R {r.R_um:.3f}, run {r.R_run_um:.3f} μm", flush=True)
    return rows


def direct_rows(scale):
    """The knot families at ψ = 240° searched again by DIRECT with up to 1000 candidates."""
    rows = []
    for tau in (0.0, 0.02):
        for family in ("pwl", "pchip", "speed"):
            row, schedule = one(
                family, 3, "direct", max(20, int(1000 * scale)), tau, None, "psi240"
            )
            rows.append({**row, "schedule": schedule})
    return rows


def energy_rows(scale):
    """The speed law and pchip with the whole-run objective and a coil-energy weight."""
    lines = []
    for family in ("speed", "pchip"):
        for weight in (5.0, 20.0):
            r = design(
                family,
                knots=3,
                method="cma",
                objective="run",
                energy_weight=weight,
                max_evaluations=max(20, int(400 * scale)),
                seed=1,
            )
            sim = r.config.simulate()
            settled = sim.radial_m[sim.t_s > 12.5].max() * 1e6
            line = (
                f"{family} W={weight}: R {r.R_um:.3f} run {r.R_run_um:.3f} "
                f"E {r.coil_energy_a2s:.3f} A2s settled@w2 {settled:.1f} um n={r.evaluations} "
                f"{r.wall_time_s:.1f}s schedule={r.schedule.to_dict()}"
            )
            print(line, flush=True)
            lines.append(line)
    return lines


def figure(schedules, path):
    fig, (ax_i, ax_r) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    base = mrsfd.Config.article()
    drop = mrsfd.LinearCurrentRamp.drop(10.4875, 0.6125)
    runs = [("article's optimum drop", drop)] + [
        (name, mrsfd.schedules.current_from_dict(s)) for name, s in schedules
    ]
    for name, schedule in runs:
        sim = base.replace(current=schedule).simulate()
        style = {"color": "k", "lw": 2} if name.startswith("article") else {"lw": 1.2}
        r_um = sim.max_radial_displacement_m * 1e6
        ax_i.plot(sim.t_s, sim.current_a, label=f"{name} ({r_um:.1f} μm)", **style)
        ax_r.plot(sim.t_s, sim.radial_m * 1e6, **style)
    ax_i.set_ylabel("coil current I (A)")
    ax_i.legend(fontsize=8)
    ax_r.set_ylabel("radial displacement of the disc (μm)")
    ax_r.set_xlabel("time (s)")
    ax_r.set_xlim(9.4, 12.2)
    for ax in (ax_i, ax_r):
        ax.axvspan(10.2, 11.2, color="0.92", zorder=0)
        ax.grid(alpha=0.3)
    fig.suptitle("Best schedule of each family, ψ = 240°, ideal coil (grey: the acceleration)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/results/design_study")
    parser.add_argument("--quick", action="store_true", help="a tenth of every budget")
    parser.add_argument(
        "--extras-only", action="store_true", help="only the quasi-static and whole-run rows"
    )
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scale = 0.1 if args.quick else 1.0
    if args.extras_only:
        (out / "extras.json").write_text(json.dumps(extras(scale), indent=1, default=str))
        return
    rows, schedules = [], []
    for robust, label in ((None, "psi240"), (SIX, "robust6"), (SIX_TA, "robust18")):
        for tau in (0.0, 0.02):
            for family, knots, method, budget in FAMILIES:
                # Each candidate of a robust search costs 6 or 18 runs: half and a quarter of
                # the budget.
                b = {"psi240": budget, "robust6": budget // 2, "robust18": budget // 4}[label]
                row, schedule = one(
                    family, knots, method, max(10, int(b * scale)), tau, robust, label
                )
                rows.append(row)
                schedules.append({**row, "schedule": schedule})
                pd.DataFrame(rows).to_csv(out / "table.csv", index=False)
    comparison = optimizer_comparison(max(20, int(1000 * scale)))
    pd.DataFrame(comparison).to_csv(out / "optimizers.csv", index=False)
    (out / "study.json").write_text(
        json.dumps({"designs": schedules, "optimizers": comparison}, indent=1, default=str)
    )
    best = [
        (f"{s['family']}", s["schedule"])
        for s in schedules
        if s["design"] == "psi240" and s["coil_time_constant_s"] == 0.0 and s["family"] != "linear"
    ]
    figure(best, out / "schedules.png")
    (out / "extras.json").write_text(json.dumps(extras(scale), indent=1, default=str))
    direct = direct_rows(scale)
    pd.DataFrame([{k: v for k, v in r.items() if k != "schedule"} for r in direct]).to_csv(
        out / "direct.csv", index=False
    )
    (out / "energy_weight.txt").write_text("\n".join(energy_rows(scale)) + "\n")


if __name__ == "__main__":
    main()
