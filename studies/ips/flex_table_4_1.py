"""Study: interface stiffness for stability and for 1 arcsec, seed 000 Table 4-1 (= Table 6-2).

Section 4 of the seed inserts one flexible interface into each IPS loop and
finds the interface frequency and stiffness for neutral stability and for
+-1 arcsec peak crew-motion error (H12-H14, L3362-3454, L3487-3584):

* IOG, 2 Hz loop, gimbal-telescope interface (bodies 5-6), gyros on the inner
  gimbal (sensors and actuators on rigid structure) or on the telescope
  (interface between sensors and actuators);
* SEPB, 1 Hz loop, same interface and placements, plus +-1 arcsec with gimbal gyros;
* Floated Pallet, 1 Hz loop, pallet interface (bodies 2-3): case 1 sensors and
  CMGs on body 3, case 2 CMGs on 2 and sensors on 3, case 3 both on body 2.

Method. The interface's stiffness and damping are scaled together by a factor
p at constant damping ratio (``SecondOrderModel.scaled``), which keeps the
parameter file's per-Hz form ``k = J (2 pi f)^2``: our interface frequency is
``f = f_ref sqrt(p)``. Neutral stability comes from the imaginary-axis
crossings of the closed-loop eigenvalues over ``[f_bw/20, 50 Hz]``
(:func:`design.stiffness.neutral_stiffness`), the +-1 arcsec stiffness from a
sweep and bisection of the simulated peak error. The stiffness reported is
that of the axis whose spring carries most strain energy in the critical
eigenvector (the governing axis); the FP reports the rotational y stiffness
and the per-isolator translational stiffness, as the seed does. Frequencies
are compared through the seed's own eqs 11/12, ``f = (1/2 pi) sqrt(k/J_eff)``
with the seed's J_eff (IOG 5151, SEPB 2532, FP 46441 kg*m^2), so f and k
comparisons agree; the table also gives the cantilever frequency with our
model's inertia about the interface point. Sensor and actuator constants are
the calibrated ones (``calibrated()``), never tuned here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from arcsec.design.loops import (
    loop_transfer,
)
from arcsec.design.margins import loop_margins
from arcsec.plants.ips.loops import SensorActuator, calibrated
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress
from arcsec.studies.ips.interface_rows import (
    AXES,
    F_HI_HZ,
    POINTING_HI_HZ,
    ROW,
    ROWS,
    SEPB_OFFSET_FRACTION,
    Answer,
    Row,
    Setup,
    cantilever_inertia,
    neutral_answer,
    pointing_answer,
    sepb_offset_for,
    setup,
    table_4_1_residuals,
)

NAME = "flex-table-4-1"
TITLE = "Interface stiffness for neutral stability and for 1 arcsec (Table 4-1, Fig 4-3)"
REPRODUCES = ("seed000:H12", "seed000:H13", "seed000:H14", "seed000:Table 4-1",
              "seed000:Fig 4-3")

@dataclass(frozen=True)
class Config:
    sepb_offset_fraction: float = SEPB_OFFSET_FRACTION
    pointing_hi_hz: float = POINTING_HI_HZ
    margin_factors: tuple[float, ...] = (1.5, 2.0)
    iog_pointing_factors: tuple[float, ...] = (1.5, 2.0, 4.0, 8.0)
    fig_4_3_bandwidths_hz: tuple[float, ...] = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0)
    sensitivity_hz: tuple[float, ...] = (2.0, 5.0, 20.0, 50.0)
    gyro_grid_hz: tuple[float, ...] = (15.0, 20.0, 30.0, 50.0)
    torquer_grid_hz: tuple[float, ...] = (50.0, 100.0)
    cmg_grid_hz: tuple[float, ...] = (10.0, 14.0, 20.0)


def _report_row(row: Row, s: Setup, a: Answer) -> dict:
    finite = math.isfinite(a.factor)
    k = s.stiffness(a.factor, a.axis) if finite else math.inf
    out = {"row": row.key, "system": row.system, "column": row.column,
           "requirement": row.requirement, "bandwidth_hz": row.bandwidth_hz,
           "seed_f_hz": row.seed_hz, "seed_k_Nm_per_rad": row.seed_k,
           "ours_f_eq11_hz": math.sqrt(k / row.j_eff) / (2 * math.pi),
           "ours_k_Nm_per_rad": k, "governing_axis": AXES[a.axis],
           "ours_interface_param_hz": s.frequency(a.factor) if finite else math.inf,
           "ours_cantilever_hz": math.sqrt(k / cantilever_inertia(s, a.axis)) / (2 * math.pi),
           "crossing_hz": a.crossing_hz,
           "unstable_intervals_hz": "; ".join(f"{lo:.3g}-{hi:.3g}" for lo, hi in a.unstable_hz),
           "evaluations": a.evaluations}
    if row.plant == "fp":
        out["seed_K_N_per_m"], out["ours_K_N_per_m"] = row.seed_K, s.translational(a.factor)
    return out


def _comparisons(row: Row, rec: dict, floor_hz: float) -> list[SeedComparison]:
    at_floor = rec["requirement"] == "pointing" and rec["ours_interface_param_hz"] <= floor_hz
    note = (f"met at every stiffness down to the search floor ({floor_hz:g} Hz): ours is an "
            "upper bound; " if at_floor else "") + row.reason
    items = [(f"{row.key} interface frequency (eq 11/12)", row.seed_hz, rec["ours_f_eq11_hz"],
              "Hz"), (f"{row.key} interface stiffness", row.seed_k, rec["ours_k_Nm_per_rad"],
                      "N*m/rad")]
    out = []
    for item, seed, ours, unit in items:
        ok = not at_floor and abs(ours / seed - 1) <= 0.15
        out.append(SeedComparison(item, seed, ours, unit, 0.15, row.source,
                                  "" if ok else note, status=REPRODUCED if ok else DEVIATES))
    return out


def _placement_preferences(result: StudyResult, table: pd.DataFrame) -> None:
    """The seed's gyro placements: telescope gyros for the IOG, gimbal gyros for the SEPB."""
    k, bands = table.ours_k_Nm_per_rad, table.unstable_intervals_hz
    for system, better, worse, source in (("IOG", "telescope", "gimbal", "H12, L3362-3386"),
                                          ("SEPB", "gimbal", "telescope", "H13, L3401-3416")):
        key, other = f"{system.lower()}-{better}", f"{system.lower()}-{worse}"
        result.comparisons.append(SeedComparison.judged(
            f"{system}: {better} gyros need less stiffness than {worse} gyros (1 = yes)", 1.0,
            float(k[key] < k[other]), "-", 0.0, source,
            f"our {system} with {better} gyros is unstable over the interface frequencies "
            f"{bands[key]} Hz, so its neutral stiffness is the top of that range; "
            + ROW[key].reason))


def _fp_consistency(result: StudyResult) -> None:
    J3y = plant_params("fp")["inertia.J3"][1]
    m3 = plant_params("fp")["mass.m3"]
    implied = {k: math.sqrt(k / J3y) / (2 * math.pi) for k in (1.44e8, 1.73e8, 1.173e8)}
    K8 = m3 / 4 * (2 * math.pi * 8.0) ** 2
    result.add_table("fp_8hz_consistency", "FP neutral stability: the seed's three rotational "
                     "stiffness values (N*m/rad) and the frequency each implies with J3y (Hz)",
                     pd.DataFrame({"seed_value_Nm_per_rad": list(implied),
                                   "source": ["text L3444", "Table 4-1", "J3y (2 pi 8)^2"],
                                   "implied_hz": list(implied.values())}))
    result.comparisons.append(SeedComparison(
        "H14 FP 8 Hz rotational stiffness J3y (2 pi 8)^2", 1.173e8, J3y * (2 * math.pi * 8) ** 2,
        "N*m/rad", 1e-3, "L3441-3444, Table 4-1"))
    result.comparisons.append(SeedComparison(
        "H14 FP 8 Hz translational stiffness (m3/4)(2 pi 8)^2", 2.313e6, K8, "N/m", 1e-3,
        "L3441-3444"))
    result.notes.append(_fp_8hz_note(implied))


def _fp_8hz_note(implied: dict[float, float]) -> str:
    """Which of the seed's FP rotational stiffnesses (N*m/rad) gives 8 Hz with our J3y."""
    sources = {1.44e8: "text", 1.73e8: "Table 4-1", 1.173e8: "J3y (2 pi 8)^2"}
    agree = [k for k, f in implied.items() if abs(f / 8.0 - 1) <= 1e-3]
    others = "; ".join(f"{k:.4g} ({sources[k]}) implies {f:.2f} Hz"
                       for k, f in implied.items() if k not in agree)
    if agree == [1.173e8]:
        return ("FP 8 Hz: only 1.173e8 N*m/rad (= J3y (2 pi 8)^2) agrees with both the 8 Hz "
                f"and the 2.313e6 N/m of the same case; {others}, so 1.73 is an OCR or typing "
                "slip for 1.173, and 1.173e8 is the calibration target.")
    return ("FP 8 Hz: with the J3y in use " + (
        ", ".join(f"{k:.4g}" for k in agree) + " N*m/rad gives 8 Hz" if agree else
        "none of the seed's rotational stiffness values gives 8 Hz") + f" ({others}).")


def _margins(sa: SensorActuator, factors) -> pd.DataFrame:
    rows = []
    for key in ("iog-gimbal", "iog-telescope"):
        s = setup(ROW[key], sa)
        p0 = neutral_answer(s).factor
        for fac in factors:
            p = p0 * fac * fac
            plant = s.model.scaled(s.row.term, p).to_statespace()
            for i, ch in enumerate(s.loop.channels):
                m = loop_margins(loop_transfer(plant, s.loop, "actuator", i), n_rigid=s.n_free,
                                 allow_unstable=True, n_grid=400)
                rows.append({"row": key, "frequency_factor": fac, "axis": ch.actuator_input,
                             "stable": m.stable, "gain_margin_db": m.gain_margin_db,
                             "phase_margin_deg": m.phase_margin_deg,
                             "disk_alpha": m.disk.alpha,
                             "disk_gain_margin_db": m.disk.gain_margin_db[1],
                             "disk_phase_margin_deg": m.disk.phase_margin_deg})
    return pd.DataFrame(rows)


def _fig_4_3(sa: SensorActuator, bandwidths) -> pd.DataFrame:
    row = ROW["iog-telescope"]
    rows = []
    for bw in progress(bandwidths, "Fig 4-3 bandwidths"):
        s = setup(replace(row, bandwidth_hz=bw), sa)
        a = neutral_answer(s)
        stable = math.isfinite(a.factor)
        k = s.stiffness(a.factor, a.axis) if stable else math.nan
        rows.append({"bandwidth_hz": bw, "neutral_f_eq11_hz": math.sqrt(k / row.j_eff) /
                     (2 * math.pi), "interface_param_hz": s.frequency(a.factor) if stable
                     else math.nan, "k_Nm_per_rad": k, "axis": AXES[a.axis] if stable else "",
                     "rigid_loop_abscissa_per_s": s.family.abscissa(s.factor(F_HI_HZ))})
    return pd.DataFrame(rows)


def _iog_pointing(sa: SensorActuator, factors) -> pd.DataFrame:
    """IOG (telescope gyros, 2 Hz) peak error (arcsec) above the neutral frequency."""
    s = setup(ROW["iog-telescope"], sa)
    p0 = neutral_answer(s).factor
    return pd.DataFrame([{"frequency_factor": f, "interface_param_hz": s.frequency(p0 * f * f),
                          "peak_arcsec": s.peak_arcsec(p0 * f * f, sa)} for f in factors])


def _sensitivity(sa: SensorActuator, freqs) -> pd.DataFrame:
    row = ROW["iog-telescope"]
    base = neutral_answer(setup(row, sa)).factor
    rows = [{"interface": "nominal (10 Hz)", "frequency_hz": 10.0, "neutral_factor_ratio": 1.0}]
    for term in ("interface_12", "interface_23"):
        for f in freqs:
            ov = {f"{term}.f_rotational": f"{f} Hz", f"{term}.f_translational": f"{f} Hz"}
            p = neutral_answer(setup(row, sa, overrides=ov)).factor
            rows.append({"interface": term, "frequency_hz": f, "neutral_factor_ratio": p / base})
    return pd.DataFrame(rows)


def _constants(sa: SensorActuator, gyros, torquers, cmgs) -> pd.DataFrame:
    """Ratio ours/seed of each neutral stiffness over a grid of the lost constants (Hz)."""
    import dataclasses

    rows = []
    for g in gyros:
        for t in torquers:
            trial = dataclasses.replace(sa, gyro_hz=g, torquer_hz=t)
            ratios = {k: math.exp(v) for k, v in table_4_1_residuals(
                trial, [r for r in ROWS if r.plant != "fp"]).items()}
            rows.append({"gyro_hz": g, "torquer_hz": t, "cmg_hz": math.nan} | ratios)
    for c in cmgs:
        trial = dataclasses.replace(sa, cmg_hz=c)
        ratios = {k: math.exp(v) for k, v in table_4_1_residuals(
            trial, [r for r in ROWS if r.plant == "fp"]).items()}
        rows.append({"gyro_hz": sa.gyro_hz, "torquer_hz": math.nan, "cmg_hz": c} | ratios)
    return pd.DataFrame(rows)


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    offset_cm = sepb_offset_for(config.sepb_offset_fraction, sa)
    records = []
    for row in progress(ROWS, "Table 4-1 rows"):
        if row.key == "sepb-gimbal-1arcsec":
            row = replace(row, overrides=(("geometry.r4", f"[0, 0, {offset_cm}] cm"),))
        s = setup(row, sa)
        a = (neutral_answer(s) if row.requirement == "neutral"
             else pointing_answer(s, sa, config.pointing_hi_hz)[0])
        rec = _report_row(row, s, a)
        records.append(rec)
        result.comparisons += _comparisons(row, rec, row.bandwidth_hz / 20)
    m3 = plant_params("fp")["mass.m3"]
    result.notes.append(f"FP case 3 translational stiffness: m3 (2 pi 0.5)^2 = "
                        f"{m3 * math.pi ** 2:.3g} N/m is the total (the seed prints 3.6e4 "
                        "N/m); the table compares the per-isolator quarter, "
                        f"{m3 * math.pi ** 2 / 4:.3g} N/m.")
    table = pd.DataFrame(records)
    result.add_table("table_4_1", "Table 4-1: interface frequency (Hz) and stiffness (N*m/rad; "
                     "FP translational N/m per isolator) for neutral stability or +-1 arcsec, "
                     "seed and ours, with the governing axis and our unstable intervals (Hz)",
                     table)
    result.notes.append(f"SEPB +-1 arcsec row: the Table 2-2 geometry (CM at the gimbal point) "
                        "gives exactly zero crew-motion error at any stiffness by symmetry, and "
                        "the seed states no offset for Section 4; we use a CM offset of "
                        f"{offset_cm:.3f} cm, the one that spends {config.sepb_offset_fraction:g} "
                        "of the 1 arcsec budget on the rigid structure.")
    for rec in records:
        if rec["unstable_intervals_hz"]:
            result.notes.append(f"{rec['row']}: unstable for our interface frequencies "
                                f"{rec['unstable_intervals_hz']} Hz.")
    fp1 = neutral_answer(setup(ROW["fp-case1-1arcsec"], sa))
    result.notes.append("FP case 1 (sensors and CMGs on body 3): the seed needs no stiffness "
                        "for stability; ours is unstable for interface frequencies "
                        + ("; ".join(f"{lo:.3g}-{hi:.3g}" for lo, hi in fp1.unstable_hz)
                           or "none") + " Hz, the eigenvalues crossing at "
                        + ", ".join(f"{f:.3g}" for f in fp1.crossings_hz)
                        + f" Hz (the CMG is at {sa.cmg_hz:g} Hz).")
    _placement_preferences(result, pd.DataFrame(records).set_index("row"))
    _fp_consistency(result)
    result.add_table("margins", "IOG margins per axis at 1.5x and 2x the neutral interface "
                     "frequency (dB, deg, disk alpha)", _margins(sa, config.margin_factors))
    fig = _fig_4_3(sa, config.fig_4_3_bandwidths_hz)
    result.add_table("fig_4_3", "Fig 4-3: IOG interface frequency (Hz, eq 11) for neutral "
                     "stability against loop bandwidth (Hz), gyros on the telescope", fig)
    result.figures["fig_4_3"] = sweep_figure(
        fig.bandwidth_hz, {"ours (eq 11)": list(fig.neutral_f_eq11_hz)}, "loop bandwidth (Hz)",
        "interface frequency for neutral stability (Hz)", "IOG neutral stability vs bandwidth "
        "(Fig 4-3)", requirement=None, logy=False, seed_points=[(2.0, 2.846, "seed H12")])
    unstable_bw = fig.bandwidth_hz[fig.neutral_f_eq11_hz.isna()].tolist()
    if unstable_bw:
        result.notes.append(f"Fig 4-3: at {unstable_bw} Hz the loop is unstable at every "
                            "interface stiffness: a slow rigid-structure mode (abscissa in the "
                            "table) that low bandwidths do not stabilise, so no neutral "
                            "frequency exists there.")
    iog = _iog_pointing(sa, config.iog_pointing_factors)
    result.add_table("iog_pointing", "IOG, telescope gyros, 2 Hz: peak crew-motion error "
                     "(arcsec) at multiples of the neutral interface frequency", iog)
    best = float(iog.peak_arcsec.min())
    result.comparisons.append(SeedComparison(
        "H12 IOG +-1 arcsec not applicable: least peak error above neutral", 1.0, best,
        "arcsec", 1e-3, "Table 4-1",
        "" if abs(best - 1) <= 1e-3 else "the flexible IOG beats the rigid 1 arcsec design",
        status=REPRODUCED if abs(best - 1) <= 1e-3 else DEVIATES))
    sens = _sensitivity(sa, config.sensitivity_hz)
    result.add_table("sensitivity", "IOG (telescope gyros, 2 Hz): neutral stiffness relative to "
                     "nominal when the orbiter-pallet (1-2) or pallet (2-3) interface frequency "
                     "(Hz) changes", sens)
    spread = float(sens.neutral_factor_ratio.max() / sens.neutral_factor_ratio.min())
    result.comparisons.append(SeedComparison(
        "IOG neutral stiffness, max/min over 1-2 and 2-3 interface frequencies", 1.0, spread,
        "-", 0.05, "L3388 (little effect)"))
    constants = _constants(sa, config.gyro_grid_hz, config.torquer_grid_hz,
                           config.cmg_grid_hz)
    result.add_table("constants", "Neutral stiffness ours/seed over the lost sensor and "
                     "actuator constants (Hz; gimbal rows at the calibrated CMG, FP row at the "
                     "calibrated gyro): the leverage Table 4-1 would have as calibration "
                     "targets", constants)
    gimbal = constants.dropna(subset=["iog-gimbal"])
    fit = np.sqrt((np.log(gimbal[["iog-gimbal", "iog-telescope", "sepb-telescope"]]) ** 2)
                  .mean(axis=1))
    best = gimbal.loc[fit.idxmin()]
    closest_sepb = float(gimbal["sepb-gimbal"].iloc[int(np.argmin(np.abs(np.log(
        gimbal["sepb-gimbal"]))))])
    result.notes.append(
        f"Closest grid point for the IOG rows and the SEPB telescope row: gyro "
        f"{best.gyro_hz:g} Hz, torquer {best.torquer_hz:g} Hz (rms log ratio {fit.min():.3f}); "
        f"the SEPB gimbal row comes no closer than {closest_sepb:.3g} times the seed on the "
        "grid. Not applied: the constants are shared calibration values.")
    return result
