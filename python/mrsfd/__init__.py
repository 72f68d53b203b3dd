"""mrsfd: a rotor with magnetorheological squeeze film dampers passing its critical speed.

The numerical core is Rust (the private module ``mrsfd._core``); this package is its public
Python face::

    import mrsfd

    result = mrsfd.simulate(
        mrsfd.Model.article(),
        speed=mrsfd.CosineRamp.article_run_up(),
        current=mrsfd.LinearCurrentRamp.drop(start_s=10.5, duration_s=0.6),
        unbalance_phase_deg=240.0,
    )
    print(result.max_radial_displacement * 1e6, "μm")
    result.plot_radial()

Units are SI everywhere and written in the names (``disc_mass_kg``, ``t_s``, ``radial_m``).
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (start-up time)

# The public names and the module that defines each. They load on first use (PEP 562), so that
# `import mrsfd.cli` takes about a millisecond here and the command line owns Ctrl-C from its
# first line: an eager import of NumPy, pandas and the core here could only die with a
# traceback. __version__ is looked up on first use too.
_EXPORTS = {
    "evaluate_batch": "mrsfd.batch",
    "Config": "mrsfd.config",
    "load_config": "mrsfd.config",
    "loads_config": "mrsfd.config",
    "DamperStation": "mrsfd.general",
    "RotorModel": "mrsfd.general",
    "RotorRunOptions": "mrsfd.general",
    "RotorRunResult": "mrsfd.general",
    "optimize_rotor": "mrsfd.general",
    "simulate_rotor": "mrsfd.general",
    "ConfigError": "mrsfd.errors",
    "ContactError": "mrsfd.errors",
    "InternalError": "mrsfd.errors",
    "Interrupted": "mrsfd.errors",
    "InvalidInputError": "mrsfd.errors",
    "InvalidTypeError": "mrsfd.errors",
    "MrsfdError": "mrsfd.errors",
    "MrsfdWarning": "mrsfd.errors",
    "SolverError": "mrsfd.errors",
    "CriticalSpeeds": "mrsfd.linear",
    "critical_speeds": "mrsfd.linear",
    "Damper": "mrsfd.model",
    "FilmForce": "mrsfd.model",
    "FilmModel": "mrsfd.model",
    "Model": "mrsfd.model",
    "MrFluid": "mrsfd.model",
    "Rotor": "mrsfd.model",
    "film_force": "mrsfd.model",
    "OptimizationResult": "mrsfd.optimization",
    "optimize": "mrsfd.optimization",
    "PhaseIndependentResult": "mrsfd.phase",
    "PhaseSweep": "mrsfd.phase",
    "optimize_phases": "mrsfd.phase",
    "phase_independent": "mrsfd.phase",
    "FrequencyResponse": "mrsfd.response",
    "ResponseCurve": "mrsfd.response",
    "frequency_response": "mrsfd.response",
    "SimulationResult": "mrsfd.results",
    "RobustEvent": "mrsfd.robust",
    "RobustResult": "mrsfd.robust",
    "optimize_robust": "mrsfd.robust",
    "ConstantCurrent": "mrsfd.schedules",
    "ConstantSpeed": "mrsfd.schedules",
    "CosineRamp": "mrsfd.schedules",
    "CurrentSchedule": "mrsfd.schedules",
    "FeedbackCurrent": "mrsfd.schedules",
    "LinearCurrentRamp": "mrsfd.schedules",
    "PchipCurrent": "mrsfd.schedules",
    "SpeedSchedule": "mrsfd.schedules",
    "SpeedTableCurrent": "mrsfd.schedules",
    "TabulatedCurrent": "mrsfd.schedules",
    "TabulatedSpeed": "mrsfd.schedules",
    "Initial": "mrsfd.simulation",
    "Method": "mrsfd.simulation",
    "SimulationOptions": "mrsfd.simulation",
    "simulate": "mrsfd.simulation",
    "StudyResult": "mrsfd.study",
    "reproduce": "mrsfd.study",
    "plot_landscape": "mrsfd.sweep",
    "read_sweep": "mrsfd.sweep",
    "sweep": "mrsfd.sweep",
}

__all__ = sorted([*_EXPORTS, "__version__"])

_SUBMODULES = {
    "batch",
    "cli",
    "config",
    "errors",
    "linear",
    "model",
    "optimization",
    "outputs",
    "phase",
    "plotting",
    "response",
    "results",
    "robust",
    "schedules",
    "shaft",
    "simulation",
}

if TYPE_CHECKING:  # the names for type checkers and IDEs (`X as X`: re-exported)
    from mrsfd.batch import evaluate_batch as evaluate_batch
    from mrsfd.config import Config as Config
    from mrsfd.config import load_config as load_config
    from mrsfd.config import loads_config as loads_config
    from mrsfd.errors import ConfigError as ConfigError
    from mrsfd.errors import ContactError as ContactError
    from mrsfd.errors import InternalError as InternalError
    from mrsfd.errors import Interrupted as Interrupted
    from mrsfd.errors import InvalidInputError as InvalidInputError
    from mrsfd.errors import InvalidTypeError as InvalidTypeError
    from mrsfd.errors import MrsfdError as MrsfdError
    from mrsfd.errors import MrsfdWarning as MrsfdWarning
    from mrsfd.errors import SolverError as SolverError
    from mrsfd.general import DamperStation as DamperStation
    from mrsfd.general import RotorModel as RotorModel
    from mrsfd.general import RotorRunOptions as RotorRunOptions
    from mrsfd.general import RotorRunResult as RotorRunResult
    from mrsfd.general import optimize_rotor as optimize_rotor
    from mrsfd.general import simulate_rotor as simulate_rotor
    from mrsfd.linear import CriticalSpeeds as CriticalSpeeds
    from mrsfd.linear import critical_speeds as critical_speeds
    from mrsfd.model import Damper as Damper
    from mrsfd.model import FilmForce as FilmForce
    from mrsfd.model import FilmModel as FilmModel
    from mrsfd.model import Model as Model
    from mrsfd.model import MrFluid as MrFluid
    from mrsfd.model import Rotor as Rotor
    from mrsfd.model import film_force as film_force
    from mrsfd.optimization import OptimizationResult as OptimizationResult
    from mrsfd.optimization import optimize as optimize
    from mrsfd.phase import PhaseIndependentResult as PhaseIndependentResult
    from mrsfd.phase import PhaseSweep as PhaseSweep
    from mrsfd.phase import optimize_phases as optimize_phases
    from mrsfd.phase import phase_independent as phase_independent
    from mrsfd.response import FrequencyResponse as FrequencyResponse
    from mrsfd.response import ResponseCurve as ResponseCurve
    from mrsfd.response import frequency_response as frequency_response
    from mrsfd.results import SimulationResult as SimulationResult
    from mrsfd.robust import RobustEvent as RobustEvent
    from mrsfd.robust import RobustResult as RobustResult
    from mrsfd.robust import optimize_robust as optimize_robust
    from mrsfd.schedules import ConstantCurrent as ConstantCurrent
    from mrsfd.schedules import ConstantSpeed as ConstantSpeed
    from mrsfd.schedules import CosineRamp as CosineRamp
    from mrsfd.schedules import CurrentSchedule as CurrentSchedule
    from mrsfd.schedules import FeedbackCurrent as FeedbackCurrent
    from mrsfd.schedules import LinearCurrentRamp as LinearCurrentRamp
    from mrsfd.schedules import PchipCurrent as PchipCurrent
    from mrsfd.schedules import SpeedSchedule as SpeedSchedule
    from mrsfd.schedules import SpeedTableCurrent as SpeedTableCurrent
    from mrsfd.schedules import TabulatedCurrent as TabulatedCurrent
    from mrsfd.schedules import TabulatedSpeed as TabulatedSpeed
    from mrsfd.simulation import Initial as Initial
    from mrsfd.simulation import Method as Method
    from mrsfd.simulation import SimulationOptions as SimulationOptions
    from mrsfd.simulation import simulate as simulate
    from mrsfd.study import StudyResult as StudyResult
    from mrsfd.study import reproduce as reproduce
    from mrsfd.sweep import plot_landscape as plot_landscape
    from mrsfd.sweep import read_sweep as read_sweep
    from mrsfd.sweep import sweep as sweep


def __getattr__(name: str) -> object:
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    if name in _SUBMODULES:  # `import mrsfd; mrsfd.config.article_toml()` as before
        return importlib.import_module(f"mrsfd.{name}")
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mrsfd' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version  # 12 ms: only when asked

    try:
        return version("mrsfd")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"
