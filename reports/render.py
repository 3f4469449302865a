"""Render study outcomes to one self-contained HTML file and a PDF of the same page.

The HTML carries its CSS inline and is readable offline, its figures as inline SVG;
the PDF comes from the same page with the figures' PNG copies, through WeasyPrint with
a print stylesheet and page numbers. Both are
written to a temporary file and renamed, so an interrupted run leaves the
previous report intact. Jinja2 autoescaping is on for every value.

Layout: page 1 is the executive summary (:mod:`reports.summary`), then the
contents, the scoreboard (:mod:`reports.scoreboard`) and one section per
study: what it finds, its key figure, its tables with their figures beside
them, its notes. Long tables, long method texts, the study settings and the
version stamp go to appendices. Tables are laid out to fit the page by
:mod:`reports.tables`.
"""

from __future__ import annotations

import base64
import contextlib
import datetime
import hashlib
import importlib.metadata
import logging
import os
import re
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
import markupsafe
import pandas as pd

from arcsec.reports import scoreboard, summary
from arcsec.reports.captions import figure_caption
from arcsec.reports.format import Cell, cell
from arcsec.reports.labels import tidy
from arcsec.reports.markup import blocks, first_paragraph, inline, to_html
from arcsec.reports.tables import SUMMARY_CHARS, Layout, layout
from arcsec.studies.framework.figures import figure_png, figure_svg
from arcsec.studies.framework.io import atomic_write
from arcsec.studies.framework.runner import StudyOutcome

_TEMPLATE = jinja2.Environment(
    loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
    autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
    trim_blocks=True, lstrip_blocks=True,
).get_template("report.html.j2")

PACKAGES = ("numpy", "scipy", "control", "pandas", "matplotlib", "pint", "jinja2",
            "weasyprint")
#: A study section keeps at most this many tables in the body, each at most this
#: long (rows) and split into at most this many parts; the rest print in appendix C.
BODY_MAX_TABLES = 3
BODY_MAX_ROWS = 10
BODY_MAX_PARTS = 2
#: Method texts (the docstring after its first paragraph) longer than this many
#: characters print in appendix B; shorter ones follow the section's lead.
BODY_MAX_METHOD_CHARS = 500


@dataclass
class TableView:
    number: int
    anchor: str
    caption: str
    layout: Layout
    rows: int
    appendix: bool


@dataclass
class FigureView:
    number: int
    anchor: str
    svg: markupsafe.Markup
    caption: str
    #: The raster copy as a ``data:`` URI for the PDF (None: the PDF draws the SVG).
    png: str | None = None


@dataclass
class Section:
    """One study's section: lead, key figure, tables with their figures, notes."""

    name: str
    title: str
    lead: markupsafe.Markup = markupsafe.Markup("")
    method: markupsafe.Markup = markupsafe.Markup("")
    method_in_appendix: bool = False
    items: list[tuple[str, object]] = field(default_factory=list)
    notes: list[markupsafe.Markup] = field(default_factory=list)
    reproduces: str = ""
    settings: list[tuple[str, Cell]] = field(default_factory=list)
    n_comparisons: int = 0
    error: str | None = None

    @property
    def appendix_tables(self) -> list[TableView]:
        return [t for kind, t in self.items if kind == "table" and t.appendix]


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _param_hashes() -> dict[str, str]:
    folder = Path(__file__).parents[1] / "plants" / "params"
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()[:12]
            for p in sorted(folder.glob("*.toml"))}


def version_stamp() -> dict:
    """arcsec version, git commit, package versions, parameter-file hashes and date."""
    versions = {}
    for pkg in ("arcsec",) + PACKAGES:
        try:
            versions[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return {"commit": _git_commit(), "versions": versions, "params": _param_hashes(),
            "date": datetime.date.today().isoformat()}


def split_docstring(text: str) -> tuple[str, str]:
    """A study docstring as (lead, method): its first paragraph less ``Study:``, and the rest."""
    lead = re.sub(r"^\s*Study:\s*", "", first_paragraph(text))
    lead = lead[:1].upper() + lead[1:]
    found = blocks(text)
    rest = "\n\n".join(_block_text(kind, parts) for kind, parts in found[1:])
    return lead, rest


def _block_text(kind: str, parts: list[str]) -> str:
    if kind == "p":
        return parts[0]
    return "\n".join(f"{i + 1}. {p}" if kind == "ol" else f"* {p}" for i, p in enumerate(parts))


class _Numbering:
    def __init__(self):
        self.table = 0
        self.figure = 0


def _figure(study: str, key: str, fig, count: _Numbering) -> FigureView:
    count.figure += 1
    anchor = f"{study}-fig-{key}"
    # matplotlib names the elements of every figure alike (figure_1, clip0, glyphs):
    # prefix the ids and their references so they are unique in the page
    svg = re.sub(r'(\bid="|href="#|url\(#)([^")]+)', rf"\1{anchor}-\2", figure_svg(fig))
    png = figure_png(fig)
    return FigureView(count.figure, anchor, markupsafe.Markup(svg),
                      figure_caption(fig, tidy(key)),
                      None if png is None else
                      "data:image/png;base64," + base64.b64encode(png).decode())


def _table(study: str, key: str, caption: str, frame: pd.DataFrame, count: _Numbering,
           body_room: bool) -> TableView:
    """Table ``key``; it goes to the appendix when long, wide or past the body's share."""
    count.table += 1
    laid = layout(frame)
    appendix = (not body_room or len(frame) > BODY_MAX_ROWS
                or len(laid.parts) > BODY_MAX_PARTS)
    return TableView(count.table, f"{study}-table-{key}", caption, laid, len(frame), appendix)


def _section(o: StudyOutcome, count: _Numbering) -> Section:
    if o.result is None:
        return Section(o.name, o.name, error=o.error)
    r = o.result
    lead, method = split_docstring(r.purpose)
    s = Section(o.name, r.title, lead=inline(lead), method=to_html(method),
                method_in_appendix=len(method) > BODY_MAX_METHOD_CHARS,
                notes=[to_html(n) for n in r.notes],
                reproduces=", ".join(r.reproduces), n_comparisons=len(r.comparisons),
                settings=[(key, cell(value)) for key, value in r.config.items()])
    figures = dict(r.figures)
    if figures:   # the key figure leads the section
        key = next(iter(figures))
        s.items.append(("figure", _figure(o.name, key, figures.pop(key), count)))
    in_body = 0
    for key, (caption, frame) in r.tables.items():
        table = _table(o.name, key, caption, frame, count, in_body < BODY_MAX_TABLES)
        in_body += not table.appendix
        s.items.append(("table", table))
        for fkey in [k for k in figures if k == key or k.startswith(f"{key}_")]:
            s.items.append(("figure", _figure(o.name, fkey, figures.pop(fkey), count)))
    for key, fig in figures.items():
        s.items.append(("figure", _figure(o.name, key, fig, count)))
    return s


def _summary_view(outcomes: list[StudyOutcome], count: _Numbering) -> dict:
    s = summary.build(outcomes)
    view = {"s": s, "requirement": summary.REQUIREMENT, "rule": summary.RULE,
            "trade": summary.TRADE_STUDY,
            "options": layout(s.answer, SUMMARY_CHARS) if s.answer is not None else None,
            "figure": None, "budget": None}
    if s.budget_figure is not None:
        view["figure"] = _figure(summary.BUDGET_STUDY, summary.BUDGET_FIGURE + "-summary",
                                 s.budget_figure, count)
    if s.budget is not None:
        wanted = [c for c in ("option", "rpe_total_arcsec", "margin_arcsec",
                              "meets_requirement") if c in s.budget.columns]
        view["budget"] = layout(s.budget[wanted] if len(wanted) >= 2 else s.budget)
    return view


def _context(outcomes: list[StudyOutcome]) -> dict:
    """The template's values for the given outcomes."""
    count = _Numbering()
    page_one = _summary_view(outcomes, count)
    board = scoreboard.build(outcomes)
    sections = [_section(o, count) for o in outcomes]
    return {"summary": page_one, "board": board, "sections": sections,
            "stamp": version_stamp(), "seeds": scoreboard.SEEDS,
            "failed": [o for o in outcomes if o.result is None]}


def render_html(outcomes: list[StudyOutcome], raster: bool = False) -> str:
    """The report page for the given outcomes (failed studies are shown with their error).

    ``raster``: the figures as their PNG copies (the page the PDF is made from),
    else as inline SVG (the HTML report)."""
    return _TEMPLATE.render(**_context(outcomes), raster=raster)


def write_report(outcomes: list[StudyOutcome], out_dir: Path) -> dict[str, Path]:
    """Write ``report.html`` (vector figures) and ``report.pdf`` (the same page with the
    figures' PNG copies) into ``out_dir`` atomically."""
    out_dir = Path(out_dir)
    context = _context(outcomes)
    html_path, pdf_path = out_dir / "report.html", out_dir / "report.pdf"
    atomic_write(html_path, _TEMPLATE.render(**context, raster=False).encode())
    atomic_write(pdf_path, _pdf(_TEMPLATE.render(**context, raster=True), out_dir))
    return {"html": html_path, "pdf": pdf_path}


#: Rendered PDFs kept in the cache folder (the newest ones).
_PDFS_KEPT = 4


def _pdf(html: str, out_dir: Path) -> bytes:
    """The PDF of the report page ``html`` (figures embedded; links relative to ``out_dir``).

    WeasyPrint takes about a minute for the whole report, and its output is a function
    of the page, the folder its links resolve in and its own version, so the PDF is kept
    in the cache folder (``<cache>/reports``, the newest :data:`_PDFS_KEPT`) under the
    SHA-256 of the three: a report whose studies all come from the cache renders only
    the page.
    """
    import weasyprint

    from arcsec.studies.framework.cache import reports_dir

    base_url = str(Path(out_dir).resolve())
    key = hashlib.sha256(f"weasyprint {weasyprint.__version__}\n{base_url}\n{html}".encode()
                         ).hexdigest()
    folder = reports_dir()
    stored = folder / f"{key[:32]}.pdf"
    try:
        pdf = stored.read_bytes()
    except OSError:
        pdf = None
    if pdf is not None:
        with contextlib.suppress(OSError):  # newest first when old ones are pruned
            os.utime(stored)
        return pdf
    # WeasyPrint warns once per SVG style property it reads itself (thousands, for a figure
    # with no PNG copy): keep errors
    log = logging.getLogger("weasyprint")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        pdf = weasyprint.HTML(string=html, base_url=base_url).write_pdf()
    finally:
        log.setLevel(level)
    try:
        atomic_write(stored, pdf)
        for old in sorted(folder.glob("*.pdf"), key=lambda p: p.stat().st_mtime)[:-_PDFS_KEPT]:
            old.unlink()
    except OSError:  # a cache that cannot be written only costs the next render
        pass
    return pdf
