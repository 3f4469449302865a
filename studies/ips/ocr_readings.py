"""Study: the seed results under each reading of an ambiguous OCR value, and which the seed favours.

Where the seed 000 OCR (or its text) admits more than one reading, every result
the reading affects is computed under each reading, with the calibrated
sensor, actuator and crew constants and no refit. Where a reading changes H1
(the crew profile shape, the IOG R120z), the crew amplitude B is re-set so that
H1 is 1 arcsec under that reading, as the calibration sets it.

Rule (applied in code, never by hand). The score of a reading is
``sum over its affected seed values of log(ours / seed)^2``. The reading with
the lowest score is favoured; the verdict is *clear* when the next-best score
is at least 2x the favoured one. A reading under which a result the seed
states does not exist (the loop is unstable, or a root the seed calls unstable
is stable) scores infinity. Results printed without a seed value (B, a
bandwidth for 1 arcsec) are shown but not scored.

Ambiguities (seed lines; the reading the parameter files use in brackets):

* SEPB lever arms r1 and R_E40, 2 m or 0.2 m (L2296, L2305) [2 m and 2 m]:
  the two H9 peaks at the seed's offsets, both readings and the two mixed ones;
* crew-force direction at 65 deg (L2672-2674 give y at 0 deg, z at 90 deg)
  [rotating with the look angle]: H2 and H3;
* crew profile shape A or B (eqs 4-5, Fig 3-1) [A]: H2, H3, both H9 and H10,
  B from H1;
* eq 5 as OCR'd (cos 2a w) or as shape A integrates (cos a w), or shape B
  [no study uses the transform]: the H5 spectral peak;
* IOG R120z 0.439 or 0.429 m (L1995) [0.439]: H2, H3, both H9 and H10, B from H1;
* two-body K_Ry 1.472e4 (OCR) or 1.972e4 (Table 3-1) [1.972e4]: the H7 pair;
* Floated Pallet 8 Hz rotational stiffness 1.44e8 (text, L3444), 1.73e8
  (table) or 1.173e8 = J3y (2 pi 8)^2 [1.173e8]: the frequency each implies
  with J3y against the seed's 8 Hz;
* Floated Pallet CMG gain inertia J2 + J3, J3, J2 or J1 + J2 + J3 (ref. 11.5;
  not OCR, but unstated) [J2 + J3]: H10;
* H16 45 deg slew, the profile about both -x and -y or a unit 45 deg axis
  (L3633-3644) [both axes]: the three H16 values, read from the
  ``iog-slewing`` study (``DEPENDS``; skipped when ``h16`` is off).

OCR flags with a single consistent reading (IOG J3x, SEPB m6, the IOG k34,
the FP case-3 convention) are checked by their arithmetic in a separate table.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.design.loops import closed_loop_matrices, free_eigenvalue_count
from arcsec.design.lti import flexible_eigenvalues
from arcsec.plants.ips.crew import h5_spectral_peak_check
from arcsec.plants.ips.loops import (
    PLACEMENT,
    SensorActuator,
    bandwidth_for,
    calibrated,
    closed_ips,
    crew_direction,
    pallet_loop,
    peak_los_arcsec,
)
from arcsec.plants.ips.two_body import build_two_body, rate_loop
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.framework.base import (
    CONSISTENCY,
    DEVIATES,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.deps import dependency
from arcsec.studies.ips.calibration_fit import SOFT_SUSPENSION

NAME = "ocr-readings"
TITLE = "Alternative OCR readings: the affected results under each, and the one the seed favours"
REPRODUCES = ("seed000:H2", "seed000:H3", "seed000:H5", "seed000:H7", "seed000:H9",
              "seed000:H10", "seed000:H14", "seed000:H16")
DEPENDS = ("iog-slewing",)

#: A reading is clearly favoured when the next-best score is at least this multiple.
CLEAR_RATIO = 2.0


@dataclass(frozen=True)
class Config:
    #: Score the H16 45 deg readings from the iog-slewing study's Table 5-2.
    h16: bool = True
    #: Also find the FP bandwidth for 1 arcsec under each gain inertia (shown, not scored).
    fp_bandwidth: bool = True


@dataclass(frozen=True)
class Value:
    """One result under one reading; ``seed`` is None when the seed prints no value."""

    result: str
    ours: float
    seed: float | None = None
    unit: str = "arcsec"


def score(values: list[Value]) -> float:
    """``sum log(ours / seed)^2`` over the values with a seed; inf when one does not exist."""
    scored = [v for v in values if v.seed is not None]
    if any(not (math.isfinite(v.ours) and v.ours > 0) for v in scored):
        return math.inf
    return float(sum(math.log(v.ours / v.seed) ** 2 for v in scored))


def verdict(scores: dict[str, float]) -> dict:
    """The favoured reading (lowest score), the runner-up and whether the choice is clear."""
    ranked = sorted(scores, key=lambda k: scores[k])
    best, second = ranked[0], ranked[1]
    ratio = scores[second] / scores[best] if scores[best] > 0 else math.inf
    return {"favoured": best, "runner_up": second, "ratio": ratio,
            "clear": bool(ratio >= CLEAR_RATIO)}


def _peak(plant: str, overrides: dict, bandwidth_hz: float, direction, sa: SensorActuator,
          **placement) -> float:
    """Peak crew-motion error (arcsec) of an IPS closed loop, inf when the loop is unstable."""
    p = plant_params(plant, overrides=overrides)
    open_loop = build_plant(plant, overrides=overrides).to_statespace()
    if plant == "fp":
        loop = pallet_loop(p, bandwidth_hz, sa, **placement)
        A = closed_loop_matrices(open_loop, loop)[0]
        lam = flexible_eigenvalues(np.linalg.eigvals(A), free_eigenvalue_count(open_loop, loop),
                                   A)
        if lam.real.max() > 0:
            return math.inf
    closed = closed_ips(plant, overrides, bandwidth_hz, sa, **placement)
    return peak_los_arcsec(closed, sa.profile(direction))


_Y = (0.0, 1.0, 0.0)
_H9 = (("H9 1 Hz, 3.2 cm", 1.0, "[0, 0, 3.2] cm"), ("H9 2 Hz, 8.9 cm", 2.0, "[0, 0, 8.9] cm"))


def _sepb_lever_arms(sa: SensorActuator) -> dict[str, list[Value]]:
    out = {}
    for r1, re40 in ((2.0, 2.0), (0.2, 0.2), (0.2, 2.0), (2.0, 0.2)):
        ov = {"geometry.r1": f"[0, 0, {r1}] m", "geometry.RE40": f"[0, 0, {-re40}] m"}
        out[f"r1 = {r1:g} m, RE40 = {re40:g} m"] = [
            Value(label, _peak("sepb", {**ov, "geometry.r4": r4}, bw, _Y, sa), 1.0)
            for label, bw, r4 in _H9]
    return out


def _h2_h3(sa: SensorActuator, direction, overrides: dict | None = None) -> list[Value]:
    ov = {"pointing.look_angle": "65 deg", **(overrides or {})}
    return [Value("H2 IOG 65 deg", _peak("iog", ov, 2.0, direction, sa), 9.0),
            Value("H3 IOG 65 deg, 1/20 suspension",
                  _peak("iog", {**ov, **SOFT_SUSPENSION}, 2.0, direction, sa), 0.5)]


def _crew_direction(sa: SensorActuator) -> dict[str, list[Value]]:
    return {"rotate (0, cos, sin)": _h2_h3(sa, crew_direction(65.0)),
            "fixed y": _h2_h3(sa, _Y), "fixed z": _h2_h3(sa, (0.0, 0.0, 1.0))}


def _with_b_from_h1(sa: SensorActuator, iog_overrides: dict) -> list[Value]:
    """H2, H3, both H9 and H10 with B re-set so that H1 is 1 arcsec (B shown, not scored)."""
    unit = dataclasses.replace(sa, crew_amplitude_n=1.0)
    h1 = _peak("iog", {**iog_overrides, "pointing.look_angle": "0 deg"}, 2.0, _Y, unit)
    sa = dataclasses.replace(sa, crew_amplitude_n=1.0 / h1)
    return [Value("B from H1", sa.crew_amplitude_n, None, "N"),
            *_h2_h3(sa, crew_direction(65.0), iog_overrides),
            *(Value(label, _peak("sepb", {"geometry.r4": r4}, bw, _Y, sa), 1.0)
              for label, bw, r4 in _H9),
            Value("H10 FP 1 Hz", _peak("fp", {}, 1.0, _Y, sa, **PLACEMENT), 1.0)]


def _crew_shape(sa: SensorActuator) -> dict[str, list[Value]]:
    return {f"shape {s}": _with_b_from_h1(dataclasses.replace(sa, crew_shape=s), {})
            for s in ("A", "B")}


def _iog_r120z(sa: SensorActuator) -> dict[str, list[Value]]:
    return {f"R120z = {z} m": _with_b_from_h1(sa, {"geometry.R120": f"[-1.87, 0, {z}] m"})
            for z in (0.439, 0.429)}


def _h5(sa: SensorActuator) -> dict[str, list[Value]]:
    check = h5_spectral_peak_check(sa.crew_interval_s)
    return {f"transform {name}": [Value("H5 spectral peak", hz, check.seed_peak_hz, "Hz")]
            for name, hz in check.peak_hz.items()}


#: The seed's unstable two-body pair (L3100-3110): real part (1/s), frequency (rad/s).
H7_SEED = (0.0184, 1.621)


def _two_body_kry() -> dict[str, list[Value]]:
    out = {}
    for kry in ("1.472e4", "1.972e4"):
        p = plant_params("iog-two-body",
                         overrides={"control.K_R": f"[2.47e4, {kry}, 2.214e4] N*m*s/rad"})
        plant, loop = build_two_body(p).to_statespace(), rate_loop(p)
        A = closed_loop_matrices(plant, loop)[0]
        lam = flexible_eigenvalues(np.linalg.eigvals(A), free_eigenvalue_count(plant, loop), A)
        w = lam[np.argmax(lam.real)]
        out[f"K_Ry = {kry}"] = [Value("H7 unstable pair, real part", float(w.real), H7_SEED[0],
                                      "1/s"),
                                Value("H7 unstable pair, frequency", float(abs(w.imag)),
                                      H7_SEED[1], "rad/s")]
    return out


def _fp_8hz_stiffness() -> dict[str, list[Value]]:
    j3y = plant_params("fp")["inertia.J3"][1]
    return {f"k = {k}": [Value("FP case 2 frequency from k and J3y",
                               math.sqrt(float(k) / j3y) / (2 * math.pi), 8.0, "Hz")]
            for k in ("1.44e8", "1.73e8", "1.173e8")}


def _fp_gain_inertia(sa: SensorActuator, with_bandwidth: bool) -> dict[str, list[Value]]:
    p = plant_params("fp")
    J1, J2, J3 = (p[f"inertia.J{i}"] for i in (1, 2, 3))
    out = {}
    for name, J in (("J2 + J3", J2 + J3), ("J3", J3), ("J2", J2), ("J1 + J2 + J3", J1 + J2 + J3)):
        def peak(f, J=J):
            return _peak("fp", {}, f, _Y, sa, **PLACEMENT, gain_inertia=J)

        values = [Value("H10 FP 1 Hz", peak(1.0), 1.0)]
        if with_bandwidth and math.isfinite(values[0].ours):
            values.append(Value("FP least bandwidth meeting 1 arcsec (an unstable loop does not)",
                                bandwidth_for(peak, lo_hz=0.02), None, "Hz"))
        out[f"gains on {name}"] = values
    return out


def _h16() -> dict[str, list[Value]]:
    table = dependency("iog-slewing").tables["table_5_2"][1]
    out = {}
    for axis, label in (("45deg-per-axis", "profile about both -x and -y"),
                        ("45deg", "unit 45 deg axis")):
        row = table[(table.telescope == "baseline") & (table.profile == 1)
                    & (table.axis == axis) & (table.run == "full")].iloc[0]
        out[label] = [Value("H16 pedestal rotation about x", float(row.pedestal_rot_x_rad),
                            0.176, "rad"),
                      Value("H16 pedestal rotation about y", float(row.pedestal_rot_y_rad),
                            0.179, "rad"),
                      Value("H16 max isolator elongation", float(row.elongation_m), 9.161e-2,
                            "m")]
    return out


@dataclass(frozen=True)
class Ambiguity:
    """One ambiguous value: where, what is affected, and the reading arcsec's files use."""

    key: str
    question: str
    source: str
    in_use: str
    caveat: str = ""


AMBIGUITIES = (
    Ambiguity("sepb-lever-arms", "SEPB r1 and RE40: 2 m or 0.2 m", "L2296, L2305",
              "r1 = 2 m, RE40 = 2 m"),
    Ambiguity("crew-direction", "crew-force direction at 65 deg", "L2672-2674",
              "rotate (0, cos, sin)"),
    Ambiguity("crew-shape", "crew profile shape A or B", "eqs 4-5, Fig 3-1", "shape A"),
    Ambiguity("eq-5-form", "eq 5: cos 2aw (OCR), cos aw (shape A) or shape B", "L2706", "",
              "the OCR'd transform (A-ocr) is no realisable profile: the eq 4 integrands "
              "give cos aw, so a low score does not make it the profile"),
    Ambiguity("iog-r120z", "IOG R120z: 0.439 or 0.429 m", "L1995", "R120z = 0.439 m"),
    Ambiguity("two-body-kry", "two-body K_Ry: 1.472e4 or 1.972e4 N m s/rad", "Table 3-1",
              "K_Ry = 1.972e4"),
    Ambiguity("fp-8hz-stiffness", "FP 8 Hz rotational stiffness", "L3444, Table 4-1",
              "k = 1.173e8"),
    Ambiguity("fp-gain-inertia", "FP CMG gain inertia", "ref. 11.5 (unstated)",
              "gains on J2 + J3", "not an OCR reading: the seed does not say which inertia "
              "its FP gains use"),
    Ambiguity("h16-45deg", "H16 45 deg slew axis", "L3633-3644",
              "profile about both -x and -y"),
)


def _readings(config: Config) -> dict[str, dict[str, list[Value]]]:
    sa = calibrated()
    out = {"sepb-lever-arms": _sepb_lever_arms(sa), "crew-direction": _crew_direction(sa),
           "crew-shape": _crew_shape(sa), "eq-5-form": _h5(sa), "iog-r120z": _iog_r120z(sa),
           "two-body-kry": _two_body_kry(), "fp-8hz-stiffness": _fp_8hz_stiffness(),
           "fp-gain-inertia": _fp_gain_inertia(sa, config.fp_bandwidth)}
    if config.h16:
        out["h16-45deg"] = _h16()
    return out


def _fmt(v: Value) -> str:
    seed = "" if v.seed is None else f" (seed {v.seed:.4g})"
    return f"{v.result} {v.ours:.4g} {v.unit}{seed}"


def _tables(readings: dict[str, dict[str, list[Value]]]):
    rows, values, summary = [], [], []
    for amb in AMBIGUITIES:
        if amb.key not in readings:
            continue
        scores = {name: score(vals) for name, vals in readings[amb.key].items()}
        v = verdict(scores)
        for name, vals in readings[amb.key].items():
            rows.append({"ambiguity": amb.key, "reading": name, "in_use": name == amb.in_use,
                         "results": "; ".join(_fmt(x) for x in vals), "score": scores[name],
                         "favoured": name == v["favoured"],
                         "clear": name == v["favoured"] and v["clear"]})
            values += [{"ambiguity": amb.key, "reading": name, "result": x.result,
                        "unit": x.unit, "ours": x.ours, "seed": x.seed,
                        "log_deviation": (math.log(x.ours / x.seed) if x.seed is not None
                                          and x.ours > 0 else None)} for x in vals]
        summary.append({"ambiguity": amb.key, "question": amb.question, "source": amb.source,
                        "in_use": amb.in_use or "none", "favoured": v["favoured"],
                        "favoured_score": scores[v["favoured"]], "runner_up": v["runner_up"],
                        "runner_up_score": scores[v["runner_up"]], "score_ratio": v["ratio"],
                        "clear": v["clear"],
                        "in_use_is_favoured": amb.in_use == v["favoured"],
                        "caveat": amb.caveat})
    return pd.DataFrame(rows), pd.DataFrame(values), pd.DataFrame(summary)


def _notes(summary: pd.DataFrame, readings: pd.DataFrame) -> list[str]:
    notes = [f"Rule: score = sum log(ours/seed)^2; the lowest score is favoured, clearly when "
             f"the next-best score is >= {CLEAR_RATIO:g}x (computed, never chosen by hand)."]
    for s in summary.itertuples():
        how = "clearly favour" if s.clear else "favour, but not clearly,"
        use = ("arcsec's parameter files use it" if s.in_use_is_favoured else
               f"arcsec's files use '{s.in_use}'" if s.in_use != "none" else
               "no arcsec study uses this value")
        notes.append(f"{s.ambiguity}: the seed's numbers {how} '{s.favoured}' (score "
                     f"{s.favoured_score:.3g} against {s.runner_up_score:.3g} for "
                     f"'{s.runner_up}', ratio {s.score_ratio:.3g}); {use}.")
        if s.in_use != "none" and not s.in_use_is_favoured:
            row = readings[(readings.ambiguity == s.ambiguity) & (readings.reading == s.favoured)]
            notes.append(f"{s.ambiguity} under '{s.favoured}': {row.results.iloc[0]}.")
        if s.caveat:
            notes.append(f"{s.ambiguity}: {s.caveat}.")
    return notes


def _half_unit(printed: str) -> float:
    """Half a unit in the last printed digit of ``printed``, relative to its value."""
    mantissa = printed.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(printed.lower().split("e")[1]) if "e" in printed.lower() else 0
    return 0.5 * 10.0 ** (exponent - decimals) / abs(float(printed))


def _arithmetic_flags() -> tuple[pd.DataFrame, list[SeedComparison]]:
    """OCR flags with one consistent reading: the adopted value's arithmetic against the seed."""
    iog, sepb, fp = plant_params("iog"), plant_params("sepb"), plant_params("fp")
    two_pi = 2 * math.pi
    m456 = sepb["mass.m4"] + sepb["mass.m5"] + sepb["mass.m6"]
    k34 = iog["suspension_34.K"][0]
    a34 = iog["suspension_34.offsets"][0]
    m3 = fp["mass.m3"]
    cases = (
        ("IOG J3x", "OCR '3. 3xlO6' (L1952); J3y + J3z = "
         f"{iog['inertia.J3'][1] + iog['inertia.J3'][2]:.4g} < 3.3e6 breaks the triangle "
         "inequality", f"d23x = 2(0.01) J3x (2 pi), J3x = {iog['inertia.J3'][0]:.4g}",
         "4.562e2", 0.02 * iog["inertia.J3"][0] * two_pi, "N*s*m/rad/Hz", "L2077-2080"),
        ("IOG J3x", "as above", f"k23x = J3x (2 pi)^2, J3x = {iog['inertia.J3'][0]:.4g}",
         "1.433e5", iog["inertia.J3"][0] * two_pi ** 2, "N*m/rad/Hz^2", "L2086-2095"),
        ("SEPB m6", f"OCR '2,3i10' (L2229); with 2310 the sum gives "
         f"{0.25 * 0.02 * two_pi * (m456 - sepb['mass.m6'] + 2310):.4g}",
         f"D34 = (1/4) 2(0.01)(2 pi)(m4 + m5 + m6), m6 = {sepb['mass.m6']:.4g}",
         "1.053e2", 0.25 * 0.02 * two_pi * m456, "N*s/m/Hz", "L2331"),
        ("IOG k34", "OCR '2:025' (L2139-2141)",
         f"k34x = 4 K34 a^2, K34 = {k34:.4g} N/m, a = {a34:.4g} m", "625",
         4 * k34 * a34 ** 2, "N*m/rad", "L2139-2141"),
        ("FP case 3 convention", f"per isolator (m3/4)(2 pi 0.5)^2 = "
         f"{m3 / 4 * (two_pi * 0.5) ** 2:.4g} N/m: case 3 prints the total",
         f"K = m3 (2 pi 0.5)^2 (all four isolators), m3 = {m3:.4g} kg", "3.6e4",
         m3 * (two_pi * 0.5) ** 2, "N/m", "L3446"),
        ("FP case 2 convention", "case 2 prints the per-isolator value",
         f"K = (m3/4)(2 pi 8)^2 (per isolator), m3 = {m3:.4g} kg", "2.313e6",
         m3 / 4 * (two_pi * 8) ** 2, "N/m", "Table 4-1"),
    )
    rows, comparisons = [], []
    for flag, ocr, arithmetic, printed, ours, unit, source in cases:
        seed = float(printed)
        tol = _half_unit(printed)
        ok = abs(ours - seed) <= tol * abs(seed)
        rows.append({"flag": flag, "ocr": ocr, "arithmetic": arithmetic, "seed_printed": seed,
                     "ours": ours, "unit": unit, "rel_dev": (ours - seed) / abs(seed),
                     "tolerance": tol, "consistent": ok})
        comparisons.append(SeedComparison(
            f"{flag}: {arithmetic.split(',')[0]}", seed, ours, unit, tol, source,
            f"the adopted value reproduces the printed {printed}" if ok else
            f"the adopted value misses the printed {printed}; {ocr}",
            status=CONSISTENCY if ok else DEVIATES,
            tolerance_basis=f"half a unit in the last printed digit of {printed}"))
    return pd.DataFrame(rows), comparisons


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    rows, values, summary = _tables(_readings(config))
    result.add_table("readings", "One row per (ambiguity, reading): the affected results "
                     "(ours, and the seed's value where it prints one), the score sum "
                     "log(ours/seed)^2, whether arcsec's files use it, favoured and clear",
                     rows)
    result.add_table("summary", "Per ambiguity: the favoured reading, the runner-up, the "
                     "score ratio and whether the choice is clear (ratio >= 2)", summary)
    result.add_table("values", "Every result under every reading (units per row; "
                     "log_deviation = log(ours/seed))", values)
    flags, comparisons = _arithmetic_flags()
    result.add_table("arithmetic_flags", "OCR flags fixed by arithmetic: the adopted value "
                     "recomputes the printed dependent quantity (tolerance: half a unit in "
                     "its last printed digit)", flags)
    result.comparisons += comparisons
    result.notes += _notes(summary, rows)
    if not config.h16:
        result.notes.append("H16 readings skipped (h16 = False).")
    result.notes.append("No reading is refitted: every reading uses the calibrated gyro, "
                        "torquer and CMG constants (their leverage on each result is in the "
                        "calibration-validation study's elasticities).")
    return result
