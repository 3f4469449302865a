"""The Table 4-1 interface cases (seed 000 section 4) and how our model answers each.

Shared by the ``flex-table-4-1`` study, the calibration (which fits the lost
sensor and actuator constants to four neutral rows) and the co-design study.
A :class:`Row` is one seed entry: the IPS loop, the compliant interface, the
requirement and the seed's printed answer; :func:`setup` builds our plant,
loop and stiffness family for it, :func:`neutral_answer` and
:func:`pointing_answer` find our neutral-stability and +-1 arcsec interface
stiffness. Models are cached per plant, overrides and the ``--params``
replacement files in use.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.loops import close_loop, free_eigenvalue_count
from arcsec.design.stiffness import loop_family, neutral_stiffness, sweep_and_bisect
from arcsec.plants.ips.loops import CREW_INPUTS, SensorActuator, gimbal_loop, pallet_loop
from arcsec.plants.registry import build_plant, plant_params, replacement_key

#: Upper end (Hz) of the +-1 arcsec interface-frequency search.
POINTING_HI_HZ = 10.0
#: SEPB telescope CM offset for the +-1 arcsec row, as a fraction of the 1 arcsec offset.
SEPB_OFFSET_FRACTION = 0.5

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
    family = loop_family(model, row.term, loop, n_free)
    return Setup(row, model, loop, n_free, family, params,
                 params[f"{row.term}.f_rotational"])


def _params(plant: str, overrides: tuple[tuple[str, str], ...]):
    return _params_for(plant, overrides, replacement_key())


def _model(plant: str, overrides: tuple[tuple[str, str], ...]):
    return _model_for(plant, overrides, replacement_key())


@functools.lru_cache(maxsize=64)
def _params_for(plant: str, overrides: tuple[tuple[str, str], ...], files: tuple):
    return plant_params(plant, overrides=dict(overrides))


@functools.lru_cache(maxsize=64)
def _model_for(plant: str, overrides: tuple[tuple[str, str], ...], files: tuple):
    return build_plant(plant, overrides=dict(overrides))


def axis_terms(s: Setup) -> tuple[np.ndarray, ...]:
    """Stiffness matrix of each rotational axis of the interface at the reference (p = 1)."""
    return _axis_terms(s.row.plant, s.row.term, tuple(sorted(s.row.overrides)), replacement_key())


@functools.lru_cache(maxsize=16)
def _axis_terms(plant: str, term: str, overrides: tuple[tuple[str, str], ...], files: tuple):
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


def neutral_answer(s: Setup, complete: bool = True) -> Answer:
    """Neutral-stability factor over our interface frequencies ``[f_bw/20, 50 Hz]``.

    ``complete=False`` walks the grid down from 50 Hz only to the topmost crossing
    (:func:`design.stiffness.neutral_stiffness`): the same factor, crossing and axis,
    without the unstable bands and lower crossings.
    """
    lo, hi = s.factor(s.row.bandwidth_hz / 20), s.factor(F_HI_HZ)
    ns = neutral_stiffness(s.family, lo, hi, complete=complete)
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
            a = neutral_answer(s, complete=False)
            out[row.key] = math.log(s.stiffness(a.factor, a.axis) / row.seed_k)
    return out
