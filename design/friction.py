"""Bearing friction on a linear system: stick-slip time stepping and describing functions.

Friction model (per channel: one torque input ``u_i`` of a linear model and its
collocated relative rate ``v_i = C_i x``, an output of the same model)::

    slipping (v != 0):  T = -Fc sign(v) - c v
    sticking (v == 0):  |T + c v| = |T| <= Fs            (breakaway Fs >= Fc)

Coulomb level ``Fc`` (N*m), viscous coefficient ``c`` (N*m*s/rad) and
breakaway (stiction) level ``Fs`` (N*m, default ``Fc``). The viscous part is
linear, so it is folded exactly into the model (``A - B_i c C_i``,
:func:`with_viscous`); only the set-valued Coulomb/stiction part is stepped.

Time stepping (Moreau-style, implicit in the rate): on a uniform grid of step
``h`` the external inputs are linear between samples (exact first-order hold)
and the Coulomb torque ``T_k`` is held over ``[t_k, t_k+1]``. Then exactly::

    x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1] + Gz T_k,   v[k+1] = v_free + W T_k

with ``W = C_f Gz`` (``Phi``, ``G0``, ``G1``, ``Gz`` from one matrix exponential).
``T_k`` is chosen for the end-of-step rate (a Karnopp-style projection): a
channel sticks (``v[k+1] = 0``) when the torque that achieves it is within
``Fs``; otherwise it slips with ``T = -Fc sign(v[k+1])``, the sign taken at
the end of the step. The coupled channels are solved by projected
Gauss-Seidel sweeps on ``W``; for ``Fs = Fc`` and symmetric positive definite
``W`` this is the unique solution of the box-constrained problem
``min 1/2 T'WT + v_free'T, |T| <= Fc``. No ``sign()`` is ever integrated
explicitly, so there is no chatter; the error is first order in ``h``. While
a channel sticks, its rate is zero at the samples but the held torque cannot
follow a ramp of the other inputs inside a step, so the stuck coordinate
creeps by a bounded O(h^2) (``-h^2 (f_k - f_0)/(12 m)`` for a mass pushed by
``f``).

Describing function of the Coulomb part against the rate amplitude ``A``
(rad/s): ``N(A) = 4 Fc / (pi A)``, real (a relay). With ``G(s)`` the linear
transfer from the friction torque input to the collocated rate (viscous part
and every loop closed), friction feeds back ``T = -F(v)`` and a limit cycle is
predicted where ``1 + N(A) G(jw) = 0``: ``G(jw)`` real and negative,
``A = -4 Fc G(jw) / pi``. Python-control's ``describing_function_response``
uses the same convention (``H(jw) N(a) = -1``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from arcsec.design.freqresp import SisoResponse
from arcsec.design.lti import abcd

try:
    import control
except ImportError:  # pragma: no cover
    control = None

#: Projected Gauss-Seidel sweeps per step at most, and the torque tolerance (relative to Fs).
_MAX_SWEEPS = 100
_SWEEP_RTOL = 1e-12
#: Off-diagonal size of W (relative to its diagonal) below which channels count as decoupled.
_DECOUPLED_RTOL = 1e-12


@dataclass(frozen=True)
class FrictionChannel:
    """Friction on one input/rate pair of a linear model.

    Attributes
    ----------
    torque_input : str
        Name of the model's torque input the friction acts on (N*m).
    rate_output : str
        Name of the collocated relative rate output (rad/s).
    coulomb_nm : float
        Coulomb friction level Fc, N*m.
    viscous_nms : float, optional
        Viscous coefficient c, N*m*s/rad.
    breakaway_nm : float, optional
        Breakaway (static) level Fs, N*m; None means Fs = Fc.
    """

    torque_input: str
    rate_output: str
    coulomb_nm: float
    viscous_nms: float = 0.0
    breakaway_nm: float | None = None

    def __post_init__(self):
        fs = self.breakaway
        if not (self.coulomb_nm >= 0 and self.viscous_nms >= 0 and fs >= self.coulomb_nm
                and np.isfinite(fs) and np.isfinite(self.viscous_nms)):
            raise ValueError(f"friction on '{self.torque_input}' needs 0 <= Fc <= Fs < inf and "
                             f"c >= 0; got Fc={self.coulomb_nm}, Fs={fs}, c={self.viscous_nms}")

    @property
    def breakaway(self) -> float:
        """Breakaway level Fs (N*m)."""
        return self.coulomb_nm if self.breakaway_nm is None else float(self.breakaway_nm)


def _names(sys, n_in: int, n_out: int) -> tuple[list[str], list[str]]:
    if control is not None and isinstance(sys, control.StateSpace):
        return list(sys.input_labels), list(sys.output_labels)
    return [f"u[{i}]" for i in range(n_in)], [f"y[{i}]" for i in range(n_out)]


@dataclass(frozen=True, eq=False)
class _Ports:
    """Model matrices with the friction channels' input and rate-output indices resolved."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: list[str]
    outputs: list[str]
    iu: list[int]
    iy: list[int]


def _ports(sys, channels: Sequence[FrictionChannel]) -> _Ports:
    A, B, C, D = abcd(sys)
    inputs, outputs = _names(sys, B.shape[1], C.shape[0])
    missing = [c.torque_input for c in channels if c.torque_input not in inputs] + [
        c.rate_output for c in channels if c.rate_output not in outputs]
    if missing:
        raise KeyError(f"the model has no signal(s) {missing}")
    iu = [inputs.index(c.torque_input) for c in channels]
    iy = [outputs.index(c.rate_output) for c in channels]
    if len(set(iu)) != len(iu):
        raise ValueError("each friction channel needs its own torque input")
    if np.any(D[:, iu]):
        raise ValueError("friction torque inputs must not feed through to outputs (D != 0)")
    return _Ports(A, B, C, D, inputs, outputs, iu, iy)


def with_viscous(sys, channels: Sequence[FrictionChannel]):
    """The model with each channel's viscous torque ``-c v`` closed around it (exact).

    Parameters
    ----------
    sys : control.StateSpace or tuple
        Linear model with named signals, or ``(A, B, C, D)``.
    channels : sequence of FrictionChannel
        The friction channels.

    Returns
    -------
    control.StateSpace or tuple
        A ``control.StateSpace`` with the same signals (an ``(A, B, C, D)`` tuple for
        a tuple).
    """
    p = _ports(sys, channels)
    c = np.array([ch.viscous_nms for ch in channels])
    A = p.A - p.B[:, p.iu] @ (c[:, None] * p.C[p.iy])
    if control is not None and isinstance(sys, control.StateSpace):
        return control.ss(A, p.B, p.C, p.D, inputs=p.inputs, outputs=p.outputs,
                          states=list(sys.state_labels), name=f"{sys.name}-viscous")
    return A, p.B, p.C, p.D


@dataclass(frozen=True, eq=False)
class FrictionResponse:
    """Sampled stick-slip response on a uniform grid. Arrays compare by identity.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times (N,), s.
    y : numpy.ndarray
        Outputs (N, p), in the model's output units.
    x : numpy.ndarray
        States (N, n).
    u : numpy.ndarray
        External inputs (N, m), in the model's input units.
    friction_nm : numpy.ndarray
        Friction torque of each channel (N, k), N*m: the Coulomb part held over the
        step that starts at the sample, plus the viscous part ``-c v`` at the sample
        (the last row holds the step before).
    stuck : numpy.ndarray
        (N, k) bool, True where the channel stuck over the step that ends at the
        sample (row 0: its initial rate is zero).
    output_names : tuple of str
        Names of the columns of ``y``.
    channel_names : tuple of str
        Torque input of each friction channel (columns of ``friction_nm``).
    """

    t: np.ndarray
    y: np.ndarray
    x: np.ndarray
    u: np.ndarray
    friction_nm: np.ndarray
    stuck: np.ndarray
    output_names: tuple[str, ...]
    channel_names: tuple[str, ...]

    def output(self, name: str) -> np.ndarray:
        """One output column by name.

        Parameters
        ----------
        name : str
            Output name, one of ``output_names``.

        Returns
        -------
        numpy.ndarray
            The column (N,), in the output's units.
        """
        return self.y[:, self.output_names.index(name)]


@dataclass(frozen=True, eq=False)
class _Step:
    """Exact one-step maps for step ``h``: FOH on the inputs, ZOH on the Coulomb torque."""

    phi: np.ndarray
    g0: np.ndarray
    g1: np.ndarray
    gz: np.ndarray


def _step_maps(A: np.ndarray, B: np.ndarray, iu: list[int], h: float) -> _Step:
    """Van Loan: ``expm(h [[A, B, 0], [0, 0, I/h], [0, 0, 0]])`` gives the FOH and ZOH maps."""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = A * h, B * h, np.eye(m)
    E = scipy.linalg.expm(M)
    zoh, g1 = E[:n, n:n + m], E[:n, n + m:]
    return _Step(phi=E[:n, :n], g0=zoh - g1, g1=g1, gz=zoh[:, iu])


def _coupled_torque(W: list, v_free: list, fc: list, fs: list, T: list) -> tuple[list, list]:
    """Coulomb torques (N*m) and stuck flags of coupled channels by projected Gauss-Seidel.

    Plain Python floats (a handful of channels, where numpy's per-call cost
    would dominate). ``T``, the previous step's torques, is the warm start.
    """
    T = list(T)
    stuck = [False] * len(fs)
    tol = _SWEEP_RTOL * max(fs)
    for _ in range(_MAX_SWEEPS):
        change = 0.0
        for i, row in enumerate(W):
            rest = v_free[i] + sum([w * x for w, x in zip(row, T, strict=True)]) - row[i] * T[i]
            t_stick = -rest / row[i]
            stuck[i] = abs(t_stick) <= fs[i]
            new = t_stick if stuck[i] else -fc[i] * math.copysign(1.0, rest)
            change = max(change, abs(new - T[i]))
            T[i] = new
        if change <= tol:
            break
    return T, stuck


def _is_diagonal(W: np.ndarray) -> bool:
    """True when ``W`` is diagonal to rounding (each channel's projection is then scalar)."""
    d = np.sqrt(np.abs(np.diag(W)))
    off = np.abs(W - np.diag(np.diag(W))) / np.outer(d, d)
    return bool(np.all(off <= _DECOUPLED_RTOL))


def simulate_friction(sys, channels: Sequence[FrictionChannel], t, u=None,
                      x0=None) -> FrictionResponse:
    """Stick-slip response of a linear model with friction on the given channels.

    Viscous terms are folded in by :func:`with_viscous`. When ``W`` is diagonal to
    rounding (channels that do not couple within a step) each channel's projection
    is scalar: the sticking torque ``-v_free/W_ii`` if within Fs, else Fc with its
    sign. Otherwise the channels are solved together by projected Gauss-Seidel.

    Parameters
    ----------
    sys : control.StateSpace or tuple
        Linear model with named signals, or ``(A, B, C, D)``.
    channels : sequence of FrictionChannel
        The friction channels. Friction inputs must not feed through.
    t : array_like
        Uniform, increasing time grid (N,), s.
    u : array_like, optional
        External inputs (N, m), linear between samples (a friction input's column adds
        to its friction torque), or (N,) for one input; default zero.
    x0 : array_like, optional
        Initial state (n,); default zero.

    Returns
    -------
    FrictionResponse
        Outputs, states, inputs, friction torques (N*m) and stuck flags.

    Raises
    ------
    ValueError
        If ``t`` is not a uniform, increasing 1-D grid of two or more times, or ``u``
        has the wrong shape.
    """
    channels = tuple(channels)
    p = _ports(with_viscous(sys, channels), channels)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D grid of at least two times")
    h = float(t[1] - t[0])
    if not (h > 0 and np.allclose(np.diff(t), h, rtol=1e-9, atol=0.0)):
        raise ValueError("simulate_friction needs a uniform, increasing time grid")
    n, m = p.B.shape
    k = len(channels)
    u = np.zeros((t.size, m)) if u is None else np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[:, None]
    if u.shape != (t.size, m):
        raise ValueError(f"u must have shape ({t.size}, {m}), got {u.shape}")
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)

    # the matrix exponential covers only the inputs that are used
    used = sorted(set(p.iu) | set(np.flatnonzero(np.any(u != 0, axis=0)).tolist()))
    step = _step_maps(p.A, p.B[:, used], [used.index(i) for i in p.iu], h)
    Cf = p.C[p.iy]
    W = Cf @ step.gz
    diagonal = _is_diagonal(W)
    # r: the free end-of-step rates, for decoupled channels scaled to the sticking torques
    scale = -1.0 / np.diag(W) if diagonal else np.ones(k)
    cp = scale[:, None] * (Cf @ step.phi)
    # [x[i], T_i] -> [x[i+1], r of step i+1]: one product per step
    advance = np.block([[step.phi, step.gz], [cp @ step.phi, cp @ step.gz]])
    forced = u[:-1, used] @ step.g0.T + u[1:, used] @ step.g1.T
    lift = np.hstack([forced, forced @ cp.T])
    lift[:-1, n:] += scale * (forced[1:] @ Cf.T)
    fc, fs, W_rows = [ch.coulomb_nm for ch in channels], [ch.breakaway for ch in channels], \
        W.tolist()

    S = np.zeros((t.size, n + k))  # rows [x[i], T_i]
    S[0, :n] = x0
    stuck = np.zeros((t.size, k), dtype=bool)
    r = (scale * (Cf @ (step.phi @ x0 + forced[0]))).tolist()
    T = [0.0] * k
    for i in range(t.size - 1):
        if diagonal:
            T = [x if -f <= x <= f else math.copysign(c, x)
                 for x, f, c in zip(r, fs, fc, strict=True)]
        else:
            T, stuck[i + 1] = _coupled_torque(W_rows, r, fc, fs, T)
        row = S[i]
        row[n:] = T
        z = advance @ row
        z += lift[i]
        S[i + 1, :n] = z[:n]
        r = z[n:].tolist()
    S[-1, n:] = S[-2, n:]
    X, torque = S[:, :n], S[:, n:]
    if diagonal:  # the sticking torques of every step, formed again in one product
        stick = X[:-1] @ (scale[:, None] * (Cf @ step.phi)).T + scale * (forced @ Cf.T)
        stuck[1:] = np.abs(stick) <= np.asarray(fs)
    stuck[0] = Cf @ x0 == 0
    y = X @ p.C.T + u @ p.D.T
    viscous = -np.array([ch.viscous_nms for ch in channels]) * y[:, p.iy]
    return FrictionResponse(t=t, y=y, x=X, u=u, friction_nm=torque + viscous, stuck=stuck,
                            output_names=tuple(p.outputs),
                            channel_names=tuple(ch.torque_input for ch in channels))


# ------------------------------------------------------------------ describing functions
def coulomb_describing_function(coulomb_nm: float, amplitude) -> np.ndarray:
    """Describing function ``4 Fc / (pi A)`` of ``Fc sign(v)`` for rate amplitude A.

    Parameters
    ----------
    coulomb_nm : float
        Coulomb level Fc, N*m.
    amplitude : float or array_like
        Rate amplitude A, rad/s (> 0).

    Returns
    -------
    numpy.ndarray
        ``N(A)``, N*m*s/rad.
    """
    return 4.0 * coulomb_nm / (np.pi * np.asarray(amplitude, dtype=float))


@dataclass(frozen=True)
class LimitCycle:
    """A describing-function limit cycle: ``1 + N(A) G(jw) = 0``.

    Attributes
    ----------
    freq_hz : float
        Frequency of the cycle, Hz.
    rate_amplitude : float
        Amplitude A of the collocated rate, rad/s.
    angle_amplitude_rad : float
        A / w, rad.
    g_real : float
        The real, negative value of G(jw), rad/s per N*m.
    stable : bool
        The Loeb criterion: the amplitude returns to the cycle after a small perturbation.
    """

    freq_hz: float
    rate_amplitude: float
    angle_amplitude_rad: float
    g_real: float
    stable: bool


@dataclass(frozen=True)
class DescribingFunctionAnalysis:
    """Limit cycles predicted on one friction channel (empty when none).

    Attributes
    ----------
    channel : str
        Torque input of the channel.
    coulomb_nm : float
        Its Coulomb level, N*m.
    cycles : tuple of LimitCycle
        Every predicted cycle, by frequency.
    min_real : float
        Most negative real part of G(jw) on the grid, rad/s per N*m: a passive
        channel (positive-real G) has ``min_real >= 0`` and no limit cycle for any
        Coulomb level.
    freq_range_hz : tuple of float
        The searched frequency range, Hz.
    """

    channel: str
    coulomb_nm: float
    cycles: tuple[LimitCycle, ...]
    min_real: float
    freq_range_hz: tuple[float, float]

    @property
    def stable_cycles(self) -> tuple[LimitCycle, ...]:
        """The cycles that are stable by the Loeb criterion."""
        return tuple(c for c in self.cycles if c.stable)


def friction_transfer(sys, channels: Sequence[FrictionChannel], channel: int) -> SisoResponse:
    """G(s): torque input of ``channel`` to its rate, every viscous term closed.

    Parameters
    ----------
    sys : control.StateSpace or tuple
        Linear model with named signals, or ``(A, B, C, D)``.
    channels : sequence of FrictionChannel
        The friction channels.
    channel : int
        Index into ``channels``.

    Returns
    -------
    SisoResponse
        G, rad/s per N*m.
    """
    channels = tuple(channels)
    p = _ports(with_viscous(sys, channels), channels)
    i = channel
    return SisoResponse((p.A, p.B[:, [p.iu[i]]], p.C[[p.iy[i]]], np.zeros((1, 1))))


def predict_limit_cycles(sys, channels: Sequence[FrictionChannel], channel: int = 0,
                         freq_range_hz: tuple[float, float] = (1e-2, 1e3),
                         n_grid: int = 500) -> DescribingFunctionAnalysis:
    """Solve ``1 + N(A) G(jw) = 0`` on one channel (the others' Coulomb parts ignored).

    The negative-real-axis crossings of G(jw) are bracketed on a logarithmic
    grid (plus points packed at G's lightly damped poles and zeros), refined by
    Brent's method on ``Im G``. Stability of each cycle follows Loeb: with
    ``-1/N(A) = -pi A/(4 Fc)`` moving left as A grows, the cycle is stable when the
    number of clockwise Nyquist encirclements of ``-1/N`` drops as A passes it, i.e.
    when ``d Im G / d w > 0`` there (for G with no right-half-plane poles).

    Parameters
    ----------
    sys : control.StateSpace or tuple
        Linear model with named signals, or ``(A, B, C, D)``.
    channels : sequence of FrictionChannel
        The friction channels.
    channel : int, optional
        Index into ``channels``.
    freq_range_hz : tuple of float, optional
        Search range ``(low, high)``, Hz.
    n_grid : int, optional
        Number of logarithmic grid points.

    Returns
    -------
    DescribingFunctionAnalysis
        The predicted cycles and the most negative real part of G.
    """
    ch = tuple(channels)[channel]
    g = friction_transfer(sys, channels, channel)
    lo, hi = (2 * np.pi * f for f in freq_range_hz)
    extra = g.default_grid(n_log=16)
    w = np.unique(np.concatenate([np.geomspace(lo, hi, n_grid),
                                  extra[(extra > lo) & (extra < hi)]]))
    G = g(w)
    cycles = []
    for i in np.flatnonzero(np.sign(G.imag[1:]) * np.sign(G.imag[:-1]) < 0):
        wc = scipy.optimize.brentq(lambda x: g.at(x).imag, w[i], w[i + 1], xtol=1e-12 * w[i])
        value = g.at(wc).real
        if value >= 0:
            continue
        rising = G.imag[i + 1] > G.imag[i]
        a = -4.0 * ch.coulomb_nm * value / np.pi
        cycles.append(LimitCycle(freq_hz=wc / (2 * np.pi), rate_amplitude=a,
                                 angle_amplitude_rad=a / wc, g_real=value, stable=bool(rising)))
    return DescribingFunctionAnalysis(channel=ch.torque_input, coulomb_nm=ch.coulomb_nm,
                                      cycles=tuple(cycles), min_real=float(np.min(G.real)),
                                      freq_range_hz=tuple(freq_range_hz))


# --------------------------------------------------------------------- steady oscillation
#: Smallest decay ratio (last period over first, :class:`SteadyOscillation`) of a live cycle.
SUSTAINED_DECAY = 0.95


@dataclass(frozen=True)
class SteadyOscillation:
    """Amplitude and frequency of the last stretch of a sampled signal.

    Attributes
    ----------
    periods : int
        Whole periods found (upward zero crossings of the signal minus its mean, with
        a hysteresis of a quarter of the half-range; 0 when it does not oscillate).
    freq_hz : float
        Their mean frequency, Hz (NaN without two crossings).
    fundamental : float
        First-harmonic amplitude over those whole periods, signal units.
    amplitude : float
        Half the peak-to-peak value over them, signal units.
    decay : float
        Half-range of the last period over that of the first (about 1 for a settled
        cycle, above 1 while it still grows towards one, below 1 when it dies out).
    """

    periods: int
    freq_hz: float
    fundamental: float
    amplitude: float
    decay: float

    @property
    def sustained(self) -> bool:
        """At least two whole periods that do not die out (decay >= SUSTAINED_DECAY)."""
        return self.periods >= 2 and self.decay >= SUSTAINED_DECAY


def _upward_crossings(t: np.ndarray, x: np.ndarray, level: float) -> np.ndarray:
    """Times (s) where ``x`` rises through 0 after having been below ``-level``."""
    out, armed = [], False
    below = x < -level
    for i in np.flatnonzero(below | (x >= 0)):
        if below[i]:
            armed = True
        elif armed and i > 0:
            f = x[i - 1] / (x[i - 1] - x[i])
            out.append(t[i - 1] + f * (t[i] - t[i - 1]))
            armed = False
    return np.asarray(out)


def steady_oscillation(t, signal, settle_s: float) -> SteadyOscillation:
    """Measure the oscillation of ``signal`` after ``settle_s``.

    Parameters
    ----------
    t : array_like
        Sample times (N,), s, uniform.
    signal : array_like
        Samples (N,), any unit.
    settle_s : float
        Time before which samples are ignored, s.

    Returns
    -------
    SteadyOscillation
        Periods, frequency (Hz) and amplitudes (signal units).

    Raises
    ------
    ValueError
        If fewer than 16 samples follow ``settle_s``.
    """
    t = np.asarray(t, dtype=float)
    keep = t >= settle_s
    ts, s = t[keep], np.asarray(signal, dtype=float)[keep]
    if s.size < 16:
        raise ValueError(f"fewer than 16 samples after settle_s = {settle_s} s")
    x = s - s.mean()
    crossings = _upward_crossings(ts, x, 0.25 * 0.5 * float(np.ptp(x)))
    if crossings.size < 2:
        return SteadyOscillation(periods=0, freq_hz=math.nan, fundamental=0.0,
                                 amplitude=float(0.5 * np.ptp(s)), decay=0.0)
    periods = crossings.size - 1
    span = crossings[-1] - crossings[0]
    w = 2 * np.pi * periods / span
    inside = (ts >= crossings[0]) & (ts <= crossings[-1])
    ti, xi = ts[inside], x[inside]
    coefficient = np.trapezoid(xi * np.exp(-1j * w * ti), ti) / (ti[-1] - ti[0])

    def half_range(lo, hi):
        part = x[(ts >= lo) & (ts <= hi)]
        return 0.5 * float(np.ptp(part))

    first = half_range(crossings[0], crossings[1])
    last = half_range(crossings[-2], crossings[-1])
    return SteadyOscillation(periods=periods, freq_hz=float(w / (2 * np.pi)),
                             fundamental=float(2 * abs(coefficient)),
                             amplitude=half_range(crossings[0], crossings[-1]),
                             decay=last / first if first > 0 else 0.0)
