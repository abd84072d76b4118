"""Section texts (markdown-ish: backticks, ``*`` lists, ``**bold**``, fenced code, links, Sphinx
roles) to HTML, safely: the text is escaped first, so ``<`` stays ``&lt;``, and only the markup
below becomes tags.

Written here rather than taken from the ``markdown`` package: the texts use a small subset, the
package passes raw HTML through (it would need a sanitiser on top), and it does not know Sphinx
roles (``:func:`x```) or double-backtick literals the way the docstrings write them.

A paragraph longer than :data:`LONG_PARAGRAPH_WORDS` words is cut at sentence ends into paragraphs
of about :data:`CHUNK_WORDS` words, so that a long generated text does not read as one block.
"""

from __future__ import annotations

import html
import re

__all__ = ["md_to_html", "inline", "LONG_PARAGRAPH_WORDS", "CHUNK_WORDS"]

LONG_PARAGRAPH_WORDS = 140
CHUNK_WORDS = 70

_CODE = re.compile(r"``(.+?)``|`([^`]+?)`")
_ROLE = re.compile(r":(?:func|class|mod|meth|attr|data|obj):`~?([^`]+)`")
_BOLD = re.compile(r"\*\*(\S(?:.*?\S)?)\*\*")
_ITAL = re.compile(r"(?<![\w*])\*(\S(?:[^*]*?\S)?)\*(?![\w*])")
_LINK = re.compile(r"\[([^\]]+)\]\(((?:https?://|\.{0,2}/|#|[\w./-]+)[^)\s]*)\)")
_LIST = re.compile(r"^\s*[*-]\s+")
_SENTENCE = re.compile(r"(?<=[.!?)])\s+(?=[A-Z(])")


def inline(text: str) -> str:
    """One line or paragraph of markdown-ish text as safe HTML (no block structure)."""
    text = _ROLE.sub(lambda m: f"``{m.group(1)}``", text)
    codes: list[str] = []

    def keep(m):
        codes.append(m.group(1) if m.group(1) is not None else m.group(2))
        return f"\x00{len(codes) - 1}\x00"

    text = html.escape(_CODE.sub(keep, text), quote=False)
    text = _LINK.sub(
        lambda m: f'<a href="{m.group(2).replace(chr(34), "&quot;")}">{m.group(1)}</a>', text
    )
    text = _BOLD.sub(r"<strong>\1</strong>", text)
    text = _ITAL.sub(r"<em>\1</em>", text)
    return re.sub(
        r"\x00(\d+)\x00", lambda m: f"<code>{html.escape(codes[int(m.group(1))])}</code>", text
    )


def _split_long(par: str) -> list[str]:
    words = par.split()
    if len(words) <= LONG_PARAGRAPH_WORDS:
        return [par]
    out, cur = [], []
    for sent in _SENTENCE.split(" ".join(words)):
        cur.append(sent)
        if sum(len(s.split()) for s in cur) >= CHUNK_WORDS:
            out.append(" ".join(cur))
            cur = []
    if cur:
        out.append(" ".join(cur))
    return out


def _blocks(text: str):
    """Paragraphs, lists and fenced code blocks of ``text`` as (kind, lines)."""
    lines = text.replace("\r\n", "\n").split("\n")
    i, cur, kind = 0, [], None
    while i < len(lines):
        ln = lines[i]
        if ln.strip().startswith("```"):
            if cur:
                yield kind, cur
            cur, kind = [], None
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            yield "pre", lines[i + 1 : j]
            i = j + 1
            continue
        if not ln.strip():
            if cur:
                yield kind, cur
            cur, kind = [], None
        elif _LIST.match(ln):
            if kind != "ul" and cur:
                yield kind, cur
                cur = []
            kind = "ul"
            cur.append(_LIST.sub("", ln))
        elif kind == "ul" and ln.startswith((" ", "\t")):
            cur[-1] += " " + ln.strip()
        else:
            if kind == "ul":
                yield kind, cur
                cur = []
            kind = "p"
            cur.append(ln.strip())
        i += 1
    if cur:
        yield kind, cur


def md_to_html(text: str) -> str:
    """``text`` as HTML blocks: ``<p>``, ``<ul>``, ``<pre>``."""
    out = []
    for kind, lines in _blocks(text or ""):
        if kind == "pre":
            out.append("<pre>" + html.escape("\n".join(lines), quote=False) + "</pre>")
        elif kind == "ul":
            out.append("<ul>" + "".join(f"<li>{inline(x)}</li>" for x in lines) + "</ul>")
        else:
            out += [f"<p>{inline(p)}</p>" for p in _split_long(" ".join(lines))]
    return "\n".join(out)
