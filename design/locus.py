"""Root loci and parameter loci from state-space eigenvalues, never from polynomials.

* :func:`root_locus` traces the closed-loop poles of ``k·L`` under negative
  feedback, the eigenvalues of ``A - k B (I + k D)^-1 C``, with adaptive gain
  steps and Hungarian branch matching between consecutive gains. The family
  is rank one in the gain, so it is reduced to Hessenberg form once
  (:class:`design.hessenberg.RankOneFamily`) and each gain costs one
  Hessenberg QR.
* :func:`parameter_locus` does the same for any ``A(p)`` (a callable or an
  affine pair ``(A0, A1)`` meaning ``A0 + p A1``), e.g. poles against an
  interface stiffness.
* :func:`imaginary_axis_crossings` finds every parameter value in a range where
  the spectral abscissa (rigid modes discounted) changes sign, refined by
  Brent's method; :func:`gain_crossings` is the gain case.

Eigenvalues are in 1/s (rad/s for imaginary parts); the parameter keeps the
caller's unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import scipy.optimize

from arcsec.design.hessenberg import RankOneFamily
from arcsec.design.lti import flexible_eigenvalues, rigid_tolerance, siso_abcd, spectral_abscissa

_TINY = np.finfo(float).tiny


def closed_loop_matrix(A, B, C, D, gain: float = 1.0) -> np.ndarray:
    """State matrix ``A - k B (I + k D)^-1 C`` of the loop ``k·(A, B, C, D)`` closed by -I.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        Loop transfer matrices (A in 1/s; B, C, D in the loop's input and output units).
    gain : float, optional
        Loop gain k (dimensionless multiplier of ``L``).

    Returns
    -------
    numpy.ndarray
        Closed-loop state matrix (1/s), the shape of ``A``.

    Raises
    ------
    ValueError
        If ``I + k D`` is singular (condition number above 1e12): the loop is ill-posed.
    """
    D = np.atleast_2d(D)
    M = np.eye(D.shape[0]) + gain * D
    if np.linalg.cond(M) > 1e12:
        raise ValueError(f"the feedback loop is ill-posed at gain {gain:g}: I + k D is singular")
    return A - gain * B @ np.linalg.solve(M, C)


@dataclass(frozen=True)
class AxisCrossing:
    """A pole crossing the imaginary axis at ``parameter`` and ``freq_rad_s`` (>= 0).

    Attributes
    ----------
    parameter : float
        Parameter value of the crossing (the caller's unit; a loop gain for
        :func:`gain_crossings`).
    freq_rad_s : float
        Imaginary part of the crossing pole (rad/s, >= 0).
    direction : str
        "destabilising" (into the right half-plane) or "stabilising" as the parameter
        increases.
    """

    parameter: float
    freq_rad_s: float
    direction: str

    @property
    def freq_hz(self) -> float:
        """Crossing frequency (Hz)."""
        return self.freq_rad_s / (2 * math.pi)

    def to_dict(self) -> dict:
        """JSON-friendly: the fields and ``freq_hz`` (Hz).

        Returns
        -------
        dict
            ``{"parameter": caller's unit, "freq_rad_s": rad/s, "freq_hz": Hz,
            "direction": str}``.
        """
        return {"parameter": float(self.parameter), "freq_rad_s": float(self.freq_rad_s),
                "freq_hz": self.freq_hz, "direction": self.direction}


def _direction(before: float, after: float) -> str:
    return "destabilising" if after > before else "stabilising"


def _matrix_function(A_of_p) -> Callable[[float], np.ndarray]:
    if callable(A_of_p):
        return lambda p: np.asarray(A_of_p(p))
    if isinstance(A_of_p, tuple | list) and len(A_of_p) == 2:
        A0, A1 = (np.asarray(m, dtype=float) for m in A_of_p)
        if A0.shape != A1.shape or A0.ndim != 2 or A0.shape[0] != A0.shape[1]:
            raise ValueError(f"affine pair needs two equal square matrices, got {A0.shape} "
                             f"and {A1.shape}")
        return lambda p: A0 + p * A1
    raise TypeError("A_of_p must be a callable p -> A or an affine pair (A0, A1)")


def _match(previous: np.ndarray, current: np.ndarray) -> np.ndarray:
    """``current`` reordered so that entry i continues branch i of ``previous`` (min Σ|Δλ|)."""
    _, cols = scipy.optimize.linear_sum_assignment(np.abs(previous[:, None] - current[None, :]))
    return current[cols]


def _step_is_small(previous: np.ndarray, matched: np.ndarray, max_step_rad: float) -> bool:
    """Every branch moved at most ``max_step_rad`` times its distance from the origin
    and at most half the distance to the nearest other pole (so matching is unambiguous)."""
    move = np.abs(matched - previous)
    size = np.maximum(np.abs(previous), np.abs(matched))
    floor = 1e-9 * max(float(size.max(initial=0.0)), 1.0)
    dist = np.abs(matched[:, None] - matched[None, :])
    np.fill_diagonal(dist, np.inf)
    gap = dist.min(axis=1, initial=np.inf)
    unmoved = move <= 1e-3 * floor
    small = (move <= max_step_rad * np.maximum(size, floor)) & (move <= 0.5 * gap)
    return bool(np.all(unmoved | small))


def _flexible_eigs(matrix: np.ndarray, n_rigid: int) -> np.ndarray:
    return flexible_eigenvalues(np.linalg.eigvals(matrix), n_rigid, matrix)


def _sign_changes(real: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Mask of steps i -> i+1 where ``real`` changes sign along axis 0.

    A change only counts when one end is off the axis by more than 1e-10 times
    ``size`` (the largest eigenvalue modulus), so undamped modes whose real
    parts are rounding noise do not produce crossings.
    """
    right = real > 0
    off_axis = np.abs(real) > 1e-10 * size
    return (right[:-1] != right[1:]) & (off_axis[:-1] | off_axis[1:])


@dataclass(frozen=True, eq=False)
class ParameterLocus:
    """Eigenvalues of ``A(p)`` over sorted parameters, branch-ordered.

    Attributes
    ----------
    parameters : numpy.ndarray
        Sorted parameter values (the caller's unit), shape (n,).
    poles : numpy.ndarray of complex
        Eigenvalues (1/s), shape (n, m), column j one continuous branch;
        m = n_states - n_rigid (rigid eigenvalues dropped).
    n_rigid : int
        Eigenvalues at the origin dropped at every parameter.
    resolved : bool
        False when adaptive refinement hit its point budget.
    matrix_at : callable
        p -> ``A(p)`` (1/s).
    eigs_at : callable or None
        p -> the kept eigenvalues (1/s), when faster than ``eigvals(matrix_at(p))``.
    """

    parameters: np.ndarray
    poles: np.ndarray
    n_rigid: int
    resolved: bool
    matrix_at: Callable[[float], np.ndarray] = field(repr=False)
    eigs_at: Callable[[float], np.ndarray] | None = field(default=None, repr=False)
    parameter_name: ClassVar[str] = "parameter"

    def _eigs(self, p: float) -> np.ndarray:
        if self.eigs_at is not None:
            return self.eigs_at(p)
        return _flexible_eigs(self.matrix_at(p), self.n_rigid)

    def at(self, p: float) -> np.ndarray:
        """Eigenvalues at ``p`` (computed exactly), ordered like the branches nearest ``p``.

        Parameters
        ----------
        p : float
            Parameter value (the caller's unit).

        Returns
        -------
        numpy.ndarray of complex
            The m kept eigenvalues (1/s), branch-ordered.
        """
        nearest = int(np.argmin(np.abs(self.parameters - p)))
        return _match(self.poles[nearest], self._eigs(p))

    def crossings(self) -> list[AxisCrossing]:
        """Every imaginary-axis crossing of a branch, refined to 1e-12 relative in p.

        Of a complex-conjugate pair only the branch in the upper half-plane is
        reported; a real pole crossing through the origin reports frequency 0.

        Returns
        -------
        list of AxisCrossing
            The crossings (parameter in the caller's unit, frequency in rad/s), sorted by
            parameter.
        """
        out = []
        size = np.abs(self.poles).max(axis=1, keepdims=True, initial=0.0)
        for i, j in zip(*np.nonzero(_sign_changes(self.poles.real, size)), strict=True):
            a, b = self.parameters[i], self.parameters[i + 1]
            za, zb = self.poles[i, j], self.poles[i + 1, j]
            if za.imag + zb.imag < 0:
                continue

            def branch(p, a=a, b=b, za=za, zb=zb):
                guess = za + (zb - za) * (p - a) / (b - a)
                eigs = self._eigs(p)
                return eigs[np.argmin(np.abs(eigs - guess))]

            p_star = scipy.optimize.brentq(lambda p: branch(p).real, a, b,
                                           xtol=_TINY, rtol=1e-12)
            out.append(AxisCrossing(float(p_star), abs(branch(p_star).imag),
                                    _direction(za.real, zb.real)))
        return sorted(out, key=lambda c: c.parameter)

    def to_dict(self) -> dict:
        """JSON-friendly: parameter values and branch-ordered poles as [re, im] pairs.

        Returns
        -------
        dict
            ``{"<parameter_name>s": list, "poles": [[[re, im], ...], ...] (1/s),
            "n_rigid": int, "resolved": bool}``.
        """
        return {self.parameter_name + "s": self.parameters.tolist(),
                "poles": np.stack([self.poles.real, self.poles.imag], axis=-1).tolist(),
                "n_rigid": int(self.n_rigid), "resolved": bool(self.resolved)}


@dataclass(frozen=True, eq=False)
class RootLocus(ParameterLocus):
    """Closed-loop poles of ``k·L`` under negative feedback; ``gains`` are the parameters."""

    parameter_name: ClassVar[str] = "gain"

    @property
    def gains(self) -> np.ndarray:
        """Loop gains k (dimensionless), the :attr:`parameters`."""
        return self.parameters


def _midpoint(a: float, b: float) -> float:
    return math.sqrt(a * b) if a > 0 and b > 0 else 0.5 * (a + b)


def _trace(eigs, params, max_step_deg: float | None, max_points: int):
    """Eigenvalues ``eigs(p)`` over ``params``, bisecting intervals where a branch moves too far.

    Returns (parameters, branch-ordered poles, resolved).
    """
    params = np.unique(np.asarray(params, dtype=float))
    if params.size < 2:
        raise ValueError("a locus needs at least two distinct parameter values")

    points = [(p, eigs(p)) for p in params]
    resolved = True
    if max_step_deg is not None:
        max_step = math.radians(max_step_deg)
        stack = list(zip(points[:-1], points[1:], strict=True))[::-1]
        points = [points[0]]
        while stack:
            (pa, ea), (pb, eb) = stack.pop()
            # Poles colliding (break-away points) keep failing the test: stop at 1e-9 relative.
            if (_step_is_small(ea, _match(ea, eb), max_step)
                    or pb - pa <= 1e-9 * max(abs(pa), abs(pb))):
                points.append((pb, eb))
            elif len(points) + len(stack) >= max_points:
                resolved = False
                points.append((pb, eb))
            else:
                pm = _midpoint(pa, pb)
                stack += [((pm, eigs(pm)), (pb, eb))]
                stack.append(((pa, ea), stack[-1][0]))
    poles = [points[0][1]]
    for _, e in points[1:]:
        poles.append(_match(poles[-1], e))
    return np.array([p for p, _ in points]), np.array(poles), resolved


def parameter_locus(A_of_p, p_values, *, n_rigid: int = 0, max_step_deg: float | None = None,
                    max_points: int = 5000) -> ParameterLocus:
    """Branch-matched eigenvalues of ``A(p)`` at ``p_values``.

    Parameters
    ----------
    A_of_p : callable or tuple of numpy.ndarray
        A callable p -> A (1/s), or an affine pair ``(A0, A1)`` for ``A0 + p A1``
        (1/s, and 1/s per parameter unit).
    p_values : array_like of float
        Parameter values (the caller's unit), at least two distinct; sorted and deduplicated.
    n_rigid : int, optional
        Eigenvalues at the origin to drop at every parameter.
    max_step_deg : float, optional
        When set, intervals are bisected until no branch moves more than this angle
        (degrees, as seen from the origin) per step.
    max_points : int, optional
        Budget of parameter values for the bisection.

    Returns
    -------
    ParameterLocus
        Parameters and branch-ordered eigenvalues (1/s).

    Raises
    ------
    ValueError
        If ``n_rigid`` is negative, fewer than two distinct parameters are given, or an
        affine pair's matrices are not equal square matrices.
    TypeError
        If ``A_of_p`` is neither a callable nor a pair.
    """
    if n_rigid < 0:
        raise ValueError(f"n_rigid must be >= 0, got {n_rigid}")
    matrix_at = _matrix_function(A_of_p)
    params, poles, resolved = _trace(lambda p: _flexible_eigs(matrix_at(p), n_rigid), p_values,
                                     max_step_deg, max_points)
    return ParameterLocus(params, poles, n_rigid, resolved, matrix_at)


def root_locus(L, gains=None, *, k_min: float | None = None, k_max: float | None = None,
               n_rigid: int = 0, max_step_deg: float | None = 2.0, n_initial: int = 100,
               max_gains: int = 5000) -> RootLocus:
    """Closed-loop poles of the SISO loop ``k·L`` (negative feedback) over gains k.

    Every step in which some pole moves more than ``max_step_deg`` as seen from the
    origin or more than half-way to its nearest neighbour is bisected geometrically.

    Parameters
    ----------
    L : control.StateSpace or tuple of array_like
        SISO loop transfer or its ``(A, B, C, D)`` (A in 1/s).
    gains : array_like of float, optional
        Starting gains (dimensionless); default ``n_initial`` geometrically spaced gains
        in ``[k_min, k_max]``.
    k_min, k_max : float, optional
        Gain range (dimensionless, ``0 < k_min < k_max``), needed without ``gains``.
    n_rigid : int, optional
        Closed-loop eigenvalues at the origin to drop.
    max_step_deg : float or None, optional
        Largest pole move per step (degrees, seen from the origin); None keeps exactly
        the starting gains.
    n_initial : int, optional
        Number of starting gains in ``[k_min, k_max]``.
    max_gains : int, optional
        Most gains used.

    Returns
    -------
    RootLocus
        Gains and branch-ordered closed-loop poles (1/s).

    Raises
    ------
    ValueError
        If neither ``gains`` nor a valid ``[k_min, k_max]`` is given, ``n_rigid`` is
        negative, or the loop is ill-posed (``1 + k D = 0``) at a traced gain.
    """
    A, B, C, D = siso_abcd(L, "root_locus")
    if gains is None:
        if k_min is None or k_max is None or not 0 < k_min < k_max:
            raise ValueError("give gains, or 0 < k_min < k_max for a geometric gain range")
        gains = np.geomspace(k_min, k_max, n_initial)

    if n_rigid < 0:
        raise ValueError(f"n_rigid must be >= 0, got {n_rigid}")
    family = RankOneFamily(A, B[:, 0], -C[0])
    d = float(D[0, 0])

    def matrix_at(k):
        return closed_loop_matrix(A, B, C, D, k)

    def eigs_at(k):
        if 1 + k * d == 0:
            raise ValueError(f"the feedback loop is ill-posed at gain {k:g}: I + k D is singular")
        lam = family.eigvals(k / (1 + k * d))
        if not n_rigid:
            return lam
        return flexible_eigenvalues(lam, n_rigid, tol=rigid_tolerance(matrix_at(k)))

    params, poles, resolved = _trace(eigs_at, gains, max_step_deg, max_gains)
    return RootLocus(params, poles, n_rigid, resolved, matrix_at, eigs_at)


def imaginary_axis_crossings(A_of_p, p_lo: float, p_hi: float, *, n_rigid: int = 0,
                             n_grid: int = 200, rtol: float = 1e-9) -> list[AxisCrossing]:
    """Parameters in ``[p_lo, p_hi]`` where the spectral abscissa of ``A(p)`` crosses zero.

    The abscissa (largest real part, rigid eigenvalues discounted) is scanned on a
    grid and each sign change is refined by Brent's method. Two crossings within
    one grid step are missed, and so are sign changes of rounding size (undamped
    modes sitting on the axis).

    Parameters
    ----------
    A_of_p : callable or tuple of numpy.ndarray
        A callable p -> A (1/s), or an affine pair ``(A0, A1)`` for ``A0 + p A1``
        (1/s, and 1/s per parameter unit).
    p_lo, p_hi : float
        Parameter range (the caller's unit), ``p_lo < p_hi``.
    n_rigid : int, optional
        Eigenvalues at the origin to discount.
    n_grid : int, optional
        Scan points, geometric when ``0 < p_lo`` and ``p_hi / p_lo >= 10``, else linear.
    rtol : float, optional
        Relative tolerance in p of the refined crossings (dimensionless).

    Returns
    -------
    list of AxisCrossing
        Each crossing's parameter, the frequency (rad/s) of the critical eigenvalue and
        whether increasing p stabilises or destabilises, by increasing parameter.

    Raises
    ------
    ValueError
        If ``p_lo >= p_hi`` or an affine pair's matrices are not equal square matrices.
    TypeError
        If ``A_of_p`` is neither a callable nor a pair.
    """
    if not p_lo < p_hi:
        raise ValueError(f"need p_lo < p_hi, got {p_lo}, {p_hi}")
    matrix_at = _matrix_function(A_of_p)

    def abscissa(p):
        return spectral_abscissa(matrix_at(p), n_rigid)

    geometric = p_lo > 0 and p_hi / p_lo >= 10
    grid = np.geomspace(p_lo, p_hi, n_grid) if geometric else np.linspace(p_lo, p_hi, n_grid)
    scans = [_flexible_eigs(matrix_at(p), n_rigid) for p in grid]
    values = np.array([lam.real.max(initial=-np.inf) for lam in scans])
    size = np.array([np.abs(lam).max(initial=0.0) for lam in scans])
    out = []
    for i in np.flatnonzero(_sign_changes(values, size)):
        p_star = scipy.optimize.brentq(abscissa, grid[i], grid[i + 1], xtol=_TINY, rtol=rtol)
        eigs = _flexible_eigs(matrix_at(p_star), n_rigid)
        critical = eigs[np.argmax(eigs.real)]
        out.append(AxisCrossing(float(p_star), abs(float(critical.imag)),
                                _direction(values[i], values[i + 1])))
    return out


def gain_crossings(L, k_lo: float, k_hi: float, *, n_rigid: int = 0,
                   **kwargs) -> list[AxisCrossing]:
    """Loop gains k in ``[k_lo, k_hi]`` where the closed loop of ``k·L`` gains or loses stability.

    Parameters
    ----------
    L : control.StateSpace or tuple of array_like
        SISO loop transfer or its ``(A, B, C, D)`` (A in 1/s).
    k_lo, k_hi : float
        Gain range (dimensionless), ``k_lo < k_hi``.
    n_rigid : int, optional
        Closed-loop eigenvalues at the origin to discount.
    **kwargs
        ``n_grid`` and ``rtol`` of :func:`imaginary_axis_crossings`.

    Returns
    -------
    list of AxisCrossing
        As :func:`imaginary_axis_crossings`, the parameter being the gain k.
    """
    A, B, C, D = siso_abcd(L, "gain_crossings")
    return imaginary_axis_crossings(lambda k: closed_loop_matrix(A, B, C, D, k), k_lo, k_hi,
                                    n_rigid=n_rigid, **kwargs)
