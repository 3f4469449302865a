"""Shared fixtures: the built-in plants and a helper to write modified parameter files."""

from __future__ import annotations

import pathlib

import pytest

from plants.registry import PARAMS_DIR


@pytest.fixture(scope="session", autouse=True)
def hermetic_cache(tmp_path_factory):
    """The session's result cache and sweep stores live under pytest's temporary folder
    (session scope, so the shared ``outcomes`` run uses it too), never in the checkout
    or the user's cache; CLI subprocesses inherit it."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ARCSEC_CACHE_DIR", str(tmp_path_factory.mktemp("arcsec-cache")))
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


@pytest.fixture(scope="session")
def outcomes():
    """Every registered study run once with its default config (shared by the tests)."""
    from studies.registry import STUDIES
    from studies.runner import run_named

    return {name: run_named(name, REDUCED.get(name)) for name in STUDIES}


@pytest.fixture
def fresh_runs(monkeypatch):
    """Forget the results kept by earlier runs in this process (so ``run_named`` recomputes)."""
    from studies import runner

    monkeypatch.setattr(runner, "_SESSION", {})


#: Studies whose default size is for the report; the tests run a smaller sample.
REDUCED = {"payload-sensitivity": {"n_per_option": "30"},
           "ips-trade": {"payload_samples_per_option": "30"}}


def study_result(outcomes, name: str):
    """The default-config result of study ``name`` from the shared run (fails on its error)."""
    outcome = outcomes[name]
    assert outcome.error is None, f"{name}: {outcome.error}"
    return outcome.result
