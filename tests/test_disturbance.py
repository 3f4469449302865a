"""Crew-motion profile: shapes, knots, analytic Fourier transform, spectral peak and H5."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from arcsec.plants.ips.crew import SEED_PEAK_HZ, CrewMotionProfile, h5_spectral_peak_check

A_S = 0.8
SHAPES = ("A", "B")


def reference_force(shape: str, tau: np.ndarray, a: float, b: float) -> np.ndarray:
    """The seed/reference piecewise definitions, in time relative to the centre."""
    rise = (b / a) * (tau + 2 * a)
    fall = -b + (b / a) * (tau - a)
    middle = np.zeros_like(tau) if shape == "A" else -(b / a) * tau
    return np.select([(tau >= -2 * a) & (tau < -a), (tau >= -a) & (tau < a),
                      (tau >= a) & (tau <= 2 * a)], [rise, middle, fall], 0.0)


def quadrature_transform(shape: str, a: float, b: float, omega: float) -> complex:
    """``int f(tau) exp(-j w tau) dtau`` of the reference definition, by quadrature per piece."""
    def f(s):
        return float(reference_force(shape, np.array(s), a, b))

    def part(trig):
        return sum(quad(lambda s: f(s) * trig(omega * s), lo, hi, epsabs=1e-13, limit=200)[0]
                   for lo, hi in ((-2 * a, -a), (-a, a), (a, 2 * a)))
    return part(math.cos) - 1j * part(math.sin)


# --- construction and validation -------------------------------------------------------------

@pytest.mark.parametrize("kwargs", [
    {"shape": "C"}, {"shape": "a"}, {"pulse_interval_s": 0.0}, {"pulse_interval_s": -1.0},
    {"pulse_interval_s": math.inf}, {"amplitude_n": math.nan}, {"direction": (0, 0, 0)},
    {"direction": (1, 0)}, {"direction": (1, math.nan, 0)}, {"start_s": math.inf},
])
def test_invalid_inputs_raise(kwargs):
    with pytest.raises(ValueError):
        CrewMotionProfile(**kwargs)


def test_direction_is_normalised_and_point_is_metadata():
    p = CrewMotionProfile(direction=(0, 3, 4), point="R11")
    assert p.direction == pytest.approx((0, 0.6, 0.8))
    assert p.point == "R11"
    assert p.force_vector(np.array([1.5])).shape == (1, 3)
    assert p.force_vector(1.5) == pytest.approx(np.array(p.direction) * p.force(1.5))


# --- time domain -----------------------------------------------------------------------------

@pytest.mark.parametrize("shape", SHAPES)
def test_force_matches_reference_definition(shape):
    p = CrewMotionProfile(shape=shape, pulse_interval_s=A_S, amplitude_n=120.0, start_s=0.7)
    t = np.linspace(0.0, 5.0, 5001)
    t = t[np.all(np.abs(t[:, None] - p.breakpoints().t_s) > 1e-9, axis=1)]  # off the knots
    expected = reference_force(shape, t - p.centre_s, A_S, 120.0)
    np.testing.assert_allclose(p.force(t), expected, atol=1e-12)
    assert p.end_s == pytest.approx(0.7 + 4 * A_S)


def test_shape_a_jumps_are_right_continuous():
    p = CrewMotionProfile(shape="A", amplitude_n=2.0)
    kt = p.breakpoints().t_s
    first_jump, second_jump = kt[1], kt[3]
    assert p.force(first_jump - 1e-9) == pytest.approx(2.0, abs=1e-7)
    assert p.force(first_jump) == 0.0
    assert p.force(second_jump - 1e-9) == 0.0
    assert p.force(second_jump) == pytest.approx(-2.0)
    assert p.force(kt[0] - 1.0) == 0.0 and p.force(kt[-1]) == 0.0


@pytest.mark.parametrize("shape,units,values", [
    ("A", [0, 1, 1, 3, 3, 4], [0, 1, 0, 0, -1, 0]),
    ("B", [0, 1, 3, 4], [0, 1, -1, 0]),
])
def test_breakpoints(shape, units, values):
    p = CrewMotionProfile(shape=shape, pulse_interval_s=0.5, amplitude_n=3.0, start_s=2.0)
    knots = p.breakpoints()
    np.testing.assert_allclose(knots.t_s, 2.0 + 0.5 * np.array(units))
    np.testing.assert_allclose(knots.force_n, 3.0 * np.array(values))
    assert np.all(np.diff(knots.t_s) >= 0)
    # linear between knots: the midpoint of every segment of positive length interpolates
    for i in np.flatnonzero(np.diff(knots.t_s) > 0):
        mid = 0.5 * (knots.t_s[i] + knots.t_s[i + 1])
        assert p.force(mid) == pytest.approx(0.5 * (knots.force_n[i] + knots.force_n[i + 1]))
    # zero net impulse (push-off and stop): exact trapezoids over the knots
    assert np.trapezoid(knots.force_n, knots.t_s) == pytest.approx(0.0, abs=1e-12)


# --- frequency domain ------------------------------------------------------------------------

@pytest.mark.parametrize("shape", SHAPES)
def test_fourier_transform_matches_quadrature(shape):
    p = CrewMotionProfile(shape=shape, pulse_interval_s=A_S, amplitude_n=1.5, start_s=0.3)
    omega = np.concatenate([[1e-3, 0.05], np.linspace(0.1, 25.0, 40)])
    analytic = p.fourier_transform(omega)
    numeric = np.array([quadrature_transform(shape, A_S, 1.5, w) for w in omega])
    scale = np.max(np.abs(analytic))
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6 * scale)
    assert np.all(analytic.real == 0)  # odd profile: purely imaginary about the centre


@pytest.mark.parametrize("shape", SHAPES)
def test_fourier_transform_matches_fft(shape):
    p = CrewMotionProfile(shape=shape, pulse_interval_s=A_S, amplitude_n=1.0, start_s=1.0)
    dt, n = 1e-4, 2**18
    tau = -3.0 + dt * np.arange(n)  # grid relative to the centre; the knots fall on it
    f = p.force(p.centre_s + tau)
    kt = p.breakpoints().t_s - p.centre_s
    for k in np.flatnonzero(np.diff(kt) == 0):  # jumps: trapezoid rule takes the mid value
        f[np.argmin(np.abs(tau - kt[k]))] = 0.5 * (p.breakpoints().force_n[k]
                                                    + p.breakpoints().force_n[k + 1])
    omega = 2 * np.pi * np.fft.rfftfreq(n, dt)
    keep = omega < 25.0
    fft = dt * np.exp(-1j * omega[keep] * tau[0]) * np.fft.rfft(f)[keep]
    analytic = p.fourier_transform(omega[keep])
    np.testing.assert_allclose(fft, analytic, atol=1e-6 * np.max(np.abs(analytic)))


def test_small_frequency_series_is_continuous_and_has_the_right_slope():
    a, b = 0.8, 2.0
    for shape, slope in (("A", 4 / 3), ("B", 2.0)):  # F ~ j slope B a^2 w as w -> 0
        p = CrewMotionProfile(shape=shape, pulse_interval_s=a, amplitude_n=b)
        w = np.array([1e-9, 1e-6]) / a
        np.testing.assert_allclose(p.fourier_transform(w), 1j * slope * b * a**2 * w, rtol=1e-9)
        x_switch = np.array([0.5 - 1e-12, 0.5 + 1e-12]) / a  # series | direct formula
        f_lo, f_hi = p.fourier_transform(x_switch)
        assert abs(f_hi - f_lo) <= 1e-11 * abs(f_lo)


def test_transform_is_odd_in_omega_and_linear_in_amplitude():
    p1 = CrewMotionProfile(amplitude_n=1.0)
    p3 = CrewMotionProfile(amplitude_n=-3.0)
    w = np.linspace(0.1, 10, 17)
    np.testing.assert_allclose(p1.fourier_transform(-w), -p1.fourier_transform(w))
    np.testing.assert_allclose(p3.fourier_transform(w), -3.0 * p1.fourier_transform(w))


# --- spectral peak and H5 --------------------------------------------------------------------

@pytest.mark.parametrize("shape,peak_hz", [("A", 0.227473), ("B", 0.267335)])
def test_spectral_peak_pinned_and_scales_as_one_over_a(shape, peak_hz):
    p = CrewMotionProfile(shape=shape, pulse_interval_s=A_S)
    f_peak = p.spectral_peak_hz()
    assert f_peak == pytest.approx(peak_hz, rel=2e-6)
    grid = np.linspace(0.001, 3.0, 30001)
    assert abs(p.fourier_transform(2 * np.pi * f_peak)) >= np.max(
        np.abs(p.fourier_transform(2 * np.pi * grid))) * (1 - 1e-12)
    q = CrewMotionProfile(shape=shape, pulse_interval_s=2 * A_S)
    assert q.spectral_peak_hz() == pytest.approx(f_peak / 2, rel=1e-9)


def test_h5_verdict_is_not_reproduced():
    check = h5_spectral_peak_check()
    assert check.seed_peak_hz == SEED_PEAK_HZ == 0.16
    assert not check.reproduced
    assert check.verdict.startswith("Not reproduced")
    expected = {"A": 0.227473, "B": 0.267335, "A-ocr": 0.183700}
    for name, f in expected.items():
        assert check.peak_hz[name] == pytest.approx(f, rel=2e-6)
        assert check.relative_deviation[name] == pytest.approx(f / 0.16 - 1, rel=1e-4)
    assert check.interval_for_seed_peak_s == pytest.approx(
        {"A": 1.137367, "B": 1.336676, "A-ocr": 0.918498}, rel=2e-6)
    assert min(abs(d) for d in check.relative_deviation.values()) > check.tolerance


@pytest.mark.parametrize("shape", SHAPES)
def test_h5_solved_interval_puts_the_peak_at_the_seed_value(shape):
    a = h5_spectral_peak_check().interval_for_seed_peak_s[shape]
    assert CrewMotionProfile(shape=shape, pulse_interval_s=a).spectral_peak_hz() == pytest.approx(
        0.16, rel=1e-9)
    assert h5_spectral_peak_check(pulse_interval_s=a).reproduced
