"""Study: the summary trade table of the three IPS options (seed 000 Tables 6-1 to 6-5).

One row per criterion, one column group per option, our value beside the
seed's, with pass/fail against the +-1 arcsec requirement where it applies.
Each number is computed here with the same functions the detailed studies
use (so the summary cannot drift from them), at these design points:

* IOG: 65 deg design look angle (L2774-2776), 2 Hz, nominal and 1/20 suspension;
* SEPB: 1 Hz loop with the seed's 3.2 cm CM offset;
* Floated Pallet: 1 Hz pallet loop, 0.1 Hz suspension.

The interface-stiffness, slewing and payload-sensitivity rows summarise the
``flex-table-4-1``, ``iog-slewing`` and ``payload-sensitivity`` studies: their
results are read (``DEPENDS``, read through the runner), not recomputed, so a change in them
shows here. The seed's slewing model is the IOG's only; for the SEPB and the
Floated Pallet the table keeps the seed's verdict as text.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from arcsec.plants.ips.loops import (
    bandwidth_for,
    calibrated,
    fp_peak_arcsec,
    iog_peak_arcsec,
    sepb_peak_arcsec,
)
from arcsec.plants.ips.suspension import suspension
from arcsec.plants.ips.weights import system_weight_kg
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.deps import dependency

NAME = "ips-trade"
TITLE = "Summary trade: IOG, SEPB and Floated Pallet (Tables 6-1 to 6-5)"
REPRODUCES = ("seed000:Table 6-1", "seed000:Table 6-3", "seed000:Table 6-4",
              "seed000:Table 6-5")
DEPENDS = ("flex-table-4-1", "iog-slewing", "payload-sensitivity")
REQUIREMENT_ARCSEC = 1.0


@dataclass(frozen=True)
class Config:
    """Design points; ``payload_samples_per_option`` is the payload-sensitivity run summarised."""

    iog_design_look_angle_deg: float = 65.0
    sepb_offset_cm: float = 3.2
    payload_samples_per_option: int = 300


OPTIONS = ("IOG (nominal suspension)", "IOG (1/20 suspension)", "SEPB", "FP")
SAME_AS_NOMINAL = "as nominal"
#: Table 4-1 rows per option: (criterion, unit, Table 4-1 row key or None, seed text if none).
INTERFACE_ROWS = (
    ("interface frequency for neutral stability (telescope gyros; FP case 2)", "Hz",
     "ours_f_eq11_hz", "seed_f_hz",
     {"IOG": "iog-telescope", "SEPB": "sepb-telescope", "FP": "fp-case2"}),
    ("interface stiffness for neutral stability (telescope gyros; FP case 2)", "N*m/rad",
     "ours_k_Nm_per_rad", "seed_k_Nm_per_rad",
     {"IOG": "iog-telescope", "SEPB": "sepb-telescope", "FP": "fp-case2"}),
    ("interface frequency for +-1 arcsec (SEPB gimbal gyros; FP case 1)", "Hz",
     "ours_f_eq11_hz", "seed_f_hz", {"SEPB": "sepb-gimbal-1arcsec", "FP": "fp-case1-1arcsec"}),
    ("interface stiffness for +-1 arcsec (SEPB gimbal gyros; FP case 1)", "N*m/rad",
     "ours_k_Nm_per_rad", "seed_k_Nm_per_rad",
     {"SEPB": "sepb-gimbal-1arcsec", "FP": "fp-case1-1arcsec"}),
)
NOT_APPLICABLE_IOG = "n/a: stability governs (Table 4-1)"
PAYLOAD_VERDICTS = {"IOG": "extreme", "SEPB": "moderate (balance)", "FP": "essentially none"}
SLEWING_VERDICTS = {"SEPB": "best (no model in the seed)",
                    "FP": "needs a separate gimbal (no model in the seed)"}


def _row(criterion, unit, values: dict[str, tuple], requirement=None):
    row = {"criterion": criterion, "unit": unit}
    for option, (seed, ours) in values.items():
        row[f"{option} seed"] = seed
        row[f"{option} ours"] = ours
        if requirement is not None and isinstance(ours, float):
            row[f"{option} meets 1 arcsec"] = "pass" if ours <= requirement else "fail"
    return row


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sa = calibrated()
    la = config.iog_design_look_angle_deg
    iog_nominal = iog_peak_arcsec(la, 2.0, sa)
    iog_soft = iog_peak_arcsec(la, 2.0, sa, suspension(0.05))
    sepb = sepb_peak_arcsec(config.sepb_offset_cm, 1.0, sa)
    fp = fp_peak_arcsec(1.0, sa)
    soft_bandwidth = bandwidth_for(lambda f: iog_peak_arcsec(la, f, sa, suspension(0.05)))
    result.comparisons.append(SeedComparison.judged(
        "IOG 65 deg, 1/20 suspension: bandwidth for 1 arcsec", 2.0, soft_bandwidth, "Hz", 0.15,
        "L2779-2795", "see iog-suspension: softening helps less in our model"))
    rows = [
        _row("peak crew-motion error at the design point", "arcsec", {
            "IOG (nominal suspension)": ("~9", iog_nominal),
            "IOG (1/20 suspension)": (0.5, iog_soft),
            "SEPB": (1.0, sepb), "FP": (1.0, fp)}, REQUIREMENT_ARCSEC),
        _row("loop bandwidth for 1 arcsec", "Hz", {
            "IOG (nominal suspension)": ("> 2", bandwidth_for(
                lambda f: iog_peak_arcsec(la, f, sa))),
            "IOG (1/20 suspension)": (2.0, soft_bandwidth),
            "SEPB": (1.0, bandwidth_for(lambda f: sepb_peak_arcsec(config.sepb_offset_cm, f,
                                                                   sa))),
            "FP": (1.0, bandwidth_for(lambda f: fp_peak_arcsec(f, sa), lo_hz=0.02))}),
    ]
    rows += _dependency_rows(config)
    weights = {name: system_weight_kg(plant_params(name))["total"] for name in ("iog", "sepb",
                                                                               "fp")}
    rows.append(_row("weight (Table 6-1)", "kg", {
        "IOG (nominal suspension)": (488.0, weights["iog"]),
        "IOG (1/20 suspension)": (488.0, weights["iog"]),
        "SEPB": (962.0, weights["sepb"]), "FP": (932.1, weights["fp"])}))
    result.add_table("trade", "Summary trade table: seed against ours, with pass/fail against "
                     "the 1 arcsec requirement (units per row)", pd.DataFrame(rows))
    qualitative = pd.DataFrame([
        {"criterion": "suspension", "IOG": "6-DOF soft isolators, 10^4 N/m, soften x20-30",
         "SEPB": "hard mount", "FP": "pallet on 0.1 Hz, zeta 0.1 bellows"},
    ])
    result.add_table("qualitative", "The seed's qualitative verdicts without a number (Tables "
                     "6-3 to 6-5; text, no units)", qualitative)
    result.notes.append("Our IOG needs either a softer suspension or more bandwidth at 65 deg, "
                        "as the seed concludes; our SEPB needs a tighter CM balance (see "
                        "sepb-cm-offset) and our Floated Pallet meets 1 arcsec with margin.")
    return result


def _dependency_rows(config: Config) -> list[dict]:
    """Interface stiffness, slewing and payload-sensitivity rows from the detailed studies."""
    table = dependency("flex-table-4-1").tables["table_4_1"][1].set_index("row")
    rows = []
    for criterion, unit, ours_col, seed_col, keys in INTERFACE_ROWS:
        values = {}
        for option in ("IOG", "SEPB", "FP"):
            key = keys.get(option)
            values[option] = ((float(table.loc[key, seed_col]), float(table.loc[key, ours_col]))
                              if key else (NOT_APPLICABLE_IOG, NOT_APPLICABLE_IOG))
        rows.append(_row(criterion, unit, _per_column(values)))
    limits = dependency("iog-slewing").tables["payload_limit"][1]
    stated = limits[limits.criterion == "stated limits"].max_J3y_kgm2
    iog_slew = f"{stated.min():.4g}-{stated.max():.4g}"
    rows.append(_row("slewing: largest body-3 inertia J3y within the stated limits "
                     "(profiles 1-2)", "kg*m^2", _per_column(
                         {"IOG": ("~1e3", iog_slew),
                          **{o: (v, "not modelled") for o, v in SLEWING_VERDICTS.items()}})))
    payload = dependency("payload-sensitivity", {
        "n_per_option": str(config.payload_samples_per_option)})
    summary = payload.tables["summary"][1].set_index("option")
    for criterion, unit, column, seed in (
            ("payload sensitivity: spread P90/P10 of the peak error (inf: some unstable)", "-",
             "spread_p90_p10", PAYLOAD_VERDICTS),
            ("payload sensitivity: fraction of payloads meeting 1 arcsec", "-",
             "meets_requirement_fraction", dict.fromkeys(PAYLOAD_VERDICTS, "not stated"))):
        rows.append(_row(criterion, unit, _per_column(
            {o: (seed[o], float(summary.loc[o, column])) for o in PAYLOAD_VERDICTS})))
    return rows


def _per_column(by_option: dict[str, tuple]) -> dict[str, tuple]:
    """Spread per-option values over the table's columns (IOG 1/20 = as nominal)."""
    iog = by_option["IOG"]
    return {OPTIONS[0]: iog, OPTIONS[1]: (SAME_AS_NOMINAL, SAME_AS_NOMINAL),
            "SEPB": by_option["SEPB"], "FP": by_option["FP"]}
