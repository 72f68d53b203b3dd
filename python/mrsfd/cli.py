"""The ``mrsfd`` command.

    mrsfd simulate [--config FILE] [--psi DEG] [--current AMPS]
                   [--drop-start S --drop-duration S] [--run-down]
                   [--rise-start S --rise-duration S] [--t-end S]
                   [--json] [--csv FILE] [--plot FILE]
    mrsfd critical-speeds [--config FILE] [--json]
    mrsfd config show

Every error is one line ``mrsfd: error: ...`` on stderr: exit code 2 for bad usage or input
(flags, configuration, values out of range), 1 for a run that failed (contact, solver, files).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from mrsfd.config import Config, article_toml, load_config
from mrsfd.errors import InvalidInputError, MrsfdError
from mrsfd.linear import critical_speeds
from mrsfd.results import SimulationResult
from mrsfd.schedules import (
    ConstantCurrent,
    CosineRamp,
    CurrentSchedule,
    LinearCurrentRamp,
)

__all__ = ["main"]

EXIT_FAILURE = 1
EXIT_USAGE = 2


class UsageError(Exception):
    """Flags that do not go together (exit code 2)."""


class OutputError(Exception):
    """A result file could not be written (exit code 1)."""


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error instead of usage + error."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _finite_float(text: str) -> float:
    value = float(text)  # argparse turns the ValueError into "invalid finite number value"
    if not math.isfinite(value):
        raise ValueError(text)
    return value


_finite_float.__name__ = "finite number"


def build_parser() -> argparse.ArgumentParser:
    from mrsfd import __version__

    parser = _Parser(
        prog="mrsfd",
        description="A rotor with magnetorheological squeeze film dampers passing its critical "
        "speed (Jeffcott rotor, SPEC.md).",
    )
    parser.add_argument("--version", action="version", version=f"mrsfd {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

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
        help="write a PNG: radial displacement, orbit, schedules",
    )
    sim.set_defaults(run=_simulate)

    crit = commands.add_parser(
        "critical-speeds",
        help="the linear critical speeds with the dampers free and locked",
        description="The linear critical speeds (SPEC 3): dampers free (springs only) and locked.",
    )
    crit.add_argument("--config", metavar="FILE", help="TOML configuration")
    crit.add_argument("--json", action="store_true", help="print one JSON object")
    crit.set_defaults(run=_critical_speeds)

    cfg = commands.add_parser("config", help="the configuration file")
    cfg_commands = cfg.add_subparsers(dest="config_command", required=True, metavar="ACTION")
    show = cfg_commands.add_parser("show", help="print the default (the article's) TOML")
    show.set_defaults(run=_config_show)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    try:
        args = build_parser().parse_args(argv)
        args.run(args)
        sys.stdout.flush()
        return 0
    except SystemExit as exc:  # --help and --version
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except (UsageError, InvalidInputError) as exc:  # includes ConfigError
        return _fail(exc, EXIT_USAGE)
    except (MrsfdError, OutputError) as exc:  # contact, solver, files
        return _fail(exc, EXIT_FAILURE)
    except BrokenPipeError:
        # The reader went away (``mrsfd ... | head``): stop quietly.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_FAILURE
    except ImportError as exc:
        return _fail(exc, EXIT_FAILURE)
    except KeyboardInterrupt:
        print("mrsfd: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if os.environ.get("MRSFD_TRACEBACK"):
            raise
        return _fail(
            f"internal error ({type(exc).__name__}: {exc}); "
            "set MRSFD_TRACEBACK=1 to see the traceback, and please report it",
            EXIT_FAILURE,
        )


def _fail(error: object, code: int) -> int:
    message = " ".join(str(error).split())  # one line, whatever the exception held
    print(f"mrsfd: error: {message}", file=sys.stderr)
    return code


# simulate


def _simulate(args: argparse.Namespace) -> None:
    config = load_config(args.config) if args.config else Config.article()
    config = config.replace(speed=_speed(config, args), current=_current(config, args))
    overrides: dict[str, Any] = {"record": True}
    if args.psi is not None:
        overrides["unbalance_phase_deg"] = args.psi
    if args.t_end is not None:
        overrides["t_end_s"] = args.t_end
    result = config.simulate(**overrides)

    if args.csv:
        _write(args.csv, "the CSV", lambda: result.to_dataframe().to_csv(args.csv, index=False))
    if args.plot:
        _write(args.plot, "the plot", lambda: _write_plot(result, args.plot))
    if args.json:
        print(json.dumps(result.summary()))
    else:
        print(_human_summary(result))


def _speed(config: Config, args: argparse.Namespace) -> Any:
    if not args.run_down:
        return config.speed
    if not isinstance(config.speed, CosineRamp):
        raise UsageError(
            f"--run-down mirrors a cosine_ramp [speed], but the configuration has a "
            f"{config.speed.kind} speed"
        )
    return config.speed if config.speed.is_run_down else config.speed.mirrored()


def _current(config: Config, args: argparse.Namespace) -> CurrentSchedule:
    drop = _pair(args, "drop")
    rise = _pair(args, "rise")
    if drop and rise:
        raise UsageError("--drop-* and --rise-* cannot be combined")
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


def _write(path: str, what: str, write: Callable[[], object]) -> None:
    try:
        write()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OutputError(f"cannot write {what} to {path}: {reason}") from None


def _write_plot(result: SimulationResult, path: str) -> None:
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError("--plot needs matplotlib: pip install matplotlib") from exc
    from mrsfd.plotting import plot_overview

    fig = plot_overview(result, fig=Figure(figsize=(11.0, 7.5)))
    fig.savefig(path, dpi=110, format="png")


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
    return kind + " " + " ".join(f"{k}={v:g}" for k, v in data.items())


def _micro() -> str:
    """μ where the terminal can print it, u elsewhere."""
    try:
        "μ".encode(sys.stdout.encoding or "ascii")
    except (UnicodeEncodeError, LookupError):
        return "u"
    return "μ"


# critical-speeds and config


def _critical_speeds(args: argparse.Namespace) -> None:
    config = load_config(args.config) if args.config else Config.article()
    speeds = critical_speeds(config.model)
    if args.json:
        print(json.dumps(speeds.to_dict()))
        return
    rpm = 60.0 / (2.0 * math.pi)
    print(
        f"dampers free (cage springs only): {speeds.free_rad_s:.1f} rad/s "
        f"({speeds.free_rad_s * rpm:.0f} rpm)"
    )
    print(
        f"dampers locked (journal held):    {speeds.locked_rad_s:.1f} rad/s "
        f"({speeds.locked_rad_s * rpm:.0f} rpm)"
    )


def _config_show(args: argparse.Namespace) -> None:
    sys.stdout.write(article_toml())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
