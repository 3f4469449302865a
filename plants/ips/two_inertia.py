"""Single-axis flexible-interface two-body plant (seed 000 section 4.1, eqs 1-8, Fig 4-2).

Body 1 (inertia ``J1``, kg*m^2) carries the actuator; body 2 (``J2``) hangs on
it through an interface spring ``K`` (N*m/rad) and damper ``D`` (N*m*s/rad)::

    (T_D - T_C) - D (w1 - w2) - K (th1 - th2) = J1 w1'          (1)
                  D (w1 - w2) + K (th1 - th2) = J2 w2'          (2)

    w1 / T = (J2 s^2 + D s + K) / (s [J1 J2 s^2 + (J1 + J2)(D s + K)])   (7)
    w2 / T = (D s + K)           / (s [J1 J2 s^2 + (J1 + J2)(D s + K)])   (8)

with ``T = T_D - T_C`` (N*m). Below the interface frequency body 1 sees the
inertia ``J1 + J2``, above it only ``J1``: a loop closed on ``w1`` (co-located
sensor) gains the factor ``(J1 + J2)/J1``. A loop closed on ``w2`` (sensor on
body 2) sees a second-order lag with break frequency
``w_B = [K (J1 + J2)/(J1 J2)]^(1/2)`` (rad/s).

:func:`two_inertia_model` returns the plant as a
:class:`plants.second_order.SecondOrderModel` whose stiffness and damping sit
in the single connection term ``"interface"`` (so ``model.scaled("interface",
p)`` varies the stiffness at constant damping ratio); :func:`two_inertia` is
its named ``control.StateSpace`` with input ``torque_1`` (N*m, on body 1) and
outputs ``theta_1``, ``theta_2`` (rad), ``omega_1``, ``omega_2`` (rad/s).
"""

from __future__ import annotations

import control
import numpy as np

from arcsec.plants.second_order import SecondOrderModel

TERM = "interface"
BODIES = ("body_1", "body_2")


def _check(J1: float, J2: float, K: float, D: float) -> None:
    if not (J1 > 0 and J2 > 0 and K >= 0 and D >= 0):
        raise ValueError(f"need J1, J2 > 0 and K, D >= 0; got J1={J1}, J2={J2}, K={K}, D={D}")


def two_inertia_model(J1: float, J2: float, K: float, D: float,
                      name: str = "two-inertia") -> SecondOrderModel:
    """The two-body plant of the module docstring as a second-order model (SI units).

    Parameters
    ----------
    J1 : float
        Inertia of body 1 (actuated), kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.
    K : float
        Interface stiffness, N*m/rad.
    D : float
        Interface damping, N*m*s/rad.
    name : str, optional
        Model name.

    Returns
    -------
    SecondOrderModel
        Coordinates ``theta_1``, ``theta_2`` (rad), one connection term ``"interface"``.
    """
    _check(J1, J2, K, D)
    relative = np.array([[1.0, -1.0], [-1.0, 1.0]])
    M = np.diag([float(J1), float(J2)])
    eye = np.eye(2)
    return SecondOrderModel(
        name=name, coords=("theta_1", "theta_2"), M=M,
        K_terms={TERM: float(K) * relative}, D_terms={TERM: float(D) * relative},
        F=np.array([[1.0], [0.0]]), inputs=("torque_1",),
        Cq=eye, q_outputs=("theta_1", "theta_2"), Cv=eye, v_outputs=("omega_1", "omega_2"),
        body_of_coord=BODIES, N=eye, M_full=M, n_rigid=1)


def two_inertia(J1: float, J2: float, K: float, D: float,
                name: str = "two-inertia") -> control.StateSpace:
    """Named state space of the two-body plant: 4 states, input ``torque_1`` (N*m).

    Parameters
    ----------
    J1 : float
        Inertia of body 1 (actuated), kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.
    K : float
        Interface stiffness, N*m/rad.
    D : float
        Interface damping, N*m*s/rad.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace
        Outputs ``theta_1``, ``theta_2`` (rad), ``omega_1``, ``omega_2`` (rad/s).
    """
    return two_inertia_model(J1, J2, K, D, name).to_statespace()


def rate_transfer(J1: float, J2: float, K: float, D: float,
                  body: int) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of ``w_body / T`` (eq 7 for body 1, eq 8 for body 2), descending in s.

    The denominator keeps its factor ``s`` (free rigid mode).

    Parameters
    ----------
    J1 : float
        Inertia of body 1 (actuated), kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.
    K : float
        Interface stiffness, N*m/rad.
    D : float
        Interface damping, N*m*s/rad.
    body : {1, 2}
        Body whose rate is the output.

    Returns
    -------
    num, den : numpy.ndarray
        Polynomial coefficients, highest power first; the transfer is in (rad/s)/(N*m).

    Raises
    ------
    ValueError
        If ``body`` is not 1 or 2.
    """
    _check(J1, J2, K, D)
    if body not in (1, 2):
        raise ValueError(f"body must be 1 or 2, got {body}")
    num = np.array([J2, D, K], dtype=float) if body == 1 else np.array([D, K], dtype=float)
    den = np.array([J1 * J2, (J1 + J2) * D, (J1 + J2) * K, 0.0])
    return num, den


def break_frequency(J1: float, J2: float, K: float) -> float:
    """Second-order-lag break frequency ``w_B = [K (J1 + J2)/(J1 J2)]^(1/2)``.

    Parameters
    ----------
    J1 : float
        Inertia of body 1 (actuated), kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.
    K : float
        Interface stiffness, N*m/rad.

    Returns
    -------
    float
        ``w_B``, rad/s.
    """
    _check(J1, J2, K, 0.0)
    return float(np.sqrt(K * (J1 + J2) / (J1 * J2)))


def cantilever_frequency(J2: float, K: float) -> float:
    """Interface frequency with body 1 held fixed, ``(K/J2)^(1/2)``.

    Parameters
    ----------
    J2 : float
        Inertia of body 2, kg*m^2.
    K : float
        Interface stiffness, N*m/rad.

    Returns
    -------
    float
        The frequency, rad/s.
    """
    _check(1.0, J2, K, 0.0)
    return float(np.sqrt(K / J2))


def inertia_ratio(J1: float, J2: float) -> float:
    """Loop-gain rise of a co-located loop above the interface frequency, ``(J1 + J2)/J1``.

    Parameters
    ----------
    J1 : float
        Inertia of body 1 (actuated), kg*m^2.
    J2 : float
        Inertia of body 2, kg*m^2.

    Returns
    -------
    float
        The ratio (dimensionless).
    """
    _check(J1, J2, 0.0, 0.0)
    return (J1 + J2) / J1
