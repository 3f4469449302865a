"""Wall-clock timing shared by the benchmarks: best of a few repeats (s), and the floor.

On a shared machine a short call (one ``eigvals``, under a millisecond) is far
more likely to land in a quiet moment than a long one, so a best-of floor of
single calls is biased low against a best-of operation. :func:`floor_per_call`
therefore times the floor over stretches about as long as the operation it is
compared with, so both see the same load.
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


def floor_per_call(fn, match_s: float, repeats: int = 3) -> float:
    """Best per-call time (s) of ``fn`` run in batches lasting about ``match_s`` seconds."""
    single, _ = best_of(fn, repeats=3)
    calls = max(1, round(match_s / max(single, 1e-9)))

    def batch():
        for _ in range(calls):
            fn()

    return best_of(batch, repeats)[0] / calls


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
