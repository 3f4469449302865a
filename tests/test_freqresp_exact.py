"""Exact frequency responses against an LU solve of (jωI - A) x = B near every mode.

Models: the 60- and 200-state benchmark flexible loops (29 and 99 modes, zeta
= 0.005, PD + roll-off) in their modal coordinates, where an LU solve is
componentwise accurate (in a dense random basis an LU solve itself is only
normwise accurate, about 1e-9 relative near the slow modes, and is no
reference). The reference is ``numpy.linalg.solve`` (LU with partial pivoting) of
the original system at each mode's damped frequency, at its half-power points
and just beside it. The margins are compared with crossings refined by Brent's
method on that LU response. The batched slopes (first and second derivatives) are
checked against central differences of the LU response, and a block-form model with
a rigid body, a defective lightly damped pair and coincident modes (where the
block-diagonal Schur form must keep the eigenvalue groups together) against LU.
"""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.freqresp import SisoResponse
from arcsec.design.margins import MAGNITUDE_FLOOR, loop_margins
from arcsec.plants.modal import benchmark_plant


def loop_matrices(n_modes: int):
    L = pd_rolloff_controller(100.0, 0.5) * benchmark_plant(n_modes)["angle", "torque"]
    return tuple(np.asarray(m, dtype=float) for m in (L.A, L.B, L.C, L.D))


def lu_response(mats, w: float) -> complex:
    A, B, C, D = mats
    x = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
    return complex((C @ x + D)[0, 0])


def mode_frequencies(A) -> np.ndarray:
    lam = np.linalg.eigvals(A)
    lam = lam[(lam.imag > 0) & (-lam.real < 0.3 * np.abs(lam))]
    width = np.abs(lam.real)
    return np.concatenate([lam.imag, lam.imag - width, lam.imag + width, lam.imag * (1 + 1e-7)])


def test_response_matches_lu_near_every_mode_of_a_200_state_model():
    mats = loop_matrices(99)
    assert mats[0].shape == (202, 202)
    w = mode_frequencies(mats[0])
    assert w.size >= 4 * 99
    ref = np.array([lu_response(mats, x) for x in w])
    resp = SisoResponse(mats)
    grid = resp(w)
    assert np.max(np.abs(grid - ref) / np.abs(ref)) <= 1e-12
    sample = w[::7]
    pointwise = np.array([resp.at(x) for x in sample])
    assert np.max(np.abs(pointwise - ref[::7]) / np.abs(ref[::7])) <= 1e-12


def test_slope_matches_a_central_difference_of_the_lu_response():
    mats = loop_matrices(29)
    resp = SisoResponse(mats)
    for w in (0.7, 3.1, 40.0, 400.0):
        value, slope = resp.with_slope(w)
        h = 1e-6 * w
        diff = (lu_response(mats, w + h) - lu_response(mats, w - h)) / (2 * h)
        assert abs(value - lu_response(mats, w)) <= 1e-12 * abs(value)
        assert abs(slope - diff) <= 1e-6 * abs(diff)


def lu_margins(mats, m):
    """GM and PM re-refined around the reported crossings on the LU response (Brent)."""
    def bracket(w):
        return w * (1 - 1e-6), w * (1 + 1e-6)

    pc = min((c for c in m.phase_crossings if c.gain_margin > 1), key=lambda c: c.gain_margin)
    w_pc = scipy.optimize.brentq(lambda w: lu_response(mats, w).imag, *bracket(pc.freq_rad_s),
                                 xtol=1e-300, rtol=1e-15)
    gc = min(m.gain_crossings, key=lambda c: abs(c.phase_margin_deg))
    w_gc = scipy.optimize.brentq(lambda w: abs(lu_response(mats, w)) - 1, *bracket(gc.freq_rad_s),
                                 xtol=1e-300, rtol=1e-15)
    return 1 / abs(lu_response(mats, w_pc)), 180 + math.degrees(np.angle(lu_response(mats, w_gc)))


@pytest.mark.parametrize("n_modes", [29, 99])
def test_margins_within_1e_10_of_the_lu_reference(n_modes):
    mats = loop_matrices(n_modes)
    m = loop_margins(mats)
    gm, pm = lu_margins(mats, m)
    assert m.gain_margin == pytest.approx(gm, rel=1e-10)
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-10)
    for c in m.phase_crossings:
        assert c.magnitude >= MAGNITUDE_FLOOR
        assert abs(lu_response(mats, c.freq_rad_s).imag) <= 1e-9 * c.magnitude


def test_array_slopes_match_central_differences_of_the_lu_response():
    mats = loop_matrices(29)
    resp = SisoResponse(mats)
    w = np.array([0.7, 3.1, 40.0, 400.0])
    value, slope, curvature = resp.with_slope(w, second=True)
    h = 1e-4 * w
    plus = np.array([lu_response(mats, x) for x in w + h])
    minus = np.array([lu_response(mats, x) for x in w - h])
    centre = np.array([lu_response(mats, x) for x in w])
    assert np.all(np.abs(value - centre) <= 1e-12 * np.abs(centre))
    first = (plus - minus) / (2 * h)
    second = (plus - 2 * centre + minus) / h**2
    assert np.all(np.abs(slope - first) <= 1e-5 * np.abs(first))
    assert np.all(np.abs(curvature - second) <= 1e-5 * np.abs(second))
    scalar = np.array([resp.with_slope(x) for x in w])  # one frequency at a time
    assert np.all(np.abs(scalar[:, 0] - value) <= 1e-14 * np.abs(value))
    assert np.all(np.abs(scalar[:, 1] - slope) <= 1e-14 * np.abs(slope))


def _mode(w: float, zeta: float = 0.005) -> np.ndarray:
    return np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])


def defective_model():
    """A rigid body (Jordan block at 0), a defective lightly damped pair (Jordan block of
    a 10 rad/s mode), a mode 1e-10 relative beside it and a repeated one, in block form."""
    M = _mode(10.0)
    blocks = [np.array([[0.0, 1.0], [0.0, 0.0]]),
              np.block([[M, np.eye(2)], [np.zeros((2, 2)), M]]),
              _mode(10.0 * (1 + 1e-10)), _mode(10.0), _mode(10.0), _mode(3.0), _mode(400.0)]
    A = scipy.linalg.block_diag(*blocks)
    rng = np.random.default_rng(3)
    n = A.shape[0]
    return A, rng.uniform(0.5, 1.0, (n, 1)), rng.uniform(0.5, 1.0, (1, n)), np.zeros((1, 1))


def test_unrefined_slopes_are_the_block_form_of_the_exact_ones():
    """scan_with_slope (for root finders to get close) is the unrefined value with the
    derivatives with_slope returns, at O(n) per frequency."""
    mats = loop_matrices(29)
    resp = SisoResponse(mats)
    w = np.concatenate([np.geomspace(0.1, 1e4, 40), mode_frequencies(mats[0])[:8]])
    exact = resp.with_slope(w, second=True)
    rough = resp.scan_with_slope(w, second=True)
    assert len(rough) == 3 and len(resp.scan_with_slope(w)) == 2
    assert np.max(np.abs(rough[0] - resp.scan(w)) / np.abs(rough[0])) <= 1e-10
    assert np.max(np.abs(rough[0] - exact[0]) / np.abs(exact[0])) <= 1e-8
    for k in (1, 2):
        assert np.max(np.abs(rough[k] - exact[k]) / np.abs(exact[k])) <= 1e-14


def test_pole_at_origin_flags_a_rigid_body_only():
    A, B, C, D = defective_model()
    assert SisoResponse((A, B, C, D)).pole_at_origin  # its first block is a double integrator
    flexible = (A[2:, 2:], B[2:], C[:, 2:], D)
    assert not SisoResponse(flexible).pole_at_origin
    for omega, singular in ((1e-6, False), (1e-11, True)):  # σ_min/σ_max 8e-8 and 6e-13
        slow = flexible[0].copy()
        slow[-2:, -2:] = _mode(omega)
        assert SisoResponse((slow, *flexible[1:])).pole_at_origin is singular


def test_defective_and_coincident_modes_stay_exact():
    mats = defective_model()
    w = np.concatenate([np.geomspace(0.01, 1e4, 200), 10 + np.linspace(-0.2, 0.2, 41),
                        3 + np.linspace(-0.05, 0.05, 11)])
    ref = np.array([lu_response(mats, x) for x in w])
    resp = SisoResponse(mats)
    for values, rel in ((resp(w), 1e-12), (resp.with_slope(w)[0], 1e-12), (resp.scan(w), 1e-10)):
        assert np.max(np.abs(values - ref) / np.abs(ref)) <= rel
    assert abs(resp.at(10.0) - lu_response(mats, 10.0)) <= 1e-12 * abs(lu_response(mats, 10.0))


def test_with_io_is_exact_for_another_input_and_output():
    """A response re-targeted to another column and row of B and C (shared reduction)."""
    A, B, C, D = loop_matrices(29)
    rng = np.random.default_rng(7)
    b2, c2 = rng.standard_normal(A.shape[0]), rng.standard_normal(A.shape[0])
    other = SisoResponse((A, B, C, D)).with_io(b2, c2, 0.25)
    mats = (A, b2[:, None], c2[None, :], np.array([[0.25]]))
    w = mode_frequencies(A)
    ref = np.array([lu_response(mats, x) for x in w])
    assert np.max(np.abs(other(w) - ref) / np.abs(ref)) <= 1e-12
    fresh = SisoResponse(mats)
    np.testing.assert_allclose(other.scan(w), fresh.scan(w), rtol=1e-9)


@pytest.mark.parametrize("chained", [True, False])
def test_a_reordering_that_does_not_help_leaves_a_consistent_form(chained):
    """Six identical modes, each driving the next (Jordan chains: a 12-eigenvalue block in
    any order, all of one modulus): the reordering by modulus is tried and dropped, and the
    original Schur form, untouched by the swaps tried on a copy, gives the exact response.
    Uncoupled, the repeated eigenvalues need no block: the decoupling entries between them
    are zero, and every eigenvalue is its own block."""
    A = scipy.linalg.block_diag(*[_mode(10.0)] * 6, _mode(3.0), _mode(400.0))
    for k in range(5 if chained else 0):
        A[2 * k, 2 * k + 2] = 0.5
    rng = np.random.default_rng(5)
    n = A.shape[0]
    mats = (A, rng.uniform(0.5, 1.0, (n, 1)), rng.uniform(0.5, 1.0, (1, n)), np.zeros((1, 1)))
    resp = SisoResponse(mats)
    assert max((g[2] for g in resp._groups), default=1) == (12 if chained else 1)
    w = np.concatenate([np.geomspace(0.1, 1e4, 100), 10 + np.linspace(-0.2, 0.2, 21)])
    ref = np.array([lu_response(mats, x) for x in w])
    assert np.max(np.abs(resp(w) - ref) / np.abs(ref)) <= 1e-12
    assert np.max(np.abs(resp.scan(w) - ref) / np.abs(ref)) <= 1e-10


def _row_by_row_blocks(T: np.ndarray, bound: float):
    """The block-diagonal form by its definition, bottom-up row by row: row i of
    ``T Y = Y D`` beyond its own block reads ``Y_i (D - T_ii I) = T[i, i+1:] Y[i+1:, :]``;
    an entry above ``bound`` merges row i with every block down to that column's."""
    n = T.shape[0]
    lam = np.diag(T)
    Y = np.eye(n, dtype=complex)
    ends = np.arange(1, n + 1)
    larger = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(n - 2, -1, -1):
            g = T[i, i + 1:] @ Y[i + 1:, i + 1:]
            gap = lam[i + 1:] - lam[i]
            y = Y[i, i + 1:]
            np.divide(g, gap, out=y)
            for k, e in larger:
                for c in range(k - i, e - i - 1):
                    y[c] = (g[c] - y[k - i - 1:c] @ T[k:c + i + 1, c + i + 1]) / gap[c]
            if not np.abs(y).max() <= bound:
                far = np.flatnonzero(~(np.abs(y) <= bound))
                end = int(ends[far[-1] + i + 1])
                Y[i + 1:end, i + 1:end] = np.eye(end - i - 1)
                y[:end - i - 1] = 0.0
                ends[i:end] = end
                larger = [(k, e) for k, e in larger if k >= end] + [(i, end)]
    return np.unique(np.concatenate(([0], ends))), Y


@pytest.mark.parametrize("case", ["loop", "clusters", "random", "jordan"])
def test_block_diagonal_form_equals_its_row_by_row_definition(case):
    """``_block_diagonalize`` (LAPACK eigenvectors, merges by Sylvester solves) against the
    bottom-up recursion that defines it: the same blocks, and ``T Y = Y D`` to rounding
    column by column, as the recursion has it. (Y itself agrees only to its conditioning:
    entries up to the bound 1e4 amplify the different rounding of the two, to 3e-6
    relative on the clusters.)"""
    from arcsec.design.freqresp import _DECOUPLING_BOUND, _block_diagonalize

    rng = np.random.default_rng(3)
    if case == "loop":
        A = loop_matrices(29)[0]
    elif case == "clusters":  # a rigid pair, near-coincident modes, a defective pair
        A, *_ = defective_model()
    else:
        A = rng.standard_normal((40, 40))
    basis = rng.standard_normal(A.shape)
    T = scipy.linalg.schur(basis @ A @ np.linalg.inv(basis), output="complex")[0]
    if case == "jordan":  # coincident eigenvalues coupled at rounding level (identical filters)
        T = np.triu(rng.standard_normal((30, 30)) + 1j * rng.standard_normal((30, 30)), 1)
        T[np.diag_indices(30)] = -rng.uniform(1, 1000, 30) + 1j * rng.uniform(-50, 50, 30)
        T[21, 21] = T[22, 22] = -900.0
        T[21, 22] = -1.2e-12
        T[21, 23:] *= 1e-9  # row 21 otherwise couples to the far columns as well
    starts, Y = _block_diagonalize(T)
    ref_starts, ref_Y = _row_by_row_blocks(T, _DECOUPLING_BOUND)
    np.testing.assert_array_equal(starts, ref_starts)
    D = np.zeros_like(T)
    for lo, hi in zip(starts[:-1], starts[1:], strict=True):
        D[lo:hi, lo:hi] = T[lo:hi, lo:hi]
        np.testing.assert_array_equal(Y[lo:hi, lo:hi], np.eye(hi - lo))
    np.testing.assert_array_equal(np.tril(Y, -1), 0.0)
    for ours in (Y, ref_Y):
        column_residual = np.abs(T @ ours - ours @ D).max(axis=0)
        assert np.all(column_residual <= 4e-16 * (np.abs(T) @ np.abs(ours)).max(axis=0))
    if case != "random":
        assert np.diff(starts).max() > 1  # merges happened
    if case == "jordan":
        assert 21 in starts and 23 in starts and 22 not in starts
