"""Study: IOG error against moment arm and bandwidth (seed 000 Figs 3-5 and 3-6).

1/20 nominal suspension stiffness, 65 deg look angle. The moment arm is the
hinge-to-telescope-CM distance ``|r2 + r3 + r4|`` (1.85 m nominal); it is varied
through ``r4`` with r2 and r3 fixed. The seed (L2797-2819) says the error rises
with moment arm but approaches a maximum (for large arms the hinge translation
x = r theta needs less telescope rotation) and falls with bandwidth; no numbers
survive, so the study checks the shapes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.plants.ips.loops import calibrated, iog_peak_arcsec
from arcsec.plants.ips.suspension import suspension
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import NOT_REPRODUCIBLE, SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "iog-moment-arm"
TITLE = "IOG error against moment arm and bandwidth, 1/20 suspension, 65 deg (Figs 3-5, 3-6)"
REPRODUCES = ("seed000:Fig 3-5", "seed000:Fig 3-6")


@dataclass(frozen=True)
class Config:
    look_angle_deg: float = 65.0
    stiffness_factor: float = 0.05
    arms_m: tuple[float, ...] = (0.5, 1.0, 1.85, 3.0, 5.0, 8.0, 12.0)
    bandwidths_hz: tuple[float, ...] = (1.0, 2.0, 3.0)


def _overrides(arm_m: float, factor: float) -> dict[str, str]:
    p = plant_params("iog")
    fixed = float(p["geometry.r2"][2] + p["geometry.r3"][2])
    return suspension(factor) | {"geometry.r4": f"[0, 0, {arm_m - fixed}] m"}


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    rows = [{"moment_arm_m": arm, "bandwidth_hz": f,
             "peak_arcsec": iog_peak_arcsec(config.look_angle_deg, f, sa,
                                            _overrides(arm, config.stiffness_factor))}
            for arm in progress(config.arms_m, "moment arms") for f in config.bandwidths_hz]
    table = pd.DataFrame(rows)
    result.add_table("arm", "Peak error (arcsec) against moment arm (m) and loop bandwidth "
                     f"(Hz), {config.look_angle_deg:g} deg, stiffness x{config.stiffness_factor:g}",
                     table)
    result.figures["moment_arm"] = sweep_figure(
        config.arms_m, {f"{f:g} Hz": list(table[table.bandwidth_hz == f].peak_arcsec)
                        for f in config.bandwidths_hz},
        "hinge to telescope CM (m)", "peak LOS error (arcsec)", "IOG error vs moment arm "
        "(Fig 3-5)")
    result.figures["bandwidth"] = sweep_figure(
        config.bandwidths_hz, {f"{a:g} m": list(table[table.moment_arm_m == a].peak_arcsec)
                               for a in config.arms_m},
        "loop bandwidth (Hz)", "peak LOS error (arcsec)", "IOG error vs bandwidth (Fig 3-6)")
    shapes = []
    for f in config.bandwidths_hz:
        col = table[table.bandwidth_hz == f].reset_index(drop=True)
        i = int(col.peak_arcsec.idxmax())
        shapes.append({"bandwidth_hz": f, "arm_at_max_m": col.moment_arm_m[i],
                       "max_arcsec": col.peak_arcsec[i],
                       "interior_maximum": 0 < i < len(col) - 1})
    result.add_table("maxima", "Where the error peaks in moment arm, per bandwidth (m, arcsec)",
                     pd.DataFrame(shapes))
    first = table[table.bandwidth_hz == config.bandwidths_hz[0]].peak_arcsec.to_numpy()
    slope = np.diff(first) / np.diff(np.asarray(config.arms_m))
    result.notes.append(_arm_note(slope, pd.DataFrame(shapes), config.arms_m[-1]))
    falls = all((table[table.moment_arm_m == a].sort_values("bandwidth_hz").peak_arcsec.diff()
                 .dropna() < 0).all() for a in config.arms_m)
    result.notes.append(f"Error falls with bandwidth at every arm: {'yes' if falls else 'no'} "
                        "(seed Fig 3-6: it decreases).")
    nominal = table[(table.moment_arm_m == 1.85) & (table.bandwidth_hz == 2.0)]
    if len(nominal):
        result.comparisons.append(SeedComparison(
            "Fig 3-5/3-6 curves", float("nan"), float(nominal.peak_arcsec.iloc[0]), "arcsec",
            0.0, "L2797-2819", "no numbers survive in the OCR; only the shapes are checked",
            status=NOT_REPRODUCIBLE))
    return result


def _arm_note(slope: np.ndarray, maxima: pd.DataFrame, longest_m: float) -> str:
    """How the error grows with moment arm, read from the slopes (arcsec/m) and the maxima."""
    trend = "slows" if abs(slope[-1]) < abs(slope[0]) else "does not slow"
    inner = maxima[maxima.interior_maximum]
    peak = (f"no interior maximum up to {longest_m:g} m" if inner.empty else
            "an interior maximum at " + ", ".join(
                f"{r.arm_at_max_m:g} m ({r.bandwidth_hz:g} Hz)" for r in inner.itertuples()))
    return (f"Growth with moment arm {trend}: {slope[0]:.3g} arcsec/m at the shortest arms, "
            f"{slope[-1]:.3g} arcsec/m at the longest (the seed: it approaches a maximum); "
            f"{peak}.")
