"""Rate + position + integral gains of one rigid axis and the loop bandwidth they give.

For an axis of inertia ``J`` (kg*m^2) with rate, position and integral gains
``K_R`` (N*m*s/rad), ``K_P`` (N*m/rad) and ``K_I`` (N*m/(rad*s)), the loop
bandwidth is the -3 dB point of the output-torque to command-torque transfer
function of the rigid axis,
``T_C/T_D = (K_R s^2 + K_P s + K_I) / (J s^3 + K_R s^2 + K_P s + K_I)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize


@dataclass(frozen=True)
class PIDGains:
    """Rate, position and integral gains of one axis (SI units).

    Attributes
    ----------
    K_R : float
        Rate gain, N*m*s/rad.
    K_P : float
        Position gain, N*m/rad.
    K_I : float
        Integral gain, N*m/(rad*s).
    """

    K_R: float
    K_P: float
    K_I: float

    def to_dict(self) -> dict:
        """The gains keyed by name with their units.

        Returns
        -------
        dict
            ``K_R_Nms_per_rad`` (N*m*s/rad), ``K_P_Nm_per_rad`` (N*m/rad) and
            ``K_I_Nm_per_rad_s`` (N*m/(rad*s)).
        """
        return {"K_R_Nms_per_rad": self.K_R, "K_P_Nm_per_rad": self.K_P,
                "K_I_Nm_per_rad_s": self.K_I}


def torque_ratio(inertia_kgm2: float, gains: PIDGains, freq_hz) -> np.ndarray:
    """|T_C/T_D| of the rigid axis at the given frequencies.

    Parameters
    ----------
    inertia_kgm2 : float
        Axis inertia ``J``, kg*m^2.
    gains : PIDGains
        Rate, position and integral gains (SI).
    freq_hz : float or array_like
        Frequencies, Hz.

    Returns
    -------
    numpy.ndarray
        ``|T_C/T_D|`` (dimensionless) at each frequency.
    """
    s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
    num = gains.K_R * s**2 + gains.K_P * s + gains.K_I
    return np.abs(num / (inertia_kgm2 * s**3 + num))


def bandwidth_hz(inertia_kgm2: float, gains: PIDGains) -> float:
    """The seed's loop bandwidth: the -3 dB point of |T_C/T_D|, found numerically.

    Scans a logarithmic grid for the first fall through 1/sqrt(2) after the
    low-frequency region, then refines it with Brent's method to 1e-12 relative.

    Parameters
    ----------
    inertia_kgm2 : float
        Axis inertia ``J``, kg*m^2 (> 0).
    gains : PIDGains
        Rate, position and integral gains (SI).

    Returns
    -------
    float
        Bandwidth, Hz.

    Raises
    ------
    ValueError
        If the inertia is not positive or the torque ratio never falls to -3 dB.
    """
    J = float(inertia_kgm2)
    if J <= 0:
        raise ValueError(f"inertia must be > 0, got {J}")
    # natural scale of the loop: the rate-gain corner K_R / J (rad/s)
    scale = max(gains.K_R / J, (gains.K_P / J) ** 0.5, (gains.K_I / J) ** (1 / 3)) / (2 * np.pi)
    grid = scale * np.logspace(-3, 3, 4001)
    level = torque_ratio(J, gains, grid) - 2**-0.5
    below = np.flatnonzero((level[:-1] > 0) & (level[1:] <= 0))
    if below.size == 0:
        raise ValueError("the torque ratio never falls to -3 dB: the gains give no bandwidth")
    i = below[0]
    return float(scipy.optimize.brentq(lambda f: torque_ratio(J, gains, f) - 2**-0.5,
                                       grid[i], grid[i + 1], xtol=1e-14, rtol=1e-13))
