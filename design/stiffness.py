"""Interface stiffness for stability: parameter-locus crossings, sweep and bisection, Routh.

A *stiffness family* is the closed-loop state matrix of a loop whose plant has
one interface (a spring-damper connection) scaled by a dimensionless factor
``p`` (``p = 1`` is the reference interface) at constant damping ratio::

    A(p) = A0 + p A1 + sqrt(p) A_half      (stiffness ∝ p, damping ∝ sqrt(p))

The interface frequency is proportional to ``sqrt(p)``; the caller converts
``p`` into N*m/rad or Hz with its reference values. Three independent ways to
find the *neutral-stability stiffness*, the smallest ``p`` above which the
loop stays stable over the whole range examined:

* :func:`neutral_stiffness`: every imaginary-axis crossing of the closed-loop
  eigenvalues (:func:`design.locus.imaginary_axis_crossings`, Brent-refined);
* :func:`sweep_and_bisect`: the robust baseline, a monotone-threshold search on
  any scalar metric (spectral abscissa, peak pointing error, ...) that also
  yields the trade table;
* :func:`routh_neutral_factor`: the Routh-Hurwitz boundary of the exact
  characteristic polynomial of a single-axis two-inertia loop
  (:class:`TwoInertiaLoop`), never using eigenvalues, and
  :func:`pd_noncolocated_neutral_stiffness`, its closed form for an ideal PD
  law with the sensor on the far body.

A decay rate ``alpha`` (1/s) asks for every flexible eigenvalue to satisfy
``Re(s) <= -alpha``; free (rigid) eigenvalues at the origin are first removed
by :meth:`StiffnessFamily.deflated`, which restricts the family to the
invariant subspace of the other eigenvalues (the same for every ``p``: springs
and dampers conserve momentum, and rate integrators duplicate angles, whatever
the stiffness).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from arcsec.design.certificates import balancing_scale, flexible_schur
from arcsec.design.locus import AxisCrossing, imaginary_axis_crossings
from arcsec.design.lti import spectral_abscissa

#: Relative residual above which a subspace is not treated as invariant.
_INVARIANCE_RTOL = 1e-8


@dataclass(frozen=True, eq=False)
class StiffnessFamily:
    """``A(p) = A0 + p A1 + sqrt(p) A_half`` (1/s) with ``n_rigid`` eigenvalues at the origin."""

    A0: np.ndarray
    A1: np.ndarray
    A_half: np.ndarray
    n_rigid: int = 0

    def matrix(self, p: float) -> np.ndarray:
        """Closed-loop state matrix at stiffness factor ``p >= 0``."""
        if p < 0:
            raise ValueError(f"the stiffness factor must be >= 0, got {p}")
        return self.A0 + p * self.A1 + math.sqrt(p) * self.A_half

    def abscissa(self, p: float) -> float:
        """Largest real part of the flexible eigenvalues at ``p`` (1/s)."""
        return spectral_abscissa(self.matrix(p), self.n_rigid)

    def deflated(self, p_ref: float = 1.0) -> StiffnessFamily:
        """The family restricted to the invariant subspace of its flexible eigenvalues.

        The subspace is found at ``p_ref`` (ordered real Schur form of the
        balanced matrix, :func:`design.certificates.flexible_schur`) and checked
        to be invariant under ``A0``, ``A1`` and ``A_half`` separately. The
        result has ``n_rigid = 0`` and the same flexible eigenvalues for every p.
        """
        if self.n_rigid == 0:
            return self
        scale = balancing_scale(self.matrix(p_ref))
        _, Z, m = flexible_schur(self.matrix(p_ref) * scale[None, :] / scale[:, None],
                                 self.n_rigid)
        Z = Z[:, :m]
        parts = []
        for M in (self.A0, self.A1, self.A_half):
            MZ = (M * scale[None, :] / scale[:, None]) @ Z
            restricted = Z.T @ MZ
            leak = np.linalg.norm(MZ - Z @ restricted) / max(np.linalg.norm(MZ), 1e-300)
            if leak > _INVARIANCE_RTOL:
                raise ValueError(f"the flexible subspace is not invariant over the family "
                                 f"(relative leak {leak:.2e})")
            parts.append(restricted)
        return StiffnessFamily(*parts, n_rigid=0)

    def shifted(self, alpha: float) -> StiffnessFamily:
        """``A(p) + alpha I``: its stability means decay rate ``alpha`` (1/s) for ``A(p)``."""
        if self.n_rigid:
            raise ValueError("shift a deflated family (n_rigid = 0); rigid eigenvalues would move")
        return replace(self, A0=self.A0 + alpha * np.eye(self.A0.shape[0]))


@dataclass(frozen=True, eq=False)
class CallableFamily:
    """A closed-loop family ``matrix(p)`` that is not affine in p (e.g. a filter retuned with p).

    Works with :func:`neutral_stiffness` (without ``decay``) and :func:`sweep_and_bisect`.
    """

    matrix: Callable[[float], np.ndarray]
    n_rigid: int = 0

    def abscissa(self, p: float) -> float:
        """Largest real part of the flexible eigenvalues at ``p`` (1/s)."""
        return spectral_abscissa(self.matrix(p), self.n_rigid)


def family_from_model(model, term: str, matrix_of: Callable[[object], np.ndarray],
                      n_rigid: int) -> StiffnessFamily:
    """Stiffness family of connection ``term`` of a second-order model.

    ``model`` has ``scaled(term, factor, damping_factor)`` (see
    :class:`plants.second_order.SecondOrderModel`) and ``matrix_of(model)``
    returns the closed-loop state matrix. The closed loop is affine in the
    plant's state matrix, which is affine in the stiffness and damping, so
    three evaluations give the family exactly; a fourth checks it.
    """
    A0 = matrix_of(model.scaled(term, 0.0, 0.0))
    family = StiffnessFamily(A0, matrix_of(model.scaled(term, 1.0, 0.0)) - A0,
                             matrix_of(model.scaled(term, 0.0, 1.0)) - A0, n_rigid)
    check = matrix_of(model.scaled(term, 4.0))
    if not np.allclose(family.matrix(4.0), check, rtol=1e-9, atol=1e-9 * np.abs(check).max()):
        raise ValueError(f"the closed loop is not affine in the stiffness of '{term}'")
    return family


class _Counted:
    """A function wrapper that counts its calls."""

    def __init__(self, fun):
        self.fun, self.calls = fun, 0

    def __call__(self, x):
        self.calls += 1
        return self.fun(x)


@dataclass(frozen=True)
class NeutralStiffness:
    """Neutral-stability stiffness factor from the imaginary-axis crossings.

    ``factor`` is the smallest p in ``[p_lo, p_hi]`` above which the loop is
    stable (``p_lo`` when it is stable over the whole range, inf when unstable
    at ``p_hi``); ``crossing_hz`` the frequency of the eigenvalue crossing there
    (Hz); ``unstable`` the parameter intervals with an unstable loop;
    ``evaluations`` the eigenvalue problems solved; ``seconds`` wall time.
    """

    factor: float
    crossing_hz: float
    crossings: tuple[AxisCrossing, ...]
    unstable: tuple[tuple[float, float], ...]
    p_range: tuple[float, float]
    evaluations: int
    seconds: float

    @property
    def required(self) -> bool:
        return self.factor > self.p_range[0]

    def to_dict(self) -> dict:
        return {"factor": self.factor, "crossing_hz": self.crossing_hz,
                "crossings": [c.to_dict() for c in self.crossings],
                "unstable": [list(i) for i in self.unstable], "p_range": list(self.p_range),
                "evaluations": self.evaluations, "seconds": self.seconds}


def neutral_stiffness(family: StiffnessFamily | CallableFamily, p_lo: float, p_hi: float, *,
                      n_grid: int = 60, decay: float = 0.0) -> NeutralStiffness:
    """Neutral-stability (or decay-rate ``decay``, 1/s) stiffness factor in ``[p_lo, p_hi]``.

    ``decay`` needs a :class:`StiffnessFamily` (it is deflated and shifted).
    """
    start = time.perf_counter()
    fam = family.deflated().shifted(decay) if decay else family
    counted = _Counted(fam.matrix)
    crossings = tuple(imaginary_axis_crossings(counted, p_lo, p_hi, n_rigid=fam.n_rigid,
                                               n_grid=n_grid))
    stable_lo = spectral_abscissa(counted(p_lo), fam.n_rigid) < 0
    stable_hi = spectral_abscissa(counted(p_hi), fam.n_rigid) < 0
    edges = [p_lo] + [c.parameter for c in crossings] + [p_hi]
    unstable, stable = [], stable_lo
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if not stable:
            unstable.append((a, b))
        stable = not stable
    if not stable_hi:
        factor, freq = math.inf, math.nan
    elif crossings:
        factor, freq = crossings[-1].parameter, crossings[-1].freq_hz
    else:
        factor, freq = p_lo, math.nan
    return NeutralStiffness(factor, freq, crossings, tuple(unstable), (p_lo, p_hi),
                            counted.calls, time.perf_counter() - start)


@dataclass(frozen=True)
class ThresholdResult:
    """Smallest parameter meeting ``metric(x) <= limit`` for every sampled larger x.

    ``value`` is the upper end of the final bracket (meets the limit; inf when
    even ``hi`` fails, ``lo`` when the whole range meets it); ``bracket`` the
    final ``(fails, meets)`` pair; ``samples`` every ``(x, metric)`` evaluated,
    sweep first; ``iterations`` the bisection steps.
    """

    value: float
    bracket: tuple[float, float]
    samples: tuple[tuple[float, float], ...]
    iterations: int
    seconds: float

    @property
    def evaluations(self) -> int:
        return len(self.samples)

    def to_dict(self) -> dict:
        return {"value": self.value, "bracket": list(self.bracket),
                "samples": [list(s) for s in self.samples], "iterations": self.iterations,
                "evaluations": self.evaluations, "seconds": self.seconds}


def sweep_and_bisect(metric: Callable[[float], float], limit: float, lo: float, hi: float, *,
                     n_grid: int = 12, rtol: float = 1e-6) -> ThresholdResult:
    """Geometric sweep of ``metric`` over ``[lo, hi]``, then bisection of the last failure.

    A point meets the requirement when ``metric(x) <= limit`` (NaN fails). The
    sweep finds the largest grid point that fails; geometric bisection between
    it and the next grid point stops at a bracket ratio of ``1 + rtol``. The
    metric is assumed to meet the limit everywhere above the last failure
    (check the samples for monotonicity).
    """
    start = time.perf_counter()
    samples = []

    def ok(x):
        m = float(metric(x))
        samples.append((float(x), m))
        return m <= limit

    grid = np.geomspace(lo, hi, n_grid)
    passed = [ok(x) for x in grid]
    if not passed[-1]:
        return ThresholdResult(math.inf, (hi, math.inf), tuple(samples), 0,
                               time.perf_counter() - start)
    failing = [i for i, good in enumerate(passed) if not good]
    if not failing:
        return ThresholdResult(lo, (0.0, lo), tuple(samples), 0, time.perf_counter() - start)
    a, b = grid[failing[-1]], grid[failing[-1] + 1]
    iterations = 0
    while b / a > 1 + rtol:
        mid = math.sqrt(a * b)
        a, b = (a, mid) if ok(mid) else (mid, b)
        iterations += 1
    return ThresholdResult(float(b), (float(a), float(b)), tuple(samples), iterations,
                           time.perf_counter() - start)
