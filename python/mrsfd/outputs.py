"""Output files: checked before the work, written atomically after it, never at the cost of
the result.

A command that writes files (``--csv``, ``--plot``, ``--save``, ``--out``) checks each path
with ``check_output`` before it computes anything, so a typo in a folder name costs nothing::

    check_output("--csv", "no_such_dir/x.csv", CSV)
    # OutputPathError: --csv no_such_dir/x.csv: the folder no_such_dir does not exist

The check: the path is not a folder, its folder exists and a file can be created in it (tried,
not guessed from permission bits, which lie to root and on read-only mounts), an existing file
is writable, and the suffix names a format the writer produces (``CSV``, ``TOML``, ``PARQUET``,
``image_suffixes()``: what matplotlib writes, no suffix meaning PNG). A device or a pipe that
exists (``/dev/stdout``) is written as it is, whatever its name.

``write_atomically`` then writes through a temporary file created exclusively in the target's
folder (``tempfile``: ``O_CREAT | O_EXCL``, never through a planted link), renamed over the
target when complete, so a failed write (disk full, the folder removed meanwhile) leaves no
half file. ``write_outputs`` tries every output and returns what failed, so the caller can
still print the result it computed and name each path that could not be written.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from mrsfd.errors import MrsfdError

__all__ = [
    "CSV",
    "PARQUET",
    "TOML",
    "OutputPathError",
    "OutputWriteError",
    "check_output",
    "check_outputs",
    "image_format",
    "image_suffixes",
    "write_atomically",
    "write_outputs",
]

#: What ``DataFrame.to_csv`` writes: CSV, compressed as its suffix says (Zstandard only where
#: pandas has its ``zstandard`` module: a check must not pass what the write cannot do).
CSV = (".csv", ".csv.gz", ".csv.bz2", ".csv.xz", ".csv.zip") + (
    (".csv.zst",) if importlib.util.find_spec("zstandard") else ()
)
#: A configuration file (``mrsfd design --save``).
TOML = (".toml",)
#: A Parquet file.
PARQUET = (".parquet",)


class OutputPathError(MrsfdError):
    """An output path that cannot be written, found before any work (the command line's exit
    code 1, as for every output file that cannot be written: docs/reference/cli.md)."""


class OutputWriteError(MrsfdError):
    """A write that failed after the work (disk full, folder removed): exit 1, the result is
    still shown by the caller."""


def image_suffixes() -> tuple[str, ...]:
    """The suffixes matplotlib can write here, and ``""`` (no suffix: PNG); ``ImportError``
    without matplotlib."""
    import matplotlib
    from matplotlib.figure import Figure

    kinds = set(Figure().canvas.get_supported_filetypes()) - {"raw", "rgba"}
    if shutil.which(matplotlib.rcParams["pgf.texsystem"]) is None:
        kinds.discard("pgf")  # matplotlib writes PGF through a TeX program
    return ("", *sorted(f".{k}" for k in kinds))


def image_format(path: str | os.PathLike[str]) -> str:
    """The format matplotlib is to write for ``path``: its suffix, or ``"png"`` without one
    (give it to ``savefig(format=...)``: the temporary name of ``write_atomically`` is not the
    target's)."""
    suffix = Path(os.fspath(path)).suffix.lower()
    return suffix[1:] if suffix else "png"


def _special(path: Path) -> bool:
    """An existing device, pipe or socket, or anything under /dev or /proc (``/dev/stdout`` is
    a regular file when the shell redirects it): written as it is, never replaced."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    if path.is_absolute() and path.parts[1:2] in (("dev",), ("proc",)):
        return True
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _suffix_of(path: Path, suffixes: Sequence[str]) -> str | None:
    """The allowed suffix ``path`` ends with (case-insensitive), or None."""
    name = path.name.lower()
    matches = [s for s in suffixes if s and name.endswith(s) and len(name) > len(s)]
    if matches:
        return max(matches, key=len)
    if "" in suffixes and not path.suffix:
        return ""
    return None


Suffixes = Sequence[str] | Callable[[], Sequence[str]]


def check_output(flag: str, path: str | os.PathLike[str], suffixes: Suffixes) -> Path:
    """``path`` as a ``Path`` if a file of one of ``suffixes`` can be written there; otherwise
    ``OutputPathError`` naming ``flag`` and the path. ``""`` in ``suffixes`` allows a name
    without a suffix; ``suffixes`` may be a function giving them (``image_suffixes``: an
    ``ImportError`` naming ``flag`` if matplotlib is missing). Nothing is left behind (the
    probe file is removed)."""
    if callable(suffixes):
        try:
            suffixes = suffixes()
        except ImportError as exc:
            raise ImportError(f"{flag} needs matplotlib: pip install matplotlib") from exc
    text = os.fspath(path)
    if not text.strip():
        raise OutputPathError(f"{flag}: the path is empty")
    target = Path(text)
    where = f"{flag} {text}"
    if target.is_dir():
        raise OutputPathError(f"{where}: is a folder; give a file name in it")
    if _special(target):
        if not os.access(target, os.W_OK):
            raise OutputPathError(f"{where}: not writable")
        return target
    if _suffix_of(target, suffixes) is None:
        shown = ", ".join(s for s in suffixes if s)
        without = " (or no suffix)" if "" in suffixes else ""
        found = "".join(target.suffixes[-2:]) or "no suffix"
        raise OutputPathError(
            f"{where}: cannot write a file of this format ({found}; allowed: {shown}{without})"
        )
    folder = target.parent
    if not folder.exists():
        raise OutputPathError(f"{where}: the folder {folder} does not exist")
    if not folder.is_dir():
        raise OutputPathError(f"{where}: {folder} is not a folder")
    if target.exists() and not os.access(target, os.W_OK):
        raise OutputPathError(f"{where}: the file exists and is not writable")
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=f".{target.name}.", suffix=".probe"):
            pass
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OutputPathError(f"{where}: cannot create a file in {folder} ({reason})") from None
    return target


def check_outputs(*outputs: tuple[str, str | os.PathLike[str] | None, Suffixes]) -> None:
    """``check_output`` for each ``(flag, path, suffixes)`` whose path is given, and no two
    flags naming the same file."""
    seen: dict[str, str] = {}
    for flag, path, suffixes in outputs:
        if path is None:
            continue
        target = check_output(flag, path, suffixes)
        key = os.path.realpath(target) if not _special(target) else os.fspath(target)
        if key in seen and not _special(target):
            raise OutputPathError(f"{seen[key]} and {flag} name the same file {os.fspath(path)}")
        seen[key] = flag


def write_atomically(path: str | os.PathLike[str], write: Callable[[str], object]) -> None:
    """Call ``write(name)`` on a temporary file created exclusively beside ``path`` (the same
    suffix, so a writer that reads the format from the name still does), then rename it over
    ``path``; on any failure remove it and re-raise. A device or pipe is written directly."""
    target = Path(os.fspath(path))
    if _special(target):
        write(os.fspath(target))
        return
    handle, temporary = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix="".join(target.suffixes[-2:])
    )
    os.close(handle)
    try:
        write(temporary)
        os.chmod(temporary, _mode(target))  # mkstemp's 0600 is for the temporary only
        os.replace(temporary, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(temporary)
        raise


def _mode(target: Path) -> int:
    """The permissions of the file replaced, or those a new file gets (0666 less the umask)."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except OSError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """The process's umask, read without changing it where Linux shows it (``os.umask`` can
    only read it by setting it, for every thread at once: a file another thread creates in
    that moment would be world-writable); elsewhere read once and kept."""
    global _UMASK
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    if _UMASK is None:
        _UMASK = os.umask(0)
        os.umask(_UMASK)
    return _UMASK


_UMASK: int | None = None


def write_outputs(writes: Sequence[tuple[str, str, Callable[[str], object]]]) -> list[str]:
    """Try each ``(flag, path, write)`` with ``write_atomically``; the messages of those that
    failed, each naming its flag and path (empty: all written). Every output is tried, whatever
    failed before it, and any failure of a writer (an ``OSError``, a library the format needs
    missing, a renderer's error) is a message: the result computed is never lost to it."""
    failed = []
    for flag, path, write in writes:
        try:
            write_atomically(path, write)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            failed.append(f"cannot write {flag} {path}: {reason}")
        except Exception as exc:  # noqa: BLE001 - the result is printed whatever the writer did
            failed.append(f"cannot write {flag} {path}: {type(exc).__name__}: {exc}")
    return failed
