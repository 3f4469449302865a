"""Balanced disk margin of a multi-channel loop, one channel at a time, for sweeps.

:func:`design.margins.loop_margins` reports every crossing and refines every
near-maximal peak of ``|S|``, ``|T|`` and the disk function, which costs about
a second per channel on the six-body IPS loops. A sweep over thousands of
designs needs only the balanced disk margin ``alpha = 1 / max_ω |S(jω) - 1/2|``
(skew 0; Seiler, Packard & Gahinet, IEEE CSM 2020) of the worst channel.

Every channel's ``S_i = 1 - T_i`` comes from one closed loop: ``T_i`` is the
transfer from a torque added at actuator ``i`` to that channel's chain output
with all channels closed (:func:`design.loops.complementary_sensitivity`), so
one reduction of the closed-loop ``A`` (:meth:`SisoResponse.with_io`) serves
all channels, where breaking each channel needs a model and a reduction per
channel. The disk function ``|1/2 - T_i|`` is large only near the lightly
damped closed-loop poles, so the grid is :func:`design.freqresp.frequency_grid`
on them; the largest grid peaks are located by batched zooming
(:func:`design.freqresp.zoomed_maxima`) on the unrefined scan and evaluated
there exactly. The result agrees with ``loop_margins(...).disk.alpha`` (tested
to 1e-9 relative on the IPS loops).
"""

from __future__ import annotations

import numpy as np

from arcsec.design.freqresp import SisoResponse, frequency_grid, zoomed_maxima
from arcsec.design.loops import PointingLoop, complementary_sensitivity

#: Grid local maxima refined per channel (the largest ones).
_REFINED_PEAKS = 3


def _disk_function(T):
    """``|S - 1/2| = |1/2 - T|`` with ``S = 1 - T`` (balanced disk, skew 0)."""
    return np.abs(0.5 - T)


def disk_peak(T: SisoResponse, grid: np.ndarray) -> float:
    """``max_ω |1/2 - T(jω)|`` of a complementary sensitivity ``T``, located on ``grid``.

    Parameters
    ----------
    T : SisoResponse
        The complementary sensitivity ``L / (1 + L)`` (dimensionless) of a stable loop.
    grid : numpy.ndarray
        Sorted frequencies (rad/s) that resolve its peaks (every lightly damped pole).

    Returns
    -------
    float
        The peak of the balanced disk function (dimensionless); the disk margin is its
        inverse.
    """
    values = _disk_function(T.scan(grid))
    padded = np.concatenate(([-np.inf], values, [-np.inf]))
    local = np.flatnonzero((values >= padded[:-2]) & (values >= padded[2:]))
    top = local[np.argsort(values[local])[::-1][:_REFINED_PEAKS]]
    brackets = np.column_stack([grid[np.maximum(top - 1, 0)],
                                grid[np.minimum(top + 1, grid.size - 1)]])
    best = zoomed_maxima(lambda w: _disk_function(T.scan(w)), brackets)
    return max(float(values.max()), float(_disk_function(T(best)).max()))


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
        Eigenvalues of the closed loop, 1/s; the closed loop must be stable (rigid ones
        may be left in: roots at the origin are ignored by the grid).
    n_log : int, optional
        Number of logarithmic grid points besides those clustered at lightly damped roots.

    Returns
    -------
    float
        The smallest balanced disk margin ``alpha`` (dimensionless).
    """
    A, B, C = complementary_sensitivity(plant, loop)
    first = SisoResponse((A, B[:, :1], C[:1], np.zeros((1, 1))))
    grid = frequency_grid(closed_poles, n_log=n_log, origin_tol=first.origin_tol)
    return 1.0 / max(disk_peak(first.with_io(B[:, i], C[i]), grid) for i in range(B.shape[1]))
