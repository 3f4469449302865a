"""The shape every study has: a name, the seed items it reproduces, a config, ``run``.

A study module defines ``NAME``, ``TITLE``, ``REPRODUCES`` (seed item ids such as
``seed000:H7``), a frozen dataclass ``Config`` with defaults, and
``run(config) -> StudyResult``. Results hold pandas tables, matplotlib figures and
:class:`SeedComparison` rows: the seed's value beside ours, the relative
deviation, a status and a note.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import pandas as pd

REPRODUCED = "reproduced"
DEVIATES = "deviates (explained)"
NOT_REPRODUCIBLE = "not reproducible from the seed"
STATUSES = (REPRODUCED, DEVIATES, NOT_REPRODUCIBLE)


@dataclass(frozen=True)
class SeedComparison:
    """One seed number beside ours. ``rel_dev = (ours - seed) / |seed|``.

    The status is ``reproduced`` when ``|rel_dev| <= tolerance``; otherwise the
    study must say why, with ``status=DEVIATES`` (or ``NOT_REPRODUCIBLE``) and a note.
    """

    item: str
    seed: float
    ours: float
    unit: str
    tolerance: float
    source: str
    note: str = ""
    status: str | None = None

    def __post_init__(self):
        status = self.status or (REPRODUCED if self.within_tolerance else None)
        if status is None:
            raise ValueError(f"{self.item}: ours {self.ours:.6g} vs seed {self.seed:.6g} is "
                             f"outside {self.tolerance:.3g}; give an explained status")
        if status not in STATUSES:
            raise ValueError(f"{self.item}: status must be one of {STATUSES}")
        if status != REPRODUCED and not self.note:
            raise ValueError(f"{self.item}: a deviation needs a note explaining it")
        object.__setattr__(self, "status", status)

    @classmethod
    def judged(cls, item: str, seed: float, ours: float, unit: str, tolerance: float,
               source: str, why_if_off: str) -> SeedComparison:
        """``reproduced`` within tolerance, else ``deviates (explained)`` with ``why_if_off``."""
        ok = seed != 0 and abs((ours - seed) / abs(seed)) <= tolerance
        return cls(item, seed, ours, unit, tolerance, source, "" if ok else why_if_off,
                   status=REPRODUCED if ok else DEVIATES)

    @property
    def rel_dev(self) -> float:
        return (self.ours - self.seed) / abs(self.seed) if self.seed else math.inf

    @property
    def within_tolerance(self) -> bool:
        return abs(self.rel_dev) <= self.tolerance

    def to_dict(self) -> dict:
        return {"item": self.item, "seed": self.seed, "ours": self.ours, "unit": self.unit,
                "rel_dev": self.rel_dev, "tolerance": self.tolerance, "status": self.status,
                "source": self.source, "note": self.note}


@dataclass
class StudyResult:
    """Tables (name -> DataFrame with a caption), figures, seed comparisons and notes."""

    name: str
    title: str
    reproduces: tuple[str, ...]
    config: dict
    tables: dict[str, tuple[str, pd.DataFrame]] = field(default_factory=dict)
    figures: dict[str, object] = field(default_factory=dict)
    comparisons: list[SeedComparison] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    purpose: str = ""

    def add_table(self, key: str, caption: str, frame: pd.DataFrame) -> None:
        self.tables[key] = (caption, frame)

    def to_json(self) -> dict:
        return {
            "name": self.name, "title": self.title, "reproduces": list(self.reproduces),
            "purpose": self.purpose, "config": self.config, "notes": self.notes,
            "seed_comparisons": [c.to_dict() for c in self.comparisons],
            "tables": {k: {"caption": cap, "columns": list(df.columns),
                           "rows": df.astype(object).where(df.notna(), None).values.tolist()}
                       for k, (cap, df) in self.tables.items()},
        }


def config_dict(config) -> dict:
    """A study config as a plain dict (for JSON and cache keys)."""
    return dataclasses.asdict(config)


def apply_sets(config, sets: dict[str, str], origin: str = "--set"):
    """Return ``config`` with ``{field: text}`` overrides read by each field's annotation.

    Text is read as :mod:`studies.settings` describes, within the field's range;
    an unknown name or bad text raises :class:`plants.params.ParamError` naming
    ``origin`` (the option the text came from), the setting and the allowed form.
    """
    from plants.params import ParamError

    from .settings import parse_setting, type_hints

    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = type_hints(type(config))
    changes = {}
    for key, text in sets.items():
        if key not in fields:
            import difflib

            close = difflib.get_close_matches(key, list(fields), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ParamError(origin, key, f"unknown study setting{hint}",
                             ", ".join(fields) if fields else "this study has no settings")
        changes[key] = parse_setting(fields[key], hints[key], text, origin)
    return dataclasses.replace(config, **changes)
