"""The reproduction scoreboard: counts by status and by seed, then one table per study.

Every :class:`~studies.base.SeedComparison` of every study counts once. The
statuses are whatever the comparisons carry (the known ones first, in
:data:`STATUS_ORDER`, then any new one alphabetically), so a new status shows
up in the counts without a change here. A study's seed is the prefix of its
``REPRODUCES`` items (``seed000:H7`` -> ``seed000``).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from arcsec.reports.format import Cell, cell, percent

#: Display order of the statuses the framework knows (others follow alphabetically).
STATUS_ORDER = ("reproduced", "fitted", "consistency", "derived reference",
                "deviates (explained)", "not reproducible from the seed",
                "deviates (unexplained)")
#: What each seed is, for the counts table.
SEEDS = {"seed000": "Spacelab IPS options (IOG, SEPB, Floated Pallet)",
         "seed001": "Balloon-drop leveling mechanism",
         "seed002": "Spin-up and thrusting errors (JPL TR 32-644)"}


@dataclass
class StudyBoard:
    """One study's comparisons as display rows (cells) with their explanations."""

    name: str
    title: str
    counts: Counter
    rows: list[dict]


@dataclass
class Scoreboard:
    statuses: list[str]
    by_status: Counter
    by_seed: dict[str, Counter]
    studies: list[StudyBoard]

    @property
    def total(self) -> int:
        return sum(self.by_status.values())


def status_class(status: str) -> str:
    """A CSS class for a status (its first word, lower case)."""
    return "status-" + status.split()[0].lower().strip("()")


def seed_of(reproduces) -> str:
    """The seed(s) a study's ``REPRODUCES`` items come from, e.g. ``seed000``."""
    seeds = list(dict.fromkeys(item.split(":")[0] for item in reproduces if ":" in item))
    return " + ".join(seeds) if seeds else "no seed"


def _row(c) -> dict:
    basis = getattr(c, "tolerance_basis", "")
    note = "; ".join(p for p in (c.source, c.note, f"tolerance: {basis}" if basis else "")
                     if p)
    return {"item": c.item, "seed": cell(c.seed), "ours": cell(c.ours),
            "unit": "" if c.unit in ("-", "") else c.unit,
            "deviation": Cell(percent(c.rel_dev, signed=True), numeric=True),
            "tolerance": Cell(percent(c.tolerance), numeric=True),
            "status": c.status, "status_class": status_class(c.status), "note": note}


def build(outcomes) -> Scoreboard:
    """The scoreboard of the successful outcomes (failed studies have no comparisons)."""
    by_status: Counter = Counter()
    by_seed: dict[str, Counter] = {}
    studies = []
    for o in outcomes:
        if o.result is None or not o.result.comparisons:
            continue
        counts = Counter(c.status for c in o.result.comparisons)
        by_status.update(counts)
        by_seed.setdefault(seed_of(o.result.reproduces), Counter()).update(counts)
        studies.append(StudyBoard(o.name, o.result.title, counts,
                                  [_row(c) for c in o.result.comparisons]))
    statuses = [s for s in STATUS_ORDER if s in by_status] + sorted(
        s for s in by_status if s not in STATUS_ORDER)
    return Scoreboard(statuses, by_status, dict(sorted(by_seed.items())), studies)
