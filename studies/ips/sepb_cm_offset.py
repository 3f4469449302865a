"""Study: SEPB error against telescope CM offset from the gimbal point (Fig 3-8, H9).

The SEPB is hard-mounted; isolation comes from a small CM offset. The offset is
taken along the optical axis (``r4``). The seed (L3143): 3.2 cm at 1 Hz and
8.9 cm at 2 Hz give 1 arcsec peak, so it recommends 1 Hz with <= 3.2 cm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.plants.ips.loops import calibrated, nominal_margins, sepb_peak_arcsec
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "sepb-cm-offset"
TITLE = "SEPB error against telescope CM offset, 1 and 2 Hz loops (Fig 3-8)"
REPRODUCES = ("seed000:H9", "seed000:Fig 3-8")
SEED_OFFSETS_CM = {1.0: 3.2, 2.0: 8.9}


@dataclass(frozen=True)
class Config:
    offsets_cm: tuple[float, ...] = (0.5, 1.0, 2.0, 3.2, 5.0, 8.9, 12.0)
    bandwidths_hz: tuple[float, ...] = (1.0, 2.0)


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    rows = [{"offset_cm": x, "bandwidth_hz": f, "peak_arcsec": sepb_peak_arcsec(x, f, sa)}
            for x in progress(config.offsets_cm, "offsets") for f in config.bandwidths_hz]
    table = pd.DataFrame(rows)
    result.add_table("offset", "Peak error (arcsec) against telescope CM offset (cm) and "
                     "loop bandwidth (Hz)", table)
    result.figures["offset"] = sweep_figure(
        config.offsets_cm, {f"{f:g} Hz": list(table[table.bandwidth_hz == f].peak_arcsec)
                            for f in config.bandwidths_hz},
        "CM offset (cm)", "peak LOS error (arcsec)", "SEPB error vs CM offset (Fig 3-8)",
        seed_points=[(3.2, 1.0, "seed 1 Hz"), (8.9, 1.0, "seed 2 Hz")])
    fits = []
    for f in config.bandwidths_hz:
        col = table[table.bandwidth_hz == f]
        slope = np.polyfit(col.offset_cm, col.peak_arcsec, 1)
        residual = np.max(np.abs(np.polyval(slope, col.offset_cm) - col.peak_arcsec))
        one = (1.0 - slope[1]) / slope[0]
        fits.append({"bandwidth_hz": f, "arcsec_per_cm": slope[0], "intercept_arcsec": slope[1],
                     "max_fit_residual_arcsec": residual, "offset_for_1arcsec_cm": one})
        if f in SEED_OFFSETS_CM:
            seed = SEED_OFFSETS_CM[f]
            result.comparisons.append(SeedComparison.judged(
                f"H9 CM offset for 1 arcsec at {f:g} Hz", seed, one, "cm", 0.15, "L3143",
                "with B set by the IOG (H1), the SEPB is more sensitive to CM offset than the "
                "seed found; the ratio of the two offsets is checked separately"))
    fit = pd.DataFrame(fits)
    result.add_table("linear_fit", "Error is proportional to offset: linear fit per bandwidth "
                     "(arcsec/cm, arcsec, cm)", fit)
    if set(SEED_OFFSETS_CM) <= set(fit.bandwidth_hz):
        ratio = float(fit.set_index("bandwidth_hz").offset_for_1arcsec_cm[2.0]
                      / fit.set_index("bandwidth_hz").offset_for_1arcsec_cm[1.0])
        result.comparisons.append(SeedComparison.judged(
            "H9 offset ratio 2 Hz / 1 Hz", 8.9 / 3.2, ratio, "-", 0.15, "L3143",
            "the bandwidth dependence of the SEPB error differs from the seed's"))
    result.add_table("margins", "Margins of the 1 Hz design with a 3.2 cm offset, loop broken "
                     "at each torquer (dB, deg, s)",
                     nominal_margins("sepb", {"geometry.r4": "[0, 0, 3.2] cm"}, 1.0, sa))
    return result
