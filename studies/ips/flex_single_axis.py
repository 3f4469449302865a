"""Study: single-axis flexible interface, seed 000 section 4.1 (Figs 4-1, 4-2, eqs 1-10).

Two inertias joined by an interface spring, torque on body 1 (``plants.two_inertia``),
the rate + position + integral law of Table 2-4 designed for ``J1 + J2`` with
the calibrated gyro and gimbal torquer in the loop. Defaults: ``J1`` = IOG
inner gimbal about y (100.4 kg*m^2), ``J2`` = the telescope about the
interface point (the seed's J_eff, 5151 kg*m^2), 2 Hz loop, interface damping
ratio 0.01. The interface frequency is the cantilever frequency
``(K/J2)^(1/2) / 2 pi`` (seed eq 11).

It shows the two mechanisms of L3208-3325 and finds the neutral stiffness
three ways:

* co-located gyro (on body 1): the inertia the actuator sees drops from
  ``J1 + J2`` to ``J1`` above the interface frequency, a loop-gain rise of
  ``(J1 + J2)/J1``;
* gyro on body 2: a second-order lag with break ``w_B = [K (J1 + J2)/(J1 J2)]^(1/2)``;
* neutral stiffness from the parameter locus (eigenvalue crossings), from the
  Routh-Hurwitz conditions of the exact characteristic polynomial, and, for
  the ideal PD law with the gyro on body 2, in closed form
  (:func:`design.stiffness.pd_noncolocated_neutral_stiffness`);
* the trend with the inertia ratio ``J2/J1`` that the seed uses to explain the
  opposite IOG and SEPB placements (L3403-3416).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.design.locus import parameter_locus
from arcsec.design.stiffness import neutral_stiffness
from arcsec.plants.ips.two_inertia import break_frequency, inertia_ratio, rate_transfer
from arcsec.plants.ips.two_inertia_loop import (
    SingleAxisCase,
    TwoInertiaLoop,
    cantilever_hz,
    make_loop,
    pd_noncolocated_neutral_stiffness,
    routh_neutral_factor,
)
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.figures import plt, sweep_figure

NAME = "flex-single-axis"
TITLE = "Single-axis flexible interface: inertia drop, second-order lag, neutral stiffness"
REPRODUCES = ("seed000:Fig 4-1", "seed000:Fig 4-2", "seed000:section 4.1")
TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class Config(SingleAxisCase):
    inertia_ratios: tuple[float, ...] = (1.6, 5.0, 34.0, 70.0)


def _inertia_drop(config: Config, loop: TwoInertiaLoop) -> pd.DataFrame:
    """Apparent inertia |T / (jw w1)| (kg*m^2) seen by the actuator, against frequency (Hz)."""
    num, den = rate_transfer(loop.J1, loop.J2, loop.K_ref, loop.D_ref, body=1)
    f = np.geomspace(config.reference_hz / 100, config.reference_hz * 1e4, 151)
    s = 1j * TWO_PI * f
    apparent = np.abs(np.polyval(den, s) / (s * np.polyval(num, s)))
    return pd.DataFrame({"freq_hz": f, "apparent_inertia_kgm2": apparent,
                         "ratio_to_total": apparent / (loop.J1 + loop.J2)})


def _second_order_lag(loop: TwoInertiaLoop) -> tuple[pd.DataFrame, float]:
    """``(J1 + J2) s w2/T``, the far body's lag behind the rigid body, and its pole modulus (rad/s).

    The lag is ``(D s + K)(J1 + J2) / (J1 J2 s^2 + (J1 + J2)(D s + K))``: a
    second-order lag whose natural frequency (pole modulus) is ``w_B`` at any damping.
    """
    num, den = rate_transfer(loop.J1, loop.J2, loop.K_ref, loop.D_ref, body=2)
    wb = break_frequency(loop.J1, loop.J2, loop.K_ref)
    w = wb * np.geomspace(0.05, 20, 121)
    s = 1j * w
    g = (loop.J1 + loop.J2) * s * np.polyval(num, s) / np.polyval(den, s)
    poles = np.roots(den)
    table = pd.DataFrame({"freq_hz": w / TWO_PI, "magnitude": np.abs(g),
                          "phase_deg": np.degrees(np.angle(g))})
    return table, float(np.abs(poles[poles.imag > 0][0]))


def _neutral_methods(config: Config) -> pd.DataFrame:
    lo = (config.f_lo_hz / config.reference_hz) ** 2
    hi = (config.f_hi_hz / config.reference_hz) ** 2
    rows = []
    for label, loop in (("gyro on body 1, PID + gyro + torquer", make_loop(config, 1)),
                        ("gyro on body 2, PID + gyro + torquer", make_loop(config, 2)),
                        ("gyro on body 2, ideal PD", make_loop(config, 2, ideal_pd=True))):
        locus = neutral_stiffness(loop.family(), lo, hi, n_grid=100)
        routh = routh_neutral_factor(loop, lo, hi)
        closed = (pd_noncolocated_neutral_stiffness(loop.J1, loop.J2, loop.gains.K_R,
                                                    loop.gains.K_P, config.damping_ratio)
                  if label.endswith("ideal PD") else math.nan)
        k = locus.factor * loop.K_ref
        rows.append({"case": label, "locus_K_Nm_per_rad": k,
                     "routh_K_Nm_per_rad": routh.factor * loop.K_ref,
                     "closed_form_K_Nm_per_rad": closed,
                     "routh_rel_diff": routh.factor / locus.factor - 1,
                     "closed_form_rel_diff": closed / k - 1,
                     "cantilever_hz": cantilever_hz(loop, locus.factor),
                     "break_hz": break_frequency(loop.J1, loop.J2, k) / TWO_PI,
                     "crossing_hz": locus.crossing_hz})
    return pd.DataFrame(rows)


def _inertia_trend(config: Config) -> pd.DataFrame:
    total = config.inertia_1_kgm2 + config.inertia_2_kgm2
    lo = (config.f_lo_hz / config.reference_hz) ** 2
    hi = (config.f_hi_hz / config.reference_hz) ** 2
    rows = []
    for ratio in config.inertia_ratios:
        J1 = total / (1 + ratio)
        out = {"J2_over_J1": ratio, "J1_kgm2": J1, "J2_kgm2": total - J1}
        for body in (1, 2):
            loop = make_loop(config, body, J1, total - J1)
            p = neutral_stiffness(loop.family(), lo, hi, n_grid=80).factor
            out[f"neutral_cantilever_hz_gyro_{body}"] = cantilever_hz(loop, p)
        rows.append(out)
    return pd.DataFrame(rows)


def _locus_figure(config: Config, loop: TwoInertiaLoop, p_neutral: float):
    """Closed-loop poles (Hz) over the interface frequency, the neutral crossing marked."""
    freqs = np.geomspace(max(config.f_lo_hz, cantilever_hz(loop, p_neutral) / 10),
                         cantilever_hz(loop, p_neutral) * 10, 60)
    locus = parameter_locus(loop.family().matrix, (freqs / config.reference_hz) ** 2,
                            n_rigid=loop.n_free, max_step_deg=3.0, max_points=600)
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    poles = locus.poles / TWO_PI
    for j in range(poles.shape[1]):
        ax.plot(poles[:, j].real, poles[:, j].imag, lw=1)
    at = locus.at(p_neutral) / TWO_PI
    ax.plot(at.real, at.imag, "k.", ms=4, label="poles at the neutral stiffness")
    ax.axvline(0.0, color="k", lw=0.8)
    left = max(poles.real.min(), -4 * abs(poles.imag).max())
    ax.set_xlim(left, -0.1 * left)
    ax.set_ylim(0, 1.1 * abs(poles.imag).max())
    ax.set_xlabel("real part (1/s / 2 pi)")
    ax.set_ylabel("imaginary part (Hz)")
    ax.set_title("Parameter locus over the interface stiffness, gyro on body 2", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    colocated, far = make_loop(config, 1), make_loop(config, 2)
    drop = _inertia_drop(config, colocated)
    result.add_table("inertia_drop", "Apparent inertia (kg*m^2) the torque on body 1 sees, "
                     "against frequency (Hz), at the reference interface", drop)
    result.figures["inertia_drop"] = sweep_figure(
        drop.freq_hz, {"apparent inertia / (J1 + J2)": list(drop.ratio_to_total),
                       "J1 / (J1 + J2)": [colocated.J1 / (colocated.J1 + colocated.J2)]
                       * len(drop)}, "frequency (Hz)", "apparent inertia / (J1 + J2)",
        "Inertia drop above the interface frequency (Fig 4-1, eq 9)", requirement=None)
    rise = float(drop.ratio_to_total.iloc[0] / drop.ratio_to_total.iloc[-1])
    result.comparisons.append(SeedComparison(
        "Loop-gain rise above the interface frequency, co-located", inertia_ratio(
            colocated.J1, colocated.J2), rise, "-", 1e-3, "L3261-3271 ((J1+J2)/J1)"))
    lag, w_pole = _second_order_lag(far)
    result.add_table("second_order_lag", "Gyro on body 2: (J1 + J2) s w2/T, magnitude and phase "
                     "(deg) against frequency (Hz)", lag)
    result.figures["second_order_lag"] = sweep_figure(
        lag.freq_hz, {"|(J1+J2) s w2/T|": list(lag.magnitude)}, "frequency (Hz)", "magnitude",
        "Second-order lag of the far body (Fig 4-2, eq 10)", requirement=None)
    result.comparisons.append(SeedComparison(
        "Second-order lag: natural frequency of eq 8 vs w_B", break_frequency(
            far.J1, far.J2, far.K_ref), w_pole, "rad/s", 1e-9,
        "L3303-3325 (w_B = [K(J1+J2)/(J1 J2)]^1/2)"))
    methods = _neutral_methods(config)
    result.add_table("neutral_methods", "Neutral-stability stiffness (N*m/rad) by parameter locus, "
                     "Routh-Hurwitz and closed form, with the cantilever, break and crossing "
                     "frequencies (Hz) and solve times (s)", methods)
    trend = _inertia_trend(config)
    result.add_table("inertia_ratio", "Neutral cantilever frequency (Hz) against J2/J1 (J1 + J2 "
                     "fixed), gyro on body 1 or 2", trend)
    co, fb = trend.neutral_cantilever_hz_gyro_1, trend.neutral_cantilever_hz_gyro_2
    flips = bool(co.iloc[0] < fb.iloc[0] and co.iloc[-1] > fb.iloc[-1])
    falls = bool(np.all(np.diff(fb) < 0))
    grows = bool(np.all(np.diff(co) > 0))
    trend_text = ", ".join(f"{h:.3g} Hz at {r:g}" for r, h in zip(trend.J2_over_J1, co,
                                                                   strict=True))
    for item, ok, why in (
            ("placement preference flips: co-located needs less at the lowest J2/J1 and more "
             "at the highest (1 = yes)", flips, "the single-axis loops do not flip"),
            ("far-body requirement falls as J1/J2 decreases (1 = yes)", falls,
             "the single-axis far-body requirement is not monotone"),
            ("co-located requirement grows with J2/J1 (1 = yes)", grows,
             f"it rises steeply and then eases ({trend_text}); the seed's statement is "
             "qualitative and made for J2 >> J1, where the requirement is still high")):
        result.comparisons.append(SeedComparison(
            item, 1.0, float(ok), "-", 0.0, "L3261-3325, L3403-3416",
            "" if ok else why, status=REPRODUCED if ok else DEVIATES))
    ratio_seed = 7.967 / 2.846
    ratio = float(methods.cantilever_hz[0] / methods.cantilever_hz[1])
    result.comparisons.append(SeedComparison(
        "IOG ratio of neutral frequencies, gyro on gimbal / on telescope", ratio_seed, ratio,
        "-", 0.15, "L3386 (factor 2.8)",
        "the single-axis reduction leaves out the pedestal and hinge translation; its "
        "far-body requirement is much lower than the six-body model's (flex-table-4-1)",
        status=REPRODUCED if abs(ratio / ratio_seed - 1) <= 0.15 else DEVIATES))
    p_far = methods.locus_K_Nm_per_rad[1] / far.K_ref
    result.figures["locus"] = _locus_figure(config, far, p_far)
    result.notes.append(
        f"Neutral stiffness, gyro on body 1: {methods.locus_K_Nm_per_rad[0]:.4g} N*m/rad "
        f"({methods.cantilever_hz[0]:.3g} Hz); on body 2: {methods.locus_K_Nm_per_rad[1]:.4g} "
        f"N*m/rad ({methods.cantilever_hz[1]:.3g} Hz); locus and Routh agree to "
        f"{methods.routh_rel_diff.abs().max():.1e} relative.")
    return result
