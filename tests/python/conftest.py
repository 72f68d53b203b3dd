"""Shared fixtures of the Python tests, which run against the compiled core (pip install -e .)."""

from __future__ import annotations

import os

# Plots render off-screen, in every process the tests start.
os.environ["MPLBACKEND"] = "Agg"

import mrsfd
import pytest
from hypothesis import settings

# No example database in the work tree; validation calls are fast but CI machines vary.
settings.register_profile("mrsfd", database=None, deadline=None)
settings.load_profile("mrsfd")

# A short piece of the article's run-up: the settled orbit at t_0 = 10.2 s, then 0.3 s of
# acceleration. It exercises every part of a run in a fraction of the full run's cost.
SHORT = {"t_end_s": 10.5, "window_s": (10.2, 10.5)}


@pytest.fixture(scope="session")
def short_options() -> dict:
    return dict(SHORT)


@pytest.fixture(scope="session")
def short_result() -> mrsfd.SimulationResult:
    return mrsfd.simulate(**SHORT)


@pytest.fixture(scope="session")
def article_result() -> mrsfd.SimulationResult:
    """The article's case of docs/validation.md §1: ψ = 240°, constant 1 A, run-up to 13 s."""
    return mrsfd.simulate()
