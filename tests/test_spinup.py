"""Spinning-body plant, the seed 002 closed forms and the spin-up error study.

The closed forms are checked three ways: Fresnel forms against direct quadrature of
the defining integrals, limits against their special cases, and the small-angle
theory against the nonlinear rigid-body reference (tolerances stated per case; they
grow with the angles involved, as the neglected terms are of order angle^3).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
from conftest import study_result
from matplotlib.figure import Figure

from arcsec.design.timeresponse import simulate_foh
from arcsec.plants.spinning.body import (
    BurningMotorBody,
    SpinUpTorque,
    SymmetricBody,
    ThrustLoad,
    inertial_attitude,
    linear_plant,
    simulate,
    wobbling_start,
)
from arcsec.plants.spinning.spinup import (
    DampedElement,
    ThrustPhase,
    YoYo,
    asymptotic_dispersion,
    combine_errors,
    energy_ratio,
    fresnel_e,
    fresnel_peak,
    instantaneous_spinup_error,
    sphere_spinup_error,
    spinup_bounds,
    spinup_coefficients,
    spinup_errors,
    tumble_rate_radps,
    tumble_time_s,
    wobble_energy_slope,
    zero_spin_burn,
)
from arcsec.studies.framework.base import CONSISTENCY, DERIVED, DEVIATES, FITTED, REPRODUCED
from arcsec.studies.spinup import spinup_errors as study


def _quad(f, a, b):
    return scipy.integrate.quad(f, a, b, complex_func=True, limit=400, epsabs=1e-13,
                                epsrel=1e-12)[0]


def _direct_k(lam, s0, t1):
    """K1...K4 by quadrature of the defining integrals (19), (20), (24), (25)."""
    nz = s0 / t1

    def inner(tau):
        return _quad(lambda x: np.exp(-0.5j * lam * nz * x * x), 0.0, tau)

    k1 = nz / s0 * np.exp(0.5j * lam * nz * t1**2) * inner(t1)
    k2 = np.exp(0.5j * lam * nz * t1**2) / ((1 + lam) * s0)
    k3 = nz * (1 + lam) * _quad(lambda tau: np.exp(0.5j * (1 + lam) * nz * tau**2) * inner(tau),
                                0.0, t1)
    k4 = _quad(lambda tau: np.exp(0.5j * (1 + lam) * nz * tau**2), 0.0, t1)
    return np.array([k1, k2, k3, k4])


def _k_array(c):
    return np.array([c.k1, c.k2_s, c.k3, c.k4_s])


# ----------------------------------------------------------------------------------------
# Fresnel forms


def test_fresnel_peak_is_the_095_constant():
    """max |C + iS| = 0.9491 at v = 1.209, the global maximum over v >= 0."""
    peak = fresnel_peak()
    assert peak.modulus == pytest.approx(0.9491, abs=5e-5)
    assert peak.argument == pytest.approx(1.209, abs=1e-3)
    grid = np.linspace(0.0, 30.0, 300001)
    assert np.abs(fresnel_e(grid)).max() == pytest.approx(peak.modulus, abs=1e-9)


def test_fresnel_e_is_the_integral():
    v = 1.7
    assert fresnel_e(v) == pytest.approx(_quad(lambda u: np.exp(0.5j * np.pi * u * u), 0, v),
                                         abs=1e-12)


@pytest.mark.parametrize("lam, s0, t1", [(-0.75, 30.0, 1.0), (-0.75, 30.0, 0.25),
                                         (1 / 3, 1.0, 4.0), (1 / 3, 5.0, 10.0),
                                         (-0.5, 2.0, 3.0), (0.9, 10.0, 2.0)])
def test_fresnel_forms_match_direct_quadrature(lam, s0, t1):
    """Eqs (29)-(32) equal the quadrature of (19), (20), (24), (25) to 1e-9."""
    ours = _k_array(spinup_coefficients(lam, s0, t1))
    np.testing.assert_allclose(ours, _direct_k(lam, s0, t1), rtol=0, atol=1e-9)


def test_ranger_coefficients_recomputed():
    """H3: the reference's recomputed Ranger K's (lam = -3/4, s0 = 30, t1 = 1)."""
    c = spinup_coefficients(-0.75, 30.0, 1.0)
    np.testing.assert_allclose(_k_array(c), [-0.1357 + 0.1836j, 0.0336 + 0.1290j,
                                             -0.2375 + 0.6707j, 0.2626 + 0.4375j], atol=1e-4)


def test_bounds_hold_over_spinup_times():
    """H5: |K1|, |K4| below (33), (36); |K2| exact (34)."""
    for lam, s0 in ((-0.75, 30.0), (1 / 3, 1.0), (1 / 3, 10.0)):
        for t1 in np.linspace(0.05, 10.0, 40):
            c, b = spinup_coefficients(lam, s0, t1), spinup_bounds(lam, s0, t1)
            assert abs(c.k1) <= b.k1_max * (1 + 1e-12)
            assert abs(c.k4_s) <= b.k4_max_s * (1 + 1e-12)
            assert abs(c.k2_s) == pytest.approx(b.k2_abs_s, rel=1e-12)
    assert spinup_bounds(-0.75, 30.0, 1.0).k4_max_s == pytest.approx(0.615, abs=1e-3)


# ----------------------------------------------------------------------------------------
# Limits


def test_instantaneous_spinup_limit():
    """t1 -> 0: K1 = 1, K2 = 1/((1+lam) s0), K3 = K4 = 0 and E = beta = eq (37)."""
    lam, s0 = -0.75, 30.0
    limit = np.array([1, 1 / ((1 + lam) * s0), 0, 0])
    np.testing.assert_allclose(_k_array(spinup_coefficients(lam, s0, 0.0)), limit, atol=0)
    np.testing.assert_allclose(_k_array(spinup_coefficients(lam, s0, 1e-6)), limit, atol=1e-4)
    err = spinup_errors(spinup_coefficients(lam, s0, 0.0), 0.006, 0.005)
    assert abs(err.seed_error) == pytest.approx(instantaneous_spinup_error(lam, s0, 0.006, 0.005))
    assert instantaneous_spinup_error(lam, s0, 0.006, 0.005) == pytest.approx(0.00667, abs=5e-6)


def test_sphere_special_case():
    """H7: lam = 0 closed forms; continuity at lam = +-1e-7; E_x, E_y of section III-I."""
    s0, t1, g, w0 = 4.0, 2.5, 0.006, 0.005
    sphere = spinup_coefficients(0.0, s0, t1)
    assert sphere.k1 == 1
    assert sphere.k3 == pytest.approx(1j * (1 - np.exp(0.5j * s0 * t1)), abs=1e-15)
    np.testing.assert_allclose(_k_array(sphere), _direct_k(0.0, s0, t1), atol=1e-9)
    for lam in (1e-7, -1e-7):
        np.testing.assert_allclose(_k_array(spinup_coefficients(lam, s0, t1)), _k_array(sphere),
                                   atol=1e-5)
    err = spinup_errors(sphere, g, w0)
    assert sphere_spinup_error(s0, t1, g, w0) == pytest.approx(err.seed_error, abs=1e-15)


def test_thin_rod_and_disc_limits():
    """K2 = 1/((1+lam) s0) grows without bound as lam -> -1; K4 stays finite."""
    rod = [spinup_coefficients(lam, 30.0, 1.0) for lam in (-0.9, -0.99, -0.999)]
    assert [abs(c.k2_s) for c in rod] == pytest.approx([1 / 3, 10 / 3, 100 / 3])
    assert max(abs(c.k4_s) for c in rod) < 1.1
    disc = spinup_coefficients(1.0, 30.0, 1.0)
    assert abs(disc.k2_s) == pytest.approx(1 / 60)


def test_shape_validation():
    with pytest.raises(ValueError, match="lam"):
        spinup_coefficients(-1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="lam != 0"):
        ThrustPhase(0.0, 5.0, 0.05, 0.004, 0.005)


# ----------------------------------------------------------------------------------------
# Linear plant


def test_linear_plant_signals_and_poles():
    body = SymmetricBody.from_shape(-0.75, 2.0)
    sys_b = linear_plant(body, 30.0)
    assert sys_b.state_labels == ["omega_x", "omega_y", "a_re", "a_im"]
    assert sys_b.input_labels == ["torque_x", "torque_y"]
    poles = sys_b.poles()
    np.testing.assert_allclose(poles.real, 0, atol=1e-12)
    np.testing.assert_allclose(np.sort(poles.imag), [-30, -22.5, 22.5, 30], atol=1e-12)
    sys_i = linear_plant(body, 30.0, frame="inertial")
    np.testing.assert_allclose(np.sort(np.abs(sys_i.poles())), [0, 0, 7.5, 7.5], atol=1e-12)
    with pytest.raises(ValueError, match="frame"):
        linear_plant(body, 30.0, frame="spin")


def test_linear_plant_reproduces_thrust_closed_forms():
    """Body-frame plant under constant N: omega (43) and alpha_I = a exp(i s0 t) (54)."""
    lam, s0, n, th0 = 1 / 3, 5.0, 0.0585, 0.005
    body = SymmetricBody.from_shape(lam, 3.0)
    phase = ThrustPhase(lam, s0, n, 0.004, th0)
    t = np.linspace(0.0, 5.0, 501)
    u = np.column_stack([np.full_like(t, n * body.transverse_inertia_kgm2), np.zeros_like(t)])
    w0 = 1j * (1 + lam) * s0 * th0
    resp = simulate_foh(linear_plant(body, s0), t, u, x0=[w0.real, w0.imag, th0, 0.0])
    omega = resp.y[:, 0] + 1j * resp.y[:, 1]
    alpha = inertial_attitude(resp.y[:, 2] + 1j * resp.y[:, 3], t, s0)
    np.testing.assert_allclose(omega, phase.body_rate(t), atol=1e-12)
    np.testing.assert_allclose(alpha, phase.attitude(t), atol=1e-12)


def test_inertial_frame_plant_matches_body_frame():
    """A body torque N rotates to N exp(i s0 t) inertially; both frames give alpha_I."""
    lam, s0, n = -0.5, 3.0, 0.2
    body = SymmetricBody.from_shape(lam)
    t = np.linspace(0.0, 4.0, 4001)
    resp_b = simulate_foh(linear_plant(body, s0), t, np.column_stack([np.full_like(t, n),
                                                                      np.zeros_like(t)]))
    nu = n * np.exp(1j * s0 * t)
    resp_i = simulate_foh(linear_plant(body, s0, "inertial"), t,
                          np.column_stack([nu.real, nu.imag]))
    alpha_b = inertial_attitude(resp_b.y[:, 2] + 1j * resp_b.y[:, 3], t, s0)
    # the FOH is exact for the body frame; the rotating inertial input is piecewise linear
    np.testing.assert_allclose(resp_i.y[:, 2] + 1j * resp_i.y[:, 3], alpha_b, atol=1e-6)


def test_body_validation():
    with pytest.raises(ValueError, match="triangle"):
        SymmetricBody(1.0, 2.5)
    with pytest.raises(ValueError, match="positive"):
        SymmetricBody(-1.0, 1.0)
    with pytest.raises(ValueError, match="lam"):
        SymmetricBody.from_shape(1.5)
    assert SymmetricBody.from_shape(-0.75, 4.0).lam == pytest.approx(-0.75)


# ----------------------------------------------------------------------------------------
# Closed forms against the nonlinear reference


@pytest.mark.parametrize("lam, s0, tol", [(-0.75, 30.0, 1e-6), (1 / 3, 5.0, 1e-5)])
def test_spinup_errors_against_nonlinear(lam, s0, tol):
    """H4: wobble, z-axis displacement and momentum direction after a 1 s spin-up.

    Tolerance: 1e-6 rad for Ranger (angles ~6e-3 rad), 1e-5 rad for Apollo at 5 rad/s
    (angles ~1.6e-2 rad).
    """
    g, w0, t1 = 0.006, 0.005, 1.0
    body = SymmetricBody.from_shape(lam)
    run = simulate(body, SpinUpTorque.for_final_spin(body, s0, t1, g), [w0, 0, 0], [0.0, t1])
    err = spinup_errors(spinup_coefficients(lam, s0, t1), g, w0)
    assert run.omega_radps[-1, 2] == pytest.approx(s0, rel=1e-9)
    assert run.wobble_rad()[-1] == pytest.approx(abs(err.beta), abs=tol)
    assert run.alpha_I()[-1] == pytest.approx(err.alpha_I, abs=tol)
    assert run.momentum_direction()[-1] == pytest.approx(err.momentum_direction, abs=tol)


def test_spinup_profiles_reach_the_final_spin():
    """A blow-down torque sized by ``for_final_spin`` ends at s0 with no cross rate left
    from a perfectly aligned jet."""
    body = SymmetricBody.from_shape(1 / 3, 2.0)
    for decay in (math.inf, 0.3):
        load = SpinUpTorque.for_final_spin(body, 5.0, 1.2, 0.0, decay)
        run = simulate(body, load, [0.0, 0.0, 0.0], [0.0, 0.6, 1.2, 2.0])
        assert run.omega_radps[-1] == pytest.approx([0.0, 0.0, 5.0], abs=1e-9)
    with pytest.raises(ValueError, match="strictly increasing"):
        simulate(body, load, [0.0, 0.0, 0.0], [0.0, 1.0, 1.0])


def test_ranger_nonlinear_values():
    """H4: the reference's nonlinear Ranger angles 0.001863, 0.006212, 0.005802 rad."""
    body = SymmetricBody.from_shape(-0.75)
    run = simulate(body, SpinUpTorque.for_final_spin(body, 30.0, 1.0, 0.006), [0.005, 0, 0],
                   [0.0, 1.0])
    assert run.wobble_rad()[-1] == pytest.approx(0.001863, abs=5e-7)
    assert abs(run.alpha_I()[-1]) == pytest.approx(0.006212, abs=5e-7)
    assert abs(run.momentum_direction()[-1]) == pytest.approx(0.005802, abs=5e-7)


@pytest.mark.parametrize("lam, s0, n, th0, tb, tol", [
    (1 / 3, 1.0, 0.0424, 0.025, 5.0, 6e-4),
    (1 / 3, 2.0, 0.0424, 0.013, 5.0, 3e-5),
    (1 / 3, 5.0, 0.0424, 0.005, 5.0, 1.5e-7),
    (1 / 3, 10.0, 0.0424, 0.003, 5.0, 5e-8),
    (-0.75, 30.0, 1.96, 0.001, 9.6, 4e-6),
])
def test_dispersion_against_nonlinear(lam, s0, n, th0, tb, tol):
    """H9: eq (67) against the nonlinear burn; largest |difference| over the burn below
    ``tol`` rad (the reference: 4.7e-4, 1.9e-5, 7.9e-8, 2.1e-8 and 2.2e-6 rad)."""
    phase = ThrustPhase(lam, s0, n, 0.004, th0)
    body = SymmetricBody.from_shape(lam)
    omega0, q0 = wobbling_start(body, s0, th0)
    run = simulate(body, ThrustLoad(1.0, 0.004, n / 0.004, tb), omega0,
                   np.linspace(0.0, tb, 1001), q0)
    t = run.t_s[1:]
    assert np.abs(run.dispersion()[1:] - phase.dispersion(t)).max() < tol
    assert run.wobble_rad()[0] == pytest.approx(th0, rel=1e-9)
    assert abs(run.momentum_direction()[0]) < 1e-15


def test_attitude_54_against_nonlinear():
    """H8: alpha_I(t) of eq (54) for Apollo at 5 rad/s within 5e-6 rad (|alpha_I| < 0.01)."""
    phase = ThrustPhase(1 / 3, 5.0, 0.0585, 0.004, 0.005)
    body = SymmetricBody.from_shape(1 / 3)
    omega0, q0 = wobbling_start(body, 5.0, 0.005)
    run = simulate(body, ThrustLoad(1.0, 0.004, 0.0585 / 0.004, 5.0), omega0,
                   np.linspace(0.0, 5.0, 501), q0)
    assert np.abs(run.alpha_I() - phase.attitude(run.t_s)).max() < 5e-6
    a = phase.attitude(np.linspace(0, 5, 20001))
    assert (a.real.min(), a.real.max()) == pytest.approx((-0.0090, 0.0054), abs=1e-4)
    assert np.abs(a.imag).max() == pytest.approx(0.0072, abs=1e-4)


# ----------------------------------------------------------------------------------------
# Thrust-phase identities


def test_dispersion_limits_envelope_and_nulling():
    """H9-H13: alpha(0) = i(eps - theta0), alpha -> i alpha_inf, envelope >= |alpha|,
    nulling conditions, final-wobble maximum."""
    phase = ThrustPhase(1 / 3, 5.0, 0.0424, 0.004, 0.005)
    assert phase.dispersion(0.0) == pytest.approx(1j * (0.004 - 0.005))
    assert phase.dispersion(1e-7) == pytest.approx(1j * (0.004 - 0.005), abs=1e-8)
    assert phase.dispersion(1e7) == pytest.approx(1j * phase.asymptotic_dispersion, abs=1e-9)
    t = np.linspace(0.01, 5.0, 5000)
    assert np.all(phase.envelope(t) >= np.abs(phase.dispersion(t)))
    assert phase.final_wobble_max == pytest.approx(phase.final_wobble(
        np.linspace(0, 2 * np.pi / (phase.lam * 5.0), 20001)).max(), rel=1e-7)
    assert phase.final_wobble_max == pytest.approx(0.0050, abs=5e-5)
    nulled = ThrustPhase(1 / 3, 5.0, phase.nulling_cross_accel_radps2, 0.004, 0.005)
    np.testing.assert_allclose(nulled.final_wobble(t), 0.005, rtol=1e-12)
    both = ThrustPhase(1 / 3, 5.0, nulled.cross_accel_radps2, nulled.nulling_misalignment_rad,
                       0.005)
    np.testing.assert_allclose(both.dispersion(t), 1j * both.asymptotic_dispersion, atol=1e-15)
    assert phase.revolutions(5.0) == pytest.approx(3.98, abs=5e-3)


def test_impulse_form_of_asymptotic_dispersion():
    """Eq (70): alpha_inf = (I_T l eps/Iz)/(s0^2 tb) equals N/((1+lam) s0^2)."""
    ix, iz, thrust, arm, eps, tb, s0 = 2.0, 2.5, 300.0, 0.4, 0.004, 5.0, 3.0
    phase = ThrustPhase(iz / ix - 1, s0, arm * thrust * eps / ix, eps, 0.0)
    assert asymptotic_dispersion(thrust * tb, arm, eps, iz, s0, tb) == pytest.approx(
        phase.asymptotic_dispersion)
    assert phase.impulse_constant(tb) / (s0**2 * tb) == pytest.approx(
        phase.asymptotic_dispersion)


def test_combination_rules():
    assert combine_errors([3e-3, 4e-3j], phases_known=False) == pytest.approx(5e-3)
    assert combine_errors([3e-3, -1e-3], phases_known=True) == pytest.approx(2e-3)


# ----------------------------------------------------------------------------------------
# Appendices D and E, section V


def test_zero_spin_burn_against_quadrature():
    """H18: (D-4) with theta0' = 0, and the completed-square form against (D-3)."""
    n, accel, t = 0.06, 3.0, 4.0
    plain = zero_spin_burn(accel, n, [t])
    v = math.sqrt(n / math.pi) * t
    s, c = fresnel_e(v).imag, fresnel_e(v).real
    assert plain.cross_velocity_mps[0] == pytest.approx(accel * math.sqrt(math.pi / n) * s)
    assert plain.axial_velocity_mps[0] == pytest.approx(accel * math.sqrt(math.pi / n) * c)
    rate = 0.02
    burn = zero_spin_burn(accel, n, [t], rate)
    theta = lambda x: rate * x + n * x * x / 2  # noqa: E731
    vx = accel * scipy.integrate.quad(lambda x: math.sin(theta(x)), 0, t, epsabs=1e-13)[0]
    vz = accel * scipy.integrate.quad(lambda x: math.cos(theta(x)), 0, t, epsabs=1e-13)[0]
    assert burn.cross_velocity_mps[0] == pytest.approx(vx, abs=1e-11)
    assert burn.axial_velocity_mps[0] == pytest.approx(vz, abs=1e-11)
    assert burn.direction_error_rad[0] == pytest.approx(math.atan2(vx, vz))


def test_yoyo_formulas():
    """H19: R(0) = R0 independent of spin; tension from I omega' = -2 T a; T_max form."""
    yoyo = YoYo(4.0, 0.5, 0.4)
    c = (4.0 + 2 * 0.5 * 0.4**2) / (2 * 0.5)
    assert yoyo.cord_length_m(0.0) == pytest.approx(yoyo.full_despin_cord_m)
    assert yoyo.full_despin_cord_m == pytest.approx(math.sqrt(c))
    for ratio in (0.0, 0.25, 0.6):
        assert yoyo.spin_ratio(yoyo.cord_length_m(ratio)) == pytest.approx(ratio, abs=1e-12)
    w0, t = 30.0, np.linspace(0.0, yoyo.despin_time_s(30.0, 0.0), 2001)
    omega = w0 * yoyo.spin_ratio(yoyo.radius_m * w0 * t)
    tension = -yoyo.spin_inertia_kgm2 * np.gradient(omega, t) / (2 * yoyo.radius_m)
    np.testing.assert_allclose(tension[1:-1], yoyo.cord_tension_N(
        w0, yoyo.radius_m * w0 * t[1:-1]), rtol=1e-3)
    peak = (3 * math.sqrt(3) / 8) * 4.0 * w0**2 / math.sqrt(c)
    assert yoyo.max_tension_N(w0, yoyo.full_despin_cord_m) == pytest.approx(peak)
    short = 0.3 * math.sqrt(c / 3)
    assert yoyo.max_tension_N(w0, short) == pytest.approx(float(yoyo.cord_tension_N(w0, short)))


def test_energy_ratio_and_slope():
    """H15: T_r(90 deg) = 1 + lam; d theta/dT_r = 1/(lam sin 2 theta), |.| = 1/|lam| at 45."""
    lam = -0.6
    assert energy_ratio(lam, math.pi / 2) == pytest.approx(1 + lam)
    th, h = 0.7, 1e-6
    slope = 2 * h / (energy_ratio(lam, th + h) - energy_ratio(lam, th - h))
    assert wobble_energy_slope(lam, th) == pytest.approx(slope, rel=1e-8)
    assert abs(wobble_energy_slope(lam, math.pi / 4)) == pytest.approx(1 / abs(lam))


@pytest.mark.parametrize("wn, q, exponent", [(1000.0, 100.0, 4), (10.0, 1e-3, 2),
                                             (0.01, 10.0, 0)])
def test_tumble_rate_scalings(wn, q, exponent):
    """H17: theta' ~ s0^4 (stiff, light damping), s0^2 (heavy damping), s0^0 (soft)."""
    element = DampedElement(0.01, wn, q, 0.5, axial=False)
    rates = [tumble_rate_radps(-0.5, 1.0, s0, 0.5, element) for s0 in (1.0, 1.05)]
    assert math.log(rates[1] / rates[0]) / math.log(1.05) == pytest.approx(exponent, abs=0.01)
    assert rates[0] > 0


def test_tumble_time():
    """Stiff element: doubling the spin shortens the 2 -> 75 deg tumble 16-fold."""
    element = DampedElement(0.01, 1e4, 1e3, 0.5)
    times = [tumble_time_s(-0.5, 1.0, s0, math.radians(2), math.radians(75), element)
             for s0 in (1.0, 2.0)]
    assert times[0] / times[1] == pytest.approx(16.0, rel=1e-4)
    with pytest.raises(ValueError, match="lam < 0"):
        tumble_time_s(0.2, 1.0, 1.0, 0.1, 1.0, element)


def test_burning_motor_body():
    """Eq (B-2): the parallel-axis inertia about the moving combined CM."""
    body = BurningMotorBody(40.0, 10.0, 4.0, 80.0, 8.0, 0.3, 0.2)
    assert body.burn_time_s == pytest.approx(10.0)
    t = 4.0
    m, x = 80.0 - 32.0, (80.0 - 32.0) * 0.3 / (40.0 + 48.0)
    assert body.cm_offset_m(t) == pytest.approx(x)
    assert body.inertia_kgm2(t)[0] == pytest.approx(10.0 + 40.0 * x**2 + m * (0.3 - x) ** 2)
    assert body.inertia_kgm2(20.0) == (10.0, 4.0)
    assert body.nozzle_arm_m(20.0) == pytest.approx(0.5)


# ----------------------------------------------------------------------------------------
# The study


@pytest.fixture(scope="module")
def result(outcomes):
    return study_result(outcomes, study.NAME)


# item -> (status, ours, relative tolerance on ours)
EXPECTED = {
    "Ranger K1 Re (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (DEVIATES, -0.13572, 1e-4),
    "Ranger K1 Im (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (DEVIATES, 0.18365, 1e-4),
    "Ranger K2 Re (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (REPRODUCED, 0.033559, 1e-4),
    "Ranger K2 Im (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (REPRODUCED, 0.12904, 1e-4),
    "Ranger K3 Re (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (REPRODUCED, -0.23750, 1e-4),
    "Ranger K3 Im (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (REPRODUCED, 0.67070, 1e-4),
    "Ranger K4 Re (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (REPRODUCED, 0.26261, 1e-4),
    "Ranger K4 Im (lam = -3/4, s0 = 30 rad/s, t1 = 1 s)": (REPRODUCED, 0.43746, 1e-4),
    "Ranger |K1| from the printed parts": (DERIVED, 0.22835, 1e-4),
    "Ranger beta Re (gamma = 0.006 rad, omega0 = 0.005 rad/s)": (DEVIATES, -0.00064651, 1e-4),
    "Ranger beta Im (gamma = 0.006 rad, omega0 = 0.005 rad/s)": (DEVIATES, 0.0017471, 1e-4),
    "Ranger alpha_I Re (gamma = 0.006 rad, omega0 = 0.005 rad/s)": (REPRODUCED, -0.00011193,
                                                                    1e-4),
    "Ranger alpha_I Im (gamma = 0.006 rad, omega0 = 0.005 rad/s)": (REPRODUCED, 0.0062115, 1e-4),
    "Ranger E Re (gamma = 0.006 rad, omega0 = 0.005 rad/s)": (DEVIATES, 0.0055650, 1e-4),
    "Ranger E Im (gamma = 0.006 rad, omega0 = 0.005 rad/s)": (DEVIATES, 0.0018590, 1e-4),
    "Ranger beta Re from the seed's K's": (CONSISTENCY, -0.001078, 1e-9),
    "Ranger beta Im from the seed's K's": (CONSISTENCY, 0.001209, 1e-9),
    "Ranger alpha_I Re from the seed's K's": (CONSISTENCY, -0.000113, 1e-9),
    "Ranger alpha_I Im from the seed's K's": (CONSISTENCY, 0.006216, 1e-9),
    "Ranger E Re from the seed's K's": (CONSISTENCY, 0.005138, 1e-9),
    "Ranger E Im from the seed's K's": (CONSISTENCY, 0.001322, 1e-9),
    "Ranger |E|": (DEVIATES, 0.0058673, 1e-4),
    "Ranger |E| from the seed's K's": (CONSISTENCY, 0.0053054, 1e-4),
    "Fresnel bound constant max|C + iS|": (CONSISTENCY, 0.94906, 1e-4),
    "Table 1 Ranger theta0 'based on output of Section III'": (DEVIATES, 0.0018629, 1e-4),
    "Fig. B-12 lowest axis tick of alpha_I (s0 = 1 rad/s, fitted)": (FITTED, -0.22150, 1e-3),
    "Fig. B-12 highest axis tick of alpha_I (s0 = 1 rad/s, predicted)": (REPRODUCED, 0.12547,
                                                                         1e-3),
    "Fig. B-13 lowest axis tick of alpha_I (s0 = 2 rad/s, fitted)": (FITTED, -0.074829,
                                                                     1e-3),
    "Fig. B-13 highest axis tick of alpha_I (s0 = 2 rad/s, predicted)": (REPRODUCED, 0.062346,
                                                                         1e-3),
    "Fig. B-14 lowest axis tick of alpha_I (s0 = 5 rad/s, fitted)": (FITTED, -0.0090526,
                                                                     1e-3),
    "Fig. B-14 highest axis tick of alpha_I (s0 = 5 rad/s, predicted)": (REPRODUCED, 0.0072621,
                                                                         1e-3),
    "Fig. B-15 lowest axis tick of alpha_I (s0 = 10 rad/s, predicted)": (REPRODUCED, -0.0035429,
                                                                         1e-3),
    "Fig. B-15 highest axis tick of alpha_I (s0 = 10 rad/s, predicted)": (REPRODUCED, 0.0033542,
                                                                          1e-3),
    "Table 1 Apollo K read as l F/Ix = N/eps": (DEVIATES, 14.638, 1e-3),
    "Fig. 19 Apollo K = I_T l eps/Iz": (DEVIATES, 0.21957, 1e-3),
    "Ranger fraction of mass expended": (CONSISTENCY, 2 / 3, 1e-12),
    "Ranger velocity removed by the retro motor": (DEVIATES, 9720.4, 1e-4),
    "design thrust misalignment 0.004 rad in deg": (CONSISTENCY, 0.229183, 1e-5),
}


def test_every_seed_comparison_has_its_status_and_value(result):
    assert {c.item for c in result.comparisons} == set(EXPECTED)
    for c in result.comparisons:
        status, ours, rel = EXPECTED[c.item]
        assert c.status == status, c.item
        assert c.ours == pytest.approx(ours, rel=rel), c.item
        # agreement within tolerance is a reproduction only for an independent prediction
        if c.status in (REPRODUCED, CONSISTENCY, DERIVED):
            assert c.within_tolerance, c.item
        elif c.status == DEVIATES:
            assert not c.within_tolerance and c.note, c.item


def test_study_shape(result):
    assert study.NAME == "spinup-errors"
    assert {"seed002:Table 1", "seed002:Table B-1", "seed002:Table C-1"} <= set(
        study.REPRODUCES)
    for key, (caption, frame) in result.tables.items():
        assert len(frame) > 0, key
        assert any(u in caption for u in ("rad", "deg", "s)", "kg")), key
    assert set(result.figures) == {"ranger_k", "apollo_dispersion"}
    # a result served by the cache carries its figures as SVG text
    assert all(isinstance(f, Figure | str) for f in result.figures.values())
    assert result.to_json()["name"] == "spinup-errors"


def test_study_checks_against_nonlinear(result):
    """The study's own closed-form checks: Table 1 thrust cases and the capsule."""
    _, thrust = result.tables["table1_thrust"]
    ranger = thrust[thrust["case"].str.startswith("Ranger")]
    assert ranger["max_dev_vs_nonlinear_rad"].max() < 2e-5
    fast = thrust[thrust["case"].str.startswith("Apollo") & (thrust["s0_radps"] >= 5)]
    assert fast["max_dev_vs_nonlinear_rad"].max() < 2e-7
    _, capsule = result.tables["capsule_budget"]
    values = dict(zip(capsule["term"], capsule["value"], strict=True))
    assert values["same, nonlinear run"] == pytest.approx(
        values["spin-up axis excursion: momentum tilt + |beta|"], abs=1e-4)
    assert values["attitude error at start of measurement, worst case"] == pytest.approx(
        values["leveling residual at release"]
        + values["spin-up axis excursion: momentum tilt + |beta|"])


def test_capsule_budget_uses_the_leveling_design(result, outcomes):
    """The leveling residual is what the leveling study's design holds, not the seed's claim."""
    config = study.Config()
    sims = study_result(outcomes, "leveling-mechanism").tables["simulations"][1]
    row = sims[(sims.option == config.leveling_option) & (sims.case == config.leveling_case)]
    _, capsule = result.tables["capsule_budget"]
    values = dict(zip(capsule["term"], capsule["value"], strict=True))
    assert values["leveling residual at release"] == float(row.iloc[0].peak_theta_c_deg)


def test_error_plan_is_chronological_with_rules(result):
    _, plan = result.tables["error_plan"]
    assert list(plan["order"]) == list(range(1, len(plan) + 1))
    sections = [s.split("-")[0] for s in plan["section"]]
    assert sections.index("IV") > max(i for i, s in enumerate(sections) if s == "III")
    rules = " ".join(plan["rule"])
    assert "RSS (random phase)" in rules and "vector sum (phase known)" in rules
