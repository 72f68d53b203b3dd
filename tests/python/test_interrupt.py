"""Ctrl-C everywhere (issue 8): every long command and call stops within a fraction of a second
of SIGINT, with exit code 130 and one line (CLI) or ``mrsfd.Interrupted`` carrying what was
finished (API); no traceback, no panic. And no Rust panic ever crosses the binding.

The CLI tests run real subprocesses and send a real SIGINT once the work is surely inside the
core; each command is given work that lasts several seconds, so the signal lands mid-run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import mrsfd
import numpy as np
import pytest
from mrsfd import _core
from mrsfd.cli import main

#: Time from SIGINT to exit that the issue allows (measured: ~0.03-0.1 s on 2 cores); the
#: bound is looser than the aim so that a loaded CI host does not fail the suite.
EXIT_BOUND_S = 1.0
#: When SIGINT is sent: start-up (imports, settled orbit) is over by then.
SIGNAL_AFTER_S = 2.0


def _interrupt(
    start, args: list[str], after_s: float = SIGNAL_AFTER_S
) -> tuple[int, float, str, str]:
    """Run ``args`` with ``start`` (the ``sigint_child`` fixture), SIGINT it after ``after_s``;
    (exit code, seconds to exit, stdout, stderr)."""
    return _signal_after(start(args), after_s)


def _signal_after(process, after_s: float) -> tuple[int, float, str, str]:
    """SIGINT the running ``process`` after ``after_s``; (exit code, seconds to exit, stdout,
    stderr)."""
    time.sleep(after_s)
    assert process.poll() is None, "the command ended before the signal: give it more work"
    sent = time.perf_counter()
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=30)
    return process.returncode, time.perf_counter() - sent, out, err


def _mrsfd() -> list[str]:
    return [sys.executable, "-c", "import sys; from mrsfd.cli import main; sys.exit(main())"]


def _assert_one_line(err: str) -> None:
    assert "Traceback" not in err and "panicked" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("mrsfd: interrupted"), err


LONG_COMMANDS = {
    "simulate": ["simulate", "--t-end", "2000", "--json"],
    # Nelder-Mead to a tolerance it cannot reach: it runs until the budget (minutes).
    "optimize": ["optimize", "--psi", "240", "--method", "nelder-mead", "--tol", "1e-12"],
    "phase sweep": ["optimize", "--psi", "0,60,120,180,240,300", "--tol", "1e-7", "--json"],
    "phase-independent": ["phase-independent", "--json"],
    "direct": ["optimize", "--method", "direct", "--maxfun", "100000"],
}


@pytest.mark.parametrize("name", sorted(LONG_COMMANDS))
def test_sigint_stops_a_long_command_at_once(name, sigint_child):
    code, elapsed, out, err = _interrupt(sigint_child, _mrsfd() + LONG_COMMANDS[name])
    print(f"{name}: SIGINT to exit {elapsed:.3f} s")
    assert code == 130, (code, err)
    assert elapsed < EXIT_BOUND_S, f"{name} took {elapsed:.2f} s to stop"
    _assert_one_line(err)


def test_an_inherited_ignore_of_sigint_is_respected(sigint_child):
    """``nohup mrsfd ... &``: a SIGINT its parent ignores, the command ignores too, during its
    start-up (where it would otherwise be noted and reported) and its run."""
    process = sigint_child(_mrsfd() + LONG_COMMANDS["simulate"], ignore_sigint=True)
    for after_s in (0.05, 0.1, 0.3, SIGNAL_AFTER_S):
        time.sleep(after_s)
        process.send_signal(signal.SIGINT)
    time.sleep(1.0)
    assert process.poll() is None, process.communicate()
    # The fixture kills it.


def test_an_interrupted_phase_sweep_prints_the_phases_it_finished(capsys, monkeypatch):
    """The CLI's side of it, deterministic: the sweep is interrupted after one phase."""
    import mrsfd.phase

    real = mrsfd.phase.optimize_phases

    def one_then_ctrl_c(phases, on_done=None, **kwargs):
        return real(
            phases, max_workers=1, on_done=lambda _: os.kill(os.getpid(), signal.SIGINT), **kwargs
        )

    monkeypatch.setattr(mrsfd.phase, "optimize_phases", one_then_ctrl_c)
    code = main(["optimize", "--psi", "240,0,60", "--json"])
    out, err = capsys.readouterr()
    assert code == 130
    _assert_one_line(err)
    assert "1 of 3 phases finished" in err
    data = json.loads(out)
    assert data["interrupted"] is True
    assert [r["psi_deg"] for r in data["results"]] == [240.0]
    assert np.isfinite(data["results"][0]["R_um"])


#: A child that says when the interpreter's own start-up is over (and the package's empty
#: __init__ is loaded), then runs the command; with MRSFD_SIGINT_MARKER set, ``main`` says
#: when its handler is in place (the marker line, on stderr).
START_UP_SCRIPT = (
    "import os, sys, mrsfd; os.write(2, b'ready\\n'); from mrsfd.cli import main; sys.exit(main())"
)
MARKER = "mrsfd: SIGINT handled\n"


def _start_up(start):
    env = {k: v for k, v in os.environ.items() if k != "MRSFD_TRACEBACK"}
    process = start(
        [sys.executable, "-c", START_UP_SCRIPT, *LONG_COMMANDS["optimize"]],
        env={**env, "MRSFD_SIGINT_MARKER": "1"},
    )
    assert process.stderr.readline() == "ready\n"
    return process


def test_sigint_during_start_up_never_prints_a_traceback(sigint_child):
    """Once ``main`` has its handler (the marker), Ctrl-C is handled: during the imports
    (NumPy, pandas, the core load inside ``main``), and after. Deterministic: each signal is
    sent a fixed delay after the marker, not after a guess of how long the imports take."""
    for after_s in (0.0, 0.01, 0.03, 0.05, 0.1, 0.2, 0.4, 0.6):
        process = _start_up(sigint_child)
        assert process.stderr.readline() == MARKER
        time.sleep(after_s)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
        assert process.returncode == 130, (after_s, process.returncode, err)
        _assert_one_line(err)
        assert out == ""


def test_sigint_before_the_handler_still_stops_the_command_at_once(sigint_child):
    """Before the marker (the interpreter, ``import mrsfd.cli``, the step into ``main``) what
    can be promised is Python's own Ctrl-C: the process ends at once, by SIGINT (-2, which a
    shell shows as 130) or with 130 and the one line if ``mrsfd.cli``'s deferral took it, never
    running the command. Only there can Python's KeyboardInterrupt traceback appear."""
    for after_s in (0.0, 0.005, 0.02):
        process = _start_up(sigint_child)
        time.sleep(after_s)
        sent = time.perf_counter()
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
        assert time.perf_counter() - sent < EXIT_BOUND_S + 1.0  # the imports may still finish
        assert process.returncode in (130, -signal.SIGINT), (after_s, process.returncode, err)
        assert out == ""
        if process.returncode == 130:
            _assert_one_line(err.replace(MARKER, ""))
        else:
            assert err.rstrip().endswith("KeyboardInterrupt"), err


BATCH_SCRIPT = textwrap.dedent(
    """
    import json, os, sys
    import numpy as np
    import mrsfd
    from mrsfd import evaluate_batch
    os.write(2, b"calling\\n")
    try:
        evaluate_batch(start_s=np.linspace(10.3, 10.9, 4000), duration_s=np.full(4000, 0.5))
    except mrsfd.Interrupted as exc:
        table = exc.partial
        print(json.dumps({
            "ok": int((table["status"] == 0).sum()),
            "cancelled": int((table["status"] == 4).sum()),
            "finite": bool(np.isfinite(table.loc[table["status"] == 0, "R_um"]).all()),
        }))
        sys.exit(130)
    """
)


def test_sigint_stops_a_batch_and_keeps_the_finished_points(sigint_child):
    """The signal 1 s after the script says it calls the core (3 s after the start could
    land in its imports on a loaded host: a KeyboardInterrupt traceback, exit -2)."""
    process = sigint_child([sys.executable, "-c", BATCH_SCRIPT])
    assert process.stderr.readline() == "calling\n"
    time.sleep(1.0)
    assert process.poll() is None
    sent = time.perf_counter()
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=30)
    code, elapsed = process.returncode, time.perf_counter() - sent
    print(f"evaluate_batch: SIGINT to exit {elapsed:.3f} s")
    assert code == 130, err
    assert elapsed < EXIT_BOUND_S
    counts = json.loads(out)
    assert counts["ok"] > 0 and counts["cancelled"] > 0 and counts["finite"], counts
    assert counts["ok"] + counts["cancelled"] == 4000


#: A user's script: says when it calls the core, then is interrupted there, and catches the
#: Ctrl-C as Python code does (``except KeyboardInterrupt``) unless told not to.
USER_SCRIPT = textwrap.dedent(
    """
    import json, os, sys
    import numpy as np
    from mrsfd import evaluate_batch
    t, dt = np.linspace(10.3, 10.9, 4000), np.full(4000, 0.5)
    os.write(2, b"calling\\n")
    if sys.argv[1] == "uncaught":
        evaluate_batch(start_s=t, duration_s=dt)
    try:
        evaluate_batch(start_s=t, duration_s=dt)
    except KeyboardInterrupt as exc:
        ok = exc.partial["status"] == 0
        print(json.dumps({"kind": type(exc).__name__, "ok": int(ok.sum()), "rows": len(ok)}))
    """
)


def _interrupt_user_script(start, how: str) -> tuple[int, str, str]:
    process = start([sys.executable, "-c", USER_SCRIPT, how])
    assert process.stderr.readline() == "calling\n"
    time.sleep(1.0)  # inside the core: the batch lasts about 10 s
    assert process.poll() is None
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=30)
    return process.returncode, out, err


def test_a_script_that_does_not_catch_interrupted_exits_130(sigint_child):
    """Python's convention for an interrupted program: the traceback, then status 130 (Python
    itself would give an uncaught subclass of KeyboardInterrupt status 1)."""
    code, out, err = _interrupt_user_script(sigint_child, "uncaught")
    assert code == 130, err
    assert out == ""
    assert err.rstrip().splitlines()[-1].startswith("mrsfd._core.Interrupted: interrupted"), err


def test_a_script_catches_interrupted_as_keyboard_interrupt_with_the_finished_points(
    sigint_child,
):
    code, out, err = _interrupt_user_script(sigint_child, "caught")
    assert code == 0, err
    result = json.loads(out)
    assert result["kind"] == "Interrupted" and result["rows"] == 4000
    assert 0 < result["ok"] < 4000


def test_under_pythoninspect_the_hook_leaves_the_exit_to_python(sigint_child):
    """Under PYTHONINSPECT Python ignores a SystemExit from the hook ("Error in
    sys.excepthook"), so the hook leaves it be: the traceback alone, Python's own status."""
    code = "import mrsfd; raise mrsfd.Interrupted('stopped')"
    env = {**os.environ, "PYTHONINSPECT": "1"}
    process = sigint_child([sys.executable, "-c", code], stdin=subprocess.PIPE, env=env)
    out, err = process.communicate("", timeout=60)
    assert "Interrupted: stopped" in err and "Error in sys.excepthook" not in err, err


def test_the_interactive_interpreter_goes_on_after_an_uncaught_interrupted(sigint_child):
    code = "import mrsfd; raise mrsfd.Interrupted('stopped')"
    process = sigint_child([sys.executable, "-i", "-c", code], stdin=subprocess.PIPE)
    out, err = process.communicate("print('still here')\n", timeout=60)
    assert "still here" in out and "Interrupted: stopped" in err
    assert process.returncode == 0


# The API in this process: a timer raises SIGINT in the main thread, as Ctrl-C would.


def _sigint_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def _timed_interrupt(call, after_s: float = 0.5):
    timer = _sigint_after(after_s)
    started = time.perf_counter()
    try:
        with pytest.raises(mrsfd.Interrupted) as info:
            call()
    finally:
        timer.cancel()
    return info.value, time.perf_counter() - started - after_s


def test_simulate_raises_interrupted_on_ctrl_c():
    error, late = _timed_interrupt(lambda: mrsfd.simulate(t_end_s=3000.0, record=False))
    assert isinstance(error, KeyboardInterrupt) and not isinstance(error, Exception)
    assert "interrupted at t =" in str(error)
    assert late < EXIT_BOUND_S


def test_optimize_raises_interrupted_with_the_search_so_far():
    error, late = _timed_interrupt(
        lambda: mrsfd.optimize(method="nelder-mead", accuracy=1e-12), after_s=1.0
    )
    assert late < EXIT_BOUND_S
    partial = error.partial
    assert isinstance(partial, mrsfd.OptimizationResult)
    assert partial.termination == "cancelled"
    assert partial.evaluations > 0 and np.isfinite(partial.R_um)
    # Only finished runs are in the history: none is a "failed: interrupted" point.
    assert not partial.history["status"].str.contains("interrupted").any()


def test_optimize_phases_raises_interrupted_with_the_finished_phases():
    error, late = _timed_interrupt(
        lambda: mrsfd.optimize_phases([0.0, 60.0, 120.0, 180.0], accuracy=1e-9), after_s=1.0
    )
    assert late < EXIT_BOUND_S
    assert isinstance(error.partial, mrsfd.PhaseSweep)
    assert len(error.partial.results) < 4


def test_the_phases_finished_before_ctrl_c_are_kept():
    """Deterministic: the signal is sent when the first phase has finished."""
    with pytest.raises(mrsfd.Interrupted) as info:
        mrsfd.optimize_phases(
            [240.0, 0.0, 60.0, 120.0],
            max_workers=1,
            on_done=lambda _: os.kill(os.getpid(), signal.SIGINT),
        )
    done = info.value.partial.results
    assert [r.psi_deg for r in done] == [240.0]
    assert done[0].R_um == pytest.approx(395.109, abs=0.01)  # the full search (docs: validation)


def test_a_cancel_token_stops_a_batch_from_another_thread():
    token = _core.CancelToken()
    threading.Timer(0.5, token.cancel).start()
    started = time.perf_counter()
    with pytest.raises(mrsfd.Interrupted) as info:
        mrsfd.evaluate_batch(
            start_s=np.linspace(10.3, 10.9, 2000), duration_s=np.full(2000, 0.5), cancel=token
        )
    assert time.perf_counter() - started < 0.5 + EXIT_BOUND_S
    table = info.value.partial
    assert set(table["status"]) <= {0, 4} and (table["status"] == 4).any()
    assert (table.loc[table["status"] == 4, "message"].str.startswith("interrupted")).all()
    assert token.cancelled


# No panic crosses the binding.


@pytest.mark.parametrize("place", ["here", "worker", "rayon"])
def test_a_panic_is_an_internal_error_not_a_panic_exception(place, capfd):
    with pytest.raises(mrsfd.InternalError, match="a bug") as info:
        _core._panic_for_test(place)
    assert "test panic" in str(info.value)
    assert isinstance(info.value, mrsfd.MrsfdError)
    assert "panicked" not in capfd.readouterr().err  # recorded for the message, not printed


# The general rotor (mrsfd.general): every verb and every `mrsfd rotor` command, on a small
# model (six elements, four modes kept) so that each test takes a few seconds.


@pytest.fixture(scope="module")
def small_rotor():
    import mrsfd.shaft as sh
    from mrsfd.general import DamperStation, RotorModel

    shaft = sh.FreeShaftRotor(
        elements=[sh.ShaftElement(0.15, 0.06) for _ in range(6)],
        discs=[sh.Disc(2, 100.0, 1.0, 0.6), sh.Disc(4, 100.0, 1.0, 0.6)],
        unbalances=[sh.Unbalance(2, 5e-3), sh.Unbalance(4, 5e-3, 30.0)],
    )
    return RotorModel(shaft, [DamperStation(0), DamperStation(6)], modes=4)


def _short_ramp():
    from mrsfd.schedules import CosineRamp

    return CosineRamp(150.0, 250.0, 0.2, 1.0)


def _short_options():
    from mrsfd.general import RotorRunOptions

    return RotorRunOptions(t_end_s=1.4)


def test_simulate_rotor_raises_interrupted(small_rotor):
    from mrsfd.general import RotorRunOptions, simulate_rotor
    from mrsfd.schedules import CosineRamp

    long_ramp = CosineRamp(150.0, 250.0, 0.2, 200.0)
    error, late = _timed_interrupt(
        lambda: simulate_rotor(
            small_rotor, speed=long_ramp, options=RotorRunOptions(t_end_s=200.0, record=False)
        ),
        after_s=1.5,
    )
    assert late < EXIT_BOUND_S
    assert "interrupted at t =" in str(error)


def test_optimize_rotor_raises_interrupted_with_the_search_so_far(small_rotor):
    from mrsfd.general import optimize_rotor

    error, late = _timed_interrupt(
        lambda: optimize_rotor(
            small_rotor, speed=_short_ramp(), accuracy=1e-9, options=_short_options()
        ),
        after_s=5.0,
    )
    assert late < EXIT_BOUND_S
    partial = error.partial
    assert isinstance(partial, mrsfd.OptimizationResult) and partial.termination == "cancelled"
    assert partial.evaluations > 0 and np.isfinite(partial.R_um)


def test_sweep_rotor_raises_interrupted_with_the_finished_rows(small_rotor):
    from mrsfd.general import sweep_rotor

    error, late = _timed_interrupt(
        lambda: sweep_rotor(
            small_rotor,
            {"T": "0.3:1.0:20", "dT": "0.2:0.8:10"},
            speed=_short_ramp(),
            options=_short_options(),
            chunk_size=4,
        ),
        after_s=4.0,
    )
    assert late < EXIT_BOUND_S
    rows = error.partial
    assert 0 < len(rows) < 200 and (rows["status"] == 0).all()
    assert rows["point"].tolist() == list(range(len(rows)))


def test_design_rotor_raises_interrupted_with_the_search_so_far(small_rotor):
    from mrsfd.general import design_rotor

    error, late = _timed_interrupt(
        lambda: design_rotor(
            small_rotor,
            "pwl",
            speed=_short_ramp(),
            method="nelder-mead",
            max_evaluations=5000,
            options=_short_options(),
        ),
        after_s=5.0,
    )
    assert late < EXIT_BOUND_S
    assert error.partial.termination == "cancelled"
    assert 0 < error.partial.evaluations < 5000 and np.isfinite(error.partial.value)


def test_a_search_interrupted_before_its_first_candidate_is_still_interrupted():
    """Ctrl-C during the first batch of a design search: no candidate yet (the empty
    history's column of objects made the partial result a TypeError)."""
    from mrsfd.design.optimizers import minimize

    def ctrl_c(xs):
        raise KeyboardInterrupt

    with pytest.raises(mrsfd.Interrupted) as info:
        minimize("cma", ctrl_c, [0.5, 0.5], [0.0, 0.0], [1.0, 1.0])
    assert info.value.partial.evaluations == 0
    assert info.value.partial.termination == "cancelled"


def test_steady_response_rotor_raises_interrupted_with_the_finished_speeds(small_rotor):
    from mrsfd.general import steady_response_rotor

    error, late = _timed_interrupt(
        lambda: steady_response_rotor(small_rotor, np.linspace(150.0, 250.0, 400)), after_s=5.0
    )
    assert late < EXIT_BOUND_S
    table = error.partial
    assert 0 < len(table) < 400 and (table["status"] == "ok").all()
    assert np.isfinite(table["R_um"]).all()


@pytest.fixture(scope="module")
def rotor_files(small_rotor, tmp_path_factory):
    """The small rotor, and a 20-element one whose ``rotor show`` lasts tens of seconds."""
    import mrsfd.shaft as sh
    from mrsfd.general import DamperStation, RotorModel

    folder = tmp_path_factory.mktemp("rotors")
    small_rotor.save(folder / "small.toml")
    shaft = sh.FreeShaftRotor(
        elements=[sh.ShaftElement(0.045, 0.06) for _ in range(20)],
        discs=[sh.Disc(6, 100.0, 1.0, 0.6), sh.Disc(13, 100.0, 1.0, 0.6)],
        unbalances=[sh.Unbalance(6, 5e-3), sh.Unbalance(13, 5e-3, 30.0)],
    )
    RotorModel(shaft, [DamperStation(0), DamperStation(20)], modes=4).save(folder / "long.toml")
    return folder


ROTOR_COMMANDS = {
    "rotor simulate": ["simulate", "small.toml", "--speed", "150,250,0.2,200", "--t-end", "200"],
    "rotor optimize": ["optimize", "small.toml", "--speed", "150,250,0.2,1", "--t-end", "1.4"],
    "rotor sweep": [
        *("sweep", "small.toml", "--speed", "150,250,0.2,1", "--t-end", "1.4"),
        *("--param", "T=0.3:1.0:20", "--param", "dT=0.2:0.8:10"),
    ],
    "rotor response": ["response", "small.toml", "--speeds", "150:250:400"],
    "rotor show": ["show", "long.toml"],
}
OTHER_COMMANDS = {
    "design": ["design", "--max-evaluations", "100000", "--json"],
    "frequency-response": ["frequency-response", "--speeds", "150:250:100000", "--currents", "0"],
}


def _after_the_marker(start, argv: list[str], after_s: float, cwd=None):
    """Start ``mrsfd argv``, SIGINT it ``after_s`` after its handler is in place; (exit code,
    seconds from the signal to the exit, stdout, stderr)."""
    env = {k: v for k, v in os.environ.items() if k != "MRSFD_TRACEBACK"}
    process = start(_mrsfd() + argv, env={**env, "MRSFD_SIGINT_MARKER": "1"}, cwd=cwd)
    assert process.stderr.readline() == MARKER
    return _signal_after(process, after_s)


@pytest.mark.parametrize("name", sorted(ROTOR_COMMANDS))
def test_sigint_stops_a_rotor_command_at_once(name, sigint_child, rotor_files):
    code, elapsed, out, err = _after_the_marker(
        sigint_child, ["rotor", *ROTOR_COMMANDS[name]], 3.0, cwd=rotor_files
    )
    print(f"{name}: SIGINT to exit {elapsed:.3f} s")
    assert code == 130, (code, err)
    assert elapsed < EXIT_BOUND_S, f"{name} took {elapsed:.2f} s to stop"
    _assert_one_line(err)


@pytest.mark.parametrize("name", sorted(OTHER_COMMANDS))
def test_sigint_stops_design_and_frequency_response_at_once(name, sigint_child):
    """The frequency response of 100 000 speeds took 5 s to stop (its envelope, built over
    every speed after the signal)."""
    code, elapsed, out, err = _after_the_marker(sigint_child, OTHER_COMMANDS[name], 3.0)
    print(f"{name}: SIGINT to exit {elapsed:.3f} s")
    assert code == 130, (code, err)
    assert elapsed < EXIT_BOUND_S, f"{name} took {elapsed:.2f} s to stop"
    _assert_one_line(err)


def test_sigint_stops_rotor_show_inside_one_long_eigenproblem(sigint_child, tmp_path):
    """On a 200-element shaft one dense eigenproblem of ``rotor show`` lasts a minute and
    cannot look at the cancel flag: the call returns without it (the worker ends on its own),
    so the one line comes at once; the exit follows the interpreter's shutdown."""
    import mrsfd.shaft as sh
    from mrsfd.general import DamperStation, RotorModel

    shaft = sh.FreeShaftRotor(
        elements=[sh.ShaftElement(0.0045, 0.06) for _ in range(200)],
        discs=[sh.Disc(66, 100.0, 1.0, 0.6), sh.Disc(133, 100.0, 1.0, 0.6)],
        unbalances=[sh.Unbalance(66, 5e-3)],
    )
    RotorModel(shaft, [DamperStation(0), DamperStation(200)], modes=4).save(tmp_path / "r.toml")
    env = {k: v for k, v in os.environ.items() if k != "MRSFD_TRACEBACK"}
    process = sigint_child(
        _mrsfd() + ["rotor", "show", str(tmp_path / "r.toml")],
        env={**env, "MRSFD_SIGINT_MARKER": "1"},
    )
    assert process.stderr.readline() == MARKER
    # Inside the first eigenproblems by then: the assembly and the natural frequencies before
    # them (one call each, a second or two here) do not look for a signal.
    time.sleep(8.0)
    assert process.poll() is None
    sent = time.perf_counter()
    process.send_signal(signal.SIGINT)
    line = process.stderr.readline()
    said = time.perf_counter() - sent
    out, rest = process.communicate(timeout=30)
    print(f"rotor show, 200 elements: the line {said:.3f} s after SIGINT")
    assert process.returncode == 130
    assert said < EXIT_BOUND_S
    _assert_one_line(line + rest)
