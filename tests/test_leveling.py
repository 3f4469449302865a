"""Leveling mechanism (seed 001): plant, parameter file, PID design, limited simulation, study."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest
from conftest import study_result

from arcsec.design.controllers import pd_rolloff_controller
from arcsec.design.margins import loop_margins
from arcsec.design.pid import loop_shaped_pid
from arcsec.design.timeresponse import simulate_foh
from arcsec.plants.leveling.pendulum import (
    G,
    Pendulum,
    build_leveling,
    derived_inertias,
    equivalent_drag_damping,
    load_leveling_params,
    prescribe,
    static_response,
)
from arcsec.plants.params import ParamError
from arcsec.studies.framework import register
from arcsec.studies.framework.base import CONSISTENCY, DERIVED, DEVIATES, REPRODUCED
from arcsec.studies.leveling import leveling as study

DEG = math.pi / 180


@pytest.fixture(scope="module")
def pend():
    return Pendulum.from_params(load_leveling_params())


@pytest.fixture(scope="module")
def result(outcomes):
    return study_result(outcomes, study.NAME)


# --------------------------------------------------------------------- parameter file
def test_derived_inertias_follow_the_seed_formulas():
    inertia = derived_inertias(load_leveling_params())
    assert inertia["gondola"] == pytest.approx(300 * 5.4**2 / 12 + 300 * 3**2 / 4)  # 1404.0
    assert inertia["gondola"] == pytest.approx(1404.0)
    assert inertia["capsule"] == pytest.approx(1000 * 5.6**2 / 12 + 1000 * 0.7**2 / 4)
    assert inertia["capsule"] == pytest.approx(2735.8, abs=0.05)


@pytest.mark.parametrize(("old", "new", "needles"), [
    ('mass = { value = "1000 kg"', 'mass = { value = "-1000 kg"',
     ("capsule.mass", "out of range", "> 0")),
    ('"2.8 m"', '"2.8 kg"', ("capsule.cm_to_joint", "expected length")),
    ('modal_ratio = { value = "0.005"', 'modal_ratio = { value = "1.5"',
     ("damping.modal_ratio", "0 to 1")),
    ("carriage_mass = {", "carriage_mas = {",
     ("translator.carriage_mas", "did you mean 'translator.carriage_mass'")),
])
def test_bad_parameter_values_are_named(param_file, old, new, needles):
    path = param_file("leveling.toml", lambda t: t.replace(old, new, 1))
    with pytest.raises(ParamError) as err:
        load_leveling_params(path)
    for needle in (str(path), *needles):
        assert needle in str(err.value)


# -------------------------------------------------------------------------- plant
def test_matrices_match_the_reference_equations(pend):
    """Reference 6.4: M and K = g diag(0, m_T R, S_s, S_g, S_c) of the seed's chain."""
    m = build_leveling(pend, "torque", vertical=False)
    R, L, r, h, d = (pend.balloon_radius, pend.shroud_length, pend.r, pend.h, pend.d)
    mg, mc, mT = pend.gondola_mass, pend.capsule_mass, pend.gondola_mass + pend.capsule_mass
    Ss, Sg, Sc = mT * L, mg * r + mc * (r + h), mc * d
    M = np.array([
        [pend.balloon_mass + pend.added_mass + mT, mT * R, Ss, Sg, Sc],
        [mT * R, pend.balloon_inertia + mT * R**2, R * Ss, R * Sg, R * Sc],
        [Ss, R * Ss, pend.shroud_inertia + mT * L**2, L * Sg, L * Sc],
        [Sg, R * Sg, L * Sg, pend.gondola_inertia + mg * r**2 + mc * (r + h)**2,
         mc * (r + h) * d],
        [Sc, R * Sc, L * Sc, mc * (r + h) * d, pend.capsule_inertia + mc * d**2]])
    assert m.coords == ("balloon_x", "balloon_theta", "shroud_theta", "gondola_theta",
                        "capsule_theta")
    np.testing.assert_allclose(m.M, M, rtol=1e-12)
    np.testing.assert_allclose(m.K, G * np.diag([0, mT * R, Ss, Sg, Sc]), rtol=1e-12)


def periods(model) -> np.ndarray:
    """Undamped periods (s) of the oscillating modes, longest first."""
    w2 = np.linalg.eigvals(np.linalg.solve(model.M, model.K)).real
    return np.sort(2 * np.pi / np.sqrt(w2[w2 > 1e-9]))[::-1]


def test_mode_periods_match_the_reference(pend):
    """Reference 6.4: 22.3 / 7.6 / 2.6 / 1.2 s (m_s = 0) and 22.0 / 7.55 / 2.63 / 1.25 s
    with a uniform 73.5 kg shroud; the buoyancy period is the parameter."""
    T = periods(build_leveling(pend, "torque"))
    np.testing.assert_allclose(T, [pend.buoyancy_period, 22.3, 7.60, 2.597, 1.200], rtol=2e-3)
    uniform = dataclasses.replace(pend, shroud_mass=12 * pend.shroud_inertia /
                                  pend.shroud_length**2)
    np.testing.assert_allclose(periods(build_leveling(uniform, "torque"))[1:],
                               [22.0, 7.553, 2.631, 1.252], rtol=2e-3)


def test_static_gains(pend):
    """u = -(m_g r + m (r+h)) / m per unit gondola tilt (pinned; reference H16: -6.21 m
    without the carriage); clamped adds m_c d; option 1 DC gain 1/(m_c g d)."""
    bare = dataclasses.replace(pend, carriage_mass=0.0)
    pinned = static_response(build_leveling(bare, "pinned_slider"), "slider_u")
    assert 1 / pinned["gondola_theta"] == pytest.approx(-6.21, rel=1e-9)
    assert pinned["capsule_theta"] == 0.0  # the pinned capsule hangs vertical statically
    clamped = static_response(build_leveling(bare, "clamped_slider"), "slider_u")
    assert 1 / clamped["gondola_theta"] == pytest.approx(-9.01, rel=1e-9)
    ss = build_leveling(pend, "torque", drag_damping=1.0, vertical=False).to_statespace()
    G1 = ss[ss.output_labels.index("capsule_theta"), ss.input_labels.index("joint_torque")]
    assert abs(G1(2j * np.pi * 1e-4)) == pytest.approx(1 / (1000 * G * 2.8), rel=1e-3)


@pytest.mark.parametrize("joint", ["pinned_slider", "clamped_slider"])
def test_prescribed_motion_satisfies_the_force_driven_equations(pend, joint):
    """For any state and input of the kinematic model, its accelerations and its slider
    force satisfy M q'' + D q' + K q = F [wind, force] of the force-driven model."""
    model = build_leveling(pend, joint, drag_damping=5.0, vertical=False)
    kin = prescribe(model, "slider_u", "slider_force")
    rng = np.random.default_rng(7)
    n = len(model.coords)
    order = [kin.state_labels.index(c) for c in model.coords]
    rates = [kin.state_labels.index(f"{c}_dot") for c in model.coords]
    for _ in range(5):
        x, u = rng.standard_normal(kin.nstates), rng.standard_normal(kin.ninputs)
        xdot = kin.A @ x + kin.B @ u
        q, qd, qdd = x[order], x[rates], xdot[rates]
        force = (kin.C @ x + kin.D @ u)[kin.output_labels.index("slider_force")]
        inputs = np.zeros(len(model.inputs))
        inputs[model.inputs.index("wind_speed")] = u[kin.input_labels.index("wind_speed")]
        inputs[model.inputs.index("slider_force")] = force
        residual = model.M @ qdd + model.D @ qd + model.K @ q - model.F @ inputs
        scale = np.abs(model.M @ qdd).max() + np.abs(model.K @ q).max()
        assert np.max(np.abs(residual)) <= 1e-12 * scale
        assert qdd[model.coords.index("slider_u")] == pytest.approx(u[0])
    assert n == kin.nstates // 2


def test_drag_describing_function():
    """The fundamental of k |v| v for v = V sin(wt) is (8 / 3 pi) k V v."""
    k, V = 13.48, 7.0
    phase = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    force = k * np.abs(V * np.sin(phase)) * V * np.sin(phase)
    fundamental = 2 * np.mean(force * np.sin(phase))
    assert equivalent_drag_damping(k, V) * V == pytest.approx(fundamental, rel=1e-9)


# ------------------------------------------------------------------------- design
def test_loop_shaped_pd_matches_the_rigid_body_pd():
    """With no integral, loop_shaped_pid on J s^2 gives pd_rolloff_controller's gains."""
    J, fc = 250.0, 2.0
    plant = control.ss(control.tf([1.0], [J, 0.0, 0.0]))
    pid = loop_shaped_pid(plant(2j * np.pi * fc), fc, phase_margin_deg=45.0,
                          integral_ratio=math.inf, rolloff_ratio=10.0, rolloff_damping=1.0)
    ref = pd_rolloff_controller(J, fc, phase_margin_deg=45.0, rolloff_ratio=10.0)
    assert pid.ki == 0.0
    np.testing.assert_allclose([pid.kp, pid.kd], ref.C[0], rtol=1e-12)


def test_loop_shaped_pid_meets_the_crossover():
    plant = control.ss(control.tf([2.0], [1.0, 0.4, 4.0]))
    pid = loop_shaped_pid(plant(2j * np.pi * 1.5), 1.5, phase_margin_deg=50.0,
                          integral_ratio=5.0, rolloff_ratio=6.0)
    margins = loop_margins(pid.series(plant))
    crossing = margins.gain_crossings[-1]
    assert crossing.freq_hz == pytest.approx(1.5, rel=1e-9)
    assert crossing.phase_margin_deg == pytest.approx(50.0, abs=1e-6)
    with pytest.raises(ValueError, match="kd of the opposite sign"):  # needs 60 deg of lag
        loop_shaped_pid(plant(2j * np.pi * 0.05), 0.05, phase_margin_deg=120.0,
                        integral_ratio=5.0)


# --------------------------------------------------------------------- simulation
def test_limits_hold_in_simulation(pend):
    """Stroke, speed and thrust (reduced to make it bind) and the torque never exceed."""
    config = dataclasses.replace(study.Config(), swing_duration_s=40.0, thrust_n=600.0)
    drag = 1.0
    choice = study._design(pend, "clamped_slider", config, drag, robust=False)
    plant, run = study._swing_run(pend, "clamped_slider", config, choice, 90.0, capture=True)
    out = run.outputs
    assert np.max(np.abs(out["slider_u"])) <= config.stroke_m * (1 + 1e-12)
    assert np.max(np.abs(out["slider_speed"])) <= config.speed_m_s * (1 + 1e-12)
    assert np.max(np.abs(out["slider_force"])) <= config.thrust_n * (1 + 1e-9)
    assert run.saturated.any()
    assert np.isclose(np.max(np.abs(out["slider_force"])), config.thrust_n, rtol=1e-6)
    choice = study._design(pend, "torque", config, drag, robust=False)
    _, run = study._swing_run(pend, "torque", config, choice, 60.0, capture=True)
    assert np.max(np.abs(run.actuator)) == pytest.approx(config.torque_limit_nm)


def test_sampled_simulation_converges_to_the_exact_linear_response(pend):
    """With no limit reached, the held-actuator simulation tends to the continuous loop."""
    config = dataclasses.replace(study.Config(), dt_s=0.001, swing_duration_s=20.0)
    choice = study._design(pend, "clamped_slider", study.Config(), 1.0, robust=False)
    plant, run = study._swing_run(pend, "clamped_slider", config, choice, 5.0)
    assert not run.saturated.any()
    loop = study._linear_closed_loop(plant, choice)
    x0 = 5 * study.ARCMIN * study._hold_mode(plant, choice).state
    exact = simulate_foh(loop, run.t, np.zeros(run.t.size), x0)
    theta = exact.y[:, loop.output_labels.index("capsule_theta")]
    assert np.max(np.abs(run.outputs["capsule_theta"] - theta)) <= 5e-3 * np.max(np.abs(theta))


# -------------------------------------------------------------------------- study
EXPECTED = {  # item: (ours, status)
    "H13 vertical buoyancy mode period": (250.0, CONSISTENCY),
    "H14 train pendulum mode period": (22.3044, DERIVED),
    "H14 balloon rocking mode period": (7.60295, DERIVED),
    "H14 capsule mode period": (2.59728, DERIVED),
    "H14 gondola mode period": (1.19972, DERIVED),
    "H14 capsule alone about a fixed joint": (0.25645, DERIVED),
    "H13 balloon drag 1/2 rho C_d A": (13.4785, DERIVED),
    "H13 buoyancy spring k_v at T = 200 s": (5.1618, DERIVED),
    "H13 buoyancy spring k_v at T = 300 s": (2.2941, DERIVED),
    "H16 option-2 static gain u / gondola tilt (pinned joint)": (-6.17512, DEVIATES),
    "H10 option-1 holding torque at the 1 deg design swing": (481.48, REPRODUCED),
    "H9 option 1 holds 0.01 deg: largest train swing": (0.83077, DEVIATES),
    "H11 option 2 holds 0.01 deg: largest train swing": (0.11105, DEVIATES),
    "H12 option 2 holds the 0.1 deg requirement: largest train swing": (1.0568, REPRODUCED),
    "H15 option-2 thrust to hold the 1 deg design swing": (181.686, DEVIATES),
}


def test_every_seed_comparison(result):
    got = {c.item: c for c in result.comparisons}
    assert set(got) == set(EXPECTED)
    for item, (ours, status) in EXPECTED.items():
        c = got[item]
        assert c.ours == pytest.approx(ours, rel=1e-3), item
        assert c.status == status, item
        if status == REPRODUCED:
            assert register.agrees(study.NAME, c), item
        else:
            assert c.note, item


def test_study_limits_and_shape(result):
    sims = result.tables["simulations"][1]
    config = study.Config()
    assert (sims.peak_stroke_m.dropna() <= config.stroke_m * (1 + 1e-12)).all()
    assert (sims.peak_speed_m_s.dropna() <= config.speed_m_s * (1 + 1e-12)).all()
    assert (sims.peak_thrust_N.dropna() <= config.thrust_n).all()
    assert (sims.peak_torque_Nm.dropna() <= config.torque_limit_nm * (1 + 1e-12)).all()
    claims = result.tables["claims"][1].set_index("option")
    assert claims.loc["option 1 (torque)", "binding_0.01deg"] == "torque"
    assert claims.loc["option 2 clamped", "binding_0.01deg"] == "verticality"
    assert claims.loc["option 2 clamped", "binding_0.1deg"] == "stroke"
    assert claims.loc["option 2 pinned", "swing_within_0.01deg_deg"] < 0.05
    designs = result.tables["designs"][1]
    assert (designs.disk_margin >= config.min_disk_margin).all()
    robust = result.tables["robustness"][1]
    assert robust.stable.all()
    assert set(result.figures) == {"loops", "verticality_swing", "verticality_shear",
                                   "actuators"}
    assert result.name == "leveling-mechanism"
