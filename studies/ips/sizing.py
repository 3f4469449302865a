"""Study: size each IPS option for the pointing requirement (beyond the seed's fixed designs).

For each option (:data:`studies.ips_sizing.OPTIONS`: IOG at the seed's 65 deg
design look angle with the nominal and the 1/20 suspension, SEPB with the
seed's 3.2 cm telescope CM offset and telescope or gimbal gyros, Floated
Pallet) :func:`design.sizing.size` finds the least loop bandwidth and the least
stiffness of the option's sized interface that meet +-1 arcsec peak under crew
motion with the margin floors (gain 6 dB, phase 30 deg, disk 0.5 on every
loop break), re-checks the answer with python-control and gives the
sensitivities to the main parameters. The seed fixes the bandwidth (IOG 2 Hz,
SEPB and FP 1 Hz) and sizes one thing at a time without margins, so its
numbers sit beside ours, as text, as the seed's answer to a different question
(no seed comparison is judged here: the seed states no sized design).

The ``trade`` table is the interaction of the two: the least stiffness
(stability and margins) at bandwidths above the sized one, and whether the
requirement holds there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from arcsec.design.constants import RAD_PER_ARCSEC
from arcsec.design.sizing import stiffness_at
from arcsec.plants.ips.sizing import (
    OPTIONS,
    SENSITIVITY_NAMES,
    size_option,
    sized_record,
    sizing_for,
)
from arcsec.studies.framework.base import StudyResult, config_dict

NAME = "sizing"
TITLE = "Sizing: least loop bandwidth and interface stiffness for +-1 arcsec, per IPS option"
REPRODUCES = ("seed000:Section 4", "seed000:Section 6")

#: The seed's loop bandwidth for 1 arcsec at each option's design point, as the seed states it.
SEED_BANDWIDTH = {
    "iog": "more than 2 Hz (L2774-2779)",
    "iog-soft": "2 Hz gives 0.5 arcsec (H3, L2779-2795)",
    "sepb-telescope": "1 Hz at 3.2 cm (H9, L3143)",
    "sepb-gimbal": "1 Hz at 3.2 cm (H9, L3143)",
    "fp": "1 Hz (H10, L3148-3152)",
}
#: The seed's Table 4-1 interface frequency for the same interface and gyros (its bandwidth).
SEED_INTERFACE = {
    "iog": "2.846 Hz neutral at 2 Hz (H12)", "iog-soft": "not stated",
    "sepb-telescope": "6.0 Hz neutral at 1 Hz (H13)",
    "sepb-gimbal": "3.0 Hz for 1 arcsec at 1 Hz (H13)", "fp": "0.5 Hz for 1 arcsec (H14, case 3)",
}


@dataclass(frozen=True)
class Config:
    """Requirement (arcsec), metric, floors (dB, deg, alpha) and the trade-curve bandwidths."""

    requirement_arcsec: float = 1.0
    metric: str = "peak"
    window_s: float = 10.0
    gain_margin_db: float = 6.0
    phase_margin_deg: float = 30.0
    disk_margin: float = 0.5
    trade_factors: tuple[float, ...] = (1.25, 1.5, 2.0)
    sensitivities: bool = True


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def size_all(config: Config) -> dict[str, tuple]:
    """``{option: (sizing, result, record)}`` for every option."""
    from arcsec.design.sizing import MarginFloors

    floors = MarginFloors(config.gain_margin_db, config.phase_margin_deg, config.disk_margin)
    out = {}
    for key in OPTIONS:
        s = sizing_for(key, requirement_arcsec=config.requirement_arcsec, metric=config.metric,
                       window_s=config.window_s, floors=floors)
        r = size_option(s, SENSITIVITY_NAMES if config.sensitivities else ())
        out[key] = (s, r, sized_record(s, r))
    return out


def _row(key: str, s, r, rec: dict) -> dict:
    d = rec["design_point"]
    row = {"option": key, "design point": d["label"],
           "sensor": d["sensor_location"], "sized interface": d["sized_interface"],
           "seed bandwidth for 1 arcsec": SEED_BANDWIDTH[key],
           "seed interface (Table 4-1)": SEED_INTERFACE[key]}
    if not r.feasible:
        why = f"not achievable: {r.infeasible_reason}"
        return row | {"bandwidth_hz": why, "bandwidth binding": r.bandwidth_binding,
                      "interface_hz": why, "k_y_Nm_per_rad": why, "stiffness binding": why,
                      "error_arcsec": "no design", "gain_margin_db": "no design",
                      "phase_margin_deg": "no design", "disk_margin": "no design",
                      "re-check": "nothing to re-check"}
    m = r.margins
    return row | {
        "bandwidth_hz": r.bandwidth_hz, "bandwidth binding": r.bandwidth_binding,
        "interface_hz": rec["interface_hz"],
        "k_y_Nm_per_rad": rec["interface_stiffness_Nm_per_rad"][1],
        "stiffness binding": r.stiffness_binding, "error_arcsec": r.error_rad / RAD_PER_ARCSEC,
        "gain_margin_db": m.gain_margin_db, "phase_margin_deg": m.phase_margin_deg,
        "disk_margin": m.disk_margin,
        "re-check": ("confirmed: " if r.verification.confirmed else "NOT confirmed: ")
        + r.verification.note}


def run(config: Config) -> StudyResult:
    result = StudyResult(NAME, TITLE, REPRODUCES, config_dict(config))
    sized = size_all(config)
    rows = [_row(k, *v) for k, v in sized.items()]
    result.add_table("sizing", f"Sized designs per option: loop bandwidth (Hz), interface "
                     f"frequency (Hz) and y stiffness (N*m/rad), error (arcsec, "
                     f"{config.metric}), worst margins (dB, deg, disk alpha), binding "
                     "constraints and the python-control re-check", pd.DataFrame(rows))
    points = []
    for key, (_, _, rec) in sized.items():
        d = rec["design_point"]
        points.append({"option": key, **{k: (", ".join(f"{x:g}" for x in v)
                                             if isinstance(v, list) else v)
                                          for k, v in d.items() if k not in ("option",)}})
    result.add_table("design_points", "Every parameter fixing each design point (SI: deg, "
                     "N/m, Hz, m, N)", pd.DataFrame(points).astype(object)
                     .fillna("n/a for this plant")
                     .astype(str))
    sens = []
    for key, (_, r, _) in sized.items():
        for name in SENSITIVITY_NAMES if config.sensitivities else ():
            value = r.sensitivities.get(name)

            def cell(axis, value=value):
                if not value:
                    return "no design"
                x = value[axis]
                return x if math.isfinite(x) else "not defined (the step leaves the stable side)"

            sens.append({"option": key, "parameter": name,
                         "d log bandwidth / d log parameter": cell("bandwidth"),
                         "d log stiffness / d log parameter": cell("stiffness")})
    if sens:
        result.add_table("sensitivities", "Sensitivity of the sized bandwidth and stiffness "
                         "factor to each parameter (d log / d log, -)", pd.DataFrame(sens))
    trade = []
    for key, (s, r, _) in sized.items():
        if not r.feasible:
            continue
        problem = s.problem()
        for factor in config.trade_factors:
            t = stiffness_at(problem, r.bandwidth_hz * factor)
            trade.append({"option": key, "bandwidth_factor": factor,
                          "bandwidth_hz": t.bandwidth_hz,
                          "least_interface_hz": s.interface_hz(t.stiffness)
                          if math.isfinite(t.stiffness) else "none in range",
                          "binding": t.binding,
                          "error_arcsec": t.error_rad / RAD_PER_ARCSEC
                          if math.isfinite(t.error_rad) else "no design in range"})
    result.add_table("trade", "Trade curve: least interface frequency (Hz) meeting every "
                     "constraint at bandwidths (Hz) above the sized one, and the error (arcsec) "
                     "there", pd.DataFrame(trade))
    result.notes.append(
        "Method: " + next(iter(sized.values()))[1].method + ". The interface sized is the one "
        "Table 4-1 sizes (5-6 gimbal-telescope for IOG and SEPB, 2-3 pallet for the Floated "
        "Pallet); its stiffness scales at constant damping ratio from the parameter file. "
        "Sensitivities: implicit-function theorem on the constraints binding at the answer, "
        "forward differences over 2 %.")
    for key, (_, r, rec) in sized.items():
        if r.feasible:
            result.notes.append(
                f"{key}: {_fmt(r.bandwidth_hz)} Hz ({r.bandwidth_binding}), interface "
                f"{_fmt(rec['interface_hz'])} Hz ({r.stiffness_binding}); margins "
                f"{r.margins.gain_margin_db:.3g} dB, {r.margins.phase_margin_deg:.3g} deg, "
                f"disk {r.margins.disk_margin:.3g}.")
        else:
            result.notes.append(f"{key}: {r.infeasible_reason}.")
    return result

