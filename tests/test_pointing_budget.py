"""The combined pointing budget: its rule, its totals and its lines against the effect studies."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import study_result

from arcsec.studies.ips.noise_model import noise_contribution
from arcsec.studies.ips.pointing_budget import (
    DETERMINISTIC,
    NAME,
    RANDOM,
    Config,
    Contribution,
    combine,
)


@pytest.fixture(scope="module")
def budget(outcomes):
    return study_result(outcomes, NAME)


def test_combination_rule_is_linear_plus_k_sigma_rss():
    lines = [Contribution("a", DETERMINISTIC, 0.2, 0.1, "", ""),
             Contribution("b", DETERMINISTIC, 0.3, 0.05, "", ""),
             Contribution("c", RANDOM, 0.03, 0.04, "", ""),
             Contribution("d", RANDOM, 0.04, 0.03, "", "")]
    t = combine(lines, 3.0)
    assert t["ape_total_arcsec"] == pytest.approx(0.5 + 3 * 0.05)
    assert t["rpe_total_arcsec"] == pytest.approx(0.15 + 3 * 0.05)
    assert t["rpe_random_1sigma_arcsec"] == pytest.approx(0.05)


def test_totals_follow_from_the_lines(budget):
    lines, summary = budget.tables["lines"][1], budget.tables["summary"][1].set_index("option")
    k = Config().k_sigma
    for option, group in lines.groupby("option"):
        det = group[group.kind == DETERMINISTIC].rpe_arcsec.sum()
        rss = math.sqrt((group[group.kind == RANDOM].rpe_arcsec ** 2).sum())
        row = summary.loc[option]
        assert row.rpe_total_arcsec == pytest.approx(det + k * rss, rel=1e-12)
        assert (row.meets_requirement == "pass") == (row.rpe_total_arcsec <= 1.0)


def test_lines_agree_with_the_effect_studies(budget):
    lines = budget.tables["lines"][1].set_index(["option", "contribution"])
    # crew motion: the IOG is the calibration point (H1, 1 arcsec peak)
    assert lines.loc[("IOG", "crew motion"), "ape_arcsec"] == pytest.approx(1.0, rel=1e-3)
    fp_noise = noise_contribution("fp", window_s=Config().window_s)
    assert lines.loc[("FP", "gyro and actuator noise"), "rpe_arcsec"] == fp_noise.rpe_arcsec
    # every line is finite and the random ones are 1-sigma RMS values (non-negative)
    assert np.isfinite(lines.rpe_arcsec).all() and (lines.rpe_arcsec >= 0).all()
    assert set(budget.tables["summary"][1].meets_requirement) <= {"pass", "fail"}
