"""Study: pointing error from gyro and actuator noise, allowable noise levels (seed Section 7 e).

The seed recommends (L4040-4041) determining "the effects of sensor and
actuator noise on the pointing performance of the IOG, SEPB and Floated
Pallet" and "the allowable levels of these noise sources consistent with
meeting +-1 arc-sec pointing stability". It gives no numbers, so nothing here
is compared with the seed; the tables are the answer.

Nominal designs (as across the project): IOG 2 Hz loop, gyros on the
telescope, 0 deg look angle; SEPB 1 Hz loop with a 3.2 cm telescope CM offset;
Floated Pallet 1 Hz loop, gyros on body 2 (``pallet_a``), CMGs on body 2.
Crew force along orbiter y.

Noise sources (white; levels are two-sided amplitude spectral densities, see
:mod:`design.noise`), one independent source per loop channel, equal on the
three axes:

* gyro angle random walk (white rate noise at the gyro input), deg/sqrt(h);
* gyro angle noise (readout/quantisation white noise on the integrated angle,
  i.e. a rate noise rising with frequency), arcsec/sqrt(Hz);
* actuator torque noise at the plant torque input: gimbal torquer (IOG,
  SEPB) or CMG (Floated Pallet), N*m/sqrt(Hz).

Pointing error: the two-axis line of sight; 1-sigma values per axis and the
two-axis RSS ``sqrt(sx^2 + sy^2)`` (the RMS of the radial error). RPE: error
minus its mean over the trailing window (Pade metric filter of
``Config.rpe_pade_order``, checked against the exact window). Budget rule
(stated, the project's convention): the crew-motion peak error (deterministic,
:func:`studies.ips_loops.peak_los_arcsec`) plus 3 sigma of the RSS of all
random contributions must not exceed the requirement; applied to the RPE
(the seed's requirement is pointing *stability*). The rate-gyro loops have no
absolute attitude reference, so the gyro angle random walk makes the APE a
random walk; the APE is reported after ``observation_s`` from an initialised
attitude.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from arcsec.design.noise import (
    STATIONARY,
    VarianceSpectrum,
    allowable_level,
    covariance_after,
    differentiated_input,
    frequency_grid,
    loop_noise_inputs,
    monte_carlo_rpe,
    output_covariance,
    rpe_covariance,
    variance_spectrum,
)
from arcsec.plants.ips.loops import (
    ARCSEC_PER_RAD,
    DESIGNS,
    calibrated,
    closed_ips,
    crew_direction,
    gimbal_loop,
    pallet_loop,
    peak_los_arcsec,
)
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure

NAME = "sensor-noise"
TITLE = "Sensor and actuator noise: RPE, APE and allowable levels for +-1 arcsec (Section 7 e)"
REPRODUCES = ("seed000:Section 7",)
OPTIONS = ("iog", "sepb", "fp")
LOS = ("los_theta_x", "los_theta_y")
RAD_PER_DEG_PER_SQRT_H = np.pi / 180 / 60.0       # 1 deg/sqrt(h) in rad/sqrt(s)
RAD_PER_ARCSEC = 1 / ARCSEC_PER_RAD
HANDBOOK_PADE_ORDER = 2


@dataclass(frozen=True)
class NoiseLevels:
    """Noise levels (two-sided ASDs) in the units named; each is an assumption (module notes)."""

    gyro_arw_deg_per_sqrt_h: float = 0.001
    gyro_angle_noise_arcsec_per_sqrt_hz: float = 0.0015
    torquer_noise_nm_per_sqrt_hz: float = 3e-4
    cmg_noise_nm_per_sqrt_hz: float = 0.01


@dataclass(frozen=True)
class Config:
    """Study settings: window (s), observation (s), requirement (arcsec), levels, Monte Carlo."""

    window_s: float = 10.0
    observation_s: float = 1800.0
    requirement_arcsec: float = 1.0
    k_sigma: float = 3.0
    rpe_pade_order: int = 16
    gyro_arw_deg_per_sqrt_h: float = NoiseLevels.gyro_arw_deg_per_sqrt_h
    gyro_angle_noise_arcsec_per_sqrt_hz: float = NoiseLevels.gyro_angle_noise_arcsec_per_sqrt_hz
    torquer_noise_nm_per_sqrt_hz: float = NoiseLevels.torquer_noise_nm_per_sqrt_hz
    cmg_noise_nm_per_sqrt_hz: float = NoiseLevels.cmg_noise_nm_per_sqrt_hz
    windows_s: tuple[float, ...] = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)
    mc_option: str = field(default="iog", metadata={"choices": OPTIONS})
    mc_records: int = 48
    mc_record_s: float = 300.0
    mc_dt_s: float = 0.05
    mc_seed: int = 20250107

    def levels(self) -> NoiseLevels:
        return NoiseLevels(self.gyro_arw_deg_per_sqrt_h,
                           self.gyro_angle_noise_arcsec_per_sqrt_hz,
                           self.torquer_noise_nm_per_sqrt_hz, self.cmg_noise_nm_per_sqrt_hz)


@dataclass(frozen=True, eq=False)
class UnitChannel:
    """One noise source of one option at unit level: ``x' = A x + B w``, LOS ``= C x`` (rad).

    ``unit`` is the level's unit, ``rad_per_unit`` the SI level (rad/sqrt(s),
    rad/sqrt(Hz) or N*m/sqrt(Hz)) of one ``unit``, ``nominal`` the level in ``unit``.
    """

    source: str
    unit: str
    rad_per_unit: float
    nominal: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    def scaled(self) -> tuple:
        """``(A, B, C)`` per one ``unit`` of level, C in arcsec."""
        return self.A, self.B * self.rad_per_unit, self.C * ARCSEC_PER_RAD


def unit_channels(option: str, levels: NoiseLevels = NoiseLevels()) -> tuple[UnitChannel, ...]:
    """The three noise channels of a nominal design (gyro ARW, gyro angle noise, torque noise)."""
    if option not in DESIGNS:
        raise KeyError(f"unknown option '{option}' (have: {', '.join(DESIGNS)})")
    d = DESIGNS[option]
    overrides = dict(d.overrides)
    p = plant_params(option, overrides=overrides)
    plant = build_plant(option, overrides=overrides).to_statespace()
    loop = (pallet_loop if option == "fp" else gimbal_loop)(p, d.bandwidth_hz, calibrated(),
                                                              **dict(d.placement))
    ni = loop_noise_inputs(plant, loop)
    C = ni.outputs(LOS)
    _, Bd, Cd = differentiated_input(ni.A, ni.rate_noise, C)
    actuator = ("CMG torque noise", levels.cmg_noise_nm_per_sqrt_hz) if option == "fp" else (
        "gimbal torquer noise", levels.torquer_noise_nm_per_sqrt_hz)
    return (
        UnitChannel("gyro angle random walk", "deg/sqrt(h)", RAD_PER_DEG_PER_SQRT_H,
                    levels.gyro_arw_deg_per_sqrt_h, ni.A, ni.rate_noise, C),
        UnitChannel("gyro angle noise", "arcsec/sqrt(Hz)", RAD_PER_ARCSEC,
                    levels.gyro_angle_noise_arcsec_per_sqrt_hz, ni.A, Bd, Cd),
        UnitChannel(actuator[0], "N*m/sqrt(Hz)", 1.0, actuator[1], ni.A, ni.torque_noise, C),
    )


def crew_peak_arcsec(option: str) -> float:
    """Peak two-axis LOS error (arcsec) of a nominal design, calibrated crew force along y."""
    d = DESIGNS[option]
    sa = calibrated()
    closed = closed_ips(option, dict(d.overrides), d.bandwidth_hz, sa, **dict(d.placement))
    return peak_los_arcsec(closed, sa.profile(crew_direction(0.0)))


@dataclass(frozen=True)
class SourceContribution:
    """One noise source at its nominal level: 1-sigma errors (arcsec), band (Hz), allowables.

    RPE over the window: per axis, two-axis RSS (``rpe_arcsec``, Pade of the
    study's order), the same with the exact window (``rpe_exact_window_arcsec``,
    spectrum integral) and with the handbook's order-2 filter. APE:
    ``ape_growth`` (:mod:`design.noise` classes), the random-walk rate
    (arcsec/sqrt(s), two-axis RSS; 0 if none) and the two-axis 1-sigma APE
    after the observation time from rest. Allowable levels (in ``unit``): this
    source alone; with the crew peak; with the crew peak and the other sources
    at nominal (``allowable_in_budget``, NaN when those alone break the budget).
    """

    source: str
    unit: str
    nominal_level: float
    rpe_x_arcsec: float
    rpe_y_arcsec: float
    rpe_arcsec: float
    rpe_exact_window_arcsec: float
    rpe_handbook_pade_arcsec: float
    ape_growth: str
    random_walk_arcsec_per_sqrt_s: float
    ape_arcsec: float
    band_hz: tuple[float, float]
    peak_hz: float
    allowable_alone: float
    allowable_with_crew: float
    allowable_in_budget: float

    @property
    def margin(self) -> float:
        """Allowable level in the full budget over the nominal level (> 1: meets)."""
        return self.allowable_in_budget / self.nominal_level


@dataclass(frozen=True)
class NoiseContribution:
    """Noise contribution of one option to the pointing budget (arcsec, 1-sigma, two-axis RSS).

    ``rpe_arcsec``/``ape_arcsec``: all sources together at nominal level (RPE
    over ``window_s``; APE after ``observation_s`` from rest, growing with it
    when ``random_walk_arcsec_per_sqrt_s`` > 0). ``band_hz``/``peak_hz``: band
    holding the central 80 % of the RPE variance and its peak. ``crew_peak_arcsec``
    is the deterministic part; the budget is ``crew + k_sigma * sigma``.
    """

    option: str
    window_s: float
    observation_s: float
    requirement_arcsec: float
    k_sigma: float
    crew_peak_arcsec: float
    sources: tuple[SourceContribution, ...]
    rpe_arcsec: float
    ape_arcsec: float
    random_walk_arcsec_per_sqrt_s: float
    band_hz: tuple[float, float]
    peak_hz: float

    @property
    def rpe_budget_arcsec(self) -> float:
        return self.crew_peak_arcsec + self.k_sigma * self.rpe_arcsec

    @property
    def ape_budget_arcsec(self) -> float:
        return self.crew_peak_arcsec + self.k_sigma * self.ape_arcsec

    @property
    def meets_rpe(self) -> bool:
        return self.rpe_budget_arcsec <= self.requirement_arcsec


def _rss(cov: np.ndarray) -> float:
    return float(np.sqrt(np.trace(cov)))


@dataclass(frozen=True, eq=False)
class _PerUnit:
    """Per-unit-level results of one channel (arcsec^2 covariances, spectrum)."""

    rpe: np.ndarray
    rpe_handbook: np.ndarray
    ape_growth: str
    diffusion: np.ndarray
    ape: np.ndarray
    spectrum: VarianceSpectrum


def _per_unit(ch: UnitChannel, window_s: float, observation_s: float, order: int) -> _PerUnit:
    A, B, C = ch.scaled()
    rpe = rpe_covariance(A, B, C, window_s, order)
    if not rpe.finite:
        raise ValueError(f"{ch.source}: the RPE grows without bound ({rpe.growth})")
    ape = output_covariance(A, B, C)
    at_obs = ape.stationary if ape.growth == STATIONARY else covariance_after(A, B, C,
                                                                              observation_s)
    return _PerUnit(rpe.stationary, rpe_covariance(A, B, C, window_s,
                                                   HANDBOOK_PADE_ORDER).stationary,
                    ape.growth, ape.diffusion, at_obs,
                    variance_spectrum(A, B, C, frequency_grid(A), window_s))


def rpe_sigma_arcsec(channels: tuple[UnitChannel, ...], window_s: float, order: int) -> float:
    """1-sigma RPE (arcsec, two-axis RSS) of all channels together at their nominal levels."""
    return float(np.sqrt(sum(ch.nominal**2 * np.trace(
        rpe_covariance(*ch.scaled(), window_s, order).stationary) for ch in channels)))


def contribution_from(option: str, channels: tuple[UnitChannel, ...], crew_arcsec: float,
                      window_s: float, observation_s: float, requirement_arcsec: float,
                      k_sigma: float, pade_order: int) -> NoiseContribution:
    """:class:`NoiseContribution` from prepared channels and crew peak (see noise_contribution)."""
    units = [_per_unit(ch, window_s, observation_s, pade_order) for ch in channels]
    var = [ch.nominal**2 * np.trace(u.rpe) for ch, u in zip(channels, units, strict=True)]
    total = float(np.sum(var))
    sources = []
    for i, (ch, u) in enumerate(zip(channels, units, strict=True)):
        s1 = _rss(u.rpe)
        sources.append(SourceContribution(
            source=ch.source, unit=ch.unit, nominal_level=ch.nominal,
            rpe_x_arcsec=float(ch.nominal * np.sqrt(u.rpe[0, 0])),
            rpe_y_arcsec=float(ch.nominal * np.sqrt(u.rpe[1, 1])),
            rpe_arcsec=ch.nominal * s1,
            rpe_exact_window_arcsec=float(ch.nominal * np.sqrt(u.spectrum.variance)),
            rpe_handbook_pade_arcsec=ch.nominal * _rss(u.rpe_handbook),
            ape_growth=u.ape_growth,
            random_walk_arcsec_per_sqrt_s=ch.nominal * _rss(u.diffusion),
            ape_arcsec=ch.nominal * _rss(u.ape), band_hz=u.spectrum.band(),
            peak_hz=u.spectrum.peak_hz,
            allowable_alone=allowable_level(s1, requirement_arcsec, k_sigma),
            allowable_with_crew=allowable_level(s1, requirement_arcsec, k_sigma, crew_arcsec),
            allowable_in_budget=allowable_level(s1, requirement_arcsec, k_sigma, crew_arcsec,
                                                total - var[i])))
    combined = VarianceSpectrum(
        freq_hz=units[0].spectrum.freq_hz, window_s=window_s,
        density=sum(ch.nominal**2 * u.spectrum.density for ch, u in zip(channels, units,
                                                                        strict=True)))
    return NoiseContribution(
        option=option, window_s=window_s, observation_s=observation_s,
        requirement_arcsec=requirement_arcsec, k_sigma=k_sigma, crew_peak_arcsec=crew_arcsec,
        sources=tuple(sources), rpe_arcsec=float(np.sqrt(total)),
        ape_arcsec=float(np.sqrt(sum(s.ape_arcsec**2 for s in sources))),
        random_walk_arcsec_per_sqrt_s=float(np.sqrt(sum(s.random_walk_arcsec_per_sqrt_s**2
                                                        for s in sources))),
        band_hz=combined.band(), peak_hz=combined.peak_hz)


def noise_contribution(option: str, window_s: float = 10.0,
                       levels: NoiseLevels = NoiseLevels(), observation_s: float = 1800.0,
                       requirement_arcsec: float = 1.0, k_sigma: float = 3.0,
                       pade_order: int = 16) -> NoiseContribution:
    """Noise contribution of option ``iog``, ``sepb`` or ``fp`` (nominal design) to the budget.

    RPE over ``window_s`` (s), APE after ``observation_s`` (s) from rest,
    allowable levels for ``crew peak + k_sigma * sigma <= requirement_arcsec``.
    """
    with threadpool_limits(limits=1):
        return contribution_from(option, unit_channels(option, levels),
                                 crew_peak_arcsec(option), window_s, observation_s,
                                 requirement_arcsec, k_sigma, pade_order)


def _source_rows(c: NoiseContribution) -> pd.DataFrame:
    rows = [{"source": s.source, "unit": s.unit, "nominal_level": s.nominal_level,
             "rpe_x_1sigma_arcsec": s.rpe_x_arcsec, "rpe_y_1sigma_arcsec": s.rpe_y_arcsec,
             "rpe_1sigma_arcsec": s.rpe_arcsec,
             "rpe_exact_window_1sigma_arcsec": s.rpe_exact_window_arcsec,
             "rpe_handbook_pade_1sigma_arcsec": s.rpe_handbook_pade_arcsec,
             "ape_growth": s.ape_growth,
             "random_walk_arcsec_per_sqrt_s": s.random_walk_arcsec_per_sqrt_s,
             "ape_1sigma_arcsec": s.ape_arcsec, "band_lo_hz": s.band_hz[0],
             "band_hi_hz": s.band_hz[1], "peak_hz": s.peak_hz,
             "allowable_alone": s.allowable_alone, "allowable_with_crew": s.allowable_with_crew,
             "allowable_in_budget": s.allowable_in_budget, "margin_in_budget": s.margin}
            for s in c.sources]
    rows.append({"source": "all sources", "unit": "", "rpe_1sigma_arcsec": c.rpe_arcsec,
                 "random_walk_arcsec_per_sqrt_s": c.random_walk_arcsec_per_sqrt_s,
                 "ape_1sigma_arcsec": c.ape_arcsec, "band_lo_hz": c.band_hz[0],
                 "band_hi_hz": c.band_hz[1], "peak_hz": c.peak_hz})
    return pd.DataFrame(rows)


def _summary_row(c: NoiseContribution) -> dict:
    return {"option": c.option, "crew_peak_arcsec": c.crew_peak_arcsec,
            "noise_rpe_1sigma_arcsec": c.rpe_arcsec,
            "rpe_budget_arcsec": c.rpe_budget_arcsec, "meets_rpe": c.meets_rpe,
            "noise_ape_1sigma_arcsec": c.ape_arcsec, "ape_budget_arcsec": c.ape_budget_arcsec,
            "random_walk_arcsec_per_sqrt_s": c.random_walk_arcsec_per_sqrt_s,
            "band_lo_hz": c.band_hz[0], "band_hi_hz": c.band_hz[1]}


def monte_carlo_table(channels: tuple[UnitChannel, ...], config: Config) -> pd.DataFrame:
    """Lyapunov RPE (Pade) against a Monte Carlo with the exact window, per source and axis.

    Each source runs at its nominal level with its own seed (``mc_seed + i``).
    Variances in arcsec^2; ``exact_window`` is the spectrum integral with the
    exact window filter; ``z_*`` = (Monte Carlo - that value) / standard error.
    """
    rows = []
    for i, ch in enumerate(channels):
        A, B, C = ch.scaled()
        B = B * ch.nominal
        lyap = rpe_covariance(A, B, C, config.window_s, config.rpe_pade_order).stationary
        handbook = rpe_covariance(A, B, C, config.window_s, HANDBOOK_PADE_ORDER).stationary
        mc = monte_carlo_rpe(A, B, C, config.window_s, config.mc_dt_s, config.mc_record_s,
                             config.mc_records, config.mc_seed + i)
        grid = frequency_grid(A)
        for k, axis in enumerate(LOS):
            exact = variance_spectrum(A, B, C[[k]], grid, config.window_s).variance
            var, se = mc.variance[k], mc.standard_error[k]
            rows.append({"source": ch.source, "axis": axis,
                         "lyapunov_variance_arcsec2": float(lyap[k, k]),
                         "exact_window_variance_arcsec2": exact,
                         "handbook_pade_variance_arcsec2": float(handbook[k, k]),
                         "mc_variance_arcsec2": var, "mc_standard_error_arcsec2": se,
                         "lyapunov_rpe_1sigma_arcsec": float(np.sqrt(lyap[k, k])),
                         "mc_rpe_1sigma_arcsec": float(np.sqrt(var)),
                         "z_lyapunov": (var - lyap[k, k]) / se,
                         "z_exact_window": (var - exact) / se,
                         "z_handbook_pade": (var - handbook[k, k]) / se,
                         "records": mc.records, "record_s": mc.record_s, "dt_s": mc.dt_s,
                         "seed": mc.seed})
    return pd.DataFrame(rows)


def run(config: Config) -> StudyResult:
    with threadpool_limits(limits=1):  # small dense matrices: threads only contend
        return _run(config)


def _run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    levels = config.levels()
    channels = {o: unit_channels(o, levels) for o in OPTIONS}
    crew = {o: crew_peak_arcsec(o) for o in OPTIONS}

    def contribution(option: str, window_s: float) -> NoiseContribution:
        return contribution_from(option, channels[option], crew[option], window_s,
                                 config.observation_s, config.requirement_arcsec,
                                 config.k_sigma, config.rpe_pade_order)

    nominal = {o: contribution(o, config.window_s) for o in OPTIONS}
    rule = (f"crew peak + {config.k_sigma:g} sigma <= {config.requirement_arcsec:g} arcsec, "
            f"sigma = two-axis RSS of the {config.window_s:g} s RPE")
    for o in OPTIONS:
        result.add_table(
            f"{o}_allowable",
            f"{DESIGNS[o].label}: each noise source at its nominal level (unit column; "
            f"two-sided ASD): 1-sigma RPE over {config.window_s:g} s per axis and two-axis RSS "
            f"(arcsec), APE growth, random-walk rate (arcsec/sqrt(s)) and 1-sigma APE after "
            f"{config.observation_s:g} s (arcsec), dominant band (Hz, central 80 % of the RPE "
            f"variance; peak of f*S), allowable level (unit column) for {rule}: alone, with the "
            f"crew peak, with the crew peak and the other sources at nominal; margin = "
            f"allowable in budget / nominal", _source_rows(nominal[o]))
    result.add_table("summary", f"Budget per option ({rule}): crew peak, noise 1-sigma RPE and "
                     f"APE after {config.observation_s:g} s (arcsec, two-axis RSS), budgets "
                     "(arcsec), random-walk rate (arcsec/sqrt(s)), band (Hz)",
                     pd.DataFrame([_summary_row(nominal[o]) for o in OPTIONS]))

    mc = monte_carlo_table(channels[config.mc_option], config)
    result.add_table("monte_carlo", f"{DESIGNS[config.mc_option].label}: 1-sigma RPE over "
                     f"{config.window_s:g} s (arcsec) from the Lyapunov equation (Pade order "
                     f"{config.rpe_pade_order}), the exact-window spectrum integral, the "
                     f"handbook's order-{HANDBOOK_PADE_ORDER} filter and a Monte Carlo with the "
                     "exact sliding window; variances (arcsec^2) with the MC standard error; "
                     "z = (MC - value) / standard error", mc)

    sweep = {o: [rpe_sigma_arcsec(channels[o], w, config.rpe_pade_order)
                 for w in config.windows_s] for o in OPTIONS}
    result.add_table("window", "Noise 1-sigma RPE (arcsec, two-axis RSS, all sources at "
                     "nominal) against window length (s)",
                     pd.DataFrame({"window_s": config.windows_s, **sweep}))
    n_arcsec = config.gyro_arw_deg_per_sqrt_h * RAD_PER_DEG_PER_SQRT_H * ARCSEC_PER_RAD
    curves = {DESIGNS[o].label: sweep[o] for o in OPTIONS}
    curves["gyro ARW as a pure random walk, N sqrt(2T/3)"] = [
        n_arcsec * np.sqrt(2 * w / 3) for w in config.windows_s]
    fig = sweep_figure(config.windows_s, curves,
                       "RPE window (s)", "noise 1-sigma RPE (arcsec, 2-axis)",
                       "Noise RPE vs window, nominal levels", requirement=None)
    fig.axes[0].set_xscale("log")
    result.figures["window"] = fig
    result.notes.extend(_notes(config, nominal, mc))
    return result


def _notes(config: Config, nominal: dict[str, NoiseContribution], mc: pd.DataFrame) -> list[str]:
    arw = {o: nominal[o].sources[0] for o in OPTIONS}
    n_arcsec = config.gyro_arw_deg_per_sqrt_h * RAD_PER_DEG_PER_SQRT_H * ARCSEC_PER_RAD
    notes = [
        "Nominal noise levels are assumptions, not seed values (the seed gives none): gyro "
        f"angle random walk {config.gyro_arw_deg_per_sqrt_h:g} deg/sqrt(h) "
        f"({n_arcsec:.3g} arcsec/sqrt(s)), the order of DRIRU-II-class rate-integrating gyros "
        "of the period (about 3e-7 rad/sqrt(s) is the value commonly used for them in attitude-"
        "estimation studies); gyro angle noise "
        f"{config.gyro_angle_noise_arcsec_per_sqrt_hz:g} arcsec/sqrt(Hz), a 0.05 arcsec "
        "readout quantum Q as white noise Q/sqrt(12 fs) at fs = 100 Hz; gimbal torquer noise "
        f"{config.torquer_noise_nm_per_sqrt_hz:g} N*m/sqrt(Hz), a 12-bit torque command over "
        "+-20 N*m quantised at 100 Hz; CMG torque noise "
        f"{config.cmg_noise_nm_per_sqrt_hz:g} N*m/sqrt(Hz), a 1e-5 rad/s/sqrt(Hz) gimbal-rate "
        "noise on a 1000 N*m*s rotor. All ASDs are two-sided (one-sided = sqrt(2) x). The "
        "allowable levels are the result; the margins scale with whatever level is assumed.",
        "Gyro angle random walk dominates the RPE of every option. The loops follow the "
        "integrated gyro noise: the LOS random walk is exactly the gyro's (rate "
        f"{arw['iog'].random_walk_arcsec_per_sqrt_s / np.sqrt(2):.4g} arcsec/sqrt(s) per axis "
        f"= N), and its RPE per axis is close to the pure random walk's N sqrt(T/3) = "
        f"{n_arcsec * np.sqrt(config.window_s / 3):.4g} arcsec (IOG "
        f"{arw['iog'].rpe_x_arcsec:.4g}, SEPB {arw['sepb'].rpe_x_arcsec:.4g}, FP "
        f"{arw['fp'].rpe_x_arcsec:.4g}). The allowable ARW is therefore nearly the same for "
        "the three options and set by the window: N <= (1 arcsec - crew) / (3 sqrt(2T/3)).",
        f"The APE is not bounded: with rate gyros only, the pointing error random-walks and "
        f"its 1-sigma after {config.observation_s:g} s from an initialised attitude is "
        f"{nominal['iog'].ape_arcsec:.3g} arcsec (two-axis), so meeting an absolute +-1 "
        "arcsec over a long observation needs an absolute attitude sensor (star or fine "
        "sun sensor) that this model does not contain. The budget here is on the RPE "
        "(stability), as the seed's requirement is.",
    ]
    for o in ("iog", "sepb"):
        c = nominal[o]
        room = config.requirement_arcsec - c.crew_peak_arcsec
        notes.append(
            f"{o.upper()}: the crew-motion peak alone is {c.crew_peak_arcsec:.4g} arcsec, "
            f"leaving {room:.3g} arcsec for noise, so no noise level is allowable together "
            "with crew motion at this design (" + (
                "the 2 Hz IOG loop is calibrated to exactly 1 arcsec, H1" if o == "iog" else
                "the project's SEPB is more sensitive to CM offset than the seed's, H9")
            + "). The 'alone' column gives the noise-only allowable levels; a combined budget "
            "needs a design with crew margin (higher bandwidth, smaller offset).")
    fp = nominal["fp"]
    notes.append(f"FP: crew peak {fp.crew_peak_arcsec:.3g} arcsec, noise 3-sigma RPE "
                 f"{config.k_sigma * fp.rpe_arcsec:.3g} arcsec: budget "
                 f"{fp.rpe_budget_arcsec:.3g} arcsec, {'meets' if fp.meets_rpe else 'fails'} "
                 "the requirement.")
    srcs = [x for c in nominal.values() for x in c.sources]
    pade = max(abs(x.rpe_arcsec / x.rpe_exact_window_arcsec - 1) for x in srcs)
    handbook = max(abs(x.rpe_handbook_pade_arcsec / x.rpe_exact_window_arcsec - 1) for x in srcs)
    notes.append(
        f"Metric filter: the order-{config.rpe_pade_order} Pade RPE is within "
        f"{100 * pade:.2g} % (1-sigma) of the exact-window value (spectrum integral) for every "
        f"source and option; the handbook's order-{HANDBOOK_PADE_ORDER} filter within "
        f"{100 * handbook:.2g} % (it overestimates torque-noise RPE, whose variance sits at "
        "f T = 1..7 where the order-2 filter is poorest).")
    notes.append(
        f"Monte Carlo check ({config.mc_option}): {config.mc_records} records of "
        f"{config.mc_record_s:g} s per source; the white noise is discretised exactly (Van "
        f"Loan), so the {config.mc_dt_s:g} s step only sets the sampling and biases nothing; "
        "the window mean is exact (the LOS integral is a state), i.e. the exact sliding window, "
        "not the filter; standard errors from the scatter of the per-record mean-square RPE. "
        f"Largest |z|: {np.max(np.abs(mc.z_lyapunov)):.2f} against the Lyapunov RPE, "
        f"{np.max(np.abs(mc.z_exact_window)):.2f} against the exact-window integral, "
        f"{np.max(np.abs(mc.z_handbook_pade)):.2f} against the handbook filter. RPE here is "
        "the error minus its mean over the trailing window; averaged over the position in "
        "the window a random walk's RPE variance is half as large (q T/6 vs q T/3).")
    return notes
