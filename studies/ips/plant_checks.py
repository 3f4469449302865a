"""Study: closed-form checks of the assembled IPS plants (H4, Table 2-3, Table 6-1 / H17)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from arcsec.plants.ips.weights import system_weight_kg
from arcsec.plants.registry import build_plant, plant_params
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict

NAME = "plant-checks"
TITLE = "Assembled plants against the seed's closed forms and bookkeeping"
REPRODUCES = ("seed000:H4", "seed000:H17", "seed000:Table 2-3", "seed000:Table 6-1")


@dataclass(frozen=True)
class Config:
    pass


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    iog = build_plant("iog")
    i = iog.coords.index("pedestal_y")
    k_total = iog.K_terms["suspension_34"][i, i]
    m = [iog.M_full[6 * j, 6 * j] for j in range(6)]
    upper = np.sqrt(k_total / m[3]) / (2 * np.pi)
    lower = np.sqrt(k_total / (m[3] + m[4] + m[5])) / (2 * np.pi)
    result.comparisons += [
        SeedComparison("H4 upper bracket (1/2pi) sqrt(4K34/m4)", 1.14, upper, "Hz", 0.01,
                       "L2676-2690"),
        SeedComparison("H4 lower bracket (1/2pi) sqrt(4K34/(m4+m5+m6))", 0.30, lower, "Hz",
                       0.012, "L2690", "the seed prints one figure, '0.3 Hz'"),
    ]
    weights = []
    for name, seed in (("iog", 488.0), ("sepb", 962.0), ("fp", 932.1)):
        w = system_weight_kg(plant_params(name))["total"]
        weights.append({"system": name, "seed_kg": seed, "ours_kg": w})
        result.comparisons.append(SeedComparison(f"Table 6-1 weight, {name}", seed, w, "kg",
                                                 1e-3, "Table 6-1 (L3742-3766)"))
    result.add_table("weights", "Table 6-1 weights (kg)", pd.DataFrame(weights))
    modes = build_plant("fp").mode_table()
    susp = modes[(modes.freq_hz > 0) & (modes.freq_hz < 1)][["freq_hz", "damping", "dominant"]]
    result.add_table("fp_suspension", "Floated Pallet suspension modes (Hz, damping ratio)",
                     susp.reset_index(drop=True))
    result.comparisons.append(SeedComparison(
        "FP highest suspension mode", 0.1, float(susp.freq_hz.max()), "Hz", 0.02,
        "Table 2-3, L3148 ('in the vicinity of 0.1 Hz')"))
    table = iog.mode_table()
    result.add_table("iog_modes", "IOG open-loop modes, 0 deg look angle (Hz, damping ratio, "
                     "dominant body)", table[["freq_hz", "damping", "dominant"]])
    return result
