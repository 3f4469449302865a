"""Pointing-error metrics: peak, RMS and windowed ECSS-E-ST-60-10C-style indices.

``e(t)`` is a pointing error in rad, sampled uniformly on ``t`` (s) over the
observation ``T = t[-1] - t[0]``; ``dt`` is the sample step and ``Dt`` the
window length (a whole number of steps). The indices are taken in the
temporal, worst-case sense over one record (no ensemble, no probability level):

* peak: ``max_t |e(t)|``. In this sense it is also the APE (absolute
  performance error, the instantaneous error) and ``ape_rad`` returns it.
* RMS: ``sqrt((1/T) int |e|^2 dt)``.
* MPE (mean performance error): ``max_W |mean_W e|`` over windows ``W``.
* RPE (relative performance error, ECSS: "the difference between the
  instantaneous performance error at a given time, and its mean value over a
  time interval containing that time"): ``max_W max_{t in W} |e(t) - mean_W e|``.
  It is the stability (jitter) index of "1 arc-sec over Dt".
* PDE (performance drift error): ``max |mean_W2 e - mean_W1 e|`` over window
  pairs whose starts are ``Ds`` apart (default ``Ds = Dt``, adjacent windows).
  The PRE (reproducibility) has the same maths across separate observations,
  so it is not a property of one record and is not computed here.

Windows slide: every window ``[t_i, t_i + Dt]`` that starts on a sample and lies
inside the record. The signal is the piecewise-linear interpolant of the
samples (what the exact FOH responses of :mod:`design.timeresponse` are
sampled from): window means are its exact time averages (trapezoid rule) and
its extremes over a window are attained at samples, so every index is exact
for that interpolant over those window positions.

For a vector error (shape (N, k), e.g. the 2-axis line of sight) ``|.|`` is
the Euclidean norm and means are vector means. Cost: O(N) from cumulative sums
and sliding max/min filters; the vector RPE adds exact O(Dt/dt) checks of the
windows that a per-axis bound cannot rule out (few for typical responses, all
of them in the worst case).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from arcsec.design.constants import RAD_PER_ARCSEC

_INDICES = ("peak", "ape", "rms", "mpe", "rpe", "pde")
_CHUNK_ELEMENTS = 4_000_000


@dataclass(frozen=True)
class PointingMetrics:
    """Pointing indices of one error signal (an axis, or the norm of a vector error).

    Stored in rad; every ``<index>_rad`` has an ``<index>_arcsec`` property.

    Attributes
    ----------
    name : str
        Name of the signal (axis name, or ``"los"`` for the vector norm).
    window_s : float
        The window Dt, s.
    drift_separation_s : float
        Separation of the two PDE windows, s.
    duration_s : float
        Observation length ``T``, s.
    peak_rad : float
        ``max_t |e(t)|`` (also the APE), rad.
    rms_rad : float
        ``sqrt((1/T) int |e|^2 dt)``, rad.
    mpe_rad : float
        Largest window mean, rad.
    rpe_rad : float
        Largest deviation from the window mean within a window, rad.
    pde_rad : float
        Largest change of the window mean over ``drift_separation_s``, rad; NaN when
        two windows that far apart do not fit in the record.
    """

    name: str
    window_s: float
    drift_separation_s: float
    duration_s: float
    peak_rad: float
    rms_rad: float
    mpe_rad: float
    rpe_rad: float
    pde_rad: float

    @property
    def ape_rad(self) -> float:
        """APE in the temporal worst-case sense: the peak |e| (rad)."""
        return self.peak_rad

    @property
    def peak_arcsec(self) -> float:
        """Peak |e|, arcsec."""
        return self.peak_rad / RAD_PER_ARCSEC

    @property
    def ape_arcsec(self) -> float:
        """APE (the peak |e|), arcsec."""
        return self.ape_rad / RAD_PER_ARCSEC

    @property
    def rms_arcsec(self) -> float:
        """RMS error, arcsec."""
        return self.rms_rad / RAD_PER_ARCSEC

    @property
    def mpe_arcsec(self) -> float:
        """Mean performance error, arcsec."""
        return self.mpe_rad / RAD_PER_ARCSEC

    @property
    def rpe_arcsec(self) -> float:
        """Relative performance error, arcsec."""
        return self.rpe_rad / RAD_PER_ARCSEC

    @property
    def pde_arcsec(self) -> float:
        """Performance drift error, arcsec (NaN when it does not fit)."""
        return self.pde_rad / RAD_PER_ARCSEC

    def to_dict(self) -> dict[str, float | str]:
        """Name, window settings and each index in rad and arcsec.

        Returns
        -------
        dict
            ``name``, ``window_s``, ``drift_separation_s``, ``duration_s`` (s) and, per
            index, ``<index>_rad`` (rad) and ``<index>_arcsec`` (arcsec), e.g. ``peak_rad``.
        """
        out: dict[str, float | str] = {
            k: v for k, v in asdict(self).items() if not k.endswith("_rad")}
        for index in _INDICES:
            out[f"{index}_rad"] = getattr(self, f"{index}_rad")
            out[f"{index}_arcsec"] = getattr(self, f"{index}_arcsec")
        return out


@dataclass(frozen=True)
class LineOfSightMetrics:
    """Per-axis metrics and those of the line-of-sight vector norm.

    Attributes
    ----------
    axes : tuple of PointingMetrics
        One entry per axis (rad).
    los : PointingMetrics
        Metrics of the Euclidean norm of the error vector, named ``"los"`` (rad).
    """

    axes: tuple[PointingMetrics, ...]
    los: PointingMetrics

    def to_dict(self) -> dict[str, dict[str, float | str]]:
        """Every axis's and the norm's :meth:`PointingMetrics.to_dict`, keyed by name.

        Returns
        -------
        dict
            ``{name: metrics dict}`` (rad and arcsec, see :meth:`PointingMetrics.to_dict`).
        """
        return {m.name: m.to_dict() for m in (*self.axes, self.los)}

    def to_dataframe(self):
        """One row per axis and one for the norm, indexed by name.

        Returns
        -------
        pandas.DataFrame
            Columns as in :meth:`PointingMetrics.to_dict` (rad, arcsec, s).
        """
        import pandas as pd

        return pd.DataFrame([m.to_dict() for m in (*self.axes, self.los)]).set_index("name")


def _samples(length_s: float, what: str, dt: float) -> int:
    """``length_s`` as a whole number of sample steps ``dt``; raises if it is not one."""
    n = int(round(length_s / dt))
    if n < 1 or abs(n * dt - length_s) > 1e-6 * dt:
        raise ValueError(f"{what} {length_s} s is not a positive multiple of the step {dt} s")
    return n


def _window_means(e: np.ndarray, w: int) -> np.ndarray:
    """Trapezoid means of ``e`` (N, k) over every window of ``w`` steps, shape (N - w, k).

    Cumulative sums of ``e - e[0]`` (so a constant signal has exact means).
    """
    dev = e - e[0]
    area = np.concatenate([np.zeros((1, e.shape[1])),
                           np.cumsum(0.5 * (dev[1:] + dev[:-1]), axis=0)])
    return (area[w:] - area[:-w]) / w + e[0]


def _box_deviation(e: np.ndarray, means: np.ndarray, w: int) -> np.ndarray:
    """Largest ``|e - mean|`` per window and axis, (N - w, k): sliding max/min filters, O(N)."""
    first = (w + 1) // 2  # filter output index whose footprint starts at sample 0
    stop = first + means.shape[0]
    hi = maximum_filter1d(e, size=w + 1, axis=0, mode="nearest")[first:stop]
    lo = minimum_filter1d(e, size=w + 1, axis=0, mode="nearest")[first:stop]
    return np.maximum(hi - means, means - lo)


def _rpe(e: np.ndarray, means: np.ndarray, w: int) -> float:
    """max over windows of ``max_t |e(t) - mean|`` (Euclidean norm over the k axes), exact.

    One axis: the box deviation itself. Several: the norm of the box deviation
    bounds each window from above; windows are checked exactly (O(w) each) in
    decreasing order of that bound until no unchecked one can beat the best.
    """
    box = _box_deviation(e, means, w)
    if e.shape[1] == 1:
        return float(np.max(box))
    bound = np.linalg.norm(box, axis=1)
    order = np.argsort(-bound, kind="stable")
    windows = sliding_window_view(e, w + 1, axis=0)  # (N - w, k, w + 1), a view
    chunk = max(1, min(256, _CHUNK_ELEMENTS // (e.shape[1] * (w + 1))))
    best = 0.0
    for s in range(0, order.size, chunk):
        idx = order[s:s + chunk]
        if bound[idx[0]] <= best:
            break
        dev = windows[idx] - means[idx, :, None]
        best = max(best, float(np.sqrt(np.max(np.sum(dev**2, axis=1)))))
    return best


def pointing_metrics(t, e, window_s: float, *, drift_separation_s: float | None = None,
                     name: str = "e") -> PointingMetrics:
    """Peak, RMS, MPE, RPE and PDE (module docstring) of the error ``e`` on ``t``.

    Parameters
    ----------
    t : array_like
        Sample times, s; shape (N,), N >= 2, uniform and increasing.
    e : array_like
        Pointing error, rad; shape (N,) for one axis or (N, k) for a vector error
        (indices of its Euclidean norm).
    window_s : float
        Window length Dt, s; a whole multiple of the step, at most the record length.
    drift_separation_s : float, optional
        Separation of the PDE windows, s (default ``window_s``); a whole multiple of the step.
    name : str, optional
        Name stored in the result.

    Returns
    -------
    PointingMetrics
        The indices, rad.

    Raises
    ------
    ValueError
        If the shapes do not match, a value is not finite, ``t`` is not uniform and
        increasing, or a window length is not a whole multiple of the step or is
        longer than the record.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    vec = e.reshape(e.shape[0], -1) if e.ndim in (1, 2) else None
    if t.ndim != 1 or t.size < 2 or vec is None or vec.shape[0] != t.size:
        raise ValueError(f"need t of shape (N,), N >= 2, and e of shape (N,) or (N, k); "
                         f"got shapes {t.shape} and {e.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(vec))):
        raise ValueError("t and e must be finite")
    duration = float(t[-1] - t[0])
    dt = duration / (t.size - 1)
    if dt <= 0 or not np.allclose(np.diff(t), dt, rtol=1e-6, atol=0):
        raise ValueError("t must be uniformly spaced and increasing")
    w = _samples(window_s, "window_s", dt)
    if w > t.size - 1:
        raise ValueError(f"window_s {window_s} s is longer than the record ({duration} s)")
    sep_s = window_s if drift_separation_s is None else drift_separation_s
    d = _samples(sep_s, "drift_separation_s", dt)

    scale = float(np.max(np.abs(vec))) or 1.0  # work on e / scale: no under- or overflow
    vec = vec / scale
    norm = np.linalg.norm(vec, axis=1)
    means = _window_means(vec, w)
    drift = np.linalg.norm(means[d:] - means[:-d], axis=1) if d < means.shape[0] else None
    return PointingMetrics(
        name=name, window_s=w * dt, drift_separation_s=d * dt, duration_s=duration,
        peak_rad=scale * float(np.max(norm)),
        rms_rad=scale * float(np.sqrt(np.trapezoid(norm**2, t) / duration)),
        mpe_rad=scale * float(np.max(np.linalg.norm(means, axis=1))),
        rpe_rad=scale * _rpe(vec, means, w),
        pde_rad=scale * float(np.max(drift)) if drift is not None else math.nan,
    )


def line_of_sight_metrics(t, e, window_s: float, *, axis_names: Sequence[str] = ("x", "y"),
                          drift_separation_s: float | None = None) -> LineOfSightMetrics:
    """Metrics of each column of ``e`` and of the vector norm (named "los").

    Parameters
    ----------
    t : array_like
        Sample times, s; shape (N,), uniform and increasing.
    e : array_like
        Pointing error, rad; shape (N, k) with one column per axis.
    window_s : float
        Window length Dt, s (see :func:`pointing_metrics`).
    axis_names : sequence of str, optional
        Names of the k columns.
    drift_separation_s : float, optional
        Separation of the PDE windows, s (default ``window_s``).

    Returns
    -------
    LineOfSightMetrics
        Per-axis metrics and those of the norm, rad.

    Raises
    ------
    ValueError
        If ``e`` is not (N, k) with k the number of axis names (and as
        :func:`pointing_metrics` raises).
    """
    e = np.asarray(e, dtype=float)
    if e.ndim != 2 or e.shape[1] != len(axis_names):
        raise ValueError(f"e must have shape (N, {len(axis_names)}), got {e.shape}")
    kw = {"drift_separation_s": drift_separation_s}
    axes = tuple(pointing_metrics(t, e[:, i], window_s, name=str(n), **kw)
                 for i, n in enumerate(axis_names))
    return LineOfSightMetrics(axes=axes, los=pointing_metrics(t, e, window_s, name="los", **kw))
