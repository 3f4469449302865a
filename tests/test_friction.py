"""Stick-slip friction simulator, describing functions and the friction-wire study.

Every check compares against an independent computation: closed forms for a
mass with Coulomb friction, the defining stick/slip conditions step by step,
an exact linear simulation driven by the recorded friction torque,
python-control's describing functions, the classical relay result for
1/(s+1)^3, a Nyquist crossing against an eigenvalue bisection, and the
allowable levels plugged back into fresh simulations.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import control
import numpy as np
import pytest
from conftest import study_result
from threadpoolctl import threadpool_limits

from arcsec.design.friction import (
    FrictionChannel,
    coulomb_describing_function,
    predict_limit_cycles,
    simulate_friction,
    steady_oscillation,
    with_viscous,
)
from arcsec.design.loops import close_loop
from arcsec.design.timeresponse import simulate_foh
from arcsec.plants.ips.loops import calibrated, gimbal_loop
from arcsec.plants.ips.six_body import look_angle_dcm
from arcsec.plants.registry import plant_params
from arcsec.studies.ips.friction_model import Config, friction_contribution, harness_plant
from arcsec.studies.ips.friction_wire import NAME

CONFIG = Config()


@pytest.fixture(autouse=True, scope="module")
def _single_threaded_blas():
    with threadpool_limits(limits=1):  # small dense matrices: threads only contend
        yield


@pytest.fixture(scope="module")
def result(outcomes):
    return study_result(outcomes, NAME)


def _table(result, key):
    return result.tables[key][1]


def _iog_closed(plant=None):
    """The nominal IOG loop (2 Hz, gyros on the telescope) around ``plant`` (default nominal)."""
    plant = harness_plant("iog", 0.0) if plant is None else plant
    return close_loop(plant.to_statespace(), gimbal_loop(plant_params("iog"), 2.0, calibrated()))


def _hinges(coulomb: float, viscous: float = 0.0) -> list[FrictionChannel]:
    return [FrictionChannel(f"hinge_T{a}", f"hinge_rate_{a}", coulomb, viscous) for a in "xyz"]


def _mass(m: float):
    """Unit-free mass: states (x, v), input force, outputs x and v."""
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0 / m]], np.eye(2), np.zeros((2, 1)),
                      inputs=["f"], outputs=["x", "v"])


# ------------------------------------------------------------------------------ geometry
@pytest.mark.parametrize("option,look_deg", [("iog", 0.0), ("sepb", 0.0), ("iog", 40.0)])
def test_hinge_rate_is_gimbal_minus_pedestal_rate(option, look_deg):
    """``F_h' q'`` is the bearing's relative rate: gimbal minus pedestal, in gimbal axes."""
    m = harness_plant(option, 0.0, {"pointing.look_angle": f"{look_deg} deg"})
    rows = {n: m.Cv[i] for i, n in enumerate(m.v_outputs)}
    C = look_angle_dcm(math.radians(look_deg))
    pedestal = np.array([rows[f"pedestal_omega_{a}"] for a in "xyz"])
    for j, a in enumerate("xyz"):
        relative = rows[f"gimbal_omega_{a}"] - C[:, j] @ pedestal
        np.testing.assert_allclose(rows[f"hinge_rate_{a}"], relative, atol=1e-12)


# ---------------------------------------------------------------------- the stick-slip step
def test_coulomb_deceleration_matches_closed_form():
    """From v0 under Coulomb friction: v = v0 - Fc t/m until m v0/Fc, distance m v0^2/(2 Fc)."""
    m, v0, fc = 2.0, 1.5, 0.7
    t_stop, distance = m * v0 / fc, m * v0**2 / (2 * fc)
    errors = []
    for h in (0.01, 0.005):
        t = np.arange(0.0, 6.0 + h / 2, h)
        r = simulate_friction(_mass(m), [FrictionChannel("f", "v", fc)], t, x0=[0.0, v0])
        before = t < t_stop - h
        np.testing.assert_allclose(r.output("v")[before], v0 - fc * t[before] / m, atol=1e-12)
        np.testing.assert_allclose(r.output("x")[before],
                                   v0 * t[before] - fc * t[before] ** 2 / (2 * m), atol=1e-12)
        first_stuck = int(np.flatnonzero(r.stuck[:, 0])[0])
        assert first_stuck == math.ceil(t_stop / h)
        assert np.all(r.stuck[first_stuck:])
        assert np.all(np.abs(r.output("v")[first_stuck:]) <= 1e-15 * v0)
        errors.append(abs(r.output("x")[-1] - distance))
        assert errors[-1] <= fc * h**2 / (2 * m) * (1 + 1e-9)
    assert errors[1] < errors[0]


def test_sinusoid_below_breakaway_stays_stuck():
    """A force below Fs (here above Fc) never breaks the mass loose.

    The rate is zero at every sample and friction cancels the force's mean over
    each step. Inside a step the held torque cannot follow the ramp of the
    force, so the position creeps by exactly ``-h^2 (f_k - f_0) / (12 m)``: the
    scheme's bounded O(h^2) error, checked here in closed form.
    """
    m, fc, fs, h = 3.0, 1.0, 1.5, 0.01
    t = np.arange(0.0, 5.0 + 1e-9, h)
    f = 1.2 * np.sin(2.3 * t + 0.4)
    r = simulate_friction(_mass(m), [FrictionChannel("f", "v", fc, breakaway_nm=fs)], t, f)
    assert np.all(r.stuck[1:])
    assert np.max(np.abs(r.output("v"))) <= 1e-15
    np.testing.assert_allclose(r.output("x"), -h**2 * (f - f[0]) / (12 * m), atol=1e-15)
    np.testing.assert_allclose(r.friction_nm[:-1, 0], -(f[:-1] + f[1:]) / 2, atol=1e-12)


def test_breakaway_then_slip_matches_closed_form():
    """Ramp force r t with Fs > Fc: stuck until r t = Fs, then m v' = r t - Fc."""
    m, fc, fs, rate, h = 1.0, 1.0, 2.0, 1.0, 0.01
    t = np.arange(0.0, 4.0 + h / 2, h)
    r = simulate_friction(_mass(m), [FrictionChannel("f", "v", fc, breakaway_nm=fs)], t,
                          rate * t)
    t_b = fs / rate
    assert np.all(r.stuck[1:][t[1:] < t_b - h])
    assert np.max(np.abs(r.output("v")[t < t_b - h])) <= 1e-15
    late = t > t_b + h
    exact = (rate * (t[late] ** 2 - t_b**2) / 2 - fc * (t[late] - t_b)) / m
    np.testing.assert_allclose(r.output("v")[late], exact, atol=2 * fs * h / m)
    assert not np.any(r.stuck[late])


def test_step_size_convergence_first_order():
    """Forced oscillator in stick-slip: the error against a fine run shrinks with the step."""
    sys = control.ss([[0.0, 1.0], [-4.0, 0.0]], [[0.0], [1.0]], np.eye(2), np.zeros((2, 1)),
                     inputs=["f"], outputs=["x", "v"])
    ch = [FrictionChannel("f", "v", 0.3)]

    def run_h(h):
        t = np.arange(int(round(10.0 / h)) + 1) * h
        return t, simulate_friction(sys, ch, t, np.sin(1.3 * t)).output("x")

    t_ref, x_ref = run_h(1e-4)
    errors = []
    for h in (0.004, 0.002, 0.001):
        t, x = run_h(h)
        errors.append(np.max(np.abs(x - np.interp(t, t_ref, x_ref))))
    assert errors[0] / errors[1] > 1.5 and errors[1] / errors[2] > 1.5
    assert errors[2] < 5e-3 * np.max(np.abs(x_ref))


def test_coupled_channels_meet_the_stick_slip_conditions():
    """Two bearings in series (ground-mass 1, mass 1-mass 2) couple W; every step obeys the law."""
    m1, m2, k = 1.0, 0.5, 3.0
    M_inv = np.diag([1 / m1, 1 / m2])
    K = np.array([[k, 0.0], [0.0, 0.0]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-M_inv @ K, np.zeros((2, 2))]])
    F = np.array([[1.0, -1.0], [0.0, 1.0]])  # torque 1 on mass 1, torque 2 between 1 and 2
    B = np.vstack([np.zeros((2, 3)), M_inv @ np.hstack([F, [[0.0], [1.0]]])])
    C = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, -1.0, 1.0]])
    sys = control.ss(A, B, C, np.zeros((2, 3)), inputs=["T1", "T2", "push"],
                     outputs=["v1", "v2"])
    fc, fs = [0.4, 0.25], [0.5, 0.25]
    ch = [FrictionChannel("T1", "v1", fc[0], breakaway_nm=fs[0]),
          FrictionChannel("T2", "v2", fc[1], breakaway_nm=fs[1])]
    t = np.arange(0.0, 8.0 + 1e-9, 0.005)
    u = np.zeros((t.size, 3))
    u[:, 2] = 0.9 * np.sin(1.7 * t)
    r = simulate_friction(sys, ch, t, u)
    assert r.stuck[1:].any() and (~r.stuck[1:]).any()
    v_next, T = r.y[1:], r.friction_nm[:-1]
    for i in range(2):
        s = r.stuck[1:, i]
        np.testing.assert_allclose(v_next[s, i], 0.0, atol=1e-12)
        assert np.all(np.abs(T[s, i]) <= fs[i] * (1 + 1e-12))
        np.testing.assert_allclose(T[~s, i], -fc[i] * np.sign(v_next[~s, i]), rtol=1e-12)


def test_recorded_torque_reproduces_the_response_exactly():
    """IOG crew run: the friction torque, held per step, drives an exact linear FOH simulation."""
    sys = _iog_closed()
    c = 0.2
    ch = _hinges(1.0, c)
    t = np.arange(0.0, 10.0 + 1e-9, 0.002)
    names, outputs = list(sys.input_labels), list(sys.output_labels)
    u = np.zeros((t.size, len(names)))
    u[:, names.index("crew_Fy")] = calibrated().profile((0.0, 1.0, 0.0)).force(t)
    r = simulate_friction(sys, ch, t, u)
    rates = r.y[:, [outputs.index(f"hinge_rate_{a}") for a in "xyz"]]
    coulomb = r.friction_nm + c * rates  # the held Coulomb part of each step
    # a zero-order hold as a piecewise-linear input: sample times repeated with the new value
    tt = np.repeat(t, 2)[1:-1]
    uu = np.repeat(u, 2, axis=0)[1:-1]
    for j, a in enumerate("xyz"):
        uu[:, names.index(f"hinge_T{a}")] += np.repeat(coulomb[:-1, j], 2)
    y = simulate_foh(with_viscous(sys, ch), tt, uu).y
    exact = np.vstack([y[0::2], y[-1:]])
    for group in ("los_theta_", "hinge_rate_", "cmd_hinge_T"):
        j = [i for i, n in enumerate(outputs) if n.startswith(group)]
        np.testing.assert_allclose(exact[:, j], r.y[:, j], rtol=0,
                                   atol=1e-8 * np.max(np.abs(r.y[:, j])))
    assert 0.0 < np.mean(r.stuck) < 1.0


def test_viscous_fold_equals_a_damping_term_in_the_plant():
    """``with_viscous`` closes ``-c v``; the same c as a D term of the plant gives the same A."""
    c = 7.0
    m = harness_plant("iog", 0.0)
    rows = m.F[:, [m.inputs.index(f"hinge_T{a}") for a in "xyz"]].T
    damped = dataclasses.replace(m, D_terms={**m.D_terms, "bearing": c * rows.T @ rows})
    folded = with_viscous(_iog_closed(), _hinges(0.0, c))
    np.testing.assert_allclose(folded.A, _iog_closed(damped).A,
                               atol=1e-9 * np.max(np.abs(folded.A)))


def test_simulation_is_deterministic():
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    args = (_mass(1.0), [FrictionChannel("f", "v", 0.5)], t, np.cos(3 * t))
    a, b = simulate_friction(*args), simulate_friction(*args)
    assert np.array_equal(a.y, b.y) and np.array_equal(a.friction_nm, b.friction_nm)


# -------------------------------------------------------------------- describing functions
def test_coulomb_df_matches_python_control():
    amplitudes = np.array([1e-3, 0.02, 1.0, 7.5])
    ours = coulomb_describing_function(2.5, amplitudes)
    relay = control.relay_hysteresis_nonlinearity(2.5, 0.0)
    np.testing.assert_allclose(ours, control.describing_function(relay, amplitudes), rtol=1e-14)
    numeric = control.describing_function(lambda v: 2.5 * np.sign(v), amplitudes,
                                          num_points=20000)
    np.testing.assert_allclose(ours, numeric.real, rtol=1e-3)
    assert np.all(np.abs(numeric.imag) < 1e-3 * ours)


def test_relay_on_third_order_lag_matches_the_classical_result():
    """K/(s+1)^3 under a relay: DF predicts w = sqrt(3), A = 4 Fc K / (8 pi); simulation agrees."""
    K, fc = 2.0, 0.5
    sys = control.ss(control.tf([K], [1, 3, 3, 1]))
    sys = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=["u"], outputs=["y"])
    ch = [FrictionChannel("u", "y", fc)]
    df = predict_limit_cycles(sys, ch)
    (cycle,) = df.stable_cycles
    assert cycle.freq_hz == pytest.approx(math.sqrt(3) / (2 * math.pi), rel=1e-9)
    assert cycle.rate_amplitude == pytest.approx(4 * fc * K / (8 * math.pi), rel=1e-9)
    t = np.arange(0.0, 60.0 + 1e-9, 0.002)
    u = np.where(t < 0.5, 1.0, 0.0)
    osc = steady_oscillation(t, simulate_friction(sys, ch, t, u).output("y"), 30.0)
    assert osc.sustained
    assert osc.fundamental == pytest.approx(cycle.rate_amplitude, rel=0.2)
    assert osc.freq_hz == pytest.approx(cycle.freq_hz, rel=0.05)


def test_limit_cycle_prediction_matches_python_control():
    """IOG hinge z: our crossing search against ``control.describing_function_response``.

    python-control discards segment intersections whose determinant is below an
    absolute 1e-8, which G ~ 1e-3 rad/s per N*m never reaches; scaling G by 1/g0
    and the relay by g0 leaves ``1 + N G = 0`` unchanged.
    """
    sys = _iog_closed()
    ours = [c for c in predict_limit_cycles(sys, _hinges(1.0), 2).cycles if c.freq_hz > 0.3]
    assert len(ours) == 1 and ours[0].stable
    i = list(sys.input_labels).index("hinge_Tz")
    o = list(sys.output_labels).index("hinge_rate_z")
    g0 = 1e-3
    G = control.ss(sys.A, sys.B[:, [i]], sys.C[[o]] / g0, 0.0)
    w = 2 * np.pi * np.geomspace(0.3, 1.0, 400)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = control.describing_function_response(
            G, control.relay_hysteresis_nonlinearity(g0, 0.0), np.geomspace(1e-4, 1e-1, 200),
            omega=w).intersections
    assert len(theirs) == 1
    amplitude, omega = theirs[0]
    assert ours[0].rate_amplitude == pytest.approx(amplitude, rel=1e-3)
    assert ours[0].freq_hz == pytest.approx(omega / (2 * np.pi), rel=1e-3)


# ------------------------------------------------------------------------------ the study
def test_iog_limit_cycle_df_against_simulation(result):
    """The real IOG loop hunts on hinge z; DF amplitude within 20 %, frequency within 10 %."""
    cycles = _table(result, "limit_cycles").set_index(["option", "hinge_axis"])
    z = cycles.loc[("iog", "z")]
    assert z.sim_sustained
    assert abs(z.df_over_sim_amplitude - 1) <= 0.2
    assert abs(z.df_over_sim_freq - 1) <= 0.1
    for axis in "xyz":  # the SEPB: no cycle predicted, and the simulations settle
        sepb = cycles.loc[("sepb", axis)]
        assert math.isnan(sepb.df_freq_hz) and not sepb.sim_sustained


def test_viscous_stability_boundary_matches_nyquist(result):
    """The study's eigenvalue bisection on c against c = -1/G(jw) at G's negative real crossings."""
    sys = _iog_closed()
    nyquist = min(-1.0 / c.g_real for i in range(3)
                  for c in predict_limit_cycles(sys, _hinges(1.0), i).cycles)
    summary = _table(result, "summary_iog").set_index("effect")
    boundary = summary.loc["viscous"].stability_limit_level
    assert boundary == pytest.approx(nyquist, rel=CONFIG.bisection_rtol)
    assert summary.loc["viscous"].allowable_level < boundary


@pytest.mark.parametrize("option,effect", [("iog", "coulomb"), ("sepb", "coulomb"),
                                           ("iog", "harness")])
def test_allowable_level_plugged_back_meets_the_requirement(result, option, effect):
    """Fresh runs just below / above the allowable level bracket the requirement."""
    summary = _table(result, f"summary_{option}").set_index("effect")
    level = summary.loc[effect].allowable_level
    assert summary.loc[effect].allowable_set_by == "requirement"

    def ape(x):
        levels = [x if effect == e else 0.0 for e in ("coulomb", "viscous", "harness")]
        return friction_contribution(option, *levels, config=CONFIG).ape_arcsec

    margin = 2 * CONFIG.bisection_rtol
    assert ape(level * (1 - margin)) < CONFIG.requirement_arcsec < ape(level * (1 + margin))


def test_contribution_has_the_budget_fields(result):
    iog = friction_contribution("iog", 2.0, 0.5, 5.0, config=CONFIG)
    summary = _table(result, "summary_iog").set_index("effect")
    assert iog.ape_arcsec == pytest.approx(summary.loc["all three"].ape_increment_arcsec)
    assert iog.ape_arcsec == max(iog.transient_ape_arcsec, iog.cycle_ape_arcsec)
    assert iog.allowable_coulomb_nm == summary.loc["coulomb"].allowable_level
    assert iog.band_hz[0] <= iog.peak_hz <= iog.band_hz[1]
    fp = friction_contribution("fp", 2.0, 0.5, 0.0, config=CONFIG)
    assert fp.ape_arcsec == 0.0 and fp.rpe_arcsec == 0.0
    assert fp.allowable_coulomb_nm == math.inf and "no gimbal" in fp.note
    with pytest.raises(KeyError):
        friction_contribution("pallet", 1.0, 0.0, 0.0)
