"""Study: the crew-motion disturbance profile and its spectrum (Figs 3-1, 3-3, H5).

The profile's amplitude is the calibrated B; its shape is reconstruction A
(two triangular pulses, a = 0.8 s). The seed says the spectrum peaks at about
0.16 Hz (L2712-2714); the reconstructions peak elsewhere, and the study says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from arcsec.plants.ips.crew import CrewMotionProfile, h5_spectral_peak_check
from arcsec.plants.ips.loops import calibrated
from arcsec.studies.framework.base import NOT_REPRODUCIBLE, SeedComparison, StudyResult, config_dict

NAME = "crew-spectrum"
TITLE = "Crew-motion disturbance profile and spectrum (Figs 3-1, 3-3)"
REPRODUCES = ("seed000:H5", "seed000:Fig 3-1", "seed000:Fig 3-3")


@dataclass(frozen=True)
class Config:
    pulse_interval_s: float = 0.8


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    check = h5_spectral_peak_check(config.pulse_interval_s)
    rows = []
    for variant, peak in check.peak_hz.items():
        rows.append({"profile": variant, "peak_hz": peak,
                     "a_for_0p16hz_s": check.interval_for_seed_peak_s[variant]})
        result.comparisons.append(SeedComparison(
            f"H5 spectral peak, profile {variant}", 0.16, peak, "Hz", 0.10, "L2712-2714",
            f"the reconstructed profile peaks at {peak:.3f} Hz; a = "
            f"{check.interval_for_seed_peak_s[variant]:.3f} s would give 0.16 Hz; the seed's "
            "figure is lost, so its profile cannot be recovered", status=NOT_REPRODUCIBLE))
    result.add_table("peaks", "Spectral peak of |F(j omega)| (Hz) per profile reconstruction, "
                     "and the pulse interval (s) that would put it at 0.16 Hz", pd.DataFrame(rows))
    result.notes.append(check.verdict)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    t = np.linspace(0, 6, 1201)
    w = 2 * np.pi * np.linspace(0.005, 1.5, 600)
    for shape in ("A", "B"):
        prof = CrewMotionProfile(shape, config.pulse_interval_s, sa.crew_amplitude_n)
        ax1.plot(t, prof.force(t), label=f"profile {shape}")
        ax2.plot(w / (2 * np.pi), np.abs(prof.fourier_transform(w)), label=f"profile {shape}")
    ax2.axvline(0.16, color="k", ls="--", lw=1, label="seed 0.16 Hz")
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("crew force (N)")
    ax2.set_xlabel("frequency (Hz)")
    ax2.set_ylabel("|F(j omega)| (N s)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    result.figures["profile_and_spectrum"] = fig
    return result
