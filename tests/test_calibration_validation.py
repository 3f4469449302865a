"""calibration-validation: leave-one-out predictions checked against independent refits.

The study's leave-one-out (the calibration's own ``least_squares`` fit on a
subset of residuals) is run on a reduced problem: the gyro frequency alone
(torquer and CMG at the calibration file's values) fitted to the three IOG and
SEPB Table 4-1 neutral rows. Each held-out prediction is compared with a refit
done here independently: a bounded Brent minimisation of the squared residuals,
evaluated straight from :func:`interface_rows.table_4_1_residuals`. The
linearised formula ``r / (1 - h)`` is checked against explicit refits of a
linear least-squares problem.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.optimize

from arcsec.plants.ips.loops import calibrated
from arcsec.studies.ips import calibration_validation as cv
from arcsec.studies.ips.calibration_fit import BOUNDS_HZ, fit_constants
from arcsec.studies.ips.interface_rows import ROW, table_4_1_residuals

ROWS = ("iog-gimbal", "iog-telescope", "sepb-telescope")
FREE = ("gyro_hz",)


def _log_f_ratios(gyro_hz: float, keys) -> dict[str, float]:
    """log(f_ours / f_seed) of Table 4-1 rows at a gyro frequency (Hz), computed directly."""
    sa = dataclasses.replace(calibrated(), gyro_hz=gyro_hz)
    return {k: 0.5 * v for k, v in table_4_1_residuals(sa, [ROW[k] for k in keys]).items()}


def _brent_refit(keys) -> float:
    """log gyro (Hz) minimising the squared residuals of ``keys`` over the fit's bounds."""
    lo, hi = np.log(BOUNDS_HZ["gyro_hz"])
    sol = scipy.optimize.minimize_scalar(
        lambda x: sum(v ** 2 for v in _log_f_ratios(math.exp(x), keys).values()),
        bounds=(lo, hi), method="bounded", options={"xatol": 1e-4})
    return float(sol.x)


@pytest.fixture(scope="module")
def reduced():
    memo = cv.Memo()
    full, _, _ = fit_constants(40, ROWS, FREE, calibrated(), memo)
    loo = {held: cv.leave_one_out(held, ROWS, full, FREE, 40, memo) for held in ROWS}
    return full, loo


def test_reduced_full_fit_matches_an_independent_minimisation(reduced):
    full, _ = reduced
    # the fit's forward-difference Jacobian (step 0.05 |log f|) moves its fixed point a little
    # from the true minimum; 1 % in the frequency is far below the rows' 7-20 % misfit
    assert full.gyro_hz == pytest.approx(math.exp(_brent_refit(ROWS)), rel=1e-2)


@pytest.mark.parametrize("held", ROWS)
def test_leave_one_out_prediction_matches_an_independent_refit(reduced, held):
    _, loo = reduced
    others = [k for k in ROWS if k != held]
    x = _brent_refit(others)
    predicted = _log_f_ratios(math.exp(x), [held])[held]
    assert loo[held]["gyro_hz"] == pytest.approx(math.exp(x), rel=1e-2)
    # elasticity of a row's frequency to the gyro is about 0.5: 1 % in the gyro is 0.005 in log
    assert loo[held]["prediction_error"] == pytest.approx(predicted, abs=5e-3)
    # held out, a row is predicted no better than it is fitted with all three
    assert abs(loo[held]["prediction_error"]) >= abs(_log_f_ratios(
        reduced[0].gyro_hz, [held])[held]) - 1e-3


def test_linearised_leave_one_out_is_exact_for_a_linear_fit():
    rng = np.random.default_rng(16)
    J, y = rng.normal(size=(9, 3)), rng.normal(size=9)
    beta = np.linalg.lstsq(J, y, rcond=None)[0]
    loo, leverage = cv.linearised_loo(J, J @ beta - y)
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        b = np.linalg.lstsq(J[keep], y[keep], rcond=None)[0]
        assert loo[i] == pytest.approx(J[i] @ b - y[i], rel=1e-10)
    assert leverage.sum() == pytest.approx(3.0)  # trace of the hat matrix = parameters


def test_memo_returns_what_the_fit_computes():
    memo, sa = cv.Memo(), calibrated()
    direct = _log_f_ratios(sa.gyro_hz, ["iog-telescope"])
    assert memo(sa, ["iog-telescope"]) == direct
    assert memo(sa, ["iog-telescope"]) == direct  # second call from the memo
