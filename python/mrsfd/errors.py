"""The exceptions of mrsfd.

The core's exceptions are defined once, in Rust (``mrsfd._core``), and re-exported here so that
``except mrsfd.InvalidInputError`` catches what the core raises. ``ConfigError`` is the one error
that only the Python layer raises: a configuration file that cannot be turned into a model,
schedules and options.

::

    MrsfdError                    every error mrsfd raises on purpose
    ├── InvalidInputError         a field outside its allowed range (also a ValueError)
    │   ├── ConfigError           ... found in a configuration file (names section.key)
    │   └── InvalidTypeError      an argument of the wrong type (also a TypeError)
    ├── ContactError              the journal touched the damper ring (time, position)
    ├── SolverError               the integrator or the periodic-orbit solver failed, or the
    │                             state blew up (time, last finite state, likely cause)
    └── InternalError             a bug in mrsfd (a Rust panic caught at the binding)

    KeyboardInterrupt
    └── Interrupted               Ctrl-C (or a cancel token) stopped a long call; ``partial``
                                  holds what was finished (a batch table, the search so far)

``Interrupted`` is deliberately not an ``MrsfdError``: ``except Exception`` must not swallow
Ctrl-C. ``MrsfdWarning`` flags a result that is computed but physically doubtful.

A script that does not catch ``Interrupted`` exits with status 130, as one stopped by Ctrl-C
does: Python gives that status only to an uncaught ``KeyboardInterrupt`` of exactly that class
(it compares the type, not ``isinstance``), so this module wraps ``sys.excepthook`` to end such
a script with ``SystemExit(130)`` after the usual traceback; the interactive interpreter goes
on as it does after a Ctrl-C.
"""

from __future__ import annotations

import sys
from typing import Any

from mrsfd._core import (
    ContactError,
    InternalError,
    Interrupted,
    InvalidInputError,
    MrsfdError,
    SolverError,
)

__all__ = [
    "ConfigError",
    "ContactError",
    "InternalError",
    "Interrupted",
    "InvalidInputError",
    "InvalidTypeError",
    "MrsfdError",
    "MrsfdWarning",
    "SolverError",
]


#: 128 + SIGINT, the status of a program stopped by Ctrl-C.
EXIT_INTERRUPTED = 130


def _exit_130_on_interrupted(previous: Any) -> Any:
    """``sys.excepthook`` that prints as ``previous`` does, then ends a script whose uncaught
    exception is an ``Interrupted`` with status 130 (Python's own exit path gives it 1)."""

    def hook(kind: type[BaseException], value: BaseException, tb: Any) -> None:
        previous(kind, value, tb)
        # -i, an inspect request (sys.flags.inspect) or a prompt: Python does not exit for a
        # SystemExit raised here
        # (it would print "Error in sys.excepthook"), and goes on to its REPL if it has one
        interactive = sys.flags.interactive or sys.flags.inspect or hasattr(sys, "ps1")
        if issubclass(kind, Interrupted) and not interactive:
            raise SystemExit(EXIT_INTERRUPTED)  # Python exits here, finalizing as usual

    hook._mrsfd_interrupted = True  # type: ignore[attr-defined]
    return hook


if not getattr(sys.excepthook, "_mrsfd_interrupted", False):
    sys.excepthook = _exit_130_on_interrupted(sys.excepthook)


class InvalidTypeError(InvalidInputError, TypeError):
    """An argument of the wrong type (a dict where a ``mrsfd.Model`` belongs, say): an
    ``InvalidInputError`` that ``except TypeError`` also catches."""


class MrsfdWarning(UserWarning):
    """A result that was computed but lies outside the range the model is meant for."""


class ConfigError(InvalidInputError):
    """A configuration file is unreadable, has an unknown or mistyped key, or an invalid value.

    The message names the file, the ``section.key`` and the allowed values.
    """


# Type checks shared by the model, the schedules and the options. Ranges are the core's business
# (one source of truth, in Rust); here we only make sure the core receives numbers.


def _invalid(field: str, value: object, allowed: str) -> InvalidInputError:
    """The error the core would raise, in the core's wording."""
    return InvalidInputError(f"invalid {field}: {value!r} (allowed: {allowed})")


def _as_float(field: str, value: object) -> float:
    """``value`` as a float, or an InvalidInputError naming ``field``.

    Accepts ints and NumPy scalars; rejects bools and strings, which would otherwise be converted
    silently (``float(True) == 1.0``, ``float("1e3")``).
    """
    if isinstance(value, bool) or not _is_real(value):
        raise _invalid(field, value, "a number")
    return float(value)  # type: ignore[arg-type]


def _of_type(field: str, value: object, kind: type) -> Any:
    """``value`` if it is a ``kind``, else an InvalidTypeError naming ``field`` and the type."""
    if not isinstance(value, kind):
        raise InvalidTypeError(
            f"invalid {field}: {value!r} (allowed: a mrsfd.{kind.__name__}, "
            f"not {type(value).__name__})"
        )
    return value


def _as_pair(field: str, value: object) -> tuple[float, float]:
    """Two numbers (a string such as "10.7,0.4" is refused, not read character by character)."""
    if isinstance(value, (str, bytes)):
        raise _invalid(field, value, "a pair of numbers")
    try:
        a, b = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise _invalid(field, value, "a pair of numbers") from None
    return (_as_float(f"{field}[0]", a), _as_float(f"{field}[1]", b))


def _as_int(field: str, value: object) -> int:
    """``value`` as an int (integral floats such as ``24.0`` are refused: a count is a count)."""
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise _invalid(field, value, "an integer")
    return int(value)


def _as_floats(field: str, values: object) -> tuple[float, ...]:
    """A one-dimensional sequence of numbers as a tuple of floats (hashable, comparable)."""
    import numpy as np

    if isinstance(values, (str, bytes)):
        raise _invalid(field, values, "a one-dimensional array of numbers")
    try:
        array = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise _invalid(field, values, "a one-dimensional array of numbers") from exc
    if array.ndim != 1 or not (
        np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)
    ):
        if array.ndim == 1 and array.size == 0:
            return ()
        raise _invalid(field, values, "a one-dimensional array of numbers")
    return tuple(array.astype(float).tolist())  # float(v) each: 1 s a million


def _is_real(value: object) -> bool:
    import numbers

    return isinstance(value, numbers.Real)
