"""Shared state-space helpers: matrix extraction and eigenvalue bookkeeping.

Every analysis in ``design`` accepts either a ``control.StateSpace`` or a tuple
``(A, B, C, D)`` of real arrays; :func:`abcd` turns both into float arrays.

Free-floating plants (the orbiter is not attitude-controlled) keep exact zero
eigenvalues for the conserved angular momentum. Analyses take ``n_rigid``, the
number of such eigenvalues, and discount the ``n_rigid`` eigenvalues nearest
the origin; :func:`flexible_eigenvalues` checks that they really are near zero.
"""

from __future__ import annotations

import numpy as np

try:  # python-control is a hard dependency, but keep this module importable alone
    import control
except ImportError:  # pragma: no cover
    control = None


class RigidModeError(ValueError):
    """The eigenvalues declared rigid (at the origin) are not near the origin."""


def abcd(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(A, B, C, D)`` as 2-D float arrays for a StateSpace or a 4-tuple.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        The system, or its matrices ``(A, B, C, D)`` (A in 1/s; B, C, D in the
        units of the system's inputs and outputs).

    Returns
    -------
    A, B, C, D : numpy.ndarray
        The matrices as 2-D float arrays, shapes (n, n), (n, m), (p, n), (p, m).

    Raises
    ------
    TypeError
        If ``sys`` is neither a ``control.StateSpace`` nor a 4-tuple or 4-list.
    ValueError
        If ``A`` is not square or the shapes of B, C and D do not match it.
    """
    if control is not None and isinstance(sys, control.StateSpace):
        mats = (sys.A, sys.B, sys.C, sys.D)
    elif isinstance(sys, tuple | list) and len(sys) == 4:
        mats = sys
    else:
        raise TypeError(
            f"expected a control.StateSpace or an (A, B, C, D) tuple, got {type(sys).__name__}"
        )
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in mats)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    if B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
        raise ValueError(
            f"inconsistent shapes: A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}"
        )
    return A, B, C, D


def siso_abcd(sys, what: str = "this analysis"):
    """Return ``(A, B, C, D)`` of a SISO system, or raise ValueError naming its shape.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        The system, as :func:`abcd`.
    what : str, optional
        Name of the caller, used in the error message.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        The matrices (A in 1/s), shapes (n, n), (n, 1), (1, n), (1, 1).

    Raises
    ------
    ValueError
        If the system has more than one input or output.
    """
    A, B, C, D = abcd(sys)
    if D.shape != (1, 1):
        raise ValueError(f"{what} needs a SISO system; got {D.shape[0]} output(s) "
                         f"x {D.shape[1]} input(s)")
    return A, B, C, D


def rigid_tolerance(A: np.ndarray) -> float:
    """Modulus below which an eigenvalue of ``A`` counts as a numerical zero (rad/s).

    A defective double zero of a matrix with norm ``a`` splits by about
    ``sqrt(eps * a)``; the tolerance is a hundred times that.

    Parameters
    ----------
    A : numpy.ndarray
        Square state matrix (1/s).

    Returns
    -------
    float
        The tolerance (rad/s), ``100 sqrt(eps max(1, ||A||_1))``.
    """
    scale = max(1.0, float(np.linalg.norm(A, 1)))
    return 100.0 * np.sqrt(np.finfo(float).eps * scale)


def flexible_eigenvalues(eigs: np.ndarray, n_rigid: int, A: np.ndarray | None = None,
                         tol: float | None = None) -> np.ndarray:
    """Drop the ``n_rigid`` eigenvalues nearest the origin and return the rest.

    Parameters
    ----------
    eigs : array_like of complex
        Eigenvalues (1/s).
    n_rigid : int
        Number of eigenvalues declared rigid (at the origin); 0 or less keeps all.
    A : numpy.ndarray, optional
        State matrix (1/s) whose :func:`rigid_tolerance` is the default ``tol``.
    tol : float, optional
        Largest modulus (rad/s) a dropped eigenvalue may have; default
        :func:`rigid_tolerance` of ``A``, else 1e-5.

    Returns
    -------
    numpy.ndarray of complex
        The remaining eigenvalues (1/s), in their original order.

    Raises
    ------
    ValueError
        If ``n_rigid`` exceeds the number of eigenvalues.
    RigidModeError
        If a dropped eigenvalue is farther from the origin than ``tol``.
    """
    eigs = np.asarray(eigs, dtype=complex)
    if n_rigid <= 0:
        return eigs
    if n_rigid > eigs.size:
        raise ValueError(f"n_rigid={n_rigid} exceeds the number of eigenvalues {eigs.size}")
    order = np.argsort(np.abs(eigs), kind="stable")
    dropped = eigs[order[:n_rigid]]
    limit = tol if tol is not None else (rigid_tolerance(A) if A is not None else 1e-5)
    if np.max(np.abs(dropped)) > limit:
        raise RigidModeError(
            f"{n_rigid} eigenvalues were declared rigid (at the origin) but the "
            f"{n_rigid}-th smallest has modulus {np.max(np.abs(dropped)):.3g} > {limit:.3g}"
        )
    return eigs[np.sort(order[n_rigid:])]


def spectral_abscissa(A: np.ndarray, n_rigid: int = 0) -> float:
    """Largest real part of the eigenvalues of ``A`` after discounting rigid modes (1/s).

    Parameters
    ----------
    A : numpy.ndarray
        Square state matrix (1/s).
    n_rigid : int, optional
        Eigenvalues at the origin to discount, as :func:`flexible_eigenvalues`.

    Returns
    -------
    float
        The spectral abscissa (1/s); ``-inf`` when no eigenvalue is left.
    """
    lam = flexible_eigenvalues(np.linalg.eigvals(A), n_rigid, A)
    return float(np.max(lam.real)) if lam.size else -np.inf

