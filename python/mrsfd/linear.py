"""Linear analysis of the rotor: the two critical speeds stated in the article
(docs/theory/rotor.md §7).

>>> import mrsfd
>>> speeds = mrsfd.critical_speeds()
>>> round(speeds.free_rad_s, 1), round(speeds.locked_rad_s, 1)
(169.4, 228.0)
"""

from __future__ import annotations

from dataclasses import dataclass

from mrsfd import _core
from mrsfd.model import Model

__all__ = ["CriticalSpeeds", "critical_speeds"]


@dataclass(frozen=True)
class CriticalSpeeds:
    """The critical speeds of the rotor with the dampers free and locked."""

    #: Dampers free (the cage springs alone): √(k_eq/m), k_eq = k·2k_D/(k + 2k_D).
    free_rad_s: float
    #: Dampers locked (overdamped, the journal held): √(k/m).
    locked_rad_s: float

    def to_dict(self) -> dict[str, float]:
        return {"free_rad_s": self.free_rad_s, "locked_rad_s": self.locked_rad_s}


def critical_speeds(model: Model | None = None) -> CriticalSpeeds:
    """The two linear critical speeds of ``model`` (default: the article's rotor)."""
    model = Model() if model is None else model
    if not isinstance(model, Model):
        raise TypeError(f"model must be a mrsfd.Model, not {type(model).__name__}")
    out = _core.critical_speeds(model.to_dict())
    return CriticalSpeeds(
        free_rad_s=float(out["free_rad_s"]), locked_rad_s=float(out["locked_rad_s"])
    )
