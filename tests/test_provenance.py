"""Seed comparisons only on the seed's own files; fitted items are never 'reproduced'."""

from __future__ import annotations

import dataclasses
import hashlib

import pytest

from arcsec.plants.registry import PARAMS_DIR, param_files_in_use, replacing_params
from arcsec.studies import calibration_targets
from arcsec.studies.framework import provenance
from arcsec.studies.framework.base import (
    DEVIATES,
    FITTED,
    REPRODUCED,
    UNEXPLAINED,
    SeedComparison,
    StudyResult,
)
from arcsec.studies.framework.runner import _labelled, run_named


def test_recorded_seed_digests_are_the_built_in_files():
    files = param_files_in_use()
    for kind, digest in provenance.seed_digests().items():
        assert hashlib.sha256(files[kind].read_bytes()).hexdigest() == digest, kind


def test_out_of_tolerance_comparison_is_unexplained_not_an_error():
    c = SeedComparison("x", 1.0, 2.0, "-", 0.01, "test")
    assert c.status == UNEXPLAINED
    with pytest.raises(ValueError, match="needs a note"):
        SeedComparison("x", 1.0, 2.0, "-", 0.01, "test", status=DEVIATES)
    with pytest.raises(ValueError, match="needs a note"):
        SeedComparison("x", 1.0, 1.0, "-", 0.01, "test", status=FITTED)


@pytest.mark.parametrize("study, item", [(s, i) for s, items in
                                         calibration_targets.COMPARISONS.items() for i in items])
def test_a_calibration_target_is_always_labelled_fitted(study, item):
    result = StudyResult(study, "t", (), {})
    result.comparisons.append(SeedComparison(item, 1.0, 1.0, "-", 0.1, "test",
                                             status=REPRODUCED))
    (c,) = _labelled(result).comparisons
    assert c.status == FITTED and "calibration target" in c.note and c.rel_dev == 0.0


def test_every_declared_target_is_a_real_comparison(outcomes):
    for study, items in calibration_targets.COMPARISONS.items():
        have = {c.item: c.status for c in outcomes[study].result.comparisons}
        for item in items:
            assert have.get(item) == FITTED, (study, item, have.get(item))


def test_a_perturbed_system_runs_without_seed_comparisons(tmp_path, fresh_runs):
    """The issue's example: suspension x0.8 used to stop the two-body study on eq (44)."""
    text = (PARAMS_DIR / "iog_two_body.toml").read_text()
    path = tmp_path / "soft.toml"
    path.write_text(text.replace("value = [2.5e3, 2.5e3, 2.5e3]", "value = [2.0e3, 2.0e3, 2.0e3]"))
    with replacing_params(path):
        outcome = run_named("iog-two-body-stability")
    assert outcome.error is None, outcome.error
    r = outcome.result
    assert r.comparisons == []
    assert any("not the seed's own" in n and str(path) in n for n in r.notes)
    assert r.param_files["two-body"] == {
        "path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
    seed = run_named("iog-two-body-stability").result
    assert seed.comparisons and seed.param_files["two-body"]["path"].endswith("iog_two_body.toml")
    assert r.tables.keys() == seed.tables.keys()


def test_register_entries_are_unique_and_valid():
    from arcsec.studies.framework import register
    from arcsec.studies.framework.base import STATUSES

    for (study, item), entry in register.entries().items():
        assert entry.kind in STATUSES and entry.kind != UNEXPLAINED, (study, item)
        assert entry.tolerance >= 0 and entry.tolerance_basis and entry.why, (study, item)


@pytest.mark.parametrize("kind", ["consistency", "derived reference", "fitted"])
def test_register_never_counts_a_non_prediction_as_reproduced(kind):
    from arcsec.studies.framework import register

    entry = next(e for e in register.entries().values() if e.kind == kind)
    c = SeedComparison(entry.item, 2.0, 2.0, "-", 0.5, "test", status=REPRODUCED)
    out = register.classified(entry.study, c)
    assert out.status == kind and out.tolerance == entry.tolerance and out.note


def test_register_rejudges_a_prediction_at_its_tolerance():
    from arcsec.studies.framework import register

    entry = next(e for e in register.entries().values()
                 if e.kind == REPRODUCED and e.tolerance > 0)
    off = SeedComparison(entry.item, 1.0, 1.0 + 2 * entry.tolerance, "-", 1.0, "test")
    assert register.classified(entry.study, off).status == UNEXPLAINED
    explained = dataclasses.replace(off, note="why", status=DEVIATES)
    assert register.classified(entry.study, explained).status == DEVIATES
    on = SeedComparison(entry.item, 1.0, 1.0 + entry.tolerance / 2, "-", 0.0, "test",
                        status=DEVIATES, note="x")
    assert register.classified(entry.study, on).status == REPRODUCED


@pytest.mark.slow
def test_every_comparison_has_a_register_entry_or_states_its_tolerance(outcomes):
    from arcsec.studies.framework import register

    listed = register.entries()
    seen = set()
    for name, outcome in outcomes.items():
        for c in outcome.result.comparisons:
            seen.add((name, c.item))
            assert (name, c.item) in listed or c.tolerance_basis, (name, c.item)
    stale = set(listed) - seen
    assert not stale, sorted(stale)


def test_scoreboard_counts_by_seed_and_status():
    from arcsec.studies.framework.scoreboard import counts

    a = StudyResult("a", "t", ("seed000:H1",), {})
    a.comparisons += [SeedComparison("x", 1, 1, "-", 0.1, "s"),
                      SeedComparison("y", 1, 1, "-", 0.1, "s", status=FITTED, note="n")]
    b = StudyResult("b", "t", ("seed002:Table 1",), {})
    b.comparisons += [SeedComparison("z", 1, 3, "-", 0.1, "s", status=DEVIATES, note="n")]
    table = counts([a, b])
    assert table.loc["seed000", REPRODUCED] == 1 and table.loc["seed000", FITTED] == 1
    assert table.loc["seed002", DEVIATES] == 1 and table.loc["seed002", REPRODUCED] == 0
    assert table.loc["all", "total"] == 3 and list(table.columns)[-1] == "total"


@pytest.mark.slow
def test_readme_scoreboard_is_the_current_one(outcomes):
    from pathlib import Path

    from arcsec.studies.framework.scoreboard import counts, markdown

    table = counts(o.result for o in outcomes.values() if o.result is not None)
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert markdown(table) in readme, markdown(table)
