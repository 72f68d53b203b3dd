"""Where the chunks of a sweep run: in this process through the core's batch (``local``), or
as futures on a Dask cluster (``dask``). Either way a chunk is the same pure function,
:func:`run_chunk`, of the base configuration, the parameters and the chunk's points, so both
engines give the same rows to the bit. Each engine records where it computed each chunk
(``computed_by``: chunk -> (worker, process id); the worker is ``"local"`` in this process).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import signal
import socket
import sys
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from mrsfd import _core
from mrsfd.config import Config
from mrsfd.errors import InvalidInputError
from mrsfd.sweep.design import Design
from mrsfd.sweep.params import Parameter, apply

__all__ = [
    "BATCH_COLUMNS",
    "Chunk",
    "DaskEngine",
    "LocalEngine",
    "chunks_of",
    "connect_scheduler",
    "default_chunk_size",
    "local_cluster",
    "run_chunk",
    "scheduler_address",
]

#: The columns of ``mrsfd.batch.run_batch`` and their types (kept the same in every part);
#: ``run_wall_time_s`` is the one that is not a pure function of the point.
BATCH_COLUMNS = {
    "R_um": "float64",
    "time_of_max_s": "float64",
    "R_run_um": "float64",
    "time_of_max_run_s": "float64",
    "min_film_thickness_um": "float64",
    "time_of_min_film_s": "float64",
    "steps": "int64",
    "rejected_steps": "int64",
    "rhs_evaluations": "int64",
    "film_force_evaluations": "int64",
    "run_wall_time_s": "float64",
    "status": "int64",
    "status_name": "object",
    "error": "object",
}
_INVALID = 1

# Fields whose change comes after the start of a run: points differing only in these share
# the settled orbit, so the chunks group them (the rows do not depend on the grouping).
_AFTER_START = {"current.start_s", "current.duration_s", "current.to_a", "simulation.t_end_s"}


@dataclass(frozen=True)
class Chunk:
    """Points of the design run (and written) together: their indices and values."""

    index: int
    points: tuple[int, ...]
    values: tuple[tuple[Any, ...], ...]


def default_chunk_size(points: int, workers: int = 1) -> int:
    """Enough chunks to show progress and feed every worker, each big enough to keep the
    core's threads busy and share settled orbits: 8 to 256 points."""
    return min(256, max(8, math.ceil(points / max(32, 4 * workers))))


def chunks_of(design: Design, chunk_size: int) -> list[Chunk]:
    """The design cut into chunks of ``chunk_size`` points (the last one shorter); points
    that differ only after the start are kept together."""
    before = [i for i, p in enumerate(design.parameters) if p.field not in _AFTER_START]
    if before:
        order = sorted(
            range(design.size), key=lambda i: (tuple(design.values[i][j] for j in before), i)
        )
    else:  # every point shares the settled orbit: the design's order
        order = list(range(design.size))
    chunks = []
    for index, start in enumerate(range(0, design.size, chunk_size)):
        points = tuple(sorted(order[start : start + chunk_size]))
        chunks.append(Chunk(index, points, tuple(design.values[i] for i in points)))
    return chunks


def run_chunk(
    base: Config,
    parameters: Sequence[Parameter],
    chunk: Chunk,
    cancel: _core.CancelToken | None = None,
) -> pd.DataFrame:
    """The rows of one chunk: ``point``, one column per parameter, then the batch's columns.

    A point whose values do not make a valid configuration is a row with status 1 and the
    message; the others run in one ``mrsfd.batch.run_batch`` call (to the end of the run, so
    that ``R_run_um`` sees a peak after the window).
    """
    from mrsfd.batch import STATUS, run_batch

    configs, valid, errors = [], [], {}
    for row, values in enumerate(chunk.values):
        try:
            configs.append(apply(base, parameters, values))
            valid.append(row)
        except InvalidInputError as exc:
            errors[row] = " ".join(str(exc).split())
    n = len(chunk.points)
    out: dict[str, Any] = {"point": np.asarray(chunk.points, dtype="int64")}
    for j, p in enumerate(parameters):
        column = [v[j] for v in chunk.values]
        out[p.name] = np.asarray(column, dtype=object if p.kind is str else p.kind)
    batch = run_batch(configs, run_to_end=True, cancel=cancel) if configs else None
    extra = [] if batch is None else [c for c in batch.columns if c not in BATCH_COLUMNS]
    for name in [*BATCH_COLUMNS, *extra]:
        values = None if batch is None else batch[name].to_numpy()
        kind = BATCH_COLUMNS.get(name) or (values.dtype if values is not None else "object")
        column = _filler(np.dtype(kind), n)
        if values is not None:
            column[valid] = values
        if name == "status":
            column[list(errors)] = _INVALID
        elif name == "status_name":
            column[list(errors)] = STATUS[_INVALID]
        elif name == "error":
            for row, message in errors.items():
                column[row] = message
        out[name] = column
    return pd.DataFrame(out)


def _filler(dtype: np.dtype, n: int) -> np.ndarray:
    """The column of points that did not run: NaN, 0 or ""."""
    if dtype.kind == "f":
        return np.full(n, np.nan)
    if dtype.kind in "iu":
        return np.zeros(n, dtype="int64")
    return np.full(n, "", dtype=object)


class LocalEngine:
    """Chunks in this process, two at a time on threads (the core releases the GIL and runs
    each batch on all cores), so one chunk's tail and the writing of another's part overlap
    the next chunk's work. Ctrl-C cancels the chunks in flight through a cancel token."""

    name = "local"
    workers = 1

    def __init__(self, in_flight: int = 2) -> None:
        self.in_flight = in_flight
        self.computed_by: dict[int, tuple[str, int]] = {}

    def run(
        self, base: Config, parameters: Sequence[Parameter], chunks: Sequence[Chunk], key: str
    ) -> Iterator[tuple[int, pd.DataFrame]]:
        token = _core.CancelToken()
        todo = iter(chunks)
        pending: dict[Future[pd.DataFrame], int] = {}
        pool = ThreadPoolExecutor(self.in_flight, thread_name_prefix="mrsfd-sweep")

        def submit() -> None:
            chunk = next(todo, None)
            if chunk is not None:
                future = pool.submit(run_chunk, base, parameters, chunk, token)
                pending[future] = chunk.index

        try:
            for _ in range(self.in_flight):
                submit()
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in sorted(done, key=pending.__getitem__):
                    index = pending.pop(future)
                    table = future.result()
                    self.computed_by[index] = ("local", os.getpid())
                    submit()
                    yield index, table
        finally:
            token.cancel()  # stops the chunks still running, if any
            pool.shutdown(wait=True, cancel_futures=True)


class DaskEngine:
    """Chunks as futures on a Dask cluster (``client``, a ``distributed.Client``); each worker
    runs ``run_chunk`` on its own, and a chunk lost with its worker is computed again by the
    scheduler. The rows come back here, where they are written."""

    name = "dask"

    def __init__(self, client: Any) -> None:
        self.client = client
        self.computed_by: dict[int, tuple[str, int]] = {}

    @property
    def workers(self) -> int:
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    def run(
        self, base: Config, parameters: Sequence[Parameter], chunks: Sequence[Chunk], key: str
    ) -> Iterator[tuple[int, pd.DataFrame]]:
        from distributed import as_completed

        pending = {
            self.client.submit(
                _run_chunk_on_worker,
                base,
                tuple(parameters),
                chunk,
                key=f"mrsfd-sweep-{key}-{chunk.index}",
            ): chunk.index
            for chunk in chunks
        }
        try:
            for future in as_completed(list(pending)):
                index = pending.pop(future)
                table, worker, pid = future.result()
                future.release()
                self.computed_by[index] = (worker, pid)
                yield index, table
        finally:
            if pending:
                with contextlib.suppress(Exception):
                    self.client.cancel(list(pending))


def _run_chunk_on_worker(
    base: Config, parameters: Sequence[Parameter], chunk: Chunk
) -> tuple[pd.DataFrame, str, int]:
    """:func:`run_chunk` on a Dask worker, with the worker's address and process id: the
    record that the chunk ran there (a chunk recomputed after its worker died names the
    worker that finished it)."""
    table = run_chunk(base, parameters, chunk)
    try:
        from distributed import get_worker

        worker = str(get_worker().address)
    except (ImportError, ValueError):  # pragma: no cover - run outside a worker
        worker = "local"
    return table, worker, os.getpid()


#: The form of a scheduler's address, for messages.
SCHEDULER_FORM = "tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786"
#: Seconds to connect to a scheduler and complete Dask's handshake (each).
CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"(?:(tcp|tls|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})")


def scheduler_address(text: Any, name: str = "scheduler") -> str:
    """``text`` as a Dask scheduler's address (``tcp://`` when no protocol is given);
    InvalidInputError naming ``name`` and the expected form otherwise."""
    match = _ADDRESS.fullmatch(text.strip()) if isinstance(text, str) else None
    if match is None or not 1 <= int(match.group(3)) <= 65535:
        raise InvalidInputError(f"invalid {name} {text!r} (expected {SCHEDULER_FORM})")
    protocol, host, port = match.group(1) or "tcp", match.group(2), int(match.group(3))
    return f"{protocol}://{host}:{port}"


def connect_scheduler(
    address: str, *, timeout_s: float | None = None, name: str = "scheduler"
) -> Any:
    """A ``distributed.Client`` of the Dask scheduler at ``address``. Connecting, Dask's
    handshake and the scheduler's answer are each bounded by ``timeout_s`` (None:
    :data:`CONNECT_TIMEOUT_S`; Dask's own connect
    timeout does not cover a listener that accepts and then says nothing, as an HTTP server
    does): ConnectionError saying what was found there otherwise."""
    from distributed import Client

    address = scheduler_address(address, name)
    timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    kind = _identify(address, timeout_s)
    if kind != "Scheduler":
        raise ConnectionError(
            f"{address} is a Dask {kind}, not a scheduler: give the scheduler's address "
            f"(its log's 'Scheduler at: tcp://...')"
        )
    return Client(address, timeout=f"{timeout_s}s")


def _identify(address: str, timeout_s: float) -> str:
    """What answers at ``address``: the ``type`` of Dask's identity reply ("Scheduler",
    "Worker", ...); ConnectionError when nothing does, in time."""
    import asyncio

    from distributed.comm import connect
    from distributed.security import Security

    tls = Security().get_connection_args("client")  # dask's configuration, as Client's

    async def probe() -> Any:
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s, **tls), timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await asyncio.wait_for(comm.read(), timeout_s)
        finally:
            await comm.close()

    with ThreadPoolExecutor(1) as pool:  # its own event loop, whatever runs in this thread
        try:
            reply = pool.submit(asyncio.run, probe()).result()
        except (TimeoutError, asyncio.TimeoutError, OSError):  # Dask's connect: OSError
            raise ConnectionError(_silent_listener(address, timeout_s)) from None
    if not isinstance(reply, dict) or not isinstance(reply.get("type"), str):
        raise ConnectionError(f"{address} answered, but not as a Dask scheduler: {reply!r:.80}")
    return reply["type"]


def _silent_listener(address: str, timeout_s: float) -> str:
    """The message for an address that did not complete Dask's handshake in time: what
    listens there, as far as a plain connection and one HTTP request tell."""
    host, _, port = address.split("://", 1)[1].rpartition(":")
    head = f"no Dask scheduler at {address}"
    try:
        conn = socket.create_connection((host.strip("[]"), int(port)), timeout=2.0)
    except ConnectionRefusedError:
        return f"{head}: nothing listens there (connection refused; is the scheduler running?)"
    except OSError as exc:
        return f"{head}: no connection within {timeout_s:g} s ({exc})"
    what = "something accepts connections there but does not speak Dask"
    with conn:
        try:
            conn.sendall(b"HEAD / HTTP/1.0\r\n\r\n")
            if conn.recv(5) == b"HTTP/":
                what = "an HTTP server listens there (a dashboard?)"
        except OSError:
            pass
    return (
        f"{head}: {what} (Dask's handshake got no answer within {timeout_s:g} s; a "
        f"scheduler's address is {SCHEDULER_FORM}, not its dashboard's)"
    )


@contextlib.contextmanager
def local_cluster(workers: int) -> Iterator[Any]:
    """A ``distributed.LocalCluster`` of ``workers`` processes with one thread each (and one
    core thread each: the workers share the cores, they do not multiply threads), and its
    client; both closed on exit.

    Ctrl-C on a terminal reaches every process of the group; this process handles it and stops
    the workers, which ignore it once started (this module is their preload,
    :func:`dask_setup`) and write to /dev/null rather than the terminal (their stderr is set
    while they start), so a Ctrl-C while they import prints no traceback of theirs.
    """
    import logging

    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        with _sigint_deferred(), _stderr_for_children(os.devnull):
            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                    env={"RAYON_NUM_THREADS": "1"},
                    preload=[__name__],
                )
            )
        yield stack.enter_context(Client(cluster))


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Ctrl-C only noted while inside, and raised on leaving: a cluster stopped half-built
    cannot be closed cleanly (distributed then fails in its exit hook). The workers it
    started got the Ctrl-C too; their failing start is that Ctrl-C."""
    noted: list[object] = []
    try:
        previous = signal.signal(signal.SIGINT, lambda *_: noted.append(True))
    except ValueError:  # not the main thread: signals are not ours to handle
        previous = None
    try:
        yield
    except Exception:
        if noted:
            raise KeyboardInterrupt from None
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    if noted:
        raise KeyboardInterrupt


@contextlib.contextmanager
def _stderr_for_children(path: str) -> Iterator[None]:
    """File descriptor 2 points to ``path`` while inside (processes started then keep it)."""
    sys.stderr.flush()
    saved = os.dup(2)
    target = os.open(path, os.O_WRONLY)
    try:
        os.dup2(target, 2)
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)
        os.close(target)


def dask_setup(worker: Any) -> None:
    """The preload of :func:`local_cluster`'s workers: SIGINT ignored (the worker runs its
    event loop in its main thread, where the handler lives)."""
    with contextlib.suppress(ValueError):  # not the main thread: nothing to do
        signal.signal(signal.SIGINT, signal.SIG_IGN)
