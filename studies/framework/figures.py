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

    ``fig`` is a matplotlib figure or, for a result rebuilt from the cache, its
    SVG text (returned as it is). The first rendering is kept on the figure, so
    the report page and the SVG file show the same drawing.
    """
    if isinstance(fig, str):
        return fig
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


#: Resolution (dots per inch) of the raster copy of a figure the PDF embeds.
PNG_DPI = 150


def figure_png(fig) -> bytes | None:
    """The figure as PNG bytes at :data:`PNG_DPI`, without a software stamp (deterministic).

    The PDF embeds this raster copy: WeasyPrint draws an SVG figure element by
    element, about a second per figure, a PNG in milliseconds. ``fig`` is a
    matplotlib figure, a :class:`StoredFigure` (its stored PNG) or bare SVG text
    (None: the PDF then draws the SVG). The first rendering is kept on the figure.
    """
    if isinstance(fig, str):
        return getattr(fig, "png", None)
    cached = getattr(fig, "_arcsec_png", None)
    if cached is None:
        figure_svg(fig)  # the SVG is drawn first, so both show the same layout
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=PNG_DPI, metadata={"Software": None})
        cached = fig._arcsec_png = buf.getvalue()
    return cached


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


class StoredFigure(str):
    """A figure rebuilt from the cache: its SVG text, with the caption parts read from the
    live figure when it was stored (:func:`caption_parts`), since SVG text has no axes,
    and its PNG copy (:func:`figure_png`)."""

    parts: tuple[str, str]
    png: bytes | None

    def __new__(cls, svg: str, parts: tuple[str, str], png: bytes | None = None):
        obj = super().__new__(cls, svg)
        obj.parts = (str(parts[0]), str(parts[1]))
        obj.png = png
        return obj

    def __reduce__(self):  # pickled to and from report workers with its parts and PNG
        return StoredFigure, (str(self), self.parts, self.png)


def _distinct(texts) -> list[str]:
    return list(dict.fromkeys(t.strip() for t in texts if t and t.strip()))


def _plotted(axes) -> str:
    """``y1; y2 against x`` when the axes share one x label, else ``y against x`` per axes."""
    ys = _distinct(ax.get_ylabel() for ax in axes)
    xs = _distinct(ax.get_xlabel() for ax in axes)
    if len(xs) <= 1:
        y = "; ".join(ys[:4]) + (" …" if len(ys) > 4 else "")
        return f"{y} against {xs[0]}" if y and xs else y or (xs[0] if xs else "")
    pairs = _distinct(f"{ax.get_ylabel().strip()} against {ax.get_xlabel().strip()}"
                      for ax in axes if ax.get_ylabel().strip() and ax.get_xlabel().strip())
    return "; ".join(pairs[:4]) + (" …" if len(pairs) > 4 else "")


def caption_parts(fig) -> tuple[str, str]:
    """``(title, rest)`` of a figure's caption: its title ('' when untitled), then the
    panel titles and ``y against x`` from the axis labels, as sentences."""
    if isinstance(fig, StoredFigure):
        return fig.parts
    axes = [ax for ax in getattr(fig, "axes", []) if ax.get_visible() and ax.axison]
    suptitle = fig.get_suptitle().strip() if hasattr(fig, "get_suptitle") else ""
    titles = _distinct(ax.get_title() for ax in axes)
    head = suptitle or (titles[0] if len(titles) == 1 else "")
    sentences = []
    if len(titles) > 1 or (suptitle and titles):
        sentences.append("Panels: " + "; ".join(titles))
    if plotted := _plotted(axes):
        sentences.append(plotted[0].upper() + plotted[1:])
    return head, ". ".join(s.rstrip(".") for s in sentences)
