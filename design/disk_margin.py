"""Balanced disk margin of a multi-channel loop, one channel at a time, for sweeps.

:func:`design.margins.loop_margins` reports every crossing and refines every
near-maximal peak of ``|S|``, ``|T|`` and the disk function, which costs about
a second per channel on the six-body IPS loops. A sweep over thousands of
designs needs only the balanced disk margin ``alpha = 1 / max_ω |S(jω) - 1/2|``
(skew 0; Seiler, Packard & Gahinet, IEEE CSM 2020) of the worst channel.

The disk function is large only where ``1 + L(jω)`` is small, that is near the
closed-loop poles (and where ``|L|`` is large, near the open-loop poles), so
the grid is :func:`design.freqresp.frequency_grid` on those two root sets; the
zeros of ``L`` (where the function is 1/2, its high-frequency value) are not
needed. The largest grid peaks are refined by bounded scalar optimisation on
the exact response. The result agrees with ``loop_margins(...).disk.alpha``
(tested to 1e-9 relative on the IPS loops).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from arcsec.design.freqresp import SisoResponse, frequency_grid
from arcsec.design.loops import PointingLoop, loop_transfer

#: Grid local maxima refined per channel (the largest ones).
_REFINED_PEAKS = 3


def _disk_function(value):
    """``|S - 1/2|`` with ``S = 1/(1 + L)`` (balanced disk, skew 0)."""
    return np.abs(1.0 / (1.0 + value) - 0.5)


def channel_disk_margin(L, closed_poles: np.ndarray, n_log: int = 300) -> float:
    """Balanced disk margin ``alpha`` of a SISO loop transfer ``L`` whose closed loop is stable.

    Parameters
    ----------
    L : control.StateSpace or tuple
        SISO loop transfer (anything :class:`design.freqresp.SisoResponse` accepts).
    closed_poles : numpy.ndarray
        Closed-loop eigenvalues, 1/s (rigid ones may be left in: roots at the
        origin are ignored by the grid).
    n_log : int, optional
        Number of logarithmic grid points besides those clustered at lightly damped roots.

    Returns
    -------
    float
        ``alpha = 1 / max_ω |S(jω) - 1/2|`` (dimensionless).
    """
    resp = SisoResponse(L)
    grid = frequency_grid(resp.poles, closed_poles, n_log=n_log, origin_tol=resp.origin_tol)
    values = _disk_function(resp.scan(grid))  # grid scan; the peaks are refined exactly
    padded = np.concatenate(([-np.inf], values, [-np.inf]))
    local = np.flatnonzero((values >= padded[:-2]) & (values >= padded[2:]))
    peak = float(values.max())
    for i in local[np.argsort(values[local])[::-1][:_REFINED_PEAKS]]:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = scipy.optimize.minimize_scalar(lambda w: -_disk_function(resp.at(w)),
                                             bounds=(lo, hi), method="bounded",
                                             options={"xatol": 1e-10 * grid[i]})
        peak = max(peak, -float(res.fun))
    return 1.0 / peak


def worst_channel_disk_margin(plant, loop: PointingLoop, closed_poles: np.ndarray,
                              n_log: int = 300) -> float:
    """Smallest balanced disk margin over the channels of ``loop``, each broken at its actuator.

    The other channels stay closed (loop-at-a-time).

    Parameters
    ----------
    plant : control.StateSpace
        Open-loop plant the loop is closed around.
    loop : PointingLoop
        The multi-channel loop (sensors, controllers, actuators).
    closed_poles : numpy.ndarray
        Eigenvalues of the closed loop, 1/s; the closed loop must be stable.
    n_log : int, optional
        Number of logarithmic grid points per channel (see :func:`channel_disk_margin`).

    Returns
    -------
    float
        The smallest balanced disk margin ``alpha`` (dimensionless).
    """
    return min(channel_disk_margin(loop_transfer(plant, loop, "actuator", i), closed_poles,
                                   n_log) for i in range(len(loop.channels)))
