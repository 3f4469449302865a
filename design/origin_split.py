"""The free (origin) modes of a state matrix split from the rest by a block diagonalisation.

A free-floating plant closed by a loop keeps eigenvalues at the origin
(rigid-body modes the loop does not hold, rate integrators). Covariances
(:mod:`design.noise`) and time responses (:mod:`design.timeresponse`) treat
that block apart: ``A = T diag(F, R) T^-1`` with ``F`` holding the eigenvalues
of modulus below :func:`design.lti.rigid_tolerance` and ``R`` the others.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from arcsec.design.balance import balance
from arcsec.design.lti import rigid_tolerance
from arcsec.design.schur import ordered_schur

_TRSYL = scipy.linalg.lapack.get_lapack_funcs("trsyl", dtype=np.float64)


@dataclass(frozen=True, eq=False)
class OriginSplit:
    """``A = T diag(F, R) T^-1`` with ``F`` holding the eigenvalues at the origin.

    Attributes
    ----------
    T : numpy.ndarray
        Similarity (n, n).
    Tinv : numpy.ndarray
        ``T^-1``.
    nf : int
        Number of eigenvalues at the origin.
    F : numpy.ndarray
        (nf, nf) origin block, 1/s, quasi-triangular (real Schur form).
    R : numpy.ndarray
        (n - nf, n - nf) block of the other eigenvalues, 1/s, quasi-triangular.
    """

    T: np.ndarray
    Tinv: np.ndarray
    nf: int
    F: np.ndarray
    R: np.ndarray


def split_origin(A: np.ndarray, balanced: tuple[np.ndarray, np.ndarray] | None = None
                 ) -> OriginSplit:
    """Block-diagonalise ``A`` into its origin part and the rest.

    Diagonal balancing (:func:`design.balance.balance`), a real Schur form
    ordered with the eigenvalues of modulus below :func:`design.lti.rigid_tolerance`
    first, and LAPACK's ``trsyl`` for the coupling ``X`` (``F X - X R = -T12``, both
    factors already in Schur form); ``T = diag(scale) Z [[I, X], [0, I]]``, formed
    blockwise.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    balanced : (numpy.ndarray, numpy.ndarray), optional
        ``balance(A)``, when the caller has it already.

    Returns
    -------
    OriginSplit
        ``T``, ``T^-1`` and the two diagonal blocks.

    Raises
    ------
    RuntimeError
        If LAPACK's ``trsyl`` rejects an argument.
    """
    Ab, scale = balance(A) if balanced is None else balanced
    tol = rigid_tolerance(Ab)
    S, Z, nf = ordered_schur(Ab, lambda lam: np.abs(lam) < tol)
    F, R = S[:nf, :nf], S[nf:, nf:]
    T, Tinv = Z.copy(), Z.T.copy()
    if 0 < nf < A.shape[0]:
        X, scale_x, info = _TRSYL(F, R, -S[:nf, nf:], isgn=-1)
        if info < 0:
            raise RuntimeError(f"LAPACK trsyl rejected argument {-info}")
        X = X / scale_x
        T[:, nf:] += Z[:, :nf] @ X
        Tinv[:nf] -= X @ Z[:, nf:].T
    T *= scale[:, None]
    Tinv /= scale[None, :]
    return OriginSplit(T, Tinv, nf, F, R)
