"""Interface stiffness for stability: parameter-locus crossings, sweep and bisection, Routh.

A *stiffness family* is the closed-loop state matrix of a loop whose plant has
one interface (a spring-damper connection) scaled by a dimensionless factor
``p`` (``p = 1`` is the reference interface) at constant damping ratio::

    A(p) = A0 + p A1 + sqrt(p) A_half      (stiffness ∝ p, damping ∝ sqrt(p))

The interface frequency is proportional to ``sqrt(p)``; the caller converts
``p`` into N*m/rad or Hz with its reference values. Three independent ways to
find the *neutral-stability stiffness*, the smallest ``p`` above which the
loop stays stable over the whole range examined:

* :func:`neutral_stiffness`: the imaginary-axis crossings of the closed-loop
  eigenvalues, bracketed on a batched grid of the deflated family and solved
  directly by Newton on the critical eigenvalue (its exact slope from the
  left and right eigenvectors);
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
import scipy.linalg

from arcsec.design.certificates import balancing_scale, flexible_schur
from arcsec.design.locus import AxisCrossing, _sign_changes
from arcsec.design.lti import flexible_eigenvalues, spectral_abscissa

#: Relative residual above which a subspace is not treated as invariant.
_INVARIANCE_RTOL = 1e-8
#: Newton solve of an imaginary-axis crossing: relative step at convergence, step budget.
_NEWTON_RTOL = 1e-13
_NEWTON_MAX = 30
#: Grid points per batched eigenvalue call when walking down from the top of the range.
_DESCENT_BATCH = 6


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


@dataclass(frozen=True)
class NeutralStiffness:
    """Neutral-stability stiffness factor from the imaginary-axis crossings.

    ``factor`` is the smallest p in ``[p_lo, p_hi]`` above which the loop is
    stable (``p_lo`` when it is stable over the whole range, inf when unstable
    at ``p_hi``); ``crossing_hz`` the frequency of the eigenvalue crossing there
    (Hz); ``crossings`` the crossings found and ``unstable`` the parameter
    intervals with an unstable loop (every crossing of the range when
    ``complete``, else only the topmost one and no intervals); ``evaluations``
    the eigenvalue problems solved; ``seconds`` wall time.
    """

    factor: float
    crossings: tuple[AxisCrossing, ...]
    unstable: tuple[tuple[float, float], ...]
    p_range: tuple[float, float]
    evaluations: int
    seconds: float
    complete: bool = True

    @property
    def crossing_hz(self) -> float:
        top = [c for c in self.crossings if c.parameter == self.factor]
        return top[0].freq_hz if top else math.nan

    @property
    def required(self) -> bool:
        return self.factor > self.p_range[0]

    def to_dict(self) -> dict:
        return {"factor": self.factor, "crossing_hz": self.crossing_hz,
                "crossings": [c.to_dict() for c in self.crossings],
                "unstable": [list(i) for i in self.unstable], "p_range": list(self.p_range),
                "evaluations": self.evaluations, "seconds": self.seconds}


class _Abscissa:
    """Flexible eigenvalues, spectral abscissa and its slope of a stiffness family, counted.

    A :class:`StiffnessFamily` is deflated once (rigid eigenvalues removed,
    :meth:`StiffnessFamily.deflated`) and its grid matrices are stacked into
    one batched ``numpy.linalg.eigvals`` call; a :class:`CallableFamily` is
    evaluated matrix by matrix with its rigid eigenvalues discounted.
    """

    def __init__(self, family, decay: float):
        if isinstance(family, StiffnessFamily):
            family = family.deflated()
            family = family.shifted(decay) if decay else family
        elif decay:
            raise ValueError("decay needs a StiffnessFamily (it is deflated and shifted)")
        self.family, self.calls = family, 0

    def eigs(self, ps: np.ndarray) -> list[np.ndarray]:
        """Flexible eigenvalues (1/s) at each stiffness factor of ``ps``."""
        self.calls += len(ps)
        fam = self.family
        if isinstance(fam, StiffnessFamily):
            stack = (fam.A0[None] + np.asarray(ps)[:, None, None] * fam.A1[None]
                     + np.sqrt(ps)[:, None, None] * fam.A_half[None])
            return list(np.linalg.eigvals(stack))
        return [flexible_eigenvalues(np.linalg.eigvals(m), fam.n_rigid, m)
                for m in map(fam.matrix, ps)]

    def derivative(self, p: float) -> np.ndarray:
        """``dA/dp`` at ``p`` (exact for a StiffnessFamily, central difference otherwise)."""
        fam = self.family
        if isinstance(fam, StiffnessFamily):
            return fam.A1 + fam.A_half / (2 * math.sqrt(p))
        h = 1e-6 * p
        return (fam.matrix(p + h) - fam.matrix(p - h)) / (2 * h)

    def critical(self, p: float) -> tuple[complex, complex]:
        """Rightmost flexible eigenvalue at ``p`` and its slope dλ/dp (first-order
        perturbation with the left and right eigenvectors from inverse iteration)."""
        (lam,) = self.eigs(np.array([p]))
        crit = lam[np.argmax(lam.real)]
        M = self.family.matrix(p)
        n = M.shape[0]
        lu = scipy.linalg.lu_factor(M - crit * (1 + 4 * np.finfo(float).eps) * np.eye(n),
                                    check_finite=False)
        ones = np.ones(n, dtype=complex)
        right = scipy.linalg.lu_solve(lu, ones, check_finite=False)
        left = scipy.linalg.lu_solve(lu, ones, trans=1, check_finite=False)
        slope = (left @ self.derivative(p) @ right) / (left @ right)
        return complex(crit), complex(slope)


def _axis_crossing(ev: _Abscissa, a: float, b: float, fa: float, fb: float) -> AxisCrossing:
    """The crossing in the bracket [a, b] of the spectral abscissa (``fa``, ``fb``: its values).

    Newton on the real part of the rightmost eigenvalue, ``Re λ(p) = 0``, i.e.
    on the factor of ``det(jωI - A(p))`` that vanishes there, with the exact
    eigenvalue slope, kept inside the shrinking bracket (bisection in log p
    when a step leaves it) and stopped at a step below 1e-13 relative.
    """
    p = a - fa * (b - a) / (fb - fa)
    crit = 0j
    for _ in range(_NEWTON_MAX):
        crit, slope = ev.critical(p)
        f, df = crit.real, slope.real
        if (f >= 0) == (fa >= 0):
            a, fa = p, f
        else:
            b, fb = p, f
        step = f / df if df != 0 else math.inf
        if abs(step) <= _NEWTON_RTOL * p:
            p -= step
            break
        p = p - step if a < p - step < b else math.sqrt(a * b) if a > 0 else 0.5 * (a + b)
    return AxisCrossing(float(p), abs(crit.imag), "stabilising" if fa >= 0 else "destabilising")


def neutral_stiffness(family: StiffnessFamily | CallableFamily, p_lo: float, p_hi: float, *,
                      n_grid: int = 60, decay: float = 0.0,
                      complete: bool = True) -> NeutralStiffness:
    """Neutral-stability (or decay-rate ``decay``, 1/s) stiffness factor in ``[p_lo, p_hi]``.

    The spectral abscissa is sampled on ``n_grid`` geometric points (batched
    eigenvalue problems of the deflated family) and every sign change is
    solved directly by :func:`_axis_crossing` (Newton on the critical
    eigenvalue, to 1e-13 relative). With ``complete=False`` the grid is walked
    down from ``p_hi`` in batches and the walk stops at the first unstable
    point: only the topmost crossing, which decides ``factor``, is solved.
    Islands of instability narrower than one grid step can be missed either
    way. ``decay`` needs a :class:`StiffnessFamily` (it is deflated and shifted).
    """
    start = time.perf_counter()
    ev = _Abscissa(family, decay)
    grid = np.geomspace(p_lo, p_hi, n_grid)
    values = np.full(n_grid, np.nan)
    sizes = np.full(n_grid, np.nan)
    batch = n_grid if complete else _DESCENT_BATCH
    hi = n_grid
    while hi > 0:
        lo = max(0, hi - batch)
        for i, lam in zip(range(lo, hi), ev.eigs(grid[lo:hi]), strict=True):
            values[i] = lam.real.max(initial=-np.inf)
            sizes[i] = np.abs(lam).max(initial=0.0)
        if values[-1] >= 0 or (not complete and np.any(values[lo:hi] >= 0)):
            break
        hi = lo
    first = int(np.flatnonzero(~np.isnan(values))[0])
    flips = first + np.flatnonzero(_sign_changes(values[first:], sizes[first:]))
    if not complete:
        flips = flips[-1:]
    crossings = tuple(_axis_crossing(ev, grid[i], grid[i + 1], values[i], values[i + 1])
                      for i in flips)
    if values[-1] >= 0:
        factor = math.inf
    else:
        factor = crossings[-1].parameter if crossings else p_lo
    unstable = []
    if complete:
        edges = [p_lo] + [c.parameter for c in crossings] + [p_hi]
        stable = values[0] < 0
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            if not stable:
                unstable.append((a, b))
            stable = not stable
    return NeutralStiffness(factor, crossings, tuple(unstable), (p_lo, p_hi), ev.calls,
                            time.perf_counter() - start, complete)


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
