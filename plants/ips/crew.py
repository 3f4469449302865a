"""Crew-motion disturbance: the piecewise-linear force profile of the IPS study.

The seed (eq. 4, Fig. 3-1) applies a crew push-off/stop force ``f(t)`` (N) on
the orbiter at ``R11`` along the orbiter y axis (z at 90 deg look angle). The
profile is built from triangular pulses of duration ``a`` (s) and amplitude
``B`` (N). In time ``tau`` relative to the profile centre (the profile spans
``[-2a, 2a]``, so the centre is at ``start_s + 2a``):

* shape ``"A"`` (best fit to the OCR): two sawtooth pulses separated by a
  ``2a`` gap, ``(B/a)(tau+2a)`` on ``[-2a, -a]``, ``0`` on ``(-a, a)`` and
  ``-B + (B/a)(tau-a)`` on ``[a, 2a]``. It jumps at ``tau = -a`` (B -> 0) and
  ``tau = a`` (0 -> -B).
* shape ``"B"``: the continuous symmetric triangular doublet; the same outer
  ramps with the gap bridged by ``-(B/a) tau`` on ``[-a, a]``.

Both are odd and have zero net impulse, so with ``F(jw) = int f(tau)
exp(-j w tau) dtau`` about the centre (``w`` in rad/s, ``F`` in N*s),
``F = -j int f sin(w tau) dtau``; with ``x = a w``:

* A: ``F = -j 2 B a [(sin 2x - sin x)/x^2 - cos x / x]``;
* B: ``F = -j 2 B a (sin 2x - 2 sin x)/x^2``.

The seed's eq. (5) as OCR'd reads ``cos 2aw`` where shape A gives ``cos aw``.
The seed says the spectrum (a = 0.8 s) peaks at about 0.16 Hz (H5); neither
shape nor the OCR'd formula reproduces that (:func:`h5_spectral_peak_check`).
The amplitude ``B`` is not in the OCR; the default 1 N makes every response a
response per newton, to be scaled by the calibrated B (H1).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

SHAPES = ("A", "B")

#: Below this |a w| the transforms are summed as Taylor series (cancellation).
_SERIES_LIMIT = 0.5
_K = np.arange(1, 13)
_ODD_FACT = np.array([math.factorial(2 * k + 1) for k in _K], dtype=float)
_EVEN_FACT = np.array([math.factorial(2 * k) for k in _K], dtype=float)
#: Numerator series ``sum_k (-1)^k c_k x^(2k+1)`` (k >= 1; the k = 0 terms cancel).
_COEFF_A = (2.0 ** (2 * _K + 1) - 1) / _ODD_FACT - 1 / _EVEN_FACT
_COEFF_B = (2.0 ** (2 * _K + 1) - 2) / _ODD_FACT


def _over_x2(direct: Callable[[np.ndarray], np.ndarray], coeff: np.ndarray,
             x: np.ndarray) -> np.ndarray:
    """``numerator(x)/x^2``: ``direct`` for |x| >= 0.5, the series ``coeff`` below."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < _SERIES_LIMIT
    xs = np.where(small, 1.0, x)  # argument of the direct formula (no 0/0)
    xt = np.where(small, x, 0.0)  # argument of the series (no overflow)
    series = np.sum((-1.0) ** _K * coeff * xt[..., None] ** (2 * _K - 1), axis=-1)
    return np.where(small, series, direct(xs) / xs**2)


def _g_a(x: np.ndarray) -> np.ndarray:
    """``(sin 2x - sin x)/x^2 - cos x/x``: shape A's sine integral over ``2 B a``."""
    return _over_x2(lambda u: np.sin(2 * u) - np.sin(u) - u * np.cos(u), _COEFF_A, x)


def _g_b(x: np.ndarray) -> np.ndarray:
    """``(sin 2x - 2 sin x)/x^2``: shape B's sine integral over ``2 B a``."""
    return _over_x2(lambda u: np.sin(2 * u) - 2 * np.sin(u), _COEFF_B, x)


def _g_a_ocr(x: np.ndarray) -> np.ndarray:
    """The seed's eq. (5) as OCR'd (``cos 2aw``), over ``2 B a``; for H5 only (x > 0)."""
    return (np.sin(2 * x) - np.sin(x)) / x**2 - np.cos(2 * x) / x


_SPECTRA: dict[str, Callable[[np.ndarray], np.ndarray]] = {"A": _g_a, "B": _g_b}


def _peak_x(g: Callable[[np.ndarray], np.ndarray]) -> float:
    """Dimensionless ``x = a w`` maximising ``|g(x)|``: grid on (0, 20], then bounded refinement."""
    grid = np.linspace(1e-3, 20.0, 20_000)
    i = int(np.argmax(np.abs(g(grid))))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = minimize_scalar(lambda x: -abs(float(g(np.array(x)))), bounds=(lo, hi),
                          method="bounded", options={"xatol": 1e-12})
    return float(res.x)


@dataclass(frozen=True, eq=False)
class ProfileKnots:
    """Knots of a piecewise-linear force.

    The force is linear between consecutive knots and zero outside the first and
    last knot. A jump appears as two knots at the same time (left value first).

    Attributes
    ----------
    t_s : numpy.ndarray
        Knot times, s, non-decreasing.
    force_n : numpy.ndarray
        Force at the knots, N.
    """

    t_s: np.ndarray
    force_n: np.ndarray


@dataclass(frozen=True)
class CrewMotionProfile:
    """Crew-motion force profile (see the module docstring for the shapes).

    Attributes
    ----------
    shape : {"A", "B"}, optional
        Profile shape.
    pulse_interval_s : float, optional
        Triangle duration ``a``, s.
    amplitude_n : float, optional
        Peak force ``B``, N (sign allowed).
    direction : tuple of float, optional
        Force direction in orbiter axes (normalised on construction).
    start_s : float, optional
        Absolute time at which the profile starts, s (centre at ``start_s + 2a``).
    point : str, optional
        Point of application; metadata only.
    """

    shape: str = "A"
    pulse_interval_s: float = 0.8
    amplitude_n: float = 1.0
    direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    start_s: float = 1.0
    point: str = "R11"
    _knots: ProfileKnots = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"shape must be one of {SHAPES}, got {self.shape!r}")
        a = float(self.pulse_interval_s)
        if not (math.isfinite(a) and a > 0):
            raise ValueError(f"pulse_interval_s must be positive and finite, got {a}")
        if not math.isfinite(float(self.amplitude_n)):
            raise ValueError(f"amplitude_n must be finite, got {self.amplitude_n}")
        if not math.isfinite(float(self.start_s)):
            raise ValueError(f"start_s must be finite, got {self.start_s}")
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise ValueError(f"direction must be a finite nonzero 3-vector, got {self.direction}")
        object.__setattr__(self, "direction", tuple(float(c) for c in d / np.linalg.norm(d)))
        object.__setattr__(self, "_knots", self._build_knots())

    @property
    def centre_s(self) -> float:
        """Absolute time of the profile centre (s)."""
        return self.start_s + 2 * self.pulse_interval_s

    @property
    def end_s(self) -> float:
        """Absolute time at which the profile ends (s)."""
        return self.start_s + 4 * self.pulse_interval_s

    def _build_knots(self) -> ProfileKnots:
        b = self.amplitude_n
        if self.shape == "A":
            units = [0, 1, 1, 3, 3, 4]  # knot times in units of a after the start
            f = [0.0, b, 0.0, 0.0, -b, 0.0]
        else:
            units = [0, 1, 3, 4]
            f = [0.0, b, -b, 0.0]
        t = self.start_s + self.pulse_interval_s * np.asarray(units, dtype=float)
        return ProfileKnots(t_s=t, force_n=np.asarray(f, dtype=float))

    def breakpoints(self) -> ProfileKnots:
        """Knots of the profile in absolute time; jumps are repeated times (left value first).

        Returns
        -------
        ProfileKnots
            A copy of the knots (s, N).
        """
        return ProfileKnots(t_s=self._knots.t_s.copy(), force_n=self._knots.force_n.copy())

    def force(self, t) -> np.ndarray:
        """Signed force magnitude along ``direction`` at absolute times ``t``.

        Right-continuous at the jumps of shape A (the value just after the jump).

        Parameters
        ----------
        t : float or array_like
            Absolute times, s.

        Returns
        -------
        numpy.ndarray
            Force, N, shape of ``t``.
        """
        t = np.asarray(t, dtype=float)
        kt, kf = self._knots.t_s, self._knots.force_n
        i = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, kt.size - 2)
        frac = (t - kt[i]) / (kt[i + 1] - kt[i])
        inside = (t >= kt[0]) & (t < kt[-1])
        return np.where(inside, kf[i] + frac * (kf[i + 1] - kf[i]), 0.0)

    def force_vector(self, t) -> np.ndarray:
        """Force vector in orbiter axes at times ``t``.

        Parameters
        ----------
        t : float or array_like
            Absolute times, s.

        Returns
        -------
        numpy.ndarray
            Force, N, shape ``t.shape + (3,)``.
        """
        return self.force(t)[..., None] * np.asarray(self.direction)

    def fourier_transform(self, omega) -> np.ndarray:
        """Analytic ``F(jw) = int f(tau) exp(-j w tau) dtau`` about the centre.

        Purely imaginary (the profile is odd). The transform in absolute time is
        ``exp(-j w centre_s) * F(jw)``.

        Parameters
        ----------
        omega : float or array_like
            Angular frequency w, rad/s.

        Returns
        -------
        numpy.ndarray
            ``F(jw)``, N*s.
        """
        x = self.pulse_interval_s * np.asarray(omega, dtype=float)
        return -2j * self.amplitude_n * self.pulse_interval_s * _SPECTRA[self.shape](x)

    def spectral_peak_hz(self) -> float:
        """Frequency of the maximum of ``|F(j 2 pi f)|``; depends on ``a`` only (f ~ 1/a).

        Returns
        -------
        float
            The peak frequency, Hz.
        """
        return _peak_x(_SPECTRA[self.shape]) / (2 * np.pi * self.pulse_interval_s)


#: Seed value of the crew-disturbance spectral peak (Fig. 3-3, L2714), Hz.
SEED_PEAK_HZ = 0.16

#: Spectra compared in the H5 check: the two shapes and the seed's eq. (5) as OCR'd.
_H5_VARIANTS: dict[str, Callable[[np.ndarray], np.ndarray]] = {**_SPECTRA, "A-ocr": _g_a_ocr}


@dataclass(frozen=True)
class H5Check:
    """Result of the H5 check (crew spectrum peak).

    Variants ``v`` are "A", "B" and "A-ocr" (the OCR'd eq. 5 with ``cos 2aw``).

    Attributes
    ----------
    seed_peak_hz : float
        The seed's peak frequency, Hz.
    pulse_interval_s : float
        Pulse interval ``a`` used, s.
    tolerance : float
        Relative deviation accepted as "reproduced".
    peak_hz : dict of str to float
        Our peak for each variant at ``pulse_interval_s``, Hz.
    relative_deviation : dict of str to float
        ``peak/seed - 1`` per variant.
    interval_for_seed_peak_s : dict of str to float
        The ``a`` that would put each variant's peak at the seed value, s (the peak
        scales as ``1/a``).
    reproduced : bool
        True when some variant is within ``tolerance``.
    verdict : str
        One-paragraph statement of the comparison.
    """

    seed_peak_hz: float
    pulse_interval_s: float
    tolerance: float
    peak_hz: dict[str, float]
    relative_deviation: dict[str, float]
    interval_for_seed_peak_s: dict[str, float]
    reproduced: bool
    verdict: str


def h5_spectral_peak_check(pulse_interval_s: float = 0.8, seed_peak_hz: float = SEED_PEAK_HZ,
                           tolerance: float = 0.10) -> H5Check:
    """Compare the crew-disturbance spectral peak with the seed's 0.16 Hz (H5).

    Parameters
    ----------
    pulse_interval_s : float, optional
        Pulse interval ``a``, s.
    seed_peak_hz : float, optional
        The seed's peak frequency, Hz.
    tolerance : float, optional
        Relative deviation accepted as "reproduced" (the seed value was read off a
        plot, so 10% by default).

    Returns
    -------
    H5Check
        Peaks per variant (Hz), deviations and the verdict.
    """
    x_peak = {name: _peak_x(g) for name, g in _H5_VARIANTS.items()}
    peak = {name: x / (2 * np.pi * pulse_interval_s) for name, x in x_peak.items()}
    dev = {name: f / seed_peak_hz - 1 for name, f in peak.items()}
    needed = {name: x / (2 * np.pi * seed_peak_hz) for name, x in x_peak.items()}
    reproduced = any(abs(d) <= tolerance for d in dev.values())
    found = ", ".join(f"{peak[v]:.3f} Hz ({v}, {dev[v]:+.0%})" for v in peak)
    need = ", ".join(f"{needed[v]:.2f} s ({v})" for v in needed)
    verdict = (
        f"{'Reproduced' if reproduced else 'Not reproduced'}: with a = {pulse_interval_s:g} s "
        f"the spectra peak at {found}; the seed states about {seed_peak_hz:g} Hz "
        f"(tolerance {tolerance:.0%}). That peak would need a = {need}. "
        + ("" if reproduced else
           "The seed value stays unverified; the true shape was only in Fig. 3-1.")
    )
    return H5Check(seed_peak_hz=seed_peak_hz, pulse_interval_s=pulse_interval_s,
                   tolerance=tolerance, peak_hz=peak, relative_deviation=dev,
                   interval_for_seed_peak_s=needed, reproduced=reproduced, verdict=verdict.strip())
