"""Wall-clock timing shared by the benchmarks: best of a few repeats (s), and the floor.

On a shared machine a short call (one ``eigvals``, under a millisecond) is far
more likely to land in a quiet moment than a long one, so a best-of floor of
single calls is biased low against a best-of operation. :func:`ratio_to_floor`
therefore times the floor over stretches about as long as the operation it is
compared with, so both see the same load; and since the speed of this VM drifts
by up to 1.6x over minutes (other tenants), it times the operation and those
floor stretches in alternation, so a slow spell hits both rather than one.
"""

from __future__ import annotations

import contextlib
import time


def best_of(fn, repeats: int = 3):
    """Run ``fn`` ``repeats`` times; return (best wall time in s, last result)."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def ratio_to_floor(fn, floor_fn, repeats: int = 3, cap_s: float = 2.0):
    """Best times of ``fn`` and of the floor, measured in alternation.

    Parameters
    ----------
    fn : callable
        The operation.
    floor_fn : callable
        One floor call (e.g. one ``eigvals``), timed in batches about as long as ``fn``
        (at most ``cap_s`` s).
    repeats : int, optional
        Rounds of (``fn``, floor batch).
    cap_s : float, optional
        Longest floor batch (s).

    Returns
    -------
    tuple
        ``(best time of fn (s), best floor time per call (s), last result of fn)``.
    """
    single, _ = best_of(floor_fn, repeats=3)
    t0 = time.perf_counter()
    out = fn()
    calls = max(1, round(min(time.perf_counter() - t0, cap_s) / max(single, 1e-9)))

    def batch():
        for _ in range(calls):
            floor_fn()

    best_fn, best_floor = float("inf"), float("inf")
    for _ in range(repeats):
        t, out = best_of(fn, 1)
        best_fn = min(best_fn, t)
        best_floor = min(best_floor, best_of(batch, 1)[0] / calls)
    return best_fn, best_floor, out


#: Dask settings for CPU-bound chunks (each also an environment variable, e.g.
#: ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False``, for a cluster started by hand):
#: the statistical profiler samples the task thread's stack every 10 ms and the event
#: loop's watchdog ticks every 20 ms, each taking the GIL from the task; the system and
#: memory monitors poll psutil twice a second; distributed's nanny sets glibc's
#: ``MALLOC_TRIM_THRESHOLD_`` to 64 kB, so freed numpy temporaries go back to the
#: operating system and are faulted in again on the next allocation.
COMPUTE_SETTINGS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "5s",
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": 2 ** 30,
}


@contextlib.contextmanager
def compute_cluster(workers: int):
    """A Dask ``LocalCluster`` of ``workers`` single-threaded worker processes on 127.0.0.1,
    set up for CPU-bound tasks (:data:`COMPUTE_SETTINGS`)."""
    import dask
    from distributed import LocalCluster

    with (dask.config.set(COMPUTE_SETTINGS),
          LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                       host="127.0.0.1", dashboard_address=None) as cluster):
        yield cluster
