"""Study: the combined pointing budget of each IPS option (seed 000 Section 7, beyond the seed).

Seed Section 7 lists what the study left out: sensor and actuator noise,
sampling and quantisation, gimbal friction and wire torques. The studies
``sensor-noise``, ``sampling-quantisation`` and ``friction-wire`` give each
effect alone; this study adds them to the crew-motion error of the same
nominal designs (``ips_loops.DESIGNS``) at their nominal levels (each study's
Config defaults, stated there with their basis; all are assumptions).

Indices (ECSS-E-ST-60-10C style, two-axis line of sight, arcsec): the APE (the
instantaneous error) and the RPE over a window of ``window_s`` (the error less
its mean over the window; the "+-1 arcsec pointing stability" of the seed).

Combination rule, stated once here: deterministic contributions (crew motion,
the extra crew-motion error of the sampled loop, the friction and harness
increment) add linearly, each at its worst case; random contributions (gyro
and actuator noise, quantisation noise) add in root-sum-square and enter at
``k_sigma`` (3, i.e. 99.7 % for Gaussian errors). The requirement applies to
the RPE: with rate gyros only, the noise makes the absolute error a random
walk (the APE grows without bound; the table gives it after the noise study's
observation time), so absolute pointing needs an attitude reference the
seed's model does not have.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.design.metrics import line_of_sight_metrics
from arcsec.design.timeresponse import simulate_profile
from arcsec.plants.ips.loops import CREW_INPUTS, DESIGNS, calibrated, closed_ips, crew_direction
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.ips import friction_model, noise_model, sampling_model

NAME = "pointing-budget"
TITLE = "Combined pointing budget: crew motion, noise, sampling, quantisation, friction"
REPRODUCES = ("seed000:Section 7",)

OPTIONS = ("iog", "sepb", "fp")
DETERMINISTIC = "deterministic (worst case)"
RANDOM = "random (1 sigma)"


@dataclass(frozen=True)
class Config:
    """RPE window (s), the crew-motion record (s, s), the sigma level and the requirement."""

    window_s: float = 10.0
    crew_t_end_s: float = 30.0
    crew_dt_s: float = 0.005
    k_sigma: float = 3.0
    requirement_arcsec: float = 1.0


@dataclass(frozen=True)
class Contribution:
    """One budget line: APE and RPE (arcsec, 1 sigma for a random one) and its source."""

    name: str
    kind: str
    ape_arcsec: float
    rpe_arcsec: float
    level: str
    study: str


def crew_contribution(option: str, config: Config) -> Contribution:
    """Peak (APE) and windowed RPE of the crew-motion error of the nominal design."""
    d, sa = DESIGNS[option], calibrated()
    closed = closed_ips(option, dict(d.overrides), d.bandwidth_hz, sa, **dict(d.placement))
    r = simulate_profile(closed, sa.profile(crew_direction(0.0)), config.crew_t_end_s,
                         config.crew_dt_s, CREW_INPUTS, outputs=("los_theta_x", "los_theta_y"))
    m = line_of_sight_metrics(r.t, r.y, config.window_s).los
    return Contribution("crew motion", DETERMINISTIC, m.ape_arcsec, m.rpe_arcsec,
                        f"B = {sa.crew_amplitude_n:.4g} N, profile {sa.crew_shape}", "calibration")


def effect_contributions(option: str, config: Config) -> list[Contribution]:
    """Noise, sampling, quantisation and friction lines at the nominal levels of each study."""
    w = config.window_s
    noise = noise_model.noise_contribution(option, window_s=w)
    sq_cfg = sampling_model.Config(window_s=w)
    gyro_step = sq_cfg.gyro_step_arcsec * RAD_PER_ARCSEC
    torque_step = sampling_model.torque_step_nm(option, sq_cfg)
    fs_hz, _ = sampling_model.design_rates(sampling_model.nominal_design(option),
                                                  sq_cfg)
    sampled = sampling_model.sampling_contribution(
        option, fs_hz, gyro_step, torque_step, window_s=w, config=sq_cfg)
    fr_cfg = friction_model.Config(window_s=w)
    friction = friction_model.friction_contribution(
        option, fr_cfg.coulomb_nominal_nm, fr_cfg.viscous_nominal_nms,
        fr_cfg.harness_nominal_nm_per_rad, window_s=w, config=fr_cfg)
    friction_level = (f"k_w {fr_cfg.harness_nominal_nm_per_rad:g} N*m/rad" if option == "fp"
                      else f"Fc {fr_cfg.coulomb_nominal_nm:g} N*m, c "
                      f"{fr_cfg.viscous_nominal_nms:g} N*m*s/rad, k_w "
                      f"{fr_cfg.harness_nominal_nm_per_rad:g} N*m/rad")
    return [
        Contribution("gyro and actuator noise", RANDOM, noise.ape_arcsec, noise.rpe_arcsec,
                     f"APE after {noise.observation_s:g} s (random walk "
                     f"{noise.random_walk_arcsec_per_sqrt_s:.3g} arcsec/sqrt(s))",
                     "sensor-noise"),
        Contribution("quantisation noise", RANDOM, sampled.noise_ape_arcsec,
                     sampled.noise_rpe_arcsec,
                     f"gyro {sq_cfg.gyro_step_arcsec:g} arcsec, torque {torque_step:.3g} N*m",
                     "sampling-quantisation"),
        Contribution("sampling (extra crew-motion error)", DETERMINISTIC,
                     sampled.crew_extra_ape_arcsec, sampled.crew_extra_rpe_arcsec,
                     f"{fs_hz:g} Hz (the option's design rate), delay "
                     f"{sampled.delay_s * 1e3:.3g} ms",
                     "sampling-quantisation"),
        Contribution("friction and harness", DETERMINISTIC, friction.ape_arcsec,
                     friction.rpe_arcsec, friction_level, "friction-wire"),
    ]


def combine(lines: list[Contribution], k_sigma: float) -> dict[str, float]:
    """Totals by the rule of the module docstring: linear deterministic + k * RSS random."""
    out = {}
    for index in ("ape", "rpe"):
        det = sum(getattr(c, f"{index}_arcsec") for c in lines if c.kind == DETERMINISTIC)
        rss = math.sqrt(sum(getattr(c, f"{index}_arcsec") ** 2 for c in lines
                            if c.kind == RANDOM))
        out |= {f"{index}_deterministic_arcsec": det, f"{index}_random_1sigma_arcsec": rss,
                f"{index}_total_arcsec": det + k_sigma * rss}
    return out


def _budget_figure(budget: pd.DataFrame, config: Config):
    """RPE budget per option: stacked deterministic lines and k-sigma random RSS (arcsec)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    options = list(dict.fromkeys(budget.option))
    bottom = np.zeros(len(options))
    det = budget[budget.kind == DETERMINISTIC]
    for i, name in enumerate(dict.fromkeys(det.contribution)):
        values = np.array([det[(det.option == o) & (det.contribution == name)].rpe_arcsec.sum()
                           for o in options])
        ax.bar(options, values, bottom=bottom, label=name, color=f"C{i}")
        bottom += values
    rand = budget[budget.kind == RANDOM]
    rss = np.array([math.sqrt((rand[rand.option == o].rpe_arcsec ** 2).sum()) for o in options])
    ax.bar(options, config.k_sigma * rss, bottom=bottom, label=f"{config.k_sigma:g} sigma RSS "
           "of noise and quantisation", color="0.6", hatch="//")
    ax.axhline(config.requirement_arcsec, color="k", ls="--", lw=1,
               label=f"requirement {config.requirement_arcsec:g}")
    ax.set_ylabel(f"RPE over {config.window_s:g} s (arcsec)")
    ax.set_title("Pointing-stability budget per option", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    lines, totals = [], []
    for option in OPTIONS:
        contributions = [crew_contribution(option, config), *effect_contributions(option,
                                                                                  config)]
        lines += [{"option": option.upper(), "contribution": c.name, "kind": c.kind,
                   "ape_arcsec": c.ape_arcsec, "rpe_arcsec": c.rpe_arcsec,
                   "nominal_level": c.level, "from_study": c.study} for c in contributions]
        t = combine(contributions, config.k_sigma)
        margin = config.requirement_arcsec - t["rpe_total_arcsec"]
        totals.append({"option": option.upper(), "design": DESIGNS[option].label, **t,
                       "requirement_rpe_arcsec": config.requirement_arcsec,
                       "margin_arcsec": margin, "meets_requirement": "pass" if margin >= 0
                       else "fail"})
    budget = pd.DataFrame(lines)
    result.add_table("lines", f"Budget lines per option: APE and RPE over {config.window_s:g} s "
                     "(arcsec; random lines 1 sigma) at the nominal levels", budget)
    summary = pd.DataFrame(totals)
    result.add_table("summary", f"Combined budget (arcsec): deterministic sum + "
                     f"{config.k_sigma:g} sigma RSS of the random lines, against the "
                     f"{config.requirement_arcsec:g} arcsec RPE requirement", summary)
    result.figures["rpe_budget"] = _budget_figure(budget, config)
    result.notes.append(__doc__.split("Combination rule, stated once here: ")[1].split(
        "\n\n")[0].replace("\n", " "))
    for row in totals:
        top = budget[budget.option == row["option"]].sort_values("rpe_arcsec").iloc[-1]
        result.notes.append(
            f"{row['option']}: RPE total {row['rpe_total_arcsec']:.3g} arcsec "
            f"({row['meets_requirement']}); largest line {top.contribution} "
            f"({top.rpe_arcsec:.3g} arcsec).")
    return result
