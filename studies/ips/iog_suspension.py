"""Study: IOG error against suspension stiffness, and the coincident-geometry check.

Seed 000 section 3.1.2 (second use of Fig 3-4, H3): at 65 deg and 2 Hz, softening
the suspension by about 20 brings the error to 0.5 arcsec. Stiffness is scaled
at constant damping ratio (damping by the square root of the factor).

Section 3.1.1 (first use of Fig 3-4, H6): with the hinge point, the suspension
centre of elasticity and the pedestal CM coincident (r1 = R_E40 = 0), the 0 deg
performance becomes about equal to the 90 deg performance; and ten times the
translational stiffness alone (isolator offsets reduced by sqrt(10) so the
rotational stiffness stays) leaves the 0 deg error unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.plants.ips.loops import calibrated, iog_peak_arcsec
from arcsec.plants.ips.suspension import suspension
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "iog-suspension"
TITLE = "IOG error against suspension stiffness; coincident hinge, CE and CM (Fig 3-4)"
REPRODUCES = ("seed000:H3", "seed000:H6", "seed000:Fig 3-4")

@dataclass(frozen=True)
class Config:
    bandwidth_hz: float = 2.0
    factors: tuple[float, ...] = (0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)
    look_angles_deg: tuple[float, ...] = (0.0, 30.0, 65.0)


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    f = config.bandwidth_hz
    rows = [{"stiffness_factor": k, "look_angle_deg": la,
             "peak_arcsec": iog_peak_arcsec(la, f, sa, suspension(k))}
            for k in progress(config.factors, "stiffness") for la in config.look_angles_deg]
    table = pd.DataFrame(rows)
    result.add_table("stiffness", f"Peak error (arcsec) against suspension stiffness factor "
                     f"(x Table 2-1, constant damping ratio), {f:g} Hz loop", table)
    curves = {f"{la:g} deg": list(table[table.look_angle_deg == la].peak_arcsec)
              for la in config.look_angles_deg}
    result.figures["stiffness"] = sweep_figure(
        config.factors, curves, "suspension stiffness factor", "peak LOS error (arcsec)",
        "IOG error vs suspension stiffness (Fig 3-4)", seed_points=[(0.05, 0.5, "seed H3")])
    result.figures["stiffness"].axes[0].set_xscale("log")

    h3 = iog_peak_arcsec(65.0, f, sa, suspension(0.05))
    result.comparisons.append(SeedComparison.judged(
        "H3 IOG 65 deg, 2 Hz, stiffness x1/20", 0.5, h3, "arcsec", 0.15, "L2785-2795",
        "softening helps less in our model than in the seed's; the 65 deg error itself is "
        "1.65x the seed's (see iog-look-angle)"))

    coincident = {"geometry.r1": "[0, 0, 0] m", "geometry.RE40": "[0, 0, 0] m"}
    e0, e90 = (iog_peak_arcsec(la, f, sa, coincident) for la in (0.0, 90.0))
    n0, n90 = (iog_peak_arcsec(la, f, sa) for la in (0.0, 90.0))
    stiff10 = iog_peak_arcsec(0.0, f, sa, suspension(10.0, np.sqrt(10.0)))
    result.add_table("h6", "Coincident hinge, centre of elasticity and pedestal CM; x10 "
                     "translational stiffness alone (peak error, arcsec)", pd.DataFrame([
                         {"case": "nominal geometry", "err_0deg": n0, "err_90deg": n90},
                         {"case": "hinge = CE = pedestal CM", "err_0deg": e0, "err_90deg": e90},
                         {"case": "x10 translational stiffness", "err_0deg": stiff10,
                          "err_90deg": np.nan}]))
    result.comparisons.append(SeedComparison.judged(
        "H6 coincident geometry: error(0 deg)/error(90 deg)", 1.0, e0 / e90, "-", 0.25,
        "L2751-2756",
        "with the offsets removed the 0 deg error rises towards the 90 deg error but does not "
        "reach it; our 90 deg case uses the z force of L2674"))
    result.comparisons.append(SeedComparison.judged(
        "H6 x10 translational stiffness: error(0 deg) / nominal", 1.0, stiff10 / n0, "-", 0.10,
        "L2758-2770", "the 0 deg error does change in our model"))
    return result
