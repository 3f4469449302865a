"""Seed 000 section 4: two-inertia plant, stiffness methods, certificates, co-design, studies.

Every Table 4-1 comparison the ``flex-table-4-1`` study reports is pinned
(our value and its status): a drift in the model, the calibration or the
numerics fails here. The method checks use the single-axis loop, where the
Routh-Hurwitz answer is exact, and the co-design optima are rechecked outside
the optimiser.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from conftest import study_result
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsec.design.certificates import (
    balanced_truncation,
    energy_to_peak_bound,
    hinf_bound,
    lmi_decay_certificate,
    lyapunov_certificate,
    modal_form,
    split_free,
)
from arcsec.design.codesign import CodesignProblem, Constraint, solve_codesign
from arcsec.design.gains import PIDGains
from arcsec.design.locus import imaginary_axis_crossings
from arcsec.design.stiffness import neutral_stiffness, sweep_and_bisect
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import calibrated
from arcsec.plants.ips.two_inertia import (
    break_frequency,
    cantilever_frequency,
    inertia_ratio,
    rate_transfer,
    two_inertia,
)
from arcsec.plants.ips.two_inertia_loop import (
    TwoInertiaLoop,
    make_loop,
    pd_noncolocated_neutral_stiffness,
    routh_neutral_factor,
)
from arcsec.studies.framework.base import (
    CONSISTENCY,
    DEVIATES,
    FITTED,
    NOT_REPRODUCIBLE,
    REPRODUCED,
)
from arcsec.studies.ips import flex_codesign, flex_single_axis, flex_table_4_1, interface_rows

SA_CONFIG = flex_single_axis.Config()
P_LO = (SA_CONFIG.f_lo_hz / SA_CONFIG.reference_hz) ** 2
P_HI = (SA_CONFIG.f_hi_hz / SA_CONFIG.reference_hz) ** 2


# --- plant ------------------------------------------------------------------------------


def test_two_inertia_rate_transfers_match_the_state_space():
    J1, J2, K, D = 100.0, 5000.0, 2e6, 800.0
    sys = two_inertia(J1, J2, K, D)
    assert sys.ninputs == 1 and list(sys.output_labels) == ["theta_1", "theta_2", "omega_1",
                                                           "omega_2"]
    for body in (1, 2):
        num, den = rate_transfer(J1, J2, K, D, body)
        for w in (0.3, 3.0, 30.0, 300.0):
            s = 1j * w
            ss = control.evalfr(sys[f"omega_{body}", "torque_1"], s)
            assert ss == pytest.approx(np.polyval(num, s) / np.polyval(den, s), rel=1e-9)


def test_break_and_cantilever_frequencies_and_inertia_ratio():
    J1, J2, K = 100.0, 5000.0, 2e6
    assert break_frequency(J1, J2, K) == pytest.approx(math.sqrt(K * (J1 + J2) / (J1 * J2)))
    assert cantilever_frequency(J2, K) == pytest.approx(math.sqrt(K / J2))
    assert inertia_ratio(J1, J2) == pytest.approx(51.0)
    with pytest.raises(ValueError):
        two_inertia(-1.0, J2, K, 0.0)


# --- neutral stiffness by locus, Routh and closed form ------------------------------------


@pytest.mark.parametrize("body", [1, 2])
@pytest.mark.parametrize("decay", [0.0, 1e-4])
def test_routh_neutral_stiffness_equals_the_locus_crossing(body, decay):
    loop = make_loop(SA_CONFIG, body)
    routh = routh_neutral_factor(loop, P_LO, P_HI, decay=decay)
    locus = neutral_stiffness(loop.family(), P_LO, P_HI, decay=decay, n_grid=100)
    assert math.isfinite(routh.factor) and routh.hurwitz[-1]
    assert routh.factor == pytest.approx(locus.factor, rel=1e-8)


@settings(max_examples=10, deadline=None, derandomize=True)
@given(J1=st.floats(20.0, 1000.0), J2=st.floats(200.0, 1e4), f=st.floats(0.5, 4.0),
       zeta=st.floats(0.005, 0.05))
def test_pd_closed_form_equals_routh_and_locus(J1, J2, f, zeta):
    g = table_gains(J1 + J2, f)
    K = pd_noncolocated_neutral_stiffness(J1, J2, g.K_R, g.K_P, zeta)
    loop = TwoInertiaLoop(J1, J2, K, 2 * zeta * math.sqrt(K * J2), PIDGains(g.K_R, g.K_P, 0.0),
                          sensor_body=2)
    assert loop.n_free == 2
    assert routh_neutral_factor(loop, 1e-3, 1e3).factor == pytest.approx(1.0, rel=1e-8)
    crossings = imaginary_axis_crossings(loop.family().matrix, 1e-3, 1e3, n_rigid=2)
    assert crossings[-1].direction == "stabilising"
    assert crossings[-1].parameter == pytest.approx(1.0, rel=1e-8)


def test_family_matches_the_plant_rebuilt_at_each_stiffness():
    loop = make_loop(SA_CONFIG, 2)
    family = loop.family()
    for p in (0.01, 0.7, 9.0):
        rebuilt = TwoInertiaLoop(loop.J1, loop.J2, p * loop.K_ref, math.sqrt(p) * loop.D_ref,
                                 loop.gains, 2, loop.lags).family()
        lam = np.sort_complex(np.linalg.eigvals(family.matrix(p)))
        assert np.allclose(lam, np.sort_complex(np.linalg.eigvals(rebuilt.matrix(1.0))),
                           rtol=1e-8, atol=1e-8)
    flexible = family.deflated()
    assert flexible.A0.shape[0] == family.A0.shape[0] - loop.n_free
    assert flexible.abscissa(2.0) == pytest.approx(family.abscissa(2.0), rel=1e-8)


def test_sweep_and_bisect_finds_a_monotone_threshold():
    res = sweep_and_bisect(lambda x: 3.0 / x, 1.0, 0.1, 100.0, rtol=1e-9)
    assert res.value == pytest.approx(3.0, rel=1e-8)
    assert res.bracket[0] < 3.0 <= res.bracket[1]
    assert sweep_and_bisect(lambda x: 0.0, 1.0, 0.1, 10.0).value == 0.1
    assert sweep_and_bisect(lambda x: 2.0, 1.0, 0.1, 10.0).value == math.inf


# tolerance of each method against the exact Routh-Hurwitz answer (relative)
METHOD_TOLERANCE = {"parameter locus": 1e-8, "sweep + bisection": 1e-5,
                    "CasADi/IPOPT + Lyapunov": 1e-4, "LMI bisection (Clarabel)": 1e-4}


def test_bisection_codesign_and_certificate_agree_on_the_single_axis_problem():
    table = flex_codesign._single_axis(flex_codesign.Config())
    for row in table.itertuples():
        if row.method in METHOD_TOLERANCE:
            assert abs(row.rel_diff_to_exact) <= METHOD_TOLERANCE[row.method], row
            assert row.rel_diff_to_exact >= -1e-6, row   # never below the certified answer


# --- certificates -------------------------------------------------------------------------


def _random_stable(n: int, seed: int, shift: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    return A - (np.linalg.eigvals(A).real.max() + shift) * np.eye(n)


def test_lyapunov_and_lmi_certificates_separate_stable_from_unstable():
    A = _random_stable(8, 1, 0.5)   # abscissa -0.5
    assert lyapunov_certificate(A, 0.4).certified
    assert not lyapunov_certificate(A, 0.6).certified
    assert lyapunov_certificate(A, 0.4).margin > 0 > lyapunov_certificate(A, 0.6).margin
    assert lmi_decay_certificate(A, 0.4).certified
    assert not lmi_decay_certificate(A, 0.6).certified
    assert lmi_decay_certificate(A, 0.4).exact == pytest.approx(0.5)


def test_split_free_and_modal_form_keep_the_transfer_function():
    loop = make_loop(SA_CONFIG, 2)
    A = loop.family().matrix(1.5)
    rng = np.random.default_rng(2)
    B, C = rng.normal(size=(A.shape[0], 1)), rng.normal(size=(1, A.shape[0]))
    flex, rigid = split_free(A, B, C, loop.n_free)
    modal, cond = modal_form(flex.A, flex.B, flex.C)
    assert cond < 1e8

    def G(a, b, c, s):
        return (c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b))[0, 0]

    for s in (0.7j, 7j, 70j):
        total = G(flex.A, flex.B, flex.C, s) + G(rigid.A, rigid.B, rigid.C, s)
        assert total == pytest.approx(G(A, B, C, s), rel=1e-7)
        assert G(modal.A, modal.B, modal.C, s) == pytest.approx(G(flex.A, flex.B, flex.C, s),
                                                                rel=1e-8)


def test_reduced_model_bounds_hold():
    A = _random_stable(12, 3, 0.2)
    rng = np.random.default_rng(4)
    B, C = rng.normal(size=(12, 1)), rng.normal(size=(2, 12))
    red = balanced_truncation(A, B, C, max_order=6)
    omega = np.geomspace(1e-3, 1e3, 3000)
    err = max(np.linalg.norm(C @ np.linalg.solve(1j * w * np.eye(12) - A, B)
                             - red.parts.C @ np.linalg.solve(1j * w * np.eye(6) - red.parts.A,
                                                             red.parts.B), 2) for w in omega)
    assert err <= red.error_bound * (1 + 1e-9)
    e2p, hinf = energy_to_peak_bound(red.parts), hinf_bound(red.parts)
    assert e2p.certified and e2p.value == pytest.approx(e2p.exact, rel=1e-3)
    assert hinf.certified and hinf.value >= hinf.exact * (1 - 1e-6)
    assert hinf.value == pytest.approx(hinf.exact, rel=1e-3)


# --- co-design ----------------------------------------------------------------------------


def test_codesign_solves_a_toy_problem():
    problem = CodesignProblem(("log_x",), (math.log(10.0),), (math.log(0.1),),
                              (math.log(100.0),), (1.0,),
                              (Constraint("x >= 2", lambda x: x[0] - math.log(2.0)),))
    res = solve_codesign(problem)
    assert res.success and res.feasible
    assert math.exp(res.x[0]) == pytest.approx(2.0, rel=1e-5)


def test_codesign_row_optimum_is_certified_and_rechecked():
    sa = calibrated()
    row = flex_codesign._row(interface_rows.ROW["iog-telescope"], flex_codesign.Config(), sa,
                             0.0)
    assert row["codesign_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert abs(row["codesign_vs_bisection"]) <= 1e-4
    assert row["locus_hz"] == pytest.approx(row["bisection_hz"], rel=1e-5)
    assert row["lyapunov_above"] and not row["lyapunov_below"] and row["lmi_decay"]
    assert row["abscissa_per_s"] < 0 and row["margins_stable"]


def test_joint_codesign_meets_its_constraints_when_rechecked():
    config = flex_codesign.Config()
    joint = flex_codesign._joint(config, calibrated())
    assert joint["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert joint["certificate_margin"] > 0 and joint["verified_stable"]
    # the constraint is a gridded disk margin; the refined recheck may sit slightly below it
    assert joint["verified_disk_alpha_min"] >= config.disk_margin_min * (1 - 1e-2)
    assert joint["verified_peak_arcsec_5ms"] <= 1.0 + 1e-4
    lo, hi = config.joint_bandwidth_hz
    assert lo <= joint["bandwidth_hz"] <= hi
    # the margin requirement costs stiffness beyond neutral stability
    assert joint["interface_param_hz"] > joint["neutral_hz_at_2hz"]


# --- studies: every reported comparison pinned ----------------------------------------------

PINNED_TABLE_4_1 = {
    "iog-gimbal interface frequency (eq 11/12)": (8.312772, FITTED, 1e-4),
    "iog-gimbal interface stiffness": (1.405216e7, FITTED, 1e-4),
    "iog-telescope interface frequency (eq 11/12)": (2.686606, FITTED, 1e-4),
    "iog-telescope interface stiffness": (1.467774e6, FITTED, 1e-4),
    "sepb-gimbal interface frequency (eq 11/12)": (10.61774, DEVIATES, 1e-4),
    "sepb-gimbal interface stiffness": (1.126905e7, DEVIATES, 1e-4),
    "sepb-telescope interface frequency (eq 11/12)": (6.813652, FITTED, 1e-4),
    "sepb-telescope interface stiffness": (4.640699e6, FITTED, 1e-4),
    "sepb-gimbal-1arcsec interface frequency (eq 11/12)": (0.7335751, NOT_REPRODUCIBLE, 2e-3),
    "sepb-gimbal-1arcsec interface stiffness": (53791.37, NOT_REPRODUCIBLE, 2e-3),
    "fp-case2 interface frequency (eq 11/12)": (7.79728, FITTED, 1e-4),
    "fp-case2 interface stiffness": (1.114673e8, FITTED, 1e-4),
    "fp-case1-1arcsec interface frequency (eq 11/12)": (0.3192915, DEVIATES, 2e-3),
    "fp-case1-1arcsec interface stiffness": (186911.5, DEVIATES, 2e-3),
    "fp-case3-1arcsec interface frequency (eq 11/12)": (0.05, DEVIATES, 1e-4),
    "fp-case3-1arcsec interface stiffness": (4583.5, DEVIATES, 1e-4),
    "IOG: telescope gyros need less stiffness than gimbal gyros (1 = yes)": (1.0, FITTED,
                                                                            1e-9),
    "SEPB: gimbal gyros need less stiffness than telescope gyros (1 = yes)": (0.0, DEVIATES,
                                                                             1e-9),
    "H14 FP 8 Hz rotational stiffness J3y (2 pi 8)^2": (1.173387e8, CONSISTENCY, 1e-5),
    "H14 FP 8 Hz translational stiffness (m3/4)(2 pi 8)^2": (2.313119e6, CONSISTENCY, 1e-5),
    "H12 IOG +-1 arcsec not applicable: least peak error above neutral": (0.99999, FITTED,
                                                                           1e-4),
    "IOG neutral stiffness, max/min over 1-2 and 2-3 interface frequencies": (1.00011,
                                                                                REPRODUCED,
                                                                                1e-4),
}

PINNED_SINGLE_AXIS = {
    "Loop-gain rise above the interface frequency, co-located": (52.30994, CONSISTENCY),
    "Second-order lag: natural frequency of eq 8 vs w_B": (227.2064, CONSISTENCY),
    "placement preference flips: co-located needs less at the lowest J2/J1 and more at the "
    "highest (1 = yes)": (0.0, DEVIATES),
    "far-body requirement falls as J1/J2 decreases (1 = yes)": (1.0, REPRODUCED),
    "co-located requirement grows with J2/J1 (1 = yes)": (0.0, DEVIATES),
    "IOG ratio of neutral frequencies, gyro on gimbal / on telescope": (6.31065, DEVIATES),
}


@pytest.fixture(scope="module")
def table_4_1(outcomes):
    return study_result(outcomes, flex_table_4_1.NAME)


@pytest.fixture(scope="module")
def single_axis(outcomes):
    return study_result(outcomes, flex_single_axis.NAME)


def test_table_4_1_comparisons_are_pinned(table_4_1):
    reported = {c.item: c for c in table_4_1.comparisons}
    assert set(reported) == set(PINNED_TABLE_4_1)
    for item, (value, status, rel) in PINNED_TABLE_4_1.items():
        c = reported[item]
        assert c.status == status, item
        assert c.ours == pytest.approx(value, rel=rel), item
        assert c.status == REPRODUCED or c.note, item


def test_table_4_1_qualitative_findings(table_4_1):
    table = table_4_1.tables["table_4_1"][1].set_index("row")
    assert table.governing_axis["sepb-gimbal"] == "x"          # the seed: x axis only
    assert table.governing_axis["sepb-telescope"] in ("y", "z")  # the seed: y and z
    fig = table_4_1.tables["fig_4_3"][1].dropna()
    assert (np.diff(fig.neutral_f_eq11_hz) > 0).all()          # Fig 4-3 rises with bandwidth
    margins = table_4_1.tables["margins"][1]
    assert margins.stable.all() and (margins.disk_alpha > 0.5).all()


def test_single_axis_comparisons_are_pinned(single_axis):
    reported = {c.item: c for c in single_axis.comparisons}
    assert set(reported) == set(PINNED_SINGLE_AXIS)
    for item, (value, status) in PINNED_SINGLE_AXIS.items():
        assert reported[item].status == status, item
        assert reported[item].ours == pytest.approx(value, rel=1e-4), item
    methods = single_axis.tables["neutral_methods"][1]
    assert methods.routh_rel_diff.abs().max() <= 1e-8
    assert abs(methods.closed_form_rel_diff.dropna()).max() <= 1e-8


def test_residual_function_for_calibration():
    res = interface_rows.table_4_1_residuals(calibrated())
    assert set(res) == {r.key for r in interface_rows.ROWS if r.requirement == "neutral"}
    assert res["iog-gimbal"] == pytest.approx(math.log(1.405216e7 / 1.291e7), rel=1e-4)


def test_residuals_walk_to_the_topmost_crossing_only_and_keep_the_full_answer():
    """The calibration's residuals stop at the topmost crossing: same factor, axis and
    crossing as the complete scan of every neutral row, with fewer eigenvalue problems."""
    sa = calibrated()
    for row in interface_rows.ROWS:
        if row.requirement != "neutral":
            continue
        s = interface_rows.setup(row, sa)
        full, top = interface_rows.neutral_answer(s), interface_rows.neutral_answer(s, False)
        assert (top.factor, top.axis, top.crossing_hz) == (full.factor, full.axis,
                                                           full.crossing_hz), row.key
        assert top.evaluations < full.evaluations, row.key
