"""Study: the leveling mechanism of seed 001 (L1433-1679): plant, PID per option, limits.

Before the drop the capsule axis must be within 0.1° of the local vertical
(L1437-1441). The seed says a simple PID holds it to 0.01° with either actuator:
option 1, a torque motor at the capsule-gondola joint needing about 400 N·m
(L1551-1564), and option 2, the x-y translator that moves the joint laterally
(L1565-1582, chosen, L1586-1593). Its Simulink figures are lost, so this study
rebuilds the plant (:mod:`plants.leveling`), loop-shapes a PID per option
(:func:`design.pid.best_loop_shaped_pid`: smallest sensitivity at the 22-s
train mode with a disk-margin floor, stable on the ±20 % mass and inertia
corners, verified by :func:`design.margins.loop_margins`), and tests the claims
with the actuator limits enforced in time.

Option 2 is modelled two ways, because the seed does not say how the capsule
hangs from the translator: ``pinned`` (the reference's reading: a free pin on
the carriage) and ``clamped`` (the hardware drawing: the release hub bolted to
the payload support, L1597-1601). The trade uses the clamped model.

Swings are amplitudes of the shroud (train) angle. Hold runs start in the
closed-loop train mode (the loop already leveling); capture runs switch the
loop on during a free swing; shear runs start at rest in the wind of the
buoyancy oscillation. The largest swing each option holds within 0.01° and 0.1°
comes from the closed-loop train mode (residual tilt and actuator demand per
degree) and the limits; the time runs check it.

Simulation: plant, PID and actuator servo are one continuous linear system; the
actuator command is sampled every ``dt_s`` and held (exact zero-order-hold
discretisation), and the limiter acts on the held value, with back-calculation
anti-windup of the PID integrator. Option 1: the torque is clipped at
``torque_limit_nm``. Option 2: the thrust cylinder is a position servo whose
acceleration is limited each step so that the stroke, the speed and the thrust
(the load from the plant state plus the effective moving mass times the
acceleration) all stay inside their limits.

The seed's drag, wind and actuator numbers are SI floats in :class:`Config`
because ``plants/units.py`` has no area, density, velocity or power dimension
for ``leveling.toml`` yet.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import control
import numpy as np
import pandas as pd
import scipy.linalg

from arcsec.design.freqresp import SisoResponse
from arcsec.design.locus import root_locus
from arcsec.design.margins import loop_margins
from arcsec.design.modal import closed_loop_bandwidth, damping_table
from arcsec.design.pid import PIDChoice, best_loop_shaped_pid
from arcsec.design.timeresponse import foh_discretise
from arcsec.plants.leveling.pendulum import (
    G,
    Pendulum,
    build_leveling,
    equivalent_drag_damping,
    load_leveling_params,
    prescribe,
    static_response,
)
from arcsec.plants.second_order import SecondOrderModel
from arcsec.studies.framework.base import DEVIATES, SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.figures import plt

NAME = "leveling-mechanism"
TITLE = "Leveling mechanism: balloon-shroud-gondola-capsule pendulum, two actuator options"
REPRODUCES = ("seed001:H9", "seed001:H10", "seed001:H11", "seed001:H12", "seed001:H13",
              "seed001:H14", "seed001:H15", "seed001:H16")

DEG = math.pi / 180
ARCMIN = DEG / 60
FINE_DEG, REQUIREMENT_DEG = 0.01, 0.1
OPTIONS = {"option 1 (torque)": "torque", "option 2 clamped": "clamped_slider",
           "option 2 pinned": "pinned_slider"}
REFERENCE_PERIODS_S = {"train pendulum": 22.3, "balloon rocking": 7.6, "capsule": 2.6,
                       "gondola": 1.2}


@dataclass(frozen=True)
class Config:
    # environment (seed L1462-1531; reference 6.3)
    air_density_kg_m3: float = 3.851e-3      # L1529 (exponent inferred)
    drag_coefficient: float = 0.5            # L1531
    cross_section_m2: float = 14000.0        # L1528
    shear_per_s: float = 0.04                # L1494: 40 m/s per km
    oscillation_amplitude_m: float = 300.0   # L1527
    shear_periods_s: tuple[float, ...] = (200.0, 300.0)   # L1464-1465
    swings_arcmin: tuple[float, ...] = (60.0, 20.0, 10.0)  # L1479-1486: 1 deg, MAXIMA, MSAM
    # actuators (L1561-1562, L1603, L1627-1636); the servo is assumed
    torque_limit_nm: float = 400.0
    stroke_m: float = 0.165
    speed_m_s: float = 0.089
    thrust_n: float = 6227.0                 # 635 kgf = 1400 lbf
    power_peak_w: float = 885.0
    power_continuous_w: float = 427.0
    servo_bandwidth_hz: float = 5.0
    servo_damping: float = 0.7
    # loop shaping: grid of crossovers (Hz) per option and shapes; 5 Hz = sample rate / 20
    torque_crossovers_hz: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0)
    slider_crossovers_hz: tuple[float, ...] = (0.1, 0.2, 0.3, 0.5, 1.0, 2.0)
    phase_margins_deg: tuple[float, ...] = (40.0, 60.0, 90.0, 120.0)
    integral_ratios: tuple[float, ...] = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
    rolloff_ratios: tuple[float, ...] = (3.0, 5.0, 8.0)
    min_disk_margin: float = 0.5
    robustness_factors: tuple[float, ...] = (0.8, 1.2)  # mass and inertia of gondola, capsule
    damping_sensitivity: tuple[float, ...] = (0.001, 0.003, 0.01, 0.03)
    # simulation
    dt_s: float = 0.01
    swing_duration_s: float = 120.0
    settle_s: float = 30.0


# ----------------------------------------------------------------------------- plants
def _half_rho_cd_area(config: Config) -> float:
    """``k = ρ C_d A / 2`` of the balloon (kg/m)."""
    return 0.5 * config.air_density_kg_m3 * config.drag_coefficient * config.cross_section_m2


def _passive_mode(model, period_guess_s: float) -> tuple[float, np.ndarray]:
    """(frequency Hz, shape) of the passive mode (slider locked) nearest ``period_guess_s``.

    The shape is over ``model.coords`` (slider 0), scaled to ``shroud_theta = 1``
    (the train swing).
    """
    keep = [i for i, c in enumerate(model.coords) if c not in ("balloon_y", "slider_u")]
    w2, phi = scipy.linalg.eigh(model.K[np.ix_(keep, keep)], model.M[np.ix_(keep, keep)])
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    k = int(np.argmin(np.abs(f - 1 / period_guess_s)))
    shape = np.zeros(len(model.coords))
    shape[keep] = phi[:, k] / phi[keep.index(model.coords.index("shroud_theta")), k]
    return float(f[k]), shape


def _capsule_share(pend: Pendulum, joint: str) -> float:
    """|capsule_theta / shroud_theta| in the free train-pendulum mode of a variant."""
    model = build_leveling(pend, joint, vertical=False)
    _, shape = _passive_mode(model, REFERENCE_PERIODS_S["train pendulum"])
    name = "capsule_theta" if "capsule_theta" in model.coords else "gondola_theta"
    return abs(float(shape[model.coords.index(name)]))


def _calm_drag(pend: Pendulum, config: Config, swing_rad: float) -> float:
    """Describing-function drag (N*s/m) for the balloon's own speed in a train swing."""
    model = build_leveling(pend, "torque", vertical=False)
    f, shape = _passive_mode(model, REFERENCE_PERIODS_S["train pendulum"])
    speed = 2 * np.pi * f * abs(shape[model.coords.index("balloon_x")]) * swing_rad
    return equivalent_drag_damping(_half_rho_cd_area(config), speed)


def _shear_drag(pend: Pendulum, config: Config, period_s: float) -> float:
    """Describing-function drag (N*s/m) consistent with the relative wind of the shear case.

    The wind ``shear * A_osc * sin(2π t / T)`` and the balloon's response to it
    through the linearised drag are iterated to a fixed point on the relative
    speed amplitude.
    """
    wind = config.shear_per_s * config.oscillation_amplitude_m
    omega = 2 * np.pi / period_s
    drag = equivalent_drag_damping(_half_rho_cd_area(config), wind)
    for _ in range(100):
        ss = build_leveling(pend, "torque", drag, vertical=False).to_statespace()
        vx = SisoResponse(ss[ss.output_labels.index("balloon_vx"),
                             ss.input_labels.index("wind_speed")]).at(omega)
        new = equivalent_drag_damping(_half_rho_cd_area(config), abs(1 - vx) * wind)
        if abs(new - drag) <= 1e-10 * drag:
            return new
        drag = new
    raise RuntimeError("the drag describing function did not converge")


def _shear_tilt_deg(pend: Pendulum, config: Config, period_s: float, drag: float) -> float:
    """Amplitude (deg) of the free capsule's tilt in the shear case: the apparent vertical."""
    ss = build_leveling(pend, "torque", drag, vertical=False).to_statespace()
    g = SisoResponse(ss[ss.output_labels.index("capsule_theta"),
                        ss.input_labels.index("wind_speed")]).at(2 * np.pi / period_s)
    return abs(g) * config.shear_per_s * config.oscillation_amplitude_m / DEG


@dataclass(frozen=True)
class _Plant:
    """One option's plant for design and simulation.

    ``ss`` has inputs ``[actuator, wind_speed]``: the joint torque (N*m) for
    option 1, the slider acceleration (m/s^2) for option 2 (kinematic slider).
    ``design`` is the SISO plant from the actuator command (torque, or the
    servo's position command in m) to ``capsule_theta`` (rad), see :func:`_with_hold`.
    ``servo`` is the (bandwidth rad/s, damping) of the slider's position servo
    ``a = w² (u_d - u) - 2 z w u'``; ``servo_row`` is its feedback part per state.
    """

    joint: str
    model: SecondOrderModel
    ss: control.StateSpace
    design: control.StateSpace
    servo: tuple[float, float] | None = None
    servo_row: np.ndarray | None = None

    def output(self, name: str) -> int:
        return self.ss.output_labels.index(name)


def _plant(pend: Pendulum, joint: str, config: Config, drag: float) -> _Plant:
    model = build_leveling(pend, joint, drag, vertical=False)
    if joint == "torque":
        full = model.to_statespace()
        cols = [full.input_labels.index(n) for n in ("joint_torque", "wind_speed")]
        ss = control.ss(full.A, full.B[:, cols], full.C, full.D[:, cols],
                        states=full.state_labels, outputs=full.output_labels,
                        inputs=["joint_torque", "wind_speed"])
        y = ss.output_labels.index("capsule_theta")
        design = control.ss(ss.A, ss.B[:, [0]], ss.C[[y]], ss.D[[y]][:, [0]],
                            states=ss.state_labels)
        return _Plant(joint, model, ss, _with_hold(design, config))
    ss = prescribe(model, "slider_u", "slider_force")
    w, z = 2 * np.pi * config.servo_bandwidth_hz, config.servo_damping
    row = np.zeros(ss.nstates)
    row[ss.state_labels.index("slider_u")] = -w**2
    row[ss.state_labels.index("slider_u_dot")] = -2 * z * w
    y = ss.output_labels.index("capsule_theta")
    design = control.ss(ss.A + ss.B[:, [0]] @ row[None], ss.B[:, [0]] * w**2,
                        ss.C[[y]] + ss.D[[y]][:, [0]] @ row[None], ss.D[[y]][:, [0]] * w**2,
                        states=ss.state_labels)
    return _Plant(joint, model, ss, _with_hold(design, config), (w, z), row)


def _with_hold(design: control.StateSpace, config: Config) -> control.StateSpace:
    """``design`` without the balloon drift position, behind a Padé (2, 2) delay of half
    the actuator sample period.

    The drift position ``balloon_x`` feeds no state (zero column of ``A``) and
    the capsule tilt does not read it, so dropping it is exact; it would leave a
    closed-loop eigenvalue at the origin.
    """
    i = design.state_labels.index("balloon_x")
    if np.any(design.A[:, i]) or np.any(design.C[:, i]):
        raise ValueError("balloon_x is not a free drift in this plant")
    keep = [j for j in range(design.nstates) if j != i]
    reduced = control.ss(design.A[np.ix_(keep, keep)], design.B[keep], design.C[:, keep],
                         design.D)
    return control.series(control.ss(control.tf(*control.pade(config.dt_s / 2, 2))), reduced)


# ---------------------------------------------------------------------------- design
def _n_rigid(joint: str) -> int:
    """Closed-loop eigenvalues of the design loop at the origin: for the pinned joint the
    PID integrator, whose state the plant's zeros at the origin leave unobservable."""
    return 1 if joint == "pinned_slider" else 0


def _design(pend: Pendulum, joint: str, config: Config, drag: float,
            robust: bool = True) -> PIDChoice:
    plant = _plant(pend, joint, config, drag)
    corners = ()
    if robust:
        corners = tuple(_plant(pend.scaled(m, i), joint, config, drag).design
                        for m in config.robustness_factors for i in config.robustness_factors)
    crossovers = config.torque_crossovers_hz if joint == "torque" else config.slider_crossovers_hz
    f_train, _ = _passive_mode(plant.model, REFERENCE_PERIODS_S["train pendulum"])
    return best_loop_shaped_pid(
        plant.design, f_train, crossovers_hz=crossovers, phase_margins_deg=config.phase_margins_deg,
        integral_ratios=config.integral_ratios, rolloff_ratios=config.rolloff_ratios,
        min_disk_margin=config.min_disk_margin, n_rigid=_n_rigid(joint), also_stable_on=corners)


# ------------------------------------------------------------------------ simulation
@dataclass(frozen=True, eq=False)
class _Run:
    """A simulated case: time (s), outputs (rad, m, N, ...), actuator and the saturation flag."""

    t: np.ndarray
    outputs: dict[str, np.ndarray]
    actuator: np.ndarray
    saturated: np.ndarray


def _closed_matrices(plant: _Plant, choice: PIDChoice):
    """Continuous (A, B_act, B_wind, B_windup, C_cmd) of plant + PID, actuator input open.

    The PID reads ``-capsule_theta``; ``C_cmd`` gives its command (torque, or the
    servo position command). ``B_windup`` feeds the back-calculation anti-windup
    signal (achievable minus commanded) into the PID integrator with tracking
    time ``sqrt(T_i T_d) = sqrt(kd / ki)`` (``T_i = kp / ki`` without a derivative).
    States: plant states, then the PID's three.
    """
    ss = plant.ss
    pid = choice.pid
    Ak, Bk, Ck = pid.matrices()
    n = ss.nstates
    y = plant.output("capsule_theta")
    A = np.block([[ss.A, np.zeros((n, 3))], [-Bk @ ss.C[[y]], Ak]])
    B_act = np.vstack([ss.B[:, [0]], -Bk * ss.D[y, 0]])
    B_wind = np.vstack([ss.B[:, [1]], -Bk * ss.D[y, 1]])
    B_windup = np.zeros((n + 3, 1))
    tracking = math.sqrt(pid.kd / pid.ki) if pid.kd else pid.kp / pid.ki
    B_windup[n + 2, 0] = 1.0 / (pid.ki * tracking)
    C_cmd = np.hstack([np.zeros((1, n)), Ck])
    return A, B_act, B_wind, B_windup, C_cmd


def _linear_closed_loop(plant: _Plant, choice: PIDChoice) -> control.StateSpace:
    """The unlimited closed loop: input ``wind_speed``, outputs of the plant plus the actuator."""
    A, B_act, B_wind, _, C_cmd = _closed_matrices(plant, choice)
    if plant.servo is None:
        act = C_cmd
    else:
        w = plant.servo[0]
        act = w**2 * C_cmd + np.hstack([plant.servo_row, np.zeros(3)])[None]
    Ax = np.hstack([plant.ss.C, np.zeros((plant.ss.noutputs, 3))])
    C = np.vstack([Ax + plant.ss.D[:, [0]] @ act, act])
    D = np.vstack([plant.ss.D[:, [1]], [[0.0]]])
    return control.ss(A + B_act @ act, B_wind, C, D,
                      outputs=list(plant.ss.output_labels) + ["actuator"], inputs=["wind_speed"])


def _simulate(plant: _Plant, choice: PIDChoice, config: Config, x0: np.ndarray,
              wind: np.ndarray) -> _Run:
    """Fixed-step simulation with the actuator held for ``dt_s`` and limited each step.

    ``x0`` holds the plant states followed by the PID's three.
    """
    A, B_act, B_wind, B_windup, C_cmd = _closed_matrices(plant, choice)
    disc = foh_discretise((A, np.hstack([B_act, B_wind, B_windup]),
                           np.zeros((1, A.shape[0])), np.zeros((1, 3))), config.dt_s)
    phi, gamma = disc.phi, disc.gamma0 + disc.gamma1  # zero-order hold
    limiter = (_TorqueLimiter(config, C_cmd) if plant.servo is None
               else _SliderLimiter(plant, config, C_cmd))
    steps = wind.size
    X = np.empty((steps, A.shape[0]))
    act = np.zeros(steps)
    sat = np.zeros(steps, dtype=bool)
    forced = np.outer(wind, gamma[:, 1])
    g_act, g_windup = gamma[:, 0].copy(), gamma[:, 2].copy()
    x = np.asarray(x0, dtype=float).copy()
    for k in range(steps):
        X[k] = x
        a, sat[k], windup = limiter(limiter.rows @ x, wind[k])
        act[k] = a
        x = phi @ x + forced[k] + g_act * a + g_windup * windup
    ss = plant.ss
    y = X[:, :ss.nstates] @ ss.C.T + np.outer(act, ss.D[:, 0]) + np.outer(wind, ss.D[:, 1])
    outputs = {name: y[:, i] for i, name in enumerate(ss.output_labels)}
    return _Run(config.dt_s * np.arange(steps), outputs, act, sat)


class _TorqueLimiter:
    """Torque clipped at the motor limit; anti-windup signal = applied minus commanded.

    ``rows`` maps the closed-loop state to the PID command.
    """

    def __init__(self, config: Config, C_cmd: np.ndarray):
        self.rows, self.limit = C_cmd, config.torque_limit_nm

    def __call__(self, r, wind):
        command = float(r[0])
        if abs(command) <= self.limit:
            return command, False, 0.0
        torque = math.copysign(self.limit, command)
        return torque, True, torque - command


class _SliderLimiter:
    """Acceleration of the thrust cylinder: servo law, then stroke, speed and thrust limits.

    Returns (acceleration, limited?, anti-windup signal = stroke-clipped minus
    commanded position). Over one step of constant acceleration ``a`` the end
    position, the end speed and the thrust ``F = F_x x + F_w w + m a`` (``m``
    the effective moving mass) must stay inside their limits; near a stroke end
    the speed is further held to what half the spare thrust can stop within the
    distance left, one step late, so the carriage can always stop in time.
    ``rows`` maps the closed-loop state to (command, servo feedback, thrust
    load, offset, speed).
    """

    def __init__(self, plant: _Plant, config: Config, C_cmd: np.ndarray):
        ss = plant.ss
        self.config, self.w2 = config, plant.servo[0] ** 2
        f = plant.output("slider_force")
        self.mass, self.force_w = ss.D[f, 0], ss.D[f, 1]
        pad = np.zeros(3)
        unit = np.eye(ss.nstates + 3)
        self.rows = np.vstack([C_cmd[0], np.concatenate([plant.servo_row, pad]),
                               np.concatenate([ss.C[f], pad]),
                               unit[ss.state_labels.index("slider_u")],
                               unit[ss.state_labels.index("slider_u_dot")]])

    def __call__(self, r, wind):
        command, feedback, load, u, v = r.tolist()
        a = self.w2 * command + feedback
        c, dt = self.config, self.config.dt_s
        load += self.force_w * wind
        brake = 0.5 * max(c.thrust_n - abs(load), 0.0) / self.mass
        v_hi = min(c.speed_m_s, self._stoppable(c.stroke_m - u - 0.5 * v * dt, brake, dt))
        v_lo = max(-c.speed_m_s, -self._stoppable(c.stroke_m + u + 0.5 * v * dt, brake, dt))
        lo = max((v_lo - v) / dt, (-c.thrust_n - load) / self.mass,
                 2 * (-c.stroke_m - u - v * dt) / dt**2)
        hi = min((v_hi - v) / dt, (c.thrust_n - load) / self.mass,
                 2 * (c.stroke_m - u - v * dt) / dt**2)
        if lo > hi:
            raise RuntimeError(
                f"the thrust limit {c.thrust_n:g} N cannot hold or brake the carriage at "
                f"u = {u:.4f} m, v = {v:.4f} m/s (load {load:.1f} N): an end stop would be "
                "needed, which this model does not have")
        clipped = min(max(a, lo), hi)
        reachable = min(max(command, -c.stroke_m), c.stroke_m)
        return clipped, clipped != a, reachable - command

    @staticmethod
    def _stoppable(distance: float, brake: float, dt: float) -> float:
        """Largest speed at the end of a step from which the carriage, braking at ``brake``
        (m/s^2) one step late, stops within ``distance`` (m): the positive root of
        ``v^2 / (2 b) + 1.5 v dt = distance``."""
        if distance <= 0.0 or brake <= 0.0:
            return 0.0
        return brake * (math.sqrt(2.25 * dt**2 + 2 * distance / brake) - 1.5 * dt)


def _free_swing(plant: _Plant, swing_rad: float) -> np.ndarray:
    """Plant + PID state at rest in the free train-pendulum mode (shroud amplitude
    ``swing_rad``), PID states zero: the loop is switched on during the swing."""
    _, shape = _passive_mode(plant.model, REFERENCE_PERIODS_S["train pendulum"])
    x0 = np.zeros(plant.ss.nstates + 3)
    for i, c in enumerate(plant.model.coords):
        if c in plant.ss.state_labels:
            x0[plant.ss.state_labels.index(c)] = swing_rad * shape[i]
    return x0


@dataclass(frozen=True)
class _HoldMode:
    """The closed-loop train-pendulum mode: the swing the leveling loop holds against.

    ``state`` is the real closed-loop state (plant + PID) at maximum shroud
    tilt per radian of shroud amplitude (the train swing); ``amplitude`` maps every output of
    :func:`_linear_closed_loop` to its amplitude per radian (rad, m, m/s, N, ...).
    """

    state: np.ndarray
    amplitude: dict[str, float]


def _hold_mode(plant: _Plant, choice: PIDChoice) -> _HoldMode:
    loop = _linear_closed_loop(plant, choice)
    f_train, _ = _passive_mode(plant.model, REFERENCE_PERIODS_S["train pendulum"])
    lam, vecs = np.linalg.eig(loop.A)
    k = int(np.argmin(np.abs(lam - 2j * np.pi * f_train)))
    s = plant.ss.state_labels.index("shroud_theta")
    v = vecs[:, k] * np.exp(-1j * np.angle(vecs[s, k])) / abs(vecs[s, k])
    y = loop.C @ v
    return _HoldMode(v.real,
                     {name: float(abs(y[i])) for i, name in enumerate(loop.output_labels)})


def _window(t: np.ndarray, theta: np.ndarray, band_rad: float, t0: float) -> dict:
    """Time (s) with |theta| < band after ``t0``, its share, and the longest stretch (s)."""
    inside = np.abs(theta[t >= t0]) < band_rad
    dt = t[1] - t[0]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(int), [0]])))
    longest = int(np.max(edges[1::2] - edges[::2], initial=0))
    return {"s": float(inside.sum() * dt), "share": float(inside.mean()),
            "longest_s": float(longest * dt)}


def _run_row(option: str, case: str, run: _Run, plant: _Plant, config: Config) -> dict:
    theta = run.outputs["capsule_theta"]
    keep = run.t >= config.settle_s
    fine = _window(run.t, theta, FINE_DEG * DEG, config.settle_s)
    coarse = _window(run.t, theta, REQUIREMENT_DEG * DEG, config.settle_s)
    row = {"option": option, "case": case,
           "peak_theta_c_deg": float(np.max(np.abs(theta[keep])) / DEG),
           "rms_theta_c_deg": float(np.sqrt(np.mean(theta[keep] ** 2)) / DEG),
           "within_0.01deg_s": fine["s"], "within_0.01deg_share": fine["share"],
           "longest_0.01deg_window_s": fine["longest_s"],
           "within_0.1deg_s": coarse["s"], "longest_0.1deg_window_s": coarse["longest_s"],
           "saturated_share": float(run.saturated.mean())}
    if plant.servo is None:
        power = run.actuator * run.outputs["joint_rate"]
        row |= {"peak_torque_Nm": float(np.max(np.abs(run.actuator))),
                "peak_stroke_m": np.nan, "peak_speed_m_s": np.nan, "peak_thrust_N": np.nan}
    else:
        power = run.outputs["slider_force"] * run.outputs["slider_speed"]
        row |= {"peak_torque_Nm": np.nan,
                "peak_stroke_m": float(np.max(np.abs(run.outputs["slider_u"]))),
                "peak_speed_m_s": float(np.max(np.abs(run.outputs["slider_speed"]))),
                "peak_thrust_N": float(np.max(np.abs(run.outputs["slider_force"])))}
    row |= {"peak_power_W": float(np.max(np.abs(power))),
            "mean_abs_power_W": float(np.mean(np.abs(power[keep])))}
    return row


# ----------------------------------------------------------------------------- cases
def _wind(config: Config, period_s: float | None, steps: int) -> np.ndarray:
    """Wind speed (m/s) seen by the balloon: shear times the buoyancy oscillation, or calm."""
    if period_s is None:
        return np.zeros(steps)
    t = config.dt_s * np.arange(steps)
    return (config.shear_per_s * config.oscillation_amplitude_m
            * np.sin(2 * np.pi * t / period_s))


def _swing_run(pend, joint, config, choice, swing_arcmin, capture=False):
    """Train swing of ``swing_arcmin`` (shroud amplitude) held by the loop, limits enforced.

    The run starts in the closed-loop train mode (the loop already holding), with
    the slider's offset and speed clipped to the stroke and speed limits; with
    ``capture`` the loop is instead switched on during a free swing.
    """
    plant = _plant(pend, joint, config, _calm_drag(pend, config, swing_arcmin * ARCMIN))
    steps = int(round(config.swing_duration_s / config.dt_s))
    if capture:
        x0 = _free_swing(plant, swing_arcmin * ARCMIN)
    else:
        x0 = swing_arcmin * ARCMIN * _hold_mode(plant, choice).state
        if plant.servo is not None:
            for name, limit in (("slider_u", config.stroke_m), ("slider_u_dot", config.speed_m_s)):
                i = plant.ss.state_labels.index(name)
                x0[i] = min(max(x0[i], -limit), limit)
    return plant, _simulate(plant, choice, config, x0, _wind(config, None, steps))


def _shear_run(pend, joint, config, choice, period_s, drag):
    """Wind shear on the buoyancy oscillation of period ``period_s``; ``drag`` in N*s/m."""
    plant = _plant(pend, joint, config, drag)
    steps = int(round((period_s + config.settle_s) / config.dt_s))
    x0 = np.zeros(plant.ss.nstates + 3)
    return plant, _simulate(plant, choice, config, x0, _wind(config, period_s, steps))


@dataclass(frozen=True)
class _Effort:
    """Hold demand per degree of train swing (shroud amplitude), from the hold mode."""

    theta_c_deg: float          # residual capsule tilt (deg per deg)
    actuator: float             # torque (N*m) or stroke (m) per deg
    speed: float                # slider speed (m/s) per deg; NaN for the torque motor
    thrust: float               # slider thrust (N) per deg; NaN for the torque motor

    @classmethod
    def of(cls, plant: _Plant, mode: _HoldMode) -> _Effort:
        a = {k: v * DEG for k, v in mode.amplitude.items()}
        theta = a["capsule_theta"] / DEG
        if plant.servo is None:
            return cls(theta, a["actuator"], np.nan, np.nan)
        return cls(theta, a["slider_u"], a["slider_speed"], a["slider_force"])

    def largest_swing_deg(self, config: Config, band_deg: float) -> tuple[float, str]:
        """Largest swing (deg) held within ``band_deg`` without exceeding a limit, and the
        binding constraint."""
        if np.isnan(self.speed):
            limits = {"verticality": band_deg / self.theta_c_deg,
                      "torque": config.torque_limit_nm / self.actuator}
        else:
            limits = {"verticality": band_deg / self.theta_c_deg,
                      "stroke": config.stroke_m / self.actuator,
                      "speed": config.speed_m_s / self.speed,
                      "thrust": config.thrust_n / self.thrust}
        binding = min(limits, key=limits.get)
        return limits[binding], binding


# ------------------------------------------------------------------------- reporting
def _mode_rows(pend: Pendulum, config: Config) -> tuple[list[dict], list[float], float]:
    """Mode table rows of every variant, the seed chain's pendulum periods (s, longest
    first) and its vertical period (s)."""
    rows, train, vertical = [], [], math.nan
    drag = _calm_drag(pend, config, DEG)
    for option, joint in OPTIONS.items():
        model = build_leveling(pend, joint, drag)
        table = damping_table(model.to_statespace(), n_rigid=1)
        oscillating = table[table.damping_ratio.abs() < 0.5]
        for _, r in oscillating.iterrows():
            rows.append({"variant": option, "freq_hz": r.freq_hz, "period_s": 1 / r.freq_hz,
                         "damping_ratio": r.damping_ratio, "dominant_state": r.dominant_state})
        for _, r in table[table.damping_ratio.abs() >= 0.5].iterrows():
            rows.append({"variant": option, "freq_hz": r.freq_hz, "period_s": np.nan,
                         "damping_ratio": r.damping_ratio,
                         "dominant_state": f"{r.dominant_state} (non-oscillating)"})
        if joint == "torque":
            train = [1 / r.freq_hz for _, r in oscillating.iterrows()
                     if not r.dominant_state.startswith("balloon_y")]
            vertical = float(1 / oscillating[oscillating.dominant_state.str.startswith(
                "balloon_y")].freq_hz.iloc[0])
    return rows, train, vertical


def _design_row(option: str, joint: str, choice: PIDChoice, plant: _Plant) -> dict:
    m = choice.margins
    closed = control.feedback(choice.pid.series(plant.design), 1)
    try:
        bandwidth = closed_loop_bandwidth(closed)
    except ValueError:  # zero DC gain (pinned joint: the plant has zeros at the origin)
        bandwidth = np.nan
    unit = "N*m/rad" if joint == "torque" else "m/rad"
    return {"option": option, "gain_unit": unit, "crossover_hz": choice.crossover_hz,
            "target_phase_margin_deg": choice.phase_margin_deg,
            "integral_ratio": choice.integral_ratio, "rolloff_ratio": choice.rolloff_ratio,
            "kp": choice.pid.kp, "ki_per_s": choice.pid.ki, "kd_s": choice.pid.kd,
            "gain_margin_db": m.gain_margin_db, "lower_gain_margin_db": m.lower_gain_margin_db,
            "phase_margin_deg": m.phase_margin_deg, "delay_margin_s": m.delay_margin_s,
            "disk_margin": m.disk.alpha, "ms": m.ms.value, "bandwidth_hz": bandwidth,
            "sensitivity_at_train_mode": choice.sensitivity,
            "grid_designs": choice.n_candidates, "grid_stable": choice.n_stable}


def _robustness_rows(pend, config, designs, drag) -> list[dict]:
    rows = []
    for option, (joint, choice) in designs.items():
        if joint == "pinned_slider":
            continue
        for m in config.robustness_factors:
            for i in config.robustness_factors:
                plant = _plant(pend.scaled(m, i), joint, config, drag)
                margins = loop_margins(choice.pid.series(plant.design),
                                       n_rigid=_n_rigid(joint), allow_unstable=True)
                f_train, _ = _passive_mode(plant.model, REFERENCE_PERIODS_S["train pendulum"])
                s = 1 / (1 + complex(choice.pid.at(2 * np.pi * f_train))
                         * SisoResponse(plant.design).at(2 * np.pi * f_train))
                rows.append({"option": option, "mass_factor": m, "inertia_factor": i,
                             "stable": margins.stable, "disk_margin": margins.disk.alpha,
                             "phase_margin_deg": margins.phase_margin_deg,
                             "sensitivity_at_train_mode": abs(s)})
    return rows


def _damping_rows(pend, config, drag) -> list[dict]:
    rows = []
    for zeta in config.damping_sensitivity:
        p = dataclasses.replace(pend, modal_damping=zeta)
        for option, joint in list(OPTIONS.items())[:2]:
            try:
                choice = _design(p, joint, config, drag)
                residual = choice.sensitivity * _capsule_share(p, joint)
                rows.append({"modal_damping": zeta, "option": option,
                             "crossover_hz": choice.crossover_hz,
                             "sensitivity_at_train_mode": choice.sensitivity,
                             "residual_deg_per_deg": residual,
                             "swing_for_0.01deg_deg": FINE_DEG / residual})
            except ValueError:
                rows.append({"modal_damping": zeta, "option": option, "crossover_hz": np.nan,
                             "sensitivity_at_train_mode": np.nan,
                             "residual_deg_per_deg": np.nan, "swing_for_0.01deg_deg": np.nan})
    return rows


def _loops_figure(designs, plants):
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.0, 3.6))
    omega = 2 * np.pi * np.geomspace(1e-3, 30, 800)
    for option, (_, choice) in designs.items():
        plant = plants[option]
        loop = choice.pid.series(plant.design)
        ax1.loglog(omega / (2 * np.pi), np.abs(SisoResponse(loop)(omega)), label=option)
        locus = root_locus(loop, gains=np.geomspace(0.05, 20.0, 120),
                           n_rigid=_n_rigid(plant.joint), max_step_deg=None)
        near = np.abs(locus.poles) < 2 * np.pi * 3
        ax2.plot(locus.poles.real[near], locus.poles.imag[near], ".", ms=1.5)
        at_one = locus.at(1.0)
        at_one = at_one[np.abs(at_one) < 2 * np.pi * 3]
        ax2.plot(at_one.real, at_one.imag, "x", ms=6, label=f"{option}, k = 1")
    ax1.axhline(1.0, color="k", lw=0.8)
    ax1.set_xlabel("frequency (Hz)")
    ax1.set_ylabel("|L(jw)|")
    ax1.set_title("loop gain", fontsize=10)
    ax2.axvline(0.0, color="k", lw=0.8)
    ax2.set_xlim(-3, 0.5)
    ax2.set_xlabel("Re (1/s)")
    ax2.set_ylabel("Im (rad/s)")
    ax2.set_title("root locus, gain x0.05..x20 (|s| < 19 rad/s)", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _verticality_figure(panels: dict[str, dict[str, _Run]]):
    """One panel per title: |capsule tilt| (deg, log) of each run against the two bands."""
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.4), sharey=True)
    for ax, (title, runs) in zip(np.atleast_1d(axes), panels.items(), strict=True):
        for label, run in runs.items():
            ax.semilogy(run.t[::5], np.abs(run.outputs["capsule_theta"][::5]) / DEG, lw=0.7,
                        label=label)
        for band, style in ((FINE_DEG, ":"), (REQUIREMENT_DEG, "--")):
            ax.axhline(band, color="k", ls=style, lw=1, label=f"{band:g} deg")
        ax.set_ylim(1e-5, 3)
        ax.set_xlabel("time (s)")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6)
    np.atleast_1d(axes)[0].set_ylabel("|capsule tilt| (deg)")
    fig.tight_layout()
    return fig


def _actuator_figure(runs: dict, config: Config):
    fig, axes = plt.subplots(1, 3, figsize=(10.0, 3.2))
    for label, run in runs.items():
        if "slider_u" in run.outputs:
            axes[0].plot(run.t, run.outputs["slider_u"], lw=0.7, label=label)
            axes[1].plot(run.t, run.outputs["slider_speed"], lw=0.7, label=label)
        else:
            axes[2].plot(run.t, run.actuator, lw=0.7, label=label)
    for ax, limit, name in ((axes[0], config.stroke_m, "stroke (m)"),
                            (axes[1], config.speed_m_s, "speed (m/s)"),
                            (axes[2], config.torque_limit_nm, "joint torque (N*m)")):
        for sign in (-1, 1):
            ax.axhline(sign * limit, color="k", ls="--", lw=0.8)
        ax.set_ylabel(name)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    params = load_leveling_params()
    pend = Pendulum.from_params(params)
    drag_calm = _calm_drag(pend, config, DEG)
    drag_shear = {T: _shear_drag(pend, config, T) for T in config.shear_periods_s}
    k_drag = _half_rho_cd_area(config)

    # ---- parameters, modes, static gains
    springs = {T: build_leveling(dataclasses.replace(pend, buoyancy_period=T))
               .K_terms["buoyancy"][1, 1] for T in config.shear_periods_s}
    result.add_table("derived", "Derived plant quantities (SI units as named)", pd.DataFrame([
        {"quantity": "gondola inertia I_g (kg*m^2)", "value": pend.gondola_inertia},
        {"quantity": "capsule inertia I_c (kg*m^2)", "value": pend.capsule_inertia},
        {"quantity": "1/2 rho C_d A (kg/m)", "value": k_drag},
        {"quantity": "calm drag, 1 deg swing (N*s/m)", "value": drag_calm},
        *({"quantity": f"shear drag, T = {T:g} s (N*s/m)", "value": c}
          for T, c in drag_shear.items()),
        *({"quantity": f"apparent-vertical tilt in shear, T = {T:g} s (deg)",
           "value": _shear_tilt_deg(pend, config, T, c)} for T, c in drag_shear.items()),
        *({"quantity": f"buoyancy spring k_v, T = {T:g} s (N/m)", "value": k}
          for T, k in springs.items()),
        {"quantity": "chain modal damping ratio (assumed)", "value": pend.modal_damping}]))
    mode_rows, train_periods, vertical_period = _mode_rows(pend, config)
    result.add_table("modes", "Modes of each variant with the slider free (Hz, s; damping "
                     "ratio; the dominant state by participation); the pinned and clamped "
                     "sliders without a servo are unstable (a real pair)",
                     pd.DataFrame(mode_rows))
    for (label, seed), ours in zip(REFERENCE_PERIODS_S.items(), train_periods, strict=True):
        result.comparisons.append(SeedComparison(
            f"H14 {label} mode period", seed, ours, "s", 0.01,
            "reference 6.4 from the parameters L1498-1531",
            "printed to 2-3 figures; the seed gives only the parameters"))
    capsule_alone = math.sqrt(pend.capsule_mass * G * pend.d / (
        pend.capsule_inertia + pend.capsule_mass * pend.d**2)) / (2 * np.pi)
    result.comparisons += [
        SeedComparison("H13 vertical buoyancy mode period", 250.0, vertical_period, "s", 0.2,
                       "L1464-1465 ('periods of 200 s to 300 s', mid-range)",
                       "set by buoyancy.period; the shear runs use 200 s and 300 s"),
        SeedComparison("H14 capsule alone about a fixed joint", 0.2565, capsule_alone, "Hz",
                       1e-3, "reference 6.4"),
        SeedComparison("H13 balloon drag 1/2 rho C_d A", 13.48, k_drag, "kg/m", 1e-3,
                       "L1527-1531, reference H13"),
        *(SeedComparison(f"H13 buoyancy spring k_v at T = {T:g} s", seed, springs[T], "N/m",
                         5e-3, "reference 6.3 (M_tot = 5230 kg)")
          for T, seed in ((200.0, 5.16), (300.0, 2.29)) if T in springs)]

    statics = {option: 1 / static_response(build_leveling(pend, joint), "slider_u")[
        "gondola_theta"] for option, joint in OPTIONS.items() if joint != "torque"}
    result.add_table("static_gains", "Static joint offset per unit of gondola tilt with the "
                     "slider held (m/rad) and the tilt the stroke covers statically (deg)",
                     pd.DataFrame([{"variant": o, "u_per_gondola_tilt_m_per_rad": g,
                                    "stroke_covers_deg": config.stroke_m / abs(g) / DEG}
                                   for o, g in statics.items()]))
    result.comparisons.append(SeedComparison(
        "H16 option-2 static gain u / gondola tilt (pinned joint)", -6.21,
        statics["option 2 pinned"], "m/rad", 0.01, "reference 6.5 (H16)",
        "the 45 kg carriage rides with the capsule: (m_g r + m (r+h)) / m with m = m_c + "
        "45 kg; without it 6.21"))

    # ---- designs
    plants = {o: _plant(pend, j, config, drag_calm) for o, j in OPTIONS.items()}
    designs = {o: (j, _design(pend, j, config, drag_calm, robust=j != "pinned_slider"))
               for o, j in OPTIONS.items()}
    result.add_table("designs", "Loop-shaped PID + roll-off per option (gains in gain_unit, "
                     "1/s, s), margins of the loop at the actuator command (dB, deg, s), "
                     "closed-loop -3 dB bandwidth (Hz) and |S| at the train-pendulum mode",
                     pd.DataFrame([_design_row(o, j, c, plants[o])
                                   for o, (j, c) in designs.items()]))
    result.add_table("robustness", "Designs on the +-20 % gondola and capsule mass and "
                     "inertia corners: stability, disk margin, phase margin (deg), |S| at the "
                     "train mode", pd.DataFrame(_robustness_rows(pend, config, designs,
                                                                 drag_calm)))
    result.add_table("damping_sensitivity", "Best robust PID per option against the assumed "
                     "chain damping ratio: crossover (Hz), |S| and residual capsule tilt per "
                     "degree of train swing at the train mode, largest swing held within "
                     "0.01 deg (deg, linear, no actuator limit)",
                     pd.DataFrame(_damping_rows(pend, config, drag_calm)))
    result.figures["loops"] = _loops_figure(designs, plants)

    # ---- simulations
    sim_rows, swing_runs, shear_runs, capture_runs, efforts = [], {}, {}, {}, {}
    for option, (joint, choice) in designs.items():
        efforts[option] = _Effort.of(plants[option], _hold_mode(plants[option], choice))
        for swing in config.swings_arcmin:
            plant, sim = _swing_run(pend, joint, config, choice, swing)
            swing_runs[f"{option}, {swing:g}'"] = sim
            sim_rows.append(_run_row(option, f"{swing:g} arcmin swing", sim, plant, config))
        if joint == "pinned_slider":
            continue
        swing = max(config.swings_arcmin)
        plant, sim = _swing_run(pend, joint, config, choice, swing, capture=True)
        capture_runs[f"{option}, capture {swing:g}'"] = sim
        sim_rows.append(_run_row(option, f"capture of a {swing:g} arcmin swing", sim, plant,
                                 config))
        for period in config.shear_periods_s:
            plant, sim = _shear_run(pend, joint, config, choice, period, drag_shear[period])
            shear_runs[f"{option}, T = {period:g} s"] = sim
            sim_rows.append(_run_row(option, f"wind shear, T = {period:g} s", sim, plant,
                                     config))
    sims = pd.DataFrame(sim_rows)
    result.add_table("simulations", "Time simulations with the actuator limits enforced, "
                     f"after t = {config.settle_s:g} s: capsule tilt (deg), time within "
                     "0.01 deg and 0.1 deg (s, share, longest window s), share of steps "
                     "limited, peak torque (N*m), stroke (m), speed (m/s), thrust (N), "
                     "mechanical power (W, peak over the run, mean after settling)", sims)
    result.figures["verticality_swing"] = _verticality_figure({
        f"{option}: train swing held": {k.split(", ")[1]: v for k, v in swing_runs.items()
                                        if k.startswith(option)} for option in OPTIONS})
    result.figures["verticality_shear"] = _verticality_figure({
        "wind shear 0.04 1/s, 300 m oscillation": shear_runs,
        "loop switched on in a free swing": capture_runs})
    result.figures["actuators"] = _actuator_figure(
        {k: v for k, v in swing_runs.items() if k.endswith(" 60'") and "pinned" not in k},
        config)

    # ---- the claims: largest swing per band, from the unlimited hold-phase efforts
    claim_rows = []
    for option, effort in efforts.items():
        row = {"option": option, "residual_deg_per_deg": effort.theta_c_deg,
               "actuator_per_deg": effort.actuator, "speed_m_s_per_deg": effort.speed,
               "thrust_N_per_deg": effort.thrust}
        for band in (FINE_DEG, REQUIREMENT_DEG):
            swing, binding = effort.largest_swing_deg(config, band)
            row[f"swing_within_{band:g}deg_deg"] = swing
            row[f"binding_{band:g}deg"] = binding
        claim_rows.append(row)
    claims = pd.DataFrame(claim_rows).set_index("option")
    result.add_table("claims", "Hold demand per degree of train swing (closed-loop train "
                     "mode, shroud amplitude; residual capsule tilt deg, torque N*m or stroke "
                     "m, speed m/s, thrust N) and the largest swing (deg) each option holds "
                     "within 0.01 deg and 0.1 deg, with the binding limit",
                     claims.reset_index())

    opt1, opt2 = "option 1 (torque)", "option 2 clamped"
    torque = efforts[opt1].actuator
    result.comparisons.append(SeedComparison(
        "H10 option-1 holding torque at the 1 deg design swing", 400.0, torque, "N*m", 0.2,
        "L1561-1562 ('on the order of 400 Nm')",
        f"the capsule's apparent weight times d: m_c g d x 1 deg = "
        f"{pend.capsule_mass * G * pend.d * DEG:.0f} N*m (reference 479); the seed's 400 N*m "
        f"holds a {config.torque_limit_nm / torque:.2f} deg swing",
        status=None if abs(torque / 400.0 - 1) <= 0.2 else DEVIATES))
    low, high = 23 * G, 91 * G  # N, the seed's range as its mid-point and half-width
    thrust = efforts[opt2].thrust
    result.comparisons.append(SeedComparison(
        "H15 option-2 thrust to hold the 1 deg design swing", (low + high) / 2, thrust, "N",
        (high - low) / (high + low), "L1629 ('estimated thrust to move payload 23-91 kgf')",
        "ours is the frictionless holding thrust (capsule weight component plus inertia); "
        "the seed's estimate presumably adds rail friction and margin",
        status=None if low <= thrust <= high else DEVIATES))
    for item, option, band, source in (
            ("H9 option 1 holds 0.01 deg", opt1, FINE_DEG, "L1557-1559, design limit L1486"),
            ("H11 option 2 holds 0.01 deg", opt2, FINE_DEG, "L1574-1576, design limit L1486"),
            ("H12 option 2 holds the 0.1 deg requirement", opt2, REQUIREMENT_DEG,
             "L1437-1441, L2097, design limit L1486")):
        swing, binding = efforts[option].largest_swing_deg(config, band)
        result.comparisons.append(_swing_comparison(item, swing, binding, source))

    result.add_table("trade", "Trade, option 1 (torque motor) against option 2 (translator, "
                     "clamped capsule; pinned for reference); units per row, swings are "
                     "shroud amplitudes, limits enforced in the time rows",
                     _trade(sims, claims, designs, result.tables, config))
    result.notes += _notes(claims, designs, result.tables, sims, config)
    return result


def _swing_comparison(item: str, swing: float, binding: str, source: str) -> SeedComparison:
    """The largest train swing held within a band, against the seed's 1 deg design limit."""
    note = f"limited by {binding}"
    if binding == "verticality":
        note += " (the PID's |S| at the train mode; see damping_sensitivity)"
    within = abs(swing - 1.0) <= 0.1
    return SeedComparison(f"{item}: largest train swing", 1.0, swing, "deg", 0.1, source,
                          note, status=None if within else DEVIATES)


def _trade(sims: pd.DataFrame, claims: pd.DataFrame, designs: dict, tables: dict,
           config: Config) -> pd.DataFrame:
    options = [o for o in OPTIONS if o in claims.index]
    robust = tables["robustness"][1]

    def sim(option, case, column):
        hit = sims[(sims.option == option) & (sims.case == case)]
        return float(hit[column].iloc[0]) if len(hit) else np.nan

    def row(criterion, values):
        return {"criterion": criterion, **dict(zip(options, values, strict=True))}

    first, second = (f"{s:g} arcmin swing" for s in config.swings_arcmin[:2])
    rows = [
        row("hold demand per deg of swing (torque N*m, or thrust N)",
            [claims.actuator_per_deg[o] if designs[o][0] == "torque" else
             claims.thrust_N_per_deg[o] for o in options]),
        row("stroke per deg of swing (m)", [claims.actuator_per_deg[o] if designs[o][0] !=
                                            "torque" else np.nan for o in options]),
        row("speed per deg of swing (m/s)", [claims.speed_m_s_per_deg[o] for o in options]),
        row(f"peak mechanical power, {first} (W)",
            [sim(o, first, "peak_power_W") for o in options]),
        *(row(f"{label}, {first}, over the cylinder's {rating:g} W rating",
              [sim(o, first, column) / rating if designs[o][0] != "torque" else np.nan
               for o in options])
          for label, column, rating in (
              ("peak power", "peak_power_W", config.power_peak_w),
              ("mean power after settling", "mean_abs_power_W", config.power_continuous_w))),
        *(row(f"peak |capsule tilt| after settling, {s:g} arcmin (deg)",
              [sim(o, f"{s:g} arcmin swing", "peak_theta_c_deg") for o in options])
          for s in config.swings_arcmin),
        *(row(f"longest window within 0.01 deg, {case} (s)",
              [sim(o, case, "longest_0.01deg_window_s") for o in options])
          for case in (first, second)),
        row(f"longest window within 0.1 deg, {first} (s)",
            [sim(o, first, "longest_0.1deg_window_s") for o in options]),
        *(row(f"peak |capsule tilt|, wind shear T = {T:g} s (deg)",
              [sim(o, f"wind shear, T = {T:g} s", "peak_theta_c_deg") for o in options])
          for T in config.shear_periods_s),
        row("largest swing within 0.01 deg (deg)",
            [claims["swing_within_0.01deg_deg"][o] for o in options]),
        row("largest swing within 0.1 deg (deg)",
            [claims["swing_within_0.1deg_deg"][o] for o in options]),
        row("crossover (Hz)", [designs[o][1].crossover_hz for o in options]),
        row("disk margin, nominal", [designs[o][1].margins.disk.alpha for o in options]),
        row("worst disk margin, +-20 % mass and inertia",
            [robust[robust.option == o].disk_margin.min() if (robust.option == o).any()
             else np.nan for o in options]),
        row("worst |S| at the train mode, +-20 % mass and inertia",
            [robust[robust.option == o].sensitivity_at_train_mode.max()
             if (robust.option == o).any() else np.nan for o in options]),
    ]
    return pd.DataFrame(rows)


def _shear_note(sims: pd.DataFrame, derived: pd.DataFrame, config: Config) -> str:
    tilts = derived[derived.quantity.str.startswith("apparent-vertical")].value
    parts = []
    for T in config.shear_periods_s:
        hit = sims[sims.case == f"wind shear, T = {T:g} s"].set_index("option")
        parts.append(f"T = {T:g} s: " + ", ".join(
            f"{o} peaks at {hit.peak_theta_c_deg[o]:.2g} deg ({hit.saturated_share[o]:.0%} of "
            "steps limited)" for o in hit.index))
    return (f"Wind shear {config.shear_per_s:g} 1/s on the {config.oscillation_amplitude_m:g} m "
            f"buoyancy oscillation tilts the apparent vertical by {tilts.min():.2f}-"
            f"{tilts.max():.2f} deg (the balloon follows the wind through its drag); "
            + "; ".join(parts) + ".")


def _notes(claims: pd.DataFrame, designs: dict, tables: dict, sims: pd.DataFrame,
           config: Config) -> list[str]:
    """The model choices, then the two options' findings, each conclusion read from the numbers."""
    return [
        "Model choices: planar linear pendulum (plants.leveling); ideal capsule tilt sensor "
        "(inertial vertical); actuator command sampled at "
        f"{1 / config.dt_s:g} Hz with a half-step delay in the design plant; slider servo "
        f"{config.servo_bandwidth_hz:g} Hz (assumed); balloon drag linearised by its "
        "describing function at the case's relative-wind amplitude; chain modal damping "
        "assumed (leveling.toml); no structural flexibility, friction or sensor noise (the "
        "seed gives none). Swings are shroud (train) amplitudes; the hold runs start in the "
        "closed-loop train mode, the capture runs switch the loop on during a free swing.",
        _option1_note(claims, designs, tables),
        _shear_note(sims, tables["derived"][1], config),
        _option2_note(claims, designs, tables, config),
    ]


def _held(swing_deg: float, swings_arcmin: tuple[float, ...]) -> str:
    """Which of the configured swings (arcmin) a largest held swing (deg) covers, in words."""
    held = [s for s in swings_arcmin if s / 60 <= swing_deg]
    failed = [s for s in swings_arcmin if s / 60 > swing_deg]
    words = []
    if held:
        words.append("holds " + ", ".join(f"{s:g}" for s in sorted(held)) + " arcmin")
    if failed:
        words.append("fails " + ", ".join(f"{s:g}" for s in sorted(failed)) + " arcmin")
    return " and ".join(words)


def _option1_note(claims: pd.DataFrame, designs: dict, tables: dict) -> str:
    opt1 = next(iter(OPTIONS))
    s1 = designs[opt1][1].sensitivity
    damping = tables["damping_sensitivity"][1]
    low = damping[(damping.option == opt1)].iloc[0]
    binding = claims["binding_0.01deg"][opt1]
    needs = low.sensitivity_at_train_mode > 1.05 * s1
    return (
        f"Option 1 (torque motor): the PID crosses over at {designs[opt1][1].crossover_hz:g} "
        f"Hz and leaves |S| = {s1:.2g} at the train mode; the 0.01 deg limit is the "
        f"{binding}: holding the capsule needs {claims.actuator_per_deg[opt1]:.0f} N*m per "
        "degree of swing (its weight times d times the apparent tilt), so the option holds "
        f"{claims['swing_within_0.01deg_deg'][opt1]:.2f} deg within 0.01 deg. "
        + (f"This needs the chain damping of the default; at {low.modal_damping:g} the best "
           f"robust PID only reaches |S| = {low.sensitivity_at_train_mode:.2g} (0.01 deg up to "
           f"{low['swing_for_0.01deg_deg']:.2f} deg), because the lightly damped zeros of the "
           "gondola mode set the phase the integral action may have there."
           if needs else
           f"At a chain damping of {low.modal_damping:g} the best robust PID still reaches "
           f"|S| = {low.sensitivity_at_train_mode:.2g} (0.01 deg up to "
           f"{low['swing_for_0.01deg_deg']:.2f} deg)."))


def _option2_note(claims: pd.DataFrame, designs: dict, tables: dict, config: Config) -> str:
    _, opt2, pinned = OPTIONS
    s2 = designs[opt2][1].sensitivity
    clamped = tables["damping_sensitivity"][1]
    clamped = clamped[clamped.option == opt2].dropna()
    modes = tables["modes"][1]
    body_hz = modes[(modes.variant == opt2) & (modes.dominant_state == "gondola_theta")
                    ].freq_hz.iloc[0]
    crossover = designs[opt2][1].crossover_hz
    fine, req = claims["swing_within_0.01deg_deg"], claims["swing_within_0.1deg_deg"]
    per_deg = claims.actuator_per_deg[opt2]
    stroke_deg = config.stroke_m / per_deg
    spread = clamped.sensitivity_at_train_mode.max() / clamped.sensitivity_at_train_mode.min()
    return (
        "The 0.01 deg claim for option 2. Pinned joint (the reference's reading): the "
        "capsule hangs along the apparent vertical whatever the offset, so holding it "
        f"takes {claims.actuator_per_deg[pinned]:.1f} m of stroke per degree of swing (in "
        "the closed-loop train mode) and the loop holds 0.01 deg only up to "
        f"{fine[pinned] * 60:.2g} arcmin: it {_held(fine[pinned], config.swings_arcmin)}. "
        "Clamped capsule (the seed's hardware, hub bolted to the payload "
        "support): the offset re-balances the gondola-capsule body about the shroud joint, "
        f"{per_deg:.3f} m per degree, so the stroke suffices up to {stroke_deg:.2f} deg; "
        f"the 0.01 deg limit is the {claims['binding_0.01deg'][opt2]}"
        + (f": the clamped body's mode at {body_hz:.2f} Hz is almost cancelled by a zero, so "
           f"the robust PID crosses over below it ({crossover:g} Hz)"
           if crossover < body_hz else f" (crossover {crossover:g} Hz, body mode "
           f"{body_hz:.2f} Hz)")
        + f" and leaves |S| = {s2:.2g} at the train mode. The claim holds for swings up to "
        f"{fine[opt2] * 60:.2g} arcmin: it {_held(fine[opt2], config.swings_arcmin)}; the "
        f"0.1 deg requirement holds up to {req[opt2]:.2f} deg "
        f"({claims['binding_0.1deg'][opt2]}-limited). Chain damping ratios up to "
        f"{clamped.modal_damping.max():g} (damping_sensitivity) keep |S| within "
        f"{clamped.sensitivity_at_train_mode.min():.2g}-"
        f"{clamped.sensitivity_at_train_mode.max():.2g}"
        + (": more chain damping does not help, and 0.01 deg with option 2 needs more than a "
           "PID on the capsule tilt, e.g. gondola or shroud rate feedback around that mode."
           if spread < 1.5 and fine[opt2] < max(config.swings_arcmin) / 60 else "."))
