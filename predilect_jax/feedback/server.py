"""The labelling web app (Starlette, served by uvicorn).

Pages: ``/`` (tutorial and participant id), ``/study?participant=P`` (the next query: two
videos side by side and A / B / none; after A or B, the text page with the chosen video still
shown), a closing page that shows the participant's answers back. Forms post to ``/choose`` and
``/explain``; scripted participants use ``POST /api/answer`` (JSON) and
``GET /api/progress?participant=P``. Every answer is committed to SQLite before the reply;
bad requests get a 4xx with a message and store nothing.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from urllib.parse import quote

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback.store import ATTENTION_ID, CHOICES, MAX_TEXT, AnswerError, AnswerStore

MAX_BODY = 64 * 1024  # bytes of a request body


_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
.pair{display:flex;gap:2em;justify-content:center;margin:1em 0}
figure{margin:0;text-align:center} figure img{border:1px solid #999;max-width:100%}
figcaption{font-weight:bold;font-size:1.3em;margin-top:.3em}
button{font-size:1.1em;padding:.5em 1.5em;margin:.3em;cursor:pointer}
textarea{width:100%;font-size:1em} .progress{color:#555} .error{color:#b00}
table{border-collapse:collapse} td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left}
"""


def _page(title: str, body: str, status: int = 200) -> HTMLResponse:
    return HTMLResponse(f"<!doctype html><html lang=en><head><meta charset=utf-8><title>"
                        f"{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
                        f"{body}</body></html>", status_code=status)


def _e(x) -> str:
    return html.escape("" if x is None else str(x), quote=True)


def make_app(query_dir: str | Path, db_path: str | Path, attention_check: bool = False,
             title: str = "Which robot did better?") -> Starlette:
    query_dir = Path(query_dir)
    meta, _ = queries_lib.load(query_dir)
    pairs = {p["id"]: p for p in meta["pairs"]}
    order = [p["id"] for p in meta["pairs"]]
    if attention_check:
        # both sides show the same video: the expected answer is "none"
        first = meta["pairs"][0]
        pairs[ATTENTION_ID] = {"id": ATTENTION_ID, "a": first["a"], "b": first["a"]}
        order.insert(len(order) // 2, ATTENTION_ID)
    store = AnswerStore(db_path, order)
    total = len(order)

    def error(e: AnswerError, api: bool) -> Response:
        if api:
            return JSONResponse({"error": str(e)}, status_code=e.status)
        return _page("Error", f"<p class=error>{_e(e)}</p><p><a href='/'>back</a></p>", e.status)

    async def form(request: Request) -> dict:
        if int(request.headers.get("content-length") or 0) > MAX_BODY:
            raise AnswerError(f"request body over {MAX_BODY} bytes", status=413)
        data = await request.form()
        return {k: v for k, v in data.items() if isinstance(v, str)}

    def figure(p: dict, side: str) -> str:
        return (f"<figure><img src='/{_e(p[side.lower()])}' alt='video {side}' width=400>"
                f"<figcaption>{side}</figcaption></figure>")

    async def index(request: Request) -> Response:
        check = ("<li>One query shows the same video twice: answer <b>none</b> there.</li>"
                 if attention_check else "")
        return _page(title, f"""
<h1>{_e(title)}</h1>
<p>You will see {total} pairs of short videos of a robot (orange) collecting stars (yellow) in a
corridor where people (blue) walk.</p>
<ol><li>Watch both videos, <b>A</b> and <b>B</b>.</li>
<li>Click the one where the robot behaved better, or <b>none</b> if neither was better.</li>
<li>Then, if you like, describe why you preferred it (you may leave the box blank).</li>{check}
</ol>
<p>Your answers are saved as you go; you can close the page and come back with the same id.</p>
<form method=get action='/study'><label>Participant id:
<input name=participant required pattern='[A-Za-z0-9_.\\-]{{1,64}}' maxlength=64></label>
<button type=submit>Start</button></form>""")

    async def study(request: Request) -> Response:
        pid = request.query_params.get("participant", "")
        try:
            done, qid, pending = store.position(pid)
        except AnswerError as e:
            return error(e, api=False)
        head = f"<p class=progress>Participant {_e(pid)}</p>"
        if qid is None:
            rows = "".join(f"<tr><td>{_e(r['query_id'])}</td><td>{_e(r['choice'])}</td>"
                           f"<td>{_e(r['text'])}</td></tr>" for r in store.rows(pid))
            return _page("Thank you", f"{head}<h1>Thank you!</h1><p>All {total} queries are "
                         f"answered.</p><table><tr><th>query</th><th>choice</th><th>your "
                         f"explanation</th></tr>{rows}</table>")
        p = pairs[qid]
        k = done + 1
        hidden = (f"<input type=hidden name=participant value='{_e(pid)}'>"
                  f"<input type=hidden name=query_id value='{_e(qid)}'>")
        if pending in ("A", "B"):
            return _page(f"Query {k} of {total}", f"""{head}
<p class=progress>Query {k} of {total}</p>
<h2>Please describe why you preferred video {pending}</h2>
<div class=pair>{figure(p, pending)}</div>
<form method=post action='/explain'>{hidden}
<textarea name=text rows=4 maxlength={MAX_TEXT} placeholder='optional'></textarea>
<button type=submit id=submit>Next</button></form>""")
        buttons = "".join(f"<button type=submit name=choice value='{c}' id='choose-{c}'>"
                          f"{'A' if c == 'A' else 'B' if c == 'B' else 'none'}</button>"
                          for c in CHOICES)
        return _page(f"Query {k} of {total}", f"""{head}
<p class=progress>Query {k} of {total}</p>
<h2>In which video did the robot behave better?</h2>
<div class=pair>{figure(p, 'A')}{figure(p, 'B')}</div>
<form method=post action='/choose'>{hidden}{buttons}</form>""")

    def back(pid: str) -> Response:
        return RedirectResponse(f"/study?participant={quote(pid)}", status_code=303)

    def form_action(record, field: str):
        """A form endpoint: ``record(participant, query_id, form[field])``, then the next page."""
        async def endpoint(request: Request) -> Response:
            try:
                f = await form(request)
                record(f.get("participant", ""), f.get("query_id", ""), f.get(field, ""))
            except AnswerError as e:
                return error(e, api=False)
            return back(f["participant"])
        return endpoint

    async def api_answer(request: Request) -> Response:
        try:
            if int(request.headers.get("content-length") or 0) > MAX_BODY:
                raise AnswerError(f"request body over {MAX_BODY} bytes", status=413)
            try:
                body = json.loads(await request.body())
            except (json.JSONDecodeError, UnicodeDecodeError):
                raise AnswerError("body: not JSON") from None
            if not isinstance(body, dict):
                raise AnswerError("body: must be a JSON object")
            extra = set(body) - {"participant", "query_id", "choice", "text"}
            if extra:
                raise AnswerError(f"unknown fields {sorted(extra)}; allowed: participant, "
                                  "query_id, choice, text")
            pid = body.get("participant", "")
            store.answer(pid, body.get("query_id", ""), body.get("choice", ""),
                         body.get("text"))
            done, nxt, _ = store.position(pid)
        except AnswerError as e:
            return error(e, api=True)
        return JSONResponse({"ok": True, "done": done, "total": total, "next": nxt})

    async def api_progress(request: Request) -> Response:
        pid = request.query_params.get("participant", "")
        try:
            done, nxt, pending = store.position(pid)
        except AnswerError as e:
            return error(e, api=True)
        return JSONResponse({"done": done, "total": total, "next": nxt, "pending": pending,
                             "pair": pairs.get(nxt)})

    app = Starlette(routes=[
        Route("/", index), Route("/study", study),
        Route("/choose", form_action(store.choose, "choice"), methods=["POST"]),
        Route("/explain", form_action(store.explain, "text"), methods=["POST"]),
        Route("/api/answer", api_answer, methods=["POST"]),
        Route("/api/progress", api_progress),
        Mount("/media", StaticFiles(directory=query_dir / "media"), name="media"),
    ])
    app.state.store = store
    return app


def serve(query_dir: str | Path, db_path: str | Path, host: str = "127.0.0.1", port: int = 8000,
          attention_check: bool = False) -> None:
    import uvicorn

    app = make_app(query_dir, db_path, attention_check=attention_check)
    print(f"labelling server on http://{host}:{port}/ (answers in {db_path}); Ctrl-C stops it",
          flush=True)
    uvicorn.run(app, host=host, port=port, log_level="warning")
