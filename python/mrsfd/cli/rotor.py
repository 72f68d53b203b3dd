"""``mrsfd rotor``: the command line of a rotor on dampers described in TOML (see
``mrsfd.general.loads_rotor_model``; docs/rotors.md).

    mrsfd rotor show ROTOR.toml                    # sizes, critical speeds free and locked
    mrsfd rotor simulate ROTOR.toml --drop-start 10.5 --drop-duration 0.6 --json
    mrsfd rotor optimize ROTOR.toml --speed 150,450,10.2,1 --json
    mrsfd rotor response ROTOR.toml --speeds 100:500:41 --current 0
    mrsfd rotor sweep ROTOR.toml --param T=10.3:11.1:9 --param dT=0.2:1.0:5 --out rows.parquet

Speeds are cosine ramps FROM,TO,START,DURATION (rad/s, rad/s, s, s; default the article's
150,250,10.2,1). Runs start on the settled orbit at the ramp's start unless ``--from-rest``.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from mrsfd.cli.options import UsageError, _finite_float, _positive_int
from mrsfd.cli.output import _check_outputs, _raise_unwritten, _write_outputs
from mrsfd.cli.progress import _progress


def _speed_spec(text: str) -> tuple[float, float, float, float]:
    parts = [float(p) for p in text.split(",")]
    if len(parts) != 4 or not all(math.isfinite(p) for p in parts):
        raise ValueError(text)
    return (parts[0], parts[1], parts[2], parts[3])


_speed_spec.__name__ = "FROM,TO,START,DURATION"


def _grid(text: str) -> list[float]:
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(text)
    a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(text)
    from mrsfd.response import MAX_SPEEDS

    if n > MAX_SPEEDS:  # refused before the list is built
        raise argparse.ArgumentTypeError(f"COUNT = {n} in {text!r} (allowed: at most {MAX_SPEEDS})")
    return [a] if n == 1 else [a + (b - a) * i / (n - 1) for i in range(n)]


_grid.__name__ = "FROM:TO:COUNT"


def add_parser(commands: Any) -> None:
    """Add ``rotor`` and its subcommands to the ``mrsfd`` parser's ``commands``."""
    rotor = commands.add_parser(
        "rotor",
        help="a rotor of many DOFs on squeeze film dampers, from TOML (docs/rotors.md)",
        description="Run, optimize or analyse a multi-DOF rotor on MR squeeze film dampers "
        "described in a TOML file (shaft elements, discs, bearings, unbalances, [[dampers]]).",
    )
    verbs = rotor.add_subparsers(dest="verb", required=True, metavar="VERB")

    def common(p: argparse.ArgumentParser, speed: bool = True) -> None:
        p.add_argument("file", metavar="ROTOR.toml", help="the rotor")
        if speed:
            p.add_argument(
                "--speed",
                type=_speed_spec,
                metavar="FROM,TO,START,DURATION",
                help="cosine speed ramp (150,250,10.2,1)",
            )
            p.add_argument("--psi", type=_finite_float, metavar="DEG", help="turn every unbalance")
            p.add_argument("--from-rest", action="store_true", help="start at rest, not settled")
            p.add_argument("--t-end", type=_finite_float, metavar="S", help="end of the run")
        p.add_argument("--json", action="store_true", help="print one JSON object")

    show = verbs.add_parser("show", help="sizes, modes kept, critical speeds free and locked")
    common(show, speed=False)
    show.set_defaults(run=_show)

    sim = verbs.add_parser("simulate", help="one run-up")
    common(sim)
    sim.add_argument("--current", type=_finite_float, metavar="AMPS", help="constant (1)")
    sim.add_argument("--drop-start", type=_finite_float, metavar="S", help="T of a drop to 0 A")
    sim.add_argument("--drop-duration", type=_finite_float, metavar="S", help="ΔT of the drop")
    sim.add_argument("--plot", metavar="FILE", help="PNG: radial displacement at the outputs")
    sim.set_defaults(run=_simulate)

    opt = verbs.add_parser("optimize", help="the drop (T, ΔT) that minimizes R (evolution)")
    common(opt)
    opt.add_argument(
        "--max-evaluations", type=_positive_int, metavar="N", help="run-up budget (2000)"
    )
    opt.set_defaults(run=_optimize)

    resp = verbs.add_parser("response", help="settled orbit amplitudes at constant speeds")
    common(resp, speed=False)
    resp.add_argument("--speeds", type=_grid, required=True, metavar="FROM:TO:COUNT")
    resp.add_argument("--current", type=_finite_float, metavar="AMPS", help="held current (1)")
    resp.add_argument("--csv", metavar="FILE", help="write the table as CSV")
    resp.set_defaults(run=_response)

    _add_sweep(verbs, common)


def _add_sweep(verbs: Any, common: Any) -> None:
    sweep = verbs.add_parser("sweep", help="R over a design of T, dT, psi (docs/sweeps.md)")
    common(sweep)
    sweep.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUES",
        help="T, dT or psi as START:STOP:N, V1,V2 or LO:HI (repeatable)",
    )
    sweep.add_argument("--design", choices=("grid", "random", "lhs"), default="grid")
    sweep.add_argument("--samples", type=int, metavar="N", help="points of a random/lhs design")
    sweep.add_argument("--seed", type=int, metavar="N", help="seed of a random/lhs design")
    sweep.add_argument("--out", metavar="FILE", help="write the rows (.parquet or .csv)")
    sweep.set_defaults(run=_sweep)


def _sweep(args: argparse.Namespace) -> None:
    from mrsfd.general import sweep_rotor
    from mrsfd.outputs import CSV, PARQUET

    params: dict[str, str] = {}
    for item in args.param:
        name, sep, values = item.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--param {item!r}: write NAME=VALUES (e.g. T=10.3:11.1:9)")
        params[name.strip()] = values.strip()
    if not params:
        raise UsageError("give at least one --param NAME=VALUES")
    _check_outputs(("--out", args.out, (*CSV, *PARQUET, "")))  # no suffix: Parquet, as before
    rows = sweep_rotor(
        _model(args),
        params,
        speed=_speed(args),
        options=_options(args),
        design=args.design,
        samples=args.samples,
        seed=args.seed,
    )
    failed = []
    if args.out:
        csv = args.out.lower().endswith(CSV)  # as the check, whatever the case
        write = rows.to_csv if csv else rows.to_parquet
        failed = _write_outputs([("--out", args.out, lambda f: write(f, index=False))])
    ok = rows[rows.status == 0]
    best = ok.nsmallest(1, "R_um")
    if args.json:
        out = {"points": len(rows), "ok": len(ok), "best": best.to_dict(orient="records")}
        print(json.dumps(out))
    elif len(best):
        b = best.iloc[0]
        shown = ", ".join(f"{n} = {b[n]:g}" for n in params if n in b)
        print(f"{len(ok)} of {len(rows)} points ran; smallest R = {b['R_um']:.3f} μm at {shown}")
    else:
        print(f"0 of {len(rows)} points ran")
    _raise_unwritten(failed)


def _model(args: argparse.Namespace) -> Any:
    from mrsfd.general import load_rotor_model

    return load_rotor_model(args.file)


def _speed(args: argparse.Namespace) -> Any:
    from mrsfd.schedules import CosineRamp

    if args.speed is None:
        return CosineRamp.article_run_up()
    a, b, start, duration = args.speed
    return CosineRamp(from_rad_s=a, to_rad_s=b, start_s=start, duration_s=duration)


def _options(args: argparse.Namespace, **changes: Any) -> Any:
    from mrsfd.general import RotorRunOptions

    fields: dict[str, Any] = {"initial": "rest" if args.from_rest else "settled", **changes}
    if args.psi is not None:
        fields["unbalance_phase_deg"] = args.psi
    if args.t_end is not None:
        fields["t_end_s"] = args.t_end
    return RotorRunOptions(**fields)


def _show(args: argparse.Namespace) -> None:
    model = _model(args)
    out: dict[str, Any] = {
        "nodes": model.node_count,
        "dampers": [d.node for d in model.dampers],
        "outputs": list(model.outputs),
        "modes": model.modes,
        "coordinates": int(model.transform.shape[1]),
    }
    # The slow part: each is some 450 eigenproblems of the whole (unreduced) model, by
    # shift-invert Arnoldi from 400 states up (docs/theory/multi-dof.md §10.1): 6 elements
    # 1.5 s, 50 elements 14 s, 200 elements 2 min on 2 cores.
    with _progress(not args.json, "critical speeds, dampers free and locked", 2) as tick:
        for state in ("free", "locked"):
            speeds = model.critical_speeds(count=3, dampers=state)
            out[f"critical_speeds_{state}_rad_s"] = [c.speed_rad_s for c in speeds]
            tick()
    if args.json:
        print(json.dumps(out))
        return
    print(
        f"{out['nodes']} nodes, dampers at {out['dampers']}, outputs {out['outputs']}, "
        f"{out['coordinates']} coordinates ({out['modes']} modes kept)"
    )
    for state in ("free", "locked"):
        speeds = ", ".join(f"{w:.1f}" for w in out[f"critical_speeds_{state}_rad_s"])
        print(f"critical speeds, dampers {state}: {speeds} rad/s")


def _simulate(args: argparse.Namespace) -> None:
    from mrsfd.general import simulate_rotor
    from mrsfd.outputs import image_suffixes
    from mrsfd.schedules import ConstantCurrent, LinearCurrentRamp

    _check_outputs(("--plot", args.plot, image_suffixes))
    if (args.drop_start is None) != (args.drop_duration is None):
        raise UsageError("--drop-start and --drop-duration go together")
    amps = 1.0 if args.current is None else args.current
    if args.drop_start is not None:
        current: Any = LinearCurrentRamp.drop(args.drop_start, args.drop_duration, from_a=amps)
    else:
        current = ConstantCurrent(amps)
    result = simulate_rotor(
        _model(args),
        speed=_speed(args),
        current=current,
        options=_options(args, record=bool(args.plot)),
    )
    failed = []
    if args.plot:
        failed = _write_plot(result, args.plot)
    out = {
        "R_um": result.R_um,
        "output_node": result.output_node,
        "time_of_max_s": result.time_of_max_s,
        "R_by_node_um": {str(k): v for k, v in result.R_by_node_um.items()},
        "min_film_by_node_um": {str(k): 1e6 * v for k, v in result.min_film_by_node_m.items()},
        "steps": result.stats["steps"],
        "wall_time_s": result.stats["wall_time_s"],
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"R = {out['R_um']:.3f} μm at node {out['output_node']} "
            f"(t = {out['time_of_max_s']:.4f} s); per node "
            + ", ".join(f"{k}: {v:.3f}" for k, v in out["R_by_node_um"].items())
            + f" μm; {out['steps']} steps in {out['wall_time_s'] * 1e3:.0f} ms"
        )
    _raise_unwritten(failed)


def _write_plot(result: Any, path: str) -> list[str]:
    """The radial displacement at the outputs, in the format of ``path``'s suffix (PNG without
    one); the message if it could not be written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mrsfd.outputs import image_format

    figure = result.plot_radial().figure
    fmt = image_format(path)
    try:
        return _write_outputs([("--plot", path, lambda f: figure.savefig(f, dpi=120, format=fmt))])
    finally:
        plt.close(figure)


def _optimize(args: argparse.Namespace) -> None:
    from mrsfd.general import optimize_rotor

    result = optimize_rotor(
        _model(args),
        speed=_speed(args),
        psi_deg=0.0 if args.psi is None else args.psi,
        options=_options(args),
        max_evaluations=args.max_evaluations or 2000,
    )
    if args.json:
        print(json.dumps(result.to_json_dict()))
    else:
        print(
            f"T = {result.T_s:.4f} s, ΔT = {result.dT_s:.4f} s, R = {result.R_um:.3f} μm "
            f"({result.evaluations} run-ups, {result.wall_time_s:.1f} s, {result.termination})"
        )


def _response(args: argparse.Namespace) -> None:
    from mrsfd.general import RotorRunOptions, steady_response_rotor
    from mrsfd.outputs import CSV
    from mrsfd.schedules import ConstantCurrent

    _check_outputs(("--csv", args.csv, CSV))
    table = steady_response_rotor(
        _model(args),
        args.speeds,
        ConstantCurrent(1.0 if args.current is None else args.current),
        RotorRunOptions(),
    )
    failed = []
    if args.csv:
        failed = _write_outputs([("--csv", args.csv, lambda f: table.to_csv(f, index=False))])
    if args.json:
        print(json.dumps({"rows": table.to_dict(orient="records")}))
    else:
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    _raise_unwritten(failed)
