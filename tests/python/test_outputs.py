"""Output files of the command line (mrsfd.outputs, issue 18): every output path and format is
checked before any work, with one line naming the flag and the path; a write that still fails
afterwards (disk full, the folder removed) leaves the result printed and names the path."""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import mrsfd
import mrsfd.config
import mrsfd.design
import mrsfd.general
import mrsfd.response
import mrsfd.shaft as sh
import mrsfd.sweep
import pytest
from mrsfd import outputs
from mrsfd.cli import main
from mrsfd.general import DamperStation, RotorModel
from mrsfd.outputs import (
    CSV,
    TOML,
    OutputPathError,
    check_output,
    check_outputs,
    image_suffixes,
    write_atomically,
    write_outputs,
)


@pytest.fixture(scope="module")
def rotor_toml(tmp_path_factory) -> Path:
    """A small two-disc rotor on the article's dampers (as in test_rotor_cli.py)."""
    shaft = sh.FreeShaftRotor(
        elements=[sh.ShaftElement(0.15, 0.06) for _ in range(6)],
        discs=[sh.Disc(2, 100.0, 1.0, 0.6), sh.Disc(4, 100.0, 1.0, 0.6)],
        unbalances=[sh.Unbalance(2, 5e-3), sh.Unbalance(4, 5e-3, 30.0)],
    )
    path = tmp_path_factory.mktemp("rotor") / "small.toml"
    RotorModel(shaft, [DamperStation(0), DamperStation(6)], modes=4).save(path)
    return path


@pytest.fixture
def unwritable(tmp_path) -> Path:
    """A folder no file can be created in: read-only by its mode, or for root (whom modes do
    not stop) /sys, read-only to everyone."""
    if os.geteuid() == 0:
        return Path("/sys")
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    return folder


# The compute step of each command, replaced by one that fails the test if it is reached.
COMPUTE = {
    "simulate": (mrsfd.config.Config, "simulate"),
    "frequency-response": (mrsfd.response, "frequency_response"),
    "design": (mrsfd.design, "design"),
    "rotor simulate": (mrsfd.general, "simulate_rotor"),
    "rotor response": (mrsfd.general, "steady_response_rotor"),
    "rotor sweep": (mrsfd.general, "sweep_rotor"),
    "landscape": (mrsfd.sweep, "read_sweep"),
}


def _argv(command: str, flag: str, path: str, rotor_toml: Path) -> list[str]:
    if command == "design":
        return ["design", "--knots", "1", "--method", "nelder-mead", "--max-evaluations", "6",
                "--json", flag, path]  # fmt: skip
    if command == "rotor simulate":
        return ["rotor", "simulate", str(rotor_toml), flag, path]
    if command == "rotor response":
        return ["rotor", "response", str(rotor_toml), "--speeds", "180:240:2", flag, path]
    if command == "landscape":
        return ["landscape", "study.parquet", flag, path]
    if command == "rotor sweep":
        return ["rotor", "sweep", str(rotor_toml), "--param", "T=10.4,10.5", flag, path]
    return [command, flag, path]


OUTPUTS = [
    ("simulate", "--csv", ".csv"),
    ("simulate", "--plot", ".png"),
    ("frequency-response", "--csv", ".csv"),
    ("frequency-response", "--plot", ".png"),
    ("design", "--save", ".toml"),
    ("design", "--plot", ".png"),
    ("rotor simulate", "--plot", ".png"),
    ("rotor response", "--csv", ".csv"),
    ("rotor sweep", "--out", ".parquet"),
    ("landscape", "--plot", ".png"),
]


@pytest.mark.parametrize(("command", "flag", "suffix"), OUTPUTS)
@pytest.mark.parametrize("problem", ["no folder", "a file as folder", "a folder", "unwritable"])
def test_a_bad_output_path_is_named_before_any_work(
    command, flag, suffix, problem, tmp_path, unwritable, rotor_toml, monkeypatch, capsys
):
    owner, name = COMPUTE[command]

    def reached(*args, **kwargs):
        raise AssertionError(f"{command} computed before checking {flag}")

    monkeypatch.setattr(owner, name, reached)
    (tmp_path / "a-file").write_text("")
    path = {
        "no folder": tmp_path / "no_such_dir" / f"x{suffix}",
        "a file as folder": tmp_path / "a-file" / f"x{suffix}",
        "a folder": tmp_path,
        "unwritable": unwritable / f"x{suffix}",
    }[problem]
    reason = {
        "no folder": "does not exist",
        "a file as folder": "is not a folder",
        "a folder": "is a folder",
        "unwritable": "cannot create a file in",
    }[problem]
    assert main(_argv(command, flag, str(path), rotor_toml)) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith(f"mrsfd: error: {flag} {path}: ")
    assert reason in captured.err and captured.err.count("\n") == 1
    assert "internal error" not in captured.err
    assert not path.exists() or path.is_dir()


@pytest.mark.parametrize(("command", "flag", "suffix"), OUTPUTS)
def test_a_format_we_cannot_write_is_named_with_the_allowed_suffixes(
    command, flag, suffix, tmp_path, rotor_toml, monkeypatch, capsys
):
    owner, name = COMPUTE[command]
    monkeypatch.setattr(owner, name, lambda *a, **k: pytest.fail("computed"))
    wrong = {".csv": ".parquet", ".png": ".bmp", ".toml": ".json", ".parquet": ".json"}[suffix]
    path = tmp_path / f"x{wrong}"
    assert main(_argv(command, flag, str(path), rotor_toml)) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"mrsfd: error: {flag} {path}: cannot write a file of this format")
    assert f"({wrong}; allowed: " in err and suffix in err.split("allowed: ")[1]
    assert not path.exists()


def test_the_issues_design_with_an_unwritable_save_is_refused_at_once(tmp_path, capsys):
    """The case of issue 18: this used to run the whole search, then exit without the result."""
    target = tmp_path / "unwritable_dir" / "best.toml"
    argv = ["design", "--knots", "1", "--method", "nelder-mead", "--max-evaluations", "6",
            "--json", "--save", str(target)]  # fmt: skip
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert captured.err == (
        f"mrsfd: error: --save {target}: the folder {target.parent} does not exist\n"
    )


# ---- writes that fail after the work ------------------------------------------------------------


def test_disk_full_after_the_run_keeps_the_printed_result_and_names_the_path(capsys):
    # /dev/full accepts the open and refuses every write with ENOSPC, as a full disk does.
    assert main(["simulate", "--t-end", "10.3", "--json", "--csv", "/dev/full"]) == 1
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["t_end_s"] == 10.3
    assert captured.err == (
        "mrsfd: error: cannot write --csv /dev/full: No space left on device "
        "(the result is printed above)\n"
    )


def test_the_rotor_response_csv_into_a_full_disk_keeps_the_table(rotor_toml, capsys):
    argv = ["rotor", "response", str(rotor_toml), "--speeds", "180:240:2", "--json"]
    assert main([*argv, "--csv", "/dev/full"]) == 1
    captured = capsys.readouterr()
    assert len(json.loads(captured.out)["rows"]) == 2
    assert "cannot write --csv /dev/full: No space left on device" in captured.err
    assert "internal error" not in captured.err


def test_a_folder_removed_during_the_design_loses_only_that_file(tmp_path, monkeypatch, capsys):
    """--save's folder disappears while the search runs: the result is printed, --save named,
    and --plot (another folder) is still written."""
    gone, kept = tmp_path / "gone", tmp_path / "kept"
    gone.mkdir()
    kept.mkdir()
    real = mrsfd.design.design

    def then_remove(**kwargs):
        result = real(**kwargs)
        gone.rmdir()
        return result

    monkeypatch.setattr(mrsfd.design, "design", then_remove)
    save, plot = gone / "best.toml", kept / "best.svg"
    argv = ["design", "--family", "linear", "--method", "nelder-mead", "--max-evaluations", "2",
            "--json", "--save", str(save), "--plot", str(plot)]  # fmt: skip
    assert main(argv) == 1
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["family"] == "linear" and data["evaluations"] == 2
    assert captured.err.startswith(f"mrsfd: error: cannot write --save {save}: ")
    assert captured.err.count("\n") == 1
    assert plot.read_text().lstrip().startswith("<?xml")
    assert sorted(p.name for p in kept.iterdir()) == ["best.svg"]  # no temporary left


# ---- formats and the writer --------------------------------------------------------------------


def test_plots_are_written_in_the_format_of_their_suffix(tmp_path, capsys):
    pdf, bare, csv = tmp_path / "run.pdf", tmp_path / "run", tmp_path / "run.csv.gz"
    assert main(["simulate", "--t-end", "10.3", "--plot", str(pdf), "--csv", str(csv)]) == 0
    assert pdf.read_bytes().startswith(b"%PDF")
    import gzip

    assert gzip.decompress(csv.read_bytes()).startswith(b"t_s,")
    assert main(["frequency-response", "--currents", "0", "--speeds", "180:240:2",
                 "--plot", str(bare)]) == 0  # fmt: skip
    assert bare.read_bytes().startswith(b"\x89PNG")
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.csv.gz", "run.pdf"]


def test_check_output_accepts_what_it_can_write_and_leaves_nothing(tmp_path):
    assert check_output("--csv", tmp_path / "a.CSV", CSV) == tmp_path / "a.CSV"
    assert check_output("--plot", tmp_path / "figure", image_suffixes) == tmp_path / "figure"
    assert check_output("--csv", "/dev/stdout", CSV) == Path("/dev/stdout")  # a device: as is
    assert list(tmp_path.iterdir()) == []  # the probe file is gone
    with pytest.raises(OutputPathError, match=r"^--save: the path is empty$"):
        check_output("--save", "", TOML)
    with pytest.raises(OutputPathError, match=r"--csv and --out name the same file"):
        check_outputs(("--csv", tmp_path / "a.csv", CSV), ("--out", tmp_path / "a.csv", CSV))
    assert issubclass(OutputPathError, mrsfd.MrsfdError)


def test_write_atomically_keeps_the_old_file_on_failure_and_its_mode_on_success(tmp_path):
    target = tmp_path / "best.toml"
    target.write_text("old")
    target.chmod(0o640)

    def half_then_fail(name: str) -> None:
        Path(name).write_text("half")
        raise OSError(28, "No space left on device")

    failed = write_outputs([("--save", str(target), half_then_fail)])
    assert failed == [f"cannot write --save {target}: No space left on device"]
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["best.toml"]  # no temporary left
    write_atomically(target, lambda name: Path(name).write_text("new"))
    assert target.read_text() == "new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    # A link planted where the file goes is replaced, not written through.
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    link = tmp_path / "linked.toml"
    link.symlink_to(outside)
    write_atomically(link, lambda name: Path(name).write_text("mine"))
    assert outside.read_text() == "keep" and not link.is_symlink()
    assert link.read_text() == "mine"


def test_a_writer_that_fails_otherwise_than_by_oserror_keeps_the_result(monkeypatch, capsys):
    """A format's library missing at write time (pandas' ``zstandard``, matplotlib's TeX) is
    one more failed write, not a lost result: the summary is printed, the path named."""
    import pandas

    def missing(*args, **kwargs):
        raise ImportError("Missing optional dependency 'zstandard'.")

    monkeypatch.setattr(pandas.DataFrame, "to_csv", missing)
    assert main(["simulate", "--t-end", "10.3", "--json", "--csv", "/dev/null"]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out)["t_end_s"] == 10.3
    assert "cannot write --csv /dev/null: ImportError: Missing optional dependency" in captured.err


def test_the_suffixes_offered_are_ones_this_machine_writes():
    """``.csv.zst`` only with ``zstandard``, ``.pgf`` only with the TeX program matplotlib
    calls for it: a check that passes must not be followed by a write that cannot be done."""
    import importlib.util
    import shutil

    import matplotlib

    assert (".csv.zst" in outputs.CSV) == (importlib.util.find_spec("zstandard") is not None)
    has_tex = shutil.which(matplotlib.rcParams["pgf.texsystem"]) is not None
    assert (".pgf" in outputs.image_suffixes()) == has_tex


def test_the_umask_is_read_without_being_changed():
    mask = os.umask(0o027)
    try:
        assert outputs._umask() == 0o027
    finally:
        os.umask(mask)
