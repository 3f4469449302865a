"""Symmetric spinning rigid body: the complex-form linear plant and a nonlinear reference.

Linear plant (seed 002 section II). With ``omega = omega_x + i omega_y`` (body
transverse rate, rad/s), ``lam = Iz/Ix - 1`` and a constant spin ``s0`` (rad/s),
Euler's equations of a symmetric body reduce to one complex equation
``omega' - i lam s0 omega = N`` with ``N = (Lx + i Ly)/Ix`` (rad/s^2). The small-angle
attitude follows from the complex angle of attack ``a = theta exp(-i psi)``,
``a' + i s0 a = omega``, and the inertial attitude ``alpha_I = a exp(i s0 t) =
theta exp(i phi)`` (3-1-3 Euler angles). :func:`linear_plant` writes either frame as a
real ``control.StateSpace``:

* ``frame="body"``: states ``omega_x, omega_y`` (rad/s) and ``a_re, a_im`` (rad), inputs
  body-fixed torques ``torque_x, torque_y`` (N m). Poles ``i lam s0`` and ``-i s0``.
* ``frame="inertial"``: states ``Omega_X, Omega_Y`` (``omega exp(i s0 t)``, rad/s) and
  ``alpha_I_re, alpha_I_im`` (rad), inputs inertially fixed torques ``torque_X, torque_Y``
  (N m). Poles ``i (1 + lam) s0`` (the inertial precession) and a double zero.

The inertial direction of the body z-axis is ``X + iY = -i alpha_I`` (small angles).

Nonlinear reference: :func:`simulate` integrates Euler's equations of a body with
principal inertias ``(Ix, Ix, Iz)`` (possibly varying in time, without ``I' omega``
terms: expelled mass is no longer part of the body), quaternion attitude and, when
a force acts, the inertial velocity, with ``scipy.integrate.solve_ivp`` at tight
tolerances. Loads are body-fixed: :class:`SpinUpTorque` (spin jets with an effective
misalignment) and :class:`ThrustLoad` (a misaligned rocket, with optional jet damping).
:class:`BurningMotorBody` is the variable-mass body of the seed's Appendix B.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import control
import numpy as np
import scipy.integrate
from scipy.spatial.transform import Rotation

#: Relative and absolute tolerances of the nonlinear reference integration.
RTOL = 1e-11
ATOL = 1e-13


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class SymmetricBody:
    """A rigid body with ``Ix = Iy`` (transverse) and ``Iz`` (spin axis), SI units.

    Attributes
    ----------
    transverse_inertia_kgm2 : float
        ``Ix = Iy`` about the centre of mass, kg*m^2.
    spin_inertia_kgm2 : float
        ``Iz``, kg*m^2; the triangle inequality needs ``Iz <= 2 Ix``.
    mass_kg : float, optional
        Mass, kg; used only for the velocity under a force.
    """

    transverse_inertia_kgm2: float
    spin_inertia_kgm2: float
    mass_kg: float = 1.0

    def __post_init__(self):
        for name in ("transverse_inertia_kgm2", "spin_inertia_kgm2", "mass_kg"):
            _check_positive(name, getattr(self, name))
        if self.spin_inertia_kgm2 > 2 * self.transverse_inertia_kgm2:
            raise ValueError(f"spin_inertia_kgm2 = {self.spin_inertia_kgm2} breaks the triangle "
                             f"inequality Iz <= 2 Ix = {2 * self.transverse_inertia_kgm2}")

    @classmethod
    def from_shape(cls, lam: float, transverse_inertia_kgm2: float = 1.0,
                   mass_kg: float = 1.0) -> SymmetricBody:
        """The body with shape ``lam = Iz/Ix - 1`` and the given ``Ix``.

        Parameters
        ----------
        lam : float
            Shape ``Iz/Ix - 1`` (dimensionless, ``-1 < lam <= 1``).
        transverse_inertia_kgm2 : float, optional
            ``Ix``, kg*m^2.
        mass_kg : float, optional
            Mass, kg.

        Returns
        -------
        SymmetricBody
            The body.

        Raises
        ------
        ValueError
            If ``lam`` is outside ``(-1, 1]``.
        """
        if not -1 < lam <= 1:
            raise ValueError(f"lam = Iz/Ix - 1 must lie in (-1, 1], got {lam!r}")
        return cls(transverse_inertia_kgm2, (1 + lam) * transverse_inertia_kgm2, mass_kg)

    @property
    def lam(self) -> float:
        """Shape parameter ``Iz/Ix - 1`` (-): negative prolate, zero sphere, positive oblate."""
        return self.spin_inertia_kgm2 / self.transverse_inertia_kgm2 - 1

    def inertia_kgm2(self, t: float) -> tuple[float, float]:
        """``(Ix, Iz)`` (constant).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        tuple of float
            ``(Ix, Iz)``, kg*m^2.
        """
        return self.transverse_inertia_kgm2, self.spin_inertia_kgm2

    def mass(self, t: float) -> float:
        """Mass (constant).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Mass, kg.
        """
        return self.mass_kg


def _complex_gain(c: complex) -> np.ndarray:
    """Real 2x2 matrix of multiplication by ``c`` on ``[re, im]``."""
    return np.array([[c.real, -c.imag], [c.imag, c.real]])


def linear_plant(body: SymmetricBody, spin_rate_radps: float,
                 frame: str = "body") -> control.StateSpace:
    """The small-angle transverse dynamics at constant spin as a named ``StateSpace``.

    Parameters
    ----------
    body : SymmetricBody
        The symmetric body.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s, held constant (no roll torque).
    frame : {"body", "inertial"}, optional
        ``"body"``: body-fixed torques, states ``omega_x, omega_y, a_re, a_im``;
        ``"inertial"``: inertially fixed torques, states ``Omega_X, Omega_Y,
        alpha_I_re, alpha_I_im``; see the module docstring.

    Returns
    -------
    control.StateSpace
        Torque inputs (N*m); outputs are the states (rad/s and rad).

    Raises
    ------
    ValueError
        If ``frame`` is neither "body" nor "inertial".
    """
    s0, lam = float(spin_rate_radps), body.lam
    eye, zero = np.eye(2), np.zeros((2, 2))
    if frame == "body":
        A = np.block([[_complex_gain(1j * lam * s0), zero], [eye, _complex_gain(-1j * s0)]])
        states, inputs = ["omega_x", "omega_y", "a_re", "a_im"], ["torque_x", "torque_y"]
    elif frame == "inertial":
        A = np.block([[_complex_gain(1j * (1 + lam) * s0), zero], [eye, zero]])
        states = ["Omega_X", "Omega_Y", "alpha_I_re", "alpha_I_im"]
        inputs = ["torque_X", "torque_Y"]
    else:
        raise ValueError(f"frame must be 'body' or 'inertial', got {frame!r}")
    B = np.vstack([eye / body.transverse_inertia_kgm2, zero])
    return control.ss(A, B, np.eye(4), np.zeros((4, 2)), name=f"spinning-body-{frame}",
                      states=states, inputs=inputs, outputs=states)


def inertial_attitude(a_rad: np.ndarray, t_s: np.ndarray, spin_rate_radps: float) -> np.ndarray:
    """``alpha_I = a exp(i s0 t)`` from the body-frame angle of attack ``a``.

    Parameters
    ----------
    a_rad : numpy.ndarray
        Complex body-frame angle of attack, rad.
    t_s : numpy.ndarray
        Times, s.
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.

    Returns
    -------
    numpy.ndarray
        Complex inertial attitude ``alpha_I``, rad.
    """
    return np.asarray(a_rad) * np.exp(1j * spin_rate_radps * np.asarray(t_s))


# ----------------------------------------------------------------------------------------
# Nonlinear reference


class MassProperties(Protocol):
    """What :func:`simulate` needs of a body: ``(Ix, Iz)`` (kg m^2) and mass (kg) vs time."""

    def inertia_kgm2(self, t: float) -> tuple[float, float]:
        """``(Ix, Iz)`` at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        tuple of float
            ``(Ix, Iz)``, kg*m^2.
        """
        ...

    def mass(self, t: float) -> float:
        """Mass at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Mass, kg.
        """
        ...


class Loads(Protocol):
    """Body-fixed loads: torque given the body rates, force, and the times at which they jump.

    Attributes
    ----------
    breakpoints_s : tuple of float
        Times at which the loads jump, s (the integrator restarts there).
    """

    breakpoints_s: tuple[float, ...]

    def torque_Nm(self, t: float, omega_radps: np.ndarray) -> np.ndarray:
        """Body-fixed torque at ``t``.

        Parameters
        ----------
        t : float
            Time, s.
        omega_radps : numpy.ndarray
            Body rates ``(wx, wy, wz)``, rad/s.

        Returns
        -------
        numpy.ndarray
            Body-fixed torque ``(Lx, Ly, Lz)``, N*m.
        """
        ...

    def force_N(self, t: float) -> np.ndarray:
        """Body-fixed force at ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray
            Body-fixed force ``(Fx, Fy, Fz)``, N.
        """
        ...


@dataclass(frozen=True)
class SpinUpTorque:
    """Spin jets: roll torque ``Lz(t)`` for ``0 <= t < duration_s`` and the cross-plane
    torque ``gamma Lz`` of an effective jet misalignment (eq 14).

    Attributes
    ----------
    spin_torque_Nm : float
        Roll torque at ``t = 0``, N*m.
    duration_s : float
        Spin-up (torque) time ``t1``, s.
    jet_misalignment_rad : complex, optional
        ``gamma``, rad (its argument is the direction of the cross torque from the
        body x-axis).
    decay_time_s : float, optional
        ``Lz(t) = Lz(0) exp(-t/decay_time_s)``, s (a cold-gas blow-down); ``inf``
        gives the constant torque of the closed forms.
    """

    spin_torque_Nm: float
    duration_s: float
    jet_misalignment_rad: complex = 0j
    decay_time_s: float = math.inf

    @classmethod
    def for_final_spin(cls, body: SymmetricBody, final_spin_radps: float, duration_s: float,
                       jet_misalignment_rad: complex = 0j,
                       decay_time_s: float = math.inf) -> SpinUpTorque:
        """The profile that spins ``body`` from rest to ``final_spin_radps`` in ``duration_s``.

        Parameters
        ----------
        body : SymmetricBody
            The body (its ``Iz`` sets the torque).
        final_spin_radps : float
            Spin rate at ``duration_s``, rad/s.
        duration_s : float
            Spin-up time, s.
        jet_misalignment_rad : complex, optional
            Effective jet misalignment ``gamma``, rad.
        decay_time_s : float, optional
            Blow-down time constant, s (inf: constant torque).

        Returns
        -------
        SpinUpTorque
            The profile.
        """
        shape = (1.0 if math.isinf(decay_time_s)
                 else decay_time_s / duration_s * -math.expm1(-duration_s / decay_time_s))
        torque = body.spin_inertia_kgm2 * final_spin_radps / (duration_s * shape)
        return cls(torque, duration_s, jet_misalignment_rad, decay_time_s)

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        """The end of the spin-up, s."""
        return (self.duration_s,)

    def torque_Nm(self, t: float, omega_radps: np.ndarray) -> np.ndarray:
        """Jet torque ``(Re gamma Lz, Im gamma Lz, Lz)``, zero after ``duration_s``.

        Parameters
        ----------
        t : float
            Time, s.
        omega_radps : numpy.ndarray
            Body rates ``(wx, wy, wz)``, rad/s.

        Returns
        -------
        numpy.ndarray
            Body-fixed torque ``(Lx, Ly, Lz)``, N*m.
        """
        if t >= self.duration_s:
            return np.zeros(3)
        lz = self.spin_torque_Nm * math.exp(-t / self.decay_time_s)
        g = complex(self.jet_misalignment_rad)
        return np.array([g.real * lz, g.imag * lz, lz])

    def force_N(self, t: float) -> np.ndarray:
        """Zero: the spin jets apply torque only.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray
            Body-fixed force ``(Fx, Fy, Fz)``, N.
        """
        return np.zeros(3)


@dataclass(frozen=True)
class ThrustLoad:
    """A rocket on the roll axis with effective misalignment ``eps`` (section IV-B).

    The body-fixed force is ``(0, F eps, F)`` and the torque ``(F eps arm, 0, 0)``
    (eq 40). With a mass flow, jet damping adds ``-mdot arm^2 (omega_x, omega_y, 0)``
    (Appendix B, eq B-4).

    Attributes
    ----------
    thrust_N : float
        Thrust ``F``, N, constant for ``0 <= t < burn_time_s``.
    misalignment_rad : float
        Effective misalignment ``eps``, rad.
    lever_arm_m : float or callable
        Distance from the centre of mass to the thrust point, m; a number or a
        function of time (s).
    burn_time_s : float
        Burn time ``tb``, s.
    mass_flow_kgps : float, optional
        ``mdot`` for the jet damping, kg/s; 0 omits it.
    """

    thrust_N: float
    misalignment_rad: float
    lever_arm_m: float | Callable[[float], float]
    burn_time_s: float
    mass_flow_kgps: float = 0.0

    @property
    def breakpoints_s(self) -> tuple[float, ...]:
        """The burn-out time, s."""
        return (self.burn_time_s,)

    def arm_m(self, t: float) -> float:
        """Lever arm at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Arm, m.
        """
        return self.lever_arm_m(t) if callable(self.lever_arm_m) else float(self.lever_arm_m)

    def torque_Nm(self, t: float, omega_radps: np.ndarray) -> np.ndarray:
        """Misalignment torque and jet damping, zero after burn-out.

        Parameters
        ----------
        t : float
            Time, s.
        omega_radps : numpy.ndarray
            Body rates ``(wx, wy, wz)``, rad/s.

        Returns
        -------
        numpy.ndarray
            Body-fixed torque ``(Lx, Ly, Lz)``, N*m.
        """
        if t >= self.burn_time_s:
            return np.zeros(3)
        arm = self.arm_m(t)
        damping = self.mass_flow_kgps * arm**2
        return np.array([self.thrust_N * self.misalignment_rad * arm - damping * omega_radps[0],
                         -damping * omega_radps[1], 0.0])

    def force_N(self, t: float) -> np.ndarray:
        """Thrust ``F (0, eps, 1)``, zero after burn-out.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        numpy.ndarray
            Body-fixed force ``(Fx, Fy, Fz)``, N.
        """
        if t >= self.burn_time_s:
            return np.zeros(3)
        return self.thrust_N * np.array([0.0, self.misalignment_rad, 1.0])


@dataclass(frozen=True)
class BurningMotorBody:
    """A rigid payload plus a point-mass motor on its roll axis that burns at constant
    flow (Appendix B, eqs B-1 and B-2).

    Roll inertia is held constant (the propellant sits near the roll axis and takes
    its angular momentum with it).

    Attributes
    ----------
    payload_mass_kg : float
        Rigid mass ``M``, kg.
    payload_transverse_inertia_kgm2 : float
        ``I_x`` of the payload about its own CM, kg*m^2.
    spin_inertia_kgm2 : float
        ``Iz`` of the whole body, kg*m^2, constant.
    propellant_mass_kg : float
        Motor mass at ignition ``m0``, kg.
    mass_flow_kgps : float
        ``mdot``, kg/s.
    motor_offset_m : float
        ``l``, payload CM to motor CM along the roll axis, m.
    nozzle_offset_m : float
        ``p``, motor CM to the thrust point, m.
    """

    payload_mass_kg: float
    payload_transverse_inertia_kgm2: float
    spin_inertia_kgm2: float
    propellant_mass_kg: float
    mass_flow_kgps: float
    motor_offset_m: float
    nozzle_offset_m: float

    def __post_init__(self):
        for name in ("payload_mass_kg", "payload_transverse_inertia_kgm2", "spin_inertia_kgm2",
                     "propellant_mass_kg", "mass_flow_kgps"):
            _check_positive(name, getattr(self, name))

    @property
    def burn_time_s(self) -> float:
        """Time (s) to expel the propellant."""
        return self.propellant_mass_kg / self.mass_flow_kgps

    def motor_mass_kg(self, t: float) -> float:
        """``m(t) = m0 - mdot t``, zero after burn-out.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Motor mass, kg.
        """
        return max(self.propellant_mass_kg - self.mass_flow_kgps * t, 0.0)

    def mass(self, t: float) -> float:
        """Total mass ``M + m(t)``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Mass, kg.
        """
        return self.payload_mass_kg + self.motor_mass_kg(t)

    def cm_offset_m(self, t: float) -> float:
        """``x = m l/(M + m)``: combined CM from the payload CM toward the motor.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Offset, m.
        """
        return self.motor_mass_kg(t) * self.motor_offset_m / self.mass(t)

    def inertia_kgm2(self, t: float) -> tuple[float, float]:
        """``(Ix(t), Iz)`` with ``Ix = I_x + M x^2 + m (l - x)^2`` (eq B-2).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        tuple of float
            ``(Ix, Iz)``, kg*m^2.
        """
        m, x, l = self.motor_mass_kg(t), self.cm_offset_m(t), self.motor_offset_m
        ix = self.payload_transverse_inertia_kgm2 + self.payload_mass_kg * x**2 + m * (l - x)**2
        return ix, self.spin_inertia_kgm2

    def lam(self, t: float) -> float:
        """Shape ``Iz/Ix(t) - 1``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Shape (dimensionless).
        """
        ix, iz = self.inertia_kgm2(t)
        return iz / ix - 1

    def nozzle_arm_m(self, t: float) -> float:
        """Combined CM to thrust point, ``p + l - x``, the arm of eq B-3.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Arm, m.
        """
        return self.nozzle_offset_m + self.motor_offset_m - self.cm_offset_m(t)


@dataclass(frozen=True)
class RigidBodyMotion:
    """Samples of a nonlinear run. Attitude quaternions are body -> inertial, scalar last.

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample times (N,), s.
    omega_radps : numpy.ndarray
        Body rates (N, 3), rad/s.
    quaternion : numpy.ndarray
        (N, 4) unit quaternions ``(x, y, z, w)``.
    velocity_mps : numpy.ndarray
        Inertial velocity (N, 3) from the body-fixed force, m/s.
    transverse_inertia_kgm2, spin_inertia_kgm2 : numpy.ndarray
        ``Ix``, ``Iz`` at the samples (N,), kg*m^2.
    """

    t_s: np.ndarray
    omega_radps: np.ndarray
    quaternion: np.ndarray
    velocity_mps: np.ndarray
    transverse_inertia_kgm2: np.ndarray
    spin_inertia_kgm2: np.ndarray

    def _rotations(self) -> Rotation:
        return Rotation.from_quat(self.quaternion)

    def spin_axis(self) -> np.ndarray:
        """Inertial unit vector of the body z-axis.

        Returns
        -------
        numpy.ndarray
            (N, 3), dimensionless.
        """
        return self._rotations().apply([0.0, 0.0, 1.0])

    def angular_momentum(self) -> np.ndarray:
        """Inertial angular momentum.

        Returns
        -------
        numpy.ndarray
            (N, 3), kg*m^2/s.
        """
        inertia = np.column_stack([self.transverse_inertia_kgm2, self.transverse_inertia_kgm2,
                                   self.spin_inertia_kgm2])
        return self._rotations().apply(inertia * self.omega_radps)

    def alpha_I(self) -> np.ndarray:
        """Exact ``theta exp(i phi)`` of the 3-1-3 angles of the z-axis.

        Returns
        -------
        numpy.ndarray
            (N,) complex, rad.
        """
        z = self.spin_axis()
        xy = z[:, 0] + 1j * z[:, 1]
        r = np.abs(xy)
        direction = np.divide(1j * xy, r, out=np.zeros_like(xy), where=r > 0)
        return np.arctan2(r, z[:, 2]) * direction

    def wobble_rad(self) -> np.ndarray:
        """Angle between the body z-axis and the angular momentum.

        Returns
        -------
        numpy.ndarray
            (N,), rad.
        """
        return _angle(self.spin_axis(), self.angular_momentum())

    def momentum_direction(self) -> np.ndarray:
        """``(Jx + i Jy)/Jz`` of the inertial angular momentum.

        Returns
        -------
        numpy.ndarray
            (N,) complex, rad for small tilts.
        """
        h = self.angular_momentum()
        with np.errstate(invalid="ignore", divide="ignore"):
            return (h[:, 0] + 1j * h[:, 1]) / h[:, 2]

    def dispersion(self) -> np.ndarray:
        """Velocity dispersion ``(vX + i vY)/vZ``, eq 66.

        Returns
        -------
        numpy.ndarray
            (N,) complex, rad for small angles.
        """
        v = self.velocity_mps
        with np.errstate(invalid="ignore", divide="ignore"):
            return (v[:, 0] + 1j * v[:, 1]) / v[:, 2]


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise angle between vectors (rad), accurate for small angles."""
    cross = np.linalg.norm(np.cross(a, b), axis=1)
    return np.arctan2(cross, np.einsum("ij,ij->i", a, b))


def euler313_quaternion(phi_rad: float, theta_rad: float, psi_rad: float) -> np.ndarray:
    """Body -> inertial quaternion ``(x, y, z, w)`` of the seed's 3-1-3 angles (eq 7).

    Parameters
    ----------
    phi_rad, theta_rad, psi_rad : float
        The 3-1-3 Euler angles, rad.

    Returns
    -------
    numpy.ndarray
        Unit quaternion ``(x, y, z, w)``.
    """
    return Rotation.from_euler("ZXZ", [phi_rad, theta_rad, psi_rad]).as_quat()


def wobbling_start(body: MassProperties, spin_rate_radps: float,
                   wobble_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Body rates and attitude quaternion of a body coning at ``wobble_rad``.

    The state of section IV-D at ignition: spin ``s0`` about z, the z-axis tilted by
    ``theta0`` about the inertial X0 axis (3-1-3 angles ``(0, theta0, 0)``) and the
    angular momentum exactly along ``Z0`` (``omega_y = (Iz/Ix) s0 tan theta0``).

    Parameters
    ----------
    body : MassProperties
        Mass properties (evaluated at ``t = 0``).
    spin_rate_radps : float
        Spin rate ``s0``, rad/s.
    wobble_rad : float
        Tilt ``theta0``, rad.

    Returns
    -------
    omega : numpy.ndarray
        Body rates, rad/s.
    quaternion : numpy.ndarray
        Body -> inertial attitude ``(x, y, z, w)``.
    """
    ix, iz = body.inertia_kgm2(0.0)
    omega = np.array([0.0, iz / ix * spin_rate_radps * math.tan(wobble_rad), spin_rate_radps])
    return omega, euler313_quaternion(0.0, wobble_rad, 0.0)


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v`` (body) in inertial axes for the unit quaternion ``q = (x, y, z, w)``."""
    x, y, z, w = q
    a, b, c = v
    # t = 2 u x v, result v + w t + u x t (u = (x, y, z)), written out: np.cross is slow here
    tx, ty, tz = 2 * (y * c - z * b), 2 * (z * a - x * c), 2 * (x * b - y * a)
    return np.array([a + w * tx + y * tz - z * ty, b + w * ty + z * tx - x * tz,
                     c + w * tz + x * ty - y * tx])


def _rhs(body: MassProperties, loads: Loads) -> Callable:
    def rhs(t, y):
        w, q = y[0:3], y[3:7]
        ix, iz = body.inertia_kgm2(t)
        torque = loads.torque_Nm(t, w)
        dw = np.array([((ix - iz) * w[1] * w[2] + torque[0]) / ix,
                       ((iz - ix) * w[2] * w[0] + torque[1]) / ix,
                       torque[2] / iz])
        x, yq, z, s = q
        dq = 0.5 * np.array([s * w[0] + yq * w[2] - z * w[1],
                             s * w[1] + z * w[0] - x * w[2],
                             s * w[2] + x * w[1] - yq * w[0],
                             -(x * w[0] + yq * w[1] + z * w[2])])
        return np.concatenate([dw, dq, _rotate(q, loads.force_N(t)) / body.mass(t)])
    return rhs


def simulate(body: MassProperties, loads: Loads, omega0_radps, t_eval_s,
             quaternion0=(0.0, 0.0, 0.0, 1.0)) -> RigidBodyMotion:
    """Integrate Euler's equations, quaternion attitude and velocity from ``t = 0``.

    Parameters
    ----------
    body : MassProperties
        Mass properties (constant :class:`SymmetricBody` or time-varying).
    loads : Loads
        Body-fixed torque and force; the run restarts at their breakpoints.
    omega0_radps : array_like
        Initial body rates ``(wx, wy, wz)``, rad/s.
    t_eval_s : array_like
        Strictly increasing sample times, s, starting at or after 0.
    quaternion0 : sequence of float, optional
        Initial body -> inertial attitude ``(x, y, z, w)``.

    Returns
    -------
    RigidBodyMotion
        The sampled motion; velocity starts from zero.

    Raises
    ------
    ValueError
        If ``t_eval_s`` is not a non-empty, strictly increasing 1-D array of times >= 0 s.
    RuntimeError
        If the integrator fails on a segment.
    """
    t_eval = np.asarray(t_eval_s, dtype=float)
    if t_eval.ndim != 1 or t_eval.size == 0 or t_eval[0] < 0 or np.any(np.diff(t_eval) <= 0):
        raise ValueError("t_eval_s must be a non-empty, strictly increasing 1-D array of times "
                         ">= 0 s")
    t_end = float(t_eval[-1])
    edges = [0.0] + [b for b in sorted(loads.breakpoints_s) if 0 < b < t_end] + [t_end]
    y = np.concatenate([np.asarray(omega0_radps, float), np.asarray(quaternion0, float),
                        np.zeros(3)])
    rhs, samples = _rhs(body, loads), []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        last = k == len(edges) - 2
        inside = t_eval[(t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))]
        sol = scipy.integrate.solve_ivp(rhs, (a, b), y, method="DOP853",
                                        t_eval=np.union1d(inside, [b]), rtol=RTOL, atol=ATOL)
        if not sol.success:
            raise RuntimeError(f"rigid-body integration failed on [{a}, {b}] s: {sol.message}")
        samples.append(sol.y[:, np.isin(sol.t, inside)])
        y = sol.y[:, -1]
    Y = np.concatenate(samples, axis=1).T
    inertia = np.array([body.inertia_kgm2(t) for t in t_eval])
    return RigidBodyMotion(t_eval, Y[:, 0:3], Y[:, 3:7] / np.linalg.norm(Y[:, 3:7], axis=1,
                                                                         keepdims=True),
                           Y[:, 7:10], inertia[:, 0], inertia[:, 1])

