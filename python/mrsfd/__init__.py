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

from mrsfd.batch import evaluate_batch
from mrsfd.config import Config, load_config, loads_config
from mrsfd.errors import (
    ConfigError,
    ContactError,
    InvalidInputError,
    MrsfdError,
    SolverError,
)
from mrsfd.linear import CriticalSpeeds, critical_speeds
from mrsfd.model import Damper, FilmForce, FilmModel, Model, MrFluid, Rotor, film_force
from mrsfd.optimization import OptimizationResult, optimize
from mrsfd.phase import PhaseIndependentResult, PhaseSweep, optimize_phases, phase_independent
from mrsfd.results import SimulationResult
from mrsfd.schedules import (
    ConstantCurrent,
    ConstantSpeed,
    CosineRamp,
    CurrentSchedule,
    LinearCurrentRamp,
    SpeedSchedule,
    TabulatedCurrent,
    TabulatedSpeed,
)
from mrsfd.simulation import Initial, Method, SimulationOptions, simulate

__all__ = [
    "Config",
    "ConfigError",
    "ConstantCurrent",
    "ConstantSpeed",
    "ContactError",
    "CosineRamp",
    "CriticalSpeeds",
    "CurrentSchedule",
    "Damper",
    "FilmForce",
    "FilmModel",
    "Initial",
    "InvalidInputError",
    "LinearCurrentRamp",
    "Method",
    "OptimizationResult",
    "PhaseIndependentResult",
    "PhaseSweep",
    "evaluate_batch",
    "Model",
    "MrFluid",
    "MrsfdError",
    "Rotor",
    "SimulationOptions",
    "SimulationResult",
    "SolverError",
    "SpeedSchedule",
    "TabulatedCurrent",
    "TabulatedSpeed",
    "__version__",
    "critical_speeds",
    "film_force",
    "load_config",
    "loads_config",
    "optimize",
    "optimize_phases",
    "phase_independent",
    "simulate",
]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mrsfd")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"


__version__ = _version()
