"""Closed-loop IOG slews: the nonlinear three-body plant under the slew law.

:func:`closed_loop` joins :class:`plants.slewing_nonlinear.SlewingModel` and
:class:`design.slew_control.SlewController` (gyros on body 3, the torquer drives
the hinge). :func:`initial_state` is the "proper initialisation" of a run that
starts inside a slew (seed L3637; its method is not given): body 3 on the command
with zero error, the pedestal in quasi-static equilibrium under the hinge loads,
the hinge torque that gives the commanded acceleration, and orbiter and pedestal
turning together at the rate that makes the total angular momentum zero (the
system starts the slew at rest). :func:`simulate` integrates with CVODES and
:func:`slew_metrics` gives the Table 5-2 quantities.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from arcsec.design import quaternion as quat
from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.plants.ips.slew_control import (
    STATE_NAMES,
    TORQUE,
    EigenaxisSlew,
    SlewController,
    tracking_error,
)
from arcsec.plants.ips.slewing_nonlinear import (
    I_Q3,
    I_V2,
    I_W2,
    I_W3,
    INPUTS,
    SlewingModel,
    integrate,
)

N_PLANT = I_W3.stop
#: Relative error of the first-order attitude matrix ``I + theta~`` allowed for the
#: small-angle pedestal of the seed's model (about 0.2 rad).
SMALL_ANGLE_TOLERANCE = 0.10


@dataclass(frozen=True)
class Trajectory:
    """States of one closed-loop run.

    Attributes
    ----------
    t : numpy.ndarray
        Times (N,), s.
    x : numpy.ndarray
        Plant and controller states (N, 45).
    """

    t: np.ndarray
    x: np.ndarray


def closed_loop(model: SlewingModel, controller: SlewController, slew: EigenaxisSlew):
    """``(x, t, xdot)`` casadi symbols and expression of plant + controller.

    Parameters
    ----------
    model : SlewingModel
        The symbolic plant.
    controller : SlewController
        The slew law.
    slew : EigenaxisSlew
        The commanded slew.

    Returns
    -------
    tuple
        State symbol (45), time symbol (s) and the state derivative.
    """
    xc = ca.SX.sym("xc", len(STATE_NAMES))
    t = ca.SX.sym("t")
    xp = model.x
    xc_dot, torque = controller.dynamics(xc, xp[I_W3], t, slew)
    u = ca.vertcat(ca.DM.zeros(len(INPUTS) - 3), torque)
    return ca.vertcat(xp, xc), t, ca.vertcat(model.f(xp, u), xc_dot)


def quasi_static_plant(model: SlewingModel, q3, w3, alpha3) -> tuple[np.ndarray, np.ndarray]:
    """Plant state and hinge torque for body 3 in a given motion, the rest quasi-static.

    The pedestal is at rest in quasi-static equilibrium relative to the orbiter,
    with zero total angular momentum.

    Parameters
    ----------
    model : SlewingModel
        The symbolic plant.
    q3 : array_like
        Body-3 attitude quaternion.
    w3 : array_like
        Body-3 rate, body axes, rad/s.
    alpha3 : array_like
        Body-3 acceleration, body axes, rad/s^2.

    Returns
    -------
    state : numpy.ndarray
        The plant state (27,).
    torque : numpy.ndarray
        Hinge torque, N*m.
    """
    z = ca.SX.sym("z", 12)
    q2 = quat.from_gibbs(z[3:6])
    w = z[6:9]
    x = ca.vertcat(ca.DM([1, 0, 0, 0]), z[0:3], q2, ca.DM(q3), w, ca.DM.zeros(3),
                   quat.dcm(q2).T @ w, ca.DM(w3))
    xd = model.f(x, ca.vertcat(ca.DM.zeros(len(INPUTS) - 3), z[9:12]))
    rate_scale = 1 / sum(model.bodies.J1)       # momentum residual as an orbiter rate
    residual = ca.vertcat(xd[I_W3] - ca.DM(alpha3), xd[I_V2], xd[I_W2],
                          rate_scale * model.momentum(x))
    solve = ca.rootfinder("quasi_static", "newton", {"x": z, "g": residual},
                          {"abstol": 1e-12, "max_iter": 50})
    zs = solve(x0=np.zeros(12))["x"]
    state = ca.Function("state", [z], [x])
    return np.array(state(zs)).ravel(), np.array(zs[9:12]).ravel()


def initial_state(model: SlewingModel, controller: SlewController, slew: EigenaxisSlew,
                  t0: float) -> np.ndarray:
    """Closed-loop state at ``t0``: the proper initialisation described above.

    Parameters
    ----------
    model : SlewingModel
        The symbolic plant.
    controller : SlewController
        The slew law.
    slew : EigenaxisSlew
        The commanded slew.
    t0 : float
        Start time, s.

    Returns
    -------
    numpy.ndarray
        Plant and controller state (45,).
    """
    pr = slew.profile
    q3 = np.array(slew.attitude(pr.angle(t0))).ravel()
    axis = np.asarray(slew.axis, dtype=float)
    xp, torque = quasi_static_plant(model, q3, axis * pr.rate(t0), axis * pr.accel(t0))
    return np.concatenate([xp, controller.initial_state(slew, t0, torque)])


def simulate(model: SlewingModel, controller: SlewController, slew: EigenaxisSlew,
             t0: float, t1: float, dt: float, rtol: float = 1e-8, atol: float = 1e-10,
             max_step: float = 0.05) -> Trajectory:
    """Run from the proper initialisation at ``t0`` to ``t1``, output every ``dt``.

    Parameters
    ----------
    model : SlewingModel
        The symbolic plant.
    controller : SlewController
        The slew law.
    slew : EigenaxisSlew
        The commanded slew.
    t0, t1 : float
        Start and end times, s.
    dt : float
        Output step, s.
    rtol, atol : float, optional
        CVODES tolerances (:func:`plants.ips.slewing_nonlinear.integrate`).
    max_step : float, optional
        CVODES step cap, s.

    Returns
    -------
    Trajectory
        Times (s) and states.
    """
    x, t, xdot = closed_loop(model, controller, slew)
    grid = np.linspace(t0, t1, int(round((t1 - t0) / dt)) + 1)
    x0 = initial_state(model, controller, slew, t0)
    return Trajectory(grid, integrate(x, t, xdot, x0, grid, rtol, atol, max_step))


def small_angle_error(angle_rad: float) -> float:
    """Relative error of ``I + theta~`` for a rotation of ``angle_rad``.

    Parameters
    ----------
    angle_rad : float
        Rotation angle ``a``, rad.

    Returns
    -------
    float
        ``|exp(i a) - 1 - i a| / a`` (about ``a/2``; 0 at ``a = 0``), dimensionless.
    """
    a = float(angle_rad)
    return float(abs(np.exp(1j * a) - 1 - 1j * a) / a) if a > 0 else 0.0


def small_angle_limit_rad(tolerance: float = SMALL_ANGLE_TOLERANCE) -> float:
    """The rotation at which :func:`small_angle_error` reaches ``tolerance``.

    Parameters
    ----------
    tolerance : float, optional
        Relative error allowed (dimensionless).

    Returns
    -------
    float
        The rotation, rad.
    """
    import scipy.optimize

    return float(scipy.optimize.brentq(lambda a: small_angle_error(a) - tolerance, 1e-6, 2.0,
                                       xtol=1e-12))


def slew_series(model: SlewingModel, slew: EigenaxisSlew,
                traj: Trajectory) -> dict[str, np.ndarray]:
    """Time histories of a run.

    Parameters
    ----------
    model : SlewingModel
        The symbolic plant.
    slew : EigenaxisSlew
        The commanded slew.
    traj : Trajectory
        The run.

    Returns
    -------
    dict of str to numpy.ndarray
        The model outputs, including ``pedestal_rot`` (pedestal rotation relative to
        the orbiter, rad, orbiter axes, N x 3) and ``pedestal_translation`` (pedestal
        CM relative to the orbiter, m, N x 3), with ``elongation`` (isolator
        elongations, m, N x 4 x 3), ``torque`` (hinge torque, N*m, body-3 axes, N x 3)
        and ``tracking`` (tracking error of body 3, arcsec, body axes, N x 3; x and y
        are the line of sight).
    """
    n = len(traj.t)
    y = {k: np.array(v).T for k, v in model.outputs.map(n)(x=traj.x[:, :N_PLANT].T).items()}
    q, tt = ca.SX.sym("q", 4), ca.SX.sym("t")
    err = ca.Function("err", [q, tt], [tracking_error(q, tt, slew)]).map(n)
    return {**y, "elongation": y["elongation"].reshape(n, 4, 3),
            "torque": traj.x[:, N_PLANT:][:, TORQUE],
            "tracking": np.array(err(traj.x[:, I_Q3].T, traj.t)).T / RAD_PER_ARCSEC}


def slew_metrics(series: dict[str, np.ndarray]) -> dict[str, float]:
    """Table 5-2 quantities: maxima over a run of :func:`slew_series`.

    Parameters
    ----------
    series : dict of str to numpy.ndarray
        Output of :func:`slew_series`.

    Returns
    -------
    dict of str to float
        Pedestal rotation (``pedestal_rot_x/y/z_rad`` and ``pedestal_rot_rad``, the
        rotation angle; rad), pedestal translation (``pedestal_translation_m``, m),
        isolator elongation (``elongation_m``, largest of the four, vector length, m),
        hinge torque (``torque_Nm``, vector length, N*m), tracking error (``tracking_arcsec``, full
        attitude error, and ``tracking_los_arcsec``, its line-of-sight part; arcsec),
        and the small-angle error of the largest pedestal rotation
        (``small_angle_error``, ``small_angle_valid``).
    """
    rot = series["pedestal_rot"]
    angle = float(np.linalg.norm(rot, axis=1).max())
    eps = small_angle_error(angle)
    err = series["tracking"]
    return {
        "pedestal_rot_x_rad": float(np.abs(rot[:, 0]).max()),
        "pedestal_rot_y_rad": float(np.abs(rot[:, 1]).max()),
        "pedestal_rot_z_rad": float(np.abs(rot[:, 2]).max()),
        "pedestal_rot_rad": angle,
        "pedestal_translation_m": float(np.linalg.norm(series["pedestal_translation"],
                                                       axis=1).max()),
        "elongation_m": float(np.linalg.norm(series["elongation"], axis=2).max()),
        "torque_Nm": float(np.linalg.norm(series["torque"], axis=1).max()),
        "tracking_arcsec": float(np.linalg.norm(err, axis=1).max()),
        "tracking_los_arcsec": float(np.linalg.norm(err[:, :2], axis=1).max()),
        "small_angle_error": eps,
        "small_angle_valid": bool(eps <= SMALL_ANGLE_TOLERANCE),
    }
