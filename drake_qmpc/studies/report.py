"""The comparison's report: ``report.md`` and a self-contained ``report.html`` from one list
of blocks (headings, paragraphs, tables, figures), so that the two say the same.

A block is ``("h1" | "h2" | "h3", text)``, ``("p", text)`` (inline ``code`` and **bold** as
in markdown), ``("table", header, rows)`` or ``("img", path, caption)``; the HTML embeds
every figure as a data URI, so the file can be mailed or attached as it is.
"""

from __future__ import annotations

import base64
import html
import os
import re
from pathlib import Path


def to_markdown(blocks: list[tuple], base: Path) -> str:
    """The blocks as markdown; figures by their path relative to ``base``."""
    out = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            out += ["#" * int(kind[1]) + " " + block[1], ""]
        elif kind == "p":
            out += [block[1], ""]
        elif kind == "table":
            header, rows = block[1], block[2]
            out.append("| " + " | ".join(header) + " |")
            out.append("|" + "---|" * len(header))
            out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
            out.append("")
        elif kind == "img":
            rel = os.path.relpath(block[1], base)
            out += [f"![{block[2]}]({rel})", "", f"*{block[2]}*", ""]
        else:
            raise ValueError(f"unknown block {kind!r}")
    return "\n".join(out)


def _inline(text: str) -> str:
    text = html.escape(text)
    text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
    text = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", text)
    return re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', text)


def to_html(blocks: list[tuple], title: str) -> str:
    """The blocks as one HTML page, its figures embedded."""
    body = []
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2", "h3"):
            body.append(f"<{kind}>{_inline(block[1])}</{kind}>")
        elif kind == "p":
            body.append(f"<p>{_inline(block[1])}</p>")
        elif kind == "table":
            head = "".join(f"<th>{_inline(h)}</th>" for h in block[1])
            rows = "".join("<tr>" + "".join(f"<td>{_inline(str(c))}</td>" for c in row)
                           + "</tr>" for row in block[2])
            body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>")
        elif kind == "img":
            data = base64.b64encode(Path(block[1]).read_bytes()).decode()
            body.append(f'<figure><img src="data:image/png;base64,{data}" '
                        f'alt="{html.escape(block[2])}"><figcaption>{_inline(block[2])}'
                        f"</figcaption></figure>")
    style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;"
             "line-height:1.45}table{border-collapse:collapse;margin:1em 0;font-size:90%}"
             "th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}"
             "th:first-child,td:first-child{text-align:left}th{background:#f3f3f3}"
             "img{max-width:100%}figcaption{font-style:italic;color:#555}"
             "code{background:#f3f3f3;padding:0 3px}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>{style}</style></head><body>{''.join(body)}</body></html>\n")
