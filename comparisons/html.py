"""Small HTML pieces shared by the report's sections."""

from __future__ import annotations

import html


def table(header, rows) -> str:
    """An HTML table of a header and rows, every cell escaped; it scrolls sideways in a narrow window."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f'<div class="scroll"><table><tr>{head}</tr>{body}</table></div>'
