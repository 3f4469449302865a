"""Root and parameter loci: exact eigenvalues, branch continuity, analytic crossings."""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest
import scipy.optimize

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.locus import (
    gain_crossings,
    imaginary_axis_crossings,
    parameter_locus,
    root_locus,
)
from arcsec.design.lti import RigidModeError
from arcsec.design.margins import loop_margins
from arcsec.design.routh import routh_array
from arcsec.plants.modal import benchmark_plant


def flex_loop(n_modes: int):
    return pd_rolloff_controller(100.0, 0.5) * benchmark_plant(n_modes)["angle", "torque"]


@pytest.fixture(scope="module")
def loop60():
    return flex_loop(29)


def matched_error(poles: np.ndarray, reference: np.ndarray) -> float:
    """Largest relative distance after optimal matching of two eigenvalue sets."""
    cost = np.abs(poles[:, None] - reference[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.maximum(1.0, np.abs(reference[cols]))))


def excess_error(poles: np.ndarray, reference: np.ndarray, A: np.ndarray) -> float:
    """Largest matched distance over its allowance ``1e-10 max(1, |λ|) + 100 eps ||A||_F / gap``.

    Two backward-stable eigensolvers (the Hessenberg family and a dense
    ``eigvals``) each move an eigenvalue by about ``eps ||A|| / gap`` where
    ``gap`` is its distance to the nearest other eigenvalue (first-order
    perturbation of a near-double eigenvalue, e.g. at a break-away point);
    isolated eigenvalues must agree to 1e-10 relative.
    """
    cost = np.abs(poles[:, None] - reference[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    dist = np.abs(reference[:, None] - reference[None, :])
    np.fill_diagonal(dist, np.inf)
    gap = dist.min(axis=1)[cols]
    allowance = (1e-10 * np.maximum(1.0, np.abs(reference[cols]))
                 + 100 * np.finfo(float).eps * np.linalg.norm(A) / gap)
    return float(np.max(cost[rows, cols] / allowance))


def check_against_eig(L, locus, every: int = 1):
    A, B, C = L.A, L.B, L.C
    for k, poles in zip(locus.gains[::every], locus.poles[::every], strict=True):
        M = A - k * B @ C
        assert excess_error(poles, np.linalg.eigvals(M), M) < 1


def test_adaptive_locus_is_exact_and_continuous_on_60_states(loop60):
    locus = root_locus(loop60, k_min=1e-2, k_max=1e2, max_step_deg=3.0, n_initial=40)
    assert locus.resolved and locus.gains.size > 40 and locus.poles.shape[1] == 62
    check_against_eig(loop60, locus, every=7)
    step = np.abs(np.diff(locus.poles, axis=0))
    size = np.maximum(np.abs(locus.poles[:-1]), np.abs(locus.poles[1:]))
    breakaway = np.diff(locus.gains) <= 1e-9 * locus.gains[1:]
    assert np.all((step <= math.radians(3.0) * size + 1e-9)[~breakaway])


def test_fixed_gain_locus_is_exact_on_200_states():
    L = flex_loop(99)
    locus = root_locus(L, np.geomspace(0.1, 30, 12), max_step_deg=None)
    assert locus.poles.shape == (12, 202)
    check_against_eig(L, locus)


def test_agrees_with_python_control_on_14_states():
    L = flex_loop(5)
    gains = np.geomspace(1e-2, 10, 60)
    ours = root_locus(L, gains, max_step_deg=None)
    theirs = ct.root_locus_map(L, gains).loci
    for poles, ref in zip(ours.poles, theirs, strict=True):
        assert matched_error(poles, ref) < 1e-8


def test_at_gives_exact_poles_in_branch_order(loop60):
    locus = root_locus(loop60, np.geomspace(0.5, 2.0, 30), max_step_deg=None)
    k = 1.013
    poles = locus.at(k)
    A, B, C = loop60.A, loop60.B, loop60.C
    assert matched_error(poles, np.linalg.eigvals(A - k * B @ C)) < 1e-10
    nearest = locus.poles[np.argmin(np.abs(locus.gains - k))]
    assert np.max(np.abs(poles - nearest)) < 0.05 * np.max(np.abs(nearest))


def test_first_locus_crossing_is_the_gain_margin(loop60):
    """Eigenvalue locus and frequency-domain margins agree (independent algorithms)."""
    m = loop_margins(loop60)
    first = min(m.phase_crossings, key=lambda c: c.gain_margin)
    locus = root_locus(loop60, k_min=1.0, k_max=40.0, max_step_deg=5.0, n_initial=30)
    crossing = locus.crossings()[0]
    assert crossing.direction == "destabilising"
    assert crossing.parameter == pytest.approx(first.gain_margin, rel=1e-8)
    assert crossing.freq_rad_s == pytest.approx(first.freq_rad_s, rel=1e-8)
    boundary = gain_crossings(loop60, 1.0, 40.0)[0]
    assert boundary.parameter == pytest.approx(first.gain_margin, rel=1e-8)
    assert boundary.direction == "destabilising"


J1, J2 = 2.0, 1.0  # kg·m²


def two_inertia(c: float, kp: float, kd: float):
    """Affine pair (A0, A1): A(k) = A0 + k A1 for states [θ1, θ2, ω1, ω2].

    J1 θ1'' = T - k(θ1 - θ2) - c(θ1' - θ2'),   J2 θ2'' = k(θ1 - θ2) + c(θ1' - θ2'),
    T = -(kp θ2 + kd θ2'): torque on J1, angle and rate sensed on J2 (non-collocated).
    """
    A0 = np.zeros((4, 4))
    A0[0, 2] = A0[1, 3] = 1.0
    A0[2] = [0.0, -kp / J1, -c / J1, (c - kd) / J1]
    A0[3] = [0.0, 0.0, c / J2, -c / J2]
    A1 = np.zeros((4, 4))
    A1[2] = [-1 / J1, 1 / J1, 0, 0]
    A1[3] = [1 / J2, -1 / J2, 0, 0]
    return A0, A1


def quartic(k, c, kp, kd):
    """det(sI - A(k)) / (J1 J2) expanded by hand (see the test docstring)."""
    Jt, P = J1 + J2, J1 * J2
    return np.array([P, c * Jt, k * Jt + c * kd, c * kp + k * kd, k * kp]) / P


def test_neutral_stiffness_of_damped_two_inertia_pd_loop():
    """Critical interface stiffness k* of the non-collocated two-inertia PD loop.

    Eliminating θ1 gives θ2/T = (c s + k) / (s² (J1 J2 s² + c J s + k J)), J = J1 + J2,
    so the closed loop with T = -(kp + kd s) θ2 has the characteristic quartic
        a4 s⁴ + a3 s³ + a2 s² + a1 s + a0,
        a4 = P = J1 J2, a3 = c J, a2 = k J + c kd, a1 = c kp + k kd, a0 = k kp.
    (Without damping, a3 = 0 and the loop is unstable for every k.) With all
    coefficients positive, Routh-Hurwitz asks Δ2 = a3 a2 - a4 a1 > 0 and
    Δ3 = a1 Δ2 - a3² a0 > 0. Expanding Δ3 in k:
        Δ3(k) = kd (c J² - P kd) k² + c (c J kd² - 2 P kd kp) k + c² kp (c J kd - P kp).
    With c J² > P kd and c J kd < P kp the leading coefficient is positive and the
    constant negative: one positive root k*, stable above it. At k*, Δ2 > 0
    (Δ3 = -a3² a0 < 0 where Δ2 = 0), and s = jω with ω² = a1/a3 is a root.
    Numbers: c = 0.8 N·m·s/rad, kp = 4 N·m/rad, kd = 3 N·m·s/rad.
    """
    c, kp, kd = 0.8, 4.0, 3.0
    Jt, P = J1 + J2, J1 * J2
    assert c * Jt**2 > P * kd and c * Jt * kd < P * kp
    qa, qb, qc = kd * (c * Jt**2 - P * kd), c * (c * Jt * kd**2 - 2 * P * kd * kp), \
        c**2 * kp * (c * Jt * kd - P * kp)
    k_star = (-qb + math.sqrt(qb**2 - 4 * qa * qc)) / (2 * qa)
    w_star = math.sqrt((c * kp + k_star * kd) / (c * Jt))

    A0, A1 = two_inertia(c, kp, kd)
    assert np.allclose(np.poly(A0 + 3.0 * A1), quartic(3.0, c, kp, kd), rtol=1e-12)
    found = imaginary_axis_crossings((A0, A1), 0.1, 100.0)
    assert len(found) == 1
    assert found[0].parameter == pytest.approx(k_star, rel=1e-8)
    assert found[0].freq_rad_s == pytest.approx(w_star, rel=1e-6)
    assert found[0].direction == "stabilising"

    locus = parameter_locus(lambda k: A0 + k * A1, np.geomspace(0.1, 100, 50), max_step_deg=5)
    branch = locus.crossings()
    assert [x.direction for x in branch] == ["stabilising"]
    assert branch[0].parameter == pytest.approx(k_star, rel=1e-8)
    assert routh_array(quartic(k_star * (1 - 1e-6), c, kp, kd)).n_rhp == 2
    assert routh_array(quartic(k_star * (1 + 1e-6), c, kp, kd)).n_rhp == 0


def test_undamped_mode_on_the_axis_gives_no_spurious_crossings():
    """An undamped mode the parameter does not touch has real parts of rounding size."""
    c, kp, kd = 0.8, 4.0, 3.0
    A0, A1 = two_inertia(c, kp, kd)
    w = 40.0
    pad = np.zeros((6, 6))
    pad[4:, 4:] = [[0.0, w], [-w, 0.0]]
    big0, big1 = pad.copy(), np.zeros((6, 6))
    big0[:4, :4], big1[:4, :4] = A0, A1
    mix = np.linalg.qr(np.random.default_rng(3).standard_normal((6, 6)))[0]
    locus = parameter_locus((mix @ big0 @ mix.T, mix @ big1 @ mix.T), np.geomspace(0.1, 100, 80))
    ref = parameter_locus((A0, A1), locus.parameters).crossings()
    got = locus.crossings()
    assert len(got) == len(ref) == 1
    assert got[0].parameter == pytest.approx(ref[0].parameter, rel=1e-8)


def test_rate_feedback_stiffness_limit_with_a_rigid_mode():
    """kp = 0 leaves θ1 = θ2 = const free: one eigenvalue stays at 0 (n_rigid = 1).

    The quartic above loses a0, so s · (P s³ + c J s² + (k J + c kd) s + k kd): Hurwitz
    for the cubic is c J (k J + c kd) > P k kd, i.e. for c J² < P kd the loop is
    destabilised above k_c = c² J kd / (P kd - c J²), at ω² = (k_c J + c kd) / P.
    """
    c, kd = 0.5, 3.0
    Jt, P = J1 + J2, J1 * J2
    k_c = c**2 * Jt * kd / (P * kd - c * Jt**2)
    pair = two_inertia(c, 0.0, kd)
    found = imaginary_axis_crossings(pair, 0.1, 100.0, n_rigid=1)
    assert len(found) == 1 and found[0].direction == "destabilising"
    assert found[0].parameter == pytest.approx(k_c, rel=1e-8)
    assert found[0].freq_rad_s == pytest.approx(math.sqrt((k_c * Jt + c * kd) / P), rel=1e-6)
    with pytest.raises(RigidModeError):
        imaginary_axis_crossings(pair, 0.1, 100.0, n_rigid=2)


def test_to_dict_is_json(loop60):
    locus = root_locus(loop60, np.geomspace(0.5, 2.0, 5), max_step_deg=None)
    d = json.loads(json.dumps(locus.to_dict()))
    assert len(d["gains"]) == 5 and np.array(d["poles"]).shape == (5, 62, 2)
    pair = two_inertia(0.8, 4.0, 3.0)
    crossing = imaginary_axis_crossings(pair, 0.1, 100.0)[0]
    assert json.loads(json.dumps(crossing.to_dict()))["direction"] == "stabilising"


def test_bad_calls_raise_clear_errors(loop60):
    G = benchmark_plant(2)
    with pytest.raises(ValueError, match="SISO"):
        root_locus(G, k_min=0.1, k_max=1.0)
    with pytest.raises(ValueError, match="k_min"):
        root_locus(loop60)
    with pytest.raises(TypeError, match="callable"):
        parameter_locus(np.eye(2), [0.0, 1.0])
    with pytest.raises(ValueError, match="equal square"):
        parameter_locus((np.eye(2), np.eye(3)), [0.0, 1.0])
    with pytest.raises(ValueError, match="p_lo < p_hi"):
        imaginary_axis_crossings((np.eye(2), np.eye(2)), 1.0, 1.0)
    with pytest.raises(ValueError, match="n_rigid"):
        parameter_locus((np.eye(2), np.eye(2)), [0.0, 1.0], n_rigid=-1)
