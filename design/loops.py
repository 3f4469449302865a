"""Pointing loops: rate + position + integral control through sensor and actuator dynamics.

Each loop channel reads one rate output of the plant (a rate gyro on any named
body and axis) and drives one torque input. The chain of a channel is::

    plant rate --> gyro --> K_R + K_P/s + K_I/s^2 --> [filters] --> actuator --> plant torque

(the gyro rate is integrated twice for position and the integral of position,
seed L1339-1344). Feedback is negative: ``u = -chain(y) + v``.

Sensor: second-order gyro ``ws^2/(s^2 + 2 zs ws s + ws^2)`` (seed eq 122).
Actuators: second-order CMG (eq 123) or first-order gimbal torquer ``wT/(s + wT)``
(eqs 128-129). Filters: lead/lag and notch blocks.

:func:`close_loop` returns the closed loop as a ``control.StateSpace`` with the
plant's named signals; :func:`loop_transfer` breaks the loop at the actuator
input or the sensor output, all channels at once or one at a time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from arcsec.design.gains import PIDGains
from arcsec.design.lti import abcd

TWO_PI = 2 * np.pi


@dataclass(frozen=True)
class SecondOrderLag:
    """Unity-DC second-order lag ``w^2/(s^2 + 2 z w s + w^2)``.

    Attributes
    ----------
    freq_hz : float
        Natural frequency ``w / 2 pi``, Hz (> 0).
    damping : float
        Damping ratio ``z`` (dimensionless, > 0).
    """

    freq_hz: float
    damping: float

    def __post_init__(self):
        if not (self.freq_hz > 0 and 0 < self.damping and np.isfinite(self.freq_hz)):
            raise ValueError(f"second-order lag needs freq_hz > 0 and damping > 0, got "
                             f"{self.freq_hz} Hz, {self.damping}")

    def ss(self) -> tuple:
        """State-space realisation (states: output, output rate).

        Returns
        -------
        tuple of numpy.ndarray
            ``(A, B, C, D)`` of the block, A in 1/s, unity DC gain.
        """
        w, z = TWO_PI * self.freq_hz, self.damping
        return (np.array([[0.0, 1.0], [-w * w, -2 * z * w]]), np.array([[0.0], [w * w]]),
                np.array([[1.0, 0.0]]), np.zeros((1, 1)))


@dataclass(frozen=True)
class FirstOrderLag:
    """Unity-DC first-order lag ``w/(s + w)`` (gimbal torquer).

    Attributes
    ----------
    freq_hz : float
        Corner frequency ``w / 2 pi``, Hz (> 0).
    """

    freq_hz: float

    def __post_init__(self):
        if not (self.freq_hz > 0 and np.isfinite(self.freq_hz)):
            raise ValueError(f"first-order lag needs freq_hz > 0, got {self.freq_hz}")

    def ss(self) -> tuple:
        """State-space realisation (one state, the output).

        Returns
        -------
        tuple of numpy.ndarray
            ``(A, B, C, D)`` of the block, A in 1/s, unity DC gain.
        """
        w = TWO_PI * self.freq_hz
        return np.array([[-w]]), np.array([[w]]), np.array([[1.0]]), np.zeros((1, 1))


def Gyro(freq_hz: float, damping: float) -> SecondOrderLag:  # noqa: N802 - a named block
    """Second-order rate gyro (seed eq 122).

    Parameters
    ----------
    freq_hz : float
        Gyro natural frequency, Hz.
    damping : float
        Gyro damping ratio (dimensionless).

    Returns
    -------
    SecondOrderLag
        Unity-DC lag from true rate (rad/s) to measured rate (rad/s).
    """
    return SecondOrderLag(freq_hz, damping)


def CMG(freq_hz: float, damping: float) -> SecondOrderLag:  # noqa: N802
    """Second-order control-moment-gyro actuator (seed eq 123).

    Parameters
    ----------
    freq_hz : float
        Actuator natural frequency, Hz.
    damping : float
        Actuator damping ratio (dimensionless).

    Returns
    -------
    SecondOrderLag
        Unity-DC lag from commanded torque (N*m) to applied torque (N*m).
    """
    return SecondOrderLag(freq_hz, damping)


def Torquer(freq_hz: float) -> FirstOrderLag:  # noqa: N802
    """First-order gimbal torquer with time constant 1/(2 pi freq_hz) (seed eq 128).

    Parameters
    ----------
    freq_hz : float
        Torquer corner frequency, Hz.

    Returns
    -------
    FirstOrderLag
        Unity-DC lag from commanded torque (N*m) to applied torque (N*m).
    """
    return FirstOrderLag(freq_hz)


def lead_lag(zero_hz: float, pole_hz: float) -> tuple:
    """Unity-DC lead (pole above zero) or lag block ``(s/wz + 1)/(s/wp + 1)``.

    Parameters
    ----------
    zero_hz : float
        Zero corner ``wz / 2 pi``, Hz (> 0).
    pole_hz : float
        Pole corner ``wp / 2 pi``, Hz (> 0).

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of the block (one state), A in 1/s.

    Raises
    ------
    ValueError
        If a corner frequency is not positive.
    """
    wz, wp = TWO_PI * zero_hz, TWO_PI * pole_hz
    if not (wz > 0 and wp > 0):
        raise ValueError(f"lead/lag corner frequencies must be > 0, got {zero_hz}, {pole_hz}")
    # (wp/wz) (s + wz)/(s + wp) = (wp/wz) [1 + (wz - wp)/(s + wp)]
    return (np.array([[-wp]]), np.array([[1.0]]), np.array([[(wp / wz) * (wz - wp)]]),
            np.array([[wp / wz]]))


def notch(freq_hz: float, zeta_zero: float, zeta_pole: float) -> tuple:
    """Notch ``(s^2 + 2 zz w s + w^2)/(s^2 + 2 zp w s + w^2)`` at ``freq_hz`` (bending filter).

    Parameters
    ----------
    freq_hz : float
        Notch frequency ``w / 2 pi``, Hz (> 0).
    zeta_zero : float
        Damping ratio of the zeros ``zz`` (dimensionless, >= 0; 0 is a full notch).
    zeta_pole : float
        Damping ratio of the poles ``zp`` (dimensionless, > 0).

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of the block (two states), A in 1/s, unity DC and high-frequency gain.

    Raises
    ------
    ValueError
        If ``freq_hz`` or ``zeta_pole`` is not positive, or ``zeta_zero`` is negative.
    """
    w = TWO_PI * freq_hz
    if not (w > 0 and zeta_pole > 0 and zeta_zero >= 0):
        raise ValueError("notch needs freq_hz > 0, zeta_pole > 0 and zeta_zero >= 0")
    A = np.array([[0.0, 1.0], [-w * w, -2 * zeta_pole * w]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[0.0, 2 * (zeta_zero - zeta_pole) * w]])
    return A, B, C, np.ones((1, 1))


def rate_position_integral(gains: PIDGains) -> tuple:
    """``K_R + K_P/s + K_I/s^2`` acting on a measured rate; states: angle, integral of angle.

    Parameters
    ----------
    gains : PIDGains
        Rate (N*m*s/rad), position (N*m/rad) and integral (N*m/(rad*s)) gains.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of the block from rate (rad/s) to torque command (N*m).
    """
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[gains.K_P, gains.K_I]])
    return A, B, C, np.array([[gains.K_R]])


def series(*blocks: tuple) -> tuple:
    """Series connection of SISO ``(A, B, C, D)`` blocks, first block first.

    Parameters
    ----------
    *blocks : tuple of numpy.ndarray
        ``(A, B, C, D)`` of each block; the output of one drives the next.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)`` of the block chain, states of the first block first.
    """
    sizes = [blk[0].shape[0] for blk in blocks]
    n = sum(sizes)
    A, B = np.zeros((n, n)), np.zeros((n, blocks[0][1].shape[1]))
    C, D = np.zeros((blocks[0][1].shape[1], 0)), np.eye(blocks[0][1].shape[1])  # y = u
    start = 0
    for (A2, B2, C2, D2), size in zip(blocks, sizes, strict=True):
        end = start + size
        A[start:end, :start] = B2 @ C      # driven by the chain so far
        A[start:end, start:end] = A2
        B[start:end] = B2 @ D
        C = np.hstack([D2 @ C, C2])
        D = D2 @ D
        start = end
    return A, B, C, D


@dataclass(frozen=True)
class LoopChannel:
    """One loop: sensed rate output, driven torque input, gains and the blocks between.

    Attributes
    ----------
    sensor_output : str
        Name of the plant rate output the gyro reads (rad/s).
    actuator_input : str
        Name of the plant torque input the actuator drives (N*m).
    gains : PIDGains
        Rate, position and integral gains (SI).
    sensor : SecondOrderLag, optional
        Gyro dynamics (None: an ideal sensor).
    actuator : SecondOrderLag or FirstOrderLag, optional
        Actuator dynamics (None: an ideal actuator).
    filters : tuple, optional
        ``(A, B, C, D)`` filter blocks between the controller and the actuator.
    """

    sensor_output: str
    actuator_input: str
    gains: PIDGains
    sensor: SecondOrderLag | None = None
    actuator: SecondOrderLag | FirstOrderLag | None = None
    filters: tuple = field(default=())

    def chain(self) -> tuple:
        """The channel's chain from plant rate (rad/s) to plant torque (N*m), without the sign.

        Built once per channel (a sweep closes one loop several times: the nominal
        loop, the stiffness family, the sensitivities); each call returns fresh copies.

        Returns
        -------
        tuple of numpy.ndarray
            ``(A, B, C, D)`` of the block chain: sensor, controller, filters, actuator.
        """
        if "_chain" not in self.__dict__:
            blocks = [b.ss() for b in (self.sensor,) if b is not None]
            blocks.append(rate_position_integral(self.gains))
            blocks.extend(self.filters)
            if self.actuator is not None:
                blocks.append(self.actuator.ss())
            object.__setattr__(self, "_chain", series(*blocks))  # frozen: a cache, not a field
        return tuple(m.copy() for m in self.__dict__["_chain"])


@dataclass(frozen=True)
class PointingLoop:
    """A set of loop channels closed around one plant.

    Attributes
    ----------
    channels : tuple of LoopChannel
        The channels, closed together.
    """

    channels: tuple[LoopChannel, ...]

    @property
    def sensor_outputs(self) -> list[str]:
        """Plant outputs the channels read, in channel order."""
        return [c.sensor_output for c in self.channels]

    @property
    def actuator_inputs(self) -> list[str]:
        """Plant inputs the channels drive, in channel order."""
        return [c.actuator_input for c in self.channels]


def _index(names: list[str], wanted: list[str], what: str, plant_name: str) -> list[int]:
    missing = [w for w in wanted if w not in names]
    if missing:
        import difflib

        hints = [difflib.get_close_matches(m, names, n=1) for m in missing]
        hint = "; ".join(f"'{m}'" + (f" (did you mean '{h[0]}'?)" if h else "")
                         for m, h in zip(missing, hints, strict=True))
        raise KeyError(f"plant '{plant_name}' has no {what} {hint}")
    return [names.index(w) for w in wanted]


def _controller(loop: PointingLoop) -> tuple:
    """Block-diagonal MIMO chain of all channels (rates in, torques out)."""
    parts = [c.chain() for c in loop.channels]
    n = sum(p[0].shape[0] for p in parts)
    m = len(parts)
    A, B, C, D = np.zeros((n, n)), np.zeros((n, m)), np.zeros((m, n)), np.zeros((m, m))
    i = 0
    for j, (a, b, c, d) in enumerate(parts):
        k = a.shape[0]
        A[i:i + k, i:i + k], B[i:i + k, j], C[j, i:i + k], D[j, j] = a, b[:, 0], c[0], d[0, 0]
        i += k
    return A, B, C, D


def _controller_state_names(loop: PointingLoop) -> list[str]:
    names = []
    for c in loop.channels:
        n = c.chain()[0].shape[0]
        names += [f"ctrl_{c.actuator_input}_x{i}" for i in range(n)]
    return names


@dataclass(frozen=True)
class _Wiring:
    """Plant and controller matrices with the loop-channel indices resolved."""

    Ap: np.ndarray
    Bp: np.ndarray
    Cp: np.ndarray
    Dp: np.ndarray
    Ak: np.ndarray
    Bk: np.ndarray
    Ck: np.ndarray
    Dk: np.ndarray
    iu: list[int]
    iy: list[int]

    def A(self, cut_actuation=(), cut_sensing=()) -> np.ndarray:
        """Closed-loop A with the given channels cut at the actuator or at the sensor."""
        act = np.ones(len(self.iu))
        act[list(cut_actuation)] = 0.0
        sen = np.ones(len(self.iy))
        sen[list(cut_sensing)] = 0.0
        Bu = self.Bp[:, self.iu] * act
        Cy = self.Cp[self.iy] * sen[:, None]
        return np.block([[self.Ap - Bu @ self.Dk @ Cy, -Bu @ self.Ck],
                         [self.Bk @ Cy, self.Ak]])


def _wiring(plant: control.StateSpace, loop: PointingLoop) -> _Wiring:
    Ap, Bp, Cp, Dp = abcd(plant)
    iu = _index(list(plant.input_labels), loop.actuator_inputs, "input", plant.name)
    iy = _index(list(plant.output_labels), loop.sensor_outputs, "output", plant.name)
    if np.any(Dp[np.ix_(iy, iu)]):
        raise ValueError("the plant has direct feedthrough from actuator to sensor; "
                         "pointing loops support strictly proper plants only")
    return _Wiring(Ap, Bp, Cp, Dp, *_controller(loop), iu, iy)


def closed_loop_matrices(plant: control.StateSpace, loop: PointingLoop) -> tuple:
    """``(A, B, C, D)`` of :func:`close_loop` as plain arrays (no signal bookkeeping).

    Parameters
    ----------
    plant : control.StateSpace
        The open-loop plant with named rate outputs and torque inputs.
    loop : PointingLoop
        The channels to close.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C, D)``: plant states then controller states; inputs and outputs as in
        :func:`close_loop`.
    """
    w = _wiring(plant, loop)
    nk = w.Ak.shape[0]
    B = np.vstack([w.Bp, np.zeros((nk, w.Bp.shape[1]))])
    C = np.vstack([np.hstack([w.Cp, np.zeros((w.Cp.shape[0], nk))]),
                   np.hstack([w.Dk @ w.Cp[w.iy], w.Ck])])
    D = np.vstack([w.Dp, np.zeros((len(w.iu), w.Bp.shape[1]))])
    return w.A(), B, C, D


def complementary_sensitivity(plant: control.StateSpace, loop: PointingLoop) -> tuple:
    """Closed loop from a torque added at each actuator input to that channel's chain output.

    With every channel closed, ``T_i(s) = C[i] (sI - A)^-1 B[:, i]`` is the
    complementary sensitivity ``L_i / (1 + L_i)`` of the loop-at-a-time loop
    transfer ``L_i`` broken at actuator ``i`` (:func:`loop_transfer`), and
    ``1 - T_i`` its sensitivity: every channel's margins from one closed-loop
    ``A``.

    Parameters
    ----------
    plant : control.StateSpace
        The open-loop plant (strictly proper from actuators to sensors).
    loop : PointingLoop
        The channels, all closed.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B, C)``: ``A`` of :func:`closed_loop_matrices` (1/s), ``B`` one column
        per channel (its actuator input, N*m), ``C`` one row per channel (its chain
        output, N*m); no feedthrough.
    """
    w = _wiring(plant, loop)
    nk = w.Ak.shape[0]
    B = np.vstack([w.Bp[:, w.iu], np.zeros((nk, len(w.iu)))])
    C = np.hstack([w.Dk @ w.Cp[w.iy], w.Ck])
    return w.A(), B, C


def close_loop(plant: control.StateSpace, loop: PointingLoop) -> control.StateSpace:
    """Closed loop of ``plant`` with ``loop`` as a named ``control.StateSpace``.

    Parameters
    ----------
    plant : control.StateSpace
        The open-loop plant with named rate outputs (rad/s) and torque inputs (N*m).
    loop : PointingLoop
        The channels to close (negative feedback).

    Returns
    -------
    control.StateSpace
        Inputs: every plant input (an actuator input adds to the controller's torque).
        Outputs: every plant output, then ``cmd_<actuator input>`` (N*m): the chain
        output, whose negative is the torque the controller applies.
    """
    return control.ss(*closed_loop_matrices(plant, loop), name=f"{plant.name}-closed",
                      states=list(plant.state_labels) + _controller_state_names(loop),
                      inputs=list(plant.input_labels),
                      outputs=list(plant.output_labels) + [f"cmd_{n}"
                                                           for n in loop.actuator_inputs])


def loop_transfer(plant: control.StateSpace, loop: PointingLoop, at: str = "actuator",
                  channel: int | None = None) -> control.StateSpace:
    """Loop transfer for margins, negative-feedback convention (closed loop = feedback(L, 1)).

    Parameters
    ----------
    plant : control.StateSpace
        The open-loop plant.
    loop : PointingLoop
        The channels.
    at : {"actuator", "sensor"}, optional
        Break point: at the actuator input, ``L = K P`` (N*m per N*m), or at the sensor
        output, ``L = P K`` (rad/s per rad/s).
    channel : int, optional
        None breaks every channel (square MIMO L); ``i`` breaks channel ``i`` with the
        others closed (loop-at-a-time, SISO L).

    Returns
    -------
    control.StateSpace
        The loop transfer, inputs ``<signal>_in`` and outputs ``<signal>_out``.

    Raises
    ------
    IndexError
        If ``channel`` is not a channel index.
    ValueError
        If ``at`` is neither "actuator" nor "sensor".
    """
    if at not in ("actuator", "sensor"):
        raise ValueError(f"break point must be 'actuator' or 'sensor', got '{at}'")
    m = len(loop.channels)
    if channel is not None and not 0 <= channel < m:
        raise IndexError(f"loop has {m} channels (0..{m - 1}); no channel {channel}")
    S = list(range(m)) if channel is None else [channel]
    w = _wiring(plant, loop)
    nk = w.Ak.shape[0]
    if at == "actuator":
        # inject at the plant input, read the chain output c; L = K P maps v -> c
        A = w.A(cut_actuation=S)
        B = np.vstack([w.Bp[:, [w.iu[i] for i in S]], np.zeros((nk, len(S)))])
        Cy = w.Cp[w.iy]
        C = np.hstack([w.Dk[S] @ Cy, w.Ck[S]])
        names = [loop.actuator_inputs[i] for i in S]
    else:
        # inject at the chain input, read the plant output y; y = -P K v so L = -(v -> y)
        A = w.A(cut_sensing=S)
        Bu = w.Bp[:, w.iu]
        B = np.vstack([-Bu @ w.Dk[:, S], w.Bk[:, S]])
        C = -np.hstack([w.Cp[[w.iy[i] for i in S]], np.zeros((len(S), nk))])
        names = [loop.sensor_outputs[i] for i in S]
    return control.ss(A, B, C, np.zeros((len(S), len(S))),
                      inputs=[f"{n}_in" for n in names], outputs=[f"{n}_out" for n in names],
                      name=f"L_{at}_{'all' if channel is None else channel}")


def free_eigenvalue_count(plant: control.StateSpace, loop: PointingLoop,
                          rtol: float = 1e-9) -> int:
    """Number of closed-loop eigenvalues that sit exactly at the origin, from structure.

    Two sources, both exact:

    * each channel integrates a measured rate twice, and the integral of a rate
      of a plant angle duplicates that angle, which leaves one free offset per
      channel;
    * a conserved quantity of the plant (a left null vector ``w`` of ``A``, e.g.
      total angular momentum of a free-floating vehicle) stays conserved when no
      loop actuator changes it (``w^T B_act = 0``; internal hinge torques do
      not). Each belongs to a free rigid mode, a Jordan pair at the origin.

    Parameters
    ----------
    plant : control.StateSpace
        The open-loop plant.
    loop : PointingLoop
        The channels.
    rtol : float, optional
        Relative tolerance for a left null vector of ``A`` and for ``w^T B_act = 0``.

    Returns
    -------
    int
        Number of free eigenvalues at the origin.
    """
    w = _wiring(plant, loop)
    U, s, _ = np.linalg.svd(w.Ap)
    left_null = U[:, s <= rtol * max(s[0], 1.0)]
    if left_null.size:
        coupled = left_null.T @ w.Bp[:, w.iu]
        sv = np.linalg.svd(coupled, compute_uv=False)
        scale = max(np.linalg.norm(w.Bp[:, w.iu]), 1.0)
        conserved = left_null.shape[1] - int(np.sum(sv > rtol * scale))
    else:
        conserved = 0
    return 2 * conserved + len(loop.channels)
