"""The HTML pieces of the report's page: tables, headings, figures, notes and conclusions."""

from __future__ import annotations

import re
from html import escape


def table(header, rows) -> str:
    """An HTML table of a header and rows, every cell escaped; it scrolls sideways in a narrow window."""
    head = "".join(f"<th>{escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f'<div class="scroll"><table><tr>{head}</tr>{body}</table></div>'


def anchor(title: str) -> str:
    """An HTML id from a section title: "3. Speed against accuracy" -> "speed-against-accuracy"."""
    words = re.sub(r"[^a-z0-9]+", "-", re.sub(r"^\d+\.\s*", "", title.lower())).strip("-")
    return words or "section"


def heading(title: str, anchor: str) -> str:
    """A section's ``<h2>`` with the id the table of contents links to."""
    return f'<h2 id="{anchor}">{escape(title)}</h2>'


def figure(src: str, caption: str) -> str:
    """A chart with its caption (also its alternative text)."""
    return (
        f'<figure><img src="{escape(src)}" alt="{escape(caption)}"><figcaption>{escape(caption)}</figcaption></figure>'
    )


def note(title: str, text: str) -> str:
    """A highlighted paragraph: a bold title, then plain text (escaped)."""
    return f'<p class="note"><strong>{escape(title)}</strong> {escape(text)}</p>'


def conclusion(sentence: str) -> str:
    """The sentence that follows from a section's charts, at its end."""
    return f'<p class="conclusion"><strong>What follows:</strong> {escape(sentence)}</p>'
