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

import math

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.friction import (
    predict_limit_cycles,
)
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.ips.loops import DESIGNS, crew_direction, peak_los_arcsec
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress
from arcsec.studies.ips.friction_model import (
    AXES,
    EFFECTS,
    GIMBAL_OPTIONS,
    KICK_RATIO,
    OPTIONS,
    UNITS,
    VARIANTS,
    Allowable,
    Config,
    FrictionBench,
    bench_contribution,
    friction_channels,
    shared_bench,
)

NAME = "friction-wire"
TITLE = "Gimbal friction and wire-harness torques on IOG, SEPB and FP pointing (Section 7)"
REPRODUCES = ("seed000:Section 7",)

def _sweep(bench: FrictionBench, option: str, effect: str, levels) -> list[dict]:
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


def _cycle_rows(bench: FrictionBench) -> list[dict]:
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


def _cause_rows(bench: FrictionBench) -> list[dict]:
    rows = []
    channels = {o: friction_channels(o, bench.cfg.coulomb_nominal_nm, 0.0, 1.0)
                for o in GIMBAL_OPTIONS}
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


def _summary(bench: FrictionBench, option: str) -> pd.DataFrame:
    cfg = bench.cfg
    cases = {e: tuple(cfg.nominal(e) if e == f else 0.0 for f in EFFECTS) for e in EFFECTS}
    cases["all three"] = tuple(cfg.nominal(e) for e in EFFECTS)
    rows = []
    for effect, levels in cases.items():
        fc = bench_contribution(bench, option, *levels)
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
    bench = shared_bench(config)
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
    exact = {o: peak_los_arcsec(bench.closed(o, 0.0).sys, bench.sa.profile(crew_direction(0.0)))
             for o in OPTIONS}
    result.notes.extend(_notes(config, result, exact))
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


#: The flex-lead harness stiffness range assumed typical (N*m/rad), for the harness note.
FLEX_LEAD_NM_PER_RAD = (1.0, 10.0)


def _notes(cfg: Config, result: StudyResult, crew_peak: dict[str, float]) -> list[str]:
    """The notes; every conclusion in them is chosen by the numbers of ``result``'s tables.

    ``crew_peak``: crew-only peak LOS error per option (arcsec, exact jumps).
    """
    cycles = result.tables["limit_cycles"][1]
    causes = result.tables["limit_cycle_causes"][1]
    summary = {o: result.tables[f"summary_{o}"][1].set_index("effect") for o in OPTIONS}
    sweep = result.tables["coulomb_sweep"][1]
    notes = [
        f"Assumed nominal levels (no seed values): Coulomb Fc = {cfg.coulomb_nominal_nm:g} N*m "
        "per hinge axis (ball-bearing gimbals of this size, 1-5 N*m), viscous c = "
        f"{cfg.viscous_nominal_nms:g} N*m*s/rad (lubricant drag; back-EMF damping of a "
        "current-driven torquer is negligible), harness k_w = "
        f"{cfg.harness_nominal_nm_per_rad:g} N*m/rad (flex-lead harness, "
        f"{FLEX_LEAD_NM_PER_RAD[0]:g}-{FLEX_LEAD_NM_PER_RAD[1]:g} N*m/rad), "
        f"breakaway Fs = {cfg.breakaway_ratio:g} Fc. All are assumptions, not seed values.",
        "Rule: each effect alone may add the requirement to the LOS APE (its increment over "
        "the crew-only error on the same grid). " + _combined_rule_note(cfg, crew_peak),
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
    notes.append(_dominance_note(summary) + ": the allowable Fc is " + "; ".join(parts)
                 + ". The bearing passes the orbiter's crew-induced motion to the telescope as "
                 "a torque of size Fc whose sign follows the relative rate. "
                 + _coulomb_verdict(summary))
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
        stiff = [v for v in gone if v.startswith("suspension")]
        notes.append(f"{option.upper()} limit-cycle cause (describing function): cycles remain "
                     f"with {', '.join(kept) or 'no variant'}; they vanish with "
                     f"{', '.join(gone) or 'no variant'}."
                     + (" The stiff suspension removing them points to the soft IOG "
                        "suspension: it puts pedestal modes inside the loop bandwidth, so the "
                        "closed loop makes the bearing port active (Re G < 0 where G is real)."
                        if stiff and iog.get("nominal", 0) > 0 else ""))
    iog = summary["iog"]
    crossing = cycles[cycles.option == "iog"].dropna(subset=["df_G_real_rad_s_per_nm"])
    nyquist = crossing.loc[crossing.df_G_real_rad_s_per_nm.idxmin()]
    viscous = iog.loc["viscous"]
    limit, allowable = viscous.stability_limit_level, viscous.allowable_level
    nyquist_c = -1 / nyquist.df_G_real_rad_s_per_nm
    harness = {o: summary[o].loc["harness"] for o in OPTIONS}
    notes.append(
        f"Viscous bearing friction is {_harm(viscous)} at the assumed level "
        f"({viscous.nominal_level:g} N*m*s/rad, allowable {allowable:.3g}, margin "
        f"{viscous.margin_allowable_over_nominal:.2g}); "
        + (f"it destabilises the IOG from c = {limit:.3g} N*m*s/rad (eigenvalue bisection; by "
           f"Nyquist c = -1/G(jw) = {nyquist_c:.3g} at the negative real crossing of hinge "
           f"axis {nyquist.hinge_axis}, whose port the loop makes active); the 1 arcsec "
           f"allowable is {allowable / limit:.2f} of that limit (set by "
           f"{viscous.allowable_set_by})"
           if math.isfinite(limit) else "no viscous level on the grid destabilises the IOG")
        + ". Harness springs: allowable "
        + ", ".join(f"{h.allowable_level:.3g} ({o.upper()}: {h.allowable_set_by})"
                    for o, h in harness.items())
        + " N*m/rad (the FP spring acts across the suspension), "
        + _against_flex_leads(min(h.allowable_level for h in harness.values())) + ".")
    notes.append("Floated Pallet: no gimbal bearing, so Coulomb and viscous friction are absent; "
                 "CMG gimbal friction is inside the CMG gimbal-rate loop and out of scope.")
    return notes


def _combined_rule_note(cfg: Config, crew_peak: dict[str, float]) -> str:
    """Whether a combined rule (crew plus friction within the requirement) leaves room."""
    req = cfg.requirement_arcsec
    full = [o for o in GIMBAL_OPTIONS if crew_peak[o] >= req * (1 - 1e-6)]
    peaks = ", ".join(f"{o.upper()} {crew_peak[o]:.4g}" for o in GIMBAL_OPTIONS)
    if full:
        return (f"The combined rule (crew plus friction <= {req:g} arcsec) leaves nothing for "
                f"{', '.join(o.upper() for o in full)}: the crew-only peak is already at or "
                f"above the requirement ({peaks} arcsec).")
    return (f"A combined rule (crew plus friction <= {req:g} arcsec) would leave "
            + ", ".join(f"{o.upper()} {req - crew_peak[o]:.3g}" for o in GIMBAL_OPTIONS)
            + f" arcsec (crew-only peaks {peaks} arcsec); the table uses the per-effect rule.")


def _dominance_note(summary: dict[str, pd.DataFrame]) -> str:
    """Which effect has the least margin (allowable / nominal) on the gimbal options."""
    least = {o: summary[o].loc[list(EFFECTS)].margin_allowable_over_nominal.idxmin()
             for o in GIMBAL_OPTIONS}
    effects = set(least.values())
    if effects == {"coulomb"}:
        return "Coulomb friction dominates (the least margin of the three effects)"
    return "Least margin of the three effects: " + ", ".join(
        f"{o.upper()} {e}" for o, e in least.items()) + "; Coulomb friction"


def _coulomb_verdict(summary: dict[str, pd.DataFrame]) -> str:
    """Whether the assumed bearing torque meets its allowable on each gimbal option."""
    short = [o for o in GIMBAL_OPTIONS if summary[o].loc["coulomb"].margin_allowable_over_nominal
             < 1]
    if short:
        return (f"{', '.join(o.upper() for o in short)}: the assumed Fc exceeds the allowable, "
                "so meeting it needs friction compensation or a smaller bearing torque than "
                "assumed.")
    return "The assumed Fc is within the allowable on both gimbal options."


def _harm(row: pd.Series) -> str:
    """'harmless' when the assumed level is within its allowable, else 'not harmless'."""
    return "harmless" if row.margin_allowable_over_nominal >= 1 else "not harmless"


def _against_flex_leads(allowable: float) -> str:
    """The least harness allowable (N*m/rad) against the assumed flex-lead range."""
    lo, hi = FLEX_LEAD_NM_PER_RAD
    if allowable > 10 * hi:
        return f"far above flex-lead levels ({lo:g}-{hi:g} N*m/rad)"
    if allowable > hi:
        return f"above flex-lead levels ({lo:g}-{hi:g} N*m/rad)"
    return f"within or below flex-lead levels ({lo:g}-{hi:g} N*m/rad)"
