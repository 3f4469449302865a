"""Chunked, resumable sweeps on one process, a local process pool or a Dask cluster.

A sweep is a list of :class:`Chunk` (an index, a picklable piece of work and
a seed derived from the sweep seed and the index only) and a module-level
function ``fn(chunk) -> xarray.Dataset``. :func:`run_chunks` evaluates every
chunk not yet stored and writes each result, as it arrives, to
``store_dir/chunk-NNNNNN.nc`` (netCDF 3 through scipy; a temporary file and a
rename, so a file is either complete or absent). It returns the chunk files
in chunk order, so the assembled result does not depend on the order in
which chunks finish, on the executor or on the number of workers. Results
travel back to this process, which encodes and writes them while the workers
go on, so the workers need no shared file system.

* ``executor="local"``: a ``concurrent.futures.ProcessPoolExecutor`` (one
  process per core by default, forked from a fork server that has imported
  ``fn``'s module);
* ``executor="dask"``: ``distributed.Client(scheduler)`` on an existing
  cluster (an address such as ``tcp://HOST:PORT``, or a cluster object); the
  workers must be able to import ``fn``'s module;
* ``executor="serial"``: in this process.

Every chunk runs with single-threaded BLAS (``threadpoolctl``: in this
process for the run, in each pool worker for its life; Dask's worker
processes get ``OPENBLAS_NUM_THREADS=1`` from distributed's default nanny
environment). That is what makes results bit-identical across executors
(multi-threaded BLAS rounds differently) and keeps the workers from
oversubscribing the cores.

Resuming: ``store_dir/manifest.json`` holds a fingerprint of ``fn``, the
chunks and ``identity`` (e.g. a code digest); a rerun with the same
fingerprint skips stored chunks, a different one is refused. Failures: a
chunk whose function raises, or that was running in a process pool when a
worker process died, is retried up to ``retries`` times (no more chunks run
at once than there are workers, so a crash implicates only chunks in
flight); then the chunks still running are finished and stored and
:class:`ChunkFailed` is raised. Dask itself reschedules the tasks of a
worker that dies.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

EXECUTORS = ("local", "dask", "serial")


@dataclass(frozen=True, eq=False)
class Chunk:
    """Chunk ``index`` of a sweep: its ``work`` and a deterministic ``seed``."""

    index: int
    work: Any
    seed: int

    def rng(self) -> np.random.Generator:
        """A random generator that depends on the chunk's seed only."""
        return np.random.default_rng(self.seed)


def make_chunks(works: Sequence, seed: int = 0) -> list[Chunk]:
    """Chunks of ``works`` in order; chunk i's seed comes from ``SeedSequence(seed)`` child i."""
    children = np.random.SeedSequence(seed).spawn(len(works))
    return [Chunk(i, w, int(s.generate_state(1, np.uint64)[0]))
            for i, (w, s) in enumerate(zip(works, children, strict=True))]


class ChunkFailed(RuntimeError):
    """A chunk failed on every attempt; the chunks stored so far are kept for a resume."""

    def __init__(self, index: int, attempts: int, cause: BaseException):
        super().__init__(f"chunk {index} failed {attempts} time(s); last error: "
                         f"{type(cause).__name__}: {cause}")
        self.index, self.attempts, self.cause = index, attempts, cause


def encode(dataset) -> bytes:
    """A chunk's dataset as netCDF 3 bytes (scipy engine: no HDF5 library needed)."""
    return bytes(dataset.to_netcdf(engine="scipy"))


def load_chunk(path: str | Path):
    """The dataset stored in one chunk file, loaded into memory."""
    import xarray as xr

    return xr.load_dataset(io.BytesIO(Path(path).read_bytes()), engine="scipy")


def fingerprint(fn: Callable, chunks: Sequence[Chunk], identity: str = "") -> str:
    """SHA-256 of the function's qualified name, ``identity`` and every chunk."""
    h = hashlib.sha256(f"{fn.__module__}.{fn.__qualname__}\n{identity}\n".encode())
    for c in chunks:
        h.update(pickle.dumps((c.index, c.work, c.seed), protocol=4))
    return h.hexdigest()


class _Store:
    """Chunk files under ``root``, guarded by a manifest naming the sweep."""

    def __init__(self, root: Path, sweep_id: str, n_chunks: int):
        from arcsec.studies.framework.io import atomic_write

        self.root, self._write = Path(root), atomic_write
        manifest = self.root / "manifest.json"
        if manifest.exists():
            stored = json.loads(manifest.read_text()).get("fingerprint")
            if stored != sweep_id:
                raise ValueError(f"{self.root} holds chunks of another sweep (fingerprint "
                                 f"{stored}, this sweep {sweep_id}); use another store "
                                 "directory or delete it")
        elif self.root.exists() and any(self.root.glob("chunk-*.nc")):
            raise ValueError(f"{self.root} holds chunk files but no manifest; use another "
                             "store directory or delete it")
        else:
            self._write(manifest, json.dumps({"fingerprint": sweep_id,
                                              "n_chunks": n_chunks}).encode())

    def path(self, index: int) -> Path:
        return self.root / f"chunk-{index:06d}.nc"

    def has(self, index: int) -> bool:
        return self.path(index).exists()

    def put(self, index: int, data: bytes) -> None:
        self._write(self.path(index), data)


def _single_threaded_blas() -> None:
    """Limit this process's BLAS and OpenMP pools to one thread (pool worker initializer)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


class _Deferred:
    """A chunk evaluation that runs, in this process, when its result is asked for."""

    def __init__(self, fn, chunk):
        self._fn, self._chunk = fn, chunk

    def result(self):
        return self._fn(self._chunk)


class _Serial:
    """Evaluates one chunk at a time in this process, when the loop waits for it."""

    capacity = 1
    broken_errors: tuple = ()

    def submit(self, fn, chunk) -> _Deferred:
        return _Deferred(fn, chunk)

    def wait_any(self, futures):
        return futures[:1]

    def restart(self) -> None:
        """Nothing to restart."""

    def close(self) -> None:
        """Nothing to release."""


class _LocalPool:
    """A process pool; a dead worker breaks it, and it is started afresh.

    Workers fork from a fork server, a clean single-threaded process started
    once per session with ``preload`` (the chunk function's module) imported,
    so later pools and restarts start in milliseconds.
    """

    broken_errors = (BrokenProcessPool,)

    def __init__(self, workers: int | None, preload: str):
        self.capacity = workers or os.cpu_count() or 1
        self._context = get_context("forkserver")
        self._context.set_forkserver_preload([preload])
        self._pool = self._start()

    def _start(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.capacity, mp_context=self._context,
                                   initializer=_single_threaded_blas)

    def submit(self, fn, chunk) -> Future:
        return self._pool.submit(fn, chunk)

    def wait_any(self, futures):
        return wait(futures, return_when=FIRST_COMPLETED).done

    def restart(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._start()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class _Dask:
    """A ``distributed.Client`` on an existing cluster; two tasks in flight per worker thread."""

    broken_errors: tuple = ()

    def __init__(self, scheduler):
        if not scheduler:
            raise ValueError("the dask executor needs a scheduler address (--scheduler "
                             "tcp://HOST:PORT) or a cluster")
        from distributed import Client

        self._client = Client(scheduler)
        self.capacity = 2 * max(sum(self._client.nthreads().values()), 1)

    def submit(self, fn, chunk):
        return self._client.submit(fn, chunk, pure=False)

    def wait_any(self, futures):
        from distributed import wait as dask_wait

        return dask_wait(futures, return_when="FIRST_COMPLETED").done

    def restart(self) -> None:
        """Dask reschedules lost tasks itself."""

    def close(self) -> None:
        self._client.close()


def _outcome(fut):
    """A finished future's result, or the exception it raised."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - sorted out by the caller
        return exc


def _backend(executor: str, scheduler, workers: int | None, fn: Callable):
    if executor == "local":
        return _LocalPool(workers, fn.__module__)
    if executor == "dask":
        return _Dask(scheduler)
    if executor == "serial":
        return _Serial()
    raise ValueError(f"unknown executor '{executor}' (have: {', '.join(EXECUTORS)})")


def run_chunks(fn: Callable[[Chunk], Any], chunks: Sequence[Chunk], *, executor: str = "local",
               scheduler=None, workers: int | None = None, store_dir: str | Path,
               progress: bool = True, retries: int = 2, identity: str = "") -> list[Path]:
    """Evaluate and store every chunk not yet in ``store_dir``; the chunk files in chunk order.

    ``workers`` sizes the local pool (default: one per core); ``scheduler`` is
    the Dask scheduler address or cluster; ``retries`` bounds the re-runs of a
    failing chunk; ``identity`` enters the store fingerprint.
    """
    from threadpoolctl import threadpool_limits
    from tqdm import tqdm

    store = _Store(Path(store_dir), fingerprint(fn, chunks, identity), len(chunks))
    todo = deque(c for c in chunks if not store.has(c.index))
    attempts: dict[int, int] = {}
    failure: ChunkFailed | None = None
    bar = tqdm(total=len(chunks), initial=len(chunks) - len(todo), desc="chunks",
               leave=False, disable=None if progress else True)
    backend = _backend(executor, scheduler, workers, fn) if todo else None

    def failed(chunk: Chunk, exc: BaseException) -> None:
        nonlocal failure
        attempts[chunk.index] = attempts.get(chunk.index, 0) + 1
        if attempts[chunk.index] > retries:
            failure = failure or ChunkFailed(chunk.index, attempts[chunk.index], exc)
        else:
            todo.appendleft(chunk)

    running: dict[Any, Chunk] = {}

    def refill() -> None:
        while todo and failure is None and len(running) < backend.capacity:
            chunk = todo.popleft()
            running[backend.submit(fn, chunk)] = chunk

    limits = threadpool_limits(limits=1)  # serial and in-process Dask workers
    try:
        refill()
        while running:
            finished = [(running.pop(fut), _outcome(fut))
                        for fut in backend.wait_any(list(running))]
            if any(isinstance(out, backend.broken_errors) for _, out in finished):
                finished += [(chunk, BrokenProcessPool("a worker process died"))
                             for chunk in running.values()]
                running.clear()
                backend.restart()
            for chunk, out in finished:
                if isinstance(out, BaseException):
                    failed(chunk, out)
            refill()  # the workers go on while the results are stored
            for chunk, out in finished:
                if not isinstance(out, BaseException):
                    try:
                        store.put(chunk.index, encode(out))
                        bar.update()
                    except Exception as exc:  # noqa: BLE001 - retried, then reported
                        failed(chunk, exc)
            refill()
    finally:
        limits.restore_original_limits()
        bar.close()
        if backend is not None:
            backend.close()
    if failure is not None:
        raise failure from failure.cause
    return [store.path(c.index) for c in chunks]
