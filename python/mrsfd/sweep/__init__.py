"""Parameter studies: ``mrsfd.sweep`` (``mrsfd sweep``) runs a design of any parameters of the
configuration and returns one row per point; ``mrsfd.read_sweep`` reads a stored one back,
``mrsfd.plot_landscape`` draws R over two of its parameters::

    import mrsfd

    rows = mrsfd.sweep({"T": "10.3:11.1:41", "dT": "0.1:1.0:46", "psi": 240}, out="psi240.parquet")
    best = rows[rows.status == 0].nsmallest(1, "R_um")

Parameters are named as in the TOML (``rotor.unbalance_eccentricity_m``, ``speed.duration_s``,
``damper.clearance_m``, ...) or by the aliases ``T``, ``dT``, ``psi``
(:mod:`mrsfd.sweep.params`); the designs are in :mod:`mrsfd.sweep.design`. With ``out`` the rows
go to a Parquet dataset chunk by chunk (:mod:`mrsfd.sweep.store`): the same call again computes
only what is missing (and a part that does not read back), and an output that holds another
study is refused. The chunks run in this
process on all cores (``engine="local"``) or on a Dask cluster (``engine="dask"``,
:mod:`mrsfd.sweep.engines`). A point that fails is a row with its ``status`` and ``error``; the
sweep goes on. Ctrl-C raises :class:`mrsfd.Interrupted` whose ``partial`` holds the finished
rows (and with ``out`` every finished chunk stays on disk).
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import pandas as pd

from mrsfd.config import Config
from mrsfd.errors import Interrupted, InvalidInputError
from mrsfd.sweep.design import Design
from mrsfd.sweep.engines import DaskEngine, LocalEngine, chunks_of, default_chunk_size
from mrsfd.sweep.landscape import plot_landscape
from mrsfd.sweep.store import StudyMismatchError, SweepStore, read_sweep
from mrsfd.sweep.study import Study

__all__ = [
    "StudyMismatchError",
    "SweepProgress",
    "plot_landscape",
    "read_sweep",
    "run_study",
    "sweep",
]


@dataclass(frozen=True)
class SweepProgress:
    """Where a sweep stands, after each chunk (and once at the start)."""

    #: Points of the design; points done (this run and earlier ones); done in this run.
    points: int
    done: int
    computed: int
    #: Of the points done, how many failed (status other than 0).
    failed: int
    #: Seconds since this run started.
    elapsed_s: float
    #: Parts of an earlier run that did not read back (each message names the file and
    #: why): their chunks are computed again in this run.
    damaged: tuple[str, ...] = ()


def sweep(
    params: Mapping[str, Any],
    *,
    config: Config | None = None,
    design: str = "grid",
    samples: int | None = None,
    seed: int | None = None,
    engine: str = "local",
    client: Any = None,
    out: str | os.PathLike[str] | None = None,
    chunk_size: int | None = None,
    on_progress: Callable[[SweepProgress], None] | None = None,
) -> pd.DataFrame:
    """Run a design of parameters on a base configuration; one row per point.

    Parameters
    ----------
    params
        Parameter name -> values, in order (the first varies slowest in a grid). A name is
        ``section.key`` of the TOML or an alias (``T``, ``dT``, ``psi``); values are a string
        ``START:STOP:N`` (N values, ends included), ``V1,V2,...`` or ``LO:HI`` (a range, for
        ``random`` and ``lhs``), a number, or a sequence of values.
    config
        The base configuration; None is the article's. Sweeping the current ramp (``T``,
        ``dT``, ``current.from_a``, ...) of a constant current starts from the article's drop
        at that level (1 A -> 0 A, T = 10.5 s, ΔT = 0.6 s where not swept).
    design, samples, seed
        ``"grid"`` (the Cartesian product), ``"random"`` (uniform) or ``"lhs"`` (Latin
        hypercube) over the ranges, ``samples`` points, reproducible by ``seed`` (default 0);
        lists and single values are crossed with every sample.
    engine, client
        ``"local"``: this process, all cores. ``"dask"``: chunks as futures on ``client`` (a
        ``distributed.Client``; None is the current default client).
    out
        A folder ``PATH.parquet`` for the Parquet dataset (written chunk by chunk, resumed if
        it holds the same study); None keeps the rows in memory only.
    chunk_size
        Points per chunk (one part file each); None chooses 8-256 from the design's size.
    on_progress
        Called with a :class:`SweepProgress` at the start and after each chunk.

    Returns
    -------
    pandas.DataFrame
        Sorted by ``point`` (the index in the design): one column per parameter (named as
        given), then ``R_um`` (the objective window), ``time_of_max_s``, ``R_run_um`` (the
        whole run), ``time_of_max_run_s``, ``min_film_thickness_um``, ``time_of_min_film_s``,
        the solver statistics, ``status`` (0 ok, 1 invalid input, 2 contact, 3 solver failure),
        ``status_name`` and ``error``. ``attrs`` hold the study's ``study`` definition,
        ``fingerprint``, ``computed`` (points run now), ``wall_time_s`` and ``computed_by``
        (chunk index -> (worker, process id) for each chunk run now; the worker is
        ``"local"`` for this process, a worker's address on Dask) and ``damaged`` (the parts
        of ``out`` that did not read back and were computed again, each message naming one).

    Raises
    ------
    InvalidInputError
        An unknown parameter or a value outside its range (the message names both), or ``out``
        holding another study (:class:`StudyMismatchError`).
    Interrupted
        Ctrl-C; ``partial`` holds the rows finished.
    """
    built = Design.build(params, config, design=design, samples=samples, seed=seed)
    return run_study(
        Study(built),
        engine=engine,
        client=client,
        out=out,
        chunk_size=chunk_size,
        on_progress=on_progress,
    )


def run_study(
    study: Study,
    *,
    engine: str = "local",
    client: Any = None,
    out: str | os.PathLike[str] | None = None,
    chunk_size: int | None = None,
    on_progress: Callable[[SweepProgress], None] | None = None,
) -> pd.DataFrame:
    """:func:`sweep` for a study already built (what the command line runs)."""
    executor = _engine(engine, client)
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
    ):
        raise InvalidInputError(f"invalid chunk_size: {chunk_size!r} (allowed: an integer >= 1)")
    design = study.design
    default = default_chunk_size(design.size, executor.workers)
    store = None
    if isinstance(out, str) and not out.strip():  # Path('') is the current folder
        raise InvalidInputError("invalid out: '' (allowed: the dataset's folder, e.g. 's.parquet')")
    if out is not None:
        store = SweepStore(
            out,
            study.definition,
            study.fingerprint,
            chunk_size=chunk_size,
            default_chunk_size=default,
        )
        layout = store.chunk_size
    else:
        layout = chunk_size or default
    chunks = chunks_of(design, layout)
    finished, failed = set(), 0
    if store is not None:  # each part read back: one that does not is computed again
        finished, failed = store.scan({c.index: c.points for c in chunks})
    damaged = tuple(store.damaged.values()) if store is not None else ()
    todo = [c for c in chunks if c.index not in finished]
    done = sum(len(c.points) for c in chunks if c.index in finished)
    frames: list[pd.DataFrame] = []
    computed = 0
    started = time.perf_counter()

    def report() -> None:
        if on_progress is not None:
            elapsed = time.perf_counter() - started
            on_progress(SweepProgress(design.size, done, computed, failed, elapsed, damaged))

    try:
        report()  # a Ctrl-C in the first event too is Interrupted, with nothing computed
        results = executor.run(design.base, design.parameters, todo, study.fingerprint[:16])
        # closing: a Ctrl-C here (not inside the engine) still stops the chunks in flight.
        with contextlib.closing(results):
            for index, table in results:
                _keep(store, frames, index, table)
                done += len(table)
                computed += len(table)
                failed += int((table["status"] != 0).sum())
                report()
    except KeyboardInterrupt:
        rows = _rows(store, frames, study, out)  # what is kept, counted where it is kept
        kept = f", kept in {out}" if store is not None else ""
        error = Interrupted(f"interrupted: {len(rows)} of {design.size} points finished{kept}")
        error.partial = rows
        raise error from None
    rows = _rows(store, frames, study, out)
    rows.attrs.update(
        computed=computed,
        wall_time_s=time.perf_counter() - started,
        computed_by=dict(sorted(executor.computed_by.items())),
        damaged=list(damaged),
    )
    return rows


def _engine(engine: str, client: Any) -> Any:
    if engine == "local":
        if client is not None:
            raise InvalidInputError("client= runs the sweep on Dask: give engine='dask' too")
        return LocalEngine()
    if engine == "dask":
        if client is None:
            try:
                from distributed import default_client
            except ImportError as exc:
                raise ImportError(
                    "engine='dask' needs dask.distributed: pip install 'dask[distributed]'"
                ) from exc
            try:
                client = default_client()
            except ValueError:
                raise InvalidInputError(
                    "engine='dask' needs a client: client=distributed.Client(...)"
                ) from None
        return DaskEngine(client)
    raise InvalidInputError(f"invalid engine {engine!r} (allowed: 'local', 'dask')")


def _keep(
    store: SweepStore | None, frames: list[pd.DataFrame], index: int, table: pd.DataFrame
) -> None:
    if store is not None:
        store.write(index, table)
    else:
        frames.append(table)


def _rows(
    store: SweepStore | None, frames: list[pd.DataFrame], study: Study, out: Any
) -> pd.DataFrame:
    if store is not None:
        return store.read()
    if frames:
        rows = pd.concat(frames, ignore_index=True).sort_values("point", kind="stable")
        rows = rows.reset_index(drop=True)
    else:
        rows = pd.DataFrame({"point": pd.Series([], dtype="int64")})
    rows.attrs.update(
        study=study.definition,
        fingerprint=study.fingerprint,
        points=study.design.size,
        complete=len(rows) == study.design.size,
    )
    return rows


class _CallableModule(types.ModuleType):
    """``mrsfd.sweep`` is both this package and the function ``sweep``: once the package is
    imported Python binds the package to that name, so calling it must call the function."""

    def __call__(self, *args: Any, **kwargs: Any) -> pd.DataFrame:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
