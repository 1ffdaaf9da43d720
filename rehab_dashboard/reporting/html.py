"""The page around every HTML report: one file, plotly's JavaScript inlined once in its head,
the style sheet, and each figure with a visible toolbar that saves a PNG.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import plotly.graph_objects as go
from plotly.offline import get_plotlyjs

from rehab_dashboard._version import __version__
from rehab_dashboard.library.files import write_text_atomic
from rehab_dashboard.reporting.figures import plot_config
from rehab_dashboard.reporting.style import LABEL_COLOURS, LABEL_TEXT

__all__ = ["CSS", "esc", "fig_html", "page", "write_html"]

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;
max-width:1100px;color:#222;padding:0 1em}h1{font-size:1.6em}
h2{margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.6em 0;font-size:.85em;max-width:100%}
table.wide{width:100%;table-layout:fixed}td,th{overflow-wrap:anywhere}
td,th{border:1px solid #ddd;padding:.25em .5em;text-align:right}th{background:#f4f4f4}
td.l,th.l{text-align:left}
.fig{margin:1em 0;page-break-inside:avoid}.cap{color:#555;font-size:.9em;margin:.2em 0 1em}
.v-reproduced{background:#e3f4e3}.v-ordering{background:#fff4d6}.v-not{background:#fde3e3}
.meta td{text-align:left}
.changed{font-weight:bold}
.side{display:flex;gap:1em;flex-wrap:wrap}.side>div{flex:1 1 420px;min-width:0}
""" + "".join(f".{n}{{background:{LABEL_COLOURS[n]};color:{LABEL_TEXT[n]}}}" for n in LABEL_COLOURS)


def esc(v: Any) -> str:
    """``v`` as escaped HTML text."""
    return html.escape(str(v))


def fig_html(fig: go.Figure, caption: str = "", *, filename: str = "rehab-figure") -> str:
    """A figure with its toolbar (save as PNG ``filename``) and an optional caption."""
    body = fig.to_html(full_html=False, include_plotlyjs=False, config=plot_config(filename))
    cap = f'<p class="cap">{esc(caption)}</p>' if caption else ""
    return f'<div class="fig">{body}{cap}</div>'


def page(title: str, body: str) -> str:
    """A whole report page around ``body``."""
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f'<title>{esc(title)}</title><meta name="generator" content="rehab-dashboard '
        f'{esc(__version__)}"><style>{CSS}</style>'
        f'<script type="text/javascript">{get_plotlyjs()}</script></head>'
        f'<body>{body}<hr><p class="cap">Written by rehab-dashboard {esc(__version__)}. '
        "Everything needed is inside this file; it opens without a network.</p></body></html>\n"
    )


def write_html(text: str, path: str | Path) -> Path:
    """Write a report (UTF-8); the target must be a regular file or a new path, and is replaced
    whole (:func:`~rehab_dashboard.library.files.write_text_atomic`)."""
    return write_text_atomic(path, text, "report")
