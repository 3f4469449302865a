"""Study: calibrate the values the OCR lost (crew-force amplitude, sensor, actuator).

Targets (seed 000, rigid structure, crew force on the orbiter at R11):

* H1  IOG, 0 deg look angle, 2 Hz loop, nominal suspension: 1 arcsec peak;
* H2  IOG, 65 deg, 2 Hz: about 9 arcsec;
* H3  IOG, 65 deg, 2 Hz, suspension 1/20 as stiff: 0.5 arcsec;
* H9  SEPB, telescope CM 3.2 cm from the gimbal point at 1 Hz and 8.9 cm at 2 Hz: 1 arcsec;
* H10 Floated Pallet, 1 Hz loop: 1 arcsec;
* Table 4-1 (H12-H14): the interface stiffness for neutral stability of the
  IOG with gimbal and with telescope gyros (2 Hz), the SEPB with telescope
  gyros (1 Hz) and the Floated Pallet case 2 (1 Hz).

Method. The response is linear in the crew amplitude B, so B is fixed exactly
by H1. The gyro natural frequency, the gimbal-torquer corner and the CMG
natural frequency (damping ratios fixed at 0.7) are then fitted by bounded
least squares (scipy ``least_squares``) to two kinds of residual with equal
weight: the log-ratios of the other rigid targets to H1, and the log-ratios
of our neutral-stability interface frequency (the square root of the
stiffness ratio) to the seed's Table 4-1 value. The rigid ratios depend on
geometry more than on these constants; the neutral stiffness depends on them
strongly (slower sensors and actuators lower it), so Table 4-1 is what fixes
them. Bounds: gyro 5-50 Hz, torquer 5-100 Hz, CMG 2-20 Hz, the range of
1970s rate gyros, direct-drive torquers and Skylab-class CMGs. The SEPB
gimbal-gyro row of Table 4-1 is reported but not fitted: its neutral
stiffness jumps between two instability branches (about 0.12 and 180-420
times the seed) as the constants move, so no constant in range brings it
near the seed and it would make the fit discontinuous.

The crew-force direction for look angle phi is ``(0, cos phi, sin phi)`` in
orbiter axes: along y at 0 deg and along z at 90 deg, as the seed applies it
(L2672-2674); the seed does not say what it used in between. The telescope CM
offset of the SEPB is ``r4`` along the optical axis. The Floated Pallet loop
senses and actuates on body 2 with gains on J2 + J3 (ref. 11.5).

The fitted values live in ``plants/params/calibration.toml``; the study checks
that the file holds them and ``arcsec calibrate --write`` rewrites it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.optimize

from arcsec.plants.ips.loops import (
    SensorActuator,
    calibrated,
    closed_ips,
    crew_direction,
    peak_los_arcsec,
)
from arcsec.plants.registry import SHARED_PARAMS
from arcsec.studies import calibration_targets
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.ips.interface_rows import ROW, table_4_1_residuals

NAME = "calibration"
TITLE = "Calibration of the lost crew-force amplitude and sensor/actuator dynamics"
REPRODUCES = ("seed000:H1", "seed000:H2", "seed000:H3", "seed000:H9", "seed000:H10")

SOFT_SUSPENSION = {"suspension_34.K": "[125, 125, 125] N/m",
                   "suspension_34.D": "[59.93, 59.93, 59.93] N*s/m"}
BOUNDS_HZ = {"gyro_hz": (5.0, 50.0), "torquer_hz": (5.0, 100.0), "cmg_hz": (2.0, 20.0)}


@dataclass(frozen=True)
class Target:
    """One seed result used as a calibration target: a case and its peak error (arcsec)."""

    item: str
    plant: str
    overrides: tuple[tuple[str, str], ...]
    bandwidth_hz: float
    look_angle_deg: float
    seed_arcsec: float
    source: str
    placement: tuple[tuple[str, str], ...] = ()

    def peak_per_newton(self, sa: SensorActuator) -> float:
        unit = dataclasses.replace(sa, crew_amplitude_n=1.0)
        closed = closed_ips(self.plant, dict(self.overrides), self.bandwidth_hz, unit,
                            **dict(self.placement))
        return peak_los_arcsec(closed, unit.profile(crew_direction(self.look_angle_deg)))


TARGETS = (
    Target("H1", "iog", (("pointing.look_angle", "0 deg"),), 2.0, 0.0, 1.0, "L2671-2674"),
    Target("H2", "iog", (("pointing.look_angle", "65 deg"),), 2.0, 65.0, 9.0, "L2776-2777"),
    Target("H3", "iog", (("pointing.look_angle", "65 deg"), *SOFT_SUSPENSION.items()), 2.0,
           65.0, 0.5, "L2785-2795"),
    Target("H9 (1 Hz, 3.2 cm)", "sepb", (("geometry.r4", "[0, 0, 3.2] cm"),), 1.0, 0.0, 1.0,
           "L3143"),
    Target("H9 (2 Hz, 8.9 cm)", "sepb", (("geometry.r4", "[0, 0, 8.9] cm"),), 2.0, 0.0, 1.0,
           "L3143"),
    Target("H10", "fp", (), 1.0, 0.0, 1.0, "L3148-3152",
           (("sensor_body", "pallet_a"), ("actuator", "cmg2"))),
)


#: Table 4-1 neutral-stability rows fitted (see the module docstring for the SEPB gimbal row).
TABLE_4_1_FITTED = calibration_targets.TABLE_4_1
if tuple(t.item for t in TARGETS) != calibration_targets.RIGID:
    raise ImportError("calibration TARGETS and arcsec.studies.calibration_targets.RIGID differ")
TABLE_4_1_REPORTED = ("sepb-gimbal",)


@dataclass(frozen=True)
class Config:
    max_evaluations: int = 40


def _with(sa: SensorActuator, x: np.ndarray) -> SensorActuator:
    return dataclasses.replace(sa, **dict(zip(BOUNDS_HZ, np.exp(x).tolist(), strict=True)))


def _frequency_log_ratios(sa: SensorActuator, keys) -> dict[str, float]:
    """``log(f_ours / f_seed)`` of the neutral interface frequency of Table 4-1 rows."""
    return {k: 0.5 * v for k, v in table_4_1_residuals(sa, [ROW[k] for k in keys]).items()}


def fit(config: Config) -> tuple[SensorActuator, dict[str, float], scipy.optimize.OptimizeResult]:
    """Fit the sensor/actuator constants and B; return them, per-newton peaks and the solver."""
    start = calibrated()

    def residuals(x):
        sa = _with(start, x)
        peaks = [t.peak_per_newton(sa) for t in TARGETS]
        rigid = [math.log(p / peaks[0]) - math.log(t.seed_arcsec / TARGETS[0].seed_arcsec)
                 for p, t in zip(peaks[1:], TARGETS[1:], strict=True)]
        return rigid + list(_frequency_log_ratios(sa, TABLE_4_1_FITTED).values())

    lo, hi = zip(*BOUNDS_HZ.values(), strict=True)
    x0 = np.log([getattr(start, k) for k in BOUNDS_HZ])
    sol = scipy.optimize.least_squares(residuals, x0, bounds=(np.log(lo), np.log(hi)),
                                       max_nfev=config.max_evaluations, diff_step=0.05)
    sa = _with(start, sol.x)
    peaks = {t.item: t.peak_per_newton(sa) for t in TARGETS}
    amplitude = TARGETS[0].seed_arcsec / peaks["H1"]
    return dataclasses.replace(sa, crew_amplitude_n=amplitude), peaks, sol


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa, peaks, sol = fit(config)
    rows = []
    for t in TARGETS:
        ours = peaks[t.item] * sa.crew_amplitude_n
        rows.append({"target": t.item, "plant": t.plant, "bandwidth_hz": t.bandwidth_hz,
                     "seed_arcsec": t.seed_arcsec, "ours_arcsec": ours,
                     "ratio": ours / t.seed_arcsec})
        result.comparisons.append(SeedComparison.judged(
            f"{t.item} peak crew-motion error", t.seed_arcsec, ours, "arcsec", 0.15, t.source,
            "calibration residual: the sensor/actuator constants barely move this ratio; it is "
            "set by geometry the OCR lost (lever arms, force direction, FP gain inertia)"))
    result.add_table("targets", "Calibration targets: seed and calibrated peak errors (arcsec)",
                     pd.DataFrame(rows))
    flex_rows = []
    for key, log_ratio in _frequency_log_ratios(
            sa, TABLE_4_1_FITTED + TABLE_4_1_REPORTED).items():
        row = ROW[key]
        ratio = math.exp(log_ratio)
        flex_rows.append({"row": key, "fitted": key in TABLE_4_1_FITTED,
                          "seed_hz": row.seed_hz, "ours_hz": row.seed_hz * ratio,
                          "frequency_ratio": ratio, "stiffness_ratio": ratio ** 2})
        result.comparisons.append(SeedComparison.judged(
            f"{key} neutral interface frequency (calibration target)", row.seed_hz,
            row.seed_hz * ratio, "Hz", 0.15, row.source,
            "calibration residual: " + ("one set of gyro, torquer and CMG constants cannot "
                                        "match every Table 4-1 row (least-squares compromise)"
                                        if key in TABLE_4_1_FITTED else
                                        "not fitted: " + row.reason)))
    result.add_table("table_4_1_targets", "Table 4-1 neutral-stability targets: seed and "
                     "calibrated interface frequency (Hz, eq 11/12) and the ratios ours/seed",
                     pd.DataFrame(flex_rows))
    fitted = {"crew amplitude B (N)": sa.crew_amplitude_n, "gyro frequency (Hz)": sa.gyro_hz,
              "torquer corner (Hz)": sa.torquer_hz, "CMG frequency (Hz)": sa.cmg_hz}
    file_values = calibrated()
    result.add_table("fitted", "Fitted constants and the values in calibration.toml (N, Hz)",
                     pd.DataFrame({"constant": list(fitted), "fitted": list(fitted.values()),
                                   "file": [file_values.crew_amplitude_n, file_values.gyro_hz,
                                            file_values.torquer_hz, file_values.cmg_hz]}))
    result.notes.append(f"least_squares: {sol.nfev} evaluations, cost {sol.cost:.4g}, "
                        f"status {sol.status} ({sol.message})")
    result.notes.append(__doc__.split("Method.")[1].strip().split("\n\n")[0])
    return result


def write_calibration_file(sa: SensorActuator) -> str:
    """Rewrite the fitted values in calibration.toml (keeps every other line)."""
    path = SHARED_PARAMS["calibration"]
    lines = path.read_text().splitlines()
    values = {"[gyro]": ("freq", f"{sa.gyro_hz:.9g} Hz"),
              "[torquer]": ("freq", f"{sa.torquer_hz:.9g} Hz"),
              "[cmg]": ("freq", f"{sa.cmg_hz:.9g} Hz"),
              "[crew]": ("amplitude", f"{sa.crew_amplitude_n:.9g} N")}
    section = None
    for i, line in enumerate(lines):
        if line.startswith("["):
            section = line.strip()
        elif section in values and line.startswith(values[section][0] + " ="):
            key, text = values[section]
            head, _, tail = line.partition('value = "')
            lines[i] = head + 'value = "' + text + '"' + tail.partition('"')[2]
    new = "\n".join(lines) + "\n"
    from arcsec.studies.framework.io import atomic_write

    atomic_write(path, new.encode())
    return str(path)
