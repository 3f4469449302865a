"""Classical, delay and disk margins of feedback loops from a refined dense grid.

Convention: ``L`` is the loop transfer of a negative-feedback loop, the closed
loop is ``feedback(L, 1)``, ``S = 1/(1 + L)`` and ``T = L/(1 + L)``.

:func:`loop_margins` evaluates ``L(jω)`` with :class:`design.freqresp.SisoResponse`
on a grid that resolves every lightly damped pole and zero, reports every gain
crossover (``|L| = 1``) and every phase crossover (``∠L = -180° mod 360°``),
each refined by safeguarded Newton steps on the exact response
(:meth:`design.freqresp.SisoResponse.at`, iteratively refined against the
original matrices) to 1e-12 relative in frequency (phase crossings where
``|L|`` is below :data:`MAGNITUDE_FLOOR` are dropped as numerically
meaningless), and the peaks of ``|S|``, ``|T|`` and of the disk-margin function
``|S + (σ - 1)/2|`` (Seiler, Packard & Gahinet, "An introduction to disk
margins", IEEE CSM 2020), refined by Brent's method on their exact slope.
Stability is decided from the eigenvalues of the closed-loop state matrix, never
from the grid.

:func:`loop_at_a_time_margins` breaks one channel of a square MIMO loop at a
time with the other channels closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd
import scipy.optimize

from arcsec.design.freqresp import SisoResponse, siso_abcd
from arcsec.design.locus import closed_loop_matrix
from arcsec.design.lti import abcd, flexible_eigenvalues

_BRENT = {"xtol": np.finfo(float).tiny, "rtol": 1e-12}
_PEAK_CANDIDATE_RATIO = 0.9  # grid local maxima within 10 % of the grid maximum are refined
# Grid dips of log|L| or sin(∠L) closer to zero than this are checked for hidden crossing pairs.
_TANGENCY_BAND = 0.1
#: Phase crossings where |L| is below this are not reported: a gain margin above 1e12
#: (240 dB) is numerically meaningless, the response there being at the rounding level of
#: the model's data (e.g. the 5e-17 roll-off of a flexible loop at 12.9 kHz).
MAGNITUDE_FLOOR = 1e-12
#: Newton refinement of crossings: relative step at convergence, and the step budget.
_NEWTON_RTOL = 1e-13
_NEWTON_MAX = 12
#: Grid values below this are at the rounding level of the unrefined scan.
_SCAN_NOISE = 1e-8


_CROSSING_COLUMNS = ("kind", "freq_rad_s", "freq_hz", "magnitude", "phase_deg",
                     "phase_margin_deg", "delay_margin_s", "gain_margin", "gain_margin_db")


class UnstableLoopError(ValueError):
    """The closed loop of the analysed loop transfer is not asymptotically stable."""


def _hz(omega: float) -> float:
    return float(omega) / (2 * math.pi)


def _db(ratio: float) -> float:
    return 20 * math.log10(ratio) if ratio > 0 else -math.inf


@dataclass(frozen=True)
class Crossing:
    """One gain crossover (``kind="gain"``, |L| = 1) or phase crossover (``kind="phase"``).

    ``magnitude`` is |L(jω)| and ``phase_deg`` is ∠L(jω) in [-180°, 180°). The
    margin properties that do not apply to the kind are NaN.
    """

    kind: str
    freq_rad_s: float
    magnitude: float
    phase_deg: float

    @property
    def freq_hz(self) -> float:
        return _hz(self.freq_rad_s)

    @property
    def phase_margin_deg(self) -> float:
        """180° + ∠L wrapped into (-180°, 180°] (gain crossovers only)."""
        if self.kind != "gain":
            return math.nan
        pm = math.fmod(180.0 + self.phase_deg, 360.0)
        return pm - 360.0 if pm > 180.0 else pm + 360.0 if pm <= -180.0 else pm

    @property
    def delay_margin_s(self) -> float:
        """Smallest delay that puts L(jω)·e^{-jωτ} on -1: PM wrapped into (0°, 360°] over ω."""
        if self.kind != "gain":
            return math.nan
        lag = self.phase_margin_deg % 360.0 or 360.0
        return math.radians(lag) / self.freq_rad_s

    @property
    def gain_margin(self) -> float:
        """Gain factor 1/|L| that moves the crossing onto -1 (phase crossovers only)."""
        return 1.0 / self.magnitude if self.kind == "phase" else math.nan

    @property
    def gain_margin_db(self) -> float:
        return _db(self.gain_margin) if self.kind == "phase" else math.nan

    def to_dict(self) -> dict:
        return {"kind": self.kind} | {name: float(getattr(self, name))
                                      for name in _CROSSING_COLUMNS[1:]}


@dataclass(frozen=True)
class Peak:
    """Peak ``value`` of a closed-loop gain (absolute ratio) at ``freq_rad_s``."""

    value: float
    freq_rad_s: float

    @property
    def freq_hz(self) -> float:
        return _hz(self.freq_rad_s)

    @property
    def value_db(self) -> float:
        return _db(self.value)

    def to_dict(self) -> dict:
        return {"value": float(self.value), "value_db": self.value_db,
                "freq_rad_s": float(self.freq_rad_s), "freq_hz": self.freq_hz}


@dataclass(frozen=True)
class DiskMargin:
    """SISO disk margin ``alpha = 1/max_ω |S + (σ - 1)/2|`` for skew σ.

    The loop stays stable for every multiplicative perturbation
    ``(1 + (1-σ)/2 δ)/(1 - (1+σ)/2 δ)`` with |δ| < alpha. The gain margin
    interval ``[gain_margin_lower, gain_margin_upper]`` (ratios) and the phase
    margin (degrees) are where that disk meets the real axis and the unit circle.
    An unstable closed loop has alpha = 0.
    """

    alpha: float
    skew: float
    freq_rad_s: float
    gain_margin_lower: float
    gain_margin_upper: float
    phase_margin_deg: float

    @classmethod
    def from_alpha(cls, alpha: float, skew: float, freq_rad_s: float) -> DiskMargin:
        """Gain and phase margins of the disk of size ``alpha`` and skew ``skew``."""
        lower = (1 - alpha * (1 - skew) / 2) / (1 + alpha * (1 + skew) / 2)
        upper_den = 1 - alpha * (1 + skew) / 2
        upper = (1 + alpha * (1 - skew) / 2) / upper_den if upper_den > 0 else math.inf
        cos_pm = lower if math.isinf(upper) else (1 + lower * upper) / (lower + upper)
        pm = math.degrees(math.acos(min(1.0, max(-1.0, cos_pm))))
        return cls(float(alpha), float(skew), float(freq_rad_s), float(lower), float(upper), pm)

    @property
    def freq_hz(self) -> float:
        return _hz(self.freq_rad_s)

    @property
    def gain_margin_db(self) -> tuple[float, float]:
        """The gain margin interval in dB."""
        return _db(self.gain_margin_lower), _db(self.gain_margin_upper)

    def to_dict(self) -> dict:
        lo_db, hi_db = self.gain_margin_db
        return {"alpha": self.alpha, "skew": self.skew, "freq_rad_s": self.freq_rad_s,
                "freq_hz": self.freq_hz, "gain_margin_lower": self.gain_margin_lower,
                "gain_margin_upper": self.gain_margin_upper, "gain_margin_lower_db": lo_db,
                "gain_margin_upper_db": hi_db, "phase_margin_deg": self.phase_margin_deg}


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one SISO loop; see :func:`loop_margins`.

    ``gain_margin`` is the smallest gain factor above 1 that destabilises the
    loop (inf if none), ``lower_gain_margin`` the largest factor below 1 (0 if
    none); ``phase_margin_deg`` is the crossover phase margin of smallest
    magnitude (inf if |L| never crosses 1); ``delay_margin_s`` the smallest
    destabilising loop delay (inf without gain crossover). ``stable`` and
    ``closed_loop_abscissa`` (1/s, rigid modes discounted) come from the
    closed-loop eigenvalues. All infinite values are float('inf').
    """

    stable: bool
    closed_loop_abscissa: float
    crossings: tuple[Crossing, ...]
    ms: Peak
    mt: Peak
    disk: DiskMargin
    n_grid: int

    @property
    def gain_crossings(self) -> tuple[Crossing, ...]:
        return tuple(c for c in self.crossings if c.kind == "gain")

    @property
    def phase_crossings(self) -> tuple[Crossing, ...]:
        return tuple(c for c in self.crossings if c.kind == "phase")

    @property
    def gain_margin(self) -> float:
        return min((c.gain_margin for c in self.phase_crossings if c.gain_margin > 1),
                   default=math.inf)

    @property
    def gain_margin_db(self) -> float:
        return _db(self.gain_margin)

    @property
    def lower_gain_margin(self) -> float:
        return max((c.gain_margin for c in self.phase_crossings if c.gain_margin < 1),
                   default=0.0)

    @property
    def lower_gain_margin_db(self) -> float:
        return _db(self.lower_gain_margin)

    @property
    def phase_margin_deg(self) -> float:
        return min((c.phase_margin_deg for c in self.gain_crossings), key=abs, default=math.inf)

    @property
    def delay_margin_s(self) -> float:
        if not self.stable:
            return 0.0
        return min((c.delay_margin_s for c in self.gain_crossings), default=math.inf)

    def table(self) -> pd.DataFrame:
        """All crossings sorted by frequency, one row each (columns of Crossing.to_dict)."""
        return pd.DataFrame([c.to_dict() for c in self.crossings], columns=_CROSSING_COLUMNS)

    def to_dict(self) -> dict:
        """JSON-friendly summary: Python floats/bools/lists only (inf stays float('inf'))."""
        return {"stable": bool(self.stable),
                "closed_loop_abscissa": float(self.closed_loop_abscissa),
                "gain_margin": self.gain_margin, "gain_margin_db": self.gain_margin_db,
                "lower_gain_margin": self.lower_gain_margin,
                "lower_gain_margin_db": self.lower_gain_margin_db,
                "phase_margin_deg": self.phase_margin_deg,
                "delay_margin_s": self.delay_margin_s,
                "ms": self.ms.to_dict(), "mt": self.mt.to_dict(), "disk": self.disk.to_dict(),
                "n_grid": int(self.n_grid),
                "crossings": [c.to_dict() for c in self.crossings]}


def _crossing(kind: str, omega: float, value: complex) -> Crossing:
    phase = (math.degrees(np.angle(value)) + 180.0) % 360.0 - 180.0
    return Crossing(kind, float(omega), abs(value), phase)


def _bracketed_root(fun, a: float, b: float) -> float | None:
    """Brent root of ``fun`` in [a, b], or None when the exact values do not change sign."""
    fa, fb = fun(a), fun(b)
    if fa == 0.0:
        return float(a)
    if fa * fb > 0:
        return None
    return float(scipy.optimize.brentq(fun, a, b, **_BRENT))


def _newton_root(fun, slope_fun, a: float, b: float, fa: float, fb: float) -> float | None:
    """Root of ``fun`` in the bracket [a, b] (``fa``, ``fb`` its values, opposite signs).

    Newton steps on the exact values with the slope from ``slope_fun`` (returns
    ``(value, slope)``), kept inside the shrinking bracket (bisection when a step
    leaves it), from the secant point of the bracket. Converged when a step is
    below 1e-13 relative (quadratic convergence: the error is far below it). Falls
    back to Brent's method on exact end values after :data:`_NEWTON_MAX` steps;
    None when those do not change sign (a grid sign change of rounding size).
    """
    x = a - fa * (b - a) / (fb - fa)
    for _ in range(_NEWTON_MAX):
        f, df = slope_fun(x)
        if f == 0.0:
            return float(x)
        if (f > 0) == (fa > 0):
            a, fa = x, f
        else:
            b, fb = x, f
        step = f / df if df != 0 and math.isfinite(df) else math.inf
        if abs(step) <= _NEWTON_RTOL * abs(x):
            return float(x - step)
        x = x - step if a < x - step < b else 0.5 * (a + b)
    return _bracketed_root(fun, a, b)


def _refined_roots(fun, slope_fun, grid: np.ndarray, values: np.ndarray,
                   candidates: np.ndarray):
    """Refined roots of ``fun`` (``values`` = fun on ``grid`` from the unrefined scan).

    Each grid interval where ``values`` changes sign and one end is a
    ``candidates`` point gives one root, refined by
    :func:`_newton_root` on the exact response; a sign change with an end value
    below 1e-8 (rounding size for the scan) is first confirmed by exact end values. A
    ``candidates`` grid point where ``|values|`` has a local minimum below
    :data:`_TANGENCY_BAND` without a sign change is checked for a pair of
    roots between its neighbours (a near-tangency narrower than the grid step):
    ``fun`` is extremised there and, if it changes sign, both roots are refined.
    """
    positive = values > 0
    flips = positive[:-1] != positive[1:]
    roots = []
    for i in np.flatnonzero(flips & (candidates[:-1] | candidates[1:])):
        a, b, fa, fb = grid[i], grid[i + 1], values[i], values[i + 1]
        if min(abs(fa), abs(fb)) < _SCAN_NOISE:
            fa, fb = fun(a), fun(b)
            if fa * fb > 0:
                continue
            if fa == 0.0:
                roots.append(float(a))
                continue
        if (r := _newton_root(fun, slope_fun, a, b, fa, fb)) is not None:
            roots.append(r)
    mag = np.abs(values)
    dip = np.zeros(grid.size, dtype=bool)
    dip[1:-1] = ((mag[1:-1] <= mag[:-2]) & (mag[1:-1] <= mag[2:]) & ~flips[:-1] & ~flips[1:]
                 & (mag[1:-1] < _TANGENCY_BAND))
    for i in np.flatnonzero(dip & candidates):
        sign = 1.0 if positive[i] else -1.0
        res = scipy.optimize.minimize_scalar(lambda w, sign=sign: sign * fun(w), method="bounded",
                                             bounds=(grid[i - 1], grid[i + 1]),
                                             options={"xatol": 1e-12 * grid[i]})
        if res.fun < 0:
            roots += [r for r in (_bracketed_root(fun, grid[i - 1], res.x),
                                  _bracketed_root(fun, res.x, grid[i + 1])) if r is not None]
    return roots


def _crossings(resp: SisoResponse, grid: np.ndarray, Lw: np.ndarray) -> list[Crossing]:
    """Gain and phase crossings refined on the exact response; phase crossings with
    ``|L|`` below :data:`MAGNITUDE_FLOOR` are dropped as numerically meaningless."""
    mag = np.abs(Lw)

    def log_mag(w):
        return math.log(abs(resp.at(w)))

    def log_mag_slope(w):
        value, slope = resp.with_slope(w)
        return math.log(abs(value)), (slope / value).real

    gains = _refined_roots(log_mag, log_mag_slope, grid, np.log(mag),
                           np.ones(grid.size, dtype=bool))
    out = [_crossing("gain", w, resp.at(w)) for w in gains]

    def sin_phase(w):
        value = resp.at(w)
        return value.imag / abs(value) if value != 0 else 0.0

    def sin_phase_slope(w):
        value, slope = resp.with_slope(w)
        if value == 0:
            return 0.0, 0.0
        return value.imag / abs(value), value.real / abs(value) * (slope / value).imag

    with np.errstate(invalid="ignore", divide="ignore"):
        sines = np.where(mag > 0, Lw.imag / np.where(mag > 0, mag, 1.0), 0.0)
    meaningful = mag >= MAGNITUDE_FLOOR
    for w in _refined_roots(sin_phase, sin_phase_slope, grid, sines,
                            (Lw.real < 0) & meaningful):
        value = resp.at(w)
        if (value.real < 0 and abs(value.imag) <= 1e-6 * abs(value)  # not a jω pole or 0°
                and abs(value) >= MAGNITUDE_FLOOR):
            out.append(_crossing("phase", w, value))
    # The Nyquist curve also meets the real axis at ω = 0 (no pole there) and ω = ∞.
    if not resp.pole_at_origin and resp.at(0.0).real < 0:
        out.append(_crossing("phase", 0.0, resp.at(0.0).real))
    if resp.feedthrough < 0 and abs(resp.feedthrough) >= MAGNITUDE_FLOOR:
        out.append(_crossing("phase", math.inf, resp.feedthrough))
    return sorted(out, key=lambda c: (c.freq_rad_s, c.kind))


def _peak(resp: SisoResponse, h, dh, grid: np.ndarray, Lw: np.ndarray) -> Peak:
    """Refined maximum over ω of ``|h(L(jω))|``, started from the grid's local maxima.

    ``dh`` is the derivative of ``h`` in L. A grid maximum with neighbours
    ``lo < ω_i < hi`` is refined by Brent's method on the exact slope
    ``d|h|/dω = Re(conj(h) h'(L) dL/dω)/|h|`` (to 1e-10 relative in ω) when the
    slope changes sign over ``[lo, hi]``, else by bounded scalar maximisation.
    """
    values = np.abs(h(Lw))
    padded = np.concatenate(([-np.inf], values, [-np.inf]))
    local = np.flatnonzero((values >= padded[:-2]) & (values >= padded[2:]))
    w_max = float(grid[np.argmax(values)])
    best = Peak(float(abs(h(resp.at(w_max)))), w_max)

    def slope(w):
        value, d_value = resp.with_slope(w)
        hv = h(value)
        return (np.conj(hv) * dh(value) * d_value).real / abs(hv)

    for i in local[values[local] >= _PEAK_CANDIDATE_RATIO * best.value]:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        if lo < hi and slope(lo) > 0 > slope(hi):
            w = scipy.optimize.brentq(slope, lo, hi, xtol=1e-10 * grid[i], rtol=1e-12)
            peak = float(abs(h(resp.at(w))))
        else:
            res = scipy.optimize.minimize_scalar(lambda w: -abs(h(resp.at(w))), bounds=(lo, hi),
                                                 method="bounded",
                                                 options={"xatol": 1e-10 * grid[i]})
            w, peak = float(res.x), float(-res.fun)
        if peak > best.value:
            best = Peak(peak, float(w))
    return best


def loop_margins(L, omega=None, *, n_rigid: int = 0, skew: float = 0.0,
                 allow_unstable: bool = False, n_grid: int = 2000) -> LoopMargins:
    """All crossings, delay margin, Ms, Mt and disk margin of the SISO loop ``L``.

    Parameters
    ----------
    L : control.StateSpace or (A, B, C, D), SISO loop transfer (negative feedback).
    omega : frequency grid (rad/s) to scan instead of the default
        :meth:`SisoResponse.default_grid` (``n_grid`` log points plus points around
        every lightly damped open-loop pole, zero and closed-loop pole).
    n_rigid : closed-loop eigenvalues at the origin to discount (free-floating plants).
    skew : disk-margin skew σ (0: balanced, 1: S-based, -1: T-based).
    allow_unstable : return the margins of an unstable loop (``stable=False``)
        instead of raising :class:`UnstableLoopError`.

    Crossings are found as sign changes on the grid and refined; two crossings
    closer than one grid step would be missed, which the clustered grid prevents
    around lightly damped roots.
    """
    if n_rigid < 0:
        raise ValueError(f"n_rigid must be >= 0, got {n_rigid}")
    A, B, C, D = siso_abcd(L, "loop_margins")
    A_cl = closed_loop_matrix(A, B, C, D)
    cl_poles = flexible_eigenvalues(np.linalg.eigvals(A_cl), n_rigid, A_cl)
    abscissa = float(np.max(cl_poles.real, initial=-np.inf))
    stable = abscissa < 0
    if not (stable or allow_unstable):
        worst = cl_poles[np.argmax(cl_poles.real)]
        raise UnstableLoopError(
            f"the closed loop feedback(L, 1) is unstable: eigenvalue {worst:.6g} (1/s) has a "
            f"non-negative real part; pass allow_unstable=True to get the crossings anyway")
    resp = SisoResponse((A, B, C, D))
    if omega is None:
        grid = resp.default_grid(cl_poles, n_log=n_grid)
    else:
        grid = np.unique(np.asarray(omega, dtype=float))
        grid = grid[grid > 0]
    Lw = resp.scan(grid)
    shift = (skew - 1) / 2
    def sensitivity_slope(v):
        return -1 / (1 + v) ** 2

    disk_peak = _peak(resp, lambda v: 1 / (1 + v) + shift, sensitivity_slope, grid, Lw)
    disk = DiskMargin.from_alpha(1 / disk_peak.value if stable else 0.0, skew,
                                 disk_peak.freq_rad_s)
    return LoopMargins(
        stable=bool(stable), closed_loop_abscissa=abscissa,
        crossings=tuple(_crossings(resp, grid, Lw)),
        ms=_peak(resp, lambda v: 1 / (1 + v), sensitivity_slope, grid, Lw),
        mt=_peak(resp, lambda v: v / (1 + v), lambda v: 1 / (1 + v) ** 2, grid, Lw),
        disk=disk, n_grid=int(grid.size))


def loop_at_a_time_margins(L, omega=None, **kwargs) -> dict[str, LoopMargins]:
    """Margins of each channel of a square MIMO loop, broken one at a time.

    For channel i the loop transfer is the one seen at input i with every other
    channel closed by unity negative feedback. Keys are the input names of a
    control.StateSpace (``u[i]`` for a tuple). Keyword arguments go to
    :func:`loop_margins`.
    """
    A, B, C, D = abcd(L)
    n_out, n_in = D.shape
    if n_out != n_in:
        raise ValueError(f"loop_at_a_time_margins needs a square loop; got {n_out} output(s) "
                         f"x {n_in} input(s)")
    names = (list(L.input_labels) if isinstance(L, control.StateSpace)
             else [f"u[{i}]" for i in range(n_in)])
    out = {}
    for i, name in enumerate(names):
        others = np.eye(n_in)
        others[i, i] = 0.0
        M = np.linalg.solve(np.eye(n_in) + others @ D, np.eye(n_in))
        loop_i = (A - B @ M @ others @ C, B @ M[:, [i]],
                  C[[i]] - D[[i]] @ M @ others @ C, D[[i]] @ M[:, [i]])
        out[name] = loop_margins(loop_i, omega, **kwargs)
    return out
