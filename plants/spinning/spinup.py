"""Closed-form errors of spinning up and thrusting a symmetric rigid body.

Notation: ``lam = Iz/Ix - 1`` (-1 < lam <= 1), spin rate ``s0`` (rad/s), spin-up time
``t1`` (s) at constant roll torque from rest, effective spin-jet misalignment ``gamma``
(rad), tip-off rate ``omega0`` (rad/s, real: it defines the inertial X0 axis), rocket
misalignment ``eps`` (rad) and cross-axis acceleration ``N = l F eps / Ix`` (rad/s^2).
Complex angles are ``X + iY``-type pairs in rad; the small-angle theory holds while
they stay below about 0.1 rad.

* Spin-up: the coefficients ``K1 ... K4`` (Fresnel-type integrals), the wobble
  ``beta = gamma K1 + omega0 K2``, the inertial displacement ``alpha_I = a0 + gamma K3 +
  omega0 K4`` of the body z-axis, and the angular-momentum direction
  ``-i alpha_I + beta exp(i s0 t1/2)``; bounds, the ``t1 -> 0`` and sphere limits.
* Thrusting at constant spin: body rate, inertial attitude ``alpha_I(t)``, the velocity
  dispersion ``alpha(t)``, its limits, maximum envelope, nulling conditions and final
  wobble (:class:`ThrustPhase`); the zero-spin burn (:func:`zero_spin_burn`).
* Despin by rigid-cord yo-yo (:class:`YoYo`).
* Non-rigid bodies: energy ratio, precession rates and a damped-element model of the
  tumble rate (:func:`tumble_rate_radps`).
* How independent errors combine (:func:`combine_errors`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.optimize
import scipy.special


def fresnel_e(v):
    """``E(v) = C(v) + i S(v) = int_0^v exp(i pi u^2/2) du`` (vectorised).

    Parameters
    ----------
    v : float or array_like
        Argument (dimensionless).

    Returns
    -------
    complex or numpy.ndarray
        ``E(v)`` (dimensionless).
    """
    s, c = scipy.special.fresnel(v)
    return c + 1j * s


@dataclass(frozen=True)
class FresnelPeak:
    """Largest ``|C(v) + i S(v)|`` over ``v >= 0``: the "0.95" of the bounds (33), (36).

    Attributes
    ----------
    argument : float
        ``v`` of the peak (dimensionless).
    modulus : float
        ``|E(v)|`` there (dimensionless).
    """

    argument: float
    modulus: float


@functools.cache
def fresnel_peak() -> FresnelPeak:
    """Locate the peak of ``|E(v)|`` (the first maximum, near ``v = 1.21``).

    Returns
    -------
    FresnelPeak
        Its argument and modulus (cached).
    """
    res = scipy.optimize.minimize_scalar(lambda v: -abs(fresnel_e(v)), bounds=(0.5, 2.0),
                                         method="bounded", options={"xatol": 1e-10})
    return FresnelPeak(float(res.x), float(-res.fun))


# ----------------------------------------------------------------------------------------
# Spin-up (constant roll torque Nz = s0/t1 from rest)


@dataclass(frozen=True)
class SpinUpCoefficients:
    """``K1 ... K4`` of eqs (19), (20), (24), (25) for one shape and spin-up.

    Attributes
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    spin_rate_radps : float
        Final spin ``s0``, rad/s.
    spinup_time_s : float
        Torque time ``t1``, s.
    k1 : complex
        Wobble per rad of jet misalignment ``gamma`` (rad/rad).
    k2_s : complex
        Wobble per rad/s of tip-off rate, s.
    k3 : complex
        Inertial displacement per rad of ``gamma`` (rad/rad).
    k4_s : complex
        Inertial displacement per rad/s of tip-off rate, s.
    """

    lam: float
    spin_rate_radps: float
    spinup_time_s: float
    k1: complex
    k2_s: complex
    k3: complex
    k4_s: complex

    @property
    def spin_phase_rad(self) -> float:
        """Spin angle turned during spin-up, ``s0 t1/2`` (rad)."""
        return self.spin_rate_radps * self.spinup_time_s / 2


def _check_shape(lam: float) -> None:
    if not -1 < lam <= 1:
        raise ValueError(f"lam = Iz/Ix - 1 must lie in (-1, 1], got {lam!r}")


def _conj_if(z, flag: bool):
    return np.conj(z) if flag else z


def _k3(lam: float, s0: float, t1: float) -> complex:
    """Eq (31): a quadrature of a Fresnel function; ``lam = 0`` in closed form."""
    if lam == 0:
        return 1j * (1 - np.exp(0.5j * s0 * t1))
    ratio = math.sqrt(abs(lam) / (1 + lam))
    u2 = math.sqrt((1 + lam) * s0 * t1 / math.pi)

    def integrand(u):
        return np.exp(0.5j * math.pi * u * u) * _conj_if(fresnel_e(u * ratio), lam > 0)

    value, _ = scipy.integrate.quad(integrand, 0.0, u2, complex_func=True, limit=400,
                                    epsabs=1e-13, epsrel=1e-11)
    return complex(math.pi / ratio * value)


def spinup_coefficients(lam: float, spin_rate_radps: float,
                        spinup_time_s: float) -> SpinUpCoefficients:
    """``K1 ... K4`` from the Fresnel forms (29)-(32).

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    spin_rate_radps : float
        Final spin ``s0``, rad/s, reached at constant roll torque.
    spinup_time_s : float
        Torque time ``t1``, s; 0 gives the instantaneous limits
        ``K1 = 1, K2 = 1/((1+lam) s0), K3 = K4 = 0``.

    Returns
    -------
    SpinUpCoefficients
        The four coefficients (rad/rad and s).
    """
    _check_shape(lam)
    s0, t1 = float(spin_rate_radps), float(spinup_time_s)
    k2 = np.exp(0.5j * lam * s0 * t1) / ((1 + lam) * s0)
    if t1 == 0:
        return SpinUpCoefficients(lam, s0, t1, 1 + 0j, complex(k2), 0j, 0j)
    if lam == 0:
        k1 = 1 + 0j
    else:
        u1 = math.sqrt(abs(lam) * s0 * t1 / math.pi)
        k1 = (math.sqrt(math.pi / (abs(lam) * s0 * t1)) * np.exp(0.5j * lam * s0 * t1)
              * _conj_if(fresnel_e(u1), lam > 0))
    u2 = math.sqrt((1 + lam) * s0 * t1 / math.pi)
    k4 = math.sqrt(math.pi * t1 / ((1 + lam) * s0)) * fresnel_e(u2)
    return SpinUpCoefficients(lam, s0, t1, complex(k1), complex(k2), _k3(lam, s0, t1),
                              complex(k4))


@dataclass(frozen=True)
class SpinUpBounds:
    """Bounds (33), (34), (36) and the scale of (35).

    Attributes
    ----------
    k1_max : float
        ``|K1| <= 0.9491 (pi/(|lam| s0 t1))^1/2`` (dimensionless).
    k2_abs_s : float
        ``|K2| = 1/((1 + lam) s0)`` exactly, s.
    k3_scale : float
        ``((1 + lam)/|lam|)^1/2``; the seed bounds ``|K3|`` by this times an
        unspecified finite number (dimensionless).
    k4_max_s : float
        ``|K4| <= 0.9491 (pi t1/((1 + lam) s0))^1/2``, s.
    """

    k1_max: float
    k2_abs_s: float
    k3_scale: float
    k4_max_s: float


def spinup_bounds(lam: float, spin_rate_radps: float, spinup_time_s: float) -> SpinUpBounds:
    """Bounds on ``|K1| ... |K4|``.

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless). Nonzero.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    spinup_time_s : float
        Torque time ``t1``, s (> 0).

    Returns
    -------
    SpinUpBounds
        The bounds (dimensionless and s).
    """
    _check_shape(lam)
    s0, t1, peak = spin_rate_radps, spinup_time_s, fresnel_peak().modulus
    return SpinUpBounds(peak * math.sqrt(math.pi / (abs(lam) * s0 * t1)), 1 / ((1 + lam) * s0),
                        math.sqrt((1 + lam) / abs(lam)),
                        peak * math.sqrt(math.pi * t1 / ((1 + lam) * s0)))


@dataclass(frozen=True)
class SpinUpErrors:
    """Errors at the end of spin-up (complex).

    Attributes
    ----------
    beta : complex
        Wobble (eq 21) in body axes, rad: its modulus is the half-angle of the cone
        the z-axis then describes about the angular momentum.
    alpha_I : complex
        Inertial displacement of the body z-axis, ``theta exp(i phi)`` (eq 26), rad.
    spin_phase_rad : float
        ``s0 t1/2``, rad, which turns body-axis ``beta`` into inertial axes.
    """

    beta: complex
    alpha_I: complex
    spin_phase_rad: float

    @property
    def spin_axis_direction(self) -> complex:
        """Inertial ``X + iY`` of the body z-axis, ``-i alpha_I`` (rad)."""
        return -1j * self.alpha_I

    @property
    def momentum_direction(self) -> complex:
        """Inertial ``X + iY`` of the angular momentum, ``-i alpha_I + beta exp(i s0 t1/2)``
        (rad): the vector sum when the phase is known."""
        return self.spin_axis_direction + self.beta * np.exp(1j * self.spin_phase_rad)

    @property
    def seed_error(self) -> complex:
        """``E = beta - i alpha_I`` as eq (28) prints it (without the spin phase), rad."""
        return self.beta + self.spin_axis_direction

    @property
    def rss(self) -> float:
        """``(|alpha_I|^2 + |beta|^2)^1/2`` (eq 27) for a random phase after a coast (rad)."""
        return math.hypot(abs(self.alpha_I), abs(self.beta))

    @property
    def max_axis_excursion(self) -> float:
        """Largest angle of the coning z-axis from ``Z0``: ``|momentum| + |beta|`` (rad)."""
        return abs(self.momentum_direction) + abs(self.beta)


def spinup_errors(coefficients: SpinUpCoefficients, jet_misalignment_rad: complex,
                  tipoff_rate_radps: float, initial_displacement_rad: complex = 0j
                  ) -> SpinUpErrors:
    """Wobble and inertial displacement after spin-up, eqs (21) and (26).

    Parameters
    ----------
    coefficients : SpinUpCoefficients
        ``K1 ... K4`` of the spin-up.
    jet_misalignment_rad : complex
        Effective misalignment ``gamma``, rad (complex gives its direction from the
        tip-off axis).
    tipoff_rate_radps : float
        Transverse rate ``omega0`` at the start, rad/s.
    initial_displacement_rad : complex, optional
        ``a0 = theta0 + theta0' dt``, rad, from release to the start of spin-up.

    Returns
    -------
    SpinUpErrors
        Wobble and inertial displacement, rad.
    """
    c = coefficients
    return SpinUpErrors(jet_misalignment_rad * c.k1 + tipoff_rate_radps * c.k2_s,
                        initial_displacement_rad + jet_misalignment_rad * c.k3
                        + tipoff_rate_radps * c.k4_s, c.spin_phase_rad)


def instantaneous_spinup_error(lam: float, spin_rate_radps: float,
                               jet_misalignment_rad: float, tipoff_rate_radps: float) -> float:
    """``t1 -> 0`` estimate (37), ``gamma + omega0/((1 + lam) s0)``.

    The seed calls it usually the lowest value; it is an order-of-magnitude estimate.

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    jet_misalignment_rad : float
        Effective misalignment ``gamma``, rad.
    tipoff_rate_radps : float
        Tip-off rate ``omega0``, rad/s.

    Returns
    -------
    float
        The error, rad.
    """
    return jet_misalignment_rad + tipoff_rate_radps / ((1 + lam) * spin_rate_radps)


def sphere_spinup_error(spin_rate_radps: float, spinup_time_s: float,
                        jet_misalignment_rad: float, tipoff_rate_radps: float) -> complex:
    """``E = E_x + i E_y`` of eq (28) for a sphere (``lam = 0``), section III-I.

    Parameters
    ----------
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    spinup_time_s : float
        Torque time ``t1``, s.
    jet_misalignment_rad : float
        Effective misalignment ``gamma``, rad.
    tipoff_rate_radps : float
        Tip-off rate ``omega0``, rad/s.

    Returns
    -------
    complex
        The error, rad.
    """
    s0, t1, g, w0 = spin_rate_radps, spinup_time_s, jet_misalignment_rad, tipoff_rate_radps
    half = s0 * t1 / 2
    root = math.sqrt(math.pi * t1 / s0)
    e = fresnel_e(math.sqrt(s0 * t1 / math.pi))
    return complex(g * (2 - math.cos(half)) + w0 / s0 + w0 * root * e.imag,
                   -g * math.sin(half) - w0 * root * e.real)


def combine_errors(terms: Sequence[complex], phases_known: bool) -> float:
    """Magnitude of independent error terms.

    Parameters
    ----------
    terms : sequence of complex
        The error terms, rad.
    phases_known : bool
        True gives the vector sum ``|sum terms|`` (an immediate maneuver, eq 28);
        False the root-sum-square (random relative phase after a coast, eq 27).

    Returns
    -------
    float
        The combined error, rad.
    """
    if phases_known:
        return float(abs(sum(terms)))
    return float(math.sqrt(sum(abs(t) ** 2 for t in terms)))


# ----------------------------------------------------------------------------------------
# Thrusting at constant spin (section IV)


@dataclass(frozen=True)
class ThrustPhase:
    """A constant-mass burn at spin ``s0`` with body-fixed thrust misalignment.

    At ignition the z-axis wobbles at ``theta0`` about the angular momentum, which
    defines ``Z0``; ``omega0 = i (1 + lam) s0 theta0`` (eq 52), ``alpha_I(0) = theta0``.
    Thrust is constant, through the roll axis (no roll torque).

    Attributes
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless). Nonzero.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    cross_accel_radps2 : float
        ``N = l F eps/Ix``, rad/s^2, real and positive (worst case).
    misalignment_rad : float
        ``eps``, rad.
    initial_wobble_rad : float
        ``theta0``, rad, the spin-up wobble.
    """

    lam: float
    spin_rate_radps: float
    cross_accel_radps2: float
    misalignment_rad: float
    initial_wobble_rad: float

    def __post_init__(self):
        _check_shape(self.lam)
        if self.lam == 0:
            raise ValueError("the thrust-phase closed forms need lam != 0 (a sphere has no "
                             "body-fixed gyroscopic stability); see asymptotic_dispersion")

    @property
    def _terms(self) -> tuple[float, float, float]:
        """Amplitudes of the spin term, the precession term and the bias (eq 67 / 72)."""
        lam, s0, n = self.lam, self.spin_rate_radps, self.cross_accel_radps2
        spin = self.misalignment_rad / s0 - n / (lam * s0**3)
        precession = (n / (lam * (lam + 1) ** 2 * s0**3)
                      - self.initial_wobble_rad / ((lam + 1) * s0))
        return spin, precession, self.asymptotic_dispersion

    def body_rate(self, t_s) -> np.ndarray:
        """``omega(t)`` of eq (43).

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.

        Returns
        -------
        numpy.ndarray
            Complex transverse body rate, rad/s.
        """
        lam, s0, n = self.lam, self.spin_rate_radps, self.cross_accel_radps2
        w0 = 1j * (1 + lam) * s0 * self.initial_wobble_rad
        centre = 1j * n / (lam * s0)
        return (w0 - centre) * np.exp(1j * lam * s0 * np.asarray(t_s)) + centre

    def attitude(self, t_s) -> np.ndarray:
        """Inertial attitude ``alpha_I(t)`` of eq (54).

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.

        Returns
        -------
        numpy.ndarray
            Complex attitude, rad.
        """
        lam, s0, n, th0 = (self.lam, self.spin_rate_radps, self.cross_accel_radps2,
                           self.initial_wobble_rad)
        t = np.asarray(t_s)
        return (th0 + (n / (lam * (lam + 1) * s0**2) - th0) * (1 - np.exp(1j * (1 + lam) * s0 * t))
                - n / (lam * s0**2) * (1 - np.exp(1j * s0 * t)))

    def dispersion_integral(self, t_s) -> np.ndarray:
        """``int_0^t F_c/F dt``: the bracket of eq (63).

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.

        Returns
        -------
        numpy.ndarray
            Complex integral, rad*s.
        """
        spin, precession, bias = self._terms
        t = np.asarray(t_s)
        s0 = self.spin_rate_radps
        return (spin * np.expm1(1j * s0 * t) + precession * np.expm1(1j * (1 + self.lam) * s0 * t)
                + 1j * bias * t)

    def cross_velocity(self, t_s, thrust_accel_mps2: float) -> np.ndarray:
        """Cross velocity ``v_c = vX + i vY`` of eq (63).

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.
        thrust_accel_mps2 : float
            Thrust acceleration ``F/m``, m/s^2.

        Returns
        -------
        numpy.ndarray
            Complex cross velocity, m/s.
        """
        return thrust_accel_mps2 * self.dispersion_integral(t_s)

    def dispersion(self, t_s) -> np.ndarray:
        """Velocity dispersion ``alpha(t) = v_c/v_z`` of eq (67).

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.

        Returns
        -------
        numpy.ndarray
            Complex dispersion, rad; at ``t = 0`` its limit ``i (eps - theta0)``.
        """
        t = np.asarray(t_s, dtype=float)
        safe = np.where(t > 0, t, 1.0)
        return np.where(t > 0, self.dispersion_integral(safe) / safe,
                        1j * (self.misalignment_rad - self.initial_wobble_rad))

    @property
    def initial_dispersion(self) -> float:
        """``alpha_0 = |eps - theta0|`` (rad), eq (71)."""
        return abs(self.misalignment_rad - self.initial_wobble_rad)

    @property
    def asymptotic_dispersion(self) -> float:
        """``alpha_inf = N/((1 + lam) s0^2)`` (rad), eq (69)."""
        return self.cross_accel_radps2 / ((1 + self.lam) * self.spin_rate_radps**2)

    def envelope(self, t_s) -> np.ndarray:
        """Maximum envelope of ``|alpha(t)|``, eqs (74)-(75).

        General form ``((2S/t)^2 + (S/t + alpha_inf)^2)^1/2`` with ``S = |K1| + |K2|``.

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.

        Returns
        -------
        numpy.ndarray
            Envelope, rad; ``inf`` at 0.
        """
        spin, precession, bias = self._terms
        amplitude = abs(spin) + abs(precession)
        t = np.asarray(t_s, dtype=float)
        with np.errstate(divide="ignore"):
            return np.hypot(2 * amplitude / t, amplitude / t + bias)

    @property
    def nulling_cross_accel_radps2(self) -> float:
        """``N = lam (lam + 1) s0^2 theta0`` (rad/s^2) that nulls the precession term."""
        return self.lam * (self.lam + 1) * self.spin_rate_radps**2 * self.initial_wobble_rad

    @property
    def nulling_misalignment_rad(self) -> float:
        """``eps = N/(lam s0^2)`` (rad) that nulls the spin term."""
        return self.cross_accel_radps2 / (self.lam * self.spin_rate_radps**2)

    def final_wobble(self, t_s) -> np.ndarray:
        """Wobble ``|omega(t)|/((1 + lam) s0)`` during the burn, eqs (18), (43).

        Parameters
        ----------
        t_s : float or array_like
            Time since ignition, s.

        Returns
        -------
        numpy.ndarray
            Wobble, rad.
        """
        return np.abs(self.body_rate(t_s)) / ((1 + self.lam) * self.spin_rate_radps)

    @property
    def final_wobble_max(self) -> float:
        """``|theta0 - c| + |c|`` with ``c = N/(lam (lam + 1) s0^2)`` (rad), eq (68)."""
        c = self.cross_accel_radps2 / (self.lam * (self.lam + 1) * self.spin_rate_radps**2)
        return abs(self.initial_wobble_rad - c) + abs(c)

    def revolutions(self, burn_time_s: float) -> float:
        """``s0 tb/2 pi``: the seed's rule asks for at least 3.

        Parameters
        ----------
        burn_time_s : float
            Burn time ``tb``, s.

        Returns
        -------
        float
            Revolutions during the burn (dimensionless).
        """
        return self.spin_rate_radps * burn_time_s / (2 * math.pi)

    def impulse_constant(self, burn_time_s: float) -> float:
        """``K = I_T l eps/Iz = N tb/(1 + lam)``, so ``alpha_inf = K/(s0^2 tb)``.

        Eq 70, the constant of Fig. 19.

        Parameters
        ----------
        burn_time_s : float
            Burn time ``tb``, s.

        Returns
        -------
        float
            ``K``, rad/s.
        """
        return self.cross_accel_radps2 * burn_time_s / (1 + self.lam)


def asymptotic_dispersion(total_impulse_Ns: float, lever_arm_m: float, misalignment_rad: float,
                          spin_inertia_kgm2: float, spin_rate_radps: float,
                          burn_time_s: float) -> float:
    """``alpha_inf = (I_T l eps/Iz)/(s0^2 tb)``, eq (70); valid for a sphere too.

    Parameters
    ----------
    total_impulse_Ns : float
        Total impulse ``I_T``, N*s.
    lever_arm_m : float
        CM to thrust point ``l``, m.
    misalignment_rad : float
        Thrust misalignment ``eps``, rad.
    spin_inertia_kgm2 : float
        ``Iz``, kg*m^2.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    burn_time_s : float
        Burn time ``tb``, s.

    Returns
    -------
    float
        Asymptotic dispersion, rad.
    """
    return (total_impulse_Ns * lever_arm_m * misalignment_rad / spin_inertia_kgm2
            / (spin_rate_radps**2 * burn_time_s))


@dataclass(frozen=True)
class ZeroSpinBurn:
    """Velocity of a non-spinning burn with constant misalignment torque (Appendix D).

    Attributes
    ----------
    t_s : numpy.ndarray
        Times, s.
    cross_velocity_mps : numpy.ndarray
        ``V_x``, in the plane of the turn, m/s.
    axial_velocity_mps : numpy.ndarray
        ``V_z``, along the initial thrust axis, m/s.
    thrust_accel_mps2 : float
        ``F/m``, m/s^2.
    """

    t_s: np.ndarray
    cross_velocity_mps: np.ndarray
    axial_velocity_mps: np.ndarray
    thrust_accel_mps2: float

    @property
    def direction_error_rad(self) -> np.ndarray:
        """``atan(V_x/V_z)`` (rad), eq (D-5)."""
        return np.arctan2(self.cross_velocity_mps, self.axial_velocity_mps)

    @property
    def magnitude_error(self) -> np.ndarray:
        """``1 - |V|/(F t/m)`` (-): the speed lost to the turn."""
        with np.errstate(invalid="ignore"):
            return 1 - np.hypot(self.cross_velocity_mps, self.axial_velocity_mps) / (
                self.thrust_accel_mps2 * self.t_s)


def zero_spin_burn(thrust_accel_mps2: float, cross_accel_radps2: float, t_s,
                   initial_rate_radps: float = 0.0) -> ZeroSpinBurn:
    """Planar burn with ``theta = theta0' t + N t^2/2`` (eqs D-1 to D-4), exact in angle.

    Completing the square turns (D-3) into a Fresnel difference:
    ``V_z + i V_x = (F/m) (pi/N)^1/2 exp(-i theta0'^2/(2N)) [E(k (t + t0)) - E(k t0)]``
    with ``k = (N/pi)^1/2`` and ``t0 = theta0'/N``.

    Parameters
    ----------
    thrust_accel_mps2 : float
        ``F/m``, m/s^2.
    cross_accel_radps2 : float
        Angular acceleration ``N`` of the misalignment torque, rad/s^2 (> 0).
    t_s : array_like
        Times, s.
    initial_rate_radps : float, optional
        ``theta0'``, rad/s.

    Returns
    -------
    ZeroSpinBurn
        Cross and axial velocities, m/s.

    Raises
    ------
    ValueError
        If ``cross_accel_radps2`` is not positive.
    """
    if not cross_accel_radps2 > 0:
        raise ValueError(f"cross_accel_radps2 must be positive, got {cross_accel_radps2!r}")
    t = np.asarray(t_s, dtype=float)
    n, w0 = cross_accel_radps2, initial_rate_radps
    k, t0 = math.sqrt(n / math.pi), w0 / n
    v = (thrust_accel_mps2 * math.sqrt(math.pi / n) * np.exp(-0.5j * w0 * w0 / n)
         * (fresnel_e(k * (t + t0)) - fresnel_e(k * t0)))
    return ZeroSpinBurn(t, v.imag, v.real, thrust_accel_mps2)


# ----------------------------------------------------------------------------------------
# Despin (Appendix E)


@dataclass(frozen=True)
class YoYo:
    """Rigid-cord yo-yo despinner: two weights on cords wrapped at radius ``a``.

    The exact unwinding (massless inextensible cords) has unwound length
    ``l = a omega0 t`` and ``omega/omega0 = (c - l^2)/(c + l^2)`` with
    ``c = (I + 2 m a^2)/(2 m)``; the cords are released at ``l = R``.

    Attributes
    ----------
    spin_inertia_kgm2 : float
        Spin-axis inertia ``I`` of the body without the weights, kg*m^2.
    weight_mass_kg : float
        Mass ``m`` of one weight, kg.
    radius_m : float
        ``a``, spin axis to the cord attachment, m.
    """

    spin_inertia_kgm2: float
    weight_mass_kg: float
    radius_m: float

    @property
    def _c(self) -> float:
        return (self.spin_inertia_kgm2 + 2 * self.weight_mass_kg * self.radius_m**2) / (
            2 * self.weight_mass_kg)

    def cord_length_m(self, spin_ratio: float) -> float:
        """Cord length ``R`` for final/initial spin ``omega/omega0`` (eq E-1).

        The ratio does not depend on ``omega0``.

        Parameters
        ----------
        spin_ratio : float
            ``omega/omega0`` after release (dimensionless).

        Returns
        -------
        float
            ``R``, m.
        """
        return math.sqrt(self._c * (1 - spin_ratio) / (1 + spin_ratio))

    @property
    def full_despin_cord_m(self) -> float:
        """``R0 = ((I + 2 m a^2)/(2 m))^1/2`` (m) that stops the spin."""
        return math.sqrt(self._c)

    def spin_ratio(self, unwound_length_m) -> np.ndarray:
        """``omega/omega0`` after unwinding ``l``.

        Parameters
        ----------
        unwound_length_m : float or array_like
            Unwound length ``l``, m.

        Returns
        -------
        numpy.ndarray
            Spin ratio (dimensionless).
        """
        l2 = np.asarray(unwound_length_m, dtype=float) ** 2
        return (self._c - l2) / (self._c + l2)

    def despin_time_s(self, initial_spin_radps: float, spin_ratio: float) -> float:
        """Time to unwind the cord for ``spin_ratio``: ``R/(a omega0)``.

        Parameters
        ----------
        initial_spin_radps : float
            ``omega0``, rad/s.
        spin_ratio : float
            Final over initial spin (dimensionless).

        Returns
        -------
        float
            Time, s.
        """
        return self.cord_length_m(spin_ratio) / (self.radius_m * initial_spin_radps)

    def cord_tension_N(self, initial_spin_radps: float, unwound_length_m) -> np.ndarray:
        """Tension in each cord at unwound length ``l``: ``2 c I omega0^2 l/(c + l^2)^2``.

        From ``I omega' = -2 T a``.

        Parameters
        ----------
        initial_spin_radps : float
            ``omega0``, rad/s.
        unwound_length_m : float or array_like
            Unwound length ``l``, m.

        Returns
        -------
        numpy.ndarray
            Tension, N.
        """
        l = np.asarray(unwound_length_m, dtype=float)
        return (2 * self._c * self.spin_inertia_kgm2 * initial_spin_radps**2 * l
                / (self._c + l * l) ** 2)

    def max_tension_N(self, initial_spin_radps: float, cord_length_m: float) -> float:
        """Largest cord tension for a cord of length ``R``.

        At ``l = (c/3)^1/2``, where it is ``(3 3^1/2/8) I omega0^2 / c^1/2``, or at
        release for a shorter cord.

        Parameters
        ----------
        initial_spin_radps : float
            ``omega0``, rad/s.
        cord_length_m : float
            ``R``, m.

        Returns
        -------
        float
            Tension, N.
        """
        return float(self.cord_tension_N(initial_spin_radps,
                                         min(cord_length_m, math.sqrt(self._c / 3))))


# ----------------------------------------------------------------------------------------
# Not-so-rigid bodies (section V)


def energy_ratio(lam: float, wobble_rad) -> np.ndarray:
    """``T/T0 = 1 + lam sin^2 theta`` at constant angular momentum (eq 79).

    Energy loss can only raise ``theta`` if ``lam < 0`` (spin about the minor axis).

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    wobble_rad : float or array_like
        Wobble ``theta``, rad.

    Returns
    -------
    numpy.ndarray
        Kinetic-energy ratio (dimensionless).
    """
    return 1 + lam * np.sin(np.asarray(wobble_rad)) ** 2


def wobble_energy_slope(lam: float, wobble_rad) -> np.ndarray:
    """``d theta/d(T/T0) = 1/(lam sin 2 theta)``, eq (80).

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    wobble_rad : float or array_like
        Wobble ``theta``, rad.

    Returns
    -------
    numpy.ndarray
        Slope, rad per unit energy ratio.
    """
    return 1 / (lam * np.sin(2 * np.asarray(wobble_rad)))


@dataclass(frozen=True)
class PrecessionRates:
    """Torque-free rates at wobble ``theta`` with ``theta' = 0`` (eqs 86, 87).

    Attributes
    ----------
    precession_radps : float
        ``phi' = (1 + lam) s0``, rad/s.
    relative_spin_radps : float
        ``psi' = -lam s0 cos theta``, rad/s, the rate at which a body element sees the
        fluctuating forces.
    """

    precession_radps: float
    relative_spin_radps: float


def precession_rates(lam: float, spin_rate_radps: float, wobble_rad: float) -> PrecessionRates:
    """Eqs (86)-(87) with ``theta' = 0``.

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    spin_rate_radps : float
        ``s0``, the spin at zero wobble, rad/s.
    wobble_rad : float
        Wobble ``theta``, rad.

    Returns
    -------
    PrecessionRates
        Precession and relative spin rates, rad/s.
    """
    return PrecessionRates((1 + lam) * spin_rate_radps,
                           -lam * spin_rate_radps * math.cos(wobble_rad))


@dataclass(frozen=True)
class DampedElement:
    """A flexible mass element modelled as a linear oscillator (eq 90).

    Attributes
    ----------
    mass_kg : float
        Element mass ``dm``, kg.
    natural_freq_radps : float
        ``omega_n``, rad/s.
    quality_factor : float
        ``Q`` (dimensionless) of the damping term ``(omega_n/Q) u'`` of eq (90).
    radius_m : float
        Distance ``rho`` from the roll axis, m.
    axial : bool, optional
        The element flexes along the roll axis (True) or in the ``xi-eta`` plane
        (False); this picks the fluctuating acceleration of eq (89).
    """

    mass_kg: float
    natural_freq_radps: float
    quality_factor: float
    radius_m: float
    axial: bool = True


def fluctuating_accel_per_spin2(lam: float, wobble_rad: float, radius_m: float,
                                axial: bool) -> float:
    """Amplitude ``C1`` of the fluctuating acceleration ``s0^2 C1 cos psi``.

    Axial: ``rho (1 + lam)(1 - lam) sin theta cos theta`` (eq 89, rebuilt from eq 84);
    in-plane: ``-rho (1 + lam)^2 cos^2 theta`` (eq 89 as printed).

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    wobble_rad : float
        Wobble ``theta``, rad.
    radius_m : float
        Distance ``rho`` from the roll axis, m.
    axial : bool
        Axial (True) or in-plane (False) element.

    Returns
    -------
    float
        ``C1``, m/rad^2.
    """
    if axial:
        return radius_m * (1 + lam) * (1 - lam) * math.sin(wobble_rad) * math.cos(wobble_rad)
    return -radius_m * (1 + lam) ** 2 * math.cos(wobble_rad) ** 2


def dissipation_rate_W(lam: float, spin_rate_radps: float, wobble_rad: float,
                       element: DampedElement) -> float:
    """Cycle-averaged ``dT/dt`` of one element, eq (94).

    The element is forced at ``psi' = C2 s0`` (``C2 = -lam cos theta``) with amplitude
    ``s0^2 C1``; its steady response dissipates ``(omega_n/2Q) s0^6 C1^2 C2^2 /
    ((omega_n^2 - C2^2 s0^2)^2 + (omega_n C2 s0/Q)^2)`` per unit mass. Assumes the
    forcing changes slowly (``theta'`` much less than ``s0``).

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    wobble_rad : float
        Wobble ``theta``, rad.
    element : DampedElement
        The flexible element.

    Returns
    -------
    float
        ``dT/dt``, W (negative).
    """
    s0, wn, q = spin_rate_radps, element.natural_freq_radps, element.quality_factor
    c1 = fluctuating_accel_per_spin2(lam, wobble_rad, element.radius_m, element.axial)
    c2 = -lam * math.cos(wobble_rad)
    forcing = c2 * s0
    return -(element.mass_kg * wn / (2 * q) * s0**6 * c1**2 * c2**2
             / ((wn**2 - forcing**2) ** 2 + (wn * forcing / q) ** 2))


def tumble_rate_radps(lam: float, spin_inertia_kgm2: float, spin_rate_radps: float,
                      wobble_rad: float, element: DampedElement) -> float:
    """``theta' = <dT/dt>/(T0 lam sin 2 theta)``, eq (95), ``T0 = Iz s0^2/2``.

    Limits: a stiff, lightly damped element (``omega_n >> s0``, ``Q >> 1``) gives
    ``theta'`` proportional to ``s0^4``; heavy damping (``s0/Q >> omega_n >> s0``)
    to ``s0^2``; a soft element (``s0 >> omega_n``) is independent of ``s0``.

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless).
    spin_inertia_kgm2 : float
        ``Iz``, kg*m^2.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    wobble_rad : float
        Wobble ``theta``, rad.
    element : DampedElement
        The flexible element.

    Returns
    -------
    float
        Wobble growth rate ``theta'``, rad/s.
    """
    t0 = spin_inertia_kgm2 * spin_rate_radps**2 / 2
    return (dissipation_rate_W(lam, spin_rate_radps, wobble_rad, element)
            / (t0 * lam * math.sin(2 * wobble_rad)))


def tumble_time_s(lam: float, spin_inertia_kgm2: float, spin_rate_radps: float,
                  wobble_from_rad: float, wobble_to_rad: float, element: DampedElement) -> float:
    """Time for the wobble to grow between two angles: ``int d theta/theta'``.

    Parameters
    ----------
    lam : float
        Shape ``Iz/Ix - 1`` (dimensionless). Negative (the wobble of an oblate body decays instead).
    spin_inertia_kgm2 : float
        ``Iz``, kg*m^2.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    wobble_from_rad, wobble_to_rad : float
        Start and end wobble, rad, strictly inside (0, 90) deg, where ``theta'`` vanishes.
    element : DampedElement
        The flexible element.

    Returns
    -------
    float
        Time, s.

    Raises
    ------
    ValueError
        If ``lam >= 0``.
    """
    if lam >= 0:
        raise ValueError("the wobble grows only for lam < 0 (spin about the minor axis)")
    value, _ = scipy.integrate.quad(
        lambda th: 1 / tumble_rate_radps(lam, spin_inertia_kgm2, spin_rate_radps, th, element),
        wobble_from_rad, wobble_to_rad, limit=200)
    return value
