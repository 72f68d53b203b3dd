"""The ``mrsfd`` parser, assembled from the commands' modules, and ``main``: the one-line
errors and their exit codes, Ctrl-C and warnings."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from mrsfd.cli.options import OutputError, UsageError, _Parser
from mrsfd.cli.sigint import _DeferredSigint

EXIT_FAILURE = 1
EXIT_USAGE = 2
#: 128 + SIGINT, as a shell reports a command stopped by Ctrl-C.
EXIT_INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    from mrsfd import __version__

    # The commands' modules load here, after main's imports, not with mrsfd.cli (start-up time).
    from mrsfd.cli import (
        config_cmd,
        critical_speeds,
        design,
        frequency_response,
        landscape,
        optimize,
        phase_independent,
        reproduce,
        rotor,
        simulate,
        sweep,
    )

    parser = _Parser(
        prog="mrsfd",
        description="A rotor with magnetorheological squeeze film dampers passing its critical "
        "speed (Jeffcott rotor, see docs/theory/rotor.md).",
    )
    parser.add_argument("--version", action="version", version=f"mrsfd {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    # In the order of 'mrsfd --help'.
    simulate.add_parser(commands)
    optimize.add_parser(commands)
    phase_independent.add_parser(commands)
    frequency_response.add_parser(commands)
    reproduce.add_parser(commands)
    sweep.add_parser(commands)
    landscape.add_parser(commands)
    design.add_parser(commands)
    critical_speeds.add_parser(commands)
    config_cmd.add_parser(commands)
    rotor.add_parser(commands)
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
        if _DeferredSigint.noted:  # during mrsfd.cli's import or the imports above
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
