"""Schur forms (design.schur): eigenvalues read off the real form, reordering, complex form.

References: ``numpy.linalg.eigvals``, ``scipy.linalg.schur`` with a sort callback
(LAPACK ``dgees`` reorders with the same ``dtrsen``, so the forms must be
bit-identical) and the defining properties of a Schur form.
"""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from arcsec.design.lapack import trevc
from arcsec.design.schur import (
    complex_schur,
    ordered_schur,
    reorder_schur,
    schur_by_distance,
    schur_eigenvalues,
    schur_eigenvectors,
)


def flexible(n: int, rng) -> np.ndarray:
    """A rigid pair, lightly damped modes 0.5-200 rad/s and real poles, in a random basis."""
    w = np.geomspace(0.5, 200.0, n // 2 - 2)
    blocks = [np.array([[0.0, 1.0], [0.0, 0.0]])]
    blocks += [np.array([[0.0, x], [-x, -0.01 * x]]) for x in w]
    A = scipy.linalg.block_diag(*blocks, *(-rng.uniform(1, 50, n - 2 * len(blocks))))
    basis = rng.standard_normal((n, n))
    return basis @ A @ np.linalg.inv(basis)


def matched_error(ours: np.ndarray, ref: np.ndarray) -> float:
    cost = np.abs(ours[:, None] - ref[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


@pytest.mark.parametrize("n", [7, 40])
def test_schur_eigenvalues_are_the_eigenvalues(n):
    A = np.random.default_rng(n).standard_normal((n, n))
    T, _ = scipy.linalg.schur(A, output="real")
    assert matched_error(schur_eigenvalues(T), np.linalg.eigvals(A)) < 1e-12 * n


@pytest.mark.parametrize("n", [9, 30, 61])
def test_ordered_schur_equals_the_sorted_lapack_form(n):
    """Small-modulus eigenvalues first (a complex pair moves together), bit-identical to
    ``scipy.linalg.schur(..., sort=...)``."""
    A = flexible(n, np.random.default_rng(n))
    limit = 3.0
    T, Z, sdim = ordered_schur(A, lambda lam: np.abs(lam) < limit)
    ref = scipy.linalg.schur(A, output="real", sort=lambda re, im: np.hypot(re, im) < limit)
    assert all(np.array_equal(x, y) for x, y in zip((T, Z, sdim), ref, strict=True))
    lam = schur_eigenvalues(T)
    assert 0 < sdim < n
    assert np.all(np.abs(lam[:sdim]) < limit) and np.all(np.abs(lam[sdim:]) >= limit)


@pytest.mark.parametrize("nearest_first", [True, False])
def test_schur_by_distance_splits_the_nearest_eigenvalues(nearest_first):
    """The rigid (Jordan) pair, at modulus ~sqrt(eps) in the random basis, and the slowest
    mode (0.5 rad/s) are the 4 smallest by modulus: split off leading or trailing, with
    A = Z T Z^T kept."""
    n = 30
    A = flexible(n, np.random.default_rng(1))
    ref = np.sort(np.abs(np.linalg.eigvals(A)))
    for count in (0, 4, n):
        T, Z, sdim, d = schur_by_distance(A, np.abs, count, nearest_first=nearest_first)
        assert np.allclose(Z @ T @ Z.T, A, rtol=0, atol=1e-12 * np.abs(A).max())
        assert np.allclose(d, ref, rtol=1e-9, atol=1e-6)
        near = np.abs(schur_eigenvalues(T))
        lead, rest = (near[:sdim], near[sdim:])
        assert sdim == (count if nearest_first else n - count)
        if 0 < count < n:
            small, large = (lead, rest) if nearest_first else (rest, lead)
            assert small.max() < large.min()


@pytest.mark.parametrize("n", [16, 40, 121])
def test_complex_schur_from_the_real_one_is_a_schur_form(n):
    """T upper triangular (exactly), Z unitary and Z T Z^H = A to rounding, the eigenvalues
    those of numpy's eigvals (the rigid pair only to about sqrt(eps))."""
    A = flexible(n, np.random.default_rng(n))
    T, Z = complex_schur(A)
    eps = np.finfo(float).eps
    assert not np.tril(T, -1).any()
    assert np.abs(Z.conj().T @ Z - np.eye(n)).max() < 20 * n * eps
    assert np.abs(Z @ T @ Z.conj().T - A).max() < 20 * n * eps * np.abs(A).max()
    ref = np.linalg.eigvals(A)
    assert matched_error(np.diag(T), ref) < 1e-8 * np.abs(ref).max()


def test_reorder_schur_with_nothing_or_everything_selected_keeps_the_form():
    A = flexible(12, np.random.default_rng(3))
    T, Z = scipy.linalg.schur(A, output="real")
    for select, sdim in ((np.zeros(12, bool), 0), (np.ones(12, bool), 12)):
        T2, Z2, got = reorder_schur(T, Z, select)
        assert got == sdim and np.array_equal(T2, T) and np.array_equal(Z2, Z)


@pytest.mark.parametrize("n", [1, 6, 31, 60])
def test_schur_eigenvectors_are_eigenvectors_and_the_inverse_rows(n):
    """Against the definitions T v = λ v, w T = λ w, and against numpy's inverse of the
    full eigenvector matrix (kept vectors and their conjugates)."""
    rng = np.random.default_rng(n)
    A = flexible(n, rng) if n >= 6 else rng.standard_normal((n, n))
    A[:2, :2] += 0.0 if n < 6 else 1e-3 * np.eye(2)  # split the rigid pair: diagonalisable
    T, _ = scipy.linalg.schur(A, output="real")
    lam, V, W = schur_eigenvectors(T)
    assert lam.size == np.sum(schur_eigenvalues(T).imag >= 0)
    assert np.all(lam.imag >= 0)
    scale = np.linalg.norm(T, 1)
    assert np.max(np.abs(T @ V - V * lam)) < 1e-13 * scale
    assert np.max(np.abs(W @ T - lam[:, None] * W) / np.abs(W).max(axis=1, keepdims=True)) \
        < 1e-13 * scale
    np.testing.assert_allclose(np.linalg.norm(V, axis=0), 1.0, rtol=1e-14)
    pair = lam.imag > 0
    full_V = np.hstack([V, V[:, pair].conj()])
    full_W = np.vstack([W, W[pair].conj()])
    cond = np.linalg.cond(full_V)
    assert np.max(np.abs(full_W - np.linalg.inv(full_V))) < 1e-13 * cond * np.abs(full_W).max()


def test_schur_eigenvectors_of_a_defective_factor_are_not_finite_or_huge():
    """A Jordan block has one eigenvector: the scaled left rows blow up (1/(w v) with w v = 0)."""
    T = np.array([[0.0, 1.0, 0.3], [0.0, 0.0, 2.0], [0.0, 0.0, -1.0]])
    _, _, W = schur_eigenvectors(T)
    assert not np.all(np.isfinite(W)) or np.abs(W).max() > 1e12


def test_trevc_rejects_a_non_square_matrix():
    with pytest.raises(ValueError, match="square"):
        trevc(np.zeros((2, 3)))
