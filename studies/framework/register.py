"""The seed register: what each seed comparison is, with its tolerance and why.

``studies/seed_register.toml`` holds one entry per comparison the studies make
on the seed's own files (study, item): its *kind* (reproduced, fitted,
consistency, derived reference, deviates, not reproducible), a tolerance
justified by the seed's printed precision with that justification
(``tolerance_basis``), the reason for the kind (``why``) and, where the
study's own explanation was refuted, a ``note`` that replaces it. The runner
passes every comparison through :func:`classified`, so the classification
lives in one reviewed data file, not in the studies.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import tomllib
from pathlib import Path

from .base import (
    CONSISTENCY,
    DERIVED,
    DEVIATES,
    FITTED,
    NOT_REPRODUCIBLE,
    REPRODUCED,
    UNEXPLAINED,
    SeedComparison,
)

REGISTER_FILE = Path(__file__).resolve().parents[1] / "seed_register.toml"
#: Kinds whose value is not a prediction: never counted as reproduced.
NOT_PREDICTIONS = (FITTED, CONSISTENCY, DERIVED)


@dataclasses.dataclass(frozen=True)
class Entry:
    """One register entry (see the module docstring); ``tolerance`` is relative."""

    study: str
    item: str
    kind: str
    tolerance: float
    tolerance_basis: str
    why: str
    note: str = ""
    #: How ``tolerance`` is read: ``relative`` |ours - seed| <= tol |seed|; ``log10``
    #: |log10(ours / seed)| <= tol (order of magnitude); ``at least`` ours >= seed (1 - tol)
    #: (a one-sided claim).
    rule: str = "relative"

    def within(self, seed: float, ours: float) -> bool:
        """Whether ``ours`` agrees with ``seed`` under this entry's rule and tolerance."""
        if self.rule == "log10":
            return seed > 0 and ours > 0 and abs(math.log10(ours / seed)) <= self.tolerance
        if self.rule == "at least":
            return ours >= seed * (1 - self.tolerance)
        if self.rule != "relative":
            raise ValueError(f"{REGISTER_FILE}: {self.study} / {self.item}: unknown rule "
                             f"'{self.rule}' (have: relative, log10, at least)")
        return seed != 0 and abs(ours - seed) <= self.tolerance * abs(seed)


@functools.lru_cache(maxsize=1)
def entries() -> dict[tuple[str, str], Entry]:
    """(study, item) -> :class:`Entry`, read once from ``seed_register.toml``."""
    data = tomllib.loads(REGISTER_FILE.read_text())
    out = {}
    for raw in data["comparison"]:
        entry = Entry(**raw)
        key = (entry.study, entry.item)
        if key in out:
            raise ValueError(f"{REGISTER_FILE}: duplicate entry {key}")
        out[key] = entry
    return out


def classified(study: str, c: SeedComparison) -> SeedComparison:
    """``c`` with the register's tolerance, basis and kind applied (unchanged if unlisted).

    A fitted, consistency or derived-reference entry takes that status with its
    reason as the note (a consistency or derived check outside its tolerance is
    ``deviates (unexplained)``: the arithmetic disagrees, unless the register's note
    explains the difference, which makes it ``deviates (explained)``). A prediction is
    re-judged against the register's tolerance: within it ``reproduced``,
    outside it the kind the register expects (deviates or not reproducible),
    explained by the register's note or else the study's, and
    ``deviates (unexplained)`` when neither explains it. A deviation the register
    explains itself (a ``note`` on a deviates or not-reproducible entry) stands even when
    the number agrees: the reviewer found more than the number off (H8: the sign agrees,
    the time scale does not).
    """
    entry = entries().get((study, c.item))
    if entry is None:
        return c
    within = entry.within(c.seed, c.ours)
    if entry.kind == FITTED:
        status, note = FITTED, entry.note or entry.why
    elif entry.kind in (CONSISTENCY, DERIVED):
        if within:
            status, note = entry.kind, entry.note or entry.why
        elif entry.note:
            status, note = DEVIATES, f"{entry.kind} outside its tolerance: {entry.note}"
        else:
            status, note = UNEXPLAINED, f"{entry.kind} check failed: {entry.why}"
    elif entry.kind in (DEVIATES, NOT_REPRODUCIBLE) and entry.note:
        status, note = entry.kind, entry.note  # reviewed: more than the number is off
    elif within:
        status, note = REPRODUCED, ""
    else:
        note = entry.note or c.note
        expected = entry.kind if entry.kind in (DEVIATES, NOT_REPRODUCIBLE) else DEVIATES
        status = expected if note else UNEXPLAINED
    return dataclasses.replace(c, tolerance=entry.tolerance, tolerance_basis=entry.tolerance_basis,
                               status=status, note=note)


def agrees(study: str, c: SeedComparison) -> bool:
    """Whether ``c`` agrees with the seed under its register entry's rule (relative if
    unlisted): what a ``reproduced`` status promises."""
    entry = entries().get((study, c.item))
    return entry.within(c.seed, c.ours) if entry else c.within_tolerance
