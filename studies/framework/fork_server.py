"""The fork server that study and sweep worker processes fork from.

Worker processes of :func:`studies.framework.schedule.run_studies` (and of the
local sweep pool, :mod:`studies.framework.sweep_exec`, in the same session)
fork from one fork server per session: a clean single-threaded process that
imported the study registry once. :func:`start_fork_server` starts it at
once, so that its imports (several seconds) run beside the caller's own
instead of after them.
"""

from __future__ import annotations

from multiprocessing import forkserver

#: Module the fork server imports before it forks workers.
PRELOAD = "arcsec.studies.registry"


def start_fork_server() -> None:
    """Start this session's fork server with :data:`PRELOAD` imported (no-op if running)."""
    forkserver.set_forkserver_preload([PRELOAD])
    forkserver.ensure_running()
