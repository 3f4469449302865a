"""Sampled-data loops (design.sampled) and the sampling-quantisation study.

Every check compares with an independent computation: closed forms, a brute-force
ODE simulation of the sampled loop, the continuous loop (python-control state
space from design.loops) with and without a Pade delay, and a nonlinear quantised
simulation against the white-noise model.
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
from numpy.testing import assert_allclose
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.loops import (
    Gyro,
    LoopChannel,
    PointingLoop,
    Torquer,
    close_loop,
    closed_loop_matrices,
    free_eigenvalue_count,
    lead_lag,
    loop_transfer,
    rate_position_integral,
    series,
)
from arcsec.design.margins import loop_margins
from arcsec.design.sampled import (
    LoopSampler,
    SampledDisturbance,
    crew_disturbance,
    delayed_hold,
    lowest_stable_rate_hz,
    quantisation_noise,
    simulate_sampled,
    tustin,
)
from arcsec.design.timeresponse import simulate_foh
from arcsec.plants.ips.crew import CrewMotionProfile
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import (
    CREW_INPUTS,
    calibrated,
    crew_direction,
    gimbal_loop,
    peak_los_arcsec,
)
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.ips.sampling_model import (
    Config,
    nominal_design,
    quantised_extra_arcsec,
    sampling_contribution,
)
from arcsec.studies.ips.sampling_quantisation import run

# ---------------------------------------------------------------- fixtures


@pytest.fixture(autouse=True)
def single_threaded_blas():
    """Small dense matrices: BLAS threads only contend on the 2 shared cores."""
    with threadpool_limits(limits=1):
        yield


@pytest.fixture(scope="module")
def iog():
    """The nominal IOG design: plant, 2 Hz loop, sampler and crew-motion profile."""
    sa = calibrated()
    plant = build_plant("iog").to_statespace()
    loop = gimbal_loop(plant_params("iog"), 2.0, sa)
    return plant, loop, LoopSampler(plant, loop), sa.profile(crew_direction(0.0))


#: Small single-axis test plant: inertia (kg*m^2), crew-force arm (m), gyro and torquer.
J_AXIS, ARM_M, GYRO_HZ, GYRO_ZETA, TORQUER_HZ, BANDWIDTH_HZ = 400.0, 1.5, 50.0, 0.7, 100.0, 2.0


def _axis():
    """A rigid axis J theta'' = T_hinge + arm F_y with a gyro and a torquer (one channel)."""
    B = np.zeros((2, 4))
    B[1, 0], B[1, 2] = 1 / J_AXIS, ARM_M / J_AXIS
    plant = control.ss([[0.0, 1.0], [0.0, 0.0]], B, np.eye(2), np.zeros((2, 4)), name="axis",
                       inputs=["hinge_Tx", "crew_Fx", "crew_Fy", "crew_Fz"],
                       outputs=["los_theta_x", "omega_x"])
    loop = PointingLoop((LoopChannel("omega_x", "hinge_Tx", table_gains(J_AXIS, BANDWIDTH_HZ),
                                     Gyro(GYRO_HZ, GYRO_ZETA), Torquer(TORQUER_HZ)),))
    return plant, loop


def _brute_force(rate_hz: float, delay_s: float, profile: CrewMotionProfile, t_out: np.ndarray):
    """The sampled single-axis loop by scipy's ODE solver, law as scalar recursions.

    Continuous states theta, omega, gyro g, g', accumulated angle, torquer torque;
    every sample reads the accumulated angle, forms the mean rate, runs two Tustin
    (trapezoid) integrators and applies the command ``delay_s`` later.
    """
    gains = table_gains(J_AXIS, BANDWIDTH_HZ)
    wg, wt, T = 2 * np.pi * GYRO_HZ, 2 * np.pi * TORQUER_HZ, 1.0 / rate_hz

    def f(t, x, u, t0, f0, slope):
        theta, omega, g, gd, angle, torque = x
        force = (f0 + slope * (t - t0)) * profile.direction[1]  # linear within a segment
        return [omega, (torque + ARM_M * force) / J_AXIS, gd,
                wg * wg * (omega - g) - 2 * GYRO_ZETA * wg * gd, g, wt * (u - torque)]

    t_end = t_out[-1]
    samples = np.arange(0.0, t_end + 1e-12, T)
    events = np.sort(np.concatenate([samples, samples + delay_s, profile.breakpoints().t_s,
                                     [t_end]]))
    events = events[(events <= t_end) & (np.diff(events, prepend=-1.0) > 1e-12)]  # merged
    x, u_now, u_next = np.zeros(6), 0.0, 0.0
    prev_angle = prev_rate = a = b = 0.0
    out = np.empty(t_out.size)
    for t0, t1 in zip(events[:-1], events[1:], strict=True):
        if np.any(np.isclose(t0, samples, rtol=0, atol=1e-12)):
            rate = (x[4] - prev_angle) / T
            a_new = a + T / 2 * (rate + prev_rate)
            b = b + T / 2 * (a_new + a)
            a, prev_angle, prev_rate = a_new, x[4], rate
            u_next = -(gains.K_R * rate + gains.K_P * a + gains.K_I * b)
        if np.any(np.isclose(t0, samples + delay_s, rtol=0, atol=1e-12)):
            u_now = u_next
        inside = (t_out >= t0) & (t_out < t1)
        f0 = float(profile.force(t0))
        slope = (float(profile.force((t0 + t1) / 2)) - f0) / ((t1 - t0) / 2)
        sol = scipy.integrate.solve_ivp(f, (t0, t1), x, method="DOP853", rtol=1e-12,
                                        atol=1e-16, t_eval=np.append(t_out[inside], t1),
                                        args=(u_now, t0, f0, slope))
        out[inside], x = sol.y[0, :-1], sol.y[:, -1]
    out[t_out >= t_end] = x[0]
    return out


# ---------------------------------------------------------------- closed forms


@pytest.mark.parametrize("fraction", [0.0, 0.3, 1.0])
def test_delayed_hold_of_a_double_integrator_is_its_closed_form(fraction):
    T = 0.05
    tau, rest = fraction * T, (1 - fraction) * T
    h = delayed_hold([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], T, tau)
    assert_allclose(h.phi, [[1.0, T], [0.0, 1.0]], rtol=0, atol=1e-15)
    assert_allclose(h.gamma_now, [[rest**2 / 2], [rest]], rtol=1e-12, atol=1e-18)
    # u[k-1] acts over tau, then the state drifts with velocity tau over the rest
    assert_allclose(h.gamma_prev, [[tau**2 / 2 + rest * tau], [tau]], rtol=1e-12, atol=1e-18)


def test_tustin_maps_frequencies_by_the_bilinear_warp_and_prewarp_fixes_one():
    block = series(rate_position_integral(table_gains(300.0, 2.0)), lead_lag(1.0, 8.0))
    A, B, C, D = block
    T = 1 / 40.0

    def continuous(w):
        return complex((C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D)[0, 0])

    def discrete(blk, w):
        Ad, Bd, Cd, Dd = blk
        z = np.exp(1j * w * T)
        return complex((Cd @ np.linalg.solve(z * np.eye(Ad.shape[0]) - Ad, Bd) + Dd)[0, 0])

    plain = tustin(block, T)
    for w in (0.3, 6.0, 60.0):
        assert discrete(plain, w) == pytest.approx(continuous(2 / T * np.tan(w * T / 2)),
                                                   rel=1e-10)
    warped = tustin(block, T, prewarp_hz=5.0)
    w5 = 2 * np.pi * 5.0
    assert discrete(warped, w5) == pytest.approx(continuous(w5), rel=1e-10)
    assert abs(discrete(plain, w5) / continuous(w5) - 1) > 1e-3


# ---------------------------------------------------------------- convergence as T -> 0


def _pade_loop(loop: PointingLoop, delay_s: float) -> PointingLoop:
    """``loop`` with a first-order Pade delay ``(1 - s d/2)/(1 + s d/2)`` after the law."""
    pade = (np.array([[-2 / delay_s]]), np.array([[1.0]]), np.array([[4 / delay_s]]),
            np.array([[-1.0]]))
    return PointingLoop(tuple(dataclasses.replace(c, filters=(pade,)) for c in loop.channels))


def _matched(continuous: np.ndarray, z: np.ndarray, T: float):
    """Discrete partners of the continuous eigenvalues (1/s), mapped back by log(z)/T, in
    their order (assignment on |exp(lambda T) - z|), and the indices of the other z."""
    _, cols = scipy.optimize.linear_sum_assignment(
        np.abs(np.exp(continuous * T)[:, None] - z[None, :]))
    return np.log(z[cols].astype(complex)) / T, np.setdiff1d(np.arange(z.size), cols)


@pytest.mark.parametrize("fraction", [0.0, 0.5])
def test_eigenvalues_converge_at_first_order_and_to_the_delayed_loop_at_second(iog, fraction):
    """log(z)/T -> eig(A_cl) as O(T); against the loop with a delay T + tau as O(T^2)."""
    plant, loop, sampler, _ = iog
    lam = np.linalg.eigvals(closed_loop_matrices(plant, loop)[0])
    slow = (np.abs(lam) < 2 * np.pi * 10) & (np.abs(lam) > 1e-6)  # rigid/suspension/loop modes
    n_free = free_eigenvalue_count(plant, loop)
    errors, delayed_errors = [], []
    for rate in (1000.0, 2000.0, 4000.0):
        T = 1 / rate
        s = sampler.at(rate, fraction * T)
        z = s.eigenvalues()
        back, extra = _matched(lam, z, T)
        errors.append(np.max(np.abs(back - lam)[slow]))
        pade = np.linalg.eigvals(closed_loop_matrices(plant, _pade_loop(loop, T + fraction * T))
                                 [0])
        _, c = scipy.optimize.linear_sum_assignment(np.abs(lam[:, None] - pade[None, :]))
        delayed_errors.append(np.max(np.abs(back - pade[c])[slow]))
        # the leftover eigenvalues: one more at z = 1 per channel, the rest are fast delay modes
        unit = np.abs(z[extra] - 1) < s.unit_tolerance()
        assert unit.sum() == s.n_unit - n_free == len(loop.channels)
        assert np.max(np.abs(z[extra][~unit])) < 1e-2
    assert_allclose(np.array(errors[:-1]) / errors[1:], 2.0, rtol=0.06)
    assert_allclose(np.array(delayed_errors[:-1]) / delayed_errors[1:], 4.0, rtol=0.15)


def test_crew_peak_converges_to_the_continuous_peak(iog):
    plant, loop, sampler, profile = iog
    closed = close_loop(plant, loop)
    errors, delayed_errors = [], []
    for rate in (1000.0, 2000.0, 4000.0):
        s = sampler.at(rate, 0.5 / rate)
        r = simulate_sampled(s, crew_disturbance(s, profile, 5.0, CREW_INPUTS))
        peak = np.max(np.linalg.norm(r.y, axis=1)) * ARCSEC_PER_RAD
        errors.append(abs(peak - peak_los_arcsec(closed, profile, r.t[-1], s.output_step_s)))
        delayed = close_loop(plant, _pade_loop(loop, 1.5 / rate))
        delayed_errors.append(abs(peak - peak_los_arcsec(delayed, profile, r.t[-1],
                                                         s.output_step_s)))
    assert errors[-1] < 2e-5  # arcsec, on a 1 arcsec peak
    assert_allclose(np.array(errors[:-1]) / errors[1:], 2.0, rtol=0.06)
    assert_allclose(np.array(delayed_errors[:-1]) / delayed_errors[1:], 4.0, rtol=0.1)


@pytest.mark.parametrize("fraction", [0.0, 1.0])
def test_margins_converge_and_the_phase_loss_is_crossover_times_the_delay(iog, fraction):
    """PM_c - PM_d = w_c (T + tau) + O(T^2); the gain margin converges as O(T)."""
    plant, loop, sampler, _ = iog
    cont = loop_margins(loop_transfer(plant, loop, "actuator", 0),
                        n_rigid=free_eigenvalue_count(plant, loop), n_grid=300)
    wc = cont.gain_crossings[0].freq_rad_s
    loss_error, gm_error = [], []
    for rate in (1000.0, 2000.0):
        T = 1 / rate
        m = sampler.at(rate, fraction * T).margins(0, n_grid=300)
        assert m.stable
        loss = cont.phase_margin_deg - m.phase_margin_deg
        loss_error.append(abs(loss - math.degrees(wc * (T + fraction * T))))
        gm_error.append(cont.gain_margin_db - m.gain_margin_db)
        assert m.gain_crossings[0].freq_rad_s == pytest.approx(wc, rel=1e-3)
    assert loss_error[0] / loss_error[1] == pytest.approx(4.0, rel=0.3)
    assert gm_error[0] / gm_error[1] == pytest.approx(2.0, rel=0.1)


# ---------------------------------------------------------------- brute force and stability


def test_sampled_loop_with_delay_matches_a_brute_force_ode_simulation():
    plant, loop = _axis()
    rate, delay = 40.0, 0.3 / 40.0
    s = LoopSampler(plant, loop, observed=("los_theta_x",)).at(rate, delay)
    profile = CrewMotionProfile("A", 0.5, 30.0, (0.0, 1.0, 0.0), start_s=0.2)
    r = simulate_sampled(s, crew_disturbance(s, profile, 2.5, CREW_INPUTS))
    brute = _brute_force(rate, delay, profile, r.t)
    scale = np.max(np.abs(brute))
    assert scale > 1e-6
    assert_allclose(r.y[:, 0], brute, rtol=0, atol=1e-8 * scale)


def test_unstable_rate_is_reported_unstable_by_eigenvalues_and_margins(iog):
    _, _, sampler, _ = iog
    s = sampler.at(3.0, 0.0)  # below twice the 2 Hz loop bandwidth
    st = s.stability()
    assert not st.stable and st.spectral_radius > 1
    assert not s.margins(0, n_grid=300).stable


def test_stability_boundary_by_bisection_is_confirmed_either_side(iog):
    _, _, sampler, _ = iog

    def make(rate):
        return sampler.at(rate, 1.0 / rate)

    boundary = lowest_stable_rate_hz(make, 20.0, 50.0, rtol=1e-4)
    above, below = make(boundary).stability(), make(boundary * (1 - 2e-4)).stability()
    assert above.stable and not below.stable
    assert below.spectral_radius == pytest.approx(1.0, abs=1e-3)


def test_stability_boundary_agrees_with_brute_force_growth():
    """Below the bisected boundary the ODE-simulated loop grows, above it decays."""
    plant, loop = _axis()
    sampler = LoopSampler(plant, loop, observed=("los_theta_x",))

    def make(rate):
        return sampler.at(rate, 0.0)

    boundary = lowest_stable_rate_hz(make, 2.0, 20.0)
    profile = CrewMotionProfile("A", 0.1, 30.0, (0.0, 1.0, 0.0), start_s=0.0)
    for factor in (0.85, 1.2):
        rate = boundary * factor
        t = np.arange(0.0, 6.0, 1 / rate)
        y = np.abs(_brute_force(rate, 0.0, profile, t))
        growth = np.max(y[t > 4.5]) / np.max(y[(t > 0.5) & (t < 2.0)])
        assert (growth > 1) == (factor < 1)
        # about the spectral radius to the power of the samples between the windows (4 s)
        radius = make(rate).stability().spectral_radius
        assert math.log(growth) / (4.0 * rate * math.log(radius)) == pytest.approx(1.0, abs=0.3)


# ---------------------------------------------------------------- quantisation


def test_white_noise_model_matches_a_busy_nonlinear_quantised_run(iog):
    """Random hinge torques keep every quantised signal busy (tens of steps per sample);
    the quantisation-induced RMS and RPE then follow the white model. Tolerance 12 %:
    about three standard errors of an RMS from some 300 correlation times."""
    _, _, sampler, _ = iog
    s = sampler.at(100.0, 0.01)
    side, h = s.plant_side, s.output_step_s
    t = np.arange(12000) * h
    rng = np.random.default_rng(20260101)
    u = np.zeros((t.size, side.ninputs))
    names = list(side.input_labels)
    for name in ("hinge_Tx", "hinge_Ty", "hinge_Tz"):
        u[:, names.index(name)] = 200.0 * rng.standard_normal(t.size)
    disturbance = SampledDisturbance.from_response(s, simulate_foh(side, t, u))
    linear = simulate_sampled(s, disturbance)
    gyro, torque, window = 1e-6, 0.05, 1.0
    assert np.min(np.std(np.diff(disturbance.gyro_angle, axis=0), axis=0)) > 20 * gyro
    quantised = simulate_sampled(s, disturbance, gyro, torque)
    diff = (quantised.y - linear.y)[t >= 2.0]
    model = quantisation_noise(s, gyro, torque, window)
    assert np.sqrt(np.mean(np.sum(diff**2, axis=1))) == pytest.approx(model.norm_rms_rad,
                                                                     rel=0.12)
    assert_allclose(np.sqrt(np.mean(diff**2, axis=0)), model.rms_rad, rtol=0.12)
    w = round(window / h)
    blocks = diff[:diff.shape[0] // w * w].reshape(-1, w, 2)
    rpe = np.sqrt(np.mean(np.sum((blocks - blocks.mean(axis=1, keepdims=True)) ** 2, axis=2)))
    assert rpe == pytest.approx(model.norm_rpe_rad, rel=0.12)
    assert model.norm_rpe_rad < model.norm_rms_rad


def test_noise_model_refuses_noise_that_reaches_a_free_mode_seen_by_the_outputs():
    """Kicking the plant angle directly (the gyro cannot see a jump in angle) drives the
    free line-of-sight offset, a random walk: the model must refuse, not return a number."""
    plant, loop = _axis()
    s = LoopSampler(plant, loop, observed=("los_theta_x",)).at(40.0, 0.0)
    assert quantisation_noise(s, 1e-6, 0.01).norm_rms_rad > 0
    kicked = s.B.copy()
    kicked[0, 0] += 1.0  # gyro-error input also moves the plant angle (state 0)
    with pytest.raises(ValueError, match="free mode"):
        quantisation_noise(dataclasses.replace(s, B=kicked), 1e-6, 0.0)


def test_quantisers_are_mid_tread_and_deterministic(iog):
    """A step far above every signal leaves the loop open: the error is the open-loop one."""
    _, _, sampler, profile = iog
    s = sampler.at(100.0, 0.01)
    d = crew_disturbance(s, profile, 3.0, CREW_INPUTS)
    blind = simulate_sampled(s, d, gyro_step_rad=1.0)
    assert np.all(blind.command == 0.0)
    assert_allclose(blind.y, d.outputs, rtol=0, atol=1e-18)
    again = simulate_sampled(s, d, gyro_step_rad=2e-7, torque_step_nm=1e-3)
    assert np.array_equal(again.y, simulate_sampled(s, d, 2e-7, 1e-3).y)


# ---------------------------------------------------------------- the study


#: A smaller study run for the tests: two options (FP: unstable at the nominal rate), a
#: coarse rate grid and an 8 s record.
SMALL = Config(options=("iog", "fp"), rates_hz=(8.0, 30.0, 100.0, 250.0, 500.0), t_end_s=8.0,
               window_s=5.0)


@pytest.fixture(scope="module")
def result():
    return run(SMALL)


def test_study_tables_state_units_and_cover_the_options(result):
    assert {"summary_iog", "summary_fp", "sweep", "margins", "quantisation_check"} \
        <= set(result.tables)
    for caption, frame in result.tables.values():
        assert any(u in caption for u in ("arcsec", "Hz", "deg", "N*m"))
        assert len(frame) > 0
    sweep = result.tables["sweep"][1]
    assert set(sweep.option) == {"iog", "fp"}
    assert {"extra_error", "phase_margin"} <= set(result.figures)


def test_study_rates_are_confirmed_independently(result):
    """Stability limit by eigenvalues either side; the design rate keeps the phase loss of
    the critical axis near the first-order value w_c (T + tau)."""
    config = SMALL
    for option in ("iog", "fp"):
        table = result.tables[f"summary_{option}"][1].set_index("quantity")
        limit = table.loc["sample rate: stability limit", "allowable"]
        fs = table.loc["sample rate: stability limit", "nominal"]
        design = nominal_design(option)
        make = design.sampler.at
        assert make(limit, config.delay_fraction / limit).stability().stable
        low = limit * (1 - 2e-3)
        assert not make(low, config.delay_fraction / low).stability().stable
        margins = result.tables["margins"][1]
        rows = margins[margins.option == option].set_index("design")
        loss = rows.loc["continuous", "phase_margin_deg"] - rows.loc["sampled",
                                                                      "phase_margin_deg"]
        wc = 2 * np.pi * rows.loc["continuous", "fastest_crossover_hz"]
        assert loss == pytest.approx(math.degrees(wc * (1 + config.delay_fraction) / fs),
                                     rel=0.15)
        assert loss <= config.max_phase_loss_deg * 1.1


def test_fp_nominal_rate_is_unstable_and_the_study_says_so(result):
    sweep = result.tables["sweep"][1]
    fp = sweep[sweep.option == "fp"].set_index("rate_hz")
    assert not fp.loc[100.0, "stable"] and fp.loc[500.0, "stable"]
    assert any("FP" in n and "UNSTABLE" in n for n in result.notes)


def test_allowable_steps_hold_in_the_nonlinear_run_and_contribution_matches_table(result):
    config = SMALL
    design = nominal_design("iog")
    table = result.tables["summary_iog"][1].set_index("quantity")
    fs = table.loc["sample rate: stability limit", "nominal"]
    step = table.loc["gyro pulse weight (nonlinear crew run)", "allowable"] / ARCSEC_PER_RAD
    assert quantised_extra_arcsec(design, fs, step, 0.0, config) <= config.requirement_arcsec
    assert quantised_extra_arcsec(design, fs, step * 2 ** 0.125, 0.0, config) \
        > config.requirement_arcsec  # the next step of the search grid fails
    c = sampling_contribution("iog", fs, config.gyro_step_arcsec / ARCSEC_PER_RAD,
                              table.loc["torque step (nonlinear crew run)", "nominal"],
                              config.window_s, config)
    assert c.crew_extra_ape_arcsec == pytest.approx(
        table.loc["sample rate: extra crew error = requirement",
                  "contribution_at_nominal_arcsec"], rel=1e-12)
    assert c.noise_ape_arcsec ** 2 == pytest.approx(
        table.loc["gyro pulse weight (white model, 3-sigma)", "contribution_at_nominal_arcsec"]
        ** 2 + table.loc["torque step (white model, 3-sigma)",
                         "contribution_at_nominal_arcsec"] ** 2, rel=1e-9)
    assert c.noise_rpe_arcsec <= c.noise_ape_arcsec


def test_disk_margin_of_the_sampled_pallet_loop_equals_a_brute_force_lu_search():
    """The FP loop sampled at 450 Hz (critical axis) has two identical filter poles coupled
    at rounding level: a Jordan pair the block-diagonal form must keep together, or the
    unrefined scan errs by 1e-6 and the disk peak is picked at the wrong resonance. The
    margin's peaks against a dense LU evaluation of the w-plane loop, refined locally."""
    from arcsec.design.sampled import _w_plane

    design, config = nominal_design("fp"), Config()
    channel = design.critical_channel
    sampled = design.sampler.at(450.0, config.delay_fraction / 450.0)
    A, B, C, D = _w_plane(*sampled.loop_transfer(channel), sampled.period_s)
    n = A.shape[0]

    def disk(nu):  # |S - 1/2| (balanced disk, skew 0) at w-plane frequencies nu (rad/s)
        L = np.array([(C @ np.linalg.solve(1j * x * np.eye(n) - A, B))[0, 0] for x in nu])
        return np.abs(1 / (1 + L + D[0, 0]) - 0.5)

    grid = np.geomspace(1.0, 1e4, 12000)
    best = grid[np.argmax(disk(grid))]
    near = np.linspace(best * 0.999, best * 1.001, 801)
    peak = disk(near).max()
    m = loop_margins((A, B, C, D), n_rigid=sampled.n_unit, allow_unstable=True)
    assert abs(m.disk.alpha - 1 / peak) <= 1e-7 / peak
