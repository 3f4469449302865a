"""Seed 000 section 3 studies: qualitative claims where we agree, pinned values where we do not.

Every comparison a study reports is pinned below (our value, 1e-3 relative): a
drift in the model, the calibration or the numerics fails here, and the status
(reproduced / deviates / not reproducible) is asserted with it.
"""

from __future__ import annotations

import numpy as np
import pytest

from arcsec.studies.framework.base import DEVIATES, FITTED, NOT_REPRODUCIBLE, REPRODUCED

PINNED = {
    ("iog-look-angle", "H1 IOG 0 deg, 2 Hz peak error"): (1.0, FITTED),
    ("iog-look-angle", "H2 IOG 65 deg, 2 Hz peak error"): (14.9335, FITTED),
    ("iog-suspension", "H3 IOG 65 deg, 2 Hz, stiffness x1/20"): (0.85079, FITTED),
    ("iog-suspension", "H6 coincident geometry: error(0 deg)/error(90 deg)"): (0.85066,
                                                                                DEVIATES),
    ("iog-suspension", "H6 x10 translational stiffness: error(0 deg) / nominal"): (1.02974,
                                                                                    REPRODUCED),
    ("iog-six-body-90", "H8 six-body 90 deg, nominal suspension: unstable (1 = yes)"): (
        1.0, DEVIATES),
    ("sepb-cm-offset", "H9 CM offset for 1 arcsec at 1 Hz"): (1.29842, FITTED),
    ("sepb-cm-offset", "H9 CM offset for 1 arcsec at 2 Hz"): (2.50784, FITTED),
    ("fp-pointing", "H10 FP bandwidth for 1 arcsec"): (0.310924, FITTED),
    ("crew-spectrum", "H5 spectral peak, profile A"): (0.22747, NOT_REPRODUCIBLE),
    ("crew-spectrum", "H5 spectral peak, profile B"): (0.26734, NOT_REPRODUCIBLE),
}


def comparison(outcomes, study, item):
    outcome = outcomes[study]
    assert outcome.error is None, outcome.error
    return {c.item: c for c in outcome.result.comparisons}[item]


@pytest.mark.parametrize("study, item", sorted(PINNED))
def test_pinned_comparisons(outcomes, study, item):
    value, status = PINNED[(study, item)]
    c = comparison(outcomes, study, item)
    assert c.status == status
    assert c.ours == pytest.approx(value, rel=1e-3, abs=1e-9)


def table(outcomes, study, key):
    return outcomes[study].result.tables[key][1]


def test_iog_error_falls_with_bandwidth_and_saturates_in_moment_arm(outcomes):
    arm = table(outcomes, "iog-moment-arm", "arm")
    for a, group in arm.groupby("moment_arm_m"):
        assert (group.sort_values("bandwidth_hz").peak_arcsec.diff().dropna() < 0).all(), a
    one_hz = arm[arm.bandwidth_hz == 1.0].sort_values("moment_arm_m")
    slope = np.diff(one_hz.peak_arcsec) / np.diff(one_hz.moment_arm_m)
    assert (slope > 0).all() and slope[-1] < 0.1 * slope[0]   # rises, levelling off
    assert not table(outcomes, "iog-moment-arm", "maxima").interior_maximum.any()


def test_iog_softer_suspension_helps_at_65_deg(outcomes):
    t = table(outcomes, "iog-suspension", "stiffness")
    at65 = t[t.look_angle_deg == 65].sort_values("stiffness_factor")
    assert (at65.peak_arcsec.diff().dropna()[at65.stiffness_factor.iloc[1:] <= 1] > 0).all()


def test_sepb_error_is_proportional_to_offset(outcomes):
    fit = table(outcomes, "sepb-cm-offset", "linear_fit")
    off = table(outcomes, "sepb-cm-offset", "offset")
    for row in fit.itertuples():
        top = off[off.bandwidth_hz == row.bandwidth_hz].peak_arcsec.max()
        assert row.max_fit_residual_arcsec < 0.02 * top
        assert abs(row.intercept_arcsec) < 0.02 * top


def test_fp_damping_insensitive_and_frequency_sensitive(outcomes):
    d = table(outcomes, "fp-pointing", "damping")
    spread = d.peak_arcsec.max() / d.peak_arcsec.min()
    assert spread < 1.3                                   # ours: x1.25 over zeta 0.03-0.3
    f = table(outcomes, "fp-pointing", "frequency").sort_values("suspension_hz")
    assert (f.peak_arcsec.diff().dropna() > 0).all()      # rises with suspension frequency


@pytest.mark.parametrize("study, key, minima", [
    ("iog-look-angle", "margins_0deg", (17.0, 60.0, 0.06, 1.0)),
    ("iog-look-angle", "margins_65deg", (20.0, 58.0, 0.085, 0.6)),
    ("sepb-cm-offset", "margins", (12.0, 60.0, 0.2, 0.8)),
    ("fp-pointing", "margins", (8.0, 44.0, 0.01, 0.5)),
])
def test_nominal_design_margins(outcomes, study, key, minima):
    """Gain (dB), phase (deg), delay (s) and disk (alpha) margins of each nominal design."""
    gm, pm, dm, alpha = minima
    m = table(outcomes, study, key)
    assert m.stable.all()
    assert (m.gain_margin_db >= gm).all() and (m.phase_margin_deg >= pm).all()
    assert (m.delay_margin_s >= dm).all() and (m.disk_alpha >= alpha).all()
