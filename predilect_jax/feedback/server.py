"""The labelling web app (Starlette, served by uvicorn).

Pages: ``/`` (tutorial, participant id and key), ``/study?participant=P&key=K`` (the next
query: two videos side by side and A / B / none; after A or B, the text page with the chosen
video still shown), a closing page that shows the participant's answers back. Forms post to
``/choose`` and ``/explain``; scripted participants use ``POST /api/answer`` (JSON) and
``GET /api/progress?participant=P&key=K``. Every answer is committed to SQLite before the
reply; bad requests get a 4xx with a message and store nothing.

Every request passes ``Guard`` first: a ``Host`` that is not one of the allowed hosts gets 421
(DNS rebinding), a POST from another origin (``Origin``, else ``Referer``) 403, a body over
``MAX_BODY`` bytes 413 (counted as it arrives, so chunked and multipart bodies are held to it
too). Every read or write of a participant's answers needs the participant's key (403 without
it); the forms carry it in a hidden field, which is also their CSRF token.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from urllib.parse import quote

from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import JSONResponse, RedirectResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback.guard import (BODY_TIMEOUT, MAX_BODY, _WILDCARD, Guard,  # noqa: F401
                                          allowed_hosts, check_host_name, form_body, json_body,
                                          timed_h11)
from predilect_jax.feedback.pages import esc, page
from predilect_jax.feedback.store import (ATTENTION_ID, CHOICES, MAX_TEXT, AnswerError,
                                          AnswerStore)
from predilect_jax.config import ConfigError

def read_meta(query_dir: Path) -> dict:
    """``queries.json`` of a query folder to serve, checked (one-line errors)."""
    if not query_dir.is_dir():
        raise ConfigError(f"--queries {str(query_dir)!r}: no such folder")
    _check_meta(query_dir / "queries.json")
    try:
        meta, _ = queries_lib.load(query_dir)
    except (OSError, zipfile.BadZipFile) as e:
        raise ConfigError(f"{query_dir}: unreadable query folder ({e})") from None
    if not (query_dir / "media").is_dir():
        raise ConfigError(f"{query_dir}: no media/ folder (the videos; `predilect feedback "
                          "queries` writes them)")
    for p in meta["pairs"]:
        for side in ("a", "b"):
            if not (query_dir / p[side]).is_file():
                raise ConfigError(f"{query_dir}: pair {p['id']!r}: video {p[side]!r} is missing")
    return meta


def _check_meta(path: Path) -> None:
    """ConfigError unless ``queries.json`` (if there) has the shape the server reads."""
    if not path.exists():
        return  # queries.load names what is missing
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, OSError) as e:
        raise ConfigError(f"{path}: unreadable ({e})") from None
    pairs = meta.get("pairs") if isinstance(meta, dict) else None
    if not isinstance(pairs, list) or not pairs:
        raise ConfigError(f"{path}: no pairs (expected an object with a non-empty \"pairs\" "
                          "list; make one with `predilect feedback queries`)")
    ids = set()
    for i, p in enumerate(pairs):
        if not (isinstance(p, dict) and all(isinstance(p.get(k), str) and p.get(k)
                                            for k in ("id", "a", "b"))):
            raise ConfigError(f"{path}: pair {i} needs string fields id, a and b")
        if p["id"] in ids or p["id"] == ATTENTION_ID:
            raise ConfigError(f"{path}: pair id {p['id']!r} is repeated or reserved")
        ids.add(p["id"])


def link(base: str, pid: str, key: str) -> str:
    """A participant's study link."""
    return f"{base.rstrip('/')}/study?participant={quote(pid)}&key={quote(key)}"


def make_app(query_dir: str | Path, db_path: str | Path, attention_check: bool = False,
             title: str = "Which robot did better?", host: str = "127.0.0.1",
             allow_hosts=(), exclusive: bool = False,
             body_timeout: float = BODY_TIMEOUT) -> Starlette:
    """The app; ``host`` (the bound address) and ``allow_hosts`` decide the allowed ``Host``
    names; ``exclusive`` takes the database's lock file (a serving process); a request body
    not whole ``body_timeout`` seconds after its headers gets 408."""
    query_dir = Path(query_dir)
    meta = read_meta(query_dir)
    hosts, trusted = allowed_hosts(host, allow_hosts)
    pairs = {p["id"]: p for p in meta["pairs"]}
    order = [p["id"] for p in meta["pairs"]]
    if attention_check:
        # both sides show the same video: the expected answer is "none"
        first = meta["pairs"][0]
        pairs[ATTENTION_ID] = {"id": ATTENTION_ID, "a": first["a"], "b": first["a"]}
        order.insert(len(order) // 2, ATTENTION_ID)
    store = AnswerStore(db_path, order, exclusive=exclusive)
    total = len(order)

    def error(e: AnswerError, api: bool, back_to: str = "/") -> Response:
        if api:
            return JSONResponse({"error": str(e)}, status_code=e.status)
        return page("Error", f"<p class=error>{esc(e)}</p><p><a href='{esc(back_to)}'>back</a>"
                     "</p>", e.status)

    def figure(p: dict, side: str) -> str:
        return (f"<figure><img src='/{esc(p[side.lower()])}' alt='video {side}' width=400>"
                f"<figcaption>{side}</figcaption></figure>")

    async def index(request: Request) -> Response:
        check = ("<li>One query shows the same video twice: answer <b>none</b> there.</li>"
                 if attention_check else "")
        return page(title, f"""
<h1>{esc(title)}</h1>
<p>You will see {total} pairs of short videos of a robot (orange) collecting stars (yellow) in a
corridor where people (blue) walk.</p>
<ol><li>Watch both videos, <b>A</b> and <b>B</b>.</li>
<li>Click the one where the robot behaved better, or <b>none</b> if neither was better.</li>
<li>Then, if you like, describe why you preferred it (you may leave the box blank).</li>{check}
</ol>
<p>Your answers are saved as you go; you can close the page and come back with your link.</p>
<p>Open the link you were given, or enter its participant id and key:</p>
<form method=get action='/study'><label>Participant id:
<input name=participant required pattern='[A-Za-z0-9_.\\-]{{1,64}}' maxlength=64></label>
<label>Key: <input name=key required maxlength=128 autocomplete=off></label>
<button type=submit>Start</button></form>""")

    async def study(request: Request) -> Response:
        pid = request.query_params.get("participant", "")
        key = request.query_params.get("key", "")
        try:
            store.check_key(pid, key)
            done, qid, pending = store.position(pid)
        except AnswerError as e:
            return error(e, api=False)
        head = f"<p class=progress>Participant {esc(pid)}</p>"
        if qid is None:
            rows = "".join(f"<tr><td>{esc(r['query_id'])}</td><td>{esc(r['choice'])}</td>"
                           f"<td>{esc(r['text'])}</td></tr>" for r in store.rows(pid))
            return page("Thank you", f"{head}<h1>Thank you!</h1><p>All {total} queries are "
                         f"answered.</p><table><tr><th>query</th><th>choice</th><th>your "
                         f"explanation</th></tr>{rows}</table>")
        p = pairs[qid]
        k = done + 1
        hidden = (f"<input type=hidden name=participant value='{esc(pid)}'>"
                  f"<input type=hidden name=key value='{esc(key)}'>"
                  f"<input type=hidden name=query_id value='{esc(qid)}'>")
        if pending in ("A", "B"):
            return page(f"Query {k} of {total}", f"""{head}
<p class=progress>Query {k} of {total}</p>
<h2>Please describe why you preferred video {pending}</h2>
<div class=pair>{figure(p, pending)}</div>
<form method=post action='/explain'>{hidden}
<input type=hidden name=choice value='{pending}'>
<textarea name=text rows=4 maxlength={MAX_TEXT} placeholder='optional'></textarea>
<button type=submit id=submit>Next</button></form>""")
        buttons = "".join(f"<button type=submit name=choice value='{c}' id='choose-{c}'>"
                          f"{'A' if c == 'A' else 'B' if c == 'B' else 'none'}</button>"
                          for c in CHOICES)
        return page(f"Query {k} of {total}", f"""{head}
<p class=progress>Query {k} of {total}</p>
<h2>In which video did the robot behave better?</h2>
<div class=pair>{figure(p, 'A')}{figure(p, 'B')}</div>
<form method=post action='/choose'>{hidden}{buttons}</form>""")

    def study_url(pid: str, key: str) -> str:
        return f"/study?participant={quote(pid)}&key={quote(key)}"

    def form_action(record, fields: set[str]):
        """A form endpoint: the key checked, ``record(form)``, then the participant's next
        page (after an error, a link back to it)."""
        async def endpoint(request: Request) -> Response:
            back_to = "/"
            try:
                f = await form_body(request, fields)
                pid, key = f.get("participant", ""), f.get("key", "")
                store.check_key(pid, key)
                back_to = study_url(pid, key)
                record(f)
            except AnswerError as e:
                return error(e, api=False, back_to=back_to)
            return RedirectResponse(back_to, status_code=303)
        return endpoint

    choose = form_action(lambda f: store.choose(f["participant"], f.get("query_id", ""),
                                                f.get("choice", "")),
                         {"participant", "key", "query_id", "choice"})
    explain = form_action(lambda f: store.explain(f["participant"], f.get("query_id", ""),
                                                  f.get("choice", ""), f.get("text", "")),
                          {"participant", "key", "query_id", "choice", "text"})

    async def api_answer(request: Request) -> Response:
        try:
            body = await json_body(request)
            extra = set(body) - {"participant", "key", "query_id", "choice", "text"}
            if extra:
                raise AnswerError(f"unknown fields {sorted(extra)}; allowed: participant, key, "
                                  "query_id, choice, text")
            pid = body.get("participant", "")
            store.check_key(pid, body.get("key"))
            row, repeated = store.answer(pid, body.get("query_id", ""), body.get("choice", ""),
                                         body.get("text"))
            done, nxt, _ = store.position(pid)
        except AnswerError as e:
            return error(e, api=True)
        return JSONResponse({"ok": True, "done": done, "total": total, "next": nxt,
                             "answer": row, "repeated": repeated})

    async def api_progress(request: Request) -> Response:
        pid = request.query_params.get("participant", "")
        try:
            store.check_key(pid, request.query_params.get("key", ""))
            done, nxt, pending = store.position(pid)
        except AnswerError as e:
            return error(e, api=True)
        return JSONResponse({"done": done, "total": total, "next": nxt, "pending": pending,
                             "pair": pairs.get(nxt)})

    app = Starlette(routes=[
        Route("/", index), Route("/study", study),
        Route("/choose", choose, methods=["POST"]),
        Route("/explain", explain, methods=["POST"]),
        Route("/api/answer", api_answer, methods=["POST"]),
        Route("/api/progress", api_progress),
        Mount("/media", StaticFiles(directory=query_dir / "media"), name="media"),
    ], middleware=[Middleware(Guard, hosts=hosts, trusted=trusted, body_timeout=body_timeout)])
    app.state.store = store
    app.state.hosts = hosts
    return app


def _url_host(host: str) -> str:
    """The host part of a link to a server bound to ``host``."""
    h = host.strip().strip("[]")
    if h in _WILDCARD:
        return "127.0.0.1"
    return f"[{h}]" if ":" in h else h


def serve(query_dir: str | Path, db_path: str | Path, host: str = "127.0.0.1", port: int = 8000,
          attention_check: bool = False, allow_hosts=(), participants=(),
          url: str | None = None) -> None:
    """Serves until Ctrl-C; first enrolls ``participants`` and prints every enrolled
    participant's link (on ``url``, default ``http://HOST:PORT``). A second server on the
    same database is refused (AnswerError) before anything is served."""
    import uvicorn

    app = make_app(query_dir, db_path, attention_check=attention_check, host=host,
                   allow_hosts=allow_hosts, exclusive=True)
    store = app.state.store
    try:
        keys = store.enroll(list(participants)) if participants else store.keys()
        base = url or f"http://{_url_host(host)}:{port}"
        print(f"labelling server on http://{_url_host(host)}:{port}/ (answers in {db_path}); "
              f"Ctrl-C stops it", flush=True)
        print(f"allowed hosts: {', '.join(sorted(app.state.hosts))}", flush=True)
        if not keys:
            print(f"no participants enrolled yet: give --participant NAME, or run `predilect "
                  f"feedback participants --answers {db_path} --add NAME`", flush=True)
        for pid, key in keys.items():
            print(f"participant {pid}: {link(base, pid, key)}", flush=True)
        uvicorn.run(app, host=host, port=port, log_level="warning", http=timed_h11(),
                    timeout_keep_alive=5)
    finally:
        store.close()
