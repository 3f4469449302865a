"""Study: IOG peak pointing error against telescope look angle (seed 000 Fig 3-2, H1, H2).

2 Hz loop on every telescope axis, nominal suspension (Table 2-1), crew force on
the orbiter at R11 rotating from orbiter y (0 deg) to z (90 deg) with the look
angle; calibrated sensor, actuator and crew constants. Also the loop bandwidth
that meets 1 arcsec at each look angle, and the margins of the nominal design.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from arcsec.plants.ips.loops import bandwidth_for, calibrated, iog_peak_arcsec, nominal_margins
from arcsec.studies.framework.base import (
    DEVIATES,
    REPRODUCED,
    SeedComparison,
    StudyResult,
    config_dict,
)
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "iog-look-angle"
TITLE = "IOG pointing error against look angle, 2 Hz loop (Fig 3-2)"
REPRODUCES = ("seed000:H1", "seed000:H2", "seed000:Fig 3-2")


@dataclass(frozen=True)
class Config:
    bandwidth_hz: float = 2.0
    look_angles_deg: tuple[float, ...] = (0.0, 15.0, 30.0, 45.0, 55.0, 65.0, 75.0, 90.0)
    margin_look_angles_deg: tuple[float, ...] = (0.0, 65.0)


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    rows = []
    for la in progress(config.look_angles_deg, "look angles"):
        peak = iog_peak_arcsec(la, config.bandwidth_hz, sa)
        need = bandwidth_for(lambda f, la=la: iog_peak_arcsec(la, f, sa))
        rows.append({"look_angle_deg": la, "peak_arcsec": peak, "bandwidth_for_1arcsec_hz": need})
    table = pd.DataFrame(rows)
    result.add_table("look_angle", f"Peak crew-motion error (arcsec) at {config.bandwidth_hz:g} "
                     "Hz and the bandwidth (Hz) that meets 1 arcsec, against look angle (deg)",
                     table)
    by_angle = dict(zip(table.look_angle_deg, table.peak_arcsec, strict=True))
    if 0.0 in by_angle:
        ok = abs(by_angle[0.0] - 1.0) <= 1e-6
        result.comparisons.append(SeedComparison(
            "H1 IOG 0 deg, 2 Hz peak error", 1.0, by_angle[0.0], "arcsec", 1e-6, "L2671-2674",
            "calibration point: the crew amplitude is fitted to it" + (
                "" if ok else "; the calibration file in use is not the fitted one"),
            status=REPRODUCED if ok else DEVIATES))
    if 65.0 in by_angle:
        result.comparisons.append(SeedComparison.judged(
            "H2 IOG 65 deg, 2 Hz peak error", 9.0, by_angle[65.0], "arcsec", 0.15, "L2776-2777",
            "look-angle sensitivity is stronger in our model; it depends on the lost "
            "r2/r3/r4 split and on the force direction between 0 and 90 deg (assumed)"))
    increasing = bool((table.sort_values("look_angle_deg").peak_arcsec.diff().dropna()
                       [table.look_angle_deg.sort_values().values[1:] <= 65] > 0).all())
    result.notes.append(f"Error grows monotonically with look angle from 0 to 65 deg: "
                        f"{'yes' if increasing else 'no'} (the seed: strongly, L2674).")
    result.figures["look_angle"] = sweep_figure(
        table.look_angle_deg, {f"{config.bandwidth_hz:g} Hz loop": list(table.peak_arcsec)},
        "look angle (deg)", "peak LOS error (arcsec)", "IOG error vs look angle (Fig 3-2)",
        seed_points=[(0, 1.0, "seed H1"), (65, 9.0, "seed H2")])
    for la in config.margin_look_angles_deg:
        result.add_table(f"margins_{la:g}deg", f"Margins of the nominal design at {la:g} deg, "
                         "loop broken at each torquer (dB, deg, s)", nominal_margins(
                             "iog", {"pointing.look_angle": f"{la} deg"}, config.bandwidth_hz, sa))
    return result
