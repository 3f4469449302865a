"""Table 2-4 gains, the seed's bandwidth definition, and loop closure / loop-break points."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsec.design.gains import bandwidth_hz, torque_ratio
from arcsec.design.loops import (
    CMG,
    Gyro,
    LoopChannel,
    PointingLoop,
    Torquer,
    close_loop,
    complementary_sensitivity,
    lead_lag,
    loop_transfer,
    notch,
    series,
)
from arcsec.plants.ips.gains import gains_for_bandwidth, table_gains
from arcsec.plants.ips.loops import calibrated, gimbal_loop
from arcsec.plants.registry import get_entry, plant_params


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-2, 1e7), st.floats(1e-2, 1e2))
def test_h11_minus_3db_at_1p0004_f(J, f):
    """H11: the Table 2-4 gains put the -3 dB point of T_C/T_D at 1.0004 f (+-0.1 %)."""
    bw = bandwidth_hz(J, table_gains(J, f))
    assert bw / f == pytest.approx(1.0004, rel=1e-3)
    assert torque_ratio(J, table_gains(J, f), bw) == pytest.approx(2**-0.5, rel=1e-10)


def test_inverse_bandwidth():
    g = gains_for_bandwidth(2335.0, 2.0)
    assert bandwidth_hz(2335.0, g) == pytest.approx(2.0, rel=1e-10)


def test_gains_reproduce_table_2_5():
    """Every IOG 2 Hz gain of Table 2-5 back-solves to 4.74, 8.41, 6.64 (J = J5 + J6)."""
    g = table_gains(2080.0, 2.0)
    assert (g.K_R, g.K_P, g.K_I) == pytest.approx((1.972e4, 7.00e4, 1.105e5), rel=2e-3)


def test_rigid_closed_loop_poles():
    """Rigid axis, ideal sensor/actuator: s/f = -2.377 and -1.181 +- j1.182 (ref. 4.4)."""
    J, f = 100.0, 1.0
    g = table_gains(J, f)
    lam = np.roots([J, g.K_R, g.K_P, g.K_I]) / f
    assert sorted(lam, key=np.real) == pytest.approx(
        sorted([-2.377, -1.181 + 1.182j, -1.181 - 1.182j], key=np.real), abs=2e-3)


def rigid_axis(J=50.0):
    return control.ss([[0, 1], [0, 0]], [[0], [1 / J]], [[1, 0], [0, 1]], 0,
                      states=["th", "om"], inputs=["T"], outputs=["theta", "omega"], name="axis")


@pytest.mark.parametrize("sensor, actuator, filters", [
    (None, None, ()),
    (Gyro(30.0, 0.7), CMG(15.0, 0.7), ()),
    (Gyro(30.0, 0.7), Torquer(20.0), (lead_lag(0.5, 5.0), notch(12.0, 0.05, 0.5))),
])
def test_loop_closure_matches_python_control(sensor, actuator, filters):
    """close_loop and loop_transfer agree with python-control's feedback of the same blocks."""
    J = 50.0
    plant = rigid_axis(J)
    ch = LoopChannel("omega", "T", table_gains(J, 1.0), sensor, actuator, filters)
    loop = PointingLoop((ch,))
    cl = close_loop(plant, loop)
    chain = control.ss(*ch.chain())
    ref = control.feedback(plant[1, 0], chain)   # omega/T with the chain in feedback
    w = np.logspace(-2, 2, 50)
    ours = control.ss(cl.A, cl.B[:, [0]], cl.C[[1]], 0)
    assert np.allclose(ours(1j * w), ref(1j * w), rtol=1e-9)
    for at in ("actuator", "sensor"):
        L = loop_transfer(plant, loop, at=at, channel=0)
        assert np.allclose(L(1j * w).ravel(), (chain * plant[1, 0])(1j * w).ravel(), rtol=1e-9)
        # closing the broken loop gives back the closed-loop poles
        Lcl = control.feedback(L, 1)
        assert np.allclose(np.sort_complex(np.linalg.eigvals(Lcl.A)),
                           np.sort_complex(np.linalg.eigvals(cl.A)), atol=1e-7)


def test_a_channel_chain_is_built_once_and_handed_out_as_copies():
    ch = LoopChannel("omega", "T", table_gains(50.0, 1.0), Gyro(30.0, 0.7), Torquer(20.0),
                     (notch(12.0, 0.05, 0.5),))
    first = ch.chain()
    first[0][0, 0] += 1.0  # a caller writing into its copy
    again = ch.chain()
    fresh = dataclasses.replace(ch).chain()  # a new channel builds its own
    for a, b in zip(again, fresh, strict=True):
        np.testing.assert_array_equal(a, b)
    assert again[0][0, 0] != first[0][0, 0]
    assert dataclasses.replace(ch) == ch  # the cache is not a field


def test_loop_at_a_time_keeps_other_channels_closed():
    plant = control.ss(np.zeros((4, 4)) + np.diag([1, 1], 2), np.vstack(
        [np.zeros((2, 2)), [[1 / 10, 0.02], [0.01, 1 / 20]]]), np.hstack(
        [np.zeros((2, 2)), np.eye(2)]), 0, inputs=["T1", "T2"], outputs=["w1", "w2"])
    loop = PointingLoop((LoopChannel("w1", "T1", table_gains(10, 1)),
                         LoopChannel("w2", "T2", table_gains(20, 1))))
    L0 = loop_transfer(plant, loop, channel=0)
    assert L0.ninputs == 1 and L0.noutputs == 1
    cl = close_loop(plant, loop)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(control.feedback(L0, 1).A)),
                       np.sort_complex(np.linalg.eigvals(cl.A)), atol=1e-8)
    assert loop_transfer(plant, loop).ninputs == 2


def test_bad_calls_raise_clear_errors():
    plant = rigid_axis()
    with pytest.raises(KeyError, match="did you mean 'omega'"):
        close_loop(plant, PointingLoop((LoopChannel("omegaa", "T", table_gains(1, 1)),)))
    loop = PointingLoop((LoopChannel("omega", "T", table_gains(1, 1)),))
    with pytest.raises(ValueError, match="break point"):
        loop_transfer(plant, loop, at="plant")
    with pytest.raises(IndexError, match="no channel 3"):
        loop_transfer(plant, loop, channel=3)
    with pytest.raises(ValueError):
        table_gains(-1.0, 2.0)
    with pytest.raises(ValueError):
        Gyro(0.0, 0.7)


def test_free_eigenvalue_count_is_exact_on_the_ips_loops():
    """IOG: 3 conserved momenta (Jordan pairs) + 3 gyro offsets; FP: CMGs change momentum."""
    from arcsec.design.loops import free_eigenvalue_count
    from arcsec.plants.registry import build_plant, plant_params

    for name, expected, inputs, outputs in (
            ("iog", 9, "hinge_T", "telescope_omega_"), ("fp", 3, "cmg3_T", "pallet_b_omega_")):
        p = plant_params(name)
        plant = build_plant(name).to_statespace()
        J = p["inertia.J2"] + p["inertia.J3"] if name == "fp" else p["inertia.J6"]
        loop = PointingLoop(tuple(LoopChannel(f"{outputs}{a}", f"{inputs}{a}",
                                              table_gains(J[i], 0.2)) for i, a in enumerate("xyz")))
        n = free_eigenvalue_count(plant, loop)
        assert n == expected
        lam = np.sort(np.abs(np.linalg.eigvals(close_loop(plant, loop).A)))
        assert lam[n - 1] < 1e-5 and lam[n] > 1e-2


def test_complementary_sensitivity_is_l_over_1_plus_l_per_channel():
    """T_i of the closed loop equals L_i / (1 + L_i) of the loop broken at actuator i."""
    p = plant_params("iog")
    plant = get_entry("iog").builder(p).to_statespace()
    loop = gimbal_loop(p, 1.0, calibrated(), sensor_body="telescope")
    A, B, C = complementary_sensitivity(plant, loop)
    w = np.geomspace(0.05, 500.0, 41)
    for i in range(len(loop.channels)):
        L = loop_transfer(plant, loop, "actuator", i)
        La, Lb, Lc, Ld = (np.asarray(m, dtype=float) for m in (L.A, L.B, L.C, L.D))
        for x in w:
            li = (Lc @ np.linalg.solve(1j * x * np.eye(La.shape[0]) - La, Lb) + Ld)[0, 0]
            ti = C[i] @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, B[:, i])
            assert ti == pytest.approx(li / (1 + li), rel=1e-8, abs=1e-12)


def test_series_equals_python_control_also_for_a_two_input_first_block():
    """``series`` against ``control.series`` (both: first block at the input) on
    a chain whose first block maps 2 inputs to 1 output, then two SISO blocks."""
    rng = np.random.default_rng(5)
    blocks = [(rng.standard_normal((3, 3)), rng.standard_normal((3, 2)),
               rng.standard_normal((1, 3)), rng.standard_normal((1, 2)))]
    blocks += [(rng.standard_normal((k, k)), rng.standard_normal((k, 1)),
                rng.standard_normal((1, k)), rng.standard_normal((1, 1))) for k in (2, 1)]
    ours = control.ss(*series(*blocks))
    ref = control.series(*[control.ss(*b) for b in blocks])
    w = np.geomspace(0.1, 100.0, 7)
    assert np.allclose(ours(1j * w), ref(1j * w), rtol=1e-12)
