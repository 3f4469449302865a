"""Figure captions that say what is plotted, read from the figure itself.

Studies title their figures and label the axes but give no caption; the
report builds one from the figure: its title (the figure's suptitle, or the
one axes title), the panel titles, then what is plotted, ``y against x``, from
the axis labels.
"""

from __future__ import annotations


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


def figure_caption(fig, fallback: str) -> str:
    """A sentence for ``fig``: title, panels, ``y against x``; ``fallback`` names untitled ones."""
    axes = [ax for ax in getattr(fig, "axes", []) if ax.get_visible() and ax.axison]
    suptitle = fig.get_suptitle().strip() if hasattr(fig, "get_suptitle") else ""
    titles = _distinct(ax.get_title() for ax in axes)
    head = suptitle or (titles[0] if len(titles) == 1 else fallback)
    sentences = [head]
    if len(titles) > 1 or (suptitle and titles):
        sentences.append("Panels: " + "; ".join(titles))
    if plotted := _plotted(axes):
        sentences.append(plotted[0].upper() + plotted[1:])
    return ". ".join(s.rstrip(".") for s in sentences) + "."
