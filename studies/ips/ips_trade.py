"""Study: summary trade of the IPS options and the leveling mechanism (seed 000 Tables 6-1 to 6-5).

The summary table (``summary``) is built on sizing (study ``sizing``): one row
per option at one stated design point each (IOG at the seed's 65 deg design
look angle with the nominal and the 1/20 suspension; SEPB with the seed's
3.2 cm telescope CM offset and telescope or gimbal gyros; Floated Pallet with
gyros and CMGs on body 2), with the least loop bandwidth and interface
stiffness that meet +-1 arcsec with the margin floors, the margins there, the
seed's values beside ours, and the combined pointing budget (study
``pointing-budget``) where it applies to that design. The leveling mechanism
of seed 001 has two rows against its own 0.1 deg release requirement (study
``leveling-mechanism``). Its first note is the conclusion, generated from the
numbers.

The ``criteria`` table keeps the seed's other criteria (weight, slewing,
payload sensitivity), read from the detailed studies (``runner.result_of``),
not recomputed, so a change in them shows here.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from arcsec.plants.ips.loops import DESIGNS
from arcsec.plants.ips.weights import system_weight_kg
from arcsec.plants.registry import plant_params
from arcsec.studies.framework.base import SeedComparison, StudyResult, config_dict
from arcsec.studies.framework.deps import dependency

NAME = "ips-trade"
TITLE = "Summary trade: IOG, SEPB and Floated Pallet (Tables 6-1 to 6-5)"
REPRODUCES = ("seed000:Table 6-1", "seed000:Table 6-3", "seed000:Table 6-4",
              "seed000:Table 6-5")
DEPENDS = ("sizing", "pointing-budget", "leveling-mechanism", "iog-slewing",
           "payload-sensitivity")


@dataclass(frozen=True)
class Config:
    """``payload_samples_per_option``: the payload-sensitivity run summarised."""

    payload_samples_per_option: int = 300


OPTIONS = ("IOG (nominal suspension)", "IOG (1/20 suspension)", "SEPB", "FP")
SAME_AS_NOMINAL = "as nominal"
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


LEVELING_DESIGN_SWING_DEG = 1.0  # seed 001 design limit on the train swing (L1486)
LEVELING_OPTIONS = ("option 1 (torque)", "option 2 clamped")


def _budget_text(option: str, budget: pd.DataFrame) -> str:
    """The pointing-budget verdict in words: it is computed at the nominal design only."""
    plant = option.split("-")[0]
    row = budget.set_index("option").loc[plant.upper()]
    return (f"not evaluated at the sized design: the budget studies analyse the nominal "
            f"design ({DESIGNS[plant].label}); there the RPE total is "
            f"{row.rpe_total_arcsec:.3g} arcsec ({row.meets_requirement})")


def _budget_verdict(option: str, budget: pd.DataFrame) -> str:
    """``pass`` or ``fail`` of the combined budget at the option's nominal design."""
    row = budget[budget.option == option.split("-")[0].upper()]
    return str(row.iloc[0].meets_requirement) if not row.empty else "n/a: no budget row"


def _pointing_rows(sizing: pd.DataFrame, budget: pd.DataFrame) -> list[dict]:
    rows = []
    for rec in sizing.to_dict("records"):
        plant = rec["option"].split("-")[0]
        feasible = not isinstance(rec["bandwidth_hz"], str)
        ratio = DESIGNS[plant].bandwidth_hz / rec["bandwidth_hz"] if feasible else 0.0
        rows.append({
            "option": rec["design point"], "requirement": "+-1 arcsec peak, crew motion",
            "sized bandwidth (Hz)": rec["bandwidth_hz"],
            "seed bandwidth": rec["seed bandwidth for 1 arcsec"],
            "bandwidth margin (seed design / sized)": ratio if feasible else
            "no design meets the requirement",
            "sized interface": rec["sized interface"],
            "sized interface frequency (Hz)": rec["interface_hz"],
            "sized interface stiffness, y (N*m/rad)": rec["k_y_Nm_per_rad"],
            "seed interface (Table 4-1)": rec["seed interface (Table 4-1)"],
            "gain margin (dB)": rec["gain_margin_db"],
            "phase margin (deg)": rec["phase_margin_deg"],
            "disk margin": rec["disk_margin"],
            "binding (bandwidth; stiffness)": f"{rec['bandwidth binding']}; "
                                              f"{rec['stiffness binding']}",
            "error at the design (arcsec)": rec["error_arcsec"],
            "pointing budget": _budget_text(rec["option"], budget),
            "meets the requirement": "pass" if feasible else "fail",
            "budget at the nominal design": _budget_verdict(rec["option"], budget),
            "verdict": ("meets +-1 arcsec at the sized design (re-checked)" if feasible
                        else "cannot meet +-1 arcsec in the searched ranges")})
    return rows


def _leveling_rows(leveling) -> list[dict]:
    designs = leveling.tables["designs"][1].set_index("option")
    claims = leveling.tables["claims"][1].set_index("option")
    rows = []
    for option in LEVELING_OPTIONS:
        d, c = designs.loc[option], claims.loc[option]
        swing = float(c["swing_within_0.1deg_deg"])
        ok = swing >= LEVELING_DESIGN_SWING_DEG
        na = "n/a: the leveling loop has no compliant interface sized (rigid capsule joint)"
        rows.append({
            "option": f"leveling mechanism, {option}",
            "requirement": "capsule within 0.1 deg of vertical before release (seed 001)",
            "sized bandwidth (Hz)": f"not sized here: loop-shaped PID crossover "
                                    f"{float(d.crossover_hz):.3g} Hz (leveling-mechanism)",
            "seed bandwidth": "not stated (PID holds 0.01 deg)",
            "bandwidth margin (seed design / sized)": "n/a: not a pointing-loop option",
            "sized interface": na, "sized interface frequency (Hz)": na,
            "sized interface stiffness, y (N*m/rad)": na, "seed interface (Table 4-1)": na,
            "gain margin (dB)": float(d.gain_margin_db),
            "phase margin (deg)": float(d.phase_margin_deg),
            "disk margin": float(d.disk_margin),
            "binding (bandwidth; stiffness)": f"{c['binding_0.1deg']} (largest swing held "
                                              "within 0.1 deg)",
            "error at the design (arcsec)": "n/a: judged in deg of capsule tilt",
            "pointing budget": "n/a: the budget covers the IPS options",
            "meets the requirement": "pass" if ok else "fail",
            "budget at the nominal design": "n/a: the budget covers the IPS options",
            "verdict": f"holds 0.1 deg for train swings up to {swing:.3g} deg; design swing "
                       f"{LEVELING_DESIGN_SWING_DEG:g} deg: {'pass' if ok else 'fail'}"})
    return rows


def _interface_text(r: dict) -> str:
    """The sized interface in words (the search floor means no stiffness is needed)."""
    if "search floor" in r["binding (bandwidth; stiffness)"].split(";")[-1]:
        return (f"any {r['sized interface']} interface above the "
                f"{r['sized interface frequency (Hz)']:.3g} Hz search floor")
    return f"a {r['sized interface frequency (Hz)']:.3g} Hz {r['sized interface']} interface"


def _conclusion(rows: list[dict]) -> str:
    """One paragraph from the numbers: the option with the most bandwidth margin (its seed
    design bandwidth over its sized one), what the others need, the leveling verdicts."""
    pointing = [r for r in rows if not isinstance(r["bandwidth margin (seed design / sized)"],
                                                 str)]
    if not pointing:
        return "No IPS option meets +-1 arcsec with the margin floors in the searched ranges."
    best = max(pointing, key=lambda r: r["bandwidth margin (seed design / sized)"])
    others = [r for r in rows if r is not best and r["option"].split(",")[0] in
              ("IOG", "SEPB", "Floated Pallet")]
    needs = "; ".join(
        f"{r['option']} needs {r['sized bandwidth (Hz)']:.3g} Hz and {_interface_text(r)}"
        if not isinstance(r["sized bandwidth (Hz)"], str) else
        f"{r['option']} cannot meet it in the searched ranges" for r in others)
    level = [r for r in rows if r["option"].startswith("leveling")]
    level_text = " ".join(f"The {r['option']} {r['verdict'].split(';')[0]} "
                          f"({r['verdict'].split(': ')[-1]})." for r in level)
    ratio = best["bandwidth margin (seed design / sized)"]
    return (f"{best['option']} meets +-1 arcsec with the most margin: "
            f"{best['sized bandwidth (Hz)']:.3g} Hz suffices with {_interface_text(best)}, "
            f"so its seed design bandwidth ({ratio * best['sized bandwidth (Hz)']:.3g} Hz) is "
            f"{ratio:.3g} times what it needs, with gain, phase and disk margins "
            f"{best['gain margin (dB)']:.3g} dB, {best['phase margin (deg)']:.3g} deg and "
            f"{best['disk margin']:.3g}. The others, at their sized designs with the same "
            f"floors: {needs}. {level_text} The pointing budgets (noise, sampling, friction) "
            "are evaluated at the nominal designs only, so they do not yet confirm the sized "
            "ones.").strip()


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sizing = dependency("sizing").tables["sizing"][1]
    budget = dependency("pointing-budget").tables["summary"][1]
    rows = _pointing_rows(sizing, budget) + _leveling_rows(dependency("leveling-mechanism"))
    result.notes.append(_conclusion(rows))
    result.add_table("summary", "Summary trade table: each option sized for its requirement "
                     "(Hz, N*m/rad, dB, deg, disk alpha, arcsec; words where a value does "
                     "not apply), the seed's values beside ours", pd.DataFrame(rows))
    rows = _dependency_rows(config)
    weights = {name: system_weight_kg(plant_params(name))["total"] for name in ("iog", "sepb",
                                                                               "fp")}
    rows.append(_row("weight (Table 6-1)", "kg", {
        "IOG (nominal suspension)": (488.0, weights["iog"]),
        "IOG (1/20 suspension)": (488.0, weights["iog"]),
        "SEPB": (962.0, weights["sepb"]), "FP": (932.1, weights["fp"])}))
    for option, key in (("IOG (nominal suspension)", "iog"), ("SEPB", "sepb"), ("FP", "fp")):
        result.comparisons.append(SeedComparison.judged(
            f"weight (Table 6-1), {key}", rows[-1][f"{option} seed"], weights[key], "kg", 0.05,
            "Table 6-1", "the weight build-up of plant-checks differs from the seed's table"))
    result.add_table("criteria", "The seed's other criteria, seed against ours (units per "
                     "row; IOG 1/20 suspension as nominal where the suspension does not enter)",
                     pd.DataFrame(rows))
    qualitative = pd.DataFrame([
        {"criterion": "suspension", "IOG": "6-DOF soft isolators, 10^4 N/m, soften x20-30",
         "SEPB": "hard mount", "FP": "pallet on 0.1 Hz, zeta 0.1 bellows"},
    ])
    result.add_table("qualitative", "The seed's qualitative verdicts without a number (Tables "
                     "6-3 to 6-5; text, no units)", qualitative)
    return result


def _dependency_rows(config: Config) -> list[dict]:
    """Slewing and payload-sensitivity rows from the detailed studies."""
    rows = []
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

