"""Rotors of many degrees of freedom on MR (or Newtonian) squeeze film dampers at any node
(docs/theory/multi-dof.md §16–§17; issue 12): the model (``RotorModel``, ``DamperStation``,
from a ``ShaftRotor``, TOML or ROSS), its run-up (``simulate_rotor``, also reached through
``mrsfd.simulate``), and the optimal current drop (``optimize_rotor``).

- ``rotor.py``: the model, its dict and TOML forms, ROSS import, the linear verbs.
- ``run.py``: the run-up options, the run-up and its result (the response at any node).
- ``optimize.py``: the evolution search on R(T, ΔT) over parallel run-ups.
- ``design.py``: schedule design (pwl, pchip, speed law) through mrsfd.design's optimizers.
- ``phase.py``: the phase-independent procedure (triggers on position and speed).
- ``sweep.py``: R over a design of the drop and the phase, in parallel chunks.
- ``response.py``: the nonlinear frequency response (settled orbits at constant speeds).
- ``plotting.py``: the figures of a run.
"""

from __future__ import annotations

from mrsfd.general.design import RotorDesignResult, design_rotor
from mrsfd.general.optimize import optimize_rotor
from mrsfd.general.phase import RotorPhaseIndependentResult, phase_independent_rotor
from mrsfd.general.response import steady_response_rotor
from mrsfd.general.rotor import DamperStation, RotorModel, load_rotor_model, loads_rotor_model
from mrsfd.general.run import RotorRunOptions, RotorRunResult, simulate_rotor
from mrsfd.general.sweep import sweep_rotor

__all__ = [
    "DamperStation",
    "RotorDesignResult",
    "RotorPhaseIndependentResult",
    "RotorModel",
    "RotorRunOptions",
    "RotorRunResult",
    "design_rotor",
    "load_rotor_model",
    "loads_rotor_model",
    "optimize_rotor",
    "phase_independent_rotor",
    "simulate_rotor",
    "steady_response_rotor",
    "sweep_rotor",
]
