"""The sampled-data model of the IPS loops: design rates, stability limits and the budget line.

Shared by the ``sampling-quantisation`` study (the sweeps, margins and checks) and the
``pointing-budget`` study (the nominal sampling and quantisation contribution).
"""


from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.optimize
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD, RAD_PER_ARCSEC
from arcsec.design.loops import close_loop, free_eigenvalue_count, loop_transfer
from arcsec.design.margins import LoopMargins, loop_margins
from arcsec.design.metrics import pointing_metrics
from arcsec.design.sampled import (
    LoopSampler,
    SampledDisturbance,
    SampledLoop,
    SampledResponse,
    central_band_hz,
    crew_disturbance,
    lowest_stable_rate_hz,
    quantisation_noise,
    simulate_sampled,
)
from arcsec.design.timeresponse import simulate_profile
from arcsec.plants.ips.crew import CrewMotionProfile
from arcsec.plants.ips.loops import (
    CREW_INPUTS,
    DESIGNS,
    calibrated,
    crew_direction,
    gimbal_loop,
    pallet_loop,
)
from arcsec.plants.registry import build_plant, plant_params

#: Log-spaced grid points of the margin scans (the results match the 2000-point default).
MARGIN_GRID = 300
#: Step search: factors on the white-model step, smallest first (2^(1/8) apart, 1/8 to 2).
STEP_FACTORS = 2.0 ** (np.arange(-24, 9) / 8)


@dataclass(frozen=True)
class Config:
    options: tuple[str, ...] = field(default=("iog", "sepb", "fp"),
                                     metadata={"choices": tuple(DESIGNS)})
    rates_hz: tuple[float, ...] = (5.0, 8.0, 12.0, 20.0, 30.0, 50.0, 80.0, 100.0, 150.0,
                                   250.0, 500.0)
    nominal_rate_hz: float = 100.0
    delay_fraction: float = 1.0
    budget_share: float = 0.1
    max_phase_loss_deg: float = 20.0
    requirement_arcsec: float = 1.0
    sigma_level: float = 3.0
    window_s: float = 10.0
    t_end_s: float = 10.0
    gyro_step_arcsec: float = 0.05
    dac_bits: int = 16
    torquer_full_scale_nm: float = 10.0
    cmg_full_scale_nm: float = 200.0


@dataclass(frozen=True, eq=False)
class RateRun:
    """A sampled loop at one rate with its crew-motion disturbance and unquantised response."""

    loop: SampledLoop
    disturbance: SampledDisturbance | None
    linear: SampledResponse | None


@dataclass(frozen=True, eq=False)
class OptionDesign:
    """Nominal continuous design of one option, its sampler, crew profile and margins."""

    option: str
    bandwidth_hz: float
    sampler: LoopSampler
    closed: control.StateSpace
    profile: CrewMotionProfile
    continuous_margins: tuple[LoopMargins, ...]
    _runs: dict = field(default_factory=dict, repr=False)

    @property
    def critical_channel(self) -> int:
        """The channel with the smallest continuous delay margin (sampling acts as a delay)."""
        return int(np.argmin([m.delay_margin_s for m in self.continuous_margins]))

    def run_at(self, rate_hz: float, config: Config) -> RateRun:
        """The sampled loop at ``rate_hz`` with ``delay_fraction`` of a period of delay (cached)."""
        key = (rate_hz, config.delay_fraction, config.t_end_s, config.window_s)
        if key not in self._runs:
            s = self.sampler.at(rate_hz, config.delay_fraction / rate_hz)
            if s.stability().stable:
                d = crew_disturbance(s, self.profile, max(config.t_end_s, config.window_s),
                                     CREW_INPUTS)
                self._runs[key] = RateRun(s, d, simulate_sampled(s, d))
            else:
                self._runs[key] = RateRun(s, None, None)
        return self._runs[key]


def nominal_design(option: str) -> OptionDesign:
    """The option's nominal design (``ips_loops.DESIGNS``), calibrated sensors and crew force."""
    if option not in DESIGNS:
        raise KeyError(f"unknown option '{option}'; choose one of {sorted(DESIGNS)}")
    d = DESIGNS[option]
    bandwidth, overrides, placement = d.bandwidth_hz, dict(d.overrides), dict(d.placement)
    sa = calibrated()
    p = plant_params(option, overrides=overrides)
    plant = build_plant(option, overrides=overrides).to_statespace()
    loop = (pallet_loop if option == "fp" else gimbal_loop)(p, bandwidth, sa, **placement)
    n_free = free_eigenvalue_count(plant, loop)
    margins = tuple(loop_margins(loop_transfer(plant, loop, "actuator", i), n_rigid=n_free,
                                 allow_unstable=True, n_grid=MARGIN_GRID)
                    for i in range(len(loop.channels)))
    return OptionDesign(option, bandwidth, LoopSampler(plant, loop), close_loop(plant, loop),
                        sa.profile(crew_direction(0.0)), margins)


def torque_step_nm(option: str, config: Config) -> float:
    """Assumed torque DAC step (N*m): full scale +-F over ``2**dac_bits`` levels."""
    full = config.cmg_full_scale_nm if option == "fp" else config.torquer_full_scale_nm
    return 2.0 * full / 2**config.dac_bits


@dataclass(frozen=True)
class CrewComparison:
    """Crew-motion line-of-sight error of the sampled loop against the continuous one (arcsec).

    ``extra_*`` describe the difference signal (sampled minus continuous, 2-axis
    norm): its peak (APE) and its RPE over ``window_s``; ``extra_band_hz`` the band
    (Hz) holding the central 80 % of its energy; ``peak_command_nm`` the largest
    applied command (N*m). Unstable loops carry inf.
    """

    rate_hz: float
    delay_s: float
    stable: bool
    sampled_peak_arcsec: float
    continuous_peak_arcsec: float
    extra_ape_arcsec: float
    extra_rpe_arcsec: float
    extra_band_hz: tuple[float, float]
    peak_command_nm: float


def crew_comparison(design: OptionDesign, rate_hz: float, config: Config) -> CrewComparison:
    """Sampled against continuous crew-motion error at ``rate_hz`` (Hz)."""
    run = design.run_at(rate_hz, config)
    s = run.loop
    if run.linear is None:
        return CrewComparison(rate_hz, s.delay_s, False, math.inf, math.nan, math.inf,
                              math.inf, (math.nan, math.nan), math.inf)
    t, h, y = run.linear.t, s.output_step_s, run.linear.y
    ref = simulate_profile(design.closed, design.profile, t[-1], h, CREW_INPUTS,
                           outputs=s.observed)
    diff = y - ref.y
    window = min(round(config.window_s / h), t.size - 1) * h
    energy = np.sum(np.abs(np.fft.rfft(diff, axis=0)) ** 2, axis=1)
    return CrewComparison(
        rate_hz, s.delay_s, True, float(np.max(np.linalg.norm(y, axis=1))) * ARCSEC_PER_RAD,
        float(np.max(np.linalg.norm(y - diff, axis=1))) * ARCSEC_PER_RAD,
        float(np.max(np.linalg.norm(diff, axis=1))) * ARCSEC_PER_RAD,
        pointing_metrics(t, diff, window).rpe_arcsec,
        central_band_hz(np.fft.rfftfreq(t.size, h), energy),
        float(np.max(np.abs(run.linear.command))))


def stability_limit_hz(design: OptionDesign, config: Config) -> float:
    """Rate (Hz) above which the loop is stable on the whole grid, bisected (NaN: none)."""
    rates = sorted(config.rates_hz)
    stable = [design.run_at(r, config).loop.stability().stable for r in rates]
    if not stable[-1]:
        return math.nan
    unstable = [r for r, ok in zip(rates, stable, strict=True) if not ok]
    if not unstable:
        return float(rates[0])
    lo = unstable[-1]
    return lowest_stable_rate_hz(
        lambda r: design.sampler.at(r, config.delay_fraction / r), lo,
        rates[rates.index(lo) + 1])


def rate_for_extra_hz(design: OptionDesign, target_arcsec: float, config: Config,
                      limit_hz: float) -> float:
    """Lowest rate (Hz) from which on the extra crew error stays <= ``target_arcsec``.

    Candidates: the stability limit ``limit_hz`` (stable end of its bracket) and the
    grid rates above it; the last excess is refined by Brent's method on the
    log-log curve. NaN when even the highest grid rate exceeds the target.
    """
    rates = [limit_hz] + sorted(r for r in config.rates_hz if r > limit_hz)
    extra = [crew_comparison(design, r, config).extra_ape_arcsec for r in rates]
    above = [i for i, e in enumerate(extra) if e > target_arcsec]
    if not above:
        return float(rates[0])
    i = above[-1]
    if i == len(rates) - 1:
        return math.nan

    def excess(log_rate: float) -> float:
        return math.log(crew_comparison(design, math.exp(log_rate), config).extra_ape_arcsec
                        / target_arcsec)

    return float(math.exp(scipy.optimize.brentq(excess, math.log(rates[i]),
                                                 math.log(rates[i + 1]), xtol=5e-3)))


def phase_rate_hz(design: OptionDesign, config: Config) -> float:
    """Rate (Hz) at which the first-order phase loss ``w_c (T + tau)`` of the fastest gain
    crossover of any axis equals ``max_phase_loss_deg``."""
    wc = max(c.freq_rad_s for m in design.continuous_margins for c in m.gain_crossings)
    return wc * (1.0 + config.delay_fraction) / math.radians(config.max_phase_loss_deg)


def quantised_extra_arcsec(design: OptionDesign, rate_hz: float, gyro_step_rad: float,
                           torque_step_nm: float, config: Config) -> float:
    """Peak 2-axis quantisation-induced error (arcsec) of the crew-motion run, nonlinear."""
    run = design.run_at(rate_hz, config)
    q = simulate_sampled(run.loop, run.disturbance, gyro_step_rad, torque_step_nm)
    return float(np.max(np.linalg.norm(q.y - run.linear.y, axis=1))) * ARCSEC_PER_RAD


def allowable_step(design: OptionDesign, rate_hz: float, quantiser: str, model_step: float,
                   config: Config) -> float:
    """Largest gyro (rad) or torque (N*m) step keeping the nonlinear crew-motion
    quantisation error within the requirement, with every smaller grid step passing.

    The grid is :data:`STEP_FACTORS` times ``model_step`` (9 % apart), scanned
    upwards to the first failure; NaN when its smallest step already fails. The
    quantised response is not monotone in the step, so the answer has the grid's
    resolution, not more.
    """
    passing = math.nan
    for step in model_step * STEP_FACTORS:
        g, t = (step, 0.0) if quantiser == "gyro" else (0.0, step)
        if quantised_extra_arcsec(design, rate_hz, g, t, config) > config.requirement_arcsec:
            break
        passing = float(step)
    return passing


@dataclass(frozen=True)
class SamplingContribution:
    """Pointing-budget contribution of sampling and quantisation for one option (arcsec).

    Quantisation noise (random, 1-sigma, white model): ``noise_ape_arcsec`` the RMS
    of the 2-axis norm, ``noise_ape_axis_arcsec`` per axis (x, y), ``noise_rpe_arcsec``
    the 2-axis norm after removing the mean over ``window_s`` (s).
    ``quantised_crew_extra_arcsec`` is the nonlinear check at the same steps: peak
    quantisation-induced error of the crew-motion run. Sampling (deterministic, crew
    motion): ``crew_extra_ape_arcsec`` the peak 2-axis norm of sampled minus continuous
    error, ``crew_extra_rpe_arcsec`` its RPE over the window. Allowable levels for
    +-1 arcsec, each effect alone: ``rate_for_requirement_hz`` (extra crew error = 1
    arcsec), ``gyro_step_for_requirement_rad`` and ``torque_step_for_requirement_nm``
    (nonlinear crew-motion run), and the white model's ``*_model_*`` (3-sigma noise
    norm = 1 arcsec). Bands (Hz) hold the central 80 % of each error's variance or
    energy.
    """

    option: str
    fs_hz: float
    delay_s: float
    gyro_step_rad: float
    torque_step_nm: float
    window_s: float
    noise_ape_arcsec: float
    noise_ape_axis_arcsec: tuple[float, ...]
    noise_rpe_arcsec: float
    noise_band_hz: tuple[float, float]
    quantised_crew_extra_arcsec: float
    crew_extra_ape_arcsec: float
    crew_extra_rpe_arcsec: float
    crew_extra_band_hz: tuple[float, float]
    sampled_peak_arcsec: float
    continuous_peak_arcsec: float
    rate_for_requirement_hz: float
    gyro_step_for_requirement_rad: float
    torque_step_for_requirement_nm: float
    gyro_step_for_requirement_model_rad: float
    torque_step_for_requirement_model_nm: float
    gyro_noise_band_hz: tuple[float, float]
    torque_noise_band_hz: tuple[float, float]


def design_contribution(design: OptionDesign, fs_hz: float, gyro_step: float, torque_step: float,
                  config: Config, limit_hz: float) -> SamplingContribution:
    crew = crew_comparison(design, fs_hz, config)
    if not crew.stable:
        raise ValueError(f"{design.option}: the loop sampled at {fs_hz:g} Hz with a "
                         f"{crew.delay_s:g} s delay is unstable")
    s, w = design.run_at(fs_hz, config).loop, config.window_s
    noise = quantisation_noise(s, gyro_step, torque_step, w)
    unit_gyro = quantisation_noise(s, 1.0, 0.0, w)
    unit_torque = quantisation_noise(s, 0.0, 1.0, w)
    allowed = config.requirement_arcsec * RAD_PER_ARCSEC / config.sigma_level
    model_gyro, model_torque = allowed / unit_gyro.norm_rms_rad, allowed / unit_torque.norm_rms_rad
    return SamplingContribution(
        option=design.option, fs_hz=fs_hz, delay_s=s.delay_s, gyro_step_rad=gyro_step,
        torque_step_nm=torque_step, window_s=w,
        noise_ape_arcsec=noise.norm_rms_rad * ARCSEC_PER_RAD,
        noise_ape_axis_arcsec=tuple(v * ARCSEC_PER_RAD for v in noise.rms_rad),
        noise_rpe_arcsec=noise.norm_rpe_rad * ARCSEC_PER_RAD, noise_band_hz=noise.band_hz,
        quantised_crew_extra_arcsec=quantised_extra_arcsec(design, fs_hz, gyro_step,
                                                           torque_step, config),
        crew_extra_ape_arcsec=crew.extra_ape_arcsec, crew_extra_rpe_arcsec=crew.extra_rpe_arcsec,
        crew_extra_band_hz=crew.extra_band_hz, sampled_peak_arcsec=crew.sampled_peak_arcsec,
        continuous_peak_arcsec=crew.continuous_peak_arcsec,
        rate_for_requirement_hz=rate_for_extra_hz(design, config.requirement_arcsec, config,
                                                  limit_hz),
        gyro_step_for_requirement_rad=allowable_step(design, fs_hz, "gyro", model_gyro, config),
        torque_step_for_requirement_nm=allowable_step(design, fs_hz, "torque", model_torque,
                                                      config),
        gyro_step_for_requirement_model_rad=model_gyro,
        torque_step_for_requirement_model_nm=model_torque,
        gyro_noise_band_hz=unit_gyro.band_hz, torque_noise_band_hz=unit_torque.band_hz)


def sampling_contribution(option: str, fs_hz: float, gyro_step_rad: float,
                          torque_step_nm: float, window_s: float = 10.0,
                          config: Config | None = None) -> SamplingContribution:
    """Sampling and quantisation contribution of ``option`` (iog, sepb, fp) for the budget.

    ``fs_hz`` the sample rate (Hz), ``gyro_step_rad`` the gyro pulse weight (rad),
    ``torque_step_nm`` the command step (N*m), ``window_s`` the RPE window (s); the
    delay, record length and rate grid come from ``config`` (default :class:`Config`).
    """
    config = Config(window_s=window_s) if config is None else config
    with threadpool_limits(limits=1):  # small dense matrices: threads only contend
        design = nominal_design(option)
        return design_contribution(design, fs_hz, gyro_step_rad, torque_step_nm, config,
                             stability_limit_hz(design, config))


def design_rate_hz(limits_hz: tuple[float, ...], config: Config) -> float:
    """The largest of the nominal rate and ``limits_hz``, rounded up to a multiple of 10 Hz."""
    need = max(config.nominal_rate_hz, *limits_hz)
    return 10.0 * math.ceil(need / 10.0 - 1e-9)




def design_rates(design: OptionDesign, config: Config) -> tuple[float, dict[str, float]]:
    """The design rate (Hz) of an option and the rates (Hz) it is the largest of (rounded).

    ``limit``: lowest rate above which the loop is stable; ``phase``: the
    ``max_phase_loss_deg`` rate; ``share``: the rate at which the extra crew
    error is ``budget_share`` of the requirement.
    """
    limit = stability_limit_hz(design, config)
    rates = {"limit": limit, "phase": phase_rate_hz(design, config),
             "share": rate_for_extra_hz(design, config.budget_share * config.requirement_arcsec,
                                        config, limit)}
    return design_rate_hz(tuple(rates.values()), config), rates
