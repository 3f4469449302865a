"""Classical, delay and disk margins of feedback loops from a refined dense grid.

Convention: ``L`` is the loop transfer of a negative-feedback loop, the closed
loop is ``feedback(L, 1)``, ``S = 1/(1 + L)`` and ``T = L/(1 + L)``.

:func:`loop_margins` evaluates ``L(jω)`` with :class:`design.freqresp.SisoResponse`
on a grid that resolves every lightly damped pole and zero, reports every gain
crossover (``|L| = 1``) and every phase crossover (``∠L = -180° mod 360°``),
each refined by safeguarded Newton steps, first on the unrefined block-form
response (O(n) per frequency) and then on the exact one (iteratively refined
against the original matrices; mostly one step from there), to 1e-12 relative
in frequency or better (phase crossings where ``|L|`` is below :data:`MAGNITUDE_FLOOR` are
dropped as numerically meaningless), and the peaks of ``|S|``, ``|T|`` and of
the disk-margin function ``|S + (σ - 1)/2|`` (Seiler, Packard & Gahinet, "An
introduction to disk margins", IEEE CSM 2020), refined by Newton steps on their
exact slope. All crossings and peaks are refined together, one batched response
evaluation (:meth:`design.freqresp.SisoResponse.with_slope` on an array) per
Newton step. Stability is decided from the eigenvalues of the closed-loop state
matrix, never from the grid.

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

from arcsec.design.freqresp import SisoResponse, zoomed_maxima
from arcsec.design.locus import closed_loop_matrix
from arcsec.design.lti import abcd, flexible_eigenvalues, siso_abcd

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
#: Relative step at which the first Newton pass, on the unrefined values (about 1e-10
#: relative), stops at the latest: the exact pass then converges in one step from there.
_ROUGH_RTOL = 1e-9
#: Newton refinement of the extrema of tangency dips and of the peaks: relative step at
#: convergence (the tolerances of the bounded searches they replace; the error is far below).
_EXTREMUM_RTOL = 1e-12
_PEAK_RTOL = 1e-10
#: Zoom levels of the fallback extremum search (:func:`_zoomed_extrema`): each narrows a
#: bracket 16-fold, so 8 leave 2.3e-10 of it (about 1e-12 of ω on the default grid).
_ZOOM_LEVELS_FALLBACK = 8
#: The last zoom levels, on the exact response (the first ones zoom on the scan).
_ZOOM_LEVELS_REFINED = 3
#: Newton refinement of crossings: converged when the predicted relative error of the
#: next point (quadratic convergence, from the curvature) is below this.
_NEWTON_PREDICTED = 1e-16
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

    The margin properties that do not apply to the kind are NaN.

    Attributes
    ----------
    kind : str
        ``"gain"`` or ``"phase"``.
    freq_rad_s : float
        Crossing frequency (rad/s); 0 or inf for the real-axis ends of the Nyquist curve.
    magnitude : float
        ``|L(jω)|`` (ratio, dimensionless).
    phase_deg : float
        ``∠L(jω)`` in [-180°, 180°) (degrees).
    """

    kind: str
    freq_rad_s: float
    magnitude: float
    phase_deg: float

    @property
    def freq_hz(self) -> float:
        """Crossing frequency (Hz)."""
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
        """:attr:`gain_margin` in dB (phase crossovers only)."""
        return _db(self.gain_margin) if self.kind == "phase" else math.nan

    def to_dict(self) -> dict:
        """JSON-friendly row: ``kind`` and every column of :meth:`LoopMargins.table` as floats.

        Returns
        -------
        dict
            ``{"kind": str, "freq_rad_s": rad/s, "freq_hz": Hz, "magnitude": ratio,
            "phase_deg": deg, "phase_margin_deg": deg, "delay_margin_s": s,
            "gain_margin": ratio, "gain_margin_db": dB}``.
        """
        return {"kind": self.kind} | {name: float(getattr(self, name))
                                      for name in _CROSSING_COLUMNS[1:]}


@dataclass(frozen=True)
class Peak:
    """Peak ``value`` of a closed-loop gain (absolute ratio) at ``freq_rad_s``.

    Attributes
    ----------
    value : float
        Peak gain (absolute ratio, dimensionless).
    freq_rad_s : float
        Frequency of the peak (rad/s).
    """

    value: float
    freq_rad_s: float

    @property
    def freq_hz(self) -> float:
        """Frequency of the peak (Hz)."""
        return _hz(self.freq_rad_s)

    @property
    def value_db(self) -> float:
        """Peak gain (dB)."""
        return _db(self.value)

    def to_dict(self) -> dict:
        """JSON-friendly summary.

        Returns
        -------
        dict
            ``{"value": ratio, "value_db": dB, "freq_rad_s": rad/s, "freq_hz": Hz}``.
        """
        return {"value": float(self.value), "value_db": self.value_db,
                "freq_rad_s": float(self.freq_rad_s), "freq_hz": self.freq_hz}


@dataclass(frozen=True)
class DiskMargin:
    """SISO disk margin ``alpha = 1/max_ω |S + (σ - 1)/2|`` for skew σ.

    The loop stays stable for every multiplicative perturbation
    ``(1 + (1-σ)/2 δ)/(1 - (1+σ)/2 δ)`` with |δ| < alpha. The gain and phase
    margins are where that disk meets the real axis and the unit circle.

    Attributes
    ----------
    alpha : float
        Disk size (dimensionless); 0 for an unstable closed loop.
    skew : float
        Skew σ (dimensionless; 0 balanced, 1 S-based, -1 T-based).
    freq_rad_s : float
        Frequency of the peak of ``|S + (σ - 1)/2|`` (rad/s).
    gain_margin_lower, gain_margin_upper : float
        Gain margin interval (ratios, dimensionless); the upper end may be inf.
    phase_margin_deg : float
        Disk phase margin (degrees).
    """

    alpha: float
    skew: float
    freq_rad_s: float
    gain_margin_lower: float
    gain_margin_upper: float
    phase_margin_deg: float

    @classmethod
    def from_alpha(cls, alpha: float, skew: float, freq_rad_s: float) -> DiskMargin:
        """Gain and phase margins of the disk of size ``alpha`` and skew ``skew``.

        Parameters
        ----------
        alpha : float
            Disk size (dimensionless).
        skew : float
            Skew σ (dimensionless).
        freq_rad_s : float
            Frequency of the disk-margin peak (rad/s).

        Returns
        -------
        DiskMargin
            The margin with its gain interval (ratios) and phase margin (degrees).
        """
        lower = (1 - alpha * (1 - skew) / 2) / (1 + alpha * (1 + skew) / 2)
        upper_den = 1 - alpha * (1 + skew) / 2
        upper = (1 + alpha * (1 - skew) / 2) / upper_den if upper_den > 0 else math.inf
        cos_pm = lower if math.isinf(upper) else (1 + lower * upper) / (lower + upper)
        pm = math.degrees(math.acos(min(1.0, max(-1.0, cos_pm))))
        return cls(float(alpha), float(skew), float(freq_rad_s), float(lower), float(upper), pm)

    @property
    def freq_hz(self) -> float:
        """Frequency of the disk-margin peak (Hz)."""
        return _hz(self.freq_rad_s)

    @property
    def gain_margin_db(self) -> tuple[float, float]:
        """The gain margin interval in dB."""
        return _db(self.gain_margin_lower), _db(self.gain_margin_upper)

    def to_dict(self) -> dict:
        """JSON-friendly summary: the fields, ``freq_hz`` (Hz) and the gain interval in dB.

        Returns
        -------
        dict
            Keys ``alpha``, ``skew``, ``freq_rad_s`` (rad/s), ``freq_hz`` (Hz),
            ``gain_margin_lower``/``_upper`` (ratios), ``gain_margin_lower_db``/``_upper_db``
            (dB) and ``phase_margin_deg`` (degrees).
        """
        lo_db, hi_db = self.gain_margin_db
        return {"alpha": self.alpha, "skew": self.skew, "freq_rad_s": self.freq_rad_s,
                "freq_hz": self.freq_hz, "gain_margin_lower": self.gain_margin_lower,
                "gain_margin_upper": self.gain_margin_upper, "gain_margin_lower_db": lo_db,
                "gain_margin_upper_db": hi_db, "phase_margin_deg": self.phase_margin_deg}


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one SISO loop; see :func:`loop_margins`.

    All infinite values are float('inf').

    Attributes
    ----------
    stable : bool
        Whether the closed-loop eigenvalues (rigid modes discounted) are all in the open
        left half-plane.
    closed_loop_abscissa : float
        Largest real part of those eigenvalues (1/s).
    crossings : tuple of Crossing
        Every gain and phase crossover, sorted by frequency (rad/s).
    ms, mt : Peak
        Peaks of ``|S|`` and ``|T|`` (ratios) and their frequencies (rad/s).
    disk : DiskMargin
        Disk margin for the requested skew.
    n_grid : int
        Number of grid frequencies scanned.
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
        """The gain crossovers (|L| = 1), by frequency."""
        return tuple(c for c in self.crossings if c.kind == "gain")

    @property
    def phase_crossings(self) -> tuple[Crossing, ...]:
        """The phase crossovers (∠L = -180°), by frequency."""
        return tuple(c for c in self.crossings if c.kind == "phase")

    @property
    def gain_margin(self) -> float:
        """Smallest gain factor above 1 that destabilises the loop (ratio; inf if none)."""
        return min((c.gain_margin for c in self.phase_crossings if c.gain_margin > 1),
                   default=math.inf)

    @property
    def gain_margin_db(self) -> float:
        """:attr:`gain_margin` in dB."""
        return _db(self.gain_margin)

    @property
    def lower_gain_margin(self) -> float:
        """Largest destabilising gain factor below 1 (ratio; 0 if none)."""
        return max((c.gain_margin for c in self.phase_crossings if c.gain_margin < 1),
                   default=0.0)

    @property
    def lower_gain_margin_db(self) -> float:
        """:attr:`lower_gain_margin` in dB (-inf if none)."""
        return _db(self.lower_gain_margin)

    @property
    def phase_margin_deg(self) -> float:
        """Crossover phase margin of smallest magnitude (degrees; inf if |L| never crosses 1)."""
        return min((c.phase_margin_deg for c in self.gain_crossings), key=abs, default=math.inf)

    @property
    def delay_margin_s(self) -> float:
        """Smallest destabilising loop delay (s; inf without gain crossover, 0 if unstable)."""
        if not self.stable:
            return 0.0
        return min((c.delay_margin_s for c in self.gain_crossings), default=math.inf)

    def table(self) -> pd.DataFrame:
        """All crossings sorted by frequency, one row each (columns of Crossing.to_dict).

        Returns
        -------
        pandas.DataFrame
            One row per crossing; columns as :meth:`Crossing.to_dict` (rad/s, Hz, deg, s,
            ratio, dB).
        """
        return pd.DataFrame([c.to_dict() for c in self.crossings], columns=_CROSSING_COLUMNS)

    def to_dict(self) -> dict:
        """JSON-friendly summary: Python floats/bools/lists only (inf stays float('inf')).

        Returns
        -------
        dict
            The fields and margin properties (ratios, dB, degrees, s, 1/s), with ``ms``,
            ``mt``, ``disk`` and each crossing as their own ``to_dict``.
        """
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


def _scalar(fun_slope, kind: int):
    """The value part of a vectorised ``fun_slope(w, kind)`` as a function of one ω."""
    return lambda w: float(fun_slope(np.array([w]), np.array([kind]))[0][0])


def _newton_roots(fun, a, b, fa, fb, kind, rtol=_NEWTON_RTOL, start=None) -> np.ndarray:
    """Roots of ``f`` in the brackets [a_i, b_i] (``fa``, ``fb`` its values, opposite signs).

    ``fun(w, kind)`` maps arrays of ω and of function labels to the arrays ``(f,
    df/dω, d²f/dω²)`` (the last NaN where unknown); all brackets (label ``kind[i]``)
    are refined together, each by Newton steps on the values ``fun`` gives, kept
    inside its shrinking bracket (bisection when a step leaves it), from ``start[i]``
    where that is inside the bracket, else from the secant point of the bracket. A
    bracket has converged when its step is below ``rtol`` relative (per
    bracket or one for all; quadratic convergence: the error is far below it), or,
    where ``d²f`` is known and the step is below 1e-7 relative (the quadratic regime),
    when the Newton error estimate ``|d²f / (2 df)| step²`` of the new point is below
    :data:`_NEWTON_PREDICTED` relative. Brackets not converged after
    :data:`_NEWTON_MAX` steps fall back to Brent's method on the end values, and
    give no root (NaN) when those do not change sign (a grid sign change of rounding
    size). Returns one entry per bracket.
    """
    a, b, fa, fb = (np.array(v, dtype=float) for v in (a, b, fa, fb))
    rtol = np.broadcast_to(rtol, a.shape)
    x = a - fa * (b - a) / (fb - fa)
    if start is not None:
        x = np.where((a < start) & (start < b), start, x)  # also NaN: the secant point
    roots = np.full(a.size, np.nan)
    todo = np.arange(a.size)
    for _ in range(_NEWTON_MAX):
        if not todo.size:
            break
        xt = x[todo]
        f, df, d2f = fun(xt, kind[todo])
        zero = f == 0.0
        roots[todo[zero]] = xt[zero]
        low = (f > 0) == (fa[todo] > 0)
        a[todo[low]], fa[todo[low]] = xt[low], f[low]
        b[todo[~low]], fb[todo[~low]] = xt[~low], f[~low]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where((df != 0) & np.isfinite(df), f / df, np.inf)
            predicted = np.abs(0.5 * d2f / df) * step ** 2
        new = xt - step
        done = ((np.abs(step) <= rtol[todo] * np.abs(xt))
                | ((np.abs(step) <= 1e-7 * np.abs(xt))
                   & (predicted <= _NEWTON_PREDICTED * np.abs(xt)))) & ~zero
        roots[todo[done]] = new[done]
        inside = (a[todo] < new) & (new < b[todo])
        x[todo] = np.where(inside, new, 0.5 * (a[todo] + b[todo]))
        todo = todo[~(zero | done)]
    for i in todo:
        r = _bracketed_root(_scalar(fun, kind[i]), a[i], b[i])
        roots[i] = np.nan if r is None else r
    return roots


def _sign_changes(grid: np.ndarray, values: np.ndarray, candidates: np.ndarray):
    """Grid brackets of roots and tangency dips of one function sampled on ``grid``.

    Returns ``(i, dips)``: the grid intervals ``[i, i + 1]`` where ``values``
    changes sign and one end is a ``candidates`` point, and the ``candidates`` grid
    points where ``|values|`` has a local minimum below :data:`_TANGENCY_BAND`
    without a sign change on either side (a pair of roots may hide between its
    neighbours, a near-tangency narrower than the grid step).
    """
    positive = values > 0
    flips = positive[:-1] != positive[1:]
    mag = np.abs(values)
    dip = np.zeros(grid.size, dtype=bool)
    dip[1:-1] = ((mag[1:-1] <= mag[:-2]) & (mag[1:-1] <= mag[2:]) & ~flips[:-1] & ~flips[1:]
                 & (mag[1:-1] < _TANGENCY_BAND))
    return (np.flatnonzero(flips & (candidates[:-1] | candidates[1:])),
            np.flatnonzero(dip & candidates))


def _distinct_neighbours(values: np.ndarray, i: int) -> tuple[int, int]:
    """The nearest grid indices below and above ``i`` (clamped to the grid) whose
    ``values`` differ from ``values[i]`` by more than the scan's rounding
    (:data:`_SCAN_NOISE` relative): points of a tight cluster that the scan cannot
    order do not bound a peak."""
    lo, hi = max(i - 1, 0), min(i + 1, values.size - 1)
    while lo > 0 and abs(values[lo] - values[i]) <= _SCAN_NOISE * values[i]:
        lo -= 1
    while hi < values.size - 1 and abs(values[hi] - values[i]) <= _SCAN_NOISE * values[i]:
        hi += 1
    return lo, hi


class _LoopFunctions:
    """The functions of ω whose roots :func:`loop_margins` refines, by integer label.

    Label 0: ``log|L|`` (gain crossings); 1: ``sin∠L`` (phase crossings); 2 and 3:
    the slopes of those (extrema of tangency dips); ``4 + k``: the slope of
    ``log|h_k(L)|`` for the k-th ``(h, dh, d2h)`` of ``gains`` (peaks). Calling with
    arrays of ω and labels gives the exact values and their ω-derivatives from one
    batched :meth:`design.freqresp.SisoResponse.with_slope` (with ``exact=False``, of
    :meth:`~design.freqresp.SisoResponse.scan_with_slope`: the unrefined values), using
    ``(log L)' = L'/L`` and ``(log L)'' = L''/L - (L'/L)²``.
    """

    def __init__(self, resp: SisoResponse, gains, exact: bool = True):
        self.resp = resp
        self.gains = gains
        self._slopes = resp.with_slope if exact else resp.scan_with_slope

    def __call__(self, w: np.ndarray, label: np.ndarray):
        """``(f, df/dω, d²f/dω²)`` of function ``label[i]`` at ``w[i]`` (the last NaN
        for labels 2 and up)."""
        return self.evaluate(w, label)[:3]

    def evaluate(self, w: np.ndarray, label: np.ndarray):
        """``(f, df/dω, d²f/dω², L)``, as :meth:`__call__`, with ``L(jω)`` (exact, or the
        unrefined block-form value with ``exact=False``)."""
        value, d1, d2 = self._slopes(w, second=True)
        # The derivatives of log|L| and sin∠L (labels 0-3), for every point at once.
        size = np.abs(value)
        nonzero = size > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            r1 = d1 / value
            r2 = d2 / value - r1 * r1
            size_1 = np.where(nonzero, size, 1.0)
            cos, sin = value.real / size_1, value.imag / size_1
            log_mag = np.log(size)
        sine = [np.where(nonzero, v, 0.0) for v in
                (sin, cos * r1.imag, cos * r2.imag - sin * r1.imag ** 2)]
        chain = [log_mag, r1.real, r2.real, np.full(w.size, np.nan)]
        f = np.choose(np.minimum(label, 4), [chain[0], sine[0], chain[1], sine[1], chain[3]])
        df = np.choose(np.minimum(label, 4), [chain[1], sine[1], chain[2], sine[2], chain[3]])
        d2f = np.choose(np.minimum(label, 2), [chain[2], sine[2], chain[3]])
        for k, (h, dh, d2h) in enumerate(self.gains):
            sel = label == 4 + k
            if sel.any():
                v, v1, v2 = value[sel], d1[sel], d2[sel]
                hv = h(v)
                q1 = dh(v) * v1 / hv
                f[sel] = q1.real
                df[sel] = ((d2h(v) * v1 ** 2 + dh(v) * v2) / hv - q1 ** 2).real
        return f, df, d2f, value

    @staticmethod
    def value(label: int, v: np.ndarray) -> np.ndarray:
        """Function 0 (``log|L|``) or 1 (``sin∠L``) from exact values ``v`` of L."""
        size = np.abs(v)
        if label == 0:
            with np.errstate(divide="ignore"):
                return np.log(size)
        return np.where(size > 0, v.imag / np.where(size > 0, size, 1.0), 0.0)


def _zoomed_extrema(resp: SisoResponse, lo: np.ndarray, hi: np.ndarray, value) -> np.ndarray:
    """Frequencies (rad/s) maximising ``value(j, L)`` in each bracket ``[lo_j, hi_j]``.

    ``value(j, L)`` maps values ``L(jω)`` of bracket ``j`` to reals. Batched zooming
    (:func:`design.freqresp.zoomed_maxima`), to ``16**-`` :data:`_ZOOM_LEVELS_FALLBACK` of
    each bracket: the fallback where Newton on the slope has no bracket (a slope at
    noise level, a flat top, or a dip and a peak between two grid points). The first
    levels zoom on the unrefined scan (O(n) per point), the last
    :data:`_ZOOM_LEVELS_REFINED` on the exact response: where the two differ the scan
    can only pick a point whose exact value is within twice the scan's error (about
    1e-10 relative, 1e-8 beside a pole) of the best, and on the wide brackets of the
    first levels the values it compares differ far more than that.
    """
    if lo.size == 0:
        return np.zeros(0)

    def values_on(response):
        def values_at(grid):
            L = response(grid.ravel()).reshape(grid.shape)
            return np.vstack([value(j, L[j]) for j in range(grid.shape[0])])
        return values_at

    coarse = _ZOOM_LEVELS_FALLBACK - _ZOOM_LEVELS_REFINED
    w = zoomed_maxima(values_on(resp.scan), np.column_stack((lo, hi)), levels=coarse)
    half = (hi - lo) / (2 * 16 ** coarse)  # the bracket the next level searches, at most
    return zoomed_maxima(values_on(resp), np.column_stack((np.maximum(lo, w - half),
                                                          np.minimum(hi, w + half))),
                         levels=_ZOOM_LEVELS_REFINED)


def _refine(resp: SisoResponse, grid: np.ndarray, Lw: np.ndarray, gains):
    """Every crossing and the peak of each of ``gains``, all refined together.

    Crossings (:func:`_sign_changes` of ``log|L|`` and of ``sin∠L`` where ``Re L < 0``
    and ``|L| >= MAGNITUDE_FLOOR`` on the scan ``Lw``) are refined by
    :func:`_newton_roots` on the exact response; a sign change with an end value
    below 1e-8 (rounding size for the scan) is first confirmed by exact end values.
    A tangency dip is extremised (Newton on the slope of its function where that
    changes sign between the dip's neighbours and Newton finds a root, else batched
    zooming on the exact response, :func:`_zoomed_extrema`) and, if the function changes
    sign there, both roots are refined.
    The peak of ``|h(L(jω))|`` for each ``(h, dh, d2h)`` of ``gains`` (``dh``, ``d2h``
    the derivatives of ``h`` in L) starts from the grid's local maxima within
    :data:`_PEAK_CANDIDATE_RATIO` of the maximum: a grid maximum with neighbours
    ``lo < ω_i < hi`` (the nearest with scan values distinguishable from its own,
    :func:`_distinct_neighbours`) is refined at the root of the exact slope of ``log|h|`` when it
    changes sign over ``[lo, hi]`` and Newton finds that root, else by
    :func:`_zoomed_extrema` (all such peaks in one batched search). The roots of
    crossings, dips and peaks share every batched evaluation (:class:`_LoopFunctions`).

    Returns ``(crossings, peaks)``: the gain and phase crossings as
    ``(kind, ω, L(jω))`` and one :class:`Peak` per gain.
    """
    fun = _LoopFunctions(resp, gains)
    mag = np.abs(Lw)
    with np.errstate(invalid="ignore", divide="ignore"):
        sines = np.where(mag > 0, Lw.imag / np.where(mag > 0, mag, 1.0), 0.0)
        problems = [(np.log(mag), np.ones(grid.size, dtype=bool)),
                    (sines, (Lw.real < 0) & (mag >= MAGNITUDE_FLOOR))]
    brackets, dips = zip(*(_sign_changes(grid, v, c) for v, c in problems), strict=True)
    kind = np.concatenate([np.full(i.size, k) for k, i in enumerate(brackets)])
    fa = np.concatenate([problems[k][0][i] for k, i in enumerate(brackets)])
    fb = np.concatenate([problems[k][0][i + 1] for k, i in enumerate(brackets)])
    a, b = grid[np.concatenate(brackets)], grid[np.concatenate(brackets) + 1]
    d_kind = np.concatenate([np.full(d.size, k) for k, d in enumerate(dips)])
    sign = np.concatenate([np.where(problems[k][0][d] > 0, 1.0, -1.0) for k, d in enumerate(dips)])
    dips = np.concatenate(dips)
    d_lo, d_hi = grid[dips - 1], grid[dips + 1]
    # Peak candidates: local maxima near the grid maximum (filtered on the exact maximum).
    h_grid = [np.abs(h(Lw)) for h, _, _ in gains]
    w_max = np.array([grid[np.argmax(v)] for v in h_grid])
    which, at = [], []
    for k, values in enumerate(h_grid):
        padded = np.concatenate(([-np.inf], values, [-np.inf]))
        local = np.flatnonzero((values >= padded[:-2]) & (values >= padded[2:]))
        local = local[values[local] >= _PEAK_CANDIDATE_RATIO * 0.999 * values.max()]  # superset
        which.append(np.full(local.size, k))
        at.append(local)
    which, at = np.concatenate(which), np.concatenate(at)
    bounds = [_distinct_neighbours(h_grid[k], i) for k, i in zip(which, at, strict=True)]
    p_lo, p_hi = (grid[np.array(v, dtype=int)] for v in (zip(*bounds, strict=True)
                                                          if bounds else ([], [])))

    # One exact evaluation: noisy bracket ends, dip neighbours, peak neighbours, maxima.
    noisy = np.flatnonzero(np.minimum(np.abs(fa), np.abs(fb)) < _SCAN_NOISE)
    w1 = np.concatenate((a[noisy], b[noisy], d_lo, d_hi, p_lo, p_hi, w_max))
    l1 = np.concatenate((kind[noisy], kind[noisy], d_kind, d_kind, which + 4, which + 4,
                         np.zeros(w_max.size, dtype=int)))
    f1, s1, _, L1 = fun.evaluate(w1, l1)
    ends = np.cumsum([2 * noisy.size, 2 * dips.size, 2 * at.size])
    f_noisy, f_dip, s_peak, _ = np.split(f1, ends)
    s_dip = np.split(s1, ends)[1]
    fa[noisy], fb[noisy] = np.split(f_noisy, 2)
    (f_lo, f_hi), (s_lo, s_hi) = np.split(f_dip, 2), np.split(s_dip, 2)
    ps_lo, ps_hi = np.split(s_peak, 2)
    best = [Peak(float(abs(g[0](v))), float(w))
            for g, w, v in zip(gains, w_max, L1[ends[-1]:], strict=True)]
    cand = np.array([abs(h_grid[k][i]) >= _PEAK_CANDIDATE_RATIO * best[k].value
                     for k, i in zip(which, at, strict=True)], dtype=bool)
    at_a = np.zeros(a.size, dtype=bool)
    at_a[noisy] = fa[noisy] == 0.0
    keep = np.ones(a.size, dtype=bool)
    keep[noisy] = ~((fa[noisy] * fb[noisy] > 0) | at_a[noisy])
    valley = (sign * s_lo < 0) & (sign * s_hi > 0)
    brk = cand & (p_lo < p_hi) & (ps_lo > 0) & (ps_hi < 0)

    # One batched Newton iteration over crossings, dip extrema and peaks: first on the
    # unrefined block-form values (O(n) per point), then, from there, on the exact ones,
    # which then mostly converge in one step.
    n_cross, n_valley = int(keep.sum()), int(valley.sum())
    problem = [np.concatenate(v) for v in (
        (a[keep], d_lo[valley], p_lo[brk]), (b[keep], d_hi[valley], p_hi[brk]),
        (fa[keep], s_lo[valley], ps_lo[brk]), (fb[keep], s_hi[valley], ps_hi[brk]),
        (kind[keep], d_kind[valley] + 2, which[brk] + 4))]
    rtol = np.repeat([_NEWTON_RTOL, _EXTREMUM_RTOL, _PEAK_RTOL], [n_cross, n_valley, brk.sum()])
    rough = _newton_roots(_LoopFunctions(resp, gains, exact=False), *problem,
                          rtol=np.maximum(rtol, _ROUGH_RTOL))
    roots = _newton_roots(fun, *problem, rtol=rtol, start=rough)
    w_cross, w_valley, w_brk = np.split(roots, [n_cross, n_cross + n_valley])
    k_cross = kind[keep]
    w_ext = np.empty(dips.size)
    w_ext[valley] = w_valley
    slow = np.flatnonzero(np.isnan(w_ext) | ~valley)  # unbracketed, or slope at noise level
    w_ext[slow] = _zoomed_extrema(resp, d_lo[slow], d_hi[slow], lambda j, v: -sign[slow[j]] * (
        fun.value(d_kind[slow[j]], v)))
    w_peak = np.full(at.size, np.nan)
    w_peak[brk] = w_brk
    brk &= ~np.isnan(w_peak)  # a slope at noise level gets the zooming search instead
    peak_values = np.full(at.size, -np.inf)
    slow = np.flatnonzero(cand & ~brk)
    w_peak[slow] = _zoomed_extrema(resp, p_lo[slow], p_hi[slow],
                                   lambda j, v: np.abs(gains[which[slow[j]]][0](v)))
    peak_values[slow] = [abs(gains[which[j]][0](v)) for j, v in zip(slow, resp(w_peak[slow]),
                                                                     strict=True)]

    # One exact evaluation at the roots, the dip extrema and the refined peaks.
    found = ~np.isnan(w_cross)
    w_cross, k_cross = np.concatenate((w_cross[found], a[at_a])), np.concatenate(
        (k_cross[found], kind[at_a]))
    L_all = resp(np.concatenate((w_cross, w_ext, w_peak[brk])))
    L_cross, L_ext, L_peak = np.split(L_all, [w_cross.size, w_cross.size + dips.size])
    peak_values[brk] = [abs(gains[k][0](v)) for k, v in zip(which[brk], L_peak, strict=True)]
    for k, w, peak in zip(which, w_peak, peak_values, strict=True):
        if peak > best[k].value:
            best[k] = Peak(float(peak), float(w))
    f_ext = np.array([fun.value(k, np.array([v]))[0] for k, v in zip(d_kind, L_ext,
                                                                     strict=True)])
    pair = sign * f_ext < 0
    ok_lo, ok_hi = pair & (f_lo * f_ext < 0), pair & (f_hi * f_ext < 0)
    if ok_lo.any() or ok_hi.any():  # hidden pairs of roots beside the dip extrema
        k_pair = np.concatenate((d_kind[ok_lo], d_kind[ok_hi]))
        w_pair = _newton_roots(fun, *(np.concatenate(v) for v in (
            (d_lo[ok_lo], w_ext[ok_hi]), (w_ext[ok_lo], d_hi[ok_hi]),
            (f_lo[ok_lo], f_ext[ok_hi]), (f_ext[ok_lo], f_hi[ok_hi]))), k_pair)
        found = ~np.isnan(w_pair)
        w_cross = np.concatenate((w_cross, w_pair[found]))
        k_cross = np.concatenate((k_cross, k_pair[found]))
        L_cross = np.concatenate((L_cross, resp(w_pair[found])))
    crossings = [("gain" if k == 0 else "phase", w, v)
                 for k, w, v in zip(k_cross, w_cross, L_cross, strict=True)]
    return crossings, best


def _crossings(resp: SisoResponse, refined) -> list[Crossing]:
    """:class:`Crossing` objects from the refined ``(kind, ω, L)``, by frequency; phase
    crossings with ``|L|`` below :data:`MAGNITUDE_FLOOR` are dropped as meaningless."""
    out = []
    for kind, w, value in refined:
        if kind == "gain" or (value.real < 0 and abs(value.imag) <= 1e-6 * abs(value)
                              and abs(value) >= MAGNITUDE_FLOOR):  # not a jω pole or 0°
            out.append(_crossing(kind, w, value))
    # The Nyquist curve also meets the real axis at ω = 0 (no pole there) and ω = ∞.
    if not resp.pole_at_origin and (static := resp.at(0.0).real) < 0:
        out.append(_crossing("phase", 0.0, static))
    if resp.feedthrough < 0 and abs(resp.feedthrough) >= MAGNITUDE_FLOOR:
        out.append(_crossing("phase", math.inf, resp.feedthrough))
    return sorted(out, key=lambda c: (c.freq_rad_s, c.kind))


def loop_margins(L, omega=None, *, n_rigid: int = 0, skew: float = 0.0,
                 allow_unstable: bool = False, n_grid: int = 2000) -> LoopMargins:
    """All crossings, delay margin, Ms, Mt and disk margin of the SISO loop ``L``.

    Crossings are found as sign changes on the grid and refined; two crossings
    closer than one grid step would be missed, which the clustered grid prevents
    around lightly damped roots.

    Parameters
    ----------
    L : control.StateSpace or tuple of array_like
        SISO loop transfer (negative feedback), or its ``(A, B, C, D)`` (A in 1/s).
    omega : array_like of float, optional
        Frequency grid (rad/s) to scan instead of the default
        :meth:`SisoResponse.default_grid` (``n_grid`` log points plus points around
        every lightly damped open-loop pole, zero and closed-loop pole); values <= 0
        are dropped.
    n_rigid : int, optional
        Closed-loop eigenvalues at the origin to discount (free-floating plants).
    skew : float, optional
        Disk-margin skew σ (dimensionless; 0: balanced, 1: S-based, -1: T-based).
    allow_unstable : bool, optional
        Return the margins of an unstable loop (``stable=False``, disk ``alpha = 0``)
        instead of raising :class:`UnstableLoopError`.
    n_grid : int, optional
        Logarithmic points of the default grid (ignored when ``omega`` is given).

    Returns
    -------
    LoopMargins
        Crossings (rad/s, ratios, degrees), delay margin (s), Ms, Mt and disk margin.

    Raises
    ------
    ValueError
        If ``n_rigid`` is negative, or ``L`` is not SISO.
    UnstableLoopError
        If the closed loop is not asymptotically stable and ``allow_unstable`` is False.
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

    def sensitivity_curvature(v):
        return 2 / (1 + v) ** 3

    refined, (disk_peak, ms, mt) = _refine(
        resp, grid, Lw,
        [(lambda v: 1 / (1 + v) + shift, sensitivity_slope, sensitivity_curvature),
         (lambda v: 1 / (1 + v), sensitivity_slope, sensitivity_curvature),
         (lambda v: v / (1 + v), lambda v: 1 / (1 + v) ** 2, lambda v: -2 / (1 + v) ** 3)])
    disk = DiskMargin.from_alpha(1 / disk_peak.value if stable else 0.0, skew,
                                 disk_peak.freq_rad_s)
    return LoopMargins(
        stable=bool(stable), closed_loop_abscissa=abscissa,
        crossings=tuple(_crossings(resp, refined)), ms=ms, mt=mt, disk=disk,
        n_grid=int(grid.size))


def loop_at_a_time_margins(L, omega=None, **kwargs) -> dict[str, LoopMargins]:
    """Margins of each channel of a square MIMO loop, broken one at a time.

    For channel i the loop transfer is the one seen at input i with every other
    channel closed by unity negative feedback.

    Parameters
    ----------
    L : control.StateSpace or tuple of array_like
        Square MIMO loop transfer (negative feedback), or its ``(A, B, C, D)`` (A in 1/s).
    omega : array_like of float, optional
        Frequency grid (rad/s), as :func:`loop_margins`.
    **kwargs
        Further keyword arguments of :func:`loop_margins`.

    Returns
    -------
    dict of str to LoopMargins
        Margins per channel, keyed by the input names of a control.StateSpace
        (``u[i]`` for a tuple).

    Raises
    ------
    ValueError
        If the loop is not square.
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
