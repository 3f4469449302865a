"""Diagonal balancing of a state matrix: LAPACK's ``dgebal``, scaling only.

Flexible models mix units (rad, N*m, integrals of control laws) and their
state matrices span many decades. A diagonal similarity ``D^-1 A D`` with
powers of 2 on the diagonal (exact in floating point) evens the row and column
norms first, so eigenvalue, Schur and solve routines lose fewer digits. This is
``scipy.linalg.matrix_balance(A, permute=False)``, called without its Python
wrapper (a third of its cost on a 69-state loop) and with the same result bit
for bit.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dgebal


def balance(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(D^-1 A D, diag(D))`` for the diagonal balancing ``D`` of a real matrix.

    Parameters
    ----------
    A : numpy.ndarray
        Real square matrix (e.g. a state matrix, 1/s).

    Returns
    -------
    Ab : numpy.ndarray
        The balanced matrix, in the unit of ``A`` (C order, as numpy makes it).
    scale : numpy.ndarray
        The diagonal of ``D`` (n,), powers of 2 (dimensionless).

    Raises
    ------
    ValueError
        If ``A`` has an infinite or NaN entry.
    """
    A = np.asarray(A, dtype=float)
    if A.shape[0] == 0:
        return A.copy(), np.ones(0)
    if not np.isfinite(A).all():
        raise ValueError("cannot balance a matrix with infinite or NaN entries")
    Ab, _, _, scale, info = dgebal(A, scale=1, permute=0)
    if info:
        raise ValueError(f"dgebal failed (info={info})")
    return np.ascontiguousarray(Ab), scale
