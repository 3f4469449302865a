"""Finite transmission zeros of a SISO state-space system.

The zeros of ``G(s) = c (sI - A)^-1 b + d`` are the finite eigenvalues of the
Rosenbrock pencil ``[[A - sI, b], [c, d]]``. :func:`transmission_zeros` removes
the infinite ones first, by the orthogonal single-input deflation of
Emami-Naeini & Van Dooren ("Computation of zeros of linear multivariable
systems", Automatica 1982): while ``d`` is zero, a Householder reflection ``H``
with ``H b = β e_n`` turns the pencil into one whose input column is ``β e_n``,
and expanding its determinant along that column leaves the pencil of the
(n-1)-state system ``(A11, a12, c1, c2)`` of ``H A H`` and ``c H``, with the same
zeros (one infinite zero fewer). Once ``d`` is clearly nonzero the zeros are the
eigenvalues of ``A - b c / d``, one standard eigenvalue problem instead of the
generalised (QZ) one of the whole pencil, which costs about twice as much. Where
``d`` is neither at rounding level nor large enough for that division to be
accurate, the reduced pencil is solved by QZ. Zeros of modulus 1e10 rad/s or more
are dropped as numerically infinite.

The zeros agree with QZ on the whole (balanced) pencil to 1e-10 relative on random
systems and to 4e-10 at worst on the 200-state flexible benchmark loop (tested). At
relative degree 3 and more QZ splits the Jordan block of the infinite eigenvalues by
about sqrt(eps) and reports spurious finite zeros (near 1e8 rad/s on random
22-state systems); the deflation removes the infinite zeros exactly.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from arcsec.design.balance import balance
from arcsec.design.lti import siso_abcd

#: Zeros at or beyond this modulus (rad/s) count as infinite.
ZERO_LIMIT = 1e10
#: ``|d|`` at most this many rounding units of ``|c|`` is a zero feedthrough (deflated).
_ROUNDING_UNITS = 64
#: ``|d| >= _DIVISION_RATIO |b| |c| / ||A||`` keeps the rounding error of ``A - b c / d``
#: (about ``eps |b| |c| / |d|``) within 1e-8 of ``||A||``; below it, QZ solves the pencil.
_DIVISION_RATIO = 1e-8


def _deflate(a: np.ndarray, b: np.ndarray, c: np.ndarray):
    """The (n-1)-state ``(A11, a12, c1, c2)`` of ``H a H``, ``c H`` with ``H b = β e_n``."""
    v = b.copy()
    v[-1] += np.copysign(np.linalg.norm(b), b[-1])
    v /= np.linalg.norm(v)
    a = a - 2.0 * np.outer(v, v @ a)
    a = a - 2.0 * np.outer(a @ v, v)
    c = c - 2.0 * (c @ v) * v
    return a[:-1, :-1], a[:-1, -1].copy(), c[:-1], float(c[-1])


def _pencil_zeros(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> np.ndarray:
    """Finite eigenvalues of ``[[a - sI, b], [c, d]]`` by QZ."""
    n = a.shape[0]
    M = np.block([[a, b[:, None]], [c[None, :], np.array([[d]])]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eigvals(M, N, homogeneous_eigvals=True)
    finite = np.abs(beta) > np.abs(alpha) / ZERO_LIMIT
    return alpha[finite] / beta[finite]


def transmission_zeros(sys) -> np.ndarray:
    """Finite transmission zeros (1/s) of a SISO system: eigenvalues of its Rosenbrock pencil.

    ``A`` is balanced (diagonal scaling), the infinite zeros are deflated and the
    rest solved as one standard eigenvalue problem (QZ where the feedthrough left is
    ambiguous); see the module docstring.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        SISO system or its ``(A, B, C, D)`` (A in 1/s).

    Returns
    -------
    numpy.ndarray of complex
        The zeros of modulus below :data:`ZERO_LIMIT` (1/s); none when ``G`` is
        identically zero.

    Raises
    ------
    ValueError
        If the system is not SISO.
    """
    A, B, C, D = siso_abcd(sys, "transmission_zeros")
    a, scale = balance(A)
    b, c, d = B[:, 0] / scale, C[0] * scale, float(D[0, 0])
    eps = np.finfo(float).eps
    while True:
        size_b, size_c = np.linalg.norm(b), np.linalg.norm(c)
        if abs(d) > _ROUNDING_UNITS * eps * size_c:
            if abs(d) * np.linalg.norm(a, 1) < _DIVISION_RATIO * size_b * size_c:
                zeros = _pencil_zeros(a, b, c, d)
            else:
                zeros = np.linalg.eigvals(a - np.outer(b / d, c)).astype(complex)
            return zeros[np.abs(zeros) < ZERO_LIMIT]
        if size_b == 0.0:  # G is identically zero (or no state is left): no finite zeros
            return np.zeros(0, dtype=complex)
        a, b, c, d = _deflate(a, b, c)
