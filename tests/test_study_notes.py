"""Study notes state conclusions the numbers choose (issue 18).

Each note builder that turns numbers into a verdict ("dominates", "harmless",
"slows", "holds"...) is fed numbers on both sides of its threshold here, and
the words must follow them; the numbers themselves are printed in the note.
"""

from __future__ import annotations

import types

import numpy as np
import pandas as pd

from arcsec.studies.ips import (
    flex_table_4_1,
    friction_wire,
    iog_moment_arm,
    sampling_quantisation,
    sensor_noise,
)
from arcsec.studies.leveling import leveling


def _friction_summary(coulomb_margin: float, viscous_margin: float, harness_margin: float):
    rows = [{"effect": e, "margin_allowable_over_nominal": m}
            for e, m in (("coulomb", coulomb_margin), ("viscous", viscous_margin),
                         ("harness", harness_margin))]
    return pd.DataFrame(rows).set_index("effect")


def test_friction_dominance_and_verdict_follow_the_margins():
    coulomb_least = {o: _friction_summary(0.01, 2.0, 50.0) for o in ("iog", "sepb")}
    assert friction_wire._dominance_note(coulomb_least).startswith("Coulomb friction dominates")
    assert "exceeds the allowable" in friction_wire._coulomb_verdict(coulomb_least)
    viscous_least = {o: _friction_summary(3.0, 0.5, 50.0) for o in ("iog", "sepb")}
    words = friction_wire._dominance_note(viscous_least)
    assert "dominates" not in words and "IOG viscous" in words
    assert friction_wire._coulomb_verdict(viscous_least).startswith("The assumed Fc is within")


def test_friction_harm_and_flex_lead_words_follow_the_levels():
    assert friction_wire._harm(pd.Series({"margin_allowable_over_nominal": 1.7})) == "harmless"
    assert friction_wire._harm(pd.Series({"margin_allowable_over_nominal": 0.7})) == \
        "not harmless"
    hi = friction_wire.FLEX_LEAD_NM_PER_RAD[1]
    assert friction_wire._against_flex_leads(20 * hi).startswith("far above")
    assert friction_wire._against_flex_leads(2 * hi).startswith("above")
    assert friction_wire._against_flex_leads(0.5 * hi).startswith("within or below")


def test_friction_combined_rule_says_whether_crew_motion_leaves_room():
    cfg = friction_wire.Config()
    full = friction_wire._combined_rule_note(cfg, {"iog": 1.0, "sepb": 1.4, "fp": 0.2})
    assert "leaves nothing for IOG, SEPB" in full
    room = friction_wire._combined_rule_note(cfg, {"iog": 0.6, "sepb": 0.9, "fp": 0.2})
    assert "would leave IOG 0.4, SEPB 0.1 arcsec" in room


def test_moment_arm_note_reads_the_slopes_and_maxima():
    none = pd.DataFrame({"bandwidth_hz": [1.0], "arm_at_max_m": [12.0],
                         "interior_maximum": [False]})
    slows = iog_moment_arm._arm_note(np.array([2.0, 0.5]), none, 12.0)
    assert "slows" in slows and "does not slow" not in slows and "no interior maximum" in slows
    inner = pd.DataFrame({"bandwidth_hz": [1.0], "arm_at_max_m": [5.0],
                          "interior_maximum": [True]})
    grows = iog_moment_arm._arm_note(np.array([0.5, 2.0]), inner, 12.0)
    assert "does not slow" in grows and "an interior maximum at 5 m (1 Hz)" in grows


def test_fp_8hz_note_names_the_value_that_agrees():
    seed = flex_table_4_1._fp_8hz_note({1.44e8: 8.87, 1.73e8: 9.72, 1.173e8: 8.0})
    assert seed.startswith("FP 8 Hz: only 1.173e8") and "OCR" in seed
    other = flex_table_4_1._fp_8hz_note({1.44e8: 7.0, 1.73e8: 7.7, 1.173e8: 6.3})
    assert "none of the seed's rotational stiffness values gives 8 Hz" in other
    assert "OCR" not in other


def _noise(option_sources: dict[str, tuple[str, float]]):
    return {o: types.SimpleNamespace(sources=(
        types.SimpleNamespace(source="gyro angle random walk", rpe_arcsec=0.1),
        types.SimpleNamespace(source=name, rpe_arcsec=rpe)))
        for o, (name, rpe) in option_sources.items()}


def test_sensor_noise_dominant_source_is_the_largest_rpe():
    arw = _noise({o: ("torquer noise", 0.01) for o in ("iog", "sepb", "fp")})
    assert sensor_noise._dominant_note(arw) == \
        "Gyro angle random walk dominates the RPE of every option."
    mixed = _noise({"iog": ("torquer noise", 0.01), "sepb": ("torquer noise", 0.3),
                    "fp": ("cmg noise", 0.01)})
    words = sensor_noise._dominant_note(mixed)
    assert "differs" in words and "SEPB torquer noise" in words and "IOG gyro" in words


def test_sensor_noise_ape_note_follows_the_random_walk():
    cfg = sensor_noise.Config()
    walk = {o: types.SimpleNamespace(random_walk_arcsec_per_sqrt_s=r, ape_arcsec=3.0)
            for o, r in (("iog", 0.02), ("sepb", 0.0))}
    assert sensor_noise._ape_note(cfg, walk).startswith("The APE is not bounded")
    still = {o: types.SimpleNamespace(random_walk_arcsec_per_sqrt_s=0.0, ape_arcsec=0.1)
             for o in ("iog", "sepb")}
    assert sensor_noise._ape_note(cfg, still).startswith("The APE is bounded")


def test_pulse_note_reports_each_allowable_weight():
    rad = 1 / 206264.80624709636
    close = sampling_quantisation._pulse_note({"iog": 2.0 * rad, "sepb": 2.1 * rad})
    assert "IOG 2 arcsec, SEPB 2.1 arcsec (all within 10 % of each other)" in close
    assert "(1-1.05 arcsec)" in close
    apart = sampling_quantisation._pulse_note({"iog": 1.0 * rad, "sepb": 3.0 * rad})
    assert "3 times apart" in apart


def test_leveling_held_swings_split_by_the_largest_held():
    assert leveling._held(0.5, (60.0, 20.0, 10.0)) == "holds 10, 20 arcmin and fails 60 arcmin"
    assert leveling._held(0.01, (60.0, 20.0, 10.0)) == "fails 10, 20, 60 arcmin"
    assert leveling._held(2.0, (60.0, 20.0, 10.0)) == "holds 10, 20, 60 arcmin"
