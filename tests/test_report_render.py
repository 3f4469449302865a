"""Report rendering on small synthetic study results (no study runs here)."""

from __future__ import annotations

import math
import re
from collections import Counter
from html import unescape
from types import SimpleNamespace

import html5lib
import numpy as np
import pandas as pd
import pytest

from arcsec.reports import scoreboard, summary
from arcsec.reports.captions import figure_caption
from arcsec.reports.format import cell, number, percent
from arcsec.reports.labels import label
from arcsec.reports.markup import to_html
from arcsec.reports.render import render_html, split_docstring
from arcsec.reports.tables import PAGE_CHARS, layout
from arcsec.studies.framework.base import DEVIATES, REPRODUCED, SeedComparison, StudyResult
from arcsec.studies.framework.runner import StudyOutcome

_POWER = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")


def _parse(text: str) -> float:
    """The number a formatted cell shows (``1.17×10⁸``, ``−2``)."""
    text = text.replace("−", "-")
    if "×10" in text:
        mantissa, power = text.split("×10")
        return float(mantissa) * 10 ** int(power.translate(_POWER))
    return float(text)


@pytest.mark.parametrize("seed", range(5))
def test_numbers_keep_four_significant_figures(seed):
    rng = np.random.default_rng(seed)
    for value in rng.standard_normal(200) * 10.0 ** rng.integers(-9, 12, 200):
        text = cell(float(value)).text
        digits = re.sub(r"×10.*|[^0-9]", "", text).lstrip("0")
        assert len(digits) <= 6, text   # whole numbers up to 1e6 print in full
        assert _parse(text) == pytest.approx(value, rel=5e-4), (value, text)


def test_cells_say_what_they_are():
    assert cell(1.99999).text == "2" and cell(0.333333).text == "0.3333"
    assert cell(1.173e8).text == "1.173×10⁸" and cell(-0.5).text == "−0.5"
    assert cell(True).text == "yes" and cell(np.bool_(False)).text == "no"
    assert not cell(True).numeric and cell(3).numeric
    for missing in (float("nan"), None, "nan"):
        assert cell(missing).text == "n/a" and cell(missing).footnote == "n/a"
        assert not cell(missing).numeric  # a missing cell is aligned by its column
    assert cell(math.inf).text == "∞" and cell(math.inf).footnote == "∞"
    assert cell("Solve_Succeeded").text == "Solve Succeeded"
    assert cell("iog-telescope").text == "iog-telescope"
    assert cell((0.5, 1.0, 2.0)).text == "0.5, 1, 2"
    assert percent(0.15) == "15 %" and percent(-0.0123, signed=True) == "−1.23 %"
    assert percent(2e-3, signed=True) == "+0.2 %"
    assert number(0.0) == "0"


def test_labels_come_from_one_map_with_units():
    assert label("bandwidth_for_1arcsec_hz") == "Bandwidth for 1 arcsec (Hz)"
    assert label("k_y_Nm_per_rad") == "k_y (N·m/rad)"
    assert label("set1_max_re_per_s") == "Set 1 max Re (1/s)"
    assert label("damping_ratio_at_0p1hz") == "Damping ratio at 0.1 Hz"
    assert label("J2_over_J1") == "J2/J1 (-)"
    assert label("verified_peak_arcsec_5ms") == "Verified peak, 5 ms (arcsec)"
    assert label("rpe_total_arcsec") == "RPE total (arcsec)"
    assert label("table_2_4") == "Table 2-4"
    assert label("ms") == "Peak sensitivity Ms (-)"
    assert label("IOG (nominal suspension) ours") == "IOG (nominal suspension) ours"


def test_docstring_markup_renders_and_escapes():
    html = to_html("Reads ``flex-table-4-1`` via :func:`runner.result_of`, **bold** and "
                   "*this* <script>x</script>.\n\n* IOG: 65 deg,\n  2 Hz;\n* SEPB: 1 Hz\n\n"
                   "1. first\n2. second")
    assert "<code>flex-table-4-1</code>" in html and "<code>result_of</code>" in html
    assert "<strong>bold</strong>" in html and "<em>this</em>" in html
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert "<ul><li>IOG: 65 deg, 2 Hz;</li><li>SEPB: 1 Hz</li></ul>" in html
    assert "<ol><li>first</li><li>second</li></ol>" in html
    assert "``" not in html and ":func:" not in html
    lead, rest = split_docstring("Study: the trade\nof options.\n\nMethod here.")
    assert lead == "The trade of options." and rest == "Method here."


def _width(part) -> int:
    from arcsec.reports.tables import CELL_PAD, HEADER_MIN, text_width

    total = 0
    for j, header in enumerate(part.header):
        need = max([len(w) for w in header.split()] + [min(len(header), HEADER_MIN)])
        for row in part.rows:
            need = max(need, text_width(row[j].text, not row[j].numeric))
        total += need + CELL_PAD
    return total


def test_wide_tables_split_with_the_key_repeated():
    rng = np.random.default_rng(1)
    frame = pd.DataFrame({"case": [f"case {i}" for i in range(20)]}
                         | {f"quantity_{j}_hz": rng.random(20) * 1e3 for j in range(30)})
    laid = layout(frame)
    assert len(laid.parts) > 1 and not laid.transposed
    seen = []
    for part in laid.parts:
        assert part.header[0] == "Case" and [r[0].text for r in part.rows] == list(
            frame.case)
        assert _width(part) <= PAGE_CHARS
        seen += part.header[1:]
    assert seen == [label(c) for c in frame.columns[1:]]      # every column exactly once
    assert all(c.numeric for part in laid.parts for row in part.rows for c in row[1:])


def test_short_wide_tables_are_transposed():
    frame = pd.DataFrame({"option": ["IOG", "SEPB", "FP"]}
                         | {f"criterion_{j}_arcsec": [1.0 + j, 2.0, float("nan")]
                            for j in range(25)})
    laid = layout(frame)
    assert laid.transposed and len(laid.parts) == 1
    part = laid.parts[0]
    assert part.header == ["", "IOG", "SEPB", "FP"]
    assert [r[0].text for r in part.rows] == [label(c) for c in frame.columns[1:]]
    assert part.rows[3][1].text == "4" and part.rows[0][3].text == "n/a"
    assert any("n/a" in f for f in laid.footnotes)


def _result(name="toy", **extra) -> StudyResult:
    r = StudyResult(name, f"Toy study {name}", ("seed000:H1",), {"bandwidth_hz": 2.0,
                                                                  "angles_deg": (0.0, 65.0)},
                    purpose="Study: a toy that finds ``x``.\n\n* one\n* two", **extra)
    r.add_table("sweep", "A sweep (Hz, arcsec)", pd.DataFrame(
        {"bandwidth_hz": [1.0, 2.0], "peak_arcsec": [1.23456, float("inf")],
         "stable": [True, False], "method": ["Solve_Succeeded", "bisection"]}))
    return r


def _trade(options: list[dict], notes=("The FP wins.",)) -> StudyResult:
    r = StudyResult("ips-trade", "Trade", ("seed000:Table 6-1",), {}, notes=list(notes))
    r.add_table(summary.SUMMARY_TABLE, "Summary (units per column)", pd.DataFrame(options))
    return r


def _budget(rows: list[dict]) -> StudyResult:
    import matplotlib.pyplot as plt

    r = StudyResult("pointing-budget", "Budget", ("seed000:Section 7",), {})
    r.add_table(summary.BUDGET_TABLE, "Budget (arcsec)", pd.DataFrame(rows))
    fig, ax = plt.subplots()
    ax.bar([b["option"] for b in rows], [b["rpe_total_arcsec"] for b in rows])
    ax.set_title("Pointing-stability budget per option")
    ax.set_ylabel("RPE (arcsec)")
    r.figures[summary.BUDGET_FIGURE] = fig
    return r


OPTIONS = [{"option": "IOG", "sized_bandwidth_hz": 5.1, "gain_margin_db": 12.0,
            "budget_verdict": "fail"},
           {"option": "SEPB", "sized_bandwidth_hz": 2.4, "gain_margin_db": 9.0,
            "budget_verdict": "pass"},
           {"option": "FP", "sized_bandwidth_hz": 0.31, "gain_margin_db": 15.0,
            "budget_verdict": "pass"}]
BUDGET = [{"option": "IOG", "rpe_total_arcsec": 9.9, "margin_arcsec": -8.9,
           "meets_requirement": "fail"},
          {"option": "SEPB", "rpe_total_arcsec": 0.8, "margin_arcsec": 0.2,
           "meets_requirement": "pass"},
          {"option": "FP", "rpe_total_arcsec": 0.55, "margin_arcsec": 0.45,
           "meets_requirement": "pass"}]


def test_recommendation_follows_the_stated_rule():
    options, budget = pd.DataFrame(OPTIONS), pd.DataFrame(BUDGET)
    best, why = summary.recommend(options, budget)
    # brute force: every verdict of the option's row and of its budget row passes
    passing = [o["option"] for o, b in zip(OPTIONS, BUDGET, strict=True)
               if o["budget_verdict"] == "pass" and b["meets_requirement"] == "pass"]
    expected = max(passing, key=lambda o: next(b["margin_arcsec"] for b in BUDGET
                                               if b["option"] == o))
    assert best == expected == "FP" and "0.45 arcsec" in why and "SEPB" in why
    assert summary.recommend(options.assign(budget_verdict="fail"), budget)[0] is None


def test_criterion_rows_turn_into_option_rows():
    frame = pd.DataFrame([
        {"criterion": "peak error", "unit": "arcsec", "A seed": 1.0, "A ours": 0.5,
         "A meets 1 arcsec": "pass", "B seed": 1.0, "B ours": 2.0, "B meets 1 arcsec": "fail"},
        {"criterion": "weight", "unit": "kg", "A seed": 3.0, "A ours": 3.1, "B seed": 4.0,
         "B ours": 4.2}])
    rows = summary.options_as_rows(frame)
    assert list(rows.option) == ["A", "B"]
    assert list(rows["weight (kg)"]) == [3.1, 4.2]
    assert list(rows["peak error: meets 1 arcsec"]) == ["pass", "fail"]


def test_page_one_comes_from_the_numbers():
    outcomes = [StudyOutcome("ips-trade", _trade(OPTIONS)),
                StudyOutcome("pointing-budget", _budget(BUDGET))]
    html = render_html(outcomes)
    page_one = html[html.index('id="summary"'):html.index('class="print-contents"')]
    assert "Recommended option: FP." in page_one and "The FP wins." in page_one
    for o in OPTIONS:
        assert o["option"] in page_one and cell(o["sized_bandwidth_hz"]).text in page_one
    assert "Sized bandwidth (Hz)" in page_one and "<svg" in page_one
    assert "Pointing-stability budget per option" in page_one     # caption from the title


def test_page_one_prints_the_answer_columns_of_a_wide_trade_table():
    wide = [{"option": o["option"], "requirement": "+-1 arcsec peak, crew motion",
             "sized bandwidth (Hz)": o["sized_bandwidth_hz"], "seed bandwidth": "1 Hz (H10)",
             "sized interface frequency (Hz)": 3.0 if o["option"] != "FP" else
             "n/a: no compliant interface", "gain margin (dB)": o["gain_margin_db"],
             "phase margin (deg)": 40.0, "disk margin": 0.5,
             "meets the requirement": o["budget_verdict"]} for o in OPTIONS]
    answer = summary.answer_table(pd.DataFrame(wide))
    assert list(answer.columns) == [summary.ANSWER_COLUMNS[k] for k in summary.ANSWER_COLUMNS
                                    if k in wide[0]]
    assert cell(answer.iloc[2, 3]).text == "n/a" and answer.iloc[0, 3] == 3.0
    html = render_html([StudyOutcome("ips-trade", _trade(wide))])
    page_one = unescape(html[html.index('id="summary"'):html.index('class="print-contents"')])
    assert "Sized loop bandwidth (Hz)" in page_one and "1 Hz (H10)" not in page_one
    assert 'href="#ips-trade"' in page_one and "no compliant interface" not in page_one


@pytest.mark.parametrize("outcomes, says", [
    ([], "was not run"),
    ([StudyOutcome("ips-trade", None, "RuntimeError: boom")], "failed (RuntimeError: boom)"),
    ([StudyOutcome("ips-trade", StudyResult("ips-trade", "T", (), {}))],
     f"has no '{summary.SUMMARY_TABLE}' table"),
])
def test_page_one_says_plainly_what_is_missing(outcomes, says):
    html = render_html(outcomes + [StudyOutcome("toy", _result())])
    page_one = unescape(html[html.index('id="summary"'):html.index('class="print-contents"')])
    assert says in page_one and "Recommended option" not in page_one
    assert "pointing-budget study was not run" in page_one


def test_scoreboard_counts_every_status_by_seed():
    def comparison(status):
        return SimpleNamespace(item=f"item {status}", seed=1.0, ours=1.01, unit="Hz",
                               rel_dev=0.01, tolerance=0.02, status=status,
                               source="L1", note="why" if status != REPRODUCED else "")

    statuses = [REPRODUCED, REPRODUCED, "fitted", "consistency", DEVIATES, "derived reference",
                "a status nobody knew"]
    a = _result("a")
    a.comparisons = [comparison(s) for s in statuses[:4]]
    b = StudyResult("b", "B", ("seed002:H3",), {})
    b.comparisons = [comparison(s) for s in statuses[4:]]
    board = scoreboard.build([StudyOutcome("a", a), StudyOutcome("b", b),
                              StudyOutcome("c", None, "failed")])
    assert board.by_status == Counter(statuses) and board.total == len(statuses)
    assert board.by_seed == {"seed000": Counter(statuses[:4]), "seed002": Counter(statuses[4:])}
    assert board.statuses == [REPRODUCED, "fitted", "consistency", "derived reference",
                              DEVIATES, "a status nobody knew"]
    row = board.studies[0].rows[0]
    assert row["tolerance"].text == "2 %" and row["deviation"].text == "+1 %"
    html = render_html([StudyOutcome("a", a), StudyOutcome("b", b)])
    assert "a status nobody knew" in html and "2 %" in html


def test_sections_render_readable_tables_and_escape_everything():
    evil = StudyResult("evil", "<script>alert(1)</script>", ("seed000:H1",), {})
    evil.comparisons.append(SeedComparison("<script>x</script>", 1.0, 1.0, "-", 0.1, "t"))
    html = render_html([StudyOutcome("toy", _result()), StudyOutcome("evil", evil)])
    html5lib.HTMLParser(strict=True).parse(html)
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert '<meta name="viewport"' in html
    section = html[html.index('<section id="toy">'):]
    section = section[:section.index("</section>")]
    assert "<code>x</code>" in section and "A toy that finds" in section
    assert "1.235" in section and "∞" in section and "yes" in section
    assert "Solve Succeeded" in section and "1.23456" not in section
    assert re.search(r'<th class="r">Bandwidth \(Hz\)</th>', section)
    assert re.search(r'<td class="l">bisection</td>', section)
    settings = html[html.index('id="settings-toy"'):]
    assert "bandwidth_hz" in settings and "0, 65" in settings and "{'" not in html
    # every table sits in a horizontally scrolling container
    assert html.count("<table") == len(re.findall(r'<div class="scroll"[^>]*>\s*<table',
                                                  html))


def test_a_missing_value_lays_out_alike_as_nan_or_none():
    # a live table has NaN where a row lacks a value; the cache gives None back
    live = pd.DataFrame({"row": ["a", "b"], "certified": [float("nan"), True],
                         "empty": [float("nan"), float("nan")], "x": [1.0, float("nan")]},
                        dtype=object)
    stored = live.astype(object).where(live.notna(), None)
    assert layout(live) == layout(stored)
    assert layout(live).parts[0].right == [False, False, False, True]


def test_figure_caption_says_what_is_plotted():
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(2, 1)
    fig.suptitle("IOG slews")
    a.set_ylabel("pedestal rotation (rad)")
    b.set_ylabel("hinge torque (N m)")
    b.set_xlabel("time (s)")
    assert figure_caption(fig, "fallback") == (
        "IOG slews. Pedestal rotation (rad); hinge torque (N m) against time (s).")
    bare, _ = plt.subplots()
    assert figure_caption(bare, "Profile and spectrum") == "Profile and spectrum."
    plt.close("all")


def test_a_report_from_the_same_results_reuses_its_pdf(tmp_path, monkeypatch):
    import weasyprint

    from arcsec.reports import render

    monkeypatch.setenv("ARCSEC_CACHE_DIR", str(tmp_path / "cache"))
    outcomes = [StudyOutcome("toy", _result())]
    first = render.write_report(outcomes, tmp_path / "a")
    pdf = first["pdf"].read_bytes()
    assert pdf.startswith(b"%PDF")

    def no_render(*args, **kwargs):
        raise AssertionError("rendered again")

    monkeypatch.setattr(weasyprint, "HTML", no_render)
    again = render.write_report(outcomes, tmp_path / "a")
    assert again["pdf"].read_bytes() == pdf
    # another page (here another output folder, which its links resolve in) renders anew
    with pytest.raises(AssertionError, match="rendered again"):
        render.write_report(outcomes, tmp_path / "b")
    # and so does the same page once the cache is cleared
    from arcsec.studies.framework import cache

    cache.clear()
    with pytest.raises(AssertionError, match="rendered again"):
        render.write_report(outcomes, tmp_path / "a")
