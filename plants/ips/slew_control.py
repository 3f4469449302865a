"""Eigenaxis slew commands and the rate + position + integral slew law (casadi form).

Command: a rotation of the controlled body about a fixed unit ``axis`` (reference
frame) by an angle profile ``theta(t)`` (rad) from a reference attitude, so the
commanded attitude is ``q_c = q_ref (x) [cos(theta/2), sin(theta/2) axis]`` and the
commanded rate, in commanded-body axes, is ``axis * theta'(t)`` (rad/s).

Law (seed 000 eqs 165-171; most of it is lost in the OCR, ref. section 3 and
FLAG 6, so what follows is a choice, stated here)::

    T = -torquer * [ K_R e_w + K_P e_q + K_I int e_q ]          (N*m, body axes)

* ``e_q`` (rad): the attitude error ``2 vec(dq)`` of ``dq = q_f^-1 (x) q_hat``,
  the quaternion form of the seed's ``theta3 - theta3c`` that stays exact at any
  slew angle. ``q_hat`` is the strapdown attitude: the gyro rate integrated by
  ``q_hat' = q_hat (x) [0, w_m] / 2`` from the true initial attitude (the seed's
  position is the integral of the gyro rate, L1339-1344).
* ``e_w = w_m - C(dq)' axis theta_f'`` (rad/s): the gyro rate minus the commanded
  rate (rate feedforward through the rate gain, the seed's ``w3 - w3c``).
* ``q_f``, ``theta_f``: the command passed through a replica of the gyro dynamics.
  The seed's law (ref. section 3) filters the whole bracket, command included,
  through the gyro lag; the replica is that structure in nonlinear form. Without
  it, the gyro lag ``2 zeta/w_n`` (4.5 ms for the calibrated 50 Hz gyro) times the
  peak slew rate would leave a 16-24 arcsec tracking bias, above every tracking
  error the seed reports.
* Gyro (seed eq 122, second order per body axis) and torquer (eq 128, first
  order) are the :mod:`design.loops` blocks. About a non-slewing reference the
  law linearises to the pointing chain ``K_R + K_P/s + K_I/s^2`` of
  :class:`design.loops.LoopChannel`.

Controller states (18): filtered command angle and rate (2), gyro rate and its
derivative per axis (6), strapdown quaternion (4), attitude-error integral (3,
rad*s), torquer output (3, N*m).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from arcsec.design import quaternion as quat
from arcsec.design.gains import PIDGains
from arcsec.design.loops import FirstOrderLag, SecondOrderLag

STATE_NAMES = ("cmd_theta", "cmd_rate", *(f"gyro_w{a}" for a in "xyz"),
               *(f"gyro_dw{a}" for a in "xyz"), *(f"qhat_{c}" for c in "wxyz"),
               *(f"int_e{a}" for a in "xyz"), *(f"torque_{a}" for a in "xyz"))
_GYRO, _GYRO_D, _QHAT, _INT = slice(2, 5), slice(5, 8), slice(8, 12), slice(12, 15)
#: The torquer-output states (N*m, body axes) within the controller state.
TORQUE = slice(15, 18)
_TANH_ACCEL_PEAK = 4 / (3 * np.sqrt(3))   # max |tanh''|, at tanh = 1/sqrt(3)


@dataclass(frozen=True)
class TanhProfile:
    """``theta(t) = A tanh((t_c - t)/tau)``, the seed's slew profiles (eqs 1-4).

    The rate is ``-(A/tau) sech^2((t_c - t)/tau)``. Works on floats, numpy arrays
    and casadi symbols.

    Attributes
    ----------
    amplitude_rad : float
        Amplitude A, rad.
    center_s : float
        Centre t_c (the peak-rate instant), s.
    tau_s : float
        Time constant tau, s.
    """

    amplitude_rad: float
    center_s: float
    tau_s: float

    def _tanh_sech2(self, t):
        lib = ca if isinstance(t, ca.SX | ca.MX | ca.DM) else np
        z = (self.center_s - t) / self.tau_s
        return lib.tanh(z), 1 / lib.cosh(z) ** 2

    def angle(self, t):
        """``theta`` at ``t``.

        Parameters
        ----------
        t : float, numpy.ndarray or casadi expression
            Time, s.

        Returns
        -------
        same type as ``t``
            Angle, rad.
        """
        return self.amplitude_rad * self._tanh_sech2(t)[0]

    def rate(self, t):
        """``theta'`` at ``t``.

        Parameters
        ----------
        t : float, numpy.ndarray or casadi expression
            Time, s.

        Returns
        -------
        same type as ``t``
            Rate, rad/s.
        """
        return -self.peak_rate_radps * self._tanh_sech2(t)[1]

    def accel(self, t):
        """``theta''`` at ``t``.

        Parameters
        ----------
        t : float, numpy.ndarray or casadi expression
            Time, s.

        Returns
        -------
        same type as ``t``
            Acceleration, rad/s^2.
        """
        tanh, sech2 = self._tanh_sech2(t)
        return -2 * self.amplitude_rad / self.tau_s**2 * tanh * sech2

    @property
    def peak_rate_radps(self) -> float:
        """``A / tau`` (rad/s), at ``t = t_c``."""
        return self.amplitude_rad / self.tau_s

    @property
    def peak_accel_radps2(self) -> float:
        """``(4 / 3 sqrt 3) A / tau^2`` (rad/s^2)."""
        return _TANH_ACCEL_PEAK * self.amplitude_rad / self.tau_s**2

    @property
    def peak_accel_offset_s(self) -> float:
        """Time from the rate peak to the acceleration peaks, ``tau atanh(1/sqrt 3)`` (s)."""
        return self.tau_s * float(np.arctanh(1 / np.sqrt(3)))

    @property
    def duration_s(self) -> float:
        """The seed's full slew, ``t = 0 .. 2 t_c`` (s)."""
        return 2 * self.center_s


@dataclass(frozen=True)
class EigenaxisSlew:
    """Rotation about a fixed unit ``axis`` (reference frame) by ``profile(t)``.

    Attributes
    ----------
    profile : TanhProfile
        Slew angle history (rad).
    axis : tuple of float
        Unit rotation axis, reference frame.
    reference : tuple of float, optional
        Attitude quaternion ``[w, x, y, z]`` at zero slew angle.
    """

    profile: TanhProfile
    axis: tuple[float, float, float]
    reference: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        n = np.asarray(self.axis, dtype=float)
        if not np.isclose(np.linalg.norm(n), 1.0, rtol=1e-12, atol=0):
            raise ValueError(f"slew axis must be a unit vector, got {self.axis}")

    def attitude(self, angle_rad):
        """Commanded quaternion for a slew angle.

        Parameters
        ----------
        angle_rad : float or casadi expression
            Slew angle, rad.

        Returns
        -------
        casadi.DM or casadi expression
            ``reference (x) rotation(axis, angle)``.
        """
        return quat.multiply(ca.DM(self.reference),
                             quat.from_axis_angle(ca.DM(self.axis), angle_rad))

    def rate_body(self, rate_radps):
        """Commanded rate in commanded-body axes for a slew rate.

        Parameters
        ----------
        rate_radps : float or casadi expression
            Slew rate, rad/s.

        Returns
        -------
        casadi.DM or casadi expression
            ``axis * rate``, rad/s (3 x 1).
        """
        return ca.DM(self.axis) * rate_radps


@dataclass(frozen=True)
class SlewController:
    """Per-axis gains (body axes x, y, z), the gyro and the torquer of the slew law.

    Attributes
    ----------
    gains : tuple of PIDGains
        Rate, position and integral gains of the x, y and z axes (SI).
    gyro : SecondOrderLag
        Gyro dynamics.
    torquer : FirstOrderLag
        Torquer dynamics.
    """

    gains: tuple[PIDGains, PIDGains, PIDGains]
    gyro: SecondOrderLag
    torquer: FirstOrderLag

    def _vec(self, name: str) -> ca.DM:
        return ca.DM([getattr(g, name) for g in self.gains])

    def dynamics(self, xc, omega, t, slew: EigenaxisSlew):
        """Controller state derivative and the applied torque.

        Parameters
        ----------
        xc : casadi expression
            Controller state (18, see the module docstring).
        omega : casadi expression
            The body's inertial rate, body axes, rad/s.
        t : casadi expression
            Time, s.
        slew : EigenaxisSlew
            The commanded slew.

        Returns
        -------
        xc_dot : casadi expression
            Controller state derivative.
        torque : casadi expression
            Applied torque, body axes, N*m.
        """
        wn, zeta = 2 * np.pi * self.gyro.freq_hz, self.gyro.damping
        lag = lambda y, ydot, target: wn**2 * (target - y) - 2 * zeta * wn * ydot  # noqa: E731
        theta_f, rate_f = xc[0], xc[1]
        w_m, qhat = xc[_GYRO], xc[_QHAT]
        dq = quat.multiply(quat.conjugate(slew.attitude(theta_f)), qhat)
        e_q = quat.error_vector(dq)
        e_w = w_m - quat.dcm(dq).T @ slew.rate_body(rate_f)
        command = -(self._vec("K_R") * e_w + self._vec("K_P") * e_q + self._vec("K_I") * xc[_INT])
        torque = xc[TORQUE]
        wT = 2 * np.pi * self.torquer.freq_hz
        xc_dot = ca.vertcat(rate_f, lag(theta_f, rate_f, slew.profile.angle(t)),
                            xc[_GYRO_D], lag(w_m, xc[_GYRO_D], omega), quat.rate(qhat, w_m),
                            e_q, wT * (command - torque))
        return xc_dot, torque

    def initial_state(self, slew: EigenaxisSlew, t0: float, torque) -> np.ndarray:
        """Controller state on the command at ``t0`` with zero error, applying ``torque``.

        Filter and gyro lag the command by ``2 zeta/w_n`` (their steady state on a
        ramp), the integral holds the torque.

        Parameters
        ----------
        slew : EigenaxisSlew
            The commanded slew.
        t0 : float
            Start time, s.
        torque : array_like
            Torque to apply at ``t0``, body axes, N*m.

        Returns
        -------
        numpy.ndarray
            Controller state (18,).
        """
        lag_s = 2 * self.gyro.damping / (2 * np.pi * self.gyro.freq_hz)
        pr = slew.profile
        theta_f = pr.angle(t0) - lag_s * pr.rate(t0)
        rate_f = pr.rate(t0) - lag_s * pr.accel(t0)
        axis = np.asarray(slew.axis, dtype=float)
        qhat = np.array(slew.attitude(theta_f)).ravel()
        integral = -np.asarray(torque, dtype=float) / np.array(self._vec("K_I")).ravel()
        return np.concatenate([[theta_f, rate_f], axis * rate_f, axis * pr.accel(t0), qhat,
                               integral, np.asarray(torque, dtype=float)])


def tracking_error(q_true, t, slew: EigenaxisSlew):
    """True attitude error: rotation vector of ``q_c(t)^-1 (x) q``.

    Parameters
    ----------
    q_true : casadi expression
        Attitude quaternion of the body.
    t : float or casadi expression
        Time, s.
    slew : EigenaxisSlew
        The commanded slew.

    Returns
    -------
    casadi expression
        Error rotation vector, body axes, rad.
    """
    dq = quat.multiply(quat.conjugate(slew.attitude(slew.profile.angle(t))), q_true)
    return quat.rotation_vector(dq)
