"""Study: the six-body IOG at 90 deg look angle with nominal suspension (seed 000 H8).

The seed saw a slow instability (small positive real parts, visible only after
10-15 s) in the six-body simulation at 90 deg, and found that more suspension
damping did not cure it there, unlike in the two-body model (L2821-2826, L3139).
This study computes the closed-loop roots of the six-body model with the
calibrated sensor and actuator dynamics (gyros on the telescope, 2 Hz), for
the nominal and for 1.5x and 2x suspension damping, and the time history of
the line-of-sight error to see when any growth shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.design.constants import ARCSEC_PER_RAD
from arcsec.design.loops import free_eigenvalue_count
from arcsec.design.lti import flexible_eigenvalues
from arcsec.plants.ips.loops import CREW_INPUTS, calibrated, crew_direction, gimbal_loop
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)

NAME = "iog-six-body-90"
TITLE = "Six-body IOG stability at 90 deg look angle, nominal suspension (H8)"
REPRODUCES = ("seed000:H8",)


@dataclass(frozen=True)
class Config:
    look_angle_deg: float = 90.0
    bandwidth_hz: float = 2.0
    damping_factors: tuple[float, ...] = (1.0, 1.5, 2.0)
    t_end_s: float = 60.0


def _case(look_angle_deg: float, bandwidth_hz: float, damping_factor: float, sa):
    from arcsec.design.loops import close_loop

    d = plant_params("iog")["suspension_34.D"] * damping_factor
    ov = {"pointing.look_angle": f"{look_angle_deg} deg",
          "suspension_34.D": f"[{d[0]}, {d[1]}, {d[2]}] N*s/m"}
    p = plant_params("iog", overrides=ov)
    plant = build_plant("iog", overrides=ov).to_statespace()
    loop = gimbal_loop(p, bandwidth_hz, sa)
    closed = close_loop(plant, loop)
    lam = flexible_eigenvalues(np.linalg.eigvals(closed.A), free_eigenvalue_count(plant, loop),
                               closed.A)
    return closed, lam


def run(config: Config) -> StudyResult:
    from arcsec.design.timeresponse import simulate_profile

    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    rows = []
    for df in config.damping_factors:
        closed, lam = _case(config.look_angle_deg, config.bandwidth_hz, df, sa)
        worst = lam[np.argmax(lam.real)]
        rows.append({"damping_factor": df, "max_re_per_s": worst.real,
                     "freq_hz": abs(worst.imag) / (2 * np.pi), "stable": worst.real < 0})
        if df == 1.0:
            r = simulate_profile(closed, sa.profile(crew_direction(config.look_angle_deg)),
                                 config.t_end_s, 0.01, CREW_INPUTS,
                                 outputs=("los_theta_x", "los_theta_y"))
            e = np.linalg.norm(r.y, axis=1) * ARCSEC_PER_RAD
            starts = range(0, math.ceil(config.t_end_s), 10)
            window = [e[(r.t >= t0) & (r.t < t0 + 10)].max() for t0 in starts]
            result.add_table("history", "Peak line-of-sight error (arcsec) per 10 s window "
                             "after the crew disturbance, nominal damping",
                             pd.DataFrame({"window_start_s": starts, "peak_arcsec": window}))
    table = pd.DataFrame(rows)
    result.add_table("roots", "Least-stable closed-loop root at 90 deg (1/s, Hz) against "
                     "suspension damping factor", table)
    if not (table.damping_factor == 1.0).any():
        return result
    nominal = table[table.damping_factor == 1.0].iloc[0]
    result.comparisons.append(SeedComparison(
        "H8 six-body 90 deg, nominal suspension: unstable (1 = yes)", 1.0,
        float(not nominal.stable), "-", 0.0, "L2821-2826",
        "" if not nominal.stable else "with the calibrated sensor and actuator dynamics the "
        "six-body loop is (barely) stable; the two-body model's unstable pair is damped by the "
        "coupling to the pallet and orbiter bodies, or by sensor dynamics the seed had",
        status=REPRODUCED if not nominal.stable else DEVIATES))
    return result
