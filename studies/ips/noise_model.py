"""The noise model of the IPS loops: unit noise channels, covariance and the budget line.

Shared by the ``sensor-noise`` study (which sweeps the levels and tabulates the
sources) and the ``pointing-budget`` study (which takes the nominal contribution).
Noise levels are two-sided spectral densities; see :class:`NoiseLevels` for units.
"""


from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD, RAD_PER_ARCSEC
from arcsec.design.noise import (
    STATIONARY,
    VarianceSpectrum,
    allowable_level,
    covariance_after,
    differentiated_input,
    frequency_grid,
    loop_noise_inputs,
    output_covariance,
    rpe_covariance,
    variance_spectrum,
)
from arcsec.plants.ips.loops import (
    DESIGNS,
    calibrated,
    closed_ips,
    crew_direction,
    gimbal_loop,
    pallet_loop,
    peak_los_arcsec,
)
from arcsec.plants.registry import build_plant, plant_params

OPTIONS = ("iog", "sepb", "fp")
LOS = ("los_theta_x", "los_theta_y")
RAD_PER_DEG_PER_SQRT_H = np.pi / 180 / 60.0       # 1 deg/sqrt(h) in rad/sqrt(s)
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
