"""One self-contained HTML page: images embedded as ``data:`` URIs, no scripts, no links out."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path

__all__ = ["image", "page", "table"]

_STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
td, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
img { max-width: 100%; } .note { color: #8a4b00; }
"""

_MIME = {".png": "image/png", ".gif": "image/gif"}


def image(path: Path, alt: str) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    mime = _MIME[Path(path).suffix.lower()]
    return f'<p><img alt="{html.escape(alt)}" src="data:{mime};base64,{data}"></p>'


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    def cell(v: object, tag: str) -> str:
        text = f"{v:.4g}" if isinstance(v, float) else str(v)
        cls = "" if isinstance(v, (int, float)) else ' class="l"'
        return f"<{tag}{cls}>{html.escape(text)}</{tag}>"

    out = ["<table>", "<tr>" + "".join(cell(h, "th") for h in header) + "</tr>"]
    out += ["<tr>" + "".join(cell(v, "td") for v in row) + "</tr>" for row in rows]
    out.append("</table>")
    return "\n".join(out)


def page(title: str, sections: Sequence[tuple[str, str]], notes: Sequence[str]) -> str:
    body = [f"<h1>{html.escape(title)}</h1>"]
    body += [f'<p class="note">{html.escape(n)}</p>' for n in notes]
    for heading, content in sections:
        body.append(f"<h2>{html.escape(heading)}</h2>\n{content}")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head>\n<body>\n"
        + "\n".join(body) + "\n</body></html>\n"
    )
