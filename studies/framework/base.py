"""The shape every study has: a name, the seed items it reproduces, a config, ``run``.

A study module defines ``NAME``, ``TITLE``, ``REPRODUCES`` (seed item ids such as
``seed000:H7``), a frozen dataclass ``Config`` with defaults, and
``run(config) -> StudyResult``. Results hold pandas tables, matplotlib figures and
:class:`SeedComparison` rows: the seed's value beside ours, the relative
deviation, a status that says what kind of number it is, and a note.

Statuses (what a comparison is, not only whether it agrees):

* ``reproduced``: an independent prediction within a tolerance justified by the
  seed's printed precision;
* ``fitted``: a calibration target (declared once, in
  :mod:`arcsec.studies.calibration_targets`); shown with its residual, never
  counted as a reproduction;
* ``consistency``: an input, unit conversion or arithmetic check;
* ``derived reference``: the "seed" value is our own derivation from seed data
  (the note says from what);
* ``deviates (explained)`` and ``not reproducible from the seed``: outside the
  tolerance, with the reason in the note;
* ``deviates (unexplained)``: outside the tolerance and nobody said why. The
  study still completes (a user's own parameters are not the seed's), but on
  the seed's own files the test suite refuses it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import pandas as pd

from arcsec.hints import did_you_mean
from arcsec.plants.params import ParamError
from arcsec.studies.framework.settings import parse_setting, type_hints

REPRODUCED = "reproduced"
FITTED = "fitted"
CONSISTENCY = "consistency"
DERIVED = "derived reference"
DEVIATES = "deviates (explained)"
NOT_REPRODUCIBLE = "not reproducible from the seed"
UNEXPLAINED = "deviates (unexplained)"
STATUSES = (REPRODUCED, FITTED, CONSISTENCY, DERIVED, DEVIATES, NOT_REPRODUCIBLE, UNEXPLAINED)
#: Statuses that must carry a note saying why (what was fitted, derived or why it is off).
NEEDS_NOTE = (FITTED, DERIVED, DEVIATES, NOT_REPRODUCIBLE)


@dataclass(frozen=True)
class SeedComparison:
    """One seed number beside ours. ``rel_dev = (ours - seed) / |seed|``.

    Without a status the comparison is ``reproduced`` when ``|rel_dev| <=
    tolerance`` and ``deviates (unexplained)`` otherwise; a study that knows why
    gives ``status=DEVIATES`` (or ``NOT_REPRODUCIBLE``) and a note. Constructing
    one never fails on the numbers, so a study runs on any valid parameters.
    ``tolerance_basis`` says why the tolerance is what it is (the seed's printed
    precision, a graph read-off, an order of magnitude).
    """

    item: str
    seed: float
    ours: float
    unit: str
    tolerance: float
    source: str
    note: str = ""
    status: str | None = None
    tolerance_basis: str = ""

    def __post_init__(self):
        status = self.status or (REPRODUCED if self.within_tolerance else UNEXPLAINED)
        if status not in STATUSES:
            raise ValueError(f"{self.item}: status must be one of {STATUSES}")
        if status in NEEDS_NOTE and not self.note:
            raise ValueError(f"{self.item}: a '{status}' comparison needs a note saying why")
        object.__setattr__(self, "status", status)

    @classmethod
    def judged(cls, item: str, seed: float, ours: float, unit: str, tolerance: float,
               source: str, why_if_off: str, tolerance_basis: str = "") -> SeedComparison:
        """``reproduced`` within tolerance, else ``deviates (explained)`` with ``why_if_off``."""
        ok = seed != 0 and abs((ours - seed) / abs(seed)) <= tolerance
        return cls(item, seed, ours, unit, tolerance, source, "" if ok else why_if_off,
                   status=REPRODUCED if ok else DEVIATES, tolerance_basis=tolerance_basis)

    def as_fitted(self, why: str) -> SeedComparison:
        """This comparison relabelled as a calibration target, its residual kept."""
        note = why if not self.note else f"{why}; {self.note}"
        return dataclasses.replace(self, status=FITTED, note=note)

    @property
    def rel_dev(self) -> float:
        return (self.ours - self.seed) / abs(self.seed) if self.seed else math.inf

    @property
    def within_tolerance(self) -> bool:
        return abs(self.rel_dev) <= self.tolerance

    def to_dict(self) -> dict:
        return {"item": self.item, "seed": self.seed, "ours": self.ours, "unit": self.unit,
                "rel_dev": self.rel_dev, "tolerance": self.tolerance, "status": self.status,
                "source": self.source, "note": self.note,
                "tolerance_basis": self.tolerance_basis}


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
    #: Parameter files the run read, by kind: ``{"path": str, "sha256": str}``.
    param_files: dict[str, dict[str, str]] = field(default_factory=dict)

    def add_table(self, key: str, caption: str, frame: pd.DataFrame) -> None:
        self.tables[key] = (caption, frame)

    def to_json(self) -> dict:
        return {
            "name": self.name, "title": self.title, "reproduces": list(self.reproduces),
            "purpose": self.purpose, "config": self.config, "notes": self.notes,
            "param_files": self.param_files,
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

    Text is read as :mod:`arcsec.studies.framework.settings` describes, within the field's range;
    an unknown name or bad text raises :class:`arcsec.plants.params.ParamError` naming
    ``origin`` (the option the text came from), the setting and the allowed form.
    """
    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = type_hints(type(config))
    changes = {}
    for key, text in sets.items():
        if key not in fields:
            raise ParamError(origin, key, f"unknown study setting{did_you_mean(key, fields)}",
                             ", ".join(fields) if fields else "this study has no settings")
        changes[key] = parse_setting(fields[key], hints[key], text, origin)
    return dataclasses.replace(config, **changes)
