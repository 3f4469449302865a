"""Render study outcomes to one self-contained HTML file and a PDF of the same page.

The HTML carries its CSS inline and is readable offline; the PDF comes from the
same HTML through WeasyPrint with a print stylesheet and page numbers. Both are
written to a temporary file and renamed, so an interrupted run leaves the
previous report intact. Jinja2 autoescaping is on for every value.
"""

from __future__ import annotations

import datetime
import hashlib
import importlib.metadata
import subprocess
from pathlib import Path

import jinja2
import markupsafe

from arcsec.studies.framework.figures import figure_svg
from arcsec.studies.framework.io import atomic_write
from arcsec.studies.framework.runner import StudyOutcome

_TEMPLATE = jinja2.Environment(
    loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
    autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
).get_template("report.html.j2")

PACKAGES = ("numpy", "scipy", "control", "pandas", "matplotlib", "pint", "jinja2",
            "weasyprint")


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


def render_html(outcomes: list[StudyOutcome]) -> str:
    """The report page for the given outcomes (failed studies are shown with their error)."""
    done = [o for o in outcomes if o.result is not None]
    comparisons = [(o.name, c) for o in done for c in o.result.comparisons]
    figures = {o.name: {k: markupsafe.Markup(figure_svg(f)) for k, f in o.result.figures.items()}
               for o in done}
    return _TEMPLATE.render(outcomes=outcomes, comparisons=comparisons, figures=figures,
                            stamp=version_stamp(),
                            failed=[o for o in outcomes if o.result is None])


def write_report(outcomes: list[StudyOutcome], out_dir: Path) -> dict[str, Path]:
    """Write ``report.html`` and ``report.pdf`` into ``out_dir`` atomically."""
    import weasyprint

    out_dir = Path(out_dir)
    html = render_html(outcomes)
    html_path, pdf_path = out_dir / "report.html", out_dir / "report.pdf"
    atomic_write(html_path, html.encode())
    atomic_write(pdf_path, weasyprint.HTML(string=html, base_url=str(out_dir)).write_pdf())
    return {"html": html_path, "pdf": pdf_path}
