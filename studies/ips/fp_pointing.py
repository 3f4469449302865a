"""Study: Floated Pallet error against loop bandwidth, suspension damping and frequency.

Seed 000 section 3.3 (Figs 3-9 to 3-11, H10): with the 0.1 Hz, zeta = 0.1
suspension a 1 Hz pallet loop holds 1 arcsec; the error is insensitive to
damping over a factor of ten (rising slightly above zeta = 0.1) and rises with
suspension frequency. The pallet loop senses and actuates on body 2 with gains
on J2 + J3 (ref. 11.5). The pointing error is that of an instrument fixed to
the pallet (body 3) looking along z. Suspension damping is scaled alone;
suspension frequency is scaled at constant damping ratio (K by the square of
the factor, D by the factor).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from arcsec.plants.ips.loops import (
    PLACEMENT,
    bandwidth_for,
    calibrated,
    fp_peak_arcsec,
    nominal_margins,
)
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.figures import sweep_figure
from arcsec.studies.framework.progress import progress

NAME = "fp-pointing"
TITLE = "Floated Pallet error against bandwidth, suspension damping and frequency (Figs 3-9 "\
        "to 3-11)"
REPRODUCES = ("seed000:H10", "seed000:Fig 3-9", "seed000:Fig 3-10", "seed000:Fig 3-11")


@dataclass(frozen=True)
class Config:
    bandwidth_hz: float = 1.0
    bandwidths_hz: tuple[float, ...] = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0)
    damping_factors: tuple[float, ...] = (0.3, 0.5, 1.0, 2.0, 3.0)
    frequency_factors: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0)


def _suspension(k_factor: float, d_factor: float) -> dict[str, str]:
    p = plant_params("fp")
    K, D = p["suspension_12.K"] * k_factor, p["suspension_12.D"] * d_factor
    return {"suspension_12.K": f"[{K[0]}, {K[1]}, {K[2]}] N/m",
            "suspension_12.D": f"[{D[0]}, {D[1]}, {D[2]}] N*s/m"}


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    bw = pd.DataFrame([{"bandwidth_hz": f, "peak_arcsec": fp_peak_arcsec(f, sa)}
                       for f in progress(config.bandwidths_hz, "bandwidths")])
    result.add_table("bandwidth", "Peak pallet error (arcsec) against loop bandwidth (Hz)", bw)
    need = bandwidth_for(lambda f: fp_peak_arcsec(f, sa), lo_hz=0.02, hi_hz=5.0)
    result.comparisons.append(SeedComparison.judged(
        "H10 FP bandwidth for 1 arcsec", 1.0, need, "Hz", 0.15, "L3148-3152",
        "with the crew amplitude fixed by the IOG (H1) the floated pallet needs far less "
        "bandwidth than the seed's; the seed's FP gain inertia is not stated (ref. 11.5) and "
        "the 0.1 Hz suspension isolates strongly in our model"))
    damping = pd.DataFrame([{"damping_ratio_at_0p1hz": 0.1 * d,
                             "peak_arcsec": fp_peak_arcsec(config.bandwidth_hz, sa,
                                                           _suspension(1.0, d))}
                            for d in progress(config.damping_factors, "damping")])
    result.add_table("damping", f"Peak error (arcsec) against suspension damping ratio, "
                     f"{config.bandwidth_hz:g} Hz loop", damping)
    spread = damping.peak_arcsec.max() / damping.peak_arcsec.min()
    result.notes.append(f"Over zeta = {damping.damping_ratio_at_0p1hz.min():g} to "
                        f"{damping.damping_ratio_at_0p1hz.max():g} the error changes by a "
                        f"factor {spread:.3f} (the seed: only slightly, Fig 3-10).")
    freq = pd.DataFrame([{"suspension_hz": 0.1 * s,
                          "peak_arcsec": fp_peak_arcsec(config.bandwidth_hz, sa,
                                                        _suspension(s * s, s))}
                         for s in progress(config.frequency_factors, "frequency")])
    result.add_table("frequency", "Peak error (arcsec) against suspension frequency (Hz, "
                     "constant damping ratio)", freq)
    result.figures["bandwidth"] = sweep_figure(
        bw.bandwidth_hz, {"pallet": list(bw.peak_arcsec)}, "loop bandwidth (Hz)",
        "peak pallet error (arcsec)", "FP error vs bandwidth (Fig 3-9)",
        seed_points=[(1.0, 1.0, "seed H10")])
    result.figures["damping"] = sweep_figure(
        damping.damping_ratio_at_0p1hz, {"1 Hz loop": list(damping.peak_arcsec)},
        "suspension damping ratio", "peak pallet error (arcsec)", "FP error vs damping "
        "(Fig 3-10)")
    result.figures["frequency"] = sweep_figure(
        freq.suspension_hz, {"1 Hz loop": list(freq.peak_arcsec)}, "suspension frequency (Hz)",
        "peak pallet error (arcsec)", "FP error vs suspension frequency (Fig 3-11)")
    result.add_table("margins", "Margins of the 1 Hz pallet design, loop broken at each CMG "
                     "(dB, deg, s)", nominal_margins("fp", {}, config.bandwidth_hz, sa,
                                                     **PLACEMENT))
    return result
