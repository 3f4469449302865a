"""Figure captions that say what is plotted, read from the figure itself.

Studies title their figures and label the axes but give no caption; the
report builds one from the figure (:func:`arcsec.studies.framework.figures.caption_parts`):
its title (the figure's suptitle, or the one axes title), the panel titles, then
what is plotted, ``y against x``, from the axis labels. A figure rebuilt from the
cache carries the same parts, so a cached report reads as a fresh one.
"""

from __future__ import annotations

from arcsec.studies.framework.figures import caption_parts


def figure_caption(fig, fallback: str) -> str:
    """A sentence for ``fig``: title, panels, ``y against x``; ``fallback`` names untitled ones."""
    head, rest = caption_parts(fig)
    sentences = [head or fallback] + ([rest] if rest else [])
    return ". ".join(s.rstrip(".") for s in sentences) + "."
