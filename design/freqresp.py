"""Accurate SISO frequency responses of large, lightly damped state-space models.

:class:`SisoResponse` balances ``A`` (diagonal scaling only), reduces it once
to complex Schur form ``A = Z T Z^H`` (unitary, so backward stable) and then
solves ``(jω I - T) x = Z^H b`` by back substitution at every frequency. This
is the Hessenberg approach carried one step further: the triangular ``T``
shares all its off-diagonal entries across frequencies, so a whole grid is
solved with blocked matrix products in O(n² · n_ω) work and O(n · n_ω) memory,
and it stays exact for defective (rigid-body) eigenvalues where an
eigendecomposition would not.

:func:`frequency_grid` builds the default analysis grid: logarithmic over two
decades beyond the characteristic frequencies, plus points packed within a
few half-power bandwidths of every lightly damped pole and zero, so narrow
resonances and anti-resonances are never stepped over.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from arcsec.design.lti import abcd, rigid_tolerance

_BLOCK = 48  # rows per block of the blocked back substitution
# Offsets, in units of |Re(λ)|, of the grid points placed around a lightly damped root.
_CLUSTER_OFFSETS = np.array([-8, -4, -2, -1, -0.5, -0.25, 0, 0.25, 0.5, 1, 2, 4, 8])


def siso_abcd(sys, what: str = "this analysis"):
    """Return ``(A, B, C, D)`` of a SISO system, or raise ValueError naming its shape."""
    A, B, C, D = abcd(sys)
    if D.shape != (1, 1):
        raise ValueError(f"{what} needs a SISO system; got {D.shape[0]} output(s) "
                         f"x {D.shape[1]} input(s)")
    return A, B, C, D


class SisoResponse:
    """Frequency response ``G(jω) = C (jωI - A)^-1 B + D`` of a SISO system.

    Build once with a control.StateSpace or an ``(A, B, C, D)`` tuple, then
    call with an array of frequencies (rad/s) or use :meth:`at` for one
    frequency. :attr:`poles` are the eigenvalues of ``A`` (1/s) from the Schur
    form, :attr:`feedthrough` is ``D`` (the response at infinite frequency) and
    :attr:`origin_tol` the modulus (1/s) below which a pole counts as a zero eigenvalue.
    """

    def __init__(self, sys):
        A, B, C, D = siso_abcd(sys, "SisoResponse")
        _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
        T, Z = scipy.linalg.schur(A * scale[None, :] / scale[:, None], output="complex")
        self._T = T
        self._b = Z.conj().T @ (B[:, 0] / scale)
        self._c = (C[0] * scale) @ Z
        self._d = complex(D[0, 0])
        self._sys = (A, B, C, D)
        self.poles = np.diag(T).copy()
        self.feedthrough = float(D[0, 0])
        self.origin_tol = rigid_tolerance(A)

    def __call__(self, omega) -> np.ndarray:
        """Response at the frequencies ``omega`` (rad/s, any shape); complex array of that shape."""
        omega = np.asarray(omega, dtype=float)
        s = 1j * omega.ravel()
        n = self._T.shape[0]
        x = np.empty((n, s.size), dtype=complex)
        for hi in range(n, 0, -_BLOCK):
            lo = max(0, hi - _BLOCK)
            rhs = self._b[lo:hi, None] + self._T[lo:hi, hi:] @ x[hi:]
            for k in range(hi - 1, lo - 1, -1):
                x[k] = (rhs[k - lo] + self._T[k, k + 1:hi] @ x[k + 1:hi]) / (s - self._T[k, k])
        return (self._c @ x + self._d).reshape(omega.shape)

    def at(self, omega: float) -> complex:
        """Response at one frequency ``omega`` (rad/s), by one triangular solve."""
        m = -self._T
        m[np.diag_indices_from(m)] += 1j * omega
        x = scipy.linalg.solve_triangular(m, self._b, check_finite=False)
        return complex(self._c @ x + self._d)

    @property
    def pole_at_origin(self) -> bool:
        """True when ``A`` is singular to working precision (σ_min <= 1e-10 σ_max)."""
        sv = np.linalg.svd(self._T, compute_uv=False)
        return bool(sv.size and sv[-1] <= 1e-10 * sv[0])

    def default_grid(self, *extra_roots, n_log: int = 2000) -> np.ndarray:
        """:func:`frequency_grid` (rad/s) for these poles, the zeros and ``extra_roots`` (1/s)."""
        return frequency_grid(self.poles, transmission_zeros(self._sys), *extra_roots,
                              n_log=n_log, origin_tol=self.origin_tol)


def transmission_zeros(sys) -> np.ndarray:
    """Finite zeros of a SISO system (1/s): finite eigenvalues of the Rosenbrock pencil (QZ)."""
    A, B, C, D = siso_abcd(sys, "transmission_zeros")
    n = A.shape[0]
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    M = np.block([[A * scale[None, :] / scale[:, None], B / scale[:, None]],
                  [C * scale[None, :], D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eigvals(M, N, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-10 * np.abs(alpha)
    return alpha[finite] / beta[finite]


def frequency_grid(*root_sets, n_log: int = 2000, decades: float = 2.0,
                   damping_limit: float = 0.3, origin_tol: float = 0.0) -> np.ndarray:
    """Sorted frequency grid (rad/s) resolving the given poles and zeros (1/s).

    ``n_log`` points are spaced logarithmically from ``decades`` below the
    smallest to ``decades`` above the largest root modulus (roots with modulus
    <= ``origin_tol`` are ignored; 0.01..100 rad/s when none is left). Around every
    root with ``Im > 0`` and damping ratio below ``damping_limit``, 13 more
    points sit at ``Im(λ) + t |Re(λ)|`` for t in ±{0, 1/4, 1/2, 1, 2, 4, 8}.
    """
    roots = np.concatenate([np.ravel(np.asarray(r, dtype=complex)) for r in root_sets]
                           or [np.zeros(0, complex)])
    roots = roots[np.isfinite(roots) & (np.abs(roots) > origin_tol)]
    if roots.size:
        mod = np.abs(roots)
        lo, hi = mod.min() / 10**decades, mod.max() * 10**decades
    else:
        lo, hi = 1e-2, 1e2
    grid = [np.geomspace(lo, hi, n_log)]
    light = roots[(roots.imag > 0) & (-roots.real < damping_limit * np.abs(roots))]
    if light.size:
        width = np.maximum(np.abs(light.real), 1e-9 * np.abs(light))
        pts = light.imag[:, None] + width[:, None] * _CLUSTER_OFFSETS[None, :]
        grid.append(pts[(pts >= lo) & (pts <= hi)])
    return np.unique(np.concatenate(grid))
