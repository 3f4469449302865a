"""Chunked, resumable sweeps on one process, a local process pool or a Dask cluster.

A sweep is a list of :class:`Chunk` (an index, a picklable piece of work and
a seed derived from the sweep seed and the index only) and a module-level
function ``fn(chunk) -> xarray.Dataset``. :func:`run_chunks` evaluates every
chunk not yet stored and writes each result, as it arrives, to
``store_dir/chunk-NNNNNN-DIGEST.nc`` (netCDF 3 through scipy; DIGEST is the
start of the file's SHA-256; a temporary file and a rename, so a file is
either complete or absent, and a damaged one is recognised, discarded with
one warning line and recomputed). It returns the chunk files
in chunk order, so the assembled result does not depend on the order in
which chunks finish, on the executor or on the number of workers. Results,
encoded where they were computed, travel back to this process as bytes, and it
writes them while the workers go on, so the workers need no shared file system.

* ``executor="local"``: a ``concurrent.futures.ProcessPoolExecutor`` (one
  process per core by default, forked from a fork server that has imported
  ``fn``'s module; the workers are reused by every chunk and by later sweeps
  of the same process); the workers end with the process that started them, even
  when it is killed with SIGKILL (each watches its pid);
* ``executor="dask"``: ``distributed.Client(scheduler)`` on an existing
  cluster (an address such as ``tcp://HOST:PORT``, or a cluster object); the
  workers must be able to import ``fn``'s module; when the cluster has had no
  worker for ``worker_timeout_s`` the sweep stops with :class:`SweepStalled`
  (the stored chunks are kept for a resume); chunks are CPU-bound, so start the
  workers with Dask's statistical profiler off and its monitors slowed (the
  settings and why: ``benchmarks/timing.py``, ``COMPUTE_SETTINGS``);
* ``executor="serial"``: in this process.

Every chunk runs with single-threaded BLAS (``threadpoolctl``: in this
process for the run, in each pool worker for its life; Dask's worker
processes get ``OPENBLAS_NUM_THREADS=1`` from distributed's default nanny
environment). That is what makes results bit-identical across executors
(multi-threaded BLAS rounds differently) and keeps the workers from
oversubscribing the cores.

Resuming: ``store_dir/manifest.json`` holds a fingerprint of ``fn``, the
chunks and ``identity`` (e.g. a code digest); a rerun with the same
fingerprint skips stored chunks, a different one is refused (a damaged
manifest is replaced, with a warning, and its chunks recomputed). Failures: a
chunk whose function raises, or that was running in a process pool when a
worker process died, is retried up to ``retries`` times (no more chunks run
at once than there are workers, so a crash implicates only chunks in
flight); then the chunks still running are finished and stored and
:class:`ChunkFailed` is raised. Dask itself reschedules the tasks of a
worker that dies.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import pickle
import re
import select
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from arcsec.studies.framework.io import process_alive

EXECUTORS = ("local", "dask", "serial")
#: Seconds a Dask sweep waits while the cluster has no worker before it stops.
DASK_WORKER_TIMEOUT_S = 60.0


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


class SweepStalled(RuntimeError):
    """A Dask cluster had no worker for the stated time; the stored chunks are kept."""


def encode(dataset) -> bytes:
    """A chunk's dataset as netCDF 3 bytes (scipy engine: no HDF5 library needed)."""
    return bytes(dataset.to_netcdf(engine="scipy"))


def _evaluate_encoded(fn: Callable, chunk: Chunk) -> bytes:
    """``fn(chunk)`` encoded (:func:`encode`) where it ran: a worker sends back bytes, and
    this process neither unpickles a dataset nor encodes it (on two cores its CPU is
    what the workers lack)."""
    return encode(fn(chunk))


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
    """Chunk files under ``root``, guarded by a manifest naming the sweep.

    Every chunk file found is checked against the digest in its name; a
    damaged or misnamed one is deleted with one warning line (and recomputed).
    """

    _CHUNK = re.compile(r"^chunk-(\d{6})-([0-9a-f]{32})\.nc$")

    def __init__(self, root: Path, sweep_id: str, n_chunks: int):
        from arcsec.studies.framework.io import atomic_write, remove_dead_temporaries
        from arcsec.studies.framework.notices import warn

        self.root, self._write = Path(root), atomic_write
        manifest = self.root / "manifest.json"
        stored = self._manifest(manifest, warn)
        chunk_files = sorted(self.root.glob("chunk-*.nc")) if self.root.is_dir() else []
        if stored is not None and stored != sweep_id:
            raise ValueError(f"{self.root} holds chunks of another sweep (fingerprint "
                             f"{stored}, this sweep {sweep_id}); use another store "
                             "directory or delete it")
        if stored is None and chunk_files:
            raise ValueError(f"{self.root} holds chunk files but no manifest; use another "
                             "store directory or delete it")
        if stored is None:
            self._write(manifest, json.dumps({"fingerprint": sweep_id,
                                              "n_chunks": n_chunks}).encode())
        remove_dead_temporaries(self.root)
        self._paths: dict[int, Path] = {}
        for path in chunk_files:
            match = self._CHUNK.match(path.name)
            index = int(match[1]) if match else -1
            if match and index < n_chunks and index not in self._paths and (
                    _digest(path.read_bytes()) == match[2]):
                self._paths[index] = path
            else:
                warn(f"discarding damaged sweep chunk {path}; recomputing it")
                path.unlink(missing_ok=True)

    def _manifest(self, manifest: Path, warn) -> str | None:
        """The stored fingerprint; None (after removing its chunks) for a damaged manifest."""
        if not manifest.exists():
            return None
        try:
            return str(json.loads(manifest.read_bytes())["fingerprint"])
        except (ValueError, KeyError, TypeError) as exc:
            warn(f"discarding damaged sweep manifest {manifest} ({type(exc).__name__}); "
                 "recomputing its chunks")
            for path in self.root.glob("chunk-*.nc"):
                path.unlink(missing_ok=True)
            manifest.unlink()
            return None

    def path(self, index: int) -> Path:
        return self._paths[index]

    def has(self, index: int) -> bool:
        return index in self._paths

    def put(self, index: int, data: bytes) -> None:
        path = self.root / f"chunk-{index:06d}-{_digest(data)}.nc"
        self._write(path, data)
        self._paths[index] = path


def _digest(data: bytes) -> str:
    """The part of a chunk's SHA-256 that its file name carries."""
    return hashlib.sha256(data).hexdigest()[:32]


def _single_threaded_blas() -> None:
    """Limit this process's BLAS and OpenMP pools to one thread."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _exit_with(pid: int) -> None:
    """Block until process ``pid`` has ended, then end this process."""
    try:
        fd = os.pidfd_open(pid)  # readable once the process has exited
        select.select([fd], [], [])
    except (AttributeError, OSError):  # no pidfd (or the process is gone): poll
        while process_alive(pid):
            time.sleep(0.5)
    os._exit(1)


def pool_worker_init(parent_pid: int) -> None:
    """Pool worker initializer: single-threaded BLAS, and end with the sweep's process."""
    _single_threaded_blas()
    threading.Thread(target=_exit_with, args=(parent_pid,), daemon=True,
                     name="arcsec-parent-watch").start()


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

    def close(self, idle: bool = True) -> None:
        """Nothing to release."""


#: Pools kept for the life of this process, by (workers, preloaded module): later
#: sweeps reuse the running workers instead of starting new ones.
_POOLS: dict[tuple[int, str], ProcessPoolExecutor] = {}


class _LocalPool:
    """A process pool, reused by every sweep of this process; a dead worker breaks it, and
    it is started afresh.

    Workers fork from a fork server, a clean single-threaded process started
    once per session with ``preload`` (the chunk function's module) imported,
    so restarts take milliseconds; a sweep that ends normally leaves the pool
    running for the next one.
    """

    broken_errors = (BrokenProcessPool,)

    def __init__(self, workers: int | None, preload: str):
        self.capacity = workers or os.cpu_count() or 1
        self._key = (self.capacity, preload)
        self._context = get_context("forkserver")
        self._context.set_forkserver_preload([preload])
        self._pool = _POOLS.get(self._key) or self._start()

    def _start(self) -> ProcessPoolExecutor:
        pool = ProcessPoolExecutor(self.capacity, mp_context=self._context,
                                   initializer=pool_worker_init, initargs=(os.getpid(),))
        _POOLS[self._key] = pool
        return pool

    def submit(self, fn, chunk) -> Future:
        try:
            return self._pool.submit(fn, chunk)
        except BrokenProcessPool:  # broke while idle, between two sweeps
            self.restart()
            return self._pool.submit(fn, chunk)

    def wait_any(self, futures):
        return wait(futures, return_when=FIRST_COMPLETED).done

    def restart(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._start()

    def close(self, idle: bool = True) -> None:
        """Keep an ``idle`` pool for the next sweep; shut down one with work left."""
        if not idle:
            _POOLS.pop(self._key, None)
            self._pool.shutdown(wait=True, cancel_futures=True)


def shutdown_pools() -> None:
    """Shut down the process pools kept for later sweeps (a process that ends while one is
    kept waits for its idle workers: the report's worker processes call this after each
    study)."""
    while _POOLS:
        _, pool = _POOLS.popitem()
        pool.shutdown(wait=True, cancel_futures=True)


class _NoWorkers(RuntimeError):
    """The cluster has had no worker for the timeout."""


class _Dask:
    """A ``distributed.Client`` on an existing cluster; two tasks in flight per worker thread.

    The workers present import ``preload`` (the chunk function's module) on
    connection, together, so no chunk waits for an import.

    Waiting stops with :class:`_NoWorkers` once the cluster has had no worker for
    ``worker_timeout_s`` seconds.
    """

    broken_errors: tuple = ()

    def __init__(self, scheduler, worker_timeout_s: float, preload: str):
        if not scheduler:
            raise ValueError("the dask executor needs a scheduler address (--scheduler "
                             "tcp://HOST:PORT) or a cluster")
        import importlib

        from distributed import Client

        self.timeout_s = worker_timeout_s
        self._client = Client(scheduler, timeout=f"{worker_timeout_s}s")
        self.address = self._client.scheduler.address
        self.capacity = 2 * max(sum(self._client.nthreads().values()), 1)
        # every worker imports the chunk module now, all at once, not on its first chunk
        self._client.run(importlib.import_module, preload)

    def submit(self, fn, chunk):
        return self._client.submit(fn, chunk, pure=False)

    def wait_any(self, futures):
        from distributed import wait as dask_wait

        poll_s = min(1.0, self.timeout_s / 4)
        since = None
        while True:
            try:
                return dask_wait(futures, timeout=poll_s, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                pass
            if self._client.nthreads():
                since = None
            elif since is None:
                since = time.monotonic()
            elif time.monotonic() - since >= self.timeout_s:
                raise _NoWorkers(f"no Dask worker at {self.address} for "
                                 f"{self.timeout_s:g} s")

    def restart(self) -> None:
        """Dask reschedules lost tasks itself."""

    def close(self, idle: bool = True) -> None:
        self._client.close()


def _outcome(fut):
    """A finished future's result, or the exception it raised."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - sorted out by the caller
        return exc


def _backend(executor: str, scheduler, workers: int | None, fn: Callable,
             worker_timeout_s: float):
    if executor == "local":
        return _LocalPool(workers, fn.__module__)
    if executor == "dask":
        return _Dask(scheduler, worker_timeout_s, fn.__module__)
    if executor == "serial":
        return _Serial()
    raise ValueError(f"unknown executor '{executor}' (have: {', '.join(EXECUTORS)})")


def run_chunks(fn: Callable[[Chunk], Any], chunks: Sequence[Chunk], *, executor: str = "local",
               scheduler=None, workers: int | None = None, store_dir: str | Path,
               progress: bool = True, retries: int = 2, identity: str = "",
               worker_timeout_s: float = DASK_WORKER_TIMEOUT_S) -> list[Path]:
    """Evaluate and store every chunk not yet in ``store_dir``; the chunk files in chunk order.

    ``workers`` sizes the local pool (default: one per core); ``scheduler`` is
    the Dask scheduler address or cluster; ``retries`` bounds the re-runs of a
    failing chunk; ``identity`` enters the store fingerprint; a Dask sweep
    whose cluster has no worker for ``worker_timeout_s`` seconds raises
    :class:`SweepStalled`.
    """
    from threadpoolctl import threadpool_limits
    from tqdm import tqdm

    store = _Store(Path(store_dir), fingerprint(fn, chunks, identity), len(chunks))
    todo = deque(c for c in chunks if not store.has(c.index))
    attempts: dict[int, int] = {}
    failure: ChunkFailed | None = None
    bar = tqdm(total=len(chunks), initial=len(chunks) - len(todo), desc="chunks",
               leave=False, disable=None if progress else True)
    backend = _backend(executor, scheduler, workers, fn, worker_timeout_s) if todo else None

    def failed(chunk: Chunk, exc: BaseException) -> None:
        nonlocal failure
        attempts[chunk.index] = attempts.get(chunk.index, 0) + 1
        if attempts[chunk.index] > retries:
            failure = failure or ChunkFailed(chunk.index, attempts[chunk.index], exc)
        else:
            todo.appendleft(chunk)

    running: dict[Any, Chunk] = {}

    task = functools.partial(_evaluate_encoded, fn)

    def refill() -> None:
        while todo and failure is None and len(running) < backend.capacity:
            chunk = todo.popleft()
            running[backend.submit(task, chunk)] = chunk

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
                        store.put(chunk.index, out)
                        bar.update()
                    except Exception as exc:  # noqa: BLE001 - retried, then reported
                        failed(chunk, exc)
            refill()
    except _NoWorkers as exc:
        stored = sum(store.has(c.index) for c in chunks)
        raise SweepStalled(f"{exc}; {stored} of {len(chunks)} chunks are stored in "
                           f"{store.root}, rerun to resume") from None
    finally:
        limits.restore_original_limits()
        bar.close()
        if backend is not None:
            backend.close(idle=not running)
    if failure is not None:
        raise failure from failure.cause
    return [store.path(c.index) for c in chunks]
