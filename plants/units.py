"""Units at the edge: one pint registry, and conversion of parameter text to SI floats.

Parameter files carry quantities as text (``"2.5e3 N/m"``, ``"1.26 in"``,
``"65 deg"``). Inside arcsec every number is an SI float (angles in rad,
frequencies in Hz, which pint treats as 1/s).

Quantity text is read strictly: the magnitude must be a plain decimal number
(or a bracketed list of them) of at most :data:`MAX_NUMBER_CHARS` characters,
and the unit a plain unit expression of at most :data:`MAX_UNIT_CHARS`. pint
never evaluates the text as an expression, so ``"10**400 kg"``, a bare ``"kg"``
or a 100,000-digit number are refused at once instead of overflowing, becoming
1 kg or hanging the parser. Dimensionless units (``percent``, ``ppm``) are
converted to their value: ``"0.7 percent"`` is 0.007.
"""

from __future__ import annotations

import functools
import math
import re

import numpy as np
import pint

ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
ureg.formatter.default_format = "~P"

#: Named dimensions used by the parameter schemas, with an example unit for messages.
DIMENSIONS: dict[str, str] = {
    "mass": "kg",
    "inertia": "kg*m^2",
    "length": "m",
    "angle": "deg",
    "frequency": "Hz",
    "dimensionless": "",
    "stiffness": "N/m",
    "damping": "N*s/m",
    "rot_stiffness": "N*m/rad",
    "rot_damping": "N*m*s/rad",
    "stiffness_per_hz2": "N/m/Hz^2",
    "damping_per_hz": "N*s/m/Hz",
    "rot_stiffness_per_hz2": "N*m/rad/Hz^2",
    "rot_damping_per_hz": "N*m*s/rad/Hz",
    "rate_gain": "N*m*s/rad",
    "position_gain": "N*m/rad",
    "integral_gain": "N*m/rad/s",
    "force": "N",
    "torque": "N*m",
    "time": "s",
    "rate": "rad/s",
}

#: SI unit in which each dimension is stored internally.
SI_UNITS: dict[str, str] = {
    "mass": "kg",
    "inertia": "kg*m^2",
    "length": "m",
    "angle": "rad",
    "frequency": "Hz",
    "dimensionless": "",
    "stiffness": "N/m",
    "damping": "N*s/m",
    "rot_stiffness": "N*m/rad",
    "rot_damping": "N*m*s/rad",
    "stiffness_per_hz2": "N/m/Hz^2",
    "damping_per_hz": "N*s/m/Hz",
    "rot_stiffness_per_hz2": "N*m/rad/Hz^2",
    "rot_damping_per_hz": "N*m*s/rad/Hz",
    "rate_gain": "N*m*s/rad",
    "position_gain": "N*m/rad",
    "integral_gain": "N*m/rad/s",
    "force": "N",
    "torque": "N*m",
    "time": "s",
    "rate": "rad/s",
}


#: Physically sane magnitudes per dimension, in SI: a nonzero value must have
#: ``lo <= |value| <= hi``. They are far wider than any pointing system needs and
#: exist to refuse nonsense such as a 1e300 kg mass or a 1e-300 N/m spring.
SANE_RANGES: dict[str, tuple[float, float]] = {
    "mass": (1e-6, 1e9),
    "inertia": (1e-9, 1e12),
    "length": (1e-9, 1e6),
    "angle": (0.0, 4 * math.pi),
    "frequency": (1e-9, 1e9),
    "dimensionless": (0.0, 1e9),
    "stiffness": (1e-9, 1e15),
    "damping": (1e-12, 1e12),
    "rot_stiffness": (1e-9, 1e15),
    "rot_damping": (1e-12, 1e12),
    "stiffness_per_hz2": (1e-12, 1e15),
    "damping_per_hz": (1e-12, 1e12),
    "rot_stiffness_per_hz2": (1e-12, 1e15),
    "rot_damping_per_hz": (1e-12, 1e12),
    "rate_gain": (1e-12, 1e15),
    "position_gain": (1e-12, 1e15),
    "integral_gain": (1e-12, 1e15),
    "force": (1e-9, 1e9),
    "torque": (1e-9, 1e9),
    "time": (1e-9, 1e9),
    "rate": (1e-12, 1e6),
}

#: Longest number text read (digits, sign, point and exponent).
MAX_NUMBER_CHARS = 40
#: Longest unit text read.
MAX_UNIT_CHARS = 64
#: Longest quantity text read (a list of numbers and its unit).
MAX_TEXT_CHARS = 4096
#: Most numbers in one bracketed list.
MAX_LIST_ITEMS = 64

_NUMBER = re.compile(r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
                     r"|nan|infinity|inf)", re.IGNORECASE)
_UNIT = re.compile(r"[A-Za-z0-9_%\u00b5\u00b0(][A-Za-z0-9_%\u00b5\u00b0 */^().-]*")


class QuantityTextError(ValueError):
    """Quantity text that is not a number (or list) followed by a unit; the message says why."""


def sane_range_text(dimension: str) -> str:
    """The sane range of ``dimension`` in words, e.g. ``"|value| 1e-06 to 1e+09 kg, or 0"``.

    Parameters
    ----------
    dimension : str
        A key of :data:`SI_UNITS` (``"mass"``, ``"rot_stiffness"``, ...).

    Returns
    -------
    str
        The range of :data:`SANE_RANGES` in the SI unit of ``dimension`` (angles in deg).
    """
    lo, hi = SANE_RANGES[dimension]
    unit = SI_UNITS[dimension] or "(dimensionless)"
    if dimension == "angle":
        return "|value| up to 720 deg"
    return (f"|value| {lo:.0e} to {hi:.0e} {unit}, or 0" if lo > 0
            else f"|value| up to {hi:.0e} {unit}")


def is_sane(si_value: float, dimension: str) -> bool:
    """Whether an SI value lies in the sane range of its dimension (0 always does).

    Parameters
    ----------
    si_value : float
        The value in the SI unit of ``dimension`` (:data:`SI_UNITS`, e.g. kg, rad, N*m/rad).
    dimension : str
        A key of :data:`SI_UNITS` (``"mass"``, ``"rot_stiffness"``, ...).

    Returns
    -------
    bool
        True when ``si_value`` is 0 or ``lo <= |si_value| <= hi`` of :data:`SANE_RANGES`.
    """
    lo, hi = SANE_RANGES[dimension]
    return si_value == 0 or lo <= abs(si_value) <= hi


def parse_number(text: str) -> float:
    """A plain decimal number (``"2.5e3"``, ``"-1"``, ``"nan"``) as a float; nothing else.

    Parameters
    ----------
    text : str
        The number text (no unit), at most :data:`MAX_NUMBER_CHARS` characters.

    Returns
    -------
    float
        The number (in whatever unit the text came with; none is applied here).

    Raises
    ------
    QuantityTextError
        If the text is too long or not a plain decimal number.
    """
    text = text.strip()
    if len(text) > MAX_NUMBER_CHARS:
        raise QuantityTextError(f"number text of {len(text)} characters is too long "
                                f"(at most {MAX_NUMBER_CHARS})")
    if not _NUMBER.fullmatch(text):
        raise QuantityTextError(f"{text!r} is not a number")
    return float(text)


def parse_number_list(text: str, nested: bool = True) -> list:
    """``"[1, 2.5, 3e2]"`` as a list of floats, ``"[[1, 0], [0, 1]]"`` as a list of rows.

    Parameters
    ----------
    text : str
        Bracketed list (no unit); each list holds at least one and at most
        :data:`MAX_LIST_ITEMS` numbers.
    nested : bool, optional
        Whether rows may nest (one level at most).

    Returns
    -------
    list
        Floats, or lists of floats for rows (no unit applied).

    Raises
    ------
    QuantityTextError
        If a bracket is missing, a list is empty or too long, lists nest too deep, or an
        item is not a number (:func:`parse_number`).
    """
    text = text.strip()
    if not (text.startswith("[") and text.endswith("]")):
        raise QuantityTextError(f"unclosed '[' in {text[:40]!r}")
    inner = text[1:-1].strip()
    if inner.startswith("["):
        if not nested:
            raise QuantityTextError("lists nest one level at most")
        rows = top_level_items(inner)
        if len(rows) > MAX_LIST_ITEMS:
            raise QuantityTextError(f"list of {len(rows)} rows is too long (at most "
                                    f"{MAX_LIST_ITEMS})")
        return [parse_number_list(row, nested=False) for row in rows]
    items = inner.split(",")
    if len(items) > MAX_LIST_ITEMS:
        raise QuantityTextError(f"list of {len(items)} items is too long (at most "
                                f"{MAX_LIST_ITEMS})")
    if items and not items[-1].strip():
        items = items[:-1]  # a trailing comma
    if not items:
        raise QuantityTextError("empty list")
    return [parse_number(x) for x in items]


def top_level_items(text: str, pairs: str = "[]") -> list[str]:
    """``"[1, 2], [3, 4]"`` -> ``["[1, 2]", "[3, 4]"]``: split at commas outside brackets.

    Parameters
    ----------
    text : str
        Comma-separated items; a trailing comma adds no item.
    pairs : str, optional
        Opening and closing brackets, alternating (``"[]"``, or ``"()[]"`` for both kinds).

    Returns
    -------
    list of str
        The items, unstripped.

    Raises
    ------
    QuantityTextError
        If a closing bracket has no opening one.
    """
    items, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += _depth_step(ch, pairs)
        if depth < 0:
            raise QuantityTextError(f"unmatched '{ch}' in {text[:40]!r}")
        if ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    if items and not items[-1].strip():
        items = items[:-1]  # a trailing comma
    return items


def closing_bracket(text: str, pairs: str = "[]") -> int:
    """Index of the bracket that closes the one at ``text[0]``, or -1 when none does.

    Parameters
    ----------
    text : str
        Text that starts with an opening bracket of ``pairs``.
    pairs : str, optional
        Opening and closing brackets, alternating, as :func:`top_level_items`.

    Returns
    -------
    int
        The index, or -1.
    """
    depth = 0
    for i, ch in enumerate(text):
        depth += _depth_step(ch, pairs)
        if depth == 0:
            return i
    return -1


def _depth_step(ch: str, pairs: str) -> int:
    """+1 for an opening bracket of ``pairs``, -1 for a closing one, else 0."""
    return (ch in pairs[0::2]) - (ch in pairs[1::2])


@functools.lru_cache(maxsize=1024)
def parse_unit(text: str) -> pint.Unit:
    """A unit expression such as ``"N*m/rad"`` or ``"percent"``; ``""`` is dimensionless.

    Parameters
    ----------
    text : str
        The unit text, at most :data:`MAX_UNIT_CHARS` characters.

    Returns
    -------
    pint.Unit
        The unit of :data:`ureg`.

    Raises
    ------
    QuantityTextError
        If the text is too long, not a plain unit expression, or names an unknown unit.
    """
    text = text.strip()
    if not text:
        return ureg.dimensionless
    if len(text) > MAX_UNIT_CHARS:
        raise QuantityTextError(f"unit text of {len(text)} characters is too long "
                                f"(at most {MAX_UNIT_CHARS})")
    if not _UNIT.fullmatch(text):
        raise QuantityTextError(f"{text!r} is not a unit")
    try:
        unit = ureg.parse_units(text)
    except pint.UndefinedUnitError as exc:
        raise QuantityTextError(f"unknown unit {text!r} ({exc})") from None
    except Exception:  # noqa: BLE001 - pint raises many types on malformed expressions
        raise QuantityTextError(f"{text!r} is not a unit") from None
    return unit


def split_quantity(text: str) -> tuple[float | list[float], str]:
    """``"72496 kg"`` -> ``(72496.0, "kg")``; ``"[1, 2] m"`` -> ``([1.0, 2.0], "m")``.

    Parameters
    ----------
    text : str
        Quantity text: a number or bracketed list, then a unit (which may be empty).

    Returns
    -------
    magnitude : float or list
        The number(s) in the unit of the text (not converted).
    unit : str
        The unit text, checked by :func:`parse_unit`.

    Raises
    ------
    QuantityTextError
        On anything else, including a bare unit (``"kg"``) and an unclosed bracket
        (raised by :func:`parse_quantity_text` and the parsers it calls).
    """
    mag_text, unit = parse_quantity_text(text)
    magnitude = (parse_number_list(mag_text) if mag_text.startswith("[")
                 else parse_number(mag_text))
    if unit:
        parse_unit(unit)
    return magnitude, unit


def to_si(magnitude, unit: str, dimension: str) -> float:
    """Convert ``magnitude`` given in ``unit`` to the SI unit of ``dimension``.

    Parameters
    ----------
    magnitude : float or list
        Value(s) in ``unit``.
    unit : str
        Unit text (``""`` is dimensionless).
    dimension : str
        A key of :data:`SI_UNITS` (``"mass"``, ``"rot_stiffness"``, ...).

    Returns
    -------
    float or numpy.ndarray
        The value(s) in the SI unit of ``dimension`` (kg, rad, N*m/rad, ...).

    Raises
    ------
    pint.DimensionalityError
        When the unit has the wrong dimension (raised by pint).
    pint.UndefinedUnitError
        For an unknown unit name (raised by pint).
    """
    factor = _si_factor(unit, dimension)
    if isinstance(magnitude, list | tuple | np.ndarray):
        return np.asarray(magnitude, dtype=float) * factor
    return magnitude * factor


@functools.lru_cache(maxsize=1024)
def _si_factor(unit: str, dimension: str) -> float:
    """What one ``unit`` is in the SI unit of ``dimension`` (every unit here is a pure
    multiple: no offset units such as degrees Celsius)."""
    q = ureg.Quantity(1.0, ureg.parse_units(unit) if unit else ureg.dimensionless)
    return float(q.to(SI_UNITS[dimension] or ureg.dimensionless).magnitude)


def unit_dimensionality(unit: str) -> str:
    """The dimensionality of unit text, for messages (``"[length]"``).

    Parameters
    ----------
    unit : str
        Unit text, as :func:`parse_unit`.

    Returns
    -------
    str
        pint's dimensionality, or ``"dimensionless"`` for empty text.
    """
    return str(parse_unit(unit).dimensionality) if unit else "dimensionless"


def parse_quantity_text(text: str) -> tuple[str, str]:
    """Split ``"72496 kg"`` (or ``"-1kg"``, ``"[1, 2] m"``) into magnitude and unit text.

    Parameters
    ----------
    text : str
        Quantity text, at most :data:`MAX_TEXT_CHARS` characters.

    Returns
    -------
    magnitude_text : str
        The number or bracketed list, unparsed.
    unit_text : str
        The unit, unparsed; may be empty.

    Raises
    ------
    QuantityTextError
        For empty or overlong text and an unclosed bracket.
    """
    text = text.strip()
    if not text:
        raise QuantityTextError("empty value")
    if len(text) > MAX_TEXT_CHARS:
        raise QuantityTextError(f"value text of {len(text)} characters is too long "
                                f"(at most {MAX_TEXT_CHARS})")
    if text.startswith("["):
        close = closing_bracket(text)
        if close < 0:
            raise QuantityTextError(f"unclosed '[' in {text[:40]!r}")
        return text[: close + 1], text[close + 1 :].strip()
    number = _NUMBER.match(text)
    if number is None:
        parts = text.split(None, 1)
        return parts[0], (parts[1].strip() if len(parts) > 1 else "")
    return number.group(), text[number.end():].strip()
