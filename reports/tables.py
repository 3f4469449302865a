"""Lay a study table out so that it fits the printed page.

A table is measured in characters of the report's table font: a number cannot
wrap, so its column needs its widest value; a text column can wrap between
words. A table that fits the page width prints as it is. A wider one with few
rows is transposed (its rows become columns, as with one row per option); one
that still does not fit is split into column groups, each repeating the key
columns (the leading text columns) so every part reads on its own. The HTML
uses the same parts inside horizontally scrolling containers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import pandas as pd

from arcsec.reports.format import FOOTNOTES, Cell, cell, column_is_numeric
from arcsec.reports.labels import label

#: Printable width of a portrait A4 page (15 mm margins) in characters of the 8 pt
#: table font (DejaVu Sans, about 0.6 em a character), less a safety allowance.
PAGE_CHARS = 104
#: The same width in characters of page 1's 7 pt table font.
SUMMARY_CHARS = PAGE_CHARS * 8 // 7
#: Characters a cell's padding and rule take.
CELL_PAD = 2
#: A text column is never narrowed below this many characters (or its longest word).
TEXT_MIN = 14
#: A header wraps between words down to its longest word, but not below this many characters.
HEADER_MIN = 8
#: Tables with at most this many rows may be transposed.
TRANSPOSE_MAX_ROWS = 8
#: At most this many leading text columns count as the key repeated in each part.
MAX_KEYS = 2


@dataclass
class Part:
    """One printable block of a table: header labels and rows of formatted cells.

    ``right[j]`` aligns header ``j`` right; a cell aligns right when it is numeric.
    """

    header: list[str]
    right: list[bool]
    rows: list[list[Cell]]
    note: str = ""


@dataclass
class Layout:
    """A table as printable parts, with the footnotes its marks need."""

    parts: list[Part]
    footnotes: list[str] = field(default_factory=list)
    transposed: bool = False


@dataclass
class _Column:
    header: str
    numeric: bool
    cells: list[Cell]

    @property
    def width(self) -> int:
        """Least characters the column needs (headers wrap between words; numbers never)."""
        need = header_width(self.header)
        for c in self.cells:
            need = max(need, text_width(c.text, not c.numeric))
        return need + CELL_PAD


def header_width(text: str) -> int:
    """Least characters a header needs: it wraps between words, down to :data:`HEADER_MIN`."""
    longest = max((len(w) for w in text.split()), default=0)
    return max(longest, min(len(text), HEADER_MIN))


def text_width(text: str, wraps: bool) -> int:
    """Least characters ``text`` needs: its longest word if it may wrap, else all of it."""
    if not wraps:
        return len(text)
    longest = max((len(w) for w in text.split()), default=0)
    return max(longest, min(len(text), TEXT_MIN))


def _columns(frame: pd.DataFrame) -> list[_Column]:
    """Labelled, formatted columns: numbers align right, and so does every cell
    (``n/a`` too) of a column of numbers."""
    out = []
    for col in frame.columns:
        values = frame[col].tolist()
        numeric = column_is_numeric(values)
        cells = [cell(v) for v in values]
        out.append(_Column(label(str(col)), numeric, [
            dataclasses.replace(c, numeric=True) if numeric else c for c in cells]))
    return out


def _fits(columns: list[_Column], chars: int) -> bool:
    return sum(c.width for c in columns) <= chars


def _transposed(columns: list[_Column]) -> list[_Column]:
    """Rows become columns, headed by the first column's values; row labels lead."""
    head, rest = columns[0], columns[1:]
    out = [_Column("", False, [Cell(c.header) for c in rest])]
    for i, h in enumerate(head.cells):
        out.append(_Column(h.text, True, [c.cells[i] for c in rest]))
    return out


def layout(frame: pd.DataFrame, chars: int = PAGE_CHARS) -> Layout:
    """The parts ``frame`` prints as within ``chars`` characters of page width."""
    columns = _columns(frame)
    marks = {c.footnote for col in columns for c in col.cells if c.footnote}
    footnotes = [text for mark, text in FOOTNOTES.items() if mark in marks]
    if not columns or _fits(columns, chars):
        return Layout([_part(columns)], footnotes)
    n_rows = len(frame)
    if 0 < n_rows <= TRANSPOSE_MAX_ROWS and len(columns) > n_rows + 1:
        flipped = _transposed(columns)
        if _fits(flipped, chars):
            part = _part(flipped, f"transposed: one column per {columns[0].header.lower()}")
            return Layout([part], footnotes, transposed=True)
    return Layout(_split(columns, chars), footnotes)


def _part(columns: list[_Column], note: str = "") -> Part:
    n = len(columns[0].cells) if columns else 0
    return Part([c.header for c in columns], [c.numeric for c in columns],
                [[c.cells[i] for c in columns] for i in range(n)], note)


def _split(columns: list[_Column], chars: int) -> list[Part]:
    """Column groups that each fit, every one led by the key columns."""
    n_keys = 0
    while n_keys < min(MAX_KEYS, len(columns) - 1) and not columns[n_keys].numeric:
        n_keys += 1
    n_keys = max(n_keys, 1)
    keys, rest = columns[:n_keys], columns[n_keys:]
    key_width = sum(c.width for c in keys)
    groups: list[list[_Column]] = []
    current: list[_Column] = []
    used = key_width
    for col in rest:
        if current and used + col.width > chars:
            groups.append(current)
            current, used = [], key_width
        current.append(col)
        used += col.width
    if current:
        groups.append(current)
    parts, start = [], n_keys + 1
    for group in groups:
        end = start + len(group) - 1
        parts.append(_part(keys + group, f"part {len(parts) + 1} of {len(groups)}: columns "
                           f"{start}–{end} of {len(columns)}, key columns repeated"))
        start = end + 1
    return parts
