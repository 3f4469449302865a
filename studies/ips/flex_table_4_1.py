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

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from arcsec.design.loops import (
    close_loop,
    closed_loop_matrices,
    free_eigenvalue_count,
    loop_transfer,
)
from arcsec.design.margins import loop_margins
from arcsec.design.stiffness import family_from_model, neutral_stiffness, sweep_and_bisect
from arcsec.plants.ips.loops import (
    ARCSEC_PER_RAD,
    CREW_INPUTS,
    SensorActuator,
    calibrated,
    gimbal_loop,
    pallet_loop,
)
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "flex-table-4-1"
TITLE = "Interface stiffness for neutral stability and for 1 arcsec (Table 4-1, Fig 4-3)"
REPRODUCES = ("seed000:H12", "seed000:H13", "seed000:H14", "seed000:Table 4-1",
              "seed000:Fig 4-3")

LOS = (("los_theta_x", "los_theta_y"),)
PALLET = (("pallet_a_theta_x", "pallet_a_theta_y"), ("pallet_b_theta_x", "pallet_b_theta_y"))
AXES = "xyz"
CREW_DIRECTION = (0.0, 1.0, 0.0)  # orbiter y at 0 deg look angle, as every seed 4 case
F_HI_HZ = 50.0
#: The +-1 arcsec search keeps this fraction of a stiffness factor clear of unstable bands.
UNSTABLE_BAND_GAP = 1e-3
CONSTANTS = ("the neutral stiffness depends strongly on the gyro, torquer and CMG dynamics the "
             "OCR lost (ref. 11.1, App. B item 5); ours are the calibrated constants, fitted to "
             "the rigid results and to four neutral rows of this table together (study "
             "'calibration'; the leverage of each constant is in the table 'constants')")
FP_BUDGET = ("our rigid 1 Hz pallet error is about 0.06 arcsec (H10 deviates: 0.31 Hz meets 1 "
             "arcsec), so flexibility gets almost the whole budget")


@dataclass(frozen=True)
class Row:
    """One Table 4-1 entry: the loop, what is required and the seed's answer.

    ``seed_hz`` (Hz), ``seed_k`` (N*m/rad) and ``seed_K`` (N/m per isolator,
    FP only) are the seed's values; ``j_eff`` (kg*m^2) the inertia of the
    seed's eq 11/12 that links them. ``requirement`` is "neutral" or
    "pointing" (+-1 arcsec peak on ``outputs``).
    """

    key: str
    system: str
    plant: str
    term: str
    bandwidth_hz: float
    placement: tuple[tuple[str, str], ...]
    column: str
    requirement: str
    seed_hz: float
    seed_k: float
    j_eff: float
    source: str
    reason: str
    seed_K: float = math.nan
    outputs: tuple = LOS
    overrides: tuple[tuple[str, str], ...] = ()


ROWS = (
    Row("iog-gimbal", "IOG", "iog", "interface_56", 2.0, (("sensor_body", "gimbal"),),
        "sensors and actuators on rigid structure", "neutral", 7.967, 1.291e7, 5151.0,
        "H12, L3362-3369", CONSTANTS),
    Row("iog-telescope", "IOG", "iog", "interface_56", 2.0, (("sensor_body", "telescope"),),
        "interface between sensors and actuators", "neutral", 2.846, 1.647e6, 5151.0,
        "H12, L3371-3386", CONSTANTS + "; also the assumed r2/r3/r4 split (ref. 11.3)"),
    Row("sepb-gimbal", "SEPB", "sepb", "interface_56", 1.0, (("sensor_body", "gimbal"),),
        "sensors and actuators on rigid structure", "neutral", 0.5, 2.499e4, 2532.0,
        "H13, L3401-3411", "no sensor or actuator constants in the table 'constants' move it "
        "towards the seed; it rests on SEPB geometry the OCR leaves ambiguous (r1 and RE40 "
        "2 m or 0.2 m, ref. 4.2)"),
    Row("sepb-telescope", "SEPB", "sepb", "interface_56", 1.0,
        (("sensor_body", "telescope"),), "interface between sensors and actuators", "neutral",
        6.0, 3.599e6, 2532.0, "H13, L3413-3416", CONSTANTS),
    Row("sepb-gimbal-1arcsec", "SEPB", "sepb", "interface_56", 1.0,
        (("sensor_body", "gimbal"),), "+-1 arcsec peak", "pointing", 3.0, 8.996e5, 2532.0,
        "H13, L3411", "the Table 2-2 SEPB has no crew-motion error at all (CM at the gimbal "
        "point); the CM offset that makes one is ours (see the notes); " + CONSTANTS),
    Row("fp-case2", "Floated Pallet", "fp", "interface_23", 1.0,
        (("sensor_body", "pallet_b"), ("actuator", "cmg2")),
        "interface between sensors and actuators", "neutral", 8.0, 1.173e8, 46441.0,
        "H14, L3441-3444", CONSTANTS, seed_K=2.313e6, outputs=PALLET),
    Row("fp-case1-1arcsec", "Floated Pallet", "fp", "interface_23", 1.0,
        (("sensor_body", "pallet_b"), ("actuator", "cmg3")), "+-1 arcsec peak", "pointing",
        4.0, 2.93e7, 46441.0, "H14, L3436-3439", FP_BUDGET, seed_K=5.784e5, outputs=PALLET),
    Row("fp-case3-1arcsec", "Floated Pallet", "fp", "interface_23", 1.0,
        (("sensor_body", "pallet_a"), ("actuator", "cmg2")), "+-1 arcsec peak", "pointing",
        0.5, 4.58e5, 46441.0, "H14, L3446-3448", FP_BUDGET, seed_K=9.04e3, outputs=PALLET),
)
ROW = {r.key: r for r in ROWS}


@dataclass(frozen=True)
class Setup:
    """A row's plant, loop and stiffness family; ``f_ref`` is the interface frequency at p = 1."""

    row: Row
    model: object
    loop: object
    n_free: int
    family: object
    params: object
    f_ref: float

    def factor(self, f_hz: float) -> float:
        """Stiffness factor p of our interface frequency ``f_hz`` (Hz)."""
        return (f_hz / self.f_ref) ** 2

    def frequency(self, p: float) -> float:
        """Our interface frequency (Hz) at stiffness factor ``p``."""
        return self.f_ref * math.sqrt(p)

    def closed(self, p: float):
        return close_loop(self.model.scaled(self.row.term, p).to_statespace(), self.loop)

    def peak_arcsec(self, p: float, sa: SensorActuator) -> float:
        """Peak crew-motion error (arcsec) over the row's outputs; inf when unstable."""
        from arcsec.design.timeresponse import simulate_profile

        if self.family.abscissa(p) >= 0:
            return math.inf
        closed = self.closed(p)
        r = simulate_profile(closed, sa.profile(CREW_DIRECTION), 30.0, 0.005, CREW_INPUTS)
        names = list(closed.output_labels)
        return max(float(np.max(np.linalg.norm(r.y[:, [names.index(o) for o in pair]], axis=1)))
                   for pair in self.row.outputs) * ARCSEC_PER_RAD

    def stiffness(self, p: float, axis: int) -> float:
        """Rotational stiffness (N*m/rad) of ``axis`` at factor ``p``."""
        return p * self.params[f"{self.row.term}.k_per_hz2"][axis] * self.f_ref**2

    def translational(self, p: float) -> float:
        """Translational stiffness per isolator (N/m) at ``p`` (interfaces that have one)."""
        return p * self.params[f"{self.row.term}.K_per_hz2"][1] * self.f_ref**2


def setup(row: Row, sa: SensorActuator, bandwidth_hz: float | None = None,
          overrides: dict[str, str] | None = None,
          plant_overrides: dict[str, str] | None = None) -> Setup:
    """Build the row's plant, loop and stiffness family.

    ``overrides`` change plant and controller design alike; ``plant_overrides``
    only the plant (a model error the gains do not know about).
    """
    ov = dict(row.overrides) | (overrides or {})
    params = _params(row.plant, tuple(sorted(ov.items())))
    model = _model(row.plant, tuple(sorted((ov | (plant_overrides or {})).items())))
    make = pallet_loop if row.plant == "fp" else gimbal_loop
    loop = make(params, bandwidth_hz or row.bandwidth_hz, sa, **dict(row.placement))
    n_free = free_eigenvalue_count(model.to_statespace(), loop)
    family = family_from_model(model, row.term,
                               lambda m: closed_loop_matrices(m.to_statespace(), loop)[0], n_free)
    return Setup(row, model, loop, n_free, family, params,
                 params[f"{row.term}.f_rotational"])


@functools.lru_cache(maxsize=64)
def _params(plant: str, overrides: tuple[tuple[str, str], ...]):
    return plant_params(plant, overrides=dict(overrides))


@functools.lru_cache(maxsize=64)
def _model(plant: str, overrides: tuple[tuple[str, str], ...]):
    return build_plant(plant, overrides=dict(overrides))


def axis_terms(s: Setup) -> tuple[np.ndarray, ...]:
    """Stiffness matrix of each rotational axis of the interface at the reference (p = 1)."""
    return _axis_terms(s.row.plant, s.row.term, tuple(sorted(s.row.overrides)))


@functools.lru_cache(maxsize=16)
def _axis_terms(plant: str, term: str, overrides: tuple[tuple[str, str], ...]):
    key = f"{term}.k_per_hz2"
    base_model = _model(plant, overrides)
    base = _params(plant, overrides)[key]
    out = []
    for i in range(3):
        k = base.copy()
        k[i] *= 2.0
        bumped = _model(plant, tuple(sorted(dict(overrides, **{
            key: f"[{k[0]}, {k[1]}, {k[2]}] N*m/rad/Hz^2"}).items())))
        out.append(bumped.K_terms[term] - base_model.K_terms[term])
    return tuple(out)


def governing_axis(s: Setup, p: float, crossing_hz: float) -> int:
    """Axis whose interface spring holds most strain energy in the eigenvector crossing at ``p``."""
    lam, vecs = np.linalg.eig(s.family.matrix(p))
    k = int(np.argmin(np.abs(lam - 2j * np.pi * crossing_hz)))
    q = vecs[:len(s.model.coords), k]
    energy = [float(np.real(np.conj(q) @ K @ q)) for K in axis_terms(s)]
    return int(np.argmax(energy))


def cantilever_inertia(s: Setup, axis: int) -> float:
    """Our eq 11 inertia (kg*m^2): interface body about the interface point, about ``axis``."""
    if s.row.plant == "fp":
        return float(s.params["inertia.J3"][axis])
    r = s.params["geometry.r4"]
    return float(s.params["inertia.J6"][axis] + s.params["mass.m6"] * (r @ r - r[axis] ** 2))


@dataclass(frozen=True)
class Answer:
    """Our answer for a row: factor p, governing axis and what the table reports."""

    factor: float
    axis: int
    crossing_hz: float
    unstable_hz: tuple[tuple[float, float], ...]
    evaluations: int
    crossings_hz: tuple[float, ...] = ()


def neutral_answer(s: Setup) -> Answer:
    """Neutral-stability factor over our interface frequencies ``[f_bw/20, 50 Hz]``."""
    lo, hi = s.factor(s.row.bandwidth_hz / 20), s.factor(F_HI_HZ)
    ns = neutral_stiffness(s.family, lo, hi)
    axis = 1
    if s.row.plant != "fp" and ns.required and math.isfinite(ns.factor):
        axis = governing_axis(s, ns.factor, ns.crossing_hz)
    unstable = tuple((s.frequency(a), s.frequency(b)) for a, b in ns.unstable)
    return Answer(ns.factor, axis, ns.crossing_hz, unstable, ns.evaluations,
                  tuple(c.freq_hz for c in ns.crossings))


def pointing_answer(s: Setup, sa: SensorActuator, hi_hz: float,
                    rtol: float = 1e-3) -> tuple[Answer, object]:
    """Least factor meeting +-1 arcsec over ``[f_bw/20, hi_hz]``, by sweep and bisection.

    The search runs in one stable range of interface stiffness (see
    :func:`pointing_segment`); any unstable bands are kept in the answer.
    """
    lo, hi, unstable = pointing_segment(s, sa, hi_hz)
    res = sweep_and_bisect(lambda p: s.peak_arcsec(p, sa), 1.0, lo, hi, n_grid=8, rtol=rtol)
    bands = tuple((s.frequency(a), s.frequency(b)) for a, b in unstable)
    return Answer(res.value, 1, math.nan, bands, res.evaluations), res


def pointing_segment(s: Setup, sa: SensorActuator, hi_hz: float) -> tuple[float, float, tuple]:
    """``(lo, hi, unstable)`` factors: the stable stiffness range the +-1 arcsec search uses.

    Unstable bands of the closed loop (neutral-stability crossings) split
    ``[f_bw/20, hi_hz]`` into stable ranges. The search uses the softest range
    whose stiff end meets +-1 arcsec (the requirement then holds from the
    answer up to the next unstable band, which the answer reports); the
    stiffest range when none does.
    """
    lo, hi = s.factor(s.row.bandwidth_hz / 20), s.factor(hi_hz)
    unstable = neutral_stiffness(s.family, lo, hi).unstable
    edges = [lo] + [x for a, b in unstable for x in (a * (1 - UNSTABLE_BAND_GAP),
                                                     b * (1 + UNSTABLE_BAND_GAP))] + [hi]
    ranges = [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if a < b]
    for a, b in ranges:
        if s.peak_arcsec(b, sa) <= 1.0:
            return a, b, unstable
    return (*ranges[-1], unstable) if ranges else (lo, hi, unstable)


def sepb_offset_for(fraction: float, sa: SensorActuator) -> float:
    """Telescope CM offset (cm) giving ``fraction`` of 1 arcsec on the nominal 1 Hz SEPB.

    The rigid-structure error is proportional to the offset (Fig 3-8 study), so
    one simulation at 1 cm fixes the slope.
    """
    s = setup(ROW["sepb-gimbal-1arcsec"], sa, overrides={"geometry.r4": "[0, 0, 1] cm"})
    return fraction / s.peak_arcsec(1.0, sa)


@dataclass(frozen=True)
class Config:
    sepb_offset_fraction: float = 0.5
    pointing_hi_hz: float = 10.0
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
    result.notes.append(
        "FP 8 Hz: only 1.173e8 N*m/rad (= J3y (2 pi 8)^2) agrees with both the 8 Hz and the "
        f"2.313e6 N/m of the same case; 1.44e8 (text) implies {implied[1.44e8]:.2f} Hz and "
        f"1.73e8 (Table 4-1) {implied[1.73e8]:.2f} Hz, so 1.73 is an OCR or typing slip for "
        "1.173, and 1.173e8 is the calibration target.")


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


def table_4_1_residuals(sa: SensorActuator, rows=ROWS) -> dict[str, float]:
    """``log(ours / seed)`` of the neutral-stability stiffness of each Table 4-1 row.

    For the calibration study: a candidate set of sensor/actuator constants in,
    one residual per neutral row out (the +-1 arcsec rows need simulations and
    also the crew amplitude; they are left out).
    """
    out = {}
    for row in rows:
        if row.requirement == "neutral":
            s = setup(row, sa)
            a = neutral_answer(s)
            out[row.key] = math.log(s.stiffness(a.factor, a.axis) / row.seed_k)
    return out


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
    result.notes.append("FP case 3 translational stiffness: the seed's 3.6e4 N/m is m3 (2 pi "
                        "0.5)^2, the total; the table compares the per-isolator 9.04e3 N/m.")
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
