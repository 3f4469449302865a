"""The command line's edges: ``KEY=VALUE`` options, one-line errors, cleaned text, results.

:class:`Parser` is an ``argparse`` parser whose usage errors are one line with
exit status 2 (and a JSON error object under ``--json``), like every other
input error. Everything printed to a terminal goes through :func:`printable`, so an escape
sequence in a parameter file's title or in a ``--set`` value cannot move the
cursor or recolour the terminal. :func:`input_error` prints the one-line
exit-2 message (and, under ``--json``, the error object on standard output).
:func:`result_lines` is what ``arcsec run`` shows of a result: its key table
(the first one) with units and 4 significant figures, its notes and a count of
its seed comparisons by status.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import textwrap
from pathlib import Path

#: C0 and C1 control characters except tab and newline, and the bidirectional overrides.
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")
#: Key-table rows shown; the CSV has all of them.
MAX_ROWS = 12
SIGNIFICANT = 4
#: Unit suffixes of column keys (as ``_``-separated tokens, longest first) and their text.
_UNITS = (
    (("Nm", "per", "rad"), "N*m/rad"), (("N", "per", "m"), "N/m"),
    (("arcsec", "per", "cm"), "arcsec/cm"), (("rad", "per", "s"), "rad/s"),
    (("per", "s"), "1/s"), (("m", "s"), "m/s"), (("kg", "m3"), "kg/m^3"),
    (("kgm2",), "kg*m^2"), (("Nm",), "N*m"), (("nm",), "N*m"), (("nms",), "N*m*s"),
    (("hz",), "Hz"), (("Hz",), "Hz"), (("deg",), "deg"), (("arcsec",), "arcsec"),
    (("rad",), "rad"), (("radps",), "rad/s"), (("s",), "s"), (("m",), "m"),
    (("cm",), "cm"), (("kg",), "kg"), (("N",), "N"), (("w",), "W"), (("m2",), "m^2"),
)


def printable(text: object) -> str:
    """``text`` as a string without control characters (tab and newline are kept)."""
    return _CONTROL.sub("", str(text))


def input_error(exc, as_json: bool = False, prog: str = "arcsec") -> int:
    """Print a ParamError as one line (and the JSON object under ``--json``); returns 2."""
    line = printable(str(exc)).replace("\n", " ").replace("\t", " ")
    print(f"{prog}: error: {line}", file=sys.stderr)
    if as_json:
        print(json.dumps(exc.to_json(), sort_keys=True))
    return 2


class Parser(argparse.ArgumentParser):
    """``argparse`` with one-line usage errors (exit 2; the JSON object under ``--json``)."""

    #: Set by the caller before parsing when ``--json`` is among the arguments.
    json_errors = False

    def error(self, message: str):
        from arcsec.plants.params import ParamError

        exc = ParamError("command line", None, message, f"see {self.prog} --help")
        sys.exit(input_error(exc, self.json_errors, prog=self.prog))


def key_value_pairs(pairs: list[str] | None, origin: str = "--set",
                    example: str = "KEY=VALUE") -> dict[str, str]:
    """``["a=1", "b = 2 Hz"]`` -> ``{"a": "1", "b": "2 Hz"}``; ParamError on an item without =."""
    from arcsec.plants.params import ParamError

    out = {}
    for item in pairs or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParamError(origin, None, f"expected KEY=VALUE, got {_cut(item)!r}",
                             f"KEY=VALUE, e.g. {origin} {example}")
        out[key.strip()] = value.strip()
    return out


def _cut(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def number(value) -> str:
    """A table cell: 4 significant figures, ``yes``/``no``, ``n/a`` for a missing value."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{SIGNIFICANT}g}"
    if hasattr(value, "item"):  # numpy scalar
        return number(value.item())
    return printable(value)


def label(key: str) -> str:
    """A column heading from a key: ``peak_arcsec`` -> ``peak (arcsec)``."""
    tokens = str(key).split("_")
    for suffix, unit in _UNITS:
        n = len(suffix)
        if len(tokens) > n and tuple(tokens[-n:]) == suffix:
            return printable(f"{' '.join(tokens[:-n])} ({unit})")
    return printable(" ".join(tokens))


def table_lines(caption: str, frame, max_rows: int = MAX_ROWS) -> list[str]:
    """A DataFrame as aligned text: numbers right-aligned, text left-aligned."""
    headers = [label(c) for c in frame.columns]
    rows = [[number(v) for v in row] for row in frame.head(max_rows).itertuples(index=False)]
    numeric = [all(_is_number(v) for v in frame[c].head(max_rows)) for c in frame.columns]
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(headers)]

    def line(cells):
        return "  ".join(c.rjust(w) if num else c.ljust(w)
                         for c, w, num in zip(cells, widths, numeric, strict=True)).rstrip()

    out = [printable(caption), "  " + line(headers)]
    out += ["  " + line(r) for r in rows]
    if len(frame) > max_rows:
        out.append(f"  ... {len(frame) - max_rows} more rows")
    return out


def _is_number(value) -> bool:
    return (isinstance(value, int | float) and not isinstance(value, bool)) or (
        hasattr(value, "dtype") and value.dtype.kind in "iuf")


def comparison_summary(comparisons) -> str:
    """``seed comparisons: 3 reproduced, 1 deviates (explained)`` (or ``none``)."""
    counts: dict[str, int] = {}
    for c in comparisons:
        counts[c.status] = counts.get(c.status, 0) + 1
    return "seed comparisons: " + (", ".join(f"{n} {s}" for s, n in counts.items()) or "none")


def result_lines(result, folder=None) -> list[str]:
    """What ``arcsec run`` prints of a result: title, key table, notes, comparison counts.

    ``folder`` is where the tables' CSV files were written (named for a cut table).
    """
    out = [printable(f"{result.name}: {result.title}")]
    if result.tables:
        key, (caption, frame) = next(iter(result.tables.items()))
        out += [""] + table_lines(caption, frame)
        if folder is not None and len(frame) > MAX_ROWS:
            out[-1] += printable(f" in {Path(folder) / f'{key}.csv'}")
    if result.notes:
        out += [""] + [textwrap.fill(printable(note), width=100, initial_indent="- ",
                                     subsequent_indent="  ") for note in result.notes]
    out += ["", comparison_summary(result.comparisons)]
    return out


def settings_lines(config_type: type) -> list[str]:
    """The settings of a study's Config: name, type, default and allowed form, one per line."""
    from arcsec.studies.framework.settings import settings_help

    rows = settings_help(config_type)
    if not rows:
        return ["  (this study has no settings)"]
    width = max(len(name) for name, *_ in rows)
    twidth = max(len(kind) for _, kind, *_ in rows)
    return [f"  {name:<{width}}  {kind:<{twidth}}  default {default}; {allowed}"
            for name, kind, default, allowed in rows]
