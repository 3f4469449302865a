"""Damping tables and closed-loop bandwidth against closed forms and plain solves."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.lti import RigidModeError
from arcsec.design.modal import closed_loop_bandwidth, damping_table
from arcsec.plants.modal import benchmark_plant, flexible_modal_plant

FREQS = np.array([5.0, 12.5, 31.0, 77.0])
ZETAS = np.array([0.005, 0.01, 0.02, 0.005])


def test_damping_table_recovers_modal_parameters():
    G = flexible_modal_plant(100.0, FREQS, ZETAS, [0.3, 0.2, 0.25, 0.1])
    table = damping_table(G, n_rigid=2)
    assert len(table) == 4 and list(table["freq_hz"]) == sorted(table["freq_hz"])
    assert np.allclose(table["freq_hz"], FREQS, rtol=1e-12)
    assert np.allclose(table["damping_ratio"], ZETAS, rtol=1e-9)
    assert np.allclose(table["damped_freq_hz"], FREQS * np.sqrt(1 - ZETAS**2), rtol=1e-12)
    assert np.allclose(table["time_constant_s"], 1 / (ZETAS * 2 * np.pi * FREQS), rtol=1e-9)
    assert list(table["dominant_state"]) == ["q1", "q2", "q3", "q4"]


def test_damping_table_rigid_modes_and_names():
    G = flexible_modal_plant(100.0, FREQS, ZETAS, 0.2)
    assert len(damping_table(G.A)) == 6  # two (numerically) real rigid eigenvalues kept
    with pytest.raises(RigidModeError):
        damping_table(G, n_rigid=3)
    with pytest.raises(ValueError, match="names"):
        damping_table(G.A, names=["a"])
    unstable = damping_table(np.array([[0.0, 1.0], [-4.0, 0.4]]))
    assert unstable["damping_ratio"][0] == pytest.approx(-0.1)
    assert unstable["time_constant_s"][0] == pytest.approx(-5.0)


def test_bandwidth_of_first_and_second_order_closed_forms():
    a = 7.0
    assert closed_loop_bandwidth(ct.tf2ss(a, [1, a])) * 2 * np.pi == pytest.approx(
        a * math.sqrt(10 ** 0.3 - 1), rel=1e-10)  # |a/(jw+a)|² = 10^-0.3
    wn, z = 3.0, 0.4
    T = ct.ss([[0, 1], [-wn**2, -2 * z * wn]], [[0], [wn**2]], [[1, 0]], 0)
    # |T|² = 10^-0.3  <=>  (1 - x²)² + (2 z x)² = 10^0.3 with x = w/wn
    c = 10 ** 0.3
    x2 = (2 - 4 * z**2 + math.sqrt((4 * z**2 - 2) ** 2 - 4 * (1 - c))) / 2
    assert closed_loop_bandwidth(T) * 2 * np.pi == pytest.approx(wn * math.sqrt(x2), rel=1e-10)
    assert closed_loop_bandwidth(T, drop_db=10 * math.log10(2)) * 2 * np.pi == pytest.approx(
        wn * math.sqrt(1 - 2 * z**2 + math.sqrt(4 * z**4 - 4 * z**2 + 2)), rel=1e-10)


def test_bandwidth_of_flexible_closed_loop_against_plain_solve():
    L = pd_rolloff_controller(100.0, 0.5) * benchmark_plant(29)["angle", "torque"]
    T = ct.feedback(L, 1)
    f_b = closed_loop_bandwidth(T)
    A, B, C = T.A, T.B, T.C
    n = A.shape[0]

    def mag(w):
        return abs((C @ np.linalg.solve(1j * w * np.eye(n) - A, B))[0, 0])

    dc = abs((C @ np.linalg.solve(-A, B))[0, 0])
    assert mag(2 * np.pi * f_b) == pytest.approx(dc * 10 ** (-3 / 20), rel=1e-10)
    below = np.geomspace(1e-3, 2 * np.pi * f_b, 400)[:-1]
    assert min(mag(w) for w in below) > dc * 10 ** (-3 / 20)
    assert 0.5 < f_b < 2.0  # a 0.5 Hz crossover with 50° of phase margin


def test_bandwidth_errors():
    with pytest.raises(ValueError, match="pole at the origin"):
        closed_loop_bandwidth(ct.tf2ss(1, [1, 0]))
    with pytest.raises(ValueError, match="zero DC gain"):
        closed_loop_bandwidth(ct.tf2ss([1, 0], [1, 1]))
    with pytest.raises(ValueError, match="SISO"):
        closed_loop_bandwidth(benchmark_plant(1))
    assert closed_loop_bandwidth(ct.ss([[-1.0]], [[1.0]], [[0.0]], [[1.0]])) == math.inf
