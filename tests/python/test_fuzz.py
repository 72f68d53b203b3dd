"""A fuzz and property suite over the Python API (issue 8): whatever the input, a call returns
finite numbers or raises a documented ``MrsfdError`` (never ``InternalError``, never another
exception type), and a result never carries a NaN.

Hypothesis generates the inputs: models and schedules near the article's and far from it
(NaN, infinities, negative, huge, strings, booleans), options, batch arrays, optimizer settings,
mutated TOML files and command lines. Every run is kept short (a window of at most 0.1 s after
the settled orbit, a step budget), so the suite costs seconds. ``make test`` runs
``MRSFD_FUZZ_EXAMPLES`` examples per property (default 100); for a long run::

    MRSFD_FUZZ_EXAMPLES=2000 python -m pytest -q tests/python/test_fuzz.py

The examples are the same on every run (``derandomize``: a seed from each test's own code), so
CI cannot fail by the draw of the day on the share floors of ``at_least``; set
``MRSFD_FUZZ_RANDOM=1`` to explore fresh examples (a long run, say).
"""

from __future__ import annotations

import functools
import math
import os
import re
import warnings
from collections import Counter
from collections.abc import Sequence

import mrsfd
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from mrsfd.cli import main

EXAMPLES = int(os.environ.get("MRSFD_FUZZ_EXAMPLES", "100"))
RANDOM = bool(os.environ.get("MRSFD_FUZZ_RANDOM"))
fuzz = settings(
    max_examples=EXAMPLES,
    derandomize=not RANDOM,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

#: The errors a caller may get; InternalError (a bug) is deliberately not among them.
DOCUMENTED = (
    mrsfd.InvalidInputError,
    mrsfd.ContactError,
    mrsfd.SolverError,
)


def _is_documented(error: BaseException) -> bool:
    return isinstance(error, DOCUMENTED)  # InternalError, an MrsfdError too, is not among them


# Values: mostly plausible, sometimes anything.

wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e300, -1e-300, 5e-324, 1e17]),
    st.integers(-(10**20), 10**20),
    st.booleans(),
    st.text(max_size=4),
    st.none(),
)


def near(value: float, decades: float = 0.5) -> st.SearchStrategy:
    """``value`` scaled by a log-uniform factor within ± ``decades``."""
    return st.floats(-decades, decades).map(lambda e: value * 10.0**e)


def weighted(*choices: tuple[int, st.SearchStrategy]) -> st.SearchStrategy:
    """Each strategy in proportion to its weight. ``st.one_of`` cannot weight: it flattens nested
    ``one_of``s into one uniform choice among all their branches, so ``one_of(p, p, p, wild)``
    with six branches in ``wild`` gave ``p`` one time in three, not three in four."""
    total = sum(weight for weight, _ in choices)

    def pick(k: int) -> st.SearchStrategy:
        for weight, strategy in choices:
            if k < weight:
                return strategy
            k -= weight
        raise AssertionError(k)

    return st.integers(0, total - 1).flatmap(pick)


def mostly(plausible: st.SearchStrategy) -> st.SearchStrategy:
    """``plausible`` three times in four, any wild value otherwise."""
    return weighted((3, plausible), (1, wild))


def half_plausible(plausible: dict, **hostile: st.SearchStrategy) -> st.SearchStrategy:
    """Keyword arguments: half the time every one drawn from ``plausible``, otherwise each from
    its ``hostile`` strategy (default ``mostly`` its plausible one). One choice per example
    holds the share of plausible calls steady; Hypothesis's draws within an example are not
    independent, so a product of per-argument chances swings widely between runs."""
    wild_ones = {k: hostile.get(k, mostly(v)) for k, v in plausible.items()}
    return weighted((1, st.fixed_dictionaries(plausible)), (1, st.fixed_dictionaries(wild_ones)))


@st.composite
def models(draw) -> dict:
    """The article's model with every field scaled, and (one time in three) one field wild."""
    data = mrsfd.Model.article().to_dict()
    for section in data.values():
        for key, value in section.items():
            if isinstance(value, float):
                section[key] = draw(near(value))
    data["damper"]["film_model"] = draw(
        st.sampled_from(["biviscous", "biviscous", "newtonian", "none", "rigid", "bingham"])
    )
    if draw(st.integers(0, 2)) == 0:
        section = draw(st.sampled_from(sorted(data)))
        key = draw(st.sampled_from(sorted(data[section])))
        data[section][key] = draw(st.one_of(wild, st.sampled_from(["bogus", 3])))
    return data


def _build_model(data: dict):
    return mrsfd.Model.from_dict(data)


def lazily(kind, **fields) -> st.SearchStrategy:
    """(kind, arguments): built inside the test, where a refused value is an outcome."""
    return st.tuples(st.just(kind), st.fixed_dictionaries(fields))


def build(spec):
    kind, arguments = spec
    return kind(**arguments)


currents = st.one_of(
    lazily(mrsfd.ConstantCurrent, current_a=near(1.0)),
    lazily(
        mrsfd.LinearCurrentRamp,
        from_a=near(1.0),
        to_a=st.one_of(st.just(0.0), near(0.5)),
        start_s=mostly(st.floats(9.0, 10.4)),
        duration_s=mostly(st.floats(0.0, 0.5)),
    ),
    st.integers(2, 5).flatmap(
        lambda n: lazily(
            mrsfd.TabulatedCurrent,
            time_s=st.lists(st.floats(10.0, 10.4), min_size=n, max_size=n, unique=True).map(sorted),
            current_a=st.lists(mostly(st.floats(0.0, 1.5)), min_size=n, max_size=n),
        )
    ),
    lazily(
        mrsfd.TabulatedCurrent,
        time_s=st.lists(st.floats(10.0, 10.4), max_size=4),
        current_a=st.lists(st.floats(0.0, 1.5), max_size=4),
    ),
)

speeds = st.one_of(
    lazily(mrsfd.ConstantSpeed, speed_rad_s=near(200.0)),
    lazily(
        mrsfd.CosineRamp,
        from_rad_s=near(150.0),
        to_rad_s=near(250.0),
        start_s=mostly(st.just(10.2)),
        duration_s=st.one_of(st.just(1.0), near(1.0)),
    ),
)


#: The outcomes of the property that is running, one per example: "result" or the error's type.
_outcomes: Counter[str] = Counter()


def _outcome(name: str) -> None:
    _outcomes[name] += 1
    event(name)  # --hypothesis-show-statistics shows them too


#: A run's ContactError reports the last accepted state when the failed step's trials went
#: beyond the ring from a journal within 10 % of it (NEAR_RING in crates/mrsfd-core/src/
#: integrate.rs); a film force asked for by itself, the position given.
NEAR_RING = 0.9


def _call(make, error_names: str | Sequence[str] | None = None):
    """Build inputs and run; a documented error is a fine outcome, any other is a failure.

    Every message is checked (no NaN but an echoed input, a contact at the ring); with
    ``error_names`` (the fields that were corrupted: none, if empty) an invalid-input error
    must name one of them.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", mrsfd.MrsfdWarning)
            result = make()
    except BaseException as error:  # noqa: BLE001 - classifying is the point
        assert _is_documented(error), f"{type(error).__name__}: {error}"
        _check_message(error)
        if error_names is not None and isinstance(error, mrsfd.InvalidInputError):
            names = [error_names] if isinstance(error_names, str) else list(error_names)
            assert names, f"nothing was corrupted, yet: {error}"
            assert any(_names(str(error), name) for name in names), (
                f"the error does not name {' or '.join(names)}: {error}"
            )
        _outcome(type(error).__name__)
        return None
    _outcome("result")
    return result


#: "invalid <field>: <value> (allowed: ...)": the part of a message that echoes the input.
_ECHO = re.compile(r"invalid [^:]+: (.*) (\(allowed: |is a )", re.DOTALL)


def _check_message(error: BaseException) -> None:
    """No message holds a NaN of its own (``t = NaN s``); an echoed input value may be one.
    A ContactError reports a journal at the ring, and its message the same radius."""
    message = str(error)
    echo = _ECHO.search(message)
    own = message if echo is None else message[: echo.start(1)] + message[echo.end(1) :]
    # Rust writes a NaN "NaN", Python "nan" ("t = nan s"); a name such as [nan] is an echo.
    assert not re.search(r"\bNaN\b|= nan\b", own), message
    if isinstance(error, mrsfd.ContactError):
        assert error.radius_m == pytest.approx(math.hypot(*error.position_m), rel=1e-12)
        assert error.radius_m >= NEAR_RING * error.clearance_m, message
        shown = re.search(r"\|r_D\| = (\S+) m", message)
        assert shown and float(shown.group(1)) == pytest.approx(error.radius_m, rel=1e-6), message


def at_least(**shares: float):
    """Run the property, then require each named outcome in at least its share of the examples,
    so that a generator drifting towards errors (the flattened ``one_of`` ran the result branch
    of the film force on 3 % of examples) fails instead of leaving a branch nearly untested.

    Hypothesis's examples are not independent draws: over 3 to 11 runs of 100 examples a
    property's result share swung by ±10 % or more (simulate 26–53 %, options 60–67 %, batch
    22–35 %, optimize 42–78 %, every point 52–84 %, film force 32–62 % with contact 9–15 %,
    dissipation 68–86 %, configuration 11–21 %), so each floor lies below the lowest share
    measured and above what the flattened ``one_of`` gave (simulate 10 %, options 6 %, batch
    11 %, optimize 0–4 %, every point 25 %, film force 3–4 % with contact 1 %). With fewer than
    100 examples (``MRSFD_FUZZ_EXAMPLES``) the shares are too noisy to bound and only the
    outcomes are checked.
    """

    def decorate(test):
        @functools.wraps(test)
        def checked(*args, **kwargs):
            _outcomes.clear()
            test(*args, **kwargs)
            total = sum(_outcomes.values())
            assert total > 0, "the property never ran"
            if EXAMPLES < 100:
                return
            for outcome, minimum in shares.items():
                share = _outcomes[outcome] / total
                assert share >= minimum, (
                    f"{outcome} in {share:.1%} of {total} examples (at least {minimum:.0%} "
                    f"expected): {dict(_outcomes)}"
                )

        return checked

    return decorate


# The properties.


@at_least(result=0.15)
@fuzz
@given(
    # Half the runs on the article's model: a scaled model is invalid half the time, and its
    # share of results swung from 9 % to 40 % between runs of 100 examples.
    model=weighted((1, st.builds(lambda: mrsfd.Model.article().to_dict())), (1, models())),
    current=currents,
    speed=speeds,
    psi=near(240.0),
    span=st.floats(1e-3, 0.1),
)
def test_simulate_gives_finite_numbers_or_a_documented_error(model, current, speed, psi, span):
    def run():
        return mrsfd.simulate(
            _build_model(model),
            speed=build(speed),
            current=build(current),
            unbalance_phase_deg=psi,
            start_time_s=10.2,
            t_end_s=10.2 + span,
            window_s=(10.2, 10.2 + span),
            max_steps=20_000,
            record=True,
        )

    result = _call(run)
    if result is not None:
        for value in (
            result.max_radial_displacement_m,
            result.time_of_max_s,
            result.max_radial_displacement_run_m,
            result.min_film_thickness_m,
        ):
            assert math.isfinite(value)
        assert np.isfinite(result.radial_m).all()
        assert result.min_film_thickness_m > 0.0 or "none" in str(model["damper"])


# One run's options: every field plausible and consistent with the others, then (two times in
# three) one field corrupted, which any error must then name.
_plausible_options = {
    "unbalance_phase_deg": st.floats(-1e6, 1e6),
    "t_end_s": st.floats(10.25, 10.3),
    "initial": st.sampled_from(["periodic", "periodic", "rest"]),
    "start_time_s": st.one_of(st.none(), st.floats(10.1, 10.2)),
    "window_s": st.one_of(st.none(), st.just((10.2, 10.25))),
    "rtol": st.one_of(st.none(), st.floats(1e-10, 1e-4)),
    "atol": st.one_of(st.none(), st.floats(1e-13, 1e-8)),
    "method": st.sampled_from([None, "bdf", "esdirk34", "tr_bdf2", "tsit45"]),
    "arc_points": st.one_of(st.none(), st.integers(4, 120)),
    "edge_points": st.one_of(st.none(), st.integers(1, 40)),
    "record": st.booleans(),
}
_hostile_options = {
    "t_end_s": st.one_of(wild, st.floats(9.0, 10.25)),
    "initial": st.one_of(wild, st.sampled_from(["bogus", 1, "Periodic"])),
    "start_time_s": st.one_of(wild, st.floats(10.2, 10.5)),
    "window_s": st.one_of(wild, st.tuples(wild, wild), st.tuples(st.floats(10.2, 10.5), wild)),
    "method": st.one_of(wild, st.sampled_from(["rk4", 0, "BDF "])),
    "arc_points": st.one_of(wild, st.integers(-3, 3), st.integers(401, 10**6)),
    "edge_points": st.one_of(wild, st.integers(-3, 0), st.integers(65, 10**6)),
}
#: Words by which a message names a field besides its own name: a start after the end is
#: reported as a t_end_s not "greater than the start time".
_ALIASES = {"start_time_s": ("start time",)}


@st.composite
def options_fields(draw) -> tuple[dict, str | None]:
    # t_end_s always: without it a run goes to the article's 13 s (a SolverError at max_steps).
    required = {"t_end_s": _plausible_options["t_end_s"]}
    optional = {k: v for k, v in _plausible_options.items() if k != "t_end_s"}
    fields = draw(st.fixed_dictionaries(required, optional=optional))
    if fields.get("initial") == "rest":  # a rest start runs from 0 s: end it early
        fields["t_end_s"] = 0.05
        fields.pop("window_s", None)
        fields.pop("start_time_s", None)
    corrupted = None
    if draw(st.integers(0, 2)) > 0:
        corrupted = draw(st.sampled_from(sorted(_plausible_options)))
        fields[corrupted] = draw(_hostile_options.get(corrupted, wild))
    return fields, corrupted


def _names(message: str, field: str) -> bool:
    """Whether an error message names ``field`` (as itself, options.x, simulation.x or x[i])."""
    return re.search(rf"(?<!\w){re.escape(field)}(?!\w)", message) is not None or any(
        alias in message for alias in _ALIASES.get(field, ())
    )


@at_least(result=0.30)
@fuzz
@given(case=options_fields())
def test_options_are_checked_by_name(case):
    """A plausible set of options runs; with one field corrupted, an invalid-input error names
    that field (the others are plausible and consistent, so it is the one to blame)."""
    fields, corrupted = case

    def run():
        speed = mrsfd.ConstantSpeed(150.0) if fields.get("initial") == "rest" else None
        return mrsfd.simulate(speed=speed, max_steps=5_000, **fields)

    result = _call(run, error_names=[corrupted] if corrupted else [])
    if result is not None:
        assert math.isfinite(result.max_radial_displacement_m)


arrays = weighted(
    (1, st.lists(mostly(st.floats(10.1, 10.35)), min_size=0, max_size=4)),
    (2, st.lists(st.floats(10.1, 10.35), min_size=1, max_size=4)),
    (1, st.one_of(wild, st.just("10.5"))),
)


#: Start and duration arrays of one length three times in four (independent draws of two
#: lengths from 0–4 seldom match, and a batch of mismatched arrays is always an error: the
#: result branch ran on 14 % of examples), anything else otherwise.
batch_arrays = weighted(
    (3, st.integers(1, 4).flatmap(lambda n: st.tuples(*[_times(n)] * 2))),
    (1, st.tuples(arrays, arrays)),
)


def _times(n: int) -> st.SearchStrategy:
    return st.lists(st.floats(10.1, 10.35), min_size=n, max_size=n)


@at_least(result=0.15)
@fuzz
@given(
    arrays=batch_arrays,
    psi=mostly(st.floats(0.0, 360.0)),
    run_to_end=mostly(st.booleans()),
)
def test_a_batch_returns_a_status_per_point_or_a_documented_error(arrays, psi, run_to_end):
    start, duration = arrays
    options = mrsfd.SimulationOptions(t_end_s=10.35, window_s=(10.2, 10.35), record=False)

    def run():
        return mrsfd.evaluate_batch(
            start_s=start,
            duration_s=duration,
            unbalance_phase_deg=psi,
            options=options,
            run_to_end=run_to_end,
        )

    table = _call(run)
    if table is not None:
        assert set(table["status"]) <= {0, 1, 2, 3}
        ok = table[table["status"] == 0]
        assert np.isfinite(ok[["R_um", "time_of_max_s", "R_run_um", "min_film_thickness_um"]]).all(
            axis=None
        )
        assert (table.loc[table["status"] != 0, "message"] != "").all()


def _search(start, edges, accuracy, budget, psi, method) -> mrsfd.OptimizationResult:
    """A search over the first 0.1 s of the run-up (box T in [10.1, 10.3] s, ΔT in [0, 0.2] s)."""
    options = mrsfd.SimulationOptions(t_end_s=10.3, window_s=(10.2, 10.3), record=False)
    return mrsfd.optimize(
        psi_deg=psi,
        method=method,
        start=start,
        edges=edges,
        accuracy=accuracy,
        max_evaluations=budget,
        options=options,
    )


_search_arguments = {
    "start": st.tuples(st.floats(10.1, 10.3), st.floats(0.0, 0.2)),
    "edges": st.tuples(st.floats(0.01, 0.2), st.floats(0.01, 0.2)),
    "accuracy": st.floats(0.005, 0.2),
    "budget": st.integers(1, 3),  # a result is a search: keep it short
    "method": st.sampled_from(["evolution", "nelder-mead"]),
}


@at_least(result=0.25)
@fuzz
@given(
    arguments=half_plausible(
        _search_arguments,
        budget=mostly(st.integers(-1, 6)),
        method=st.sampled_from(["evolution", "nelder-mead", "bogus"]),
    ),
    psi=near(240.0),
)
def test_optimize_gives_a_finite_optimum_or_a_documented_error(arguments, psi):
    """Half the examples plausible throughout: five arguments each mostly plausible gave a
    result in 5 to 35 % of 100 examples from one run to the next, too few to bound."""
    result = _call(lambda: _search(psi=psi, **arguments))
    budget = arguments["budget"]
    if result is not None:
        assert math.isfinite(result.R_um) and math.isfinite(result.T_s)
        assert 0 < result.evaluations <= budget


@fuzz
@given(
    start=st.tuples(st.floats(10.1, 10.3), st.floats(0.0, 0.2)),
    edges=st.tuples(st.floats(0.01, 0.2), st.floats(0.01, 0.2)),
    accuracy=st.floats(0.005, 0.2),
    budget=st.integers(1, 6),
    psi=st.floats(-720.0, 720.0),
    method=st.sampled_from(["evolution", "nelder-mead"]),
)
def test_plausible_searches_give_a_finite_optimum_within_budget(
    start, edges, accuracy, budget, psi, method
):
    """Every argument plausible: the search must run (a failure here is a finding)."""
    result = _search(start, edges, accuracy, budget, psi, method)
    assert math.isfinite(result.R_um) and 0 < result.evaluations <= budget
    (t_lo, dt_lo), (t_hi, dt_hi) = result.bounds
    assert t_lo <= result.T_s <= t_hi and dt_lo <= result.dT_s <= dt_hi


@at_least(result=0.35)
@fuzz
@given(
    points=st.lists(
        st.tuples(
            mostly(st.floats(10.1, 10.35)),
            mostly(st.floats(0.0, 0.3)),
            mostly(st.floats(-720.0, 720.0)),
        ),
        min_size=1,
        max_size=4,
    )
)
def test_every_point_of_a_batch_gets_its_own_status(points):
    """Matched arrays with a few bad values: each point fails or succeeds on its own."""
    options = mrsfd.SimulationOptions(t_end_s=10.35, window_s=(10.2, 10.35), record=False)

    def run():
        t, dt, psi = (list(column) for column in zip(*points, strict=True))
        return mrsfd.evaluate_batch(
            start_s=t, duration_s=dt, unbalance_phase_deg=psi, options=options
        )

    table = _call(run)
    if table is not None:
        assert len(table) == len(points)
        for (t, dt, psi), (_, row) in zip(points, table.iterrows(), strict=True):
            numbers = all(isinstance(v, float) for v in (t, dt, psi))
            if numbers and 10.1 <= t <= 10.35 and 0.0 <= dt <= 0.3 and abs(psi) <= 720.0:
                assert row["status"] == 0, row["message"]  # a plausible point must run
            if row["status"] == 0:
                assert math.isfinite(row["R_um"]) and math.isfinite(row["min_film_thickness_um"])
            else:
                assert row["message"]


_CLEARANCE_M = mrsfd.Model.article().damper.clearance_m
_at_the_ring = st.tuples(st.floats(0.95, 1.2), st.floats(0.0, 2 * math.pi)).map(
    lambda p: (p[0] * _CLEARANCE_M * math.cos(p[1]), p[0] * _CLEARANCE_M * math.sin(p[1]))
)


def _is_pair(value, bound: float) -> bool:
    return (
        isinstance(value, tuple)
        and len(value) == 2
        and all(isinstance(v, float) and abs(v) <= bound for v in value)
    )


@at_least(result=0.25, ContactError=0.04)
@fuzz
@given(
    current=mostly(st.floats(0.0, 2.0)),
    position=mostly(
        weighted(
            (1, st.tuples(st.floats(-1.2e-3, 1.2e-3), st.floats(-1.2e-3, 1.2e-3))),
            (1, _at_the_ring),
        )
    ),
    velocity=mostly(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))),
)
def test_the_film_force_is_finite_or_a_documented_error(current, position, velocity):
    """A force, a contact exactly when the journal is at or beyond the ring (no time in the
    message: there is no run), or an error naming the argument that was wild."""
    plausible = {
        "current_a": isinstance(current, float) and 0.0 <= current <= 2.0,
        "position_m": _is_pair(position, 1.2e-3),
        "velocity_m_s": _is_pair(velocity, 1.0),
    }
    force = _call(
        lambda: mrsfd.film_force(current_a=current, position_m=position, velocity_m_s=velocity),
        error_names=[name for name, ok in plausible.items() if not ok],
    )
    if all(plausible.values()):
        outside = math.hypot(*position) >= _CLEARANCE_M
        assert (force is None) == outside  # the plausible inputs: a force or a contact only
    if force is not None:
        assert all(math.isfinite(f) for f in force.force_n)
        assert np.isfinite(force.jacobian_n_s_per_m).all()


def test_a_film_force_at_the_ring_is_a_contact_error_without_a_time():
    """Outside a run there is no time: the message said "at t = NaN s"."""
    c = _CLEARANCE_M
    with pytest.raises(mrsfd.ContactError) as info:
        mrsfd.film_force(current_a=1.0, position_m=(0.6 * c, 0.8 * c), velocity_m_s=(0.0, 0.1))
    error = info.value
    message = str(error)
    assert message.startswith("journal touches the damper ring: journal at (y_D, z_D) = ("), message
    assert "NaN" not in message and "t = " not in message, message
    assert error.time_s is None
    assert error.position_m == (0.6 * c, 0.8 * c)
    assert error.radius_m == pytest.approx(c, rel=1e-15) and error.clearance_m == c


def test_a_contact_in_a_run_gives_its_time_and_where_the_journal_was():
    """In a run the same error carries the time (a small clearance and a large unbalance)."""
    data = mrsfd.Model.article().to_dict()
    data["rotor"]["unbalance_eccentricity_m"] = 2e-3
    data["damper"]["film_model"] = "none"
    with pytest.raises(mrsfd.ContactError) as info:
        mrsfd.simulate(mrsfd.Model.from_dict(data), t_end_s=10.3, window_s=(10.2, 10.3))
    error = info.value
    assert error.time_s is not None and 10.0 <= error.time_s <= 10.3
    assert f"at t = {error.time_s:.6f} s" in str(error)
    assert error.radius_m >= NEAR_RING * error.clearance_m


@at_least(result=0.20)
@fuzz
@given(
    model=weighted((1, st.builds(lambda: mrsfd.Model.article().to_dict())), (1, models())),
    current=st.floats(0.0, 2.0),
    radius=st.floats(0.0, 0.999),
    angle=st.floats(0.0, 2 * math.pi),
    speed=st.floats(-3.0, 3.0),
    direction=st.floats(0.0, 2 * math.pi),
)
def test_the_film_force_of_any_valid_model_dissipates(
    model, current, radius, angle, speed, direction
):
    def run():
        m = _build_model(model)
        c = m.damper.clearance_m
        position = (radius * c * math.cos(angle), radius * c * math.sin(angle))
        v = 10.0**speed * c
        velocity = (v * math.cos(direction), v * math.sin(direction))
        return velocity, mrsfd.film_force(
            m, current_a=current, position_m=position, velocity_m_s=velocity
        )

    out = _call(run)
    if out is not None:
        velocity, force = out
        assert all(math.isfinite(f) for f in force.force_n)
        power = force.force_n[0] * velocity[0] + force.force_n[1] * velocity[1]
        assert power <= 1e-9 * math.hypot(*force.force_n) * math.hypot(*velocity)


# Configuration files: the article's TOML with one line changed, dropped or added.

_TOML_LINES = mrsfd.config.article_toml().splitlines()
_KEYED = [i for i, line in enumerate(_TOML_LINES) if "=" in line and not line.startswith("#")]
_SECTION_OF = {}
_section = ""
for _i, _line in enumerate(_TOML_LINES):
    if _line.startswith("["):
        _section = _line.strip("[] ")
    _SECTION_OF[_i] = _section
toml_values = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(
        ["nan", "inf", "-inf", "-1", "0", "1e400", "true", '"x"', "[1, 2]", "{a = 1}", "", "="]
    ),
    st.text(max_size=6),
)


def _header_names(value: str) -> list[str]:
    """The section a header ``[value]`` opens, as TOML reads it (``"x"`` and ``x.y`` open x)."""
    try:
        return list(mrsfd.config.tomllib.loads(f"[{value}]"))
    except mrsfd.config.tomllib.TOMLDecodeError:
        return []


@at_least(result=0.05)
@fuzz
@given(
    line=st.sampled_from(_KEYED),
    value=toml_values,
    action=st.sampled_from(["replace", "drop", "add", "section"]),
)
def test_a_mutated_configuration_is_loaded_or_named(line, value, action):
    """Loaded, or refused by a message that names what was changed: the section.key of a
    replaced or dropped line, the added key or section, or the line TOML cannot parse."""
    lines = list(_TOML_LINES)
    key = lines[line].split("=")[0].strip()
    section = _SECTION_OF[line]
    named = [f"line {line + 1}"]  # a syntax error, where the change is
    if action == "replace":
        lines[line] = f"{key} = {value}"
        named.append(f"{section}.{key}")
    elif action == "drop":
        del lines[line]
        named.append(f"{section}.{key}")
    elif action == "add":
        lines.insert(line, f"bogus_{len(value)} = {value or 1}")
        named.append(f"bogus_{len(value)}")
    else:
        lines.insert(line, f"[{value}]")
        named += [f"[{value}]", *(f"[{name}]" for name in _header_names(value))]
    text = "\n".join(lines) + "\n"
    config = _call(lambda: mrsfd.loads_config(text), error_names=named)
    if config is not None:
        assert isinstance(config, mrsfd.Config)


# The command line: random flags and values never raise, never print a traceback.

flags = st.lists(
    st.one_of(
        st.sampled_from(
            [
                "--psi",
                "--current",
                "--drop-start",
                "--drop-duration",
                "--rise-start",
                "--rise-duration",
                "--run-down",
                "--json",
                "--bogus",
                "-x",
            ]
        ),
        st.sampled_from(["240", "-1e9", "1e17", "nan", "inf", "-", "10.5", "0.6", "abc", ""]),
    ),
    max_size=6,
)


@at_least()
@fuzz
@given(args=flags)
def test_the_command_line_always_ends_with_an_exit_code(args, capsys):
    code = main(["simulate", "--t-end", "10.4", *args])
    _outcome("result" if code == 0 else f"exit {code}")
    _, err = capsys.readouterr()
    assert code in (0, 1, 2), err
    assert "Traceback" not in err and "internal error" not in err
    if code:
        assert len(err.strip().splitlines()) == 1 and err.startswith("mrsfd: error: "), err


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "240", True, None, [240.0]])
def test_simulate_rejects_a_phase_that_is_not_a_finite_number(value):
    with pytest.raises(mrsfd.InvalidInputError, match="unbalance_phase_deg"):
        mrsfd.simulate(unbalance_phase_deg=value, t_end_s=10.3)
