"""Parallel efficiency of chunked sweeps: 2 local pool workers and a 2-worker Dask cluster.

The same payload-sensitivity chunks (24 telescopes per IPS option, 2 per
chunk: 36 chunks, 72 designs) run in one process, on the local pool with 2
workers and on a Dask ``LocalCluster`` of 2 single-threaded worker processes
on 127.0.0.1 (set up for CPU-bound tasks, :func:`timing.compute_cluster`). Pool
and cluster are started and warmed by a short sweep first; their workers are
then reused by every chunk and by the timed sweeps, so the start-up is paid
once and reported on its own. The three runs are repeated :data:`ROUNDS` times,
interleaved, and each keeps its best time. Each parallel run must store files
bit-identical to the one-process run.

Speed-up = one-process time / parallel time in the same run; parallel
efficiency = speed-up / 2 workers. Targets on a quiet machine: speed-up
>= 1.7 (efficiency >= 0.85) on the pool and >= 1.6 (0.80) on Dask. The load
average is printed beside: on a shared machine the speed-up is a lower bound.
"""

from __future__ import annotations

import math
import os
import tempfile
import time

from timing import compute_cluster

from arcsec.studies.framework.sweep_exec import run_chunks
from arcsec.studies.ips import payload_sensitivity as ps
from arcsec.studies.ips.payload_metrics import evaluate_chunk

SWEEP = ps.Config(n_per_option=24, chunk_size=2)
WORKERS = 2
#: Interleaved repeats of the three runs; each executor's best time is kept.
ROUNDS = 2
TARGETS = {"local": 1.7, "dask": 1.6}


def _timed(chunks, **executor) -> tuple[float, list[bytes]]:
    """Wall time (s) of one sweep into a fresh store, and the stored chunk bytes."""
    with tempfile.TemporaryDirectory() as store:
        start = time.perf_counter()
        paths = run_chunks(evaluate_chunk, chunks, store_dir=store, progress=False, **executor)
        return time.perf_counter() - start, [p.read_bytes() for p in paths]


def cases() -> list[dict]:
    chunks = ps.sweep_chunks(SWEEP)
    designs = SWEEP.n_per_option * 3
    warm = chunks[:WORKERS]
    runs = {"serial": {"executor": "serial"},
            "local": {"executor": "local", "workers": WORKERS}}
    startup, best, stored = {}, {}, {}
    start = time.perf_counter()
    _timed(warm, **runs["local"])
    startup["local"] = time.perf_counter() - start
    start = time.perf_counter()
    with compute_cluster(WORKERS) as cluster:
        runs["dask"] = {"executor": "dask", "scheduler": cluster}
        _timed(warm, **runs["dask"])
        startup["dask"] = time.perf_counter() - start
        for _ in range(ROUNDS):  # interleaved, so a busy minute hits every executor alike
            for name, executor in runs.items():
                t, files = _timed(chunks, **executor)
                best[name] = min(best.get(name, math.inf), t)
                stored.setdefault(name, files)
    t_serial, reference = best["serial"], stored["serial"]
    timed = {name: (best[name], stored[name]) for name in ("local", "dask")}
    load = os.getloadavg()[0]
    rows = []
    for name, label in (("local", "local pool"), ("dask", "Dask LocalCluster")):
        t, stored = timed[name]
        speedup = t_serial / t
        rows.append({
            "benchmark": "parallel efficiency", "case": f"{designs} designs, {label}, "
                                                        f"{WORKERS} workers",
            "arcsec_s": t, "baseline": "one process (serial)", "baseline_s": t_serial,
            "accuracy": f"bit-identical to serial: {stored == reference}",
            "note": f"parallel efficiency {speedup / WORKERS:.2f} (speed-up {speedup:.2f}x, "
                    f"target >= {TARGETS[name]}x on a quiet machine); start-up and warm-up "
                    f"{startup[name]:.1f} s, paid once; load average {load:.1f} on "
                    f"{os.cpu_count()} cores"})
    return rows

