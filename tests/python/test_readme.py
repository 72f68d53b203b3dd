"""The README's commands and Python snippet run as written (the docs cannot rot).

Every fenced block of README.md is either a command block (``sh``: one command a line;
``console``: the lines after ``$ ``, run in order, each seeing the files of the ones before) or
the Python snippet; a block of any other kind, or a command this file does not know how to run,
fails ``test_every_readme_block_is_run``. Each command runs in a temporary folder holding a copy
of ``examples/`` (the README's commands are typed at the repository's root). A shell redirection
``> FILE`` writes the command's output to FILE, and a comment's ``then: mrsfd ...`` runs after
its line. Commands too slow for the suite as written run with a smaller budget (``SMALLER``:
the same command, fewer evaluations); the first block's install and test commands are the
suite's own (``pip install .`` is not rerun, nor ``make test`` from inside it).
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"

#: A fenced block: its language and its text.
_FENCE = re.compile(r"^```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^```", re.S | re.M)
COMMAND_BLOCKS = ("sh", "console")
#: test_readme_python_snippet_runs runs it.
PYTHON_BLOCKS = ("python",)

#: The first block's two commands: the install (its ``mrsfd`` half is run here) and the suite.
INSTALL = "pip install . && "
SUITE = "make test"

#: Commands too slow for the suite as written: (what the README says, what the test runs, why).
SMALLER = [
    (
        "--max-evaluations 400",
        "--max-evaluations 40",
        "CMA-ES's 400 evaluations took 21 s of CPU (about 11 s on two cores); 40 are the same "
        "search, shorter",
    ),
]
#: Appended to a command that starts so (its default budget is too long for the suite).
APPENDED = {
    "mrsfd rotor optimize ": (
        "--max-evaluations 12",
        "the evolution search converges in 46 run-ups of the example rotor (about 8 s of CPU); "
        "12 are the same search, stopped by its budget",
    ),
}
#: Commands run by another test, which says so (the file and the test function).
ELSEWHERE = {
    "python examples/overhung_rotor.py": (
        "tests/python/test_rotor_cli.py",
        "test_the_overhung_example_runs_and_its_drop_beats_the_constants",
        'overhung_rotor.main(["--quick"',  # the same script, with its short search
    ),
}


def _fenced() -> list[tuple[str, str]]:
    text = README.read_text(encoding="utf-8")
    return [(m["lang"], m["body"]) for m in _FENCE.finditer(text)]


def _blocks(lang: str) -> list[str]:
    return [body for kind, body in _fenced() if kind == lang]


@dataclass(frozen=True)
class Command:
    """One command line of a block: what the README shows, and what the test runs."""

    shown: str
    argv: tuple[str, ...]
    #: ``> FILE``: the file its output goes to.
    stdout_to: str | None = None


def _strip_comment(line: str) -> tuple[str, str]:
    code, _, comment = line.partition("#")
    return code.strip(), comment.strip()


def _chain(lang: str, body: str) -> list[list[str]]:
    """The block's command lines in groups that run in one folder, in order: a console block
    is one group (a later command reads what an earlier one wrote), a sh block one per line
    (with the command after a comment's ``then:``)."""
    groups: list[list[str]] = []
    console: list[str] = []
    for raw in body.splitlines():
        if lang == "console":
            if raw.startswith("$ "):
                code, _ = _strip_comment(raw[2:])
                console.append(code)
            continue  # the printed output of the command before
        code, comment = _strip_comment(raw)
        if not code:
            continue
        group = [code]
        then = re.search(r"\bthen:\s*(mrsfd .*)$", comment)
        if then:
            group.append(then.group(1).strip())
        groups.append(group)
    if console:
        groups.append(console)
    return groups


def _chains() -> list[tuple[str, list[str]]]:
    """Every group of commands of every command block, with an id for the test."""
    found = []
    for index, (lang, body) in enumerate(_fenced()):
        if lang not in COMMAND_BLOCKS:
            continue
        for group in _chain(lang, body):
            named = next((line for line in group if "mrsfd " in line), group[0])
            found.append((f"block{index}:{named.removeprefix(INSTALL)[:60]}", group))
    return found


def _runnable(line: str) -> Command | None:
    """The command the test runs for a README line, or None if another test runs it or it is
    the suite's own install or test command; a line it does not know raises."""
    line = line.removeprefix(INSTALL).strip()
    if line == SUITE or line in ELSEWHERE:
        return None
    if not line.startswith("mrsfd "):
        raise AssertionError(f"the README shows a command the tests do not run: {line!r}")
    code, _, target = line.partition(">")
    run = code.strip()
    for shown, smaller, _why in SMALLER:
        run = run.replace(shown, smaller)
    for start, (extra, _why) in APPENDED.items():
        if run.startswith(start):
            run = f"{run} {extra}"
    return Command(line, tuple(shlex.split(run)), target.strip() or None)


def test_readme_starts_with_the_two_commands():
    first = _blocks("sh")[0].splitlines()
    assert first[0].startswith("pip install . && mrsfd reproduce --quick")
    assert first[1].startswith("make test")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "make test" in ci


def test_every_readme_block_is_run():
    """A new block or command that nothing here runs fails this test, by name; and each
    shortened command and each command run elsewhere is still in the README."""
    kinds = [lang for lang, _ in _fenced()]
    unknown = [k or "(no language)" for k in kinds if k not in COMMAND_BLOCKS + PYTHON_BLOCKS]
    assert not unknown, f"README blocks of a kind test_readme.py does not run: {unknown}"
    assert kinds.count("python") == 1  # test_readme_python_snippet_runs runs the one snippet
    lines = [line for _, group in _chains() for line in group]
    assert len(lines) > 15
    for line in lines:
        _runnable(line)  # raises on a line it does not know
    text = README.read_text(encoding="utf-8")
    for shown, _, _ in SMALLER:
        assert shown in text, f"SMALLER entry {shown!r} no longer matches a README command"
    for start in APPENDED:
        assert any(line.startswith(start) for line in lines), start
    for line, (path, test, call) in ELSEWHERE.items():
        assert line in lines, f"ELSEWHERE entry {line!r} is no longer in the README"
        source = (ROOT / path).read_text(encoding="utf-8")
        assert f"def {test}(" in source and call in source, (path, test)


def _mrsfd(argv: tuple[str, ...], cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "MRSFD_TRACEBACK"}
    return subprocess.run(
        [sys.executable, "-m", "mrsfd", *argv[1:]],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


#: The groups with a command to run here (make test alone is the suite itself).
def _runs_here(group: list[str]) -> bool:
    try:
        return any(_runnable(line) for line in group)
    except AssertionError:  # an unknown command: its test fails, and names it
        return True


_RUN = [(i, g) for i, g in _chains() if _runs_here(g)]


@pytest.mark.parametrize("group", [g for _, g in _RUN], ids=[i for i, _ in _RUN])
def test_readme_commands_run(group, tmp_path):
    """Each command exits 0 and prints something (or writes its redirected file); a few of
    them keep the promise of their comment."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    printed: dict[str, str] = {}
    for line in group:
        command = _runnable(line)
        if command is None:
            continue
        done = _mrsfd(command.argv, tmp_path)
        assert done.returncode == 0, f"{line}\n{done.stderr}"
        assert "Traceback" not in done.stderr and "warning" not in done.stderr, done.stderr
        if command.stdout_to:
            (tmp_path / command.stdout_to).write_text(done.stdout, encoding="utf-8")
        assert done.stdout.strip(), line
        printed[line] = done.stdout
    _check_promises(printed, tmp_path)


def _check_promises(printed: dict[str, str], folder: Path) -> None:
    """What the comments of the README say the commands give."""
    for line, stdout in printed.items():
        if line.startswith(INSTALL):  # "mrsfd-report/, R printed"
            report = folder / "mrsfd-report"
            assert (report / "report.md").is_file() and (report / "results.json").is_file()
            assert (report / "figures/radial.png").is_file()
            assert (report / "figures/radial.pdf").is_file()  # the default formats: PNG, PDF
            assert re.match(
                r"R \(psi = 240 deg\): constant 1 A \d+\.\d{3} ", stdout.splitlines()[1]
            )
        if "--save best.toml" in line:  # then simulate --config best.toml: the design's R
            designed = json.loads(stdout)
            simulated = next(out for cmd, out in printed.items() if "--config best.toml" in cmd)
            assert simulated.startswith(f"R = {designed['R_um']:.3f} ")
        if line.startswith("mrsfd rotor show examples/rotor.toml"):
            assert "critical speeds, dampers free: 254.4, 328.8" in stdout
        if line.startswith("mrsfd rotor optimize examples/rotor.toml"):
            best = json.loads(stdout)
            assert best["evaluations"] <= 12 and best["R_um"] > 0.0
        if " > " in line:
            target = line.split(" > ", 1)[1].split()[0]
            assert (folder / target).read_text(encoding="utf-8").strip()


def test_readme_python_snippet_runs(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    (snippet,) = _blocks("python")
    namespace: dict = {}
    exec(compile(snippet, str(README), "exec"), namespace)
    assert 300e-6 < namespace["result"].max_radial_displacement < 500e-6
