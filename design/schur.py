"""Schur forms: ordered real ones and the complex one, from LAPACK's real Schur form.

LAPACK's real Schur form ``A = Z T Z^T`` (``dgees``, through
``scipy.linalg.schur``) has 1x1 blocks for real eigenvalues and standardised
2x2 blocks ``[[a, b], [c, a]]``, ``b c < 0``, for the pairs ``a ± i s``, ``s =
sqrt(|b|) sqrt(|c|)``, read off by :func:`schur_eigenvalues`.
:func:`reorder_schur` and :func:`ordered_schur` move chosen eigenvalues to
the leading block (LAPACK ``dtrsen`` on a selection computed from those
eigenvalues at once, where ``dgees`` asks a Python callback eigenvalue by
eigenvalue); :func:`complex_schur` triangularises the 2x2 blocks.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.linalg

from arcsec.design.lapack import trevc

_TRSEN = scipy.linalg.lapack.get_lapack_funcs("trsen", dtype=np.float64)
#: States from which the complex Schur form is computed via the real one (measured
#: crossover: 16-20 states).
_REAL_SCHUR_MIN = 16


def schur_eigenvalues(T: np.ndarray) -> np.ndarray:
    """Eigenvalues (complex, in diagonal order) of a real Schur factor ``T``.

    Parameters
    ----------
    T : numpy.ndarray
        Quasi-triangular factor with standardised 2x2 blocks, as LAPACK returns it.

    Returns
    -------
    numpy.ndarray
        ``a + i s`` and ``a - i s`` for each 2x2 block, the diagonal entry for the others.
    """
    lam = np.diag(T).astype(complex)
    k = np.flatnonzero(np.diagonal(T, -1))
    s = np.sqrt(np.abs(T[k, k + 1])) * np.sqrt(np.abs(T[k + 1, k]))
    lam[k] += 1j * s
    lam[k + 1] -= 1j * s
    return lam


def schur_eigenvectors(T: np.ndarray):
    """Eigenvalues and eigenvectors of a real Schur factor, one per real eigenvalue or pair.

    From the factor itself (LAPACK ``dtrevc``, :func:`design.lapack.trevc`), where
    ``numpy.linalg.eig`` would reduce the quasi-triangular ``T`` to Hessenberg and
    Schur form again; the rows of the inverse are the left vectors, scaled.

    Parameters
    ----------
    T : numpy.ndarray
        Quasi-triangular factor with standardised 2x2 blocks, as LAPACK returns it.

    Returns
    -------
    lam : numpy.ndarray of complex
        The real eigenvalues and, of each conjugate pair, the one with positive imaginary
        part, in diagonal order (k of them).
    V : numpy.ndarray of complex
        Shape (n, k): right eigenvectors ``T v = λ v`` of unit 2-norm.
    W : numpy.ndarray of complex
        Shape (k, n): left eigenvectors ``w T = λ w`` scaled to ``w_i v_i = 1``, the rows
        of ``V^-1`` (of the full basis, the conjugates included) that ``lam`` keeps; not
        finite when ``T`` is defective.
    """
    n = T.shape[0]
    VL, VR = trevc(T)
    pairs = np.flatnonzero(np.diagonal(T, -1))  # first rows of the 2x2 blocks
    keep = np.ones(n, dtype=bool)
    keep[pairs + 1] = False
    kept = np.flatnonzero(keep)
    at = np.searchsorted(kept, pairs)
    V, W = np.zeros((n, kept.size), dtype=complex), np.zeros((kept.size, n), dtype=complex)
    V.real[:], V.imag[:, at] = VR[:, kept], VR[:, pairs + 1]
    W.real[:], W.imag[at] = VL[:, kept].T, -VL[:, pairs + 1].T  # y^H, row by row
    V /= np.linalg.norm(V, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        W /= np.einsum("ij,ji->i", W, V)[:, None]
    return schur_eigenvalues(T)[kept], V, W


def reorder_schur(T: np.ndarray, Z: np.ndarray, select: np.ndarray):
    """The real Schur form ``(T, Z)`` reordered with the ``select``-ed eigenvalues leading.

    Parameters
    ----------
    T, Z : numpy.ndarray
        Real Schur factor and vectors (``A = Z T Z^T``), as LAPACK returns them.
    select : numpy.ndarray of bool
        Per diagonal position (the order of :func:`schur_eigenvalues`), which lead; a
        complex pair leads when either of its two is selected.

    Returns
    -------
    T : numpy.ndarray
        Quasi-triangular factor, the selected eigenvalues in its leading ``sdim`` rows.
    Z : numpy.ndarray
        Orthogonal Schur vectors.
    sdim : int
        Number of selected eigenvalues.

    Raises
    ------
    LinAlgError
        (numpy.linalg) If LAPACK cannot swap the blocks (eigenvalues too close to reorder
        stably).
    """
    select = np.array(select, dtype=bool)
    k = np.flatnonzero(np.diagonal(T, -1))
    select[k] = select[k + 1] = select[k] | select[k + 1]
    if select.all() or not select.any():
        return T, Z, int(select.sum())
    T, Z, _, _, sdim, _, _, info = _TRSEN(select.astype(np.int32), T, Z, job="N")
    if info != 0:
        raise np.linalg.LinAlgError(f"LAPACK trsen could not reorder the Schur form "
                                    f"(info {info})")
    return T, Z, int(sdim)


def ordered_schur(A: np.ndarray, first: Callable[[np.ndarray], np.ndarray]):
    """Real Schur form ``A = Z T Z^T`` with the eigenvalues ``first`` selects leading.

    Parameters
    ----------
    A : numpy.ndarray
        Real square matrix.
    first : callable
        Complex eigenvalues (array) -> booleans: which lead (:func:`reorder_schur`).

    Returns
    -------
    T, Z, sdim
        As :func:`reorder_schur`.

    Raises
    ------
    LinAlgError
        (numpy.linalg) If the blocks cannot be swapped, or rounding in the swaps moved a leading
        eigenvalue out of the selection (as ``dgees`` reports with ``info = n + 2``).
    """
    T, Z = scipy.linalg.schur(A, output="real")
    T, Z, sdim = reorder_schur(T, Z, first(schur_eigenvalues(T)))
    if not np.all(first(schur_eigenvalues(T)[:sdim])):
        raise np.linalg.LinAlgError("reordering the Schur form moved a leading eigenvalue "
                                    "out of the selection")
    return T, Z, sdim


def schur_by_distance(A: np.ndarray, distance: Callable[[np.ndarray], np.ndarray], count: int,
                      nearest_first: bool = True):
    """Real Schur form with the ``count`` eigenvalues of smallest ``distance`` split off.

    The split is at the geometric mean of the ``count``-th smallest distance and
    the next one (e.g. the free eigenvalues of a loop, by modulus, or the
    eigenvalues of a sampled loop at ``z = 1``, by ``|z - 1|``).

    Parameters
    ----------
    A : numpy.ndarray
        Real square matrix.
    distance : callable
        Complex eigenvalues (array) -> nonnegative distances (array).
    count : int
        How many eigenvalues count as near, ``0 <= count <= n``.
    nearest_first : bool, optional
        Lead with the near eigenvalues (True) or with the others (False).

    Returns
    -------
    T, Z, sdim
        As :func:`reorder_schur`: ``sdim`` leading eigenvalues selected (the near ones,
        or the others).
    distances : numpy.ndarray
        Every eigenvalue's distance, sorted (for checks of the gap at ``count``).

    Raises
    ------
    LinAlgError
        (numpy.linalg) As :func:`reorder_schur`.
    """
    T, Z = scipy.linalg.schur(A, output="real")
    dist = distance(schur_eigenvalues(T))
    d = np.sort(dist)
    if count == 0:
        threshold = -np.inf
    elif count == d.size:
        threshold = np.inf
    else:
        threshold = math.sqrt(max(d[count - 1], 1e-300) * d[count])
    near = dist <= threshold
    T, Z, sdim = reorder_schur(T, Z, near if nearest_first else ~near)
    return T, Z, sdim, d


def complex_schur(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Complex Schur form ``A = Z T Z^H`` of a real matrix from its real Schur form.

    LAPACK's real Schur form (``dgees``, about 60 % of the cost of ``zgees`` on
    the same matrix) leaves each complex pair in a standardised 2x2 block
    ``[[a, b], [c, a]]`` with ``b c < 0``, eigenvalues ``a ± i s``, ``s =
    sqrt(|b|) sqrt(|c|)``. The unitary ``G = [[b, i s], [i s, b]] / r``, ``r =
    sqrt(b^2 + s^2)`` (first column the eigenvector of ``a + i s``), triangularises
    its block; the blocks are disjoint, so all rotations are applied at once,
    as columns of ``T`` and ``Z`` and as rows of ``T``, and the annihilated
    subdiagonal is set to zero. Backward stable as ``zgees``, which is used below
    :data:`_REAL_SCHUR_MIN` states (where the conversion's fixed cost dominates).

    Parameters
    ----------
    A : numpy.ndarray
        Real square matrix.

    Returns
    -------
    T : numpy.ndarray
        Upper triangular complex Schur factor.
    Z : numpy.ndarray
        Unitary Schur vectors.
    """
    if A.shape[0] < _REAL_SCHUR_MIN:
        return scipy.linalg.schur(A, output="complex")
    T, Z = scipy.linalg.schur(A, output="real")
    T, Z = T.astype(complex), Z.astype(complex)
    k = np.flatnonzero(np.diagonal(T, -1))
    if k.size:
        b = T[k, k + 1].real
        s = np.sqrt(np.abs(b)) * np.sqrt(np.abs(T[k + 1, k].real))
        r = np.hypot(b, s)
        g, h = b / r, 1j * s / r  # G = [[g, h], [h, g]], G^H = [[g, -h], [-h, g]]
        for M in (T, Z):
            left, right = M[:, k].copy(), M[:, k + 1].copy()
            M[:, k], M[:, k + 1] = left * g + right * h, left * h + right * g
        top, bottom = T[k].copy(), T[k + 1].copy()
        T[k] = g[:, None] * top - h[:, None] * bottom
        T[k + 1] = -h[:, None] * top + g[:, None] * bottom
        T[k + 1, k] = 0.0
    return T, Z
