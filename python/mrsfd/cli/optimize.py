"""``mrsfd optimize``: the current drop (T, dT) of least peak R for each phase, or the
robust one over cases (``--robust``)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from mrsfd.cli.options import (
    UsageError,
    _finite_float,
    _float_list,
    _float_pair,
    _optimizer_inputs,
    _positive_int,
)
from mrsfd.cli.output import _human_sweep, _micro, _r
from mrsfd.cli.progress import _progress


def add_parser(commands: Any) -> None:
    opt = commands.add_parser(
        "optimize",
        help="the current drop (T, dT) that minimizes the peak R (docs/theory/objective.md)",
        description="Optimize the start T and duration dT of the linear current drop "
        "(1 A -> 0 A; with --run-down the rise 0 A -> 1 A) for each unbalance phase. "
        "Default: the article's evolution method from (10.7 s, 0.4 s), edges 0.4 s, "
        "accuracy 0.025 s, psi = 240 deg.",
    )
    opt.add_argument("--config", metavar="FILE", help="TOML configuration (model and speed)")
    opt.add_argument(
        "--psi", type=_float_list, metavar="DEG[,DEG...]", help="unbalance phase(s) (240)"
    )
    opt.add_argument(
        "--method",
        choices=("evolution", "nelder-mead", "direct"),
        default="evolution",
        help="evolution (the article's), nelder-mead, or direct (SciPy's DIRECT)",
    )
    opt.add_argument(
        "--start", type=_float_pair, metavar="T,DT", help="initial estimate (10.7,0.4)"
    )
    opt.add_argument("--step", type=_finite_float, metavar="S", help="edge length (0.4)")
    opt.add_argument("--tol", type=_finite_float, metavar="S", help="required accuracy (0.025)")
    opt.add_argument(
        "--max-evaluations", type=_positive_int, metavar="N", help="evaluation budget (2000)"
    )
    opt.add_argument(
        "--maxfun", type=_positive_int, metavar="N", help="evaluation budget of direct (60)"
    )
    opt.add_argument(
        "--run-down",
        action="store_true",
        help="optimize the current rise 0 -> 1 A during the mirror deceleration",
    )
    opt.add_argument(
        "--robust",
        action="append",  # the one flag that may repeat: one case parameter per flag
        type=_robust_spec,
        metavar="NAME=VALUES",
        help="minimize the worst case over cases instead: psi=0,60,... and optionally "
        "t_a=START:STOP:N (docs/theory/objective.md section 9)",
    )
    opt.add_argument("--json", action="store_true", help="print one JSON object")
    opt.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.phase import optimize_phases

    kwargs = _optimizer_inputs(args)
    kwargs["method"] = args.method
    if args.start is not None:
        kwargs["start"] = args.start
    if args.step is not None:
        kwargs["edges"] = (args.step, args.step)
    if args.tol is not None:
        kwargs["accuracy"] = args.tol
    if args.max_evaluations is not None:
        kwargs["max_evaluations"] = args.max_evaluations
    if args.maxfun is not None:
        kwargs["maxfun"] = args.maxfun
    if args.robust:
        _optimize_robust(args, kwargs)
        return
    from mrsfd.errors import Interrupted

    phases = args.psi if args.psi is not None else [240.0]
    try:
        with _progress(not args.json, f"optimizing {len(phases)} phase(s)", len(phases)) as tick:
            sweep = optimize_phases(phases, on_done=lambda _: tick(), **kwargs)
    except Interrupted as exc:
        # The phases that finished are printed (their JSON flagged), then the one line.
        done = getattr(exc, "partial", None)
        if done is not None and done.results:
            _print_optimum(args, done, interrupted=True)
        raise
    _print_optimum(args, sweep)


def _print_optimum(args: argparse.Namespace, sweep: Any, interrupted: bool = False) -> None:
    if args.json:
        out: dict[str, Any] = {"results": [r.to_json_dict() for r in sweep.results]}
        if interrupted:
            out["interrupted"] = True
        print(json.dumps(out))
        return
    blocks = [_human_optimum(r) for r in sweep.results]
    if len(sweep.results) > 1:
        blocks.append(_human_sweep(sweep))
    print("\n\n".join(blocks))


def _robust_spec(text: str) -> tuple[str, tuple[float, ...]]:
    from mrsfd.errors import InvalidInputError
    from mrsfd.robust import parse_robust_spec

    try:
        return parse_robust_spec(text)
    except InvalidInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _optimize_robust(args: argparse.Namespace, kwargs: dict[str, Any]) -> None:
    from mrsfd.errors import Interrupted
    from mrsfd.robust import optimize_robust

    if args.psi is not None:
        raise UsageError(
            "--psi and --robust cannot be combined: give the phases as --robust psi=..."
        )
    cases: dict[str, tuple[float, ...]] = {}
    for name, values in args.robust:
        if name in cases:
            raise UsageError(f"--robust {name.removesuffix('_deg').removesuffix('_s')} given twice")
        cases[name] = values
    progress = _progress(not args.json, "robust schedule", 1)
    try:
        with progress:
            result = optimize_robust(
                **kwargs, **cases, on_event=lambda e: progress.update(e.done, e.total)
            )
    except Interrupted as exc:
        done = getattr(exc, "partial", None)
        if done is not None:
            _print_robust(args, done, interrupted=True)
        raise
    _print_robust(args, result)


def _print_robust(args: argparse.Namespace, result: Any, interrupted: bool = False) -> None:
    if args.json:
        out = result.to_json_dict()
        if interrupted:
            out["interrupted"] = True
        print(json.dumps(out))
        return
    um = _micro() + "m"
    cases = result.cases
    swept = "t_a_s" in cases
    worst = cases[cases["worst"]].iloc[0]
    at = f"psi = {worst.psi_deg:g} deg" + (f", t_a = {worst.t_a_s:g} s" if swept else "")
    if result.uncertainty_s is not None:
        du, ddu = result.uncertainty_s
        where = f"T = {result.T_s:.4f} +/- {du:.4g} s, dT = {result.dT_s:.4f} +/- {ddu:.4g} s"
    else:
        where = f"T = {result.T_s:.4f} s, dT = {result.dT_s:.4f} s"
    lines = [
        f"robust schedule over {len(cases)} case{'s' if len(cases) > 1 else ''}, "
        f"method {result.method}: {where}",
        f"worst-case R = {result.worst_case_R_um:.3f} {um} (at {at})",
        f"found by {result.found_by}; {result.evaluations} evaluations ({result.runs} runs), "
        f"{result.termination}, {result.wall_time_s:.1f} s",
        "",
        f"{'psi (deg)':>9}"
        + (f" {'t_a (s)':>7}" if swept else "")
        + f" {'R (' + um + ')':>10} {'own opt. (' + um + ')':>15} {'at T (s)':>9} {'dT (s)':>8}"
        f" {'worse (' + um + ')':>11} {'worse (%)':>9}  own optimum found by",
    ]
    for row in cases.itertuples(index=False):
        if not isinstance(row.own_optimum_method, str):  # interrupted before its own optimum
            own = f" {'-':>15} {'-':>9} {'-':>8} {'-':>11} {'-':>9}  not searched yet"
        else:
            own = (
                f" {_r(row.own_optimum_R_um):>15} {row.own_optimum_T_s:9.4f}"
                f" {row.own_optimum_dT_s:8.4f} {row.worse_by_um:11.3f}"
                f" {row.worse_by_percent:9.2f}  {row.own_optimum_method} from "
                f"{row.own_optimum_start}"
            )
        lines.append(
            f"{row.psi_deg:9g}"
            + (f" {row.t_a_s:7g}" if swept else "")
            + f" {_r(row.R_um):>10}"
            + own
        )
    print("\n".join(line.rstrip() for line in lines))


def _human_optimum(result: Any) -> str:
    um = _micro() + "m"
    kind = "rise 0 -> 1 A (run-down)" if result.run_down else "drop 1 -> 0 A (run-up)"
    lines = [f"psi = {result.psi_deg:g} deg, method {result.method}, current {kind}"]
    its = result.iterations
    if result.method == "evolution" and len(its):
        lines.append(
            f"{'iter':>4}  {'point':<9} {'T (s)':>8} {'dT (s)':>8} {'R (' + um + ')':>10}"
            f"  {'edges (s)':>16}  step"
        )
        for k, group in its.groupby("iteration", sort=True):
            for i, row in enumerate(group.itertuples(index=False)):
                head = f"{k:>4}" if i == 0 else "    "
                edges = f"{row.edge_T_s:.4g} x {row.edge_dT_s:.4g}" if i == 0 else ""
                step = row.step if i == 0 else ""
                lines.append(
                    f"{head}  {row.point:<9} {row.T_s:8.4f} {row.dT_s:8.4f} {_r(row.R_um):>10}"
                    f"  {edges:>16}  {step}"
                )
    elif len(result.history):
        lines.append(f"{len(result.history)} evaluations (no hypercube iterations)")
    if result.uncertainty_s is not None:
        du, ddu = result.uncertainty_s
        where = f"T = {result.T_s:.4f} +/- {du:.4g} s, dT = {result.dT_s:.4f} +/- {ddu:.4g} s"
    else:
        where = f"T = {result.T_s:.4f} s, dT = {result.dT_s:.4f} s"
    lines.append(
        f"optimum: {where}, R = {result.R_um:.3f} {um} "
        f"({result.evaluations} evaluations, {result.termination}, "
        f"{result.wall_time_s:.2f} s)"
    )
    return "\n".join(line.rstrip() for line in lines)
