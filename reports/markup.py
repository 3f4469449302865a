"""Docstring prose (a Markdown / reST subset) to safe HTML.

Study docstrings and notes are plain text written with a few conventions:
blank lines between paragraphs, ``*``/``-`` bullets and ``1.`` numbered items
(continuation lines indented), ````code````, ``**bold**``, ``*emphasis*`` and
Sphinx roles such as ``:func:`name```. :func:`to_html` renders exactly that
subset; everything else stays text. The input is HTML-escaped before any tag
is inserted, so no docstring can inject markup.
"""

from __future__ import annotations

import re

import markupsafe

_BULLET = re.compile(r"^(\s*)([*\-+]|\d+[.)])\s+(.*)$")
#: Code spans: ``code`` (reST), :role:`target` (Sphinx, shown without the role or module
#: path) and `code` (Markdown). They are found first so emphasis rules never look inside.
_CODE = re.compile(r"``(?P<a>.+?)``|:[a-z]+:`~?(?:[\w.]*\.)?(?P<b>[^`]+?)`"
                   r"|(?<![\w`])`(?P<c>[^`\s][^`]*?)`(?![\w`])")
_STRONG = re.compile(r"\*\*(\S(?:.*?\S)?)\*\*")
_EMPHASIS = re.compile(r"(?<![\w*])\*(\S(?:[^*]*?\S)?)\*(?![\w*])")


def inline(text: str) -> markupsafe.Markup:
    """One run of text with its code spans, **strong** and *emphasis* rendered."""
    out, pos = [], 0
    for match in _CODE.finditer(text):
        out.append(_emphasis(text[pos:match.start()]))
        code = match.group("a") or match.group("b") or match.group("c")
        out.append(f"<code>{markupsafe.escape(code)}</code>")
        pos = match.end()
    out.append(_emphasis(text[pos:]))
    return markupsafe.Markup("".join(out))


def _emphasis(text: str) -> str:
    escaped = str(markupsafe.escape(text))
    return _EMPHASIS.sub(r"<em>\1</em>", _STRONG.sub(r"<strong>\1</strong>", escaped))


def blocks(text: str) -> list[tuple[str, list[str]]]:
    """Split prose into ``("p", [text])``, ``("ul", [items])`` and ``("ol", [items])`` blocks."""
    lines = text.expandtabs().split("\n")
    result: list[tuple[str, list[str]]] = []
    para: list[str] = []
    items: list[str] | None = None
    kind = ""

    def flush_para():
        if para:
            result.append(("p", [" ".join(s.strip() for s in para)]))
            para.clear()

    for line in lines:
        match = _BULLET.match(line)
        if not line.strip():
            flush_para()
            items = None
            continue
        if match and not para:
            ordered = match.group(2)[0].isdigit()
            if items is None or kind != ("ol" if ordered else "ul"):
                kind = "ol" if ordered else "ul"
                items = []
                result.append((kind, items))
            items.append(match.group(3).strip())
        elif items is not None and line.startswith((" ", "\t")):
            items[-1] += " " + line.strip()
        else:
            items = None
            para.append(line)
    flush_para()
    return result


def to_html(text: str) -> markupsafe.Markup:
    """Paragraphs and lists of ``text`` as HTML (``<p>``, ``<ul>``, ``<ol>``)."""
    html = []
    for kind, parts in blocks(text):
        if kind == "p":
            html.append(f"<p>{inline(parts[0])}</p>")
        else:
            html.append(f"<{kind}>" + "".join(f"<li>{inline(p)}</li>" for p in parts)
                        + f"</{kind}>")
    return markupsafe.Markup("\n".join(html))


def first_paragraph(text: str) -> str:
    """The first paragraph of ``text`` (its lines joined), or ``""``."""
    found = blocks(text)
    if not found:
        return ""
    kind, parts = found[0]
    return parts[0] if kind == "p" else "; ".join(parts)
