"""The ``mrsfd`` command.

    mrsfd simulate [--config FILE] [--psi DEG] [--current AMPS]
                   [--drop-start S --drop-duration S] [--run-down]
                   [--rise-start S --rise-duration S] [--t-end S]
                   [--json] [--csv FILE] [--plot FILE]
    mrsfd optimize [--config FILE] [--psi DEG[,DEG...]] [--method evolution|nelder-mead|direct]
                   [--start T,DT] [--step S] [--tol S] [--run-down] [--json]
                   [--robust psi=DEG,DEG,... [--robust t_a=START:STOP:N]]
    mrsfd phase-independent [--config FILE] [--reference-psi DEG] [--check-psi DEG] [--json]
    mrsfd critical-speeds [--config FILE] [--json]
    mrsfd frequency-response [--config FILE] [--currents A,A,...] [--speeds START:STOP:N]
                   [--json] [--csv FILE] [--plot FILE]
    mrsfd reproduce [--config FILE] [--out DIR] [--force] [--quick] [--html] [--formats png,pdf]
    mrsfd sweep [STUDY.toml] [--config FILE] [--param NAME=VALUES]... [--design grid|random|lhs]
                [--samples N] [--seed S] --out PATH.parquet
                [--scheduler ADDRESS | --dask-local N] [--chunk-size N] [--json]
    mrsfd landscape PATH.parquet --plot FILE [--x NAME --y NAME] [--worst-case NAME]
                [--path OPTIMIZE.json]
    mrsfd design [--family linear|pwl|pchip|speed|feedback] [--knots N] [--objective window|run]
                [--energy-weight W] [--robust psi=...] [--robust t_a=...] [--robust e_T=...]
                [--method evolution|nelder-mead|direct|cma] [--coil-time-constant S]
                [--max-rate A_PER_S] [--max-evaluations N] [--config FILE] [--json]
                [--plot FILE] [--save FILE.toml]
    mrsfd config show

Every error is one line ``mrsfd: error: ...`` on stderr: exit code 2 for bad usage or input
(flags, configuration, values out of range), 1 for a run that failed (contact, solver, files).
Ctrl-C stops any command within a fraction of a second with the one line ``mrsfd: interrupted``
and exit code 130; what was finished (the phases of ``optimize``) is printed first. A result
outside the model's range is printed with one line ``mrsfd: warning: ...``.

Only the standard library is imported at the top: NumPy, pandas and the core load inside
``main``, where Ctrl-C is handled, so an interrupt during start-up never prints a traceback.
"""

from __future__ import annotations

import signal
import sys


class _DeferredSigint:
    """While imports run, Ctrl-C is only noted: a signal during an import can then not end in
    a traceback, nor inside NumPy's import, which turns it into an ImportError. The previous
    handler is back on exit; ``main`` reports a noted Ctrl-C. Main thread only (signal
    handlers live there); elsewhere it does nothing, and so it does when SIGINT is ignored
    (inherited from ``nohup ... &``: the Unix convention is that such a job goes on)."""

    noted = False

    def __enter__(self) -> _DeferredSigint:
        self.previous = None
        try:
            if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
                self.previous = signal.signal(signal.SIGINT, self._note)
        except ValueError:  # not the main thread
            pass
        return self

    @staticmethod
    def _note(*_: object) -> None:
        _DeferredSigint.noted = True

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


# The rest of this module's imports run under the deferral (closed at the end of the module).
_START_UP = _DeferredSigint().__enter__()

import argparse  # noqa: E402 (after the handler, on purpose)
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import re  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from typing import TYPE_CHECKING, Any, NoReturn  # noqa: E402

if TYPE_CHECKING:
    from mrsfd.config import Config
    from mrsfd.results import SimulationResult
    from mrsfd.schedules import CurrentSchedule

__all__ = ["main"]

EXIT_FAILURE = 1
EXIT_USAGE = 2
#: 128 + SIGINT, as a shell reports a command stopped by Ctrl-C.
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """Flags that do not go together (exit code 2)."""


class OutputError(Exception):
    """A result file could not be written (exit code 1)."""


class _StoreOnce(argparse._StoreAction):
    """A value flag given twice is a mistake to report, not a silent "last one wins"."""

    def __call__(self, parser: Any, namespace: Any, values: Any, option_string: Any = None):
        if getattr(namespace, f"_seen_{self.dest}", False):
            raise UsageError(f"{option_string} given twice (see '{parser.prog} --help')")
        setattr(namespace, f"_seen_{self.dest}", True)
        super().__call__(parser, namespace, values, option_string)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error instead of usage + error, value flags given at most once,
    and negative numbers in any notation read as values (``--drop-start -1e9``)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.register("action", None, _StoreOnce)  # the default action
        self.register("action", "store", _StoreOnce)
        # argparse's own pattern knows -1 and -.5 but not -1e9 or -1.5E-3.
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-inf(inity)?$|^-nan$", re.IGNORECASE
        )

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _finite_float(text: str) -> float:
    value = float(text)  # argparse turns the ValueError into "invalid finite number value"
    if not math.isfinite(value):
        raise ValueError(text)
    return value


_finite_float.__name__ = "finite number"


def _float_list(text: str) -> list[float]:
    values = [_finite_float(part) for part in text.split(",") if part.strip()]
    if not values:
        raise ValueError(text)
    return values


_float_list.__name__ = "comma-separated list of numbers"


def _float_pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise ValueError(text)
    return (_finite_float(parts[0]), _finite_float(parts[1]))


_float_pair.__name__ = "pair T,DT"


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise ValueError(text)
    return value


_positive_int.__name__ = "positive integer"


def build_parser() -> argparse.ArgumentParser:
    from mrsfd import __version__

    parser = _Parser(
        prog="mrsfd",
        description="A rotor with magnetorheological squeeze film dampers passing its critical "
        "speed (Jeffcott rotor, see docs/theory/rotor.md).",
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
        help="write an image (its suffix: .png, .pdf, .svg, ...; PNG without one): radial "
        "displacement, orbit, schedules",
    )
    sim.set_defaults(run=_simulate)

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
    opt.set_defaults(run=_optimize)

    ind = commands.add_parser(
        "phase-independent",
        help="the phase-independent control, demonstrated on another phase "
        "(docs/theory/phase-independent.md)",
        description="Record the reference quantities (disc y, z at the start of the "
        "acceleration, the trigger speed, dT) of the reference phase's optimum and apply them "
        "to another phase. Without --reference-psi the phases 0, 60, ..., 300 deg are optimized "
        "and the best is the reference.",
    )
    ind.add_argument("--config", metavar="FILE", help="TOML configuration (model and speed)")
    ind.add_argument("--reference-psi", type=_finite_float, metavar="DEG", help="reference phase")
    ind.add_argument(
        "--check-psi", type=_finite_float, default=90.0, metavar="DEG", help="checked phase (90)"
    )
    ind.add_argument("--run-down", action="store_true", help="the run-down with a current rise")
    ind.add_argument("--json", action="store_true", help="print one JSON object")
    ind.set_defaults(run=_phase_independent)

    _add_frequency_response(commands)

    _add_reproduce_parser(commands)

    _add_sweep_parsers(commands)

    _add_design_parser(commands)

    crit = commands.add_parser(
        "critical-speeds",
        help="the linear critical speeds with the dampers free and locked",
        description="The linear critical speeds (docs/theory/rotor.md section 7): dampers free "
        "(springs only) and locked.",
    )
    crit.add_argument("--config", metavar="FILE", help="TOML configuration")
    crit.add_argument("--json", action="store_true", help="print one JSON object")
    crit.set_defaults(run=_critical_speeds)

    cfg = commands.add_parser("config", help="the configuration file")
    cfg_commands = cfg.add_subparsers(dest="config_command", required=True, metavar="ACTION")
    show = cfg_commands.add_parser("show", help="print the default (the article's) TOML")
    show.set_defaults(run=_config_show)

    from mrsfd.general.cli import add_rotor_command

    add_rotor_command(commands, _finite_float, _positive_int)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    try:
        try:
            with _DeferredSigint():
                if os.environ.get("MRSFD_SIGINT_MARKER"):  # for the tests: from here on, a
                    os.write(2, b"mrsfd: SIGINT handled\n")  # signal is surely handled
                import pandas  # noqa: F401 (a signal inside its C import is an ImportError)

                import mrsfd.config  # noqa: F401 (NumPy and the core)
        except ImportError as exc:
            return _fail(exc, EXIT_FAILURE)
        if _DeferredSigint.noted:  # during this module's import or the package's
            _DeferredSigint.noted = False
            raise KeyboardInterrupt
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _show_warning
            return _run(argv)
    except KeyboardInterrupt as exc:
        # A second Ctrl-C while this line is written must not add a traceback to it.
        previous = _ignore_sigint()
        try:
            detail = " ".join(str(exc).split()).removeprefix("interrupted")
            print(f"mrsfd: interrupted{detail}", file=sys.stderr)
            sys.stderr.flush()
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        return EXIT_INTERRUPTED


def _ignore_sigint() -> Any:
    """Ignore SIGINT (main thread only, where handlers live); the previous handler, or None."""
    try:
        return signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        return None


def _show_warning(message: Any, category: Any, *args: Any, **kwargs: Any) -> None:
    print(f"mrsfd: warning: {' '.join(str(message).split())}", file=sys.stderr)


def _run(argv: Sequence[str] | None) -> int:
    from mrsfd.errors import InvalidInputError, MrsfdError  # loads the core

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


def _config(args: argparse.Namespace) -> Config:
    from mrsfd.config import Config, load_config

    return load_config(args.config) if args.config else Config.article()


def _simulate(args: argparse.Namespace) -> None:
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


def _speed(config: Config, args: argparse.Namespace) -> Any:
    from mrsfd.schedules import CosineRamp

    if not args.run_down:
        return config.speed
    if not isinstance(config.speed, CosineRamp):
        raise UsageError(
            f"--run-down mirrors a cosine_ramp [speed], but the configuration has a "
            f"{config.speed.kind} speed"
        )
    return config.speed if config.speed.is_run_down else config.speed.mirrored()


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


def _check_outputs(*outputs: tuple[str, str | None, Any]) -> None:
    """Every output path (flag, path, suffixes) checked before any work: the folder exists and
    takes a file, the suffix is a format we write (``mrsfd.outputs``; exit 1 if not)."""
    from mrsfd.outputs import check_outputs

    check_outputs(*outputs)


def _write_outputs(writes: Sequence[tuple[str, str, Callable[[str], object]]]) -> list[str]:
    """Write each (flag, path, write(name)) atomically; the messages of those that failed."""
    from mrsfd.outputs import write_outputs

    return write_outputs(writes)


def _raise_unwritten(failed: Sequence[str]) -> None:
    """After the result is printed: name each output that could not be written (exit 1)."""
    if failed:
        raise OutputError("; ".join(failed) + " (the result is printed above)")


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


def _micro() -> str:
    """μ where the terminal can print it, u elsewhere."""
    try:
        "μ".encode(sys.stdout.encoding or "ascii")
    except (UnicodeEncodeError, LookupError):
        return "u"
    return "μ"


# optimize and phase-independent


def _optimizer_inputs(args: argparse.Namespace) -> dict[str, Any]:
    config = _config(args)
    speed = _speed(config, args)
    return {
        "model": config.model,
        "speed": speed,
        "run_down": bool(args.run_down),
        "options": dataclasses.replace(config.options, record=False),
    }


def _optimize(args: argparse.Namespace) -> None:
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


class _progress:
    """A rich progress bar on stderr when it is a terminal; nothing otherwise."""

    def __init__(self, enabled: bool, what: str, total: int) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self.what, self.total = what, total
        self.bar: Any = None

    def __enter__(self) -> Callable[[], None]:
        if not self.enabled:
            return lambda: None
        try:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, SpinnerColumn, TimeElapsedColumn
        except ImportError:
            return lambda: None
        self.bar = Progress(
            SpinnerColumn(),
            "[progress.description]{task.description}",
            BarColumn(),
            "{task.completed}/{task.total}",
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
        )
        self.bar.start()
        task = self.task = self.bar.add_task(self.what, total=self.total)
        return lambda: self.bar.advance(task)

    def update(self, done: int, total: int) -> None:
        """Set the bar (for work whose total grows as it runs)."""
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=total)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()


def _r(value: float) -> str:
    return f"{value:9.3f}" if math.isfinite(value) else "   failed"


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


def _human_sweep(sweep: Any) -> str:
    um = _micro() + "m"
    lines = [
        f"{'psi (deg)':>9} {'T (s)':>8} {'dT (s)':>8} {'R (' + um + ')':>10} "
        f"{'evals':>6} {'wall (s)':>9}"
    ]
    for r in sweep.results:
        lines.append(
            f"{r.psi_deg:9g} {r.T_s:8.4f} {r.dT_s:8.4f} {_r(r.R_um):>10} {r.evaluations:6d} "
            f"{r.wall_time_s:9.2f}"
        )
    lines.append(f"best: psi = {sweep.best.psi_deg:g} deg, R = {sweep.best.R_um:.3f} {um}")
    return "\n".join(line.rstrip() for line in lines)


def _phase_independent(args: argparse.Namespace) -> None:
    from mrsfd.phase import phase_independent
    from mrsfd.schedules import CosineRamp

    inputs = _optimizer_inputs(args)
    speed = inputs["speed"]
    if not isinstance(speed, CosineRamp):
        raise UsageError(
            f"phase-independent needs a cosine_ramp [speed], but the configuration has a "
            f"{speed.kind} speed"
        )
    total = 1 if args.reference_psi is not None else 6
    with _progress(not args.json, "optimizing the reference", total):
        result = phase_independent(
            inputs["model"],
            reference_psi_deg=args.reference_psi,
            check_psi_deg=args.check_psi,
            speed=speed,
            run_down=inputs["run_down"],
            options=inputs["options"],
        )
    if args.json:
        print(json.dumps(result.to_json_dict()))
        return
    um = _micro() + "m"
    lines = []
    if result.sweep is not None:
        lines += [_human_sweep(result.sweep), ""]
    lines += [
        f"reference: psi = {result.reference_psi_deg:g} deg, optimum T = "
        f"{result.reference_T_s:.4f} s, dT = {result.dT_s:.4f} s",
        f"  disc at the start of the acceleration: y = {result.reference_y_um:.3f} {um}, "
        f"z = {result.reference_z_um:.3f} {um}",
        f"  trigger speed (current ramp starts): {result.trigger_speed_rad_s:.4f} rad/s",
        f"  peak R = {result.reference_R_um:.3f} {um}",
        f"check: psi = {result.check_psi_deg:g} deg, acceleration starts at "
        f"{result.check_start_time_s:.6f} s (disc passes (y, z), miss "
        f"{result.passage_miss_um:.2g} {um}), current ramp at {result.check_ramp_start_s:.6f} s",
        f"  peak R = {result.check_R_um:.3f} {um} "
        f"(relative difference {result.relative_difference:.2e})",
    ]
    print("\n".join(lines))


# reproduce


def _add_reproduce_parser(commands: Any) -> None:
    rep = commands.add_parser(
        "reproduce",
        help="the article's whole study, written as a report (figures, tables, CSV, JSON)",
        description="Run the article's study for the model of the configuration (default: the "
        "article's rotor): the run-ups at 0 A and 1 A, the sudden switch-off and the optimized "
        "drop, Table 1 over a map of R(T, dT), Table 2, the phase-independent control, the "
        "run-down, the frequency response, waterfalls and, for the article's rotor, the "
        "comparison with the article. Writes report.md, results.json, figures/, tables/ and "
        "histories/ into DIR.",
    )
    rep.add_argument("--config", metavar="FILE", help="TOML configuration (model, speed, options)")
    rep.add_argument(
        "--out",
        metavar="DIR",
        default="mrsfd-report",
        help="output folder (mrsfd-report): new, empty or an earlier study's, whose files are "
        "replaced once the new study is complete",
    )
    rep.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds other files too (they stay, unless the study "
        "writes one of the same name)",
    )
    rep.add_argument(
        "--quick",
        action="store_true",
        help="the coarse study: one phase for Table 2, 26 speeds, an 11 x 11 map",
    )
    rep.add_argument("--html", action="store_true", help="also write a self-contained report.html")
    rep.add_argument(
        "--formats",
        type=_name_list,
        default=["png", "pdf"],
        metavar="FMT[,FMT...]",
        help="figure formats: png, pdf, svg (png,pdf)",
    )
    rep.set_defaults(run=_reproduce)


def _name_list(text: str) -> list[str]:
    names = [part.strip() for part in text.split(",") if part.strip()]
    if not names:
        raise ValueError(text)
    return names


_name_list.__name__ = "comma-separated list of names"


def _reproduce(args: argparse.Namespace) -> None:
    from mrsfd.study import FolderInUseError, reproduce

    if not args.out.strip():  # '' would be the current folder
        raise UsageError("--out is empty: give the report's folder, e.g. --out mrsfd-report")
    config = _config(args)
    try:
        with _StudyProgress(sys.stdout.isatty()) as progress:
            study = reproduce(
                config,
                out_dir=args.out,
                quick=args.quick,
                html=args.html,
                formats=args.formats,
                on_event=progress.event,
                force=args.force,
            )
    except FolderInUseError as exc:
        raise UsageError(
            f"--out {exc.folder}: {exc.reason()}; choose a new or empty folder, or add --force "
            f"to write into it"
        ) from None
    except OSError as exc:
        where = exc.filename or args.out
        raise OutputError(f"cannot write the report to {where}: {exc.strerror or exc}") from None
    um = _micro() + "m"
    h, s = study.headline, study.settings
    report = study.report_path
    print(f"report: {report}" + (f" and {report.with_suffix('.html')}" if args.html else ""))
    print(
        f"R (psi = {s.psi_deg:g} deg): constant 1 A {h['R_constant_1A_um']:.3f} {um}; "
        f"sudden switch-off at {s.switch_off_s:g} s {h['R_switch_off_um']:.3f} {um}; "
        f"optimum (T = {study.search.T_s:.4f} s, dT = {study.search.dT_s:.4f} s) "
        f"{h['R_optimum_um']:.3f} {um}, {h['reduction_percent']:.1f} % below the switch-off"
    )


class _StudyProgress:
    """The study's steps on the terminal (rich): the running one with a spinner, each finished
    one with its time. Nothing when stdout is not a terminal or rich is missing."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar: Any = None
        self.tasks: dict[str, Any] = {}

    def __enter__(self) -> _StudyProgress:
        if not self.enabled:
            return self
        try:
            from rich.console import Console
            from rich.progress import Progress, SpinnerColumn, TextColumn
        except ImportError:
            return self
        self.bar = Progress(
            SpinnerColumn(finished_text="[green]done"),
            TextColumn("{task.description}"),
            TextColumn("{task.elapsed:7.2f} s"),
            console=Console(file=sys.stdout),
        )
        self.bar.start()
        return self

    def event(self, event: Any) -> None:
        if self.bar is None:
            return
        if event.kind == "started":
            description = f"[{event.index}/{event.total}] {event.title}"
            self.tasks[event.step] = self.bar.add_task(description, total=1)
        elif event.step in self.tasks:
            self.bar.update(self.tasks[event.step], completed=1)
            self.bar.stop_task(self.tasks[event.step])  # its clock stops at the step's end

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()


# critical-speeds and config


def _critical_speeds(args: argparse.Namespace) -> None:
    from mrsfd.linear import critical_speeds

    config = _config(args)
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
    from mrsfd.config import article_toml

    sys.stdout.write(article_toml())


_START_UP.__exit__(None, None, None)  # this module's imports are done: Ctrl-C raises again


# frequency-response


def _speed_grid(text: str) -> tuple[float, float, int]:
    """START:STOP:N, N equally spaced speeds from START to STOP (rad/s)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected START:STOP:N, got {text!r}")
    from mrsfd.response import MAX_SPEEDS

    start, stop = _finite_float(parts[0]), _finite_float(parts[1])
    n = _positive_int(parts[2])
    if n < 2 or not start < stop:
        raise argparse.ArgumentTypeError(
            f"expected START < STOP and N >= 2 in START:STOP:N, got {text!r}"
        )
    if n > MAX_SPEEDS:  # refused before np.linspace allocates them
        raise argparse.ArgumentTypeError(
            f"N = {n} speeds in {text!r} (allowed: at most {MAX_SPEEDS}; each is a settled "
            "orbit per current and direction)"
        )
    return start, stop, n


_speed_grid.__name__ = "START:STOP:N"


def _add_frequency_response(commands: Any) -> None:
    fr = commands.add_parser(
        "frequency-response",
        help="the settled response against constant speed for constant currents, swept up "
        "and down (docs/theory/frequency-response.md)",
        description="The nonlinear frequency response: for each constant current, the settled "
        "synchronous orbit at each constant speed, by continuation in speed swept up and "
        "down, with its stability (Floquet multipliers). Defaults: the article's rotor, "
        "currents 0,0.25,0.5,0.75,1 A, speeds 150:250:101 rad/s.",
    )
    fr.add_argument("--config", metavar="FILE", help="TOML configuration (the model)")
    fr.add_argument(
        "--currents", type=_float_list, metavar="A[,A...]", help="constant currents (0,...,1)"
    )
    fr.add_argument(
        "--speeds", type=_speed_grid, metavar="START:STOP:N", help="speeds, rad/s (150:250:101)"
    )
    fr.add_argument("--json", action="store_true", help="print one JSON object")
    fr.add_argument("--csv", metavar="FILE", help="write one row per orbit as CSV")
    fr.add_argument("--plot", metavar="FILE", help="write the response curves as an image")
    fr.set_defaults(run=_frequency_response)


def _frequency_response(args: argparse.Namespace) -> None:
    import numpy as np

    from mrsfd.errors import Interrupted
    from mrsfd.outputs import CSV, image_format, image_suffixes
    from mrsfd.response import DEFAULT_CURRENTS_A, frequency_response

    _check_outputs(("--csv", args.csv, CSV), ("--plot", args.plot, image_suffixes))
    config = _config(args)
    currents = DEFAULT_CURRENTS_A if args.currents is None else tuple(args.currents)
    start, stop, n = args.speeds if args.speeds is not None else (150.0, 250.0, 101)
    o = config.options
    try:
        response = frequency_response(
            config.model,
            currents,
            np.linspace(start, stop, n),
            rtol=o.rtol,
            atol=o.atol,
            arc_points=o.arc_points,
            edge_points=o.edge_points,
        )
    except Interrupted as exc:
        done = exc.partial
        if done is not None and args.json:
            print(json.dumps({**done.to_dict(), "interrupted": True}))
        raise
    writes = []
    if args.csv:
        writes.append(("--csv", args.csv, lambda f: response.to_dataframe().to_csv(f, index=False)))
    if args.plot:
        fmt = image_format(args.plot)
        writes.append(("--plot", args.plot, lambda f: _write_response_plot(response, f, fmt)))
    failed = _write_outputs(writes)
    if args.json:
        print(json.dumps(response.to_dict()))
    else:
        print(_human_response(response))
    _raise_unwritten(failed)


def _write_response_plot(response: Any, path: str, fmt: str = "png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0), layout="constrained")
    try:
        response.plot(ax)
        fig.savefig(path, dpi=150, format=fmt)
    finally:
        plt.close(fig)


def _human_response(response: Any) -> str:
    lines = []
    for c in response.curves:
        if len(c.speeds_rad_s) == 0:
            peak = "no orbit"
        else:
            k = int(c.max_radial_displacement_um.argmax())
            peak = f"peak {c.max_radial_displacement_um[k]:.1f} um at {c.speeds_rad_s[k]:.1f} rad/s"
        notes = []
        if c.jumped.any():
            notes.append("jumps at " + ", ".join(f"{w:g}" for w in c.speeds_rad_s[c.jumped]))
        if (~c.stable).any():
            notes.append(f"{int((~c.stable).sum())} unstable")
        if c.gaps:
            notes.append(f"{len(c.gaps)} speeds without a settled orbit")
        if c.stop_reason:
            notes.append(c.stop_reason)
        extra = f" ({'; '.join(notes)})" if notes else ""
        lines.append(f"{c.current_a:g} A {c.direction:>4}: {peak}{extra}")
    w = response.crossing_speed_rad_s
    first_two = ", ".join(f"{i:g} A" for i in response.currents_a[:2])
    lines.append(
        f"crossing of {first_two}: "
        + ("none between the critical speeds" if w is None else f"{w:.2f} rad/s")
    )
    lines.append(f"wall time {response.wall_time_s:.2f} s")
    return "\n".join(lines)


# sweep and landscape


def _param_spec(text: str) -> tuple[str, str]:
    name, sep, spec = text.partition("=")
    if not sep or not name.strip() or not spec.strip():
        raise ValueError(text)
    return name.strip(), spec.strip()


_param_spec.__name__ = "NAME=VALUES"


def _non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise ValueError(text)
    return value


_non_negative_int.__name__ = "integer >= 0"


def _add_sweep_parsers(commands: Any) -> None:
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
    sw.set_defaults(run=_sweep)

    la = commands.add_parser(
        "landscape",
        help="draw R over two swept parameters of a sweep output (heat map, contours, optimum)",
        description="Draw R(x, y) of a sweep output as a heat map with contours and the "
        "optimum marked: one panel per value of the other swept parameters, or the worst case "
        "over those named by --worst-case.",
    )
    la.add_argument("sweep", metavar="PATH.parquet", help="the output of 'mrsfd sweep'")
    la.add_argument("--plot", required=True, metavar="FILE", help="the image (.png, .pdf, .svg)")
    la.add_argument("--x", default="T", metavar="NAME", help="the horizontal parameter (T)")
    la.add_argument("--y", default="dT", metavar="NAME", help="the vertical parameter (dT)")
    la.add_argument(
        "--worst-case",
        type=_name_list,
        metavar="NAME[,NAME...]",
        help="draw the largest R over these parameters' values (e.g. psi)",
    )
    la.add_argument(
        "--path", metavar="FILE", help="an optimizer's path to overlay ('mrsfd optimize --json')"
    )
    la.set_defaults(run=_landscape)


def _sweep(args: argparse.Namespace) -> None:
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


class _SweepBar:
    """The sweep's progress on the terminal (rich): points done, rate, elapsed time and ETA.
    Nothing when stdout is not a terminal or rich is missing."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar: Any = None
        self.task: Any = None
        self.waiting: Any = None

    def __enter__(self) -> _SweepBar:
        if not self.enabled:
            return self
        try:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                ProgressColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.text import Text
        except ImportError:
            return self

        class Rate(ProgressColumn):
            def render(self, task: Any) -> Any:
                speed = task.finished_speed or task.speed
                return Text(f"{speed:6.1f} points/s" if speed else "     - points/s")

        self.bar = Progress(
            "{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            Rate(),
            TimeElapsedColumn(),
            "ETA",
            TimeRemainingColumn(),
            console=Console(file=sys.stdout),
            transient=True,
        )
        self.bar.start()
        self.waiting = self.bar.add_task("checking the design", total=None)
        return self

    def preparing(self, what: str) -> None:
        """The line shown until the first chunk's event."""
        if self.bar is not None and self.waiting is not None:
            self.bar.update(self.waiting, description=what)

    def event(self, progress: Any) -> None:
        if self.bar is None:
            return
        if self.waiting is not None:
            self.bar.remove_task(self.waiting)
            self.waiting = None
        if self.task is None:  # the points of earlier runs do not count in the rate
            self.task = self.bar.add_task("sweep", total=progress.points, completed=progress.done)
        else:
            self.bar.update(self.task, completed=progress.done)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()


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


def _landscape(args: argparse.Namespace) -> None:
    from mrsfd.outputs import image_format, image_suffixes
    from mrsfd.sweep import plot_landscape, read_sweep
    from mrsfd.sweep.landscape import landscape_table

    _check_outputs(("--plot", args.plot, image_suffixes))
    rows = read_sweep(args.sweep)
    worst = args.worst_case or ()
    table, xc, yc, panels, _ = landscape_table(rows, x=args.x, y=args.y, worst_case=worst)
    fig = plot_landscape(rows, x=args.x, y=args.y, worst_case=worst, path=args.path)
    fmt = image_format(args.plot)
    failed = _write_outputs([("--plot", args.plot, lambda f: fig.savefig(f, dpi=150, format=fmt))])
    um = _micro() + "m"
    finite = table[table["R_um"].notna()]
    what = f"{len(rows)} points" + (f", worst case over {', '.join(worst)}" if worst else "")
    line = f"landscape: {args.plot} (R over {xc}, {yc}; {what}"
    if panels:
        line += f"; one panel per {', '.join(panels)}"
    if len(finite):
        best = finite.loc[finite["R_um"].idxmin()]
        at = ", ".join(f"{c} = {best[c]:g}" for c in (*panels, xc, yc))
        line += f"); lowest R = {best['R_um']:.3f} {um} at {at}"
    else:
        line += "); no successful run"
    print(line)
    _raise_unwritten(failed)


# design


def _design_robust_spec(text: str) -> tuple[str, tuple[float, ...]]:
    from mrsfd.design import parse_robust
    from mrsfd.errors import InvalidInputError

    try:
        return parse_robust(text)
    except InvalidInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_design_parser(commands: Any) -> None:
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
    de.set_defaults(run=_design)


def _design(args: argparse.Namespace) -> None:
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


def _write_text(path: str, text: str) -> None:
    with open(path, "w", encoding="utf-8") as out:
        out.write(text)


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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
