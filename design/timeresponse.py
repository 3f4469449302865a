"""Exact time responses of continuous LTI models to piecewise-linear inputs.

A first-order hold (FOH) treats the input as linear between samples. For such
an input the sampled response is exact (up to rounding), whatever the step:

    x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1],   y[k] = C x[k] + D u[k],

with ``Phi``, ``Gamma0``, ``Gamma1`` read off one matrix exponential per step
size ``h`` (Van Loan): ``expm(h [[A, B, 0], [0, 0, I/h], [0, 0, 0]])``. Its
first block row is ``[Phi, Gamma0 + Gamma1, Gamma1]``.

Propagation (``method``):

* ``"modal"``: with ``A = V diag(lam) V^-1`` the recursion decouples into one
  scalar recurrence ``z[k+1] = mu z[k] + g[k]``, ``mu = exp(lam h)``, per
  eigenvalue; only one eigenvalue of each complex-conjugate pair is kept (the
  other is its conjugate). The input terms of each mode are exact functions of
  ``lam h`` (:func:`_modal_input_terms`), so no matrix exponential is taken.
  Where the input is nonzero, the input terms of a stretch come from one matrix
  product and all recurrences advance together by a prefix scan
  (:func:`_linear_scan`, ceil(log2 L) vectorised passes for L steps). Where
  the input is zero (before, between and after the pulses of a disturbance) the
  response is the free response ``z[s+j] = exp(lam h j) z[s]``, evaluated in
  closed form. Outputs (and states on request) are formed from ``z`` stretch by
  stretch. The rounding error grows with the condition number of ``V``.
* ``"sequential"``: the recursion in the original coordinates, one
  matrix-vector product per step after the input terms of all steps are
  formed by one matrix product. Always applicable (defective ``A``, e.g. rigid
  modes).
* ``"auto"`` (default): modal when ``cond(V) <= MODAL_COND_LIMIT`` *and* the
  modal path's error bound (:func:`modal_error_bound`) is at most
  :data:`MODAL_ERROR_LIMIT` of the output peak; else, when ``A`` is defective
  only at the origin (free modes of a free-floating vehicle, integrated-gyro
  offsets), "split": a real Schur form ordered with those eigenvalues first and
  a Sylvester solve block-diagonalise ``A`` into a small free block, stepped
  sequentially, and a diagonalisable rest, propagated modally (under the same
  bound); otherwise sequential. When ``A`` is numerically singular the split
  is tried first, since the full eigen-decomposition of a defective matrix
  would be discarded anyway. The condition number alone does not decide: a
  near-defective pair (``k/(s^2 + 2s + k)``, ``k = 1 + 5e-12``, has
  ``cond(V) ~ 5e5``) errs by ``eps·cond(V)^2``, 1e-5 relative, which the bound sees.

Time grids need not be uniform: steps are grouped by size (equal to within the
rounding of the time stamps), with one exponential per distinct size (none on
the modal path). A
repeated time is a zero-length step: the state is unchanged and the input
switches value, which represents an input jump exactly.

Arrays are time-major: ``u`` is ``(N, m)``, ``y`` is ``(N, p)``, ``x`` is
``(N, n)``. Units are those of the model; times are in seconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.linalg

from arcsec.design.balance import balance
from arcsec.design.lti import abcd
from arcsec.design.origin_split import split_origin
from arcsec.design.schur import schur_eigenvectors

try:
    import control
except ImportError:  # pragma: no cover
    control = None

#: Largest eigenvector condition number for which ``method="auto"`` propagates modally.
MODAL_COND_LIMIT = 1e6
#: Largest modal error bound, relative to the output peak, for which ``method="auto"`` keeps
#: the modal path (else it falls back to the exact sequential or split propagation).
MODAL_ERROR_LIMIT = 1e-10
#: Free stretches shorter than this are stepped like forced ones (no power tables).
_SHORT_RUN = 32
#: Forced stretches shorter than this are stepped, not scanned (the scan's fixed cost).
_SHORT_SCAN = 8
#: Distinct step sizes looked for one by one before sorting all steps (np.unique).
_FEW_SIZES = 8
#: Largest ``max Re(lam h) * L`` of a stretch that :func:`_linear_scan` scans; above it its
#: weights (up to ``exp(lam h L)``) could overflow, and inf times an unexcited (zero)
#: coordinate is NaN, so such a stretch is stepped.
_SCAN_GROWTH = 600.0
#: Taylor terms of :func:`_phi_functions` for ``|z| < 1/2`` (remainder below 1e-19).
_PHI_TERMS = 16
#: Their coefficients: ``1/(k+1)!`` (phi1) and ``1/(k+2)!`` (phi2) for ``k = 0..15``.
_PHI_COEFFICIENTS = np.array([[1.0 / math.factorial(k + d) for k in range(_PHI_TERMS)]
                              for d in (1, 2)])
#: Reciprocal condition number below which "auto" treats ``A`` as singular (free modes).
_SINGULAR_RCOND = 1e-10
_METHODS = ("auto", "modal", "sequential")
#: Sylvester solver for quasi-triangular (real Schur form) coefficients: no Schur forms redone.
_GETRF, _GECON = scipy.linalg.lapack.get_lapack_funcs(("getrf", "gecon"), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class TimeResponse:
    """Sampled response: ``t`` (N,) s; ``y`` (N, p); ``x`` (N, n) or None; ``u`` (N, m).

    Arrays compare by identity (``eq=False``).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times (s), shape (N,).
    y : numpy.ndarray
        Outputs (output units, e.g. rad), shape (N, p).
    x : numpy.ndarray or None
        States (state units), shape (N, n); None unless states were requested.
    u : numpy.ndarray
        Inputs (input units, e.g. N or N*m), shape (N, m).
    output_names, input_names, state_names : tuple of str
        Labels of the columns of ``y``, ``u`` and ``x``.
    method : str
        Propagation used: "modal", "split" or "sequential".
    error_bound : float
        The modal path's bound on ``max|Δy|`` (output units, :func:`modal_error_bound`;
        NaN for the sequential path).
    """

    t: np.ndarray
    y: np.ndarray
    x: np.ndarray | None
    u: np.ndarray
    output_names: tuple[str, ...]
    input_names: tuple[str, ...]
    state_names: tuple[str, ...]
    method: str
    error_bound: float = float("nan")

    def to_dataframe(self):
        """Outputs, inputs and (when kept) states as columns, indexed by ``t_s``."""
        import pandas as pd

        blocks = [(self.y, self.output_names), (self.u, self.input_names)]
        if self.x is not None:
            blocks.append((self.x, self.state_names))
        data = np.hstack([b for b, _ in blocks])
        columns = [name for _, names in blocks for name in names]
        return pd.DataFrame(data, index=pd.Index(self.t, name="t_s"), columns=columns)


@dataclass(frozen=True, eq=False)
class FohDiscretisation:
    """Exact FOH step of length ``h`` (s): ``x+ = phi x + gamma0 u + gamma1 u+``.

    Attributes
    ----------
    h : float
        Step length (s).
    phi : numpy.ndarray
        State transition ``e^{A h}`` (dimensionless), shape (n, n).
    gamma0, gamma1 : numpy.ndarray
        Input matrices for the inputs at the start and the end of the step (state units
        per input unit), shape (n, m).
    """

    h: float
    phi: np.ndarray
    gamma0: np.ndarray
    gamma1: np.ndarray


def foh_discretise(sys, h: float) -> FohDiscretisation:
    """FOH matrices for step ``h`` >= 0 (s) from one Van Loan matrix exponential.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        Continuous model or its ``(A, B, C, D)`` (A in 1/s), as :func:`design.lti.abcd`.
    h : float
        Step length (s); ``h = 0`` (an input jump) gives ``phi = I`` and zero ``gamma``
        without an exponential.

    Returns
    -------
    FohDiscretisation
        The step matrices.
    """
    A, B, _, _ = abcd(sys)
    n, m = B.shape
    if h == 0:
        return FohDiscretisation(h=0.0, phi=np.eye(n), gamma0=np.zeros((n, m)),
                                 gamma1=np.zeros((n, m)))
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * h
    M[:n, n:n + m] = B * h
    M[n:n + m, n + m:] = np.eye(m)
    E = scipy.linalg.expm(M)
    gamma1 = E[:n, n + m:]
    return FohDiscretisation(h=float(h), phi=E[:n, :n], gamma0=E[:n, n:n + m] - gamma1,
                             gamma1=gamma1)


def _group_steps(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``diff(t)`` grouped into sizes equal to within the rounding of the time stamps:
    the distinct sizes (s) and, per step, the index of its size among them."""
    h = np.diff(t)
    quantum = 64 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(t))))
    rounded = np.round(h / quantum)
    keys, todo = [], np.ones(h.size, dtype=bool)
    while todo.any() and len(keys) < _FEW_SIZES:  # a sample grid has few step sizes
        keys.append(rounded[np.argmax(todo)])
        todo &= rounded != keys[-1]
    if todo.any():
        keys, group = np.unique(rounded, return_inverse=True)
    else:
        keys = np.sort(keys)
        group = np.searchsorted(keys, rounded)
    sizes = np.bincount(group, weights=h) / np.bincount(group)
    sizes[keys == 0] = 0.0
    return sizes, group.ravel()


@dataclass(frozen=True, eq=False)
class _Drive:
    """One simulation's input, step by step, as every propagation reads it.

    ``h`` are the distinct step sizes (s, :func:`_group_steps`); ``pairs`` the inputs
    ``[u[k], u[k+1]]`` of every step k, shape (N-1, 2m), which multiply ``[Gamma0,
    Gamma1]``; ``runs`` the maximal stretches ``(first, end, size index, forced)``
    of steps of one size that all have input (``forced``) or none.
    """

    h: np.ndarray
    pairs: np.ndarray
    runs: list[tuple[int, int, int, bool]]

    @property
    def n_samples(self) -> int:
        """Number of samples N (one more than the steps)."""
        return self.pairs.shape[0] + 1


def _drive(t: np.ndarray, u: np.ndarray) -> _Drive:
    """The :class:`_Drive` of the inputs ``u`` (N, m) at the times ``t`` (N,) (s)."""
    h, group = _group_steps(t)
    nonzero = np.zeros(u.shape[0], dtype=bool)
    for column in u.T:  # column by column: numpy's any(axis=1) is slow on few columns
        nonzero |= column != 0
    forced = nonzero[:-1] | nonzero[1:]
    runs = [(first, end, label // 2, bool(label % 2))
            for first, end, label in _runs(2 * group + forced)]
    return _Drive(h=h, pairs=np.hstack([u[:-1], u[1:]]), runs=runs)


def _complex_times_real(a: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``a @ rows.T`` (k, L) for complex ``a`` (k, q), real ``rows`` (L, q): one real product."""
    k = a.shape[0]
    prod = rows @ np.vstack([a.real, a.imag]).T  # (L, 2k)
    out = np.empty((k, rows.shape[0]), dtype=complex)
    out.real = prod[:, :k].T
    out.imag = prod[:, k:].T
    return out


@dataclass(frozen=True, eq=False)
class _ModalBasis:
    """Eigenvalues ``lam`` and eigenvectors ``v`` kept (one per conjugate pair), inverse rows ``w``.

    ``weight`` is 2 for a complex eigenvalue (it stands for its pair) and 1 for a real one.
    """

    lam: np.ndarray
    v: np.ndarray
    w: np.ndarray
    weight: np.ndarray
    cond: float


def _modal_basis(A: np.ndarray) -> _ModalBasis:
    """Eigen-decomposition of ``A``; ``cond``: 1-norm condition number of ``V``, inf if singular."""
    lam, V = np.linalg.eig(A)
    try:
        w = np.linalg.inv(V)
        cond = float(np.linalg.norm(V, 1) * np.linalg.norm(w, 1))
    except np.linalg.LinAlgError:
        w, cond = np.full_like(V, np.nan), np.inf
    keep = lam.imag >= 0
    return _ModalBasis(lam=lam[keep], v=V[:, keep], w=w[keep],
                       weight=np.where(lam[keep].imag > 0, 2.0, 1.0), cond=cond)


def _schur_modal_basis(T: np.ndarray) -> _ModalBasis:
    """:func:`_modal_basis` of a real Schur factor ``T``, from the factor itself
    (:func:`design.schur.schur_eigenvectors`); ``cond`` from the kept vectors and
    rows (each pair's conjugates have the same column and row sums)."""
    lam, v, w = schur_eigenvectors(T)
    weight = np.where(lam.imag > 0, 2.0, 1.0)
    cond = float(np.max(np.abs(v).sum(axis=0), initial=0.0)
                 * np.max((weight[:, None] * np.abs(w)).sum(axis=0), initial=0.0))
    return _ModalBasis(lam=lam, v=v, w=w, weight=weight,
                       cond=cond if np.isfinite(cond) else np.inf)


def modal_error_bound(basis: _ModalBasis, A: np.ndarray, C: np.ndarray, zmax: np.ndarray,
                      span: float, n_steps: int,
                      balanced: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """First-order estimate of ``max_t |Δy(t)|`` (output units) of the modal path.

    Eigenvalue λ_i (right vector
    v_i, left row w_i) contributes at most ``o_i = |C v_i| zmax_i`` to the
    outputs. The eigensolver (LAPACK ``geev``, which balances ``A`` by a
    diagonal similarity ``D``) moves λ_i by at most LAPACK's own bound
    ``δ_i = eps ||D^-1 A D||_1 κ_i`` with ``κ_i = |D^-1 v_i| |w_i D|`` (LAPACK
    Users' Guide §4.8, ``EERRBD = EPSMCH*ABNRM/RCONDE``); the coordinate's
    sensitivity to λ_i is at most its memory ``τ_i = min(span, 1/|Re λ_i|)``
    times its size, so that error is ``o_i δ_i τ_i``. Rounding of the
    transforms, the cancellation between the terms and the ``n_steps``
    recurrences add ``(n + n_steps) eps Σ o_i``. For a near-defective pair both
    ``κ_i`` and the coordinates are ``~1/|λ_1 - λ_2|``, so the estimate grows
    as ``cond(V)^2``, which ``cond(V)`` alone misses.

    Parameters
    ----------
    basis : _ModalBasis
        Kept eigenvalues λ_i (1/s), right vectors, left rows and condition number of ``A``.
    A : numpy.ndarray
        State matrix (1/s), shape (n, n).
    C : numpy.ndarray
        Output matrix (output units per state unit), shape (p, n).
    zmax : numpy.ndarray
        Largest modulus each kept modal coordinate reached over the run (state units).
    span : float
        Duration of the run (s).
    n_steps : int
        Number of steps of the run.
    balanced : (numpy.ndarray, numpy.ndarray), optional
        ``A`` balanced, as :func:`design.balance.balance` returns it, when the caller has
        it already.

    Returns
    -------
    float
        The estimate (output units); inf when the eigenvector matrix is singular.
    """
    eps = np.finfo(float).eps
    if not np.isfinite(basis.cond):
        return np.inf
    Ab, scale = balance(A) if balanced is None else balanced
    kappa = (np.linalg.norm(basis.v / scale[:, None], axis=0)
             * np.linalg.norm(basis.w * scale[None, :], axis=1))
    out = np.linalg.norm(C @ basis.v, axis=0) * basis.weight * zmax
    sigma = basis.lam.real
    memory = np.where(sigma < 0, np.minimum(span, 1 / np.abs(np.where(sigma < 0, sigma, 1.0))),
                      span)
    delta = eps * np.linalg.norm(Ab, 1) * kappa
    return float(np.sum(out * (delta * memory + (A.shape[0] + n_steps) * eps)))


def _runs(labels: np.ndarray) -> list[tuple[int, int, int]]:
    """Maximal runs ``(first, end, label)`` of equal consecutive ``labels``."""
    if labels.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(labels)) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [labels.size]])
    return [(int(s), int(e), int(labels[s])) for s, e in zip(starts, ends, strict=True)]


def _free_response(observe: np.ndarray, lam_h: np.ndarray, z: np.ndarray,
                   length: int) -> np.ndarray:
    """``Re(observe @ (z * exp(lam_h j)))`` for ``j = 1..length``, shape (length, r).

    ``exp(lam_h (q b + i)) = exp(lam_h q b) exp(lam_h i)`` with ``b ~ sqrt(length)``
    turns the sum over eigenvalues into one matrix product with two short
    exponential tables, without forming the (k, length) coordinates.
    """
    b = int(np.ceil(np.sqrt(length + 1)))
    lo = np.exp(lam_h[:, None] * np.arange(b))                        # (k, b)
    hi = z[:, None] * np.exp(lam_h[:, None] * (b * np.arange(b)))    # (k, b)
    left = (observe[:, None, :] * hi.T[None]).reshape(-1, z.size)     # (r b, k)
    return (left @ lo).reshape(observe.shape[0], -1)[:, 1:length + 1].real.T


def _linear_scan(lam_h: np.ndarray, z0: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``z[j] = exp(lam_h) z[j-1] + g[:, j-1]`` for ``j = 1..L`` from ``z0``, as (k, L).

    In blocks of ``b ~ sqrt(L)`` steps: within a block each coordinate's sums
    ``sum_c exp(lam_h (a - c)) g[c]`` are one batched product with its
    lower-triangular Toeplitz matrix of powers; the values at the block ends then
    follow the same recurrence with ``exp(lam_h b)``, by :func:`_prefix_scan`, and
    enter each block through ``exp(lam_h (a + 1))``. The powers come from ``exp``
    directly, not from repeated products. A stretch shorter than :data:`_SHORT_SCAN`,
    or over which a mode grows by more than ``exp(_SCAN_GROWTH)``, is stepped instead.
    """
    k, length = g.shape
    if length < _SHORT_SCAN or lam_h.real.max(initial=0.0) * length > _SCAN_GROWTH:
        zr, mu, z = np.empty_like(g), np.exp(lam_h), z0
        for j in range(length):
            z = zr[:, j] = mu * z + g[:, j]
        return zr
    b = max(1, math.isqrt(length))
    nb = -(-length // b)
    terms = np.zeros((k, nb * b), dtype=complex)
    terms[:, :length] = g
    terms[:, 0] += np.exp(lam_h) * z0
    powers = np.exp(lam_h[:, None] * np.arange(b + 1))                  # (k, b + 1)
    distance = np.arange(b)[:, None] - np.arange(b)[None, :]
    toeplitz = np.where(distance >= 0, powers[:, np.maximum(distance, 0)], 0.0)  # (k, b, b)
    local = toeplitz @ terms.reshape(k, nb, b).transpose(0, 2, 1)        # (k, b, nb)
    ends = _prefix_scan(lam_h * b, local[:, -1, :])                     # block ends (k, nb)
    local[:, :, 1:] += powers[:, 1:, None] * ends[:, None, :-1]
    return local.transpose(0, 2, 1).reshape(k, nb * b)[:, :length]


def _prefix_scan(lam_h: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``z[j] = exp(lam_h) z[j-1] + g[:, j]`` for ``j = 0..L-1`` from ``z[-1] = 0``, (k, L).

    A prefix scan (Hillis & Steele): after the pass with shift s each column holds
    the sum of its last 2s terms, each weighted by ``exp(lam_h d)`` for its
    distance d; ceil(log2 L) vectorised passes.
    """
    zr = g.copy()
    shift = 1
    while shift < zr.shape[1]:
        zr[:, shift:] += np.exp(lam_h * shift)[:, None] * zr[:, :-shift]
        shift *= 2
    return zr


def _phi_functions(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``phi1(z) = (e^z - 1)/z`` and ``phi2(z) = (e^z - 1 - z)/z^2`` for complex ``z``.

    Taylor series (:data:`_PHI_TERMS` terms, Horner) where ``|z| < 1/2``, where the
    closed forms cancel; the closed forms elsewhere (``phi2 = (phi1 - 1)/z``, which
    loses at most a few bits there). Both to a few rounding errors, relative.
    """
    small = np.abs(z) < 0.5
    zs = np.where(small, z, 0.0)
    series = np.zeros((2, z.size), dtype=complex)  # phi1 and phi2 by one Horner recursion
    for k in range(_PHI_TERMS - 1, -1, -1):
        series *= zs
        series += _PHI_COEFFICIENTS[:, k:k + 1]
    zb = np.where(small, 1.0, z)
    closed1 = np.expm1(zb) / zb
    return (np.where(small, series[0], closed1),
            np.where(small, series[1], (closed1 - 1.0) / zb))


def _modal_input_terms(lam: np.ndarray, h: float, wb: np.ndarray) -> np.ndarray:
    """``[W Gamma0, W Gamma1]`` (k, 2m) of the FOH step ``h`` (s) in modal coordinates.

    For ``z' = lam z + (W B) u`` with ``u`` linear over the step, ``Gamma1 =
    h phi2(lam h) W B`` and ``Gamma0 = h (phi1 - phi2)(lam h) W B``
    (:func:`_phi_functions`): exact per eigenvalue, without the Van Loan exponential
    of the whole model that :func:`foh_discretise` takes. A zero step (an input
    jump) has no input terms.
    """
    if h == 0:
        return np.zeros((lam.size, 2 * wb.shape[1]), dtype=complex)
    phi1, phi2 = _phi_functions(lam * h)
    return np.hstack([(h * (phi1 - phi2))[:, None] * wb, (h * phi2)[:, None] * wb])


def _propagate_modal(basis: _ModalBasis, drive: _Drive, B: np.ndarray, x0: np.ndarray,
                     observe: np.ndarray) -> np.ndarray:
    """``Re(observe @ z[k])`` (N, r) for the modal coordinates ``z`` of the exact FOH recursion,
    and the largest ``|z|`` each coordinate reached.

    Stretches with zero input are free responses ``z[s+j] = exp(lam h j) z[s]``
    (:func:`_free_response`); on the others the input terms come from one
    product per stretch and the recurrences advance by :func:`_linear_scan`.
    """
    wb = basis.w @ B
    gams = [_modal_input_terms(basis.lam, h, wb) for h in drive.h]
    out = np.empty((drive.n_samples, observe.shape[0]))
    z = basis.w @ x0
    zmax = np.abs(z)
    out[0] = (observe @ z).real
    for start, end, grp, is_forced in drive.runs:
        lam_h = basis.lam * drive.h[grp]
        if not is_forced:
            out[start + 1:end + 1] = _free_response(observe, lam_h, z, end - start)
            z = z * np.exp(lam_h * (end - start))
            zmax = np.maximum(zmax, np.abs(z))  # |z| is monotone along a free stretch
            continue
        zr = _linear_scan(lam_h, z, _complex_times_real(gams[grp], drive.pairs[start:end]))
        out[start + 1:end + 1] = (observe @ zr).real.T
        zmax = np.maximum(zmax, np.max(np.abs(zr), axis=1))
        z = zr[:, -1]
    return out, zmax


def _modal_outputs(basis: _ModalBasis, drive: _Drive, B, x0, C, return_states: bool):
    """Outputs, states (on request, else None) and the largest ``|z|`` per modal coordinate."""
    observe = C @ basis.v if not return_states else np.vstack([C @ basis.v, basis.v])
    out, zmax = _propagate_modal(basis, drive, B, x0, observe * basis.weight)
    return out[:, :C.shape[0]], (out[:, C.shape[0]:] if return_states else None), zmax


@dataclass(frozen=True, eq=False)
class _FreeSplit:
    """``A`` block-diagonalised as ``diag(F, R)`` by ``x = T w`` (Schur + Sylvester).

    ``F`` holds the eigenvalues at the origin (free modes: conserved momenta,
    integrator offsets), which make ``A`` defective; ``R`` the rest, which is
    diagonalisable and propagated modally. ``F`` is small and stepped
    sequentially.
    """

    T: np.ndarray
    nf: int
    F: tuple
    R: tuple
    basis: _ModalBasis
    w0: np.ndarray

    def simulate(self, drive: _Drive, return_states: bool, span: float):
        """Outputs, states (or None) and the rest block's :func:`modal_error_bound`."""
        nf = self.nf
        f_discs = [foh_discretise(self.F, h) for h in drive.h]
        wf = _propagate_sequential(drive, f_discs, self.w0[:nf], scan=True)
        Cf, Cr = self.F[2], self.R[2]
        if return_states:
            Cr = np.vstack([Cr, self.T[:, nf:]])
        yr, _, zmax = _modal_outputs(self.basis, drive, self.R[1], self.w0[nf:], Cr, False)
        p = self.F[2].shape[0]
        y = wf @ Cf.T + yr[:, :p]
        x = (wf @ self.T[:, :nf].T + yr[:, p:]) if return_states else None
        bound = modal_error_bound(self.basis, self.R[0], self.R[2], zmax, span,
                                  drive.n_samples - 1)
        return y, x, bound


def _split_free(A: np.ndarray, B: np.ndarray, C: np.ndarray, x0: np.ndarray,
                balanced: tuple[np.ndarray, np.ndarray]):
    """``(split, jordan)``: a :class:`_FreeSplit` of ``A`` (None when it has no free block
    or R is ill-conditioned), and whether the free block's nilpotent part alone makes
    ``A``'s own eigenvector matrix worse conditioned than :data:`MODAL_COND_LIMIT`.

    ``balanced`` is ``(Ab, scale)``: ``A`` balanced by a diagonal similarity
    (:func:`design.balance.balance`), which keeps the rest block's eigenvectors well
    conditioned when states of very different scale (m, rad, controller
    integrals) are mixed. A Jordan block ``[[0, ν], [0, 0]]`` perturbed by ``δ``
    (the eigensolver's ``eps ||Ab||``) has eigenvalues ``±sqrt(ν δ)`` and an
    eigenvector matrix of condition about ``sqrt(ν / δ)`` (larger Jordan blocks
    worse), so ``||F||_1 > MODAL_COND_LIMIT^2 eps ||Ab||_1`` says the modal path
    of ``A`` would be rejected: ``jordan``, and the caller need not try it.
    """
    split = split_origin(A, balanced)
    nf, n, T11 = split.nf, A.shape[0], split.F
    jordan = bool(np.linalg.norm(T11, 1) > MODAL_COND_LIMIT ** 2 * np.finfo(float).eps
                  * np.linalg.norm(balanced[0], 1)) if nf else False
    if nf == 0 or nf == n:
        return None, jordan
    basis = _schur_modal_basis(split.R)
    if basis.cond > MODAL_COND_LIMIT:
        return None, jordan
    Tm, Tinv = split.T, split.Tinv
    Bw, Cw, w0 = Tinv @ B, C @ Tm, Tinv @ x0
    D0 = np.zeros((C.shape[0], B.shape[1]))
    return _FreeSplit(Tm, nf, (T11, Bw[:nf], Cw[:, :nf], D0), (split.R, Bw[nf:], Cw[:, nf:], D0),
                      basis, w0), jordan


def _power(phi: np.ndarray, b: int) -> np.ndarray:
    """``phi^b`` as ``(phi^c)^d phi^e`` with ``b = c d + e``, ``c ~ sqrt(b)``: about 2 sqrt(b)
    products. (Repeated squaring, log2 b products, doubled the error of b plain products
    on a 70-state model in a random basis, where the transients of the powers are large;
    this is within 25 % of them.)"""
    c = max(1, math.isqrt(b))
    d, e = divmod(b, c)
    base = phi
    for _ in range(c - 1):
        base = phi @ base
    power = base
    for _ in range(d - 1):
        power = base @ power
    for _ in range(e):
        power = phi @ power
    return power


def _squared_powers(phi: np.ndarray, count: int) -> np.ndarray:
    """``phi^i`` for ``i = 0..count-1`` as (count, n, n), by doubling: the powers found so
    far times ``phi^(2^k)``, one batched product per doubling."""
    out = np.empty((count, *phi.shape))
    out[0] = np.eye(phi.shape[0])
    have, power = 1, phi
    while have < count:
        more = min(have, count - have)
        out[have:have + more] = out[:more] @ power
        have += more
        if have < count:
            power = power @ power
    return out


def _matrix_powers_times(phi: np.ndarray, x: np.ndarray, length: int,
                         observe: np.ndarray | None = None,
                         squaring: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``phi^j x`` for ``j = 1..length`` as (length, n), with about 2 sqrt(length) products,
    or with ``observe`` (r, n) only ``observe phi^j x`` as (length, r); and ``phi^length x``.

    ``phi^(q b + i) = (phi^b)^q phi^i`` with ``b ~ sqrt(length)``: two short power
    tables and one batched product replace ``length`` sequential mat-vecs. With
    ``observe`` the short table holds ``observe phi^i`` (r rows each, not n), so
    the batched product costs ``r/n`` of the states', and ``phi^b`` comes from
    :func:`_power` (about 2 sqrt(b) products, not b). With ``squaring`` (states
    only) both tables come from :func:`_squared_powers`, about 2 log2(b) batched
    products: as accurate as the plain products only where ``phi`` is well
    conditioned (the split's free block in orthonormal Schur coordinates).
    """
    n = x.size
    b = int(np.ceil(np.sqrt(length + 1)))
    if squaring and observe is not None:
        raise ValueError("squaring forms the states; it takes no observe")
    if squaring:
        low = _squared_powers(phi, b)
        high = _squared_powers(phi @ low[b - 1], b) @ x
    else:
        if observe is None:
            low = np.empty((b, n, n))
            low[0] = np.eye(n)
            for i in range(1, b):
                low[i] = phi @ low[i - 1]
            step = phi @ low[b - 1]
        else:
            low = np.empty((b, *observe.shape))
            low[0] = observe
            for i in range(1, b):
                low[i] = low[i - 1] @ phi
            step = _power(phi, b)
        high = np.empty((b, n))
        high[0] = x
        for q in range(1, b):
            high[q] = step @ high[q - 1]
    r = low.shape[1]
    table = (low.reshape(b * r, n) @ high.T).reshape(b, r, b).transpose(2, 0, 1).reshape(b * b, r)
    if observe is None:
        return table[1:length + 1], table[length]
    q, i = divmod(length, b)
    last = high[q]
    for _ in range(i):
        last = phi @ last
    return table[1:length + 1], last


def _propagate_sequential(drive: _Drive, discs: list[FohDiscretisation], x0: np.ndarray,
                          scan: bool = False,
                          observe: np.ndarray | None = None) -> np.ndarray:
    """States (N, n) by the FOH recursion in the original coordinates, or with ``observe``
    (r, n) only ``observe @ x`` (N, r).

    Steps with input are taken one mat-vec at a time, or with ``scan`` by the
    matrix prefix scan :func:`_matrix_scan` (for the free block of a split:
    eigenvalues at the origin in orthonormal Schur coordinates, where its
    repeated squaring is as accurate as the steps; on an ill-conditioned ``phi``
    it is not, so the general sequential path steps); stretches with zero input
    of more than :data:`_SHORT_RUN` steps are free responses ``x[s+j] = phi^j
    x[s]`` (:func:`_matrix_powers_times`, which with ``observe`` forms only the
    observed part there).
    """
    out = np.empty((drive.n_samples, x0.size if observe is None else observe.shape[0]))
    out[0] = x0 if observe is None else observe @ x0
    x = x0
    for start, end, grp, is_forced in drive.runs:
        d = discs[grp]
        if not is_forced and end - start > _SHORT_RUN:
            out[start + 1:end + 1], x = _matrix_powers_times(d.phi, x, end - start, observe,
                                                             squaring=scan and observe is None)
            continue
        w = drive.pairs[start:end] @ np.hstack([d.gamma0, d.gamma1]).T
        if scan:
            states = _matrix_scan(d.phi, x, w)
        else:
            states = np.empty((end - start, x.size))
            for j in range(end - start):
                x = states[j] = d.phi @ x + w[j]
        out[start + 1:end + 1] = states if observe is None else states @ observe.T
        x = states[-1]
    return out


def _matrix_scan(phi: np.ndarray, x0: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``x[j] = phi x[j-1] + w[j-1]`` for ``j = 1..L`` from ``x0``, as (L, n).

    The prefix scan of :func:`_linear_scan` with matrix weights ``phi^s``
    (repeated squaring): ceil(log2 L) products of the whole stretch.
    """
    xs = w.copy()
    xs[0] += phi @ x0
    power, shift = phi, 1
    while shift < xs.shape[0]:
        xs[shift:] += xs[:-shift] @ power.T
        shift *= 2
        if shift < xs.shape[0]:
            power = power @ power
    return xs


def _check_continuous(sys) -> None:
    """Raise ValueError for a discrete-time python-control model."""
    if control is not None and isinstance(sys, control.StateSpace) and sys.isdtime(strict=True):
        raise ValueError("simulate_foh needs a continuous-time model")


def _singular(Ab: np.ndarray) -> bool:
    """Whether LAPACK's 1-norm condition estimate (``gecon`` on the LU factors) of ``Ab``
    puts its reciprocal below :data:`_SINGULAR_RCOND` (exactly singular included)."""
    lu, _, info = _GETRF(Ab)
    if info > 0:
        return True
    rcond, _ = _GECON(lu, np.linalg.norm(Ab, 1), norm="1")
    return rcond < _SINGULAR_RCOND


def _paths(Ab: np.ndarray | None, method: str) -> tuple[str, ...]:
    """Propagations to try, in order, before the sequential one (always applicable).

    ``Ab`` is the balanced state matrix (:func:`design.balance.balance`; None when ``A`` is empty or
    ``method`` is not "auto").
    "auto" tries "split" first when ``A`` is numerically singular
    (:func:`_singular`): free modes at the origin then make ``A`` defective and the
    full modal basis useless, so its eigen-decomposition would be wasted.
    Otherwise "modal" first.
    """
    if method != "auto" or Ab is None:
        return ("modal",) if method == "modal" else ()
    return ("split", "modal") if _singular(Ab) else ("modal", "split")


def _labels(sys, n: int, m: int, p: int) -> tuple[tuple[str, ...], ...]:
    """(input, output, state) labels: the StateSpace's, else python-control's defaults."""
    if control is not None and isinstance(sys, control.StateSpace):
        return tuple(sys.input_labels), tuple(sys.output_labels), tuple(sys.state_labels)
    return (tuple(f"u[{i}]" for i in range(m)), tuple(f"y[{i}]" for i in range(p)),
            tuple(f"x[{i}]" for i in range(n)))


def simulate_foh(sys, t, u, x0=None, *, return_states: bool = False,
                 method: str = "auto") -> TimeResponse:
    """Exact response of a continuous LTI model to an input linear between samples.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        Continuous-time model or its ``(A, B, C, D)`` (A in 1/s).
    t : array_like of float
        Sample times (s), shape (N,), non-decreasing (a repeated time is an input jump).
    u : array_like of float
        Inputs at the samples (input units, e.g. N or N*m), shape (N, m), or (N,) for one
        input.
    x0 : array_like of float, optional
        Initial state (state units), shape (n,); default zero.
    return_states : bool, optional
        Keep the states in the result.
    method : str, optional
        "auto", "modal" or "sequential" (module docstring).

    Returns
    -------
    TimeResponse
        Outputs (output units), inputs and optionally states at ``t`` (s).

    Raises
    ------
    ValueError
        If ``method`` is unknown, the model is discrete-time, ``t``, ``u`` or ``x0`` have
        the wrong shape or ``t`` decreases or is not finite, or ``method="modal"`` and the
        eigenvector matrix is worse conditioned than :data:`MODAL_COND_LIMIT`.
    """
    _check_method(method)
    _check_continuous(sys)
    A, B, C, D = abcd(sys)
    n, m = B.shape
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("t must be a non-empty 1-D array of finite times")
    if np.any(np.diff(t) < 0):
        raise ValueError("t must be non-decreasing")
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[:, None]
    if u.shape != (t.size, m):
        raise ValueError(f"u must have shape (len(t), m) = ({t.size}, {m}), got {u.shape}")
    x0 = _initial_state(x0, n)
    y, x, label, bound = _response((A, B, C, D), t, u, x0, return_states, method)
    inputs, outputs, states = _labels(sys, n, m, C.shape[0])
    return TimeResponse(t=t, y=y, x=x, u=u, output_names=outputs, input_names=inputs,
                        state_names=states, method=label, error_bound=bound)


def _check_method(method: str) -> None:
    """Raise ValueError for a ``method`` that is not one of :data:`_METHODS`."""
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")


def _initial_state(x0, n: int) -> np.ndarray:
    """``x0`` as a float vector of n entries (zero when None); ValueError otherwise."""
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if x0.shape != (n,):
        raise ValueError(f"x0 must have {n} entries, got {x0.size}")
    return x0


def _response(sys: tuple, t: np.ndarray, u: np.ndarray, x0: np.ndarray, return_states: bool,
              method: str):
    """``(y, x, method used, error bound)`` of :func:`simulate_foh` for checked arguments:
    the matrices ``(A, B, C, D)``, times (N,), inputs (N, m) and the initial state."""
    A, B, C, D = sys
    n = A.shape[0]
    drive = _drive(t, u)
    span = float(t[-1] - t[0])
    if method == "modal" and n == 0:
        raise ValueError("method='modal' needs at least one state; use method='sequential'")

    def acceptable(y, bound):
        peak = float(np.max(np.abs(y + u @ D.T), initial=0.0))
        return method != "auto" or bound <= MODAL_ERROR_LIMIT * peak

    y, x, label, bound = None, None, "sequential", float("nan")
    balanced = balance(A) if method == "auto" and n else None
    paths = list(_paths(None if balanced is None else balanced[0], method))
    while paths:
        path = paths.pop(0)
        if path == "modal":
            basis = _modal_basis(A)
            if basis.cond > MODAL_COND_LIMIT:
                if method == "modal":
                    raise ValueError(f"eigenvector condition number {basis.cond:.3g} exceeds "
                                     f"{MODAL_COND_LIMIT:.0e}; use method='sequential'")
                continue
            y, x, zmax = _modal_outputs(basis, drive, B, x0, C, return_states)
            bound = modal_error_bound(basis, A, C, zmax, span, t.size - 1, balanced)
        else:
            split, jordan = _split_free(A, B, C, x0, balanced)
            if jordan and "modal" in paths:  # A's own modal basis would be rejected
                paths.remove("modal")
            if split is None:
                continue
            y, x, bound = split.simulate(drive, return_states, span)
        label = path
        if acceptable(y, bound):
            break
        y = None
    if y is None:
        discs = [foh_discretise((A, B, C, D), h) for h in drive.h]
        if return_states:
            x = _propagate_sequential(drive, discs, x0)
            y = x @ C.T
        else:
            x, y = None, _propagate_sequential(drive, discs, x0, observe=C)
        label, bound = "sequential", float("nan")
    return y + u @ D.T, x, label, bound


def _input_indices(sys, inputs: Sequence[int | str], m: int) -> list[int]:
    """Indices of the 3 force channels ``inputs`` (indices or input names)."""
    names = _labels(sys, 0, m, 0)[0]
    idx = [names.index(i) if i in names else -1 if isinstance(i, str) else int(i) for i in inputs]
    if len(idx) != 3 or len(set(idx)) != 3 or not all(0 <= i < m for i in idx):
        raise ValueError(f"inputs must name 3 distinct input channels of {names}, got {inputs}")
    return idx


def _output_indices(sys, outputs: Sequence[int | str] | None, p: int) -> list[int]:
    """Indices of the output channels ``outputs`` (indices or output names; None: all)."""
    if outputs is None:
        return list(range(p))
    names = _labels(sys, 0, 0, p)[1]
    idx = [names.index(o) if o in names else -1 if isinstance(o, str) else int(o)
           for o in outputs]
    if not all(0 <= i < p for i in idx):
        raise ValueError(f"outputs must name output channels of {names}, got {outputs}")
    return idx


class ForceProfile(Protocol):
    """A piecewise-linear force (N) along a fixed unit direction, as a disturbance input.

    Attributes
    ----------
    start_s : float
        When the force begins (s, >= 0).
    direction : tuple of float
        Unit vector (x, y, z) it acts along (dimensionless).
    """

    start_s: float
    direction: tuple[float, float, float]

    def force(self, t: np.ndarray) -> np.ndarray:
        """The force at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            Times (s).

        Returns
        -------
        numpy.ndarray
            Force magnitude along :attr:`direction` (N), the shape of ``t``.
        """
        ...

    def breakpoints(self):
        """Knots: a record of arrays ``t_s`` (s) and ``force_n`` (N), both sides of each jump."""
        ...


def simulate_profile(sys, profile: ForceProfile, t_end: float, dt: float,
                     inputs: Sequence[int | str], x0=None, *, return_states: bool = False,
                     method: str = "auto",
                     outputs: Sequence[int | str] | None = None) -> TimeResponse:
    """Exact response to a piecewise-linear force profile on ``t = 0, dt, ..., <= t_end`` (s).

    The force vector (N) along ``profile.direction`` drives the three input
    channels ``inputs``; other inputs are zero, and the force is its magnitude
    times the fixed direction, so the simulation is driven through the one column
    ``B[:, inputs] direction`` (and ``D`` likewise). The profile knots (including both
    sides of each jump) are inserted into the simulation grid, so the response at
    every sample is exact wherever the knots fall; knots within ``1e-9 dt`` of a
    sample are moved onto it. At a jump the returned sample is the value just after it.
    ``outputs`` restricts the simulated outputs to those asked for (a closed loop
    with 50 outputs of which 2 are wanted costs about a third); the method and its
    error bound are then chosen on these outputs alone.

    Parameters
    ----------
    sys : control.StateSpace or tuple of array_like
        Continuous-time model, as :func:`simulate_foh`.
    profile : ForceProfile
        The force (N) and its direction.
    t_end : float
        Last sample time at most (s), >= 0.
    dt : float
        Sample spacing (s), > 0.
    inputs : sequence of int or str
        The three force input channels (indices or input names), in x, y, z order.
    x0, return_states, method
        As :func:`simulate_foh`.
    outputs : sequence of int or str, optional
        Output channels to simulate (indices or output names), in the order wanted;
        default all.

    Returns
    -------
    TimeResponse
        The response on the sample grid ``0, dt, ...`` (s): ``y`` holds the
        ``outputs`` (all by default), ``u`` every input channel.

    Raises
    ------
    ValueError
        If ``dt <= 0``, ``t_end < 0`` or either is not finite, the profile starts
        before t = 0, ``inputs`` do not name 3 distinct input channels, or an entry of
        ``outputs`` is not an output of ``sys``.
    """
    if not (dt > 0 and np.isfinite(dt) and t_end >= 0 and np.isfinite(t_end)):
        raise ValueError(f"need dt > 0 and t_end >= 0, got dt={dt}, t_end={t_end}")
    if profile.start_s < 0:
        raise ValueError(f"the profile starts before t = 0 (start_s = {profile.start_s})")
    _check_method(method)
    _check_continuous(sys)
    A, B, C, D = abcd(sys)
    channels = _input_indices(sys, inputs, B.shape[1])
    rows = _output_indices(sys, outputs, C.shape[0])
    grid = np.arange(int(np.floor(t_end / dt + 1e-9)) + 1) * dt

    knots = profile.breakpoints()
    inside = knots.t_s <= grid[-1]
    kt, kf = knots.t_s[inside], knots.force_n[inside]
    nearest = np.clip(np.rint(kt / dt).astype(int), 0, grid.size - 1)
    on_grid = np.abs(kt - grid[nearest]) <= 1e-9 * dt
    kt = np.where(on_grid, grid[nearest], kt)
    free = np.ones(grid.size, dtype=bool)
    free[nearest[on_grid]] = False

    t_all = np.concatenate([grid[free], kt])
    f_all = np.concatenate([profile.force(grid[free]), kf])
    order = np.argsort(t_all, kind="stable")
    t_all, f_all = t_all[order], f_all[order]
    direction = np.asarray(profile.direction, dtype=float)

    # The force is f(t) times a fixed direction: one input column, B[:, channels] direction.
    reduced = (A, B[:, channels] @ direction[:, None], C[rows],
               D[np.ix_(rows, channels)] @ direction[:, None])
    y, x, label, bound = _response(reduced, t_all, f_all[:, None], _initial_state(x0, A.shape[0]),
                                   return_states, method)
    at = np.searchsorted(t_all, grid, side="right") - 1
    u = np.zeros((grid.size, B.shape[1]))
    u[:, channels] = f_all[at, None] * direction
    input_names, output_names, state_names = _labels(sys, A.shape[0], B.shape[1], C.shape[0])
    return TimeResponse(t=grid, y=y[at], x=None if x is None else x[at], u=u,
                        output_names=tuple(output_names[i] for i in rows),
                        input_names=input_names, state_names=state_names, method=label,
                        error_bound=bound)
