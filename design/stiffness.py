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
  eigenvalues, bracketed on a batched grid of the deflated family (the dips
  of the eigenvalues' real parts between grid points probed for narrow islands of
  instability) and solved directly by Newton on the critical eigenvalue (its
  exact slope from the left and right eigenvectors), which is followed from step
  to step by Rayleigh-quotient iteration (LU solves, no eigenvalue problem);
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

from arcsec.design.balance import balance
from arcsec.design.certificates import flexible_schur
from arcsec.design.locus import AxisCrossing, _sign_changes
from arcsec.design.loops import closed_loop_matrices
from arcsec.design.lti import flexible_eigenvalues, spectral_abscissa

#: Relative residual above which a subspace is not treated as invariant.
_INVARIANCE_RTOL = 1e-8
#: Newton solve of an imaginary-axis crossing: relative step at convergence, step budget.
_NEWTON_RTOL = 1e-13
_NEWTON_MAX = 30
#: Rayleigh-quotient steps at most when an eigenvalue is followed to a new factor.
_TRACKING_STEPS = 4
#: Relative distance within which the followed eigenvalue counts as the rightmost one found.
_SAME_EIGENVALUE = 1e-6
#: Grid points per batched eigenvalue call when walking down from the top of the range.
_DESCENT_BATCH = 6
#: Successive parabolic steps at most when the dip of an eigenvalue's real part is probed,
#: and the distance of a new vertex from the points it came from (in units of a quarter of
#: the smaller sample spacing, log p) below which the search ends.
_DIP_STEPS = 4
_DIP_XTOL = 1e-3


@dataclass(frozen=True, eq=False)
class StiffnessFamily:
    """``A(p) = A0 + p A1 + sqrt(p) A_half`` (1/s) with ``n_rigid`` eigenvalues at the origin.

    Attributes
    ----------
    A0, A1, A_half : numpy.ndarray
        Square matrices of equal shape (1/s; ``p`` is dimensionless).
    n_rigid : int
        Eigenvalues at the origin for every ``p``.
    """

    A0: np.ndarray
    A1: np.ndarray
    A_half: np.ndarray
    n_rigid: int = 0

    def matrix(self, p: float) -> np.ndarray:
        """Closed-loop state matrix at stiffness factor ``p >= 0``.

        Parameters
        ----------
        p : float
            Stiffness factor (dimensionless; 1 is the reference interface).

        Returns
        -------
        numpy.ndarray
            ``A(p)`` (1/s).

        Raises
        ------
        ValueError
            If ``p < 0``.
        """
        if p < 0:
            raise ValueError(f"the stiffness factor must be >= 0, got {p}")
        return self.A0 + p * self.A1 + math.sqrt(p) * self.A_half

    def abscissa(self, p: float) -> float:
        """Largest real part of the flexible eigenvalues at ``p`` (1/s).

        Parameters
        ----------
        p : float
            Stiffness factor (dimensionless), as :meth:`matrix`.

        Returns
        -------
        float
            The spectral abscissa (1/s), ``n_rigid`` eigenvalues at the origin discounted.
        """
        return spectral_abscissa(self.matrix(p), self.n_rigid)

    def deflated(self, p_ref: float = 1.0) -> StiffnessFamily:
        """The family restricted to the invariant subspace of its flexible eigenvalues.

        The subspace is found at ``p_ref`` (ordered real Schur form of the
        balanced matrix, :func:`design.certificates.flexible_schur`) and checked
        to be invariant under ``A0``, ``A1`` and ``A_half`` separately.

        Parameters
        ----------
        p_ref : float, optional
            Stiffness factor (dimensionless) at which the subspace is computed.

        Returns
        -------
        StiffnessFamily
            The restricted family (1/s), ``n_rigid = 0``, with the same flexible
            eigenvalues for every p; ``self`` when ``n_rigid`` is already 0.

        Raises
        ------
        ValueError
            If the subspace leaks more than 1e-8 relative under one of the matrices.
        """
        if self.n_rigid == 0:
            return self
        Ab, scale = balance(self.matrix(p_ref))
        _, Z, m = flexible_schur(Ab, self.n_rigid)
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
        """``A(p) + alpha I``: its stability means decay rate ``alpha`` (1/s) for ``A(p)``.

        Parameters
        ----------
        alpha : float
            Decay rate (1/s).

        Returns
        -------
        StiffnessFamily
            The shifted family (1/s).

        Raises
        ------
        ValueError
            If the family still has rigid eigenvalues (deflate it first).
        """
        if self.n_rigid:
            raise ValueError("shift a deflated family (n_rigid = 0); rigid eigenvalues would move")
        return replace(self, A0=self.A0 + alpha * np.eye(self.A0.shape[0]))


@dataclass(frozen=True, eq=False)
class CallableFamily:
    """A closed-loop family ``matrix(p)`` that is not affine in p (e.g. a filter retuned with p).

    Works with :func:`neutral_stiffness` (without ``decay``) and :func:`sweep_and_bisect`.

    Attributes
    ----------
    matrix : callable
        Stiffness factor p (dimensionless) -> closed-loop state matrix (1/s).
    n_rigid : int
        Eigenvalues at the origin for every ``p``.
    """

    matrix: Callable[[float], np.ndarray]
    n_rigid: int = 0

    def abscissa(self, p: float) -> float:
        """Largest real part of the flexible eigenvalues at ``p`` (1/s).

        Parameters
        ----------
        p : float
            Stiffness factor (dimensionless).

        Returns
        -------
        float
            The spectral abscissa (1/s), ``n_rigid`` eigenvalues at the origin discounted.
        """
        return spectral_abscissa(self.matrix(p), self.n_rigid)


def loop_family(model, term: str, loop, n_rigid: int) -> StiffnessFamily:
    """Stiffness family of connection ``term`` of a second-order model with ``loop`` closed.

    The closed loop (:func:`design.loops.closed_loop_matrices`, plant states
    first) depends on the connection only through the plant's state matrix, so
    ``A0`` is the loop closed once with the connection removed and ``A1``,
    ``A_half`` are the connection's stiffness and damping parts of that matrix
    (:meth:`plants.second_order.SecondOrderModel.connection_matrices`) in the
    plant block, exactly (no differences of closed loops).

    Parameters
    ----------
    model : plants.second_order.SecondOrderModel
        Structural model with the connection ``term`` among its ``K_terms``.
    term : str
        Name of the connection (spring-damper) whose stiffness is scaled.
    loop : design.loops.PointingLoop
        The channels closed around the model.
    n_rigid : int
        Closed-loop eigenvalues at the origin.

    Returns
    -------
    StiffnessFamily
        ``A(p)`` (1/s) for the stiffness factor p (dimensionless).

    Raises
    ------
    KeyError
        If the model has no connection ``term``.
    """
    A_K, A_D = model.connection_matrices(term)
    A0 = closed_loop_matrices(model.scaled(term, 0.0, 0.0).to_statespace(), loop)[0]
    A1, A_half = np.zeros_like(A0), np.zeros_like(A0)
    n = A_K.shape[0]
    A1[:n, :n], A_half[:n, :n] = A_K, A_D
    return StiffnessFamily(A0, A1, A_half, n_rigid)


@dataclass(frozen=True)
class NeutralStiffness:
    """Neutral-stability stiffness factor from the imaginary-axis crossings.

    Attributes
    ----------
    factor : float
        Smallest stiffness factor p (dimensionless) in ``[p_lo, p_hi]`` above which the
        loop is stable (``p_lo`` when it is stable over the whole range, inf when
        unstable at ``p_hi``).
    crossings : tuple of AxisCrossing
        The crossings found (p dimensionless, frequency rad/s): every crossing of the
        range when ``complete``, else only the topmost one.
    unstable : tuple of (float, float)
        Stiffness-factor intervals with an unstable loop (none when not ``complete``).
    p_range : (float, float)
        ``(p_lo, p_hi)`` examined (dimensionless).
    evaluations : int
        Eigenvalue problems solved (the Newton steps of a crossing solve linear systems
        only).
    seconds : float
        Wall time (s).
    complete : bool
        Whether the whole range was scanned.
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
        """Frequency (Hz) of the eigenvalue crossing at :attr:`factor` (NaN if none)."""
        top = [c for c in self.crossings if c.parameter == self.factor]
        return top[0].freq_hz if top else math.nan

    @property
    def required(self) -> bool:
        """Whether the loop needs more than ``p_lo`` to be stable."""
        return self.factor > self.p_range[0]

    def to_dict(self) -> dict:
        """JSON-friendly summary (the fields except ``complete``, and ``crossing_hz``, Hz).

        Returns
        -------
        dict
            ``factor``, ``crossing_hz`` (Hz), ``crossings`` (each its ``to_dict``),
            ``unstable``, ``p_range``, ``evaluations`` and ``seconds`` (s).
        """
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
        _, slope, _, _ = self.eigenvalue_near(p, complex(crit), steps=1)
        return complex(crit), slope

    def eigenvalue_near(self, p: float, guess: complex, right: np.ndarray | None = None,
                        left: np.ndarray | None = None, steps: int = _TRACKING_STEPS):
        """The eigenvalue of ``A(p)`` next to ``guess`` (1/s), without an eigenvalue problem.

        Two-sided Rayleigh-quotient iteration from the vectors ``right`` and
        ``left`` (e.g. those of a nearby factor; transpose convention, ``left^T A =
        λ left^T``; default all ones): at most ``steps`` LU factorisations, stopping once the
        eigenvalue moves by less than 8 eps ||A(p)||_1. Returns the eigenvalue
        (1/s), its slope dλ/dp and the right and left vectors.
        """
        M = self.family.matrix(p)
        n = M.shape[0]
        ones = np.ones(n, dtype=complex)
        right = ones if right is None else right
        left = ones if left is None else left
        settled = 8 * np.finfo(float).eps * np.linalg.norm(M, 1)
        mu = guess
        for _ in range(steps):
            lu = scipy.linalg.lu_factor(M - mu * (1 + 4 * np.finfo(float).eps) * np.eye(n),
                                        check_finite=False)
            right = scipy.linalg.lu_solve(lu, right, check_finite=False)
            left = scipy.linalg.lu_solve(lu, left, trans=1, check_finite=False)
            right, left = right / np.linalg.norm(right), left / np.linalg.norm(left)
            quotient = complex((left @ M @ right) / (left @ right))
            moved, mu = abs(quotient - mu), quotient
            if moved <= settled:
                break
        slope = complex((left @ self.derivative(p) @ right) / (left @ right))
        return mu, slope, right, left


def _axis_crossing(ev: _Abscissa, a: float, b: float, fa: float, fb: float) -> AxisCrossing:
    """The crossing in the bracket [a, b] of the spectral abscissa (``fa``, ``fb``: its values).

    Newton on ``Re λ(p) = 0`` for the eigenvalue λ that crosses, i.e. on the
    factor of ``det(jωI - A(p))`` that vanishes there, with the exact eigenvalue
    slope. λ is the rightmost eigenvalue at the unstable end of the bracket and is
    followed from factor to factor by :meth:`_Abscissa.eigenvalue_near` (LU solves, no
    eigenvalue problem); steps stay inside the shrinking bracket (else bisection
    in log p) and stop below 1e-13 relative or, once ``Re λ`` is at rounding level,
    after one more step.
    One eigenvalue problem at the solution confirms that λ is the rightmost
    eigenvalue there; if it is not (two eigenvalues crossing within one grid step),
    :func:`_abscissa_crossing` solves on the abscissa itself.
    """
    unstable, stable = (a, b) if fa >= 0 else (b, a)
    (lam,) = ev.eigs(np.array([unstable]))
    crit, slope, right, left = ev.eigenvalue_near(unstable, complex(lam[np.argmax(lam.real)]),
                                                  steps=1)
    p = unstable
    noise = 64 * np.finfo(float).eps * np.linalg.norm(ev.family.matrix(unstable), 1)
    for _ in range(_NEWTON_MAX):
        if crit.real >= 0:
            unstable = p
        else:
            stable = p
        step = crit.real / slope.real if slope.real != 0 else math.inf
        lo, hi = sorted((unstable, stable))
        if abs(crit.real) <= noise:  # at rounding level: one last step, no more solves
            p = p - step if lo < p - step < hi else p
            break
        new = p - step if lo < p - step < hi else math.sqrt(lo * hi) if lo > 0 else 0.5 * (lo + hi)
        if abs(new - p) <= _NEWTON_RTOL * p:
            break
        crit, slope, right, left = ev.eigenvalue_near(new, crit + slope * (new - p), right, left)
        p = new
    (lam,) = ev.eigs(np.array([p]))
    top = complex(lam[np.argmax(lam.real)])
    if min(abs(top - crit), abs(top.conjugate() - crit)) > _SAME_EIGENVALUE * abs(crit) + noise:
        return _abscissa_crossing(ev, a, b, fa, fb)
    return AxisCrossing(float(p), abs(crit.imag), "stabilising" if fa >= 0 else "destabilising")


def _abscissa_crossing(ev: _Abscissa, a: float, b: float, fa: float, fb: float) -> AxisCrossing:
    """:func:`_axis_crossing` by Newton on the spectral abscissa itself (one eigenvalue
    problem per step): for a bracket in which the rightmost eigenvalue changes."""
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


class _Samples:
    """Evaluated stiffness factors of one :func:`neutral_stiffness` call, kept sorted.

    Per factor (dimensionless): the spectral abscissa (1/s), the largest
    eigenvalue modulus (1/s, the scale of :func:`design.locus._sign_changes`) and
    the flexible eigenvalues with ``Im >= 0`` (1/s), which :func:`_probe_dips` follows.
    """

    def __init__(self, ev: _Abscissa):
        self.ev = ev
        self.p, self.value, self.size, self.upper = [], [], [], []

    def add(self, ps) -> list[tuple[float, np.ndarray]]:
        """Evaluate the factors ``ps`` (one batched eigenvalue call) and insert them.

        Returns the abscissa (1/s) and the eigenvalues with ``Im >= 0`` (1/s) of each,
        in the order of ``ps``.
        """
        out = []
        for p, lam in zip(ps, self.ev.eigs(np.asarray(ps, dtype=float)), strict=True):
            i = int(np.searchsorted(self.p, p))
            value, upper = float(lam.real.max(initial=-np.inf)), lam[lam.imag >= 0]
            self.p.insert(i, float(p))
            self.value.insert(i, value)
            self.size.insert(i, float(np.abs(lam).max(initial=0.0)))
            self.upper.insert(i, upper)
            out.append((value, upper))
        return out

    def unstable(self, lo: float = 0.0) -> bool:
        """Whether a sample at a factor >= ``lo`` is unstable (abscissa >= 0)."""
        return any(v >= 0 for p, v in zip(self.p, self.value, strict=True) if p >= lo)


def _nearest(mu: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """For each eigenvalue of ``mu`` (1/s), the index of the nearest of ``lam``."""
    return np.argmin(np.abs(lam[:, None] - mu[None, :]), axis=0)


def _parabola(x0, x1, x2, y0, y1, y2):
    """Maximum of the parabola through ``(x_i, y_i)``, ``x0 < x1 < x2`` (arrays of y allowed).

    Returns the vertex abscissa, the vertex value and whether the vertex is a
    maximum inside ``(x0, x2)`` that is *suspect*: raised by its own height above the
    middle point, it reaches 0 (``2 top - y1 >= 0``).
    """
    h0, h1 = x1 - x0, x2 - x1
    slope0, slope1 = (y1 - y0) / h0, (y2 - y1) / h1
    a = (slope1 - slope0) / (h0 + h1)  # y = y1 + b (x - x1) + a (x - x1)^2
    b = slope0 + a * h0
    with np.errstate(divide="ignore", invalid="ignore"):  # a = 0: no maximum
        t = np.where(a < 0, -b / (2 * a), np.nan)
        top = y1 - b * b / (4 * a)
        suspect = (a < 0) & (-h0 < t) & (t < h1) & (2 * top >= y1)
    return x1 + t, top, suspect


def _probe_dips(samples: _Samples, centres) -> None:
    """Look for instability islands narrower than the sample spacing around ``centres``.

    A closed-loop eigenvalue can cross into the right half-plane and back
    between two stable samples (an interface mode whose damping dips where it
    couples with the loop). Around each stable sample k of ``centres`` whose
    neighbours are evaluated and stable, every eigenvalue μ (``Im >= 0``) is
    followed to its nearest eigenvalue at k-1 and k+1, and a parabola in log p is
    fitted to the three real parts. Where its maximum is suspect (:func:`_parabola`;
    of the eigenvalues that follow the same two neighbours, the highest only),
    the maximum is searched by successive parabolic interpolation on that
    eigenvalue (followed by nearest neighbour, keeping the three highest points)
    for as long as the parabola stays suspect, at most :data:`_DIP_STEPS` steps, all
    probes of one step in one batched eigenvalue call. Every probe becomes a
    sample; an unstable one ends its search (the sign change is then solved as any
    other). Islands with no such sampled trace stay undetected.
    """
    x = np.log(samples.p)
    searches = []  # [3 points (log p, Re) by log p, followed eigenvalue, next log p, scale]
    for k in centres:
        if not (0 < k < len(x) - 1) or max(samples.value[k - 1:k + 2]) >= 0:
            continue
        mu, below, above = samples.upper[k], samples.upper[k - 1], samples.upper[k + 1]
        i_lo, i_hi = _nearest(mu, below), _nearest(mu, above)
        fm, f0, fp = below[i_lo].real, mu.real, above[i_hi].real
        vertex, top, suspect = _parabola(x[k - 1], x[k], x[k + 1], fm, f0, fp)
        scale = 0.25 * min(x[k] - x[k - 1], x[k + 1] - x[k])
        best = {}  # eigenvalues of k that follow the same pair of neighbours: the highest top
        suspect &= np.abs(vertex - x[k]) > _DIP_XTOL * scale  # not the sample itself
        for j in np.flatnonzero(suspect):
            key = (i_lo[j], i_hi[j])
            if key not in best or top[j] > top[best[key]]:
                best[key] = j
        for j in sorted(best.values()):
            points = [(x[k - 1], fm[j]), (x[k], f0[j]), (x[k + 1], fp[j])]
            searches.append([points, mu[j], vertex[j], scale])
    for _ in range(_DIP_STEPS):
        if not searches:
            return
        active = []
        probed = samples.add(np.exp([s[2] for s in searches]))
        for (points, mu, xs, scale), (value, upper) in zip(searches, probed, strict=True):
            if value >= 0:
                continue
            mu = upper[_nearest(np.array([mu]), upper)[0]]
            points = sorted(sorted(points + [(xs, mu.real)], key=lambda q: -q[1])[:3])
            (x0, y0), (x1, y1), (x2, y2) = points
            vertex, _, suspect = _parabola(x0, x1, x2, y0, y1, y2)
            if suspect and min(abs(vertex - x1), abs(vertex - xs)) > _DIP_XTOL * scale:
                active.append([points, mu, float(vertex), scale])
        searches = active


def neutral_stiffness(family: StiffnessFamily | CallableFamily, p_lo: float, p_hi: float, *,
                      n_grid: int = 60, decay: float = 0.0,
                      complete: bool = True) -> NeutralStiffness:
    """Neutral-stability (or decay-rate ``decay``, 1/s) stiffness factor in ``[p_lo, p_hi]``.

    The spectral abscissa is sampled on a geometric grid (batched eigenvalue
    problems of the deflated family), the dips of the eigenvalues' real parts
    between stable grid points are probed for narrow islands of instability
    (:func:`_probe_dips`), and every sign change is solved directly by
    :func:`_axis_crossing` (Newton on the critical eigenvalue, to 1e-13 relative).
    An island whose eigenvalue leaves no dip on the samples can be missed.

    Parameters
    ----------
    family : StiffnessFamily or CallableFamily
        Closed-loop state matrix (1/s) against the stiffness factor (dimensionless).
    p_lo, p_hi : float
        Stiffness-factor range (dimensionless), ``0 < p_lo < p_hi``.
    n_grid : int, optional
        Geometric grid points.
    decay : float, optional
        Required decay rate (1/s); needs a :class:`StiffnessFamily` (it is deflated and
        shifted).
    complete : bool, optional
        False walks the grid down from ``p_hi`` in batches (each followed by its dip
        probes) and stops at the first unstable sample: only the topmost crossing,
        which decides ``factor``, is solved.

    Returns
    -------
    NeutralStiffness
        The factor (dimensionless), crossings (rad/s), unstable intervals and cost.

    Raises
    ------
    ValueError
        If ``decay`` is given with a :class:`CallableFamily`, or deflation fails
        (:meth:`StiffnessFamily.deflated`).
    """
    start = time.perf_counter()
    ev = _Abscissa(family, decay)
    grid = np.geomspace(p_lo, p_hi, n_grid)
    samples = _Samples(ev)
    batch = n_grid if complete else _DESCENT_BATCH
    hi = n_grid
    while hi > 0:
        lo = max(0, hi - batch)
        samples.add(grid[lo:hi])
        if samples.value[-1] >= 0:
            break
        # Centres whose triplet is complete now: the new points and the lowest old one.
        first = samples.p.index(float(grid[lo]))
        last = samples.p.index(float(grid[hi])) if hi < n_grid else len(samples.p) - 1
        _probe_dips(samples, range(first + (lo > 0), last + 1))
        if not complete and samples.unstable(grid[lo]):
            break
        hi = lo
    p, values = np.array(samples.p), np.array(samples.value)
    flips = np.flatnonzero(_sign_changes(values, np.array(samples.size)))
    if not complete:
        flips = flips[-1:]
    crossings = tuple(_axis_crossing(ev, p[i], p[i + 1], values[i], values[i + 1])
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

    Attributes
    ----------
    value : float
        Upper end of the final bracket (meets the limit; inf when even ``hi`` fails,
        ``lo`` when the whole range meets it), in the unit of x.
    bracket : (float, float)
        The final ``(fails, meets)`` pair (unit of x).
    samples : tuple of (float, float)
        Every ``(x, metric)`` evaluated, sweep first (units of x and of the metric).
    iterations : int
        Bisection steps.
    seconds : float
        Wall time (s).
    """

    value: float
    bracket: tuple[float, float]
    samples: tuple[tuple[float, float], ...]
    iterations: int
    seconds: float

    @property
    def evaluations(self) -> int:
        """Number of metric evaluations."""
        return len(self.samples)

    def to_dict(self) -> dict:
        """JSON-friendly summary: the fields and ``evaluations``.

        Returns
        -------
        dict
            ``value``, ``bracket``, ``samples`` (unit of x and of the metric),
            ``iterations``, ``evaluations`` and ``seconds`` (s).
        """
        return {"value": self.value, "bracket": list(self.bracket),
                "samples": [list(s) for s in self.samples], "iterations": self.iterations,
                "evaluations": self.evaluations, "seconds": self.seconds}


def sweep_and_bisect(metric: Callable[[float], float], limit: float, lo: float, hi: float, *,
                     n_grid: int = 12, rtol: float = 1e-6) -> ThresholdResult:
    """Geometric sweep of ``metric`` over ``[lo, hi]``, then bisection of the last failure.

    A point meets the requirement when ``metric(x) <= limit`` (NaN fails). The
    sweep finds the largest grid point that fails; geometric bisection between
    it and the next grid point narrows the bracket. The metric is assumed to meet
    the limit everywhere above the last failure (check the samples for monotonicity).

    Parameters
    ----------
    metric : callable
        x -> scalar metric (e.g. spectral abscissa in 1/s, peak pointing error in rad).
    limit : float
        Largest acceptable metric value (the metric's unit).
    lo, hi : float
        Range of x (e.g. a dimensionless stiffness factor), ``0 < lo < hi``.
    n_grid : int, optional
        Geometric sweep points.
    rtol : float, optional
        Bisection stops at a bracket ratio of ``1 + rtol`` (dimensionless).

    Returns
    -------
    ThresholdResult
        The threshold (unit of x), its bracket and every sample.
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
