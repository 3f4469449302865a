"""Study: gimbal friction and wire-harness torques (seed 000 Section 7 c and d, future effort).

The seed recommends (L4008-4050) finding the effect of gimbal friction, wire
torques and other gimbal nonlinearities on IOG and SEPB pointing, and of wire
torques on the Floated Pallet. It gives no numbers; this study supplies them
for the nominal designs (IOG 2 Hz, SEPB 1 Hz with a 3.2 cm telescope CM
offset, gyros on the telescope, 0 deg look angle; FP 1 Hz on body 2), crew
motion along orbiter y.

Where the torques act. The IOG and SEPB hinge torquers drive ``hinge_T*``
(N*m, body-5 axes, +on the gimbal, -on the pedestal). The generalised force of
input j is the column ``F_j``, so the conjugate rate ``F_j' q'`` is the
gimbal-minus-pedestal angular rate about hinge axis j (the tests check it
against the plant's gimbal and pedestal rate outputs): the bearing's relative
rate. Per hinge axis:

* Coulomb and viscous bearing friction ``-(Fc sign(v) + c v)`` at ``hinge_T*``
  (stick-slip time stepping, :mod:`design.friction`);
* a linear wire-harness spring ``-k_w theta_rel``, added to the plant's K as
  ``k_w F_h F_h'``.

The Floated Pallet has no gimbal bearing: Coulomb and viscous friction are
absent (the CMG gimbal friction sits inside the CMG's own gimbal-rate loop
and is out of scope). Its wire effect (Section 7 d) is a harness across the
1-2 suspension: a rotational spring ``k_w`` on the pallet-minus-orbiter
rotation (translational cable stiffness left out).

Rule for the allowable levels. The crew-motion error is already at or above
the requirement (the nominal IOG sits at 1 arcsec, the calibration point H1;
the SEPB with 3.2 cm exceeds it in this model), so "crew plus friction <= 1
arcsec" leaves no room. Instead each effect, alone, may add at most the
requirement to the line-of-sight APE. The friction increment is the 2-axis
LOS error with friction minus the crew-only error on the same time grid; its
APE is the larger of the crew-motion transient's peak and the bound on a
sustained limit cycle. Viscous and harness levels are also capped by
closed-loop stability. The combined peak (crew plus friction) is reported
beside the increment.

Limit cycles. Coulomb friction is a relay of the relative rate; a cycle is
predicted where ``1 + N(A) G(jw) = 0``, ``N = 4 Fc/(pi A)``, ``G`` the
closed-loop transfer from hinge torque to hinge rate. Each hinge axis is
analysed and simulated alone (a torque kick of ``KICK_RATIO`` Fc over
``KICK_S``), which is the describing function's assumption. At fixed c and
k_w the equations are homogeneous in Fc, so cycles scale exactly with Fc and
the cycle part of the allowable Fc follows from one simulation. The phases of
the axes' cycles drift, so the sustained LOS error is bounded by the
root-sum-square over LOS axes of the sum over hinge axes of each cycle's peak.

All friction and harness levels are assumptions (Config fields, see the notes).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import control
import numpy as np
import pandas as pd
import scipy.optimize
from threadpoolctl import threadpool_limits

from arcsec.design.friction import (
    DescribingFunctionAnalysis,
    FrictionChannel,
    SteadyOscillation,
    predict_limit_cycles,
    simulate_friction,
    steady_oscillation,
    with_viscous,
)
from arcsec.design.loops import PointingLoop, close_loop, free_eigenvalue_count
from arcsec.design.lti import spectral_abscissa
from arcsec.design.metrics import line_of_sight_metrics
from arcsec.design.timeresponse import simulate_foh
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import (
    ARCSEC_PER_RAD,
    CREW_INPUTS,
    DESIGNS,
    SensorActuator,
    calibrated,
    crew_direction,
    gimbal_loop,
    pallet_loop,
    peak_los_arcsec,
)
from arcsec.plants.registry import build_plant, plant_params, replacement_files
from arcsec.plants.second_order import SecondOrderModel
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "friction-wire"
TITLE = "Gimbal friction and wire-harness torques on IOG, SEPB and FP pointing (Section 7)"
REPRODUCES = ("seed000:Section 7",)

OPTIONS = ("iog", "sepb", "fp")
GIMBAL_OPTIONS = ("iog", "sepb")
EFFECTS = ("coulomb", "viscous", "harness")
UNITS = {"coulomb": "N*m", "viscous": "N*m*s/rad", "harness": "N*m/rad"}
AXES = "xyz"
#: Limit-cycle runs start with a hinge-torque pulse of KICK_RATIO * Fc (N*m) over KICK_S (s).
KICK_RATIO = 10.0
KICK_S = (0.5, 1.0)
#: Closed-loop eigenvalues with real part above this (1/s) count as unstable.
UNSTABLE_REAL = 1e-9
#: Loop and plant variants of the limit-cycle cause table.
VARIANTS = ("nominal", "no integral (K_I = 0)", "ideal gyro and torquer",
            "suspension K x100, D x10")


@dataclass(frozen=True)
class Config:
    """Friction and harness levels (assumed), simulation grids and the requirement.

    ``*_nominal_*``: the assumed nominal levels (the notes give the basis);
    ``breakaway_ratio``: Fs/Fc (1 = pure Coulomb); ``t_end_s``/``step_s``:
    crew-motion runs (s); ``cycle_t_end_s``/``cycle_step_s``: limit-cycle runs
    (s), measured over their second half; ``window_s``: RPE window (s);
    ``bisection_rtol``: relative tolerance of the allowable levels;
    ``requirement_arcsec``: what one effect may add to the APE.
    """

    coulomb_nominal_nm: float = 2.0
    viscous_nominal_nms: float = 0.5
    harness_nominal_nm_per_rad: float = 5.0
    breakaway_ratio: float = 1.0
    requirement_arcsec: float = 1.0
    window_s: float = 10.0
    coulomb_levels_nm: tuple[float, ...] = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
    viscous_levels_nms: tuple[float, ...] = (0.1, 1.0, 10.0, 100.0, 1000.0)
    harness_levels_nm_per_rad: tuple[float, ...] = (1.0, 10.0, 100.0, 1000.0, 10000.0)
    t_end_s: float = 30.0
    step_s: float = 0.002
    cycle_t_end_s: float = 300.0
    cycle_step_s: float = 0.01
    bisection_rtol: float = 0.01

    def nominal(self, effect: str) -> float:
        """Nominal level of ``effect`` (coulomb, viscous or harness), in its unit."""
        return {"coulomb": self.coulomb_nominal_nm, "viscous": self.viscous_nominal_nms,
                "harness": self.harness_nominal_nm_per_rad}[effect]

    def levels(self, effect: str) -> tuple[float, ...]:
        """Swept levels of ``effect``, in its unit."""
        return {"coulomb": self.coulomb_levels_nm, "viscous": self.viscous_levels_nms,
                "harness": self.harness_levels_nm_per_rad}[effect]


# ----------------------------------------------------------------------------- models
def harness_plant(option: str, harness_nm_per_rad: float,
                  overrides: dict[str, str] | None = None) -> SecondOrderModel:
    """Plant of ``option`` (nominal design overrides, then ``overrides``) with the harness.

    IOG/SEPB: spring ``k_w F_h F_h'`` (N*m/rad) on the three hinge axes and
    rate outputs ``hinge_rate_<ax>`` = ``F_h' q'`` (rad/s, gimbal minus
    pedestal, body-5 axes). FP: the spring on the pallet-body-2-minus-orbiter
    rotation (3 axes).
    """
    m = build_plant(option, overrides={**dict(DESIGNS[option].overrides), **(overrides or {})})
    return _with_harness(m, option, harness_nm_per_rad)


def _with_harness(m: SecondOrderModel, option: str, harness: float) -> SecondOrderModel:
    if option == "fp":
        q = list(m.q_outputs)
        rows = np.array([m.Cq[q.index(f"pallet_a_theta_{a}")] - m.Cq[q.index(f"orbiter_theta_{a}")]
                         for a in AXES])
        extra = {}
    else:
        rows = m.F[:, [m.inputs.index(f"hinge_T{a}") for a in AXES]].T
        extra = {"Cv": np.vstack([m.Cv, rows]),
                 "v_outputs": m.v_outputs + tuple(f"hinge_rate_{a}" for a in AXES)}
    return dataclasses.replace(m, K_terms={**m.K_terms, "harness": harness * rows.T @ rows},
                               **extra)


def _stiff_suspension(option: str) -> dict[str, str]:
    """Overrides scaling the IOG suspension stiffness by 100 and its damping by 10."""
    p = plant_params(option)
    K, D = p["suspension_34.K"] * 100, p["suspension_34.D"] * 10
    return {"suspension_34.K": f"[{K[0]}, {K[1]}, {K[2]}] N/m",
            "suspension_34.D": f"[{D[0]}, {D[1]}, {D[2]}] N*s/m"}


def _loop(option: str, sa: SensorActuator, variant: str) -> PointingLoop:
    d = DESIGNS[option]
    p = plant_params(option, overrides=dict(d.overrides))
    loop = (pallet_loop if option == "fp" else gimbal_loop)(p, d.bandwidth_hz, sa,
                                                              **dict(d.placement))
    edit = {"no integral (K_I = 0)": lambda c: dataclasses.replace(
                c, gains=dataclasses.replace(c.gains, K_I=0.0)),
            "ideal gyro and torquer": lambda c: dataclasses.replace(c, sensor=None,
                                                                    actuator=None)}.get(variant)
    return loop if edit is None else PointingLoop(tuple(edit(c) for c in loop.channels))


def _channels(option: str, coulomb: float, viscous: float, ratio: float,
              axes: str = AXES) -> tuple[FrictionChannel, ...]:
    if option == "fp":
        return ()
    return tuple(FrictionChannel(f"hinge_T{a}", f"hinge_rate_{a}", coulomb, viscous,
                                 ratio * coulomb) for a in axes)


def _band(t: np.ndarray, e: np.ndarray) -> tuple[float, float, float]:
    """(low, high, peak) Hz: 10 % and 90 % points of the cumulative energy spectrum of ``e``.

    ``e`` (N, 2); the spectrum is the sum over the columns of ``|FFT|^2`` with
    4x zero padding (a finer interpolation of the record's resolution 1/T).
    """
    n = 4 * t.size
    power = np.sum(np.abs(np.fft.rfft(e, n=n, axis=0)) ** 2, axis=1)
    if not np.any(power):
        return (math.nan, math.nan, math.nan)
    f = np.fft.rfftfreq(n, t[1] - t[0])
    cum = np.cumsum(power) / np.sum(power)
    return (float(f[np.searchsorted(cum, 0.1)]), float(f[np.searchsorted(cum, 0.9)]),
            float(f[np.argmax(power)]))


def _cut(sys, inputs, channels):
    """``sys`` cut to ``inputs`` then the channels' torque inputs, and to the outputs
    ``los_theta_x``, ``los_theta_y`` then the channels' rates (fewer signals, faster runs)."""
    ins = list(inputs) + [c.torque_input for c in channels]
    outs = ["los_theta_x", "los_theta_y"] + [c.rate_output for c in channels]
    i = [list(sys.input_labels).index(n) for n in ins]
    o = [list(sys.output_labels).index(n) for n in outs]
    return control.ss(sys.A, sys.B[:, i], sys.C[o], sys.D[np.ix_(o, i)], inputs=ins,
                      outputs=outs, name=sys.name)


# ---------------------------------------------------------------------------- result rows
@dataclass(frozen=True, eq=False)
class _Closed:
    """Closed loop (``control.StateSpace``) and its count of free (origin) eigenvalues."""

    sys: object
    n_free: int


@dataclass(frozen=True, eq=False)
class _Run:
    """LOS error (rad, columns x and y) of a crew-motion run on ``t`` (s)."""

    t: np.ndarray
    los: np.ndarray
    stuck_fraction: float


@dataclass(frozen=True, eq=False)
class Increment:
    """Friction increment of a crew-motion run over the crew-only error, on ``t`` (s).

    ``error`` (N, 2) rad: LOS x, y with friction minus without; ``combined``
    (N, 2) rad: the error with friction; ``crew``: without. Metrics in arcsec
    (2-axis norm; RPE over ``window_s``).
    """

    t: np.ndarray
    error: np.ndarray
    combined: np.ndarray
    crew: np.ndarray
    stuck_fraction: float
    window_s: float

    @property
    def ape_arcsec(self) -> float:
        return float(np.max(np.linalg.norm(self.error, axis=1))) * ARCSEC_PER_RAD

    @property
    def rpe_arcsec(self) -> float:
        return line_of_sight_metrics(self.t, self.error, self.window_s).los.rpe_arcsec

    @property
    def combined_peak_arcsec(self) -> float:
        return float(np.max(np.linalg.norm(self.combined, axis=1))) * ARCSEC_PER_RAD

    @property
    def crew_peak_arcsec(self) -> float:
        return float(np.max(np.linalg.norm(self.crew, axis=1))) * ARCSEC_PER_RAD

    def band_hz(self) -> tuple[float, float, float]:
        """(low, high, peak) of the increment's energy spectrum (Hz)."""
        return _band(self.t, self.error)


@dataclass(frozen=True)
class AxisCycle:
    """One hinge axis with friction alone on it: DF prediction and simulation.

    ``oscillation``: the simulated hinge rate (rad/s) over the second half of
    the run; ``los_peak_arcsec``/``los_rpe_arcsec``: per LOS axis (x, y) over
    that stretch; ``sustained``: the cycle does not die out and the hinge is
    not stuck for good; ``band_hz``: (low, high, peak) of the LOS over it (Hz).
    """

    option: str
    axis: str
    df: DescribingFunctionAnalysis
    oscillation: SteadyOscillation
    los_peak_arcsec: tuple[float, float]
    los_rpe_arcsec: tuple[float, float]
    stuck_fraction: float
    sustained: bool
    band_hz: tuple[float, float, float]


@dataclass(frozen=True)
class Sustained:
    """Bounds (arcsec) on the LOS APE and RPE of the sustained cycles of all hinge axes."""

    ape_arcsec: float
    rpe_arcsec: float
    band_hz: tuple[float, float, float]


@dataclass(frozen=True)
class Allowable:
    """Allowable level of one effect alone (its unit; inf: no limit) and what sets it.

    ``limit``: "requirement" (the increment reaches it), "stability" (the loop
    goes unstable first), "not reached" (neither up to 1e6 times the nominal
    level) or "absent" (no such effect on this option).
    """

    level: float
    limit: str


# ------------------------------------------------------------------------------ workbench
class _Bench:
    """Models and runs of one configuration, each computed once and shared."""

    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.sa = calibrated()
        self._memo: dict = {}

    def _once(self, key, make):
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    def closed(self, option: str, harness: float, variant: str = "nominal") -> _Closed:
        def make():
            suspension = variant.startswith("suspension")
            base = self._once(("plant", option, suspension), lambda: build_plant(
                option, overrides={**dict(DESIGNS[option].overrides),
                                   **(_stiff_suspension(option) if suspension else {})}))
            plant = _with_harness(base, option, harness).to_statespace()
            loop = self._once(("loop", option, variant), lambda: _loop(option, self.sa, variant))
            return _Closed(close_loop(plant, loop), free_eigenvalue_count(plant, loop))
        return self._once(("closed", option, harness, variant), make)

    def stable(self, option: str, viscous: float, harness: float) -> bool:
        def make():
            c = self.closed(option, harness)
            A = with_viscous(c.sys, _channels(option, 0.0, viscous, 1.0)).A
            return spectral_abscissa(A, c.n_free) <= UNSTABLE_REAL
        return self._once(("stable", option, viscous, harness), make)

    def crew_run(self, option: str, coulomb: float, viscous: float, harness: float) -> _Run:
        """Crew motion (shape A along y) on the nominal design with these friction levels."""
        def make():
            cfg = self.cfg
            channels = _channels(option, coulomb, viscous, cfg.breakaway_ratio)
            sys_ = _cut(self.closed(option, harness).sys, CREW_INPUTS, channels)
            t = np.arange(int(round(cfg.t_end_s / cfg.step_s)) + 1) * cfg.step_s
            u = np.zeros((t.size, sys_.ninputs))
            u[:, :3] = self.sa.profile(crew_direction(0.0)).force_vector(t)
            if coulomb == 0.0:
                r = simulate_foh(with_viscous(sys_, channels) if channels else sys_, t, u)
                return _Run(t, r.y[:, :2], 0.0)
            r = simulate_friction(sys_, channels, t, u)
            return _Run(t, r.y[:, :2], float(np.mean(r.stuck)))
        return self._once(("run", option, coulomb, viscous, harness), make)

    def increment(self, option: str, coulomb: float, viscous: float,
                  harness: float) -> Increment:
        def make():
            base = self.crew_run(option, 0.0, 0.0, 0.0)
            run = self.crew_run(option, coulomb, viscous, harness)
            return Increment(run.t, run.los - base.los, run.los, base.los, run.stuck_fraction,
                             self.cfg.window_s)
        return self._once(("increment", option, coulomb, viscous, harness), make)

    def axis_cycle(self, option: str, axis: str, coulomb: float, viscous: float,
                   harness: float) -> AxisCycle:
        def make():
            cfg = self.cfg
            channels = _channels(option, coulomb, viscous, cfg.breakaway_ratio, axes=axis)
            sys_ = _cut(self.closed(option, harness).sys, (), channels)
            t = np.arange(int(round(cfg.cycle_t_end_s / cfg.cycle_step_s)) + 1) \
                * cfg.cycle_step_s
            u = np.zeros((t.size, 1))
            u[(t >= KICK_S[0]) & (t < KICK_S[1]), 0] = KICK_RATIO * coulomb
            r = simulate_friction(sys_, channels, t, u)
            half = t >= cfg.cycle_t_end_s / 2
            osc = steady_oscillation(t, r.output(f"hinge_rate_{axis}"), cfg.cycle_t_end_s / 2)
            los = r.y[half][:, :2]
            m = line_of_sight_metrics(t[half] - t[half][0], los, cfg.window_s)
            stuck = float(np.mean(r.stuck[half]))
            return AxisCycle(option, axis, predict_limit_cycles(sys_, channels, 0), osc,
                             tuple(a.peak_arcsec for a in m.axes),
                             tuple(a.rpe_arcsec for a in m.axes), stuck,
                             osc.sustained and stuck < 1.0,
                             _band(t[half], los - los.mean(axis=0)))
        return self._once(("cycle", option, axis, coulomb, viscous, harness), make)

    def sustained(self, option: str, coulomb: float, viscous: float,
                  harness: float) -> Sustained:
        if option == "fp" or coulomb == 0.0:
            return Sustained(0.0, 0.0, (math.nan,) * 3)
        cycles = [c for c in (self.axis_cycle(option, a, coulomb, viscous, harness)
                              for a in AXES) if c.sustained]
        if not cycles:
            return Sustained(0.0, 0.0, (math.nan,) * 3)
        peak = np.sum([c.los_peak_arcsec for c in cycles], axis=0)
        rpe = np.sum([c.los_rpe_arcsec for c in cycles], axis=0)
        worst = max(cycles, key=lambda c: np.hypot(*c.los_peak_arcsec))
        return Sustained(float(np.hypot(*peak)), float(np.hypot(*rpe)), worst.band_hz)

    def ape(self, option: str, effect: str, level: float) -> float:
        """APE increment (arcsec) of ``effect`` alone at ``level``; inf when unstable."""
        c, v, k = (level if effect == e else 0.0 for e in EFFECTS)
        if not self.stable(option, v, k):
            return math.inf
        value = self.increment(option, c, v, k).ape_arcsec
        if effect == "coulomb":  # cycles scale exactly with Fc
            ref = self.cfg.coulomb_nominal_nm
            value = max(value, self.sustained(option, ref, 0.0, 0.0).ape_arcsec * level / ref)
        return value

    def stability_limit(self, option: str, effect: str) -> float:
        """Smallest viscous or harness level alone (its unit) that destabilises the loop."""
        def make():
            if effect == "coulomb" or (option == "fp" and effect == "viscous"):
                return math.nan
            return _stability_boundary(
                lambda x: self.stable(option, *(x if effect == e else 0.0
                                                for e in ("viscous", "harness"))),
                self.cfg.nominal(effect), self.cfg.bisection_rtol)
        return self._once(("stability", option, effect), make)

    def allowable(self, option: str, effect: str) -> Allowable:
        def make():
            if option == "fp" and effect != "harness":
                return Allowable(math.inf, "absent")
            level = _first_crossing(lambda x: self.ape(option, effect, x),
                                    self.cfg.nominal(effect), self.cfg.requirement_arcsec,
                                    self.cfg.bisection_rtol)
            if not math.isfinite(level):
                return Allowable(level, "not reached")
            unstable = not self.stable(option, *(level * (1 + self.cfg.bisection_rtol)
                                                 if effect == e else 0.0
                                                 for e in ("viscous", "harness")))
            return Allowable(level, "stability" if unstable else "requirement")
        return self._once(("allowable", option, effect), make)


def _stability_boundary(stable, start: float, rtol: float, max_factor: float = 1e6) -> float:
    """Smallest level (from ``start`` up, x4 ladder then bisection in log) that destabilises.

    ``stable(level)`` -> bool; inf when still stable at ``start * max_factor``.
    """
    lo, hi = start, start
    while stable(hi):
        lo, hi = hi, hi * 4
        if hi > start * max_factor:
            return math.inf
    if hi == start:
        return start
    while math.log(hi / lo) > rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return hi


def _first_crossing(value, start: float, requirement: float, rtol: float,
                    max_factor: float = 1e6) -> float:
    """Level where ``value(level)`` (>= 0, inf when unstable) first reaches ``requirement``.

    From ``start`` it steps down (value above the requirement) or up (below)
    in log level, each step guessed from the value being roughly proportional
    to the level (between x1.1 and x16), until the requirement is bracketed;
    Brent's method on ``log value`` against ``log level`` then refines it to
    ``rtol``. inf when the value stays below up to ``start * max_factor``.
    """
    cap = math.log(1e12)

    def excess(x):
        v = value(math.exp(x))
        return cap if v == math.inf else math.log(max(v, 1e-300) / requirement)

    x = math.log(start)
    e = excess(x)
    down = e >= 0
    while True:
        step = 1.1 * min(max(abs(e), 0.1), math.log(16))
        x_next = x - step if down else x + step
        if not down and x_next > math.log(start * max_factor):
            return math.inf
        e_next = excess(x_next)
        if (e_next < 0) == down:
            lo, hi = (x_next, x) if down else (x, x_next)
            break
        x, e = x_next, e_next
    return float(math.exp(scipy.optimize.brentq(excess, lo, hi, xtol=rtol)))


@lru_cache(maxsize=4)
def _bench_for(cfg: Config, params: tuple) -> _Bench:
    return _Bench(cfg)


def _bench(cfg: Config) -> _Bench:
    """The shared workbench of ``cfg`` under the current parameter files."""
    return _bench_for(cfg, tuple(sorted((k, str(v)) for k, v in replacement_files().items())))


# ---------------------------------------------------------------------- budget contribution
@dataclass(frozen=True)
class FrictionContribution:
    """Deterministic friction/harness increment of one option for the pointing budget.

    Levels: ``coulomb_nm`` (N*m), ``viscous_nms`` (N*m*s/rad),
    ``harness_nm_per_rad`` (N*m/rad), per hinge axis. ``ape_arcsec`` and
    ``rpe_arcsec``: APE and RPE (window ``window_s``, s) of the 2-axis-norm
    increment over the crew-motion-only error, the larger of the crew-motion
    transient (``transient_*``) and the sustained limit-cycle bound (``cycle_*``,
    0 when none). ``crew_peak_arcsec``/``combined_peak_arcsec``: the crew-only
    and crew-plus-friction peaks of the transient run. ``allowable_*``: the
    level of each effect alone that adds the requirement (1 arcsec) to the APE,
    or where the loop goes unstable (``allowable_limits`` says which; inf: no
    such effect). ``band_hz``: (low, high) 10-90 % energy band of the governing
    increment (Hz), ``peak_hz`` its spectral peak. ``note``: what was left out.
    """

    option: str
    coulomb_nm: float
    viscous_nms: float
    harness_nm_per_rad: float
    window_s: float
    ape_arcsec: float
    rpe_arcsec: float
    transient_ape_arcsec: float
    transient_rpe_arcsec: float
    cycle_ape_arcsec: float
    cycle_rpe_arcsec: float
    crew_peak_arcsec: float
    combined_peak_arcsec: float
    allowable_coulomb_nm: float
    allowable_viscous_nms: float
    allowable_harness_nm_per_rad: float
    allowable_limits: tuple[str, str, str]
    band_hz: tuple[float, float]
    peak_hz: float
    note: str


def friction_contribution(option: str, coulomb_nm: float, viscous_nms: float,
                          harness_nm_per_rad: float, window_s: float = 10.0, *,
                          config: Config | None = None) -> FrictionContribution:
    """Friction and harness increment of ``option`` (iog, sepb, fp) at the given levels.

    ``config`` sets the grids, the requirement and the breakaway ratio
    (default :class:`Config`); ``window_s`` (s) replaces its RPE window. For
    the FP the Coulomb and viscous levels are ignored (no gimbal bearing).
    """
    if option not in OPTIONS:
        raise KeyError(f"unknown option '{option}' (have: {', '.join(OPTIONS)})")
    with threadpool_limits(limits=1):  # small dense matrices: threads only contend
        return _contribution(_bench(dataclasses.replace(config or Config(), window_s=window_s)),
                             option, coulomb_nm, viscous_nms, harness_nm_per_rad)


def _contribution(bench: _Bench, option: str, coulomb_nm: float, viscous_nms: float,
                  harness_nm_per_rad: float) -> FrictionContribution:
    note = ""
    if option == "fp":
        note = ("no gimbal bearing: Coulomb and viscous friction are absent (CMG gimbal "
                "friction out of scope); harness across the 1-2 suspension")
        coulomb_nm = viscous_nms = 0.0
    if not bench.stable(option, viscous_nms, harness_nm_per_rad):
        raise ValueError(f"{option}: the loop is unstable with c = {viscous_nms} N*m*s/rad and "
                         f"k_w = {harness_nm_per_rad} N*m/rad")
    inc = bench.increment(option, coulomb_nm, viscous_nms, harness_nm_per_rad)
    cyc = bench.sustained(option, coulomb_nm, viscous_nms, harness_nm_per_rad)
    band = cyc.band_hz if cyc.ape_arcsec > inc.ape_arcsec else inc.band_hz()
    allow = [bench.allowable(option, e) for e in EFFECTS]
    return FrictionContribution(
        option=option, coulomb_nm=coulomb_nm, viscous_nms=viscous_nms,
        harness_nm_per_rad=harness_nm_per_rad, window_s=bench.cfg.window_s,
        ape_arcsec=max(inc.ape_arcsec, cyc.ape_arcsec),
        rpe_arcsec=max(inc.rpe_arcsec, cyc.rpe_arcsec),
        transient_ape_arcsec=inc.ape_arcsec, transient_rpe_arcsec=inc.rpe_arcsec,
        cycle_ape_arcsec=cyc.ape_arcsec, cycle_rpe_arcsec=cyc.rpe_arcsec,
        crew_peak_arcsec=inc.crew_peak_arcsec, combined_peak_arcsec=inc.combined_peak_arcsec,
        allowable_coulomb_nm=allow[0].level, allowable_viscous_nms=allow[1].level,
        allowable_harness_nm_per_rad=allow[2].level,
        allowable_limits=tuple(a.limit for a in allow), band_hz=band[:2], peak_hz=band[2],
        note=note)


# ------------------------------------------------------------------------------- the study
def _sweep(bench: _Bench, option: str, effect: str, levels) -> list[dict]:
    rows = []
    for level in levels:
        c, v, k = (level if effect == e else 0.0 for e in EFFECTS)
        stable = bench.stable(option, v, k)
        inc = bench.increment(option, c, v, k) if stable else None
        row = {"option": option, "level": level, "stable": stable,
               "combined_peak_arcsec": inc.combined_peak_arcsec if inc else math.nan,
               "increment_ape_arcsec": inc.ape_arcsec if inc else math.nan}
        if effect == "coulomb":
            ref = bench.cfg.coulomb_nominal_nm
            row["cycle_ape_bound_arcsec"] = bench.sustained(option, ref, 0.0, 0.0).ape_arcsec \
                * level / ref
            row["stuck_fraction"] = inc.stuck_fraction
        rows.append(row)
    return rows


def _cycle_rows(bench: _Bench) -> list[dict]:
    rows = []
    fc = bench.cfg.coulomb_nominal_nm
    for option in GIMBAL_OPTIONS:
        for axis in AXES:
            c = bench.axis_cycle(option, axis, fc, 0.0, 0.0)
            stable = c.df.stable_cycles
            pred = max(stable, key=lambda x: x.rate_amplitude) if stable else None
            osc, live = c.oscillation, c.sustained
            rows.append({
                "option": option, "hinge_axis": axis,
                "df_freq_hz": pred.freq_hz if pred else math.nan,
                "df_rate_amplitude_rad_s": pred.rate_amplitude if pred else math.nan,
                "df_angle_amplitude_arcsec": pred.angle_amplitude_rad * ARCSEC_PER_RAD
                if pred else math.nan,
                "df_G_real_rad_s_per_nm": pred.g_real if pred else math.nan,
                "df_min_real_G_rad_s_per_nm": c.df.min_real,
                "sim_sustained": live,
                "sim_freq_hz": osc.freq_hz if live else math.nan,
                "sim_rate_fundamental_rad_s": osc.fundamental if live else 0.0,
                "sim_rate_half_range_rad_s": osc.amplitude,
                "sim_decay_ratio": osc.decay,
                "sim_stuck_fraction": c.stuck_fraction,
                "df_over_sim_amplitude": pred.rate_amplitude / osc.fundamental
                if pred and live else math.nan,
                "df_over_sim_freq": pred.freq_hz / osc.freq_hz if pred and live else math.nan,
                "los_peak_x_arcsec": c.los_peak_arcsec[0],
                "los_peak_y_arcsec": c.los_peak_arcsec[1]})
    return rows


def _cause_rows(bench: _Bench) -> list[dict]:
    rows = []
    channels = {o: _channels(o, bench.cfg.coulomb_nominal_nm, 0.0, 1.0) for o in GIMBAL_OPTIONS}
    for option in GIMBAL_OPTIONS:
        for variant in VARIANTS:
            if variant.startswith("suspension") and option != "iog":
                continue
            c = bench.closed(option, 0.0, variant)
            for i, axis in enumerate(AXES):
                df = predict_limit_cycles(c.sys, channels[option], i)
                stable = df.stable_cycles
                rows.append({"option": option, "variant": variant, "hinge_axis": axis,
                             "min_real_G_rad_s_per_nm": df.min_real,
                             "stable_cycles": len(stable),
                             "freq_hz": ", ".join(f"{x.freq_hz:.4g}" for x in stable) or "-"})
    return rows


def _summary(bench: _Bench, option: str) -> pd.DataFrame:
    cfg = bench.cfg
    cases = {e: tuple(cfg.nominal(e) if e == f else 0.0 for f in EFFECTS) for e in EFFECTS}
    cases["all three"] = tuple(cfg.nominal(e) for e in EFFECTS)
    rows = []
    for effect, levels in cases.items():
        fc = _contribution(bench, option, *levels)
        allow = bench.allowable(option, effect) if effect in EFFECTS else Allowable(math.nan,
                                                                                  "-")
        level = cfg.nominal(effect) if effect in EFFECTS else math.nan
        absent = allow.limit == "absent"
        rows.append({"effect": effect, "unit": UNITS.get(effect, "-"), "nominal_level": level,
                     "ape_increment_arcsec": fc.ape_arcsec, "rpe_increment_arcsec": fc.rpe_arcsec,
                     "cycle_ape_arcsec": fc.cycle_ape_arcsec,
                     "combined_peak_arcsec": fc.combined_peak_arcsec,
                     "allowable_level": math.nan if absent else allow.level,
                     "allowable_set_by": allow.limit,
                     "stability_limit_level": bench.stability_limit(option, effect)
                     if effect in EFFECTS else math.nan,
                     "margin_allowable_over_nominal": math.nan if absent else allow.level / level,
                     "band_low_hz": fc.band_hz[0], "band_high_hz": fc.band_hz[1],
                     "band_peak_hz": fc.peak_hz, "note": fc.note if absent else ""})
    return pd.DataFrame(rows)


def run(config: Config) -> StudyResult:
    with threadpool_limits(limits=1):  # small dense matrices: threads only contend
        return _run(config)


def _run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    bench = _bench(config)
    sweeps = {}
    for effect in EFFECTS:
        levels = config.levels(effect)
        options = OPTIONS if effect == "harness" else GIMBAL_OPTIONS
        sweeps[effect] = pd.DataFrame([row for o in progress(options, f"{effect} sweep")
                                       for row in _sweep(bench, o, effect, levels)])
        result.add_table(f"{effect}_sweep", f"Crew motion with {effect} level ({UNITS[effect]}) "
                         "alone: peak LOS error crew plus friction and APE of the friction "
                         "increment (arcsec)",
                         sweeps[effect])
    result.add_table("limit_cycles", f"Limit cycles with Coulomb friction Fc = "
                     f"{config.coulomb_nominal_nm:g} N*m on one hinge axis: describing-function "
                     "prediction (Hz, rad/s, arcsec) against the simulated oscillation of the "
                     "hinge rate (Hz, rad/s) and its LOS error (arcsec)",
                     pd.DataFrame(_cycle_rows(bench)))
    result.add_table("limit_cycle_causes", "Describing-function limit cycles per hinge axis "
                     "for loop and suspension variants: most negative Re G (rad/s per N*m), "
                     "number of stable cycles and their frequencies (Hz)",
                     pd.DataFrame(_cause_rows(bench)))
    for option in progress(OPTIONS, "summaries"):
        result.add_table(f"summary_{option}", f"{option.upper()}: allowable level of each effect "
                         f"alone (unit per row) for +{config.requirement_arcsec:g} arcsec, margin "
                         "(allowable / nominal), APE/RPE increments and combined peak at the "
                         "nominal level (arcsec), dominant band (Hz)", _summary(bench, option))
    coulomb = sweeps["coulomb"]
    curves = {}
    for option in GIMBAL_OPTIONS:
        rows = coulomb[coulomb.option == option]
        curves[f"{option.upper()} crew + friction"] = list(rows.combined_peak_arcsec)
        curves[f"{option.upper()} friction increment"] = list(
            np.maximum(rows.increment_ape_arcsec, rows.cycle_ape_bound_arcsec))
    fig = sweep_figure(config.coulomb_levels_nm, curves,
                       "Coulomb friction Fc per hinge axis (N*m)", "peak LOS error (arcsec)",
                       "Gimbal friction under crew motion: peak error vs Fc",
                       requirement=config.requirement_arcsec)
    fig.axes[0].set_xscale("log")
    result.figures["coulomb"] = fig
    result.notes.extend(_notes(config, result))
    exact = {o: peak_los_arcsec(bench.closed(o, 0.0).sys, bench.sa.profile(crew_direction(0.0)))
             for o in OPTIONS}
    grid = {o: bench.increment(o, 0.0, 0.0, 0.0).crew_peak_arcsec for o in OPTIONS}
    result.notes.append(
        f"Crew-only peaks on the uniform {config.step_s * 1e3:g} ms grid of the friction runs "
        "(each jump of the crew profile ramped over one step) against the exact jumps: "
        + ", ".join(f"{o.upper()} {grid[o]:.4g} vs {exact[o]:.4g}" for o in OPTIONS)
        + " arcsec; increments are taken on the same grid, so this does not enter them.")
    return result


def _rigid_step_peak_arcsec(option: str) -> float:
    """Largest peak (arcsec per N*m, over the axes) of a torque step on the rigid PID axis.

    ``1 / (J s^3 + K_R s^2 + K_P s + K_I)`` (third order), J = J5 + J6, lags
    ignored: the scale of the error a bearing torque causes (a reversal doubles it).
    """
    import scipy.signal

    overrides, bandwidth = dict(DESIGNS[option].overrides), DESIGNS[option].bandwidth_hz
    p = plant_params(option, overrides=overrides)
    t = np.linspace(0.0, 20.0 / bandwidth, 4001)
    peaks = []
    for j in p["inertia.J5"] + p["inertia.J6"]:
        k = table_gains(j, bandwidth)
        _, y = scipy.signal.step(scipy.signal.lti([1.0], [j, k.K_R, k.K_P, k.K_I]), T=t)
        peaks.append(float(np.max(np.abs(y))))
    return max(peaks) * ARCSEC_PER_RAD


def _notes(cfg: Config, result: StudyResult) -> list[str]:
    cycles = result.tables["limit_cycles"][1]
    causes = result.tables["limit_cycle_causes"][1]
    summary = {o: result.tables[f"summary_{o}"][1].set_index("effect") for o in OPTIONS}
    sweep = result.tables["coulomb_sweep"][1]
    notes = [
        f"Assumed nominal levels (no seed values): Coulomb Fc = {cfg.coulomb_nominal_nm:g} N*m "
        "per hinge axis (ball-bearing gimbals of this size, 1-5 N*m), viscous c = "
        f"{cfg.viscous_nominal_nms:g} N*m*s/rad (lubricant drag; back-EMF damping of a "
        "current-driven torquer is negligible), harness k_w = "
        f"{cfg.harness_nominal_nm_per_rad:g} N*m/rad (flex-lead harness, 1-10 N*m/rad), "
        f"breakaway Fs = {cfg.breakaway_ratio:g} Fc. All are assumptions, not seed values.",
        "Rule: each effect alone may add the requirement to the LOS APE (its increment over "
        "the crew-only error on the same grid). The combined rule (crew plus friction <= 1 "
        "arcsec) leaves nothing: the nominal IOG crew error is the 1 arcsec calibration "
        "point and the SEPB with 3.2 cm offset already exceeds it in this model.",
    ]
    parts = []
    for option in GIMBAL_OPTIONS:
        row = summary[option].loc["coulomb"]
        small = sweep[sweep.option == option].iloc[0]
        parts.append(f"{option.upper()} {row.allowable_level:.3g} N*m (margin "
                     f"{row.margin_allowable_over_nominal:.2g} at the assumed "
                     f"{row.nominal_level:g} N*m; {small.increment_ape_arcsec / small.level:.3g} "
                     f"arcsec per N*m at small Fc, rigid-axis torque-step peak "
                     f"{_rigid_step_peak_arcsec(option):.3g} arcsec per N*m)")
    notes.append("Coulomb friction dominates: the allowable Fc is " + "; ".join(parts) + ". The "
                 "bearing passes the orbiter's crew-induced motion to the telescope as a torque "
                 "of size Fc whose sign follows the relative rate, and the low-bandwidth loops "
                 "reject it only slowly. Meeting the allowable needs friction compensation or a "
                 "far smaller bearing torque than assumed.")
    for option in GIMBAL_OPTIONS:
        rows = cycles[cycles.option == option]
        live = rows[rows.sim_sustained]
        if live.empty:
            ring = rows.loc[rows[["los_peak_x_arcsec", "los_peak_y_arcsec"]].max(axis=1).idxmax()]
            notes.append(
                f"{option.upper()}: the describing function predicts no limit cycle on any hinge "
                f"axis and the simulations settle with the hinges stuck (stuck fraction "
                f"{rows.sim_stuck_fraction.min():.2f} or more over the second half). Stuck, "
                "the gimbal no longer lets the loop act, and a kicked run keeps ringing "
                f"(LOS {max(ring.los_peak_x_arcsec, ring.los_peak_y_arcsec):.3g} arcsec over "
                f"the second half after a {KICK_RATIO:g} Fc kick on axis {ring.hinge_axis}) in a "
                "lightly damped structural mode, decaying only with the structural damping: "
                "a dead band of size ~Fc in the loop torque.")
            continue
        items = [f"axis {r.hinge_axis} at {r.sim_freq_hz:.3g} Hz (DF {r.df_freq_hz:.3g} Hz; "
                 f"DF/simulated rate amplitude {r.df_over_sim_amplitude:.2f}; LOS peak "
                 f"{np.hypot(r.los_peak_x_arcsec, r.los_peak_y_arcsec):.3g} arcsec; decay ratio "
                 f"{r.sim_decay_ratio:.3f})" for r in live.itertuples()]
        notes.append(f"{option.upper()} hunts with pure Coulomb friction at Fc = "
                     f"{cfg.coulomb_nominal_nm:g} N*m: " + "; ".join(items) + ". Amplitudes "
                     "scale with Fc. A decay ratio above 1 means the cycle is still growing "
                     "slowly at the end of the run, so its amplitude is a slight underestimate.")
        bad = live[(live.df_over_sim_amplitude - 1).abs() > 0.2]
        if not bad.empty:
            notes.append(
                f"{option.upper()}: the describing function misses the amplitude of the cycle "
                f"on axis {', '.join(bad.hinge_axis)} (DF/simulated "
                f"{', '.join(f'{x:.2f}' for x in bad.df_over_sim_amplitude)}) while its "
                f"frequency holds within {(bad.df_over_sim_freq - 1).abs().max():.0%}: that "
                "cycle is far from sinusoidal (the hinge "
                f"sticks for {bad.sim_stuck_fraction.mean():.0%} of each period and rings at "
                "each breakaway), so the filtering hypothesis of the describing function fails.")
        iog = causes[causes.option == option].groupby("variant").stable_cycles.sum()
        gone = [v for v, n in iog.items() if n == 0]
        kept = [v for v, n in iog.items() if n > 0 and v != "nominal"]
        notes.append(f"{option.upper()} limit-cycle cause (describing function): cycles remain "
                     f"with {', '.join(kept) or 'no variant'}; they vanish with "
                     f"{', '.join(gone) or 'no variant'}. The soft IOG suspension puts pedestal "
                     "modes inside the loop bandwidth, so the closed loop makes the bearing "
                     "port active (Re G < 0 where G is real).")
    iog = summary["iog"]
    crossing = cycles[cycles.option == "iog"].dropna(subset=["df_G_real_rad_s_per_nm"])
    nyquist = crossing.loc[crossing.df_G_real_rad_s_per_nm.idxmin()]
    notes.append(
        "Viscous bearing friction is harmless at the assumed level but destabilises the IOG "
        f"from c = {iog.loc['viscous'].stability_limit_level:.3g} N*m*s/rad (eigenvalue "
        f"bisection; by Nyquist c = -1/G(jw) = {-1 / nyquist.df_G_real_rad_s_per_nm:.3g} at "
        f"the negative real crossing of hinge axis {nyquist.hinge_axis}, whose port the loop "
        f"makes active); the 1 arcsec allowable ({iog.loc['viscous'].allowable_level:.3g}) "
        "falls just below it. Harness "
        f"springs: allowable {iog.loc['harness'].allowable_level:.3g} (IOG), "
        f"{summary['sepb'].loc['harness'].allowable_level:.3g} (SEPB) and "
        f"{summary['fp'].loc['harness'].allowable_level:.3g} N*m/rad (FP, across the "
        "suspension, set by stability), far above flex-lead levels.")
    notes.append("Floated Pallet: no gimbal bearing, so Coulomb and viscous friction are absent; "
                 "CMG gimbal friction is inside the CMG gimbal-rate loop and out of scope.")
    return notes
