"""Nonlinear three-body IOG slewing model in casadi (seed 000 section 2.2, eqs 133-172).

Bodies: 1 = orbiter with the pallet (one rigid body), 2 = IOG pedestal on the
6-DOF suspension (four isolators at ``RE20 + a_k`` from the pedestal CM, 1/20 of
nominal stiffness in the parameter file), 3 = inner gimbal with the telescope,
joined to the pedestal at the hinge ``r1`` (pedestal axes) with its CM at ``r2``
(body-3 axes) from the hinge. The hinge is a frictionless three-axis gimbal:
translation rigid, rotation free, driven by the hinge torque.

What the seed neglects and what is kept here. The seed keeps the full strapdown
dynamics and the nonlinear Euler terms of body 3 only; it drops the nonlinear
Euler, centrifugal and Coriolis terms of bodies 1 and 2 and linearises their
rotations (L1875), which is why it warns that large pedestal rotations void its
model (L3647). This model keeps every term for all three bodies (exact rigid-body
kinematics, attitude quaternions for each body, isolator endpoints moved by the
exact rotations). It costs nothing extra in casadi, conserves momentum and energy
exactly, and stays valid where the seed's small-angle pedestal does not; the
study reports the pedestal angles against a stated small-angle limit instead.

Coordinates (all in the inertial frame of the system CM, so translation of the CM
is removed exactly, seed eq 133): attitude quaternions ``q1, q2, q3`` (body to
inertial, :mod:`plants.quaternion`), the pedestal CM displacement ``p2`` (m) from
its reference position; speeds ``w1, v2, w2, w3``: body-axis angular velocities
(rad/s) and the pedestal CM velocity (m/s). The orbiter CM follows from the CM
condition, the body-3 CM from the hinge. The equations are Kane's: the mass
matrix and velocity-dependent terms from the body kinematics; the isolator forces
from the potential ``V = sum_k d_k . K d_k / 2`` and the Rayleigh function
``R = sum_k v_k . D v_k / 2``, with ``d_k`` (m) the elongation of isolator k in
orbiter axes and ``v_k`` its rate seen from the orbiter (K, D per isolator along
the orbiter axes); the inputs from their virtual power. Both functions are
unchanged by a rotation of the whole system, so the isolators exert no net torque
and the angular momentum is conserved, damped or not (a damper on the inertial
relative velocity of its ends would not conserve it).

Inputs (as the linear plant, :mod:`plants.slewing_linear`): ``crew_F*`` (N,
orbiter axes, at ``R11``), ``crew_T*`` (N*m, orbiter axes), ``hinge_T*`` (N*m,
body-3 axes, +on body 3, -on the pedestal).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from arcsec.design import quaternion as quat
from arcsec.plants.ips.six_body import _isolator_offsets
from arcsec.plants.ips.slewing_linear import TELESCOPES
from arcsec.plants.params import ParamSet

INPUTS = tuple(f"{g}_{k}{a}" for g, k in (("crew", "F"), ("crew", "T"), ("hinge", "T"))
               for a in "xyz")
STATES = (*(f"q1_{c}" for c in "wxyz"), "p2_x", "p2_y", "p2_z", *(f"q2_{c}" for c in "wxyz"),
          *(f"q3_{c}" for c in "wxyz"), *(f"{s}_{a}" for s in ("w1", "v2", "w2", "w3")
                                          for a in "xyz"))
I_Q1, I_P2, I_Q2, I_Q3 = slice(0, 4), slice(4, 7), slice(7, 11), slice(11, 15)
I_CONFIG, I_SPEEDS = slice(0, 15), slice(15, 27)
I_W1, I_V2, I_W2, I_W3 = slice(15, 18), slice(18, 21), slice(21, 24), slice(24, 27)
I_HINGE = slice(6, 9)
#: Outputs: pedestal rotation relative to the orbiter (rotation vector, rad, orbiter
#: axes), pedestal CM displacement relative to the orbiter (m, orbiter axes), the
#: elongations of isolators 1-4 (m, orbiter axes, 12 stacked).
OUTPUTS = ("pedestal_rot", "pedestal_translation", "elongation")


@dataclass(frozen=True)
class SlewingBodies:
    """Numeric parameters of the three-body slewing model (SI).

    Attributes
    ----------
    m1, m2, m3 : float
        Masses of orbiter, pedestal and inner gimbal + telescope, kg.
    J1, J2, J3 : tuple of float
        Principal inertias, body axes, kg*m^2.
    R11 : tuple of float
        Crew force point from the orbiter CM, orbiter axes, m.
    R120 : tuple of float
        Pedestal CM from the orbiter CM, orbiter/pedestal axes, m.
    RE20 : tuple of float
        Centre of elasticity from the pedestal CM (the isolators sit at
        ``RE20 + a_k``), orbiter/pedestal axes, m.
    r1 : tuple of float
        Hinge from the pedestal CM, pedestal axes, m.
    r2 : tuple of float
        Body-3 CM from the hinge, body-3 axes, m.
    K : tuple of float
        Per-isolator stiffness along the orbiter axes, N/m.
    D : tuple of float
        Per-isolator damping along the orbiter axes, N*s/m.
    offsets : tuple of tuple of float
        Isolator offsets from the centre of elasticity, m.
    """

    m1: float
    m2: float
    m3: float
    J1: tuple[float, float, float]
    J2: tuple[float, float, float]
    J3: tuple[float, float, float]
    R11: tuple[float, float, float]
    R120: tuple[float, float, float]
    RE20: tuple[float, float, float]
    r1: tuple[float, float, float]
    r2: tuple[float, float, float]
    K: tuple[float, float, float]
    D: tuple[float, float, float]
    offsets: tuple[tuple[float, float, float], ...]

    @classmethod
    def from_params(cls, p: ParamSet, telescope: str = "baseline") -> SlewingBodies:
        """The bodies of ``iog_slewing.toml`` with the baseline or the slewing telescope.

        Parameters
        ----------
        p : ParamSet
            The slewing parameter set.
        telescope : {"baseline", "slewing"}, optional
            Which telescope to mount as body 3.

        Returns
        -------
        SlewingBodies
            The numeric parameters (SI).

        Raises
        ------
        ValueError
            If ``telescope`` is unknown.
        """
        if telescope not in TELESCOPES:
            raise ValueError(f"telescope must be one of {TELESCOPES}, got '{telescope}'")
        pre = "mass" if telescope == "baseline" else "slewing_telescope"
        j3 = "inertia" if telescope == "baseline" else "slewing_telescope"
        r2 = "geometry" if telescope == "baseline" else "slewing_telescope"
        vec = lambda key: tuple(float(v) for v in p[key])  # noqa: E731
        return cls(p["mass.m1"], p["mass.m2"], p[f"{pre}.m3"], vec("inertia.J1"),
                   vec("inertia.J2"), vec(f"{j3}.J3"), vec("geometry.R11"),
                   vec("geometry.R120"), vec("geometry.RE20"), vec("geometry.r1"),
                   vec(f"{r2}.r2"), vec("suspension_12.K"), vec("suspension_12.D"),
                   tuple(map(tuple, _isolator_offsets(*p["suspension_12.offsets"]))))

    def with_body3(self, m3: float, J3, r2) -> SlewingBodies:
        """A copy with another inner-gimbal + telescope body.

        Parameters
        ----------
        m3 : float
            Mass, kg.
        J3 : sequence of float
            Principal inertias, kg*m^2.
        r2 : sequence of float
            Geometry vector in body-3 axes, m.

        Returns
        -------
        SlewingBodies
            The modified copy.
        """
        return dataclasses.replace(self, m3=float(m3), J3=tuple(map(float, J3)),
                                   r2=tuple(map(float, r2)))

    def undamped(self) -> SlewingBodies:
        """A copy with zero isolator damping.

        Returns
        -------
        SlewingBodies
            The copy with ``D = (0, 0, 0)`` N*s/m.
        """
        return dataclasses.replace(self, D=(0.0, 0.0, 0.0))

    @property
    def total_mass(self) -> float:
        """Sum of the three masses, kg."""
        return self.m1 + self.m2 + self.m3


class SlewingModel:
    """The symbolic model: ``f(x, u) -> x'`` and the quantities derived from the state.

    Parameters
    ----------
    bodies : SlewingBodies
        Numeric parameters (SI).

    Attributes
    ----------
    bodies : SlewingBodies
        The parameters.
    x : casadi.SX
        The 27 states, :data:`STATES`.
    u : casadi.SX
        The 9 inputs, :data:`INPUTS`.
    f : casadi.Function
        State derivative ``f(x, u)``.
    jacobians : casadi.Function
        ``df/dx`` and ``df/du``.
    energy : casadi.Function
        Kinetic + isolator potential energy, J.
    momentum : casadi.Function
        Inertial angular momentum about the system CM, N*m*s.
    outputs : casadi.Function
        The named outputs :data:`OUTPUTS`.
    """

    def __init__(self, bodies: SlewingBodies):
        self.bodies = b = bodies
        x, u = ca.SX.sym("x", len(STATES)), ca.SX.sym("u", len(INPUTS))
        k = self._kinematics(x)
        xdot = ca.vertcat(k["config_rate"], self._accelerations(k, u))
        self.f = ca.Function("slewing_f", [x, u], [xdot], ["x", "u"], ["xdot"])
        self.jacobians = ca.Function("slewing_jac", [x, u],
                                     [ca.jacobian(xdot, x), ca.jacobian(xdot, u)],
                                     ["x", "u"], ["A", "B"])
        kinetic = sum(0.5 * m * ca.dot(v, v) for m, v in zip(k["m"], k["V"], strict=True))
        kinetic += sum(0.5 * ca.dot(w, ca.DM(J) * w)
                       for w, J in zip(k["w"], (b.J1, b.J2, b.J3), strict=True))
        self.energy = ca.Function("energy", [x], [kinetic + k["potential"]])
        h = sum(m * ca.cross(P, V) for m, P, V in zip(k["m"], k["P"], k["V"], strict=True))
        h += sum(C @ (ca.DM(J) * w)
                 for C, w, J in zip(k["C"], k["w"], (b.J1, b.J2, b.J3), strict=True))
        self.momentum = ca.Function("momentum", [x], [h])
        C1 = k["C"][0]
        rel = quat.multiply(quat.conjugate(x[I_Q1]), x[I_Q2])
        self.outputs = ca.Function(
            "outputs", [x], [quat.rotation_vector(rel),
                             C1.T @ (k["P"][1] - k["P"][0]) - ca.DM(b.R120),
                             ca.vertcat(*k["elongations"])],
            ["x"], list(OUTPUTS))
        self.x, self.u = x, u

    def reference_positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Body CM positions at the reference pose (all attitudes identity), CM frame.

        Returns
        -------
        tuple of numpy.ndarray
            Positions of bodies 1, 2 and 3, m.
        """
        b = self.bodies
        c2 = np.array(b.R120)
        c3 = c2 + np.array(b.r1) + np.array(b.r2)
        cm = (b.m2 * c2 + b.m3 * c3) / b.total_mass
        return -cm, c2 - cm, c3 - cm

    def _kinematics(self, x) -> dict:
        """Positions, velocities, velocity-dependent accelerations and the isolators."""
        b = self.bodies
        q1, q2, q3 = x[I_Q1], x[I_Q2], x[I_Q3]
        w1, v2, w2, w3 = x[I_W1], x[I_V2], x[I_W2], x[I_W3]
        C1, C2, C3 = quat.dcm(q1), quat.dcm(q2), quat.dcm(q3)
        r1, r2 = ca.DM(b.r1), ca.DM(b.r2)
        P2 = ca.DM(self.reference_positions()[1]) + x[I_P2]
        P3 = P2 + C2 @ r1 + C3 @ r2
        P1 = -(b.m2 * P2 + b.m3 * P3) / b.m1
        V3 = v2 + C2 @ ca.cross(w2, r1) + C3 @ ca.cross(w3, r2)
        V1 = -(b.m2 * v2 + b.m3 * V3) / b.m1
        bias3 = C2 @ ca.cross(w2, ca.cross(w2, r1)) + C3 @ ca.cross(w3, ca.cross(w3, r2))
        potential, dissipation, elongations = 0, 0, []
        K, D = ca.DM(b.K), ca.DM(b.D)
        for off in b.offsets:
            a2 = ca.DM(b.RE20) + ca.DM(off)
            a1 = a2 + ca.DM(b.R120)
            d = C1.T @ ((P2 + C2 @ a2) - (P1 + C1 @ a1))
            d_dot = C1.T @ ((v2 + C2 @ ca.cross(w2, a2)) - (V1 + C1 @ ca.cross(w1, a1)))
            d_dot -= ca.cross(w1, d)            # rate seen from the orbiter (objective)
            potential += 0.5 * ca.dot(d, K * d)
            dissipation += 0.5 * ca.dot(d_dot, D * d_dot)
            elongations.append(d)
        config_rate = ca.vertcat(quat.rate(q1, w1), v2, quat.rate(q2, w2), quat.rate(q3, w3))
        return {"x": x, "m": (b.m1, b.m2, b.m3), "P": (P1, P2, P3), "V": (V1, v2, V3),
                "bias": (-(b.m3 / b.m1) * bias3, ca.DM.zeros(3), bias3), "w": (w1, w2, w3),
                "C": (C1, C2, C3), "potential": potential, "dissipation": dissipation,
                "elongations": elongations, "config_rate": config_rate}

    def _accelerations(self, k: dict, u):
        """Kane's equations ``M(q) s' = Q`` solved for the speed derivatives ``s'``."""
        b = self.bodies
        x = k["x"]
        s = x[I_SPEEDS]
        (C1, C2, C3), V1 = k["C"], k["V"][0]
        w1, w2, w3 = k["w"]
        mass = ca.SX.zeros(12, 12)
        rhs = -ca.jacobian(k["config_rate"], s).T @ ca.gradient(k["potential"], x[I_CONFIG])
        rhs -= ca.gradient(k["dissipation"], s)
        power = (ca.dot(C1 @ u[0:3], V1 + C1 @ ca.cross(w1, ca.DM(b.R11)))
                 + ca.dot(u[3:6], w1) + ca.dot(u[I_HINGE], w3 - C3.T @ C2 @ w2))
        rhs += ca.gradient(power, s)
        for m, V, bias in zip(k["m"], k["V"], k["bias"], strict=True):
            A = ca.jacobian(V, s)
            mass += m * A.T @ A
            rhs -= m * A.T @ bias
        for w, J in zip((w1, w2, w3), (b.J1, b.J2, b.J3), strict=True):
            A = ca.jacobian(w, s)
            mass += A.T @ ca.diag(ca.DM(J)) @ A
            rhs -= A.T @ ca.cross(w, ca.DM(J) * w)
        return ca.solve(mass, rhs)

    # ------------------------------------------------------------------ states
    def state(self, q1=(1, 0, 0, 0), p2=(0, 0, 0), q2=(1, 0, 0, 0), q3=(1, 0, 0, 0),
              w1=(0, 0, 0), v2=(0, 0, 0), w2=(0, 0, 0), w3=(0, 0, 0)) -> np.ndarray:
        """A state vector from its parts; default: the reference pose at rest.

        Parameters
        ----------
        q1 : sequence of float, optional
            Orbiter attitude quaternion.
        p2 : sequence of float, optional
            Pedestal CM translation relative to the reference, m.
        q2 : sequence of float, optional
            Pedestal attitude quaternion.
        q3 : sequence of float, optional
            Body-3 attitude quaternion.
        w1 : sequence of float, optional
            Orbiter inertial rate, body axes, rad/s.
        v2 : sequence of float, optional
            Pedestal CM velocity, m/s.
        w2 : sequence of float, optional
            Pedestal inertial rate, body axes, rad/s.
        w3 : sequence of float, optional
            Body-3 inertial rate, body axes, rad/s.

        Returns
        -------
        numpy.ndarray
            The 27 states in the order of :data:`STATES`.
        """
        return np.concatenate([np.asarray(v, dtype=float).ravel()
                               for v in (q1, p2, q2, q3, w1, v2, w2, w3)])

    def linearization(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` at the reference equilibrium in the linear plant's states.

        States ``[orbiter_r*, pedestal_*, pedestal_r*, telescope_r*]`` then their rates
        (:func:`plants.slewing_linear.build_slewing_linear`), the rotations in the Gibbs
        chart of :func:`design.quaternion.from_gibbs` (the rotation vector to first
        order); inputs :data:`INPUTS`.

        Returns
        -------
        A : numpy.ndarray
            State matrix, 1/s.
        B : numpy.ndarray
            Input matrix (per N and N*m).
        """
        g = ca.SX.sym("g", 12)
        s = ca.SX.sym("s", 12)
        x = ca.vertcat(quat.from_gibbs(g[0:3]), g[3:6], quat.from_gibbs(g[6:9]),
                       quat.from_gibbs(g[9:12]), s)
        xd = self.f(x, self.u)
        rates = ca.vertcat(quat.gibbs_rate(x[I_Q1], xd[I_Q1]), xd[I_P2],
                           quat.gibbs_rate(x[I_Q2], xd[I_Q2]), quat.gibbs_rate(x[I_Q3], xd[I_Q3]))
        z, f_lin = ca.vertcat(g, s), ca.vertcat(rates, xd[I_SPEEDS])
        lin = ca.Function("lin", [z, self.u], [ca.jacobian(f_lin, z), ca.jacobian(f_lin, self.u)])
        A, B = lin(np.zeros(24), np.zeros(len(INPUTS)))
        return np.array(A), np.array(B)


def integrate(x, t, xdot, x0, t_grid, rtol: float = 1e-8, atol: float = 1e-10,
              max_step: float = 0.05) -> np.ndarray:
    """Integrate ``x' = xdot(x, t)`` with CVODES (BDF, AD Jacobian, dense LU).

    A closed 2 Hz slew loop needs steps of about 50 ms at these tolerances;
    uncapped, CVODES keeps trying longer steps on the quiet stretches of a slew and
    rejecting them (thousands of error-test failures, 10-20 times the run time).

    Parameters
    ----------
    x : casadi.SX
        State symbol of ``xdot``.
    t : casadi.SX
        Time symbol of ``xdot``, s.
    xdot : casadi.SX
        State derivative expression.
    x0 : array_like
        Initial state at ``t_grid[0]``.
    t_grid : array_like
        Output times, s.
    rtol, atol : float, optional
        CVODES relative and absolute tolerances.
    max_step : float, optional
        Step cap, s.

    Returns
    -------
    numpy.ndarray
        States at ``t_grid``, shape ``(len(t_grid), n)``, the first row ``x0``.
    """
    grid = np.asarray(t_grid, dtype=float)
    sim = ca.integrator("slew_sim", "cvodes", {"x": x, "t": t, "ode": xdot}, grid[0], grid[1:],
                        {"abstol": atol, "reltol": rtol, "max_num_steps": 1_000_000,
                         "max_step_size": max_step, "linear_solver": "lapacklu"})
    return np.vstack([np.asarray(x0, dtype=float), np.array(sim(x0=x0)["xf"]).T])
