"""How one value prints in the report: 4 significant figures, yes/no, words for gaps.

The report shows numbers to 4 significant figures (the CSV and JSON files keep
full precision), booleans as yes/no, and a missing value (NaN, None) as
``n/a`` with a footnote saying why. Infinities print as ``∞`` with their own
footnote. Text keeps its words; identifier-like codes (``Solve_Succeeded``)
lose their underscores. :func:`column_is_numeric` decides a column's alignment.
"""

from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass

import numpy as np

SIGNIFICANT = 4
#: Footnotes for the marks that stand for a value that is not a finite number.
MISSING = "n/a"
INFINITE = "∞"
FOOTNOTES = {
    MISSING: "n/a: no value in this row (the quantity does not apply to it or was not "
             "computed; the CSV file leaves the cell empty).",
    INFINITE: "∞: unbounded, no finite value (for example an unstable case or a "
              "requirement never met).",
}
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_CODE_LIKE = re.compile(r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)+$")


@dataclass(frozen=True)
class Cell:
    """A formatted value: its text, whether it is a number, and the footnote mark it needs."""

    text: str
    numeric: bool = False
    footnote: str | None = None


def number(value: float, significant: int = SIGNIFICANT) -> str:
    """``value`` to ``significant`` figures; powers of ten as ``1.17×10⁸`` outside 1e-3..1e6.

    Between ``10**significant`` and 1e6 the value prints as a whole number (``14000``).
    """
    if value == 0:
        return "0"
    if 10 ** significant <= abs(value) < 1e6:
        return f"{value:.0f}"
    text = f"{value:.{significant}g}"
    if "e" not in text:
        return text
    mantissa, exponent = text.split("e")
    power = str(int(exponent)).translate(_SUPERSCRIPT)
    return f"{mantissa}×10{power}"


def cell(value) -> Cell:
    """The report's rendering of one table value."""
    if isinstance(value, np.generic):
        value = value.item()
    if value is None:
        return Cell(MISSING, footnote=MISSING)
    if isinstance(value, bool):
        return Cell("yes" if value else "no")
    if isinstance(value, numbers.Integral):
        return Cell(str(value), numeric=True)
    if isinstance(value, numbers.Real):
        value = float(value)
        if math.isnan(value):  # aligned by its column, like None: the cache stores both alike
            return Cell(MISSING, footnote=MISSING)
        if math.isinf(value):
            return Cell(INFINITE if value > 0 else "−" + INFINITE, numeric=True,
                        footnote=INFINITE)
        return Cell(number(value).replace("-", "−"), numeric=True)
    if isinstance(value, list | tuple):
        return Cell(", ".join(cell(v).text for v in value))
    text = str(value)
    if text.lower() in ("nan", "none", ""):
        return Cell(MISSING, footnote=MISSING)
    if _CODE_LIKE.match(text):
        text = text.replace("_", " ")
    return Cell(text)


def column_is_numeric(values) -> bool:
    """True when every present value of a column is a number (booleans are not numbers)."""
    cells = [cell(v) for v in values]
    present = [c for c in cells if c.footnote != MISSING]
    return bool(present) and all(c.numeric for c in present)


def percent(fraction: float, signed: bool = False) -> str:
    """A fraction as a percentage to 3 significant figures (``0.15`` -> ``15 %``).

    ``signed`` writes the sign of a deviation (``+1.2 %``); values under 0.01 %
    keep 2 significant figures in powers of ten.
    """
    if math.isnan(fraction):
        return MISSING
    if math.isinf(fraction):
        return INFINITE if fraction > 0 else "−" + INFINITE
    value = 100 * fraction
    text = f"{value:.3g}" if abs(value) >= 0.01 or value == 0 else number(value, 2)
    if "e" in text:
        text = number(value, 3)
    if signed and value > 0:
        text = "+" + text
    return text.replace("-", "−") + " %"
