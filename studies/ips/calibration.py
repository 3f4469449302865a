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
that the file holds them and ``arcsec calibrate --write`` rewrites it. The targets,
residuals and solver are in :mod:`arcsec.studies.ips.calibration_fit` (shared with
the ``calibration-validation`` study).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd
import scipy.optimize

from arcsec.plants.ips.loops import SensorActuator, calibrated
from arcsec.plants.registry import SHARED_PARAMS
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.ips.calibration_fit import (
    TABLE_4_1_FITTED,
    TABLE_4_1_REPORTED,
    TARGETS,
    fit_constants,
    frequency_log_ratios,
)
from arcsec.studies.ips.interface_rows import ROW

NAME = "calibration"
TITLE = "Calibration of the lost crew-force amplitude and sensor/actuator dynamics"
REPRODUCES = ("seed000:H1", "seed000:H2", "seed000:H3", "seed000:H9", "seed000:H10")


@dataclass(frozen=True)
class Config:
    max_evaluations: int = 40


def fit(config: Config) -> tuple[SensorActuator, dict[str, float], scipy.optimize.OptimizeResult]:
    """Fit the sensor/actuator constants and B; return them, per-newton peaks and the solver."""
    return fit_constants(config.max_evaluations)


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
    for key, log_ratio in frequency_log_ratios(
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
