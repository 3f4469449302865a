"""The friction and wire-harness model of the IPS loops: stick-slip runs and the budget line.

Shared by the ``friction-wire`` study (sweeps, limit cycles, allowable levels) and the
``pointing-budget`` study (the nominal friction and harness increment).
"""


from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import control
import numpy as np
import scipy.optimize
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD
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
from arcsec.plants.ips.loops import (
    CREW_INPUTS,
    DESIGNS,
    SensorActuator,
    calibrated,
    crew_direction,
    gimbal_loop,
    pallet_loop,
)
from arcsec.plants.registry import build_plant, plant_params, replacement_key
from arcsec.plants.second_order import SecondOrderModel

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


def friction_channels(option: str, coulomb: float, viscous: float, ratio: float,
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
class FrictionBench:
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
            A = with_viscous(c.sys, friction_channels(option, 0.0, viscous, 1.0)).A
            return spectral_abscissa(A, c.n_free) <= UNSTABLE_REAL
        return self._once(("stable", option, viscous, harness), make)

    def crew_run(self, option: str, coulomb: float, viscous: float, harness: float) -> _Run:
        """Crew motion (shape A along y) on the nominal design with these friction levels."""
        def make():
            cfg = self.cfg
            channels = friction_channels(option, coulomb, viscous, cfg.breakaway_ratio)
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
            channels = friction_channels(option, coulomb, viscous, cfg.breakaway_ratio, axes=axis)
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
def _bench_for(cfg: Config, params: tuple) -> FrictionBench:
    return FrictionBench(cfg)


def shared_bench(cfg: Config) -> FrictionBench:
    """The shared workbench of ``cfg`` under the current parameter files."""
    return _bench_for(cfg, replacement_key())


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
        bench = shared_bench(dataclasses.replace(config or Config(), window_s=window_s))
        return bench_contribution(bench, option, coulomb_nm, viscous_nms, harness_nm_per_rad)


def bench_contribution(bench: FrictionBench, option: str, coulomb_nm: float, viscous_nms: float,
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
