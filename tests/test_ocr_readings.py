"""ocr-readings: every reading runs and gives its numbers; the favoured one follows the rule.

The scores and verdicts are recomputed here from the study's own table of
values (sum of squared log deviations, lowest favoured, clear at 2x), and a
few readings are checked against independent paths: the SEPB Table 2-2
reading against :func:`sepb_peak_arcsec`, the FP 8 Hz frequencies against
``sqrt(k / J3y) / 2 pi``.
"""

from __future__ import annotations

import math

import pytest
from conftest import study_result

from arcsec.plants.ips.loops import calibrated, sepb_peak_arcsec
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import CONSISTENCY
from arcsec.studies.ips import ocr_readings


@pytest.fixture(scope="module")
def result(outcomes):
    return study_result(outcomes, "ocr-readings")


def test_rule_on_given_scores():
    v = ocr_readings.verdict({"a": 0.3, "b": 0.1, "c": 0.25})
    assert (v["favoured"], v["runner_up"], v["clear"]) == ("b", "c", True)
    assert v["ratio"] == pytest.approx(2.5)
    assert not ocr_readings.verdict({"a": 1.0, "b": 1.9})["clear"]
    assert ocr_readings.score([ocr_readings.Value("x", math.e, 1.0),
                               ocr_readings.Value("B", 7.0)]) == pytest.approx(1.0)
    assert ocr_readings.score([ocr_readings.Value("x", math.inf, 1.0)]) == math.inf


def test_every_reading_runs_and_gives_its_numbers(result):
    values = result.tables["values"][1]
    readings = result.tables["readings"][1]
    wanted = {"sepb-lever-arms": 4, "crew-direction": 3, "crew-shape": 2, "eq-5-form": 3,
              "iog-r120z": 2, "two-body-kry": 2, "fp-8hz-stiffness": 3, "fp-gain-inertia": 4,
              "h16-45deg": 2}
    assert readings.groupby("ambiguity").size().to_dict() == wanted
    scored = values[values.seed.notna()]
    unstable = scored.reading == "gains on J1 + J2 + J3"
    assert (scored[~unstable].ours > 0).all() and scored[~unstable].ours.map(math.isfinite).all()
    assert scored[unstable].ours.map(math.isinf).all()


def test_scores_and_verdicts_follow_the_rule(result):
    values = result.tables["values"][1]
    readings = result.tables["readings"][1]
    for (amb, reading), group in values[values.seed.notna()].groupby(["ambiguity", "reading"]):
        expected = sum(math.log(o / s) ** 2 for o, s in zip(group.ours, group.seed,
                                                             strict=True))
        row = readings[(readings.ambiguity == amb) & (readings.reading == reading)].iloc[0]
        assert row.score == pytest.approx(expected, rel=1e-12)
    for _, group in readings.groupby("ambiguity"):
        ranked = group.sort_values("score")
        best, second = ranked.score.iloc[0], ranked.score.iloc[1]
        assert group.favoured.sum() == 1
        assert ranked.favoured.iloc[0]
        assert ranked.clear.iloc[0] == (second >= 2 * best)


def test_readings_against_independent_paths(result):
    values = result.tables["values"][1].set_index(["ambiguity", "reading", "result"]).ours
    sa = calibrated()
    assert values["sepb-lever-arms", "r1 = 2 m, RE40 = 2 m", "H9 1 Hz, 3.2 cm"] == \
        pytest.approx(sepb_peak_arcsec(3.2, 1.0, sa), rel=1e-12)
    j3y = plant_params("fp")["inertia.J3"][1]
    for k in ("1.44e8", "1.73e8", "1.173e8"):
        assert values["fp-8hz-stiffness", f"k = {k}", "FP case 2 frequency from k and J3y"] \
            == pytest.approx(math.sqrt(float(k) / j3y) / (2 * math.pi), rel=1e-12)


def test_arithmetic_flags_are_consistency_checks(result):
    flags = result.tables["arithmetic_flags"][1]
    assert flags.consistent.all()
    checks = [c for c in result.comparisons if c.status == CONSISTENCY]
    assert len(checks) == len(flags) and all(c.tolerance_basis for c in result.comparisons)
