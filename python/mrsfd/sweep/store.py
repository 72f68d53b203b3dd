"""The results of a sweep on disk: a Parquet dataset, one file per chunk.

``PATH/`` holds ``_study.json`` (the study's definition, fingerprint and chunk layout) and
``part-<chunk>.parquet``, one per finished chunk, each carrying the same definition in its
schema metadata (a factor of more than :data:`PART_VALUES` values is given there by its count,
its values being in ``_study.json``: a design of 10⁶ points would otherwise put 20 MB into
every part). A part is written to a temporary name in the same folder, flushed to disk
and renamed, so a part either exists whole or not at all: killing a sweep loses no finished
chunk, and resuming is reading which parts are there. A part that does not read back (a disk
that lost its end, a file edited by hand) is not a finished chunk: resuming computes it again
and says so, and :func:`read_sweep` names it. An output that holds another study is refused,
never mixed.

Temporary files are created exclusively (``O_CREAT | O_EXCL | O_NOFOLLOW``) under names no
other writer uses (the process id and a random token), so a link planted in the folder is
never written through and two sweeps into one folder, from two processes or two threads, do
not collide. Each writer holds a lock on its temporary file while it writes: resuming removes
only the temporary files nobody holds (those of a sweep that was killed).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import stat
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from mrsfd.errors import InvalidInputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no advisory locks
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "MANIFEST",
    "PART_VALUES",
    "DamagedPartError",
    "StudyMismatchError",
    "SweepStore",
    "read_sweep",
]

MANIFEST = "_study.json"
_PART = re.compile(r"part-(\d+)\.parquet")
_METADATA_KEY = b"mrsfd.study"
#: A factor of more values than this is given in a part's schema by its count only.
PART_VALUES = 1000
#: The temporary files of a write (``.<name>.<pid>.<token>.tmp``).
_TEMPORARY = (".part-*.tmp", f".{MANIFEST}.*.tmp")
# Without locks (Windows) a temporary file this old is taken for one a kill left behind.
_STALE_S = 3600.0
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
_CREATE |= getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)


class StudyMismatchError(InvalidInputError):
    """The output folder holds a different study (or is not a sweep output at all)."""


class DamagedPartError(InvalidInputError):
    """A part of a sweep output does not read back (the message names the file and why)."""

    def __init__(self, part: Path, reason: str) -> None:
        super().__init__(
            f"{part} is damaged ({reason}): run the same sweep again to compute its chunk again"
        )
        self.part, self.reason = part, reason


class SweepStore:
    """An output folder opened for one study: creates it, or checks that it holds the same
    study with the same chunks."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        definition: dict[str, Any],
        fingerprint: str,
        *,
        chunk_size: int | None,
        default_chunk_size: int,
    ) -> None:
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.definition = definition
        #: Parts found damaged by :meth:`scan` and not written again since: path -> reason.
        self.damaged: dict[Path, str] = {}
        manifest = _read_manifest(self.path) if self.path.exists() else None
        if manifest is None:
            manifest = self._create(chunk_size or default_chunk_size)
        if manifest is not None:
            self._check(manifest, chunk_size)
        self._metadata = {
            _METADATA_KEY: json.dumps(
                {"fingerprint": fingerprint, "chunk_size": self.chunk_size, **_brief(definition)}
            ).encode("utf-8")
        }

    def _create(self, chunk_size: int) -> dict[str, Any] | None:
        """Start the output; None, or the manifest another sweep wrote in the meantime."""
        if self.path.exists():
            if not self.path.is_dir():
                raise StudyMismatchError(f"{self.path} exists and is not a folder")
            if any(not p.name.startswith(".") for p in self.path.iterdir()):
                manifest = _read_manifest(self.path)  # another sweep may have just begun
                if manifest is not None:
                    return manifest
                raise StudyMismatchError(
                    f"{self.path} is not empty and has no {MANIFEST}: not a sweep output; "
                    f"choose another --out"
                )
        self.path.mkdir(parents=True, exist_ok=True)
        self.chunk_size = chunk_size
        manifest = {
            "fingerprint": self.fingerprint,
            "chunk_size": chunk_size,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "study": self.definition,
        }
        text = json.dumps(manifest, indent=2) + "\n"
        # Published only if there is none yet: two sweeps starting together check one manifest.
        if not self._write_atomically(
            MANIFEST, lambda f: f.write(text.encode("utf-8")), replace=False
        ):
            return _read_manifest(self.path)
        return None

    def _check(self, manifest: dict[str, Any], chunk_size: int | None) -> None:
        if manifest.get("fingerprint") != self.fingerprint:
            old = manifest.get("study", {})
            differ = [k for k in self.definition if old.get(k) != self.definition[k]]
            what = f"differs in {', '.join(differ)}" if differ else "differs"
            raise StudyMismatchError(
                f"{self.path} holds a different study ({what}; fingerprint "
                f"{str(manifest.get('fingerprint'))[:12]}, this one {self.fingerprint[:12]}): "
                f"choose another --out, or delete it to start over"
            )
        self.chunk_size = int(manifest["chunk_size"])
        if chunk_size is not None and chunk_size != self.chunk_size:
            raise StudyMismatchError(
                f"{self.path} was written in chunks of {self.chunk_size} points: resume with "
                f"--chunk-size {self.chunk_size} (or without it)"
            )
        self._remove_stale_temporaries()

    def _remove_stale_temporaries(self) -> None:
        """Remove the temporary files of writes cut short (nobody holds their lock); a link
        or anything else planted under such a name is removed, never opened through."""
        for pattern in _TEMPORARY:
            for stale in self.path.glob(pattern):
                with contextlib.suppress(OSError):
                    _remove_if_stale(stale)

    def scan(self, chunks: Mapping[int, Sequence[int]]) -> tuple[set[int], int]:
        """Which chunks (index -> its points) are finished, reading each part back: the
        finished indices and how many of their points failed. A part that does not read
        back, or holds other points than its chunk's, is not finished: it is kept in
        :attr:`damaged` (with the reason) until its chunk is written again."""
        finished, failed = set(), 0
        for part in sorted(self.path.iterdir()):
            match = _PART.fullmatch(part.name)
            if not match:
                continue
            index = int(match.group(1))
            try:
                table = _read_part(part, self.fingerprint, self.path)
                points = table["point"].tolist() if "point" in table else None
                if index not in chunks or points != list(chunks[index]):
                    reason = f"it does not hold the points of chunk {index} of this study"
                    raise DamagedPartError(part, reason)
            except DamagedPartError as exc:
                self.damaged[part] = f"{part} does not read back ({exc.reason})"
                continue
            finished.add(index)
            failed += int((table["status"] != 0).sum()) if "status" in table else 0
        return finished, failed

    def finished(self) -> set[int]:
        """The indices of the chunks whose parts exist (by name; :meth:`scan` reads them)."""
        return {int(m.group(1)) for p in self.path.iterdir() if (m := _PART.fullmatch(p.name))}

    def write(self, chunk: int, table: pd.DataFrame) -> Path:
        """Write one chunk's rows as ``part-<chunk>.parquet``, atomically."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        data = pa.Table.from_pandas(table, preserve_index=False)
        data = data.replace_schema_metadata({**(data.schema.metadata or {}), **self._metadata})
        name = f"part-{chunk:05d}.parquet"
        self._write_atomically(name, lambda f: pq.write_table(data, f))
        self.damaged.pop(self.path / name, None)
        return self.path / name

    def read(self) -> pd.DataFrame:
        """The rows written so far (:func:`read_sweep`), without the parts still damaged."""
        return _read(self.path, skip=set(self.damaged))

    def _write_atomically(
        self, name: str, write: Callable[[Any], Any], *, replace: bool = True
    ) -> bool:
        """Write ``name`` through a temporary file, then rename it into place (``replace``)
        or link it there only if ``name`` does not exist yet (False if it did)."""
        temporary, fd = _create_temporary(self.path, name)
        try:
            with os.fdopen(fd, "wb") as f:  # closing it releases the lock: rename first
                write(f)
                f.flush()
                os.fsync(f.fileno())
                published = _publish(temporary, self.path / name, replace)
                if not published:
                    temporary.unlink()
        except BaseException:
            with contextlib.suppress(OSError):
                temporary.unlink()
            raise
        _fsync_folder(self.path)  # the rename itself survives a crash
        return published


def _brief(definition: dict[str, Any]) -> dict[str, Any]:
    """The definition a part carries: long lists of values by their count (and where they
    are), everything else as it is."""
    params = []
    for factor in definition.get("params", []):
        values = factor.get("values") if isinstance(factor, dict) else None
        if isinstance(values, list) and len(values) > PART_VALUES:
            factor = {k: v for k, v in factor.items() if k != "values"}
            factor.update(values_count=len(values), values_in=MANIFEST)
        params.append(factor)
    return {**definition, "params": params} if "params" in definition else definition


def _create_temporary(folder: Path, name: str) -> tuple[Path, int]:
    """A new temporary file for ``name`` in ``folder``, created exclusively under a name of
    this writer's own and locked: its path and descriptor."""
    for _ in range(100):
        path = folder / f".{name}.{os.getpid()}.{secrets.token_hex(6)}.tmp"
        try:
            fd = os.open(path, _CREATE, 0o666)
        except FileExistsError:  # pragma: no cover - 48 random bits taken
            continue
        if fcntl is None:  # pragma: no cover
            return path, fd
        fcntl.flock(fd, fcntl.LOCK_EX)
        # A resume that found it unlocked between the open and the lock has removed it.
        try:
            if os.path.samestat(os.fstat(fd), os.lstat(path)):
                return path, fd
        except FileNotFoundError:
            pass
        os.close(fd)  # pragma: no cover - that race, taken again
    raise OSError(f"cannot create a temporary file in {folder}")  # pragma: no cover


def _publish(temporary: Path, target: Path, replace: bool) -> bool:
    if replace:
        os.replace(temporary, target)  # replaces a link at target, never writes through it
        return True
    try:
        os.link(temporary, target)
    except FileExistsError:
        return False
    except OSError:  # pragma: no cover - a file system without hard links
        if target.exists() or target.is_symlink():
            return False
        os.replace(temporary, target)
        return True
    temporary.unlink()
    return True


def _remove_if_stale(path: Path) -> None:
    try:
        mode = path.lstat().st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISREG(mode):  # a link or anything else planted: never a write of ours
        path.unlink()
        return
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    except OSError:  # a regular file we cannot open now (EMFILE, EACCES): perhaps live, kept
        return
    try:
        if fcntl is None:  # pragma: no cover
            if time.time() - os.fstat(fd).st_mtime > _STALE_S:
                path.unlink()
            return
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return  # a write in progress, in this process or another
        path.unlink()
    finally:
        os.close(fd)


def _fsync_folder(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - a platform without folder descriptors
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _read_manifest(path: Path) -> dict[str, Any] | None:
    file = path / MANIFEST
    if not file.is_file():
        return None
    try:
        return json.loads(file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise StudyMismatchError(f"cannot read {file}: {exc}") from None


def read_sweep(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The rows of a sweep output, sorted by ``point``; ``attrs`` hold the study's definition
    (``study``), ``fingerprint``, ``points`` (of the design) and ``complete``.

    An unfinished sweep reads as the chunks it finished; a part that does not read back is a
    :class:`DamagedPartError` naming it.
    """
    return _read(Path(path), skip=set())


def _read(folder: Path, skip: set[Path]) -> pd.DataFrame:
    manifest = _read_manifest(folder) if folder.is_dir() else None
    if manifest is None:
        raise InvalidInputError(f"{folder} is not a sweep output (no {MANIFEST})")
    frames = []
    for part in sorted(p for p in folder.iterdir() if _PART.fullmatch(p.name)):
        if part not in skip:
            frames.append(_read_part(part, manifest["fingerprint"], folder))
    study = manifest["study"]
    if frames:
        rows = pd.concat(frames, ignore_index=True).sort_values("point", kind="stable")
        rows = rows.reset_index(drop=True)
    else:
        rows = pd.DataFrame({"point": pd.Series([], dtype="int64")})
    if rows["point"].duplicated().any():  # pragma: no cover - parts are disjoint by design
        raise StudyMismatchError(f"{folder} holds a point twice")
    rows.attrs.update(
        study=study,
        fingerprint=manifest["fingerprint"],
        points=study["points"],
        complete=len(rows) == study["points"],
    )
    return rows


def _read_part(part: Path, fingerprint: str, folder: Path) -> pd.DataFrame:
    """One part's rows; DamagedPartError if it does not read back, StudyMismatchError if it
    is another study's."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(part)
        meta = json.loads((table.schema.metadata or {}).get(_METADATA_KEY, b"{}"))
        rows = table.to_pandas()
    except (pa.ArrowException, OSError, ValueError) as exc:
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())
        raise DamagedPartError(part, reason) from None
    if not isinstance(meta, dict) or "fingerprint" not in meta:
        raise DamagedPartError(part, "no study in its schema metadata")
    if meta["fingerprint"] != fingerprint:
        raise StudyMismatchError(f"{part} belongs to another study than {folder}")
    return rows
