"""``mrsfd simulate``: one run through the speed and current schedules."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING, Any

from mrsfd.cli.options import UsageError, _config, _finite_float, _speed
from mrsfd.cli.output import _check_outputs, _micro, _raise_unwritten, _write_outputs

if TYPE_CHECKING:
    from mrsfd.config import Config
    from mrsfd.results import SimulationResult
    from mrsfd.schedules import CurrentSchedule


def add_parser(commands: Any) -> None:
    sim = commands.add_parser(
        "simulate",
        help="run the rotor through its speed and current schedules",
        description="Run one simulation. Defaults: the article's rotor and run-up "
        "(150 -> 250 rad/s from 10.2 s over 1 s), psi = 240 deg, a constant 1 A, "
        "t_end = 13 s, starting on the settled orbit at t_0.",
    )
    sim.add_argument(
        "--config", metavar="FILE", help="TOML configuration (see 'mrsfd config show')"
    )
    sim.add_argument("--psi", type=_finite_float, metavar="DEG", help="unbalance phase (240)")
    sim.add_argument(
        "--current",
        type=_finite_float,
        metavar="AMPS",
        help="the constant current, the start of a drop or the end of a rise (1.0)",
    )
    sim.add_argument("--drop-start", type=_finite_float, metavar="S", help="T: linear drop to 0 A")
    sim.add_argument("--drop-duration", type=_finite_float, metavar="S", help="dT of the drop")
    sim.add_argument(
        "--run-down",
        action="store_true",
        help="the mirror deceleration (250 -> 150 rad/s for the article's run-up), from the "
        "settled orbit at the higher speed",
    )
    sim.add_argument(
        "--rise-start", type=_finite_float, metavar="S", help="T: linear rise from 0 A"
    )
    sim.add_argument("--rise-duration", type=_finite_float, metavar="S", help="dT of the rise")
    sim.add_argument("--t-end", type=_finite_float, metavar="S", help="end of the run (13)")
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--csv", metavar="FILE", help="write the time history as CSV")
    sim.add_argument(
        "--plot",
        metavar="FILE",
        help="write an image (its suffix: .png, .pdf, .svg, ...; PNG without one): radial "
        "displacement, orbit, schedules",
    )
    sim.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.outputs import CSV, image_format, image_suffixes

    _check_outputs(("--csv", args.csv, CSV), ("--plot", args.plot, image_suffixes))
    config = _config(args)
    config = config.replace(speed=_speed(config, args), current=_current(config, args))
    overrides: dict[str, Any] = {"record": True}
    if args.psi is not None:
        overrides["unbalance_phase_deg"] = args.psi
    if args.t_end is not None:
        overrides["t_end_s"] = args.t_end
    result = config.simulate(**overrides)

    writes = []
    if args.csv:
        writes.append(("--csv", args.csv, lambda f: result.to_dataframe().to_csv(f, index=False)))
    if args.plot:
        fmt = image_format(args.plot)
        writes.append(("--plot", args.plot, lambda f: _write_plot(result, f, fmt)))
    failed = _write_outputs(writes)
    if args.json:
        print(json.dumps(result.summary()))
    else:
        print(_human_summary(result))
    _raise_unwritten(failed)


def _current(config: Config, args: argparse.Namespace) -> CurrentSchedule:
    from mrsfd.schedules import ConstantCurrent, LinearCurrentRamp

    drop = _pair(args, "drop")
    rise = _pair(args, "rise")
    if drop and rise:
        raise UsageError("--drop-* and --rise-* cannot be combined")
    if rise and not args.run_down:
        raise UsageError(
            "--rise-start/--rise-duration describe the current rise of a run-down: add "
            "--run-down, or use --drop-start/--drop-duration for the run-up"
        )
    amps = 1.0 if args.current is None else args.current
    if drop:
        return LinearCurrentRamp.drop(start_s=drop[0], duration_s=drop[1], from_a=amps)
    if rise:
        return LinearCurrentRamp.rise(start_s=rise[0], duration_s=rise[1], to_a=amps)
    if args.current is not None:
        return ConstantCurrent(args.current)
    return config.current


def _pair(args: argparse.Namespace, name: str) -> tuple[float, float] | None:
    start = getattr(args, f"{name}_start")
    duration = getattr(args, f"{name}_duration")
    if start is None and duration is None:
        return None
    if start is None or duration is None:
        raise UsageError(f"--{name}-start and --{name}-duration go together")
    return (start, duration)


def _write_plot(result: SimulationResult, path: str, fmt: str = "png") -> None:
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError("--plot needs matplotlib: pip install matplotlib") from exc
    from mrsfd.plotting import plot_overview

    fig = plot_overview(result, fig=Figure(figsize=(11.0, 7.5)))
    fig.savefig(path, dpi=110, format=fmt)


def _human_summary(result: SimulationResult) -> str:
    um = _micro() + "m"
    s = result.summary()
    a, b = result.window_s
    psi = result.options.unbalance_phase_deg
    first = (
        f"R = {s['max_radial_displacement_um']:.3f} {um} at t = {result.time_of_max_s:.4f} s "
        f"(max radial displacement in [{a:g}, {b:g}] s)"
    )
    run = (
        f"max over the run: {s['max_radial_displacement_run_um']:.3f} {um} "
        f"at t = {result.time_of_max_run_s:.4f} s"
    )
    film = (
        f"min film thickness: {s['min_film_thickness_um']:.3f} {um} "
        f"at t = {result.time_of_min_film_s:.4f} s"
    )
    what = (
        f"psi = {psi:g} deg; speed: {_describe(result.speed)}; "
        f"current: {_describe(result.current)}; "
        f"run {result.start_time_s:g} to {result.options.t_end_s:g} s"
    )
    cost = (
        f"solver: {result.steps} steps ({result.rejected_steps} rejected), "
        f"{result.rhs_evaluations} right-hand sides, "
        f"{result.film_force_evaluations} film forces, wall time {result.wall_time_s:.3f} s"
    )
    return f"{first}\n{run}\n{film}\n{what}\n{cost}"


def _describe(schedule: Any) -> str:
    data = schedule.to_dict()
    kind = data.pop("kind")
    if kind == "table":
        return f"table of {len(data['time_s'])} points"

    def value(v: Any) -> str:  # the knots of a pwl or pchip schedule are lists
        if isinstance(v, (list, tuple)):
            return "[" + ",".join(value(x) for x in v) + "]"
        return f"{v:g}" if isinstance(v, (int, float)) else str(v)

    return kind + " " + " ".join(f"{k}={value(v)}" for k, v in data.items())
