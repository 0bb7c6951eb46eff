"""The labelling app's page frame: one style sheet, every page through ``page``."""

from __future__ import annotations

import html

from starlette.responses import HTMLResponse


_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
.pair{display:flex;gap:2em;justify-content:center;margin:1em 0}
figure{margin:0;text-align:center} figure img{border:1px solid #999;max-width:100%}
figcaption{font-weight:bold;font-size:1.3em;margin-top:.3em}
button{font-size:1.1em;padding:.5em 1.5em;margin:.3em;cursor:pointer}
textarea{width:100%;font-size:1em} .progress{color:#555} .error{color:#b00}
table{border-collapse:collapse} td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left}
"""


def page(title: str, body: str, status: int = 200) -> HTMLResponse:
    return HTMLResponse(f"<!doctype html><html lang=en><head><meta charset=utf-8><title>"
                        f"{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
                        f"{body}</body></html>", status_code=status)


def esc(x) -> str:
    return html.escape("" if x is None else str(x), quote=True)


# --- hosts and origins ------------------------------------------------------------------------
