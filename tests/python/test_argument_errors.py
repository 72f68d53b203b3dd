"""Arguments of the wrong type or shape are refused by name, before any work (issue 18): the
message names the argument and says what it accepts; never a bare ValueError or TypeError from
NumPy or the binding."""

from __future__ import annotations

import re

import mrsfd
import numpy as np
import pytest
from mrsfd import _core

ALLOWED = {
    "currents": "a sequence of constant currents in A",
    "speeds": "a sequence of increasing speeds in rad/s",
    "transient_periods": "an integer ≥ 0, or None",
    "cancel": "a mrsfd._core.CancelToken, or None",
}


@pytest.mark.parametrize(
    ("argument", "value"),
    [
        ("currents", "abc"),
        ("currents", "0,1"),
        ("currents", 1.0),
        ("currents", None),
        ("currents", [[0.0, 1.0]]),
        ("currents", [0.0, "1"]),
        ("currents", [True, False]),
        ("currents", {0.0: 1.0}),
        ("speeds", "abc"),
        ("speeds", "150:250:11"),
        ("speeds", 200.0),
        ("speeds", [[150.0, 250.0]]),
        ("speeds", [150.0, None]),
        ("transient_periods", "200"),
        ("transient_periods", 2.5),
        ("transient_periods", True),
        ("transient_periods", -1),
        ("cancel", "yes"),
        ("cancel", 1),
    ],
)
def test_frequency_response_names_a_bad_argument_and_what_it_accepts(argument, value):
    with pytest.raises(mrsfd.InvalidInputError) as info:
        mrsfd.frequency_response(**{argument: value})
    message = str(info.value)
    assert message.startswith(f"invalid {argument}: "), message
    assert f"(allowed: {ALLOWED[argument]})" in message, message


@pytest.mark.parametrize(
    ("argument", "value", "field"),
    [
        ("model", {"rotor": {}}, "model"),
        ("rtol", "1e-6", "rtol"),
        ("atol", [1e-9], "atol"),
        ("arc_points", 4.5, "arc_points"),
        ("edge_points", "8", "edge_points"),
    ],
)
def test_frequency_response_names_its_other_arguments(argument, value, field):
    with pytest.raises(mrsfd.InvalidInputError, match=rf"^invalid {re.escape(field)}: "):
        mrsfd.frequency_response(**{argument: value})


def test_frequency_response_still_takes_arrays_of_integers_and_floats():
    """The checks refuse what is not numbers, not NumPy arrays or integer speeds."""
    fr = mrsfd.frequency_response(
        currents=np.array([1.0]),
        speeds=[150, 151],
        transient_periods=np.int64(20),
        cancel=_core.CancelToken(),
    )
    assert fr.currents_a == (1.0,)
    assert [c.direction for c in fr.curves] == ["up", "down"]
    assert fr.curves[0].speeds_rad_s.tolist() == [150.0, 151.0]
