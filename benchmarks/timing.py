"""Wall-clock timing shared by the benchmarks: best of a few repeats (s), and the floor.

On a shared machine a short call (one ``eigvals``, under a millisecond) is far
more likely to land in a quiet moment than a long one, so a best-of floor of
single calls is biased low against a best-of operation. :func:`floor_per_call`
therefore times the floor over stretches about as long as the operation it is
compared with, so both see the same load.
"""

from __future__ import annotations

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
