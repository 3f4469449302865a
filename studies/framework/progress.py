"""Progress of study sweeps on standard error: a bar on a terminal, timestamped lines otherwise.

On a terminal :func:`progress` draws a tqdm bar. When standard error is not a
terminal (a log file, CI, a pipe), it writes timestamped lines instead: one
when a loop starts, one at most every :data:`LINE_INTERVAL_S` seconds while it
runs and one when it ends, so a long run shows that it is alive.
:func:`status` writes one timestamped line (study started, finished).
"""

from __future__ import annotations

import sys
import time

#: Least time between two progress lines of one loop when not on a terminal (s).
LINE_INTERVAL_S = 10.0
#: Set by :func:`label_lines` in a process that shares standard error with others.
_LABEL: str | None = None


def label_lines(label: str) -> None:
    """Write lines, never a bar, each starting with ``label``: for a worker process that
    shares standard error with other studies (:mod:`studies.framework.schedule`)."""
    global _LABEL
    _LABEL = label


def _on_terminal() -> bool:
    return _LABEL is None and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()


def status(text: str) -> None:
    """Write ``HH:MM:SS text`` to standard error (after the label, if one is set)."""
    from arcsec.studies.framework.console import printable

    label = f"{_LABEL}: " if _LABEL else ""
    print(f"{time.strftime('%H:%M:%S')} {printable(label + text)}", file=sys.stderr,
          flush=True)


def progress(items, what: str):
    """Iterate ``items`` with a progress bar (or timestamped lines) labelled ``what``."""
    if _on_terminal():
        from tqdm import tqdm

        return tqdm(items, desc=what, leave=False)
    return _lines(items, what)


def _lines(items, what: str):
    total = len(items) if hasattr(items, "__len__") else None
    of = f"/{total}" if total is not None else ""
    status(f"{what}: 0{of}")
    last = time.monotonic()
    done = 0
    for item in items:
        yield item
        done += 1
        if time.monotonic() - last >= LINE_INTERVAL_S:
            status(f"{what}: {done}{of}")
            last = time.monotonic()
    status(f"{what}: {done}{of} done")
