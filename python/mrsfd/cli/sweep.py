"""``mrsfd sweep``: R over a design of any parameters, into a resumable Parquet dataset
(docs/sweeps.md), here or on Dask."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from mrsfd.cli.options import (
    OutputError,
    UsageError,
    _non_negative_int,
    _param_spec,
    _positive_int,
)
from mrsfd.cli.output import _micro
from mrsfd.cli.progress import _SweepBar


def add_parser(commands: Any) -> None:
    sw = commands.add_parser(
        "sweep",
        help="a parameter study: R over a grid, random or Latin-hypercube design of any "
        "parameters, into a resumable Parquet dataset (docs/sweeps.md)",
        description="Run every point of a design on the base configuration and write one row "
        "per point into PATH.parquet/ (one part per chunk; the same command again computes only "
        "what is missing). Parameters are named as in the TOML (rotor.unbalance_eccentricity_m, "
        "speed.duration_s, damper.clearance_m, current.from_a, ...) or T, dT, psi. Values: "
        "START:STOP:N, V, V1,V2,..., or LO:HI for --design random|lhs.",
    )
    sw.add_argument(
        "study",
        nargs="?",
        metavar="STUDY.toml",
        help="a study file ([study] table, docs/sweeps.md)",
    )
    sw.add_argument("--config", metavar="FILE", help="base TOML configuration (the article's)")
    sw.add_argument(
        "--param",
        action="append",  # repeats: one parameter per flag
        type=_param_spec,
        metavar="NAME=VALUES",
        help="a swept parameter, e.g. T=10.3:11.1:41, psi=0,120,240, dT=0.1:1.0 (a range)",
    )
    sw.add_argument("--design", choices=("grid", "random", "lhs"), help="the design (grid)")
    sw.add_argument("--samples", type=_positive_int, metavar="N", help="points of random|lhs")
    sw.add_argument("--seed", type=_non_negative_int, metavar="S", help="seed of random|lhs (0)")
    sw.add_argument("--out", required=True, metavar="PATH.parquet", help="the output dataset")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler")
    where.add_argument(
        "--dask-local",
        type=_positive_int,
        metavar="N",
        help="run on a Dask LocalCluster of N worker processes, started and stopped here",
    )
    sw.add_argument("--chunk-size", type=_positive_int, metavar="N", help="points per chunk")
    sw.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    sw.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    import contextlib

    from mrsfd.config import load_config
    from mrsfd.sweep import run_study
    from mrsfd.sweep.design import Design
    from mrsfd.sweep.study import Study, load_study

    if not args.out.strip():  # '' would be the current folder
        raise UsageError("--out is empty: give the dataset's folder, e.g. --out study.parquet")
    params: dict[str, Any] = {}
    settings: dict[str, Any] = {"design": None, "samples": None, "seed": None}
    config = None
    if args.study:
        study_file = load_study(args.study)
        params.update(study_file.params)
        settings.update(design=study_file.design, samples=study_file.samples, seed=study_file.seed)
        config = study_file.config
    if args.config:
        if config is not None:
            raise UsageError(f"{args.study} has its base configuration: --config cannot be added")
        config = load_config(args.config)
    given: set[str] = set()
    for name, spec in args.param or []:
        if name in given:
            raise UsageError(f"--param {name} given twice")
        given.add(name)
        params[name] = spec  # the command line wins over the study file
    if not params:
        raise UsageError("nothing to sweep: give --param NAME=VALUES or a study file")
    for key in settings:
        if getattr(args, key) is not None:
            settings[key] = getattr(args, key)
    with contextlib.ExitStack() as stack:
        # On a terminal the bar shows from the start: a large design takes seconds to build,
        # cut into chunks and fingerprint before its first chunk runs.
        bar = stack.enter_context(_SweepBar(sys.stdout.isatty() and not args.json))
        design = Design.build(
            params,
            config,
            design=settings["design"] or "grid",
            samples=settings["samples"],
            seed=settings["seed"],
        )
        bar.preparing(f"preparing {design.size} points")
        client = _dask_client(args, stack)

        told: list[str] = []

        def progress(event: Any) -> None:  # a damaged part is named once, before any work
            for message in event.damaged:
                if message not in told:
                    told.append(message)
                    print(f"mrsfd: {message}: computing its chunk again", file=sys.stderr)
            bar.event(event)

        try:
            rows = run_study(
                Study(design),
                engine="local" if client is None else "dask",
                client=client,
                out=args.out,
                chunk_size=args.chunk_size,
                on_progress=progress,
            )
        except OSError as exc:
            where = exc.filename or args.out
            raise OutputError(f"cannot write the sweep to {where}: {exc.strerror or exc}") from None
    summary = _sweep_summary(rows, args, "local" if client is None else "dask")
    if args.json:
        print(json.dumps(summary))
    else:
        print(_human_sweep_summary(summary))


def _dask_client(args: argparse.Namespace, stack: Any) -> Any:
    """The Dask client of --scheduler or --dask-local (closed with ``stack``), or None."""
    if args.scheduler is None and args.dask_local is None:
        return None
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            "--scheduler and --dask-local need dask.distributed: pip install 'dask[distributed]'"
        ) from exc
    if args.dask_local is not None:
        from mrsfd.sweep.engines import local_cluster

        return stack.enter_context(local_cluster(args.dask_local))
    from mrsfd.sweep.engines import connect_scheduler

    try:  # the form checked, the connection and Dask's handshake bounded
        return stack.enter_context(connect_scheduler(args.scheduler, name="--scheduler"))
    except (OSError, TimeoutError) as exc:
        raise OutputError(f"--scheduler: {exc}") from None


def _sweep_summary(rows: Any, args: argparse.Namespace, engine: str) -> dict[str, Any]:
    study = rows.attrs["study"]
    names = [p["name"] for p in study["params"]]
    wall = rows.attrs["wall_time_s"]
    computed = rows.attrs["computed"]
    failures = rows.loc[rows["status"] != 0, "status_name"].value_counts()
    ok = rows[rows["status"] == 0]
    best = None
    if len(ok):
        row = ok.loc[ok["R_um"].idxmin()]
        best = {
            "point": int(row["point"]),
            "R_um": float(row["R_um"]),
            "R_run_um": float(row["R_run_um"]),
            "params": {n: _plain(row[n]) for n in names},
        }
    return {
        "out": args.out,
        "design": study["design"],
        "params": names,
        "points": study["points"],
        "computed": computed,
        "from_earlier_runs": len(rows) - computed,
        "engine": engine,
        "wall_time_s": wall,
        "points_per_s": computed / wall if wall > 0 and computed else None,
        "failures": {str(k): int(v) for k, v in failures.items()},
        "best": best,
        "fingerprint": rows.attrs["fingerprint"],
        "workers": _sweep_workers(rows.attrs.get("computed_by", {})),
    }


def _sweep_workers(computed_by: dict[int, tuple[str, int]]) -> list[dict[str, Any]]:
    """Where this run's chunks were computed: one entry per worker (address, or "local")."""
    chunks: dict[tuple[str, int], int] = {}
    for where in computed_by.values():
        chunks[tuple(where)] = chunks.get(tuple(where), 0) + 1
    return [{"worker": w, "pid": pid, "chunks": n} for (w, pid), n in sorted(chunks.items())]


def _plain(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value


def _human_sweep_summary(s: dict[str, Any]) -> str:
    um = _micro() + "m"
    rate = f", {s['points_per_s']:.1f} points/s" if s["points_per_s"] else ""
    on = f" on {len(s['workers'])} workers" if s["engine"] == "dask" else ""
    lines = [
        f"sweep: {s['points']} points ({s['design']} over {', '.join(s['params'])}) in {s['out']}",
        f"computed {s['computed']} points in {s['wall_time_s']:.2f} s{rate} ({s['engine']} "
        f"engine{on}); {s['from_earlier_runs']} from earlier runs",
    ]
    failed = ", ".join(f"{n} {name}" for name, n in s["failures"].items())
    lines.append(f"failures: {failed or 'none'}")
    if s["best"] is not None:
        b = s["best"]
        at = ", ".join(
            f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in b["params"].items()
        )
        lines.append(f"best: R = {b['R_um']:.3f} {um} at {at} (point {b['point']})")
    return "\n".join(lines)
