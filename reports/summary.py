"""Page 1: the executive summary, generated from the trade and budget studies' numbers.

The answer per option comes from the ``ips-trade`` study's table
:data:`SUMMARY_TABLE` (one row per option; whatever columns it has, labelled
through :mod:`reports.labels`) and its first note is the conclusion. Page 1
prints the few columns of :data:`ANSWER_COLUMNS` that answer the sizing
question (:func:`answer_table`); the full table, with the seed's values, is in
the trade study's section. The
combined budget comes from the ``pointing-budget`` study: its figure
:data:`BUDGET_FIGURE` and its totals table :data:`BUDGET_TABLE`. When a piece
is missing or its study failed, the summary says so in words.

The recommended option is chosen by a stated rule (:func:`recommend`): of the
options whose every verdict is a pass, the one with the largest budget margin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

from arcsec.reports.format import cell
from arcsec.reports.labels import label

TRADE_STUDY = "ips-trade"
#: The ips-trade table the summary reads (one constant, so the key can change).
SUMMARY_TABLE = "summary"
BUDGET_STUDY = "pointing-budget"
BUDGET_TABLE = "summary"
BUDGET_FIGURE = "rpe_budget"
#: The requirement every option is judged against (seed 000).
REQUIREMENT = ("±1 arcsec pointing stability of the telescope line of sight under crew "
               "motion (seed 000), for three Spacelab pointing options: the Inside-Out "
               "Gimbal (IOG), the Standard Experiment Pointing Base (SEPB) and the Floated "
               "Pallet (FP).")
#: Cell texts that are verdicts.
PASS, FAIL = "pass", "fail"
#: The trade-table columns page 1 prints, and their headings there. When fewer than
#: :data:`ANSWER_MIN` of them are present, page 1 prints the whole table instead.
ANSWER_COLUMNS = {
    "option": "Option",
    "meets the requirement": "Meets its requirement at the sized design",
    "sized bandwidth (Hz)": "Sized loop bandwidth (Hz)",
    "sized interface frequency (Hz)": "Sized interface frequency (Hz)",
    "gain margin (dB)": "Gain margin (dB)",
    "phase margin (deg)": "Phase margin (deg)",
    "disk margin": "Disk margin α (-)",
    "error at the design (arcsec)": "Error at the sized design (arcsec)",
    "budget at the nominal design": "Combined budget at the nominal design",
}
ANSWER_MIN = 3
RULE = ("Recommendation rule: of the pointing options whose every verdict (the trade "
        "table's pass/fail cells and the combined budget) is a pass, the one with the largest "
        "budget margin.")


@dataclass
class Summary:
    """What page 1 shows; ``problems`` lists what is missing, in words."""

    options: pd.DataFrame | None = None
    answer: pd.DataFrame | None = None
    conclusion: str = ""
    budget: pd.DataFrame | None = None
    budget_figure: object = None
    recommended: str | None = None
    reason: str = ""
    design: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)


def options_as_rows(frame: pd.DataFrame) -> pd.DataFrame:
    """The trade table with one row per option.

    A table with an ``option`` column already has that shape. A criterion-by-option
    table (``criterion``, ``unit`` and ``<option> ours`` / ``<option> meets ...``
    columns) is turned round: one column per criterion, labelled with its unit,
    holding our values, plus the verdict columns.
    """
    if "option" in frame.columns:
        return frame.reset_index(drop=True)
    ours = [c for c in frame.columns if str(c).endswith(" ours")]
    if "criterion" not in frame.columns or not ours:
        return frame.reset_index(drop=True)
    rows = []
    for col in ours:
        option = str(col)[: -len(" ours")]
        row = {"option": option}
        for _, r in frame.iterrows():
            unit = r.get("unit", "")
            key = f"{r.criterion} ({unit})" if unit and unit != "-" else str(r.criterion)
            row[key] = r[col]
            for verdict in (c for c in frame.columns if str(c).startswith(f"{option} meets")):
                if r[verdict] in (PASS, FAIL):
                    row[f"{r.criterion}: {str(verdict)[len(option) + 1:]}"] = r[verdict]
        rows.append(row)
    return pd.DataFrame(rows)


def answer_table(options: pd.DataFrame) -> pd.DataFrame:
    """Page 1's table: the :data:`ANSWER_COLUMNS` of ``options``, under their page-1
    headings.

    A text cell that only says why a value does not apply (``n/a: ...``) prints as
    ``n/a`` with the report's footnote; the reason stays in the full table. With fewer
    than :data:`ANSWER_MIN` of the columns present, ``options`` comes back unchanged.
    """
    keys = [k for k in ANSWER_COLUMNS if k in options.columns]
    if len(keys) < ANSWER_MIN:
        return options
    return options[keys].astype(object).map(_dropped_reason).rename(columns=ANSWER_COLUMNS)


def _dropped_reason(value):
    """None for a cell that only says why a value does not apply, else the value."""
    return None if isinstance(value, str) and value.startswith("n/a") else value


def _family(option: str) -> str:
    """The option's family: ``FP`` for the Floated Pallet, else its first word upper-cased
    without punctuation (``IOG, 65 deg look angle`` -> IOG)."""
    text = str(option).strip()
    if text.lower().startswith("floated pallet"):
        return "FP"
    return text.split()[0].strip(",;:").upper() if text else ""


def _verdicts(row: pd.Series) -> list[bool]:
    out = []
    for key, value in row.items():
        if value in (PASS, FAIL):
            out.append(value == PASS)
        elif isinstance(value, bool) and str(key).startswith(("meets", "pass")):
            out.append(value)
    return out


def recommend(options: pd.DataFrame, budget: pd.DataFrame | None) -> tuple[str | None, str]:
    """The recommended option and why, by :data:`RULE`.

    The budget verdict of an option is the budget row of its family (``IOG``,
    ``SEPB``, ``FP``) when the budget has one for that family.
    """
    margins: dict[str, float] = {}
    budget_ok: dict[str, bool] = {}
    if budget is not None and "option" in budget.columns:
        for _, b in budget.iterrows():
            fam = _family(b.option)
            if "margin_arcsec" in b:
                margins[fam] = float(b.margin_arcsec)
            verdicts = _verdicts(b.drop(labels=["option"]))
            if verdicts:
                budget_ok[fam] = all(verdicts)
    candidates = []
    for _, row in options.iterrows():
        name = str(row.iloc[0])
        verdicts = _verdicts(row)
        fam = _family(name)
        if fam in budget_ok:
            verdicts.append(budget_ok[fam])
        if verdicts and all(verdicts) and fam in margins:
            candidates.append((margins[fam], name))
    if not candidates:
        return None, "No option passes every verdict, so none is recommended."
    margin, best = max(candidates, key=lambda c: c[0])
    others = [n for _, n in candidates if n != best]
    why = f"{best} passes every verdict"
    if math.isfinite(margin):
        why += f" with a budget margin of {cell(margin).text} arcsec"
    why += (f"; {', '.join(others)} also pass{'es' if len(others) == 1 else ''}"
            " with a smaller margin." if others else "; no other option passes them all.")
    return best, why


def design_phrases(options: pd.DataFrame, option: str, limit: int = 5) -> list[str]:
    """``name value unit`` for the first ``limit`` numbers with a unit in ``option``'s row."""
    rows = options[options.iloc[:, 0].astype(str) == option]
    phrases = []
    for key, value in list(rows.iloc[0].items())[1:] if len(rows) else []:
        text, c = label(str(key)), cell(value)
        if not c.numeric or c.footnote or not text.endswith(")") or "(" not in text:
            continue
        unit = text[text.rindex("(") + 1:-1]
        if unit in ("-", ""):
            continue
        phrases.append(f"{text[:text.rindex('(')].strip()} {c.text} {unit}")
        if len(phrases) == limit:
            break
    return phrases


def build(outcomes) -> Summary:
    """Page 1's content from the outcomes (by study name)."""
    by_name = {o.name: o for o in outcomes}
    s = Summary()
    trade = by_name.get(TRADE_STUDY)
    if trade is None:
        s.problems.append(f"The {TRADE_STUDY} study was not run, so there is no answer per "
                          "option.")
    elif trade.result is None:
        s.problems.append(f"The {TRADE_STUDY} study failed ({trade.error}), so there is no "
                          "answer per option.")
    elif SUMMARY_TABLE not in trade.result.tables:
        s.problems.append(f"The {TRADE_STUDY} study has no '{SUMMARY_TABLE}' table, so there "
                          "is no answer per option.")
    else:
        s.options = options_as_rows(trade.result.tables[SUMMARY_TABLE][1])
        s.answer = answer_table(s.options)
    if trade is not None and trade.result is not None:
        s.conclusion = trade.result.notes[0] if trade.result.notes else ""
        if not s.conclusion:
            s.problems.append(f"The {TRADE_STUDY} study states no conclusion.")
    budget = by_name.get(BUDGET_STUDY)
    if budget is None or budget.result is None:
        why = "was not run" if budget is None else f"failed ({budget.error})"
        s.problems.append(f"The {BUDGET_STUDY} study {why}, so there is no combined budget.")
    else:
        s.budget_figure = budget.result.figures.get(BUDGET_FIGURE)
        if BUDGET_TABLE in budget.result.tables:
            s.budget = budget.result.tables[BUDGET_TABLE][1]
        if s.budget_figure is None:
            s.problems.append(f"The {BUDGET_STUDY} study has no '{BUDGET_FIGURE}' figure.")
    if s.options is not None:
        s.recommended, s.reason = recommend(s.options, s.budget)
        if s.recommended:
            s.design = design_phrases(s.options, s.recommended)
    return s
