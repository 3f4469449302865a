"""Transmission zeros against closed forms, QZ on the whole pencil, and the pencil itself.

Every zero returned must make the Rosenbrock matrix ``[[A - zI, b], [c, d]]``
singular (smallest singular value at rounding level); the count must be the
state dimension less the relative degree; on systems of relative degree up to 2
the zeros equal the finite eigenvalues of the pencil by QZ (to 1e-10 relative; 1e-9
on the 200-state flexible benchmark loop, where the absolute rounding of either
method, about eps ||A||, is largest relative to its slowest zero). At relative degree 3
QZ splits the infinite eigenvalues' Jordan block by about sqrt(eps) and reports
spurious finite zeros near 1e8, which the deflation does not.
"""

import numpy as np
import pytest
import scipy.linalg

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.zeros import ZERO_LIMIT, transmission_zeros
from arcsec.plants.modal import benchmark_plant


def pencil_zeros(A, b, c, d) -> np.ndarray:
    """Finite eigenvalues of the whole Rosenbrock pencil by QZ, A balanced (the former method)."""
    n = A.shape[0]
    _, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    M = np.block([[A * s[None, :] / s[:, None], b / s[:, None]], [c * s[None, :], d]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = scipy.linalg.eigvals(M, N, homogeneous_eigvals=True)
    finite = np.abs(beta) > np.abs(alpha) / ZERO_LIMIT
    return alpha[finite] / beta[finite]


def rosenbrock_rank_gap(A, b, c, d, z) -> float:
    """sigma_min / sigma_max of the Rosenbrock matrix at z."""
    M = np.block([[A - z * np.eye(A.shape[0]), b], [c, d]])
    sv = np.linalg.svd(M, compute_uv=False)
    return sv[-1] / sv[0]


def same_set(z0, z1) -> float:
    """Largest relative distance of a nearest-neighbour matching of two zero sets."""
    assert z0.size == z1.size
    rest, worst = list(z1), 0.0
    for z in sorted(z0, key=abs, reverse=True):
        j = int(np.argmin([abs(z - w) for w in rest]))
        worst = max(worst, abs(z - rest.pop(j)) / max(abs(z), 1e-300))
    return worst


def random_system(rng, n: int, degree: int):
    """A random SISO system of relative degree ``degree`` (c orthogonal to b, ..., A^(r-2) b)."""
    A, b, c = rng.normal(size=(n, n)), rng.normal(size=(n, 1)), rng.normal(size=(1, n))
    if degree > 1:
        K = np.hstack([np.linalg.matrix_power(A, i) @ b for i in range(degree - 1)])
        Q, _ = np.linalg.qr(K)
        c = c - (c @ Q) @ Q.T
    d = np.array([[rng.normal()]]) if degree == 0 else np.zeros((1, 1))
    return A, b, c, d


def test_closed_form_zeros_of_a_lightly_damped_transfer():
    # G = (s + 2)(s^2 + 0.06 s + 9) / ((s + 1)(s^2 + 0.1 s + 25)(s + 5)(s + 7)), controllable form
    num = np.polymul([1, 2], [1, 0.06, 9])
    den = np.polymul(np.polymul([1, 1], [1, 0.1, 25]), np.polymul([1, 5], [1, 7]))
    n = den.size - 1
    A = np.zeros((n, n))
    A[0] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    b = np.zeros((n, 1))
    b[0] = 1.0
    c = np.zeros((1, n))
    c[0, n - num.size:] = num
    z = np.sort_complex(transmission_zeros((A, b, c, np.zeros((1, 1)))))
    expected = np.sort_complex(np.roots(num).astype(complex))
    assert same_set(expected, z) <= 1e-12


@pytest.mark.parametrize("degree", [0, 1, 2, 3])
def test_random_systems_every_zero_makes_the_pencil_singular(degree):
    rng = np.random.default_rng(degree)
    for _ in range(10):
        n = int(rng.integers(degree + 2, 25))
        A, b, c, d = random_system(rng, n, degree)
        z = transmission_zeros((A, b, c, d))
        assert z.size == n - degree
        assert max(rosenbrock_rank_gap(A, b, c, d, x) for x in z) <= 1e-10
        if degree <= 2:
            assert same_set(pencil_zeros(A, b, c, d), z) <= 1e-10


def test_relative_degree_three_has_no_spurious_zeros_where_qz_has():
    rng = np.random.default_rng(11)
    spurious = 0
    for _ in range(20):
        A, b, c, d = random_system(rng, 22, 3)
        z = transmission_zeros((A, b, c, d))
        assert z.size == 19 and np.max(np.abs(z)) < 1e3
        spurious += pencil_zeros(A, b, c, d).size - z.size
    assert spurious > 0  # the comparison is not vacuous: QZ does report some


@pytest.mark.parametrize("n_modes", [29, 99])
def test_flexible_benchmark_loops_agree_with_qz(n_modes):
    L = pd_rolloff_controller(100.0, 0.5) * benchmark_plant(n_modes)["angle", "torque"]
    mats = tuple(np.asarray(m, dtype=float) for m in (L.A, L.B, L.C, L.D))
    z = transmission_zeros(mats)
    # 4e-10 at the slow real zero of the 200-state loop, whose norm is ~1e8: the division's
    # rounding is eps ||A|| absolute, where QZ's is a little smaller there
    assert same_set(pencil_zeros(*mats), z) <= 1e-9
    assert z.size == L.nstates - 3  # a roll-off PD controller on a torque-to-angle plant


def test_decoupling_zeros_and_degenerate_systems():
    A = np.diag([-1.0, -2.0, -3.0])
    uncontrollable = (A, np.array([[1.0], [1.0], [0.0]]), np.array([[1.0, 2.0, 3.0]]),
                      np.zeros((1, 1)))
    assert same_set(pencil_zeros(*uncontrollable), transmission_zeros(uncontrollable)) <= 1e-14
    assert transmission_zeros((np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)),
                               np.zeros((1, 1)))).size == 0  # an integrator
    identically_zero = (np.eye(2), np.array([[1.0], [0.0]]), np.array([[0.0, 1.0]]),
                        np.zeros((1, 1)))
    assert transmission_zeros(identically_zero).size == 0
    with pytest.raises(ValueError, match="SISO"):
        transmission_zeros((np.eye(2), np.ones((2, 2)), np.ones((1, 2)), np.zeros((1, 2))))
