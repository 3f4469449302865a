"""IOG slewing: the nonlinear three-body model, the slew law and the Section 5 study.

The model must linearise to the assembler's linear plant, conserve momentum and
energy with control off, and the slew law must linearise to the seed's pointing
chain. Every comparison the study reports is pinned (our value, 1e-3 relative)
with its status.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from conftest import study_result

from arcsec.design import quaternion as quat
from arcsec.design.loops import Gyro, LoopChannel, PointingLoop, Torquer, close_loop
from arcsec.plants.ips.loops import calibrated
from arcsec.plants.ips.slew_control import EigenaxisSlew, TanhProfile
from arcsec.plants.ips.slewing_linear import build_slewing_linear
from arcsec.plants.ips.slewing_nonlinear import (
    I_SPEEDS,
    I_V2,
    I_W2,
    I_W3,
    INPUTS,
    SlewingBodies,
    SlewingModel,
    integrate,
)
from arcsec.plants.ips.slewing_sim import (
    closed_loop,
    initial_state,
    slew_metrics,
    small_angle_limit_rad,
)
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import DEVIATES, REPRODUCED
from arcsec.studies.ips import iog_slewing

P = plant_params("iog-slewing")


def test_quaternion_algebra():
    """Against scipy's rotations: DCM, product, exact rotation vector, chart rate."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(1)
    for _ in range(5):
        (a, b), (ta, tb) = rng.normal(size=(2, 3)), rng.uniform(0.1, 3.1, 2)
        qa = quat.from_axis_angle(ca.DM(a / np.linalg.norm(a)), ta)
        qb = quat.from_axis_angle(ca.DM(b / np.linalg.norm(b)), tb)
        Ra = Rotation.from_rotvec(ta * a / np.linalg.norm(a))
        Rb = Rotation.from_rotvec(tb * b / np.linalg.norm(b))
        np.testing.assert_allclose(np.array(quat.dcm(qa)), Ra.as_matrix(), atol=1e-14)
        np.testing.assert_allclose(np.array(quat.dcm(quat.multiply(qa, qb))),
                                   (Ra * Rb).as_matrix(), atol=1e-14)
        np.testing.assert_allclose(np.array(quat.rotation_vector(-qa)).ravel(), Ra.as_rotvec(),
                                   atol=1e-12)
        h = 1e-6
        g = lambda q: 2 * np.array(q[1:4]).ravel() / float(q[0])  # noqa: E731
        qdot = quat.rate(qa, ca.DM(rng.normal(size=3)))
        np.testing.assert_allclose(np.array(quat.gibbs_rate(qa, qdot)).ravel(),
                                   (g(qa + h * qdot) - g(qa - h * qdot)) / (2 * h), rtol=1e-6)


@pytest.fixture(scope="module", params=["baseline", "slewing"])
def model(request):
    return request.param, SlewingModel(SlewingBodies.from_params(P, request.param))


def test_linearization_equals_linear_plant(model):
    telescope, m = model
    A, B = m.linearization()
    Al, Bl, _ = build_slewing_linear(P, telescope).state_matrices()
    n = 12
    blocks = (("M^-1 K", A[n:, :n], Al[n:, :n]), ("M^-1 D", A[n:, n:], Al[n:, n:]),
              ("M^-1 F", B[n:], Bl[n:]))
    for block, ours, linear in blocks:
        assert np.abs(ours - linear).max() <= 1e-9 * np.abs(linear).max(), block
    np.testing.assert_allclose(A[:n], Al[:n], atol=1e-12)
    np.testing.assert_allclose(B[:n], Bl[:n], atol=1e-12)


def test_ad_jacobian_speed_blocks(model):
    """``jacobians`` at the reference: speed rows against speeds and inputs (no chart)."""
    telescope, m = model
    A, B = (np.array(v) for v in m.jacobians(m.state(), np.zeros(len(INPUTS))))
    Al, Bl, _ = build_slewing_linear(P, telescope).state_matrices()
    np.testing.assert_allclose(A[I_SPEEDS, I_SPEEDS], Al[12:, 12:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(B[I_SPEEDS], Bl[12:], rtol=0, atol=1e-14)


def _tumbling_state(m: SlewingModel) -> np.ndarray:
    q = lambda v: np.array(quat.from_gibbs(ca.DM(v))).ravel()  # noqa: E731
    return m.state(q1=q([0.01, -0.02, 0.03]), p2=[0.05, -0.03, 0.02], q2=q([0.2, -0.15, 0.1]),
                   q3=q([0.5, -0.8, 0.3]), w1=[1e-3, -2e-3, 1e-3], v2=[0.01, 0.02, -0.01],
                   w2=[0.05, -0.03, 0.02], w3=[0.02, 0.03, -0.05])


@pytest.mark.parametrize("damped", [False, True])
def test_momentum_and_energy_with_control_off(damped):
    """Large motions, no input: momentum conserved; energy constant undamped, falling damped."""
    bodies = SlewingBodies.from_params(P, "baseline")
    m = SlewingModel(bodies if damped else bodies.undamped())
    t = ca.SX.sym("t")
    grid = np.linspace(0.0, 100.0, 201)
    X = integrate(m.x, t, m.f(m.x, np.zeros(len(INPUTS))), _tumbling_state(m), grid,
                  rtol=1e-10, atol=1e-12, max_step=0.5)
    H = np.array(m.momentum.map(len(grid))(X.T)).T
    E = np.array(m.energy.map(len(grid))(X.T)).ravel()
    assert np.abs(H - H[0]).max() <= 1e-7 * np.abs(H[0]).max()
    if damped:
        assert np.all(np.diff(E) <= 1e-9 * E[0]) and E[-1] < 0.99 * E[0]
    else:
        assert np.abs(E - E[0]).max() <= 1e-6 * E[0]


def test_internal_hinge_torque_conserves_momentum():
    m = SlewingModel(SlewingBodies.from_params(P, "slewing"))
    u = np.concatenate([np.zeros(6), [0.3, -0.5, 0.2]])
    t = ca.SX.sym("t")
    X = integrate(m.x, t, m.f(m.x, u), _tumbling_state(m), np.linspace(0, 50, 11), rtol=1e-10,
                  atol=1e-12, max_step=0.5)
    H = np.array(m.momentum.map(X.shape[0])(X.T)).T
    assert np.abs(H - H[0]).max() <= 1e-7 * np.abs(H[0]).max()


@pytest.mark.parametrize("profile, rate, accel, offset, duration", [
    (1, 1.748e-2, 2.07e-4, 42.8, 744.0), (2, 2.642e-2, 4.73e-4, 28.3, 492.0)])
def test_slew_profiles(profile, rate, accel, offset, duration):
    pr = iog_slewing.PROFILES[profile]
    assert pr.peak_rate_radps == pytest.approx(rate, rel=1e-3)
    assert pr.peak_accel_radps2 == pytest.approx(accel, rel=3e-3)
    assert pr.peak_accel_offset_s == pytest.approx(offset, abs=0.05)
    assert pr.duration_s == duration
    t = np.linspace(0, duration, 200001)
    assert np.abs(pr.rate(t)).max() == pytest.approx(pr.peak_rate_radps, rel=1e-9)
    assert np.abs(pr.accel(t)).max() == pytest.approx(pr.peak_accel_radps2, rel=1e-7)
    assert t[np.argmax(np.abs(pr.rate(t)))] == pytest.approx(pr.center_s, abs=0.01)
    h = 1e-4
    np.testing.assert_allclose((pr.angle(t[1:-1] + h) - pr.angle(t[1:-1] - h)) / (2 * h),
                               pr.rate(t[1:-1]), atol=1e-10)
    np.testing.assert_allclose((pr.rate(t[1:-1] + h) - pr.rate(t[1:-1] - h)) / (2 * h),
                               pr.accel(t[1:-1]), atol=1e-10)
    assert float(pr.angle(0.0)) == pytest.approx(1.136, rel=1e-4)


def test_slew_law_linearises_to_the_pointing_chain():
    """Closed-loop eigenvalues about a zero command: those of design.loops on the linear
    plant, plus the gyro pair of the command replica."""
    sa = calibrated()
    m = SlewingModel(SlewingBodies.from_params(P, "baseline"))
    ctl = iog_slewing.table_controller("baseline", sa)
    slew = EigenaxisSlew(TanhProfile(0.0, 0.0, 1.0), (0.0, -1.0, 0.0))
    x, t, xdot = closed_loop(m, ctl, slew)
    x0 = np.concatenate([m.state(), ctl.initial_state(slew, 0.0, np.zeros(3))])
    ours = np.linalg.eigvals(np.array(ca.Function("J", [x, t], [ca.jacobian(xdot, x)])(x0, 0)))
    loop = PointingLoop(tuple(
        LoopChannel(f"telescope_omega_{a}", f"hinge_T{a}", g, Gyro(sa.gyro_hz, sa.gyro_damping),
                    Torquer(sa.torquer_hz)) for a, g in zip("xyz", ctl.gains, strict=True)))
    linear = np.linalg.eigvals(close_loop(build_slewing_linear(P).to_statespace(), loop).A)
    wn = 2 * np.pi * sa.gyro_hz
    replica = np.roots([1.0, 2 * sa.gyro_damping * wn, wn**2])
    moving = lambda lam: np.sort_complex(lam[np.abs(lam) > 1e-3])  # noqa: E731
    expected = np.sort_complex(np.concatenate([moving(linear), replica]))
    got = moving(ours)
    assert got.shape == expected.shape
    assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()


def test_proper_initialisation():
    """Body 3 on the command, pedestal quasi-static, zero total angular momentum."""
    sa = calibrated()
    m = SlewingModel(SlewingBodies.from_params(P, "baseline"))
    ctl = iog_slewing.table_controller("baseline", sa)
    slew = iog_slewing.slew_for(1, "45deg")
    t0 = 322.0
    x0 = initial_state(m, ctl, slew, t0)
    x, t, xdot = closed_loop(m, ctl, slew)
    xd = np.array(ca.Function("f", [x, t], [xdot])(x0, t0)).ravel()
    alpha = np.asarray(slew.axis) * slew.profile.accel(t0)
    np.testing.assert_allclose(xd[I_W3], alpha, rtol=1e-6, atol=1e-12)
    assert np.abs(xd[I_V2]).max() < 1e-10 and np.abs(xd[I_W2]).max() < 1e-10
    assert np.abs(np.array(m.momentum(x0[:27]))).max() < 1e-6
    np.testing.assert_allclose(x0[I_W3], np.asarray(slew.axis) * slew.profile.rate(t0))


def test_tolerance_convergence():
    """Results change by < 0.1 % when the integrator tolerances are tightened x10."""
    sa = calibrated()
    m = SlewingModel(SlewingBodies.from_params(P, "slewing"))
    ctl = iog_slewing.table_controller("slewing", sa)
    slew = iog_slewing.slew_for(2, "-y")
    config = iog_slewing.Config()
    tight = dataclasses.replace(config, rtol=config.rtol / 10, atol=config.atol / 10)
    a, b = (slew_metrics(iog_slewing.run_case(m, ctl, slew, c, window=True))
            for c in (config, tight))
    for key in ("pedestal_rot_rad", "elongation_m", "torque_Nm", "tracking_arcsec"):
        assert b[key] == pytest.approx(a[key], rel=1e-3), key


def test_small_angle_limit():
    assert small_angle_limit_rad() == pytest.approx(0.2002, abs=1e-4)


# ------------------------------------------------------------------------ the study
PINNED = {
    "H15 slewing telescope: max pedestal rotation": (0.067055, DEVIATES),
    "H15 slewing telescope: max isolator elongation": (0.017227, DEVIATES),
    "H15 slewing telescope: max hinge torque, profile 2": (1.2258, DEVIATES),
    "H15 slewing telescope: max tracking error, profile 2": (0.82127, DEVIATES),
    "H16 baseline, profile 1, 45deg-per-axis: pedestal rotation about x": (0.18135, DEVIATES),
    "H16 baseline, profile 1, 45deg-per-axis: pedestal rotation about y": (0.17902, REPRODUCED),
    "H16 baseline, profile 1, 45deg-per-axis: max isolator elongation": (0.090299, DEVIATES),
    "H16 baseline, profile 1, 45deg: pedestal rotation about x": (0.11702, DEVIATES),
    "H16 baseline, profile 1, 45deg: pedestal rotation about y": (0.11599, DEVIATES),
    "H16 baseline, profile 1, 45deg: max isolator elongation": (0.058523, DEVIATES),
    "H16 baseline, profile 2: small-angle pedestal broken (1 = yes)": (1.0, REPRODUCED),
    "Payload limit, profile 1: largest J3y within the stated limits": (2250.2, REPRODUCED),
}


@pytest.fixture(scope="module")
def study(outcomes):
    return study_result(outcomes, iog_slewing.NAME)


def test_every_comparison_is_pinned(study):
    assert {c.item for c in study.comparisons} == set(PINNED)


@pytest.mark.parametrize("item", sorted(PINNED))
def test_pinned_comparisons(study, item):
    value, status = PINNED[item]
    c = {c.item: c for c in study.comparisons}[item]
    assert c.status == status
    assert c.ours == pytest.approx(value, rel=1e-3)
    assert c.status == REPRODUCED or c.note


def test_slewing_telescope_is_satisfactory(study):
    """The seed's H15 verdict: every slewing-telescope run stays within its bounds."""
    t = study.tables["table_5_2"][1]
    light = t[(t.telescope == "slewing") & (t.axis != "45deg-per-axis")]
    assert light.small_angle_valid.all()
    assert (light.pedestal_rot_rad <= 9.12e-2).all() and (light.elongation_m <= 2.65e-2).all()
    assert (light.torque_Nm <= 1.69).all() and (light.tracking_arcsec <= 1.474).all()


def test_payload_sweep_is_monotone(study):
    sweep = study.tables["payload_sweep"][1]
    for _, s in sweep.groupby("profile"):
        s = s.sort_values("J3y_kgm2")
        assert (np.diff(s.elongation_m) > 0).all()
        # the pedestal rotation grows until the pedestal tumbles (about pi rad, far outside
        # the small-angle model the seed's limits refer to)
        valid = s[s.pedestal_rot_rad < 1.0]
        assert len(valid) >= 3 and (np.diff(valid.pedestal_rot_rad) > 0).all()
    limits = study.tables["payload_limit"][1]
    stated = limits[limits.criterion == "stated limits"].set_index("profile").max_J3y_kgm2
    assert stated[2] < stated[1]
