"""The output folder of a study: every file is written atomically (a temporary file beside it,
then ``os.replace``), so an interrupted study leaves whole files or none, and the folder keeps
the list of what it wrote.

The list is ``manifest.json``, each file named in it before the file is made. A folder is
taken only if it is new, empty, or an earlier study's (every file in it named by its manifest,
or, for a folder of a version before the manifest, by its ``results.json``). The earlier
study's files that the new one did not write again are removed when the new study is complete
(so no figure of another format or step is left beside the new report); until then they stay
listed, so a study that fails or is interrupted loses nothing and its folder is still taken
next time. Nothing else is touched. A folder holding other files is refused by name unless
``force``, which writes into it anyway (the others stay unless the study writes a file of the
same name).
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING, Any

from mrsfd.errors import InvalidInputError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

__all__ = ["FORMATS", "MANIFEST", "FolderInUseError", "OutputFolder", "Stopped", "json_ready"]

#: The figure formats a study can write.
FORMATS = ("png", "pdf", "svg")

#: Significant digits of the numbers in the CSV files (the JSON keeps every digit).
CSV_DIGITS = 12


#: The list of the files a study wrote, in its folder (module docstring).
MANIFEST = "manifest.json"
#: What the manifest says wrote it.
_WRITER = "mrsfd reproduce"
#: A temporary file of ``_atomic``: tempfile.mkstemp's prefix ``.<name>.``, its 8 random
#: characters and our suffix (a user's ``.report.md.notes123`` is not one).
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp$")
_TEMPORARY_SUFFIX = ".tmp"
#: How many of the other files a refusal names; the look for them stops after the next one
#: (``--out ~`` must not walk a whole home folder to say it is in use).
_NAMED = 5


class Stopped(Exception):
    """Raised instead of writing a file once the folder is stopped (an interrupted study)."""


class FolderInUseError(InvalidInputError):
    """The output folder holds files that no earlier study wrote (and ``force`` is off)."""

    def __init__(self, folder: Path, others: list[str]) -> None:
        self.folder = folder
        #: The files that are not an earlier study's, relative to the folder.
        self.others = others
        super().__init__(
            f"invalid out_dir: {str(folder)!r} {self.reason()}; choose a new or empty folder, "
            f"or pass force=True to write into it"
        )

    def reason(self) -> str:
        shown = ", ".join(self.others[:_NAMED])
        more = " and more" if len(self.others) > _NAMED else ""
        return f"holds files that are not an earlier study's ({shown}{more})"


class OutputFolder:
    """A folder that the study writes into; paths are relative to it, with forward slashes.

    Built, it has only looked (a folder it may not take is refused here); ``prepare`` makes
    the folder and its manifest, ``finish`` (the study complete) removes the earlier study's
    files that were not written again.
    """

    def __init__(
        self,
        root: str | os.PathLike[str],
        formats: tuple[str, ...],
        html: bool,
        *,
        force: bool = False,
    ):
        if not os.fspath(root).strip():
            raise InvalidInputError(
                f"invalid out_dir: {os.fspath(root)!r} (allowed: the path of a folder, e.g. "
                f"'mrsfd-report'; an empty path would be the current folder)"
            )
        self.root = Path(root)
        self.formats = formats
        self.html = html
        #: Every file written, relative to the root, in order (each once).
        self.files: list[str] = []
        #: The PNG of every figure, for the self-contained HTML report.
        self.png: dict[str, bytes] = {}
        #: Set from another thread to stop the writing before the next file.
        self.stopped = False
        #: Every file this study has made or is making (its manifest), relative to the root.
        self._listed: list[str] = []
        self._lock = threading.Lock()
        #: An earlier study's files, removed by ``finish``, and the temporaries a killed study
        #: left, removed by ``prepare``.
        self._earlier, self._temporaries, others = _survey(self.root, look=not force)
        if others and not force:
            raise FolderInUseError(self.root, others)

    def prepare(self) -> None:
        """Make the folder, remove the temporaries a killed study left and start this study's
        manifest, which still lists the earlier study's files (they go in ``finish``)."""
        self._remove(self._temporaries)
        self._temporaries = []
        self.root.mkdir(parents=True, exist_ok=True)
        self._listed = [f for f in self._earlier if f != MANIFEST]
        self._write_manifest()

    def finish(self) -> None:
        """The study is complete: remove the earlier study's files it did not write again
        (and the folders they leave empty); the manifest lists this study's files only."""
        with self._lock:
            stale = [f for f in self._earlier if f not in self.files and f != MANIFEST]
            self._remove(stale)
            self._earlier = []
            self._listed = [f for f in self._listed if f in self.files]
            self._write_manifest()

    def _remove(self, relatives: list[str]) -> None:
        emptied: set[Path] = set()
        for relative in relatives:
            path = self.root / relative
            try:
                path.unlink()
            except FileNotFoundError:
                pass
            emptied.update(p for p in path.parents if self.root in p.parents)
        for folder in sorted(emptied, key=lambda p: len(p.parts), reverse=True):
            try:
                folder.rmdir()  # only if empty: another file in it stays, with its folder
            except OSError:
                pass

    def exists(self, relative: str) -> bool:
        return (self.root / relative).is_file()

    def write_bytes(self, relative: str, data: bytes) -> None:
        self._atomic(relative, lambda f: f.write(data))

    def write_text(self, relative: str, text: str) -> None:
        self.write_bytes(relative, text.encode("utf-8"))

    def write_json(self, relative: str, data: Any) -> None:
        text = json.dumps(json_ready(data), indent=1, ensure_ascii=False, allow_nan=False)
        self.write_text(relative, text + "\n")

    def write_csv(self, relative: str, frame: pd.DataFrame) -> None:
        text = frame.to_csv(index=False, float_format=f"%.{CSV_DIGITS}g", lineterminator="\n")
        self.write_text(relative, text)

    def write_figure(self, name: str, figure: Figure) -> list[str]:
        """``figures/<name>.<format>`` for each format; the PNG is kept for the HTML."""
        if self.stopped:
            raise Stopped(name)
        # Lay the figure out once: the engine would redo it for every format (half the cost).
        figure.draw_without_rendering()
        figure.set_layout_engine("none")
        written = []
        for fmt in self.formats:
            buffer = io.BytesIO()
            figure.savefig(buffer, format=fmt)
            data = buffer.getvalue()
            if fmt == "png":
                self.png[name] = data
            relative = f"figures/{name}.{fmt}"
            self.write_bytes(relative, data)
            written.append(relative)
        if self.html and name not in self.png:  # the HTML embeds a PNG in any case
            buffer = io.BytesIO()
            figure.savefig(buffer, format="png")
            self.png[name] = buffer.getvalue()
        return written

    def _atomic(self, relative: str, write: Callable[[Any], object]) -> None:
        if self.stopped:
            raise Stopped(relative)
        self._list(relative)  # before the file exists: a killed study's files are all listed
        target = self.root / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.", suffix=_TEMPORARY_SUFFIX
        )
        try:
            os.fchmod(handle, 0o644)  # mkstemp's 0600 would keep the report from other users
            with os.fdopen(handle, "wb") as f:
                write(f)
            os.replace(temporary, target)
        except BaseException:  # Ctrl-C included: no half file, no stray temporary
            try:
                os.unlink(temporary)
            except OSError:
                pass
            raise
        if relative not in self.files:
            self.files.append(relative)

    def _list(self, relative: str) -> None:
        with self._lock:
            if relative not in self._listed:
                self._listed.append(relative)
                self._write_manifest()

    def _write_manifest(self) -> None:
        from mrsfd import __version__

        data = {"written_by": _WRITER, "version": __version__, "files": self._listed}
        text = json.dumps(data, indent=1, ensure_ascii=False) + "\n"
        handle, temporary = tempfile.mkstemp(
            dir=self.root, prefix=f".{MANIFEST}.", suffix=_TEMPORARY_SUFFIX
        )
        try:
            os.fchmod(handle, 0o644)
            with os.fdopen(handle, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(temporary, self.root / MANIFEST)
        except BaseException:
            try:
                os.unlink(temporary)
            except OSError:
                pass
            raise


def _survey(root: Path, *, look: bool) -> tuple[list[str], list[str], list[str]]:
    """What ``root`` holds, relative to it: (an earlier study's files, the temporaries a killed
    study left beside them, other files). A file counts as the earlier study's only if its
    manifest names it and it is reached from the folder without ``..`` or a link; links are
    never followed. The others are looked for only if ``look``, and only until one more than a
    refusal names is found."""
    if not root.is_dir():
        return [], [], []  # missing (made later) or not a folder (mkdir names the error)
    named = _manifest_files(root)
    listed = set() if named is None else {f for f in named if _inside(root, f)}
    if named is not None and (root / MANIFEST).is_file():
        listed.add(MANIFEST)
    earlier = sorted(f for f in listed if _a_file(root / f))
    temporaries = []
    for folder in sorted({PurePosixPath(f).parent for f in listed} | {PurePosixPath(".")}):
        try:
            entries = sorted(os.scandir(root / folder), key=lambda e: e.name)
        except OSError:
            continue
        for entry in entries:
            temporary = _TEMPORARY.match(entry.name)
            if temporary and (folder / temporary["name"]).as_posix() in listed | {MANIFEST}:
                temporaries.append((folder / entry.name).as_posix())
    others: list[str] = []
    if look:
        known = set(earlier) | set(temporaries)
        for folder, dirs, names in os.walk(root):
            base = Path(folder)
            links = sorted(d for d in dirs if (base / d).is_symlink())
            dirs[:] = sorted(d for d in dirs if d not in links)
            for name in sorted(names) + links:
                relative = (base / name).relative_to(root).as_posix()
                if relative not in known:
                    others.append(relative)
            if len(others) > _NAMED:
                break
    return earlier, temporaries, sorted(others)


def _manifest_files(root: Path) -> list[str] | None:
    """The files the study in ``root`` listed, or None if no study's list is there: its
    manifest, or the ``files`` of the ``results.json`` that a study wrote before there was a
    manifest (with the results file itself)."""
    data = _read_json(root / MANIFEST)
    if isinstance(data, dict) and data.get("written_by") == _WRITER:
        files = data.get("files")
        return [f for f in files if isinstance(f, str)] if isinstance(files, list) else None
    if data is not None or (root / MANIFEST).exists():
        return None  # somebody else's manifest.json: nothing here is ours
    results = _read_json(root / "results.json")
    software = results.get("software") if isinstance(results, dict) else None
    files = results.get("files") if isinstance(results, dict) else None
    if isinstance(software, dict) and "mrsfd" in software and isinstance(files, list):
        return [f for f in files if isinstance(f, str)] + ["results.json"]
    return None


def _a_file(path: Path) -> bool:
    """Whether ``path`` is there and not a folder (a link is a file here: unlinked, not
    followed)."""
    return path.is_symlink() or path.is_file()


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _inside(root: Path, relative: str) -> bool:
    """Whether ``relative`` names a path under ``root`` through folders that are not links."""
    path = PurePosixPath(relative)
    if path.is_absolute() or not path.parts or any(p in (".", "..") for p in path.parts):
        return False
    folder = root
    for part in path.parts[:-1]:
        folder = folder / part
        if folder.is_symlink():
            return False
    return True


def json_ready(value: Any) -> Any:
    """``value`` with NumPy scalars and arrays as Python numbers and lists, tuples as lists, and
    NaN or infinite numbers as None (JSON has neither)."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return [json_ready(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return value.as_posix()
    return value
