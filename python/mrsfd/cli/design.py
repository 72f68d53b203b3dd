"""``mrsfd design``: the best current schedule of a family (docs/design.md)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from mrsfd.cli.options import UsageError, _config, _finite_float, _positive_int
from mrsfd.cli.output import (
    _check_outputs,
    _micro,
    _r,
    _raise_unwritten,
    _write_outputs,
    _write_text,
)
from mrsfd.cli.progress import _progress


def _design_robust_spec(text: str) -> tuple[str, tuple[float, ...]]:
    from mrsfd.design import parse_robust
    from mrsfd.errors import InvalidInputError

    try:
        return parse_robust(text)
    except InvalidInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_parser(commands: Any) -> None:
    from mrsfd.design.families import FAMILIES
    from mrsfd.design.objective import OBJECTIVES
    from mrsfd.design.optimizers import METHODS

    de = commands.add_parser(
        "design",
        help="the best current schedule of a family: knots in time or speed, a feedback law, "
        "robust over cases, with a coil lag (docs/design.md)",
        description="Search a family of current schedules for the least peak R (over the "
        "acceleration window, or the whole run) with an optional coil-energy penalty and the "
        "worst case over a robust set, and compare with the article's optimum drop on the same "
        "footing. Defaults: --family pwl --knots 3 --objective window --method cma, "
        "--max-evaluations 200, psi = 240 deg, the configuration's coil time constant (0).",
    )
    de.add_argument("--family", choices=FAMILIES, default="pwl", help="the family (pwl)")
    de.add_argument(
        "--knots",
        type=_positive_int,
        metavar="N",
        help="free knots after the current leaves 1 A (pwl, pchip, speed; 3): 2N+1 parameters",
    )
    de.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="window",
        help="the peak over the acceleration window (the article's) or over the whole run",
    )
    de.add_argument(
        "--energy-weight",
        type=_finite_float,
        metavar="W",
        help="add W times the coil energy (integral of I^2 dt), W in um per A^2 s (0)",
    )
    de.add_argument(
        "--robust",
        action="append",  # one case parameter per flag, as in optimize
        type=_design_robust_spec,
        metavar="NAME=VALUES",
        help="minimize the worst case over cases: psi=0,60,... (deg), t_a=0.8:1.2:3 (s), "
        "e_T=40,50,60 (um)",
    )
    de.add_argument("--method", choices=METHODS, default="cma", help="the optimizer (cma)")
    de.add_argument(
        "--coil-time-constant",
        type=_finite_float,
        metavar="S",
        help="the coil's lag of the actual current behind the commanded one (the config's: 0)",
    )
    de.add_argument(
        "--max-rate",
        type=_finite_float,
        metavar="A_PER_S",
        help="bound |dI/dt| by construction (knot gaps, feedback ramp; none)",
    )
    de.add_argument(
        "--max-evaluations", type=_positive_int, metavar="N", help="candidate budget (200)"
    )
    de.add_argument("--config", metavar="FILE", help="TOML configuration (model, speed, options)")
    de.add_argument("--json", action="store_true", help="print one JSON object")
    de.add_argument(
        "--plot", metavar="FILE", help="write the schedule and response beside the article's"
    )
    de.add_argument(
        "--save",
        metavar="FILE.toml",
        help="write a configuration running the designed schedule (mrsfd simulate --config)",
    )
    de.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.design import design
    from mrsfd.errors import Interrupted
    from mrsfd.outputs import TOML, image_format, image_suffixes

    _check_outputs(("--save", args.save, TOML), ("--plot", args.plot, image_suffixes))
    robust: dict[str, tuple[float, ...]] = {}
    for key, values in args.robust or []:
        if key in robust:
            raise UsageError(f"--robust {key.removesuffix('_deg').removesuffix('_s')} given twice")
        robust[key] = values
    kwargs: dict[str, Any] = {
        "family": args.family,
        "objective": args.objective,
        "method": args.method,
        "robust": robust or None,
        "config": _config(args),
        "coil_time_constant_s": args.coil_time_constant,
        "max_rate_a_per_s": args.max_rate,
    }
    if args.knots is not None:
        if args.family in ("linear", "feedback"):
            raise UsageError(f"--knots is not an option of the {args.family} family")
        kwargs["knots"] = args.knots
    if args.energy_weight is not None:
        kwargs["energy_weight"] = args.energy_weight
    if args.max_evaluations is not None:
        kwargs["max_evaluations"] = args.max_evaluations
    budget = kwargs.get("max_evaluations", 200)
    progress = _progress(not args.json, f"design ({args.family}, {args.method})", budget)
    try:
        with progress:
            result = design(
                **kwargs, on_progress=lambda e: progress.update(min(e.evaluations, budget), budget)
            )
    except Interrupted as exc:
        done = getattr(exc, "partial", None)
        if done is not None and args.json:
            print(json.dumps({**done.to_json_dict(), "interrupted": True}))
        raise
    writes = []
    if args.save:
        toml = result.to_toml()
        writes.append(("--save", args.save, lambda f: _write_text(f, toml)))
    if args.plot:
        fmt = image_format(args.plot)
        writes.append(("--plot", args.plot, lambda f: _write_design_plot(result, f, fmt)))
    failed = _write_outputs(writes)
    if args.json:
        print(json.dumps(result.to_json_dict()))
    else:
        print(_human_design(result))
    _raise_unwritten(failed)


def _write_design_plot(result: Any, path: str, fmt: str = "png") -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:
        raise ImportError("--plot needs matplotlib: pip install matplotlib") from exc
    result.plot().savefig(path, dpi=120, format=fmt)


def _human_design(result: Any) -> str:
    um = _micro() + "m"

    def peaks(report: Any) -> str:
        return (
            f"R = {_r(report.R_um).strip()} {um} (window), {_r(report.R_run_um).strip()} {um} "
            f"(run), worst case {_r(report.worst_case_R_um).strip()} {um}, "
            f"coil energy {report.coil_energy_a2s:.4g} A^2 s"
        )

    objective = result.settings["objective"]
    cases = len(objective["cases"])
    lines = [
        f"design: family {result.family}, method {result.method}, objective "
        f"{objective['objective']}"
        + (f" + {objective['energy_weight_um_per_a2s']:g} {um}/(A^2 s) x energy")
        * (objective["energy_weight_um_per_a2s"] > 0)
        + f", {cases} case{'s' if cases > 1 else ''}, coil time constant "
        f"{result.settings['coil_time_constant_s']:g} s",
        f"best: {peaks(result.best)}",
        f"  {_describe_design_schedule(result.schedule)}",
        f"article's optimum ({result.article_how}): {peaks(result.article)}",
    ]
    if result.quasi_static is not None:
        lines.append(f"quasi-static I*(omega) start: {peaks(result.quasi_static)}")
    lines.append(
        f"{result.evaluations} candidates ({result.runs} runs), {result.termination}, "
        f"{result.wall_time_s:.1f} s"
    )
    return "\n".join(lines)


def _describe_design_schedule(schedule: Any) -> str:
    data = schedule.to_dict()
    kind = data.pop("kind")
    for x in ("time_s", "speed_rad_s"):
        if x in data:
            unit = "s" if x == "time_s" else "rad/s"
            knots = ", ".join(
                f"({a:.4g} {unit}, {i:.3f} A)"
                for a, i in zip(data[x], data["current_a"], strict=True)
            )
            return f"{kind}: {knots}"
    return kind + " " + " ".join(f"{k}={v}" for k, v in data.items())
