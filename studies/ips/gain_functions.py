"""Study: the generalised gain functions of Table 2-4 and the seed's bandwidth (H11)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.design.gains import bandwidth_hz
from arcsec.plants.ips.gains import table_gains
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict

NAME = "gain-functions"
TITLE = "Gain functions K_R = 4.74 J f, K_P = 8.41 J f^2, K_I = 6.64 J f^3 (Table 2-4)"
REPRODUCES = ("seed000:H11", "seed000:Table 2-4", "seed000:Table 2-5")
#: The loop bandwidth of the Table 2-5 gains (Hz): they are compared only at it.
TABLE_2_5_BANDWIDTH_HZ = 2.0


@dataclass(frozen=True)
class Config:
    bandwidth_hz: float = 2.0


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    f = config.bandwidth_hz
    ratio = bandwidth_hz(1.0, table_gains(1.0, 1.0))
    result.comparisons.append(SeedComparison(
        "H11: -3 dB point of T_C/T_D / f", 1.0004, ratio, "-", 5e-5,
        "Table 2-4 (L2533-2541); 1.0004 is the reference's check"))
    p = plant_params("iog-slewing")
    rows = []
    for axis, i in zip("xyz", range(3), strict=True):
        J = p["inertia.J3"][i]
        g = table_gains(J, f)
        for name, seed, ours in (("K_R", p["control.K_R"][i], g.K_R),
                                 ("K_P", p["control.K_P"][i], g.K_P),
                                 ("K_I", p["control.K_I"][i], g.K_I)):
            rows.append({"axis": axis, "gain": name, "J_kgm2": J, "table_2_5": seed,
                         "table_2_4": ours, "rel_dev": ours / seed - 1})
            if f == TABLE_2_5_BANDWIDTH_HZ:
                result.comparisons.append(SeedComparison(
                    f"Table 2-5 {name}{axis} (baseline, {f:g} Hz)", seed, ours, "SI", 3e-3,
                    "Table 2-5 (L2585-2663)"))
    result.add_table("table_2_5", f"Table 2-5 IOG gains ({TABLE_2_5_BANDWIDTH_HZ:g} Hz) against "
                     f"the Table 2-4 functions at {f:g} Hz (J = J5 + J6, SI units: N m s/rad, "
                     "N m/rad, N m/(rad s))", pd.DataFrame(rows))
    if f != TABLE_2_5_BANDWIDTH_HZ:
        result.notes.append(f"At {f:g} Hz the gains are not compared with Table 2-5, which "
                            f"lists them for {TABLE_2_5_BANDWIDTH_HZ:g} Hz.")
    g = table_gains(1.0, 1.0)
    poles = np.roots([1.0, g.K_R, g.K_P, g.K_I])
    result.add_table("poles", "Rigid-axis closed-loop poles per Hz of bandwidth "
                     "(ideal sensor and actuator), rad/s", pd.DataFrame(
                         {"re": poles.real, "im": poles.imag}).sort_values("re"))
    result.notes.append("The rate-gain line of Table 2-4 is lost in the OCR; 4.74 is "
                        "back-solved from every tabulated gain (reference 4.4).")
    return result
