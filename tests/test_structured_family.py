"""Structured families: the rank-one Hessenberg family and the directly solved neutral stiffness.

* :class:`design.hessenberg.RankOneFamily` (one reduction, one Hessenberg QR per
  member) against dense ``numpy.linalg.eigvals`` of ``A0 + k b c^T`` at random k,
  on the 62- and 202-state benchmark loops and on a dense random matrix.
* :func:`design.stiffness.loop_family` against the loop closed around the scaled
  model of each IPS option.
* :func:`design.stiffness.neutral_stiffness` (batched grid, Newton on the
  critical eigenvalue) against a fine bisection of the spectral abscissa of the
  family's dense matrices: a 400-point geometric scan locates the topmost sign
  change and plain bisection narrows it to 1e-14 relative.
"""

import math

import numpy as np
import pytest
import scipy.optimize

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.hessenberg import RankOneFamily
from arcsec.design.loops import closed_loop_matrices
from arcsec.design.lti import spectral_abscissa
from arcsec.design.stiffness import loop_family, neutral_stiffness
from arcsec.plants.modal import benchmark_plant
from arcsec.plants.registry import get_entry
from arcsec.studies.ips import flex_single_axis
from arcsec.studies.ips.payload_metrics import CARRIER, OptionModel

EPS = np.finfo(float).eps


def matched(ours: np.ndarray, ref: np.ndarray):
    cost = np.abs(ours[:, None] - ref[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return cost[rows, cols], ref[cols]


def benchmark_family(n_modes: int):
    L = pd_rolloff_controller(100.0, 0.5) * benchmark_plant(n_modes)["angle", "torque"]
    return np.asarray(L.A), np.asarray(L.B)[:, 0], -np.asarray(L.C)[0]


def lapack_bound(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and LAPACK's error bound ``eps ||M||_1 κ_i`` (κ_i from left/right vectors)."""
    lam, left, right = scipy.linalg.eig(M, left=True, right=True)
    kappa = (np.linalg.norm(left, axis=0) * np.linalg.norm(right, axis=0)
             / np.abs(np.sum(left.conj() * right, axis=0)))
    return lam, EPS * np.linalg.norm(M, 1) * kappa


@pytest.mark.parametrize("n_modes", [29, 99])
def test_rank_one_family_equals_dense_eigvals_at_random_gains(n_modes):
    """1e-12 relative, except where the eigenvalue itself is only determined to LAPACK's
    bound (the slow closed-loop poles: dense eigvals of M and of M^T differ by 2e-12 there)."""
    A0, b, c = benchmark_family(n_modes)
    family = RankOneFamily(A0, b, c)
    rng = np.random.default_rng(n_modes)
    for k in 10 ** rng.uniform(-0.5, 1.5, 6):
        M = A0 + k * np.outer(b, c)
        ref = np.linalg.eigvals(M)
        err, lam = matched(family.eigvals(k), ref)
        lam_b, bound = lapack_bound(M)
        _, cols = scipy.optimize.linear_sum_assignment(np.abs(lam[:, None] - lam_b[None, :]))
        allowed = np.maximum(1e-12 * np.maximum(1.0, np.abs(lam)), 2 * bound[cols])
        assert np.all(err <= allowed)
        assert np.median(err / np.maximum(1.0, np.abs(lam))) <= 1e-13


def test_rank_one_family_on_a_dense_random_matrix():
    rng = np.random.default_rng(5)
    n = 40
    A0 = rng.standard_normal((n, n))
    b, c = rng.standard_normal(n), rng.standard_normal(n)
    family = RankOneFamily(A0, b, c)
    for k in rng.uniform(-3, 3, 5):
        M = A0 + k * np.outer(b, c)
        H = family.matrix(k)
        assert np.allclose(np.tril(H, -2), 0.0)  # still upper Hessenberg
        err, lam = matched(family.eigvals(k), np.linalg.eigvals(M))
        assert np.max(err / np.maximum(1.0, np.abs(lam))) <= 1e-12


def fine_bisection(family, p_lo: float, p_hi: float) -> float:
    """Topmost unstable-to-stable change of the spectral abscissa, to 1e-14 relative."""
    def abscissa(p):
        return spectral_abscissa(family.matrix(p), family.n_rigid)

    grid = np.geomspace(p_lo, p_hi, 400)
    values = np.array([abscissa(p) for p in grid])
    assert values[-1] < 0
    unstable = np.flatnonzero(values >= 0)
    if not unstable.size:
        return p_lo
    a, b = grid[unstable[-1]], grid[unstable[-1] + 1]
    while b - a > 1e-14 * b:
        mid = math.sqrt(a * b)
        a, b = (mid, b) if abscissa(mid) >= 0 else (a, mid)
    return b


@pytest.mark.parametrize("body", [1, 2])
@pytest.mark.parametrize("complete", [True, False])
def test_direct_neutral_stiffness_equals_a_fine_bisection(body, complete):
    config = flex_single_axis.Config()
    p_lo = (config.f_lo_hz / config.reference_hz) ** 2
    p_hi = (config.f_hi_hz / config.reference_hz) ** 2
    family = flex_single_axis.make_loop(config, body).family()
    ns = neutral_stiffness(family, p_lo, p_hi, n_grid=60, complete=complete)
    assert ns.required
    assert ns.factor == pytest.approx(fine_bisection(family, p_lo, p_hi), rel=1e-11)
    # grid points, then one eigenvalue problem to start and one to confirm each crossing:
    # the Newton steps follow the crossing eigenvalue by LU solves only
    assert ns.evaluations <= 60 + 2 * len(ns.crossings)
    crit = np.linalg.eigvals(family.deflated().matrix(ns.factor))
    crit = crit[np.argmax(crit.real)]
    assert ns.crossing_hz == pytest.approx(abs(crit.imag) / (2 * math.pi), rel=1e-9)


@pytest.mark.parametrize("body", [1, 2])
def test_abscissa_newton_fallback_finds_the_same_crossing(body):
    """The fallback for brackets where the rightmost eigenvalue changes (Newton on the
    abscissa, one eigenvalue problem per step) agrees with the followed-eigenvalue solve."""
    from arcsec.design.stiffness import _Abscissa, _abscissa_crossing, _axis_crossing

    config = flex_single_axis.Config()
    p_lo = (config.f_lo_hz / config.reference_hz) ** 2
    p_hi = (config.f_hi_hz / config.reference_hz) ** 2
    family = flex_single_axis.make_loop(config, body).family()
    top = neutral_stiffness(family, p_lo, p_hi, n_grid=60).crossings[-1]
    ev = _Abscissa(family, 0.0)
    grid = np.geomspace(p_lo, p_hi, 60)
    i = int(np.searchsorted(grid, top.parameter)) - 1
    a, b = grid[i], grid[i + 1]
    fa, fb = (float(lam.real.max()) for lam in ev.eigs(np.array([a, b])))
    followed, fallback = (f(ev, a, b, fa, fb) for f in (_axis_crossing, _abscissa_crossing))
    assert fallback.parameter == pytest.approx(followed.parameter, rel=1e-12)
    assert fallback.freq_rad_s == pytest.approx(followed.freq_rad_s, rel=1e-9)
    assert fallback.direction == followed.direction


@pytest.mark.parametrize("option", ["iog", "sepb", "fp"])
def test_loop_family_equals_the_loop_closed_around_the_scaled_model(option):
    """``loop_family`` (the loop closed once, the connection's blocks placed directly) against
    the loop closed around ``model.scaled(term, p)`` at several stiffness factors."""
    om = OptionModel.load(option, 1.0, (0.2, 100.0))
    model, loop = get_entry(option).builder(om.base), om.loop(om.base)
    family = loop_family(model, CARRIER[option], loop, 0)
    for p in (0.0, 0.37, 1.0, 4.0, 250.0):
        ref = closed_loop_matrices(model.scaled(CARRIER[option], p).to_statespace(), loop)[0]
        assert np.max(np.abs(family.matrix(p) - ref)) <= 1e-12 * np.abs(ref).max()


def payload_design(option: str, index: int):
    """Stiffness family and factor range of payload ``index`` of ``option`` in the sweep."""
    from arcsec.design.loops import free_eigenvalue_count
    from arcsec.plants.ips.payload_family import Payload
    from arcsec.studies.ips import payload_sensitivity as ps

    chunks = ps.sweep_chunks(ps.Config())
    om, row = next((c.work.model, c.work.values[index - c.work.start]) for c in chunks
                   if c.work.model.option == option
                   and c.work.start <= index < c.work.start + len(c.work.values))
    payload = Payload.from_row(row)
    p = om.base.with_overrides(om.overrides(payload), origin="payload")
    model, loop = get_entry(om.option).builder(p), om.loop(p)
    family = loop_family(model, CARRIER[om.option], loop,
                         free_eigenvalue_count(model.to_statespace(), loop))
    lo, hi = ((f / payload.interface_hz) ** 2 for f in om.neutral_range_hz)
    return family, lo, hi


@pytest.mark.parametrize("complete", [True, False])
def test_an_island_between_two_grid_points_is_found(complete):
    """SEPB payload 81 of the payload sweep is unstable for interface stiffness factors
    13.14..14.05 only, inside one step of the 30-point grid (ratio 1.53), so no grid
    point sees it; the dip probes find it, and the factor equals a 400-point scan
    refined by bisection."""
    family, lo, hi = payload_design("sepb", 81)
    ns = neutral_stiffness(family, lo, hi, n_grid=30, complete=complete)
    assert ns.factor == pytest.approx(fine_bisection(family, lo, hi), rel=1e-11)
    if complete:
        (enter, leave), grid = ns.crossings[-2:], np.geomspace(lo, hi, 30)
        assert (enter.direction, leave.direction) == ("destabilising", "stabilising")
        assert np.searchsorted(grid, enter.parameter) == np.searchsorted(grid, leave.parameter)


def test_parabola_vertex_equals_a_polynomial_fit():
    from arcsec.design.stiffness import _parabola

    rng = np.random.default_rng(3)
    for _ in range(20):
        x = np.sort(rng.uniform(-2, 2, 3))
        y = rng.standard_normal(3)
        vertex, top, suspect = _parabola(*x, *y)
        c2, c1, c0 = np.polyfit(x, y, 2)
        if c2 > 0:  # a minimum: no vertex reported
            assert math.isnan(vertex) and not suspect
            continue
        ref_vertex = -c1 / (2 * c2)
        assert vertex == pytest.approx(ref_vertex, rel=1e-9, abs=1e-12)
        assert top == pytest.approx(np.polyval([c2, c1, c0], ref_vertex), rel=1e-9, abs=1e-12)
        assert suspect == bool(x[0] < ref_vertex < x[2] and 2 * top >= y[1])
