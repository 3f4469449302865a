"""Figure helpers shared by the studies: sweep curves with the requirement line."""

from __future__ import annotations

import io
import re

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "arcsec"  # deterministic element ids
matplotlib.rcParams["figure.max_open_warning"] = 0  # study results keep their figures
import matplotlib.pyplot as plt  # noqa: E402


def figure_svg(fig) -> str:
    """The figure as an SVG document string, without a date stamp (deterministic).

    The first rendering is kept on the figure, so the report page and the SVG
    file show the same drawing.
    """
    cached = getattr(fig, "_arcsec_svg", None)
    if cached is not None:  # layout engines can move axes slightly on every redraw
        return cached
    buf = io.StringIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    text = text[text.index("<svg"):]
    # matplotlib hashes object ids into clip-path ids, which differ between draws:
    # renumber every generated id in order of first appearance
    ids: dict[str, str] = {}
    for old in re.findall(r'id="(p[0-9a-f]{10})"', text):
        ids.setdefault(old, f"clip{len(ids)}")
    text = re.sub(r"p[0-9a-f]{10}\b", lambda m: ids.get(m.group(0), m.group(0)), text)
    fig._arcsec_svg = text
    return text


def sweep_figure(x, curves: dict[str, list[float]], xlabel: str, ylabel: str, title: str,
                 requirement: float | None = 1.0, logy: bool = True, seed_points=()):
    """A sweep plot: one curve per label, the requirement line and the seed's points.

    ``seed_points`` is a sequence of ``(x, y, label)`` drawn as markers.
    """
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for label, y in curves.items():
        ax.plot(x, y, marker="o", ms=3, label=label)
    if requirement is not None:
        ax.axhline(requirement, color="k", ls="--", lw=1, label=f"requirement {requirement:g}")
    for px, py, plabel in seed_points:
        ax.plot([px], [py], marker="*", ms=11, ls="none", color="C3", label=plabel)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
