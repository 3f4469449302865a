"""The seed results the calibration fits: declared here, once, for every study.

The crew-force amplitude B and the gyro, torquer and CMG constants are not in
the OCR; the ``calibration`` study fits them to the seed results below. A
comparison with any of these results, in any study, is therefore a *fitted*
number, not a prediction: the runner relabels every comparison listed in
:data:`COMPARISONS` as ``fitted`` (its residual kept), whatever status the
study gave it, so a calibration target can never be counted as reproduced.
A test checks that every listed comparison exists, so the list cannot go stale.
"""

from __future__ import annotations

#: Rigid-structure peak-error targets (seed 000 H1, H2, H3, H9, H10), by calibration item.
RIGID = ("H1", "H2", "H3", "H9 (1 Hz, 3.2 cm)", "H9 (2 Hz, 8.9 cm)", "H10")
#: Table 4-1 neutral-stability rows fitted (the SEPB gimbal-gyro row is reported, not fitted).
TABLE_4_1 = ("iog-gimbal", "iog-telescope", "sepb-telescope", "fp-case2")

_CALIBRATION = {f"{t} peak crew-motion error": f"seed000:{t.split(' ')[0]}" for t in RIGID}
_CALIBRATION |= {f"{k} neutral interface frequency (calibration target)":
                 f"seed000:Table 4-1 {k}" for k in TABLE_4_1}

#: study -> {comparison item -> the fitted seed result it restates}.
COMPARISONS: dict[str, dict[str, str]] = {
    "calibration": _CALIBRATION,
    "flex-table-4-1": {f"{k} interface {what}": f"seed000:Table 4-1 {k}"
                       for k in TABLE_4_1 for what in ("frequency (eq 11/12)", "stiffness")},
    "iog-look-angle": {"H1 IOG 0 deg, 2 Hz peak error": "seed000:H1",
                       "H2 IOG 65 deg, 2 Hz peak error": "seed000:H2"},
    "iog-suspension": {"H3 IOG 65 deg, 2 Hz, stiffness x1/20": "seed000:H3"},
    "sepb-cm-offset": {"H9 CM offset for 1 arcsec at 1 Hz": "seed000:H9",
                       "H9 CM offset for 1 arcsec at 2 Hz": "seed000:H9",
                       "H9 offset ratio 2 Hz / 1 Hz": "seed000:H9"},
    "fp-pointing": {"H10 FP bandwidth for 1 arcsec": "seed000:H10"},
}


def fitted_reason(study: str, item: str) -> str | None:
    """Why comparison ``item`` of ``study`` is a fitted number, or None when it is not one."""
    target = COMPARISONS.get(study, {}).get(item)
    if target is None:
        return None
    return (f"calibration target ({target}): the lost constants are fitted to it, so this is a "
            "residual of the fit, not a prediction (see the calibration study's leave-one-out "
            "table for how well it is predicted when held out)")
