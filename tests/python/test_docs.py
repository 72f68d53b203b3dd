"""The examples in the module docstrings run, so the documentation cannot rot."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "mrsfd.model",
    "mrsfd.schedules",
    "mrsfd.linear",
    "mrsfd.config",
    "mrsfd.simulation",
    "mrsfd.batch",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    failures, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert tried > 0, f"{name} has no examples"
    assert failures == 0
