"""Study: sampling rate, computation delay and quantisation of the three IPS pointing loops.

Seed 000 Section 7 (item f) asks for the effects of sampling and quantisation:
the required sampling rate and quantisation levels. The seed gives no numbers,
so the tables carry the answers. Each option's nominal continuous design
(IOG 2 Hz, gyros on the telescope; SEPB 1 Hz with a 3.2 cm telescope CM offset;
FP 1 Hz, gyros on pallet body 2 and CMGs on body 2) becomes a sampled loop by
:mod:`design.sampled`: rate-integrating gyros read as angle increments, the law
discretised by Tustin, the command applied after a computation delay and held,
gyro angles and torque commands quantised (mid-tread).

Criteria, against the +-1 arcsec peak requirement under crew motion (0 deg look
angle, force along orbiter y):

* **Sampling** adds a deterministic error: the peak over time of the 2-axis
  norm of (sampled minus continuous) line of sight. The continuous SEPB design
  already exceeds 1 arcsec and the IOG sits exactly at it (H1 calibration),
  so the total error cannot be the criterion. The allowable rate is where the
  extra error alone reaches 1 arcsec, the share rate where it reaches
  ``budget_share`` of it. The sampled loop behaves to first order as the
  continuous loop with an extra delay ``T + tau``, so each gain crossover at
  ``w_c`` loses about ``w_c (T + tau)`` of phase; the phase rate keeps that
  loss below ``max_phase_loss_deg`` at every crossover of every axis. The
  design rate is the largest of the nominal rate, the share rate, the phase
  rate and the stability limit, rounded up to 10 Hz.
* **Quantisation**: the allowable steps come from the nonlinear quantised
  crew-motion simulation (the largest step whose quantisation-induced error,
  quantised minus unquantised sampled loop, stays within 1 arcsec, with every
  smaller step on the search grid also passing). The additive white-noise
  model (variance q^2/12 per sample) gives the 1-sigma contribution for the
  budget and a second allowable step (3-sigma = 1 arcsec) as a check. The
  white model holds only while the quantised signals span many steps between
  samples; under crew motion the gyro angle and the commands are often
  smaller than a step, the quantiser then acts as a dead zone and the loop is
  blind, which the model does not describe (see the quantisation_check table).

Assumed hardware constants (Config fields, none from the seed): a 100 Hz
controller; a computation delay of one full sample (compute during one period,
output at the next tick, the conservative usual choice); a gyro pulse weight of
0.05 arcsec (the order of precision rate-integrating gyros with pulse
rebalance electronics); 16-bit torque DACs over +-10 N*m for the gimbal
torquers (about 6 times the seed's 1.69 N*m slewing peak, L3638-3640) and over
+-200 N*m for the FP CMGs (about 10 times our crew-motion peak command). DAC and
actuator saturation are not modelled; the notes give the peak commands.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.margins import LoopMargins
from arcsec.design.sampled import (
    quantisation_noise,
    simulate_sampled,
)
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress
from arcsec.studies.ips.sampling_model import (
    MARGIN_GRID,
    RAD_PER_ARCSEC,
    Config,
    OptionDesign,
    SamplingContribution,
    crew_comparison,
    design_contribution,
    design_rates,
    nominal_design,
    torque_step_nm,
)

NAME = "sampling-quantisation"
TITLE = "Sampling and quantisation: sample rate, computation delay, gyro and torque steps " \
        "(Section 7 f)"
REPRODUCES = ("seed000:Section 7",)
def _margin_row(m: LoopMargins, **labels) -> dict:
    return {**labels, "stable": m.stable, "phase_margin_deg": m.phase_margin_deg,
            "gain_margin_db": m.gain_margin_db, "delay_margin_s": m.delay_margin_s,
            "disk_alpha": m.disk.alpha, "disk_phase_margin_deg": m.disk.phase_margin_deg,
            "fastest_crossover_hz": max((c.freq_hz for c in m.gain_crossings),
                                        default=math.nan)}


def _check_row(design: OptionDesign, rate_hz: float, gyro_step: float, torque_step: float,
               config: Config, case: str) -> dict:
    """Nonlinear quantised crew-motion run against the white-noise model (arcsec)."""
    run = design.run_at(rate_hz, config)
    q = simulate_sampled(run.loop, run.disturbance, gyro_step, torque_step)
    diff = np.linalg.norm(q.y - run.linear.y, axis=1) * ARCSEC_PER_RAD
    sigma = quantisation_noise(run.loop, gyro_step, torque_step,
                               config.window_s).norm_rms_rad * ARCSEC_PER_RAD
    return {"option": design.option, "case": case,
            "gyro_step_arcsec": gyro_step * ARCSEC_PER_RAD, "torque_step_nm": torque_step,
            "model_1sigma_arcsec": sigma, "model_3sigma_arcsec": config.sigma_level * sigma,
            "sim_rms_arcsec": float(np.sqrt(np.mean(diff**2))),
            "sim_peak_arcsec": float(np.max(diff)),
            "sim_rms_over_model": float(np.sqrt(np.mean(diff**2))) / sigma}


def _summary(c: SamplingContribution, rates: dict[str, float], config: Config,
             gyro_alone_arcsec: float, torque_alone_arcsec: float) -> pd.DataFrame:
    """The option's table at the design rate ``c.fs_hz``."""
    fs, nominal_torque = c.fs_hz, c.torque_step_nm
    g_allow = c.gyro_step_for_requirement_rad * ARCSEC_PER_RAD
    g_model = c.gyro_step_for_requirement_model_rad * ARCSEC_PER_RAD
    no_band = (math.nan, math.nan)
    rows = [
        ("sample rate: stability limit", "Hz", rates["limit"], fs, math.nan, no_band),
        ("sample rate: extra crew error = requirement", "Hz", c.rate_for_requirement_hz, fs,
         c.crew_extra_ape_arcsec, c.crew_extra_band_hz),
        (f"sample rate: extra crew error = {config.budget_share:g} x requirement", "Hz",
         rates["share"], fs, c.crew_extra_ape_arcsec, c.crew_extra_band_hz),
        (f"sample rate: phase loss {config.max_phase_loss_deg:g} deg at the fastest "
         "crossover", "Hz", rates["phase"], fs, math.nan, no_band),
        ("gyro pulse weight (nonlinear crew run)", "arcsec", g_allow, config.gyro_step_arcsec,
         gyro_alone_arcsec, c.gyro_noise_band_hz),
        ("gyro pulse weight (white model, 3-sigma)", "arcsec", g_model,
         config.gyro_step_arcsec, gyro_alone_arcsec, c.gyro_noise_band_hz),
        ("torque step (nonlinear crew run)", "N*m", c.torque_step_for_requirement_nm,
         nominal_torque, torque_alone_arcsec, c.torque_noise_band_hz),
        ("torque step (white model, 3-sigma)", "N*m", c.torque_step_for_requirement_model_nm,
         nominal_torque, torque_alone_arcsec, c.torque_noise_band_hz),
    ]
    frame = pd.DataFrame([{"quantity": q, "unit": u, "allowable": a, "nominal": n,
                           "contribution_at_nominal_arcsec": v, "band_lo_hz": b[0],
                           "band_hi_hz": b[1]} for q, u, a, n, v, b in rows])
    is_rate = frame.unit == "Hz"
    frame.insert(4, "margin_factor", np.where(is_rate, frame.nominal / frame.allowable,
                                              frame.allowable / frame.nominal))
    return frame


def _sweep(design: OptionDesign, config: Config) -> list[dict]:
    """One row per grid rate: crew-motion errors and the critical axis's margins."""
    channel = design.critical_channel
    rows = []
    for r in sorted(config.rates_hz):
        s = design.run_at(r, config).loop
        crew = crew_comparison(design, r, config)
        m = s.margins(channel, n_grid=MARGIN_GRID)
        rows.append({"option": design.option, "rate_hz": r, "delay_s": s.delay_s,
                     "stable": crew.stable, "spectral_radius": s.stability().spectral_radius,
                     "peak_arcsec": crew.sampled_peak_arcsec,
                     "continuous_peak_arcsec": crew.continuous_peak_arcsec,
                     "extra_peak_arcsec": crew.extra_ape_arcsec,
                     "axis": design.sampler.loop.actuator_inputs[channel],
                     "phase_margin_deg": m.phase_margin_deg if m.stable else math.nan,
                     "gain_margin_db": m.gain_margin_db if m.stable else math.nan,
                     "disk_alpha": m.disk.alpha})
    return rows


def _option(design: OptionDesign, config: Config,
            result: StudyResult) -> tuple[list, list, float]:
    """Tables and notes of one option.

    Returns its margin rows, quantisation-check rows and the allowable gyro pulse
    weight in the nonlinear crew run (rad).
    """
    option, channel = design.option, design.critical_channel
    axis = design.sampler.loop.actuator_inputs[channel]
    fs, rates = design_rates(design, config)
    limit = rates["limit"]
    gyro_step, torque_step = config.gyro_step_arcsec * RAD_PER_ARCSEC, torque_step_nm(option,
                                                                                      config)
    c = design_contribution(design, fs, gyro_step, torque_step, config, limit)
    s = design.run_at(fs, config).loop
    continuous, sampled = design.continuous_margins[channel], s.margins(channel, MARGIN_GRID)
    alone = [quantisation_noise(s, g, t, config.window_s).norm_rms_rad * ARCSEC_PER_RAD
             for g, t in ((gyro_step, 0.0), (0.0, torque_step))]
    result.add_table(
        f"summary_{option}", f"{option.upper()} at the design rate {fs:g} Hz, delay "
        f"{config.delay_fraction:g} sample: allowable level for +-1 arcsec, level at the "
        "design point, margin factor (allowable/nominal step, design/allowable rate), "
        "contribution at the design point (arcsec: deterministic peak for the crew-error "
        "rates, white-model 1-sigma 2-axis norm for the steps) and dominant band (Hz)",
        _summary(c, rates, config, *alone))
    nominal = design.run_at(config.nominal_rate_hz, config).loop.stability()
    windows = [r for r in sorted(config.rates_hz)
               if r < limit and design.run_at(r, config).loop.stability().stable]
    critical = min((c for m in design.continuous_margins for c in m.gain_crossings),
                   key=lambda c: c.delay_margin_s)
    result.notes.append(
        f"{option.upper()}: the continuous design's smallest delay margin is "
        f"{critical.delay_margin_s:.3g} s at its {critical.freq_hz:.3g} Hz gain crossover. "
        f"Stable for every rate above {limit:.3g} Hz (nominal {config.nominal_rate_hz:g} Hz "
        f"{'stable' if nominal.stable else 'UNSTABLE'}"
        + (f"; also stable at {', '.join(f'{r:g}' for r in windows)} Hz below the limit, where "
           "the added lag moves a phase-stabilised crossover past -180 deg and back"
           if windows else "") + "); "
        + (f"the extra crew error stays below {config.budget_share:g} x requirement down to "
           "the stability limit" if rates["share"] == limit else
           f"{config.budget_share:g} x requirement needs {rates['share']:.3g} Hz")
        + f" and a {config.max_phase_loss_deg:g} deg phase loss {rates['phase']:.3g} Hz, so "
        f"the design rate is {fs:g} Hz. There the extra crew error is "
        f"{c.crew_extra_ape_arcsec:.3g} "
        f"arcsec (continuous peak {c.continuous_peak_arcsec:.3g}, sampled "
        f"{c.sampled_peak_arcsec:.3g}), the phase margin on {axis} goes from "
        f"{continuous.phase_margin_deg:.3g} to {sampled.phase_margin_deg:.3g} deg and the "
        f"gain margin from {continuous.gain_margin_db:.3g} to {sampled.gain_margin_db:.3g} "
        f"dB; the quantisation noise at the nominal steps is {c.noise_ape_arcsec:.2g} arcsec "
        f"1-sigma (nonlinear crew run: {c.quantised_crew_extra_arcsec:.2g} arcsec peak); the "
        f"peak command is {crew_comparison(design, fs, config).peak_command_nm:.3g} N*m.")
    margin_rows = [_margin_row(continuous, option=option, axis=axis, design="continuous",
                               rate_hz=math.inf),
                   _margin_row(sampled, option=option, axis=axis, design="sampled", rate_hz=fs)]
    check_rows = [
        _check_row(design, fs, c.gyro_step_for_requirement_model_rad, 0.0, config,
                   "gyro alone, white-model allowable step"),
        _check_row(design, fs, 0.0, c.torque_step_for_requirement_model_nm, config,
                   "torque alone, white-model allowable step"),
        _check_row(design, fs, gyro_step, torque_step, config, "both at nominal steps")]
    return margin_rows, check_rows, c.gyro_step_for_requirement_rad


def run(config: Config) -> StudyResult:
    with threadpool_limits(limits=1):  # small dense matrices: threads only contend
        return _run(config)


def _run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sweep_rows, margin_rows, check_rows, gyro_allowable = [], [], [], {}
    for option in progress(config.options, "options"):
        design = nominal_design(option)
        sweep_rows += _sweep(design, config)
        margins, checks, gyro_allowable[option] = _option(design, config, result)
        margin_rows += margins
        check_rows += checks
    sweep = pd.DataFrame(sweep_rows)
    result.add_table("sweep", "Crew-motion peak error (arcsec, 2-axis norm), extra error from "
                     "sampling (arcsec) and margins of the critical axis (deg, dB, disk alpha) "
                     "against sample rate (Hz); delay in s", sweep)
    result.add_table("margins", "Margins of the critical axis (smallest continuous delay "
                     "margin), continuous and sampled at the design rate (Hz): deg, dB, s, "
                     "disk alpha, fastest crossover in Hz", pd.DataFrame(margin_rows))
    result.add_table("quantisation_check", "Nonlinear quantised crew-motion runs against the "
                     "white-noise model: quantisation-induced error, 2-axis norm (arcsec); steps "
                     "in arcsec and N*m", pd.DataFrame(check_rows))
    for key, column, ylabel, requirement, logy in (
            ("extra_error", "extra_peak_arcsec", "extra crew error from sampling (arcsec)",
             config.requirement_arcsec, True),
            ("phase_margin", "phase_margin_deg", "phase margin, critical axis (deg)", None,
             False)):
        fig = sweep_figure(sorted(config.rates_hz),
                           {o: list(sweep[sweep.option == o][column]) for o in config.options},
                           "sample rate (Hz)", ylabel, f"{ylabel} vs sample rate, delay "
                           f"{config.delay_fraction:g} sample", requirement=requirement,
                           logy=logy)
        fig.axes[0].set_xscale("log")
        result.figures[key] = fig
    result.notes += NOTES[:3] + [_pulse_note(gyro_allowable)] + NOTES[3:]
    return result


def _pulse_note(allowable_rad: dict[str, float]) -> str:
    """The allowable gyro pulse weights (rad per option) of the nonlinear crew runs, in words."""
    arcsec = {o: a * ARCSEC_PER_RAD for o, a in allowable_rad.items()}
    lo, hi = min(arcsec.values()), max(arcsec.values())
    spread = ("all within 10 % of each other" if hi <= 1.1 * lo else
              f"{hi / lo:.2g} times apart")
    return ("Allowable gyro pulse weight in the nonlinear crew run: "
            + ", ".join(f"{o.upper()} {a:.3g} arcsec" for o, a in arcsec.items())
            + f" ({spread}): a pulse-counting gyro hides up to half a pulse "
            f"({lo / 2:.3g}-{hi / 2:.3g} arcsec) of motion from the loop.")


NOTES = [
    "Gyro model: rate-integrating with pulse output; the quantiser acts on the accumulated "
    "angle, so its error stays within half a pulse and never accumulates. The law sees the "
    "mean rate over the period (angle increment / T) and is discretised by Tustin; fed with "
    "angle increments its angle state telescopes to the sampled gyro angle, so sampling adds "
    "no line-of-sight drift.",
    "To first order the sampled loop is the continuous loop with an extra delay T + tau (T/2 "
    "from the mean-rate reading, T/2 from the hold, tau from the computation); the tests "
    "check this to O(T^2) on the eigenvalues and the phase margin.",
    "The white quantisation model is reliable only while the quantised signals span many "
    "steps per sample. Under crew motion the gyro angle (about an arcsec) and some commands "
    "are smaller than the allowable steps, the quantisers act as dead zones and the loop is "
    "blind until the error reaches half a step; the nonlinear crew run then governs the "
    "allowable steps (quantisation_check table: ratio of simulated to model RMS).",
    "Assumed constants (not in the seed): nominal rate, delay, gyro pulse weight, DAC bits, "
    "full scales, budget share and phase-loss allowance are Config fields; the module "
    "docstring gives their sources. Stability can come and go with rate (phase-stabilised "
    "resonances): the stability limit is the rate above which every grid rate is stable.",
]
