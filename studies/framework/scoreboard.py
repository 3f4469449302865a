"""Counts of seed comparisons by status and by seed: what arcsec predicts and what it fits.

A comparison belongs to the seed of its study (the prefix of the study's
``reproduces`` items, e.g. ``seed000``). :func:`counts` is the table the
report's scoreboard and the README lead with.
"""

from __future__ import annotations

from collections.abc import Iterable

import pandas as pd

from .base import STATUSES, StudyResult


def study_seed(result: StudyResult) -> str:
    """The seed a study's comparisons come from (``seed000``...; ``-`` when none is named)."""
    seeds = sorted({item.split(":")[0] for item in result.reproduces if ":" in item})
    return "+".join(seeds) or "-"


def counts(results: Iterable[StudyResult]) -> pd.DataFrame:
    """Comparisons per seed (rows, plus ``all``) and status (columns, plus ``total``).

    Parameters
    ----------
    results : iterable of StudyResult
        The results to count (failed studies are simply absent).

    Returns
    -------
    pandas.DataFrame
        Integer counts indexed by seed, one column per status that occurs, in the
        order of :data:`~arcsec.studies.framework.base.STATUSES`, and ``total``.
    """
    rows = [(study_seed(r), c.status) for r in results for c in r.comparisons]
    frame = pd.DataFrame(rows, columns=["seed", "status"])
    table = pd.crosstab(frame.seed, frame.status) if rows else pd.DataFrame()
    table = table.reindex(columns=[s for s in STATUSES if s in table.columns], fill_value=0)
    table.loc["all"] = table.sum()
    table["total"] = table.sum(axis=1)
    table.index.name, table.columns.name = "seed", None
    return table.astype(int)


def markdown(table: pd.DataFrame) -> str:
    """The counts as a Markdown table (the README's scoreboard)."""
    head = "| seed | " + " | ".join(table.columns) + " |"
    rule = "|---|" + "---|" * len(table.columns)
    body = ["| " + " | ".join([str(i)] + [str(v) for v in row]) + " |"
            for i, row in zip(table.index, table.values.tolist(), strict=True)]
    return "\n".join([head, rule, *body])
