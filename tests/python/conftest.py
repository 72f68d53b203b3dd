"""Shared fixtures of the Python tests, which run against the compiled core (pip install -e .)."""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Callable, Iterator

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


# Ctrl-C in the tests. A suite started from a job that ignores SIGINT (`nohup ... &`, or a shell
# script's background job) hands the ignore on to every process it starts, and Python then
# leaves SIGINT ignored: a signal the tests send would do nothing. The CLI must keep respecting
# an inherited ignore, so the tests undo it for themselves, not in the code under test.


@pytest.fixture(scope="session", autouse=True)
def _sigint_raises_keyboard_interrupt():
    """In this process, SIGINT raises KeyboardInterrupt, as in a terminal, even when the suite
    inherited "ignore": the API tests send it to themselves (os.kill, _thread.interrupt_main)."""
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    if previous is signal.SIG_IGN:
        signal.signal(signal.SIGINT, previous)


def _started_ignoring_sigint(args: list[str], options: dict) -> subprocess.Popen:
    """A child that ignores SIGINT from its first instruction, as under ``nohup ... &``: this
    process ignores it for the moment of the fork (no ``preexec_fn``: Python code between fork
    and exec can deadlock in a process with threads, and rayon's and Dask's run here; a shim
    that sets the ignore itself leaves its own start-up open to the signal)."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return subprocess.Popen(args, process_group=0, **options)
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.fixture
def sigint_child() -> Iterator[Callable[..., subprocess.Popen]]:
    """``start(args, **popen_kwargs)``: a child process for a test that sends it SIGINT.

    The child starts with SIGINT's default disposition whatever this suite inherited, in a
    process group of its own; the group is killed when the test ends, so a test that fails
    (the signal missed, a timeout) leaves nothing computing behind it. Defaults: text pipes on
    stdout and stderr, the environment without ``MRSFD_TRACEBACK``; ``ignore_sigint=True``
    starts it with SIGINT ignored instead, as ``nohup ... &`` would.
    """
    children: list[subprocess.Popen] = []

    def start(args: list[str], ignore_sigint: bool = False, **popen_kwargs) -> subprocess.Popen:
        env = dict(os.environ)
        env.pop("MRSFD_TRACEBACK", None)
        options = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True, "env": env}
        options.update(popen_kwargs)
        # A caught signal is reset to its default by exec, and the session fixture above makes
        # SIGINT caught here whatever the suite inherited: the child starts with the default.
        assert signal.getsignal(signal.SIGINT) not in (signal.SIG_IGN, None)
        if ignore_sigint:  # inherited through fork and exec from the moment it starts
            child = _started_ignoring_sigint(args, options)
        else:
            child = subprocess.Popen(args, process_group=0, **options)
        children.append(child)
        return child

    yield start
    for child in children:
        try:  # the group: whatever the child started too, even if the child itself has ended
            os.killpg(child.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        child.wait(timeout=30)
        for stream in (child.stdin, child.stdout, child.stderr):
            if stream is not None:
                stream.close()
