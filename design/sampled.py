"""Sampled-data pointing loops: digital control law, computation delay and quantisation.

Each :class:`design.loops.LoopChannel` becomes, at sample period ``T`` (s)::

    plant rate -> gyro (continuous) -> accumulated angle theta_g --sample at t_k--> [Q_gyro]
      -> (increment over the period) / T -> digital law (Tustin) -> [Q_torque]
      -> hold, applied over [t_k + tau, t_{k+1} + tau) -> actuator (continuous) -> plant torque

* **Gyro.** A rate-integrating gyro with pulse output: the gyro dynamics stay
  continuous and the gyro accumulates its output into an angle ``theta_g``
  (rad). The computer reads the accumulated angle at ``t_k``; the rate the
  law sees is the increment over the last period over ``T`` (the mean gyro
  rate over the period). The gyro quantiser acts on the accumulated angle
  (mid-tread, step in rad: one pulse each time the angle passes a half-step
  boundary), so its error stays within half a step and never accumulates.
* **Law.** ``K_R + K_P/s + K_I/s^2`` and the filters, discretised by Tustin
  (bilinear), optionally prewarped to be exact at one frequency. Tustin is
  chosen because it maps ``s = 0`` to ``z = 1`` (the integrators stay exact
  summations: fed with angle increments, the law's angle state telescopes to
  the sampled gyro angle, so no integration drift builds up in the free
  line-of-sight offset), maps a stable block to a stable block, and its
  frequency error is ``O((w T)^2)`` where a ZOH equivalent (forward-Euler
  integrators) is first order.
* **Delay and hold.** The command computed from the samples at ``t_k`` is
  applied at ``t_k + tau`` (``0 <= tau <= T``) and held for one period. The
  plant step splits the period at ``tau`` and is exact (one Van Loan matrix
  exponential per part): ``x[k+1] = Phi x[k] + Gamma_prev u[k-1] + Gamma_now u[k]``.
* **Free modes.** The discrete closed loop keeps the continuous loop's free
  eigenvalues (:func:`design.loops.free_eigenvalue_count`) at ``z = 1`` and
  adds one per channel: shifting the gyro's accumulated angle and its stored
  previous sample together changes nothing the law sees.
* **Continuous limit.** The mean-rate reading lags by ``T/2`` and the hold by
  ``T/2``, so to first order the sampled loop is the continuous loop with an
  extra loop delay ``T + tau``; the eigenvalues, margins and responses
  converge as ``O(T)``, and to the continuous loop with that delay as ``O(T^2)``.

Disturbances act by superposition: the open-loop plant side (plant, gyros,
accumulated angles, actuators) is simulated exactly by
:func:`design.timeresponse.simulate_profile` (commands zero), and its sampled
gyro angles drive the discrete closed loop like a gyro-angle error. Margins
come from the bilinear (w-plane) image of the discrete loop transfer, on which
:func:`design.margins.loop_margins` is exact (the unit circle maps onto the
imaginary axis, ``|z| < 1`` onto the left half-plane); frequencies are mapped
back by ``w = (2/T) atan(nu T/2)``. Quantisation noise uses the additive white
model (variance ``q^2/12`` per sample and quantiser) through the discrete loop.
Units: SI (rad, rad/s, N*m, s, Hz where named).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
import scipy.signal

from arcsec.design.balance import balance
from arcsec.design.loops import PointingLoop, free_eigenvalue_count, rate_position_integral, series
from arcsec.design.lti import abcd, flexible_eigenvalues, rigid_tolerance
from arcsec.design.margins import LoopMargins, loop_margins
from arcsec.design.schur import schur_by_distance
from arcsec.design.timeresponse import ForceProfile, TimeResponse, simulate_profile

#: Default largest spacing (s) of the output points within a sample period.
OUTPUT_STEP_S = 0.005
#: Fraction of the output variance inside the band reported as dominant.
BAND_FRACTION = 0.8


def _indices(names: list[str], wanted: Sequence[str], what: str, owner: str) -> list[int]:
    missing = [w for w in wanted if w not in names]
    if missing:
        raise KeyError(f"{owner} has no {what} {missing}; it has {names}")
    return [names.index(w) for w in wanted]


def _zoh_blocks(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A h}, int_0^h e^{A s} ds B)`` from one Van Loan exponential (h >= 0, s)."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * h, B * h
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:]


@dataclass(frozen=True, eq=False)
class DelayedHold:
    """Exact step of ``dx/dt = A x + B u`` over one period with the input held and delayed.

    ``x[k+1] = phi x[k] + gamma_prev u[k-1] + gamma_now u[k]``: ``u[k-1]`` acts on
    ``[t_k, t_k + delay_s)`` and ``u[k]`` on ``[t_k + delay_s, t_k + period_s)``.

    Attributes
    ----------
    period_s : float
        Sample period T, s.
    delay_s : float
        Computation delay tau, s (0 <= tau <= T).
    phi : numpy.ndarray
        ``exp(A T)`` (n, n).
    gamma_prev : numpy.ndarray
        Input matrix of ``u[k-1]`` (n, m), state units per input unit.
    gamma_now : numpy.ndarray
        Input matrix of ``u[k]`` (n, m), state units per input unit.
    """

    period_s: float
    delay_s: float
    phi: np.ndarray
    gamma_prev: np.ndarray
    gamma_now: np.ndarray


def _hold(A: np.ndarray, B: np.ndarray, h: float, delay: float) -> DelayedHold:
    phi_after, gamma_after = _zoh_blocks(A, B, h - delay)
    phi_before, gamma_before = _zoh_blocks(A, B, delay)
    return DelayedHold(h, delay, phi_after @ phi_before, phi_after @ gamma_before, gamma_after)


def delayed_hold(A, B, period_s: float, delay_s: float) -> DelayedHold:
    """:class:`DelayedHold` of ``(A, B)`` for a period and a delay.

    Parameters
    ----------
    A : array_like
        State matrix, 1/s (n x n).
    B : array_like
        Input matrix (n x m).
    period_s : float
        Sample period T, s (> 0).
    delay_s : float
        Delay tau, s (0 <= tau <= T).

    Returns
    -------
    DelayedHold
        The exact one-period step.

    Raises
    ------
    ValueError
        If the period is not positive or the delay is outside ``[0, T]``.
    """
    if not (period_s > 0 and math.isfinite(period_s) and 0 <= delay_s <= period_s):
        raise ValueError(f"need period_s > 0 and 0 <= delay_s <= period_s, got {period_s}, "
                         f"{delay_s}")
    return _hold(np.asarray(A, float), np.asarray(B, float), float(period_s), float(delay_s))


def tustin(block: tuple, period_s: float, prewarp_hz: float | None = None) -> tuple:
    """Tustin equivalent ``(Ad, Bd, Cd, Dd)`` of a continuous block at period ``T``.

    ``H_d(z) = H(c (z - 1)/(z + 1))`` with ``c = 2/T``, or with ``prewarp_hz``
    ``c = w_p / tan(w_p T/2)``, which makes ``H_d`` equal ``H`` at ``w_p``.

    Parameters
    ----------
    block : tuple of numpy.ndarray
        Continuous ``(A, B, C, D)``, A in 1/s.
    period_s : float
        Sample period T, s.
    prewarp_hz : float, optional
        Prewarp frequency ``w_p / 2 pi``, Hz, below the Nyquist frequency ``1/(2T)``.

    Returns
    -------
    tuple of numpy.ndarray
        Discrete ``(Ad, Bd, Cd, Dd)`` (per-sample, same input and output units).

    Raises
    ------
    ValueError
        If ``prewarp_hz`` is not in ``(0, 1/(2T))``.
    """
    if prewarp_hz is None:
        step = period_s
    else:
        half = math.pi * prewarp_hz * period_s
        if not 0 < half < math.pi / 2:
            raise ValueError(f"prewarp frequency {prewarp_hz} Hz must lie in (0, Nyquist = "
                             f"{0.5 / period_s:g} Hz)")
        step = 2 * math.tan(half) / (2 * math.pi * prewarp_hz)
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete(tuple(block), step, method="bilinear")
    return Ad, Bd, Cd, Dd


def _unity() -> tuple:
    return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))


def plant_side(plant: control.StateSpace, loop: PointingLoop) -> control.StateSpace:
    """The continuous part of a sampled loop: plant, gyros, accumulated gyro angles, actuators.

    Parameters
    ----------
    plant : control.StateSpace
        Named, strictly proper open-loop plant.
    loop : PointingLoop
        The loop whose gyros and actuators are included (its law is sampled separately).

    Returns
    -------
    control.StateSpace
        Inputs: every plant input, then ``cmd_<actuator input>`` (N*m, the actuator
        command). Outputs: every plant output, then ``gyro_angle_<sensor>`` (rad, the
        accumulated gyro output). States: the plant's, then per channel the gyro
        states, the accumulated angle and the actuator states.

    Raises
    ------
    ValueError
        If the plant feeds through from an actuator to a sensor.
    """
    Ap, Bp, Cp, Dp = abcd(plant)
    in_names, out_names = list(plant.input_labels), list(plant.output_labels)
    iu = _indices(in_names, loop.actuator_inputs, "input", f"plant '{plant.name}'")
    iy = _indices(out_names, loop.sensor_outputs, "output", f"plant '{plant.name}'")
    if np.any(Dp[np.ix_(iy, iu)]):
        raise ValueError("the plant has direct feedthrough from actuator to sensor; sampled "
                         "loops support strictly proper plants only")
    npl, nu, ny, m = Ap.shape[0], len(in_names), len(out_names), len(loop.channels)
    sens = [c.sensor.ss() if c.sensor is not None else _unity() for c in loop.channels]
    acts = [c.actuator.ss() if c.actuator is not None else _unity() for c in loop.channels]
    offsets, n = [], npl
    for s, a in zip(sens, acts, strict=True):
        offsets.append((n, n + s[0].shape[0], n + s[0].shape[0] + 1))  # gyro, angle, actuator
        n += s[0].shape[0] + 1 + a[0].shape[0]
    nw = nu + m
    Tx, Tw = np.zeros((nu, n)), np.zeros((nu, nw))  # plant input = Tx x + Tw w
    Tw[:, :nu] = np.eye(nu)
    for i, ((_, _, ia), a) in enumerate(zip(offsets, acts, strict=True)):
        Tx[iu[i], ia:ia + a[0].shape[0]] = a[2][0]
        Tw[iu[i], nu + i] = a[3][0, 0]
    A, B = np.zeros((n, n)), np.zeros((n, nw))
    C, D = np.zeros((ny + m, n)), np.zeros((ny + m, nw))
    A[:npl, :npl] = Ap
    A[:npl] += Bp @ Tx
    B[:npl] = Bp @ Tw
    C[:ny, :npl] = Cp
    C[:ny] += Dp @ Tx
    D[:ny] = Dp @ Tw
    for i, ((ig, it, ia), s, a) in enumerate(zip(offsets, sens, acts, strict=True)):
        As, Bs, Cs, Ds = s
        Rx = Dp[iy[i]] @ Tx
        Rx[:npl] += Cp[iy[i]]
        Rw = Dp[iy[i]] @ Tw
        ns = As.shape[0]
        A[ig:ig + ns] += Bs @ Rx[None, :]
        A[ig:ig + ns, ig:ig + ns] += As
        B[ig:ig + ns] = Bs @ Rw[None, :]
        Gx = Ds[0, 0] * Rx
        Gx[ig:ig + ns] += Cs[0]
        A[it], B[it] = Gx, Ds[0, 0] * Rw
        na = a[0].shape[0]
        A[ia:ia + na, ia:ia + na] = a[0]
        B[ia:ia + na, nu + i] = a[1][:, 0]
        C[ny + i, it] = 1.0
    states = list(plant.state_labels)
    for c, s, a in zip(loop.channels, sens, acts, strict=True):
        states += [f"gyro_{c.sensor_output}_x{j}" for j in range(s[0].shape[0])]
        states += [f"gyro_angle_{c.sensor_output}"]
        states += [f"act_{c.actuator_input}_x{j}" for j in range(a[0].shape[0])]
    return control.ss(A, B, C, D, name=f"{plant.name}-plant-side", states=states,
                      inputs=in_names + [f"cmd_{a}" for a in loop.actuator_inputs],
                      outputs=out_names + [f"gyro_angle_{s}" for s in loop.sensor_outputs])


def _digital_law(loop: PointingLoop, period_s: float, prewarp_hz: float | None):
    """Block-diagonal Tustin law of all channels (mean rates in rad/s, commands in N*m out)
    and its state labels."""
    parts = [tustin(series(rate_position_integral(c.gains), *c.filters), period_s, prewarp_hz)
             for c in loop.channels]
    labels = [f"law_{c.actuator_input}_x{i}" for c, p in zip(loop.channels, parts, strict=True)
              for i in range(p[0].shape[0])]
    return tuple(scipy.linalg.block_diag(*(p[k] for p in parts)) for k in range(4)), labels


@dataclass(frozen=True)
class SampledStability:
    """Stability of a sampled loop from its discrete closed-loop eigenvalues.

    Attributes
    ----------
    stable : bool
        ``spectral_radius < 1``.
    spectral_radius : float
        Largest ``|z|`` once the ``n_unit`` free eigenvalues at ``z = 1`` are discounted.
    equivalent_abscissa : float
        ``log(spectral_radius)/T``, 1/s; compares with a continuous spectral abscissa.
    n_unit : int
        Number of free eigenvalues at ``z = 1``.
    unit_distance : float
        Largest ``|z - 1|`` among those (dimensionless).
    """

    stable: bool
    spectral_radius: float
    equivalent_abscissa: float
    n_unit: int
    unit_distance: float


@dataclass(frozen=True, eq=False)
class SampledLoop:
    """Discrete closed loop of a sampled pointing loop at the sample instants ``t_k = k T``.

    State ``X[k]`` = plant side ``x(t_k)`` (:func:`plant_side` order), the previous
    gyro-angle readings ``mem`` (rad), the law's states, and, when ``delay_s > 0``,
    the previous commands (N*m). ``X[k+1] = A X[k] + B w[k]`` with inputs ``w`` = an
    error added to each gyro-angle reading (rad), then one added to each torque
    command before it is applied (N*m). The law's command is
    ``c = command_map @ X + command_gyro @ w_gyro`` and the applied torque
    ``u = -(c + w_torque)``.

    Attributes
    ----------
    period_s : float
        Sample period T, s.
    delay_s : float
        Computation delay, s.
    prewarp_hz : float or None
        Tustin prewarp frequency of the law, Hz (None: plain Tustin).
    plant_side : control.StateSpace
        The continuous part (:func:`plant_side`).
    observed : tuple of str
        Names of the observed plant outputs.
    A : numpy.ndarray
        Discrete closed-loop matrix.
    B : numpy.ndarray
        Its input matrix for the gyro (rad) and torque (N*m) errors.
    state_labels : tuple of str
        Names of the entries of ``X``.
    input_labels : tuple of str
        Names of the entries of ``w``.
    theta_map : numpy.ndarray
        The true gyro angles (rad) at ``t_k`` from ``X``, one row per channel.
    command_map : numpy.ndarray
        Law command (N*m) from ``X``.
    command_gyro : numpy.ndarray
        Law command (N*m) from the gyro-reading errors (rad).
    open_map : numpy.ndarray
        The loop before the command is fed back:
        ``X[k+1] = open_map X[k] + command_input u[k]`` (plus the gyro-error terms),
        from which :meth:`loop_transfer` breaks one channel.
    command_input : numpy.ndarray
        Input matrix of the applied command in that open form.
    intersample_state : numpy.ndarray
        ``H_j``: the observed outputs at ``t_k + j T/n_sub`` are
        ``y = H_j X[k] + J_j w[k]`` (commands part only; add the open-loop disturbance
        response).
    intersample_input : numpy.ndarray
        ``J_j`` of the same.
    n_unit : int
        Number of eigenvalues at ``z = 1``.
    """

    period_s: float
    delay_s: float
    prewarp_hz: float | None
    plant_side: control.StateSpace
    observed: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    state_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    theta_map: np.ndarray
    command_map: np.ndarray
    command_gyro: np.ndarray
    open_map: np.ndarray
    command_input: np.ndarray
    intersample_state: np.ndarray
    intersample_input: np.ndarray
    n_unit: int

    @property
    def n_channels(self) -> int:
        """Number of loop channels."""
        return self.theta_map.shape[0]

    @property
    def rate_hz(self) -> float:
        """Sample rate 1/T, Hz."""
        return 1.0 / self.period_s

    @property
    def samples_per_output(self) -> int:
        """Output points per sample period (``n_sub``)."""
        return self.intersample_state.shape[0]

    @property
    def output_step_s(self) -> float:
        """Spacing of the output points within a period, s."""
        return self.period_s / self.samples_per_output

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the discrete closed-loop matrix.

        Returns
        -------
        numpy.ndarray
            Complex ``z`` (dimensionless).
        """
        return np.linalg.eigvals(self.A)

    def unit_tolerance(self) -> float:
        """Largest ``|z - 1|`` accepted for a free eigenvalue (as for rigid modes, balanced A).

        Returns
        -------
        float
            The tolerance (dimensionless).
        """
        Ab, _ = balance(self.A)
        return rigid_tolerance(Ab - np.eye(self.A.shape[0]))

    def stability(self) -> SampledStability:
        """Stability from the discrete eigenvalues, ``n_unit`` at ``z = 1`` discounted.

        Returns
        -------
        SampledStability
            Spectral radius, equivalent abscissa (1/s) and the free-eigenvalue check.
        """
        z = self.eigenvalues()
        shifted = z - 1.0
        rest = flexible_eigenvalues(shifted, self.n_unit, tol=self.unit_tolerance()) + 1.0
        order = np.argsort(np.abs(shifted), kind="stable")
        radius = float(np.max(np.abs(rest), initial=0.0))
        return SampledStability(bool(radius < 1.0), radius,
                                math.log(radius) / self.period_s if radius > 0 else -math.inf,
                                self.n_unit, float(np.max(np.abs(shifted[order[:self.n_unit]]),
                                                          initial=0.0)))

    def loop_transfer(self, channel: int) -> tuple:
        """Discrete SISO loop transfer ``(A, B, C, D)`` broken at the command of ``channel``.

        The other channels stay closed; ``feedback(L, 1)`` is the closed loop.

        Parameters
        ----------
        channel : int
            Channel index.

        Returns
        -------
        tuple of numpy.ndarray
            Discrete ``(A, B, C, D)``: input the channel's applied command (N*m), output
            its law command ``c`` (N*m).

        Raises
        ------
        IndexError
            If ``channel`` is not a channel index.
        """
        m = self.n_channels
        if not 0 <= channel < m:
            raise IndexError(f"loop has {m} channels (0..{m - 1}); no channel {channel}")
        cut = -self.command_map.copy()
        cut[channel] = 0.0
        A = self.open_map + self.command_input @ cut
        B = self.command_input[:, [channel]]
        return A, B, self.command_map[[channel]], np.zeros((1, 1))

    def margins(self, channel: int, n_grid: int = 2000) -> LoopMargins:
        """:func:`design.margins.loop_margins` of the loop broken at ``channel``'s command.

        Evaluated on the w-plane image of the discrete loop transfer; crossing
        frequencies are mapped back to rad/s on the unit circle (Nyquist: ``pi/T``).

        Parameters
        ----------
        channel : int
            Channel index.
        n_grid : int, optional
            Log-spaced grid points besides the clustered ones, passed on.

        Returns
        -------
        LoopMargins
            Margins with frequencies in rad/s, the delay margin the phase margin over the
            crossover frequency (s) and ``closed_loop_abscissa`` the discrete loop's
            equivalent abscissa (1/s).
        """
        T = self.period_s
        raw = loop_margins(_w_plane(*self.loop_transfer(channel), T), n_rigid=self.n_unit,
                           allow_unstable=True, n_grid=n_grid)

        def back(nu: float) -> float:
            return 2.0 / T * math.atan(nu * T / 2.0)

        return dataclasses.replace(
            raw, crossings=tuple(dataclasses.replace(c, freq_rad_s=back(c.freq_rad_s))
                                 for c in raw.crossings),
            ms=dataclasses.replace(raw.ms, freq_rad_s=back(raw.ms.freq_rad_s)),
            mt=dataclasses.replace(raw.mt, freq_rad_s=back(raw.mt.freq_rad_s)),
            disk=dataclasses.replace(raw.disk, freq_rad_s=back(raw.disk.freq_rad_s)),
            closed_loop_abscissa=self.stability().equivalent_abscissa)


def _w_plane(A, B, C, D, period_s: float) -> tuple:
    """Continuous image ``G_w(w) = G(z)``, ``z = (1 + w T/2)/(1 - w T/2)``, of a discrete one.

    ``A`` is balanced first (a diagonal similarity); it must have no eigenvalue
    at ``z = -1`` (a mode exactly at the Nyquist frequency).
    """
    A, scale = balance(A)
    B, C = B / scale[:, None], C * scale[None, :]
    n = A.shape[0]
    if np.min(np.abs(np.linalg.eigvals(A) + 1.0), initial=np.inf) < 1e-9:
        raise ValueError("the discrete loop has an eigenvalue at z = -1 (a mode at the Nyquist "
                         "frequency); its w-plane image does not exist")
    M = np.eye(n) + A
    a = 2.0 / period_s
    MB, CM = np.linalg.solve(M, B), np.linalg.solve(M.T, C.T).T
    return (a * np.linalg.solve(M, A - np.eye(n)), math.sqrt(2 * a) * MB,
            math.sqrt(2 * a) * CM, D - C @ MB)


@dataclass(frozen=True, eq=False)
class LoopSampler:
    """Builds the sampled loops of one plant and pointing loop at any rate and delay.

    The plant side and the free-eigenvalue count are formed once.

    Attributes
    ----------
    plant : control.StateSpace
        Named, strictly proper open-loop plant.
    loop : PointingLoop
        The loop; its law is discretised by Tustin.
    observed : tuple of str, optional
        Plant outputs to report (rad for the line of sight).
    prewarp_hz : float, optional
        Prewarp frequency of the Tustin law, Hz (None: plain Tustin).
    output_step_s : float, optional
        Upper bound on the spacing of the output points within a sample period, s.
    plant_side : control.StateSpace
        :func:`plant_side` of the plant and loop (formed at construction).
    n_unit : int
        Number of free eigenvalues at ``z = 1`` (formed at construction).
    """

    plant: control.StateSpace
    loop: PointingLoop
    observed: tuple[str, ...] = ("los_theta_x", "los_theta_y")
    prewarp_hz: float | None = None
    output_step_s: float = OUTPUT_STEP_S
    plant_side: control.StateSpace = field(init=False, repr=False)
    n_unit: int = field(init=False)
    _rows: tuple[list[int], list[int]] = field(init=False, repr=False)

    def __post_init__(self):
        if not (self.output_step_s > 0 and math.isfinite(self.output_step_s)):
            raise ValueError(f"output_step_s must be finite and > 0, got {self.output_step_s}")
        side = plant_side(self.plant, self.loop)
        outs = list(side.output_labels)
        object.__setattr__(self, "observed", tuple(self.observed))
        object.__setattr__(self, "plant_side", side)
        object.__setattr__(self, "n_unit", free_eigenvalue_count(self.plant, self.loop)
                           + len(self.loop.channels))
        object.__setattr__(self, "_rows", (
            _indices(outs, self.observed, "output", f"plant '{self.plant.name}'"),
            _indices(outs, [f"gyro_angle_{s}" for s in self.loop.sensor_outputs], "output",
                     side.name)))

    def at(self, rate_hz: float, delay_s: float = 0.0) -> SampledLoop:
        """The sampled loop at ``rate_hz`` with delay ``delay_s``.

        Parameters
        ----------
        rate_hz : float
            Sample rate, Hz (finite, > 0).
        delay_s : float, optional
            Computation delay, s (0 <= delay <= 1/rate).

        Returns
        -------
        SampledLoop
            The discrete closed loop.

        Raises
        ------
        ValueError
            If the rate is not finite and positive, or the delay is outside ``[0, T]``.
        """
        if not (rate_hz > 0 and math.isfinite(rate_hz)):
            raise ValueError(f"rate_hz must be finite and > 0, got {rate_hz}")
        T = 1.0 / rate_hz
        if not 0 <= delay_s <= T * (1 + 1e-12):
            raise ValueError(f"delay_s must lie in [0, T = {T:g} s], got {delay_s}")
        tau = min(float(delay_s), T)
        loop, side = self.loop, self.plant_side
        observed_rows, angle_rows = self._rows
        As, Bs, Cs, Ds = abcd(side)
        m = len(loop.channels)
        n_ext = Bs.shape[1] - m
        Bc = Bs[:, n_ext:]
        Co, Do, Cth = Cs[observed_rows], Ds[observed_rows][:, n_ext:], Cs[angle_rows]
        hold = _hold(As, Bc, T, tau)
        (Ad, Bd, Cd, Dd), law_labels = _digital_law(loop, T, self.prewarp_hz)
        na, nc = As.shape[0], Ad.shape[0]
        nup = m if tau > 0 else 0
        n = na + m + nc + nup
        sx, sm, sc, su = (slice(0, na), slice(na, na + m), slice(na + m, na + m + nc),
                          slice(na + m + nc, n))
        # law command c = Cc X + Dcg w_gyro; applied u = -(c + w_torque)
        Cc = np.zeros((m, n))
        Cc[:, sx], Cc[:, sm], Cc[:, sc] = Dd @ Cth / T, -Dd / T, Cd
        Dcg = Dd / T
        M = np.zeros((n, n))  # X+ = M X + Ng w_gyro + Bu u
        M[sx, sx] = hold.phi
        if nup:
            M[sx, su] = hold.gamma_prev
        M[sm, sx] = Cth
        M[sc, sx], M[sc, sm], M[sc, sc] = Bd @ Cth / T, -Bd / T, Ad
        Ng = np.zeros((n, m))
        Ng[sm], Ng[sc] = np.eye(m), Bd / T
        Bu = np.zeros((n, m))
        Bu[sx] = hold.gamma_now
        if nup:
            Bu[su] = np.eye(m)
        n_sub = max(1, math.ceil(T / self.output_step_s - 1e-9))
        H = np.zeros((n_sub, len(observed_rows), n))
        J = np.zeros((n_sub, len(observed_rows), 2 * m))
        Fx, Fw = -Cc, np.hstack([-Dcg, -np.eye(m)])  # u = Fx X + Fw w
        for j in range(n_sub):
            s = j * T / n_sub
            part = _hold(As, Bc, s, min(tau, s))
            current = s >= tau  # the command u[k] is in effect at t_k + s
            H[j][:, sx] = Co @ part.phi
            gain_now = Co @ part.gamma_now + (Do if current else 0.0)
            if nup:
                H[j][:, su] = Co @ part.gamma_prev + (0.0 if current else Do)
            H[j] += gain_now @ Fx
            J[j] = gain_now @ Fw
        theta_map = np.zeros((m, n))
        theta_map[:, sx] = Cth
        labels = (list(side.state_labels) + [f"mem_{s}" for s in loop.sensor_outputs]
                  + law_labels + [f"prev_cmd_{a}" for a in loop.actuator_inputs][:nup])
        return SampledLoop(
            period_s=T, delay_s=tau, prewarp_hz=self.prewarp_hz, plant_side=side,
            observed=self.observed, A=M - Bu @ Cc, B=np.hstack([Ng - Bu @ Dcg, -Bu]),
            state_labels=tuple(labels),
            input_labels=tuple([f"gyro_error_{s}" for s in loop.sensor_outputs]
                               + [f"torque_error_{a}" for a in loop.actuator_inputs]),
            theta_map=theta_map, command_map=Cc, command_gyro=Dcg, open_map=M,
            command_input=Bu, intersample_state=H, intersample_input=J, n_unit=self.n_unit)


@dataclass(frozen=True, eq=False)
class SampledDisturbance:
    """Open-loop (commands zero) response of a sampled loop's plant side to a disturbance.

    Attributes
    ----------
    t : numpy.ndarray
        Output grid ``j T/n_sub`` (N,), s, ``N = K n_sub``.
    gyro_angle : numpy.ndarray
        Accumulated gyro angles at the samples ``t_k`` (K, m), rad.
    outputs : numpy.ndarray
        Observed outputs (N, p), in the outputs' units (rad for the line of sight).
    """

    t: np.ndarray
    gyro_angle: np.ndarray
    outputs: np.ndarray

    @classmethod
    def from_response(cls, sampled: SampledLoop, response: TimeResponse) -> SampledDisturbance:
        """From a response of ``sampled.plant_side`` on its output grid (whole periods).

        Parameters
        ----------
        sampled : SampledLoop
            The sampled loop (from :meth:`LoopSampler.at`).
        response : TimeResponse
            Response of ``sampled.plant_side`` on ``t = 0, h, 2h, ...`` s with
            ``h = sampled.output_step_s``, over whole periods.

        Returns
        -------
        SampledDisturbance
            Gyro angles at the samples and the observed outputs.

        Raises
        ------
        ValueError
            If the response is not on that grid.
        """
        n_sub, h = sampled.samples_per_output, sampled.output_step_s
        t = np.asarray(response.t)
        if t.size % n_sub or not np.allclose(t, np.arange(t.size) * h, rtol=0, atol=1e-9 * h):
            raise ValueError(f"the response must be sampled on t = 0, {h:g}, ... s over a whole "
                             f"number of periods ({n_sub} points each)")
        names = list(response.output_names)
        ms = [s for s in names if s.startswith("gyro_angle_")]
        io = _indices(names, sampled.observed, "output", "the response")
        it = _indices(names, ms, "output", "the response")
        return cls(t=t, gyro_angle=response.y[::n_sub][:, it], outputs=response.y[:, io])


def crew_disturbance(sampled: SampledLoop, profile: ForceProfile, t_end_s: float,
                     inputs: Sequence[str]) -> SampledDisturbance:
    """Exact open-loop response to a crew-motion profile over whole periods up to ``t_end_s``.

    Parameters
    ----------
    sampled : SampledLoop
        The sampled loop (from :meth:`LoopSampler.at`).
    profile : ForceProfile
        Crew force profile (N).
    t_end_s : float
        End of the response, s (rounded to whole periods).
    inputs : sequence of str
        Names of the three force inputs (x, y, z) of the plant.

    Returns
    -------
    SampledDisturbance
        Gyro angles (rad) and observed outputs.
    """
    T, h = sampled.period_s, sampled.output_step_s
    k = int(math.floor(t_end_s / T + 1e-9)) + 1
    n = k * sampled.samples_per_output
    r = simulate_profile(sampled.plant_side, profile, (n - 1) * h, h, inputs)
    return SampledDisturbance.from_response(sampled, r)


@dataclass(frozen=True, eq=False)
class SampledResponse:
    """Response of a sampled loop.

    Attributes
    ----------
    t : numpy.ndarray
        Output times (N,), s.
    y : numpy.ndarray
        Observed outputs (N, p) (rad for the line of sight).
    command : numpy.ndarray
        Applied torque commands (K, m), N*m; ``command[k]`` acts from ``t_k + tau``.
    output_names : tuple of str
        Names of the columns of ``y``.
    """

    t: np.ndarray
    y: np.ndarray
    command: np.ndarray
    output_names: tuple[str, ...]


def _quantise(v: np.ndarray, step: float) -> np.ndarray:
    """Mid-tread quantiser: nearest multiple of ``step`` (halves round up)."""
    return step * np.floor(v / step + 0.5)


def simulate_sampled(sampled: SampledLoop, disturbance: SampledDisturbance,
                     gyro_step_rad: float = 0.0, torque_step_nm: float = 0.0) -> SampledResponse:
    """Sampled loop under a disturbance, optionally with quantised gyro angles and commands.

    The plant is stepped exactly between samples; quantisers are mid-tread. Starts at rest.

    Parameters
    ----------
    sampled : SampledLoop
        The sampled loop (from :meth:`LoopSampler.at`).
    disturbance : SampledDisturbance
        Open-loop response to the disturbance.
    gyro_step_rad : float, optional
        Quantisation step of the accumulated gyro angle, rad (0: no quantiser).
    torque_step_nm : float, optional
        Quantisation step of the command, N*m (0: no quantiser).

    Returns
    -------
    SampledResponse
        Observed outputs and applied commands (N*m).

    Raises
    ------
    ValueError
        If a quantisation step is negative.
    """
    if gyro_step_rad < 0 or torque_step_nm < 0:
        raise ValueError("quantisation steps must be >= 0")
    theta_d = disturbance.gyro_angle
    K, m = theta_d.shape
    A, B = sampled.A, sampled.B
    X = np.empty((K, A.shape[0]))
    W = np.zeros((K, 2 * m))
    x = np.zeros(A.shape[0])
    if gyro_step_rad == 0 and torque_step_nm == 0:
        W[:, :m] = theta_d
        drive = theta_d @ B[:, :m].T
        for k in range(K):
            X[k] = x
            x = A @ x + drive[k]
    else:
        Cth, Cc, Dcg = sampled.theta_map, sampled.command_map, sampled.command_gyro
        for k in range(K):
            X[k] = x
            theta = Cth @ x + theta_d[k]
            wg = theta_d[k] + (_quantise(theta, gyro_step_rad) - theta if gyro_step_rad else 0.0)
            c = Cc @ x + Dcg @ wg
            W[k, :m] = wg
            if torque_step_nm:
                W[k, m:] = _quantise(c, torque_step_nm) - c
            x = A @ x + B @ W[k]
    y = (np.einsum("kn,jpn->kjp", X, sampled.intersample_state)
         + np.einsum("kw,jpw->kjp", W, sampled.intersample_input)).reshape(disturbance.t.size, -1)
    command = -(X @ sampled.command_map.T + W[:, :m] @ sampled.command_gyro.T + W[:, m:])
    return SampledResponse(disturbance.t, disturbance.outputs + y, command, sampled.observed)


@dataclass(frozen=True)
class QuantisationNoise:
    """Observed-output noise of the additive white quantisation model (1-sigma).

    Attributes
    ----------
    output_names : tuple of str
        Names of the observed outputs.
    gyro_step_rad : float
        Gyro-angle quantisation step, rad.
    torque_step_nm : float
        Command quantisation step, N*m.
    window_s : float
        RPE window, s.
    rms_rad : tuple of float
        Each output's standard deviation averaged over the sample period, rad.
    norm_rms_rad : float
        RMS of the vector norm (root of the summed variances), rad.
    rpe_rad : tuple of float
        The same for the error minus its mean over the window, averaged over the window
        (window mean from the sample-instant process), rad.
    norm_rpe_rad : float
        The RPE of the vector norm, rad.
    band_hz : tuple of float
        Frequencies between which the central :data:`BAND_FRACTION` of the norm's
        variance lies, Hz.
    """

    output_names: tuple[str, ...]
    gyro_step_rad: float
    torque_step_nm: float
    window_s: float
    rms_rad: tuple[float, ...]
    norm_rms_rad: float
    rpe_rad: tuple[float, ...]
    norm_rpe_rad: float
    band_hz: tuple[float, float]


def _split_unit(A: np.ndarray, n_unit: int):
    """``A = Tf F Lf + Tr R Lr`` with F the ``n_unit`` eigenvalues nearest 1 (Schur, Sylvester)."""
    T, Z, nf, _ = schur_by_distance(A, lambda lam: np.abs(lam - 1.0), n_unit)
    if nf != n_unit:
        raise ValueError(f"could not separate {n_unit} eigenvalues at z = 1 (got {nf})")
    X = scipy.linalg.solve_sylvester(T[:nf, :nf], -T[nf:, nf:], -T[:nf, nf:])
    Zf, Zr = Z[:, :nf], Z[:, nf:]
    return (Zf, T[:nf, :nf], Zf.T - X @ Zr.T), (Zf @ X + Zr, T[nf:, nf:], Zr.T)


def _weighted_power_sum(A: np.ndarray, N: int) -> np.ndarray:
    """``sum_{l=0}^{N-1} (N - l) A^l`` for ``A`` without eigenvalue 1 (closed form)."""
    identity = np.eye(A.shape[0])
    S = np.linalg.inv(identity - A)
    return S @ (N * identity - A @ S @ (identity - np.linalg.matrix_power(A, N)))


def central_band_hz(freqs_hz: np.ndarray, power: np.ndarray,
                    fraction: float = BAND_FRACTION) -> tuple[float, float]:
    """Frequencies bounding the central ``fraction`` of ``int power df`` (trapezoid rule).

    Parameters
    ----------
    freqs_hz : numpy.ndarray
        Increasing frequencies, Hz.
    power : numpy.ndarray
        Power density on them, any unit per Hz.
    fraction : float, optional
        Central fraction of the integral (equal tails).

    Returns
    -------
    tuple of float
        ``(low, high)``, Hz; NaN when the integral is zero.
    """
    f, p = np.asarray(freqs_hz, float), np.asarray(power, float)
    cum = np.concatenate([[0.0], np.cumsum(np.diff(f) * (p[1:] + p[:-1]) / 2)])
    if not cum[-1] > 0:
        return (math.nan, math.nan)
    cum /= cum[-1]
    lo, hi = np.interp([(1 - fraction) / 2, (1 + fraction) / 2], cum, f)
    return float(lo), float(hi)


def quantisation_noise(sampled: SampledLoop, gyro_step_rad: float, torque_step_nm: float,
                       window_s: float = 10.0, n_freq: int = 600) -> QuantisationNoise:
    """Output noise of white quantisation errors (variance ``q^2/12`` per sample and channel).

    The ``n_unit`` modes at ``z = 1`` are split off; the noise must not reach the
    outputs through them. The stationary covariance of the rest comes from
    ``solve_discrete_lyapunov``; the band from the output spectrum.

    Parameters
    ----------
    sampled : SampledLoop
        The sampled loop (from :meth:`LoopSampler.at`).
    gyro_step_rad : float
        Gyro-angle quantisation step, rad (>= 0).
    torque_step_nm : float
        Command quantisation step, N*m (>= 0).
    window_s : float, optional
        RPE window, s (> 0).
    n_freq : int, optional
        Number of log-spaced frequencies for the band.

    Returns
    -------
    QuantisationNoise
        RMS and RPE (rad) per output and of the norm, and the central band (Hz).

    Raises
    ------
    ValueError
        If a step is negative or the window not positive, or the noise reaches a free
        mode that the outputs see (the variance would grow without bound).
    """
    if gyro_step_rad < 0 or torque_step_nm < 0 or not window_s > 0:
        raise ValueError("quantisation steps must be >= 0 and window_s > 0")
    m, T = sampled.n_channels, sampled.period_s
    var = np.diag([gyro_step_rad**2 / 12] * m + [torque_step_nm**2 / 12] * m)
    (Tf, F, Lf), (Tr, R, Lr) = _split_unit(sampled.A, sampled.n_unit)
    H, J, B = sampled.intersample_state, sampled.intersample_input, sampled.B
    scale = max(np.linalg.norm(H @ Tr, axis=(1, 2)).max() * np.linalg.norm(Lr @ B), 1e-300)
    power = Lf @ B
    for _ in range(F.shape[0]):
        leak = np.linalg.norm(H @ Tf @ power, axis=(1, 2)).max()
        if leak > 1e-8 * scale:
            raise ValueError("quantisation noise reaches a free mode (z = 1) that the outputs "
                             "see: their variance grows without bound")
        power = F @ power
    # the rest, balanced by a diagonal similarity (states mix rad, N*m and law integrals)
    R, bal = balance(R)
    Br, Hr = (Lr @ B) / bal[:, None], (H @ Tr) * bal[None, None, :]
    P = scipy.linalg.solve_discrete_lyapunov(R, Br @ var @ Br.T)
    V = np.mean(Hr @ P @ Hr.transpose(0, 2, 1) + J @ var @ J.transpose(0, 2, 1), axis=0)
    N = max(1, round(window_s / T))
    C0, J0 = Hr[0], J[0]
    R0 = C0 @ P @ C0.T + J0 @ var @ J0.T
    lagged = C0 @ (_weighted_power_sum(R, N) - N * np.eye(R.shape[0])) @ P @ C0.T
    if N > 1:
        lagged += C0 @ _weighted_power_sum(R, N - 1) @ Br @ var @ J0.T
    mean_var = (N * R0 + lagged + lagged.T) / N**2
    rpe_var = np.clip(np.diag(V) - np.diag(mean_var), 0.0, None)
    f = np.geomspace(1e-3, 0.5 / T, n_freq)
    spectrum = np.empty(f.size)
    eye = np.eye(R.shape[0])
    for i, fi in enumerate(f):
        G = C0 @ np.linalg.solve(np.exp(2j * np.pi * fi * T) * eye - R, Br) + J0
        spectrum[i] = np.real(np.trace(G @ var @ G.conj().T))
    return QuantisationNoise(
        output_names=sampled.observed, gyro_step_rad=float(gyro_step_rad),
        torque_step_nm=float(torque_step_nm), window_s=float(window_s),
        rms_rad=tuple(float(v) for v in np.sqrt(np.diag(V))),
        norm_rms_rad=float(math.sqrt(np.trace(V))),
        rpe_rad=tuple(float(v) for v in np.sqrt(rpe_var)),
        norm_rpe_rad=float(math.sqrt(rpe_var.sum())), band_hz=central_band_hz(f, spectrum))


def lowest_stable_rate_hz(make_loop: Callable[[float], SampledLoop], lo_hz: float,
                          hi_hz: float, rtol: float = 1e-3) -> float:
    """Stability boundary between an unstable rate ``lo_hz`` and a stable rate ``hi_hz``.

    Bisection on the logarithm of the rate to relative width ``rtol``.

    Parameters
    ----------
    make_loop : callable
        ``make_loop(rate_hz)`` builds the sampled loop.
    lo_hz : float
        A rate at which the loop is unstable, Hz.
    hi_hz : float
        A rate at which it is stable, Hz.
    rtol : float, optional
        Relative width of the final bracket.

    Returns
    -------
    float
        The stable end of the final bracket, Hz.

    Raises
    ------
    ValueError
        If the loop is not unstable at ``lo_hz`` and stable at ``hi_hz``.
    """
    if make_loop(lo_hz).stability().stable or not make_loop(hi_hz).stability().stable:
        raise ValueError(f"need an unstable loop at {lo_hz} Hz and a stable one at {hi_hz} Hz")
    lo, hi = lo_hz, hi_hz
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        if make_loop(mid).stability().stable:
            hi = mid
        else:
            lo = mid
    return hi
