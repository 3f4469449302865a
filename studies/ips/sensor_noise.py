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

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.noise import (
    frequency_grid,
    monte_carlo_rpe,
    rpe_covariance,
    variance_spectrum,
)
from arcsec.plants.ips.loops import DESIGNS
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.ips.noise_model import (
    HANDBOOK_PADE_ORDER,
    LOS,
    OPTIONS,
    RAD_PER_DEG_PER_SQRT_H,
    Config,
    NoiseContribution,
    UnitChannel,
    contribution_from,
    crew_peak_arcsec,
    rpe_sigma_arcsec,
    unit_channels,
)

NAME = "sensor-noise"
TITLE = "Sensor and actuator noise: RPE, APE and allowable levels for +-1 arcsec (Section 7 e)"
REPRODUCES = ("seed000:Section 7",)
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
    walk = n_arcsec * np.sqrt(config.window_s / 3)
    spread = max(abs(arw[o].rpe_x_arcsec / walk - 1) for o in OPTIONS)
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
        _dominant_note(nominal) + " The loops follow the "
        "integrated gyro noise: the LOS random walk is the gyro's (rate "
        f"{arw['iog'].random_walk_arcsec_per_sqrt_s / np.sqrt(2):.4g} arcsec/sqrt(s) per axis; "
        f"N = {n_arcsec:.4g}), and its RPE per axis against the pure random walk's "
        f"N sqrt(T/3) = {walk:.4g} arcsec is "
        + ", ".join(f"{o.upper()} {arw[o].rpe_x_arcsec:.4g}" for o in OPTIONS)
        + f" arcsec ({spread:.1%} at most apart). Where it dominates, the allowable ARW is set "
        "by the window: N <= (1 arcsec - crew) / (3 sqrt(2T/3)).",
        _ape_note(config, nominal),
    ]
    for o in ("iog", "sepb"):
        c = nominal[o]
        room = config.requirement_arcsec - c.crew_peak_arcsec
        notes.append(
            f"{o.upper()}: the crew-motion peak alone is {c.crew_peak_arcsec:.4g} arcsec, "
            f"leaving {room:.3g} arcsec for noise, so "
            + ("no noise level is allowable together with crew motion at this design. The "
               "'alone' column gives the noise-only allowable levels; a combined budget needs "
               "a design with crew margin (higher bandwidth, smaller offset)."
               if room <= 1e-6 * config.requirement_arcsec else
               f"the noise 3-sigma RPE may take up to {room:.3g} arcsec with crew motion "
               f"(at nominal levels it is {config.k_sigma * c.rpe_arcsec:.3g} arcsec)."))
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


def _dominant_note(nominal: dict[str, NoiseContribution]) -> str:
    """Which source has the largest 1-sigma RPE at its nominal level, per option."""
    top = {o: max(c.sources, key=lambda x: x.rpe_arcsec).source for o, c in nominal.items()}
    if len(set(top.values())) == 1:
        source = next(iter(top.values()))
        return f"{source[0].upper()}{source[1:]} dominates the RPE of every option."
    return ("The largest RPE source differs between options: "
            + ", ".join(f"{o.upper()} {src}" for o, src in top.items()) + ".")


def _ape_note(config: Config, nominal: dict[str, NoiseContribution]) -> str:
    """Whether the APE is bounded: unbounded when some option's LOS error random-walks."""
    walking = [o for o, c in nominal.items() if c.random_walk_arcsec_per_sqrt_s > 0]
    if not walking:
        return ("The APE is bounded: no option's pointing error random-walks at the nominal "
                "levels. The budget here is on the RPE (stability), as the seed's "
                "requirement is.")
    return (f"The APE is not bounded: with rate gyros only, the pointing error random-walks "
            f"({', '.join(o.upper() for o in walking)}) and its 1-sigma after "
            f"{config.observation_s:g} s from an initialised attitude is "
            f"{nominal[walking[0]].ape_arcsec:.3g} arcsec ({walking[0].upper()}, two-axis), so "
            "meeting an absolute +-1 arcsec over a long observation needs an absolute attitude "
            "sensor (star or fine sun sensor) that this model does not contain. The budget "
            "here is on the RPE (stability), as the seed's requirement is.")
