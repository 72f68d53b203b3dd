"""What the commands share before any work: the parser, the types of flag values, the
usage and output errors, and the configuration of a run."""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    from mrsfd.config import Config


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


def _non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise ValueError(text)
    return value


_non_negative_int.__name__ = "integer >= 0"


def _name_list(text: str) -> list[str]:
    names = [part.strip() for part in text.split(",") if part.strip()]
    if not names:
        raise ValueError(text)
    return names


_name_list.__name__ = "comma-separated list of names"


def _param_spec(text: str) -> tuple[str, str]:
    name, sep, spec = text.partition("=")
    if not sep or not name.strip() or not spec.strip():
        raise ValueError(text)
    return name.strip(), spec.strip()


_param_spec.__name__ = "NAME=VALUES"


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


def _config(args: argparse.Namespace) -> Config:
    from mrsfd.config import Config, load_config

    return load_config(args.config) if args.config else Config.article()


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


def _optimizer_inputs(args: argparse.Namespace) -> dict[str, Any]:
    config = _config(args)
    speed = _speed(config, args)
    return {
        "model": config.model,
        "speed": speed,
        "run_down": bool(args.run_down),
        "options": dataclasses.replace(config.options, record=False),
    }
