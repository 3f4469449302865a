"""Eigenvalues of rank-one families ``A(k) = A0 + k b c^T`` from one Hessenberg reduction.

:class:`RankOneFamily` balances ``A0`` (diagonal scaling), applies a
Householder reflector that maps ``b`` onto the first unit vector and reduces
the result to upper Hessenberg form ``H0 = Q^T A0 Q`` with reflectors that
leave the first coordinate alone, so ``Q^T b = beta e_1``. Then

    Q^T A(k) Q = H0 + k beta e_1 (c^T Q),

which differs from ``H0`` in its first row only and is still upper
Hessenberg: every member's eigenvalues come from LAPACK's Hessenberg QR
(``dhseqr``, eigenvalues only) without balancing or reduction, the part of a
dense ``eigvals`` that the family shares. A root locus ``A - k B C`` of a SISO
loop is such a family. The similarity is orthogonal after the balancing, so
the eigenvalues are as accurate as a dense solve of the balanced matrix.
"""

from __future__ import annotations

import ctypes

import numpy as np
import scipy.linalg

from arcsec.design.balance import balance
from arcsec.design.lapack import routine

_INT = ctypes.POINTER(ctypes.c_int)
_DBL = ctypes.POINTER(ctypes.c_double)
_CHR = ctypes.c_char_p
_DHSEQR = routine("dhseqr", (_CHR, _CHR, _INT, _INT, _INT, _DBL, _INT, _DBL, _DBL, _DBL,
                             _INT, _DBL, _INT, _INT))


class _Hseqr:
    """Workspace for repeated ``dhseqr('E', 'N')`` calls on n x n Hessenberg matrices."""

    def __init__(self, n: int):
        self.n = n
        self.h = np.zeros((n, n), order="F")
        self.wr, self.wi = np.zeros(n), np.zeros(n)
        self.work = np.zeros(max(1, 11 * n))
        self.ints = [ctypes.c_int(v) for v in (n, 1, n, n, 1, self.work.size, 0)]
        self.ptrs = [ctypes.byref(v) for v in self.ints]
        self.arrays = [a.ctypes.data_as(_DBL) for a in (self.h, self.wr, self.wi, self.work)]
        self.z = np.zeros(1)

    def __call__(self, H: np.ndarray) -> np.ndarray:
        """Eigenvalues (complex, LAPACK's order) of the upper Hessenberg ``H``."""
        self.h[...] = H
        n, ilo, ihi, ldh, ldz, lwork, info = self.ptrs
        h, wr, wi, work = self.arrays
        _DHSEQR(b"E", b"N", n, ilo, ihi, h, ldh, wr, wi, self.z.ctypes.data_as(_DBL), ldz,
                work, lwork, info)
        if self.ints[6].value != 0:
            raise np.linalg.LinAlgError(f"dhseqr did not converge (info={self.ints[6].value})")
        return self.wr + 1j * self.wi


class RankOneFamily:
    """``A(k) = A0 + k b c^T`` (1/s) reduced once; :meth:`eigvals` per k costs one Hessenberg QR.

    Parameters
    ----------
    A0 : numpy.ndarray
        Real n x n matrix at ``k = 0`` (1/s).
    b, c : numpy.ndarray
        Real length-n vectors of the rank-one term; ``k b c^T`` is in 1/s, so their units
        are those of the loop's input and output with ``k`` in the inverse of both.
    """

    def __init__(self, A0: np.ndarray, b: np.ndarray, c: np.ndarray):
        A0 = np.asarray(A0, dtype=float)
        b, c = (np.asarray(v, dtype=float).ravel() for v in (b, c))
        n = A0.shape[0]
        Ab, scale = balance(A0)
        bb, cb = b / scale, c * scale
        # Householder P = I - 2 v v^T/(v^T v) with P bb = beta e_1.
        norm = float(np.linalg.norm(bb))
        beta = -norm if bb[0] > 0 else norm
        v = bb.copy()
        v[0] -= beta
        vv = float(v @ v)
        if vv > 0:
            Ab = Ab - np.outer(v, (2 / vv) * (v @ Ab))
            Ab = Ab - np.outer(Ab @ v, (2 / vv) * v)
            cb = cb - (2 / vv) * (cb @ v) * v
        H0, Q = scipy.linalg.hessenberg(Ab, calc_q=True)  # Q e_1 = e_1
        self.H0 = np.triu(H0, -1)
        self.row = beta * (cb @ Q)  # the first row of Q^T b c^T Q
        self.n = n
        self._hseqr = _Hseqr(n)

    def matrix(self, k: float) -> np.ndarray:
        """Upper Hessenberg matrix similar to ``A(k)``.

        Parameters
        ----------
        k : float
            Family parameter (the loop gain of a root locus; units that make ``k b c^T`` 1/s).

        Returns
        -------
        numpy.ndarray
            The n x n Hessenberg matrix (1/s), orthogonally similar to the balanced ``A(k)``.
        """
        H = self.H0.copy()
        H[0] += k * self.row
        return H

    def eigvals(self, k: float) -> np.ndarray:
        """Eigenvalues (1/s) of ``A(k)``.

        Parameters
        ----------
        k : float
            Family parameter, as :meth:`matrix`.

        Returns
        -------
        numpy.ndarray of complex
            The n eigenvalues (1/s), in LAPACK's order.
        """
        H = self._hseqr.h
        H[...] = self.H0
        H[0] += k * self.row
        return self._hseqr(H)

    def eigvals_many(self, ks) -> np.ndarray:
        """Eigenvalues at each of the parameters ``ks``, shape (len(ks), n).

        Parameters
        ----------
        ks : array_like of float
            Family parameters, as :meth:`matrix` (flattened).

        Returns
        -------
        numpy.ndarray of complex
            Eigenvalues (1/s), one row per parameter, shape (len(ks), n).
        """
        return np.array([self.eigvals(float(k)) for k in np.ravel(ks)])
