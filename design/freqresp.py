"""Exact SISO frequency responses of large, lightly damped state-space models.

:class:`SisoResponse` balances ``A`` (diagonal scaling only), reduces it once
to complex Schur form ``A = Z T Z^H`` (unitary, so backward stable) and then
solves ``(jω I - T) x = Z^H b`` by back substitution at every frequency. This
is the Hessenberg approach carried one step further: the triangular ``T``
shares all its off-diagonal entries across frequencies, so a whole grid is
solved with blocked matrix products in O(n² · n_ω) work and O(n · n_ω) memory,
and it stays exact for defective (rigid-body) eigenvalues where an
eigendecomposition would not. The unitary reduction is only normwise
backward stable (error ``eps·||A||``, which near a slow lightly damped mode
of a model with fast modes is 1e-9..1e-8 relative), so every returned value
is corrected by iterative refinement against the original ``A``: the
residual ``B - (jωI - A) x`` uses ``A`` itself and the correction is solved in
Schur form. Fixed-precision refinement converges to the solution with a
componentwise small residual, the accuracy of an LU solve of the original
system (Skeel 1980; Higham, *Accuracy and Stability*, §12.2).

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
#: Iterative-refinement steps against the original matrices (one suffices in fixed precision
#: to reach componentwise backward stability when the Schur solve is accurate to a few digits).
_REFINEMENT_STEPS = 1
_ZTRTRS = scipy.linalg.lapack.ztrtrs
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
    frequency. Both are *exact*: the Schur-form solution is corrected by
    iterative refinement against the original matrices (the residual
    ``B - (jωI - A) x`` is formed with ``A`` itself, the correction solved in
    Schur form), which gives the componentwise accuracy of an LU solve of
    ``(jωI - A) x = B`` near every mode, where the unitary reduction alone
    loses digits to ``eps·||A||`` (1e-9..1e-8 relative near low-frequency
    modes of stiff flexible models). :meth:`scan` is the unrefined blocked
    solve, for locating crossings on a dense grid before they are refined.
    :attr:`poles` are the eigenvalues of ``A`` (1/s) from the Schur form,
    :attr:`feedthrough` is ``D`` (the response at infinite frequency) and
    :attr:`origin_tol` the modulus (1/s) below which a pole counts as a zero eigenvalue.
    """

    def __init__(self, sys):
        A, B, C, D = siso_abcd(sys, "SisoResponse")
        _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
        T, Z = scipy.linalg.schur(A * scale[None, :] / scale[:, None], output="complex")
        self._T = T
        self._to_x = Z * scale[:, None]                            # x = S Z y
        self._to_y = np.ascontiguousarray(Z.conj().T / scale[None, :])  # y = Z^H S^-1 x
        self._A = A
        self._Ac = A.astype(complex)
        self._bx = B[:, 0].astype(complex)
        self._cx = C[0].astype(complex)
        self._b = self._to_y @ B[:, 0]
        self._c = (C[0] * scale) @ Z
        self._d = complex(D[0, 0])
        self._sys = (A, B, C, D)
        self._work = np.asfortranarray(-T)  # -T with jω on the diagonal, reused by at()
        self._diag = np.diag(T).copy()
        self._idx = np.arange(T.shape[0])
        self.poles = self._diag.copy()
        self.feedthrough = float(D[0, 0])
        self.origin_tol = rigid_tolerance(A)
        self._singular = None

    def _triangular(self, rhs: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``(s_j I - T)^-1 rhs[:, j]`` for every column j, by blocked back substitution."""
        n = self._T.shape[0]
        x = np.empty((n, s.size), dtype=complex)
        for hi in range(n, 0, -_BLOCK):
            lo = max(0, hi - _BLOCK)
            r = rhs[lo:hi] + self._T[lo:hi, hi:] @ x[hi:]
            for k in range(hi - 1, lo - 1, -1):
                x[k] = (r[k - lo] + self._T[k, k + 1:hi] @ x[k + 1:hi]) / (s - self._T[k, k])
        return x

    def _residual(self, x: np.ndarray, s) -> np.ndarray:
        """``B - (sI - A) x`` in the original coordinates (columns of ``x``, one per s)."""
        if x.ndim == 1:
            return self._bx - s * x + self._Ac @ x
        return (self._bx[:, None] - x * s) + (self._A @ x.real + 1j * (self._A @ x.imag))

    def scan(self, omega) -> np.ndarray:
        """Unrefined response at ``omega`` (rad/s): Schur-form solve only, relative error
        up to about ``eps·||A||/|jω - λ|`` near a pole λ. For locating crossings and peaks."""
        omega = np.asarray(omega, dtype=float)
        s = 1j * omega.ravel()
        x = self._triangular(np.broadcast_to(self._b[:, None], (self._b.size, s.size)), s)
        return (self._c @ x + self._d).reshape(omega.shape)

    def __call__(self, omega) -> np.ndarray:
        """Exact response at the frequencies ``omega`` (rad/s, any shape); complex array."""
        omega = np.asarray(omega, dtype=float)
        s = 1j * omega.ravel()
        y = self._triangular(np.broadcast_to(self._b[:, None], (self._b.size, s.size)), s)
        x = self._to_x @ y
        for _ in range(_REFINEMENT_STEPS - 1):
            x += self._to_x @ self._triangular(self._to_y @ self._residual(x, s), s)
        # The last correction enters only the output: C (x + S Z dy) = C x + c_schur dy.
        dy = self._triangular(self._to_y @ self._residual(x, s), s)
        return (self._cx @ x + self._c @ dy + self._d).reshape(omega.shape)

    def _solve(self, s: complex, rhs: np.ndarray) -> np.ndarray:
        """``(sI - T)^-1 rhs`` by one LAPACK triangular solve (one frequency)."""
        self._work[self._idx, self._idx] = s - self._diag
        x, info = _ZTRTRS(self._work, rhs)
        return x if info == 0 else np.full_like(rhs, complex(np.inf, 0.0))  # s is a pole

    def state(self, omega: float) -> np.ndarray:
        """Exact ``(jωI - A)^-1 B`` (original coordinates) at one frequency ``omega`` (rad/s)."""
        s = 1j * float(omega)
        x = self._to_x @ self._solve(s, self._b)
        for _ in range(_REFINEMENT_STEPS):
            x += self._to_x @ self._solve(s, self._to_y @ self._residual(x, s))
        return x

    def at(self, omega: float) -> complex:
        """Exact response at one frequency ``omega`` (rad/s)."""
        return complex(self._cx @ self.state(omega) + self._d)

    def with_slope(self, omega: float) -> tuple[complex, complex]:
        """Exact ``G(jω)`` and its derivative ``dG/dω = -j C (jωI - A)^-2 B`` (s) at ``omega``.

        The derivative comes from the Schur form alone (it only steers Newton steps).
        """
        s = 1j * float(omega)
        y = self._solve(s, self._b)
        dy = self._solve(s, y)
        return self.at(omega), complex(-1j * (self._c @ dy))

    @property
    def pole_at_origin(self) -> bool:
        """True when ``A`` is singular to working precision (σ_min <= 1e-10 σ_max)."""
        if self._singular is None:
            sv = np.linalg.svd(self._T, compute_uv=False)
            self._singular = bool(sv.size and sv[-1] <= 1e-10 * sv[0])
        return self._singular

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
