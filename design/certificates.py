"""Stability and pointing-error certificates: Lyapunov (scipy) and LMIs (cvxpy + Clarabel).

All functions take the *flexible part* of a closed loop: free eigenvalues at
the origin must be split off first (:func:`split_free`), since no Lyapunov
matrix exists for them. Certificates are checked independently of the solver
that produced them:

* :func:`lyapunov_certificate` solves ``(A + αI)^T X + X (A + αI) = -I`` and
  proves ``Re λ(A) < -α`` when ``X ≻ 0`` and the residual ``R`` (the equation
  error) satisfies ``||R||_2 < 1`` (then ``(A + αI)^T X + X (A + αI) ≺ 0``). Its
  ``margin`` is the smallest eigenvalue of ``X^-1`` relative to ``2 ||A + αI||``:
  in ``[-1, 1]``, positive iff ``X ≻ 0``, continuous through zero where an
  eigenvalue crosses ``Re s = -α`` (X passes through infinity there; X is never
  singular elsewhere, by the inertia theorem), so it can serve as a constraint
  for an optimiser. :func:`flexible_certificate` applies it to a closed loop
  with free eigenvalues, in modal or in Schur coordinates.
* :func:`lmi_decay_certificate` finds ``X ⪰ I`` with ``(A + αI)^T X + X (A + αI) ⪯ -εI``.
* :func:`energy_to_peak_bound`: ``sup_t |e(t)| <= γ ||d||_2`` (generalised H2 norm,
  LMI and exact gramian value); :func:`hinf_bound`: bounded-real lemma.

LMIs are solved on balanced (:func:`balanced_truncation`) or modal
(:func:`modal_form`, unit-norm real eigenvectors) realisations, which Clarabel
needs (``anchors.md`` finding 5). Units: A in 1/s; B, C in the caller's units;
γ in output units per input unit (per N*s^(1/2) of input energy for the
energy-to-peak bound).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg

from arcsec.design.balance import balance
from arcsec.design.schur import schur_by_distance


@dataclass(frozen=True)
class StateSpaceParts:
    """``(A, B, C)`` of one part of a split or transformed model.

    Attributes
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix, state units per input unit per s (n x m).
    C : numpy.ndarray
        Output matrix, output units per state unit (p x n).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


def flexible_schur(A: np.ndarray, n_rigid: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Ordered real Schur form ``A = Z T Z^T`` with all but the ``n_rigid`` smallest first.

    The ``n_rigid`` eigenvalues nearest the origin must be smaller than the others
    by a factor 100 or more.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    n_rigid : int
        Number of free eigenvalues at (or next to) the origin.

    Returns
    -------
    T : numpy.ndarray
        Quasi-triangular Schur factor, 1/s.
    Z : numpy.ndarray
        Orthogonal Schur vectors.
    m : int
        ``n - n_rigid``: the leading ``m`` Schur vectors span the invariant subspace
        of the flexible eigenvalues.

    Raises
    ------
    ValueError
        If the Schur form does not sort ``n - n_rigid`` eigenvalues first, or the free
        eigenvalues are not separated from the flexible ones by the factor 100.
    """
    n = A.shape[0]
    T, Z, sdim, mags = schur_by_distance(A, np.abs, n_rigid, nearest_first=False)
    if n_rigid and mags[n_rigid] < 100 * mags[n_rigid - 1]:
        raise ValueError(f"free eigenvalues (|s| <= {mags[n_rigid - 1]:.3g}) are not separated "
                         f"from the flexible ones (|s| >= {mags[n_rigid]:.3g})")
    if sdim != n - n_rigid:
        raise ValueError(f"expected {n - n_rigid} flexible eigenvalues, the Schur form "
                         f"sorted {sdim}")
    return T, Z, sdim


def split_free(A: np.ndarray, B: np.ndarray, C: np.ndarray,
               n_rigid: int) -> tuple[StateSpaceParts, StateSpaceParts]:
    """Split ``(A, B, C)`` into its flexible part and its ``n_rigid`` free eigenvalues.

    Ordered real Schur form of the diagonally balanced ``A`` (flexible
    eigenvalues first), then the Sylvester equation ``T11 Y - Y T22 = -T12``
    block-diagonalises it; the transfer function is the sum of the two parts.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray
        Input matrix (n x m).
    C : numpy.ndarray
        Output matrix (p x n).
    n_rigid : int
        Number of free eigenvalues at the origin.

    Returns
    -------
    flexible : StateSpaceParts
        The ``n - n_rigid`` flexible states.
    rigid : StateSpaceParts
        The ``n_rigid`` free states.
    """
    Ab, scale = balance(A)
    T, Z, m = flexible_schur(Ab, n_rigid)
    Y = scipy.linalg.solve_sylvester(T[:m, :m], -T[m:, m:], -T[:m, m:])
    Bz, Cz = Z.T @ (B / scale[:, None]), (C * scale[None, :]) @ Z
    flexible = StateSpaceParts(T[:m, :m], Bz[:m] - Y @ Bz[m:], Cz[:, :m])
    rigid = StateSpaceParts(T[m:, m:], Bz[m:], Cz[:, :m] @ Y + Cz[:, m:])
    return flexible, rigid


def modal_form(A: np.ndarray, B: np.ndarray | None = None,
               C: np.ndarray | None = None) -> tuple[StateSpaceParts, float]:
    """Real block-diagonal modal realisation (unit-norm eigenvector columns) and cond(V).

    Each complex pair ``a ± jb`` becomes the block ``[[a, b], [-b, a]]`` (LAPACK
    returns the pairs of a real matrix consecutively, positive imaginary part
    first). ``A`` must be diagonalisable: split free eigenvalues off first.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    B : numpy.ndarray, optional
        Input matrix (n x m); default an empty (n x 0) matrix.
    C : numpy.ndarray, optional
        Output matrix (p x n); default an empty (0 x n) matrix.

    Returns
    -------
    parts : StateSpaceParts
        The modal ``(A, B, C)``, same units as the input.
    cond : float
        2-norm condition number of the real eigenvector matrix (dimensionless).
    """
    lam, V = np.linalg.eig(A)
    cols, blocks, i = [], [], 0
    while i < lam.size:
        v = V[:, i]
        if lam[i].imag == 0:
            cols.append(v.real / np.linalg.norm(v.real))
            blocks.append(np.array([[lam[i].real]]))
            i += 1
            continue
        a, b = lam[i].real, lam[i].imag
        scale = math.hypot(np.linalg.norm(v.real), np.linalg.norm(v.imag))
        cols += [v.real / scale, v.imag / scale]
        blocks.append(np.array([[a, b], [-b, a]]))
        i += 2
    T = np.column_stack(cols)
    Am = scipy.linalg.block_diag(*blocks)
    Bm = np.linalg.solve(T, B) if B is not None else np.zeros((A.shape[0], 0))
    Cm = C @ T if C is not None else np.zeros((0, A.shape[0]))
    return StateSpaceParts(Am, Bm, Cm), float(np.linalg.cond(T))


@dataclass(frozen=True)
class LyapunovCertificate:
    """Solution of ``(A + αI)^T X + X (A + αI) = -I`` and its independent check (see module).

    Attributes
    ----------
    X : numpy.ndarray
        The Lyapunov matrix, s.
    decay : float
        Decay rate ``α`` to be proved, 1/s.
    margin : float
        Smallest eigenvalue of ``X^-1`` over ``2 ||A + αI||_2``, in ``[-1, 1]``
        (dimensionless; positive iff ``X ≻ 0``).
    residual : float
        2-norm of the equation error ``(A + αI)^T X + X (A + αI) + I`` (dimensionless).
    min_eig : float
        Smallest eigenvalue of ``X``, s.
    """

    X: np.ndarray
    decay: float
    margin: float
    residual: float
    min_eig: float

    @property
    def certified(self) -> bool:
        """True when X ≻ 0 and the residual is below 1 (a proof of ``Re λ < -decay``)."""
        return self.min_eig > 0 and self.residual < 1.0

    def to_dict(self) -> dict:
        """The scalar results as JSON-ready values.

        Returns
        -------
        dict
            ``decay`` (1/s), ``margin`` and ``residual`` (dimensionless), ``min_eig`` (s)
            and ``certified``.
        """
        return {"decay": self.decay, "margin": self.margin, "residual": self.residual,
                "min_eig": self.min_eig, "certified": self.certified}


def lyapunov_certificate(A: np.ndarray, decay: float = 0.0) -> LyapunovCertificate:
    """Lyapunov certificate of decay rate ``decay`` for ``A`` (scipy Bartels-Stewart).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    decay : float, optional
        Decay rate ``α`` to prove, ``Re λ(A) < -α``, 1/s.

    Returns
    -------
    LyapunovCertificate
        ``X``, its margin and the residual check.
    """
    As = A + decay * np.eye(A.shape[0])
    X = scipy.linalg.solve_continuous_lyapunov(As.T, -np.eye(A.shape[0]))
    X = 0.5 * (X + X.T)
    mu = np.linalg.eigvalsh(X)
    residual = float(np.linalg.norm(As.T @ X + X @ As + np.eye(A.shape[0]), 2))
    margin = float(np.min(1.0 / mu) / (2 * np.linalg.norm(As, 2)))
    return LyapunovCertificate(X, float(decay), margin, residual, float(mu.min()))


def flexible_certificate(A: np.ndarray, n_rigid: int, decay: float = 0.0, *,
                         modal: bool = True) -> LyapunovCertificate:
    """Lyapunov certificate of the flexible part of ``A`` (``n_rigid`` free eigenvalues removed).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    n_rigid : int
        Number of free eigenvalues at the origin, split off by :func:`flexible_schur`.
    decay : float, optional
        Decay rate to prove, 1/s.
    modal : bool, optional
        True certifies the modal realisation (:func:`modal_form`), in which X is
        block-diagonal and the margin is ``min 2 (-Re λ - decay)`` over
        ``2 max |λ + decay|``; False the Schur realisation of the balanced matrix, a
        genuinely coupled X (an independent check of the same claim).

    Returns
    -------
    LyapunovCertificate
        The certificate of the flexible part.
    """
    T, _, m = flexible_schur(balance(A)[0], n_rigid)
    flexible = T[:m, :m]
    return lyapunov_certificate(modal_form(flexible)[0].A if modal else flexible, decay)


@dataclass(frozen=True)
class LmiCertificate:
    """Outcome of an LMI problem, with the solver status and an independent eigenvalue check.

    Attributes
    ----------
    status : str
        Solver status (cvxpy).
    value : float
        The certified bound: γ (output units per input unit), or the decay rate
        (1/s) for :func:`lmi_decay_certificate`; inf when the solver failed.
    exact : float
        The same quantity computed without LMIs (same units).
    check : float
        Largest eigenvalue of the LMI expression recomputed with numpy.
    check_tol : float
        Largest allowed ``check``: 0 for the strict decay LMI, the solver tolerance
        for the bounds.
    order : int
        Number of states of the model.
    seconds : float
        Solve time, s.
    """

    status: str
    value: float
    exact: float
    check: float
    check_tol: float
    order: int
    seconds: float

    @property
    def certified(self) -> bool:
        """Solved to optimality and the recomputed LMI holds (strictly when ``check_tol`` is 0)."""
        return self.status == "optimal" and (self.check < 0 if self.check_tol == 0
                                             else self.check <= self.check_tol)

    def to_dict(self) -> dict:
        """Every field and ``certified`` as JSON-ready values.

        Returns
        -------
        dict
            The fields (units as in the class) and ``certified``.
        """
        return {"status": self.status, "value": self.value, "exact": self.exact,
                "check": self.check, "check_tol": self.check_tol, "order": self.order,
                "seconds": self.seconds, "certified": self.certified}


def _sym(M):
    return 0.5 * (M + M.T)


def _solve(problem: cp.Problem) -> str:
    """Solve with Clarabel; a solver failure (e.g. near infeasibility) is a status, not an error.

    cvxpy's warning about an inaccurate solution is silenced: the status
    ("optimal_inaccurate") is reported and is not accepted as a certificate.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return "solver_error"
    return problem.status


def lmi_decay_certificate(A: np.ndarray, decay: float, eps: float = 1e-6) -> LmiCertificate:
    """Find ``X ⪰ I`` with ``(A + αI)^T X + X (A + αI) ⪯ -eps I`` (cvxpy + Clarabel).

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n).
    decay : float
        Decay rate ``α`` to certify, 1/s.
    eps : float, optional
        Strictness margin of the LMI, s^-1 times the units of X (dimensionless for X ⪰ I).

    Returns
    -------
    LmiCertificate
        ``value`` is ``decay`` (1/s) when certified; ``exact`` is ``-max Re λ(A)`` (1/s).
    """
    start = time.perf_counter()
    n = A.shape[0]
    As = A + decay * np.eye(n)
    X = cp.Variable((n, n), symmetric=True)
    lyap = As.T @ X + X @ As
    problem = cp.Problem(cp.Minimize(cp.trace(X)),
                         [X >> np.eye(n), _sym(lyap) << -eps * np.eye(n)])
    status = _solve(problem)
    if X.value is None:
        check = math.inf
    else:
        Xv = _sym(X.value)
        check = max(float(np.linalg.eigvalsh(_sym(As.T @ Xv + Xv @ As)).max()),
                    float(-np.linalg.eigvalsh(Xv).min()))
    exact = float(-np.linalg.eigvals(A).real.max())
    return LmiCertificate(status, float(decay), exact, check, 0.0, n,
                          time.perf_counter() - start)


@dataclass(frozen=True)
class BalancedModel:
    """Balanced truncation: reduced ``parts``, Hankel singular values, H∞ error bound.

    Attributes
    ----------
    parts : StateSpaceParts
        The reduced balanced ``(A, B, C)``.
    hankel : numpy.ndarray
        All Hankel singular values, descending (output units per input unit).
    error_bound : float
        H∞ error bound ``2 Σ`` of the discarded values (output units per input unit).
    """

    parts: StateSpaceParts
    hankel: np.ndarray
    error_bound: float


def _sqrt_psd(W: np.ndarray) -> np.ndarray:
    """A factor ``L`` with ``L L^T = W`` for a symmetric positive semi-definite ``W``."""
    w, V = np.linalg.eigh(_sym(W))
    return V * np.sqrt(np.clip(w, 0.0, None))


def balanced_truncation(A: np.ndarray, B: np.ndarray, C: np.ndarray, *,
                        rtol: float = 1e-6, max_order: int | None = None) -> BalancedModel:
    """Square-root balanced truncation of a stable ``(A, B, C)``.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, 1/s (n x n), Hurwitz.
    B : numpy.ndarray
        Input matrix (n x m).
    C : numpy.ndarray
        Output matrix (p x n).
    rtol : float, optional
        Keep the states whose Hankel singular value exceeds ``rtol`` times the largest.
    max_order : int, optional
        Largest number of states kept (default: no limit).

    Returns
    -------
    BalancedModel
        The reduced model, the Hankel singular values and the H∞ error bound.

    Raises
    ------
    ValueError
        If ``A`` is not stable.
    """
    if np.linalg.eigvals(A).real.max() >= 0:
        raise ValueError("balanced truncation needs a stable model")
    Wc = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    Lc, Lo = _sqrt_psd(Wc), _sqrt_psd(Wo)
    U, s, Vt = np.linalg.svd(Lo.T @ Lc)
    r = int(np.sum(s > rtol * s[0]))
    if max_order is not None:
        r = min(r, max_order)
    root = 1 / np.sqrt(s[:r])
    T = Lc @ Vt[:r].T * root
    Ti = (root[:, None] * U[:, :r].T) @ Lo.T
    return BalancedModel(StateSpaceParts(Ti @ A @ T, Ti @ B, C @ T), s,
                         float(2 * s[r:].sum()))


def _normalised(parts: StateSpaceParts) -> tuple[np.ndarray, np.ndarray, float]:
    """``B/||B||``, ``C/||C||`` and the factor ``||B|| ||C||`` that restores the gain."""
    b, c = np.linalg.norm(parts.B, 2), np.linalg.norm(parts.C, 2)
    return parts.B / b, parts.C / c, float(b * c)


def energy_to_peak_bound(parts: StateSpaceParts) -> LmiCertificate:
    """Generalised H2 norm γ: ``sup_t |e(t)|_2 <= γ ||d||_2`` for a stable strictly proper model.

    LMI: minimise t over ``P ⪰ 0`` with ``A P + P A^T + B B^T ⪯ 0`` and
    ``C P C^T ⪯ t I``, γ = sqrt(t).

    Parameters
    ----------
    parts : StateSpaceParts
        Stable strictly proper ``(A, B, C)``, A in 1/s.

    Returns
    -------
    LmiCertificate
        ``value`` γ (output units per N*s^(1/2) of input energy, for a torque input);
        ``exact`` is ``sqrt(λmax(C Wc C^T))`` with the controllability gramian ``Wc``.
    """
    start = time.perf_counter()
    A, (B, C, unit) = parts.A, _normalised(parts)
    n = A.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    problem = cp.Problem(cp.Minimize(t), [P >> 0, _sym(A @ P + P @ A.T) + B @ B.T << 0,
                                          _sym(C @ P @ C.T) << t * np.eye(C.shape[0])])
    status = _solve(problem)
    Wc = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    exact = unit * math.sqrt(max(float(np.linalg.eigvalsh(_sym(C @ Wc @ C.T)).max()), 0.0))
    if P.value is None:
        return LmiCertificate(status, math.inf, exact, math.inf, 0.0, n,
                              time.perf_counter() - start)
    Pv = _sym(P.value)
    check = float(np.linalg.eigvalsh(_sym(A @ Pv + Pv @ A.T) + B @ B.T).max())
    return LmiCertificate(status, unit * math.sqrt(max(float(t.value), 0.0)), exact, check,
                          1e-6, n, time.perf_counter() - start)


def hinf_bound(parts: StateSpaceParts) -> LmiCertificate:
    """H∞ norm bound γ by the bounded-real lemma (strictly proper model).

    Minimise γ over ``X ≻ 0`` with ``[[A^T X + X A, X B, C^T], [B^T X, -γ I, 0],
    [C, 0, -γ I]] ⪯ 0``.

    Parameters
    ----------
    parts : StateSpaceParts
        Stable strictly proper ``(A, B, C)``, A in 1/s.

    Returns
    -------
    LmiCertificate
        ``value`` γ (output units per input unit); ``exact`` is the peak of
        ``σmax(G(jω))`` on a dense grid around the modal frequencies (a lower bound of
        the true norm).
    """
    start = time.perf_counter()
    A, (B, C, unit) = parts.A, _normalised(parts)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    M = cp.bmat([[A.T @ X + X @ A, X @ B, C.T],
                 [B.T @ X, -g * np.eye(m), np.zeros((m, p))],
                 [C, np.zeros((p, m)), -g * np.eye(p)]])
    problem = cp.Problem(cp.Minimize(g), [X >> 0, _sym(M) << 0])
    status = _solve(problem)
    lam = np.abs(np.linalg.eigvals(A))
    omega = np.unique(np.concatenate([np.geomspace(lam.min() / 100, lam.max() * 100, 4000),
                                      np.abs(np.linalg.eigvals(A).imag)]))
    resolvent = np.linalg.solve(1j * omega[:, None, None] * np.eye(n) - A, B)
    exact = unit * float(max(np.linalg.svd(C @ r, compute_uv=False)[0] for r in resolvent))
    if X.value is None:
        return LmiCertificate(status, math.inf, exact, math.inf, 0.0, n,
                              time.perf_counter() - start)
    Xv, gv = _sym(X.value), float(g.value)
    Mv = np.block([[A.T @ Xv + Xv @ A, Xv @ B, C.T], [B.T @ Xv, -gv * np.eye(m),
                                                       np.zeros((m, p))],
                   [C, np.zeros((p, m)), -gv * np.eye(p)]])
    check = float(np.linalg.eigvalsh(_sym(Mv)).max())
    return LmiCertificate(status, unit * gv, exact, check, 1e-6 * max(gv, 1.0), n,
                          time.perf_counter() - start)
