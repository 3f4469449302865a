"""Study settings from text: each ``Config`` field is read by its type annotation, within a range.

``arcsec run STUDY --set KEY=VALUE`` gives settings as text. :func:`parse_setting`
reads the text by the field's annotation:

* ``bool``: ``true``/``false`` (also ``yes``/``no``, ``on``/``off``, ``1``/``0``);
* ``int``: digits only (``1.5`` and ``1e3`` are refused);
* ``float``: a plain decimal number (never an expression), finite;
* ``str``: printable text; ``Literal[...]``: one of the listed values;
* ``tuple[X, ...]``: one or more items, comma-separated, with or without
  ``(...)`` or ``[...]``; ``tuple[X, Y]``: exactly that many.

Every number must lie in the field's range. A study states a range in the
field's metadata, ``field(default=1.0, metadata={"range": Range(0, 100)})``
(or a plain ``(lo, hi)`` tuple for a closed range), and the allowed values of
a text or integer setting (or of a tuple's items) as
``metadata={"choices": KEYS}``; otherwise the range comes
from the unit suffix of the field's name (:data:`SUFFIX_RANGES`: ``_hz`` is a
frequency > 0, ``_deg`` an angle from -180 to 360 deg, ...), and integers are
counts >= 1 (seeds and ``workers`` >= 0). Errors are :class:`ParamError` with
the setting, the given text and the allowed form and range.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from dataclasses import dataclass

from arcsec.plants.params import ParamError
from arcsec.plants.units import (
    QuantityTextError,
    closing_bracket,
    parse_number,
    top_level_items,
)

#: Longest setting text read.
MAX_SETTING_CHARS = 4096
_INT = re.compile(r"[+-]?[0-9]{1,18}")
_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


@dataclass(frozen=True)
class Range:
    """Allowed numbers: ``lo``/``hi`` bounds (``None``: unbounded), open or closed, with a unit."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""

    def __contains__(self, x: float) -> bool:
        if not math.isfinite(x):
            return False
        if self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo)):
            return False
        return self.hi is None or not (x > self.hi or (self.hi_open and x == self.hi))

    def describe(self) -> str:
        """The range in words, e.g. ``"> 0 and <= 1e+06 Hz"``."""
        def shown(x):
            return str(x) if isinstance(x, int) else f"{x:g}"

        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {shown(self.lo)}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {shown(self.hi)}")
        text = " and ".join(parts) or "finite"
        return f"{text} {self.unit}".strip()


def _positive(hi: float, unit: str) -> Range:
    return Range(0.0, hi, lo_open=True, unit=unit)


#: Ranges by the unit suffix of a setting's name (the first match wins), for
#: fields without a ``range`` in their metadata.
SUFFIX_RANGES: tuple[tuple[str, Range], ...] = (
    ("_hz", _positive(1e6, "Hz")),
    ("_deg", Range(-180.0, 360.0, unit="deg")),
    ("_arcsec", _positive(1e6, "arcsec")),
    ("_per_s", _positive(1e7, "1/s")),
    ("_deg_s", _positive(1e6, "deg/s")),
    ("_s", _positive(1e7, "s")),
    ("_kg", _positive(1e9, "kg")),
    ("_kgm2", _positive(1e12, "kg*m^2")),
    ("_kg_m3", _positive(1e5, "kg/m^3")),
    ("_m2", _positive(1e9, "m^2")),
    ("_m", Range(-1e6, 1e6, unit="m")),
    ("_cm", Range(-1e8, 1e8, unit="cm")),
    ("_in", Range(-1e7, 1e7, unit="in")),
    ("_nm", _positive(1e12, "N*m")),
    ("_n", _positive(1e12, "N")),
    ("_w", _positive(1e12, "W")),
    ("factor", _positive(1e6, "")),
    ("factors", _positive(1e6, "")),
    ("ratio", _positive(1e6, "")),
    ("ratios", _positive(1e6, "")),
    ("tol", _positive(1.0, "")),
    ("fraction", Range(0.0, 10.0)),
    ("fractions", Range(0.0, 10.0)),
    ("share", Range(0.0, 1.0)),
)
#: Any other float: finite and of sane size.
ANY_FLOAT = Range(-1e12, 1e12)
#: Integers: counts, unless named as a seed or the worker count (0 = one per core).
COUNT = Range(1, 10**9)
SEED = Range(0, 2**32 - 1)
WORKERS = Range(0, 4096)


def setting_range(field: dataclasses.Field, kind: type) -> Range | None:
    """The range of a numeric field (``kind`` is ``int`` or ``float``), or ``None``."""
    declared = field.metadata.get("range")
    if isinstance(declared, Range):
        return declared
    if declared is not None:
        lo, hi = declared
        return Range(lo, hi)
    name = field.name
    if kind is int:
        return SEED if "seed" in name else WORKERS if name == "workers" else COUNT
    for suffix, rng in SUFFIX_RANGES:
        if name.endswith(suffix):
            return rng
    return ANY_FLOAT


def type_hints(config_type: type) -> dict[str, object]:
    """The resolved annotations of a Config dataclass (``from __future__`` strings resolved)."""
    return typing.get_type_hints(config_type)


def describe(annotation, rng: Range | None = None, choices: tuple | None = None) -> str:
    """The allowed form of a setting in words, e.g. ``"a number > 0 Hz"``."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if choices is not None and origin is not tuple:
        return "one of " + ", ".join(map(str, choices))
    if annotation is bool:
        return "true or false"
    if annotation is int:
        return f"an integer {rng.describe()}" if rng else "an integer"
    if annotation is float:
        return f"a number {rng.describe()}" if rng else "a number"
    if annotation is str:
        return "text"
    if origin is typing.Literal:
        return "one of " + ", ".join(str(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"one or more comma-separated items, each {describe(args[0], rng, choices)}"
        return f"{len(args)} comma-separated items, each {describe(args[0], rng, choices)}"
    raise TypeError(f"unsupported setting type {annotation!r}")


def _item_type(annotation) -> type | None:
    """The number type a range applies to (also inside tuples), or ``None``."""
    if annotation in (int, float):
        return annotation
    if typing.get_origin(annotation) is tuple:
        return _item_type(typing.get_args(annotation)[0])
    return None


def allowed(field: dataclasses.Field, annotation) -> str:
    """The allowed form and range of ``field``, in words."""
    kind = _item_type(annotation)
    return describe(annotation, setting_range(field, kind) if kind else None,
                    field.metadata.get("choices"))


def parse_setting(field: dataclasses.Field, annotation, text: str, origin: str = "--set"):
    """Read ``text`` as a value of ``field`` (annotated ``annotation``); ParamError if not."""
    rule = allowed(field, annotation)
    shown = text if len(text) <= 60 else text[:57] + "..."

    def fail(problem: str):
        raise ParamError(origin, field.name, problem, rule)

    if len(text) > MAX_SETTING_CHARS:
        fail(f"text of {len(text)} characters is too long (at most {MAX_SETTING_CHARS})")
    if any(not ch.isprintable() for ch in text):
        fail(f"{shown!r} contains control characters")
    kind = _item_type(annotation)
    rng = setting_range(field, kind) if kind else None
    try:
        value = _parse(annotation, text.strip(), rng, field.metadata.get("choices"))
    except ValueError as exc:
        fail(f"{shown!r} {exc}")
    return value


def _parse(annotation, text: str, rng: Range | None, choices: tuple | None):
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is tuple:
        return _parse_tuple(args, text, rng, choices)
    value = _parse_item(annotation, text, rng)
    if choices is not None and value not in choices:
        raise ValueError("is not one of the allowed values")
    return value


def _parse_item(annotation, text: str, rng: Range | None):
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if annotation is bool:
        if text.lower() in _TRUE:
            return True
        if text.lower() in _FALSE:
            return False
        raise ValueError("is not true or false")
    if annotation is int:
        if not _INT.fullmatch(text):
            raise ValueError("is not an integer")
        value = int(text)
    elif annotation is float:
        try:
            value = parse_number(text)
        except QuantityTextError:
            raise ValueError("is not a plain number (digits, point, exponent)") from None
    elif annotation is str:
        return text
    elif origin is typing.Literal:
        for choice in args:
            if text == str(choice):
                return choice
        raise ValueError("is not one of the allowed values")
    else:
        raise TypeError(f"unsupported setting type {annotation!r}")
    if value not in rng:
        raise ValueError("is out of range" if math.isfinite(value) else "is not finite")
    return value


#: Brackets a tuple setting and its items may use.
_BRACKETS = "()[]"


def _parse_tuple(args: tuple, text: str, rng: Range | None, choices: tuple | None) -> tuple:
    if text and text[0] in "([":
        end = closing_bracket(text, _BRACKETS)
        if end < 0:
            raise ValueError(f"has an unclosed '{text[0]}'")
        if end == len(text) - 1:
            text = text[1:-1]
    # commas inside brackets do not separate, so an item may hold "(1 Hz, 3.2 cm)"
    items = [x.strip() for x in top_level_items(text, _BRACKETS)]
    variadic = len(args) == 2 and args[1] is Ellipsis
    if variadic and not items:
        raise ValueError("has no items")
    if not variadic and len(items) != len(args):
        raise ValueError(f"has {len(items)} items, expected {len(args)}")
    types_ = [args[0]] * len(items) if variadic else list(args)
    out = []
    for i, (item_type, item) in enumerate(zip(types_, items, strict=True)):
        try:
            out.append(_parse(item_type, item, rng, choices))
        except ValueError as exc:
            raise ValueError(f"has item {i + 1} {item[:40]!r} that {exc}") from None
    return tuple(out)


def check_value(field: dataclasses.Field, annotation, value) -> str | None:
    """Why ``value`` (e.g. a study's default) breaks the field's type or range; ``None`` if not."""
    text = ", ".join(map(str, value)) if isinstance(value, tuple) else str(value)
    try:
        parsed = parse_setting(field, annotation, text)
    except ParamError as exc:
        return str(exc)
    return None if parsed == value else f"{field.name}: {value!r} reads back as {parsed!r}"


def type_name(annotation) -> str:
    """A short name of a setting's type: ``float``, ``tuple[float, ...]``, ``choice``."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Literal:
        return "choice"
    if origin is tuple:
        items = ", ".join("..." if a is Ellipsis else type_name(a) for a in args)
        return f"tuple[{items}]"
    return getattr(annotation, "__name__", str(annotation))


def settings_help(config_type: type) -> list[tuple[str, str, str, str]]:
    """``(name, type, default, allowed form)`` of every setting of a Config dataclass."""
    hints = type_hints(config_type)
    rows = []
    for f in dataclasses.fields(config_type):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        shown = (", ".join(map(str, default)) if isinstance(default, tuple)
                 else str(default).lower() if isinstance(default, bool) else str(default))
        rows.append((f.name, type_name(hints[f.name]), shown or '""', allowed(f, hints[f.name])))
    return rows

