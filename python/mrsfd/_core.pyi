"""Type stub of the compiled core ``mrsfd._core`` (crates/mrsfd-py).

Private: use the public API in ``mrsfd``. ``tests/python/test_core_stub.py`` keeps this stub and
the compiled module in step (every public name in one is in the other, with the same parameters).
"""

from typing import Any, Literal, TypeAlias, TypedDict

import numpy as np
import numpy.typing as npt

_FilmModelName: TypeAlias = Literal["biviscous", "newtonian", "bingham", "none", "rigid"]
_FloatArray: TypeAlias = npt.NDArray[np.float64]

__version__: str

class _RotorDict(TypedDict):
    disc_mass_kg: float
    shaft_stiffness_n_per_m: float
    cage_spring_stiffness_n_per_m: float
    external_damping_n_s_per_m: float
    material_damping_time_s: float
    unbalance_eccentricity_m: float
    gravity_m_per_s2: float

class _DamperDict(TypedDict):
    gap_diameter_m: float
    length_m: float
    clearance_m: float
    film_model: _FilmModelName

class _FluidDict(TypedDict):
    viscosity_pa_s: float
    core_viscosity_pa_s: float
    yield_stress_coefficient_pa: float
    yield_stress_exponent: float
    relative_permeability: float
    damper_design_parameter: float

class _ModelDict(TypedDict):
    rotor: _RotorDict
    damper: _DamperDict
    fluid: _FluidDict

class _CriticalSpeedsDict(TypedDict):
    free_rad_s: float
    locked_rad_s: float

class _FilmForceDict(TypedDict):
    force_n: tuple[float, float]
    jacobian_n_s_per_m: _FloatArray
    position_jacobian_n_per_m: _FloatArray

class _SimulationDict(TypedDict):
    t_s: _FloatArray
    y_m: _FloatArray
    z_m: _FloatArray
    vy_m_s: _FloatArray
    vz_m_s: _FloatArray
    yd_m: _FloatArray
    zd_m: _FloatArray
    omega_rad_s: _FloatArray
    current_a: _FloatArray
    radial_m: _FloatArray
    max_radial_displacement_m: float
    time_of_max_s: float
    max_radial_displacement_run_m: float
    time_of_max_run_s: float
    min_film_thickness_m: float
    time_of_min_film_s: float
    window_s: list[float]
    start_time_s: float
    initial_state: _FloatArray
    final_state: _FloatArray
    steps: int
    rejected_steps: int
    rhs_evaluations: int
    film_force_evaluations: int
    jacobian_evaluations: int
    journal_newton_iterations: int
    periodic_iterations: int
    wall_time_s: float

class _BatchDict(TypedDict):
    max_radial_displacement_m: _FloatArray
    time_of_max_s: _FloatArray
    max_radial_displacement_run_m: _FloatArray
    min_film_thickness_m: _FloatArray
    steps: npt.NDArray[np.uint64]
    status: npt.NDArray[np.int64]
    message: list[str]
    wall_time_s: float

class MrsfdError(Exception): ...
class InvalidInputError(MrsfdError, ValueError): ...

class ContactError(MrsfdError):
    """The journal reached the ring: where, and when (None outside a run: a film force)."""

    time_s: float | None
    position_m: tuple[float, float]
    radius_m: float
    clearance_m: float

class SolverError(MrsfdError): ...
class InternalError(MrsfdError): ...

class Interrupted(KeyboardInterrupt):
    #: What was finished: the batch dict, the optimizer's record, or None.
    partial: Any

class CancelToken:
    """One cancellation shared by the calls given it; once raised it stays raised."""

    def __init__(self) -> None: ...
    def cancel(self) -> None: ...
    @property
    def cancelled(self) -> bool: ...

def default_model() -> _ModelDict: ...
def validate_model(model: dict[str, dict[str, Any]]) -> None: ...
def validate_speed(speed: dict[str, Any]) -> None: ...
def validate_current(current: dict[str, Any]) -> None: ...
def validate_options(options: dict[str, Any] | None = None) -> None: ...
def critical_speeds(model: dict[str, dict[str, Any]]) -> _CriticalSpeedsDict: ...
def film_force(
    model: dict[str, dict[str, Any]],
    current_a: float,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    arc_points: int | None = None,
    edge_points: int | None = None,
) -> _FilmForceDict: ...
def simulate(
    model: dict[str, dict[str, Any]],
    speed: dict[str, Any],
    current: dict[str, Any],
    options: dict[str, Any] | None = None,
    cancel: CancelToken | None = None,
) -> _SimulationDict: ...
def evaluate_batch(
    model: dict[str, dict[str, Any]],
    speed: dict[str, Any],
    ramp: tuple[float, float],
    start_s: _FloatArray,
    duration_s: _FloatArray,
    psi_deg: _FloatArray,
    options: dict[str, Any] | None = None,
    run_to_end: bool = False,
    cancel: CancelToken | None = None,
) -> _BatchDict: ...
def optimize(
    model: dict[str, dict[str, Any]],
    speed: dict[str, Any],
    ramp: tuple[float, float],
    psi_deg: float,
    method: Literal["evolution", "nelder-mead"] = "evolution",
    start: tuple[float, float] = ...,  # (10.7, 0.4)
    edges: tuple[float, float] = ...,  # (0.4, 0.4)
    accuracy: float = 0.025,
    options: dict[str, Any] | None = None,
    max_evaluations: int = 2000,
    bounds: tuple[tuple[float, float], tuple[float, float]] | None = None,
    cancel: CancelToken | None = None,
) -> dict[str, Any]: ...
def passage_time(
    model: dict[str, dict[str, Any]],
    speed: dict[str, Any],
    current: dict[str, Any],
    psi_deg: float,
    point_m: tuple[float, float],
    after_s: float,
    options: dict[str, Any] | None = None,
    cancel: CancelToken | None = None,
) -> tuple[float, float]: ...
def frequency_response(
    model: dict[str, dict[str, Any]],
    currents_a: list[float],
    speeds_rad_s: list[float],
    options: dict[str, Any] | None = None,
    transient_periods: int | None = None,
    cancel: CancelToken | None = None,
) -> list[dict[str, Any]]: ...
def simulate_batch(
    points: list[tuple[dict[str, Any], dict[str, Any], dict[str, Any], dict[str, Any]]],
    run_to_end: bool = True,
    cancel: CancelToken | None = None,
) -> dict[str, Any]: ...
def evolution_minimize(
    batch_fn: Any,
    start: list[float],
    edges: list[float],
    accuracy: float,
    lower: list[float],
    upper: list[float],
    max_evaluations: int | None = None,
) -> dict[str, Any]: ...

# The multi-DOF rotor (crates/mrsfd-py/src/rotor.rs): `rotor` is the dict of
# mrsfd.shaft.ShaftRotor.to_dict() (elements/discs/bearings/unbalances/material, or matrices).
def shaft_matrices(rotor: dict[str, Any]) -> dict[str, _FloatArray]: ...
def shaft_natural_frequencies(rotor: dict[str, Any]) -> list[float]: ...
def shaft_campbell(
    rotor: dict[str, Any], speeds_rad_s: list[float], count: int = 12
) -> dict[str, Any]: ...
def shaft_critical_speeds(
    rotor: dict[str, Any], speeds_rad_s: list[float], count: int = 12
) -> dict[str, Any]: ...
def shaft_unbalance_response(
    rotor: dict[str, Any], speeds_rad_s: list[float]
) -> npt.NDArray[np.complex128]: ...
def general_structure(structure: dict[str, Any]) -> dict[str, _FloatArray]: ...
def general_validate(rotor: dict[str, Any]) -> None: ...
def general_assemble(rotor: dict[str, Any]) -> dict[str, Any]: ...
def general_run_up(
    rotor: dict[str, Any],
    speed: dict[str, Any],
    current: dict[str, Any],
    options: dict[str, Any] | None = None,
    cancel: CancelToken | None = None,
) -> dict[str, Any]: ...
def general_run_batch(
    rotor: dict[str, Any],
    speed: dict[str, Any],
    cases: list[tuple[dict[str, Any], float]],
    options: dict[str, Any] | None = None,
    cancel: CancelToken | None = None,
) -> list[dict[str, Any]]: ...
def general_steady_response(
    rotor: dict[str, Any],
    speeds_rad_s: list[float],
    current: dict[str, Any],
    options: dict[str, Any] | None = None,
    cancel: CancelToken | None = None,
) -> list[dict[str, Any]]: ...
def _panic_for_test(place: str) -> None: ...
