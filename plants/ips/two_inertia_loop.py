"""Routh-Hurwitz neutral stiffness of the single-axis two-inertia loop (seed 000 section 4.1).

:class:`TwoInertiaLoop` is the flexible-interface loop of
:mod:`arcsec.plants.ips.two_inertia` closed through rate + position + integral
control with first- or second-order sensor and actuator lags;
:func:`routh_neutral_factor` finds its neutral-stability stiffness from the
Routh-Hurwitz boundary of the exact characteristic polynomial (never from
eigenvalues), and :func:`pd_noncolocated_neutral_stiffness` is the closed form
for an ideal PD law with the sensor on the far body.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.signal

from arcsec.design.gains import PIDGains
from arcsec.design.loops import Gyro, LoopChannel, PointingLoop, Torquer
from arcsec.design.routh import routh_array
from arcsec.design.stiffness import StiffnessFamily, loop_family
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import calibrated
from arcsec.plants.ips.two_inertia import TERM, two_inertia_model

TWO_PI = 2 * math.pi


def _ascending(block: tuple) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of a SISO ``(A, B, C, D)`` block, ascending powers of s, den monic."""
    num, den = scipy.signal.ss2tf(*block)
    num, den = np.trim_zeros(np.atleast_1d(num[0]), "f"), np.atleast_1d(den)
    return num[::-1] / den[0], den[::-1] / den[0]


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of bivariate polynomials ``c[i, j]`` (s^i w^j, ascending)."""
    return scipy.signal.convolve2d(a, b)


def _add(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((max(a.shape[0], b.shape[0]), max(a.shape[1], b.shape[1])))
    out[:a.shape[0], :a.shape[1]] += a
    out[:b.shape[0], :b.shape[1]] += b
    return out


def _in_s(coeffs) -> np.ndarray:
    """A polynomial in s only (ascending coefficients) as a bivariate array."""
    return np.asarray(coeffs, dtype=float).reshape(-1, 1)


@dataclass(frozen=True)
class TwoInertiaLoop:
    """Rate + position + integral loop on a two-inertia plant (``plants.ips.two_inertia``).

    Torque on body 1; at stiffness factor ``p`` the interface has ``K = p K_ref``
    and ``D = sqrt(p) D_ref``.

    Attributes
    ----------
    J1 : float
        Inertia of body 1 (actuated), kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.
    K_ref : float
        Reference interface stiffness, N*m/rad.
    D_ref : float
        Reference interface damping, N*m*s/rad.
    gains : PIDGains
        Rate, position and integral gains (SI).
    sensor_body : {1, 2}, optional
        Body carrying the gyro (1: co-located, 2: far body).
    lags : tuple, optional
        SISO ``(A, B, C, D)`` blocks in series with the control law (gyro, actuator,
        filters), e.g. :meth:`design.loops.SecondOrderLag.ss`.
    """

    J1: float
    J2: float
    K_ref: float
    D_ref: float
    gains: PIDGains
    sensor_body: int = 2
    lags: tuple = ()

    def characteristic(self) -> np.ndarray:
        """Closed-loop characteristic polynomial ``c[i, j]``: coefficient of s^i w^j, p = w^2.

        ``den_G den_C prod(den_lag) + num_G num_C prod(num_lag)`` with the plant rate
        transfer (seed eqs 7, 8) and the law ``(K_R s^2 + K_P s + K_I)/s^2``, divided by
        the power of s common to every stiffness (a law without integral gain leaves one
        more free state); its roots are the closed-loop eigenvalues (1/s) other than the
        :attr:`n_free` ones at the origin.

        Returns
        -------
        numpy.ndarray
            ``c[i, j]``, SI coefficients.

        Raises
        ------
        ValueError
            If ``sensor_body`` is not 1 or 2.
        """
        if self.sensor_body not in (1, 2):
            raise ValueError(f"sensor_body must be 1 or 2, got {self.sensor_body}")
        J1, J2 = self.J1, self.J2
        spring = np.array([[0.0, 0.0, self.K_ref], [0.0, self.D_ref, 0.0]])  # D s + K
        num_g = spring if self.sensor_body == 2 else _add(spring, np.array([[0.0], [0.0], [J2]]))
        den_g = _add(_mul(_in_s([0.0, J1 + J2]), spring), _in_s([0.0, 0.0, 0.0, J1 * J2]))
        g = self.gains
        num, den = _mul(num_g, _in_s([g.K_I, g.K_P, g.K_R])), _mul(den_g, _in_s([0.0, 0.0, 1.0]))
        for block in self.lags:
            n, d = _ascending(block)
            num, den = _mul(num, _in_s(n)), _mul(den, _in_s(d))
        c = _add(num, den)
        return c[np.flatnonzero(np.any(c != 0, axis=1))[0]:]

    @property
    def n_free(self) -> int:
        """Closed-loop eigenvalues at the origin for every stiffness (the free offsets)."""
        return 1 + (self.gains.K_I == 0) + (self.gains.K_I == 0 and self.gains.K_P == 0)

    def model(self):
        """The plant at the reference stiffness (:func:`plants.two_inertia.two_inertia_model`)."""
        return two_inertia_model(self.J1, self.J2, self.K_ref, self.D_ref)

    def pointing_loop(self) -> PointingLoop:
        """The loop as a :class:`design.loops.PointingLoop` (lags as series filters).

        Returns
        -------
        PointingLoop
            One channel from ``omega_<sensor_body>`` (rad/s) to ``torque_1`` (N*m).
        """
        return PointingLoop((LoopChannel(f"omega_{self.sensor_body}", "torque_1", self.gains,
                                         filters=tuple(self.lags)),))

    def family(self) -> StiffnessFamily:
        """State-space stiffness family of the same loop (eigenvalue route, for comparison).

        Returns
        -------
        StiffnessFamily
            Closed-loop state matrices (1/s) against the stiffness factor.
        """
        return loop_family(self.model(), TERM, self.pointing_loop(), self.n_free)


def hurwitz_matrix(coeffs: Sequence[float]) -> np.ndarray:
    """Hurwitz matrix of ``a0 s^n + a1 s^(n-1) + ... + an`` (``H[i, j] = a[2j - i + 1]``).

    Parameters
    ----------
    coeffs : sequence of float
        ``a0 .. an``, highest power first.

    Returns
    -------
    numpy.ndarray
        n x n Hurwitz matrix.
    """
    a = np.asarray(coeffs, dtype=float)
    n = a.size - 1
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            k = 2 * j - i + 1
            if 0 <= k <= n:
                H[i, j] = a[k]
    return H


def hurwitz_boundary(coeffs: Sequence[float]) -> float:
    """Sign-carrying boundary function ``Delta_(n-1) * a_n`` of the normalised polynomial.

    Zero where a root crosses the imaginary axis (``Delta_(n-1) = 0`` for a pair at
    ``±jω``, ``a_n = 0`` for a real root at the origin). The polynomial is first
    scaled to ``s = ω0 σ`` with ``ω0 = |a_n/a_0|^(1/n)`` and made monic, which
    multiplies the value by a positive factor only.

    Parameters
    ----------
    coeffs : sequence of float
        Polynomial coefficients, highest power first.

    Returns
    -------
    float
        The boundary function (dimensionless after the scaling).
    """
    a = np.asarray(coeffs, dtype=float)
    n = a.size - 1
    w0 = abs(a[-1] / a[0]) ** (1 / n) if a[-1] else 1.0
    scaled = a / (a[0] * w0 ** np.arange(n + 1))
    return float(np.linalg.det(hurwitz_matrix(scaled)[:-1, :-1]) * scaled[-1])


@dataclass(frozen=True)
class RouthBoundary:
    """Neutral factor from the Routh-Hurwitz conditions.

    Attributes
    ----------
    factor : float
        Smallest stiffness factor above which the loop stays Hurwitz (dimensionless);
        ``p_lo`` when the range is all Hurwitz, inf when ``p_hi`` is not.
    boundaries : tuple of float
        Stiffness factors where a root crosses the imaginary axis, sorted.
    hurwitz : tuple of bool
        Whether each interval between consecutive boundaries is Hurwitz.
    seconds : float
        Computation time, s.
    """

    factor: float
    boundaries: tuple[float, ...]
    hurwitz: tuple[bool, ...]
    seconds: float


def _shift_s(c: np.ndarray, alpha: float) -> np.ndarray:
    """Coefficients ``c[i, j]`` of ``P(s - alpha, w)``: its roots are those of P moved by +alpha."""
    n = c.shape[0]
    T = np.zeros((n, n))
    for i in range(n):
        for k in range(i + 1):
            T[k, i] = math.comb(i, k) * (-alpha) ** (i - k)
    return T @ c


def routh_neutral_factor(loop: TwoInertiaLoop, p_lo: float, p_hi: float, *,
                         decay: float = 0.0, n_grid: int = 200) -> RouthBoundary:
    """Smallest p in ``[p_lo, p_hi]`` above which every closed-loop root has ``Re s < -decay``.

    The characteristic polynomial, shifted by ``decay``, is tested with the
    Routh-Hurwitz conditions: zeros of :func:`hurwitz_boundary` in ``w = sqrt(p)``
    are bracketed on a geometric grid and refined by Brent's method (1e-15
    relative); each interval between them is classified with the exact Routh array
    (:func:`design.routh.routh_array`).

    Parameters
    ----------
    loop : TwoInertiaLoop
        The loop.
    p_lo, p_hi : float
        Range of the stiffness factor (dimensionless).
    decay : float, optional
        Required decay rate, 1/s.
    n_grid : int, optional
        Number of points of the geometric grid.

    Returns
    -------
    RouthBoundary
        The neutral factor, the boundaries and the Hurwitz intervals.
    """
    start = time.perf_counter()
    c = _shift_s(loop.characteristic(), decay)

    def coefficients(w):
        return np.trim_zeros((c @ w ** np.arange(c.shape[1]))[::-1], "f")

    grid = np.geomspace(math.sqrt(p_lo), math.sqrt(p_hi), n_grid)
    values = [hurwitz_boundary(coefficients(w)) for w in grid]
    roots = [scipy.optimize.brentq(lambda w: hurwitz_boundary(coefficients(w)), grid[i],
                                   grid[i + 1], xtol=1e-300, rtol=1e-15)
             for i in range(n_grid - 1) if values[i] * values[i + 1] < 0]
    edges = [grid[0], *roots, grid[-1]]
    hurwitz = tuple(routh_array(coefficients(math.sqrt(a * b))).hurwitz
                    for a, b in zip(edges[:-1], edges[1:], strict=True))
    if not hurwitz[-1]:
        factor = math.inf
    else:
        unstable = [i for i, h in enumerate(hurwitz) if not h]
        factor = edges[unstable[-1] + 1] ** 2 if unstable else p_lo
    return RouthBoundary(float(factor), tuple(r * r for r in roots), hurwitz,
                         time.perf_counter() - start)


def pd_noncolocated_neutral_stiffness(J1: float, J2: float, K_R: float, K_P: float,
                                      damping_ratio: float) -> float:
    """Closed-form neutral stiffness of a PD rate loop with the sensor on body 2.

    Ideal sensor and actuator, torque on body 1. The interface keeps the damping
    ratio ``zeta`` of its cantilever mode, ``D = c sqrt(K)`` with
    ``c = 2 zeta sqrt(J2)`` (the seed's ``d = 2 zeta J (2 pi f)``). Seed eq 8
    closed by ``K_R + K_P/s`` gives the quartic ``a4 s^4 + ... + a0`` with
    ``a4 = J1 J2``, ``a3 = S D``, ``a2 = S K + K_R D``, ``a1 = K_R K + K_P D``,
    ``a0 = K_P K`` (``S = J1 + J2``), all positive, so it is Hurwitz iff
    ``a3 a2 a1 - a3^2 a0 - a4 a1^2 > 0``. With ``w = sqrt(K)`` this is, after
    dividing by ``w^2``, the cubic

        S^2 c K_R w^3 + K_R^2 (S c^2 - J1 J2) w^2 + K_R K_P c (S c^2 - 2 J1 J2) w
            - J1 J2 K_P^2 c^2 > 0,

    negative at ``w = 0`` and positive for large ``w``: the neutral stiffness is
    the square of its largest real root.

    Parameters
    ----------
    J1 : float
        Inertia of body 1, kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.
    K_R : float
        Rate gain, N*m*s/rad.
    K_P : float
        Position gain, N*m/rad.
    damping_ratio : float
        Damping ratio ``zeta`` of the cantilever mode (dimensionless).

    Returns
    -------
    float
        Neutral stiffness, N*m/rad.

    Raises
    ------
    ValueError
        If an inertia, gain or the damping ratio is not positive.
    """
    if not (J1 > 0 and J2 > 0 and K_R > 0 and K_P > 0 and damping_ratio > 0):
        raise ValueError("need positive inertias, gains and damping ratio")
    S, P, c = J1 + J2, J1 * J2, 2 * damping_ratio * math.sqrt(J2)
    cubic = [S * S * c * K_R, K_R**2 * (S * c * c - P), K_R * K_P * c * (S * c * c - 2 * P),
             -P * K_P**2 * c * c]
    roots = np.roots(cubic)
    real = roots[np.abs(roots.imag) <= 1e-9 * np.abs(roots)].real
    return float(real.max() ** 2)


# --- the seed's single-axis case (Fig 4-2) --------------------------------------------


@dataclass(frozen=True)
class SingleAxisCase:
    """The single-axis flexible-interface loop of seed 000 section 4.1 (Fig 4-2).

    Attributes
    ----------
    inertia_1_kgm2 : float, optional
        Inertia of the actuator body, kg*m^2.
    inertia_2_kgm2 : float, optional
        Inertia of the far body, kg*m^2.
    bandwidth_hz : float, optional
        Loop bandwidth of the Table 2-4 gains, Hz.
    damping_ratio : float, optional
        Interface damping ratio (dimensionless).
    reference_hz : float, optional
        Reference interface frequency (cantilever, p = 1), Hz.
    f_lo_hz, f_hi_hz : float, optional
        Interface-frequency range searched, Hz.
    """

    inertia_1_kgm2: float = 100.4
    inertia_2_kgm2: float = 5151.0
    bandwidth_hz: float = 2.0
    damping_ratio: float = 0.01
    reference_hz: float = 5.0
    f_lo_hz: float = 0.05
    f_hi_hz: float = 100.0


def make_loop(config: SingleAxisCase, sensor_body: int, J1: float | None = None,
              J2: float | None = None, ideal_pd: bool = False) -> TwoInertiaLoop:
    """The two-inertia loop of ``config``; gains on ``J1 + J2``.

    Parameters
    ----------
    config : SingleAxisCase
        The case.
    sensor_body : {1, 2}
        Body carrying the gyro.
    J1, J2 : float, optional
        Inertias replacing the case's, kg*m^2.
    ideal_pd : bool, optional
        True gives a PD law (integral gain zero) without the gyro and torquer lags.

    Returns
    -------
    TwoInertiaLoop
        The loop, with the reference stiffness ``J2 (2 pi reference_hz)^2`` (N*m/rad)
        and the damping of ``damping_ratio`` (N*m*s/rad).
    """
    J1 = config.inertia_1_kgm2 if J1 is None else J1
    J2 = config.inertia_2_kgm2 if J2 is None else J2
    sa = calibrated()
    gains = table_gains(J1 + J2, config.bandwidth_hz)
    lags = () if ideal_pd else (Gyro(sa.gyro_hz, sa.gyro_damping).ss(),
                                Torquer(sa.torquer_hz).ss())
    if ideal_pd:
        gains = PIDGains(gains.K_R, gains.K_P, 0.0)
    K = J2 * (TWO_PI * config.reference_hz) ** 2
    return TwoInertiaLoop(J1, J2, K, 2 * config.damping_ratio * math.sqrt(K * J2), gains,
                          sensor_body, lags)


def cantilever_hz(loop: TwoInertiaLoop, p: float) -> float:
    """Cantilever interface frequency at stiffness factor ``p``.

    Parameters
    ----------
    loop : TwoInertiaLoop
        The loop (its ``K_ref`` and ``J2``).
    p : float
        Stiffness factor (dimensionless).

    Returns
    -------
    float
        ``sqrt(p K_ref / J2) / 2 pi``, Hz.
    """
    return math.sqrt(p * loop.K_ref / loop.J2) / TWO_PI
