"""Run many studies at once: each in a worker process, in dependency order.

:func:`run_studies` is what ``arcsec report`` runs. Studies go to a pool of
worker processes (one per core), each started once its dependencies
(``DEPENDS``) that are part of the run have finished, so a dependent study
reads their results from the on-disk cache instead of computing them again.
Ready studies start longest chain first: a study's time (when it last ran on
this machine, :func:`studies.framework.cache.last_seconds`, else its typical
time, :data:`TYPICAL_SECONDS`) plus the longest chain of studies that wait for
it, then in registry order.

A study with its own sweep executor (a ``Config.executor`` field, such as
``payload-sensitivity``) already spreads over every core, so it runs in this
process while the pool is idle, never beside pooled studies (that would put
more processes than cores to work). Workers use the caller's cache folder and
replacing parameter files (:func:`plants.registry.replacing_params`) and write
progress as labelled lines (:func:`studies.framework.progress.label_lines`);
every outcome, failure or not, comes back in the order of ``names``. Results
do not depend on the schedule: each study is the same computation wherever it
runs.
"""

from __future__ import annotations

import contextlib
import os
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context

from arcsec.plants.registry import replacement_files
from arcsec.studies.framework import cache, fork_server
from arcsec.studies.framework.runner import StudyOutcome, cached_outcome, run_named
from arcsec.studies.registry import STUDIES


def has_own_executor(name: str) -> bool:
    """Whether study ``name`` runs its sweeps on its own pool (a ``Config.executor``)."""
    return hasattr(STUDIES[name].Config(), "executor")


def dependencies(name: str) -> tuple[str, ...]:
    """The studies study ``name`` reads (its ``DEPENDS``; none when it declares none)."""
    return tuple(getattr(STUDIES[name], "DEPENDS", ()))


def _run_in_worker(name: str, cache_folder: str | None,
                   replacements: tuple[str, ...]) -> StudyOutcome:
    """Run ``name`` in a pool worker with the caller's cache folder and replacing parameter
    files (workers fork from a server started once, whose state may be older than the
    caller's); its figures come back as the SVG, caption parts and PNG the cache stores
    (:func:`_as_stored`)."""
    from arcsec.plants.registry import replacing_params
    from arcsec.studies.framework import progress
    from arcsec.studies.framework.sweep_exec import shutdown_pools

    if cache_folder is None:
        os.environ.pop(cache.ENV, None)
    else:
        os.environ[cache.ENV] = cache_folder
    progress.label_lines(name)
    try:
        with contextlib.ExitStack() as files:
            for path in replacements:
                files.enter_context(replacing_params(path))
            return _as_stored(run_named(name, use_cache=True))
    finally:
        shutdown_pools()  # a dependency's sweep pool, started here, would keep us from ending


def _as_stored(outcome: StudyOutcome) -> StudyOutcome:
    """``outcome`` with each figure as a :class:`StoredFigure`: a matplotlib figure sent to
    another process is drawn again there, and a layout engine can move its axes slightly
    on a redraw, so the report page (and the key of its rendered PDF) would differ from
    the one drawn from the cache."""
    from arcsec.studies.framework.figures import (
        StoredFigure,
        caption_parts,
        figure_png,
        figure_svg,
    )

    if outcome.result is not None:
        outcome.result.figures = {
            key: StoredFigure(figure_svg(fig), caption_parts(fig), figure_png(fig))
            for key, fig in outcome.result.figures.items()}
    return outcome


#: Seconds each study took in one process on the 2-core reference machine (stop 20;
#: payload-sensitivity: wall time on its own 2-worker pool): the order of a run on a
#: machine that has not run the study yet, nothing else. A study's own last time here
#: (:func:`studies.framework.cache.last_seconds`) replaces it.
TYPICAL_SECONDS = {
    "plant-checks": 0.4, "gain-functions": 0.0, "crew-spectrum": 0.4, "calibration": 2.2,
    "iog-look-angle": 2.7, "iog-suspension": 0.7, "iog-moment-arm": 1.0,
    "iog-two-body-stability": 0.4, "iog-six-body-90": 0.0, "sepb-cm-offset": 1.9,
    "fp-pointing": 1.5, "flex-single-axis": 1.2, "flex-table-4-1": 3.5, "flex-codesign": 8.8,
    "iog-slewing": 21.7, "leveling-mechanism": 7.2, "spinup-errors": 3.2,
    "payload-sensitivity": 18.6, "sensor-noise": 3.5, "sampling-quantisation": 9.8,
    "friction-wire": 7.8, "pointing-budget": 8.8, "calibration-validation": 12.3,
    "ocr-readings": 1.3, "sizing": 18.5, "ips-trade": 0.0}


def _priority(names: Sequence[str]) -> dict[str, tuple]:
    """Sort key per study: longest chain first, then registry order.

    A study's chain is its own time (s: its last run here, else :data:`TYPICAL_SECONDS`,
    else 0) plus the longest chain of the studies in ``names`` that read it, so a short
    study that a long one waits for starts early (critical-path list scheduling)."""
    own = {n: s if (s := cache.last_seconds(n)) is not None else TYPICAL_SECONDS.get(n, 0.0)
           for n in names}
    readers = {n: [m for m in names if n in dependencies(m)] for n in names}
    chain: dict[str, float] = {}

    def length(n: str) -> float:
        if n not in chain:
            chain[n] = own[n] + max((length(m) for m in readers[n]), default=0.0)
        return chain[n]

    return {n: (-length(n), i) for i, n in enumerate(names)}


def run_studies(names: Sequence[str], on_done: Callable[[StudyOutcome], None] | None = None,
                workers: int | None = None) -> list[StudyOutcome]:
    """Run the studies ``names`` (with the on-disk cache) and return their outcomes.

    Parameters
    ----------
    names : sequence of str
        Registered study names; their outcomes come back in this order.
    on_done : callable, optional
        Called with each :class:`StudyOutcome` as soon as it is known.
    workers : int, optional
        Worker processes (default: one per core); 1 runs every study in this process.

    Returns
    -------
    list of StudyOutcome
        One per name: the result, or the error that stopped the study.
    """
    names = list(names)
    report = on_done or (lambda _outcome: None)
    capacity = workers or os.cpu_count() or 1
    done: dict[str, StudyOutcome] = {}

    def finish(outcome: StudyOutcome) -> None:
        done[outcome.name] = outcome
        report(outcome)

    for name in names:  # results already cached need no worker
        if (hit := cached_outcome(name)) is not None:
            finish(hit)
    todo = [n for n in names if n not in done]
    if capacity <= 1 or len(todo) <= 1:
        for name in todo:
            finish(run_named(name, use_cache=True))
        return [done[n] for n in names]

    from arcsec.studies.framework.sweep_exec import pool_worker_init

    in_run = set(todo)
    priority = _priority(todo)
    waiting = sorted(todo, key=priority.__getitem__)

    def ready(name: str) -> bool:
        return all(d in done or d not in in_run for d in dependencies(name))

    replacements = tuple(str(p) for p in replacement_files().values())
    fork_server.start_fork_server()  # already running when `arcsec report` started it
    context = get_context("forkserver")

    def new_pool() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(capacity, mp_context=context, initializer=pool_worker_init,
                                   initargs=(os.getpid(),))

    pool, running = new_pool(), {}
    try:
        while waiting or running:
            for name in [n for n in waiting if ready(n) and not has_own_executor(n)]:
                if len(running) >= capacity:
                    break
                waiting.remove(name)
                running[pool.submit(_run_in_worker, name, os.environ.get(cache.ENV),
                                    replacements)] = name
            if not running:  # the pool is idle: a study with its own executor, here
                name = next((n for n in waiting if ready(n)), waiting[0])
                waiting.remove(name)
                finish(run_named(name, use_cache=True))
                continue
            broken = None
            for future in wait(running, return_when=FIRST_COMPLETED).done:
                name = running.pop(future)
                try:
                    finish(future.result())
                except Exception as exc:  # noqa: BLE001 - a lost worker fails its study only
                    detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
                    finish(StudyOutcome(name, None, f"worker process failed: {detail}"))
                    broken = detail if isinstance(exc, BrokenProcessPool) else broken
            if broken is not None:  # the studies still running in the pool are lost too
                for other in running.values():
                    finish(StudyOutcome(other, None, f"worker pool broke while it ran: {broken}"))
                running.clear()
                pool.shutdown(wait=True, cancel_futures=True)
                pool = new_pool()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return [done[n] for n in names]
