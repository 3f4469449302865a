"""Exact SISO frequency responses of large, lightly damped state-space models.

:class:`SisoResponse` balances ``A`` (diagonal scaling only), reduces it once
to complex Schur form ``A = Z T Z^H`` (unitary, so backward stable; from the real
Schur form, :func:`design.schur.complex_schur`) and then
splits the triangular ``T`` into a block-diagonal form ``T = Y D Y^-1``
(Bavely & Stewart, "An algorithm for computing reducing subspaces by block
diagonalization", SIAM J. Numer. Anal. 1979): ``Y`` is unit upper triangular
and a group of eigenvalues is split off only where the decoupling Sylvester
solution stays below :data:`_DECOUPLING_BOUND`, so ``Y`` stays usably conditioned,
and nearly coincident or defective eigenvalues (rigid-body double
integrators) stay together in one triangular diagonal block of ``D``, where
they are solved by back substitution and stay exact. Solving
``(jω I - D) w = Y^-1 Z^H b`` then costs O(n) per frequency (a partial-fraction
sum over the 1×1 blocks), a whole grid O(n · n_ω). The reductions are only
normwise backward stable (error ``eps·||A||``, which near a slow lightly
damped mode of a model with fast modes is 1e-9..1e-8 relative), so every
returned exact value is corrected by iterative refinement against the
original ``A``: the residual ``B - (jωI - A) x`` uses ``A`` itself and the
correction is solved in the block form, until a correction is below
:data:`_REFINED` of the state. Fixed-precision refinement converges to the
solution with a componentwise small residual, the accuracy of an LU solve of
the original system (Skeel 1980; Higham, *Accuracy and Stability*, §12.2).

:func:`frequency_grid` builds the default analysis grid: logarithmic over two
decades beyond the characteristic frequencies, plus points packed within a
few half-power bandwidths of every lightly damped pole and zero, so narrow
resonances and anti-resonances are never stepped over.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import scipy.linalg

from arcsec.design.balance import balance
from arcsec.design.lapack import trevc
from arcsec.design.lti import rigid_tolerance, siso_abcd
from arcsec.design.schur import complex_schur
from arcsec.design.zeros import transmission_zeros

#: Largest entry (dimensionless) of a decoupling solution ``X`` that splits a group of
#: eigenvalues of the Schur form off from the rest; a larger one keeps them in one block.
#: It bounds the conditioning of ``Y`` (the unrefined scan's error grows with it; the
#: refined values do not, refinement being against ``A``). At 100, the six-body IOG closed
#: loop (69 states) kept 52 eigenvalues in one block, solved by back substitution at every
#: frequency; at 1e4 only its 6 rigid-body eigenvalues stay together, a 3000-point scan
#: takes 6 ms instead of 55 ms, and its error against LU is 1.2e-10 either way.
_DECOUPLING_BOUND = 1e4
#: Iterative refinement stops once a correction is at most this fraction of the state
#: (max norm): the next one would be below rounding, since refinement in fixed precision
#: contracts the error by about the solver's relative accuracy per step.
_REFINED = 1e-8
#: Most refinement steps (the first is always taken).
_REFINEMENT_MAX = 4
_SCAN_CHUNK = 4096  # frequencies per chunk of the scan (bounds its work buffer)
_FEW = 4  # at most this many frequencies: larger blocks by one LAPACK solve per frequency
_TRMM = scipy.linalg.blas.ztrmm
_ZTRTRS = scipy.linalg.lapack.ztrtrs
_TRSM = scipy.linalg.blas.ztrsm
_ZTRCON = scipy.linalg.lapack.ztrcon
_ZTREXC = scipy.linalg.lapack.ztrexc
_ZTRSYL = scipy.linalg.lapack.ztrsyl
#: A block of the block-diagonal form larger than this (rows) makes the Schur form be
#: reordered by eigenvalue modulus (:func:`_by_modulus`) and split again.
_LARGE_BLOCK = 8
#: Reciprocal condition number (dimensionless) at or below which ``A`` counts as singular.
_SINGULAR_RCOND = 1e-10
# Offsets, in units of |Re(λ)|, of the grid points placed around a lightly damped root.
_CLUSTER_OFFSETS = np.array([-8, -4, -2, -1, -0.5, -0.25, 0, 0.25, 0.5, 1, 2, 4, 8])


def _block_diagonalize(T: np.ndarray):
    """Block starts and unit upper triangular ``Y`` with ``T Y = Y D``, D the diagonal blocks.

    Where every eigenvalue is its own block, column j of ``Y`` is the eigenvector
    of ``T_jj`` scaled to ``Y_jj = 1`` (LAPACK ``ztrevc``, :func:`design.lapack.trevc`).
    Where an entry ``Y_ij`` exceeds :data:`_DECOUPLING_BOUND` (``T_ii`` too close
    to an eigenvalue below), row i joins every block down to the last such
    column: inside the merged block ``K`` ``Y`` is the identity, and the rows
    above it solve ``T_11 X - X T_KK = -T_1K`` (LAPACK ``ztrsyl``). The lowest
    offending row is merged first, so each row is judged with the blocks below it
    settled, as a bottom-up pass would judge it; the entries beyond a block do not
    depend on how the rows above it are grouped, and a merge changes only the rows
    above the merged block. LAPACK replaces a divisor ``T_ii - λ`` smaller than
    ``eps |λ|`` by that size, so a nonzero entry computed with one (a coupling
    between coincident eigenvalues: a Jordan block, whose exact entry is infinite)
    offends too; an exactly zero one (coincident but uncoupled) does not.
    """
    n = T.shape[0]
    _, E = trevc(T, side="right")
    with np.errstate(divide="ignore", invalid="ignore"):  # a diagonal that underflowed in
        Y = np.ascontiguousarray(E / np.diag(E)[None, :])  # ztrevc's scaling: inf, merged
    np.fill_diagonal(Y, 1.0)
    lam = np.diag(T)
    eps = np.finfo(float).eps
    divisor = np.maximum(eps * (np.abs(lam.real) + np.abs(lam.imag)), np.finfo(float).tiny / eps)
    gap = lam[:, None] - lam[None, :]
    close = np.abs(gap.real) + np.abs(gap.imag) < divisor[None, :]  # divisors ztrevc replaced
    replaced = np.triu(close, 1)  # entries of Y computed with a replaced divisor
    ends = np.arange(1, n + 1)  # ends[k]: end (exclusive) of the block holding row k
    while True:
        with np.errstate(invalid="ignore"):
            far = ~(np.abs(np.triu(Y, 1)) <= _DECOUPLING_BOUND) | (replaced & (Y != 0))
        rows = np.flatnonzero(far.any(axis=1))  # (the first test also catches inf and NaN)
        if not rows.size:
            return np.unique(np.concatenate(([0], ends))), Y
        i = int(rows[-1])
        end = int(ends[np.flatnonzero(far[i])[-1]])
        ends[i:end] = end
        Y[i:end, i:end] = np.eye(end - i)
        replaced[i:end, i:end] = False
        if i:
            X, scale, info = _ZTRSYL(T[:i, :i], T[i:end, i:end], -T[:i, i:end], isgn=-1)
            if info < 0:  # pragma: no cover - only for illegal arguments
                raise RuntimeError(f"LAPACK trsyl rejected argument {-info}")
            Y[:i, i:end] = X / scale
            replaced[:i, i:end] = close[:i, i:end].any(axis=1)[:, None]  # ztrsyl perturbs too


def _by_modulus(T: np.ndarray, Z: np.ndarray, starts: np.ndarray, Y: np.ndarray):
    """The Schur form reordered by eigenvalue modulus, if that gives a smaller largest block.

    :func:`_block_diagonalize` can only merge contiguous rows, so two close
    eigenvalues far apart on the diagonal (the rigid-body zeros at both ends, the
    repeated filter poles of identical channels) pull every row between them into
    one block. Sorted by modulus (LAPACK ``ztrexc`` swaps, unitary, ``Z`` updated
    with them), close eigenvalues sit together and the blocks stay small: the
    six-body IOG loop broken at one torquer has one 68-row block in LAPACK's order
    and at most 16 rows sorted.

    Returns ``(T, Z, starts, Y)``: the reordered ones, or the given ones when
    reordering does not shrink the largest block.
    """
    T2, Z2 = np.array(T, order="F"), np.array(Z, order="F")  # copies: ztrexc overwrites
    at = list(range(T.shape[0]))  # at[k]: original diagonal index now at position k
    for k, want in enumerate(np.argsort(np.abs(np.diag(T)), kind="stable")):
        here = at.index(want)
        if here != k:
            T2, Z2, info = _ZTREXC(T2, Z2, here + 1, k + 1, overwrite_a=1, overwrite_q=1)
            if info:
                return T, Z, starts, Y
            at.insert(k, at.pop(here))
    starts2, Y2 = _block_diagonalize(T2)
    if np.diff(starts2).max() < np.diff(starts).max():
        return np.ascontiguousarray(T2), np.ascontiguousarray(Z2), starts2, Y2
    return T, Z, starts, Y


class SisoResponse:
    """Frequency response ``G(jω) = C (jωI - A)^-1 B + D`` of a SISO system.

    Build once, then call with an array of frequencies ``omega`` (rad/s, any
    shape; returns the complex response of that shape) or use :meth:`at` for one
    frequency. Both are *exact*: the block-diagonal Schur-form solution is
    corrected by iterative refinement against the original matrices (the
    residual ``B - (jωI - A) x`` is formed with ``A`` itself, the correction
    solved in the block form), which gives the componentwise accuracy of an LU
    solve of ``(jωI - A) x = B`` near every mode, where the reductions alone
    lose digits to ``eps·||A||`` (1e-9..1e-8 relative near low-frequency
    modes of stiff flexible models). :meth:`scan` is the unrefined solve, for
    locating crossings on a dense grid before they are refined.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        SISO system or its ``(A, B, C, D)`` (A in 1/s), as :func:`design.lti.siso_abcd`.

    Attributes
    ----------
    poles : numpy.ndarray of complex
        Eigenvalues of ``A`` (1/s) from the Schur form.
    feedthrough : float
        ``D``, the response at infinite frequency (output units per input unit).
    origin_tol : float
        Modulus (1/s) below which a pole counts as a zero eigenvalue
        (:func:`design.lti.rigid_tolerance`).
    """

    def __init__(self, sys):
        A, B, C, D = siso_abcd(sys, "SisoResponse")
        Ab, scale = balance(A)
        T, Z = complex_schur(Ab)
        starts, Y = _block_diagonalize(T)
        if np.diff(starts).max(initial=0) > _LARGE_BLOCK:
            T, Z, starts, Y = _by_modulus(T, Z, starts, Y)
        sizes = np.diff(starts)
        # Block coordinates w in the order: the 1×1 blocks, then the larger blocks grouped
        # by size (block-major), so each group is a (blocks, size, columns) view.
        order = [starts[:-1][sizes == 1]]
        self._groups = []  # (first row, blocks, size, strictly upper parts, diagonals)
        offset = order[0].size
        for size in np.unique(sizes[sizes > 1]):
            rows = starts[:-1][sizes == size][:, None] + np.arange(size)[None, :]
            block = T[rows[:, :, None], rows[:, None, :]]
            self._groups.append((offset, rows.shape[0], size, np.triu(block, 1)[:, :, None, :],
                                 np.diagonal(block, 0, 1, 2)[:, :, None].copy()))
            order.append(rows.ravel())
            offset += rows.size
        order = np.concatenate(order)
        self._n1 = sizes[sizes == 1].size
        # The larger blocks as one block-diagonal triangular matrix (rows n1: of w), with
        # -D there and the shift on the diagonal set per frequency: one LAPACK solve per
        # frequency where only a few are solved at once.
        rows = order[self._n1:]
        block_of = starts[np.searchsorted(starts, rows, "right") - 1]  # start of each row's block
        self._work = np.asfortranarray(-np.triu(T[rows[:, None], rows[None, :]])
                                       * (block_of[:, None] == block_of[None, :]))
        self._work_diag = -np.diag(self._work).copy()
        self._work_idx = np.arange(rows.size)
        self._T = T
        self._to_x = _TRMM(1.0, Y, Z * scale[:, None], side=1, diag=1)[:, order]  # x = S Z Y w
        self._to_w = _TRSM(1.0, Y, Z.conj().T / scale[None, :], diag=1)[order]
        self._to_x_norm = float(np.max(np.sum(np.abs(self._to_x), axis=1)))
        self._A = A
        self.poles = np.diag(T).copy()
        self._lam = np.diag(T)[order[:self._n1]][:, None]
        self.origin_tol = rigid_tolerance(A)
        self._singular = None
        self._set_io(B, C, D)

    def _set_io(self, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> None:
        """Input column ``B`` (n, 1), output row ``C`` (1, n) and feedthrough ``D`` (1, 1)."""
        self._bx = B[:, 0].astype(complex)
        self._cx = C[0].astype(complex)
        self._b = self._to_w @ B[:, 0]
        self._c = C[0] @ self._to_x
        self._d = complex(D[0, 0])
        self._sys = (self._A, B, C, D)
        self._residues = self._c[:self._n1] * self._b[:self._n1]
        self.feedthrough = float(D[0, 0])

    def with_io(self, B, C, D=0.0) -> SisoResponse:
        """The response of the same ``A`` from another input to another output.

        Shares this response's reduction of ``A`` (the Schur and block-diagonal
        forms, the dominant cost), so the channels of one multi-input system cost
        one reduction: for example every loop-at-a-time complementary sensitivity
        of one closed loop (:func:`design.loops.complementary_sensitivity`).

        Parameters
        ----------
        B : array_like
            Input column, length n (or shape (n, 1)).
        C : array_like
            Output row, length n (or shape (1, n)).
        D : float, optional
            Feedthrough (output units per input unit).

        Returns
        -------
        SisoResponse
            ``C (sI - A)^-1 B + D``, exact as this one.
        """
        n = self._A.shape[0]
        B = np.asarray(B, dtype=float).reshape(n, 1)
        C = np.asarray(C, dtype=float).reshape(1, n)
        other = copy.copy(self)
        other._set_io(B, C, np.asarray(D, dtype=float).reshape(1, 1))
        return other

    def _block_solve(self, v: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``(s_j I - D)^-1 v[:, j]`` for every column j (D the block-diagonal form)."""
        w = np.empty(v.shape, dtype=complex)
        n1 = self._n1
        w[:n1] = v[:n1] / (s - self._lam)
        if 0 < s.size <= _FEW and self._groups:
            for j, sj in enumerate(s):
                self._work[self._work_idx, self._work_idx] = sj - self._work_diag
                w[n1:, j], info = _ZTRTRS(self._work, v[n1:, j])
                if info:  # s on a pole
                    w[n1:, j] = np.inf
            return w
        for group in self._groups:
            lo, hi = group[0], group[0] + group[1] * group[2]
            w[lo:hi] = self._group_solve(group, v[lo:hi].reshape(group[1], group[2], -1),
                                         s).reshape(hi - lo, -1)
        return w

    @staticmethod
    def _group_solve(group, v: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``(s_j I - T_K)^-1 v[K, :, j]`` for the blocks K of one size, by back substitution."""
        _, blocks, size, upper, diag = group
        w = np.empty(v.shape, dtype=complex)
        w[:, -1] = v[:, -1] / (s - diag[:, -1])
        if blocks == 1:  # one (typically large) block: plain vector-matrix products
            u, d, x, y = upper[0, :, 0], diag[0], v[0], w[0]
            for t in range(size - 2, -1, -1):
                y[t] = (x[t] + u[t, t + 1:] @ y[t + 1:]) / (s - d[t])
            return w
        for t in range(size - 2, -1, -1):
            w[:, t] = (v[:, t] + (upper[:, t, :, t + 1:] @ w[:, t + 1:])[:, 0]) / (s - diag[:, t])
        return w

    def _residual(self, x: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``B - (sI - A) x`` in the original coordinates (columns of ``x``, one per s)."""
        ax = (self._A @ np.ascontiguousarray(x).view(float)).view(complex)  # real A times x
        return (self._bx[:, None] - x * s) + ax

    def scan(self, omega) -> np.ndarray:
        """Unrefined response at ``omega`` (rad/s): block-form solve only, relative error
        up to about ``eps·||A||/|jω - λ|`` near a pole λ (and absolute error of rounding
        size ``eps·|C||B|/ω`` in the roll-off). For locating crossings and peaks.

        Parameters
        ----------
        omega : array_like of float
            Frequencies (rad/s), any shape.

        Returns
        -------
        numpy.ndarray of complex
            ``G(jω)`` (output units per input unit), the shape of ``omega``.
        """
        omega = np.asarray(omega, dtype=float)
        w = omega.ravel()
        out = np.empty(w.size, dtype=complex)
        # Partial fractions over the 1×1 blocks in real arithmetic: with jω - λ = -α + jδ
        # and residue r = p + jq, r / (jω - λ) = ((qδ - pα) - j(pδ + qα)) / (α² + δ²).
        p, q, alpha = self._residues.real, self._residues.imag, self._lam.real
        weights = np.block([[q, -p * alpha[:, 0]], [-p, -q * alpha[:, 0]]])
        n1 = p.size
        buf = np.empty((2 * n1, min(w.size, _SCAN_CHUNK)))
        with np.errstate(divide="ignore", invalid="ignore"):  # ω on an undamped pole: inf/nan
            for lo in range(0, w.size, _SCAN_CHUNK):
                chunk = w[lo:lo + _SCAN_CHUNK]
                delta, inv = buf[:n1, :chunk.size], buf[n1:, :chunk.size]
                np.subtract(chunk[None, :], self._lam.imag, out=delta)
                np.multiply(delta, delta, out=inv)
                inv += alpha ** 2
                np.divide(1.0, inv, out=inv)
                delta *= inv
                part = weights @ buf[:, :chunk.size]
                out.real[lo:lo + chunk.size], out.imag[lo:lo + chunk.size] = part
            for group in self._groups:
                lo, hi = group[0], group[0] + group[1] * group[2]
                v = np.broadcast_to(self._b[lo:hi].reshape(group[1], group[2], 1),
                                    (group[1], group[2], w.size))
                out += self._c[lo:hi] @ self._group_solve(group, v, 1j * w).reshape(hi - lo, -1)
        return (out + self._d).reshape(omega.shape)

    def _refined(self, s: np.ndarray, derivatives: int = 0):
        """Block-form solutions refined against ``A``, one column per ``s``.

        Returns ``(x, dw, dG)``: the state before the last correction, the last
        correction in block coordinates (the exact state is ``x + to_x dw``) and the
        block-form ``d^k G/dω^k = k! (-j)^k c (sI - D)^-(k+1) b`` for k = 1..``derivatives``
        (the first of those solves shares the first correction's).
        """
        k = s.size
        d_values = []
        with np.errstate(divide="ignore", invalid="ignore"):  # s on a pole: inf/nan
            w = self._block_solve(np.broadcast_to(self._b[:, None], (self._b.size, k)), s)
            x = self._to_x @ w
            for step in range(_REFINEMENT_MAX):
                rhs = self._to_w @ self._residual(x, s)
                if step == 0 and derivatives:
                    both = self._block_solve(np.hstack((rhs, w)), np.concatenate((s, s)))
                    dw, w = both[:, :k], both[:, k:]
                    d_values.append(self._derivative(1, w))
                    for order in range(2, derivatives + 1):
                        w = self._block_solve(w, s)
                        d_values.append(self._derivative(order, w))
                else:
                    dw = self._block_solve(rhs, s)
                if step == _REFINEMENT_MAX - 1:
                    break
                # Converged when max|to_x dw| <= _REFINED max|x|; the bound
                # max|to_x dw| <= ||to_x||_inf max|dw| usually settles it without the product.
                x_max = _REFINED * np.max(np.abs(x), axis=0)
                if np.all(self._to_x_norm * np.max(np.abs(dw), axis=0) <= x_max):
                    break
                dx = self._to_x @ dw
                if np.all(np.max(np.abs(dx), axis=0) <= x_max):
                    break
                x = x + dx
        return x, dw, d_values

    def __call__(self, omega) -> np.ndarray:
        """Exact response at the frequencies ``omega`` (rad/s, any shape); complex array."""
        omega = np.asarray(omega, dtype=float)
        if omega.size == 0:
            return np.zeros(omega.shape, dtype=complex)
        x, dw, _ = self._refined(1j * omega.ravel())
        # The last correction enters only the output: C (x + to_x dw) = C x + c dw.
        return (self._cx @ x + self._c @ dw + self._d).reshape(omega.shape)

    def state(self, omega: float) -> np.ndarray:
        """Exact ``(jωI - A)^-1 B`` (original coordinates) at one frequency ``omega`` (rad/s).

        Parameters
        ----------
        omega : float
            Frequency (rad/s).

        Returns
        -------
        numpy.ndarray of complex
            The state response, length n (state units per input unit); non-finite
            entries when ``jω`` is a pole.
        """
        x, dw, _ = self._refined(np.array([1j * float(omega)]))
        return (x + self._to_x @ dw)[:, 0]

    def at(self, omega: float) -> complex:
        """Exact response at one frequency ``omega`` (rad/s).

        Parameters
        ----------
        omega : float
            Frequency (rad/s).

        Returns
        -------
        complex
            ``G(jω)`` (output units per input unit).
        """
        return complex(self(float(omega)))

    def with_slope(self, omega, second: bool = False):
        """Exact ``G(jω)`` and its derivative ``dG/dω = -j C (jωI - A)^-2 B`` (s) at ``omega``.

        The derivatives come from the block form alone (they only steer root finders).

        Parameters
        ----------
        omega : float or array_like of float
            Frequency or frequencies (rad/s), any shape.
        second : bool, optional
            Also return ``d²G/dω² = -2 C (jωI - A)^-3 B``.

        Returns
        -------
        G : complex or numpy.ndarray of complex
            Exact ``G(jω)`` (output units per input unit), as :meth:`at` or
            :meth:`__call__`; an array of the shape of ``omega`` unless it is a scalar.
        dG : complex or numpy.ndarray of complex
            ``dG/dω`` (output units per input unit times s), from the block form, shaped
            as ``G``.
        d2G : complex or numpy.ndarray of complex
            Only with ``second``: ``d²G/dω²`` (output units per input unit times s²),
            from the block form, shaped as ``G``.
        """
        omega_arr = np.asarray(omega, dtype=float)
        s = 1j * omega_arr.ravel()
        x, dw, d_values = self._refined(s, 2 if second else 1)
        out = [self._cx @ x + self._c @ dw + self._d, *d_values]
        if omega_arr.ndim == 0:
            return tuple(complex(v[0]) for v in out)
        return tuple(v.reshape(omega_arr.shape) for v in out)

    def scan_with_slope(self, omega, second: bool = False):
        """Unrefined ``G(jω)`` and its ω-derivatives at the frequencies ``omega`` (rad/s).

        Block-form values only, as :meth:`scan` (relative error up to about
        ``eps·||A||/|jω - λ|`` near a pole λ), at O(n) per frequency where
        :meth:`with_slope` also refines against ``A``: for root finders that get close
        on these and finish on the exact values.

        Parameters
        ----------
        omega : array_like of float
            Frequencies (rad/s), one-dimensional.
        second : bool, optional
            Also return ``d²G/dω²``.

        Returns
        -------
        tuple of numpy.ndarray of complex
            ``(G, dG/dω)`` or ``(G, dG/dω, d²G/dω²)`` (output units per input unit times
            s^k), each shaped as ``omega``.
        """
        s = 1j * np.asarray(omega, dtype=float)
        out = []
        with np.errstate(divide="ignore", invalid="ignore"):  # s on a pole: inf/nan
            w = np.broadcast_to(self._b[:, None], (self._b.size, s.size))
            for order in range(3 if second else 2):
                w = self._block_solve(w, s)
                out.append(self._derivative(order, w))
        out[0] = out[0] + self._d
        return tuple(out)

    def _derivative(self, order: int, w: np.ndarray) -> np.ndarray:
        """``d^k G/dω^k = k! (-j)^k c (sI - D)^-(k+1) b`` from ``w = (sI - D)^-(k+1) b``
        (block form; k = 0 is ``G - D``)."""
        return math.factorial(order) * (-1j) ** order * (self._c @ w)

    @property
    def pole_at_origin(self) -> bool:
        """True when ``A`` is singular to working precision: the reciprocal condition
        number of its Schur form, as LAPACK's ``ztrcon`` estimates it in the 1-norm (to
        within a small factor, at O(n²) where singular values cost O(n³)), is at most
        :data:`_SINGULAR_RCOND`."""
        if self._singular is None:
            rcond = _ZTRCON(self._T)[0] if self._T.size else 1.0
            self._singular = bool(rcond <= _SINGULAR_RCOND)
        return self._singular

    def default_grid(self, *extra_roots, n_log: int = 2000) -> np.ndarray:
        """:func:`frequency_grid` (rad/s) for these poles, the zeros and ``extra_roots`` (1/s).

        Parameters
        ----------
        *extra_roots : array_like of complex
            More roots (1/s) to resolve, as ``root_sets`` of :func:`frequency_grid`.
        n_log : int, optional
            Logarithmic points, as :func:`frequency_grid`.

        Returns
        -------
        numpy.ndarray
            Sorted frequencies (rad/s).
        """
        return frequency_grid(self.poles, transmission_zeros(self._sys), *extra_roots,
                              n_log=n_log, origin_tol=self.origin_tol)


def frequency_grid(*root_sets, n_log: int = 2000, decades: float = 2.0,
                   damping_limit: float = 0.3, origin_tol: float = 0.0) -> np.ndarray:
    """Sorted frequency grid (rad/s) resolving the given poles and zeros (1/s).

    Parameters
    ----------
    *root_sets : array_like of complex
        Poles and zeros (1/s), any number of arrays; non-finite roots are ignored.
    n_log : int, optional
        Number of logarithmically spaced points, from ``decades`` below the smallest
        to ``decades`` above the largest root modulus (0.01..100 rad/s when no root
        is left).
    decades : float, optional
        Margin of the logarithmic span beyond the root moduli, decades.
    damping_limit : float, optional
        Damping ratio (dimensionless) below which a root with ``Im > 0`` gets 13 more
        points at ``Im(λ) + t |Re(λ)|`` (rad/s) for t in ±{0, 1/4, 1/2, 1, 2, 4, 8}.
    origin_tol : float, optional
        Roots with modulus at most this (1/s) are ignored.

    Returns
    -------
    numpy.ndarray
        Sorted unique frequencies (rad/s).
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


#: Points per bracket and levels of :func:`zoomed_maxima`: each level narrows a bracket
#: 16-fold, so four levels leave 1/65536 of it (a smooth peak's value good to about 1e-10).
_ZOOM_POINTS, _ZOOM_LEVELS = 33, 4


def zoomed_maxima(values_at, brackets, levels: int = _ZOOM_LEVELS) -> np.ndarray:
    """Frequency (rad/s) of the largest value in each ``(lo, hi)`` bracket, by zooming.

    Each level evaluates every bracket on :data:`_ZOOM_POINTS` equally spaced
    points in one batched call and keeps the two grid steps around its largest
    value, narrowing it 16-fold.

    Parameters
    ----------
    values_at : callable
        Maps an array of frequencies (rad/s), shape (brackets, points), to real values
        of the same shape (for example ``|S(jω) - 1/2|`` from :meth:`SisoResponse.scan`).
    brackets : array_like of float
        Shape (k, 2): the frequency intervals (rad/s), each holding one local maximum.
    levels : int, optional
        Zoom levels: the answer is within ``16**-levels`` of its bracket's width of the
        best point of the last level.

    Returns
    -------
    numpy.ndarray
        Shape (k,): the best frequency found in each bracket (rad/s).
    """
    brackets = np.asarray(brackets, dtype=float).reshape(-1, 2)
    steps = np.linspace(0.0, 1.0, _ZOOM_POINTS)
    best_w = brackets[:, 0].copy()
    for _ in range(levels):
        lo, width = brackets[:, :1], brackets[:, 1:] - brackets[:, :1]
        grid = lo + width * steps
        best = np.argmax(values_at(grid), axis=1)[:, None]
        best_w = np.take_along_axis(grid, best, axis=1)[:, 0]
        h = width / (_ZOOM_POINTS - 1)
        brackets = np.hstack([np.maximum(lo, lo + (best - 1) * h),
                              np.minimum(lo + width, lo + (best + 1) * h)])
    return best_w
