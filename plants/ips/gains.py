"""Generalised control gains of seed 000 Table 2-4 for the IPS pointing loops.

For an axis of inertia ``J`` (kg*m^2) and loop bandwidth ``f`` (Hz)::

    K_R = 4.74 J f      rate gain      (N*m*s/rad)   -- line lost in the OCR, back-solved
    K_P = 8.41 J f^2    position gain  (N*m/rad)        from every Table 2-5 / 3-1 gain
    K_I = 6.64 J f^3    integral gain  (N*m/(rad*s))

The seed's bandwidth (:func:`arcsec.design.gains.bandwidth_hz`, the -3 dB point
of the rigid axis's torque ratio) falls at 1.0004 f with these coefficients (the
ratio is invariant under ``s -> s/f``, so it holds for every J and f).
"""

from __future__ import annotations

import numpy as np

from arcsec.design.gains import PIDGains, bandwidth_hz

RATE_COEFF = 4.74
POSITION_COEFF = 8.41
INTEGRAL_COEFF = 6.64


def table_gains(inertia_kgm2: float, bandwidth_hz: float) -> PIDGains:
    """Table 2-4 gains for an axis of inertia ``J`` at loop bandwidth ``f``.

    Parameters
    ----------
    inertia_kgm2 : float
        Axis inertia ``J``, kg*m^2 (finite, > 0).
    bandwidth_hz : float
        Loop bandwidth ``f``, Hz (finite, > 0).

    Returns
    -------
    PIDGains
        ``K_R`` (N*m*s/rad), ``K_P`` (N*m/rad) and ``K_I`` (N*m/(rad*s)).

    Raises
    ------
    ValueError
        If the inertia or the bandwidth is not finite and positive.
    """
    J, f = float(inertia_kgm2), float(bandwidth_hz)
    if not (J > 0 and f > 0 and np.isfinite(J) and np.isfinite(f)):
        raise ValueError(f"inertia and bandwidth must be finite and > 0, got J={J}, f={f}")
    return PIDGains(RATE_COEFF * J * f, POSITION_COEFF * J * f**2, INTEGRAL_COEFF * J * f**3)



def gains_for_bandwidth(inertia_kgm2: float, bandwidth_hz_target: float) -> PIDGains:
    """Table 2-4 gains rescaled so the -3 dB point lands exactly on the target.

    Parameters
    ----------
    inertia_kgm2 : float
        Axis inertia, kg*m^2.
    bandwidth_hz_target : float
        Wanted -3 dB bandwidth (:func:`design.gains.bandwidth_hz`), Hz.

    Returns
    -------
    PIDGains
        The rescaled Table 2-4 gains (SI).
    """
    ratio = bandwidth_hz(1.0, table_gains(1.0, 1.0))
    return table_gains(inertia_kgm2, bandwidth_hz_target / ratio)
