"""The modal path's error bound picks the method: near-defective loops fall back to exact steps.

Closed loop ``k/(s^2 + 2s + k)`` (unit step): for ``k`` near 1 its eigenvalues
``-1 ± sqrt(1 - k)`` nearly coincide, the eigenvector matrix is nearly singular
and the modal path errs by about ``eps·cond(V)^2``. The reference is the
closed-form step response ``1 - e^{-t} (cos(βt) + sin(βt)/β)``, ``β = sqrt(k - 1)``
(cosh/sinh for k < 1, ``1 - e^{-t}(1 + t)`` at k = 1), evaluated without
cancellation (``sin(βt)/β = t·sinc(βt/π)``).
"""

import numpy as np
import pytest

from arcsec.design.timeresponse import MODAL_COND_LIMIT, MODAL_ERROR_LIMIT, simulate_foh

T = np.arange(2001) * 0.01


def closed_form_step(k: float, t: np.ndarray) -> np.ndarray:
    d = k - 1.0
    if d > 0:
        beta = np.sqrt(d)
        return 1 - np.exp(-t) * (np.cos(beta * t) + t * np.sinc(beta * t / np.pi))
    if d < 0:
        gamma = np.sqrt(-d)
        return 1 - np.exp(-t) * (np.cosh(gamma * t) + np.sinh(gamma * t) / gamma)
    return 1 - np.exp(-t) * (1 + t)


def second_order(k: float):
    return (np.array([[0.0, 1.0], [-k, -2.0]]), np.array([[0.0], [k]]), np.array([[1.0, 0.0]]),
            np.zeros((1, 1)))


@pytest.mark.parametrize("k", [1 + 5e-12, 1 + 1e-11, 1 - 5e-12, 1 + 1e-9, 1 + 1e-6, 1 + 1e-4,
                               1.0, 2.0])
def test_auto_is_within_1e_10_of_the_closed_form_step(k):
    out = simulate_foh(second_order(k), T, np.ones(T.size))
    ref = closed_form_step(k, T)
    assert np.max(np.abs(out.y[:, 0] - ref)) <= 1e-10 * np.max(np.abs(ref))
    if out.method == "modal":
        assert out.error_bound <= MODAL_ERROR_LIMIT * np.max(np.abs(out.y))


def test_near_defective_loop_is_not_propagated_modally_although_cond_v_passes():
    k = 1 + 5e-12
    mats = second_order(k)
    V = np.linalg.eig(mats[0])[1]
    assert np.linalg.cond(V, 1) < MODAL_COND_LIMIT  # the old criterion would choose modal
    forced = simulate_foh(mats, T, np.ones(T.size), method="modal")
    ref = closed_form_step(k, T)
    modal_error = np.max(np.abs(forced.y[:, 0] - ref))
    assert modal_error > 1e-7  # the modal path really is inaccurate here ...
    assert forced.error_bound >= modal_error  # ... and its bound says so
    assert simulate_foh(mats, T, np.ones(T.size)).method == "sequential"


@pytest.mark.parametrize("k", [1 + 1e-9, 1 + 1e-6, 1 + 1e-4, 2.0])
def test_bound_covers_the_actual_modal_error(k):
    out = simulate_foh(second_order(k), T, np.ones(T.size), method="modal")
    assert np.max(np.abs(out.y[:, 0] - closed_form_step(k, T))) <= out.error_bound
