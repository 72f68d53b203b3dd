"""``simulate``: one run of the rotor through its schedules (docs/theory/integration.md), and its
options.

>>> import mrsfd
>>> result = mrsfd.simulate()                      # the article: ψ = 240°, 1 A, run-up
>>> print(f"R = {result.max_radial_displacement * 1e6:.0f} μm")  # article: 453 (docs/validation.md)
R = 45... μm
"""

from __future__ import annotations

import enum
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mrsfd import _core
from mrsfd.errors import InvalidInputError, MrsfdWarning, _as_float, _as_int, _invalid, _of_type
from mrsfd.model import Model
from mrsfd.results import SimulationResult
from mrsfd.schedules import ConstantCurrent, CosineRamp, CurrentSchedule, SpeedSchedule

if TYPE_CHECKING:
    from mrsfd.general import RotorModel, RotorRunOptions, RotorRunResult

__all__ = ["Initial", "Method", "SimulationOptions", "check_option", "run", "simulate"]


class Initial(enum.Enum):
    """How the run starts."""

    #: On the settled (periodic) orbit at the first speed, found by shooting (the default).
    PERIODIC = "periodic"
    #: From the static position at rest, as the article does (a few μm of transient remain).
    REST = "rest"


class Method(enum.Enum):
    """The time integrator of the core."""

    BDF = "bdf"
    ESDIRK34 = "esdirk34"
    TR_BDF2 = "tr_bdf2"
    TSIT45 = "tsit45"


def _parse_enum(kind: type[enum.Enum], field: str, value: Any) -> Any:
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except ValueError:
        allowed = "one of " + ", ".join(f'"{m.value}"' for m in kind)
        raise _invalid(field, value, allowed) from None


@dataclass(frozen=True)
class SimulationOptions:
    """The options of one run. None means the core's default.

    Types are checked here, ranges by the core (``_core.validate_options``) when the options are
    built; what depends on the run (t_end after the start, the window inside the run) is checked
    when it runs.
    """

    #: ψ, the phase of the unbalance.
    unbalance_phase_deg: float = 240.0
    #: The end of the run.
    t_end_s: float = 13.0
    #: How the run starts (an Initial, or its name).
    initial: Initial = Initial.PERIODIC
    #: When the run starts; None places the settled orbit at the first schedule breakpoint.
    start_time_s: float | None = None
    #: The objective window [a, b] for R; None is the speed ramp interval.
    window_s: tuple[float, float] | None = None
    rtol: float | None = None
    atol: float | None = None
    #: The integrator (a Method, or its name).
    method: Method | None = None
    #: Quadrature points over the yielded arc of the film (journal within 0.1 c; more beyond).
    arc_points: int | None = None
    #: Quadrature points over each all-core strip at the ends of the squeezed arc.
    edge_points: int | None = None
    #: Keep the time histories (False: only the scalars, in O(1) memory).
    record: bool = True
    max_steps: int | None = None

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            object.__setattr__(self, name, check_option(name, getattr(self, name)))
        _core.validate_options(self.to_dict())

    def to_dict(self) -> dict[str, Any]:
        """The options dict of the core (and the ``[simulation]`` TOML section): None omitted."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, enum.Enum):
                value = value.value
            elif isinstance(value, tuple):
                value = list(value)
            out[name] = value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SimulationOptions:
        """Options from a dict with the keys of ``to_dict`` (the ``[simulation]`` section).

        Errors name the key as ``simulation.<key>``; unknown keys fail.
        """
        return cls(
            **{key: check_option(key, value, f"simulation.{key}") for key, value in data.items()}
        )


def check_option(name: str, value: Any, field: str | None = None) -> Any:
    """Check the type of one option and return it normalized (enums from names, tuples).

    ``field`` is the name used in the error (default ``name``; the configuration passes
    ``simulation.<name>``). Ranges are the core's to check (``_core.validate_options``, and
    ``_core.simulate`` for what depends on the run, such as t_end after the start).
    """
    field = name if field is None else field
    if value is None and name in _OPTIONAL:
        return None
    if name in ("unbalance_phase_deg", "t_end_s", "start_time_s", "rtol", "atol"):
        return _as_float(field, value)
    if name == "initial":
        return _parse_enum(Initial, field, value)
    if name == "method":
        return _parse_enum(Method, field, value)
    if name == "window_s":
        try:
            a, b = value
        except (TypeError, ValueError):
            raise _invalid(field, value, "a pair [start, end] of times in s") from None
        return (_as_float(f"{field}[0]", a), _as_float(f"{field}[1]", b))
    if name in ("arc_points", "edge_points", "max_steps"):
        return _as_int(field, value)
    if name == "record":
        if not isinstance(value, bool):
            raise _invalid(field, value, "true or false")
        return value
    raise InvalidInputError(
        f"unknown option {field} (allowed: {', '.join(SimulationOptions.__dataclass_fields__)})"
    )


_OPTIONAL = (
    "start_time_s",
    "window_s",
    "rtol",
    "atol",
    "method",
    "arc_points",
    "edge_points",
    "max_steps",
)


class _ArticlePhase(float):
    """240.0, the article's ψ, as ``simulate``'s default: a float of its own type, so that an
    explicit ``unbalance_phase_deg=240.0`` given with a RotorModel (whose phase is 0 unless its
    options say) is refused rather than taken for "not given"."""

    def __repr__(self) -> str:
        return "240.0"


_ARTICLE_PHASE = _ArticlePhase(240.0)


def simulate(
    model: Model | RotorModel | None = None,
    *,
    speed: SpeedSchedule | None = None,
    current: CurrentSchedule | None = None,
    unbalance_phase_deg: float = _ARTICLE_PHASE,
    t_end_s: float = 13.0,
    initial: Initial | str = Initial.PERIODIC,
    start_time_s: float | None = None,
    window_s: tuple[float, float] | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    method: Method | str | None = None,
    arc_points: int | None = None,
    edge_points: int | None = None,
    record: bool = True,
    max_steps: int | None = None,
    options: RotorRunOptions | None = None,
) -> SimulationResult | RotorRunResult:
    """Run the rotor through its speed and current schedules (docs/theory/integration.md).

    A ``mrsfd.general.RotorModel`` (a multi-DOF rotor on dampers) runs through
    ``mrsfd.general.simulate_rotor`` with its ``options`` (a ``RotorRunOptions``) and returns
    a ``RotorRunResult``; the keyword options below are the Jeffcott rotor's.

    Parameters
    ----------
    model
        The rotor and dampers; None is the article's (``Model.article()``).
    speed
        The speed schedule; None is the article's run-up ``CosineRamp.article_run_up()``.
    current
        The current schedule; None is a constant 1 A.
    unbalance_phase_deg
        ψ, the phase of the unbalance.
    t_end_s
        The end of the run.
    initial
        ``"periodic"`` (default): start on the settled orbit at the first speed;
        ``"rest"``: start from the static position, as the article does.
    start_time_s
        When the run starts; None places the settled orbit at the first schedule breakpoint
        (for the article's run-up, t_0 = 10.2 s).
    window_s
        The window [a, b] in which R, the maximum radial displacement, is taken; None is the
        speed ramp interval [t_0, t_0 + t_a] (docs/theory/objective.md §1).
    rtol, atol, method, arc_points, edge_points, max_steps
        Integrator tolerances and method, film quadrature, step budget; None is the core's default.
    record
        Keep the time histories; False returns only the scalars.
    options
        For a ``RotorModel`` only: its run options (``mrsfd.general.RotorRunOptions``).

    Returns
    -------
    SimulationResult
        Time histories as NumPy arrays, R with its time, the minimum film thickness and the
        solver statistics.

    Raises
    ------
    InvalidInputError
        A field or option outside its allowed range (the message names it).
    ContactError
        The journal touched the damper ring (the message gives the time and position).
    SolverError
        The integrator or the periodic-orbit solver failed (time and reason).
    """
    if model is not None and not isinstance(model, Model):
        from mrsfd.general import RotorModel, simulate_rotor

        if isinstance(model, RotorModel):
            given = {k: v for k, v in locals().items() if k in _JEFFCOTT_DEFAULTS}
            changed = [
                k
                for k, v in given.items()
                if (
                    type(v) is not _ArticlePhase
                    if k == "unbalance_phase_deg"
                    else v != _JEFFCOTT_DEFAULTS[k]
                )
            ]
            if changed:
                raise InvalidInputError(
                    f"simulate(RotorModel): give {', '.join(changed)} in "
                    "options=mrsfd.general.RotorRunOptions(...)"
                )
            return simulate_rotor(model, speed=speed, current=current, options=options)
    if options is not None:
        raise _invalid("options", options, "None for a mrsfd.Model (use the keywords)")
    model = Model() if model is None else model
    speed = CosineRamp.article_run_up() if speed is None else speed
    current = ConstantCurrent(1.0) if current is None else current
    _of_type("model", model, Model)
    _of_type("speed", speed, SpeedSchedule)
    _of_type("current", current, CurrentSchedule)
    options = SimulationOptions(
        # The default as a plain float; anything given is checked by the options as given.
        unbalance_phase_deg=(
            240.0 if type(unbalance_phase_deg) is _ArticlePhase else unbalance_phase_deg
        ),
        t_end_s=t_end_s,
        initial=initial,  # type: ignore[arg-type]
        start_time_s=start_time_s,
        window_s=window_s,
        rtol=rtol,
        atol=atol,
        method=method,  # type: ignore[arg-type]
        arc_points=arc_points,
        edge_points=edge_points,
        record=record,
        max_steps=max_steps,
    )
    return run(model, speed, current, options)


#: simulate's Jeffcott keywords and their defaults (a RotorModel takes its own options).
_JEFFCOTT_DEFAULTS: dict[str, Any] = {
    "unbalance_phase_deg": 240.0,
    "t_end_s": 13.0,
    "initial": Initial.PERIODIC,
    "start_time_s": None,
    "window_s": None,
    "rtol": None,
    "atol": None,
    "method": None,
    "arc_points": None,
    "edge_points": None,
    "record": True,
    "max_steps": None,
}


def run(
    model: Model,
    speed: SpeedSchedule,
    current: CurrentSchedule,
    options: SimulationOptions,
    cancel: _core.CancelToken | None = None,
) -> SimulationResult:
    """``simulate`` with the options already gathered in one object (what ``Config`` holds).

    Ctrl-C stops the run within one integration step (``mrsfd.Interrupted``); so does
    ``cancel.cancel()`` from another thread, given a ``mrsfd._core.CancelToken``.
    """
    raw = _core.simulate(
        model.to_dict(), speed.to_dict(), current.to_dict(), options.to_dict(), cancel
    )
    result = SimulationResult.from_core(
        raw, model=model, speed=speed, current=current, options=options
    )
    _warn_if_out_of_range(result, model)
    return result


#: Beyond this many damper clearances off the bearing centre line the disc's result is flagged.
_FAR_CLEARANCES = 10.0


def _warn_if_out_of_range(result: SimulationResult, model: Model) -> None:
    """Warn about a disc that moved far beyond the damper clearance: the Jeffcott model (a
    linear, massless shaft in small deflection) is computed there but means little."""
    clearance = model.damper.clearance_m
    r = result.max_radial_displacement_run_m
    if r > _FAR_CLEARANCES * clearance:
        warnings.warn(
            f"the disc moved {r:.3g} m off the bearing centre line, {r / clearance:.3g} times "
            f"the damper clearance: far outside the small deflections the linear shaft model "
            f"describes (check the unbalance, rotor.unbalance_eccentricity_m = "
            f"{model.rotor.unbalance_eccentricity_m:g} m, and the damping)",
            MrsfdWarning,
            stacklevel=4,  # the caller of simulate (through run)
        )
