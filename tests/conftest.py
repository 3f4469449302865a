"""Shared fixtures: the built-in plants and a helper to write modified parameter files."""

from __future__ import annotations

import contextlib
import fcntl
import os
import pathlib
from collections.abc import Mapping

import pytest

from arcsec.plants.registry import PARAMS_DIR


@pytest.fixture(scope="session", autouse=True)
def hermetic_cache(tmp_path_factory):
    """The session's result cache and sweep stores, and hypothesis's example database,
    live under pytest's temporary folder (session scope, so the shared ``outcomes`` run
    uses it too), never in the checkout or the user's cache; CLI subprocesses inherit it."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ARCSEC_CACHE_DIR", str(tmp_path_factory.mktemp("arcsec-cache")))
        mp.setenv("HYPOTHESIS_STORAGE_DIRECTORY", str(tmp_path_factory.mktemp("hypothesis")))
        yield


@pytest.fixture
def param_file(tmp_path):
    """Return ``make(name, edit)``: a copy of a built-in file with ``edit(text) -> text``."""

    def make(name: str, edit) -> pathlib.Path:
        text = (PARAMS_DIR / name).read_text()
        new = edit(text)
        assert new != text, "the edit changed nothing"
        path = tmp_path / name
        path.write_text(new)
        return path

    return make


class LazyOutcomes(Mapping):
    """Study name -> outcome of its default-config run, computed on first use only.

    A test file that reads one study runs that study (and what it depends on), not
    all of them. Results go through the on-disk cache in one folder shared by every
    pytest-xdist worker of the run, so each study is computed once per run.
    """

    def __init__(self, cache_dir: pathlib.Path):
        self._cache_dir = cache_dir
        self._done: dict = {}

    def __getitem__(self, name: str):
        from arcsec.studies.framework.runner import run_named
        from arcsec.studies.framework.schedule import dependencies
        from arcsec.studies.registry import STUDIES

        if name not in STUDIES:
            raise KeyError(name)
        if name not in self._done:
            for dep in dependencies(name):
                self[dep]  # under its own lock: a worker computing it is waited for, not repeated
            lock = self._cache_dir / f"{name}.lock"
            with open(lock, "w") as fh, _env("ARCSEC_CACHE_DIR", str(self._cache_dir)):
                fcntl.flock(fh, fcntl.LOCK_EX)  # another worker computing it: wait, then hit
                self._done[name] = run_named(name, REDUCED.get(name), use_cache=True)
        return self._done[name]

    def __iter__(self):
        from arcsec.studies.registry import STUDIES

        return iter(STUDIES)

    def __len__(self):
        from arcsec.studies.registry import STUDIES

        return len(STUDIES)


@contextlib.contextmanager
def _env(key: str, value: str):
    old = os.environ.get(key)
    os.environ[key] = value
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = old


@pytest.fixture(scope="session")
def study_cache_dir(tmp_path_factory) -> pathlib.Path:
    """One study-result cache for the whole run, shared by the pytest-xdist workers."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    folder = root / "study-cache"
    folder.mkdir(exist_ok=True)
    return folder


@pytest.fixture(scope="session")
def outcomes(study_cache_dir):
    """Every registered study's default-config outcome, each run when a test first reads it."""
    return LazyOutcomes(study_cache_dir)


@pytest.fixture
def fresh_runs(monkeypatch):
    """Forget the results kept by earlier runs in this process (so ``run_named`` recomputes)."""
    from arcsec.studies.framework import runner

    monkeypatch.setattr(runner, "_SESSION", {})


#: Studies whose default size is for the report; the tests run a smaller sample.
REDUCED = {"payload-sensitivity": {"n_per_option": "30"},
           "ips-trade": {"payload_samples_per_option": "30"}}


def study_result(outcomes, name: str):
    """The default-config result of study ``name`` from the shared run (fails on its error)."""
    outcome = outcomes[name]
    assert outcome.error is None, f"{name}: {outcome.error}"
    return outcome.result
