"""Structure/control co-design with CasADi and IPOPT: least stiffness meeting the requirements.

A :class:`CodesignProblem` minimises ``sum_i c_i exp(x_i)`` over box-bounded
decision variables ``x`` that are logs of positive design quantities
(interface stiffness factor, loop bandwidth), so the cost is linear in the
quantities themselves (its curvature in ``x`` also keeps IPOPT's steps
moderate where the constraints are flat), subject to scalar constraints
``g_i(x) >= 0``. Each ``g_i`` is an arbitrary
numpy function (a closed-loop simulation, a Lyapunov certificate, a gridded
disk margin); CasADi wraps it in a :class:`casadi.Callback` with finite-difference
derivatives (CasADi's "smoothing" scheme, which avoids non-finite samples) and
IPOPT (limited-memory Hessian) solves the problem. Following ``anchors.md``
section 5.5, a gridded margin alone never certifies stability: every problem
should carry :func:`certificate_constraint`, the Lyapunov margin of
:func:`design.certificates.flexible_certificate`. It is NaN where no
certificate exists, which IPOPT treats as an evaluation error and backtracks
from, so the iterates never leave the certified set (the margin is flat inside
it, set by the slowest mode, and would not stop a step across the boundary on
its own); the constraint becomes active from inside. Every optimum is
re-verified outside the solver.

:func:`gridded_disk_margin` is the fast disk-margin surrogate for such
constraints: ``1 / max_ω |S(jω) + (σ - 1)/2|`` on a fixed grid, per SISO loop.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi
import numpy as np

from arcsec.design.certificates import flexible_certificate
from arcsec.design.freqresp import SisoResponse


@dataclass(frozen=True)
class Constraint:
    """A scalar constraint: ``function(x) >= 0`` is feasible.

    Attributes
    ----------
    name : str
        Key of the constraint in :attr:`CodesignResult.constraints`.
    function : callable
        ``function(x) -> float`` on the log-variables ``x``; NaN marks an evaluation error.
    description : str, optional
        What the value is and in which unit.
    """

    name: str
    function: Callable[[np.ndarray], float]
    description: str = ""


@dataclass(frozen=True)
class CodesignProblem:
    """Minimise ``sum(cost * exp(x))`` over ``lower <= x <= upper`` subject to every constraint.

    Attributes
    ----------
    variables : tuple of str
        Names of the positive quantities whose logs ``x`` are (e.g. a stiffness factor).
    x0 : tuple of float
        Starting point, log units (every constraint must be finite there).
    lower, upper : tuple of float
        Box bounds on ``x``, log units.
    cost : tuple of float
        Cost weights ``c_i`` per unit of each quantity ``exp(x_i)``.
    constraints : tuple of Constraint
        The constraints ``g_i(x) >= 0``.
    """

    variables: tuple[str, ...]
    x0: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    cost: tuple[float, ...]
    constraints: tuple[Constraint, ...]


@dataclass(frozen=True)
class CodesignResult:
    """IPOPT's answer: ``x``, the constraint values there, status and effort.

    Attributes
    ----------
    x : numpy.ndarray
        Optimum in log units.
    constraints : dict of str to float
        Each constraint's value at ``x`` (its unit: the constraint's description).
    success : bool
        IPOPT's success flag.
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    evaluations : int
        Calls of the constraint functions, finite differences included.
    seconds : float
        Wall-clock time of the solve, s.
    tol : float
        Constraint-violation tolerance the solver worked to (constraint units).
    """

    x: np.ndarray
    constraints: dict[str, float]
    success: bool
    status: str
    iterations: int
    evaluations: int
    seconds: float
    tol: float

    @property
    def feasible(self) -> bool:
        """Every constraint holds at ``x`` to ``tol`` (NaN, an uncertified design, does not)."""
        return all(v >= -self.tol for v in self.constraints.values())

    def to_dict(self) -> dict:
        """The result as JSON-ready values.

        Returns
        -------
        dict
            Every attribute, ``x`` as a list.
        """
        return {"x": self.x.tolist(), "constraints": self.constraints, "success": self.success,
                "status": self.status, "iterations": self.iterations,
                "evaluations": self.evaluations, "seconds": self.seconds, "tol": self.tol}


class _ScalarCallback(casadi.Callback):
    """A numpy function of an n-vector as a CasADi function with finite-difference derivatives."""

    def __init__(self, name: str, fun: Callable[[np.ndarray], float], n: int, step: float,
                 method: str):
        casadi.Callback.__init__(self)
        self._fun, self._n, self.calls = fun, n, 0
        self.construct(name, {"enable_fd": True, "fd_method": method,
                              "fd_options": {"h": step, "h_iter": False}})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return casadi.Sparsity.dense(self._n, 1)

    def get_sparsity_out(self, i):
        return casadi.Sparsity.dense(1, 1)

    def eval(self, arg):
        self.calls += 1
        return [float(self._fun(np.asarray(arg[0], dtype=float).ravel()))]


def solve_codesign(problem: CodesignProblem, *, tol: float = 1e-6, max_iter: int = 30,
                   fd_step: float = 1e-4, fd_method: str = "smoothing") -> CodesignResult:
    """Solve ``problem`` with IPOPT; constraint derivatives by finite differences.

    IPOPT stops at ``tol`` or, after three iterations at 100 ``tol``
    ("acceptable"). Start from a point where every constraint is finite.

    Parameters
    ----------
    problem : CodesignProblem
        The problem.
    tol : float, optional
        IPOPT's optimality and constraint-violation tolerance (constraint units).
    max_iter : int, optional
        IPOPT iteration limit.
    fd_step : float, optional
        Finite-difference step, in the units of ``x`` (log units).
    fd_method : str, optional
        CasADi scheme: "smoothing" (avoids non-finite samples) or "forward" (one
        sample per variable, towards larger x: enough when larger x keeps the
        certificate, as a stiffer interface does near the boundary).

    Returns
    -------
    CodesignResult
        The optimum, the constraint values there, IPOPT's status and the effort.
    """
    start = time.perf_counter()
    n = len(problem.variables)
    x = casadi.MX.sym("x", n)
    callbacks = [_ScalarCallback(f"constraint_{i}", c.function, n, fd_step, fd_method)
                 for i, c in enumerate(problem.constraints)]
    g = casadi.vertcat(*[cb(x) for cb in callbacks])
    opts = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
            "show_eval_warnings": False,
            "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": tol,
            "ipopt.constr_viol_tol": tol, "ipopt.max_iter": max_iter,
            "ipopt.acceptable_tol": 100 * tol, "ipopt.acceptable_iter": 3}
    nlp = {"x": x, "f": casadi.dot(casadi.DM(problem.cost), casadi.exp(x)), "g": g}
    solver = casadi.nlpsol("codesign", "ipopt", nlp, opts)
    sol = solver(x0=problem.x0, lbx=problem.lower, ubx=problem.upper, lbg=0, ubg=np.inf)
    stats = solver.stats()
    x_opt = np.asarray(sol["x"], dtype=float).ravel()
    values = {c.name: float(c.function(x_opt)) for c in problem.constraints}
    return CodesignResult(x_opt, values, bool(stats["success"]), str(stats["return_status"]),
                          int(stats["iter_count"]), sum(cb.calls for cb in callbacks),
                          time.perf_counter() - start, tol)


def certificate_constraint(matrix_of: Callable[[np.ndarray], np.ndarray], n_rigid: int,
                           decay: float) -> Constraint:
    """Lyapunov margin of ``matrix_of(x)`` with decay rate ``decay``; NaN when uncertified.

    Parameters
    ----------
    matrix_of : callable
        ``matrix_of(x)`` gives the closed-loop state matrix (1/s) at the log-variables ``x``.
    n_rigid : int
        Number of its free eigenvalues at the origin.
    decay : float
        Decay rate the certificate must prove, 1/s.

    Returns
    -------
    Constraint
        ``lyapunov_certificate``: the margin of
        :func:`design.certificates.flexible_certificate` (dimensionless).
    """
    def margin(x):
        cert = flexible_certificate(matrix_of(x), n_rigid, decay)
        return cert.margin if cert.certified else math.nan

    return Constraint("lyapunov_certificate", margin,
                      f"smallest eigenvalue of X^-1 over 2||A + aI|| (-), decay a = {decay:g} 1/s")


def gridded_disk_margin(loops: Sequence, omega: np.ndarray) -> float:
    """Smallest balanced disk margin ``alpha`` of the SISO ``loops`` on the grid ``omega``.

    ``1 / max |1/(1 + L) - 1/2|`` per loop (skew 0); the grid does not decide
    stability, so pair it with a certificate.

    Parameters
    ----------
    loops : sequence
        SISO loop transfers (anything :class:`design.freqresp.SisoResponse` accepts).
    omega : numpy.ndarray
        Frequency grid, rad/s.

    Returns
    -------
    float
        The smallest ``alpha`` over the loops (dimensionless).
    """
    worst = np.inf
    for L in loops:
        s = 1.0 / (1.0 + SisoResponse(L)(omega))
        worst = min(worst, 1.0 / float(np.max(np.abs(s - 0.5))))
    return worst
