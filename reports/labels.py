"""Human column labels with units, from the study tables' keys (one place for all of them).

Study tables name their columns ``what_unit`` (``bandwidth_hz``,
``k_y_Nm_per_rad``). :func:`label` gives the report's heading for a key:
:data:`LABELS` where a key needs words of its own, otherwise a tidy reading of
the key, its unit suffix turned into a unit in parentheses
(``peak_arcsec`` -> ``Peak (arcsec)``). Keys that are already prose (they
contain a space) print unchanged.
"""

from __future__ import annotations

import re

#: Keys whose tidy reading would not say what they are.
LABELS = {
    "ms": "Peak sensitivity Ms (-)",
    "disk_alpha": "Disk margin α (-)",
    "verified_disk_alpha_min": "Verified disk margin α, least (-)",
    "grid_disk_margin": "Disk margin, grid (-)",
    "disk_margin": "Disk margin α (-)",
    "re": "Re (1/s)",
    "im": "Im (rad/s)",
    "f_eq11_hz": "f, eq. 11 (Hz)",
    "ours_f_eq11_hz": "Ours: f, eq. 11 (Hz)",
    "neutral_f_eq11_hz": "Neutral f, eq. 11 (Hz)",
    "seed_f_hz": "Seed: f (Hz)",
    "rel_dev": "Rel. deviation (-)",
    "power": "Power of s",
    "e2p_certified": "Energy-to-peak certified",
    "hinf_certified": "H∞ certified",
    "hinf_rad_per_N": "H∞ norm (rad/N)",
    "energy_to_peak_rad_per_Ns05": "Energy-to-peak gain (rad/(N·s^½))",
    "reduction_hinf_error_bound": "Reduction H∞ error bound (-)",
    "J2_over_J1": "J2/J1 (-)",
    "lmi_decay": "LMI decay rate (1/s)",
    "option": "Option",
    "meets_requirement": "Meets requirement",
    "from_study": "From study",
    "seconds": "Run time (s)",
}

#: Unit suffixes (as key tokens, longest first) and how they print.
UNITS = (
    (("Nm", "per", "rad"), "N·m/rad"),
    (("rad", "per", "Ns05"), "rad/(N·s^½)"),
    (("arcsec", "per", "cm"), "arcsec/cm"),
    (("N", "per", "m"), "N/m"),
    (("rad", "per", "N"), "rad/N"),
    (("rad", "per", "s"), "rad/s"),
    (("per", "s"), "1/s"),
    (("kgm2",), "kg·m²"),
    (("Nm",), "N·m"),
    (("nm",), "N·m"),
    (("nms",), "N·m·s/rad"),
    (("hz",), "Hz"),
    (("Hz",), "Hz"),
    (("deg",), "deg"),
    (("arcsec",), "arcsec"),
    (("rad",), "rad"),
    (("db",), "dB"),
    (("dB",), "dB"),
    (("kg",), "kg"),
    (("cm",), "cm"),
    (("m",), "m"),
    (("s",), "s"),
    (("ms",), "ms"),
    (("seconds",), "s"),
    (("N",), "N"),
    (("percent",), "%"),
)

#: Tokens printed in a fixed spelling (acronyms, symbols, abbreviations).
WORDS = {
    "iog": "IOG", "sepb": "SEPB", "fp": "FP", "rpe": "RPE", "ape": "APE", "cmg": "CMG",
    "lmi": "LMI", "hinf": "H∞", "cm": "CM", "rel": "rel.", "diff": "difference",
    "dev": "deviation", "err": "error", "eq": "eq.", "max": "max", "min": "min", "vs": "vs",
    "re": "Re", "im": "Im", "pid": "PID", "rss": "RSS", "psd": "PSD", "dof": "DOF", "lqr": "LQR",
}
_DECIMAL = re.compile(r"^(\d+)p(\d+)([a-z]*)$")   # 0p1hz -> 0.1 Hz
_NUMBERED = re.compile(r"^([a-z]+)(\d+)$")          # set1 -> set 1, eq11 -> eq. 11
_UNIT_WORDS = {u[0]: text for u, text in UNITS if len(u) == 1}


def label(key: str) -> str:
    """The heading for column ``key``: its :data:`LABELS` entry or a tidy reading of it."""
    if key in LABELS:
        return LABELS[key]
    if " " in key or not key:
        return key
    return tidy(key)


def tidy(key: str) -> str:
    """``what_unit`` as words with the unit in parentheses: ``look_angle_deg`` -> Look angle (deg).

    A unit token inside the key moves to the end (``peak_arcsec_5ms`` -> Peak, 5 ms
    (arcsec)); ``table_2_4`` reads Table 2-4; ``k_y`` stays a symbol.
    """
    tokens = [t for t in key.replace("-", "_").split("_") if t]
    unit, tail = "", []
    for suffix, text in UNITS:
        n = len(suffix)
        if len(tokens) > n and tuple(tokens[-n:]) == suffix:
            tokens, unit = tokens[:-n], text
            break
    else:
        inner = [i for i, t in enumerate(tokens[1:], 1) if t in _UNIT_WORDS]
        if inner:
            i = inner[-1]
            tokens, unit, tail = tokens[:i], _UNIT_WORDS[tokens[i]], tokens[i + 1:]
    words = _words(tokens)
    if unit == "s" and key.endswith("seconds"):
        words.append("run time")   # bisection_seconds: how long the method took
    if words and words[0][:1].islower() and len(words[0]) > 1 and "_" not in words[0]:
        words[0] = words[0][0].upper() + words[0][1:]
    text = " ".join(words).replace(" over ", "/")
    if tail:
        text += ", " + " ".join(_words(tail))
    return f"{text} ({unit})" if unit else text


def _words(tokens: list[str]) -> list[str]:
    """Tokens as words; runs of numbers after ``table``/``fig`` join as ``2-4``."""
    words: list[str] = []
    for i, token in enumerate(tokens):
        if token.isdigit() and i >= 2 and tokens[i - 1].isdigit() and tokens[i - 2] in (
                "table", "fig"):
            words[-1] += f"-{token}"
        elif len(token) == 1 and token.isalpha() and i == 1 and len(tokens[0]) == 1:
            words[-1] += f"_{token}"   # k_y
        else:
            words.append(_word(token))
    return words


def _word(token: str) -> str:
    if token in WORDS:
        return WORDS[token]
    if (m := _DECIMAL.match(token)) and (m.group(3) in _UNIT_WORDS or not m.group(3)):
        unit = _UNIT_WORDS.get(m.group(3), "")
        return f"{m.group(1)}.{m.group(2)}" + (f" {unit}" if unit else "")
    if token[:1].isdigit() and (rest := token.lstrip("0123456789")) in _UNIT_WORDS:
        return f"{token[:len(token) - len(rest)]} {_UNIT_WORDS[rest]}"   # 1arcsec -> 1 arcsec
    if (m := _NUMBERED.match(token)) and m.group(1) in ("set", "eq", "gyro", "case", "row"):
        return f"{_word(m.group(1))} {m.group(2)}"
    return token
