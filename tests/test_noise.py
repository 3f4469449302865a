"""Noise covariance, RPE metric filter and allowable levels: closed forms, quadrature, MC.

Independent references: variances of first/second-order systems and of a
random walk in closed form, direct quadrature of |H(jw)|^2, the exact-window
RPE of a Wiener and an Ornstein-Uhlenbeck process (derived below), the loop
algebra in python-control for the noise inputs, and Monte Carlo simulations.
"""

import control
import numpy as np
import pytest
import scipy.integrate
from conftest import study_result

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.loops import free_eigenvalue_count
from arcsec.design.noise import (
    RANDOM_WALK,
    STATIONARY,
    UNBOUNDED,
    allowable_level,
    covariance_after,
    differentiated_input,
    frequency_grid,
    loop_noise_inputs,
    monte_carlo_rpe,
    output_covariance,
    rpe_covariance,
    rpe_filter,
    rpe_filter_response,
    variance_spectrum,
)
from arcsec.design.origin_split import split_origin
from arcsec.plants.ips.loops import calibrated, gimbal_loop
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.ips.noise_model import (
    LOS,
    OPTIONS,
    RAD_PER_DEG_PER_SQRT_H,
    Config,
    noise_contribution,
)
from arcsec.studies.ips.sensor_noise import NAME


def response(A, B, C, f_hz):
    """``C (jw - A)^-1 B`` by a direct solve (independent of the modal code)."""
    return C @ np.linalg.solve(2j * np.pi * f_hz * np.eye(A.shape[0]) - A, B)


def ou_rpe_variance(a: float, T: float) -> float:
    """Exact trailing-window RPE variance of x' = -a x + w (unit white w).

    k(tau) = s2 exp(-a|tau|), s2 = 1/(2a); Var[x(t) - (1/T) int_{t-T}^t x] =
    k(0) - (2/T) int_0^T k + (1/T^2) int int k(u - v)
    = s2 [1 - 2(1 - e^{-aT})/(aT) + 2/(aT) - 2(1 - e^{-aT})/(aT)^2].
    """
    x = a * T
    return (1 - 2 * (1 - np.exp(-x)) / x + 2 / x - 2 * (1 - np.exp(-x)) / x**2) / (2 * a)


# --- covariance against closed forms and quadrature -----------------------------------------

def test_first_and_second_order_variances_match_closed_forms():
    a, b = 3.0, 0.7
    cov = output_covariance(np.array([[-a]]), np.array([[b]]), np.array([[1.0]]))
    assert cov.growth == STATIONARY
    assert cov.stationary[0, 0] == pytest.approx(b * b / (2 * a), rel=1e-12)
    w, z = 2 * np.pi * 1.3, 0.05                      # x'' + 2 z w x' + w^2 x = noise
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    cov = output_covariance(A, np.array([[0.0], [1.0]]), np.eye(2))
    assert cov.stationary[0, 0] == pytest.approx(1 / (4 * z * w**3), rel=1e-10)
    assert cov.stationary[1, 1] == pytest.approx(1 / (4 * z * w), rel=1e-10)
    assert cov.stationary[0, 1] == pytest.approx(0.0, abs=1e-12)


def test_lyapunov_matches_quadrature_and_spectrum_on_a_lightly_damped_system():
    rng = np.random.default_rng(3)
    modes = [(0.2, 0.02), (1.5, 0.01), (7.0, 0.05)]
    A = np.zeros((6, 6))
    for i, (f, z) in enumerate(modes):
        w = 2 * np.pi * f
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, 1.0], [-w * w, -2 * z * w]]
    T = rng.standard_normal((6, 6))
    A = T @ A @ np.linalg.inv(T)
    B, C = T @ rng.standard_normal((6, 2)), rng.standard_normal((1, 6)) @ np.linalg.inv(T)
    lyap = output_covariance(A, B, C).stationary[0, 0]

    def density(f):
        return 2 * np.sum(np.abs(response(A, B, C, f)) ** 2)

    breaks = [f for f, _ in modes]
    quad = sum(scipy.integrate.quad(density, lo, hi, points=[p for p in breaks if lo < p < hi]
                                    or None, limit=400, epsabs=0, epsrel=1e-10)[0]
               for lo, hi in [(0, 10.0), (10.0, 1e3), (1e3, np.inf)])
    assert lyap == pytest.approx(quad, rel=1e-7)
    spec = variance_spectrum(A, B, C, frequency_grid(A, lo_hz=1e-6, hi_hz=1e5)).variance
    assert spec == pytest.approx(lyap, rel=1e-4)


def test_random_walk_structure_and_covariance_after_closed_form():
    # y = x1 + x2, x1' = w (random walk), x2' = -a x2 + w, one noise
    a = 2.0
    A, B, C = np.diag([0.0, -a]), np.ones((2, 1)), np.ones((1, 2))
    cov = output_covariance(A, B, C)
    assert cov.growth == RANDOM_WALK
    assert cov.diffusion[0, 0] == pytest.approx(1.0, rel=1e-12)
    assert cov.stationary[0, 0] == pytest.approx(1 / (2 * a), rel=1e-12)
    for t in (0.3, 5.0, 1000.0):
        exact = t + (1 - np.exp(-2 * a * t)) / (2 * a) + 2 * (1 - np.exp(-a * t)) / a
        assert covariance_after(A, B, C, t)[0, 0] == pytest.approx(exact, rel=1e-9)


def test_free_modes_not_excited_or_not_observed_stay_stationary_and_jordan_is_unbounded():
    A = np.array([[0.0, 0.0], [0.0, -1.0]])
    assert output_covariance(A, np.array([[0.0], [1.0]]), np.ones((1, 2))).growth == STATIONARY
    assert output_covariance(A, np.ones((2, 1)), np.array([[0.0, 1.0]])).growth == STATIONARY
    double = np.array([[0.0, 1.0], [0.0, 0.0]])
    cov = output_covariance(double, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]))
    assert cov.growth == UNBOUNDED and np.isnan(cov.diffusion).all()


# --- RPE metric filter -----------------------------------------------------------------------

def test_pade_filters_realise_their_rational_form_and_order_2_is_the_handbook_form():
    T = 10.0
    f = np.geomspace(1e-4, 10.0, 25)
    x = 2j * np.pi * f * T
    handbook = (x * x + 6 * x) / (x * x + 6 * x + 12)
    assert np.allclose(rpe_filter_response(T, f, order=2), handbook, rtol=1e-13)
    for order in (1, 2, 5, 8, 16):
        Af, Bf, Cf, Df = rpe_filter(T, order)
        ss = np.array([(response(Af, Bf, Cf, fi) + Df)[0, 0] for fi in f])
        assert np.allclose(ss, rpe_filter_response(T, f, order=order), rtol=1e-9, atol=1e-12)
    # low frequency: every form tends to sT/2 (the zero that cancels one integrator)
    small = np.array([1e-6, 1e-5])
    for order in (None, 2, 16):
        assert np.allclose(rpe_filter_response(T, small, order), 1j * np.pi * small * T,
                           rtol=1e-3)


@pytest.mark.parametrize("order", [2, 5, 8, 16])
def test_wiener_rpe_is_qT_over_3_for_every_pade_order_and_the_exact_window(order):
    # W(t) - (1/T) int_0^T W(t - u) du = (1/T) int_0^T B(u) du, B a Wiener process in u:
    # Var = (q/T^2) int int min(u, v) du dv = q T/3.
    q, T = 2.5, 7.0
    A, B, C = np.zeros((1, 1)), np.sqrt(q) * np.ones((1, 1)), np.ones((1, 1))
    rpe = rpe_covariance(A, B, C, T, order)
    assert rpe.growth == STATIONARY
    assert rpe.stationary[0, 0] == pytest.approx(q * T / 3, rel=1e-9)
    exact = variance_spectrum(A, B, C, frequency_grid(A), T).variance
    assert exact == pytest.approx(q * T / 3, rel=1e-4)


@pytest.mark.parametrize("aT", [0.1, 1.0, 10.0])
def test_ou_rpe_exact_window_and_pade_errors(aT):
    T = 10.0
    a = aT / T
    A, B, C = np.array([[-a]]), np.ones((1, 1)), np.ones((1, 1))
    exact = ou_rpe_variance(a, T)
    grid = frequency_grid(A)
    assert variance_spectrum(A, B, C, grid, T).variance == pytest.approx(exact, rel=3e-4)
    assert rpe_covariance(A, B, C, T, 16).stationary[0, 0] == pytest.approx(exact, rel=1e-9)
    # the handbook's order-2 form: Lyapunov = its own spectral integral; it overestimates
    # the exact window, within the 8 % the module documents
    pade2 = rpe_covariance(A, B, C, T, 2).stationary[0, 0]
    assert pade2 == pytest.approx(variance_spectrum(A, B, C, grid, T, order=2).variance,
                                  rel=3e-4)
    assert 0 < pade2 / exact - 1 < 0.08


def test_monte_carlo_rpe_of_an_ou_process_and_determinism():
    a, T = 0.3, 5.0
    A, B, C = np.array([[-a]]), np.ones((1, 1)), np.ones((1, 1))
    mc = monte_carlo_rpe(A, B, C, T, dt_s=0.05, record_s=200.0, records=40, seed=11)
    assert abs(mc.variance[0] - ou_rpe_variance(a, T)) < 3.5 * mc.standard_error[0]
    again = monte_carlo_rpe(A, B, C, T, dt_s=0.05, record_s=200.0, records=40, seed=11)
    assert again == mc


# --- noise inputs of a real loop -------------------------------------------------------------

@pytest.fixture(scope="module")
def iog():
    p, plant = plant_params("iog"), build_plant("iog").to_statespace()
    loop = gimbal_loop(p, 2.0, calibrated())
    return plant, loop, loop_noise_inputs(plant, loop)


def test_noise_inputs_match_python_control_loop_algebra(iog):
    plant, loop, ni = iog
    names_in, names_out = list(plant.input_labels), list(plant.output_labels)
    iu = [names_in.index(n) for n in loop.actuator_inputs]
    iy = [names_out.index(n) for n in loop.sensor_outputs]
    iz = [names_out.index(n) for n in LOS]
    chains = [control.ss(*c.chain()) for c in loop.channels]
    C = ni.outputs(LOS)
    for w in (0.3, 2.0, 15.0):
        P = plant(1j * w)
        K = np.diag([complex(k(1j * w)) for k in chains])
        S = np.linalg.inv(np.eye(3) + K @ P[np.ix_(iy, iu)])    # u = -K (y + n) + d
        Pzu = P[np.ix_(iz, iu)]
        f = w / (2 * np.pi)
        assert np.allclose(response(ni.A, ni.rate_noise, C, f), -Pzu @ S @ K, rtol=1e-7)
        assert np.allclose(response(ni.A, ni.torque_noise, C, f), Pzu @ S, rtol=1e-7)


def test_split_reconstructs_the_closed_loop_and_counts_its_free_modes(iog):
    plant, loop, ni = iog
    s = split_origin(ni.A)
    assert s.nf == free_eigenvalue_count(plant, loop)
    rebuilt = s.T @ np.block([[s.F, np.zeros((s.nf, s.R.shape[0]))],
                              [np.zeros((s.R.shape[0], s.nf)), s.R]]) @ s.Tinv
    assert np.allclose(rebuilt, ni.A, rtol=0, atol=1e-9 * np.linalg.norm(ni.A))


def test_differentiated_input_is_jw_times_the_rate_response(iog):
    _, _, ni = iog
    C = ni.outputs(LOS)
    A, B, Cd = differentiated_input(ni.A, ni.rate_noise, C)
    for f in (0.05, 1.0, 20.0):
        assert np.allclose(response(A, B, Cd, f),
                           2j * np.pi * f * response(ni.A, ni.rate_noise, C, f), rtol=1e-7)
    with pytest.raises(ValueError, match="C B"):
        differentiated_input(np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)))


# --- allowable levels ------------------------------------------------------------------------

def test_allowable_level_plugged_back_meets_the_requirement_exactly():
    s1, req, k, crew, other = 0.37, 1.0, 3.0, 0.4, 0.01
    a = allowable_level(s1, req, k, crew, other)
    assert crew + k * np.sqrt((a * s1) ** 2 + other) == pytest.approx(req, rel=1e-14)
    assert k * allowable_level(s1, req, k) * s1 == pytest.approx(req, rel=1e-14)
    assert np.isnan(allowable_level(s1, req, k, deterministic=1.2))
    assert np.isnan(allowable_level(s1, req, k, crew, other_variance=0.05))
    assert allowable_level(0.0, req, k) == np.inf


# --- the study -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def result(outcomes):
    return study_result(outcomes, NAME)


def test_lyapunov_rpe_matches_monte_carlo_on_the_iog(result):
    mc = result.tables["monte_carlo"][1]
    assert len(mc) == 6
    se = mc.mc_standard_error_arcsec2
    assert np.all(se < 0.05 * mc.mc_variance_arcsec2)      # a test with teeth
    assert np.all(np.abs(mc.mc_variance_arcsec2 - mc.lyapunov_variance_arcsec2) < 3.5 * se)
    assert np.all(np.abs(mc.mc_variance_arcsec2 - mc.exact_window_variance_arcsec2) < 3.5 * se)


def test_gyro_random_walk_follows_the_closed_form_in_every_option(result):
    cfg = Config()
    n = cfg.gyro_arw_deg_per_sqrt_h * RAD_PER_DEG_PER_SQRT_H * ARCSEC_PER_RAD   # arcsec/sqrt(s)
    for o in OPTIONS:
        arw = result.tables[f"{o}_allowable"][1].iloc[0]
        assert arw.ape_growth == RANDOM_WALK
        # the loop integrates the gyro noise: the LOS random walk is the gyro's, per axis
        assert arw.random_walk_arcsec_per_sqrt_s == pytest.approx(np.sqrt(2) * n, rel=1e-6)
        # RPE of a pure random walk: N sqrt(T/3) per axis; the loop adds a few per cent
        for axis in ("x", "y"):
            assert arw[f"rpe_{axis}_1sigma_arcsec"] == pytest.approx(
                n * np.sqrt(cfg.window_s / 3), rel=0.03)
        # APE after the observation: the random walk dominates
        assert arw.ape_1sigma_arcsec == pytest.approx(
            arw.random_walk_arcsec_per_sqrt_s * np.sqrt(cfg.observation_s), rel=0.01)


def test_study_allowable_levels_reach_the_requirement(result):
    cfg = Config()
    for o in OPTIONS:
        table = result.tables[f"{o}_allowable"][1]
        crew = result.tables["summary"][1].set_index("option").crew_peak_arcsec[o]
        rows, total = table.iloc[:-1], table.iloc[-1].rpe_1sigma_arcsec
        for _, r in rows.iterrows():
            s1 = r.rpe_1sigma_arcsec / r.nominal_level
            others = total**2 - r.rpe_1sigma_arcsec**2
            assert cfg.k_sigma * r.allowable_alone * s1 == pytest.approx(1.0, rel=1e-12)
            if np.isfinite(r.allowable_in_budget):
                assert crew + cfg.k_sigma * np.hypot(r.allowable_in_budget * s1,
                                                     np.sqrt(others)) == pytest.approx(1.0,
                                                                                       rel=1e-12)
            else:
                assert crew + cfg.k_sigma * np.sqrt(others) > 1.0 or crew > 1.0


def test_noise_contribution_matches_the_study_and_the_exact_window(result):
    c = noise_contribution("fp")
    table = result.tables["fp_allowable"][1]
    assert c.rpe_arcsec == pytest.approx(table.iloc[-1].rpe_1sigma_arcsec, rel=1e-12)
    for s in c.sources:   # Lyapunov with the Pade filter vs the exact window's spectrum
        assert s.rpe_arcsec == pytest.approx(s.rpe_exact_window_arcsec, rel=2e-3)
        assert 0 < s.band_hz[0] < s.band_hz[1]
    assert "window" in result.figures
    assert all("arcsec" in cap for cap, _ in result.tables.values())
