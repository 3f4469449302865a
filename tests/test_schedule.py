"""The report's study scheduler: parallel runs equal serial ones, in order, dependencies first."""

from __future__ import annotations

import pytest

from arcsec.cli import main
from arcsec.studies.framework import cache, runner, schedule
from arcsec.studies.framework.runner import outcome_json
from arcsec.studies.registry import STUDIES

CHEAP = ["plant-checks", "gain-functions", "crew-spectrum"]


def test_two_workers_give_the_serial_results_in_the_given_order(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "_SESSION", {})  # results other tests computed in this process
    seen = []
    monkeypatch.setenv(cache.ENV, str(tmp_path / "parallel"))
    parallel = schedule.run_studies(CHEAP, seen.append, workers=2)
    monkeypatch.setenv(cache.ENV, str(tmp_path / "serial"))
    monkeypatch.setattr(runner, "_SESSION", {})
    serial = schedule.run_studies(CHEAP, workers=1)
    assert [o.name for o in parallel] == CHEAP == [o.name for o in serial]
    assert sorted(o.name for o in seen) == sorted(CHEAP)
    assert all(o.result is not None for o in parallel)
    assert [outcome_json(o) for o in parallel] == [outcome_json(o) for o in serial]
    # the workers used the caller's cache folder (not the fork server's), and timed each study
    monkeypatch.setenv(cache.ENV, str(tmp_path / "parallel"))
    assert all(cache.last_seconds(n) >= 0 for n in CHEAP)
    assert len(list((tmp_path / "parallel" / "results").iterdir())) == len(CHEAP)
    # the report page of a study run in a worker is that of its cache entry (figures too)
    from arcsec.reports.render import render_html
    monkeypatch.setattr(runner, "_SESSION", {})
    stored = [runner.cached_outcome(n) for n in CHEAP]
    assert render_html(parallel, raster=True) == render_html(stored, raster=True)


def test_dependencies_and_own_executors_are_read_from_the_study_modules():
    assert schedule.dependencies("calibration-validation") == ("calibration",)
    assert schedule.dependencies("plant-checks") == ()
    assert schedule.has_own_executor("payload-sensitivity")
    assert not schedule.has_own_executor("sizing")
    for name in STUDIES:  # the registry order already puts every dependency first
        assert all(list(STUDIES).index(d) < list(STUDIES).index(name)
                   for d in schedule.dependencies(name))


def test_priority_is_the_longest_chain_first(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.ENV, str(tmp_path))
    names = ["plant-checks", "calibration", "calibration-validation", "gain-functions"]
    assert set(schedule.TYPICAL_SECONDS) == set(STUDIES)
    order = sorted(names, key=schedule._priority(names).__getitem__)
    # typical times: the short calibration first, because the long validation waits for it
    assert order == ["calibration", "calibration-validation", "plant-checks", "gain-functions"]
    cache.record_seconds("gain-functions", 50.0)  # this machine's own times replace them
    cache.record_seconds("calibration-validation", 1.0)
    order = sorted(names, key=schedule._priority(names).__getitem__)
    assert order == ["gain-functions", "calibration", "calibration-validation", "plant-checks"]


@pytest.mark.parametrize("jobs", ["0", "-1", "two"])
def test_report_jobs_must_be_a_positive_whole_number(jobs, capsys):
    with pytest.raises(SystemExit) as info:
        main(["report", "--jobs", jobs, "--studies", "plant-checks"])
    assert info.value.code == 2
    assert "--jobs" in capsys.readouterr().err


def test_workers_read_the_callers_replacing_parameter_files(tmp_path, monkeypatch):
    from arcsec.plants.registry import PARAMS_DIR, replacing_params

    monkeypatch.setattr(runner, "_SESSION", {})
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    soft = tmp_path / "soft.toml"
    soft.write_text((PARAMS_DIR / "iog_two_body.toml").read_text().replace(
        "value = [2.5e3, 2.5e3, 2.5e3]", "value = [2.0e3, 2.0e3, 2.0e3]"))
    with replacing_params(soft):
        two_body, _ = schedule.run_studies(["iog-two-body-stability", "gain-functions"],
                                           workers=2)
    assert two_body.error is None, two_body.error
    assert two_body.result.param_files["two-body"]["path"] == str(soft)
    assert two_body.result.comparisons == []  # not the seed's files: no seed comparisons
