"""Pointing metrics: closed forms, vector (line-of-sight) norms, brute force and properties."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.design.metrics import PointingMetrics, line_of_sight_metrics, pointing_metrics

DT = 1e-3
T = np.arange(10001) * DT  # 10 s at 1 kHz


def brute_force(t, e, w):
    """MPE and RPE by explicit loops over every window of ``w`` steps."""
    e = e.reshape(t.size, -1)
    mpe = rpe = 0.0
    for s in range(t.size - w):
        win = e[s:s + w + 1]
        mean = np.trapezoid(win, t[s:s + w + 1], axis=0) / (t[s + w] - t[s])
        mpe = max(mpe, float(np.linalg.norm(mean)))
        rpe = max(rpe, float(np.max(np.linalg.norm(win - mean, axis=1))))
    return mpe, rpe


# --- closed forms ----------------------------------------------------------------------------

def test_sinusoid_rms_peak_and_window_mean():
    amp, f, window = 3e-6, 1.0, 0.1
    m = pointing_metrics(T, amp * np.sin(2 * np.pi * f * T), window)
    assert m.rms_rad == pytest.approx(amp / math.sqrt(2), rel=1e-12)
    assert m.peak_rad == pytest.approx(amp, rel=1e-12) and m.ape_rad == m.peak_rad
    x = np.pi * f * window  # mean over a window centred on a crest: A sin(x)/x
    assert m.mpe_rad == pytest.approx(amp * math.sin(x) / x, rel=1e-5)  # trapezoid: O(dt^2)


def test_step_before_and_after():
    step, window = 2e-6, 0.5
    e = np.where(T >= 4.0, step, 0.0)
    m = pointing_metrics(T, e, window)
    assert m.peak_rad == step and m.mpe_rad == pytest.approx(step)
    # window with one interval on the ramp between the last 0 and the first sample at `step`
    assert m.rpe_rad == pytest.approx(step * (1 - DT / (2 * window)), rel=1e-9)
    assert m.pde_rad == pytest.approx(step * (1 - DT / (2 * window)), rel=1e-9)
    before = pointing_metrics(T[T < 4.0], e[T < 4.0], window)
    after = pointing_metrics(T[T >= 4.0], e[T >= 4.0], window)
    assert before.mpe_rad == before.rpe_rad == 0.0
    assert after.rpe_rad == pytest.approx(0.0, abs=1e-20) and after.mpe_rad == pytest.approx(step)


def test_constant_offset_has_zero_rpe_and_mpe_equal_to_offset():
    m = pointing_metrics(T, np.full(T.size, -0.7e-6), 1.0)
    assert m.rpe_rad == 0.0 and m.pde_rad == 0.0
    assert m.mpe_rad == pytest.approx(0.7e-6, rel=1e-15) == m.peak_rad == m.rms_rad


def test_ramp_rpe_mpe_pde():
    slope, window, sep = 2e-7, 0.5, 1.25
    m = pointing_metrics(T, slope * T, window, drift_separation_s=sep)
    assert m.rpe_rad == pytest.approx(slope * window / 2, rel=1e-9)
    assert m.mpe_rad == pytest.approx(slope * (T[-1] - window / 2), rel=1e-12)
    assert m.pde_rad == pytest.approx(slope * sep, rel=1e-9)
    assert m.window_s == window and m.drift_separation_s == sep


def test_circular_line_of_sight():
    amp, f, window = 1e-6, 0.5, 0.2
    phase = 2 * np.pi * f * T
    los = line_of_sight_metrics(T, amp * np.column_stack([np.cos(phase), np.sin(phase)]), window)
    assert [a.name for a in los.axes] == ["x", "y"] and los.los.name == "los"
    assert los.los.peak_rad == pytest.approx(amp) and los.los.rms_rad == pytest.approx(amp)
    assert los.axes[0].rms_rad == pytest.approx(amp / math.sqrt(2), rel=1e-9)
    half = np.pi * f * window  # half the arc swept in a window
    r_mean = amp * math.sin(half) / half
    assert los.los.mpe_rad == pytest.approx(r_mean, rel=1e-6)
    far = math.sqrt(amp**2 + r_mean**2 - 2 * amp * r_mean * math.cos(half))  # arc ends
    assert los.los.rpe_rad == pytest.approx(far, rel=1e-5)
    df = los.to_dataframe()
    assert list(df.index) == ["x", "y", "los"]
    assert df.loc["los", "peak_arcsec"] == pytest.approx(amp / RAD_PER_ARCSEC)


def test_units_and_dict():
    m = pointing_metrics(T, np.full(T.size, RAD_PER_ARCSEC), 0.1)
    assert isinstance(m, PointingMetrics)
    assert m.peak_arcsec == pytest.approx(1.0) and m.rms_arcsec == pytest.approx(1.0)
    d = m.to_dict()
    for index in ("peak", "ape", "rms", "mpe", "rpe", "pde"):
        assert d[f"{index}_arcsec"] == pytest.approx(d[f"{index}_rad"] / RAD_PER_ARCSEC)
    assert d["name"] == "e" and d["window_s"] == 0.1 and d["duration_s"] == pytest.approx(10.0)


def test_pde_is_nan_when_two_windows_do_not_fit():
    assert math.isnan(pointing_metrics(T, np.sin(T), 6.0).pde_rad)


@pytest.mark.parametrize("t,e,window,match", [
    (T, np.zeros(T.size), 0.0005, "multiple"),
    (T, np.zeros(T.size), 0.1234567, "multiple"),
    (T, np.zeros(T.size), 11.0, "longer"),
    (T**1.01, np.zeros(T.size), 0.1, "uniformly"),
    (T, np.zeros(T.size - 1), 0.1, "shape"),
    (T, np.full(T.size, np.nan), 0.1, "finite"),
])
def test_invalid_inputs_raise(t, e, window, match):
    with pytest.raises(ValueError, match=match):
        pointing_metrics(t, e, window)


# --- properties ------------------------------------------------------------------------------

signals = arrays(np.float64, st.integers(8, 80),
                 elements=st.floats(-1e-3, 1e-3, allow_subnormal=False))


@settings(max_examples=60, deadline=None)
@given(e=signals, frac=st.floats(0.05, 1.0),
       scale=st.floats(-50, 50).filter(lambda c: abs(c) > 1e-3))
def test_properties_scalar(e, frac, scale):
    t = np.arange(e.size) * 0.01
    w = max(1, int(frac * (e.size - 1)))
    m = pointing_metrics(t, e, w * 0.01)
    tol = 1e-12 * max(m.peak_rad, 1e-300)
    assert m.rpe_rad <= 2 * m.peak_rad + tol
    assert m.mpe_rad <= m.peak_rad + tol
    assert m.rms_rad <= m.peak_rad + tol
    assert (m.mpe_rad, m.rpe_rad) == pytest.approx(brute_force(t, e, w), rel=1e-9, abs=1e-18)
    s = pointing_metrics(t, scale * e, w * 0.01)
    for index in ("peak", "rms", "mpe", "rpe"):
        assert getattr(s, f"{index}_rad") == pytest.approx(
            abs(scale) * getattr(m, f"{index}_rad"), rel=1e-9, abs=1e-16)


@settings(max_examples=30, deadline=None)
@given(e=arrays(np.float64, st.tuples(st.integers(8, 60), st.just(2)),
                elements=st.floats(-1e-3, 1e-3, allow_subnormal=False)),
       frac=st.floats(0.05, 1.0))
def test_properties_vector_norm(e, frac):
    t = np.arange(e.shape[0]) * 0.01
    w = max(1, int(frac * (e.shape[0] - 1)))
    m = pointing_metrics(t, e, w * 0.01)
    tol = 1e-12 * max(m.peak_rad, 1e-300)
    assert m.rpe_rad <= 2 * m.peak_rad + tol and m.mpe_rad <= m.peak_rad + tol
    assert (m.mpe_rad, m.rpe_rad) == pytest.approx(brute_force(t, e, w), rel=1e-9, abs=1e-18)
    for axis in range(2):  # the norm bounds each axis
        assert pointing_metrics(t, e[:, axis], w * 0.01).peak_rad <= m.peak_rad + tol
