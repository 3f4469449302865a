"""The rendered report, checked as a reader sees it (``make test-browser``).

The PDF is read back with poppler's ``pdftotext -bbox``: no word may lie outside
the printable area of its page, and page 1 must state the recommendation (or
that there is none) and hold the whole answer-per-option table, every number of
it. The HTML is loaded in headless Chromium at 1400 px and 420 px: no table
container may be wider than the viewport, and a screenshot must show something
(pixel variance, not file size).

The studies run once with their own result cache, a folder beside pytest's
temporary directories that later runs reuse (the cache key covers code,
parameters and config, so it cannot go stale; the session's hermetic cache is
deleted with its temporary folder).
These tests render the whole report, so they run only when
``ARCSEC_BROWSER_TESTS=1`` (``make test-browser`` sets it), not in ``make test``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import pytest

from arcsec.reports import summary
from arcsec.reports.format import cell
from arcsec.reports.render import render_html, write_report
from arcsec.studies.framework.runner import run_named
from arcsec.studies.registry import STUDIES

#: Printable area of an A4 page in pt (the report's @page margins: 15 mm each side,
#: 15 mm top and 16 mm bottom), less nothing: a word past it is cut or crowded.
MM = 72 / 25.4
MARGIN_PT = {"left": 15 * MM, "right": 15 * MM, "top": 15 * MM, "bottom": 16 * MM}
#: The page-number footer sits in the bottom margin by design.
FOOTER = re.compile(r"^(page|\d+|of)$")
pytestmark = pytest.mark.skipif(os.environ.get("ARCSEC_BROWSER_TESTS") != "1",
                                reason="renders the whole report: make test-browser")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync")


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} not installed (make test-browser installs it)")
    return path


@pytest.fixture(scope="session")
def report_outcomes(tmp_path_factory):
    """Every study's outcome, from the result cache (filled on the first run)."""
    from conftest import REDUCED

    root = tmp_path_factory.getbasetemp().parent
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    cache = str(root / "arcsec-report-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ARCSEC_CACHE_DIR", cache)
        return [run_named(name, REDUCED.get(name), use_cache=True) for name in STUDIES]


@pytest.fixture(scope="session")
def rendered(tmp_path_factory, report_outcomes):
    out = tmp_path_factory.mktemp("report")
    return write_report(report_outcomes, out)


def _bbox_pages(pdf) -> list[tuple[float, float, list[tuple[str, float, float, float, float]]]]:
    """Per page: width, height and its words with (xMin, yMin, xMax, yMax) in pt."""
    text = subprocess.run([_tool("pdftotext"), "-bbox", str(pdf), "-"], capture_output=True,
                          text=True, check=True).stdout
    pages = []
    for w, h, body in re.findall(r'<page width="([\d.]+)" height="([\d.]+)">(.*?)</page>',
                                 text, re.S):
        words = [(word, float(a), float(b), float(c), float(d)) for a, b, c, d, word in
                 re.findall(r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" '
                            r'yMax="([\d.]+)">(.*?)</word>', body)]
        pages.append((float(w), float(h), words))
    return pages


def test_no_word_outside_the_printable_area(rendered):
    pages = _bbox_pages(rendered["pdf"])
    assert len(pages) > 20
    slack = 1.0   # pt: glyph boxes may overhang their line box by a hair
    outside = []
    for n, (width, height, words) in enumerate(pages, 1):
        for word, x0, y0, x1, y1 in words:
            if y0 > height - MARGIN_PT["bottom"] and FOOTER.match(word):
                continue
            if (x0 < MARGIN_PT["left"] - slack or x1 > width - MARGIN_PT["right"] + slack
                    or y0 < MARGIN_PT["top"] - slack
                    or y1 > height - MARGIN_PT["bottom"] + slack):
                outside.append((n, word, round(x0), round(x1), round(y1)))
    assert not outside, f"{len(outside)} words outside the printable area: {outside[:10]}"


def test_page_one_answers_per_option(rendered, report_outcomes):
    pages = _bbox_pages(rendered["pdf"])
    first = " ".join(word for word, *_ in pages[0][2])
    s = summary.build(report_outcomes)
    assert s.options is not None and not s.problems, s.problems
    said = f"Recommended option: {s.recommended}" if s.recommended else "No option recommended"
    assert said in first
    assert s.answer is not s.options, "page 1 prints the whole trade table"
    for _, row in s.answer.iterrows():
        option = str(row.iloc[0])
        assert " ".join(option.split()) in first, option
        numbers = [cell(v).text for v in row.iloc[1:] if cell(v).numeric and
                   not cell(v).footnote]
        missing = [n for n in numbers if n not in first]
        assert numbers and not missing, (option, missing)
    assert re.search(r"\d\s*Hz", first) and "margin" in first


def test_pdf_text_has_every_section_and_table(rendered, report_outcomes):
    text = " ".join(subprocess.run([_tool("pdftotext"), str(rendered["pdf"]), "-"],
                                   capture_output=True, text=True, check=True).stdout.split())
    for o in report_outcomes:
        assert o.result is not None, o.error
        assert " ".join(o.result.title.split()[:4]) in text, o.name
        for caption, _ in o.result.tables.values():
            assert " ".join(caption.split()[:4]) in text, caption
    assert "Reproduction scoreboard" in text and "executive summary" in text


def test_report_is_deterministic_apart_from_the_date(report_outcomes):
    strip = re.compile(r"\d{4}-\d{2}-\d{2}")
    assert strip.sub("", render_html(report_outcomes)) == strip.sub(
        "", render_html(report_outcomes))


#: Injected into a copy of the report: measures every table container after load and
#: posts the result to the harness page that holds the report in a fixed-width frame.
MEASURE = """<script>
window.addEventListener("load", function () {
  var vw = document.documentElement.clientWidth, over = [], widest = 0;
  var boxes = document.querySelectorAll(".scroll");
  boxes.forEach(function (el) {
    var r = el.getBoundingClientRect();
    widest = Math.max(widest, r.width);
    if (r.right > vw + 0.5 || r.left < -0.5) over.push(el.id || el.textContent.slice(0, 40));
  });
  parent.postMessage(JSON.stringify({viewport: vw, page: document.documentElement.scrollWidth,
    containers: boxes.length, widest: widest, over: over}), "*");
});
</script>"""
HARNESS = """<!DOCTYPE html><html><body style="margin:0">
<iframe src="measured.html" style="width:{width}px;height:900px;border:0"></iframe>
<pre id="out"></pre>
<script>window.addEventListener("message", function (e) {{
  document.getElementById("out").textContent = e.data; }});</script>
</body></html>"""


def _chromium(tmp_path, width: int, *args: str) -> subprocess.CompletedProcess:
    """Headless Chromium on a harness page holding the report in a ``width`` px frame."""
    (tmp_path / f"harness{width}.html").write_text(HARNESS.format(width=width))
    return subprocess.run(
        [_tool("chromium"), *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
         f"--window-size={width + 40},950", "--virtual-time-budget=10000", *args,
         (tmp_path / f"harness{width}.html").as_uri()],
        capture_output=True, text=True, timeout=120, check=True)


@pytest.fixture(scope="module")
def browser_dir(rendered, tmp_path_factory):
    folder = tmp_path_factory.mktemp("browser")
    html = rendered["html"].read_text()
    assert "</body>" in html
    (folder / "measured.html").write_text(html.replace("</body>", MEASURE + "</body>"))
    return folder


@pytest.mark.parametrize("width", [1400, 420])
def test_no_table_container_wider_than_the_viewport(browser_dir, width):
    dom = _chromium(browser_dir, width, "--dump-dom").stdout
    found = re.search(r'<pre id="out">(.*?)</pre>', dom, re.S)
    assert found and found.group(1), "the measuring script did not report"
    m = json.loads(found.group(1).replace("&quot;", '"'))
    assert m["viewport"] <= width and m["containers"] > 50
    assert m["page"] <= m["viewport"], m          # no sideways scrolling of the page
    assert not m["over"] and m["widest"] <= m["viewport"], m


@pytest.mark.parametrize("width", [1400, 420])
def test_screenshot_is_not_blank(browser_dir, width):
    import numpy as np
    from PIL import Image

    shot = browser_dir / f"shot{width}.png"
    _chromium(browser_dir, width, f"--screenshot={shot}")
    pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)
    frame = pixels[:, :width]
    dark = (frame < 128).mean()
    assert frame.std() > 20 and 0.01 < dark < 0.5, (frame.std(), dark)
