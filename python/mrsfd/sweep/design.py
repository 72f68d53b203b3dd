"""Designs of a sweep: which values each parameter takes, and the points they make.

A factor is one parameter with its values, written as on the command line:

* ``START:STOP:N``: N equally spaced values from START to STOP (both included);
* ``V`` or ``V1,V2,...``: one value, or a list (numbers, or names for a field that is a name,
  such as ``damper.film_model``);
* ``LO:HI``: a range, sampled by a ``random`` (uniform) or ``lhs`` (Latin hypercube) design.

A ``grid`` is the Cartesian product of its factors, the first varying slowest. A ``random`` or
``lhs`` design draws ``samples`` points in the box of its ranges (seeded: the same seed, the
same points) and crosses each with the product of its lists and single values.

A design holds at most :data:`MAX_POINTS` points (10⁶: days of computing on a cluster, and
every point's values are kept in memory and in the study's definition); a larger one, or a
factor of more values, is refused by name before anything is built. A value is checked on the
base configuration when the design is built: every value of a factor of at most
:data:`CHECKED_VALUES` values (and of any name), the smallest and largest of a longer one (each
parameter's allowed values are an interval; a value the check did not reach and that fails
anyway is a failed row of the sweep, as any point that fails only in combination)::

    >>> design = Design.build({"T": "10.4:10.6:3", "dT": "0.5,0.6"}, Config.article())
    >>> design.size, design.values[:2]
    (6, [(10.4, 0.5), (10.4, 0.6)])
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrsfd.config import Config
from mrsfd.errors import InvalidInputError
from mrsfd.sweep.params import Parameter, apply, base_for, parameter

__all__ = ["CHECKED_VALUES", "DESIGNS", "MAX_POINTS", "Design", "Factor", "parse_factor"]

DESIGNS = ("grid", "random", "lhs")
#: The most points a design (and values a factor) may have.
MAX_POINTS = 1_000_000
#: Factors of at most this many values have each checked on the base configuration (about
#: 1 ms each); longer ones their smallest and largest.
CHECKED_VALUES = 64


@dataclass(frozen=True)
class Factor:
    """A parameter with its values (``values``) or, for a sampled design, its range."""

    parameter: Parameter
    values: tuple[Any, ...] | None = None
    low: float | None = None
    high: float | None = None

    @property
    def is_range(self) -> bool:
        return self.values is None

    def to_dict(self) -> dict[str, Any]:
        """What defines the factor (the study's identity): explicit values, or the range."""
        out: dict[str, Any] = {"name": self.parameter.name, "field": self.parameter.field}
        if self.is_range:
            out["range"] = [self.low, self.high]
        else:
            out["values"] = list(self.values or ())
        return out


def parse_factor(name: str, spec: Any, base: Config) -> Factor:
    """The factor of ``name`` given ``spec``: a string in the syntax above, a number or name,
    or a sequence of values."""
    p = parameter(name, base)
    if isinstance(spec, str):
        return _parse_text(p, spec.strip())
    if isinstance(spec, (Sequence, np.ndarray)) and not isinstance(spec, bytes):
        if len(spec) > MAX_POINTS:
            raise InvalidInputError(
                f"invalid parameter {p.described()}: {len(spec)} values, more than a sweep "
                f"takes (at most {MAX_POINTS} points)"
            )
        if isinstance(spec, np.ndarray) and spec.ndim != 1:
            raise InvalidInputError(
                f"invalid parameter {p.described()}: an array of shape {spec.shape} (allowed: "
                f"a one-dimensional sequence of values)"
            )
        if isinstance(spec, np.ndarray) and spec.dtype.kind in "iuf" and p.kind is not str:
            return Factor(p, values=_numbers(p, spec.astype(float), spec))
        values = [_value(p, v, spec) for v in spec]
        if not values:
            raise InvalidInputError(f"invalid parameter {p.described()}: no values")
        return Factor(p, values=tuple(values))
    return Factor(p, values=(_value(p, spec, spec),))


def _parse_text(p: Parameter, text: str) -> Factor:
    parts = [s.strip() for s in text.split(":")]
    if len(parts) == 1:
        values = [s.strip() for s in text.split(",")]
        if not text or any(not v for v in values):
            raise _syntax(p, text)
        return Factor(p, values=tuple(_value(p, v, text) for v in values))
    if p.kind is str:
        raise InvalidInputError(
            f"invalid parameter {p.described()}={text}: a name takes V or V1,V2,... "
            f"(no START:STOP:N or LO:HI)"
        )
    if len(parts) == 2:
        low, high = (_number(p, s, text) for s in parts)
        if not low < high:
            raise InvalidInputError(
                f"invalid parameter {p.described()}={text}: a range LO:HI needs LO < HI"
            )
        if p.kind is int:
            raise InvalidInputError(
                f"invalid parameter {p.described()}={text}: a range needs a real-valued "
                f"parameter ({p.field} takes whole numbers: give a list or START:STOP:N)"
            )
        return Factor(p, low=low, high=high)
    if len(parts) == 3:
        start, stop = _number(p, parts[0], text), _number(p, parts[1], text)
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if n < 1:
            raise InvalidInputError(
                f"invalid parameter {p.described()}={text}: N of START:STOP:N must be a "
                f"positive integer"
            )
        if n == 1 and start != stop:
            raise InvalidInputError(
                f"invalid parameter {p.described()}={text}: one value from START to STOP "
                f"needs START = STOP (or N >= 2)"
            )
        if n > MAX_POINTS:
            raise InvalidInputError(
                f"invalid parameter {p.described()}={text}: N = {n} values, more than a "
                f"sweep takes (at most {MAX_POINTS} points)"
            )
        return Factor(p, values=_numbers(p, np.linspace(start, stop, n), text))
    raise _syntax(p, text)


def _syntax(p: Parameter, text: str) -> InvalidInputError:
    return InvalidInputError(
        f"invalid parameter {p.described()}={text} "
        f"(allowed: START:STOP:N, V, V1,V2,... or LO:HI for --design random|lhs)"
    )


def _number(p: Parameter, text: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise InvalidInputError(
            f"invalid parameter {p.described()}={spec}: {text!r} is not a finite number"
        )
    return value


def _numbers(p: Parameter, values: np.ndarray, spec: Any) -> tuple[Any, ...]:
    """The values of a numeric vector as the parameter's kind, checked at once (what
    :func:`_value` checks one by one)."""
    if values.size == 0:
        raise InvalidInputError(f"invalid parameter {p.described()}: no values")
    bad = ~np.isfinite(values)
    if p.kind is int:
        bad |= np.where(bad, False, values != np.round(np.where(bad, 0.0, values)))
    if bad.any():
        return (_value(p, values[np.argmax(bad)].item(), spec),)  # its message (raises)
    if p.kind is int:
        return tuple(int(v) for v in values.tolist())  # whole floats: exact, never wrapped
    return tuple(values.tolist())


def _value(p: Parameter, value: Any, spec: Any) -> Any:
    """``value`` (text or a number) as the parameter's kind."""
    if p.kind is str:
        if not isinstance(value, str):
            raise InvalidInputError(
                f"invalid parameter {p.described()}: {value!r} (allowed: a name, see the "
                f"comments of 'mrsfd config show')"
            )
        return value
    if isinstance(value, str):
        value = _number(p, value, spec)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"invalid parameter {p.described()}: {value!r} is not a number")
    value = float(value)
    if not math.isfinite(value):
        raise InvalidInputError(f"invalid parameter {p.described()}: {value!r} is not finite")
    if p.kind is int:
        if value != round(value):
            raise InvalidInputError(
                f"invalid parameter {p.described()}: {value:g} (allowed: a whole number)"
            )
        return int(round(value))
    return value


@dataclass(frozen=True)
class Design:
    """The points of a sweep: ``values[i]`` is point i, one value per factor, in order."""

    kind: str
    factors: tuple[Factor, ...]
    samples: int | None
    seed: int | None
    base: Config
    values: list[tuple[Any, ...]]

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        return tuple(f.parameter for f in self.factors)

    @property
    def size(self) -> int:
        return len(self.values)

    @classmethod
    def build(
        cls,
        params: Mapping[str, Any],
        config: Config | None = None,
        *,
        design: str = "grid",
        samples: int | None = None,
        seed: int | None = None,
    ) -> Design:
        """Parse, check and expand a design. Every value of a list and both ends of a range
        are checked on the base configuration here, so that a bad one fails at once, in one
        line; what fails only in combination becomes a failed row of the sweep."""
        config = Config.article() if config is None else config
        if not isinstance(config, Config):
            raise InvalidInputError(f"invalid config: {config!r} (allowed: a mrsfd.Config)")
        if design not in DESIGNS:
            raise InvalidInputError(f"invalid design {design!r} (allowed: {', '.join(DESIGNS)})")
        if not isinstance(params, Mapping) or not params:
            raise InvalidInputError("a sweep needs at least one parameter (NAME=VALUES)")
        fields = []
        for name in params:
            if not isinstance(name, str):
                raise InvalidInputError(f"invalid parameter name {name!r}")
            fields.append(parameter(name, config).field)
        duplicated = {f for f in fields if fields.count(f) > 1}
        if duplicated:
            raise InvalidInputError(
                f"parameter {sorted(duplicated)[0]} given twice (as "
                f"{', '.join(n for n in params if parameter(n, config).field in duplicated)})"
            )
        base = base_for(config, fields)
        factors = tuple(parse_factor(name, spec, base) for name, spec in params.items())
        ranges = [f for f in factors if f.is_range]
        if design == "grid":
            if ranges:
                f = ranges[0]
                raise InvalidInputError(
                    f"invalid parameter {f.parameter.described()}={f.low:g}:{f.high:g}: a "
                    f"range LO:HI is for --design random|lhs; a grid takes START:STOP:N"
                )
            if samples is not None or seed is not None:
                raise InvalidInputError("samples and seed are for a random or lhs design")
        else:
            if not ranges:
                raise InvalidInputError(
                    f"a {design} design samples ranges: give at least one parameter as LO:HI"
                )
            samples = _count(samples)
            seed = 0 if seed is None else _seed(seed)
        _check_size(design, factors, samples)
        for f in factors:
            for value in _to_check(f):
                apply(base, [f.parameter], [value])
        values = _expand(design, factors, samples, seed)
        return cls(design, factors, samples, seed, base, values)

    def to_dict(self) -> dict[str, Any]:
        """What defines the design (for the study's identity and its metadata)."""
        return {
            "design": self.kind,
            "params": [f.to_dict() for f in self.factors],
            "samples": self.samples,
            "seed": self.seed,
            "points": self.size,
        }


def _count(samples: Any) -> int:
    if samples is None:
        raise InvalidInputError("a random or lhs design needs samples (--samples N)")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InvalidInputError(f"invalid samples: {samples!r} (allowed: a positive integer)")
    if samples > MAX_POINTS:
        raise InvalidInputError(
            f"invalid samples: {samples} (allowed: 1 to {MAX_POINTS}, the most points a "
            f"sweep takes)"
        )
    return int(samples)


def _check_size(design: str, factors: Sequence[Factor], samples: int | None) -> None:
    """Refuse a design of more than MAX_POINTS points before it is expanded."""
    counts = [len(f.values or ()) for f in factors if not f.is_range]
    if design != "grid":
        counts.insert(0, int(samples or 0))
    size = math.prod(counts)
    if size > MAX_POINTS:
        what = "grid" if design == "grid" else f"{design} design ({counts[0]} samples)"
        product = " x ".join(str(c) for c in counts)
        raise InvalidInputError(
            f"a {what} of {product} = {size} points: more than a sweep takes (at most "
            f"{MAX_POINTS} points); sweep fewer values"
        )


def _to_check(f: Factor) -> list[Any]:
    """The values of a factor to check on the base configuration (see the module's text)."""
    if f.is_range:
        return [f.low, f.high]
    values = f.values or ()
    if len(values) <= CHECKED_VALUES or f.parameter.kind is str:
        return list(dict.fromkeys(values))
    return [min(values), max(values)]


def _seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(f"invalid seed: {seed!r} (allowed: an integer >= 0)")
    return int(seed)


def _expand(
    design: str, factors: Sequence[Factor], samples: int | None, seed: int | None
) -> list[tuple[Any, ...]]:
    fixed = [i for i, f in enumerate(factors) if not f.is_range]
    grid = list(itertools.product(*(factors[i].values or () for i in fixed)))
    if design == "grid":
        return grid
    ranged = [i for i, f in enumerate(factors) if f.is_range]
    unit = _unit_samples(design, int(samples or 0), len(ranged), int(seed or 0))
    low = np.array([factors[i].low for i in ranged])
    high = np.array([factors[i].high for i in ranged])
    drawn = low + unit * (high - low)
    points = []
    for row in drawn:
        for combo in grid:
            point: list[Any] = [None] * len(factors)
            for i, v in zip(ranged, row, strict=True):
                point[i] = float(v)
            for i, v in zip(fixed, combo, strict=True):
                point[i] = v
            points.append(tuple(point))
    return points


def _unit_samples(design: str, n: int, d: int, seed: int) -> np.ndarray:
    """n points in [0, 1)^d: uniform, or a Latin hypercube (each of the n strata of every
    axis holds exactly one point, at a uniform place inside it)."""
    rng = np.random.default_rng(seed)
    if design == "random":
        return rng.random((n, d))
    strata = np.stack([rng.permutation(n) for _ in range(d)], axis=1)
    return (strata + rng.random((n, d))) / n
